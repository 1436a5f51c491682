//! The estimator of L_o at one surface point: multiple importance sampling of the environment
//! map and the BRDF with the power heuristic, over Cranley–Patterson-rotated Hammersley points,
//! with exact shadow rays through a [`Bvh`] (see the module docs of [`super`]).

use super::super::SplitMix64;
use super::lobes::Lobes;
use super::scene::EnvScene;
use crate::Error;
use crate::envmap::EnvironmentMap;
use crate::reference::bvh::Bvh;
use crate::sampling::{EnvMapSampler, hammersley};
use crate::scene::Material;
use glam::{DMat3, DVec2, DVec3, Vec2, Vec3};

/// Which sampling strategies the estimator combines (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EnvStrategy {
    /// Both, combined by the power heuristic: the reference.
    #[default]
    Mis,
    /// Environment-map importance sampling alone (noisy for sharp lobes; an unbiased check).
    Environment,
    /// BRDF sampling alone (noisy for small bright lights; an unbiased check).
    Brdf,
}
/// The MIS estimate of L_o at one surface point (see the module docs), with `samples` samples
/// whose random shifts come from `rng_state`: `p` the point, `n` its normal (on the side of
/// the viewer), `wo` the direction to the viewer, `bvh` built from
/// [`scene.all_triangles()`](EnvScene::all_triangles) (or any triangles that should block).
///
/// A convenience for tests: it builds the [`EnvMapSampler`] (O(map size)) on every call, and
/// does not validate the scene; use [`EnvIntegrator`] for many points or another strategy.
/// Zero for `samples == 0`, a zero or non-finite `p`, `n` or `wo`, or n·ωo ≤ 0. A map the
/// sampler refuses (all black, or too large) is sampled through the BRDF only.
#[allow(clippy::too_many_arguments)] // The signature the tests and the pass's checks share.
pub fn env_radiance_at(
    scene: &EnvScene,
    bvh: &Bvh,
    p: Vec3,
    n: Vec3,
    wo: Vec3,
    material: &Material,
    samples: u32,
    rng_state: u64,
) -> Vec3 {
    EnvIntegrator::prepare(scene, bvh, EnvStrategy::Mis)
        .radiance_at(p, n, wo, material, samples, rng_state)
}

/// The estimator of the module docs, prepared once for a scene: its environment sampler, its
/// rotation, its shadow ε and the [`Bvh`] that shadow rays are cast against.
#[derive(Debug)]
pub struct EnvIntegrator<'a> {
    environment: &'a EnvironmentMap,
    bvh: &'a Bvh,
    sampler: Option<EnvMapSampler>,
    to_world: DMat3,
    to_map: DMat3,
    epsilon: f64,
    strategy: EnvStrategy,
}

impl<'a> EnvIntegrator<'a> {
    /// Validates `scene` ([`EnvScene::validate`]) and prepares the estimator. `bvh` holds what
    /// blocks light (normally built from [`EnvScene::all_triangles`]). Errors: an invalid scene,
    /// or a map that [`EnvMapSampler::new`] refuses other than for being all black (which has
    /// no sampler: the BRDF strategy alone then gives exactly 0).
    pub fn new(
        scene: &'a EnvScene,
        bvh: &'a Bvh,
        strategy: EnvStrategy,
    ) -> Result<EnvIntegrator<'a>, Error> {
        scene.validate()?;
        let sampler = environment_sampler(&scene.environment).transpose()?;
        Ok(Self::with_sampler(scene, bvh, strategy, sampler))
    }

    /// The estimator without validation; a map the sampler refuses has no sampler.
    fn prepare(scene: &'a EnvScene, bvh: &'a Bvh, strategy: EnvStrategy) -> EnvIntegrator<'a> {
        let sampler = environment_sampler(&scene.environment).and_then(Result::ok);
        Self::with_sampler(scene, bvh, strategy, sampler)
    }

    fn with_sampler(
        scene: &'a EnvScene,
        bvh: &'a Bvh,
        strategy: EnvStrategy,
        sampler: Option<EnvMapSampler>,
    ) -> EnvIntegrator<'a> {
        let to_world = scene.rotation();
        EnvIntegrator {
            environment: &scene.environment,
            bvh,
            sampler,
            to_world,
            to_map: to_world.transpose(),
            epsilon: scene.shadow_epsilon(),
            strategy,
        }
    }

    /// The strategy this estimator uses.
    pub fn strategy(&self) -> EnvStrategy {
        self.strategy
    }

    /// The estimate of L_o at point `p` with normal `n` (on the viewer's side), towards `wo`,
    /// for `material`, from `samples` samples whose random shifts come from `rng_state`. See
    /// [`env_radiance_at`] for the degenerate cases (all give zero).
    pub fn radiance_at(
        &self,
        p: Vec3,
        n: Vec3,
        wo: Vec3,
        material: &Material,
        samples: u32,
        rng_state: u64,
    ) -> Vec3 {
        to_f32(self.estimate(
            p.as_dvec3(),
            n.as_dvec3(),
            wo.as_dvec3(),
            material,
            samples,
            rng_state,
        ))
    }

    /// [`EnvIntegrator::radiance_at`] in f64.
    pub(super) fn estimate(
        &self,
        p: DVec3,
        n: DVec3,
        wo: DVec3,
        material: &Material,
        samples: u32,
        rng_state: u64,
    ) -> DVec3 {
        let (n, wo) = (n.normalize_or_zero(), wo.normalize_or_zero());
        if samples == 0 || !p.is_finite() || n == DVec3::ZERO || wo == DVec3::ZERO {
            return DVec3::ZERO;
        }
        let cos_o = n.dot(wo);
        if cos_o <= 0.0 {
            return DVec3::ZERO;
        }
        let lobes = Lobes::new(material, n, wo);
        let origin = p + self.epsilon * n;
        let visible = |w: DVec3| self.bvh.first_hit_f64(origin, w, f64::INFINITY).is_none();
        let (use_env, use_brdf) = match (self.strategy, &self.sampler) {
            (_, None) => (false, self.strategy != EnvStrategy::Environment),
            (EnvStrategy::Mis, Some(_)) => (true, true),
            (EnvStrategy::Environment, Some(_)) => (true, false),
            (EnvStrategy::Brdf, Some(_)) => (false, true),
        };
        let mis = use_env && use_brdf;
        // One Cranley–Patterson shift per strategy.
        // The stream seeded with `rng_state`, past its first value (`SplitMix64::hash` of
        // `rng_state`, skipped: the shifts have always been drawn from the second value on,
        // and the cached references depend on them).
        let mut rng = SplitMix64::new(rng_state);
        rng.next_u64();
        let mut shift = || DVec2::new(rng.next_f64(), rng.next_f64());
        let (shift_env, shift_brdf) = (shift(), shift());
        let mut sum = DVec3::ZERO;
        for i in 0..samples {
            let h = hammersley(i, samples).as_dvec2();
            if let (true, Some(sampler)) = (use_env, &self.sampler) {
                let u = (h + shift_env).fract();
                let (dir_map, pdf_env) = sampler.sample(Vec2::new(u.x as f32, u.y as f32));
                let pdf_env = f64::from(pdf_env);
                let w = (self.to_world * dir_map.as_dvec3()).normalize_or_zero();
                let cos_i = n.dot(w);
                if cos_i > 0.0 && pdf_env > 0.0 {
                    let value = self.environment.radiance(dir_map).as_dvec3()
                        * material.brdf_f64(n, w, wo)
                        * cos_i;
                    if value != DVec3::ZERO {
                        let weight = if mis {
                            power_heuristic(pdf_env, lobes.pdf(w))
                        } else {
                            1.0
                        };
                        if weight > 0.0 && visible(w) {
                            sum += value * (weight / pdf_env);
                        }
                    }
                }
            }
            if use_brdf {
                let u = (h + shift_brdf).fract();
                if let Some(w) = lobes.sample(u) {
                    let cos_i = n.dot(w);
                    let pdf_brdf = lobes.pdf(w);
                    if cos_i > 0.0 && pdf_brdf > 0.0 && pdf_brdf.is_finite() {
                        let dir_map = (self.to_map * w).as_vec3();
                        let value = self.environment.radiance(dir_map).as_dvec3()
                            * material.brdf_f64(n, w, wo)
                            * cos_i;
                        if value != DVec3::ZERO {
                            let weight = match (&self.sampler, mis) {
                                (Some(sampler), true) => {
                                    power_heuristic(pdf_brdf, f64::from(sampler.pdf(dir_map)))
                                }
                                _ => 1.0,
                            };
                            if weight > 0.0 && visible(w) {
                                sum += value * (weight / pdf_brdf);
                            }
                        }
                    }
                }
            }
        }
        sum / f64::from(samples)
    }
}

/// The map's importance sampler: `None` for an all-black map (nothing to sample), else what
/// [`EnvMapSampler::new`] says.
fn environment_sampler(env: &EnvironmentMap) -> Option<Result<EnvMapSampler, Error>> {
    env.texels().iter().any(|t| *t != Vec3::ZERO).then(|| {
        EnvMapSampler::new(
            &env.rgb_floats(),
            env.width() as usize,
            env.height() as usize,
        )
    })
}

/// The power heuristic (β = 2) weight of a strategy of density `a` against one of density `b`:
/// a²/(a² + b²), written as 1/(1 + (b/a)²) so that huge densities do not overflow.
fn power_heuristic(a: f64, b: f64) -> f64 {
    if a > 0.0 {
        let r = b / a;
        1.0 / (1.0 + r * r)
    } else {
        0.0
    }
}
/// An estimate as f32, saturating at `f32::MAX` (only a map near f32's own limit gets there).
pub(super) fn to_f32(l: DVec3) -> Vec3 {
    l.min(DVec3::splat(f64::from(f32::MAX))).as_vec3()
}
