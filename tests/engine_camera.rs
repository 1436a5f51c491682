//! Issue 13, a camera from an engine's matrices: each pass renders the same image (numbers and
//! FLIP) with the caller's depth in standard depth, reverse-Z and infinite reverse-Z, and with
//! a jittered projection (against the un-jittered image shifted by the jitter, a whole pixel),
//! and a bad camera is an `Error`.

use crepuscular::Error;
use crepuscular::env::EnvMethod;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::{Camera, CameraMatrices, DepthConvention, FrameCamera};
use crepuscular::volumetric::{
    Method, Scale, Upsample, VolumetricFrame, VolumetricShadowConfig, VolumetricShadowPass,
};
use crepuscular_dev::env::{
    boxes_setup, env_config, env_targets, load_env, read_env_radiance, render_env_frame,
};
use crepuscular_dev::flip::flip_stats;
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::image_io::{rgba_to_rgb, tone_map_srgb8};
use crepuscular_dev::render::{insert_occluders, render_depth_as};
use crepuscular_dev::scenes::sphere_scene;
use crepuscular_dev::targets::{context_with_float32_blending, read_texels};
use glam::camera::rh::proj::directx as proj;
use glam::{Mat4, Vec2};

const SIZE: (u32, u32) = (96, 64);

/// The look-at camera's matrices as an engine with each depth convention would build them:
/// standard, reverse-Z (finite far) and infinite reverse-Z (rays ending at the look-at far).
fn conventions(c: &Camera) -> [(&'static str, CameraMatrices); 3] {
    let aspect = SIZE.0 as f32 / SIZE.1 as f32;
    let fov = c.fov_y_deg.to_radians();
    let reverse = |p: Mat4, far| {
        CameraMatrices::new(c.view(), p, DepthConvention::Reverse, far).expect("reverse-Z")
    };
    [
        (
            "standard",
            CameraMatrices::from_look_at(c, aspect).expect("standard"),
        ),
        (
            "reverse-Z",
            reverse(proj::perspective(fov, aspect, c.far, c.near), None),
        ),
        (
            "infinite reverse-Z",
            reverse(
                proj::perspective_infinite_reverse(fov, aspect, c.near),
                Some(c.far),
            ),
        ),
    ]
}

/// Largest |a − b| over the largest |b|, and the FLIP mean and 99th percentile of the two
/// tone-mapped images (RGB, `size`).
fn compare(a: &[f32], b: &[f32], size: (u32, u32), exposure: f32) -> (f32, f32, f32) {
    let scale = b.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    let worst = a
        .iter()
        .zip(b)
        .fold(0.0f32, |m, (x, y)| m.max((x - y).abs()));
    let flip = flip_stats(
        &tone_map_srgb8(b, exposure),
        &tone_map_srgb8(a, exposure),
        size,
    );
    (worst / scale, flip.mean, flip.p99)
}

/// One volumetric frame of the sphere scene seen by `camera`, its depth rendered with the
/// camera's own convention: the colour target's RGB.
fn fog(ctx: &GpuContext, camera: &CameraMatrices, method: Method, scale: Scale) -> Vec<f32> {
    let scene = sphere_scene();
    let mut pass =
        VolumetricShadowPass::new(&ctx.device, &VolumetricShadowConfig::default()).unwrap();
    let occluders = insert_occluders(&mut pass, &ctx.device, &scene);
    let depth = render_depth_as(ctx, camera, &scene.world_triangles(), SIZE, 1);
    let frame = VolumetricFrame {
        camera: (*camera).into(),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders: &occluders,
        method,
        scale,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let (_, color) = pass_frame(ctx, &mut pass, &frame, &depth, [0.2, 0.3, 0.4, 1.0]);
    rgba_to_rgb(&read_texels(ctx, &color))
}

const FOG_METHODS: [(Method, Scale); 3] = [
    (Method::Hybrid { steps: 50 }, Scale::Half),
    (Method::BruteForce { steps: 64 }, Scale::Full),
    (Method::LightVolume, Scale::Full),
];

#[test]
fn fog_is_the_same_under_every_depth_convention() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = sphere_scene();
    let cams = conventions(&scene.camera);
    // The light volume blends R32Float: a context with that feature, where there is one.
    let blending = context_with_float32_blending().ok();
    for (method, scale) in FOG_METHODS {
        let ctx = match method {
            Method::LightVolume => match &blending {
                Some(c) => c,
                None => continue,
            },
            _ => &ctx,
        };
        let base = fog(ctx, &cams[0].1, method, scale);
        for (name, cam) in &cams[1..] {
            let img = fog(ctx, cam, method, scale);
            let (worst, mean, p99) = compare(&img, &base, SIZE, scene.exposure);
            println!("{method:?} {name}: max rel {worst:.2e}, FLIP mean {mean:.5} p99 {p99:.5}");
            assert!(
                worst < 2e-3 && mean < 1e-3 && p99 < 1e-2,
                "{method:?} {name} differs from standard depth: {worst} {mean} {p99}"
            );
        }
    }
}

/// A projection jittered by one whole pixel to the right renders the un-jittered image moved
/// one pixel to the right (compared on columns 1.., whose source column is inside the view).
#[test]
fn a_jittered_projection_shifts_the_fog() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = sphere_scene();
    let [_, (_, reverse), _] = conventions(&scene.camera);
    let jittered = reverse.jittered(Vec2::new(1.0, 0.0), SIZE);
    let shift = |img: &[f32], dx: usize| -> Vec<f32> {
        let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
        (0..h)
            .flat_map(|j| (dx..w).map(move |i| (j, i)))
            .flat_map(|(j, i)| img[3 * (j * w + i)..3 * (j * w + i) + 3].to_vec())
            .collect()
    };
    for (method, _) in &FOG_METHODS[..2] {
        let base = fog(&ctx, &reverse, *method, Scale::Full);
        let img = fog(&ctx, &jittered, *method, Scale::Full);
        // Column i of the jittered image is column i − 1 of the base.
        let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
        let moved = shift(&img, 1);
        let base_cut: Vec<f32> = (0..h)
            .flat_map(|j| (0..w - 1).map(move |i| (j, i)))
            .flat_map(|(j, i)| base[3 * (j * w + i)..3 * (j * w + i) + 3].to_vec())
            .collect();
        let (worst, mean, p99) = compare(&moved, &base_cut, (SIZE.0 - 1, SIZE.1), scene.exposure);
        println!("{method:?} jittered: max rel {worst:.2e}, FLIP mean {mean:.5} p99 {p99:.5}");
        assert!(
            mean < 2e-3 && p99 < 2e-2,
            "{method:?}: the jittered image is not the shifted one: {worst} {mean} {p99}"
        );
        // And it did move: unshifted, the images differ.
        let (_, unmoved_mean, _) = compare(&shift(&img, 0)[..], &base, SIZE, scene.exposure);
        assert!(
            unmoved_mean > 2.0 * mean,
            "{method:?}: the jitter moved nothing"
        );
    }
}

/// The env pass, drawing into the caller's depth with its convention (compare and clear),
/// renders the boxes the same in each convention, and jittered by a pixel, shifted.
#[test]
fn env_shading_is_the_same_under_every_depth_convention() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let setup = boxes_setup(None);
    let config = env_config(32, 3);
    let mut loaded = load_env(&ctx, &config, &setup).expect("the boxes load");
    let size = (64, 48);
    let aspect = size.0 as f32 / size.1 as f32;
    let c = setup.scene.camera;
    let mut render = |camera: CameraMatrices| {
        let targets = env_targets(&ctx, size, config.color_format);
        render_env_frame(
            &ctx,
            &mut loaded,
            camera,
            EnvMethod::default(),
            &targets,
            None,
        )
        .expect("a frame");
        read_env_radiance(&ctx, &targets)
    };
    let fov = c.fov_y_deg.to_radians();
    let standard = CameraMatrices::from_look_at(&c, aspect).unwrap();
    let reverse = CameraMatrices::new(
        c.view(),
        proj::perspective(fov, aspect, c.far, c.near),
        DepthConvention::Reverse,
        None,
    )
    .unwrap();
    let base = render(standard);
    let rev = render(reverse);
    let (worst, mean, p99) = compare(&rev, &base, size, setup.exposure);
    println!("env reverse-Z: max rel {worst:.2e}, FLIP mean {mean:.5} p99 {p99:.5}");
    assert!(
        mean < 1e-3 && p99 < 1e-2,
        "env reverse-Z: {worst} {mean} {p99}"
    );
    let jit = render(reverse.jittered(Vec2::new(0.0, 1.0), size));
    // One pixel down: row j of the jittered image is row j − 1 of the base.
    let w = size.0 as usize * 3;
    let (mean_j, p99_j) = {
        let (_, m, p) = compare(
            &jit[w..],
            &rev[..rev.len() - w],
            (size.0, size.1 - 1),
            setup.exposure,
        );
        (m, p)
    };
    println!("env jittered: FLIP mean {mean_j:.5} p99 {p99_j:.5}");
    assert!(
        mean_j < 2e-3 && p99_j < 2e-2,
        "env jittered: {mean_j} {p99_j}"
    );
}

#[test]
fn a_bad_camera_is_an_error() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = sphere_scene();
    let mut pass =
        VolumetricShadowPass::new(&ctx.device, &VolumetricShadowConfig::default()).unwrap();
    let mut bad = scene.camera;
    bad.fov_y_deg = f32::NAN;
    let frame = VolumetricFrame {
        camera: FrameCamera::LookAt(bad),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders: &[],
        method: Method::default(),
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let r = pass.prepare(&ctx.device, &ctx.queue, &frame);
    assert!(matches!(r, Err(Error::InvalidArgument { .. })), "{r:?}");
    // Non-invertible or non-finite matrices never reach a pass.
    let view = scene.camera.view();
    let p = proj::perspective(0.8, 1.5, 0.1, 50.0);
    for (v, p) in [
        (Mat4::ZERO, p),
        (view, Mat4::ZERO),
        (view, Mat4::NAN),
        (Mat4::from_cols_array(&[f32::INFINITY; 16]), p),
    ] {
        assert!(CameraMatrices::new(v, p, DepthConvention::Standard, None).is_err());
    }
}
