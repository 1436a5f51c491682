//! `Method::LightVolume` (exact single scattering from the light volume's signed F′ sums)
//! against the exact CPU ground truth (`reference::render_inscatter`) at 96×64: the sphere, the
//! box grid, the canopy (a 20×20 quad 1 unit under the light, the eye beneath it, in its
//! shadow), the eye inside a shadow, and an untextured spotlight; its shader against its CPU
//! twin (`cpu::light_volume`); and the plan of `Method::Auto`.

use crepuscular::gpu::GpuContext;
use crepuscular::scene::{Camera, Medium, Mesh, PointLight, SpotLight};
use crepuscular::volumetric::{
    Light, Method, Occluder, Scale, ScatteringKind, Stage, StepPlacement, Upsample,
    VolumetricFrame, VolumetricShadowConfig, VolumetricShadowPass, cpu,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::metrics::{outliers_and_rest_rmse, relative_rmse_mae};
use crepuscular_dev::reference::point_light_inscatter;
use crepuscular_dev::render::{insert_meshes, render_depth};
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::{context_with_float32_blending, read_texels};
use glam::{Mat4, Vec3, Vec4};

const SIZE: (u32, u32) = (96, 64);

struct Scene {
    name: &'static str,
    camera: Camera,
    light: PointLight,
    beta: f32,
    meshes: Vec<(Mesh, Mat4)>,
}

fn ground() -> (Mesh, Mat4) {
    (Mesh::quad(Vec3::ZERO, Vec3::Y, 200.0), Mat4::IDENTITY)
}

fn scenes() -> Vec<Scene> {
    let (camera, sphere) = test_sphere_scene();
    let light = PointLight {
        position: Vec3::new(2.0, 5.0, 1.0),
        intensity: Vec3::splat(40.0),
    };
    let mut boxes = vec![ground()];
    for i in -1..=1 {
        for k in -1..=1 {
            let c = Vec3::new(1.6 * i as f32, 0.0, 1.6 * k as f32);
            boxes.push((
                Mesh::cuboid(c + Vec3::new(-0.4, 0.0, -0.4), c + Vec3::new(0.4, 1.2, 0.4)),
                Mat4::IDENTITY,
            ));
        }
    }
    let roof = vec![
        ground(),
        (
            Mesh::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 32, 16),
            Mat4::IDENTITY,
        ),
        (
            Mesh::quad(Vec3::new(0.0, 3.5, 6.5), Vec3::Y, 2.5),
            Mat4::IDENTITY,
        ),
    ];
    vec![
        Scene {
            name: "sphere over a plane",
            camera,
            light,
            beta: 0.05,
            meshes: sphere,
        },
        Scene {
            name: "box grid",
            camera,
            light,
            beta: 0.08,
            meshes: boxes,
        },
        Scene {
            name: "canopy",
            camera: Camera {
                eye: Vec3::new(0.0, 1.5, 0.0),
                target: Vec3::new(0.0, 4.0, 10.0),
                up: Vec3::Y,
                fov_y_deg: 60.0,
                near: 0.1,
                far: 100.0,
            },
            light: PointLight {
                position: Vec3::new(0.0, 5.0, 0.0),
                intensity: Vec3::splat(40.0),
            },
            beta: 0.05,
            meshes: vec![
                ground(),
                (
                    Mesh::quad(Vec3::new(0.0, 4.0, 0.0), Vec3::Y, 10.0),
                    Mat4::IDENTITY,
                ),
            ],
        },
        Scene {
            name: "eye inside a shadow",
            camera,
            light: PointLight {
                position: Vec3::new(0.0, 7.0, 6.0),
                ..light
            },
            beta: 0.05,
            meshes: roof,
        },
    ]
}

struct Gpu {
    ctx: GpuContext,
}

/// A context with `FLOAT32_BLENDABLE`, or `None` (the test is skipped) without a GPU or
/// without the feature.
fn gpu() -> Option<Gpu> {
    GpuContext::for_tests()?;
    let ctx = context_with_float32_blending().expect("a device");
    if !ctx
        .device
        .features()
        .contains(wgpu::Features::FLOAT32_BLENDABLE)
    {
        eprintln!("skipped: the adapter has no FLOAT32_BLENDABLE");
        return None;
    }
    Some(Gpu { ctx })
}

fn config() -> VolumetricShadowConfig {
    VolumetricShadowConfig {
        shadow_map_size: 512,
        f_prime_size: (512, 1024),
        ..Default::default()
    }
}

/// The pass after one frame of `light` and `method` over `scene`'s meshes, the frame's
/// in-scattering (red channel of the scattering texture, scale 1) and its plan.
fn run(
    gpu: &Gpu,
    scene: &Scene,
    light: Light<'_>,
    method: Method,
) -> (
    VolumetricShadowPass,
    Vec<f32>,
    crepuscular::volumetric::VolumetricPlan,
    wgpu::Texture,
) {
    let ctx = &gpu.ctx;
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config()).unwrap();
    let (occluders, triangles) = insert_meshes(&mut pass, &ctx.device, &scene.meshes);
    let depth = render_depth(ctx, &scene.camera, &triangles, SIZE);
    let frame = VolumetricFrame {
        camera: scene.camera.into(),
        lights: light.into(),
        medium: Medium { beta: scene.beta },
        occluders: &occluders,
        method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let (plan, _) = pass_frame(ctx, &mut pass, &frame, &depth, [0.0; 4]);
    let s = read_texels(ctx, pass.scattering_texture().unwrap());
    (pass, s.chunks_exact(4).map(|c| c[0]).collect(), plan, depth)
}

/// The exact in-scattering of `scene`, and its unshadowed airlight.
fn reference(scene: &Scene) -> (Vec<f32>, Vec<f32>) {
    point_light_inscatter(scene.camera, scene.light, scene.beta, &scene.meshes, SIZE)
}

/// Writes `values` (one channel) beside the test's other outputs as a grey PNG, 4× enlarged,
/// `scale` mapped to white, for looking at; failures to write are not test failures.
fn write_png(name: &str, values: &[f32], scale: f32) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("light_volume");
    let _ = std::fs::create_dir_all(&dir);
    let k = 4;
    let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
    let mut rgb = Vec::with_capacity(w * h * k * k * 3);
    for y in 0..h * k {
        for x in 0..w * k {
            let v = values[(y / k) * w + x / k] / scale;
            rgb.extend_from_slice(&[v, v, v]);
        }
    }
    let _ = crepuscular_dev::image_io::write_png_tonemapped(
        &dir.join(format!("{name}.png")),
        SIZE.0 * k as u32,
        SIZE.1 * k as u32,
        &rgb,
        1.0,
    );
}

/// The 99th percentile of `values`: the white point of the PNGs.
fn white(values: &[f32]) -> f32 {
    let mut v = values.to_vec();
    v.sort_by(f32::total_cmp);
    v[v.len() * 99 / 100].max(1e-12)
}

#[test]
fn light_volume_matches_the_exact_reference() {
    let Some(gpu) = gpu() else {
        return;
    };
    for scene in scenes() {
        let (truth, unshadowed) = reference(&scene);
        let (signal, _) = relative_rmse_mae(&unshadowed, &truth);
        let (_, got, plan, _) = run(&gpu, &scene, scene.light.into(), Method::LightVolume);
        let (_, brute, _, _) = run(
            &gpu,
            &scene,
            scene.light.into(),
            Method::BruteForce { steps: 300 },
        );
        let (rmse, mae) = relative_rmse_mae(&got, &truth);
        let (b_rmse, _) = relative_rmse_mae(&brute, &truth);
        let stem = scene.name.replace(' ', "_");
        let wp = white(&truth);
        write_png(&format!("{stem}_light_volume"), &got, wp);
        write_png(&format!("{stem}_reference"), &truth, wp);
        write_png(&format!("{stem}_brute300"), &brute, wp);
        let diff: Vec<f32> = got
            .iter()
            .zip(&truth)
            .map(|(g, t)| 10.0 * (g - t).abs())
            .collect();
        write_png(&format!("{stem}_diff_x10"), &diff, wp);
        println!(
            "{:22} shadows {signal:.3} | light volume rel RMSE {rmse:.4} MAE {mae:.4} | brute 300 rel RMSE {b_rmse:.4}",
            scene.name
        );
        assert_eq!(plan.scattering, ScatteringKind::LightVolume);
        assert!(plan.runs(Stage::LightVolume));
        assert!(!plan.runs(Stage::ShadowVolumes));
        assert!(got.iter().all(|v| v.is_finite() && *v >= 0.0));
        // Measured on lavapipe at 96×64 with a 512² shadow cube: rel RMSE 0.0002 (sphere),
        // 0.0005 (box grid), 0.044 (canopy; 0.073 while the wall across a silhouette leaned
        // from one texel centre to the next). The canopy misses the 2%: its eye rays
        // cross the shadow's boundary plane at 3–4°, and its edge lies 0.4 texel inside the
        // texel edge where the light volume (and PCF) put it, about 0.07 units at 45 units from
        // the light, which moves each crossing by about 1 unit along the ray; that error is the
        // shadow map's resolution, not the sums'.
        let (max_rmse, max_mae) = if scene.name == "canopy" {
            (0.055, 0.025)
        } else {
            (0.02, 0.01)
        };
        assert!(rmse <= max_rmse, "{}: rel RMSE {rmse}", scene.name);
        assert!(mae <= max_mae, "{}: rel MAE {mae}", scene.name);
        assert!(
            rmse < 0.25 * signal,
            "{}: shadows {signal}, error {rmse}",
            scene.name
        );
    }
}

#[test]
fn light_volume_spotlight_matches_brute_force() {
    let Some(gpu) = gpu() else {
        return;
    };
    // No exact spotlight reference is at hand here for an arbitrary frustum: brute force with
    // many steps (itself checked against the exact reference in volumetric_accuracy.rs) stands
    // in for it.
    let scene = scenes().remove(0);
    let spot = SpotLight {
        position: Vec3::new(1.5, 5.0, 1.0),
        direction: Vec3::new(-0.3, -1.0, -0.1),
        up: Vec3::Z,
        fov_deg: 50.0,
        intensity: Vec3::splat(40.0),
        falloff: None,
    };
    spot_against_brute_force(&gpu, &scene, spot, "spot");
}

/// Renders untextured `spot` over `scene` with the light volume and with brute force 2000
/// (writing `STEM_light_volume.png` and `STEM_brute2000.png`), and holds the light volume within
/// 3% rel RMSE of it, finite and non-negative.
fn spot_against_brute_force(gpu: &Gpu, scene: &Scene, spot: SpotLight, stem: &str) {
    let light = || Light::Spot {
        light: spot,
        texture: None,
        lit_steps: 1,
        placement: StepPlacement::Uniform,
    };
    let (_, got, plan, _) = run(gpu, scene, light(), Method::LightVolume);
    let (_, brute, _, _) = run(gpu, scene, light(), Method::BruteForce { steps: 2000 });
    let (rmse, mae) = relative_rmse_mae(&got, &brute);
    write_png(&format!("{stem}_light_volume"), &got, white(&brute));
    write_png(&format!("{stem}_brute2000"), &brute, white(&brute));
    println!("{stem}: light volume vs brute force 2000: rel RMSE {rmse:.4} MAE {mae:.4}");
    assert_eq!(plan.scattering, ScatteringKind::LightVolume);
    assert!(got.iter().all(|v| v.is_finite() && *v >= 0.0));
    assert!(rmse <= 0.03, "{stem}: rel RMSE {rmse}");
}

#[test]
fn light_volume_shader_matches_its_cpu_twin() {
    let Some(gpu) = gpu() else {
        return;
    };
    for scene in scenes() {
        let (pass, got, _, depth) = run(&gpu, &scene, scene.light.into(), Method::LightVolume);
        let ctx = &gpu.ctx;
        let shadow = read_texels(ctx, pass.shadow_map_texture().unwrap());
        let f_prime = read_texels(ctx, pass.f_prime_texture().unwrap());
        let depth_values = read_texels(ctx, &depth);
        let u = pass.uniforms();
        let f_size = config().f_prime_size;
        let twin = cpu::light_volume::scatter(&cpu::light_volume::LightVolumeInputs {
            uniforms: &u,
            shadow_map: &shadow,
            f_prime: (&f_prime, f_size.0, f_size.1),
            depth: &depth_values,
            view_proj: None,
            light_texture: None,
        });
        let (rmse, _) = relative_rmse_mae(&got, &twin);
        let worst = got
            .iter()
            .zip(&twin)
            .map(|(g, t)| (g - t).abs())
            .fold(0.0f32, f32::max);
        let mean = twin.iter().sum::<f32>() / twin.len() as f32;
        let (wi, _) = got
            .iter()
            .zip(&twin)
            .enumerate()
            .map(|(k, (g, t))| (k, (g - t).abs()))
            .fold((0, 0.0f32), |a, b| if b.1 > a.1 { b } else { a });
        println!(
            "  worst at ({}, {}): GPU {} twin {}",
            wi as u32 % SIZE.0,
            wi as u32 / SIZE.0,
            got[wi],
            twin[wi]
        );
        let stem = scene.name.replace(' ', "_");
        let wp = white(&twin);
        write_png(&format!("{stem}_twin"), &twin, wp);
        write_png(&format!("{stem}_gpu"), &got, wp);
        let diff: Vec<f32> = got
            .iter()
            .zip(&twin)
            .map(|(g, t)| 10.0 * (g - t).abs())
            .collect();
        write_png(&format!("{stem}_gpu_twin_diff_x10"), &diff, wp);
        println!(
            "{:22} GPU vs CPU twin: rel RMSE {rmse:.2e}, worst {:.2e} of the mean",
            scene.name,
            worst / mean
        );
        // What differs: the f32 order of the sums, and rays through a shared edge or vertex
        // of the mesh, which the twin's ray–triangle test (inclusive on both triangles, or
        // on neither) may count twice or not at all, where the rasteriser's fill rule counts
        // once (measured on lavapipe: one such pixel in the canopy, none elsewhere). So: all
        // but 0.1% of the pixels agree to 1e-3 of the mean, and the RMSE over those is tiny.
        let (outliers, close_rmse) = outliers_and_rest_rmse(&got, &twin, 1e-3 * mean);
        assert!(
            outliers * 1000 <= got.len(),
            "{}: {outliers} pixels differ from the twin",
            scene.name
        );
        println!("  {outliers} pixels differ; rel RMSE of the rest {close_rmse:.2e}");
        assert!(
            close_rmse <= 1e-4,
            "{}: GPU vs twin rel RMSE {close_rmse}",
            scene.name
        );
    }
}

/// The tile pass (`light_volume_tiles.wgsl`) against its twin (`cpu::light_volume_tiles`) on
/// the GPU's own vertices: the same coarse and culled tiles, the same draws and fans; and
/// coarse tiles do cut the triangles drawn (the sphere scene's ground and open sky).
#[test]
fn light_volume_tiles_match_their_cpu_twin() {
    let Some(gpu) = gpu() else {
        return;
    };
    let ctx = &gpu.ctx;
    for scene in scenes() {
        let (pass, _, _, _) = run(&gpu, &scene, scene.light.into(), Method::LightVolume);
        let ([vertices, flags, draws, indices], view_proj) = pass.light_volume_buffers().unwrap();
        let vertices: Vec<Vec4> = ctx
            .read_buffer::<[f32; 4]>(vertices)
            .unwrap()
            .into_iter()
            .map(Vec4::from_array)
            .collect();
        let flags: Vec<u32> = ctx.read_buffer(flags).unwrap();
        let draws: Vec<[u32; 5]> = ctx.read_buffer(draws).unwrap();
        let indices: Vec<u32> = ctx.read_buffer(indices).unwrap();
        let u = pass.uniforms();
        let tiles = cpu::light_volume_tiles::TileInputs {
            radius: u.vsm_range,
            grid: u.shadow_map_size,
            faces: 6,
            tan_half: 1.0,
            view_proj: Some(Mat4::from_cols_array(&view_proj)),
        };
        let (twin_flags, bounds) = cpu::light_volume_tiles::classify(&tiles, &vertices);
        let (mut twin_indices, _) =
            cpu::light_volume_tiles::initial_indices(tiles.grid, tiles.faces);
        let twin_draws =
            cpu::light_volume_tiles::emit(&tiles, &twin_flags, &bounds, &mut twin_indices);
        let differ = flags
            .iter()
            .zip(&twin_flags)
            .filter(|(a, b)| a != b)
            .count();
        let coarse = flags.iter().filter(|f| **f & 1 != 0).count();
        let visible = draws.iter().filter(|d| d[0] > 0).count();
        let drawn: u32 = draws.iter().map(|d| d[0] / 3).sum();
        let full = 6 * 2 * (u.shadow_map_size + 1).pow(2);
        println!(
            "{:22} {} tiles: {coarse} coarse, {visible} visible, {differ} differ from the twin; {drawn} triangles drawn of {full}",
            scene.name,
            flags.len()
        );
        // A vertex within f32 rounding of the planarity tolerance may be judged either way.
        assert!(
            differ * 1000 <= flags.len(),
            "{}: {differ} tiles differ",
            scene.name
        );
        for (k, (d, t)) in draws.iter().zip(&twin_draws).enumerate() {
            if flags[k] != twin_flags[k] {
                continue;
            }
            assert_eq!(d, t, "{}: tile {k}", scene.name);
            let (first, count) = (d[2] as usize, d[0] as usize);
            assert_eq!(
                indices[first..first + count],
                twin_indices[first..first + count]
            );
        }
        if scene.name == "sphere over a plane" {
            assert!(drawn * 4 < full, "{drawn} of {full} triangles drawn");
        }
    }
}

#[test]
fn auto_picks_the_light_volume_for_untextured_lights() {
    let Some(gpu) = gpu() else {
        return;
    };
    let scene = scenes().remove(0);
    let (pass, _, plan, _) = run(&gpu, &scene, scene.light.into(), Method::Auto { steps: 50 });
    println!("{plan}");
    assert_eq!(plan.scattering, ScatteringKind::LightVolume);
    assert!(
        plan.stages
            .iter()
            .any(|s| s.stage == Stage::LightVolume
                && s.reason.contains("Auto chose the light volume"))
    );
    assert!(
        pass.built_pipelines()
            .iter()
            .all(|p| !p.starts_with("march_")),
        "{:?}",
        pass.built_pipelines()
    );
    // Without FLOAT32_BLENDABLE, Method::LightVolume is an error and Auto is the hybrid.
    let plain = GpuContext::new().unwrap();
    if !plain
        .device
        .features()
        .contains(wgpu::Features::FLOAT32_BLENDABLE)
    {
        let mut pass = VolumetricShadowPass::new(&plain.device, &config()).unwrap();
        let mesh = pass.insert_mesh(&plain.device, &scene.meshes[0].0);
        let occluders = [Occluder {
            mesh,
            transform: Mat4::IDENTITY,
        }];
        let mut frame = VolumetricFrame {
            camera: scene.camera.into(),
            lights: scene.light.into(),
            medium: Medium { beta: scene.beta },
            occluders: &occluders,
            method: Method::LightVolume,
            scale: Scale::Full,
            upsample: Upsample::default(),
            size: SIZE,
        };
        let err = pass
            .prepare(&plain.device, &plain.queue, &frame)
            .unwrap_err();
        assert!(err.to_string().contains("FLOAT32_BLENDABLE"), "{err}");
        frame.method = Method::Auto { steps: 50 };
        let plan = pass.prepare(&plain.device, &plain.queue, &frame).unwrap();
        assert_eq!(plan.scattering, ScatteringKind::Hybrid { steps: 50 });
        assert!(format!("{plan}").contains("FLOAT32_BLENDABLE"));
    }
}

/// The stability sweep's "light volume: optically thick" leftover: at β = 10 (optical depth
/// ~80) the in-scattering is ~3e-35, the F′ table's values lie within 2⁷ of f32's smallest
/// normal and their differences between columns are subnormal. The fragment stage flushed
/// those (llvmpipe does; compute does not), so each fragment's F′ snapped to one column: the
/// light volume was 0.5% too bright on average, 2% at worst, whatever the occluders (the
/// ground alone gave the same), against the hybrid's 0.03%. Measured at 64² before the fix:
/// rel RMSE 0.0119, with 4× the columns 0.0073; at β = 3 it equalled the hybrid. The fragments
/// now carry F′ times 2³², undone by the resolve.
#[test]
fn light_volume_in_a_dense_medium_matches_the_exact_reference() {
    let Some(gpu) = gpu() else {
        return;
    };
    let mut scene = scenes().remove(0);
    scene.beta = 10.0;
    let (truth, _) = reference(&scene);
    let (_, got, _, _) = run(&gpu, &scene, scene.light.into(), Method::LightVolume);
    let (_, hybrid, _, _) = run(
        &gpu,
        &scene,
        scene.light.into(),
        Method::Hybrid { steps: 64 },
    );
    let (rmse, _) = relative_rmse_mae(&got, &truth);
    let (h_rmse, _) = relative_rmse_mae(&hybrid, &truth);
    println!(
        "{}: β = 10, rel RMSE light volume {rmse:.5}, hybrid 64 {h_rmse:.5}",
        gpu.ctx.describe()
    );
    assert!(got.iter().all(|v| v.is_finite()));
    assert!(rmse <= 0.002, "β = 10: light volume rel RMSE {rmse}");
}

/// A spotlight whose apex is 1e-3 from the eye, pointing along the view (the stability sweep's
/// "spotlight, eye at the apex"): its frustum's sides meet inside the camera's near plane, and
/// the rays enter the frustum where most of their airlight is. Clipped at the camera's near
/// plane, the light volume lost those entries (rel RMSE 4.14, the image 4× too bright); clipped
/// at its own near plane it is 0.0007 from brute force 2000 (which integrates the frustum's path
/// exactly from its entry).
#[test]
fn light_volume_with_the_eye_at_a_spotlights_apex() {
    let Some(gpu) = gpu() else {
        return;
    };
    let scene = scenes().remove(0);
    let cam = scene.camera;
    let spot = SpotLight {
        position: cam.eye + Vec3::new(1e-3, 0.0, 0.0),
        direction: cam.target - cam.eye,
        up: Vec3::Y,
        fov_deg: 30.0,
        intensity: Vec3::splat(60.0),
        falloff: None,
    };
    spot_against_brute_force(&gpu, &scene, spot, "apex");
}

/// A spotlight's shaft seen from the side, its rays passing near the apex, with only the
/// ground in the frustum: where a ray meets no shadow the light volume's sum is
/// F′(exit) − F′(entry), which brute force (whose F′ differences telescope where all is lit)
/// gives to f32 rounding. The side walls reach from the apex to the ray extent, and their
/// interpolated positions were off along the ray near the apex, where the airlight is
/// densest: a pixel noise in the shaft, ±0.1% at 512² in the report's spotlights_plain, where
/// it made the light volume's error exceed brute force 300's. The walls' crossings now come
/// from the frustum's planes.
#[test]
fn a_spotlight_s_side_walls_are_crossed_where_its_frustum_is() {
    let Some(gpu) = gpu() else {
        return;
    };
    let scene = Scene {
        name: "shaft from the side",
        camera: Camera {
            eye: Vec3::new(0.0, 3.0, 9.0),
            target: Vec3::new(0.0, 3.5, 0.0),
            up: Vec3::Y,
            fov_y_deg: 50.0,
            near: 0.1,
            far: 100.0,
        },
        light: PointLight {
            position: Vec3::new(0.3, 6.0, 0.2),
            intensity: Vec3::splat(40.0),
        },
        beta: 0.05,
        meshes: vec![ground()],
    };
    let spot = SpotLight {
        position: scene.light.position,
        direction: Vec3::new(0.1, -1.0, 0.05),
        up: Vec3::Z,
        fov_deg: 40.0,
        intensity: Vec3::splat(40.0),
        falloff: None,
    };
    let light = || Light::Spot {
        light: spot,
        texture: None,
        lit_steps: 1,
        placement: StepPlacement::Uniform,
    };
    let (_, got, plan, depth) = run(&gpu, &scene, light(), Method::LightVolume);
    let (_, brute, _, _) = run(&gpu, &scene, light(), Method::BruteForce { steps: 8 });
    assert_eq!(plan.scattering, ScatteringKind::LightVolume);
    // The shaft's pixels above the ground: rays that leave the frustum before any surface.
    let depth = read_texels(&gpu.ctx, &depth);
    let peak = brute.iter().fold(0.0f32, |m, &v| m.max(v));
    let mut worst = 0.0f32;
    let mut shaft = 0;
    for (k, (&g, &b)) in got.iter().zip(&brute).enumerate() {
        if depth[k] < 1.0 || b < 0.01 * peak {
            continue;
        }
        shaft += 1;
        worst = worst.max((g / b - 1.0).abs());
    }
    println!("shaft: {shaft} pixels against the sky, worst relative difference {worst:.2e}");
    assert!(shaft > 200, "only {shaft} shaft pixels against the sky");
    // Measured on lavapipe: 3.9e-5 with the interpolated positions, 3.6e-7 from the planes.
    assert!(worst < 5e-6, "worst relative difference {worst}");
}
