//! Error and timing statistics for comparing a rendering against a reference.

use glam::Vec3;

/// How far an image is from its reference.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorStats {
    /// Root-mean-square error over every value (pixels × channels), divided by the reference's
    /// mean value.
    pub rel_rmse: f64,
    /// 99th percentile of the per-pixel relative error |got − ref| / ref (channel means), over
    /// the pixels whose reference is above 1% of the image mean.
    pub p99_rel: f64,
    /// The largest per-pixel relative error over the same pixels (usually one pixel at a shadow
    /// edge, so it says little about the image as a whole).
    pub max_rel: f64,
    /// The reference's mean value.
    pub reference_mean: f64,
}

/// Compares `got` with `reference`: both RGB, three values per pixel, the same layout.
pub fn error_stats(got: &[f32], reference: &[f32]) -> ErrorStats {
    assert_eq!(got.len(), reference.len(), "error_stats: sizes differ");
    let n = reference.len().max(1) as f64;
    let mean = reference.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let mse = got
        .iter()
        .zip(reference)
        .map(|(&g, &r)| (f64::from(g) - f64::from(r)).powi(2))
        .sum::<f64>()
        / n;
    let floor = 0.01 * mean;
    let mut rel: Vec<f64> = got
        .chunks_exact(3)
        .zip(reference.chunks_exact(3))
        .filter_map(|(g, r)| {
            let r = (f64::from(r[0]) + f64::from(r[1]) + f64::from(r[2])) / 3.0;
            let g = (f64::from(g[0]) + f64::from(g[1]) + f64::from(g[2])) / 3.0;
            (r > floor).then(|| (g - r).abs() / r)
        })
        .collect();
    rel.sort_by(f64::total_cmp);
    ErrorStats {
        rel_rmse: if mean > 0.0 { mse.sqrt() / mean } else { 0.0 },
        p99_rel: percentile(&rel, 0.99),
        max_rel: rel.last().copied().unwrap_or(0.0),
        reference_mean: mean,
    }
}

/// The `q`-quantile (0..=1) of sorted values, by the nearest rank; 0 for an empty slice.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let rank = (q * sorted.len() as f64).ceil() as usize;
    sorted[rank.clamp(1, sorted.len()) - 1]
}

/// The median (the mean of the middle two for an even count); NaN for an empty slice.
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Relative RMSE of the luminance over the pixels where `mask`: √(Σ(Y_a − Y_b)²/ΣY_b²), with
/// the Rec. 709 luminance taken in f32 (the environment tests' measure).
pub fn relative_rmse(a: &[Vec3], b: &[Vec3], mask: &[bool]) -> f64 {
    let lum = |c: Vec3| f64::from(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z);
    let (mut num, mut den) = (0.0, 0.0);
    for ((x, y), m) in a.iter().zip(b).zip(mask) {
        if *m {
            num += (lum(*x) - lum(*y)).powi(2);
            den += lum(*y).powi(2);
        }
    }
    (num / den.max(1e-300)).sqrt()
}

/// Milliseconds with three significant figures or so: "123", "12.3", "1.23".
pub fn format_ms(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// How `got` agrees with `want` (a shader against its CPU twin) where a few values may differ
/// for a known reason: (how many differ by more than `tolerance`, the relative RMSE of
/// [`relative_rmse_mae`] over the others).
pub fn outliers_and_rest_rmse(got: &[f32], want: &[f32], tolerance: f32) -> (usize, f64) {
    let (g, w): (Vec<f32>, Vec<f32>) = got
        .iter()
        .zip(want)
        .filter(|(g, w)| (*g - *w).abs() <= tolerance)
        .map(|(g, w)| (*g, *w))
        .unzip();
    (got.len() - g.len(), relative_rmse_mae(&g, &w).0)
}

/// (relative RMSE, relative mean absolute error) of single-channel `got` against `want`: the
/// RMSE and the MAE over the image, each divided by the reference's mean.
pub fn relative_rmse_mae(got: &[f32], want: &[f32]) -> (f64, f64) {
    let n = want.len() as f64;
    let mean = want.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
    let (mut se, mut ae) = (0.0, 0.0);
    for (g, w) in got.iter().zip(want) {
        let e = f64::from(*g) - f64::from(*w);
        se += e * e;
        ae += e.abs();
    }
    ((se / n).sqrt() / mean, ae / n / mean)
}
