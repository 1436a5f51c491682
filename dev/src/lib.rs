//! Pieces shared by the crate's examples (`volumetric_bench`, `fog_sphere`, `fog_sculpture`,
//! `fog_spotlights`, `env_boxes`, `env_robot`, `env_bench`, `paper_scenes`) and by
//! `tests/image_regression_fog.rs`: everything an application does *around*
//! `VolumetricShadowPass` and `EnvShadowPass`.
//!
//! Use it from an example with `#[path = "common/mod.rs"] mod common;`.
//!
//! | module | what it gives |
//! |---|---|
//! | [`args`] | a tiny `--flag value` parser with `--help` |
//! | [`scenes`] | [`scenes::SceneDesc`] (camera, point light or textured spotlight, medium, occluders with albedo), the sphere scene, the self-shadowing sculpture and the sphere under a textured spotlight, three textured spotlights on one stage (`spotlights_scene`), a user's OBJ as the sculpture (`read_obj`, `mesh_sculpture_scene`), and their `_scene.json` + OBJ + light-texture files |
//! | [`render`] | the caller's own scene render: depth and a Lambert-shaded HDR colour (times a spotlight's texture), target creation, clears, copies and read-back |
//! | [`image_io`] | linear EXR, tone-mapped PNG, raw f32 files |
//! | [`reference`] | the exact CPU in-scattering (`reference::render_inscatter`, `reference::render_spot_inscatter`), cached on disk, with progress |
//! | [`fog`] | one fog frame from scene to images, one pass per light, the lights combined (T applied once to the surfaces, the in-scattering summed), and the files the fog examples write |
//! | [`env`] | the environment-light examples: a scene and its map loaded into `EnvShadowPass`, one frame rendered and read back, `NAME_scene.json` with its assets, luminance errors and the cached ground truth |
//! | [`provenance`] | the date and the crate revision for generated reports |
//! | [`progress`] | progress bars for the long references |
//! | [`metrics`] | relative RMSE, percentile and maximum relative errors, medians |
//!
//! Not every example uses every item, hence the `dead_code` allowance.
#![allow(dead_code)]

pub mod args;
pub mod env;
pub mod fog;
pub mod image_io;
pub mod metrics;
pub mod progress;
pub mod provenance;
pub mod reference;
pub mod render;
pub mod scenes;
