//! The piecewise-constant 2D distribution of ShaderX7 4.3's sampling procedure: pick a row from
//! the marginal CDF of row sums, then a column from that row's conditional CDF, each by binary
//! search, with the random number rescaled by the sum instead of normalizing the table.

use glam::Vec2;

use super::low_discrepancy::{ONE_MINUS_EPSILON_F32, ONE_MINUS_EPSILON_F64};
use crate::Error;

/// The largest width or height [`Distribution2D`] accepts, 2²⁴: every cell \[i/n, (i+1)/n) is then
/// at least one f32 spacing wide near 1, so it contains an f32 a sample can be rounded to.
pub const MAX_DISTRIBUTION_RESOLUTION: usize = 1 << 24;

/// Piecewise-constant 2D distribution over \[0,1\]², from row-major non-negative values:
/// a marginal CDF over rows, a conditional CDF per row, binary search in each.
///
/// Value f(x, y) (index y·width + x) is the height of the density on the cell
/// \[x/w, (x+1)/w) × \[y/h, (y+1)/h). Sampling draws the cell with probability
/// P(x, y) = f(x, y) / Σf, then a point uniformly in it, so the density with respect to area on
/// \[0,1\]² is p(x, y) = P(x, y)·w·h = f(x, y)/(Σf/(w·h)) on that cell.
///
/// The CDFs are unnormalized f64 running sums, as in the seed: M(y) = Σ_{y'<y} Σ_x f(x, y') over
/// rows and C_y(x) = Σ_{x'<x} f(x', y) within row y. The random numbers are rescaled by the sums
/// (t = u·M(h)) rather than dividing the tables by them. Every probability the type reports is a
/// difference of the same running sums the search walks, so [`pdf`](Self::pdf) is the density of
/// the distribution that [`sample`](Self::sample) actually draws from, to f64 rounding.
#[derive(Clone, Debug)]
pub struct Distribution2D {
    width: usize,
    height: usize,
    /// Row y occupies `conditional[y·(w+1) .. (y+1)·(w+1)]`; entry x is C_y(x) = Σ_{x'<x} f(x', y),
    /// so entry w is the row sum.
    conditional: Vec<f64>,
    /// `marginal[y]` = M(y) = Σ_{y'<y} C_{y'}(w); `marginal[h]` is Σf.
    marginal: Vec<f64>,
}

/// A sampled cell and the position inside it: fractions in \[0, 1) along x and y.
#[derive(Clone, Copy, Debug)]
pub(super) struct CellSample {
    pub(super) x: usize,
    pub(super) y: usize,
    pub(super) fx: f64,
    pub(super) fy: f64,
}

impl Distribution2D {
    /// Builds the distribution from `values`, `width·height` non-negative finite floats in
    /// row-major order (row y, column x at index y·width + x).
    ///
    /// Errors: [`Error::InvalidSize`] if width or height is 0 or above
    /// [`MAX_DISTRIBUTION_RESOLUTION`], or `values.len() != width·height`;
    /// [`Error::InvalidArgument`] (`values`) for a NaN, ±∞ or negative value, or if every value
    /// is zero (there is nothing to sample). Rows or columns of zeros are fine: they get
    /// probability 0.
    pub fn new(values: &[f32], width: usize, height: usize) -> Result<Self, Error> {
        let len = checked_len(width, height, MAX_DISTRIBUTION_RESOLUTION, "Distribution2D")?;
        if values.len() != len {
            return Err(Error::InvalidSize(format!(
                "Distribution2D: {} values for a {width}×{height} grid (expected {len})",
                values.len()
            )));
        }
        Self::from_weights(width, height, "values", "every value is zero", |x, y| {
            let v = values[y * width + x];
            if v.is_finite() && v >= 0.0 {
                Ok(f64::from(v))
            } else {
                Err(Error::InvalidArgument {
                    name: "values",
                    reason: format!("value {v} at (x = {x}, y = {y}) is not finite and ≥ 0"),
                })
            }
        })
    }

    /// Builds the running sums from `weight(x, y)`, which validates its own input. The caller has
    /// checked the dimensions. `name` and `zero_reason` make the error for an all-zero input.
    pub(super) fn from_weights(
        width: usize,
        height: usize,
        name: &'static str,
        zero_reason: &str,
        mut weight: impl FnMut(usize, usize) -> Result<f64, Error>,
    ) -> Result<Self, Error> {
        let mut conditional = Vec::with_capacity((width + 1) * height);
        let mut marginal = Vec::with_capacity(height + 1);
        // M(0) = 0, M(y+1) = M(y) + C_y(w).
        let mut total = 0.0f64;
        marginal.push(total);
        for y in 0..height {
            // C_y(0) = 0, C_y(x+1) = C_y(x) + f(x, y).
            let mut running = 0.0f64;
            conditional.push(running);
            for x in 0..width {
                running += weight(x, y)?;
                conditional.push(running);
            }
            total += running;
            marginal.push(total);
        }
        if total <= 0.0 {
            return Err(Error::InvalidArgument {
                name,
                reason: format!("{zero_reason}: there is nothing to sample"),
            });
        }
        Ok(Self {
            width,
            height,
            conditional,
            marginal,
        })
    }

    /// The number of columns, w.
    pub fn width(&self) -> usize {
        self.width
    }

    /// The number of rows, h.
    pub fn height(&self) -> usize {
        self.height
    }

    /// ∫ f over \[0,1\]² = Σf/(w·h), the mean of the values: the normalization that turns f into
    /// the area density p = f/∫f.
    pub fn integral(&self) -> f64 {
        self.marginal[self.height] / (self.width * self.height) as f64
    }

    /// A point in \[0,1)² and its density with respect to area on \[0,1\]².
    ///
    /// `u.y` picks the row: t = u.y·M(h) and the row is the y with M(y) ≤ t < M(y+1) (binary
    /// search), so a row of zeros, where M(y) = M(y+1), is never picked. `u.x` then picks the
    /// column the same way in C_y. The leftover fractions (t − M(y))/(M(y+1) − M(y)) place the
    /// point inside the cell, so the inversion is exact and continuous. The components of `u` are
    /// clamped to \[0, 1 − 2⁻²⁴\] first (NaN counts as 0), so u = 1 is fine, and the point's f32
    /// coordinates are nudged by at most an ulp where rounding would move them into a
    /// neighbouring cell, so [`pdf`](Self::pdf) of the point returns the same f32 density.
    pub fn sample(&self, u: Vec2) -> (Vec2, f32) {
        let cell = self.sample_cell(u);
        let p = Vec2::new(
            place_in_cell(cell.x, cell.fx, self.width),
            place_in_cell(cell.y, cell.fy, self.height),
        );
        (p, self.texel_pdf(cell.x, cell.y))
    }

    /// The density with respect to area on \[0,1\]² at `p`: f(x, y)/(Σf/(w·h)) for the cell that
    /// contains p. Cells are half-open, \[x/w, (x+1)/w), except that the closed edge 1 belongs to
    /// the last cell. Outside \[0,1\]², or for NaN, the density is 0.
    pub fn pdf(&self, p: Vec2) -> f32 {
        match (cell_of(p.x, self.width), cell_of(p.y, self.height)) {
            (Some(x), Some(y)) => self.texel_pdf(x, y),
            _ => 0.0,
        }
    }

    /// The density with respect to area on \[0,1\]² inside cell (x, y): P(x, y)·w·h, where
    /// P(x, y) is the probability that [`sample`](Self::sample) picks the cell. 0 for a cell
    /// outside the grid.
    pub fn texel_pdf(&self, x: usize, y: usize) -> f32 {
        if x >= self.width || y >= self.height {
            return 0.0;
        }
        (self.cell_probability(x, y) * (self.width * self.height) as f64) as f32
    }

    /// P(x, y) = (M(y+1) − M(y))/M(h) · (C_y(x+1) − C_y(x))/C_y(w), the probability of cell
    /// (x, y), inside the grid. 0 for a row that sums to zero (never 0/0).
    pub(super) fn cell_probability(&self, x: usize, y: usize) -> f64 {
        let row = self.row(y);
        let row_sum = row[self.width];
        if row_sum <= 0.0 {
            return 0.0;
        }
        let p_row = (self.marginal[y + 1] - self.marginal[y]) / self.marginal[self.height];
        let p_column = (row[x + 1] - row[x]) / row_sum;
        p_row * p_column
    }

    /// Picks a cell and the position inside it, as described in [`sample`](Self::sample).
    pub(super) fn sample_cell(&self, u: Vec2) -> CellSample {
        let (y, fy) = find_interval(&self.marginal, unit_interval(u.y));
        let (x, fx) = find_interval(self.row(y), unit_interval(u.x));
        CellSample { x, y, fx, fy }
    }

    /// C_y(0..=w), row y's running sums.
    fn row(&self, y: usize) -> &[f64] {
        let stride = self.width + 1;
        &self.conditional[y * stride..(y + 1) * stride]
    }
}

/// Checks w and h against 1..=max and returns w·h.
pub(super) fn checked_len(
    width: usize,
    height: usize,
    max: usize,
    what: &str,
) -> Result<usize, Error> {
    if width == 0 || height == 0 || width > max || height > max {
        return Err(Error::InvalidSize(format!(
            "{what}: {width}×{height} (width and height must lie in 1..={max})"
        )));
    }
    width
        .checked_mul(height)
        .ok_or_else(|| Error::InvalidSize(format!("{what}: {width}×{height} overflows usize")))
}

/// u clamped to \[0, 1 − 2⁻²⁴\] (NaN → 0) and widened to f64.
fn unit_interval(u: f32) -> f64 {
    let u = if u >= 0.0 { u } else { 0.0 };
    f64::from(u.min(ONE_MINUS_EPSILON_F32))
}

/// The seed's 1D step. `cdf` holds the running sums c(0) = 0 ≤ c(1) ≤ … ≤ c(n) with c(n) > 0 and
/// u ∈ \[0, 1). With t = u·c(n) < c(n), returns the i with c(i) ≤ t < c(i+1), found by binary
/// search, and the fraction (t − c(i))/(c(i+1) − c(i)) ∈ \[0, 1). Because c(i+1) > t ≥ c(i), the
/// chosen entry has a positive weight c(i+1) − c(i): zero entries are never chosen.
fn find_interval(cdf: &[f64], u: f64) -> (usize, f64) {
    let n = cdf.len() - 1;
    let total = cdf[n];
    // u ≤ 1 − 2⁻²⁴, so t ≤ total·(1 − 2⁻²⁴)(1 + 2⁻⁵³) < total.
    let t = u * total;
    // The number of c(1..=n) that are ≤ t: the largest i with c(i) ≤ t (c(0) = 0 ≤ t).
    let i = cdf[1..].partition_point(|&c| c <= t).min(n - 1);
    let lo = cdf[i];
    let width = cdf[i + 1] - lo;
    let fraction = if width > 0.0 {
        ((t - lo) / width).clamp(0.0, ONE_MINUS_EPSILON_F64)
    } else {
        0.0
    };
    (i, fraction)
}

/// The cell of coordinate p ∈ \[0, 1\] on an n-cell axis: ⌊p·n⌋, with p = 1 in the last cell;
/// `None` outside \[0, 1\] or for NaN. p·n is exact in f64 (24-bit mantissa times n ≤ 2²⁴).
pub(super) fn cell_of(p: f32, n: usize) -> Option<usize> {
    if !(0.0..=1.0).contains(&p) {
        return None;
    }
    Some(((f64::from(p) * n as f64) as usize).min(n - 1))
}

/// (i + fraction)/n rounded to f32, then moved by single ulps until ⌊p·n⌋ = i, so that the point
/// lies in cell i (in particular below 1). Cells are at least an f32 spacing wide for
/// n ≤ 2²⁴, so one step always suffices; the loop is bounded regardless.
fn place_in_cell(i: usize, fraction: f64, n: usize) -> f32 {
    let mut p = ((i as f64 + fraction) / n as f64) as f32;
    for _ in 0..4 {
        let cell = (f64::from(p) * n as f64).floor();
        if cell > i as f64 {
            p = p.next_down();
        } else if cell < i as f64 {
            p = p.next_up();
        } else {
            break;
        }
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn find_interval_skips_zero_entries() {
        // Entries 0 and 2 are zero: c = [0, 0, 2, 2, 4].
        let cdf = [0.0, 0.0, 2.0, 2.0, 4.0];
        assert_eq!(find_interval(&cdf, 0.0), (1, 0.0));
        assert_eq!(find_interval(&cdf, 0.5), (3, 0.0));
        let (i, f) = find_interval(&cdf, f64::from(ONE_MINUS_EPSILON_F32));
        assert_eq!(i, 3);
        assert!(f < 1.0);
    }

    #[test]
    fn place_in_cell_respects_cell_edges() {
        for n in [1usize, 3, 7, 1000, 4096, 1 << 20, 1 << 24] {
            for i in [0, n / 2, n - 1] {
                for f in [0.0, 0.5, ONE_MINUS_EPSILON_F64] {
                    let p = place_in_cell(i, f, n);
                    assert!((0.0..1.0).contains(&p), "n {n} i {i} f {f}: {p}");
                    assert_eq!(cell_of(p, n), Some(i), "n {n} i {i} f {f}");
                }
            }
        }
    }
}
