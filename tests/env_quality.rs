//! `EnvShadowPass::set_quality` (issue 13, "Quality changes"): a pass built with one quality
//! and moved to another renders what a pass built with the other renders; only what a change
//! affects runs again (the plan says why) and is reallocated; a bad quality is an error.

use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::Material;
use crepuscular_dev::env::{LoadedEnv, default_config, load_scene, render_frame, to_world};
use crepuscular_dev::scenes::env as scenes;
use glam::Vec3;

const SIZE: (u32, u32) = (48, 40);

fn quality_a() -> EnvQuality {
    EnvQuality {
        directions: 16,
        bands: 2,
        shadow_map_size: 64,
        glossy_samples: 8,
        window: ShWindow::Lanczos,
    }
}

fn quality_b() -> EnvQuality {
    EnvQuality {
        directions: 32,
        bands: 4,
        shadow_map_size: 128,
        glossy_samples: 16,
        window: ShWindow::Hanning,
    }
}

/// The boxes (one of them Phong, so the glossy samples matter) under a sky with a sun, with
/// the environment set.
fn load(ctx: &GpuContext, quality: EnvQuality) -> (LoadedEnv, scenes::EnvSceneDesc) {
    let scene = scenes::boxes(16);
    let config = default_config().with_quality(quality);
    let mut loaded = load_scene(ctx, &config, &scene).expect("load");
    loaded.instances[1].material.brdf = Material::Phong {
        albedo: Vec3::splat(0.3),
        specular: Vec3::splat(0.4),
        exponent: 40.0,
    };
    let sky = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &sky, to_world())
        .expect("environment");
    (loaded, scene)
}

fn frame(
    ctx: &GpuContext,
    loaded: &mut LoadedEnv,
    scene: &scenes::EnvSceneDesc,
) -> (EnvShadowPlan, Vec<Vec3>) {
    render_frame(ctx, loaded, scene, EnvMethod::SunAndSky, SIZE)
}

fn max_diff(a: &[Vec3], b: &[Vec3]) -> (f32, f32) {
    let scale = a.iter().fold(0.0f32, |m, p| m.max(p.max_element()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f32, |m, (p, q)| m.max((*p - *q).abs().max_element()));
    (diff, scale)
}

#[test]
fn a_pass_moved_to_a_quality_renders_what_a_pass_built_with_it_renders() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (mut moved, scene) = load(&ctx, quality_a());
    let (_, at_a) = frame(&ctx, &mut moved, &scene);
    moved
        .pass
        .set_quality(&ctx.device, &ctx.queue, quality_b())
        .expect("set_quality");
    assert_eq!(moved.pass.config().quality(), quality_b());
    let (plan, after) = frame(&ctx, &mut moved, &scene);
    println!("{plan}");
    let (mut built, _) = load(&ctx, quality_b());
    let (_, at_b) = frame(&ctx, &mut built, &scene);
    assert!(after.iter().chain(&at_b).all(|p| p.is_finite()));
    let (d, scale) = max_diff(&at_b, &after);
    let (quality_matters, _) = max_diff(&at_b, &at_a);
    println!(
        "max |built with B − moved to B| = {d:.3e} (image max {scale:.3}); A vs B differ by {quality_matters:.3}"
    );
    assert!(scale > 0.1);
    assert!(
        quality_matters > 0.01 * scale,
        "A and B must render differently"
    );
    assert!(
        d <= 1e-5 * scale,
        "moved to B differs from built with B by {d}"
    );
    // And back to A: what A rendered.
    moved
        .pass
        .set_quality(&ctx.device, &ctx.queue, quality_a())
        .expect("set_quality");
    let (_, back) = frame(&ctx, &mut moved, &scene);
    let (d, _) = max_diff(&at_a, &back);
    assert!(d <= 1e-5 * scale, "back at A differs from A by {d}");
}

#[test]
fn set_quality_before_the_environment_is_set_takes_effect_with_it() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(16);
    let mut early =
        load_scene(&ctx, &default_config().with_quality(quality_a()), &scene).expect("load");
    early
        .pass
        .set_quality(&ctx.device, &ctx.queue, quality_b())
        .expect("set_quality");
    let (mut built, _) = load(&ctx, quality_b());
    early.instances = built.instances.clone();
    let sky = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    early
        .pass
        .set_environment(&ctx.device, &ctx.queue, &sky, to_world())
        .expect("environment");
    assert_eq!(early.pass.directions().len(), 32);
    let (_, a) = frame(&ctx, &mut early, &scene);
    let (_, b) = frame(&ctx, &mut built, &scene);
    let (d, scale) = max_diff(&b, &a);
    assert!(scale > 0.1);
    assert!(
        d <= 1e-5 * scale,
        "set before the environment differs by {d}"
    );
}

fn reason(plan: &EnvShadowPlan, stage: EnvStage) -> &str {
    &plan
        .stages
        .iter()
        .find(|s| s.stage == stage)
        .expect("every stage")
        .reason
}

#[test]
fn only_what_a_quality_change_affects_runs_again() {
    use crepuscular::Decision::{Reuse, Run};
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let (mut loaded, scene) = load(&ctx, quality_a());
    frame(&ctx, &mut loaded, &scene);
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Reuse);
    assert_eq!(plan.decision(EnvStage::Visibility), Reuse);
    let maps = loaded.pass.shadow_map_texture().expect("maps").clone();
    let mut q = quality_a();

    // Glossy samples: only the draws read them.
    q.glossy_samples = 16;
    loaded.pass.set_quality(device, queue, q).unwrap();
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    println!("glossy samples:\n{plan}");
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Reuse);
    assert_eq!(plan.decision(EnvStage::Visibility), Reuse);
    assert_eq!(plan.decision(EnvStage::LightingTable), Reuse);
    assert_eq!(plan.decision(EnvStage::Directions), Reuse);
    assert!(reason(&plan, EnvStage::Glossy).contains("set_quality: glossy samples 8 → 16"));
    assert_eq!(loaded.pass.shadow_map_texture(), Some(&maps));

    // Bands: the table again, every visibility again, the maps kept.
    q.bands = 4;
    loaded.pass.set_quality(device, queue, q).unwrap();
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    println!("bands:\n{plan}");
    assert_eq!(plan.bands, 4);
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Reuse);
    assert_eq!(plan.decision(EnvStage::LightingTable), Run);
    assert!(reason(&plan, EnvStage::LightingTable).contains("set_quality: bands 2 → 4"));
    assert_eq!(plan.decision(EnvStage::Visibility), Run);
    assert!(reason(&plan, EnvStage::Visibility).contains("set_quality: bands 2 → 4"));
    for o in plan.objects.iter().filter(|o| o.visibility == Run) {
        assert!(o.reason.contains("set_quality"), "{}", o.reason);
    }
    assert!(plan.objects.iter().any(|o| o.visibility == Run));
    assert_eq!(loaded.pass.shadow_map_texture(), Some(&maps));

    // The window: every visibility again, nothing else.
    q.window = ShWindow::Hanning;
    loaded.pass.set_quality(device, queue, q).unwrap();
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    println!("window:\n{plan}");
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Reuse);
    assert_eq!(plan.decision(EnvStage::LightingTable), Reuse);
    assert_eq!(plan.decision(EnvStage::Visibility), Run);
    assert!(reason(&plan, EnvStage::Visibility).contains("window Lanczos → Hanning"));

    // The map size: the maps reallocated and rendered, the visibility again.
    q.shadow_map_size = 128;
    loaded.pass.set_quality(device, queue, q).unwrap();
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    println!("map size:\n{plan}");
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Run);
    assert!(reason(&plan, EnvStage::ShadowMaps).contains("set_quality: shadow maps 64² → 128²"));
    assert_eq!(plan.decision(EnvStage::Visibility), Run);
    assert!(reason(&plan, EnvStage::Visibility).contains("set_quality: shadow maps 64² → 128²"));
    assert_eq!(plan.decision(EnvStage::LightingTable), Reuse);
    let resized = loaded.pass.shadow_map_texture().expect("maps").clone();
    assert_eq!(
        (resized.width(), resized.depth_or_array_layers()),
        (128, 16)
    );

    // N: directions drawn again, the maps reallocated.
    q.directions = 32;
    loaded.pass.set_quality(device, queue, q).unwrap();
    assert_eq!(loaded.pass.directions().len(), 32);
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    println!("directions:\n{plan}");
    assert_eq!(plan.directions, 32);
    assert_eq!(plan.decision(EnvStage::Directions), Run);
    assert!(reason(&plan, EnvStage::Directions).contains("set_quality: N 16 → 32"));
    assert_eq!(plan.decision(EnvStage::LightingTable), Reuse);
    assert_eq!(plan.decision(EnvStage::ShadowMaps), Run);
    assert_eq!(plan.decision(EnvStage::Visibility), Run);
    let layers = loaded
        .pass
        .shadow_map_texture()
        .expect("maps")
        .depth_or_array_layers();
    assert_eq!(layers, 32);

    // The same quality again changes nothing; the next frame reuses everything.
    loaded.pass.set_quality(device, queue, q).unwrap();
    let (plan, _) = frame(&ctx, &mut loaded, &scene);
    for stage in [
        EnvStage::Directions,
        EnvStage::LightingTable,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
    ] {
        assert_eq!(
            plan.decision(stage),
            Reuse,
            "{stage:?}: {}",
            reason(&plan, stage)
        );
    }
    assert!(!plan.stages.iter().any(|s| s.reason.contains("set_quality")));
}

#[test]
fn a_bad_quality_is_an_error_and_changes_nothing() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (mut loaded, scene) = load(&ctx, quality_a());
    let (_, before) = frame(&ctx, &mut loaded, &scene);
    let bad = [
        EnvQuality {
            bands: 7,
            ..quality_a()
        },
        EnvQuality {
            directions: 0,
            ..quality_a()
        },
        EnvQuality {
            directions: 257,
            ..quality_a()
        },
        EnvQuality {
            shadow_map_size: 8,
            ..quality_a()
        },
        EnvQuality {
            glossy_samples: 0,
            ..quality_a()
        },
    ];
    for q in bad {
        let e = loaded.pass.set_quality(&ctx.device, &ctx.queue, q);
        assert!(
            matches!(e, Err(crepuscular::Error::InvalidArgument { .. })),
            "{q:?}: {e:?}"
        );
        assert_eq!(loaded.pass.config().quality(), quality_a());
    }
    let (plan, after) = frame(&ctx, &mut loaded, &scene);
    assert_eq!(
        plan.decision(EnvStage::Visibility),
        crepuscular::Decision::Reuse
    );
    assert_eq!(before, after);
}
