//! Pieces shared by the crate's examples (`volumetric_bench`, and later `fog_sphere`,
//! `fog_sculpture`): everything an application does *around* `VolumetricShadowPass`.
//!
//! Use it from an example with `#[path = "common/mod.rs"] mod common;`.
//!
//! | module | what it gives |
//! |---|---|
//! | [`args`] | a tiny `--flag value` parser with `--help` |
//! | [`scenes`] | [`scenes::SceneDesc`] (camera, point light or textured spotlight, medium, occluders with albedo), the sphere scene, the self-shadowing sculpture and the sphere under a textured spotlight, and their `_scene.json` + OBJ + light-texture files |
//! | [`render`] | the caller's own scene render: depth and a Lambert-shaded HDR colour (times a spotlight's texture), target creation, clears, copies and read-back |
//! | [`image_io`] | linear EXR, tone-mapped PNG, raw f32 files |
//! | [`reference`] | the exact CPU in-scattering (`reference::render_inscatter`, `reference::render_spot_inscatter`), cached on disk, with progress |
//! | [`metrics`] | relative RMSE, percentile and maximum relative errors, medians |
//!
//! Not every example uses every item, hence the `dead_code` allowance.
#![allow(dead_code)]

pub mod args;
pub mod image_io;
pub mod metrics;
pub mod reference;
pub mod render;
pub mod scenes;
