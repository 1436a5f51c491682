//! Sun et al.'s published closed form, evaluated as written: for comparison only.
//!
//! L = A0·[F(A1, v1) − F(A1, γ/2)], A0 = β·e^(−T·cos γ)/(2π·D·sin γ), A1 = T·sin γ,
//! v1 = π/4 + ½·atan((T_vp − T·cos γ)/(T·sin γ)).
//!
//! These functions exist so that `docs/airlight.md` and the tests can show, with numbers, where
//! the form breaks (γ > π/2 in thick media, γ → 0, γ → π). Use [`super::airlight`] instead.

use super::sun_f;
use std::f64::consts::{FRAC_PI_4, PI};

/// The closed form in f64, with F from the exact [`sun_f`].
pub fn airlight_closed_form_f64(beta: f64, d_sv: f64, d_vp: f64, gamma: f64) -> f64 {
    let t = beta * d_sv;
    let t_vp = beta * d_vp;
    let (s, c) = gamma.sin_cos();
    let a0 = beta * (-t * c).exp() / (2.0 * PI * d_sv * s);
    let a1 = t * s;
    let v1 = FRAC_PI_4 + 0.5 * ((t_vp - t * c) / (t * s)).atan();
    a0 * (sun_f(a1, v1) - sun_f(a1, 0.5 * gamma))
}

/// The closed form in f32 arithmetic, with F values rounded to f32 (the best any f32 table can
/// give): what a shader that follows the paper computes.
pub fn airlight_closed_form_f32(beta: f32, d_sv: f32, d_vp: f32, gamma: f32) -> f32 {
    let t = beta * d_sv;
    let t_vp = beta * d_vp;
    let (s, c) = gamma.sin_cos();
    let a0 = beta * (-t * c).exp() / (2.0 * std::f32::consts::PI * d_sv * s);
    let a1 = t * s;
    let v1 = std::f32::consts::FRAC_PI_4 + 0.5 * ((t_vp - t * c) / (t * s)).atan();
    let f = |u: f32, v: f32| sun_f(f64::from(u), f64::from(v).max(0.0)) as f32;
    a0 * (f(a1, v1) - f(a1, 0.5 * gamma))
}
