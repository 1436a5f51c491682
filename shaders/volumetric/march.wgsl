// Stage 5: scattering per coarse pixel (the seed's step 4, and its brute-force baseline).
//
// Each coarse texel (i, j) stands for the full-resolution pixel at (i·s + s/2, j·s + s/2): its ray
// and its scene depth are that pixel's. The ray [0, t_end] is split into
//   [0, t_a]      lit: F′(t_a) − F′(0), analytic;
//   [t_a, t_b]    marched: N equal steps, each lit step [a, b] adding V(mid)·(F′(b) − F′(a)),
//                 the exact airlight of the step times the shadow-map visibility at its middle
//                 (bilinear PCF of four depth comparisons);
//   [t_b, t_end]  lit: F′(t_end) − F′(t_b), analytic.
// Entry points: `march_analytic` (no occluders: the whole ray is analytic), `march_brute`
// (t_a = 0, t_b = t_end: the brute-force baseline, the same renderer otherwise) and
// `march_hybrid` (t_a, t_b from the nearest and farthest shadow-volume crossings; t_a = 0 when
// the march must start at the eye). Output: rgb = in-scattered radiance, a = t_end.
// CPU twin: `cpu::march` (src/volumetric/cpu.rs), line for line.

//!include "common/constants.wgsl"
//!include "volumetric/common.wgsl"
//!include "airlight.wgsl"

@group(0) @binding(0) var<uniform> u: VolumetricUniforms;
@group(0) @binding(1) var scene_depth: texture_depth_2d;
@group(0) @binding(2) var f_prime: texture_2d<f32>;
@group(0) @binding(3) var out_scatter: texture_storage_2d<rgba32float, write>;

@group(1) @binding(0) var<uniform> faces: ShadowFaces;
@group(1) @binding(1) var shadow_map: texture_2d_array<f32>;

@group(2) @binding(0) var volume_near: texture_depth_2d;
@group(2) @binding(1) var volume_far: texture_depth_2d;

struct Ray {
    dir: vec3<f32>,
    // Length of the unnormalised direction (forward component 1): distance per view depth.
    len: f32,
    t_end: f32,
    // F′ column and weight for this ray's γ, and 1 / max(sin γ, 1e-5).
    col: u32,
    col_w: f32,
    inv_sin: f32,
}

// The full-resolution pixel a coarse texel stands for.
fn sample_pixel(coarse: vec2<u32>) -> vec2<u32> {
    let s = u32(u.forward.w);
    let full = vec2<u32>(u32(u.right.w), u32(u.up.w));
    return min(coarse * s + vec2<u32>(s / 2u), full - vec2<u32>(1u));
}

fn setup_ray(coarse: vec2<u32>) -> Ray {
    let pix = sample_pixel(coarse);
    let r = camera_ray(u, vec2<f32>(pix) + vec2<f32>(0.5));
    var ray: Ray;
    ray.dir = r.xyz;
    ray.len = r.w;
    let depth = textureLoad(scene_depth, pix, 0);
    ray.t_end = view_depth_from_depth(u, depth) * r.w;
    let to_light = u.light.xyz - u.eye.xyz;
    let dist = length(to_light);
    let l = to_light / max(dist, 1e-30);
    let sin_gamma = length(cross(ray.dir, l));
    let gamma = atan2(sin_gamma, dot(ray.dir, l));
    ray.inv_sin = 1.0 / max(sin_gamma, AIRLIGHT_MIN_SIN);

    let width = textureDimensions(f_prime).x;
    let fx = clamp(gamma / PI, 0.0, 1.0) * f32(width - 1u);
    ray.col = min(u32(floor(fx)), width - 2u);
    ray.col_w = clamp(fx - f32(ray.col), 0.0, 1.0);
    return ray;
}

// F′(γ, x): bilinear in the table (loads, not the sampler, so the CPU twin matches), at the
// row s = x/(x + D).
fn f_prime_at(ray: Ray, x: f32) -> f32 {
    let height = textureDimensions(f_prime).y;
    let fy = clamp(x / (x + u.march.x), 0.0, 1.0) * f32(height - 1u);
    let j0 = min(u32(floor(fy)), height - 2u);
    let ty = clamp(fy - f32(j0), 0.0, 1.0);
    let a = textureLoad(f_prime, vec2<u32>(ray.col, j0), 0).r;
    let b = textureLoad(f_prime, vec2<u32>(ray.col + 1u, j0), 0).r;
    let c = textureLoad(f_prime, vec2<u32>(ray.col, j0 + 1u), 0).r;
    let d = textureLoad(f_prime, vec2<u32>(ray.col + 1u, j0 + 1u), 0).r;
    let lo = a + ray.col_w * (b - a);
    let hi = c + ray.col_w * (d - c);
    return lo + ty * (hi - lo);
}

// Which cube face sees the direction v from the light: 0 +x, 1 −x, 2 +y, 3 −y, 4 +z, 5 −z.
fn cube_face(v: vec3<f32>) -> u32 {
    let a = abs(v);
    if a.x >= a.y && a.x >= a.z {
        return select(1u, 0u, v.x > 0.0);
    }
    if a.y >= a.z {
        return select(3u, 2u, v.y > 0.0);
    }
    return select(5u, 4u, v.z > 0.0);
}

// 1 if the light sees p, 0 if an occluder is in between; bilinear PCF of four comparisons.
fn light_visibility(p: vec3<f32>) -> f32 {
    let v = p - u.light.xyz;
    let dist = length(v);
    let face = cube_face(v);
    let clip = faces.view_proj[face] * vec4<f32>(p, 1.0);
    let ndc = clip.xy / clip.w;
    let res = f32(u.sizes.z);
    let st = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * res - vec2<f32>(0.5);
    let base = floor(st);
    let f = st - base;
    let limit = i32(u.sizes.z) - 1;
    let reach = dist - u.march.w * dist;
    var lit = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    for (var k = 0; k < 4; k++) {
        let texel = clamp(vec2<i32>(base) + vec2<i32>(k & 1, k >> 1u), vec2<i32>(0), vec2<i32>(limit));
        let stored = textureLoad(shadow_map, texel, i32(face), 0).r;
        lit[k] = select(0.0, 1.0, reach <= stored);
    }
    let top = lit[0] + f.x * (lit[1] - lit[0]);
    let bottom = lit[2] + f.x * (lit[3] - lit[2]);
    return top + f.y * (bottom - top);
}

// ∫ over [0, t_a] and [t_b, t_end] analytically and N steps over [t_a, t_b].
fn scatter(ray: Ray, t_a_in: f32, t_b_in: f32) -> f32 {
    let t_a = clamp(t_a_in, 0.0, ray.t_end);
    let t_b = clamp(t_b_in, t_a, ray.t_end);
    let f0 = f_prime_at(ray, 0.0);
    let fa = f_prime_at(ray, t_a);
    var sum = fa - f0;
    let steps = max(u32(u.march.y), 1u);
    let dt = (t_b - t_a) / f32(steps);
    var prev = fa;
    for (var k = 0u; k < steps; k++) {
        let b = select(t_a + f32(k + 1u) * dt, t_b, k + 1u == steps);
        let next = f_prime_at(ray, b);
        let mid = t_a + (f32(k) + 0.5) * dt;
        sum += light_visibility(u.eye.xyz + mid * ray.dir) * (next - prev);
        prev = next;
    }
    sum += f_prime_at(ray, ray.t_end) - prev;
    return sum;
}

// `scaled`: sin γ times the airlight of a unit light (differences of F′); clamps the
// rounding-level negatives of differences of a monotone table.
fn store(coarse: vec2<u32>, ray: Ray, scaled: f32) {
    let radiance = u.intensity.rgb * (max(scaled, 0.0) * ray.inv_sin);
    textureStore(out_scatter, coarse, vec4<f32>(radiance, ray.t_end));
}

@compute @workgroup_size(8, 8)
fn march_analytic(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.sizes.x || id.y >= u.sizes.y {
        return;
    }
    let ray = setup_ray(id.xy);
    store(id.xy, ray, f_prime_at(ray, ray.t_end) - f_prime_at(ray, 0.0));
}

@compute @workgroup_size(8, 8)
fn march_brute(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.sizes.x || id.y >= u.sizes.y {
        return;
    }
    let ray = setup_ray(id.xy);
    store(id.xy, ray, scatter(ray, 0.0, ray.t_end));
}

@compute @workgroup_size(8, 8)
fn march_hybrid(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.sizes.x || id.y >= u.sizes.y {
        return;
    }
    let ray = setup_ray(id.xy);
    let near_depth = textureLoad(volume_near, id.xy, 0);
    if near_depth <= 0.0 {
        // No shadow-volume polygon on this ray: its visibility never changes. Lit all the
        // way (analytic) — unless the eye may be inside a volume, where it may be shadowed all
        // the way: then march it whole.
        if u.march.z > 0.5 {
            store(id.xy, ray, scatter(ray, 0.0, ray.t_end));
        } else {
            store(id.xy, ray, f_prime_at(ray, ray.t_end) - f_prime_at(ray, 0.0));
        }
        return;
    }
    let far_depth = textureLoad(volume_far, id.xy, 0);
    let near = u.eye.w;
    var t_a = near / near_depth * ray.len;
    if u.march.z > 0.5 {
        t_a = 0.0;
    }
    let t_b = near / max(far_depth, 1e-30) * ray.len;
    store(id.xy, ray, scatter(ray, t_a, t_b));
}
