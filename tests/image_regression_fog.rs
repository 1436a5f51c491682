//! Image regression tests of the three fog examples' scenes (`fog_sphere`, `fog_sculpture`,
//! `fog_spotlights`) on the GPU: lavapipe in CI, where a missing adapter fails the test
//! (`GpuContext::for_tests`).
//!
//! Each test renders its scene at 128×128 with `render_fog` from `crepuscular_dev::fog`, the
//! code the examples run, with the examples' settings (hybrid, 50 steps, half-resolution
//! scattering), tone-maps it to 8-bit sRGB exactly as the examples' PNGs are, and compares it
//! with `tests/reference_images/NAME.png` by NVIDIA's FLIP (the `nv-flip` crate: the reference
//! implementation's LDR metric, at its default 67 pixels per degree). FLIP is 0 for identical
//! pixels and 1 for the largest perceptible difference. A test fails when the mean or the 99th
//! percentile of the per-pixel FLIP error exceeds the scene's [`Thresholds`] (their docs give
//! the measurements they come from); it then writes the rendered image and the FLIP error map
//! (magma colours) into `target/tmp/image_regression_fog/` and prints their paths.
//!
//! Regenerating the references (after a change that is meant to alter the images: look at
//! them before committing):
//!
//! ```text
//! CREPUSCULAR_BLESS=1 cargo test --release --test image_regression_fog
//! ```
//!
//! writes `tests/reference_images/NAME.png` instead of comparing.

use crepuscular::gpu::GpuContext;
use crepuscular_dev::flip::{Thresholds, compare};
use crepuscular_dev::fog::{FogSettings, render_fog};
use crepuscular_dev::image_io::tone_map_srgb8;
use crepuscular_dev::scenes::{SceneDesc, sculpture_scene, sphere_scene, spotlights_scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Render size of every scene.
const SIZE: (u32, u32) = (128, 128);

// What a scene's image may differ from its reference by: the mean and the 99th percentile of
// the per-pixel FLIP error. The largest single pixel is printed, not tested (one pixel at a
// shadow edge can flip on a rounding difference).
//
// Chosen from measurements on lavapipe (Mesa 22.3.6, llvmpipe, LLVM 15), against the blessed
// images at 128×128, as (mean, p99):
//
// | change | sphere | sculpture | spotlights |
// |---|---|---|---|
// | none (the render is deterministic) | 0, 0 | 0, 0 | 0, 0 |
// | light moved by 0.001 along (1, 1, 1): invisible | 0.0020, 0.011 | 0.0065, 0.034 | 0.0069, 0.035 |
// | light moved by 0.01 | 0.013, 0.028 | 0.016, 0.077 | 0.036, 0.18 |
// | light moved by 0.05 | 0.041, 0.079 | 0.038, 0.20 | 0.11, 0.50 |
// | β 0.05 → 0.055 | 0.062, 0.078 | 0.058, 0.10 | 0.054, 0.13 |
// | intensity × 1.05 | 0.075, 0.090 | 0.071, 0.088 | 0.052, 0.11 |
// | hybrid 48 steps instead of 50 | 0.00004, 0.0001 | 0.014, 0.13 | 0.0002, 0.004 |
// | full-resolution scattering instead of half | 0.0013, 0.020 | 0.019, 0.15 | 0.009, 0.084 |
//
// Each threshold is about twice the error of the invisible 0.001 move (room for another
// driver's rounding of the shadow maps, to which the sculpture's slats and the textured
// spotlights are the most sensitive), and the tests fail the 0.01 move and every larger change
// above (the sculpture's 0.01 move only just, on the mean). Changing the step count or the
// scattering resolution passes on the sphere and the spotlights, where it barely changes the
// image, and fails on the sculpture.

/// The sphere: smooth gradients only, so the tightest.
const SPHERE: Thresholds = Thresholds {
    mean: 0.006,
    p99: 0.04,
};
/// The sculpture: many thin shadow edges.
const SCULPTURE: Thresholds = Thresholds {
    mean: 0.015,
    p99: 0.10,
};
/// Three textured spotlights: sharp texture and shadow edges.
const SPOTLIGHTS: Thresholds = Thresholds {
    mean: 0.015,
    p99: 0.10,
};

/// Renders `lights` (one scene per light), and compares the result with the reference `name`.
fn check(name: &str, lights: &[SceneDesc], limit: Thresholds) {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let start = Instant::now();
    let image = render_fog(&ctx, lights, SIZE, &FogSettings::default()).expect("render_fog");
    let render_ms = start.elapsed().as_secs_f64() * 1e3;
    let actual = tone_map_srgb8(&image.color, lights[0].exposure);
    compare(
        "image_regression_fog",
        Path::new(env!("CARGO_TARGET_TMPDIR")),
        name,
        SIZE,
        actual,
        limit,
        &format!("; rendered in {render_ms:.0} ms"),
    );
}

#[test]
fn fog_sphere_matches_its_reference_image() {
    check("fog_sphere", &[sphere_scene()], SPHERE);
}

#[test]
fn fog_sculpture_matches_its_reference_image() {
    check("fog_sculpture", &[sculpture_scene()], SCULPTURE);
}

#[test]
fn fog_spotlights_matches_its_reference_image() {
    check(
        "fog_spotlights",
        &spotlights_scene("fog_spotlights"),
        SPOTLIGHTS,
    );
}

/// `fog_sculpture --mesh` reads OBJ files with `read_obj`: what `write_obj` writes reads back
/// exactly, and polygons, `v/t/n` indices and negative indices are understood.
#[test]
fn read_obj_reads_what_write_obj_writes_and_polygons() {
    use crepuscular_dev::scenes::{read_obj, write_obj};
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("image_regression_fog_obj");
    std::fs::create_dir_all(&dir).expect("folder");
    let mesh = sculpture_scene().occluders[0].mesh.clone();
    let path = dir.join("crowns.obj");
    write_obj(&path, &mesh).expect("write_obj");
    assert_eq!(read_obj(&path).expect("read_obj"), mesh);

    let path = dir.join("quad.obj");
    std::fs::write(
        &path,
        "# a quad as one polygon\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 -2//1 -1//1\n",
    )
    .expect("write");
    let quad = read_obj(&path).expect("read_obj");
    assert_eq!(quad.indices(), &[0, 1, 2, 0, 2, 3]);
    std::fs::write(&path, "v 0 0 0\nf 1 2 3\n").expect("write");
    assert!(
        read_obj(&path).is_err(),
        "an index past the vertices is an error"
    );
}
