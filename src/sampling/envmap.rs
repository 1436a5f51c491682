//! ShaderX7 4.3's environment-map importance sampling: directions drawn ∝ luminance from a
//! latitude–longitude HDR map, with an exact, piecewise-constant density per steradian.

use std::f64::consts::{PI, TAU};

use glam::{Vec2, Vec3};

use super::distribution::{CellSample, Distribution2D, checked_len};
use crate::Error;

/// The largest width or height [`EnvMapSampler`] accepts, 2¹⁶. A texel is then at least
/// 2π/2¹⁶ ≈ 10⁻⁴ rad wide in φ and π/2¹⁶ in θ, about a thousand times the ~6·10⁻⁸ rad by which
/// rounding a direction to f32 can move it, so every texel holds f32 directions that map back to
/// it (which is what lets [`EnvMapSampler::pdf`] agree with [`EnvMapSampler::sample`] exactly).
pub const MAX_ENVMAP_RESOLUTION: usize = 1 << 16;

/// The Rec. 709 luminance weights, Y = 0.2126 R + 0.7152 G + 0.0722 B (ShaderX7 4.3).
const LUMINANCE: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// The polar extent of one texel row, in the forms the sampler needs without cancellation.
#[derive(Clone, Copy, Debug)]
struct Row {
    /// 1 − cos θ0 = 2 sin²(θ0/2) at the row's top edge θ0 = πy/h.
    one_minus_cos_top: f64,
    /// 1 + cos θ1 = 2 cos²(θ1/2) at the row's bottom edge θ1 = π(y+1)/h.
    one_plus_cos_bottom: f64,
    /// cos θ0 − cos θ1 = ∫_{θ0}^{θ1} sin θ dθ = 2 sin θc sin(Δθ/2), θc the row's centre angle and
    /// Δθ = π/h.
    cos_span: f64,
    /// ΔΩ = (2π/w)(cos θ0 − cos θ1), the solid angle of each texel of the row.
    solid_angle: f64,
}

/// Importance sampling of a latitude–longitude HDR map, as in the seed: luminance
/// Y = 0.2126 R + 0.7152 G + 0.0722 B times sin θ. Texel (x, y), row 0 on top, covers
/// φ ∈ \[2πx/w, 2π(x+1)/w\] and θ ∈ \[πy/h, π(y+1)/h\]; the direction is
/// (sin θ cos φ, sin θ sin φ, cos θ), z up, the seed's convention.
///
/// The texel (x, y) is drawn with probability P = Y·(cos θ0 − cos θ1)/Σ Y·(cos θ0 − cos θ1)
/// (a [`Distribution2D`] over those weights), then a direction uniformly in its solid angle:
/// φ uniform in the texel's φ range and cos θ uniform in \[cos θ1, cos θ0\]. The density per
/// steradian is therefore constant on the texel, p_ω = P/ΔΩ = Y/Σ(Y·ΔΩ) with
/// ΔΩ = (2π/w)(cos θ0 − cos θ1). See the [module documentation](crate::sampling) for why the
/// row weight is the seed's sin θ factor and why cos θ, not θ, is uniform inside a texel.
#[derive(Clone, Debug)]
pub struct EnvMapSampler {
    width: usize,
    height: usize,
    distribution: Distribution2D,
    rows: Vec<Row>,
}

impl EnvMapSampler {
    /// Builds the sampler from a latitude–longitude map.
    ///
    /// `rgb`: width·height·3 linear floats, row-major.
    ///
    /// Texel (x, y) is at `rgb[3·(y·width + x) ..][..3]`, row 0 at the top (θ near 0, +z).
    /// Errors: [`Error::InvalidSize`] if width or height is 0 or above [`MAX_ENVMAP_RESOLUTION`],
    /// or `rgb.len() != 3·width·height`; [`Error::InvalidArgument`] (`rgb`) for a NaN, ±∞ or
    /// negative channel, or if the luminance is zero everywhere. A 1×1 map is a uniform sampler.
    pub fn new(rgb: &[f32], width: usize, height: usize) -> Result<Self, Error> {
        let texels = checked_len(width, height, MAX_ENVMAP_RESOLUTION, "EnvMapSampler")?;
        if Some(rgb.len()) != texels.checked_mul(3) {
            return Err(Error::InvalidSize(format!(
                "EnvMapSampler: {} floats for a {width}×{height} RGB map (expected 3·{texels})",
                rgb.len()
            )));
        }
        let half_step = PI / (2 * height) as f64;
        let rows: Vec<Row> = (0..height)
            .map(|y| {
                let half_top = half_step * y as f64;
                let half_bottom = half_step * (y + 1) as f64;
                // cos θ0 − cos θ1 = 2 sin((θ0+θ1)/2) sin((θ1−θ0)/2): no cancellation at the poles.
                let cos_span = 2.0 * (half_top + half_bottom).sin() * half_step.sin();
                Row {
                    one_minus_cos_top: 2.0 * half_top.sin().powi(2),
                    one_plus_cos_bottom: 2.0 * half_bottom.cos().powi(2),
                    cos_span,
                    solid_angle: TAU / width as f64 * cos_span,
                }
            })
            .collect();
        let distribution = Distribution2D::from_weights(
            width,
            height,
            "rgb",
            "the luminance is zero everywhere",
            |x, y| {
                let texel = &rgb[3 * (y * width + x)..][..3];
                let mut luminance = 0.0;
                for (channel, (&c, weight)) in texel.iter().zip(LUMINANCE).enumerate() {
                    if !(c.is_finite() && c >= 0.0) {
                        return Err(Error::InvalidArgument {
                            name: "rgb",
                            reason: format!(
                                "channel {channel} of texel (x = {x}, y = {y}) is {c}, \
                                 not finite and ≥ 0"
                            ),
                        });
                    }
                    luminance += weight * f64::from(c);
                }
                // The seed's Y·sin θ, integrated over the row: Y·(cos θ0 − cos θ1) ∝ Y·ΔΩ. The
                // constant 2π/w is left out; only ratios matter.
                Ok(luminance * rows[y].cos_span)
            },
        )?;
        Ok(Self {
            width,
            height,
            distribution,
            rows,
        })
    }

    /// The map's width w (texels along φ).
    pub fn width(&self) -> usize {
        self.width
    }

    /// The map's height h (texel rows along θ).
    pub fn height(&self) -> usize {
        self.height
    }

    /// A unit direction and its density per steradian.
    ///
    /// `u.y` picks the texel row and `u.x` the column (see [`Distribution2D::sample`]); the
    /// leftover fractions (f_x, f_y) ∈ \[0,1)² place the direction in the texel uniformly in solid
    /// angle: φ = 2π(x + f_x)/w and cos θ = cos θ0 − f_y·(cos θ0 − cos θ1). The density is the
    /// texel's p_ω = Y/Σ(Y·ΔΩ), with respect to solid angle, and is finite and positive for every
    /// `u` (components are clamped to \[0, 1 − 2⁻²⁴\], NaN counts as 0). The direction is unit
    /// length to f32 rounding. Where rounding to f32 would carry it over a texel edge (or onto a
    /// pole, where φ is lost), f_x and f_y are pulled towards the texel's centre until it maps
    /// back, so [`pdf`](Self::pdf) of the returned direction is the returned density, bit for bit;
    /// this moves a fraction of ~10⁻⁷ of the samples by ~10⁻⁷ rad and never across texels.
    pub fn sample(&self, u: Vec2) -> (Vec3, f32) {
        let cell = self.distribution.sample_cell(u);
        (
            self.direction_in_texel(cell),
            self.texel_pdf(cell.x, cell.y),
        )
    }

    /// The density per steradian of [`sample`](Self::sample)'s directions at `dir`: Y/Σ(Y·ΔΩ)
    /// for the texel that contains it, 0 for a texel of zero luminance.
    ///
    /// `dir` need not be unit length: only its direction counts (θ = atan2(√(x²+y²), z),
    /// φ = atan2(y, x) in \[0, 2π), both scale-invariant). The zero vector and any vector with a
    /// NaN or infinite component have no direction: the density is 0. Texel edges belong to the
    /// texel after them, except φ → 2π and θ = π, which belong to the last column and row; the
    /// poles themselves (φ undefined) belong to column 0 of the first or last row.
    pub fn pdf(&self, dir: Vec3) -> f32 {
        match self.texel_of(dir) {
            Some((x, y)) => self.texel_pdf(x, y),
            None => 0.0,
        }
    }

    /// The density per steradian inside texel (x, y): P(x, y)/ΔΩ_y = Y/Σ(Y·ΔΩ), where P is the
    /// probability that [`sample`](Self::sample) picks the texel. 0 outside the map.
    pub fn texel_pdf(&self, x: usize, y: usize) -> f32 {
        if x >= self.width || y >= self.height {
            return 0.0;
        }
        (self.distribution.cell_probability(x, y) / self.rows[y].solid_angle) as f32
    }

    /// The solid angle ΔΩ = (2π/w)(cos θ0 − cos θ1) of each texel in row y, in steradians;
    /// 0 outside the map. Over all texels, w·Σ_y ΔΩ_y = 4π.
    pub fn texel_solid_angle(&self, y: usize) -> f64 {
        self.rows.get(y).map_or(0.0, |row| row.solid_angle)
    }

    /// The texel (x, y) that contains `dir`, or `None` if `dir` has no direction.
    pub fn texel_of(&self, dir: Vec3) -> Option<(usize, usize)> {
        let (x, y, z) = (f64::from(dir.x), f64::from(dir.y), f64::from(dir.z));
        if !(x.is_finite() && y.is_finite() && z.is_finite()) || (x == 0.0 && y == 0.0 && z == 0.0)
        {
            return None;
        }
        // x, y come from f32, so x² + y² can neither overflow nor underflow in f64.
        let rho = (x * x + y * y).sqrt();
        // θ ∈ [0, π] from atan2, accurate at the poles (unlike acos(z/|dir|)).
        let theta = rho.atan2(z);
        // φ ∈ [0, 2π]. At a pole φ is undefined (and atan2(±0, ±0) would give 0 or ±π
        // depending on the zeros' signs): column 0. Elsewhere a φ of −0.0 stays −0.0, column 0.
        let mut phi = if rho == 0.0 { 0.0 } else { y.atan2(x) };
        if phi < 0.0 {
            phi += TAU;
        }
        let column = ((phi / TAU * self.width as f64) as usize).min(self.width - 1);
        let row = ((theta / PI * self.height as f64) as usize).min(self.height - 1);
        Some((column, row))
    }

    /// The direction at fractions (f_x, f_y) ∈ \[0, 1\]² of texel (x, y), uniform in solid angle:
    /// φ = 2π(x + f_x)/w and 1 − cos θ = (1 − cos θ0) + f_y·(cos θ0 − cos θ1).
    fn direction(&self, x: usize, y: usize, fx: f64, fy: f64) -> Vec3 {
        let row = &self.rows[y];
        let phi = TAU * (x as f64 + fx) / self.width as f64;
        // Uniform in cos θ, i.e. in solid angle, since dω = sin θ dθ dφ = −d(cos θ) dφ.
        // 1 − cos θ and 1 + cos θ are each accurate near "their" pole, so their product
        // sin² θ = (1 − cos θ)(1 + cos θ) is accurate at both.
        let one_minus_cos = row.one_minus_cos_top + fy * row.cos_span;
        let one_plus_cos = row.one_plus_cos_bottom + (1.0 - fy) * row.cos_span;
        let cos_theta = 0.5 * (one_plus_cos - one_minus_cos);
        let sin_theta = (one_minus_cos * one_plus_cos).max(0.0).sqrt();
        let (sin_phi, cos_phi) = phi.sin_cos();
        Vec3::new(
            (sin_theta * cos_phi) as f32,
            (sin_theta * sin_phi) as f32,
            cos_theta as f32,
        )
    }

    /// [`direction`](Self::direction) at the sampled fractions, pulled towards the texel's centre
    /// (margins 0, 2⁻²⁴, 2⁻²³, …, ½) until the f32 direction maps back to the sampled texel.
    fn direction_in_texel(&self, cell: CellSample) -> Vec3 {
        let mut margin = 0.0f64;
        loop {
            let fx = cell.fx.clamp(margin, 1.0 - margin);
            let fy = cell.fy.clamp(margin, 1.0 - margin);
            let dir = self.direction(cell.x, cell.y, fx, fy);
            // With w, h ≤ 2¹⁶ the centre (margin ½) always maps back; the bound is a backstop.
            if margin >= 0.5 || self.texel_of(dir) == Some((cell.x, cell.y)) {
                return dir;
            }
            margin = if margin == 0.0 {
                1.0 / f64::from(1u32 << 24)
            } else {
                (2.0 * margin).min(0.5)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_solid_angles_sum_to_four_pi() {
        for (w, h) in [(1, 1), (3, 2), (64, 32), (4096, 2048)] {
            let sampler = EnvMapSampler::new(&vec![1.0; 3 * w * h], w, h).unwrap();
            let total: f64 = (0..h)
                .map(|y| sampler.texel_solid_angle(y) * w as f64)
                .sum();
            assert!((total - 4.0 * PI).abs() < 1e-12, "{w}×{h}: {total}");
        }
    }

    #[test]
    fn pole_fractions_map_back_to_their_texel() {
        // f_y = 0 in row 0 is the north pole itself, where φ is lost; the sampler must move off.
        let (w, h) = (16, 8);
        let sampler = EnvMapSampler::new(&vec![1.0; 3 * w * h], w, h).unwrap();
        for (x, y, fy) in [(5, 0, 0.0), (9, h - 1, 1.0 - 1e-17), (w - 1, 0, 0.0)] {
            let cell = CellSample { x, y, fx: 0.3, fy };
            let dir = sampler.direction_in_texel(cell);
            assert_eq!(sampler.texel_of(dir), Some((x, y)));
        }
    }
}
