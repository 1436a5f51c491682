// Evaluates `airlight` and `f_table_lookup` over lists of inputs: the GPU side of
// tests/airlight_gpu.rs (and of the accuracy demo). One invocation per list entry.

//!include "airlight.wgsl"

struct AirlightInput {
    beta: f32,
    d_sv: f32,
    d_vp: f32,
    cos_gamma: f32,
    sin_gamma: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

struct EvalParams {
    airlight_count: u32,
    lookup_count: u32,
    u_max: f32,
    _pad: u32,
}

@group(0) @binding(0) var<uniform> params: EvalParams;
@group(0) @binding(1) var<storage, read> airlight_in: array<AirlightInput>;
@group(0) @binding(2) var<storage, read_write> airlight_out: array<f32>;
@group(0) @binding(3) var<storage, read> lookup_in: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read_write> lookup_out: array<f32>;
@group(0) @binding(5) var f_table: texture_2d<f32>;

@compute @workgroup_size(64)
fn eval_airlight(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.airlight_count {
        return;
    }
    let a = airlight_in[i];
    airlight_out[i] = airlight(a.beta, a.d_sv, a.d_vp, a.cos_gamma, a.sin_gamma);
}

@compute @workgroup_size(64)
fn eval_f_lookup(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= params.lookup_count {
        return;
    }
    let uv = lookup_in[i];
    lookup_out[i] = f_table_lookup(f_table, params.u_max, uv.x, uv.y);
}
