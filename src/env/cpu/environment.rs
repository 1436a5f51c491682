//! CPU twin of the environment upload and of how `shaders/env/shade.wgsl` samples it: the
//! mip chain rounded to f16 (saturating at 65504), bilinear within a level, linear between.

use super::lighting::latlong_bilinear;
use crate::scene::EnvironmentMap;
use glam::Vec3;

/// The largest radiance the mip-mapped environment copy holds (f16).
pub const ENV_TEXTURE_MAX: f32 = 65504.0;

/// The mip-mapped environment as the GPU samples it: f16-rounded levels, bilinear within a
/// level (φ wraps, θ clamps), linear between levels.
#[derive(Clone, Debug)]
pub struct EnvMips {
    levels: Vec<EnvironmentMap>,
}

impl EnvMips {
    /// The mip chain of `env`, each texel rounded to f16 and clamped to [`ENV_TEXTURE_MAX`].
    pub fn new(env: &EnvironmentMap) -> EnvMips {
        let levels = env
            .mip_chain()
            .into_iter()
            .map(|m| {
                let texels = m
                    .texels()
                    .iter()
                    .map(|t| {
                        Vec3::from(t.to_array().map(|c| {
                            crate::f16::f16_to_f32(crate::f16::f32_to_f16(c.min(ENV_TEXTURE_MAX)))
                        }))
                    })
                    .collect();
                EnvironmentMap::new(m.width(), m.height(), texels).unwrap_or(m)
            })
            .collect();
        EnvMips { levels }
    }

    /// The levels, 0 first.
    pub fn levels(&self) -> &[EnvironmentMap] {
        &self.levels
    }

    /// The largest level index.
    pub fn max_level(&self) -> f32 {
        (self.levels.len() - 1) as f32
    }

    /// Trilinear lookup in map direction `d` at level `level`.
    pub fn sample(&self, d: Vec3, level: f32) -> Vec3 {
        let level = level.clamp(0.0, self.max_level());
        let l0 = level.floor() as usize;
        let l1 = (l0 + 1).min(self.levels.len() - 1);
        let f = level - l0 as f32;
        let bilinear = |m: &EnvironmentMap| {
            let (cells, weights) = latlong_bilinear(d, (m.width(), m.height()));
            cells
                .iter()
                .zip(weights)
                .map(|(c, w)| m.texels()[*c] * w)
                .sum::<Vec3>()
        };
        bilinear(&self.levels[l0]) * (1.0 - f) + bilinear(&self.levels[l1]) * f
    }

    /// The FIS level for a sample of density `pdf` among `samples`, at map direction `d`
    /// ([`EnvironmentMap::fis_level`] on level 0).
    pub fn fis_level(&self, d: Vec3, pdf: f32, samples: u32) -> f32 {
        self.levels[0].fis_level(d, pdf, samples, self.max_level())
    }
}
