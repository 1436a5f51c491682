// Stage 3a (texel visibility only): rasterise a receiver into its UV atlas. Each triangle is
// drawn at its texture coordinates (u → x, v → y, v = 0 at the top row), writing the world
// position (w = 1: covered) and the world normal of every texel centre it covers, for
// env/visibility.wgsl's `visibility_texel`. CPU twin: env::cpu::rasterize_atlas (compared
// texel by texel in tests/env_gpu.rs).

//!include "env/common.wgsl"

@group(0) @binding(0) var<storage, read> models: array<Model>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
}

struct FsOut {
    @location(0) position: vec4<f32>,
    @location(1) normal: vec4<f32>,
}

@vertex
fn vs_atlas(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @builtin(instance_index) instance: u32,
) -> VsOut {
    let m = models[instance];
    var out: VsOut;
    out.clip = vec4<f32>(2.0 * uv.x - 1.0, 1.0 - 2.0 * uv.y, 0.5, 1.0);
    out.world = (m.model * vec4<f32>(position, 1.0)).xyz;
    out.normal = m.normal * normal;
    return out;
}

@fragment
fn fs_atlas(in: VsOut) -> FsOut {
    var out: FsOut;
    out.position = vec4<f32>(in.world, 1.0);
    out.normal = vec4<f32>(normalize(in.normal), 1.0);
    return out;
}
