//! CPU twins of the environment-light pass: one module per shader of `shaders/env/` (and one
//! per CPU-only step), the same arithmetic in plain Rust, so that tests can compare the GPU's
//! output with them on small inputs and the maths can be read without wgpu. No twin depends
//! on the pass's GPU code (`env::stages`, `env::pass`).
//!
//! | stage | shader | twin |
//! |---|---|---|
//! | directions | (CPU only, at `set_environment`) | [`directions`]: [`draw_directions`] |
//! | shared functions | `env/common.wgsl` | [`common`]: [`sh_basis_f32`], [`shadow_lit`], [`biased_point`] |
//! | shadow-map fit | `env/shadow.wgsl` | [`shadow`]: [`fit_shadow_map`], [`bounding_sphere`], [`caster_reaches`] |
//! | UV atlas | `env/atlas.wgsl` | [`atlas`]: [`rasterize_atlas`] |
//! | visibility | `env/visibility.wgsl` | [`visibility`]: [`vertex_visibility`], [`texel_visibility`], [`stored_irradiance`], [`radiance_weighted_irradiance`], [`point_reached`] |
//! | lighting table | (CPU only, at `set_environment`) | [`lighting`]: [`lighting_table`]; [`lighting_lookup`] is `env/material.wgsl`'s lookup |
//! | environment upload | (texture upload, sampled by `env/shade.wgsl`) | [`environment`]: [`EnvMips`] |
//! | shading | `env/shade.wgsl` (its diffuse, visibility and lookups: `env/material.wgsl`) | [`shade`](mod@shade): [`shade()`], [`shade_with`], [`lobe_visibility`], [`shade_brute_force`] |
//! | the sun ([`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky)) | `env/shade.wgsl`'s `sun_term` | [`sun`]: [`find_sun`] (CPU only, per frame), [`sun_term`] |

pub mod atlas;
pub mod common;
pub mod directions;
pub mod environment;
pub mod lighting;
pub mod shade;
pub mod shadow;
pub mod sun;
pub mod visibility;

pub use atlas::{AtlasTexel, rasterize_atlas};
pub use common::{
    LIGHT_OFFSET_TEXELS, NORMAL_OFFSET_TEXELS, biased_point, sh_basis_f32, shadow_lit,
};
pub use directions::{SampledDirection, draw_directions};
pub use environment::{ENV_TEXTURE_MAX, EnvMips};
pub use lighting::{
    lighting_level, lighting_lookup, lighting_subdivisions, lighting_table, table_normal,
    texel_direction,
};
pub use shade::{
    ShadeInputs, ggx_lobe_exponent, lobe_bands, lobe_point, lobe_visibility, shade,
    shade_brute_force, shade_with, shadowed_irradiance, visibility_in,
};
pub use shadow::{ShadowFit, bounding_sphere, caster_reaches, fit_shadow_map};
pub use sun::{SunCluster, SunLight, find_sun, sun_term};
pub use visibility::{
    atlas_source, point_reached, radiance_weighted_irradiance, stored_irradiance, texel_visibility,
    vertex_visibility,
};
