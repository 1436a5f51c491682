//! Twin of `shaders/volumetric/f_prime.wgsl`: the F′(γ, x) table, sin γ times the airlight of
//! a unit light over [0, x], on the same grid of angles and distances.

use crate::airlight::{AIRLIGHT_F32_MIN_SIN, airlight_f32};
use std::f32::consts::PI;

/// Twin of `build_f_prime` (`shaders/volumetric/f_prime.wgsl`): the F′ table, row-major, γ along
/// x and distance along y.
pub fn f_prime_table(beta: f32, light_distance: f32, width: u32, height: u32) -> Vec<f32> {
    let mut out = vec![0.0; (width * height) as usize];
    for j in 0..height {
        for i in 0..width {
            let gamma = PI * i as f32 / (width - 1) as f32;
            let row = j as f32 / (height - 1) as f32;
            let s = gamma.sin().max(AIRLIGHT_F32_MIN_SIN);
            let x = if j + 1 < height {
                light_distance * row / (1.0 - row)
            } else {
                3.0e38
            };
            let c = airlight_f32(beta, light_distance, x, gamma.cos(), gamma.sin());
            out[(j * width + i) as usize] = s * c;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airlight::airlight;
    use crate::volumetric::cpu::f_prime_lookup;

    /// The interpolation error of the default F′ table (256 × 512) against the f64 airlight, as
    /// stated in docs/volumetric.md.
    #[test]
    fn default_f_prime_table_error() {
        let (beta, d) = (0.08f32, 7.75f32);
        let size = (256, 512);
        let table = f_prime_table(beta, d, size.0, size.1);
        let mut worst = [0.0f64; 3];
        for &gamma in &[
            0.003f32, 0.005, 0.01, 0.02, 0.05, 0.1, 0.3, 1.0, 2.0, 3.0, 3.13,
        ] {
            for &x in &[
                0.01f32, 0.5, 3.0, 7.0, 7.75, 8.5, 12.0, 30.0, 100.0, 1e3, 1e5,
            ] {
                let got = f64::from(f_prime_lookup(&table, size, d, gamma, x));
                let want = airlight(
                    f64::from(beta),
                    f64::from(d),
                    f64::from(x),
                    f64::from(gamma),
                );
                let rel = (got - want).abs() / want;
                let band = if gamma < 0.0123 {
                    0
                } else if gamma < 0.1 {
                    1
                } else {
                    2
                };
                worst[band] = worst[band].max(rel);
            }
        }
        // Within one column of the light (the glow), within 0.1 rad, and elsewhere. Measured:
        // 3.8e-3, 1.9e-3, 1.3e-3 (the last near x ≈ D, where rows are 4D/511 apart and the
        // integrand peaks over D·sin γ).
        assert!(
            worst[0] < 1e-2 && worst[1] < 4e-3 && worst[2] < 3e-3,
            "{worst:?}"
        );
        println!("default F′ table, worst relative error: {worst:?}");
    }
}
