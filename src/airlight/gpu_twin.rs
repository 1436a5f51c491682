//! The CPU twin of `airlight()` in `shaders/airlight.wgsl`: the stable airlight form of
//! [`super::airlight`], in f32, with a fixed composite Gauss–Legendre rule instead of adaptive
//! quadrature. Keep the two line for line; `tests/airlight_gpu.rs` compares them.

/// Gauss–Legendre nodes on [−1, 1], positive half (8-point rule).
pub(crate) const GL_X: [f32; 4] = [0.183_434_64, 0.525_532_4, 0.796_666_5, 0.960_289_85];
/// Gauss–Legendre weights matching [`GL_X`].
pub(crate) const GL_W: [f32; 4] = [0.362_683_78, 0.313_706_65, 0.222_381_03, 0.101_228_54];

/// Panel edges on [0, 1] of the composite rule over [0, Δ]: graded geometrically towards both
/// ends, where the integrand has its boundary layers (thick media at the start, the far end of
/// long rays in thin media at the end).
pub(crate) const PANELS: [f32; 11] = [
    0.0,
    1.0 / 256.0,
    1.0 / 64.0,
    1.0 / 16.0,
    0.25,
    0.5,
    0.75,
    15.0 / 16.0,
    63.0 / 64.0,
    255.0 / 256.0,
    1.0,
];

/// The smallest sin γ the f32 form uses. Below it (γ < 1e-5 rad, or within 1e-5 of π) sin γ is
/// clamped: with the light beyond the end of the ray, and near γ = π, the airlight varies only by
/// O(γ²) there, so nothing changes; with the light on the ray at γ → 0, where the exact value
/// grows like 1/γ, this is the documented finite clamp (≈ β·e^(−β·D)/(4·D·1e-5)).
pub const AIRLIGHT_F32_MIN_SIN: f32 = 1e-5;

/// Where the excess optical path β·p is cut in f32: e^(−30) ≈ 1e-13.
const BETA_P_CUT: f32 = 30.0;
/// Ray lengths are capped at this many light distances (the 1/p² tail past it is below 1e-15).
const X_CAP: f32 = 1e15;
/// The light distance is at least this (so the viewer at the light gives a finite clamp).
const D_MIN: f32 = 1e-20;
/// The largest log-radiance returned: e^80 ≈ 5.5e34, so the result is never +∞.
const LOG_MAX: f32 = 80.0;

/// The stable single-scattering airlight of [`super::airlight`] in f32, as the GPU computes it.
///
/// The angle γ is passed as its cosine and sine (as a shader has them, from a dot and a cross
/// product), which keeps γ near 0 and near π resolvable in f32. They need not be normalised.
/// Never NaN and never ±∞: out-of-domain input (NaN, β ≤ 0, d_vp ≤ 0) gives 0, γ is clamped by
/// [`AIRLIGHT_F32_MIN_SIN`], `d_sv` is at least 1e-20, and the result is at most e^80.
/// Accuracy against the f64 [`super::airlight`]: relative error below 2e-3 wherever the true
/// value is at least 1e-30 (`tests/airlight_gpu.rs`); below that it may underflow to 0.
// The negated comparisons are deliberate: they reject NaN exactly as the WGSL does.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub fn airlight_f32(beta: f32, d_sv: f32, d_vp: f32, cos_gamma: f32, sin_gamma: f32) -> f32 {
    // `!(x > 0)` is also true for NaN.
    if !(beta > 0.0) || !(d_vp > 0.0) || !(d_sv >= 0.0) {
        return 0.0;
    }
    let r = (cos_gamma * cos_gamma + sin_gamma * sin_gamma).sqrt();
    if !(r > 0.0) || !(r < 3.0e38) || !(beta < 3.0e38) {
        return 0.0;
    }
    let s = (sin_gamma.abs() / r).max(AIRLIGHT_F32_MIN_SIN);
    let sign = if cos_gamma >= 0.0 { 1.0 } else { -1.0 };
    let c = sign * (1.0 - s * s).max(0.0).sqrt();
    // sin(γ/2), from the form without cancellation on each side of π/2.
    let sh = if c >= 0.0 {
        let ch = (0.5 * (1.0 + c)).sqrt();
        s / (2.0 * ch)
    } else {
        (0.5 * (1.0 - c)).sqrt()
    };
    let d = d_sv.max(D_MIN);
    let t = beta * d;
    let x1 = (d_vp / d).min(X_CAP);
    let h = s;
    let p0 = 2.0 * sh * sh;
    let p1 = excess_path_f32(x1, c, h, sh);
    let p_max = p1.min(BETA_P_CUT / t).min(X_CAP);
    let delta = (p_max * h).atan2(h * h + p0 * (p_max + p0));
    let psi_end = h.atan2(p_max + p0);
    let k = 2.0 * t * sh;
    let mut j = 0.0f32;
    for p in 0..PANELS.len() - 1 {
        let lo = PANELS[p];
        let hi = PANELS[p + 1];
        let half = 0.5 * (hi - lo);
        let mid = 0.5 * (hi + lo);
        let mut sum = 0.0f32;
        for n in 0..GL_X.len() {
            for sign in [-1.0f32, 1.0] {
                let tau = mid + sign * half * GL_X[n];
                let phi = delta * tau;
                let psi = psi_end + delta * (1.0 - tau);
                sum += GL_W[n] * (-k * phi.sin() / psi.sin()).exp();
            }
        }
        j += sum * half;
    }
    j *= delta;
    let log_l = beta.ln() - (2.0 * std::f32::consts::PI).ln() - d.ln() - h.ln() - t + j.ln();
    log_l.min(LOG_MAX).exp()
}

/// [`super::excess_path`] in f32 (the WGSL `excess_path`).
fn excess_path_f32(x: f32, cos_g: f32, h: f32, s_half: f32) -> f32 {
    let dx = x - cos_g;
    let d = (dx * dx + h * h).sqrt();
    if x <= 1.0 {
        4.0 * x * s_half * s_half / (d + 1.0 - x)
    } else {
        2.0 * x * (x + d - cos_g) / (x + d + 1.0)
    }
}
