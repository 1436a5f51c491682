//! What `EnvShadowPass::record` encodes for a prepared frame: the plain-data [`Recording`]
//! that `prepare` builds from the frame's plan (shadow-map draws, visibility dispatches,
//! receiver draws), so that `record` only reads it.

use super::EnvFrame;
use super::EnvShadowConfig;
use super::plan::{EnvShadowPlan, FramePlan, MeshFacts};
use super::stages::shade::{MaterialTextures, ShadeDraw, ShadeKey};
use super::stages::shadow_maps::{ShadowDraws, ShadowMapKey};
use super::stages::visibility::VisibilityDispatch;
use super::uniforms::STRIDE;
use crate::scene::DepthConvention;

/// What `record` encodes for the prepared frame: plain data, decided by `prepare`.
pub(crate) struct Recording {
    pub plan: EnvShadowPlan,
    /// The size of the caller's targets.
    pub size: (u32, u32),
    pub shadow_key: ShadowMapKey,
    pub shadow: ShadowDraws,
    /// Only the receivers whose visibility runs (empty when it is kept or skipped).
    pub visibility: Vec<VisibilityDispatch>,
    pub draws: Vec<ShadeDraw>,
    /// The caller's depth convention (the shading pass's depth clear).
    pub depth: DepthConvention,
}

impl Recording {
    /// The recording of `decided` for `frame` (the uniforms packed at [`STRIDE`] per entry, in
    /// the plan's order; `materials` per draw).
    pub fn new(
        decided: &FramePlan,
        frame: &EnvFrame<'_>,
        mesh_facts: &[MeshFacts],
        config: &EnvShadowConfig,
        materials: &[MaterialTextures],
        shadow_key: ShadowMapKey,
    ) -> Recording {
        let visibility = if decided.run_visibility {
            decided
                .visibility
                .iter()
                .enumerate()
                .filter(|(k, _)| decided.rerun[*k])
                .map(|(k, job)| {
                    let facts = &mesh_facts[job.mesh];
                    VisibilityDispatch {
                        mesh: job.mesh,
                        params_offset: (k as u64 * STRIDE) as u32,
                        invocations: facts.visibility_points(),
                        atlas_instance: (facts.atlas > 0).then_some(job.instance),
                    }
                })
                .collect()
        } else {
            Vec::new()
        };
        let draws = decided
            .draws
            .iter()
            .zip(materials)
            .enumerate()
            .map(|(k, (d, textures))| ShadeDraw {
                mesh: d.mesh,
                instance: d.instance as u32,
                offset: (k as u64 * STRIDE) as u32,
                key: ShadeKey::new(d.shader, config, frame.camera.depth_convention()),
                textures: *textures,
            })
            .collect();
        let shadow = if decided.run_shadow_maps {
            let work = &decided.shadow_work;
            let draws = |casters: &[usize]| -> Vec<(usize, u32)> {
                casters
                    .iter()
                    .map(|&i| (frame.instances[i].caster_mesh().0 as usize, i as u32))
                    .collect()
            };
            ShadowDraws {
                layers: decided.plan.directions,
                bake: draws(&work.bake_static),
                copy_static: work.copy_static,
                casters: draws(&work.draw),
            }
        } else {
            ShadowDraws::default()
        };
        Recording {
            plan: decided.plan.clone(),
            size: frame.size,
            shadow_key,
            shadow,
            visibility,
            draws,
            depth: frame.camera.depth_convention(),
        }
    }
}
