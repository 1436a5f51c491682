//! Both passes' `invalidate`: a frame prepared and then dropped (never recorded) leaves a plan
//! that tells the next frame to reuse outputs that were never written; `invalidate` makes the
//! next `prepare` run them again. Plans only (what `prepare` decides), on lavapipe.

use crepuscular::Decision;
use crepuscular::env::{EnvMethod, EnvStage};
use crepuscular::gpu::GpuContext;
use crepuscular::volumetric::{Method, Scale, Stage, Upsample, VolumetricFrame};
use crepuscular::{EnvFrame, VolumetricShadowConfig, VolumetricShadowPass};
use crepuscular_dev::env::{boxes_setup, env_config, load_env};
use crepuscular_dev::render::insert_occluders;
use crepuscular_dev::scenes::sphere_scene;

const SIZE: (u32, u32) = (48, 32);

#[test]
fn the_fog_pass_runs_its_shadow_map_again_after_invalidate() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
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
    let first = pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    assert_eq!(first.decision(Stage::ShadowMap), Decision::Run);
    let kept = pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    assert_eq!(kept.decision(Stage::ShadowMap), Decision::Reuse, "{kept}");
    pass.invalidate();
    let again = pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    assert_eq!(again.decision(Stage::ShadowMap), Decision::Run, "{again}");
    assert_eq!(again.decision(Stage::FPrimeTable), Decision::Run, "{again}");
}

#[test]
fn the_env_pass_runs_its_maps_and_visibility_again_after_invalidate() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let setup = boxes_setup(None);
    let mut loaded = load_env(&ctx, &env_config(16, 2), &setup).unwrap();
    let frame = EnvFrame {
        camera: setup.scene.camera.into(),
        instances: &loaded.instances,
        method: EnvMethod::ShVisibility,
        size: SIZE,
    };
    let pass = &mut loaded.pass;
    let first = pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    assert_eq!(first.decision(EnvStage::ShadowMaps), Decision::Run);
    let kept = pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    assert_eq!(
        kept.decision(EnvStage::ShadowMaps),
        Decision::Reuse,
        "{kept:?}"
    );
    assert_eq!(
        kept.decision(EnvStage::Visibility),
        Decision::Reuse,
        "{kept:?}"
    );
    pass.invalidate();
    let again = pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
    assert_eq!(
        again.decision(EnvStage::ShadowMaps),
        Decision::Run,
        "{again:?}"
    );
    assert_eq!(
        again.decision(EnvStage::Visibility),
        Decision::Run,
        "{again:?}"
    );
}
