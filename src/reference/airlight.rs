//! The physical single-scattering integral, integrated directly.

use crate::quad::integrate_breaks;
use std::f64::consts::PI;

/// L = ∫₀^{D_vp} β/(4π)·e^(−β·d(x))/d(x)²·e^(−β·x) dx with d(x) = √(x² − 2x·D·cos γ + D²), by
/// globally adaptive Gauss–Kronrod quadrature in x (relative tolerance 1e-12), with breakpoints
/// graded around the foot of the perpendicular from the light (where the integrand peaks with
/// width D·sin γ) and along the extinction length 1/β.
///
/// Same arguments and meaning as [`crate::airlight::airlight`], but `d_vp` must be finite and
/// nothing is special-cased: this is the definition, evaluated slowly. At γ = 0 with the light on
/// the ray the integral diverges and the result is meaningless.
pub fn airlight_physical(beta: f64, d_sv: f64, d_vp: f64, gamma: f64) -> f64 {
    if beta == 0.0 || d_vp == 0.0 {
        return 0.0;
    }
    let (s, c) = gamma.sin_cos();
    let h = d_sv * s;
    let foot = d_sv * c;
    let f = |x: f64| {
        let dist = (x - foot).hypot(h);
        beta / (4.0 * PI) * (-beta * (x + dist)).exp() / (dist * dist)
    };
    let mut pts = vec![0.0, d_vp];
    for k in -2..=16 {
        let w = h.max(1e-300) * 10f64.powi(k);
        for x in [foot - w, foot + w] {
            if x > 0.0 && x < d_vp {
                pts.push(x);
            }
        }
        let e = 10f64.powi(k - 3) / beta;
        if e < d_vp {
            pts.push(e);
        }
    }
    if foot > 0.0 && foot < d_vp {
        pts.push(foot);
    }
    pts.sort_by(f64::total_cmp);
    pts.dedup();
    integrate_breaks(f, &pts, 1e-12, 0.0, 20_000).value
}
