// Stages 2–3: shadow-volume polygons (built on the CPU, src/volumetric/volumes.rs; the edge
// quads reach infinity through vertices with w = 0) rasterised at the scattering resolution.
// Where R32Float blends (FLOAT32_BLENDABLE): once, after `fs_limit` has written each coarse
// texel's limit (the depth, in this projection, of (1 − surface_margin) times its surface's
// view depth) into a depth target; `fs_volume_both` then runs only where the depth test
// (Greater, no depth write, so the test can reject before the shader) finds the polygon in
// front of the limit, and writes its depth into two R32Float targets blended with Max (the
// nearest crossing, cleared to 0) and Min (the farthest, cleared to 1). Otherwise twice, with
// `fs_volume`: once keeping the nearest crossing (compare Greater, cleared to 0) and once the
// farthest (compare Less, cleared to 1), each fragment discarded at or behind the limit. The projection is the camera's with an infinite far
// plane and reversed depth, so no polygon is clipped by a far plane, a point at infinity lands
// at depth 0, and depth = near / view depth. Only crossings in front of the caller's surface
// count: the fragment loads the scene depth of its coarse texel's sample pixel and is discarded
// at or behind (1 − surface_margin) times that surface's view depth, so that the occluder's own
// surface, and everything behind it, is never a crossing. CPU twin: `cpu::volume_depths`
// (src/volumetric/cpu/shadow_volume.rs) ray-casts the polygons.

//!include "volumetric/common.wgsl"

// Mirrors `VolumeUniform` in src/volumetric/uniforms.rs.
struct VolumeUniform {
    // World → clip at the scattering resolution (`volume_view_proj` in geometry.rs).
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> volume: VolumeUniform;
@group(0) @binding(1) var<uniform> u: VolumetricUniforms;
@group(0) @binding(2) var scene_depth: texture_depth_2d;

@vertex
fn vs_volume(@location(0) position: vec4<f32>) -> @builtin(position) vec4<f32> {
    return volume.view_proj * position;
}

// The full-resolution pixel a coarse texel stands for (as march.wgsl's `sample_pixel`).
fn sample_pixel(coarse: vec2<u32>) -> vec2<u32> {
    let s = u32(u.scale);
    let full = vec2<u32>(u32(u.width), u32(u.height));
    return min(coarse * s + vec2<u32>(s / 2u), full - vec2<u32>(1u));
}

@fragment
fn fs_volume(@builtin(position) frag: vec4<f32>) {
    let pix = sample_pixel(vec2<u32>(frag.xy));
    let surface = view_depth_from_depth(u, textureLoad(scene_depth, pix, 0));
    // frag.z = near / view depth: in front of the surface when view depth < limit.
    let limit = surface * (1.0 - u.surface_margin);
    if frag.z * limit <= u.near {
        discard;
    }
}

// ---- one depth-tested pass (FLOAT32_BLENDABLE) ----------------------------------------------

// A triangle over the whole target.
@vertex
fn vs_limit(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {
    let p = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    return vec4<f32>(p * 2.0 - 1.0, 0.0, 1.0);
}

// The limit: a crossing counts when its depth is greater (`fs_volume`'s test, frag.z · limit >
// near, as a depth).
@fragment
fn fs_limit(@builtin(position) frag: vec4<f32>) -> @builtin(frag_depth) f32 {
    let pix = sample_pixel(vec2<u32>(frag.xy));
    let surface = view_depth_from_depth(u, textureLoad(scene_depth, pix, 0));
    let limit = surface * (1.0 - u.surface_margin);
    if limit <= 0.0 {
        return 1.0;
    }
    return clamp(u.near / limit, 0.0, 1.0);
}

struct Crossings {
    @location(0) nearest: f32,
    @location(1) farthest: f32,
}

@fragment
fn fs_volume_both(@builtin(position) frag: vec4<f32>) -> Crossings {
    return Crossings(frag.z, frag.z);
}
