// Stage 6: bring the coarse scattering back to full resolution and composite it over the
// caller's HDR colour, which the blend state turns into colour·T + inscatter with
// T = e^(−β·t) from the full-resolution depth (blend: src·1 + dst·src_alpha).
// Entry points: `fs_direct` (scale 1: no filter), `fs_tent` (the seed demo's edge-preserving
// tent filter: the 2×2 coarse texels around the pixel with bilinear weights, each zeroed when
// its depth differs from the pixel's by more than a relative threshold), `fs_bilateral` (3×3
// coarse texels, Gaussian in screen distance times Gaussian in relative depth difference) and
// `fs_attenuate` (no in-scattering, only T). When every weight is zero, the coarse texel whose
// depth is closest to the pixel's is used. CPU twin: `cpu::composite` (src/volumetric/cpu/composite.rs).

//!include "volumetric/common.wgsl"

@group(0) @binding(0) var<uniform> u: VolumetricUniforms;
@group(0) @binding(1) var scene_depth: texture_depth_2d;
@group(0) @binding(2) var scatter: texture_2d<f32>;

@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

fn pixel_distance(pix: vec2<u32>) -> f32 {
    let r = camera_ray(u, vec2<f32>(pix) + vec2<f32>(0.5));
    return view_depth_from_depth(u, textureLoad(scene_depth, pix, 0)) * r.w;
}

// The largest value the colour target holds (65504 for Rgba16Float): in-scattering above it
// is clamped to it, so an extreme light never writes +Inf (lavapipe saturates f16 writes by
// itself; not every driver does).
override OUTPUT_MAX: f32 = 65504.0;

fn output(inscatter: vec3<f32>, t: f32) -> vec4<f32> {
    return vec4<f32>(min(inscatter, vec3<f32>(OUTPUT_MAX)), exp(-u.beta * t));
}

// The continuous coarse coordinate of a full-resolution pixel (coarse texel centres at
// integers): texel i stands for the pixel i·s + s/2.
fn coarse_coord(pix: vec2<u32>) -> vec2<f32> {
    let s = u.scale;
    return (vec2<f32>(pix) - vec2<f32>(floor(s / 2.0))) / s;
}

fn coarse_load(c: vec2<i32>) -> vec4<f32> {
    let limit = vec2<i32>(u.scattering_size) - vec2<i32>(1);
    return textureLoad(scatter, clamp(c, vec2<i32>(0), limit), 0);
}

// The texel of the 3×3 neighbourhood of `center` whose depth is nearest to t.
fn nearest_depth_texel(center: vec2<i32>, t: f32) -> vec3<f32> {
    var best = coarse_load(center);
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let c = coarse_load(center + vec2<i32>(dx, dy));
            if abs(c.a - t) < abs(best.a - t) {
                best = c;
            }
        }
    }
    return best.rgb;
}

@fragment
fn fs_direct(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let pix = vec2<u32>(pos.xy);
    return output(textureLoad(scatter, pix, 0).rgb, pixel_distance(pix));
}

@fragment
fn fs_attenuate(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let pix = vec2<u32>(pos.xy);
    return output(vec3<f32>(0.0), pixel_distance(pix));
}

@fragment
fn fs_tent(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let pix = vec2<u32>(pos.xy);
    let t = pixel_distance(pix);
    let c = coarse_coord(pix);
    let base = floor(c);
    let f = c - base;
    let threshold = u.depth_threshold * t;
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var k = 0; k < 4; k++) {
        let o = vec2<i32>(k & 1, k >> 1u);
        let texel = coarse_load(vec2<i32>(base) + o);
        let wx = select(1.0 - f.x, f.x, o.x == 1);
        let wy = select(1.0 - f.y, f.y, o.y == 1);
        let w = select(0.0, wx * wy, abs(texel.a - t) <= threshold);
        sum += w * texel.rgb;
        weight += w;
    }
    if weight > 1e-6 {
        return output(sum / weight, t);
    }
    // floor(c + 0.5), not round(): WGSL rounds halves to even, the CPU twin away from zero.
    return output(nearest_depth_texel(vec2<i32>(floor(c + vec2<f32>(0.5))), t), t);
}

@fragment
fn fs_bilateral(@builtin(position) pos: vec4<f32>) -> @location(0) vec4<f32> {
    let pix = vec2<u32>(pos.xy);
    let t = pixel_distance(pix);
    let c = coarse_coord(pix);
    let center = vec2<i32>(floor(c + vec2<f32>(0.5)));
    let inv_space = 1.0 / (2.0 * u.bilateral_spatial_sigma * u.bilateral_spatial_sigma);
    let sigma_t = max(u.bilateral_depth_sigma * t, 1e-6);
    let inv_range = 1.0 / (2.0 * sigma_t * sigma_t);
    var sum = vec3<f32>(0.0);
    var weight = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let q = center + vec2<i32>(dx, dy);
            let texel = coarse_load(q);
            let d = vec2<f32>(q) - c;
            let dt = texel.a - t;
            let w = exp(-dot(d, d) * inv_space - dt * dt * inv_range);
            sum += w * texel.rgb;
            weight += w;
        }
    }
    if weight > 1e-6 {
        return output(sum / weight, t);
    }
    return output(nearest_depth_texel(center, t), t);
}
