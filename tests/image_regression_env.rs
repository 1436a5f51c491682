//! Image regression tests of the environment examples' scenes (`env_boxes`, `env_robot`) on
//! the GPU: lavapipe in CI, where a missing adapter fails the test.
//!
//! Each test renders its scene at 128×128 with `EnvShadowPass` (the default method and configuration but
//! an `Rgba32Float` target: 64 directions, 4 bands, 256² maps, 32 lobe samples), tone-maps it
//! to 8-bit sRGB (exposure 1) and compares it with `tests/reference_images/NAME.png` by FLIP
//! (`crepuscular_dev::flip`). Regenerate the references with
//!
//! ```text
//! CREPUSCULAR_BLESS=1 cargo test --release --test image_regression_env
//! ```

use crepuscular::env::EnvMethod;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{default_config, load_scene, render_frame, to_world};
use crepuscular_dev::flip::{Thresholds, compare};
use crepuscular_dev::image_io::tone_map_srgb8;
use crepuscular_dev::scenes::env::{self as scenes, EnvSceneDesc};
use glam::Vec3;
use std::path::Path;

const SIZE: (u32, u32) = (128, 128);

// Thresholds, from measurements on lavapipe (Mesa 22.3.6) against the blessed images at
// 128×128, as (mean, p99):
//
// | change | boxes | robot |
// |---|---|---|
// | none (deterministic) | 0, 0 | 0, 0 |
// | the first box / the robot's body moved by 0.002 along x (invisible) | 0.0015, 0.021 | 0.0028, 0.057 |
// | moved by 0.02 | 0.0076, 0.162 | 0.0144, 0.283 |
// | the map turned by 2° about the vertical | 0.0147, 0.084 | 0.0157, 0.155 |
//
// Each threshold is about twice the invisible change's error (room for another driver's
// rounding), and the tests fail the two visible changes. `PERTURB_MOVE=0.02` or
// `PERTURB_TURN=2` (degrees) in the environment reproduce the rows.
const BOXES: Thresholds = Thresholds {
    mean: 0.004,
    p99: 0.05,
};
const ROBOT: Thresholds = Thresholds {
    mean: 0.006,
    p99: 0.11,
};

fn render_scene(scene: &EnvSceneDesc, env: &EnvironmentMap) -> Vec<u8> {
    let ctx = GpuContext::for_tests().expect("checked by the caller");
    let mut loaded = load_scene(&ctx, &default_config(), scene).expect("load");
    let turn = std::env::var("PERTURB_TURN")
        .ok()
        .and_then(|v| v.parse::<f32>().ok())
        .unwrap_or(0.0);
    let r = glam::Mat3::from_rotation_y(turn.to_radians()) * to_world();
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, env, r)
        .unwrap();
    if let Some(d) = std::env::var("PERTURB_MOVE")
        .ok()
        .and_then(|v| v.parse::<f32>().ok())
    {
        loaded.instances[1].transform = glam::Mat4::from_translation(Vec3::new(d, 0.0, 0.0));
    }
    let (_, pixels) = render_frame(&ctx, &mut loaded, scene, EnvMethod::default(), SIZE);
    let rgb: Vec<f32> = pixels.iter().flat_map(|p| p.to_array()).collect();
    tone_map_srgb8(&rgb, 1.0)
}

#[test]
fn env_boxes_matches_its_reference_image() {
    if GpuContext::for_tests().is_none() {
        return;
    }
    let env = EnvironmentMap::sky(256, 128, Vec3::new(0.4, 0.3, 0.85), 3.0, 300.0);
    let actual = render_scene(&scenes::boxes(32), &env);
    compare(
        "image_regression_env",
        Path::new(env!("CARGO_TARGET_TMPDIR")),
        "env_boxes",
        SIZE,
        actual,
        BOXES,
        "",
    );
}

#[test]
fn env_robot_matches_its_reference_image() {
    if GpuContext::for_tests().is_none() {
        return;
    }
    let env = EnvironmentMap::studio(256, 128, 20.0);
    let actual = render_scene(&scenes::robot(8), &env);
    compare(
        "image_regression_env",
        Path::new(env!("CARGO_TARGET_TMPDIR")),
        "env_robot",
        SIZE,
        actual,
        ROBOT,
        "",
    );
}
