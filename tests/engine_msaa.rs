//! Issue 13, a 4× multisampled depth buffer: the volumetric pass reads it at sample 0 (the
//! stage `depth_sample.wgsl` against its twin `cpu::depth_sample_zero` on per-sample depths
//! written with sample-rate shading), and renders the fog of a single-sample depth buffer
//! whose pixel centres sit where sample 0 does (Vulkan's standard 4× pattern puts it at
//! (0.375, 0.125) in the pixel: the single-sample depth is rendered with the projection
//! jittered by (+0.125, +0.375) pixels).

use crepuscular::gpu::GpuContext;
use crepuscular::scene::CameraMatrices;
use crepuscular::volumetric::cpu::depth_sample_zero;
use crepuscular::volumetric::{
    Method, Occluder, Scale, Stage, Upsample, VolumetricFrame, VolumetricShadowConfig,
    VolumetricShadowPass,
};
use crepuscular_dev::flip::flip_stats;
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::image_io::{rgba_to_rgb, tone_map_srgb8};
use crepuscular_dev::render::{insert_occluders, render_depth_as};
use crepuscular_dev::scenes::{SceneDesc, sphere_scene};
use crepuscular_dev::targets::{depth_target_samples, read_texels};
use glam::Vec2;

const SIZE: (u32, u32) = (64, 48);
const SAMPLES: u32 = 4;

/// Writes depth `(x + 97 y)/10⁵ + 0.1 s + 0.05` into sample s of pixel (x, y), shading per
/// sample.
const WRITER: &str = r#"
@vertex
fn vs(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.5, 1.0);
}

@fragment
fn fs(@builtin(position) p: vec4<f32>, @builtin(sample_index) s: u32) -> @builtin(frag_depth) f32 {
    let px = floor(p.xy);
    return (px.x + 97.0 * px.y) / 100000.0 + 0.1 * f32(s) + 0.05;
}
"#;

fn per_sample_depth(x: u32, y: u32, s: u32) -> f32 {
    (x as f32 + 97.0 * y as f32) / 100000.0 + 0.1 * s as f32 + 0.05
}

/// A pass over `scene` configured for `samples`, its occluders inserted.
fn pass_for(
    ctx: &GpuContext,
    scene: &SceneDesc,
    samples: u32,
) -> (VolumetricShadowPass, Vec<Occluder>) {
    let config = VolumetricShadowConfig {
        depth_samples: samples,
        ..Default::default()
    };
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
    let occluders = insert_occluders(&mut pass, &ctx.device, scene);
    (pass, occluders)
}

fn frame<'a>(scene: &SceneDesc, occluders: &'a [Occluder]) -> VolumetricFrame<'a> {
    VolumetricFrame {
        camera: scene.camera.into(),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders,
        method: Method::BruteForce { steps: 48 },
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    }
}

#[test]
fn sample_zero_matches_its_twin() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let device = &ctx.device;
    let depth = depth_target_samples(&ctx, SIZE, SAMPLES);
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("per-sample depth"),
        source: wgpu::ShaderSource::Wgsl(WRITER.into()),
    });
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("per-sample depth"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Always),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: SAMPLES,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[],
        }),
        multiview_mask: None,
        cache: None,
    });
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let view = depth.create_view(&Default::default());
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("per-sample depth"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.draw(0..3, 0..1);
    }
    ctx.queue.submit([encoder.finish()]);

    let scene = sphere_scene();
    let (mut pass, occluders) = pass_for(&ctx, &scene, SAMPLES);
    pass_frame(
        &ctx,
        &mut pass,
        &frame(&scene, &occluders),
        &depth,
        [0.0; 4],
    );
    let got = read_texels(&ctx, pass.depth_sample_texture().expect("the copy"));
    let samples: Vec<f32> = (0..SIZE.1)
        .flat_map(|y| (0..SIZE.0).flat_map(move |x| (0..SAMPLES).map(move |s| (x, y, s))))
        .map(|(x, y, s)| per_sample_depth(x, y, s))
        .collect();
    let want = depth_sample_zero(&samples, SAMPLES as usize);
    let worst = got
        .iter()
        .zip(&want)
        .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
    println!("sample 0: GPU vs twin max |Δ| {worst:e}");
    assert_eq!(got.len(), want.len());
    assert!(worst <= 1e-7, "sample 0 differs from the twin by {worst}");
}

#[test]
fn fog_over_a_multisampled_depth_is_the_fog_of_its_sample_zero() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = sphere_scene();
    let camera =
        CameraMatrices::from_look_at(&scene.camera, SIZE.0 as f32 / SIZE.1 as f32).unwrap();
    let at_sample_zero = camera.jittered(Vec2::new(0.125, 0.375), SIZE);
    let mut images = Vec::new();
    for (samples, depth_camera) in [(1, at_sample_zero), (SAMPLES, camera)] {
        let depth = render_depth_as(&ctx, &depth_camera, &scene.world_triangles(), SIZE, samples);
        let (mut pass, occluders) = pass_for(&ctx, &scene, samples);
        let (plan, color) = pass_frame(
            &ctx,
            &mut pass,
            &frame(&scene, &occluders),
            &depth,
            [0.2, 0.3, 0.4, 1.0],
        );
        // The plan says whether the sample-0 copy runs, and each light's plan leaves it to
        // the frame's.
        assert_eq!(plan.runs(Stage::DepthSample), samples > 1, "{plan}");
        assert!(plan.reason(Stage::DepthSample).contains(if samples > 1 {
            "sample 0 copied"
        } else {
            "single-sample depth"
        }));
        assert!(plan.lights.iter().all(|l| !l.runs(Stage::DepthSample)));
        images.push(rgba_to_rgb(&read_texels(&ctx, &color)));
    }
    let (single, msaa) = (&images[0], &images[1]);
    let peak = single.iter().fold(0.0f32, |m, v| m.max(*v));
    let differing = single
        .chunks_exact(3)
        .zip(msaa.chunks_exact(3))
        .filter(|(a, b)| a.iter().zip(*b).any(|(x, y)| (x - y).abs() > 1e-3 * peak))
        .count();
    let flip = flip_stats(
        &tone_map_srgb8(single, scene.exposure),
        &tone_map_srgb8(msaa, scene.exposure),
        SIZE,
    );
    let total = (SIZE.0 * SIZE.1) as usize;
    println!(
        "4× depth at sample 0 vs 1× at sample 0's position: {differing} of {total} pixels differ by > 10⁻³ of the peak; \
         FLIP mean {:.5} p99 {:.5}",
        flip.mean, flip.p99
    );
    assert!(differing * 100 < total, "more than 1% of the pixels differ");
    assert!(flip.mean < 1e-3, "FLIP mean {}", flip.mean);
}
