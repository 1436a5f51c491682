//! The airlight test sweep shared by the CPU and GPU tests: ordinary fog and every stiff or
//! extreme case the foundation issue names.

use crepuscular::airlight::{AIRLIGHT_F32_MIN_SIN, airlight};
use std::f64::consts::PI;

/// (β, D_sv, D_vp, γ) cases: ordinary fog, and each stiff or extreme case of the issue.
pub fn cases() -> Vec<(&'static str, f64, f64, f64, f64)> {
    let mut v = Vec::new();
    for &beta in &[0.01, 0.1, 0.5] {
        for &d in &[1.0, 5.0] {
            for &d_vp in &[0.5, 3.0, 10.0, 100.0] {
                for &g in &[0.1, 0.5, 1.0, 1.5, 2.0, 2.6, 3.0] {
                    v.push(("fog", beta, d, d_vp, g));
                }
            }
        }
    }
    for &g in &[1e-3, 1e-6, 1e-9] {
        v.push(("gamma->0, light on the ray", 0.1, 2.0, 5.0, g));
        v.push(("gamma->0, light beyond the ray", 0.1, 2.0, 1.0, g));
        v.push(("gamma->0, light just beyond", 0.3, 2.0, 1.999, g));
        v.push(("gamma->pi", 0.1, 2.0, 5.0, PI - g));
    }
    v.push(("gamma = pi", 0.1, 2.0, 5.0, PI));
    v.push(("gamma = pi, thick", 3.0, 20.0, 50.0, PI));
    for &(beta, d) in &[(10.0, 5.0), (10.0, 20.0), (10.0, 30.0), (2.0, 100.0)] {
        for &g in &[0.3, 1.0, 1.6, 2.6, 3.1] {
            for &d_vp in &[1.0, 10.0, 50.0] {
                v.push(("optically thick", beta, d, d_vp, g));
            }
        }
    }
    for &beta in &[1e-6, 1e-9, 1e-12] {
        for &g in &[0.2, 1.5, 2.9] {
            v.push(("thin", beta, 3.0, 20.0, g));
        }
    }
    for &d in &[1e-3, 1e-6] {
        for &g in &[0.3, 1.5, 3.0] {
            v.push(("viewer almost at the light", 0.1, d, 10.0, g));
        }
    }
    for &d_vp in &[1e4, 1e5, 1e7] {
        for &beta in &[1e-3, 1e-5] {
            for &g in &[0.05, 1.2, 2.8] {
                v.push(("long, empty ray", beta, 10.0, d_vp, g));
            }
        }
    }
    v
}

/// The f32 shader twin's test grid: the cases above, with γ given as f32 cos and sin.
pub fn f32_grid() -> Vec<(f32, f32, f32, f32, f32, f64)> {
    let mut out = Vec::new();
    for (_, beta, d, d_vp, g) in cases() {
        let (b, d, dv) = (beta as f32, d as f32, d_vp as f32);
        let (s, c) = (g.sin() as f32, g.cos() as f32);
        // The reference is evaluated at exactly the angle the f32 pair represents.
        let g32 = f64::from(s).atan2(f64::from(c));
        let want = airlight(f64::from(b), f64::from(d), f64::from(dv), g32);
        out.push((b, d, dv, c, s, want));
    }
    out
}

/// Whether the f32 form must match the f64 value at this grid point to 2e-3: the true value is
/// at least 1e-30, and γ is not below the documented clamp with the light on the ray (where
/// the f32 form returns the finite clamp instead of the ~1/γ value).
pub fn f32_comparable(_b: f32, d: f32, dv: f32, c: f32, s: f32, want: f64) -> bool {
    let clamped_on_ray = s < AIRLIGHT_F32_MIN_SIN && c > 0.0 && dv >= d;
    want >= 1e-30 && !clamped_on_ray
}

/// Inputs where only "finite, never NaN or Inf" is asked: exact γ = 0 on the ray, the viewer
/// at the light, NaN, zero and unnormalised directions, huge and tiny values.
pub fn hostile_f32_inputs() -> Vec<[f32; 5]> {
    let mut v = Vec::new();
    let vals = [
        0.0f32,
        1e-30,
        1e-6,
        0.5,
        1.0,
        7.0,
        1e5,
        1e30,
        f32::MAX,
        f32::INFINITY,
        f32::NAN,
        -1.0,
    ];
    for &beta in &vals {
        for &d in &vals {
            for &dv in &vals {
                for &(c, s) in &[
                    (1.0f32, 0.0f32),
                    (-1.0, 0.0),
                    (0.0, 0.0),
                    (3.0, 4.0),
                    (1e-20, 1e-20),
                    (0.6, 0.8),
                    (f32::NAN, 1.0),
                ] {
                    v.push([beta, d, dv, c, s]);
                }
            }
        }
    }
    v
}
