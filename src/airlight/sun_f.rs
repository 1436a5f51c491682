//! Sun et al. 2005, Eq. 10: F(u, v) = ∫₀^v exp(−u·tan ξ) dξ, evaluated to f64 precision.

use crate::quad::integrate_breaks;
use std::f64::consts::FRAC_PI_2;

/// Past this u the convergent 1/u² expansion ([`sun_f_large_u`]) is used instead of quadrature.
pub(crate) const U_SERIES: f64 = 200.0;

/// Where exp(−t) is dropped: the neglected tail is below e^(−50) ≈ 2e-22 of F.
const T_CUT: f64 = 50.0;

/// Sun et al. 2005: F(u, v) = ∫₀^v exp(−u·tan ξ) dξ, for u ≥ 0 and 0 ≤ v ≤ π/2.
///
/// Relative error below 1e-13 over the whole domain (the tests demand 1e-10 against independent
/// tanh-sinh quadrature, closed forms and series), including u up to 1e6 and beyond and v right
/// up to π/2.
///
/// * u = 0 gives v exactly; u = +∞ gives 0; v = 0 gives 0.
/// * v above π/2 is treated as π/2 (the integrand is 0 past it for u > 0; `FRAC_PI_2` itself is
///   just below π/2).
/// * u < 0, v < 0 or NaN are outside the domain and give NaN.
///
/// # Method
/// For u < 200: globally adaptive Gauss–Kronrod in ξ, with the upper limit cut where
/// u·tan ξ = 50 (nothing of the integrand is left past it) and a breakpoint where u·tan ξ = 1, so
/// the boundary layer of width 1/u at ξ = 0 is resolved from the start. For u ≥ 200 the change
/// of variables t = u·tan ξ gives F = (1/u)∫₀^{u·tan v} e^(−t)/(1 + t²/u²) dt, and expanding
/// 1/(1 + t²/u²) (convergent, since t ≤ 50 < u) gives the series
/// F = (1/u) Σₖ (−1)ᵏ γ(2k+1, S)/u²ᵏ with S = min(u·tan v, 50), γ the lower incomplete gamma
/// function. Its terms fall like (2k)!/u²ᵏ, so it is both faster and more exact there.
pub fn sun_f(u: f64, v: f64) -> f64 {
    if u.is_nan() || v.is_nan() || u < 0.0 || v < 0.0 {
        return f64::NAN;
    }
    let v = v.min(FRAC_PI_2);
    if v == 0.0 || u == f64::INFINITY {
        return 0.0;
    }
    if u == 0.0 {
        return v;
    }
    if u >= U_SERIES {
        return sun_f_large_u(u, v);
    }
    sun_f_quadrature(u, v)
}

/// The quadrature branch of [`sun_f`], valid for every u > 0 (used alone below [`U_SERIES`]).
pub(crate) fn sun_f_quadrature(u: f64, v: f64) -> f64 {
    // Past tan ξ = 50/u the integrand is below e^(−50).
    let xi_cut = (T_CUT / u).atan().min(v);
    let xi_layer = (1.0 / u).atan();
    let mut points = vec![0.0];
    if xi_layer < xi_cut {
        points.push(xi_layer);
    }
    points.push(xi_cut);
    integrate_breaks(|xi| (-u * xi.tan()).exp(), &points, 1e-14, 0.0, 4000).value
}

/// The large-u branch of [`sun_f`]: F = (1/u) Σₖ (−1)ᵏ γ(2k+1, S)/u²ᵏ, S = min(u·tan v, 50).
///
/// Valid (converging geometrically) for u > 50; accurate to f64 rounding for u ≥ 200.
pub(crate) fn sun_f_large_u(u: f64, v: f64) -> f64 {
    let s = (u * v.tan()).min(T_CUT);
    let inv_u2 = 1.0 / (u * u);
    let mut sum = 0.0;
    let mut scale = 1.0; // 1/u^(2k)
    for k in 0..40u32 {
        let term = lower_gamma_int(2 * k + 1, s) * scale;
        sum += if k % 2 == 0 { term } else { -term };
        if term <= 1e-18 * sum.abs() {
            break;
        }
        scale *= inv_u2;
    }
    sum / u
}

/// γ(n, x) = ∫₀ˣ tⁿ⁻¹ e^(−t) dt for integer n ≥ 1 and 0 ≤ x ≤ 50, by the all-positive series
/// γ(n, x) = xⁿ e^(−x) Σₘ xᵐ / (n(n+1)…(n+m)).
fn lower_gamma_int(n: u32, x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    let a = f64::from(n);
    let mut term = 1.0 / a;
    let mut sum = term;
    for m in 1..1000 {
        term *= x / (a + f64::from(m));
        sum += term;
        if term < 1e-18 * sum {
            break;
        }
    }
    // xⁿ e^(−x) computed in the log domain: xⁿ alone overflows for large n.
    (a * x.ln() - x).exp() * sum
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_gamma_matches_closed_forms() {
        for &x in &[1e-8f64, 0.3, 1.0, 7.5, 50.0] {
            // γ(1, x) = 1 − e^(−x); γ(3, x) = 2 − e^(−x)(x² + 2x + 2).
            let g1 = -(-x).exp_m1();
            assert!((lower_gamma_int(1, x) / g1 - 1.0).abs() < 1e-14);
            if x > 1.0 {
                let g3 = 2.0 - (-x).exp() * (x * x + 2.0 * x + 2.0);
                assert!((lower_gamma_int(3, x) / g3 - 1.0).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn series_and_quadrature_agree_where_both_hold() {
        for &u in &[60.0, 200.0, 900.0, 5e3, 1e5] {
            for &v in &[1e-6, 1e-3, 0.01, 0.3, 1.0, 1.5, FRAC_PI_2] {
                let a = sun_f_large_u(u, v);
                let b = sun_f_quadrature(u, v);
                assert!((a / b - 1.0).abs() < 2e-14, "u={u} v={v}: {a} vs {b}");
            }
        }
    }
}
