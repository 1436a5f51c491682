//! Real spherical harmonics for the environment-light visibility of Colbert & Křivánek (ShaderX7
//! 4.3): evaluation, projection by exact quadrature, rotation, and ringing windows.
//!
//! Pure mathematics: nothing here knows about wgpu.
#![allow(clippy::needless_range_loop)] // The recurrences read as the formulas, indices and all.
//!
//! # Conventions
//! Bands l = 0 … L − 1 (`bands` = L, 1 ≤ L ≤ [`MAX_BANDS`]), L² coefficients, index
//! `l·(l + 1) + m` for −l ≤ m ≤ l. Real, orthonormal over the unit sphere:
//!
//! ```text
//! y_l^m = √2·K_l^m·cos(mφ)·P_l^m(cos θ)     m > 0
//! y_l^0 = K_l^0·P_l^0(cos θ)
//! y_l^m = √2·K_l^|m|·sin(|m|φ)·P_l^|m|(cos θ)   m < 0
//! K_l^m = √((2l + 1)/(4π) · (l − m)!/(l + m)!)
//! ```
//!
//! with P_l^m the associated Legendre functions without the Condon–Shortley phase, z up
//! (θ from +z, φ from +x towards +y: the direction (sin θ cos φ, sin θ sin φ, cos θ), as in
//! [`crate::sampling::EnvMapSampler`]). So y_0^0 = 1/(2√π), and the projection of V ≡ 1 is
//! 2√π in coefficient 0 and nothing else.

use glam::{DMat3, DVec3, Mat3};
use std::f64::consts::PI;

/// The most bands supported (the issue asks for 2 to 6).
pub const MAX_BANDS: usize = 6;

/// Number of coefficients of `bands` bands.
pub fn coefficient_count(bands: usize) -> usize {
    bands * bands
}

/// Evaluates every basis function of `bands` bands at the unit direction `dir` (normalised
/// here; a zero or non-finite direction gives all zeros) into `out[0..bands²]`.
pub fn eval_basis(bands: usize, dir: DVec3, out: &mut [f64]) {
    let bands = bands.clamp(1, MAX_BANDS);
    let n = coefficient_count(bands);
    let len = dir.length();
    if !(len > 0.0 && len.is_finite()) {
        out[..n].fill(0.0);
        return;
    }
    let d = dir / len;
    let z = d.z.clamp(-1.0, 1.0);
    let phi = d.y.atan2(d.x);
    // P_l^m(z) for 0 ≤ m ≤ l < bands, without the Condon–Shortley phase, by the stable
    // recurrences P_m^m = (2m − 1)!!·(1 − z²)^(m/2), P_{m+1}^m = z(2m + 1)P_m^m,
    // (l − m)P_l^m = z(2l − 1)P_{l−1}^m − (l + m − 1)P_{l−2}^m.
    let s = (1.0 - z * z).max(0.0).sqrt();
    let mut p = [[0.0f64; MAX_BANDS]; MAX_BANDS]; // p[l][m]
    p[0][0] = 1.0;
    for m in 1..bands {
        p[m][m] = p[m - 1][m - 1] * (2 * m - 1) as f64 * s;
    }
    for m in 0..bands {
        if m + 1 < bands {
            p[m + 1][m] = z * (2 * m + 1) as f64 * p[m][m];
        }
        for l in m + 2..bands {
            p[l][m] = (z * (2 * l - 1) as f64 * p[l - 1][m] - (l + m - 1) as f64 * p[l - 2][m])
                / (l - m) as f64;
        }
    }
    for l in 0..bands {
        for m in 0..=l {
            let k = normalisation(l, m);
            let base = l * (l + 1);
            if m == 0 {
                out[base] = k * p[l][0];
            } else {
                let mf = m as f64;
                out[base + m] = std::f64::consts::SQRT_2 * k * (mf * phi).cos() * p[l][m];
                out[base - m] = std::f64::consts::SQRT_2 * k * (mf * phi).sin() * p[l][m];
            }
        }
    }
}

/// K_l^m = √((2l + 1)/(4π) · (l − m)!/(l + m)!).
fn normalisation(l: usize, m: usize) -> f64 {
    let mut ratio = 1.0;
    for k in (l - m + 1)..=(l + m) {
        ratio /= k as f64;
    }
    ((2 * l + 1) as f64 / (4.0 * PI) * ratio).sqrt()
}

/// Evaluates the expansion `coeffs` (of `bands` bands) at `dir`.
pub fn eval(bands: usize, coeffs: &[f64], dir: DVec3) -> f64 {
    let mut y = [0.0; MAX_BANDS * MAX_BANDS];
    eval_basis(bands, dir, &mut y);
    y.iter().zip(coeffs).map(|(a, b)| a * b).sum()
}

/// A quadrature rule on the sphere that integrates every polynomial of degree up to
/// 2(bands − 1) + `extra` exactly: Gauss–Legendre in cos θ times equally spaced φ. Returns
/// (direction, weight) pairs; the weights sum to 4π.
pub fn sphere_quadrature(bands: usize, extra: usize) -> Vec<(DVec3, f64)> {
    let degree = 2 * (bands.max(1) - 1) + extra;
    let n_theta = degree / 2 + 1;
    let n_phi = degree + 1;
    let gl = gauss_legendre(n_theta);
    let mut out = Vec::with_capacity(n_theta * n_phi);
    for &(z, w) in &gl {
        let s = (1.0 - z * z).max(0.0).sqrt();
        for k in 0..n_phi {
            let phi = 2.0 * PI * (k as f64 + 0.5) / n_phi as f64;
            out.push((
                DVec3::new(s * phi.cos(), s * phi.sin(), z),
                w * 2.0 * PI / n_phi as f64,
            ));
        }
    }
    out
}

/// Gauss–Legendre nodes and weights on [−1, 1] by Newton iteration.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let mut x = (PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let k = k as f64;
                let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                p0 = p1;
                p1 = p2;
            }
            if n == 1 {
                p1 = x;
                p0 = 1.0;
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

/// Projects f onto `bands` bands with [`sphere_quadrature`]: exact for band-limited f of
/// degree ≤ `bands − 1 + extra_degree`.
pub fn project(bands: usize, extra_degree: usize, f: impl Fn(DVec3) -> f64) -> Vec<f64> {
    let n = coefficient_count(bands);
    let mut c = vec![0.0; n];
    let mut y = [0.0; MAX_BANDS * MAX_BANDS];
    for (dir, w) in sphere_quadrature(bands, extra_degree) {
        let fv = f(dir);
        eval_basis(bands, dir, &mut y);
        for k in 0..n {
            c[k] += w * fv * y[k];
        }
    }
    c
}

/// The coefficients of g(ω) = f(Rᵀω) (f rotated by R) from those of f, exactly (each band
/// is closed under rotation, so projecting g with an exact rule loses nothing). The f32
/// rotation is first made orthonormal in f64 ([`orthonormal`]): a rotation that is not quite
/// one would make g not quite band-limited.
pub fn rotate(bands: usize, coeffs: &[f64], rotation: Mat3) -> Vec<f64> {
    let rt = orthonormal(rotation).transpose();
    project(bands, 0, |w| eval(bands, coeffs, rt * w))
}

/// `m` in f64 with its columns made orthonormal (Gram–Schmidt, x first).
pub fn orthonormal(m: Mat3) -> DMat3 {
    let m = m.as_dmat3();
    let x = m.x_axis.normalize();
    let y = (m.y_axis - x * x.dot(m.y_axis)).normalize();
    let z = x.cross(y) * m.z_axis.dot(x.cross(y)).signum();
    DMat3::from_cols(x, y, z)
}

/// The Hanning window σ_l = ½(1 + cos(π·l/bands)), which suppresses the ringing of a truncated
/// expansion of a step function (visibility); σ_0 = 1.
pub fn hanning_window(bands: usize) -> Vec<f64> {
    (0..bands)
        .map(|l| 0.5 * (1.0 + (PI * l as f64 / bands as f64).cos()))
        .collect()
}

/// The Lanczos window σ_l = sinc(l/bands); σ_0 = 1.
pub fn lanczos_window(bands: usize) -> Vec<f64> {
    (0..bands)
        .map(|l| {
            let x = PI * l as f64 / bands as f64;
            if l == 0 { 1.0 } else { x.sin() / x }
        })
        .collect()
}

/// Multiplies each band l of `coeffs` by `window[l]`.
pub fn apply_window(bands: usize, coeffs: &mut [f64], window: &[f64]) {
    for (l, w) in window.iter().enumerate().take(bands) {
        for c in &mut coeffs[l * l..(l + 1) * (l + 1)] {
            *c *= w;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_basis_is_orthonormal() {
        let bands = MAX_BANDS;
        let n = coefficient_count(bands);
        let q = sphere_quadrature(bands, 0);
        let mut gram = vec![0.0; n * n];
        let mut y = [0.0; MAX_BANDS * MAX_BANDS];
        for (d, w) in &q {
            eval_basis(bands, *d, &mut y);
            for i in 0..n {
                for j in 0..n {
                    gram[i * n + j] += w * y[i] * y[j];
                }
            }
        }
        for i in 0..n {
            for j in 0..n {
                let want = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (gram[i * n + j] - want).abs() < 1e-12,
                    "<y{i}, y{j}> = {}",
                    gram[i * n + j]
                );
            }
        }
    }

    #[test]
    fn known_values() {
        let mut y = [0.0; 36];
        eval_basis(3, DVec3::Z, &mut y);
        let k = 1.0 / (2.0 * PI.sqrt());
        assert!((y[0] - k).abs() < 1e-15);
        // y_1^0 = √(3/4π)·z; y_1^{±1} vanish on the pole.
        assert!((y[2] - (3.0 / (4.0 * PI)).sqrt()).abs() < 1e-15);
        assert!(y[1].abs() < 1e-15 && y[3].abs() < 1e-15);
        // y_1^1 = √(3/4π)·x and y_1^{−1} = √(3/4π)·y (no Condon–Shortley phase).
        eval_basis(2, DVec3::X, &mut y);
        assert!((y[3] - (3.0 / (4.0 * PI)).sqrt()).abs() < 1e-15);
        eval_basis(2, DVec3::Y, &mut y);
        assert!((y[1] - (3.0 / (4.0 * PI)).sqrt()).abs() < 1e-15);
        // V ≡ 1 projects to 2√π in coefficient 0 only.
        let c = project(4, 0, |_| 1.0);
        assert!((c[0] - 2.0 * PI.sqrt()).abs() < 1e-12);
        assert!(c[1..].iter().all(|v| v.abs() < 1e-12));
        // Degenerate directions give zeros, not NaN.
        eval_basis(4, DVec3::ZERO, &mut y);
        assert!(y[..16].iter().all(|v| *v == 0.0));
        eval_basis(4, DVec3::NAN, &mut y);
        assert!(y[..16].iter().all(|v| *v == 0.0));
    }

    #[test]
    fn projection_reproduces_band_limited_functions_and_rotation_is_exact() {
        let bands = 5;
        // A band-limited function: a random expansion.
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let coeffs: Vec<f64> = (0..coefficient_count(bands)).map(|_| rnd()).collect();
        let back = project(bands, 0, |d| eval(bands, &coeffs, d));
        for (a, b) in coeffs.iter().zip(&back) {
            assert!((a - b).abs() < 1e-12);
        }
        // Rotation: evaluate the rotated expansion against the original at rotated points.
        let r = Mat3::from_axis_angle(glam::Vec3::new(0.3, -0.5, 0.8).normalize(), 1.1);
        let rotated = rotate(bands, &coeffs, r);
        for k in 0..50 {
            let t = k as f64 * 0.37;
            let w = DVec3::new(
                t.sin() * (2.0 * t).cos(),
                t.sin() * (2.0 * t).sin(),
                t.cos(),
            );
            let want = eval(bands, &coeffs, orthonormal(r).transpose() * w);
            let got = eval(bands, &rotated, w);
            assert!((want - got).abs() < 1e-10, "{want} vs {got}");
        }
        // Rotation preserves each band's energy.
        for l in 0..bands {
            let e = |c: &[f64]| {
                c[l * l..(l + 1) * (l + 1)]
                    .iter()
                    .map(|v| v * v)
                    .sum::<f64>()
            };
            assert!((e(&coeffs) - e(&rotated)).abs() < 1e-10);
        }
    }

    #[test]
    fn windows_reduce_ringing_of_a_step() {
        // A hemisphere of visibility (z > 0), 4 bands: the truncated expansion overshoots 1 and
        // undershoots 0; the Hanning window brings it closer to [0, 1].
        let bands = 4;
        let c = project(bands, 40, |d| if d.z > 0.0 { 1.0 } else { 0.0 });
        let mut w = c.clone();
        apply_window(bands, &mut w, &hanning_window(bands));
        let range = |c: &[f64]| {
            let q = sphere_quadrature(8, 0);
            let v: Vec<f64> = q.iter().map(|(d, _)| eval(bands, c, *d)).collect();
            (
                v.iter().copied().fold(f64::INFINITY, f64::min),
                v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            )
        };
        let (lo, hi) = range(&c);
        let (wlo, whi) = range(&w);
        assert!(
            lo < -0.02 && hi > 1.02,
            "the raw expansion rings: {lo} {hi}"
        );
        assert!(
            wlo > lo && whi < hi,
            "the window must reduce it: {wlo} {whi}"
        );
        assert_eq!(hanning_window(bands)[0], 1.0);
        assert_eq!(lanczos_window(bands)[0], 1.0);
    }
}
