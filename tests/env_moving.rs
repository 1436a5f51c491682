//! Paying for what moved (issue 12): with one box moving and everything else still, the pass
//! keeps the static casters' depth, draws only the moving box over a copy of it, and keeps the
//! visibility of the receivers the box cannot reach; the frame must be what a pass that starts
//! from scratch renders, shadow map for shadow map and pixel for pixel.

use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{LoadedEnv, default_config, load_scene, render_frame, to_world};
use crepuscular_dev::scenes::env as scenes;
use glam::{Mat4, Vec3};

fn sky() -> EnvironmentMap {
    EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0)
}

fn config() -> EnvShadowConfig {
    EnvShadowConfig {
        directions: 16,
        shadow_map_size: 128,
        ..default_config()
    }
}

fn loaded(ctx: &GpuContext, scene: &crepuscular_dev::scenes::env::EnvSceneDesc) -> LoadedEnv {
    let mut l = load_scene(ctx, &config(), scene).expect("load");
    l.pass
        .set_environment(&ctx.device, &ctx.queue, &sky(), to_world())
        .unwrap();
    l
}

/// The box (instance 1) moved by `dx` along x.
fn moved(base: Mat4, dx: f32) -> Mat4 {
    Mat4::from_translation(Vec3::new(dx, 0.0, 0.0)) * base
}

#[test]
fn one_box_moving_renders_what_a_fresh_pass_renders() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(24);
    let size = (64, 64);
    for method in [EnvMethod::SunAndSky, EnvMethod::BruteForce] {
        let mut a = loaded(&ctx, &scene);
        let base = a.instances[1].transform;
        let mut plans = Vec::new();
        let mut pixels = Vec::new();
        for dx in [0.0, 0.15, 0.3] {
            a.instances[1].transform = moved(base, dx);
            let (plan, px) = render_frame(&ctx, &mut a, &scene, method, size);
            plans.push(plan);
            pixels = px;
        }
        let last = &plans[2];
        println!("{method:?}, third frame:\n{last}");
        // First frame: every caster drawn; second: the static maps made of the three still
        // objects; third: they are kept and only the box is drawn.
        assert_eq!(plans[0].static_maps, Decision::Skip);
        assert_eq!(plans[1].static_maps, Decision::Run, "{}", plans[1]);
        assert_eq!(last.static_maps, Decision::Reuse);
        assert_eq!(last.decision(EnvStage::ShadowMaps), Decision::Run);
        assert_eq!(
            (0..4).map(|i| last.caster(i)).collect::<Vec<_>>(),
            [
                Decision::Reuse,
                Decision::Run,
                Decision::Reuse,
                Decision::Reuse
            ]
        );
        if method == EnvMethod::SunAndSky {
            // The ground under the box and the box itself are computed again.
            assert_eq!(last.object(0), Decision::Run);
            assert_eq!(last.object(1), Decision::Run);
        }

        // A pass that sees only the last frame.
        let mut b = loaded(&ctx, &scene);
        b.instances[1].transform = moved(base, 0.3);
        let (fresh_plan, fresh) = render_frame(&ctx, &mut b, &scene, method, size);
        assert_eq!(fresh_plan.static_maps, Decision::Skip);
        assert_eq!(a.pass.shadow_fits(), b.pass.shadow_fits());
        let maps_a = ctx
            .read_texture_f32(a.pass.shadow_map_texture().unwrap())
            .unwrap();
        let maps_b = ctx
            .read_texture_f32(b.pass.shadow_map_texture().unwrap())
            .unwrap();
        let differing = maps_a.iter().zip(&maps_b).filter(|(x, y)| x != y).count();
        assert_eq!(differing, 0, "{method:?}: shadow-map texels differ");
        let worst = pixels
            .iter()
            .zip(&fresh)
            .map(|(p, q)| (*p - *q).abs().max_element())
            .fold(0.0f32, f32::max);
        println!("{method:?}: largest pixel difference to a fresh pass {worst:e}");
        assert!(worst <= 1e-6, "{method:?}: {worst}");

        // The box moved back to where the first frame had it is the first image again, with
        // the moving box's old shadow gone from the ground.
        let mut moved_back = a;
        moved_back.instances[1].transform = base;
        let (_, back) = render_frame(&ctx, &mut moved_back, &scene, method, size);
        let mut c = loaded(&ctx, &scene);
        let (_, first) = render_frame(&ctx, &mut c, &scene, method, size);
        let worst = back
            .iter()
            .zip(&first)
            .map(|(p, q)| (*p - *q).abs().max_element())
            .fold(0.0f32, f32::max);
        assert!(worst <= 1e-6, "{method:?}, moved back: {worst}");
    }
}

#[test]
fn invalidate_runs_every_stage_again() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(12);
    let mut a = loaded(&ctx, &scene);
    let size = (16, 16);
    let (first, _) = render_frame(&ctx, &mut a, &scene, EnvMethod::SunAndSky, size);
    let (again, _) = render_frame(&ctx, &mut a, &scene, EnvMethod::SunAndSky, size);
    assert_eq!(again.decision(EnvStage::ShadowMaps), Decision::Reuse);
    assert_eq!(again.decision(EnvStage::Visibility), Decision::Reuse);
    a.pass.invalidate();
    let (after, _) = render_frame(&ctx, &mut a, &scene, EnvMethod::SunAndSky, size);
    assert_eq!(after.decision(EnvStage::ShadowMaps), Decision::Run);
    assert_eq!(after.decision(EnvStage::Visibility), Decision::Run);
    assert_eq!(after.casters, first.casters);
    assert_eq!(after.objects, first.objects);
    // The environment is kept: its directions and table are not made again.
    assert_eq!(after.decision(EnvStage::LightingTable), Decision::Reuse);
}

#[test]
fn only_the_points_a_moved_box_can_shadow_are_computed_again() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(24);
    let size = (16, 16);
    let method = EnvMethod::ShVisibility;
    let mut a = loaded(&ctx, &scene);
    let base = a.instances[1].transform;
    render_frame(&ctx, &mut a, &scene, method, size);
    a.instances[1].transform = moved(base, 0.15);
    render_frame(&ctx, &mut a, &scene, method, size);
    // Mark the ground's block (instance 0, the first receiver: offset 0) as never computed.
    let ground = scene.objects[0].mesh.vertices();
    let b2 = (config().bands * config().bands) as usize;
    let nan = vec![f32::NAN; ground.len() * b2];
    ctx.queue
        .write_buffer(a.pass.coefficients_buffer(), 0, bytemuck::cast_slice(&nan));
    a.instances[1].transform = moved(base, 0.3);
    let (plan, _) = render_frame(&ctx, &mut a, &scene, method, size);
    assert_eq!(plan.object(0), Decision::Run);
    assert!(plan.objects[0].reason.contains("at the points"), "{plan}");
    let coeffs: Vec<f32> = ctx.read_buffer(a.pass.coefficients_buffer()).unwrap();

    // The twin: the box's spheres before and after this frame's move.
    let bounds = scene.objects[1].mesh.bounds();
    let spheres: Vec<(Vec3, f32)> = [0.15, 0.3]
        .map(|dx| {
            let (c, r, _) = cpu::bounding_sphere(bounds, &moved(base, dx));
            (c, r)
        })
        .to_vec();
    let dirs = a.pass.directions().to_vec();
    let texels: Vec<f32> = a.pass.shadow_fits().iter().map(|f| f.texel).collect();
    let (mut computed, mut mismatched) = (0, 0);
    let mut mask = Vec::new();
    for (k, v) in ground.iter().enumerate() {
        let gpu = !coeffs[k * b2].is_nan();
        mask.extend(if gpu {
            [1.0, 0.6, 0.2]
        } else {
            [0.15, 0.15, 0.2]
        });
        let twin = cpu::point_reached(
            Vec3::from(v.position),
            Vec3::from(v.normal),
            &dirs,
            &texels,
            &spheres,
        );
        computed += usize::from(gpu);
        mismatched += usize::from(gpu != twin);
    }
    println!(
        "ground: {computed} of {} vertices computed again, {mismatched} differ from the twin",
        ground.len()
    );
    // For docs/env_shadows.md: the ground's vertices (25², as stored), orange where computed.
    let side = (ground.len() as f64).sqrt() as usize;
    let scale = 8;
    let big: Vec<f32> = (0..side * scale * side * scale)
        .flat_map(|k| {
            let (x, y) = ((k % (side * scale)) / scale, k / (side * scale) / scale);
            let v = 3 * (y * side + x);
            [mask[v], mask[v + 1], mask[v + 2]]
        })
        .collect();
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("env_moving_reach.png");
    let px = (side * scale) as u32;
    crepuscular_dev::image_io::write_png_tonemapped(&path, px, px, &big, 1.0).unwrap();
    assert!(mismatched <= ground.len() / 200, "{mismatched}");
    assert!(
        computed > 0 && computed < ground.len() * 2 / 3,
        "{computed}"
    );
}

#[test]
fn the_reach_test_is_conservative_and_ignores_casters_behind_the_point() {
    let dirs = [cpu::SampledDirection {
        dir: Vec3::Y,
        pdf: 1.0,
        radiance: Vec3::ONE,
        weight: 1.0,
    }];
    let texel = [0.01];
    let sphere = [(Vec3::new(0.0, 2.0, 0.0), 0.5)];
    let up = Vec3::Y;
    // Under the sphere: reached; beside it by more than its radius and 4 texels: not.
    assert!(cpu::point_reached(Vec3::ZERO, up, &dirs, &texel, &sphere));
    assert!(cpu::point_reached(
        Vec3::new(0.53, 0.0, 0.0),
        up,
        &dirs,
        &texel,
        &sphere
    ));
    assert!(!cpu::point_reached(
        Vec3::new(0.56, 0.0, 0.0),
        up,
        &dirs,
        &texel,
        &sphere
    ));
    // Above it (the caster is behind the point): not reached.
    assert!(!cpu::point_reached(
        Vec3::new(0.0, 3.0, 0.0),
        up,
        &dirs,
        &texel,
        &sphere
    ));
    // A normal facing away from the direction: it is never tested.
    assert!(!cpu::point_reached(Vec3::ZERO, -up, &dirs, &texel, &sphere));
    // No changed caster: every point is computed.
    assert!(cpu::point_reached(Vec3::ZERO, -up, &dirs, &texel, &[]));
}

/// The boxes scene's casters draw their shapes' fewest triangles into the maps
/// (`EnvInstance::shadow_mesh`, from `Shape::shadow_proxy`): the same shadows as their
/// subdivided meshes, and what a shadow mesh is, not the mesh, is what casts.
#[test]
fn a_shadow_mesh_casts_in_place_of_the_mesh() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(24);
    let size = (64, 64);
    for method in [EnvMethod::SunAndSky, EnvMethod::BruteForce] {
        let mut proxied = loaded(&ctx, &scene);
        assert!(
            proxied.instances.iter().all(|i| i.shadow_mesh.is_some()),
            "the ground and the boxes cast proxies"
        );
        let (_, with_proxies) = render_frame(&ctx, &mut proxied, &scene, method, size);
        let mut full = loaded(&ctx, &scene);
        for i in &mut full.instances {
            i.shadow_mesh = None;
        }
        let (_, with_meshes) = render_frame(&ctx, &mut full, &scene, method, size);
        let mean = with_meshes.iter().map(|p| p.x).sum::<f32>() / with_meshes.len() as f32;
        let worst = with_proxies
            .iter()
            .zip(&with_meshes)
            .map(|(p, q)| (*p - *q).abs().max_element())
            .fold(0.0f32, f32::max);
        println!(
            "{method:?}: proxies against full meshes, largest difference {worst:e} (mean {mean:e})"
        );
        assert!(worst <= 1e-3 * mean, "{method:?}: {worst}");

        // The tall box (instance 3, 0.6 × 1.6 × 0.6 at (0.2, 0.8, −1.3)) casting a 0.02-wide
        // cube at its foot instead: its shadow leaves the ground, which is then what the box not
        // casting at all gives (the ground, ±3, still sets the maps' fit).
        let c = Vec3::new(0.2, 0.01, -1.3);
        let far = proxied.pass.insert_mesh(
            &ctx.device,
            &EnvMesh::cuboid(c - Vec3::splat(0.01), c + Vec3::splat(0.01), 1),
        );
        let mut elsewhere = proxied;
        elsewhere.instances[3].shadow_mesh = Some(far);
        let (plan, moved_away) = render_frame(&ctx, &mut elsewhere, &scene, method, size);
        assert_eq!(plan.decision(EnvStage::ShadowMaps), Decision::Run, "{plan}");
        let mut silent = loaded(&ctx, &scene);
        silent.instances[3].casts = false;
        let (_, not_casting) = render_frame(&ctx, &mut silent, &scene, method, size);
        let changed = |a: &[Vec3], b: &[Vec3]| {
            a.iter()
                .zip(b)
                .filter(|(p, q)| (**p - **q).abs().max_element() > 0.02 * mean)
                .count()
        };
        let (vs_silent, vs_full) = (
            changed(&moved_away, &not_casting),
            changed(&moved_away, &with_proxies),
        );
        println!(
            "{method:?}: a tiny shadow mesh: {vs_silent} pixels off the non-casting box's image, {vs_full} off the scene's"
        );
        assert!(
            vs_full > 50,
            "{method:?}: the box's shadow did not leave ({vs_full})"
        );
        assert!(
            vs_silent * 20 < vs_full,
            "{method:?}: {vs_silent} of {vs_full}"
        );
    }
}
