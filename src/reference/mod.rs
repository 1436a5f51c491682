//! Ground truths: slow, simple, exact computations that the tests and the error reports measure
//! the passes against. The passes never call them.
//!
//! - [`airlight_physical`]: the single-scattering integral of a point light by direct adaptive
//!   quadrature along the ray, with none of the algebra of [`crate::airlight`];
//!   [`airlight_physical_segment`] is the same over one segment of a ray in world space.
//! - [`render_inscatter`]: volumetric shadows from a point light — the single-scattering
//!   integral over the lit parts of each view ray, with exact ray–triangle visibility (convex
//!   per-triangle shadow regions clipped in f64, a [`Bvh`] for the casts), no shadow maps and no
//!   ray marching.
//! - [`render_spot_inscatter`]: the same for a spotlight ([`crate::scene::SpotLight`]), with or
//!   without a projected texture: the lit parts are the ray's [`frustum_interval`] minus the
//!   shadowed intervals, and a textured light is integrated between the exact crossings of its
//!   texel-centre lines.
//! - [`render_sun_inscatter`]: the same for a directional light
//!   ([`crate::scene::DirectionalLight`]): exact shadowed intervals (each triangle's prism
//!   swept along the light), each lit interval in closed form, E/(4π)·(e^(−β·a) − e^(−β·b)).
//! - [`render_env_radiance`]: dynamic shadows for image-based lighting — opaque objects lit
//!   only by an HDR environment map, L_o = ∫ L(ω)·f(ω, ωo)·(n·ω)·V(p, ω) dω with exact
//!   ray-traced visibility V, by Monte Carlo with multiple importance sampling of the map and
//!   the BRDF ([`env_radiance_at`], [`EnvIntegrator`] for single points and strategies).
//! - [`SplitMix64`]: the deterministic generator the ground truths (and the tests) draw from.

mod airlight;
mod bvh;
mod env;
mod intervals;
mod rng;
mod rows;
mod spot;
mod sun;
mod volumetric;

pub use airlight::{airlight_physical, airlight_physical_segment};
pub use bvh::Bvh;
pub use env::{
    EnvImage, EnvIntegrator, EnvObject, EnvReferenceOptions, EnvScene, EnvStrategy,
    env_radiance_at, render_env_radiance, render_env_radiance_for_rays,
    render_env_radiance_with_progress,
};
pub use rng::SplitMix64;
pub use rows::parallel_rows;
pub use spot::{SpotScene, frustum_interval, render_spot_inscatter, spot_inscatter_along_ray};
pub use sun::{
    SunScene, render_sun_inscatter, sun_inscatter_along_ray, sun_shadow_interval,
    sun_shadowed_intervals,
};
pub use volumetric::{
    InscatterImage, ReferenceOptions, VolumetricScene, inscatter_along_ray, point_in_shadow,
    render_inscatter, shadowed_intervals,
};
