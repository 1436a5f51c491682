//! CPU twin of the directions step (CPU only, run by `set_environment`): N directions drawn
//! ∝ luminance·sin θ with the folded Hammersley points, and their SH projection weights.

use crate::Error;
use crate::sampling::{EnvMapSampler, folded_hammersley};
use crate::scene::EnvironmentMap;
use crate::sh;
use glam::{Mat3, Vec3};

/// One sampled direction of the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledDirection {
    /// World-space unit direction (towards the environment).
    pub dir: Vec3,
    /// The sampler's density per steradian there.
    pub pdf: f32,
    /// The map's radiance there.
    pub radiance: Vec3,
    /// The SH projection weight w_k = 4π·(1/p_k)/Σ_j(1/p_j) (the weights sum to 4π).
    pub weight: f32,
}

/// Draws `n` directions ∝ luminance·sin θ with folded Hammersley points (i/n, Ψ₂(i)), turned to
/// the world by `to_world` (map z-up → world). An all-black map has no directions: the result
/// is empty (and everything it lights is black).
pub fn draw_directions(
    env: &EnvironmentMap,
    to_world: Mat3,
    n: u32,
) -> Result<Vec<SampledDirection>, Error> {
    if env.texels().iter().all(|t| t.max_element() <= 0.0) {
        return Ok(Vec::new());
    }
    let sampler = EnvMapSampler::new(
        &env.rgb_floats(),
        env.width() as usize,
        env.height() as usize,
    )?;
    let r = sh::orthonormal(to_world).as_mat3();
    let mut out: Vec<SampledDirection> = (0..n)
        .map(|i| {
            let (d, pdf) = sampler.sample(folded_hammersley(i, n));
            SampledDirection {
                dir: (r * d).normalize(),
                pdf,
                radiance: env.radiance(d),
                weight: 0.0,
            }
        })
        .collect();
    let inv_sum: f64 = out.iter().map(|s| 1.0 / f64::from(s.pdf)).sum();
    for s in &mut out {
        s.weight = (4.0 * std::f64::consts::PI / f64::from(s.pdf) / inv_sum) as f32;
    }
    Ok(out)
}
