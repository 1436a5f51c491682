//! What several lights cost in one `VolumetricShadowPass` (issue 13, "Lights"): the sphere
//! scene with 1 light, 4 lights, and 16 lights of which only 4 touch the view (the other 12
//! are spotlights aimed away from it, which the plan leaves out), one pass each, the same
//! method and resolution.
//!
//! ```text
//! cargo run --release --example volumetric_lights_bench -- [--size 256] [--frames 9]
//!     [--steps 50] [--scale half|full] [--out out/volumetric_lights_bench]
//! ```
//!
//! Then the scene "sun" (the sphere over the ground under a low sun, brute force with
//! 3 × `--steps` steps, in its own pass): its frame time, and its relative RMSE against the
//! exact reference `reference::render_sun_inscatter` (`sun.png`, `sun_reference.png`).
//!
//! Also writes `lights_1.png`, `lights_4.png` and `lights_16.png` into `--out`: each
//! configuration's in-scattering over black, tone-mapped (the 16-light image must equal the
//! 4-light one: the other 12 lights are left out), and `spot_falloff.png`: the two spotlights
//! of the 4-light set alone, the left one with a `ConeFalloff` of 6° to 18°, the right one
//! without.
//!
//! # What is measured
//! The wall-clock time of one frame, `prepare` (CPU: validation, plans, shadow volumes,
//! uploads) plus the GPU work `record` encodes, submitted and waited for, median over
//! `--frames` frames after two warm-up frames, in two regimes: **moving** lights (every light
//! nudged by a multiple of 10⁻⁴ before each frame, so each light's shadow map, shadow volumes
//! and F′ table are built again) and **steady** lights (reused). The three configurations are
//! interleaved frame by frame so that a busy moment of the machine hits them alike. Printed:
//! a table, and the ratio cost(16 lights, 4 in view) / cost(4 lights), which issue 13 wants at
//! most 1.5.

use crepuscular::gpu::GpuContext;
use crepuscular::scene::{PointLight, SpotLight};
use crepuscular::volumetric::{
    Light, Method, Occluder, Scale, StepPlacement, Upsample, VolumetricFrame,
    VolumetricShadowConfig, VolumetricShadowPass, VolumetricTargets,
};
use crepuscular_dev::image_io::{rgba_to_rgb, write_png_tonemapped};
use crepuscular_dev::metrics::median;
use crepuscular_dev::render::render_depth;
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::{HDR_FORMAT, color_target, read_texels, record_clear, wait_idle};
use glam::Vec3;
use std::time::Instant;

/// The four lights that reach the view: two point lights and two spotlights on the sphere.
fn in_view(nudge: f32) -> Vec<Light<'static>> {
    let d = Vec3::splat(nudge);
    let spot = |position: Vec3, intensity: f32| Light::Spot {
        light: SpotLight {
            position: position + d,
            direction: Vec3::new(0.0, 0.5, 0.0) - position,
            up: Vec3::Z,
            fov_deg: 45.0,
            intensity: Vec3::splat(intensity),
            falloff: None,
        },
        texture: None,
        lit_steps: 32,
        placement: StepPlacement::Uniform,
    };
    vec![
        Light::Point(PointLight {
            position: Vec3::new(2.0, 5.0, 1.0) + d,
            intensity: Vec3::splat(30.0),
        }),
        spot(Vec3::new(-2.5, 5.0, 1.5), 50.0),
        Light::Point(PointLight {
            position: Vec3::new(-1.5, 4.0, -2.0) + d,
            intensity: Vec3::new(20.0, 10.0, 5.0),
        }),
        spot(Vec3::new(2.5, 4.5, -1.5), 40.0),
    ]
}

/// Twelve spotlights behind the camera (z = 8), aimed away from the view: the plan leaves
/// them out ("the spotlight's frustum misses the view").
fn out_of_view(nudge: f32) -> Vec<Light<'static>> {
    (0..12)
        .map(|k| {
            let x = k as f32 - 5.5;
            let position = Vec3::new(x, 3.0, 12.0) + Vec3::splat(nudge);
            Light::Spot {
                light: SpotLight {
                    position,
                    direction: Vec3::new(0.0, 0.0, 1.0),
                    up: Vec3::Y,
                    fov_deg: 40.0,
                    intensity: Vec3::splat(50.0),
                    falloff: None,
                },
                texture: None,
                lit_steps: 32,
                placement: StepPlacement::Uniform,
            }
        })
        .collect()
}

fn lights(config: usize, nudge: f32) -> Vec<Light<'static>> {
    match config {
        0 => in_view(nudge)[..1].to_vec(),
        1 => in_view(nudge),
        _ => {
            // The lights left out first and last, the four in view in between.
            let (mut all, away) = (out_of_view(nudge), in_view(nudge));
            let tail = all.split_off(6);
            all.extend(away);
            all.extend(tail);
            all
        }
    }
}

const NAMES: [&str; 3] = ["1 light", "4 lights", "16 lights, 4 in view"];

fn arg(name: &str) -> Option<String> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|k| args.get(k + 1).cloned())
}

fn main() {
    let size: u32 = arg("--size").map_or(256, |s| s.parse().expect("--size N"));
    let frames: usize = arg("--frames").map_or(9, |s| s.parse().expect("--frames N"));
    let steps: u32 = arg("--steps").map_or(50, |s| s.parse().expect("--steps N"));
    let scale = match arg("--scale").as_deref() {
        None | Some("half") => Scale::Half,
        Some("full") => Scale::Full,
        Some(s) => panic!("--scale half|full, got {s}"),
    };
    let ctx = GpuContext::new().expect("a GPU adapter");
    println!("{}", ctx.describe());
    let (camera, meshes) = test_sphere_scene();
    let config = VolumetricShadowConfig {
        color_format: HDR_FORMAT,
        ..Default::default()
    };
    let sz = (size, size);
    let mut passes = Vec::new();
    let mut occluders = Vec::new();
    let mut triangles = Vec::new();
    for _ in NAMES {
        let mut pass = VolumetricShadowPass::new(&ctx.device, &config).expect("pass");
        let occ: Vec<Occluder> = meshes
            .iter()
            .map(|(m, t)| Occluder {
                mesh: pass.insert_mesh(&ctx.device, m),
                transform: *t,
            })
            .collect();
        passes.push(pass);
        occluders.push(occ);
    }
    for (m, t) in &meshes {
        triangles.extend(m.world_triangles(t));
    }
    let depth = render_depth(&ctx, &camera, &triangles, sz);
    let color = color_target(&ctx, "colour", sz, HDR_FORMAT);
    let (depth_view, color_view) = (
        depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let method = Method::Hybrid { steps };
    let mut frame_ms = |k: usize, counter: u32, moving: bool| -> (f64, String) {
        let nudge = if moving { 1e-4 * counter as f32 } else { 0.0 };
        let lights = lights(k, nudge);
        let frame = VolumetricFrame {
            camera: camera.into(),
            lights: (&lights).into(),
            medium: crepuscular::scene::Medium { beta: 0.05 },
            occluders: &occluders[k],
            method,
            scale,
            upsample: Upsample::default(),
            size: sz,
        };
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        record_clear(&mut encoder, &color_view, [0.0, 0.0, 0.0, 1.0]);
        ctx.queue.submit([encoder.finish()]);
        wait_idle(&ctx);
        let start = Instant::now();
        let plan = passes[k]
            .prepare(&ctx.device, &ctx.queue, &frame)
            .expect("prepare");
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        passes[k]
            .record(
                &mut encoder,
                &VolumetricTargets {
                    depth: &depth_view,
                    color: &color_view,
                },
            )
            .expect("record");
        ctx.queue.submit([encoder.finish()]);
        wait_idle(&ctx);
        let ms = start.elapsed().as_secs_f64() * 1e3;
        let scattering = plan.lights.iter().filter(|l| l.left_out.is_none()).count();
        (
            ms,
            format!("{} lights, {scattering} scatter", plan.lights.len()),
        )
    };
    let mut results = Vec::new();
    for moving in [true, false] {
        let mut times = vec![Vec::new(); NAMES.len()];
        let mut what = vec![String::new(); NAMES.len()];
        let mut counter = 0;
        for round in 0..frames + 2 {
            for (k, t) in times.iter_mut().enumerate() {
                counter += 1;
                let (ms, w) = frame_ms(k, counter, moving);
                what[k] = w;
                if round >= 2 {
                    t.push(ms);
                }
            }
        }
        let medians: Vec<f64> = times.iter().map(|t| median(t)).collect();
        results.push((moving, medians, what));
    }
    println!(
        "\nVolumetricShadowPass, {size}×{size}, hybrid {steps} steps, {scale:?}, median of {frames} frames (ms, prepare + GPU, wall clock)\n"
    );
    println!("| lights | plan | moving lights | steady lights |");
    println!("|---|---|---|---|");
    for (k, name) in NAMES.iter().enumerate() {
        println!(
            "| {name} | {} | {:.2} | {:.2} |",
            results[0].2[k], results[0].1[k], results[1].1[k]
        );
    }
    let out = std::path::PathBuf::from(
        arg("--out").unwrap_or_else(|| "out/volumetric_lights_bench".to_string()),
    );
    std::fs::create_dir_all(&out).expect("create --out");
    let mut images = Vec::new();
    for (k, n) in [1, 4, 16].into_iter().enumerate() {
        frame_ms(k, 0, false);
        let rgb = rgba_to_rgb(&read_texels(&ctx, &color));
        let path = out.join(format!("lights_{n}.png"));
        write_png_tonemapped(&path, size, size, &rgb, 1.0).expect("write png");
        images.push(rgb);
    }
    // The two spotlights, the left one with a cone falloff.
    let mut spots: Vec<Light<'static>> = vec![in_view(0.0)[1], in_view(0.0)[3]];
    if let Light::Spot { light, .. } = &mut spots[0] {
        light.falloff = Some(crepuscular::scene::ConeFalloff {
            inner_deg: 6.0,
            outer_deg: 18.0,
        });
    }
    let frame = VolumetricFrame {
        camera: camera.into(),
        lights: (&spots).into(),
        medium: crepuscular::scene::Medium { beta: 0.05 },
        occluders: &occluders[0],
        method,
        scale,
        upsample: Upsample::default(),
        size: sz,
    };
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    record_clear(&mut encoder, &color_view, [0.0, 0.0, 0.0, 1.0]);
    let plan = passes[0]
        .prepare(&ctx.device, &ctx.queue, &frame)
        .expect("prepare");
    passes[0]
        .record(
            &mut encoder,
            &VolumetricTargets {
                depth: &depth_view,
                color: &color_view,
            },
        )
        .expect("record");
    ctx.queue.submit([encoder.finish()]);
    let rgb = rgba_to_rgb(&read_texels(&ctx, &color));
    write_png_tonemapped(&out.join("spot_falloff.png"), size, size, &rgb, 1.0).expect("write png");
    println!(
        "spot_falloff.png: {:?}",
        plan.lights.iter().map(|l| l.scattering).collect::<Vec<_>>()
    );
    let same = images[1] == images[2];
    println!(
        "\nwrote lights_1.png, lights_4.png, lights_16.png to {}; 16 lights (4 in view) {} 4 lights",
        out.display(),
        if same { "equal" } else { "DIFFER from" }
    );
    for (moving, medians, _) in &results {
        println!(
            "\n{} lights: cost(16 lights, 4 in view) / cost(4 lights) = {:.3}; cost(4) / cost(1) = {:.3}",
            if *moving { "moving" } else { "steady" },
            medians[2] / medians[1],
            medians[1] / medians[0]
        );
    }
    sun_scene(&ctx, &camera, &meshes, sz, frames, 3 * steps, scale, &out);
}

/// The scene "sun": the sphere over the ground under a low sun (about 23° high), brute force
/// with `steps` steps (a directional light is always marched by brute force), the sphere the
/// only occluder (the ground, which shadows no air above it, only in the depth buffer).
/// Prints the frame's median time with the sun still and with it turning (its map redrawn
/// each frame), and the relative RMSE against the exact reference; writes `sun.png` and
/// `sun_reference.png` (per pixel, the share of its ray's unshadowed in-scattering that the
/// shadow removes: black is a ray lit end to end).
#[allow(clippy::too_many_arguments)]
fn sun_scene(
    ctx: &GpuContext,
    camera: &crepuscular::scene::Camera,
    meshes: &[(crepuscular::scene::Mesh, glam::Mat4)],
    sz: (u32, u32),
    frames: usize,
    steps: u32,
    scale: Scale,
    out: &std::path::Path,
) {
    use crepuscular::reference::{ReferenceOptions, SunScene, render_sun_inscatter};
    use crepuscular::scene::DirectionalLight;
    let config = VolumetricShadowConfig {
        color_format: HDR_FORMAT,
        ..Default::default()
    };
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config).expect("pass");
    let (sphere, sphere_transform) = &meshes[0];
    let occluders = [Occluder {
        mesh: pass.insert_mesh(&ctx.device, sphere),
        transform: *sphere_transform,
    }];
    let mut triangles = Vec::new();
    for (m, t) in meshes {
        triangles.extend(m.world_triangles(t));
    }
    let depth = render_depth(ctx, camera, &triangles, sz);
    let color = color_target(ctx, "colour", sz, HDR_FORMAT);
    let (depth_view, color_view) = (
        depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let sun = |turn: f32| DirectionalLight {
        direction: Vec3::new(1.0, -0.45, 0.35 + turn),
        irradiance: Vec3::new(40.0, 36.0, 30.0),
    };
    let beta = 0.2;
    let mut frame_ms = |turn: f32| -> (f64, crepuscular::volumetric::VolumetricPlan) {
        let lights = [Light::Directional(sun(turn))];
        let frame = VolumetricFrame {
            camera: (*camera).into(),
            lights: (&lights).into(),
            medium: crepuscular::scene::Medium { beta },
            occluders: &occluders,
            method: Method::BruteForce { steps },
            scale,
            upsample: Upsample::default(),
            size: sz,
        };
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        record_clear(&mut encoder, &color_view, [0.0, 0.0, 0.0, 1.0]);
        ctx.queue.submit([encoder.finish()]);
        wait_idle(ctx);
        let start = Instant::now();
        let plan = pass
            .prepare(&ctx.device, &ctx.queue, &frame)
            .expect("prepare");
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        pass.record(
            &mut encoder,
            &VolumetricTargets {
                depth: &depth_view,
                color: &color_view,
            },
        )
        .expect("record");
        ctx.queue.submit([encoder.finish()]);
        wait_idle(ctx);
        (start.elapsed().as_secs_f64() * 1e3, plan)
    };
    let (mut turning, mut still) = (Vec::new(), Vec::new());
    for k in 0..frames + 2 {
        let (t, _) = frame_ms(1e-4 * (k + 1) as f32);
        let (s, _) = frame_ms(0.0);
        if k >= 2 {
            turning.push(t);
            still.push(s);
        }
    }
    let (_, plan) = frame_ms(0.0);
    let got = rgba_to_rgb(&read_texels(ctx, &color));
    let scene = SunScene {
        camera: *camera,
        light: sun(0.0),
        medium: crepuscular::scene::Medium { beta },
        triangles,
    };
    let reference =
        render_sun_inscatter(&scene, sz.0, sz.1, &ReferenceOptions::default()).expect("reference");
    let want: Vec<f32> = reference
        .inscatter
        .iter()
        .flat_map(|v| v.to_array())
        .collect();
    let stats = crepuscular_dev::metrics::error_stats(&got, &want);
    // The shafts remove a few per cent of the in-scattering: each image shows, per pixel, the
    // share of its ray's unshadowed closed form E/(4π)·(1 − e^(−β·t)) that is missing, scaled
    // so that the reference's largest share is white (black: a ray lit end to end).
    let e = sun(0.0).irradiance.x / (4.0 * std::f32::consts::PI);
    let missing = |v: &[f32]| -> Vec<f32> {
        v.chunks_exact(3)
            .zip(&reference.ray_length)
            .map(|(c, &t)| (1.0 - c[0] / (e * (1.0 - (-beta * t).exp()))).max(0.0))
            .collect()
    };
    let (m_got, m_want) = (missing(&got), missing(&want));
    let top = m_want.iter().copied().fold(1e-6f32, f32::max);
    let grey = |m: &[f32]| -> Vec<f32> { m.iter().flat_map(|x| [x / top; 3]).collect() };
    write_png_tonemapped(&out.join("sun.png"), sz.0, sz.1, &grey(&m_got), 3.0).expect("write png");
    write_png_tonemapped(
        &out.join("sun_reference.png"),
        sz.0,
        sz.1,
        &grey(&m_want),
        3.0,
    )
    .expect("write png");
    println!(
        "sun.png, sun_reference.png: the share of each ray's unshadowed in-scattering its shadow removes, white = {:.3}",
        top
    );
    println!(
        "\nscene \"sun\" (sphere + ground, a sun 23° high, β {beta}), {}×{}, {:?}, {:?}, median of {frames} frames: {:.2} ms with the sun turning (map redrawn), {:.2} ms still; vs the exact reference: relative RMSE {:.4}, p99 {:.4}; wrote sun.png, sun_reference.png",
        sz.0,
        sz.1,
        plan.scattering,
        scale,
        median(&turning),
        median(&still),
        stats.rel_rmse,
        stats.p99_rel
    );
}
