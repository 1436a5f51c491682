//! Ground truth for dynamic shadows in image-based lighting (Colbert & Křivánek, ShaderX7 4.3,
//! and EGSR 2008): the radiance that opaque objects reflect towards the eye when an HDR
//! environment map is their only light, with *exact* ray-traced visibility in place of the
//! paper's shadow maps and spherical-harmonic visibility, integrated by Monte Carlo until it
//! converges. `EnvShadowPass` is measured against this reference.
//!
//! # The integral
//! A pixel's ray ([`Camera::ray`], through the pixel's centre) ends at its first hit p on any
//! object's triangle (either face, within the camera's far distance), where n is the triangle's
//! shading normal ([`EnvObject::normals`] interpolated at p; its geometric normal where the
//! object has none) turned to the viewer's side of the triangle, and ωo = −(ray direction). A ray that hits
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
//!
//! # Files
//! - [`scene`]: the scene ([`EnvScene`], [`EnvObject`]) and its checks.
//! - [`integrator`]: the MIS estimator at one surface point ([`EnvIntegrator`],
//!   [`env_radiance_at`], [`EnvStrategy`]).
//! - [`lobes`]: the BRDF-sampling distribution (diffuse and specular lobes, their densities).
//! - [`locator`]: which triangle and object a [`Bvh`] hit belongs to.
//! - this file: the options, the image and the render of every pixel, and the per-pixel random
//!   numbers (SplitMix64).

mod integrator;
mod lobes;
mod locator;
mod scene;

pub use integrator::{EnvIntegrator, EnvStrategy, env_radiance_at};
pub use scene::{EnvObject, EnvScene};

use super::SplitMix64;
use super::bvh::{Bvh, unit_ray};
use crate::Error;
use glam::Vec3;
use integrator::to_f32;
use locator::TriangleLocator;
// Named only in the docs above.
#[cfg(doc)]
use crate::{
    envmap::EnvironmentMap,
    sampling::{EnvMapSampler, hammersley},
    scene::{Camera, Material},
};

/// The largest image side [`render_env_radiance`] accepts.
const MAX_SIDE: u32 = 16384;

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
    render_env_radiance_inner(scene, width, height, options, progress, &|i, j| {
        scene.camera.ray(i, j, width, height)
    })
}

/// [`render_env_radiance`] with pixel (i, j)'s ray given by `ray(i, j)` (origin, unit
/// direction, the distance at which it ends if it hits nothing) in place of
/// [`Camera::ray`](crate::scene::Camera::ray): for cameras a look-at [`Camera`](crate::scene::Camera)
/// cannot express (an engine's jittered or off-axis projection). `scene.camera` is validated
/// but not otherwise read.
///
/// Errors: those of [`render_env_radiance`].
pub fn render_env_radiance_for_rays(
    scene: &EnvScene,
    width: u32,
    height: u32,
    options: &EnvReferenceOptions,
    ray: &(dyn Fn(u32, u32) -> (Vec3, Vec3, f32) + Sync),
) -> Result<EnvImage, Error> {
    render_env_radiance_inner(scene, width, height, options, &|_| {}, ray)
}

fn render_env_radiance_inner(
    scene: &EnvScene,
    width: u32,
    height: u32,
    options: &EnvReferenceOptions,
    progress: &(dyn Fn(u32) + Sync),
    ray: &(dyn Fn(u32, u32) -> (Vec3, Vec3, f32) + Sync),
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
        let (origin, dir, t_far) = ray(i, j);
        let Some((o, d)) = unit_ray(origin, dir) else {
            return (Vec3::ZERO, false);
        };
        let Some(t) = bvh.first_hit_f64(o, d, f64::from(t_far)) else {
            return (Vec3::ZERO, false);
        };
        let hit = locator.find(o, d, t);
        let (object, n) = (hit.object, hit.shading);
        let n = if hit.geometric.dot(d) > 0.0 { -n } else { n };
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
