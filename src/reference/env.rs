//! Ground truth for dynamic shadows in image-based lighting (Colbert & Křivánek, ShaderX7 4.3,
//! and EGSR 2008): the radiance that opaque objects reflect towards the eye when an HDR
//! environment map is their only light, with *exact* ray-traced visibility in place of the
//! paper's shadow maps and spherical-harmonic visibility, integrated by Monte Carlo until it
//! converges. `EnvShadowPass` is measured against this reference.
//!
//! # The integral
//! A pixel's ray ([`Camera::ray`], through the pixel's centre) ends at its first hit p on any
//! object's triangle (either face, within the camera's far distance), where n is the triangle's
//! geometric normal turned to face the viewer and ωo = −(ray direction). A ray that hits
//! nothing is black (no background) and marked in [`EnvImage::hit`]. The reflected radiance is
//!
//! ```text
//! L_o(p, ωo) = ∫_{n·ω > 0} L(ω) · f(ωi = ω, ωo) · (n·ω) · V(p, ω) dω,
//! L(ω) = environment.radiance(Rᵀ·ω),
//! ```
//!
//! with f the object's [`Material::brdf`], R = `to_world` (map directions, z up, to world; see
//! [`EnvScene::to_world`]) and V(p, ω) = 1 if the ray from p + ε·n in direction ω meets no
//! triangle of any object, else 0. Every object casts and receives; there is no
//! interreflection (a blocked direction contributes nothing) and no emission. ε is
//! [`EnvScene::shadow_epsilon`], 10⁻⁴ of the objects' bounding-box diagonal plus 10⁻⁶ of its
//! largest coordinate, so that the hit point's rounding never puts the ray's origin behind its
//! own surface.
//!
//! # The estimator
//! Multiple importance sampling (Veach's multi-sample MIS with the power heuristic, β = 2) of
//! two strategies, one direction from each per sample, so a sample costs up to two shadow rays
//! (none where L·f·(n·ω) is zero):
//! * **Environment** ([`EnvStrategy::Environment`]): a direction ω_map from
//!   [`EnvMapSampler`] (∝ luminance, piecewise constant per texel, density p_env per
//!   steradian), turned to the world as ω = R·ω_map; a rotation keeps densities per steradian,
//!   so p_env(ω) = sampler.pdf(Rᵀ·ω). An all-black map has no sampler: then only the BRDF
//!   strategy runs (with weight 1), and the result is exactly 0.
//! * **BRDF** ([`EnvStrategy::Brdf`]): with probability p_s the specular lobe, otherwise the
//!   diffuse lobe, by cosine-weighted sampling (density (n·ω)/π). The lobes: Phong's
//!   (e + 1)/(2π)·(r·ω)^e on the hemisphere r·ω > 0 about the mirror direction r; GGX's distribution of visible
//!   normals (Heitz 2018) reflected about the sampled normal, density D(h)·G₁(ωo)/(4·(n·ωo)).
//!   The BRDF density is the mixture p_brdf = (1 − p_s)·p_diffuse + p_s·p_lobe.
//!   **Lobe probability** p_s: Lambert 0; Phong Y(specular)/(Y(albedo) + Y(specular)); GGX
//!   Y(F)/(Y(F) + Y(albedo)·(1 − Y(F))) with F = Schlick(f0, n·ωo); clamped to \[0.1, 0.9\]
//!   when both lobes are non-zero, and 0 or 1 when one of them is (Y: Rec. 709 luminance; the
//!   GGX lobe always counts as non-zero, so a GGX p_s is 1 without albedo, else in
//!   \[0.1, 0.9\]). Every direction where f·(n·ω) > 0 then has p_brdf > 0, so the BRDF
//!   strategy alone is unbiased too.
//!
//! A sample's contribution is L·f·(n·ω)·V·w/p for each strategy's direction, with
//! w_env = p_env²/(p_env² + p_brdf²) and w_brdf = p_brdf²/(p_env² + p_brdf²) (each 1 when
//! that strategy runs alone), and the estimate is the mean over the samples. Every
//! contribution needs p > 0, so no division is by zero and nothing is NaN or infinite.
//!
//! **Random numbers**: sample i of N uses the Hammersley point (i/N, Φ₂(i))
//! ([`hammersley`]) with a Cranley–Patterson rotation (a random shift modulo 1), one shift for
//! each strategy, drawn per point from `rng_state` (per pixel: from the seed and the pixel's
//! index, by SplitMix64). The estimate is unbiased for every N, converges faster than
//! independent samples, and each pixel is a pure function of (scene, pixel, options): the
//! image is bit-identical for every thread count.
//!
//! # What is exact and what is not
//! Visibility is exact (f64 Möller–Trumbore through a [`Bvh`]), the map is used exactly as
//! [`EnvironmentMap::radiance`] defines it (nearest texel: the piecewise-constant function the
//! sampler's density matches), and the BRDFs are evaluated in f64. What remains is Monte Carlo
//! noise, unbiased, which the tests measure by the spread over independent `rng_state`s (at
//! 1024 samples, 6·10⁻⁴ relative for a Lambert furnace, a few 10⁻⁴ for Phong and GGX
//! furnaces), and the f32 rounding of sampled directions (≈ 10⁻⁷ rad). One pixel is one ray
//! through its centre: no anti-aliasing. ε shifts every shadow ray's origin by
//! [`EnvScene::shadow_epsilon`]: contact shadows thinner than that are lost.
//!
//! # Cost
//! A sample costs up to two nearest-hit shadow rays through the [`Bvh`] (the hit triangle of
//! the pixel's own ray is looked up once per pixel). Measured (`tests/reference_env.rs`,
//! ignored test `time_a_128_square_render`, 2 busy cores): 128×128 at 256 samples, three boxes
//! on a plane (38 triangles) under a 512×256 [`EnvironmentMap::sky`], 2.4–4.2 s (depending on
//! the other load); 512×512 is 16 times that, 40–70 s, and 1024 samples four times more again.

use super::SplitMix64;
use super::bvh::{Bvh, moller_trumbore, unit_ray};
use crate::Error;
use crate::envmap::EnvironmentMap;
use crate::sampling::{EnvMapSampler, hammersley};
use crate::scene::{Camera, Material};
use glam::{DMat3, DVec2, DVec3, Mat3, Vec2, Vec3};
use std::f64::consts::PI;

/// The largest image side [`render_env_radiance`] accepts.
const MAX_SIDE: u32 = 16384;

/// How far from a rotation [`EnvScene::to_world`] may be: every entry of RᵀR − I within this.
const ROTATION_TOLERANCE: f32 = 1e-3;

/// One object: a triangle soup in world space with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvObject {
    /// World-space triangles; either face can be hit, and every triangle blocks light.
    pub triangles: Vec<[Vec3; 3]>,
    /// The BRDF of every triangle of the object.
    pub material: Material,
}

/// A scene for the image-based-lighting reference: a camera, an environment map as the only
/// light, the rotation that places the map in the world, and the objects (which cast and
/// receive shadows).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvScene {
    /// The pinhole camera ([`Camera::ray`] gives each pixel's ray).
    pub camera: Camera,
    /// The lat-long map, in its own z-up convention (see [`crate::envmap`]).
    pub environment: EnvironmentMap,
    /// The rotation R taking the map's z-up directions to world directions: the world
    /// direction ω sees radiance `environment.radiance(Rᵀ·ω)`. For a y-up world with the
    /// map's +z at +y, `Mat3::from_rotation_x(-FRAC_PI_2)`. Must be a rotation within 10⁻³
    /// (every entry of RᵀR − I, and det R > 0); its columns are re-orthonormalised
    /// (Gram–Schmidt, x then y) before use.
    pub to_world: Mat3,
    /// The objects (may be empty: then every pixel is black).
    pub objects: Vec<EnvObject>,
}

impl EnvScene {
    /// Checks the camera, that `to_world` is a rotation (see its docs), that every texel is
    /// finite and ≥ 0, that every material is valid ([`Material::validate`]) and that every
    /// vertex is finite.
    pub fn validate(&self) -> Result<(), Error> {
        self.camera.validate()?;
        let r = self.to_world;
        let off = (r.transpose() * r - Mat3::IDENTITY).to_cols_array();
        if !(r.is_finite()
            && off.iter().all(|e| e.abs() <= ROTATION_TOLERANCE)
            && r.determinant() > 0.0)
        {
            return Err(Error::InvalidArgument {
                name: "to_world",
                reason: format!(
                    "must be a rotation (RᵀR = I within {ROTATION_TOLERANCE}, det > 0), got {r}"
                ),
            });
        }
        if self
            .environment
            .texels()
            .iter()
            .any(|t| !(t.is_finite() && t.min_element() >= 0.0))
        {
            return Err(Error::InvalidArgument {
                name: "environment",
                reason: "every texel must be finite and ≥ 0".into(),
            });
        }
        for (k, object) in self.objects.iter().enumerate() {
            object.material.validate()?;
            if let Some(t) = object
                .triangles
                .iter()
                .position(|t| !t.iter().all(|v| v.is_finite()))
            {
                return Err(Error::InvalidArgument {
                    name: "objects",
                    reason: format!("triangle {t} of object {k} has a non-finite vertex"),
                });
            }
        }
        Ok(())
    }

    /// Every object's triangles, object by object: what the [`Bvh`] for
    /// [`env_radiance_at`] and [`EnvIntegrator::new`] is built from.
    pub fn all_triangles(&self) -> Vec<[Vec3; 3]> {
        self.objects
            .iter()
            .flat_map(|o| o.triangles.iter().copied())
            .collect()
    }

    /// ε, the distance along n by which shadow rays start off the surface:
    /// 10⁻⁴·(diagonal of the objects' bounding box) + 10⁻⁶·(its largest |coordinate|), in f64
    /// (0 without finite vertices).
    pub fn shadow_epsilon(&self) -> f64 {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for v in self
            .objects
            .iter()
            .flat_map(|o| o.triangles.iter().flatten())
        {
            if v.is_finite() {
                lo = lo.min(v.as_dvec3());
                hi = hi.max(v.as_dvec3());
            }
        }
        if lo.x > hi.x {
            return 0.0;
        }
        1e-4 * (hi - lo).length() + 1e-6 * lo.abs().max(hi.abs()).max_element()
    }

    /// `to_world` with its columns made orthonormal (Gram–Schmidt: x, then y, then z = x × y).
    fn rotation(&self) -> DMat3 {
        let r = self.to_world.as_dmat3();
        let x = r.x_axis.normalize_or(DVec3::X);
        let y = (r.y_axis - r.y_axis.dot(x) * x).normalize_or(x.any_orthonormal_vector());
        DMat3::from_cols(x, y, x.cross(y))
    }
}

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

/// Options of [`render_env_radiance`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvReferenceOptions {
    /// Samples per pixel, ≥ 1; each draws one direction per strategy. Default 1024.
    pub samples: u32,
    /// Worker threads; 0 means one per available core. The result does not depend on it.
    pub threads: usize,
    /// Seed of the per-pixel random shifts. Default 0.
    pub seed: u64,
    /// The estimator's strategies. Default [`EnvStrategy::Mis`].
    pub strategy: EnvStrategy,
}

impl Default for EnvReferenceOptions {
    fn default() -> Self {
        EnvReferenceOptions {
            samples: 1024,
            threads: 0,
            seed: 0,
            strategy: EnvStrategy::Mis,
        }
    }
}

impl EnvReferenceOptions {
    /// Checks that `samples` ≥ 1.
    pub fn validate(&self) -> Result<(), Error> {
        if self.samples == 0 {
            return Err(Error::InvalidArgument {
                name: "samples",
                reason: "must be at least 1".into(),
            });
        }
        Ok(())
    }
}

/// The reflected radiance of every pixel, and which pixels' rays hit an object.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvImage {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Reflected radiance per pixel (linear RGB), row-major, row j = 0 at the top; black where
    /// the ray hits nothing.
    pub radiance: Vec<Vec3>,
    /// Per pixel, whether its ray hit an object (same layout).
    pub hit: Vec<bool>,
}

impl EnvImage {
    /// The radiance of pixel (i, j).
    pub fn at(&self, i: u32, j: u32) -> Vec3 {
        self.radiance[(j * self.width + i) as usize]
    }
}

/// Renders the environment-lit radiance of `scene` at `width × height` (see the module docs),
/// one row at a time on `options.threads` threads. Deterministic: bit-identical for every
/// thread count, and a pure function of the scene, the size and the options.
///
/// Errors: an invalid scene ([`EnvScene::validate`]) or options
/// ([`EnvReferenceOptions::validate`]), a side outside 1..=16384, or a map the
/// [`EnvMapSampler`] refuses for its size.
pub fn render_env_radiance(
    scene: &EnvScene,
    width: u32,
    height: u32,
    options: &EnvReferenceOptions,
) -> Result<EnvImage, Error> {
    render_env_radiance_with_progress(scene, width, height, options, &|_| {})
}

/// [`render_env_radiance`], calling `progress(rows_done)` after every finished row (from
/// whichever worker thread finished it), for progress bars. The image does not depend on it.
pub fn render_env_radiance_with_progress(
    scene: &EnvScene,
    width: u32,
    height: u32,
    options: &EnvReferenceOptions,
    progress: &(dyn Fn(u32) + Sync),
) -> Result<EnvImage, Error> {
    scene.validate()?;
    options.validate()?;
    if !(1..=MAX_SIDE).contains(&width) || !(1..=MAX_SIDE).contains(&height) {
        return Err(Error::InvalidSize(format!(
            "image sides must be in 1..={MAX_SIDE}, got {width}×{height}"
        )));
    }
    let bvh = Bvh::new(&scene.all_triangles());
    let integrator = EnvIntegrator::new(scene, &bvh, options.strategy)?;
    let locator = TriangleLocator::new(scene);
    let shade = |i: u32, j: u32| -> (Vec3, bool) {
        let (origin, dir, t_far) = scene.camera.ray(i, j, width, height);
        let Some((o, d)) = unit_ray(origin, dir) else {
            return (Vec3::ZERO, false);
        };
        let Some(t) = bvh.first_hit_f64(o, d, f64::from(t_far)) else {
            return (Vec3::ZERO, false);
        };
        let (object, normal) = locator.find(o, d, t);
        let n = if normal.dot(d) > 0.0 { -normal } else { normal };
        let index = u64::from(j) * u64::from(width) + u64::from(i);
        let rng_state = SplitMix64::hash(options.seed ^ SplitMix64::hash(index));
        let material = &scene.objects[object].material;
        let l = integrator.estimate(o + t * d, n, -d, material, options.samples, rng_state);
        (to_f32(l), true)
    };

    let rows = super::parallel_rows(
        height,
        options.threads,
        |j| (0..width).map(|i| shade(i, j)).collect::<Vec<_>>(),
        progress,
    );
    let (radiance, hit) = rows.into_iter().flatten().unzip();
    let image = EnvImage {
        width,
        height,
        radiance,
        hit,
    };
    Ok(image)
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
    fn estimate(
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

/// The BRDF-sampling distribution at one point: a diffuse (cosine) lobe and a specular lobe,
/// the latter chosen with probability `p_spec`.
struct Lobes {
    n: DVec3,
    /// Tangent and bitangent completing n to an orthonormal frame.
    frame: (DVec3, DVec3),
    wo: DVec3,
    p_spec: f64,
    specular: Specular,
}

/// The specular lobe to sample.
enum Specular {
    None,
    /// (e + 1)/(2π)·max(0, r·ω)^e around the mirror direction r.
    Phong {
        r: DVec3,
        exponent: f64,
    },
    /// GGX visible normals with α = roughness².
    Ggx {
        alpha: f64,
    },
}

impl Lobes {
    fn new(material: &Material, n: DVec3, wo: DVec3) -> Lobes {
        let cos_o = n.dot(wo);
        let (p_spec, specular) = match *material {
            Material::Lambert { .. } => (0.0, Specular::None),
            Material::Phong {
                albedo,
                specular,
                exponent,
            } => {
                let (s, d) = (luminance(specular.as_dvec3()), luminance(albedo.as_dvec3()));
                let lobe = Specular::Phong {
                    r: (2.0 * cos_o * n - wo).normalize(),
                    exponent: f64::from(exponent),
                };
                (lobe_probability(s, d), lobe)
            }
            Material::Ggx {
                albedo,
                f0,
                roughness,
            } => {
                let f0 = f0.as_dvec3();
                let fresnel = f0 + (DVec3::ONE - f0) * (1.0 - cos_o.clamp(0.0, 1.0)).powi(5);
                let s = luminance(fresnel);
                let d = luminance(albedo.as_dvec3()) * (1.0 - s);
                // The GGX lobe is never identically zero (F > 0 away from ωi·h = 1).
                let p = if albedo == Vec3::ZERO {
                    1.0
                } else {
                    lobe_probability(s.max(f64::MIN_POSITIVE), d)
                };
                let alpha = f64::from(roughness) * f64::from(roughness);
                (p, Specular::Ggx { alpha })
            }
        };
        Lobes {
            n,
            frame: orthonormal_basis(n),
            wo,
            p_spec,
            specular,
        }
    }

    /// The local frame's coordinates of world direction `w` (z along n).
    fn to_local(&self, w: DVec3) -> DVec3 {
        DVec3::new(w.dot(self.frame.0), w.dot(self.frame.1), w.dot(self.n))
    }

    fn to_world(&self, v: DVec3) -> DVec3 {
        v.x * self.frame.0 + v.y * self.frame.1 + v.z * self.n
    }

    /// A direction from the mixture, from u ∈ \[0,1)²: u.x < p_spec picks the specular lobe
    /// and is stretched back to \[0, 1). `None` where the lobe gives no direction.
    fn sample(&self, u: DVec2) -> Option<DVec3> {
        let below_one = 1.0 - f64::EPSILON / 2.0;
        if u.x < self.p_spec {
            let u = DVec2::new((u.x / self.p_spec).min(below_one), u.y);
            match self.specular {
                Specular::None => None,
                Specular::Phong { r, exponent } => {
                    // cos α = (1 − u₁)^(1/(e+1)) > 0: density (e + 1)/(2π)·cos^e α about r.
                    let cos_a = (1.0 - u.x).powf(1.0 / (exponent + 1.0));
                    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                    let (s, c) = (2.0 * PI * u.y).sin_cos();
                    let (t, b) = orthonormal_basis(r);
                    Some((sin_a * c * t + sin_a * s * b + cos_a * r).normalize())
                }
                Specular::Ggx { alpha } => {
                    let m = sample_ggx_vnd(self.to_local(self.wo), alpha, u)?;
                    let m = self.to_world(m);
                    let w = 2.0 * self.wo.dot(m) * m - self.wo;
                    Some(w.normalize_or_zero()).filter(|w| *w != DVec3::ZERO)
                }
            }
        } else {
            let u = DVec2::new(
                ((u.x - self.p_spec) / (1.0 - self.p_spec)).min(below_one),
                u.y,
            );
            // Malley: uniform on the disc, lifted to the hemisphere; density cos θ/π.
            let r = u.x.sqrt();
            let (s, c) = (2.0 * PI * u.y).sin_cos();
            let local = DVec3::new(r * c, r * s, (1.0 - u.x).max(0.0).sqrt());
            Some(self.to_world(local).normalize())
        }
    }

    /// The mixture's density per steradian at unit direction `w` (the whole sphere: directions
    /// below the surface that a lobe can produce count too).
    fn pdf(&self, w: DVec3) -> f64 {
        let diffuse = w.dot(self.n).max(0.0) / PI;
        let lobe = match self.specular {
            Specular::None => 0.0,
            Specular::Phong { r, exponent } => {
                let c = r.dot(w);
                if c > 0.0 {
                    (exponent + 1.0) / (2.0 * PI) * c.powf(exponent)
                } else {
                    0.0
                }
            }
            Specular::Ggx { alpha } => self.ggx_pdf(w, alpha),
        };
        (1.0 - self.p_spec) * diffuse + self.p_spec * lobe
    }

    /// The density of reflecting ωo about a visible normal h: D_ωo(h)/(4·ωo·h) with
    /// D_ωo(h) = G₁(ωo)·max(0, ωo·h)·D(h)/(n·ωo), i.e. D(h)/(2·((n·ωo) + √(α² + (1 − α²)(n·ωo)²))).
    fn ggx_pdf(&self, w: DVec3, alpha: f64) -> f64 {
        let h = (w + self.wo).normalize_or_zero();
        let cos_h = h.dot(self.n);
        if cos_h <= 0.0 || h.dot(self.wo) <= 0.0 {
            return 0.0;
        }
        let a2 = alpha * alpha;
        let sin2_h = self.n.cross(h).length_squared();
        let denom = cos_h * cos_h * a2 + sin2_h;
        let d = a2 / (PI * denom * denom);
        let cos_o = self.n.dot(self.wo);
        d / (2.0 * (cos_o + (a2 + (1.0 - a2) * cos_o * cos_o).sqrt()))
    }
}

/// A GGX visible normal in the local frame (z = n) for the local view direction `v`
/// (Heitz 2018, "Sampling the GGX distribution of visible normals"), isotropic α.
fn sample_ggx_vnd(v: DVec3, alpha: f64, u: DVec2) -> Option<DVec3> {
    // The view direction in the hemisphere configuration (α stretched to 1).
    let vh = DVec3::new(alpha * v.x, alpha * v.y, v.z).normalize_or_zero();
    if vh == DVec3::ZERO {
        return None;
    }
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    // A point on the projected half disc.
    let r = u.x.sqrt();
    let (s, c) = (2.0 * PI * u.y).sin_cos();
    let p1 = r * c;
    let mut p2 = r * s;
    let blend = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - blend) * (1.0 - p1 * p1).max(0.0).sqrt() + blend * p2;
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    // Back to the ellipsoid configuration.
    let m = DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize_or_zero();
    (m != DVec3::ZERO).then_some(m)
}

/// The specular lobe's probability from the lobes' luminance weights `s` and `d`: s/(s + d)
/// clamped to \[0.1, 0.9\] when both are positive; 0 without a specular weight, 1 without a
/// diffuse one, ½ when both are zero (then f ≡ 0).
fn lobe_probability(s: f64, d: f64) -> f64 {
    match (s > 0.0, d > 0.0) {
        (true, true) => (s / (s + d)).clamp(0.1, 0.9),
        (true, false) => 1.0,
        (false, true) => 0.0,
        (false, false) => 0.5,
    }
}

/// Rec. 709 luminance.
fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Tangent and bitangent completing the unit vector `n` to a right-handed orthonormal frame
/// (Duff et al. 2017).
fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// An estimate as f32, saturating at `f32::MAX` (only a map near f32's own limit gets there).
fn to_f32(l: DVec3) -> Vec3 {
    l.min(DVec3::splat(f64::from(f32::MAX))).as_vec3()
}

/// Which triangle (and object) a [`Bvh`] hit belongs to: the [`Bvh`] reports only distances,
/// so the hit is looked up again among the triangles near it. Triangles are grouped into
/// spatial clusters of at most [`CLUSTER_SIZE`] (median splits along the widest axis); the
/// clusters whose padded box holds the hit point are searched by the same f64
/// Möller–Trumbore the [`Bvh`] runs, so the hit triangle reproduces the hit distance bit for
/// bit.
struct TriangleLocator {
    /// (triangle, object index), in cluster order.
    triangles: Vec<([DVec3; 3], usize)>,
    /// (min, max, range into `triangles`).
    clusters: Vec<(DVec3, DVec3, std::ops::Range<usize>)>,
}

/// Triangles per [`TriangleLocator`] cluster.
const CLUSTER_SIZE: usize = 16;

impl TriangleLocator {
    fn new(scene: &EnvScene) -> TriangleLocator {
        let mut triangles: Vec<([DVec3; 3], usize)> = scene
            .objects
            .iter()
            .enumerate()
            .flat_map(|(k, o)| {
                o.triangles
                    .iter()
                    .map(move |t| (t.map(|v| v.as_dvec3()), k))
            })
            .filter(|(t, _)| t.iter().all(|v| v.is_finite()))
            .collect();
        let mut clusters = Vec::new();
        Self::split(&mut triangles, 0, &mut clusters);
        TriangleLocator {
            triangles,
            clusters,
        }
    }

    fn split(
        items: &mut [([DVec3; 3], usize)],
        offset: usize,
        clusters: &mut Vec<(DVec3, DVec3, std::ops::Range<usize>)>,
    ) {
        if items.is_empty() {
            return;
        }
        let (lo, hi) = items.iter().flat_map(|(t, _)| t.iter()).fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        if items.len() <= CLUSTER_SIZE {
            let pad = 1e-9 * (hi - lo).length().max(lo.abs().max(hi.abs()).max_element()) + 1e-300;
            clusters.push((lo - pad, hi + pad, offset..offset + items.len()));
            return;
        }
        let e = hi - lo;
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let centroid = |t: &[DVec3; 3]| t[0][axis] + t[1][axis] + t[2][axis];
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| centroid(&a.0).total_cmp(&centroid(&b.0)));
        let (left, right) = items.split_at_mut(mid);
        Self::split(left, offset, clusters);
        Self::split(right, offset + mid, clusters);
    }

    /// The object and the unit geometric normal (v₁ − v₀) × (v₂ − v₀) of the triangle that the
    /// ray o + t·d (d unit) hits at `t`: the triangle whose hit distance is closest to `t`
    /// (equal, for the triangle the [`Bvh`] found), the first in cluster order on ties.
    fn find(&self, o: DVec3, d: DVec3, t: f64) -> (usize, DVec3) {
        let p = o + t * d;
        // (gap to `t`, index) of the closest hit so far.
        let consider = |best: Option<(f64, usize)>, k: usize| match moller_trumbore(
            o,
            d,
            &self.triangles[k].0,
        ) {
            Some(tk) if best.is_none_or(|(g, _)| (tk - t).abs() < g) => Some(((tk - t).abs(), k)),
            _ => best,
        };
        let mut best = self
            .clusters
            .iter()
            .filter(|(lo, hi, _)| p.cmpge(*lo).all() && p.cmple(*hi).all())
            .flat_map(|(_, _, range)| range.clone())
            .fold(None, consider);
        if best.is_none() {
            // Not reached when `t` comes from a Bvh over the same triangles; a backstop.
            best = (0..self.triangles.len()).fold(None, consider);
        }
        let k = best.map_or(0, |(_, k)| k);
        let Some(([a, b, c], object)) = self.triangles.get(k).copied() else {
            return (0, DVec3::Z);
        };
        (object, (b - a).cross(c - a).normalize_or(DVec3::Z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ∫ p_brdf dω over the sphere by a midpoint rule in (cos θ, φ) about `axis`, fine enough
    /// for lobes a few degrees wide.
    fn integrate_pdf(lobes: &Lobes, axis: DVec3) -> f64 {
        let (t, b) = orthonormal_basis(axis);
        let (nz, nphi) = (4000, 256);
        let mut sum = 0.0;
        for i in 0..nz {
            // Denser near the axis: cos θ = 1 − 2·s², s uniform.
            let (s0, s1) = (i as f64 / nz as f64, (i + 1) as f64 / nz as f64);
            let (z0, z1) = (1.0 - 2.0 * s0 * s0, 1.0 - 2.0 * s1 * s1);
            let z = 0.5 * (z0 + z1);
            let r = (1.0 - z * z).max(0.0).sqrt();
            for k in 0..nphi {
                let phi = 2.0 * PI * (k as f64 + 0.5) / nphi as f64;
                let w = r * phi.cos() * t + r * phi.sin() * b + z * axis;
                sum += lobes.pdf(w) * (z0 - z1) * 2.0 * PI / nphi as f64;
            }
        }
        sum
    }

    #[test]
    fn brdf_sampling_densities_integrate_to_one() {
        let n = DVec3::new(0.2, 0.9, -0.3).normalize();
        let wo = DVec3::new(-0.6, 0.7, 0.2).normalize();
        let materials = [
            Material::Lambert {
                albedo: Vec3::splat(0.5),
            },
            Material::Phong {
                albedo: Vec3::splat(0.5),
                specular: Vec3::splat(0.3),
                exponent: 0.0,
            },
            Material::Phong {
                albedo: Vec3::ZERO,
                specular: Vec3::splat(0.3),
                exponent: 200.0,
            },
            Material::Ggx {
                albedo: Vec3::splat(0.5),
                f0: Vec3::splat(0.04),
                roughness: 1.0,
            },
            Material::Ggx {
                albedo: Vec3::ZERO,
                f0: Vec3::ONE,
                roughness: 0.3,
            },
        ];
        for m in materials {
            let lobes = Lobes::new(&m, n, wo);
            let axis = match lobes.specular {
                Specular::Phong { r, .. } if lobes.p_spec == 1.0 => r,
                _ => n,
            };
            let total = integrate_pdf(&lobes, axis);
            assert!((total - 1.0).abs() < 2e-3, "{m:?}: {total}");
            // Every sampled direction has a positive density.
            for i in 0..256 {
                let u = hammersley(i, 256).as_dvec2();
                if let Some(w) = lobes.sample(u) {
                    assert!((w.length() - 1.0).abs() < 1e-12);
                    assert!(lobes.pdf(w) > 0.0, "{m:?} {u}");
                }
            }
        }
    }

    #[test]
    fn lobe_probabilities_follow_the_documented_rule() {
        let n = DVec3::Z;
        let p = |m: Material| Lobes::new(&m, n, n).p_spec;
        let phong = |a: f32, s: f32| Material::Phong {
            albedo: Vec3::splat(a),
            specular: Vec3::splat(s),
            exponent: 10.0,
        };
        assert_eq!(p(phong(0.5, 0.0)), 0.0);
        assert_eq!(p(phong(0.0, 0.5)), 1.0);
        assert!((p(phong(0.3, 0.1)) - 0.25).abs() < 1e-7);
        assert_eq!(p(phong(1.0, 0.01)), 0.1);
        let ggx = |a: f32, f0: f32| Material::Ggx {
            albedo: Vec3::splat(a),
            f0: Vec3::splat(f0),
            roughness: 0.5,
        };
        assert_eq!(p(ggx(0.0, 0.0)), 1.0);
        // At normal view F = f0: 0.5/(0.5 + 0.6·0.5).
        assert!((p(ggx(0.6, 0.5)) - 0.625).abs() < 1e-7);
        assert_eq!(p(ggx(0.6, 0.0)), 0.1);
    }

    #[test]
    fn the_locator_finds_the_triangle_the_bvh_hits() {
        // Many small triangles in two objects; every hit must come back with its own normal.
        let mut state = SplitMix64::new(17);
        state.next_u64();
        let mut objects = Vec::new();
        for k in 0..2 {
            let mut triangles = Vec::new();
            for _ in 0..300 {
                let c = DVec3::new(state.next_f64(), state.next_f64(), state.next_f64()) * 4.0;
                let v = |s: &mut SplitMix64| {
                    (c + DVec3::new(s.next_f64(), s.next_f64(), s.next_f64()) * 0.5).as_vec3()
                };
                triangles.push([v(&mut state), v(&mut state), v(&mut state)]);
            }
            objects.push(EnvObject {
                triangles,
                material: Material::Lambert {
                    albedo: Vec3::splat(0.1 * k as f32),
                },
            });
        }
        let scene = EnvScene {
            camera: Camera {
                eye: Vec3::new(2.0, 2.0, -6.0),
                target: Vec3::splat(2.0),
                up: Vec3::Y,
                fov_y_deg: 60.0,
                near: 0.1,
                far: 100.0,
            },
            environment: EnvironmentMap::constant(4, 2, Vec3::ONE),
            to_world: Mat3::IDENTITY,
            objects,
        };
        let all = scene.all_triangles();
        let bvh = Bvh::new(&all);
        let locator = TriangleLocator::new(&scene);
        let mut hits = 0;
        for j in 0..40 {
            for i in 0..40 {
                let (o, d, t_far) = scene.camera.ray(i, j, 40, 40);
                let (o, d) = unit_ray(o, d).unwrap();
                let Some(t) = bvh.first_hit_f64(o, d, f64::from(t_far)) else {
                    continue;
                };
                hits += 1;
                // Brute force: the nearest triangle, in scene order.
                let (k, _) = all
                    .iter()
                    .enumerate()
                    .filter_map(|(k, tri)| {
                        moller_trumbore(o, d, &tri.map(|v| v.as_dvec3()))
                            .filter(|&tk| tk > 0.0)
                            .map(|tk| (k, tk))
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                let [a, b, c] = all[k].map(|v| v.as_dvec3());
                let normal = (b - a).cross(c - a).normalize();
                let (object, found) = locator.find(o, d, t);
                assert_eq!(object, k / 300);
                assert!(found.cross(normal).length() < 1e-9, "{found} vs {normal}");
            }
        }
        assert!(hits > 100, "{hits}");
    }
}
