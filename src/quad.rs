//! Globally adaptive Gauss–Kronrod quadrature (the 7/15-point pair of QUADPACK's `qk15`),
//! used by [`sun_f`](crate::airlight::sun_f), [`airlight`](crate::airlight::airlight) and the
//! ground-truth references.
//!
//! The interval with the largest error estimate is bisected until the summed estimate falls
//! below `max(abs_tol, rel_tol·|I|)`. The integrands this crate feeds it are positive, so the
//! sum has no cancellation and a relative tolerance near 1e-14 is honest.

/// Kronrod abscissae on [-1, 1] (positive half, largest first; the last is the centre).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights, matching [`XGK`].
const WGK: [f64; 8] = [
    0.022_935_322_010_529_224,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_18,
    0.140_653_259_715_525_92,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_83,
];
/// Gauss weights of the embedded 7-point rule, for XGK[1], XGK[3], XGK[5], XGK[7].
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One 15-point Kronrod estimate on [a, b] and the |K15 − G7| difference.
fn gk15(f: &mut impl FnMut(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let r = 0.5 * (b - a);
    let fc = f(c);
    let mut k = fc * WGK[7];
    let mut g = fc * WG[3];
    for j in 0..7 {
        let dx = r * XGK[j];
        let s = f(c - dx) + f(c + dx);
        k += WGK[j] * s;
        if j % 2 == 1 {
            g += WG[j / 2] * s;
        }
    }
    (k * r, ((k - g) * r).abs())
}

/// The result of [`integrate`].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Quad {
    /// The integral.
    pub value: f64,
    /// The summed error estimate (conservative: |K15 − G7| per interval).
    #[allow(dead_code)]
    pub error: f64,
}

/// ∫ₐᵇ f over the given breakpoints (`points`, ascending, first = a, last = b), adaptively.
///
/// `max_intervals` bounds the work; the result is then the best estimate reached. The rule only
/// sees the integrand at its nodes: a feature narrower than about 1% of an interval, next to its
/// end, can be missed entirely, so callers put breakpoints at the scales of their integrands.
pub(crate) fn integrate_breaks(
    mut f: impl FnMut(f64) -> f64,
    points: &[f64],
    rel_tol: f64,
    abs_tol: f64,
    max_intervals: usize,
) -> Quad {
    // (a, b, value, error); a plain Vec searched linearly: interval counts stay in the tens.
    let mut parts: Vec<(f64, f64, f64, f64)> = Vec::with_capacity(64);
    for w in points.windows(2) {
        if w[1] > w[0] {
            let (v, e) = gk15(&mut f, w[0], w[1]);
            parts.push((w[0], w[1], v, e));
        }
    }
    loop {
        let value: f64 = parts.iter().map(|p| p.2).sum();
        let error: f64 = parts.iter().map(|p| p.3).sum();
        if error <= abs_tol.max(rel_tol * value.abs()) || parts.len() >= max_intervals {
            return Quad { value, error };
        }
        let (worst, _) =
            parts.iter().enumerate().fold(
                (0, -1.0),
                |acc, (i, p)| if p.3 > acc.1 { (i, p.3) } else { acc },
            );
        let (a, b, _, _) = parts.swap_remove(worst);
        let m = 0.5 * (a + b);
        if !(m > a && m < b) {
            // The interval cannot be split further in f64: accept it as it is.
            let (v, _) = gk15(&mut f, a, b);
            parts.push((a, b, v, 0.0));
            continue;
        }
        let (v1, e1) = gk15(&mut f, a, m);
        let (v2, e2) = gk15(&mut f, m, b);
        parts.push((a, m, v1, e1));
        parts.push((m, b, v2, e2));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rules_are_exact_for_polynomials() {
        // K15 integrates degree ≤ 22 exactly and G7 degree ≤ 13: check the constants.
        for deg in 0..=22u32 {
            let exact = if deg % 2 == 0 {
                2.0 / f64::from(deg + 1)
            } else {
                0.0
            };
            let (k, _) = gk15(&mut |x: f64| x.powi(deg as i32), -1.0, 1.0);
            assert!(
                (k - exact).abs() < 1e-14,
                "K15 degree {deg}: {k} vs {exact}"
            );
        }
        for deg in 0..=13u32 {
            // With the Kronrod error being |K−G|, G exact ⇔ difference ≈ 0.
            let (_, e) = gk15(&mut |x: f64| x.powi(deg as i32), -1.0, 1.0);
            assert!(e < 1e-14, "G7 degree {deg}: |K−G| = {e}");
        }
        let (_, e) = gk15(&mut |x: f64| x.powi(14), -1.0, 1.0);
        assert!(e > 1e-6, "G7 must not be exact at degree 14");
    }

    #[test]
    fn a_breakpoint_at_the_layer_resolves_it() {
        // A layer narrower than the first node's distance from the end is invisible to the rule
        // (every node sees 0): callers must put a breakpoint at the layer's scale, as sun_f
        // does (graded: each interval must end where the integrand is still visible from it).
        // Given that, bisection resolves it.
        let u = 1e6;
        let blind = integrate_breaks(|x| (-u * x).exp(), &[0.0, 1.0], 1e-14, 0.0, 500);
        assert_eq!(blind.value, 0.0);
        let pts = [0.0, 1.0 / u, 50.0 / u, 1.0];
        let q = integrate_breaks(|x| (-u * x).exp(), &pts, 1e-14, 0.0, 500);
        let exact = (1.0 - (-u).exp()) / u;
        assert!(
            (q.value / exact - 1.0).abs() < 1e-13,
            "{} vs {exact}",
            q.value
        );
    }
}
