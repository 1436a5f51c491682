//! The tabulated F(u, v) of Sun et al. 2005, and the lookup the GPU performs on it
//! (`f_table_lookup` in `shaders/airlight.wgsl`).

use super::sun_f;
use crate::Error;
use std::f32::consts::FRAC_PI_2;

/// Sun's F(u, v) = ∫₀^v exp(−u·tan ξ) dξ tabulated on a regular grid: u ∈ [0, u_max] along x,
/// v ∈ [0, π/2] along y, row-major f32 (`texels()[j·width + i]`).
///
/// # Grid
/// Texel (i, j) holds F(u_i, v_j) with u_i = u_max·i/(width − 1) and v_j = (π/2)·j/(height − 1):
/// the first and last texels sit exactly on the ends of the range, so nothing is clamped inside
/// it. Each texel is [`sun_f`] rounded to f32 (relative error ≤ 2⁻²⁴).
///
/// # Lookup
/// [`FTable::lookup`] is exactly what the GPU does (it loads the four texels and interpolates with
/// the same f32 operations; it does not use the sampler's fixed-point filtering):
/// * inside the range: bilinear interpolation of the four surrounding texels;
/// * v outside [0, π/2] is clamped to it, u < 0 to 0;
/// * u > u_max: the **1/u rule**, F(u, v) ≈ (u_max/u)·F(u_max, atan(u·tan v/u_max)). With
///   t = u·tan ξ, u·F(u, v) = ∫₀^{u·tan v} e^(−t)/(1 + t²/u²) dt, which depends on u only
///   through the factor 1/(1 + t²/u²) ∈ [1 − t²/u², 1]; so the rule is exact as u → ∞ and its
///   relative error is at most ∫ t² e^(−t) dt/u_max² ≤ 2/u_max² (the tests measure it). Clamping
///   u to u_max instead would overestimate F by the factor u/u_max, since F falls like 1/u.
///
/// # Interpolation error
/// F is smooth except at the corner u → 0, v → π/2, where ∂F/∂u = −∫ tan ξ·e^(−u·tan ξ) dξ
/// diverges like ln(1/u); the bilinear error is largest in the first column next to that corner.
/// [`FTable::interpolation_error`] measures it by dense sampling against [`sun_f`]; the measured
/// bound of the default table is stated in `docs/airlight.md` and asserted by the tests.
#[derive(Clone, Debug)]
pub struct FTable {
    width: u32,
    height: u32,
    u_max: f32,
    texels: Vec<f32>,
}

/// Measured interpolation error of an [`FTable`] (see [`FTable::interpolation_error`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FTableError {
    /// The largest |lookup − F| found.
    pub max_abs: f64,
    /// The largest |lookup − F|/F found (F ≥ 1e-30).
    pub max_rel: f64,
    /// Where `max_rel` was found: (u, v).
    pub at: (f64, f64),
}

impl FTable {
    /// The default width (u samples). Wide, because the bilinear error is largest next to the
    /// corner u → 0, v → π/2 and there it falls like u_max/(e·(width − 1)).
    pub const DEFAULT_WIDTH: u32 = 1024;
    /// The default height (v samples).
    pub const DEFAULT_HEIGHT: u32 = 256;
    /// The default u range. Airlight lookups have u = A1 = β·D_sv·sin γ; past u_max the 1/u rule
    /// applies with relative error ≤ 2/u_max².
    pub const DEFAULT_U_MAX: f32 = 32.0;
    /// The largest accepted width or height (the usual 2D texture limit).
    pub const MAX_SIZE: u32 = 8192;

    /// Tabulates F on a `width × height` grid over u ∈ [0, u_max], v ∈ [0, π/2].
    ///
    /// Errors: `width` or `height` below 2 or above [`FTable::MAX_SIZE`]; `u_max` not finite or
    /// not positive. The table is filled on all available cores.
    pub fn new(width: u32, height: u32, u_max: f32) -> Result<FTable, Error> {
        for (name, n) in [("width", width), ("height", height)] {
            if !(2..=Self::MAX_SIZE).contains(&n) {
                return Err(Error::InvalidSize(format!(
                    "FTable {name} is {n}; it must be in 2..={}",
                    Self::MAX_SIZE
                )));
            }
        }
        if !(u_max.is_finite() && u_max > 0.0) {
            return Err(Error::InvalidArgument {
                name: "u_max",
                reason: format!("must be finite and positive, got {u_max}"),
            });
        }
        let (w, h) = (width as usize, height as usize);
        let mut texels = vec![0.0f32; w * h];
        let threads = std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(h);
        let rows_per = h.div_ceil(threads);
        std::thread::scope(|scope| {
            for (chunk_index, chunk) in texels.chunks_mut(rows_per * w).enumerate() {
                scope.spawn(move || {
                    for (r, row) in chunk.chunks_mut(w).enumerate() {
                        let j = chunk_index * rows_per + r;
                        let v = Self::v_of_row(j, h);
                        for (i, texel) in row.iter_mut().enumerate() {
                            *texel = sun_f(Self::u_of_column(i, w, u_max), v) as f32;
                        }
                    }
                });
            }
        });
        Ok(FTable {
            width,
            height,
            u_max,
            texels,
        })
    }

    /// The table with [`DEFAULT_WIDTH`](Self::DEFAULT_WIDTH),
    /// [`DEFAULT_HEIGHT`](Self::DEFAULT_HEIGHT) and [`DEFAULT_U_MAX`](Self::DEFAULT_U_MAX).
    pub fn with_defaults() -> FTable {
        Self::new(
            Self::DEFAULT_WIDTH,
            Self::DEFAULT_HEIGHT,
            Self::DEFAULT_U_MAX,
        )
        .expect("the default FTable parameters are valid")
    }

    /// u at the centre of column `i` (f64, exactly as tabulated).
    pub fn u_of_column(i: usize, width: usize, u_max: f32) -> f64 {
        f64::from(u_max) * i as f64 / (width - 1) as f64
    }

    /// v at the centre of row `j` (f64, exactly as tabulated).
    pub fn v_of_row(j: usize, height: usize) -> f64 {
        std::f64::consts::FRAC_PI_2 * j as f64 / (height - 1) as f64
    }

    /// Exactly what the GPU lookup does: bilinear, plus the documented rule outside the range
    /// (see the type's documentation). NaN in gives NaN out.
    pub fn lookup(&self, u: f32, v: f32) -> f32 {
        if u.is_nan() || v.is_nan() {
            return f32::NAN;
        }
        let v = v.clamp(0.0, FRAC_PI_2);
        let u = u.max(0.0);
        if u <= self.u_max {
            return self.bilinear(u, v);
        }
        // The 1/u rule. atan2 keeps v = π/2 (where tan is ±huge in f32) well defined.
        let v_scaled = (u * v.sin()).atan2(self.u_max * v.cos()).min(FRAC_PI_2);
        (self.u_max / u) * self.bilinear(self.u_max, v_scaled)
    }

    /// Bilinear interpolation inside the range (the WGSL `f_table_bilinear`).
    fn bilinear(&self, u: f32, v: f32) -> f32 {
        let w = self.width;
        let h = self.height;
        let fx = u / self.u_max * (w - 1) as f32;
        let fy = v / FRAC_PI_2 * (h - 1) as f32;
        let i0 = (fx.floor() as u32).min(w - 2);
        let j0 = (fy.floor() as u32).min(h - 2);
        let tx = (fx - i0 as f32).clamp(0.0, 1.0);
        let ty = (fy - j0 as f32).clamp(0.0, 1.0);
        let at = |i: u32, j: u32| self.texels[(j * w + i) as usize];
        let f0 = at(i0, j0) + tx * (at(i0 + 1, j0) - at(i0, j0));
        let f1 = at(i0, j0 + 1) + tx * (at(i0 + 1, j0 + 1) - at(i0, j0 + 1));
        f0 + ty * (f1 - f0)
    }

    /// The texels, row-major: `texels()[j·width + i]` = F(u_i, v_j) (see the type's docs).
    pub fn texels(&self) -> &[f32] {
        &self.texels
    }

    /// Number of u samples.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Number of v samples.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The largest tabulated u.
    pub fn u_max(&self) -> f32 {
        self.u_max
    }

    /// Measures the lookup's error against [`sun_f`] on a grid `oversample` times finer than the
    /// table (offset so that no sample falls on a texel centre), over u ∈ [0, u_limit] and
    /// v ∈ [0, π/2]. u_limit may exceed u_max, to measure the 1/u rule too.
    pub fn interpolation_error(&self, oversample: u32, u_limit: f32) -> FTableError {
        let nu = ((self.width - 1) * oversample.max(1)) as usize;
        let nv = ((self.height - 1) * oversample.max(1)) as usize;
        let mut worst = FTableError {
            max_abs: 0.0,
            max_rel: 0.0,
            at: (0.0, 0.0),
        };
        for jv in 0..=nv {
            let v = std::f64::consts::FRAC_PI_2 * (jv as f64 + 0.37).min(nv as f64) / nv as f64;
            for iu in 0..=nu {
                let u = f64::from(u_limit) * (iu as f64 + 0.37).min(nu as f64) / nu as f64;
                let (uf, vf) = (u as f32, v as f32);
                let exact = sun_f(
                    f64::from(uf),
                    f64::from(vf).min(std::f64::consts::FRAC_PI_2),
                );
                let got = f64::from(self.lookup(uf, vf));
                let abs = (got - exact).abs();
                worst.max_abs = worst.max_abs.max(abs);
                if exact >= 1e-30 && abs / exact > worst.max_rel {
                    worst.max_rel = abs / exact;
                    worst.at = (u, v);
                }
            }
        }
        worst
    }
}
