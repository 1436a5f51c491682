//! Issue 13, multisampled targets for the environment pass: with `EnvShadowConfig::samples = 4`
//! the receivers are drawn into the engine's 4× colour and depth targets; resolved, the image is
//! the single-sample image except along silhouettes (where the resolve blends the surfaces a
//! pixel covers). A target whose sample count differs from the configuration's is an `Error`,
//! and so is a 4× configuration with an `Rgba32Float` colour format.

use crepuscular::Error;
use crepuscular::env::{EnvFrame, EnvMethod, EnvShadowConfig, EnvShadowPass, EnvTargets};
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{boxes_setup, env_config, load_env};
use crepuscular_dev::targets::read_texels;

const SIZE: (u32, u32) = (64, 48);
const COLOR: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;

fn target(
    ctx: &GpuContext,
    format: wgpu::TextureFormat,
    samples: u32,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("engine target"),
        size: wgpu::Extent3d {
            width: SIZE.0,
            height: SIZE.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

fn config(samples: u32) -> EnvShadowConfig {
    EnvShadowConfig {
        samples,
        color_format: COLOR,
        ..env_config(32, 3)
    }
}

/// The boxes drawn by a pass configured for `samples`, resolved to one sample per pixel (RGBA).
fn render(ctx: &GpuContext, samples: u32, method: EnvMethod) -> Vec<f32> {
    let setup = boxes_setup(None);
    let mut loaded = load_env(ctx, &config(samples), &setup).unwrap();
    let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
    let copy = wgpu::TextureUsages::COPY_SRC;
    let color = target(
        ctx,
        COLOR,
        samples,
        attach | if samples == 1 { copy } else { attach },
    );
    let depth = target(ctx, wgpu::TextureFormat::Depth32Float, samples, attach);
    let resolved = target(ctx, COLOR, 1, attach | copy);
    let (color_view, depth_view) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let frame = EnvFrame {
        camera: setup.scene.camera.into(),
        instances: &loaded.instances,
        method,
        size: SIZE,
    };
    loaded
        .pass
        .prepare(&ctx.device, &ctx.queue, &frame)
        .unwrap();
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    let targets = EnvTargets {
        color: &color_view,
        depth: &depth_view,
        clear: Some(wgpu::Color::BLACK),
    };
    loaded.pass.record(&mut encoder, &targets).unwrap();
    if samples == 1 {
        ctx.queue.submit([encoder.finish()]);
        return read_texels(ctx, &color);
    }
    // The engine's resolve: an empty render pass over the multisampled colour.
    let resolved_view = resolved.create_view(&Default::default());
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("engine resolve"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &color_view,
            depth_slice: None,
            resolve_target: Some(&resolved_view),
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Load,
                store: wgpu::StoreOp::Store,
            },
        })],
        ..Default::default()
    });
    ctx.queue.submit([encoder.finish()]);
    read_texels(ctx, &resolved)
}

#[test]
fn four_samples_resolve_to_the_single_sample_image_off_the_silhouettes() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    for method in [EnvMethod::default(), EnvMethod::BruteForce] {
        let one = render(&ctx, 1, method);
        let four = render(&ctx, 4, method);
        assert!(four.iter().all(|v| v.is_finite()));
        let peak = one.iter().fold(0.0f32, |m, v| m.max(*v));
        let pixels = one.len() / 4;
        let differing = one
            .chunks_exact(4)
            .zip(four.chunks_exact(4))
            .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| (x - y).abs() > 2e-3 * peak))
            .count();
        let mean = one
            .iter()
            .zip(&four)
            .map(|(a, b)| f64::from((a - b).abs()))
            .sum::<f64>()
            / one.len() as f64;
        let lit = four
            .chunks_exact(4)
            .filter(|c| c[0] + c[1] + c[2] > 0.0)
            .count();
        println!(
            "{method:?}: {differing} of {pixels} pixels differ by > 2e-3 of the peak {peak}; mean |Δ| {mean:e}; {lit} lit"
        );
        assert!(lit > pixels / 2, "{method:?}: the 4× image is mostly black");
        // Off the silhouettes the shading is evaluated at the same pixel centres. At 64×48 the
        // silhouettes and the boxes' edges (where the resolve blends two faces) are about 11%
        // of the pixels (measured: 335 of 3072; the difference image shows only those edges).
        assert!(
            differing * 5 < pixels,
            "{method:?}: {differing} of {pixels} pixels differ"
        );
        // Measured 6.0e-3 and 5.7e-3 (0.5% of the peak), all of it on those edges.
        assert!(mean < 1e-2 * f64::from(peak), "{method:?}: mean |Δ| {mean}");
    }
}

#[test]
fn sample_counts_that_do_not_match_are_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let bad = |c: EnvShadowConfig| {
        matches!(
            EnvShadowPass::new(&ctx.device, &c),
            Err(Error::InvalidArgument {
                name: "samples",
                ..
            })
        )
    };
    assert!(bad(config(2)));
    assert!(bad(EnvShadowConfig {
        color_format: wgpu::TextureFormat::Rgba32Float,
        ..config(4)
    }));
    // A 4× pass given 1× targets, and a 1× pass given 4× targets.
    let setup = boxes_setup(None);
    for (pass_samples, target_samples) in [(4, 1), (1, 4)] {
        let mut loaded = load_env(&ctx, &config(pass_samples), &setup).unwrap();
        let attach = wgpu::TextureUsages::RENDER_ATTACHMENT;
        let color = target(&ctx, COLOR, target_samples, attach);
        let depth = target(
            &ctx,
            wgpu::TextureFormat::Depth32Float,
            target_samples,
            attach,
        );
        let frame = EnvFrame {
            camera: setup.scene.camera.into(),
            instances: &loaded.instances,
            method: EnvMethod::default(),
            size: SIZE,
        };
        loaded
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame)
            .unwrap();
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        let r = loaded.pass.record(
            &mut encoder,
            &EnvTargets {
                color: &color.create_view(&Default::default()),
                depth: &depth.create_view(&Default::default()),
                clear: Some(wgpu::Color::BLACK),
            },
        );
        assert!(
            matches!(r, Err(Error::InvalidArgument { .. })),
            "pass {pass_samples}×, targets {target_samples}×: {r:?}"
        );
    }
}
