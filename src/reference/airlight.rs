//! The physical single-scattering integral, integrated directly: over a whole view ray
//! ([`airlight_physical`]) or over one segment of a ray in world space
//! ([`airlight_physical_segment`], the building block of the volumetric-shadow reference).

use crate::quad::integrate_breaks;
use glam::DVec3;
use std::f64::consts::PI;

/// The bound on adaptive subintervals per integral: far more than a smooth integrand needs, so
/// that it only matters for divergent or pathological input.
pub(super) const MAX_INTERVALS: usize = 20_000;

/// L = ∫₀^{D_vp} β/(4π)·e^(−β·d(x))/d(x)²·e^(−β·x) dx with d(x) = √(x² − 2x·D·cos γ + D²), by
/// globally adaptive Gauss–Kronrod quadrature in x (relative tolerance 1e-12), with breakpoints
/// graded around the foot of the perpendicular from the light (where the integrand peaks with
/// width D·sin γ) and along the extinction length 1/β.
///
/// Same arguments and meaning as [`crate::airlight::airlight`], but `d_vp` must be finite and
/// nothing is special-cased: this is the definition, evaluated slowly. At γ = 0 with the light on
/// the ray (`d_vp >= d_sv`) the integral diverges and the result is +∞.
pub fn airlight_physical(beta: f64, d_sv: f64, d_vp: f64, gamma: f64) -> f64 {
    if beta == 0.0 || d_vp == 0.0 {
        return 0.0;
    }
    let (s, c) = gamma.sin_cos();
    physical_segment(beta, d_sv * c, d_sv * s, 0.0, d_vp, 1e-12)
}

/// The same physical integral over one segment of a ray in world space:
/// ∫ₐᵇ β/(4π)·e^(−β·d(x))/d(x)²·e^(−β·x) dx with d(x) = |origin + x·ω − light| and
/// ω = `dir` normalised (so `a`, `b` and x are distances from `origin`, and e^(−β·x) is the
/// extinction back to `origin`). The light has unit intensity.
///
/// Adaptive Gauss–Kronrod quadrature to relative tolerance `rel_tol`, with the breakpoints of
/// [`airlight_physical`]: graded around the foot of the perpendicular from the light (scale
/// h = distance from the light to the ray's line) and along the extinction length from `a`.
/// Summing it over the pieces of a partition of [0, D_vp] gives [`airlight_physical`] (up to the
/// tolerance); with `a = 0`, `b = D_vp` and `rel_tol = 1e-12` it evaluates exactly the same
/// quadrature.
///
/// Special values: 0 when `beta` is 0 or +∞ or when `b <= a` (or either is NaN); +∞ when the
/// light lies on the segment (h = 0 with the foot in [a, b]; the integral diverges there).
/// `b` must be finite; `dir` must be non-zero.
pub fn airlight_physical_segment(
    beta: f64,
    origin: DVec3,
    dir: DVec3,
    light: DVec3,
    a: f64,
    b: f64,
    rel_tol: f64,
) -> f64 {
    let (foot, h) = foot_and_height(origin, dir, light);
    physical_segment(beta, foot, h, a, b, rel_tol)
}

/// The light's place relative to the ray o + x·ω̂ (ω̂ = `dir` normalised): `(foot, h)`, the ray
/// parameter of the point closest to the light and the light's distance from the ray's line
/// (from the cross product, so there is no cancellation when h ≪ |light − o|).
pub(super) fn foot_and_height(origin: DVec3, dir: DVec3, light: DVec3) -> (f64, f64) {
    let dir = dir.normalize();
    let rel = light - origin;
    (dir.dot(rel), dir.cross(rel).length())
}

/// The integrand β/(4π)·e^(−β·(x + d))/d² with d = √((x − foot)² + h²) (a unit light).
#[inline]
pub(super) fn physical_integrand(beta: f64, foot: f64, h: f64, x: f64) -> f64 {
    let dist = (x - foot).hypot(h);
    beta / (4.0 * PI) * (-beta * (x + dist)).exp() / (dist * dist)
}

/// Whether ∫ₐᵇ of [`physical_integrand`] diverges: the peak 1/h² overflows (h = 0, the light on
/// the ray's line) and the foot lies in [a, b].
pub(super) fn diverges(beta: f64, foot: f64, h: f64, a: f64, b: f64) -> bool {
    !(beta / (4.0 * PI * h * h)).is_finite() && foot >= a && foot <= b
}

/// Appends, unsorted, the breakpoints of the quadrature of [`physical_integrand`] over [a, b]:
/// a and b themselves; decades of the width h on either side of the foot, out to 1e16·h (where
/// 1/d² varies); decades of the extinction length 1/β from `a` (the exponent β·(x + d(x)) never
/// decreases along the ray, so the integrand decays from `a` on that scale); and the foot.
/// Only points strictly inside (a, b) are added besides the ends. Requires 0 < β < ∞.
pub(super) fn push_graded_breakpoints(
    beta: f64,
    foot: f64,
    h: f64,
    a: f64,
    b: f64,
    pts: &mut Vec<f64>,
) {
    pts.push(a);
    pts.push(b);
    for k in -2..=16 {
        let w = h.max(1e-300) * 10f64.powi(k);
        for x in [foot - w, foot + w] {
            if x > a && x < b {
                pts.push(x);
            }
        }
        let e = a + 10f64.powi(k - 3) / beta;
        if e < b {
            pts.push(e);
        }
    }
    if foot > a && foot < b {
        pts.push(foot);
    }
}

/// ∫ₐᵇ β/(4π)·e^(−β·(x + d))/d² dx with d = √((x − foot)² + h²): the light at height `h` above
/// the ray's line, over the point at parameter `foot`.
fn physical_segment(beta: f64, foot: f64, h: f64, a: f64, b: f64, rel_tol: f64) -> f64 {
    if beta == 0.0 || beta == f64::INFINITY || a.is_nan() || b.is_nan() || b <= a {
        return 0.0;
    }
    if diverges(beta, foot, h, a, b) {
        return f64::INFINITY;
    }
    let mut pts = Vec::with_capacity(64);
    push_graded_breakpoints(beta, foot, h, a, b, &mut pts);
    pts.sort_by(f64::total_cmp);
    pts.dedup();
    integrate_breaks(
        |x| physical_integrand(beta, foot, h, x),
        &pts,
        rel_tol,
        0.0,
        MAX_INTERVALS,
    )
    .value
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_add_up_to_the_whole_ray() {
        let origin = DVec3::new(0.3, -1.0, 2.0);
        let dir = DVec3::new(1.0, 0.2, -0.5).normalize();
        let light = DVec3::new(4.0, 2.0, 0.0);
        let beta = 0.35;
        let (d_sv, d_vp) = ((light - origin).length(), 17.0);
        let gamma = dir.angle_between(light - origin);
        let whole = airlight_physical(beta, d_sv, d_vp, gamma);
        let same = airlight_physical_segment(beta, origin, dir, light, 0.0, d_vp, 1e-12);
        assert!((same / whole - 1.0).abs() < 1e-12, "{same} vs {whole}");
        let cuts = [0.0, 0.7, 3.1, 3.2, 9.0, d_vp];
        let sum: f64 = cuts
            .windows(2)
            .map(|w| airlight_physical_segment(beta, origin, 3.0 * dir, light, w[0], w[1], 1e-12))
            .sum();
        assert!((sum / whole - 1.0).abs() < 1e-10, "{sum} vs {whole}");
    }

    #[test]
    fn special_values() {
        let (o, d, l) = (DVec3::ZERO, DVec3::X, DVec3::new(5.0, 0.0, 0.0));
        assert_eq!(airlight_physical_segment(0.0, o, d, l, 0.0, 9.0, 1e-6), 0.0);
        assert_eq!(airlight_physical_segment(1.0, o, d, l, 3.0, 3.0, 1e-6), 0.0);
        assert_eq!(
            airlight_physical_segment(1.0, o, d, l, 1.0, 9.0, 1e-6),
            f64::INFINITY
        );
        // The light on the line but beyond the segment: finite.
        let v = airlight_physical_segment(0.1, o, d, l, 1.0, 4.0, 1e-8);
        assert!(v.is_finite() && v > 0.0);
    }
}
