//! CPU twins of the volumetric shaders, one per WGSL file, each written to mirror its shader
//! line for line (as Vello's `vello_shaders/src/cpu`). Given the same inputs as the GPU stage,
//! each returns what the stage writes; `tests/volumetric_gpu.rs` runs both on lavapipe and
//! compares them. The twins read the same [`VolumetricUniforms`](super::VolumetricUniforms) as
//! the shaders and depend on no GPU stage.
//!
//! | shader | twin |
//! |---|---|
//! | `volumetric/common.wgsl` | `common.rs` (camera rays, view depth) |
//! | `volumetric/shadow_cube.wgsl` | [`shadow_map_texel`] ([`sun_shadow_map_texel`] for a directional light) |
//! | `volumetric/shadow_volume.wgsl` | [`volume_depths`] |
//! | `volumetric/vsm.wgsl` | [`moments`] |
//! | `volumetric/f_prime.wgsl` | [`f_prime_table`] |
//! | `volumetric/light_volume.wgsl` | [`light_volume::scatter`] (and [`light_volume::light_volume_triangles`]) |
//! | `volumetric/light_volume_tiles.wgsl` | [`light_volume_tiles::classify`], [`light_volume_tiles::emit`] |
//! | `volumetric/ray.wgsl` | `march.rs`'s `setup_ray` and [`f_prime_lookup`] (shared with `light_volume.rs`) |
//! | `volumetric/march.wgsl` | [`march()`] (and [`f_prime_lookup`], [`cube_face`]) |
//! | `volumetric/composite.wgsl` | [`composite()`] |
//! | `volumetric/depth_sample.wgsl` | [`depth_sample_zero`] |
//!
//! Rasterisation has no line-for-line twin: [`shadow_map_texel`] and [`volume_depths`] ray-cast
//! the same sample points exactly (`raycast.rs`), so they agree with the GPU everywhere but on
//! the few texels that straddle a triangle edge.

mod common;
mod composite;
mod depth_sample;
mod f_prime;
pub mod light_volume;
pub mod light_volume_tiles;
mod march;
mod raycast;
mod shadow_cube;
mod shadow_volume;
mod vsm;

pub use composite::{CompositeMode, composite};
pub use depth_sample::depth_sample_zero;
pub use f_prime::f_prime_table;
pub use march::{MarchInputs, TexelsRgba, cube_face, f_prime_lookup, march};
pub use shadow_cube::{shadow_map_texel, sun_shadow_map_texel};
pub use shadow_volume::volume_depths;
pub use vsm::moments;
