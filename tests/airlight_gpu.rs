//! `shaders/airlight.wgsl` on the GPU (lavapipe in CI) against the f64 `airlight`, the f32 CPU
//! twin, and `FTable::lookup`.

use crepuscular::airlight::{FTable, airlight_f32};
use crepuscular::gpu::{GpuContext, create_f_table_texture, create_shader_module};

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct AirlightInput {
    beta: f32,
    d_sv: f32,
    d_vp: f32,
    cos_gamma: f32,
    sin_gamma: f32,
    _pad: [f32; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct EvalParams {
    airlight_count: u32,
    lookup_count: u32,
    u_max: f32,
    _pad: u32,
}

/// Runs both entry points of `airlight_eval.wgsl`; returns (airlight values, lookup values).
fn run(
    ctx: &GpuContext,
    table: &FTable,
    inputs: &[[f32; 5]],
    lookups: &[[f32; 2]],
) -> (Vec<f32>, Vec<f32>) {
    let device = &ctx.device;
    let module = create_shader_module(device, "airlight_eval.wgsl").expect("shader is valid");
    // Zero-sized bindings are invalid: pad each list to at least one entry.
    let inputs: &[[f32; 5]] = if inputs.is_empty() {
        &[[0.0; 5]]
    } else {
        inputs
    };
    let lookups: &[[f32; 2]] = if lookups.is_empty() {
        &[[0.0; 2]]
    } else {
        lookups
    };
    let a_in: Vec<AirlightInput> = inputs
        .iter()
        .map(|&[beta, d_sv, d_vp, cos_gamma, sin_gamma]| AirlightInput {
            beta,
            d_sv,
            d_vp,
            cos_gamma,
            sin_gamma,
            _pad: [0.0; 3],
        })
        .collect();
    let params = EvalParams {
        airlight_count: a_in.len() as u32,
        lookup_count: lookups.len() as u32,
        u_max: table.u_max(),
        _pad: 0,
    };
    let params_buf = ctx.uniform_buffer("eval params", &params);
    let a_in_buf = ctx.storage_buffer("airlight in", &a_in);
    let a_out_buf = ctx.storage_buffer("airlight out", &vec![0.0f32; a_in.len()]);
    let l_in_buf = ctx.storage_buffer("lookup in", lookups);
    let l_out_buf = ctx.storage_buffer("lookup out", &vec![0.0f32; lookups.len()]);
    let texture = create_f_table_texture(device, &ctx.queue, table);
    let view = texture.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    for (entry, count) in [
        ("eval_airlight", a_in.len()),
        ("eval_f_lookup", lookups.len()),
    ] {
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module: &module,
            entry_point: Some(entry),
            compilation_options: Default::default(),
            cache: None,
        });
        // `layout: None` keeps only the bindings each entry point uses.
        let layout = pipeline.get_bind_group_layout(0);
        let entries: Vec<wgpu::BindGroupEntry> = if entry == "eval_airlight" {
            vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: a_in_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: a_out_buf.as_entire_binding(),
                },
            ]
        } else {
            vec![
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: params_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: l_in_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: l_out_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
            ]
        };
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(entry),
            layout: &layout,
            entries: &entries,
        });
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups((count as u32).div_ceil(64), 1, 1);
    }
    ctx.queue.submit([encoder.finish()]);
    (
        ctx.read_buffer(&a_out_buf).unwrap(),
        ctx.read_buffer(&l_out_buf).unwrap(),
    )
}

fn rel(a: f64, b: f64) -> f64 {
    if a == b { 0.0 } else { (a - b).abs() / b.abs() }
}

#[test]
fn gpu_airlight_matches_f64_and_the_cpu_twin() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let table = FTable::new(128, 96, 24.0).unwrap();
    let grid = crepuscular_dev::airlight_cases::f32_grid();
    let hostile = crepuscular_dev::airlight_cases::hostile_f32_inputs();
    let mut inputs: Vec<[f32; 5]> = grid
        .iter()
        .map(|&(b, d, dv, c, s, _)| [b, d, dv, c, s])
        .collect();
    inputs.extend_from_slice(&hostile);
    let (gpu, _) = run(&ctx, &table, &inputs, &[]);
    let (mut worst_f64, mut worst_twin, mut compared) = (0.0f64, 0.0f64, 0usize);
    for (i, &[b, d, dv, c, s]) in inputs.iter().enumerate() {
        let g = gpu[i];
        assert!(
            g.is_finite() && g >= 0.0,
            "GPU airlight({b}, {d}, {dv}, {c}, {s}) = {g}"
        );
        let twin = airlight_f32(b, d, dv, c, s);
        // GPU transcendentals differ from the CPU's by a few ulps; the fold into exp of a
        // log-sum of up to ~90 magnifies that to ~1e-5.
        let e_twin = if twin >= 1e-30 {
            rel(f64::from(g), f64::from(twin))
        } else {
            0.0
        };
        worst_twin = worst_twin.max(e_twin);
        assert!(
            e_twin < 1e-4,
            "GPU {g:e} vs CPU twin {twin:e} at {:?}",
            inputs[i]
        );
        if let Some(&(_, _, _, _, _, want)) = grid.get(i)
            && crepuscular_dev::airlight_cases::f32_comparable(b, d, dv, c, s, want)
        {
            let e = rel(f64::from(g), want);
            worst_f64 = worst_f64.max(e);
            compared += 1;
            assert!(
                e <= 2e-3,
                "GPU {g:e} vs f64 {want:e} (rel {e:e}) at {:?}",
                inputs[i]
            );
        }
    }
    println!(
        "{}: GPU airlight over {} inputs ({compared} against f64): worst rel vs f64 {worst_f64:e}, vs twin {worst_twin:e}",
        ctx.describe(),
        inputs.len()
    );
    assert!(compared > 150, "the comparison must cover the sweep");
}

#[test]
fn gpu_f_table_lookup_is_the_cpu_lookup() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let table = FTable::new(64, 48, 20.0).unwrap();
    let mut lookups = Vec::new();
    for i in 0..=90 {
        for j in 0..=40 {
            // Inside, on texel centres, past u_max (the 1/u rule), and outside [0, π/2].
            let u = -0.5 + 60.0 * (i as f32 / 90.0).powi(2);
            let v = -0.1 + 1.8 * j as f32 / 40.0;
            lookups.push([u, v]);
        }
    }
    let (_, gpu) = run(&ctx, &table, &[], &lookups);
    let mut worst = 0.0f32;
    for (k, &[u, v]) in lookups.iter().enumerate() {
        let cpu = table.lookup(u, v);
        let diff = (gpu[k] - cpu).abs();
        worst = worst.max(diff);
        // Inside the range the same loads and f32 operations give the same value to an ulp or
        // two. Past u_max the rule's atan2/sin/cos run at the GPU's precision (Vulkan allows
        // thousands of ulps for atan), so only 3e-5 relative is asked there.
        let tol = if u <= table.u_max() {
            4e-7 * cpu.abs().max(1e-3)
        } else {
            3e-5 * cpu.abs()
        };
        assert!(diff <= tol, "F({u}, {v}): GPU {} vs CPU {cpu}", gpu[k]);
    }
    println!(
        "{}: F-table lookup, worst |GPU − CPU| = {worst:e}",
        ctx.describe()
    );
}
