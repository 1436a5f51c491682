//! Issue 13, one timing signature: both passes' `record_timed` take `&mut GpuTimer` and name
//! their scopes after their stages; with the `wgpu-profiler` feature both `record_profiled`s
//! put one scope per stage into the engine's `GpuProfiler`. Names only: no test asserts a time.

use crepuscular::env::EnvMethod;
use crepuscular::gpu::{GpuContext, GpuTimer};
use crepuscular::volumetric::{Method, Scale, Upsample, VolumetricFrame};
use crepuscular::{EnvTargets, VolumetricShadowConfig, VolumetricShadowPass, VolumetricTargets};
use crepuscular_dev::env::{
    EnvTargetSet, LoadedEnv, boxes_setup, env_config, env_targets, load_env,
};
use crepuscular_dev::render::{insert_occluders, render_depth};
use crepuscular_dev::scenes::sphere_scene;
use crepuscular_dev::targets::{color_target, wait_idle};

const SIZE: (u32, u32) = (48, 32);

/// A prepared fog pass over the sphere scene, its depth and colour targets.
fn fog(ctx: &GpuContext) -> (VolumetricShadowPass, wgpu::Texture, wgpu::Texture) {
    let scene = sphere_scene();
    let mut pass =
        VolumetricShadowPass::new(&ctx.device, &VolumetricShadowConfig::default()).unwrap();
    let occluders = insert_occluders(&mut pass, &ctx.device, &scene);
    let frame = VolumetricFrame {
        camera: scene.camera.into(),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders: &occluders,
        method: Method::Hybrid { steps: 20 },
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    let depth = render_depth(ctx, &scene.camera, &scene.world_triangles(), SIZE);
    let color = color_target(ctx, "colour", SIZE, pass.config().color_format);
    (pass, depth, color)
}

/// A prepared env pass over the boxes and its targets.
fn env(ctx: &GpuContext) -> (LoadedEnv, EnvTargetSet) {
    let setup = boxes_setup(None);
    let mut loaded = load_env(ctx, &env_config(16, 2), &setup).unwrap();
    let frame = crepuscular::EnvFrame {
        camera: setup.scene.camera.into(),
        instances: &loaded.instances,
        method: EnvMethod::default(),
        size: SIZE,
    };
    loaded
        .pass
        .prepare(&ctx.device, &ctx.queue, &frame)
        .unwrap();
    let targets = env_targets(ctx, SIZE, loaded.pass.config().color_format);
    (loaded, targets)
}

#[test]
fn both_passes_time_their_stages_through_one_signature() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mut timer = GpuTimer::new(&ctx.device, &ctx.queue, 64);
    let (fog, depth, color) = fog(&ctx);
    let (dv, cv) = (
        depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let (loaded, t) = env(&ctx);
    let (ecv, edv) = (
        t.color.create_view(&Default::default()),
        t.depth.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    fog.record_timed(
        &mut encoder,
        &VolumetricTargets {
            depth: &dv,
            color: &cv,
        },
        &mut timer,
    )
    .unwrap();
    loaded
        .pass
        .record_timed(
            &mut encoder,
            &EnvTargets {
                color: &ecv,
                depth: &edv,
                clear: Some(wgpu::Color::BLACK),
            },
            &mut timer,
        )
        .unwrap();
    timer.resolve(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    wait_idle(&ctx);
    let names: Vec<String> = timer
        .read(&ctx.device)
        .unwrap()
        .into_iter()
        .map(|s| s.name)
        .collect();
    println!("scopes: {names:?}");
    if timer.is_supported() {
        for stage in [
            "shadow_map",
            "scattering",
            "composite",
            "visibility",
            "shade",
        ] {
            assert!(
                names.iter().any(|n| n.starts_with(stage)),
                "no {stage} in {names:?}"
            );
        }
    }
}

#[cfg(feature = "wgpu-profiler")]
#[test]
fn record_profiled_puts_one_scope_per_stage_into_the_engines_profiler() {
    use crepuscular::wgpu_profiler::{GpuProfiler, GpuProfilerSettings, GpuTimerQueryResult};
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mut profiler = GpuProfiler::new(&ctx.device, GpuProfilerSettings::default()).unwrap();
    let (fog, depth, color) = fog(&ctx);
    let (dv, cv) = (
        depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let (loaded, t) = env(&ctx);
    let (ecv, edv) = (
        t.color.create_view(&Default::default()),
        t.depth.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        // Recorded while the engine's own scope is open (the stage scopes are its siblings).
        let mut scope = profiler.scope("frame", &mut encoder);
        fog.record_profiled(
            &mut scope,
            &VolumetricTargets {
                depth: &dv,
                color: &cv,
            },
            &profiler,
        )
        .unwrap();
        loaded
            .pass
            .record_profiled(
                &mut scope,
                &EnvTargets {
                    color: &ecv,
                    depth: &edv,
                    clear: Some(wgpu::Color::BLACK),
                },
                &profiler,
            )
            .unwrap();
    }
    profiler.resolve_queries(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    profiler.end_frame().unwrap();
    wait_idle(&ctx);
    let results = profiler
        .process_finished_frame(ctx.queue.get_timestamp_period())
        .expect("a finished frame");
    fn labels(r: &[GpuTimerQueryResult], out: &mut Vec<String>) {
        for q in r {
            out.push(q.label.clone());
            labels(&q.nested_queries, out);
        }
    }
    let mut names = Vec::new();
    labels(&results, &mut names);
    println!("profiler scopes: {names:?}");
    for stage in [
        "ShadowMap",
        "Scattering",
        "Composite",
        "ShadowMaps",
        "Visibility",
        "Shade",
    ] {
        assert!(names.iter().any(|n| n == stage), "no {stage} in {names:?}");
    }
}
