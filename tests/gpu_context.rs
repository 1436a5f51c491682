//! GPU smoke tests: the headless context, the read-back helpers and the timer, on whatever
//! adapter the environment picks (lavapipe in CI: `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe`).

use crepuscular::gpu::{GpuContext, GpuTimer, expand_includes, validate_wgsl};

/// `out[i] = f(i)` with a function that exercises float math, integer math and an include.
const FILL_WGSL: &str = r#"
//!include "common/constants.wgsl"

@group(0) @binding(0) var<storage, read_write> out: array<f32>;

fn f(i: u32) -> f32 {
    let x = f32(i);
    return x * x * 0.5 + f32(i % 7u) - PI;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x < arrayLength(&out) {
        out[id.x] = f(id.x);
    }
}
"#;

/// The CPU twin of `f` in [`FILL_WGSL`].
fn f_cpu(i: u32) -> f32 {
    let x = i as f32;
    x * x * 0.5 + (i % 7) as f32 - std::f32::consts::PI
}

const N: u32 = 1000; // Not a multiple of the workgroup size: the bounds check matters.

/// Builds the compute pipeline and bind group for [`FILL_WGSL`] over `buffer`.
fn pipeline(ctx: &GpuContext, buffer: &wgpu::Buffer) -> (wgpu::ComputePipeline, wgpu::BindGroup) {
    let source = expand_includes("gpu_context_test.wgsl", FILL_WGSL).unwrap();
    validate_wgsl("gpu_context_test.wgsl", &source).unwrap();
    let module = ctx
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gpu_context_test"),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
    let pipeline = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("gpu_context_test"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
    let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("gpu_context_test"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buffer.as_entire_binding(),
        }],
    });
    (pipeline, bind_group)
}

#[test]
fn compute_shader_matches_cpu() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // Start from NaNs so an unwritten element cannot pass by accident.
    let buffer = ctx.storage_buffer("out", &vec![f32::NAN; N as usize]);
    let (pipeline, bind_group) = pipeline(&ctx, &buffer);

    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(N.div_ceil(64), 1, 1);
    }
    ctx.queue.submit([encoder.finish()]);

    let gpu: Vec<f32> = ctx.read_buffer(&buffer).unwrap();
    assert_eq!(gpu.len(), N as usize);
    for (i, &value) in gpu.iter().enumerate() {
        let cpu = f_cpu(i as u32);
        // Values reach 5e5; a few ulps of the exact f32 result.
        let tolerance = 4.0 * f32::EPSILON * cpu.abs().max(1.0);
        assert!(
            (value - cpu).abs() <= tolerance,
            "out[{i}] = {value} on the GPU, {cpu} on the CPU"
        );
    }
}

#[test]
fn timed_compute_pass_reports_a_duration() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let buffer = ctx.storage_buffer("out", &vec![0.0f32; N as usize]);
    let (pipeline, bind_group) = pipeline(&ctx, &buffer);
    let mut timer = GpuTimer::new(&ctx.device, &ctx.queue, 4);
    assert_eq!(timer.is_supported(), ctx.has_timestamps());

    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    for name in ["first", "second"] {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(name),
            timestamp_writes: timer.compute_pass(name),
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(N.div_ceil(64), 1, 1);
    }
    timer.resolve(&mut encoder);
    ctx.queue.submit([encoder.finish()]);
    let timings = timer.read(&ctx.device).unwrap();
    eprintln!("timings on {}: {timings:?}", ctx.info.name);

    if !ctx.has_timestamps() {
        assert!(timings.is_empty());
        eprintln!("adapter has no TIMESTAMP_QUERY; the timer is inert, as documented");
        return;
    }
    let names: Vec<&str> = timings.iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["first", "second"]);
    for t in &timings {
        assert!(t.ms.is_finite() && t.ms >= 0.0, "{t:?}");
    }
    // The scopes were closed by `read`: the timer is reusable.
    assert!(timer.compute_pass("again").is_some());
}

#[test]
fn texture_read_back_strips_row_padding() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // 5 x 3 Rgba32Float: 80 bytes per row, padded to 256 in the copy.
    let (width, height) = (5u32, 3u32);
    let texels: Vec<f32> = (0..width * height * 4).map(|v| v as f32 * 0.25).collect();
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("read_back"),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba32Float,
        usage: wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    ctx.queue.write_texture(
        texture.as_image_copy(),
        bytemuck::cast_slice(&texels),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(width * 16),
            rows_per_image: Some(height),
        },
        texture.size(),
    );
    assert_eq!(ctx.read_texture_f32(&texture).unwrap(), texels);
}

/// Counts the inner iterations of an `outer × inner` loop nest in one invocation.
const LOOP_WGSL: &str = r#"
@group(0) @binding(0) var<storage, read_write> out: array<f32>;
@group(0) @binding(1) var<uniform> k: vec4<u32>;

@compute @workgroup_size(1)
fn main() {
    var count = 0.0;
    for (var i = 0u; i < k.x; i++) {
        for (var j = 0u; j < k.y; j++) {
            count += 1.0;
        }
    }
    out[0] = count;
}
"#;

/// llvmpipe stops every loop of an invocation after 65535 iterations (gallivm's loop limiter)
/// without an error: a shader that loops more silently computes less. This is why the SH
/// lighting table (an invocation per normal would loop over every map texel) is computed on
/// the CPU. This test measures the cap, and checks that loops within the budget the passes'
/// shaders stay under (a few 10⁴ iterations: `env/visibility.wgsl` at 256 directions and 6
/// bands, FIS at 1024 samples) run in full.
#[test]
fn loops_within_the_shaders_budget_run_in_full() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let module = ctx
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("loop count"),
            source: wgpu::ShaderSource::Wgsl(LOOP_WGSL.into()),
        });
    let pipeline = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("loop count"),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
    let count = |outer: u32, inner: u32| -> f32 {
        let out = ctx.storage_buffer("loop count", &[0.0f32; 4]);
        let k = ctx.uniform_buffer("loop sizes", &[outer, inner, 0, 0]);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: None,
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: out.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: k.as_entire_binding(),
                },
            ],
        });
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.dispatch_workgroups(1, 1, 1);
        }
        ctx.queue.submit([encoder.finish()]);
        ctx.read_buffer::<f32>(&out).unwrap()[0]
    };
    for (outer, inner) in [(256, 64), (200, 250), (1024, 40)] {
        assert_eq!(
            count(outer, inner),
            (outer * inner) as f32,
            "{outer}×{inner}"
        );
    }
    let big = count(1000, 1000);
    println!(
        "a 1000×1000 loop nest counted {big} iterations on {} ({})",
        ctx.info.name,
        if big < 1e6 { "capped" } else { "in full" }
    );
    if ctx.info.name.contains("llvmpipe") {
        assert!(
            big < 1e6,
            "llvmpipe no longer caps loops: the lighting table could move to the GPU"
        );
    }
}
