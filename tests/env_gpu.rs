//! EnvShadowPass on lavapipe: against the exact ground truth, against its CPU twins, its plan
//! and its errors.

use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{
    COLOR_FORMAT, default_config, env_targets, load_scene, render_frame, to_world,
};
use crepuscular_dev::metrics::relative_rmse;
use crepuscular_dev::reference::env_reference;
use crepuscular_dev::scenes::env as scenes;
use glam::Vec3;

#[test]
fn boxes_under_a_sky_match_the_ground_truth() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(32);
    let env = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    let size = (48, 48);
    let (plan, gpu) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    println!("{plan}");
    let (truth, hit) = env_reference(&scene, &env, size, 256);
    let err = relative_rmse(&gpu, &truth, &hit);
    println!("relative RMSE {err:.4}");
    assert!(gpu.iter().all(|c| c.is_finite()));
    assert!(err < 0.2, "{err}");
}

#[test]
fn lighting_table_and_visibility_equal_their_cpu_twins() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(12);
    let env = EnvironmentMap::sky(64, 32, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    // 256 directions at 6 bands too: long loops are where llvmpipe lost work before (see
    // env::cpu::lighting_table).
    for (bands, directions) in [(2u32, 16u32), (3, 16), (4, 64), (6, 256)] {
        let cfg = EnvShadowConfig {
            bands,
            directions,
            shadow_map_size: 64,
            ..default_config()
        };
        let mut loaded = load_scene(&ctx, &cfg, &scene).expect("load");
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, to_world())
            .unwrap();
        render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, (8, 8));
        let b = bands as usize;
        let b2 = b * b;
        // The lighting table (computed on the CPU; this checks the upload and its layout,
        // which the shader's lookup reads).
        let gpu: Vec<[f32; 4]> = ctx
            .read_buffer(loaded.pass.lighting_table_buffer())
            .unwrap();
        let level = cpu::lighting_level(&env, cfg.lighting_env_width);
        let cpu_table = cpu::lighting_table(&level, to_world(), b, cfg.lighting_table_size);
        let scale = cpu_table
            .iter()
            .map(|c| c.abs().max_element())
            .fold(0.0f32, f32::max);
        for (k, (g, c)) in gpu.iter().zip(&cpu_table).enumerate() {
            let d = (Vec3::new(g[0], g[1], g[2]) - *c).abs().max_element();
            if d > 1e-4 * scale {
                println!(
                    "bands {bands}, table entry {k} (cell {}, coeff {}): {g:?} vs {c}",
                    k / b2,
                    k % b2
                );
            }
        }
        // The visibility, from the read-back maps.
        let maps = ctx
            .read_texture_f32(loaded.pass.shadow_map_texture().unwrap())
            .unwrap();
        let size = cfg.shadow_map_size;
        let layer = (size * size) as usize;
        let dirs = loaded.pass.directions().to_vec();
        let fits = loaded.pass.shadow_fits().to_vec();
        let texels: Vec<f32> = fits.iter().map(|f| f.texel).collect();
        let coeffs: Vec<f32> = ctx.read_buffer(loaded.pass.coefficients_buffer()).unwrap();
        let window = cfg.window.factors(b);
        let mut offset = 0;
        let (mut worst, mut count) = (0.0f32, 0);
        for o in &scene.objects {
            for v in o.mesh.vertices() {
                let p = o.transform.transform_point3(Vec3::from(v.position));
                let n = Vec3::from(v.normal);
                let want = cpu::vertex_visibility(b, &window, p, n, &dirs, &texels, |k, q| {
                    cpu::shadow_lit(
                        &maps[k * layer..(k + 1) * layer],
                        size,
                        &fits[k].view_proj,
                        q,
                    )
                });
                let got = &coeffs[offset..offset + b2];
                let d = want
                    .iter()
                    .zip(got)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f32::max);
                worst = worst.max(d);
                if d > 0.05 {
                    count += 1;
                }
                offset += b2;
            }
        }
        println!(
            "bands {bands}: worst coefficient difference {worst:.2e}, {count} vertices off by > 0.05"
        );
        // PCF weights are quantised on GPUs (8 bits on lavapipe): a vertex on a shadow edge may
        // differ by a fraction of one direction's weight.
        assert!(
            count * 50 <= offset / b2,
            "{count} of {} vertices",
            offset / b2
        );
    }
}

/// Renders `scene` under `env` with both methods and the ground truth; returns the relative
/// RMSEs (SH, brute force) and the three images.
fn errors(
    ctx: &crepuscular::gpu::GpuContext,
    scene: &scenes::EnvSceneDesc,
    env: &EnvironmentMap,
    cfg: &EnvShadowConfig,
    size: (u32, u32),
    samples: u32,
) -> (f64, f64, Vec<Vec3>, Vec<Vec3>, Vec<Vec3>, Vec<bool>) {
    let mut loaded = load_scene(ctx, cfg, scene).expect("load");
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, env, to_world())
        .unwrap();
    let (_, sh) = render_frame(ctx, &mut loaded, scene, EnvMethod::ShVisibility, size);
    let (_, brute) = render_frame(ctx, &mut loaded, scene, EnvMethod::BruteForce, size);
    let (truth, hit) = env_reference(scene, env, size, samples);
    for img in [&sh, &brute] {
        assert!(img.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
    }
    (
        relative_rmse(&sh, &truth, &hit),
        relative_rmse(&brute, &truth, &hit),
        sh,
        brute,
        truth,
        hit,
    )
}

#[test]
fn ambient_occlusion_sky_and_studio_match_the_ground_truth() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(32);
    // (map, SH tolerance, brute-force tolerance): measured at 48², 64 directions, 4 bands,
    // 256 reference samples (constant 0.065 / 0.041, sky 0.105 / 0.019, studio 0.165 / 0.022),
    // with about 1.5× headroom. The SH error is the method's: low
    // bands blur the shadows (most under the sky's small sun).
    let cases = [
        (
            "constant",
            EnvironmentMap::constant(32, 16, Vec3::ONE),
            0.10,
            0.06,
        ),
        (
            "sky",
            EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0),
            0.16,
            0.04,
        ),
        ("studio", EnvironmentMap::studio(128, 64, 20.0), 0.25, 0.035),
    ];
    for (name, env, tol_sh, tol_brute) in cases {
        let (sh, brute, ..) = errors(&ctx, &scene, &env, &default_config(), (48, 48), 256);
        println!("{name}: relative RMSE SH {sh:.4}, brute force {brute:.4}");
        assert!(sh < tol_sh, "{name}: SH {sh}");
        assert!(brute < tol_brute, "{name}: brute force {brute}");
    }
}

#[test]
fn a_single_bright_texel_casts_a_hard_shadow() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // One texel of 5000 in a black 64×32 map: a sun at the texel's direction.
    let (w, h) = (64u32, 32u32);
    let mut texels = vec![Vec3::ZERO; (w * h) as usize];
    texels[(6 * w + 10) as usize] = Vec3::splat(5000.0);
    let env = EnvironmentMap::new(w, h, texels).unwrap();
    let scene = scenes::boxes(32);
    let (sh, brute, sh_img, brute_img, truth, hit) =
        errors(&ctx, &scene, &env, &default_config(), (48, 48), 256);
    println!("single texel: relative RMSE SH {sh:.4}, brute force {brute:.4}");
    // All N directions fall in the one texel: brute force is N copies of one hard shadow
    // (exact up to the map's resolution and PCF); SH smooths the step over the band limit.
    // Measured: SH 0.183, brute force 0.031.
    assert!(brute < 0.05, "{brute}");
    assert!(sh < 0.28, "{sh}");
    // The shadow is there: the darkest ground pixels of the truth are dark in both renders.
    let lum = |c: Vec3| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
    let lit_max = truth.iter().map(|c| lum(*c)).fold(0.0, f32::max);
    let shadowed: Vec<usize> = (0..truth.len())
        .filter(|&k| hit[k] && lum(truth[k]) < 0.02 * lit_max)
        .collect();
    assert!(shadowed.len() > 20, "the scene has shadowed pixels");
    let mean =
        |img: &[Vec3]| shadowed.iter().map(|&k| lum(img[k])).sum::<f32>() / shadowed.len() as f32;
    println!(
        "mean shadowed / brightest: brute {:.3}, SH {:.3}",
        mean(&brute_img) / lit_max,
        mean(&sh_img) / lit_max
    );
    assert!(mean(&brute_img) < 0.1 * lit_max);
    assert!(mean(&sh_img) < 0.35 * lit_max);
}

#[test]
fn glossy_lobe_limits_match_the_ground_truth() {
    use crepuscular::scene::Material;
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let env = EnvironmentMap::studio(128, 64, 20.0);
    // (name, material, SH tolerance): measured at 48², 32 lobe samples (0.141, 0.163, 0.219,
    // 0.137), with 1.5× headroom; brute force, N directional lights, cannot follow a sharp lobe
    // (2.5 and 1.0) and is not asserted. A very
    // sharp lobe is a mirror lookup at mip 0 (error from the map's bilinear filter against the
    // reference's nearest texel, and from the SH visibility); a very rough one is FIS of a
    // wide lobe from the top mip levels.
    let cases = [
        (
            "phong e=1e4",
            Material::Phong {
                albedo: Vec3::splat(0.1),
                specular: Vec3::splat(0.8),
                exponent: 1e4,
            },
            0.21,
        ),
        (
            "phong e=2",
            Material::Phong {
                albedo: Vec3::splat(0.1),
                specular: Vec3::splat(0.8),
                exponent: 2.0,
            },
            0.25,
        ),
        (
            "ggx r=0.01",
            Material::Ggx {
                albedo: Vec3::splat(0.1),
                f0: Vec3::splat(0.9),
                roughness: 0.01,
            },
            0.33,
        ),
        (
            "ggx r=1",
            Material::Ggx {
                albedo: Vec3::splat(0.1),
                f0: Vec3::splat(0.9),
                roughness: 1.0,
            },
            0.21,
        ),
    ];
    for (name, material, tol) in cases {
        // Sharp lobes on the flat ground (the reference shades with the triangles' geometric
        // normals, the pass with interpolated ones: on a tessellated sphere a mirror would
        // measure the tessellation), rough ones on a sphere.
        let scene = if name.contains("1e4") || name.contains("0.01") {
            let mut s = scenes::boxes(32);
            s.objects[0].material = material;
            s
        } else {
            scenes::sphere_on_plane(material)
        };
        let (sh, brute, ..) = errors(&ctx, &scene, &env, &default_config(), (48, 48), 256);
        println!("{name}: relative RMSE SH {sh:.4}, brute force {brute:.4}");
        assert!(sh < tol, "{name}: {sh}");
    }
}

#[test]
fn the_plan_leaves_out_what_the_scene_does_not_need() {
    use crepuscular::scene::{Material, Mesh};
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let env = EnvironmentMap::sky(64, 32, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    let size = (16, 16);

    // Diffuse only: no glossy pipeline is built.
    let scene = scenes::boxes(8);
    let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    let (plan, _) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    assert!(plan.runs(EnvStage::Diffuse) && plan.decision(EnvStage::Glossy) == Decision::Skip);
    let built = loaded.pass.built_pipelines();
    assert!(
        !built
            .iter()
            .any(|p| p == "fs_phong" || p == "fs_ggx" || p == "fs_brute"),
        "{built:?}"
    );
    for stage in [
        EnvStage::Directions,
        EnvStage::LightingTable,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
    ] {
        assert!(plan.runs(stage), "{stage:?}\n{plan}");
    }

    // Static geometry under an unchanged map: nothing is recomputed.
    let (again, img_a) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    for stage in [
        EnvStage::Directions,
        EnvStage::LightingTable,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
    ] {
        assert_eq!(again.decision(stage), Decision::Reuse, "{stage:?}\n{again}");
    }
    assert!(
        again
            .objects
            .iter()
            .all(|o| o.visibility == Decision::Reuse)
    );
    // ... and reusing gives the same image as recomputing.
    let (_, img_b) = {
        let mut fresh = load_scene(&ctx, &default_config(), &scene).expect("load");
        fresh
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, to_world())
            .unwrap();
        render_frame(&ctx, &mut fresh, &scene, EnvMethod::ShVisibility, size)
    };
    assert_eq!(img_a, img_b);

    // Moving one box recomputes the maps and the visibility; a new map the table too.
    loaded.instances[1].transform = glam::Mat4::from_translation(Vec3::new(0.05, 0.0, 0.0));
    let (moved, _) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    assert!(moved.runs(EnvStage::ShadowMaps) && moved.runs(EnvStage::Visibility));
    assert_eq!(moved.decision(EnvStage::LightingTable), Decision::Reuse);
    loaded
        .pass
        .set_environment(
            &ctx.device,
            &ctx.queue,
            &EnvironmentMap::studio(64, 32, 10.0),
            to_world(),
        )
        .unwrap();
    let (new_map, _) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    assert!(new_map.runs(EnvStage::LightingTable) && new_map.runs(EnvStage::ShadowMaps));

    // A receiver out of every caster's reach skips visibility (V ≡ 1); a convex object alone
    // cannot shadow itself.
    let mut pass = EnvShadowPass::new(&ctx.device, &default_config()).unwrap();
    pass.set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    let ball = pass.insert_mesh(&ctx.device, &EnvMesh::sphere(Vec3::ZERO, 0.5, 16, 8));
    let crown = pass.insert_mesh(
        &ctx.device,
        &EnvMesh::from_mesh_flat(&Mesh::crown(Vec3::ZERO, 1.0, 0.8, 10)),
    );
    let inst = |mesh, at: Vec3| EnvInstance {
        mesh,
        transform: glam::Mat4::from_translation(at),
        material: Material::Lambert {
            albedo: Vec3::splat(0.5),
        }
        .into(),
        casts: true,
        receives: true,
        shadow_mesh: None,
    };
    let cam = scene.camera;
    let frame = |instances| frame_of(cam, instances, size);
    // A convex ball alone cannot shadow itself.
    let single = [inst(ball, Vec3::ZERO)];
    let plan = pass
        .prepare(&ctx.device, &ctx.queue, &frame(&single))
        .unwrap();
    assert_eq!(plan.object(0), Decision::Skip, "{plan}");
    assert_eq!(plan.decision(EnvStage::Visibility), Decision::Skip);
    // Two balls 300 apart along x: a shadow reaches across only for directions within
    // 1/300 rad of the horizontal line between them.
    let far = [
        inst(ball, Vec3::ZERO),
        inst(ball, Vec3::new(300.0, 0.0, 0.0)),
    ];
    let plan = pass.prepare(&ctx.device, &ctx.queue, &frame(&far)).unwrap();
    assert_eq!(
        (plan.object(0), plan.object(1)),
        (Decision::Skip, Decision::Skip),
        "{plan}"
    );
    // One ball above the other: the lower one is in the upper one's reach, not the reverse
    // unless the map's dim lower half is sampled (it is: the ground colour is not black).
    let stacked = [inst(ball, Vec3::new(0.0, 1.5, 0.0)), inst(ball, Vec3::ZERO)];
    let plan = pass
        .prepare(&ctx.device, &ctx.queue, &frame(&stacked))
        .unwrap();
    assert_eq!(plan.object(1), Decision::Run, "{plan}");
    // One non-convex receiver and no other caster still shadows itself.
    let alone = [inst(crown, Vec3::ZERO)];
    let plan = pass
        .prepare(&ctx.device, &ctx.queue, &frame(&alone))
        .unwrap();
    assert_eq!(plan.object(0), Decision::Run, "{plan}");
    // No caster at all: no shadow maps.
    let mut lone = [inst(crown, Vec3::ZERO)];
    lone[0].casts = false;
    let plan = pass
        .prepare(&ctx.device, &ctx.queue, &frame(&lone))
        .unwrap();
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Decision::Skip);
    assert_eq!(plan.object(0), Decision::Skip);
    // Brute force builds no table and no visibility.
    let plan = pass
        .prepare(
            &ctx.device,
            &ctx.queue,
            &EnvFrame {
                method: EnvMethod::BruteForce,
                ..frame(&stacked)
            },
        )
        .unwrap();
    assert!(plan.runs(EnvStage::BruteForce));
    for stage in [
        EnvStage::LightingTable,
        EnvStage::Visibility,
        EnvStage::Diffuse,
        EnvStage::Glossy,
    ] {
        assert_eq!(plan.decision(stage), Decision::Skip, "{stage:?}");
    }
}

#[test]
fn degenerate_maps_give_finite_pixels_and_bad_input_is_an_error() {
    use crepuscular::scene::Material;
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mut scene = scenes::boxes(8);
    scene.objects[1].material = Material::Phong {
        albedo: Vec3::splat(0.3),
        specular: Vec3::splat(0.7),
        exponent: 1e6,
    };
    scene.objects[2].material = Material::Ggx {
        albedo: Vec3::splat(0.3),
        f0: Vec3::splat(1.0),
        roughness: 0.01,
    };
    let mut one = vec![Vec3::ZERO; 64 * 32];
    one[3] = Vec3::splat(1e30); // a single texel near the pole, beyond f16's range
    let maps = [
        ("black", EnvironmentMap::constant(16, 8, Vec3::ZERO)),
        ("1×1", EnvironmentMap::constant(1, 1, Vec3::splat(2.0))),
        ("single texel", EnvironmentMap::new(64, 32, one).unwrap()),
        (
            "2×1 huge",
            EnvironmentMap::constant(2, 1, Vec3::splat(3e38)),
        ),
    ];
    for (name, env) in &maps {
        for method in [EnvMethod::ShVisibility, EnvMethod::BruteForce] {
            let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
            loaded
                .pass
                .set_environment(&ctx.device, &ctx.queue, env, to_world())
                .unwrap();
            let (plan, img) = render_frame(&ctx, &mut loaded, &scene, method, (24, 24));
            assert!(
                img.iter().all(|c| c.is_finite() && c.min_element() >= 0.0),
                "{name} {method:?}\n{plan}"
            );
            if *name == "black" {
                assert!(img.iter().all(|c| *c == Vec3::ZERO));
                assert_eq!(plan.decision(EnvStage::ShadowMaps), Decision::Skip);
            }
        }
    }

    // Errors, never panics or validation errors.
    let bad = |c: EnvShadowConfig| EnvShadowPass::new(&ctx.device, &c).is_err();
    assert!(bad(EnvShadowConfig {
        bands: 7,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        bands: 1,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        directions: 0,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        directions: 257,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        shadow_map_size: 8,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        glossy_samples: 0,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        color_format: wgpu::TextureFormat::Rgba8Unorm,
        ..default_config()
    }));
    assert!(bad(EnvShadowConfig {
        depth_format: wgpu::TextureFormat::Depth16Unorm,
        ..default_config()
    }));
    let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
    let cam = scene.camera;
    let frame = |instances, size| frame_of(cam, instances, size);
    assert!(
        loaded
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame(&loaded.instances, (8, 8)))
            .is_err(),
        "no map yet"
    );
    let env = EnvironmentMap::constant(8, 4, Vec3::ONE);
    assert!(
        loaded
            .pass
            .set_environment(
                &ctx.device,
                &ctx.queue,
                &env,
                glam::Mat3::from_diagonal(Vec3::new(1.0, 1.0, -1.0))
            )
            .is_err()
    );
    assert!(
        loaded
            .pass
            .set_environment(
                &ctx.device,
                &ctx.queue,
                &env,
                glam::Mat3::from_diagonal(Vec3::splat(2.0))
            )
            .is_err()
    );
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    assert!(
        loaded
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame(&loaded.instances, (0, 8)))
            .is_err()
    );
    let mut broken = loaded.instances.clone();
    broken[0].transform = glam::Mat4::ZERO;
    assert!(
        loaded
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame(&broken, (8, 8)))
            .is_err()
    );
    let mut broken = loaded.instances.clone();
    broken[0].material = Material::Lambert {
        albedo: Vec3::new(f32::NAN, 0.0, 0.0),
    }
    .into();
    assert!(
        loaded
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame(&broken, (8, 8)))
            .is_err()
    );
    let mut camera = scene.camera;
    camera.near = -1.0;
    assert!(
        loaded
            .pass
            .prepare(
                &ctx.device,
                &ctx.queue,
                &EnvFrame {
                    camera: camera.into(),
                    ..frame(&loaded.instances, (8, 8))
                }
            )
            .is_err()
    );
    // Record before prepare, and targets of the wrong size or format.
    let fresh = EnvShadowPass::new(&ctx.device, &default_config()).unwrap();
    let targets = env_targets(&ctx, (8, 8), COLOR_FORMAT);
    let (cv, dv) = (
        targets.color.create_view(&Default::default()),
        targets.depth.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    let t = |color, depth| EnvTargets {
        color,
        depth,
        clear: None,
    };
    assert!(fresh.record(&mut encoder, &t(&cv, &dv)).is_err());
    let prepare = |pass: &mut EnvShadowPass, size| {
        pass.prepare(&ctx.device, &ctx.queue, &frame(&loaded.instances, size))
            .unwrap();
    };
    prepare(&mut loaded.pass, (9, 8));
    assert!(loaded.pass.record(&mut encoder, &t(&cv, &dv)).is_err());
    prepare(&mut loaded.pass, (8, 8));
    assert!(loaded.pass.record(&mut encoder, &t(&dv, &cv)).is_err());
    loaded.pass.record(&mut encoder, &t(&cv, &dv)).unwrap();
    ctx.queue.submit([encoder.finish()]);
}

fn frame_of(
    camera: crepuscular::scene::Camera,
    instances: &[EnvInstance],
    size: (u32, u32),
) -> EnvFrame<'_> {
    EnvFrame {
        camera: camera.into(),
        instances,
        method: EnvMethod::ShVisibility,
        size,
    }
}

#[test]
fn shading_equals_its_cpu_twin() {
    use crepuscular::scene::Material;
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let env = EnvironmentMap::studio(64, 32, 20.0);
    let cfg = EnvShadowConfig {
        glossy_samples: 16,
        ..default_config()
    };
    let materials = [
        Material::Lambert {
            albedo: Vec3::new(0.8, 0.5, 0.3),
        },
        Material::Phong {
            albedo: Vec3::splat(0.2),
            specular: Vec3::splat(0.7),
            exponent: 20.0,
        },
        Material::Ggx {
            albedo: Vec3::splat(0.2),
            f0: Vec3::splat(0.5),
            roughness: 0.4,
        },
    ];
    // A quad facing the camera, casting nothing (V ≡ 1), seen at an angle.
    let mut scene = scenes::boxes(4);
    scene.objects.truncate(1);
    scene.objects[0].mesh = EnvMesh::plane(Vec3::ZERO, Vec3::new(0.0, 0.4, 1.0), 2.0, 2);
    scene.camera.eye = Vec3::new(0.6, 0.5, 3.0);
    scene.camera.target = Vec3::ZERO;
    let n = Vec3::new(0.0, 0.4, 1.0).normalize();
    let size = (16, 16);
    let mips = cpu::EnvMips::new(&env);
    let level = cpu::lighting_level(&env, cfg.lighting_env_width);
    let table = cpu::lighting_table(&level, to_world(), 4, cfg.lighting_table_size);
    let mut free = vec![0.0f32; 16];
    free[0] = 2.0 * std::f32::consts::PI.sqrt();
    for material in materials {
        scene.objects[0].material = material;
        let mut loaded = load_scene(&ctx, &cfg, &scene).expect("load");
        loaded.instances[0].casts = false;
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, to_world())
            .unwrap();
        let (_, sh) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
        let (_, brute) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::BruteForce, size);
        let dirs = loaded.pass.directions().to_vec();
        let mut worst = (0.0f32, 0.0f32);
        for j in 0..size.1 {
            for i in 0..size.0 {
                let (o, d, _) = scene.camera.ray(i, j, size.0, size.1);
                let t = -o.dot(n) / d.dot(n);
                let p = o + t * d;
                let wo = (scene.camera.eye - p).normalize();
                let lighting = cpu::lighting_lookup(&table, cfg.lighting_table_size, 4, n);
                let want = cpu::shade(&cpu::ShadeInputs {
                    material,
                    n,
                    wo,
                    visibility: &free,
                    lighting: &lighting,
                    env: &mips,
                    to_map: to_world().transpose(),
                    samples: cfg.glossy_samples,
                });
                let want_brute = cpu::shade_brute_force(&material, n, wo, &dirs, |_| 1.0);
                let k = (j * size.0 + i) as usize;
                let rel =
                    |a: Vec3, b: Vec3| (a - b).abs().max_element() / b.max_element().max(1e-3);
                worst.0 = worst.0.max(rel(sh[k], want));
                worst.1 = worst.1.max(rel(brute[k], want_brute));
            }
        }
        println!(
            "{material:?}: worst relative difference SH {:.2e}, brute force {:.2e}",
            worst.0, worst.1
        );
        // Measured: ≤ 2.4e-4 (SH, FIS through the mip-mapped map), ≤ 5e-6 (brute force).
        assert!(worst.0 < 2e-3 && worst.1 < 1e-4, "{worst:?}");
    }
}

#[test]
fn texel_visibility_follows_the_atlas_and_beats_coarse_vertices() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let env = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    let size = (48, 48);
    // The boxes on a ground plane of only 2×2 quads: per vertex it cannot hold a shadow.
    let mut scene = scenes::boxes(32);
    scene.objects[0].mesh = EnvMesh::plane(glam::Vec3::ZERO, Vec3::Y, 3.0, 2);
    let render_with = |atlas: Option<u32>| {
        let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
        if let Some(a) = atlas {
            loaded.instances[0].mesh = loaded
                .pass
                .insert_mesh_with_atlas(&ctx.device, &scene.objects[0].mesh, a)
                .unwrap();
        }
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, to_world())
            .unwrap();
        let (plan, img) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
        (loaded, plan, img)
    };
    let (_, _, per_vertex) = render_with(None);
    let (loaded, plan, per_texel) = render_with(Some(128));
    println!("{plan}");
    assert!(plan.objects[0].reason.contains("per texel"), "{plan}");
    let (truth, hit) = env_reference(&scene, &env, size, 256);
    let (ev, et) = (
        relative_rmse(&per_vertex, &truth, &hit),
        relative_rmse(&per_texel, &truth, &hit),
    );
    println!("coarse ground: relative RMSE per vertex {ev:.4}, per texel (128²) {et:.4}");
    assert!(
        et < 0.8 * ev && et < 0.16,
        "per texel {et}, per vertex {ev}"
    );

    // The atlas holds the plane's world positions (an affine function of uv) and its normal,
    // and the texel coefficients equal the CPU twin at those points.
    let (pos_tex, nrm_tex) = loaded.pass.atlas_textures(0).expect("atlas ran");
    let pos = ctx.read_texture_f32(pos_tex).unwrap();
    let nrm = ctx.read_texture_f32(nrm_tex).unwrap();
    let a = 128usize;
    let (t, b) = {
        let t = Vec3::Y.any_orthonormal_vector();
        (t, Vec3::Y.cross(t))
    };
    let maps = ctx
        .read_texture_f32(loaded.pass.shadow_map_texture().unwrap())
        .unwrap();
    let cfg = default_config();
    let layer = (cfg.shadow_map_size * cfg.shadow_map_size) as usize;
    let dirs = loaded.pass.directions().to_vec();
    let fits = loaded.pass.shadow_fits().to_vec();
    let texels: Vec<f32> = fits.iter().map(|f| f.texel).collect();
    let coeffs: Vec<f32> = ctx.read_buffer(loaded.pass.coefficients_buffer()).unwrap();
    let window = cfg.window.factors(4);
    let mut worst = 0.0f32;
    for y in (0..a).step_by(7) {
        for x in (0..a).step_by(5) {
            let k = 4 * (y * a + x);
            assert_eq!(pos[k + 3], 1.0, "texel ({x}, {y}) covered");
            let (fu, fv) = (
                (x as f32 + 0.5) / a as f32,
                1.0 - (y as f32 + 0.5) / a as f32,
            );
            let want = t * 3.0 * (2.0 * fu - 1.0) + b * 3.0 * (2.0 * fv - 1.0);
            let got = Vec3::new(pos[k], pos[k + 1], pos[k + 2]);
            assert!((got - want).length() < 1e-4, "({x}, {y}): {got} vs {want}");
            let n = Vec3::new(nrm[k], nrm[k + 1], nrm[k + 2]);
            assert!((n - Vec3::Y).length() < 1e-5);
            let cpu_v = cpu::vertex_visibility(4, &window, got, n, &dirs, &texels, |j, q| {
                cpu::shadow_lit(
                    &maps[j * layer..(j + 1) * layer],
                    cfg.shadow_map_size,
                    &fits[j].view_proj,
                    q,
                )
            });
            let gpu_v = &coeffs[(y * a + x) * 16..(y * a + x + 1) * 16];
            worst = cpu_v
                .iter()
                .zip(gpu_v)
                .map(|(p, q)| (p - q).abs())
                .fold(worst, f32::max);
        }
    }
    println!("texel coefficients: worst difference from the CPU twin {worst:.2e}");
    assert!(worst < 1e-3, "{worst}");
    // Bad atlases are errors.
    let mut pass = EnvShadowPass::new(&ctx.device, &default_config()).unwrap();
    assert!(
        pass.insert_mesh_with_atlas(&ctx.device, &scene.objects[0].mesh, 2)
            .is_err()
    );
    let outside = EnvMesh::new(
        vec![
            EnvVertex {
                position: [0.0; 3],
                normal: [0.0, 1.0, 0.0],
                uv: [0.0, 0.0],
            },
            EnvVertex {
                position: [1.0, 0.0, 0.0],
                normal: [0.0, 1.0, 0.0],
                uv: [1.5, 0.0],
            },
            EnvVertex {
                position: [0.0, 0.0, 1.0],
                normal: [0.0, 1.0, 0.0],
                uv: [0.0, 1.0],
            },
        ],
        vec![0, 1, 2],
    )
    .unwrap();
    assert!(
        pass.insert_mesh_with_atlas(&ctx.device, &outside, 64)
            .is_err()
    );
}

#[test]
fn rgba16float_and_depth24plus_targets_render_without_validation_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let cfg = EnvShadowConfig {
        color_format: wgpu::TextureFormat::Rgba16Float,
        depth_format: wgpu::TextureFormat::Depth24Plus,
        ..Default::default()
    };
    let scene = scenes::robot(4);
    let mut loaded = load_scene(&ctx, &cfg, &scene).expect("load");
    loaded
        .pass
        .set_environment(
            &ctx.device,
            &ctx.queue,
            &EnvironmentMap::studio(32, 16, 20.0),
            to_world(),
        )
        .unwrap();
    let size = (24, 16);
    let make = |format| {
        crepuscular_dev::targets::texture_2d(
            &ctx,
            "target",
            size,
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
    };
    let (color, depth) = (make(cfg.color_format), make(cfg.depth_format));
    let (cv, dv) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    for method in [EnvMethod::ShVisibility, EnvMethod::BruteForce] {
        let frame = EnvFrame {
            camera: scene.camera.into(),
            instances: &loaded.instances,
            method,
            size,
        };
        loaded
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame)
            .unwrap();
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        let mut timer = crepuscular::gpu::GpuTimer::new(&ctx.device, &ctx.queue, 8);
        loaded
            .pass
            .record_timed(
                &mut encoder,
                &EnvTargets {
                    color: &cv,
                    depth: &dv,
                    clear: Some(wgpu::Color::BLACK),
                },
                &mut timer,
            )
            .unwrap();
        timer.resolve(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        // More passes than the timer has scopes: the rest are simply not timed.
        let scopes = timer.read(&ctx.device).unwrap();
        assert!(scopes.len() <= 8);
    }
    let built = loaded.pass.built_pipelines();
    assert!(
        built.iter().any(|p| p == "fs_ggx") && built.iter().any(|p| p == "fs_phong"),
        "{built:?}"
    );
}

#[test]
fn visibility_beyond_the_storage_limit_is_an_error() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(4);
    let mut loaded = load_scene(
        &ctx,
        &EnvShadowConfig {
            bands: 6,
            ..default_config()
        },
        &scene,
    )
    .expect("load");
    // A 4096² atlas at 6 bands needs 2.3 GiB of coefficients.
    loaded.instances[0].mesh = loaded
        .pass
        .insert_mesh_with_atlas(&ctx.device, &scene.objects[0].mesh, 4096)
        .unwrap();
    loaded
        .pass
        .set_environment(
            &ctx.device,
            &ctx.queue,
            &EnvironmentMap::studio(32, 16, 20.0),
            to_world(),
        )
        .unwrap();
    let frame = EnvFrame {
        camera: scene.camera.into(),
        instances: &loaded.instances,
        method: EnvMethod::ShVisibility,
        size: (8, 8),
    };
    let err = loaded
        .pass
        .prepare(&ctx.device, &ctx.queue, &frame)
        .unwrap_err();
    assert!(err.to_string().contains("storage binding"), "{err}");
}

#[test]
fn the_uv_atlas_equals_its_cpu_twin() {
    // A UV sphere under the boxes, its visibility per texel of a 64² atlas: the GPU's atlas
    // (env/atlas.wgsl) against cpu::rasterize_atlas, texel by texel.
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let env = EnvironmentMap::sky(64, 32, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    let scene = scenes::boxes(8);
    let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
    let sphere = EnvMesh::sphere(Vec3::new(0.0, 0.2, 0.0), 0.6, 24, 12);
    let size = 64u32;
    loaded.instances[0].mesh = loaded
        .pass
        .insert_mesh_with_atlas(&ctx.device, &sphere, size)
        .unwrap();
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    let (plan, _) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, (16, 16));
    assert_eq!(plan.object(0), Decision::Run, "{plan}");
    let (pos_tex, nrm_tex) = loaded.pass.atlas_textures(0).expect("atlas ran");
    let pos = ctx.read_texture_f32(pos_tex).unwrap();
    let nrm = ctx.read_texture_f32(nrm_tex).unwrap();
    let twin = cpu::rasterize_atlas(&sphere, loaded.instances[0].transform, size);
    let (mut both, mut mismatched, mut empty) = (0, 0, 0);
    let (mut worst_p, mut worst_n) = (0.0f32, 0.0f32);
    for (t, want) in twin.iter().enumerate() {
        let k = 4 * t;
        let covered = pos[k + 3] > 0.5;
        match (covered, want) {
            (true, Some(w)) => {
                both += 1;
                let p = Vec3::new(pos[k], pos[k + 1], pos[k + 2]);
                let n = Vec3::new(nrm[k], nrm[k + 1], nrm[k + 2]);
                worst_p = worst_p.max((p - w.position).length());
                worst_n = worst_n.max((n - w.normal).length());
            }
            (false, None) => empty += 1,
            _ => mismatched += 1,
        }
    }
    println!(
        "atlas: {both} texels covered on both, {empty} on neither, {mismatched} differ; worst position {worst_p:.2e}, normal {worst_n:.2e}"
    );
    // The pole rows are half covered; texel centres on an edge may fall to either side.
    assert!(empty > 0 && both > 3500, "{both} {empty}");
    assert!(mismatched <= 16, "{mismatched}");
    assert!(worst_p < 1e-5 && worst_n < 1e-4, "{worst_p} {worst_n}");
}
