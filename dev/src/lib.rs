//! `crepuscular-dev`: what crepuscular's tests, examples and benches share, in one crate that
//! is never published. It is everything an application does *around* `VolumetricShadowPass`
//! and `EnvShadowPass` (its own scene render, its targets, files), the paper's scenes, and the
//! measuring and reporting the benches and the image tests do. It uses only crepuscular's
//! public API, and crepuscular uses it only as a dev-dependency.
//!
//! | module | what it gives |
//! |---|---|
//! | [`args`] | a tiny `--flag value` parser with `--help` |
//! | [`scenes`] | the fog scenes ([`scenes::SceneDesc`]: the sphere, the self-shadowing sculpture, the textured spotlights, a user's OBJ) and their `_scene.json` + OBJ + texture files; [`scenes::env`], the environment-light scenes (boxes, robot) |
//! | [`scene_file`] | reads the scene files back (`docs/scene_files.md`), renders any of them with any method, and measures it against the exact reference |
//! | [`viewer`] | the viewer's state, frames and plan text, testable without a window (`examples/viewer.rs` draws them) |
//! | [`targets`] | the caller's targets: formats, creation, clears, copies and read-back |
//! | [`render`] | the caller's own scene render (one copy, for examples, tests and the stability sweep): depth and a Lambert-shaded HDR colour |
//! | [`fog`] | one fog frame from scene to images, one pass per light, the lights combined |
//! | [`env`] | one environment-light frame: a scene and its map loaded into `EnvShadowPass`, rendered, read back, its files and its errors |
//! | [`reference`] | the exact CPU references of both passes, cached on disk, with progress |
//! | [`stability`] | the stability sweep: stiff and extreme cases of both passes against their references |
//! | [`flip`] | the image regression tests' comparison: FLIP against a reference PNG |
//! | [`airlight_cases`], [`reference_quad`] | the airlight tests' case table and their independent quadrature |
//! | [`skinning`] | the skinning tests' stand-in for an engine's GPU skinning: a compute shader posing a mesh into an engine-owned vertex buffer |
//! | [`rng`] | the tests' random rays and scenes, drawn from the library's `SplitMix64` |
//! | [`image_io`] | linear EXR, tone-mapped PNG, raw f32 files |
//! | [`metrics`] | relative RMSE, percentile and maximum relative errors, medians |
//! | [`csv`] | the benches' measurement tables |
//! | [`template`] | the Markdown templates the reports are written from (`dev/templates/`) |
//! | [`volumetric_bench`], [`env_bench`] | the benches' measurements (written as CSV by the bench examples) and the reports made from them |
//! | [`plot`] | the report's log–log plots |
//! | [`provenance`] | the date and the crate revision for generated reports |
//! | [`progress`] | progress bars for the long references |

#![warn(missing_docs)]

pub mod airlight_cases;
pub mod args;
pub mod csv;
pub mod env;
pub mod env_bench;
pub mod flip;
pub mod fog;
pub mod image_io;
pub mod metrics;
pub mod plot;
pub mod progress;
pub mod provenance;
pub mod reference;
pub mod reference_quad;
pub mod render;
pub mod rng;
pub mod scene_file;
pub mod scenes;
pub mod skinning;
pub mod stability;
pub mod targets;
pub mod template;
pub mod viewer;
pub mod volumetric_bench;
