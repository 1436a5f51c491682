//! Accuracy of the CPU airlight helpers against independent references:
//! `sun_f` against tanh-sinh quadrature, series and closed forms; `airlight` against direct
//! quadrature of the physical single-scattering integral; `FTable` against `sun_f`; and the f32
//! twin of the shader against `airlight`.

use crepuscular_dev::airlight_cases::{self, cases, f32_grid};

use crepuscular::airlight::{FTable, airlight, airlight_f32, naive, sun_f};
use crepuscular_dev::reference_quad::{adaptive_gl, tanh_sinh};
use std::f64::consts::{FRAC_PI_2, PI};

/// F(u, v) by tanh-sinh: in ξ for u < 1, in t = u·tan ξ otherwise (a different variable and a
/// different rule from the crate's Gauss–Kronrod and series).
fn f_reference(u: f64, v: f64) -> f64 {
    if u == 0.0 {
        return v;
    }
    if u < 1.0 {
        return tanh_sinh(&|xi, _, _| (-u * xi.tan()).exp(), 0.0, v, 1e-15);
    }
    // ∫₀^{u tan v} e^(−t)/(1 + t²/u²) dt / u, cut at t = 60 (the rest is below e^(−60)), and
    // split at t = 1, 8 so each piece is smooth on its own scale.
    let top = (u * v.tan()).min(60.0);
    let g = |t: f64, _: f64, _: f64| (-t).exp() / (1.0 + (t / u) * (t / u));
    let mut sum = 0.0;
    let mut lo = 0.0;
    for hi in [1.0, 8.0, top] {
        let hi = f64::min(hi, top);
        if hi > lo {
            sum += tanh_sinh(&g, lo, hi, 1e-15);
            lo = hi;
        }
    }
    sum / u
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / b.abs() }
}

#[test]
fn sun_f_matches_independent_quadrature_everywhere() {
    let us = [
        0.0, 1e-8, 1e-4, 0.01, 0.1, 0.5, 0.999, 1.0, 2.0, 5.0, 10.0, 31.9, 64.0, 150.0, 199.9,
        200.0, 500.0, 1e3, 1e4, 1e5, 1e6,
    ];
    let vs = [
        0.0,
        1e-9,
        1e-5,
        1e-3,
        0.05,
        0.3,
        FRAC_PI_2 / 4.0,
        1.0,
        1.3,
        1.5,
        1.57,
        FRAC_PI_2 - 1e-6,
        FRAC_PI_2,
    ];
    let mut worst = (0.0f64, 0.0, 0.0);
    for &u in &us {
        for &v in &vs {
            let got = sun_f(u, v);
            let want = f_reference(u, v);
            assert!(got.is_finite() && got >= 0.0, "F({u}, {v}) = {got}");
            let e = rel(got, want);
            if e > worst.0 {
                worst = (e, u, v);
            }
            assert!(
                e <= 1e-10,
                "F({u}, {v}) = {got:e}, reference {want:e}, rel {e:e}"
            );
        }
    }
    println!(
        "sun_f: worst relative error {:e} at u={} v={}",
        worst.0, worst.1, worst.2
    );
}

#[test]
fn sun_f_closed_forms_and_limits() {
    // F(0, v) = v exactly.
    for &v in &[0.0, 1e-7, 0.4, FRAC_PI_2] {
        assert_eq!(sun_f(0.0, v), v);
    }
    // F(u, π/2) = f(u) = Ci(u)·sin u − (Si(u) − π/2)·cos u (A&S 5.2.12), by power series, u ≤ 2.
    for &u in &[1e-6, 0.01, 0.3, 1.0, 2.0] {
        let (mut si, mut ci) = (0.0, 0.577_215_664_901_532_9 + f64::ln(u));
        let mut term = u; // (−1)^k u^(2k+1)/(2k+1)!
        for k in 0..40 {
            let k = k as f64;
            si += term / (2.0 * k + 1.0);
            let next = -term * u / (2.0 * k + 2.0); // (−1)^(k+1) u^(2k+2)/(2k+2)!
            ci += next / (2.0 * k + 2.0);
            term = next * u / (2.0 * k + 3.0);
        }
        let f = ci * u.sin() - (si - FRAC_PI_2) * u.cos();
        let e = rel(sun_f(u, FRAC_PI_2), f);
        assert!(
            e < 1e-12,
            "F({u}, π/2): {} vs auxiliary f = {f}, rel {e:e}",
            sun_f(u, FRAC_PI_2)
        );
    }
    // Large u: F(u, π/2) = 1/u − 2/u³ + 24/u⁵ − … (the asymptotic series of f).
    for &u in &[1e3f64, 1e5, 1e6, 1e9] {
        let asym = 1.0 / u - 2.0 / u.powi(3) + 24.0 / u.powi(5) - 720.0 / u.powi(7);
        assert!(rel(sun_f(u, FRAC_PI_2), asym) < 1e-14, "u = {u}");
    }
    // Limits and the documented domain rules.
    assert_eq!(sun_f(f64::INFINITY, 1.0), 0.0);
    assert_eq!(sun_f(3.0, 0.0), 0.0);
    assert_eq!(sun_f(3.0, 2.0), sun_f(3.0, FRAC_PI_2));
    assert!(
        sun_f(-1.0, 1.0).is_nan() && sun_f(1.0, -0.1).is_nan() && sun_f(f64::NAN, 1.0).is_nan()
    );
    // F decreases in u and increases in v.
    let mut prev = f64::INFINITY;
    for k in 0..60 {
        let u = 1e-6 * 1.5f64.powi(k);
        let f = sun_f(u, 1.2);
        assert!(f < prev, "F must decrease in u");
        prev = f;
    }
}

/// The physical single-scattering integral, by direct adaptive quadrature in x.
fn airlight_reference(beta: f64, d: f64, d_vp: f64, gamma: f64) -> f64 {
    let (s, c) = gamma.sin_cos();
    let h = d * s;
    let foot = d * c;
    let f = |x: f64| {
        let dist = (x - foot).hypot(h);
        beta / (4.0 * PI) * (-beta * (x + dist)).exp() / (dist * dist)
    };
    // Breakpoints: the foot of the perpendicular from the light, graded by h around it, and
    // graded by the extinction length from the viewer.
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
    adaptive_gl(&f, &pts, 1e-12)
}

#[test]
fn airlight_matches_the_physical_integral_everywhere() {
    let mut worst = (0.0f64, "");
    let mut smallest = f64::INFINITY;
    for (what, beta, d, d_vp, g) in cases() {
        let got = airlight(beta, d, d_vp, g);
        let want = airlight_reference(beta, d, d_vp, g);
        assert!(
            got.is_finite() && got > 0.0,
            "{what}: airlight({beta}, {d}, {d_vp}, {g}) = {got}"
        );
        let e = rel(got, want);
        assert!(
            e <= 1e-8,
            "{what}: airlight({beta}, {d}, {d_vp}, {g}) = {got:e}, reference {want:e}, rel {e:e}"
        );
        if e > worst.0 {
            worst = (e, what);
        }
        smallest = smallest.min(got);
    }
    println!(
        "airlight: worst relative error {:e} ({}); smallest value {smallest:e}",
        worst.0, worst.1
    );
    assert!(smallest < 1e-90, "the sweep must reach values below 1e-90");
}

#[test]
fn airlight_limits() {
    let (beta, d) = (0.1f64, 2.0f64);
    // γ = 0 with the light beyond the ray: the closed form, and continuity from γ > 0.
    let exact = beta * (-beta * d).exp() / (4.0 * PI) * 1.0 / (d * (d - 1.0));
    assert!(rel(airlight(beta, d, 1.0, 0.0), exact) < 1e-14);
    assert!(rel(airlight(beta, d, 1.0, 1e-7), exact) < 1e-10);
    // γ → 0 with the light on the ray: L·γ → β·e^(−βD)/(4D); exactly 0 gives +∞.
    let lim = beta * (-beta * d).exp() / (4.0 * d);
    assert!(rel(airlight(beta, d, 1e9, 1e-8) * 1e-8, lim) < 1e-6);
    assert_eq!(airlight(beta, d, 5.0, 0.0), f64::INFINITY);
    assert_eq!(airlight(beta, d, d, 0.0), f64::INFINITY);
    // γ = π: finite, and equal to the direct form β/(2π)·e^(−βD)∫ e^(−βp)/(2D + p)² dp.
    let direct = adaptive_gl(
        &|p: f64| beta / (2.0 * PI) * (-beta * (d + p)).exp() / ((2.0 * d + p) * (2.0 * d + p)),
        &[0.0, 1.0, 10.0],
        1e-13,
    );
    assert!(rel(airlight(beta, d, 5.0, PI), direct) < 1e-9);
    // Infinite rays: the limit of long ones.
    assert!(
        rel(
            airlight(beta, d, f64::INFINITY, 1.0),
            airlight(beta, d, 1e6, 1.0)
        ) < 1e-12
    );
    assert!(airlight(1e-12, d, f64::INFINITY, 1.0).is_finite());
    // Zeros, the viewer at the light, and the domain rules.
    assert_eq!(airlight(0.0, d, 5.0, 1.0), 0.0);
    assert_eq!(airlight(beta, d, 0.0, 1.0), 0.0);
    assert_eq!(airlight(f64::INFINITY, d, 5.0, 1.0), 0.0);
    assert_eq!(airlight(beta, 0.0, 5.0, 1.0), f64::INFINITY);
    assert_eq!(airlight(beta, 1e300, 5.0, 1.0), 0.0);
    assert_eq!(
        airlight(1e3, 1.0, 5.0, 2.0),
        0.0,
        "e^(−1000) underflows to 0"
    );
    for bad in [
        airlight(-0.1, d, 5.0, 1.0),
        airlight(beta, -1.0, 5.0, 1.0),
        airlight(beta, d, -5.0, 1.0),
        airlight(beta, d, 5.0, 3.2),
        airlight(f64::NAN, d, 5.0, 1.0),
    ] {
        assert!(bad.is_nan());
    }
}

#[test]
fn the_published_closed_form_fails_where_the_stable_form_holds() {
    // T_sv = 20, γ = 2.6: the research notes' case where the closed form is wrong by 1e12.
    let (beta, d, d_vp, g) = (1.0, 20.0, 30.0, 2.6);
    let truth = airlight_reference(beta, d, d_vp, g);
    assert!(rel(airlight(beta, d, d_vp, g), truth) < 1e-9);
    let n64 = naive::airlight_closed_form_f64(beta, d, d_vp, g);
    let n32 = f64::from(naive::airlight_closed_form_f32(
        beta as f32,
        d as f32,
        d_vp as f32,
        g as f32,
    ));
    // NaN counts as failing, hence `is_none_or` over the comparison.
    let fails = |x: f64, tol: f64| {
        (x - truth)
            .abs()
            .partial_cmp(&(tol * truth))
            .is_none_or(|o| o.is_gt())
    };
    assert!(fails(n64, 1e-3), "naive f64 {n64:e} vs {truth:e}");
    assert!(fails(n32, 1e-1), "naive f32 {n32:e} vs {truth:e}");
}

#[test]
fn ftable_texels_are_sun_f() {
    let t = FTable::new(64, 48, 20.0).unwrap();
    assert_eq!(t.texels().len(), 64 * 48);
    for j in 0..48 {
        for i in 0..64 {
            let exact = sun_f(FTable::u_of_column(i, 64, 20.0), FTable::v_of_row(j, 48));
            assert_eq!(t.texels()[j * 64 + i], exact as f32, "texel ({i}, {j})");
        }
    }
    // The ends of the ranges sit on texel centres: lookups there return texels exactly.
    assert_eq!(t.lookup(0.0, 0.7), sun_f(0.0, f64::from(0.7f32)) as f32);
    assert_eq!(
        t.lookup(20.0, std::f32::consts::FRAC_PI_2),
        t.texels()[47 * 64 + 63]
    );
}

#[test]
fn ftable_default_error_bound_holds() {
    let t = FTable::with_defaults();
    let inside = t.interpolation_error(2, t.u_max());
    println!("default FTable inside the range: {inside:?}");
    // The bound stated in docs/airlight.md.
    assert!(inside.max_abs <= 1.2e-2, "{inside:?}");
    // The 1/u rule: relative error ≤ 2/u_max² past the range, up to u = 1e6.
    let bound = 2.0 / f64::from(t.u_max()).powi(2);
    for &u in &[33.0f32, 50.0, 100.0, 1e3, 1e4, 1e6] {
        for k in 0..=64 {
            let v = std::f32::consts::FRAC_PI_2 * k as f32 / 64.0;
            let exact = sun_f(f64::from(u), f64::from(v).min(FRAC_PI_2));
            let got = f64::from(t.lookup(u, v));
            if exact > 0.0 {
                // Plus the in-range interpolation error carried along by the rule.
                assert!(
                    rel(got, exact) <= bound + 4.0 * inside.max_rel.min(1e-2),
                    "u={u} v={v}"
                );
            }
        }
    }
    // The rule is not a clamp: a clamp would overestimate F by u/u_max.
    let clamp = f64::from(t.lookup(t.u_max(), 1.0));
    assert!(clamp > 5.0 * f64::from(t.lookup(10.0 * t.u_max(), 1.0)));
}

#[test]
fn ftable_rejects_bad_parameters() {
    assert!(FTable::new(1, 64, 10.0).is_err());
    assert!(FTable::new(64, 0, 10.0).is_err());
    assert!(FTable::new(64, 64, 0.0).is_err());
    assert!(FTable::new(64, 64, f32::NAN).is_err());
    assert!(FTable::new(64, 64, f32::INFINITY).is_err());
    assert!(FTable::new(9000, 64, 10.0).is_err());
    let t = FTable::new(8, 8, 10.0).unwrap();
    assert!(t.lookup(f32::NAN, 1.0).is_nan());
    assert!(t.lookup(-1.0, 1.0).is_finite() && t.lookup(1.0, 9.0).is_finite());
}

#[test]
fn f32_twin_is_within_2e3_of_the_f64_airlight() {
    let mut worst = (0.0f64, 0usize);
    let grid = f32_grid();
    for (i, &(b, d, dv, c, s, want)) in grid.iter().enumerate() {
        let got = airlight_f32(b, d, dv, c, s);
        assert!(got.is_finite() && got >= 0.0);
        if airlight_cases::f32_comparable(b, d, dv, c, s, want) {
            let e = rel(f64::from(got), want);
            if e > worst.0 {
                worst = (e, i);
            }
        }
    }
    let w = grid[worst.1];
    println!("f32 twin: worst relative error {:e} at {:?}", worst.0, w);
    assert!(worst.0 <= 2e-3);
}

#[test]
fn f32_twin_is_finite_on_hostile_input() {
    for [b, d, dv, c, s] in airlight_cases::hostile_f32_inputs() {
        let got = airlight_f32(b, d, dv, c, s);
        assert!(
            got.is_finite() && got >= 0.0,
            "airlight_f32({b}, {d}, {dv}, {c}, {s}) = {got}"
        );
    }
    // γ = 0 exactly on the ray: the documented clamp, ≈ β·e^(−βD)/(4·D·1e-5).
    let clamp = f64::from(airlight_f32(0.1, 2.0, 5.0, 1.0, 0.0));
    let expect = airlight(
        0.1,
        2.0,
        5.0,
        f64::from(crepuscular::airlight::AIRLIGHT_F32_MIN_SIN).asin(),
    );
    assert!(rel(clamp, expect) < 2e-3, "{clamp} vs {expect}");
}
