//! `VolumetricShadowPass` against the exact CPU ground truth (`reference::render_inscatter`:
//! exact ray–triangle visibility, adaptive quadrature), and the hybrid against brute force, on
//! the scenes at 96×64, plus the extreme-parameter sweep (never NaN or Inf).

use crepuscular::gpu::GpuContext;
use crepuscular::scene::{Camera, Medium, Mesh, PointLight};
use crepuscular::volumetric::{
    Method, Occluder, Scale, Upsample, VolumetricFrame, VolumetricShadowConfig,
    VolumetricShadowPass,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::metrics::relative_rmse_mae;
use crepuscular_dev::reference::point_light_inscatter;
use crepuscular_dev::render::{insert_meshes, render_depth};
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::read_texels;
use glam::{Mat4, Vec3};

const SIZE: (u32, u32) = (96, 64);

struct Scene {
    name: &'static str,
    camera: Camera,
    light: PointLight,
    beta: f32,
    meshes: Vec<(Mesh, Mat4)>,
}

fn scenes() -> Vec<Scene> {
    let (camera, sphere) = test_sphere_scene();
    let light = PointLight {
        position: Vec3::new(2.0, 5.0, 1.0),
        intensity: Vec3::splat(40.0),
    };
    let ground = (Mesh::quad(Vec3::ZERO, Vec3::Y, 200.0), Mat4::IDENTITY);
    let mut boxes = vec![ground.clone()];
    for i in -1..=1 {
        for k in -1..=1 {
            let c = Vec3::new(1.6 * i as f32, 0.0, 1.6 * k as f32);
            boxes.push((
                Mesh::cuboid(c + Vec3::new(-0.4, 0.0, -0.4), c + Vec3::new(0.4, 1.2, 0.4)),
                Mat4::IDENTITY,
            ));
        }
    }
    let crown = vec![
        ground.clone(),
        (
            Mesh::crown(Vec3::new(0.0, 0.3, 0.0), 1.5, 1.5, 12),
            Mat4::IDENTITY,
        ),
    ];
    let roof = vec![
        ground.clone(),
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
            meshes: sphere.clone(),
        },
        Scene {
            name: "box grid",
            camera,
            light,
            beta: 0.08,
            meshes: boxes,
        },
        Scene {
            name: "concave crown",
            camera,
            light: PointLight {
                position: Vec3::new(0.5, 4.0, 0.3),
                ..light
            },
            beta: 0.08,
            meshes: crown,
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
        Scene {
            name: "light inside the view",
            camera,
            light: PointLight {
                position: Vec3::new(-1.2, 2.2, 0.5),
                intensity: Vec3::splat(10.0),
            },
            beta: 0.1,
            meshes: sphere,
        },
    ]
}

/// A pass with the meshes inserted, their occluders and world triangles, and the caller's depth
/// buffer of them seen from `camera`.
fn pass_for(
    ctx: &GpuContext,
    config: &VolumetricShadowConfig,
    meshes: &[(Mesh, Mat4)],
    camera: &Camera,
) -> (
    VolumetricShadowPass,
    Vec<Occluder>,
    Vec<[Vec3; 3]>,
    wgpu::Texture,
) {
    let mut pass = VolumetricShadowPass::new(&ctx.device, config).unwrap();
    let (occluders, triangles) = insert_meshes(&mut pass, &ctx.device, meshes);
    let depth = render_depth(ctx, camera, &triangles, SIZE);
    (pass, occluders, triangles, depth)
}

/// The GPU in-scattering at scale 1 (the scattering texture itself), per pixel.
fn gpu_inscatter(
    ctx: &GpuContext,
    scene: &Scene,
    method: Method,
) -> (Vec<f32>, crepuscular::volumetric::VolumetricPlan) {
    let config = VolumetricShadowConfig {
        shadow_map_size: 1024,
        f_prime_size: (512, 1024),
        ..Default::default()
    };
    let (mut pass, occluders, _, depth) = pass_for(ctx, &config, &scene.meshes, &scene.camera);
    let frame = VolumetricFrame {
        camera: scene.camera.into(),
        lights: scene.light.into(),
        medium: Medium { beta: scene.beta },
        occluders: &occluders,
        method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let (plan, _) = pass_frame(ctx, &mut pass, &frame, &depth, [0.0; 4]);
    let s = read_texels(ctx, pass.scattering_texture().unwrap());
    (s.chunks_exact(4).map(|c| c[0]).collect(), plan)
}

/// The exact in-scattering of `scene`, and its unshadowed airlight.
fn reference(scene: &Scene) -> (Vec<f32>, Vec<f32>) {
    point_light_inscatter(scene.camera, scene.light, scene.beta, &scene.meshes, SIZE)
}

#[test]
fn hybrid_and_brute_force_match_the_exact_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    for scene in scenes() {
        let (truth, unshadowed) = reference(&scene);
        // How much the shadows change the image: the errors must be far below it.
        let (signal, _) = relative_rmse_mae(&unshadowed, &truth);
        let (hybrid, plan) = gpu_inscatter(&ctx, &scene, Method::Hybrid { steps: 128 });
        let (brute, _) = gpu_inscatter(&ctx, &scene, Method::BruteForce { steps: 512 });
        let (h_rmse, h_mae) = relative_rmse_mae(&hybrid, &truth);
        let (b_rmse, b_mae) = relative_rmse_mae(&brute, &truth);
        let (hb_rmse, _) = relative_rmse_mae(&hybrid, &brute);
        println!(
            "{}: {:22} shadows {signal:.3} | hybrid rel RMSE {h_rmse:.4} MAE {h_mae:.4} | brute rel RMSE {b_rmse:.4} MAE {b_mae:.4} | hybrid vs brute {hb_rmse:.4} | eye in shadow: {}",
            ctx.describe(),
            scene.name,
            plan.eye_in_shadow
        );
        assert!(hybrid.iter().chain(&brute).all(|v| v.is_finite()));
        if scene.name == "eye inside a shadow" {
            assert!(plan.eye_in_shadow);
        }
        // Tolerances, relative to the image mean (measured on lavapipe: RMSE ≤ 0.02, MAE ≤
        // 0.011, hybrid vs brute ≤ 0.024). What remains is the shadow map's resolution at
        // shadow edges, the F′ table's interpolation and the steps. `signal` is how far the
        // shadows move the image from the unshadowed airlight: the error must be well below it.
        assert!(
            h_mae <= 0.02 && b_mae <= 0.02,
            "{}: MAE hybrid {h_mae}, brute {b_mae}",
            scene.name
        );
        assert!(
            h_rmse <= 0.04 && b_rmse <= 0.04,
            "{}: RMSE hybrid {h_rmse}, brute {b_rmse}",
            scene.name
        );
        assert!(
            hb_rmse <= 0.04,
            "{}: hybrid vs brute force {hb_rmse}",
            scene.name
        );
        assert!(
            h_rmse < 0.5 * signal && b_rmse < 0.5 * signal,
            "{}: shadows {signal} vs error {h_rmse}",
            scene.name
        );
    }
}

/// The extreme-parameter sweep: every output is finite and the error against the exact
/// reference stays bounded. (name, scene, tolerance on the relative RMSE; measured on lavapipe:
/// ≤ 3e-4 for every case.)
fn extreme_cases() -> Vec<(&'static str, Scene, f64)> {
    let base = scenes().into_iter().next().unwrap();
    let with = |f: &dyn Fn(&mut Scene)| {
        let mut s = Scene {
            name: base.name,
            camera: base.camera,
            light: base.light,
            beta: base.beta,
            meshes: base.meshes.clone(),
        };
        f(&mut s);
        s
    };
    let scaled = |k: f32| {
        with(&|s: &mut Scene| {
            let m = Mat4::from_scale(Vec3::splat(k));
            s.camera.eye *= k;
            s.camera.target *= k;
            s.camera.near *= k;
            s.camera.far *= k;
            s.light.position *= k;
            s.beta /= k;
            s.meshes = s
                .meshes
                .iter()
                .map(|(mesh, t)| (mesh.clone(), m * *t))
                .collect();
        })
    };
    vec![
        ("thin, β = 1e-6", with(&|s| s.beta = 1e-6), 0.01),
        ("thick, β = 1", with(&|s| s.beta = 1.0), 0.01),
        ("optically thick, β = 10", with(&|s| s.beta = 10.0), 0.01),
        (
            "light at the eye",
            with(&|s| s.light.position = s.camera.eye + Vec3::new(1e-3, 0.0, 0.0)),
            0.01,
        ),
        (
            "light behind the camera",
            with(&|s| s.light.position = Vec3::new(0.5, 2.5, 12.0)),
            0.01,
        ),
        (
            "light inside the sphere",
            with(&|s| s.light.position = Vec3::new(0.0, 1.0, 0.0)),
            0.01,
        ),
        (
            "grazing view",
            with(&|s| {
                s.camera.eye = Vec3::new(0.0, 0.02, 8.0);
                s.camera.target = Vec3::new(0.0, 0.02, 0.0);
                // Below the near plane the caller's depth buffer cannot hold the ground (any
                // rasteriser clips it), while the reference would: keep near below the eye height.
                s.camera.near = 0.005;
            }),
            0.01,
        ),
        ("far plane 1e5", with(&|s| s.camera.far = 1e5), 0.01),
        ("far plane 0.5", with(&|s| s.camera.far = 0.5), 0.01),
        ("tiny scene (×1e-3)", scaled(1e-3), 0.01),
        ("huge scene (×1e3)", scaled(1e3), 0.01),
    ]
}

#[test]
fn extreme_parameters_stay_finite_and_bounded() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    for (name, scene, tol) in extreme_cases() {
        let (truth, unshadowed) = reference(&scene);
        let (hybrid, plan) = gpu_inscatter(&ctx, &scene, Method::Hybrid { steps: 64 });
        let mean_of = |v: &[f32]| v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len() as f64;
        assert!(
            hybrid.iter().all(|v| v.is_finite() && *v >= 0.0),
            "{name}: non-finite output"
        );
        let mean = truth.iter().map(|&v| f64::from(v)).sum::<f64>() / truth.len() as f64;
        let (rmse, mae) = if mean > 0.0 {
            relative_rmse_mae(&hybrid, &truth)
        } else {
            (0.0, 0.0)
        };
        let max_abs = hybrid
            .iter()
            .zip(&truth)
            .map(|(g, t)| (g - t).abs())
            .fold(0.0f32, f32::max);
        println!(
            "{name:26} ref mean {mean:.3e} rel RMSE {rmse:.4} MAE {mae:.4} max |err| {max_abs:.3e} ({:?})",
            plan.scattering
        );
        if mean > 1e-9 * mean_of(&unshadowed) {
            assert!(rmse <= tol, "{name}: relative RMSE {rmse} > {tol}");
        } else {
            // The light is enclosed: the exact answer is (numerically) 0. What the GPU lets
            // through is the shadow-map bias's thin lit shell around the enclosure, measured
            // against what the light would give unoccluded.
            let leak = mean_of(&hybrid) / mean_of(&unshadowed);
            println!("{name:26} leak {leak:.2e} of the unoccluded in-scattering");
            assert!(leak <= 0.01, "{name}: leak {leak}");
        }
    }
}

/// Spotlights against `reference::render_spot_inscatter`: untextured and textured, the eye
/// outside the frustum looking through it, the eye inside it, and a frustum edge across the view.
#[test]
fn spotlights_match_the_exact_reference() {
    use crepuscular::gpu::create_light_texture;
    use crepuscular::reference::{SpotScene, render_spot_inscatter};
    use crepuscular::scene::{LightTexture, SpotLight};
    use crepuscular::volumetric::{Light, StepPlacement};
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (camera, meshes) = test_sphere_scene();
    let cookie = LightTexture::cookie(64);
    let gpu_tex = create_light_texture(&ctx.device, &ctx.queue, &cookie);
    let view = gpu_tex.create_view(&Default::default());
    let down = SpotLight {
        position: Vec3::new(2.5, 5.0, 1.5),
        direction: Vec3::new(-2.5, -5.0, -1.5),
        up: Vec3::Z,
        fov_deg: 50.0,
        intensity: Vec3::splat(60.0),
        falloff: None,
    };
    let behind = SpotLight {
        position: Vec3::new(0.5, 3.0, 10.0),
        direction: Vec3::new(-0.5, -2.0, -10.0),
        up: Vec3::Y,
        fov_deg: 40.0,
        intensity: Vec3::splat(80.0),
        falloff: None,
    };
    let edge = SpotLight {
        direction: Vec3::new(-4.5, -5.0, -1.5),
        fov_deg: 30.0,
        ..down
    };
    let cases = [
        ("eye outside, untextured", down, false),
        ("eye outside, textured", down, true),
        ("eye inside the frustum, textured", behind, true),
        ("frustum edge across the view", edge, false),
    ];
    let config = VolumetricShadowConfig {
        shadow_map_size: 1024,
        f_prime_size: (512, 1024),
        ..Default::default()
    };
    let (mut pass, occluders, triangles, depth) = pass_for(&ctx, &config, &meshes, &camera);
    for (name, light, textured) in cases {
        let scene = SpotScene {
            camera,
            light,
            texture: textured.then(|| cookie.clone()),
            medium: Medium { beta: 0.05 },
            triangles: triangles.clone(),
        };
        let truth = render_spot_inscatter(
            &scene,
            SIZE.0,
            SIZE.1,
            &crepuscular::reference::ReferenceOptions {
                rel_tol: 1e-5,
                threads: 0,
            },
        )
        .unwrap();
        let truth: Vec<f32> = truth.inscatter.iter().map(|v| v.x + v.y + v.z).collect();
        let mut results = Vec::new();
        for method in [
            Method::Hybrid { steps: 150 },
            Method::BruteForce { steps: 600 },
        ] {
            let frame = VolumetricFrame {
                camera: camera.into(),
                lights: Light::Spot {
                    light,
                    texture: textured.then_some(&view),
                    lit_steps: 150,
                    placement: StepPlacement::SeedPlanes,
                }
                .into(),
                medium: Medium { beta: 0.05 },
                occluders: &occluders,
                method,
                scale: Scale::Full,
                upsample: Upsample::default(),
                size: SIZE,
            };
            pass_frame(&ctx, &mut pass, &frame, &depth, [0.0; 4]);
            let s = read_texels(&ctx, pass.scattering_texture().unwrap());
            let img: Vec<f32> = s.chunks_exact(4).map(|c| c[0] + c[1] + c[2]).collect();
            assert!(
                img.iter().all(|v| v.is_finite() && *v >= 0.0),
                "{name}: non-finite"
            );
            results.push(relative_rmse_mae(&img, &truth));
        }
        let lit = truth.iter().filter(|v| **v > 0.0).count();
        println!(
            "{}: {name:34} lit pixels {lit:4} | hybrid rel RMSE {:.4} MAE {:.4} | brute rel RMSE {:.4} MAE {:.4}",
            ctx.describe(),
            results[0].0,
            results[0].1,
            results[1].0,
            results[1].1
        );
        assert!(lit > 200, "{name}: the frustum must reach the view");
        if !name.contains("inside") {
            assert!(
                lit < truth.len(),
                "{name}: the frustum must cover only part of the view"
            );
        }
        for (rmse, mae) in results {
            // Measured on lavapipe: RMSE ≤ 0.018, MAE ≤ 0.006 (the textured hybrid, 150 steps).
            assert!(
                rmse <= 0.04 && mae <= 0.015,
                "{name}: rel RMSE {rmse}, MAE {mae}"
            );
        }
    }
}

/// Low-resolution scattering brought back with the depth-aware filters, against the exact
/// full-resolution reference; and the depth test of the filter matters at silhouettes (a plain
/// tent, the same filter with an infinite threshold, leaks light across them).
#[test]
fn upsampled_scattering_matches_the_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes().into_iter().next().unwrap();
    let (truth, _) = reference(&scene);
    let config = VolumetricShadowConfig {
        shadow_map_size: 1024,
        f_prime_size: (512, 1024),
        ..Default::default()
    };
    let (mut pass, occluders, _, depth) = pass_for(&ctx, &config, &scene.meshes, &scene.camera);
    let mut composite = |scale: Scale, upsample: Upsample| {
        let frame = VolumetricFrame {
            camera: scene.camera.into(),
            lights: scene.light.into(),
            medium: Medium { beta: scene.beta },
            occluders: &occluders,
            method: Method::Hybrid { steps: 128 },
            scale,
            upsample,
            size: SIZE,
        };
        // Over black, the composite is the in-scattering itself (f16).
        let (_, color) = pass_frame(&ctx, &mut pass, &frame, &depth, [0.0, 0.0, 0.0, 1.0]);
        read_texels(&ctx, &color)
            .chunks_exact(4)
            .map(|c| c[0])
            .collect::<Vec<f32>>()
    };
    // The default: a coarse texel is dropped when its depth differs from the pixel's by more
    // than half (measured here: 0.05 drops too much on the grazing ground, where depth changes
    // fast from texel to texel, and is worse than no depth test at all).
    let tent = Upsample::default();
    let bilateral = Upsample::Bilateral {
        spatial_sigma: 0.8,
        depth_sigma: 0.5,
    };
    let plain = Upsample::DepthThreshold { relative: 1e30 };
    let mut rows = Vec::new();
    for (name, scale, up) in [
        ("full", Scale::Full, tent),
        ("1/2 tent", Scale::Half, tent),
        ("1/2 bilateral", Scale::Half, bilateral),
        ("1/2 plain tent", Scale::Half, plain),
        ("1/4 tent", Scale::Quarter, tent),
        ("1/4 bilateral", Scale::Quarter, bilateral),
        ("1/4 plain tent", Scale::Quarter, plain),
        (
            "1/4 tent 0.05",
            Scale::Quarter,
            Upsample::DepthThreshold { relative: 0.05 },
        ),
        (
            "1/2 tent 0.05",
            Scale::Half,
            Upsample::DepthThreshold { relative: 0.05 },
        ),
    ] {
        let img = composite(scale, up);
        assert!(img.iter().all(|v| v.is_finite()), "{name}");
        let (rmse, mae) = relative_rmse_mae(&img, &truth);
        println!(
            "{}: upsample {name:15} rel RMSE {rmse:.4} MAE {mae:.4}",
            ctx.describe()
        );
        rows.push((name, rmse, mae));
    }
    let get = |n: &str| rows.iter().find(|r| r.0 == n).unwrap();
    for n in ["1/2 tent", "1/2 bilateral", "1/4 tent", "1/4 bilateral"] {
        assert!(get(n).1 <= 0.2, "{n}: {:?}", get(n));
    }
    // The depth test must help (at silhouettes, where a plain tent leaks), in RMSE and in MAE.
    for (a, b) in [
        ("1/4 tent", "1/4 plain tent"),
        ("1/2 tent", "1/2 plain tent"),
    ] {
        assert!(
            get(a).1 < get(b).1 && get(a).2 < get(b).2,
            "{a} vs {b}: {rows:?}"
        );
    }
}
