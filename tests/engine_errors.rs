//! Issue 13, every bad input an engine can give is an `Error`, never a panic: a non-invertible
//! or non-finite projection (the camera's own tests cover each matrix; here through a pass),
//! mismatched target formats and sample counts, a depth-sample count the pass does not take.
//! Removed mesh ids and NaN transforms: `tests/engine_meshes.rs`.

use crepuscular::Error;
use crepuscular::env::EnvMethod;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::{CameraMatrices, DepthConvention};
use crepuscular::volumetric::{Method, Scale, Upsample, VolumetricFrame};
use crepuscular::{EnvTargets, VolumetricShadowConfig, VolumetricShadowPass, VolumetricTargets};
use crepuscular_dev::env::{boxes_setup, env_config, load_env};
use crepuscular_dev::render::{insert_occluders, render_depth};
use crepuscular_dev::scenes::sphere_scene;
use crepuscular_dev::targets::{color_target, depth_target_samples};
use glam::Mat4;

const SIZE: (u32, u32) = (32, 24);

fn is_error<T: std::fmt::Debug>(r: Result<T, Error>, what: &str) {
    match r {
        Err(e) => println!("{what}: {e}"),
        Ok(v) => panic!("{what}: accepted ({v:?})"),
    }
}

#[test]
fn bad_matrices_never_reach_a_pass() {
    let scene = sphere_scene();
    let view = scene.camera.view();
    let p = scene.camera.projection(1.5);
    for (name, v, p) in [
        ("singular projection", view, Mat4::ZERO),
        (
            "projection with NaN",
            view,
            Mat4::from_cols_array(&[f32::NAN; 16]),
        ),
        ("singular view", Mat4::ZERO, p),
        (
            "orthographic",
            view,
            glam::camera::rh::proj::directx::orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 10.0),
        ),
    ] {
        is_error(
            CameraMatrices::new(v, p, DepthConvention::Standard, None),
            name,
        );
    }
}

#[test]
fn mismatched_targets_are_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = sphere_scene();
    is_error(
        VolumetricShadowPass::new(
            &ctx.device,
            &VolumetricShadowConfig {
                depth_samples: 3,
                ..Default::default()
            },
        )
        .map(|_| ()),
        "depth_samples 3",
    );
    for samples in [1, 4] {
        let config = VolumetricShadowConfig {
            depth_samples: samples,
            ..Default::default()
        };
        let mut pass = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
        let occluders = insert_occluders(&mut pass, &ctx.device, &scene);
        let frame = VolumetricFrame {
            camera: scene.camera.into(),
            lights: scene.light.into(),
            medium: scene.medium,
            occluders: &occluders,
            method: Method::BruteForce { steps: 8 },
            scale: Scale::Full,
            upsample: Upsample::default(),
            size: SIZE,
        };
        pass.prepare(&ctx.device, &ctx.queue, &frame).unwrap();
        // The other sample count, a colour in the wrong format, a depth of the wrong size.
        let other = depth_target_samples(&ctx, SIZE, 5 - samples);
        let right = depth_target_samples(&ctx, SIZE, samples);
        let small = render_depth(&ctx, &scene.camera, &[], (SIZE.0 / 2, SIZE.1));
        let color = color_target(&ctx, "colour", SIZE, wgpu::TextureFormat::Rgba16Float);
        let wrong_color = color_target(&ctx, "colour", SIZE, wgpu::TextureFormat::Rgba32Float);
        let view = |t: &wgpu::Texture| t.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        for (name, depth, color) in [
            ("the other sample count", view(&other), view(&color)),
            (
                "a colour target in another format",
                view(&right),
                view(&wrong_color),
            ),
            ("a depth of another size", view(&small), view(&color)),
        ] {
            if name == "a depth of another size" && samples != 1 {
                continue;
            }
            is_error(
                pass.record(
                    &mut encoder,
                    &VolumetricTargets {
                        depth: &depth,
                        color: &color,
                    },
                ),
                &format!("{samples}× pass, {name}"),
            );
        }
        // The right targets still record.
        pass.record(
            &mut encoder,
            &VolumetricTargets {
                depth: &view(&right),
                color: &view(&color),
            },
        )
        .unwrap();
        ctx.queue.submit([encoder.finish()]);
    }

    let setup = boxes_setup(None);
    let mut loaded = load_env(&ctx, &env_config(16, 2), &setup).unwrap();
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
    let format = loaded.pass.config().color_format;
    let color = color_target(&ctx, "colour", SIZE, format).create_view(&Default::default());
    let msaa = depth_target_samples(&ctx, SIZE, 4).create_view(&Default::default());
    let wrong = color_target(&ctx, "colour", SIZE, wgpu::TextureFormat::Rgba8Unorm)
        .create_view(&Default::default());
    let depth = depth_target_samples(&ctx, SIZE, 1).create_view(&Default::default());
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    for (name, c, d) in [
        ("env: a multisampled depth", &color, &msaa),
        ("env: a colour target in another format", &wrong, &depth),
    ] {
        is_error(
            loaded.pass.record(
                &mut encoder,
                &EnvTargets {
                    color: c,
                    depth: d,
                    clear: Some(wgpu::Color::BLACK),
                },
            ),
            name,
        );
    }
}

#[test]
fn a_device_with_downlevel_limits_is_an_error_for_the_env_pass() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // wgpu's downlevel limits allow 16 KiB uniform bindings; the directions' block is 24 KiB.
    let (device, _queue) =
        pollster::block_on(ctx.adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("downlevel"),
            required_limits: wgpu::Limits::downlevel_defaults(),
            ..Default::default()
        }))
        .expect("a downlevel device");
    assert!(device.limits().max_uniform_buffer_binding_size < 24576);
    match crepuscular::EnvShadowPass::new(&device, &env_config(64, 4)) {
        Err(e) => {
            println!("downlevel device: {e}");
            assert!(
                e.to_string().contains("max_uniform_buffer_binding_size"),
                "{e}"
            );
        }
        Ok(_) => panic!("downlevel device: accepted"),
    }
}
