//! Tests of `crepuscular::sampling`: exact low-discrepancy values, exact inversion and pdf
//! agreement of `Distribution2D` and `EnvMapSampler`, edge cases, and chi-square goodness-of-fit
//! tests of sample histograms against the pdf (Mitsuba's `ChiSquareTest` recipe: odd, unaligned
//! bins, cells expecting fewer than 5 samples pooled, Šidák-corrected significance), including
//! checks that the chi-square test rejects deliberately wrong samplers.

use std::f64::consts::{PI, TAU};

use crepuscular::Error;
use crepuscular::sampling::{
    Distribution2D, EnvMapSampler, folded_hammersley, folded_radical_inverse, hammersley,
    radical_inverse,
};
use glam::{Vec2, Vec3};

// ---------------------------------------------------------------------------------------------
// A seeded RNG (PCG32, O'Neill 2014: XSH-RR output of a 64-bit LCG).

struct Pcg32 {
    state: u64,
    inc: u64,
}

impl Pcg32 {
    fn new(seed: u64, stream: u64) -> Self {
        let mut rng = Self {
            state: 0,
            inc: (stream << 1) | 1,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(seed);
        rng.next_u32();
        rng
    }

    fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.inc);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        xorshifted.rotate_right((old >> 59) as u32)
    }

    /// Uniform in [0, 1 − 2⁻²⁴], on the 2⁻²⁴ grid.
    fn next_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    fn next_vec2(&mut self) -> Vec2 {
        Vec2::new(self.next_f32(), self.next_f32())
    }
}

// ---------------------------------------------------------------------------------------------
// Statistics: ln Γ, the regularized upper incomplete gamma function, the chi-square test.

/// ln Γ(x) for x > 0 (Lanczos, g = 7, n = 9; ~15 digits).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        // Reflection: Γ(x)Γ(1−x) = π/sin(πx).
        return (PI / (PI * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    for (i, &c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    let t = x + 7.5;
    0.5 * TAU.ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Q(a, x) = Γ(a, x)/Γ(a), the regularized upper incomplete gamma function (Numerical Recipes:
/// the series for P below x = a + 1, Lentz's continued fraction for Q above).
fn gamma_q(a: f64, x: f64) -> f64 {
    assert!(a > 0.0 && x >= 0.0);
    if x == 0.0 {
        return 1.0;
    }
    let log_prefactor = -x + a * x.ln() - ln_gamma(a);
    if x < a + 1.0 {
        let mut ap = a;
        let mut term = 1.0 / a;
        let mut sum = term;
        for _ in 0..100_000 {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * 1e-16 {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        const TINY: f64 = 1e-300;
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..100_000 {
            let an = -(i as f64) * (i as f64 - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < 1e-16 {
                break;
            }
        }
        log_prefactor.exp() * h
    }
}

/// The number of chi-square runs in this file that must pass; each uses the Šidák-corrected
/// significance 1 − (1 − 0.01)^(1/RUNS), so the whole file has a 1% false-alarm rate.
const CHI2_RUNS: u32 = 9;

fn sidak_alpha() -> f64 {
    1.0 - 0.99f64.powf(1.0 / f64::from(CHI2_RUNS))
}

#[derive(Debug)]
struct Chi2 {
    statistic: f64,
    dof: usize,
    p_value: f64,
    /// Samples that fell into cells where the pdf integrates to exactly 0.
    impossible_hits: f64,
}

impl Chi2 {
    fn passes(&self, alpha: f64) -> bool {
        self.impossible_hits == 0.0 && self.p_value > alpha
    }
}

/// Pearson's chi-square test of `observed` counts against `expected` counts (same total).
/// Cells are visited by increasing expectation and those expecting < 5 are pooled until the pool
/// expects ≥ 5, as in Mitsuba's `ChiSquareTest`. The p-value is Q(dof/2, χ²/2).
fn chi2_test(observed: &[f64], expected: &[f64]) -> Chi2 {
    assert_eq!(observed.len(), expected.len());
    let mut order: Vec<usize> = (0..expected.len()).collect();
    order.sort_by(|&a, &b| expected[a].total_cmp(&expected[b]));
    let mut statistic = 0.0;
    let mut cells = 0usize;
    let mut impossible_hits = 0.0;
    let (mut pool_observed, mut pool_expected) = (0.0, 0.0);
    for &i in &order {
        let (o, e) = (observed[i], expected[i]);
        if e == 0.0 {
            impossible_hits += o;
        } else if e < 5.0 || (pool_expected > 0.0 && pool_expected < 5.0) {
            pool_observed += o;
            pool_expected += e;
            if pool_expected >= 5.0 {
                statistic += (pool_observed - pool_expected).powi(2) / pool_expected;
                cells += 1;
                (pool_observed, pool_expected) = (0.0, 0.0);
            }
        } else {
            statistic += (o - e).powi(2) / e;
            cells += 1;
        }
    }
    if pool_expected > 0.0 {
        statistic += (pool_observed - pool_expected).powi(2) / pool_expected;
        cells += 1;
    }
    let dof = cells.saturating_sub(1).max(1);
    let p_value = gamma_q(dof as f64 / 2.0, statistic / 2.0);
    Chi2 {
        statistic,
        dof,
        p_value,
        impossible_hits,
    }
}

// ---------------------------------------------------------------------------------------------
// Binning: (φ, cos θ) on the sphere, (x, y) on the square; 31×21 bins, aligned with no texel grid
// used below (except at the domain's edges).

const BINS_PHI: usize = 31;
const BINS_COS: usize = 21;
const SAMPLES: usize = 1_000_000;

fn sphere_bin(dir: Vec3) -> usize {
    let (x, y, z) = (f64::from(dir.x), f64::from(dir.y), f64::from(dir.z));
    let len = (x * x + y * y + z * z).sqrt();
    let mut phi = y.atan2(x);
    if phi < 0.0 {
        phi += TAU;
    }
    let column = ((phi / TAU * BINS_PHI as f64) as usize).min(BINS_PHI - 1);
    let cos_theta = (z / len).clamp(-1.0, 1.0);
    let row = (((cos_theta + 1.0) / 2.0 * BINS_COS as f64) as usize).min(BINS_COS - 1);
    row * BINS_PHI + column
}

fn square_bin(p: Vec2) -> usize {
    let column = ((f64::from(p.x) * BINS_PHI as f64) as usize).min(BINS_PHI - 1);
    let row = ((f64::from(p.y) * BINS_COS as f64) as usize).min(BINS_COS - 1);
    row * BINS_PHI + column
}

/// Length of [a0, a1] ∩ [b0, b1].
fn overlap(a0: f64, a1: f64, b0: f64, b1: f64) -> f64 {
    (a1.min(b1) - a0.max(b0)).max(0.0)
}

/// overlaps[bin][cell]: the length of bin ∩ cell for `bins` equal bins and the given cell edges.
fn overlap_matrix(bins: usize, lo: f64, hi: f64, cell_edges: &[(f64, f64)]) -> Vec<Vec<f64>> {
    (0..bins)
        .map(|b| {
            let b0 = lo + (hi - lo) * b as f64 / bins as f64;
            let b1 = lo + (hi - lo) * (b + 1) as f64 / bins as f64;
            cell_edges
                .iter()
                .map(|&(c0, c1)| overlap(b0, b1, c0, c1))
                .collect()
        })
        .collect()
}

/// Expected counts per bin from a density that is constant on texels (x, y) in (φ, cos θ) or
/// (x, y) coordinates: Σ_texels density·|bin_row ∩ texel_row|·|bin_col ∩ texel_col|, exact.
fn expected_counts(
    density: &[Vec<f64>], // density[y][x]
    row_overlaps: &[Vec<f64>],
    column_overlaps: &[Vec<f64>],
) -> Vec<f64> {
    let mut expected = vec![0.0; BINS_COS * BINS_PHI];
    for (y, density_row) in density.iter().enumerate() {
        // Σ_x density·|bin_col ∩ col_x| for each bin column.
        let per_column: Vec<f64> = column_overlaps
            .iter()
            .map(|o| density_row.iter().zip(o).map(|(d, o)| d * o).sum())
            .collect();
        for (row, o) in row_overlaps.iter().enumerate() {
            if o[y] == 0.0 {
                continue;
            }
            for (column, &c) in per_column.iter().enumerate() {
                expected[row * BINS_PHI + column] += o[y] * c * SAMPLES as f64;
            }
        }
    }
    expected
}

/// The centre direction of texel (x, y) of a w×h map, in the documented convention.
fn texel_centre(x: usize, y: usize, w: usize, h: usize) -> Vec3 {
    let phi = TAU * (x as f64 + 0.5) / w as f64;
    let theta = PI * (y as f64 + 0.5) / h as f64;
    Vec3::new(
        (theta.sin() * phi.cos()) as f32,
        (theta.sin() * phi.sin()) as f32,
        theta.cos() as f32,
    )
}

/// Expected counts for `SAMPLES` directions from `sampler`, in (φ, cos θ) bins, from its `pdf`
/// at texel centres (the density is constant per texel) and dω = dφ·d(cos θ).
fn sphere_expected(sampler: &EnvMapSampler) -> Vec<f64> {
    let (w, h) = (sampler.width(), sampler.height());
    let density: Vec<Vec<f64>> = (0..h)
        .map(|y| {
            (0..w)
                .map(|x| f64::from(sampler.pdf(texel_centre(x, y, w, h))))
                .collect()
        })
        .collect();
    let rows: Vec<(f64, f64)> = (0..h)
        .map(|y| {
            let c0 = (PI * y as f64 / h as f64).cos();
            let c1 = (PI * (y + 1) as f64 / h as f64).cos();
            (c1, c0)
        })
        .collect();
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|x| (TAU * x as f64 / w as f64, TAU * (x + 1) as f64 / w as f64))
        .collect();
    expected_counts(
        &density,
        &overlap_matrix(BINS_COS, -1.0, 1.0, &rows),
        &overlap_matrix(BINS_PHI, 0.0, TAU, &columns),
    )
}

/// Expected counts for `SAMPLES` points from `dist` in (x, y) bins of [0,1]².
fn square_expected(dist: &Distribution2D) -> Vec<f64> {
    let (w, h) = (dist.width(), dist.height());
    let density: Vec<Vec<f64>> = (0..h)
        .map(|y| {
            (0..w)
                .map(|x| {
                    let centre = Vec2::new(
                        ((x as f64 + 0.5) / w as f64) as f32,
                        ((y as f64 + 0.5) / h as f64) as f32,
                    );
                    f64::from(dist.pdf(centre))
                })
                .collect()
        })
        .collect();
    let cells = |n: usize| -> Vec<(f64, f64)> {
        (0..n)
            .map(|i| (i as f64 / n as f64, (i + 1) as f64 / n as f64))
            .collect()
    };
    expected_counts(
        &density,
        &overlap_matrix(BINS_COS, 0.0, 1.0, &cells(h)),
        &overlap_matrix(BINS_PHI, 0.0, 1.0, &cells(w)),
    )
}

/// Where the random numbers come from.
#[derive(Clone, Copy, Debug)]
enum Points {
    Pcg(u64),
    FoldedHammersley,
}

impl Points {
    fn for_each(self, mut f: impl FnMut(Vec2)) {
        match self {
            Points::Pcg(seed) => {
                let mut rng = Pcg32::new(seed, 54);
                for _ in 0..SAMPLES {
                    f(rng.next_vec2());
                }
            }
            Points::FoldedHammersley => {
                for i in 0..SAMPLES as u32 {
                    f(folded_hammersley(i, SAMPLES as u32));
                }
            }
        }
    }
}

/// Histogram of `SAMPLES` directions from `sample` in (φ, cos θ) bins.
fn sphere_histogram(points: Points, mut sample: impl FnMut(Vec2) -> Vec3) -> Vec<f64> {
    let mut observed = vec![0.0; BINS_COS * BINS_PHI];
    points.for_each(|u| observed[sphere_bin(sample(u))] += 1.0);
    observed
}

fn assert_chi2_passes(label: &str, observed: &[f64], expected: &[f64]) {
    let total: f64 = expected.iter().sum();
    assert!(
        (total - SAMPLES as f64).abs() < 1e-3 * SAMPLES as f64,
        "{label}: expected counts sum to {total}"
    );
    let result = chi2_test(observed, expected);
    let alpha = sidak_alpha();
    println!("{label}: {result:?}");
    assert!(
        result.passes(alpha),
        "{label}: chi-square rejects at α = {alpha:.2e}: {result:?}"
    );
}

fn assert_envmap_chi2(label: &str, sampler: &EnvMapSampler, points: Points) {
    let observed = sphere_histogram(points, |u| sampler.sample(u).0);
    assert_chi2_passes(label, &observed, &sphere_expected(sampler));
}

// ---------------------------------------------------------------------------------------------
// Procedural HDR maps, `rgb` row-major, row 0 at the top (θ near 0, +z).

fn map_from(w: usize, h: usize, mut texel: impl FnMut(usize, usize) -> [f32; 3]) -> Vec<f32> {
    let mut rgb = Vec::with_capacity(3 * w * h);
    for y in 0..h {
        for x in 0..w {
            rgb.extend_from_slice(&texel(x, y));
        }
    }
    rgb
}

/// A sky: blue gradient brightening towards the horizon, dim ground below it, and a sun of
/// angular radius ~2° and luminance ~10⁴ at θ = 0.9, φ = 1.3.
fn sky_map(w: usize, h: usize) -> Vec<f32> {
    let sun = Vec3::new(
        0.9f32.sin() * 1.3f32.cos(),
        0.9f32.sin() * 1.3f32.sin(),
        0.9f32.cos(),
    );
    map_from(w, h, |x, y| {
        let d = texel_centre(x, y, w, h);
        if d.dot(sun) > (2.0f32.to_radians()).cos() {
            return [2.0e4, 1.0e4, 5.0e3];
        }
        if d.z > 0.0 {
            let horizon = 1.0 - d.z;
            [
                0.2 + 0.8 * horizon,
                0.4 + 0.7 * horizon,
                1.0 + 0.3 * horizon,
            ]
        } else {
            [0.05, 0.04, 0.03]
        }
    })
}

/// Random values with whole rows and some columns of zeros, the pole rows zero, and a black
/// band θ ∈ [0.3π, 0.6π) wide enough to contain whole (φ, cos θ) bins.
fn zero_row_map(w: usize, h: usize) -> Vec<f32> {
    let mut rng = Pcg32::new(7, 1);
    map_from(w, h, |x, y| {
        let v = rng.next_f32();
        let band = 10 * y >= 3 * h && 10 * y < 6 * h;
        if y % 3 == 1 || y == 0 || y == h - 1 || x % 7 == 3 || band {
            [0.0; 3]
        } else {
            [v, 0.5 * v, 2.0 * v]
        }
    })
}

/// Almost everything at the poles: the first and last rows are very bright.
fn pole_map(w: usize, h: usize) -> Vec<f32> {
    let mut rng = Pcg32::new(11, 2);
    map_from(w, h, |x, y| {
        let v = if y == 0 || y == h - 1 {
            1.0e3 * (1.0 + (x % 5) as f32)
        } else {
            0.01 * rng.next_f32()
        };
        [v, v, v]
    })
}

// ---------------------------------------------------------------------------------------------
// The statistics helpers themselves.

#[test]
fn incomplete_gamma_matches_closed_forms() {
    // Q(1, x) = e^(−x); Q(a+1, x) = Q(a, x) + x^a e^(−x)/Γ(a+1); the 99% quantile of χ²₁₀ is
    // 23.209 and that of χ²₁₀₀ is 135.807.
    for x in [0.01, 0.5, 1.0, 2.0, 10.0, 50.0] {
        assert!((gamma_q(1.0, x) - (-x).exp()).abs() < 1e-13, "x = {x}");
        let recurrence = gamma_q(3.0, x) + x.powi(3) * (-x).exp() / 6.0;
        assert!((gamma_q(4.0, x) - recurrence).abs() < 1e-12, "x = {x}");
    }
    assert!((gamma_q(5.0, 23.209 / 2.0) - 0.01).abs() < 1e-4);
    assert!((gamma_q(50.0, 135.807 / 2.0) - 0.01).abs() < 1e-4);
    assert!((ln_gamma(10.0) - 362_880f64.ln()).abs() < 1e-12);
}

#[test]
fn chi2_helper_pools_and_flags_impossible_cells() {
    let expected = [1.0, 2.0, 3.0, 100.0, 100.0, 0.0];
    let result = chi2_test(&[1.0, 2.0, 3.0, 100.0, 100.0, 0.0], &expected);
    assert_eq!(result.dof, 2, "{result:?}");
    assert!(result.statistic < 1e-12 && result.passes(0.01));
    let result = chi2_test(&[1.0, 2.0, 3.0, 100.0, 99.0, 1.0], &expected);
    assert_eq!(result.impossible_hits, 1.0);
    assert!(!result.passes(0.01));
}

// ---------------------------------------------------------------------------------------------
// Radical inverse and Hammersley.

#[test]
fn radical_inverse_values() {
    assert_eq!(radical_inverse(2, 0), 0.0);
    assert_eq!(radical_inverse(2, 1), 0.5);
    assert_eq!(radical_inverse(2, 2), 0.25);
    assert_eq!(radical_inverse(2, 3), 0.75);
    assert_eq!(radical_inverse(2, 6), 0.375); // 110₂ → 0.011₂
    assert_eq!(radical_inverse(2, 1 << 40), 2f64.powi(-41));
    assert!((radical_inverse(3, 1) - 1.0 / 3.0).abs() < 1e-15);
    assert!((radical_inverse(3, 5) - 7.0 / 9.0).abs() < 1e-15); // 12₃ → 0.21₃
    assert!((radical_inverse(10, 1234) - 0.4321).abs() < 1e-15);
}

#[test]
fn folded_radical_inverse_values() {
    let expected = [
        (1.0, 3.0),
        (5.0, 6.0),
        (1.0, 12.0),
        (7.0, 12.0),
        (11.0, 24.0),
        (23.0, 24.0),
        (5.0, 24.0),
        (17.0, 24.0),
    ];
    for (i, (p, q)) in expected.into_iter().enumerate() {
        let value = folded_radical_inverse(2, i as u64);
        assert!(
            (value - p / q).abs() <= f64::EPSILON * (p / q),
            "Ψ₂({i}) = {value}, expected {p}/{q}"
        );
    }
    // Ψ₃(0) = Σ_k (k mod 3)·3^(−k−1) = (1/9 + 2/27)/(1 − 1/27) = 5/26.
    assert!((folded_radical_inverse(3, 0) - 5.0 / 26.0).abs() < 1e-15);
    // Folding permutes the digits: Ψ₂ on 0..2^k is a permutation of a shifted 2^-k grid, so
    // the first 1024 values are distinct.
    let mut values: Vec<f64> = (0..1024).map(|i| folded_radical_inverse(2, i)).collect();
    values.sort_by(f64::total_cmp);
    assert!(values.windows(2).all(|w| w[1] - w[0] > 0.9 / 1024.0));
}

#[test]
fn invalid_bases_return_zero_without_looping() {
    for base in [0, 1] {
        for i in [0, 1, 7, u64::MAX] {
            assert_eq!(radical_inverse(base, i), 0.0);
            assert_eq!(folded_radical_inverse(base, i), 0.0);
        }
    }
    // Huge bases terminate and stay in [0, 1).
    for i in [0, 1, u64::MAX] {
        let v = folded_radical_inverse(u32::MAX, i);
        assert!((0.0..1.0).contains(&v), "{v}");
        let v = radical_inverse(u32::MAX, i);
        assert!((0.0..1.0).contains(&v), "{v}");
    }
}

#[test]
fn hammersley_points() {
    assert_eq!(hammersley(0, 4), Vec2::new(0.0, 0.0));
    assert_eq!(hammersley(3, 4), Vec2::new(0.75, 0.75));
    assert_eq!(
        folded_hammersley(1, 8),
        Vec2::new(0.125, (5.0f64 / 6.0) as f32)
    );
    assert_eq!(folded_hammersley(0, 8).y, (1.0f64 / 3.0) as f32);
    // n = 0: the first coordinate is 0, never NaN.
    for i in [0, 1, 1000] {
        for p in [hammersley(i, 0), folded_hammersley(i, 0)] {
            assert!(p.is_finite() && p.x == 0.0, "{p}");
        }
    }
    // Always in [0,1)², also for i ≥ n and i = n − 1 with n > 2²⁴.
    for (i, n) in [(5, 3), ((1 << 25) - 1, 1 << 25), (u32::MAX, u32::MAX)] {
        for p in [hammersley(i, n), folded_hammersley(i, n)] {
            assert!(p.cmpge(Vec2::ZERO).all() && p.cmplt(Vec2::ONE).all(), "{p}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Distribution2D.

#[test]
fn distribution2d_exact_inversion() {
    // Rows [1, 2] and [3, 4]: row sums 3 and 7, total 10, mean 2.5.
    let dist = Distribution2D::new(&[1.0, 2.0, 3.0, 4.0], 2, 2).unwrap();
    assert_eq!(dist.integral(), 2.5);
    // u.y = 0.5: t = 5 lies in row 1 ([3, 10)) at fraction 2/7; u.x = 0.5: t = 3.5 lies in
    // column 1 ([3, 7)) at fraction 1/8.
    let (p, density) = dist.sample(Vec2::new(0.5, 0.5));
    assert_eq!(p.x, 0.5625);
    assert_eq!(p.y, ((1.0 + 2.0 / 7.0) / 2.0) as f32);
    assert_eq!(density, 4.0 / 2.5);
    assert_eq!(dist.pdf(Vec2::new(0.1, 0.1)), 1.0 / 2.5);
    assert_eq!(dist.pdf(Vec2::new(0.9, 0.1)), 2.0 / 2.5);
    assert_eq!(dist.pdf(Vec2::new(0.1, 0.9)), 3.0 / 2.5);
    // The closed edge 1 belongs to the last cell; outside [0,1]² and NaN have density 0.
    assert_eq!(dist.pdf(Vec2::ONE), 4.0 / 2.5);
    for p in [
        Vec2::new(-0.1, 0.5),
        Vec2::new(0.5, 1.1),
        Vec2::new(f32::NAN, 0.5),
        Vec2::new(0.5, f32::INFINITY),
    ] {
        assert_eq!(dist.pdf(p), 0.0);
    }
    // A 1D ramp: f = ½, 3/2, 5/2, 7/2 on 4 cells, running sums 0, ½, 2, 9/2, 8. At u = ½,
    // t = 4 sits in cell 2 ([2, 9/2)) at fraction 2/(5/2) = 0.8, so x = 2.8/4 = 0.7.
    let ramp = Distribution2D::new(&[0.5, 1.5, 2.5, 3.5], 4, 1).unwrap();
    let (p, density) = ramp.sample(Vec2::new(0.5, 0.25));
    assert_eq!(p.x, (2.8f64 / 4.0) as f32);
    assert_eq!(p.y, 0.25);
    assert_eq!(density, 2.5 / 2.0);
}

fn edge_us() -> Vec<Vec2> {
    let values = [
        0.0,
        f32::MIN_POSITIVE,
        0.25,
        0.5,
        1.0 - f32::EPSILON,
        1.0 - f32::EPSILON / 2.0,
        1.0,
        1.5,
        -0.5,
        f32::NAN,
        f32::INFINITY,
    ];
    let mut us = Vec::new();
    for &a in &values {
        for &b in &values {
            us.push(Vec2::new(a, b));
        }
    }
    us
}

fn check_distribution_samples(dist: &Distribution2D, us: impl IntoIterator<Item = Vec2>) {
    for u in us {
        let (p, density) = dist.sample(u);
        assert!(
            p.cmpge(Vec2::ZERO).all() && p.cmplt(Vec2::ONE).all(),
            "u = {u}: point {p} outside [0,1)²"
        );
        assert!(
            density.is_finite() && density > 0.0,
            "u = {u}: density {density}"
        );
        assert_eq!(dist.pdf(p).to_bits(), density.to_bits(), "u = {u}, p = {p}");
    }
}

#[test]
fn distribution2d_pdf_agrees_with_sample() {
    let mut rng = Pcg32::new(3, 3);
    let values: Vec<f32> = (0..57 * 33).map(|_| rng.next_f32() * 10.0).collect();
    let dist = Distribution2D::new(&values, 57, 33).unwrap();
    check_distribution_samples(&dist, edge_us());
    check_distribution_samples(&dist, (0..200_000).map(|_| rng.next_vec2()));
    // Wide and tall grids, where f32 rounding of (i + f)/n is at its coarsest.
    for (w, h) in [(1 << 20, 1), (1, 1 << 20), (1, 1)] {
        let values: Vec<f32> = (0..w * h).map(|i| (i % 13) as f32).collect();
        let values = if w * h == 1 { vec![2.0] } else { values };
        let dist = Distribution2D::new(&values, w, h).unwrap();
        check_distribution_samples(&dist, edge_us());
        check_distribution_samples(&dist, (0..20_000).map(|_| rng.next_vec2()));
    }
}

#[test]
fn distribution2d_zero_rows_are_never_selected() {
    // Rows 0, 2 and 4 are zero, and column 1 of every row; u at exactly the CDF steps.
    let (w, h) = (3, 5);
    let mut values = vec![0.0f32; w * h];
    for y in [1, 3] {
        values[y * w] = 1.0;
        values[y * w + 2] = 1.0;
    }
    let dist = Distribution2D::new(&values, w, h).unwrap();
    for y in [0usize, 2, 4] {
        assert_eq!(dist.texel_pdf(0, y), 0.0);
        assert_eq!(dist.pdf(Vec2::new(0.1, (y as f32 + 0.5) / h as f32)), 0.0);
    }
    let steps = [0.0, 0.25, 0.5, 0.75, 1.0 - f32::EPSILON / 2.0, 1.0];
    let mut rng = Pcg32::new(5, 5);
    let us = steps
        .iter()
        .flat_map(|&a| steps.iter().map(move |&b| Vec2::new(a, b)))
        .chain((0..100_000).map(|_| rng.next_vec2()));
    for u in us {
        let (p, density) = dist.sample(u);
        let (column, row) = ((p.x * w as f32) as usize, (p.y * h as f32) as usize);
        assert!(row == 1 || row == 3, "u = {u}: row {row} is zero");
        assert!(
            column == 0 || column == 2,
            "u = {u}: column {column} is zero"
        );
        assert_eq!(density, 2.0 * (w * h) as f32 / 8.0);
    }
}

#[test]
fn distribution2d_pdf_integrates_to_one() {
    let mut rng = Pcg32::new(9, 9);
    let (w, h) = (37, 23);
    let values: Vec<f32> = (0..w * h)
        .map(|i| {
            if i % 5 == 0 {
                0.0
            } else {
                rng.next_f32().powi(3)
            }
        })
        .collect();
    let dist = Distribution2D::new(&values, w, h).unwrap();
    // Midpoint quadrature is exact for a piecewise-constant density on its own cells.
    let mut integral = 0.0;
    for y in 0..h {
        for x in 0..w {
            let p = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            integral += f64::from(dist.pdf(p)) / (w * h) as f64;
        }
    }
    assert!((integral - 1.0).abs() < 1e-6, "∫p dA = {integral}");
}

fn distribution_test_map() -> Distribution2D {
    // 40×24 with zero rows and columns, a zero band and a bright spot; 40 and 24 share no
    // edge with 31×21 except the domain's.
    let mut rng = Pcg32::new(13, 13);
    let (w, h) = (40, 24);
    let values: Vec<f32> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            // Rows 10..16 cover [0.417, 0.667) and so contain whole bin rows 9..=13.
            if y % 5 == 2 || x % 9 == 4 || (10..16).contains(&y) {
                0.0
            } else if (x, y) == (17, 20) {
                300.0
            } else {
                rng.next_f32() * (1.0 + y as f32)
            }
        })
        .collect();
    Distribution2D::new(&values, w, h).unwrap()
}

#[test]
fn distribution2d_chi2() {
    let dist = distribution_test_map();
    let expected = square_expected(&dist);
    for (label, points) in [
        ("Distribution2D, PCG32", Points::Pcg(1)),
        (
            "Distribution2D, folded Hammersley",
            Points::FoldedHammersley,
        ),
    ] {
        let mut observed = vec![0.0; BINS_COS * BINS_PHI];
        points.for_each(|u| observed[square_bin(dist.sample(u).0)] += 1.0);
        assert_chi2_passes(label, &observed, &expected);
    }
}

#[test]
fn distribution2d_chi2_rejects_a_wrong_sampler() {
    // Sampling the transposed-in-y values (rows flipped) instead of the real ones.
    let dist = distribution_test_map();
    let (w, h) = (dist.width(), dist.height());
    let mut flipped = Vec::with_capacity(w * h);
    for y in (0..h).rev() {
        for x in 0..w {
            let p = Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32);
            flipped.push(dist.pdf(p));
        }
    }
    let wrong = Distribution2D::new(&flipped, w, h).unwrap();
    let mut observed = vec![0.0; BINS_COS * BINS_PHI];
    Points::Pcg(2).for_each(|u| observed[square_bin(wrong.sample(u).0)] += 1.0);
    let result = chi2_test(&observed, &square_expected(&dist));
    println!("wrong, rows flipped: {result:?}");
    assert!(!result.passes(sidak_alpha()), "{result:?}");
}

#[test]
fn distribution2d_errors() {
    let ok = [1.0f32; 6];
    let invalid_argument = |r: Result<Distribution2D, Error>| {
        matches!(r, Err(Error::InvalidArgument { name: "values", .. }))
    };
    let invalid_size = |r: Result<Distribution2D, Error>| matches!(r, Err(Error::InvalidSize(_)));
    for bad in [
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        -1.0,
        -f32::MIN_POSITIVE,
    ] {
        let mut values = ok;
        values[4] = bad;
        assert!(
            invalid_argument(Distribution2D::new(&values, 3, 2)),
            "{bad}"
        );
    }
    assert!(invalid_argument(Distribution2D::new(&[0.0; 6], 3, 2)));
    assert!(invalid_size(Distribution2D::new(&ok, 0, 2)));
    assert!(invalid_size(Distribution2D::new(&ok, 3, 0)));
    assert!(invalid_size(Distribution2D::new(&[], 0, 0)));
    assert!(invalid_size(Distribution2D::new(&ok, 2, 2)));
    assert!(invalid_size(Distribution2D::new(&ok, 4, 2)));
    assert!(invalid_size(Distribution2D::new(&ok, usize::MAX, 2)));
    assert!(invalid_size(Distribution2D::new(&ok, (1 << 24) + 1, 1)));
    // -0.0 is zero, not negative.
    assert!(Distribution2D::new(&[-0.0, 1.0], 2, 1).is_ok());
}

// ---------------------------------------------------------------------------------------------
// EnvMapSampler.

fn check_envmap_samples(sampler: &EnvMapSampler, us: impl IntoIterator<Item = Vec2>) {
    for u in us {
        let (dir, density) = sampler.sample(u);
        assert!(dir.is_finite(), "u = {u}: {dir}");
        assert!((dir.length() - 1.0).abs() < 1e-6, "u = {u}: |{dir}| ≠ 1");
        assert!(
            density.is_finite() && density > 0.0,
            "u = {u}: density {density}"
        );
        assert_eq!(
            sampler.pdf(dir).to_bits(),
            density.to_bits(),
            "u = {u}, dir = {dir}"
        );
    }
}

#[test]
fn envmap_constant_map_is_uniform() {
    let uniform = 1.0 / (4.0 * PI);
    let mut rng = Pcg32::new(17, 17);
    for (w, h) in [(1, 1), (3, 2), (2, 3), (64, 32), (1000, 500)] {
        let sampler = EnvMapSampler::new(&vec![0.7; 3 * w * h], w, h).unwrap();
        let check = |density: f32| {
            let error = (f64::from(density) - uniform).abs() / uniform;
            assert!(
                error <= f64::from(f32::EPSILON),
                "{w}×{h}: {density} vs 1/(4π)"
            );
        };
        for u in edge_us()
            .into_iter()
            .chain((0..20_000).map(|_| rng.next_vec2()))
        {
            let (dir, density) = sampler.sample(u);
            check(density);
            check(sampler.pdf(dir));
        }
        for dir in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            -Vec3::Y,
            Vec3::new(1.0, -2.0, 3.0),
        ] {
            check(sampler.pdf(dir));
        }
    }
}

#[test]
fn envmap_pdf_agrees_with_sample() {
    let mut rng = Pcg32::new(19, 19);
    for (w, h, rgb) in [
        (256, 128, sky_map(256, 128)),
        (60, 37, zero_row_map(60, 37)),
        (48, 24, pole_map(48, 24)),
        (1, 1, vec![1.0, 2.0, 3.0]),
        (4096, 2048, sky_map(4096, 2048)),
    ] {
        let sampler = EnvMapSampler::new(&rgb, w, h).unwrap();
        check_envmap_samples(&sampler, edge_us());
        check_envmap_samples(&sampler, (0..100_000).map(|_| rng.next_vec2()));
    }
}

#[test]
fn envmap_pdf_integrates_to_one() {
    for (w, h, rgb) in [
        (256, 128, sky_map(256, 128)),
        (60, 37, zero_row_map(60, 37)),
        (48, 24, pole_map(48, 24)),
        (1, 1, vec![1.0, 2.0, 3.0]),
    ] {
        let sampler = EnvMapSampler::new(&rgb, w, h).unwrap();
        // Quadrature over texels (exact: the density is constant on each), with the texel's
        // solid angle ΔΩ = (2π/w)(cos θ0 − cos θ1) computed here, independently.
        let mut integral = 0.0;
        for y in 0..h {
            let cos_span =
                (PI * y as f64 / h as f64).cos() - (PI * (y + 1) as f64 / h as f64).cos();
            let solid_angle = TAU / w as f64 * cos_span;
            for x in 0..w {
                integral += f64::from(sampler.pdf(texel_centre(x, y, w, h))) * solid_angle;
            }
        }
        assert!((integral - 1.0).abs() < 1e-5, "{w}×{h}: ∫p dω = {integral}");
    }
    // Monte Carlo: E[1/p] over samples is the solid angle of the support, 4π for a map with no
    // black texels.
    let sampler = EnvMapSampler::new(&sky_map(256, 128), 256, 128).unwrap();
    let mut rng = Pcg32::new(23, 23);
    let n = 200_000;
    let mean: f64 = (0..n)
        .map(|_| 1.0 / f64::from(sampler.sample(rng.next_vec2()).1))
        .sum::<f64>()
        / n as f64;
    // Var[1/p] is large where p is small; 3% is > 5σ for this map.
    assert!((mean / (4.0 * PI) - 1.0).abs() < 0.03, "E[1/p] = {mean}");
}

#[test]
fn envmap_density_is_luminance_over_weighted_solid_angle() {
    // p_ω = Y/Σ(Y·ΔΩ), texel by texel.
    let (w, h) = (9, 5);
    let rgb = zero_row_map(w, h);
    let sampler = EnvMapSampler::new(&rgb, w, h).unwrap();
    let luminance = |x: usize, y: usize| {
        let t = &rgb[3 * (y * w + x)..][..3];
        0.2126 * f64::from(t[0]) + 0.7152 * f64::from(t[1]) + 0.0722 * f64::from(t[2])
    };
    let solid_angle = |y: usize| {
        TAU / w as f64 * ((PI * y as f64 / h as f64).cos() - (PI * (y + 1) as f64 / h as f64).cos())
    };
    let norm: f64 = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| luminance(x, y) * solid_angle(y))
        .sum();
    for y in 0..h {
        for x in 0..w {
            let expected = luminance(x, y) / norm;
            let got = f64::from(sampler.pdf(texel_centre(x, y, w, h)));
            assert!(
                (got - expected).abs() <= 1e-6 * expected,
                "({x}, {y}): {got} vs {expected}"
            );
            assert_eq!(
                sampler.texel_pdf(x, y),
                sampler.pdf(texel_centre(x, y, w, h))
            );
        }
    }
}

#[test]
fn envmap_single_lit_texel_and_poles() {
    let (w, h) = (100, 10);
    for (lit_x, lit_y) in [(37, 0), (99, 9), (0, 4)] {
        let rgb = map_from(w, h, |x, y| {
            if (x, y) == (lit_x, lit_y) {
                [1.0, 1.0, 1.0]
            } else {
                [0.0; 3]
            }
        });
        let sampler = EnvMapSampler::new(&rgb, w, h).unwrap();
        let cos_span =
            (PI * lit_y as f64 / h as f64).cos() - (PI * (lit_y + 1) as f64 / h as f64).cos();
        let expected = 1.0 / (TAU / w as f64 * cos_span);
        let mut rng = Pcg32::new(29, lit_x as u64);
        for u in edge_us()
            .into_iter()
            .chain((0..20_000).map(|_| rng.next_vec2()))
        {
            let (dir, density) = sampler.sample(u);
            assert_eq!(sampler.texel_of(dir), Some((lit_x, lit_y)), "u = {u}");
            assert!((f64::from(density) - expected).abs() <= 1e-6 * expected);
        }
        check_envmap_samples(&sampler, edge_us());
    }
    // The poles: finite densities, and pole directions (φ undefined) in column 0.
    let sampler = EnvMapSampler::new(&pole_map(48, 24), 48, 24).unwrap();
    for dir in [
        Vec3::Z,
        -Vec3::Z,
        Vec3::new(0.0, 0.0, 1e-30),
        Vec3::new(1e-7, 0.0, -1.0),
    ] {
        let density = sampler.pdf(dir);
        assert!(density.is_finite() && density > 0.0, "{dir}: {density}");
    }
    assert_eq!(sampler.texel_of(Vec3::Z), Some((0, 0)));
    assert_eq!(sampler.texel_of(-Vec3::Z), Some((0, 23)));
    check_envmap_samples(&sampler, edge_us());
}

#[test]
fn envmap_pdf_of_degenerate_directions() {
    let sampler = EnvMapSampler::new(&sky_map(64, 32), 64, 32).unwrap();
    let dir = Vec3::new(0.3, -0.5, 0.2);
    let density = sampler.pdf(dir.normalize());
    // Only the direction counts.
    for scale in [1e-30, 1e-3, 7.0, 1e30] {
        assert_eq!(sampler.pdf(dir * scale), density, "scale {scale}");
    }
    for bad in [
        Vec3::ZERO,
        Vec3::new(f32::NAN, 0.0, 1.0),
        Vec3::new(0.0, f32::INFINITY, 0.0),
        Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
        Vec3::NAN,
    ] {
        assert_eq!(sampler.pdf(bad), 0.0, "{bad}");
        assert_eq!(sampler.texel_of(bad), None);
    }
    // A direction in a black texel has density 0 (not NaN).
    let black = EnvMapSampler::new(&zero_row_map(60, 37), 60, 37).unwrap();
    assert_eq!(black.pdf(Vec3::Z), 0.0);
    assert_eq!(black.texel_pdf(60, 0), 0.0);
}

#[test]
fn envmap_errors() {
    let ok = vec![1.0f32; 3 * 4 * 2];
    let invalid_argument = |r: Result<EnvMapSampler, Error>| {
        matches!(r, Err(Error::InvalidArgument { name: "rgb", .. }))
    };
    let invalid_size = |r: Result<EnvMapSampler, Error>| matches!(r, Err(Error::InvalidSize(_)));
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -1.0, -1e-30] {
        for channel in 0..3 {
            let mut rgb = ok.clone();
            rgb[3 * 5 + channel] = bad;
            assert!(invalid_argument(EnvMapSampler::new(&rgb, 4, 2)), "{bad}");
        }
    }
    assert!(invalid_argument(EnvMapSampler::new(&[0.0; 24], 4, 2)));
    assert!(invalid_size(EnvMapSampler::new(&ok, 0, 2)));
    assert!(invalid_size(EnvMapSampler::new(&ok, 4, 0)));
    assert!(invalid_size(EnvMapSampler::new(&[], 0, 0)));
    assert!(invalid_size(EnvMapSampler::new(&ok[..23], 4, 2)));
    // 24 floats are 8 texels, not 3×2 = 6 or 4×2·3 = 24 minus one channel.
    assert!(invalid_size(EnvMapSampler::new(&ok, 3, 2)));
    assert!(invalid_size(EnvMapSampler::new(&ok[..8], 4, 2)));
    assert!(invalid_size(EnvMapSampler::new(&ok, usize::MAX, 2)));
    assert!(invalid_size(EnvMapSampler::new(&ok, usize::MAX / 3 + 1, 1)));
    assert!(invalid_size(EnvMapSampler::new(&ok, (1 << 16) + 1, 1)));
}

#[test]
fn envmap_chi2_sky() {
    let sampler = EnvMapSampler::new(&sky_map(256, 128), 256, 128).unwrap();
    assert_envmap_chi2("sky 256×128, PCG32", &sampler, Points::Pcg(31));
    assert_envmap_chi2(
        "sky 256×128, folded Hammersley",
        &sampler,
        Points::FoldedHammersley,
    );
}

#[test]
fn envmap_chi2_zero_rows_and_poles() {
    let zero_rows = EnvMapSampler::new(&zero_row_map(60, 37), 60, 37).unwrap();
    assert_envmap_chi2("zero rows 60×37, PCG32", &zero_rows, Points::Pcg(37));
    let poles = EnvMapSampler::new(&pole_map(48, 24), 48, 24).unwrap();
    assert_envmap_chi2("pole-heavy 48×24, PCG32", &poles, Points::Pcg(41));
    let lit = map_from(100, 10, |x, y| {
        if (x, y) == (37, 0) {
            [1.0; 3]
        } else {
            [0.0; 3]
        }
    });
    let single = EnvMapSampler::new(&lit, 100, 10).unwrap();
    assert_envmap_chi2(
        "single lit pole texel 100×10, PCG32",
        &single,
        Points::Pcg(43),
    );
    let lit = map_from(
        7,
        5,
        |x, y| if (x, y) == (3, 2) { [1.0; 3] } else { [0.0; 3] },
    );
    let single = EnvMapSampler::new(&lit, 7, 5).unwrap();
    assert_envmap_chi2("single lit texel 7×5, PCG32", &single, Points::Pcg(44));
    let constant = EnvMapSampler::new(&[1.0; 18], 3, 2).unwrap();
    assert_envmap_chi2(
        "constant 3×2, folded Hammersley",
        &constant,
        Points::FoldedHammersley,
    );
}

/// Luminance of a map, for the deliberately wrong samplers.
fn luminance_of(rgb: &[f32]) -> Vec<f32> {
    rgb.chunks_exact(3)
        .map(|t| 0.2126 * t[0] + 0.7152 * t[1] + 0.0722 * t[2])
        .collect()
}

#[test]
fn envmap_chi2_rejects_wrong_samplers() {
    let alpha = sidak_alpha();
    // 1. Luminance without the sin θ factor, and θ uniform in [0, π]: the textbook mistake.
    let (w, h) = (256, 128);
    let rgb = sky_map(w, h);
    let sampler = EnvMapSampler::new(&rgb, w, h).unwrap();
    let no_sin = Distribution2D::new(&luminance_of(&rgb), w, h).unwrap();
    let observed = sphere_histogram(Points::Pcg(47), |u| {
        let p = no_sin.sample(u).0;
        let (phi, theta) = (TAU * f64::from(p.x), PI * f64::from(p.y));
        Vec3::new(
            (theta.sin() * phi.cos()) as f32,
            (theta.sin() * phi.sin()) as f32,
            theta.cos() as f32,
        )
    });
    let result = chi2_test(&observed, &sphere_expected(&sampler));
    println!("wrong, no sin θ: {result:?}");
    assert!(!result.passes(alpha), "no sin θ: {result:?}");

    // 2. The right texel probabilities (the seed's texel-centre sin θ) but θ, not cos θ,
    //    uniform inside each texel: the density then varies like 1/sin θ within a texel.
    let (w, h) = (8, 4);
    let rgb = vec![1.0f32; 3 * w * h];
    let sampler = EnvMapSampler::new(&rgb, w, h).unwrap();
    let weights: Vec<f32> = (0..w * h)
        .map(|i| (PI * ((i / w) as f64 + 0.5) / h as f64).sin() as f32)
        .collect();
    let texel_only = Distribution2D::new(&weights, w, h).unwrap();
    let observed = sphere_histogram(Points::Pcg(53), |u| {
        let p = texel_only.sample(u).0;
        let (phi, theta) = (TAU * f64::from(p.x), PI * f64::from(p.y));
        Vec3::new(
            (theta.sin() * phi.cos()) as f32,
            (theta.sin() * phi.sin()) as f32,
            theta.cos() as f32,
        )
    });
    let result = chi2_test(&observed, &sphere_expected(&sampler));
    println!("wrong, uniform θ in texel: {result:?}");
    assert!(!result.passes(alpha), "uniform θ in texel: {result:?}");
}
