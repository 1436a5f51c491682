//! Independent quadrature for the accuracy tests: Gauss–Legendre pairs built at run time by
//! Newton iteration (so they share no constants with the crate's Gauss–Kronrod), and tanh-sinh.

/// Gauss–Legendre nodes and weights on [−1, 1], by Newton iteration on Pₙ.
pub fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 0.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Globally adaptive quadrature with a (GL-12, GL-24) pair over the given breakpoints.
pub fn adaptive_gl(f: &dyn Fn(f64) -> f64, points: &[f64], rel_tol: f64) -> f64 {
    let lo = gauss_legendre(12);
    let hi = gauss_legendre(24);
    let rule = |rule: &[(f64, f64)], a: f64, b: f64| {
        let (c, r) = (0.5 * (a + b), 0.5 * (b - a));
        r * rule.iter().map(|&(x, w)| w * f(c + r * x)).sum::<f64>()
    };
    let eval = |a: f64, b: f64| {
        let v = rule(&hi, a, b);
        (a, b, v, (v - rule(&lo, a, b)).abs())
    };
    let mut parts: Vec<(f64, f64, f64, f64)> = points
        .windows(2)
        .filter(|w| w[1] > w[0])
        .map(|w| eval(w[0], w[1]))
        .collect();
    for _ in 0..20_000 {
        let total: f64 = parts.iter().map(|p| p.2).sum();
        let err: f64 = parts.iter().map(|p| p.3).sum();
        if err <= rel_tol * total.abs() {
            break;
        }
        let worst = (0..parts.len())
            .max_by(|&i, &j| parts[i].3.total_cmp(&parts[j].3))
            .unwrap();
        let (a, b, _, _) = parts.swap_remove(worst);
        let m = 0.5 * (a + b);
        parts.push(eval(a, m));
        parts.push(eval(m, b));
    }
    parts.iter().map(|p| p.2).sum()
}

/// Tanh-sinh quadrature of f on [a, b], refined until two levels agree to `rel_tol`.
/// `f` receives (x, distance to a, distance to b) so that endpoint behaviour is resolved.
pub fn tanh_sinh(f: &dyn Fn(f64, f64, f64) -> f64, a: f64, b: f64, rel_tol: f64) -> f64 {
    let half = 0.5 * (b - a);
    let term = |t: f64| {
        let u = std::f64::consts::FRAC_PI_2 * t.sinh();
        let w = std::f64::consts::FRAC_PI_2 * t.cosh() / (u.cosh() * u.cosh());
        // 1 + x and 1 − x without cancellation.
        let e = (2.0 * u).exp();
        let one_plus = 2.0 * e / (1.0 + e);
        let one_minus = 2.0 / (1.0 + e);
        let (da, db) = (half * one_plus, half * one_minus);
        if !(da > 0.0 && db > 0.0 && w.is_finite()) {
            return 0.0;
        }
        w * f(a + da, da, db)
    };
    let t_max = 6.5;
    let mut h = 0.5;
    let mut sum = term(0.0);
    let mut k = 1;
    while k as f64 * h <= t_max {
        sum += term(k as f64 * h) + term(-(k as f64) * h);
        k += 1;
    }
    let mut prev = sum * h * half;
    for _ in 0..12 {
        h *= 0.5;
        let mut k = 1;
        while k as f64 * h <= t_max {
            sum += term(k as f64 * h) + term(-(k as f64) * h);
            k += 2;
        }
        let est = sum * h * half;
        if (est - prev).abs() <= rel_tol * est.abs() {
            return est;
        }
        prev = est;
    }
    prev
}
