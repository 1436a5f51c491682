//! The Sun et al. 2005 airlight model: single scattering from an isotropic point light in a
//! homogeneous medium, in a form that stays exact where the published closed form breaks down.
//!
//! Pure mathematics: nothing here knows about wgpu.
//!
//! # The integral
//! A viewer at v looks along a ray of length D_vp; an isotropic point light of unit intensity
//! sits at distance D_sv = D from the viewer, at angle γ from the ray. The medium scatters and
//! extinguishes with the same coefficient β, with the isotropic phase function 1/(4π). A point at
//! distance x along the ray lies at distance d(x) = √(x² − 2xD·cos γ + D²) from the light, and the
//! single-scattered radiance reaching the viewer is
//!
//! ```text
//! L = ∫₀^{D_vp} β/(4π) · e^(−β·d(x)) / d(x)² · e^(−β·x) dx.
//! ```
//!
//! Sun et al. substitute x − D·cos γ = h·tan θ with h = D·sin γ, then ξ = π/4 + θ/2, and get
//!
//! ```text
//! L = A0·[F(A1, v1) − F(A1, γ/2)],   A0 = β·e^(−T·cos γ)/(2π·D·sin γ),   A1 = T·sin γ,
//! v1 = π/4 + ½·atan((T_vp − T·cos γ)/(T·sin γ)),   T = β·D,   T_vp = β·D_vp,
//! ```
//!
//! with F(u, v) = ∫₀^v exp(−u·tan ξ) dξ ([`sun_f`], tabulated by [`FTable`]).
//!
//! # Why that form fails, and the stable one
//! For γ > π/2, e^(−T·cos γ) = e^(+T·|cos γ|) is huge while the bracket is a difference of two
//! nearly equal F values: in thick media the product is 0·∞ or garbage, even in f64 (see
//! `docs/airlight.md` for the numbers). But the integrand is bounded: x + d(x) ≥ D, so the
//! whole integrand carries the factor e^(−T). Writing p = x + d(x) − D ≥ 0 for the excess optical
//! path, a few lines of algebra (`docs/airlight.md`) give
//!
//! ```text
//! L = β·e^(−T)/(2π) ∫₀^{p1} e^(−β·p) / ((p + p0)² + h²) dp,   p0 = D·(1 − cos γ) = 2D·sin²(γ/2),
//! ```
//!
//! and with p + p0 = h·tan θ, θ = γ/2 + φ, every factor is bounded:
//!
//! ```text
//! L = β·e^(−T)/(2π·h) ∫₀^Δ exp(−2T·sin(γ/2)·sin φ / cos(γ/2 + φ)) dφ,
//! Δ = atan2(p1·h, h² + p0·(p1 + p0)).
//! ```
//!
//! The exponent is β·p ≥ 0, so the integrand lies in (0, 1]; Δ is computed without the
//! cancellation of v1 − γ/2; p1 is computed without the cancellation of x + d − D; and Δ/h stays
//! finite as γ → 0 with the light beyond the ray's end and as γ → π. [`airlight`] integrates
//! this form adaptively in f64. [`airlight_f32`] is the fixed-cost f32 version that
//! `shaders/airlight.wgsl` runs, line for line.

mod ftable;
mod gpu_twin;
pub mod naive;
mod sun_f;

pub use ftable::FTable;
pub use gpu_twin::{AIRLIGHT_F32_MIN_SIN, airlight_f32};
pub use sun_f::sun_f;

use crate::quad::integrate_breaks;
use std::f64::consts::PI;

/// Where the excess optical path β·p is cut: the neglected rest is below e^(−50) ≈ 2e-22.
const BETA_P_CUT: f64 = 50.0;

/// Single-scattered radiance along a view ray of length `d_vp`, in a homogeneous medium whose
/// scattering and extinction coefficients are both `beta`. The light is a unit-intensity isotropic
/// point light at distance `d_sv` from the viewer, `gamma` is the angle between the ray and the
/// direction to the light, and the phase function is isotropic, 1/(4π).
///
/// Relative error below 1e-10 against direct quadrature of the physical integral (the tests demand
/// 1e-8), everywhere in the domain: ordinary fog, γ → 0 and γ → π, optically thick media (values
/// down to the f64 underflow limit; below it, 0), thin media, the viewer almost at the light, and
/// very long rays (`d_vp = +∞` is allowed).
///
/// Special values, all exact limits of the integral:
/// * `beta == 0` or `d_vp == 0`: 0.
/// * `gamma == 0` with the light beyond the end of the ray (`d_vp < d_sv`): the finite closed form
///   β·e^(−β·D)/(4π)·D_vp/(D·(D − D_vp)). With the light on the ray (`d_vp >= d_sv`): +∞.
/// * `d_sv == 0` (the viewer at the light) with `beta > 0`: +∞.
/// * `beta == +∞`: 0.
///
/// Inputs outside the domain (NaN, negative `beta`, `d_sv` or `d_vp`, `gamma` outside [0, π])
/// give NaN; for every valid input the result is finite or +∞ as listed, never NaN.
pub fn airlight(beta: f64, d_sv: f64, d_vp: f64, gamma: f64) -> f64 {
    if beta.is_nan() || d_sv.is_nan() || d_vp.is_nan() || gamma.is_nan() {
        return f64::NAN;
    }
    if beta < 0.0 || d_sv < 0.0 || d_vp < 0.0 || !(0.0..=PI).contains(&gamma) {
        return f64::NAN;
    }
    if beta == 0.0 || d_vp == 0.0 || beta == f64::INFINITY {
        return 0.0;
    }
    if d_sv == 0.0 {
        return f64::INFINITY;
    }
    if d_sv == f64::INFINITY {
        return 0.0;
    }
    let big_d = d_sv;
    let t = beta * big_d;
    let (sin_g, cos_g) = gamma.sin_cos();
    if sin_g == 0.0 {
        // γ = 0 exactly: the ray runs straight at the light, and x + d = D all along it.
        return if d_vp >= big_d {
            f64::INFINITY
        } else {
            beta * (-t).exp() / (4.0 * PI) * d_vp / (big_d * (big_d - d_vp))
        };
    }
    // Lengths in units of D from here on (so nothing overflows for huge D or tiny β).
    let s_half = (0.5 * gamma).sin();
    let h = sin_g; // h/D
    let p0 = 2.0 * s_half * s_half; // p0/D = 1 − cos γ, without cancellation
    let x1 = d_vp / big_d;
    let p1 = excess_path(x1, cos_g, h, s_half);
    // Beyond β·p = 50 nothing is left; beyond p = 1e100·D the 1/p² tail is below 1e-100.
    let p_max = p1.min(BETA_P_CUT / t).min(1e100);
    // Δ: the angle at the light swept by the ray up to p_max; ψ_end: the angle at the far point
    // between the ray and the direction to the light. cos(γ/2 + φ) = sin(ψ_end + (Δ − φ)), which
    // stays exact when γ is within rounding of π and γ/2 + φ cannot be formed in f64.
    let delta = (p_max * h).atan2(h * h + p0 * (p_max + p0));
    let psi_end = h.atan2(p_max + p0);
    let k = 2.0 * t * s_half;
    let integrand = |phi: f64| {
        let c = (psi_end + (delta - phi)).sin();
        if c <= 0.0 {
            0.0
        } else {
            (-k * phi.sin() / c).exp()
        }
    };
    let j = integrate_breaks(integrand, &[0.0, 0.5 * delta, delta], 1e-13, 0.0, 4000).value;
    let scaled = (-t).exp() * j;
    if scaled == 0.0 {
        return 0.0;
    }
    scaled * (beta / (2.0 * PI * big_d * h))
}

/// The excess path p = x + d(x) − 1 in units of D, at distance x (also in units of D) along the
/// ray, where d(x) = √((x − cos γ)² + sin² γ). Both forms below add only positive terms:
/// x ≤ 1: p = 4x·sin²(γ/2)/(d + 1 − x); x > 1: p = 2x·(x + d − cos γ)/(x + d + 1).
pub(crate) fn excess_path(x: f64, cos_g: f64, h: f64, s_half: f64) -> f64 {
    if x == f64::INFINITY {
        return f64::INFINITY;
    }
    let d = (x - cos_g).hypot(h);
    if x <= 1.0 {
        4.0 * x * s_half * s_half / (d + 1.0 - x)
    } else {
        2.0 * x * (x + d - cos_g) / (x + d + 1.0)
    }
}
