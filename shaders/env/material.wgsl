// The environment shadows for an engine's own material shaders (Rust: crepuscular::env::
// material_wgsl, EnvShadowPass::material_bind_group_layout / material_bind_group). The
// built-in shading (env/shade.wgsl) is one user of it: fs_lambert is
// albedo/π·crepuscular_env_irradiance(…).
//
// Every binding is in ONE group, group 0 in this file; material_wgsl(group, bands) moves
// them to the engine's group, gives BANDS the pass's band count as its default, and prefixes
// every module-scope name that is not already crepuscular_… with `crepuscular_`, so the
// engine's own names cannot collide.
//
// The functions (all take `instance`, the index of the receiver in the frame's
// EnvFrame::instances; `vertex` is the vertex index in the mesh as inserted with
// EnvShadowPass::insert_mesh):
// - crepuscular_env_vertex_irradiance(instance, vertex) -> vec4<f32>   (vertex stage)
//     what the visibility stage stored for the vertex; interpolate it to the fragment.
// - crepuscular_env_irradiance(instance, stored, uv, position, normal) -> vec3<f32>
//     the shadowed environment irradiance E at a world point with unit world normal (the sun
//     term included): what the built-in Lambert multiplies by albedo/π.
// - crepuscular_env_vertex_coefficients(instance, vertex) -> array<f32, 36>   (vertex stage)
//   crepuscular_env_coefficients(instance, interpolated, uv) -> array<f32, 36>
//     the SH visibility (BANDS² coefficients, the rest 0) of a vertex, and at a pixel (the
//     interpolated vertex coefficients, or the UV atlas's texels).
// - crepuscular_env_visibility(&v, direction) -> f32: clamp(Σ v_i·y_i(ω), 0, 1).
// - crepuscular_env_lobe_visibility(&v, axis, exponent) -> f32: the visibility convolved
//   with a normalised cos^exponent lobe about `axis`, clamped to [0, 1].
// - crepuscular_env_vertex_visibility(instance, vertex, direction) -> f32: both at once, per
//   vertex.
// - crepuscular_env_radiance(direction, pdf) -> vec3<f32>: the environment's radiance
//   towards world `direction`, filtered for a sample of density `pdf` among the pass's glossy
//   samples (filtered importance sampling).

//!include "env/common.wgsl"

@group(0) @binding(0) var<uniform> fu: FrameUniform;
@group(0) @binding(1) var<storage, read> receivers: array<Receiver>;
@group(0) @binding(2) var<storage, read> coeffs: array<f32>;
@group(0) @binding(3) var<storage, read> table: array<vec4<f32>>;
@group(0) @binding(4) var env_map: texture_2d<f32>;
@group(0) @binding(5) var env_sampler: sampler;
// Every direction (the first direction_count used), as one uniform block: per point the loops
// over the directions read each map's transform, and uniform loads cost far less than storage
// loads on some devices (llvmpipe).
@group(0) @binding(6) var<uniform> dirs: array<Direction, 256>;
@group(0) @binding(7) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(8) var shadow_sampler: sampler_comparison;
// Per vertex or atlas texel: Σ v_i·T_i(n) (xyz) and V_SH(ω̄) (w), at irradiance_offset + index.
@group(0) @binding(9) var<storage, read> irradiance: array<vec4<f32>>;

// The stored irradiance of a per-vertex receiver's vertex (V ≡ 1 or an atlas: (0, 0, 0, 1),
// unused).
fn crepuscular_env_vertex_irradiance(instance: u32, vertex: u32) -> vec4<f32> {
    let r = receivers[instance];
    if r.vis_offset == NO_VISIBILITY || r.atlas_size > 0u {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    return irradiance[r.irradiance_offset + vertex];
}

// The SH visibility of a per-vertex receiver's vertex; V ≡ 1 (2√π in coefficient 0) for a
// receiver without visibility or with an atlas (crepuscular_env_coefficients looks that up).
fn crepuscular_env_vertex_coefficients(instance: u32, vertex: u32) -> array<f32, 36> {
    var v: array<f32, 36>;
    let r = receivers[instance];
    if r.vis_offset == NO_VISIBILITY || r.atlas_size > 0u {
        v[0] = 2.0 * sqrt(ENV_PI);
        return v;
    }
    let count = BANDS * BANDS;
    let base = r.vis_offset + vertex * count;
    for (var i = 0u; i < count; i++) {
        v[i] = coeffs[base + i];
    }
    return v;
}

// The visibility coefficients at a pixel: `interpolated` (from the vertices), or looked up
// bilinearly in the instance's UV atlas (texel centres at (i + ½)/size, clamped to the edge).
fn crepuscular_env_coefficients(
    instance: u32,
    interpolated: array<f32, 36>,
    uv: vec2<f32>,
) -> array<f32, 36> {
    let r = receivers[instance];
    if r.atlas_size == 0u || r.vis_offset == NO_VISIBILITY {
        return interpolated;
    }
    let size = i32(r.atlas_size);
    let t = uv * f32(size) - 0.5;
    let t0 = floor(t);
    let f = t - t0;
    let x0 = clamp(i32(t0.x), 0, size - 1);
    let x1 = clamp(i32(t0.x) + 1, 0, size - 1);
    let y0 = clamp(i32(t0.y), 0, size - 1);
    let y1 = clamp(i32(t0.y) + 1, 0, size - 1);
    let count = BANDS * BANDS;
    let a = r.vis_offset + u32(y0 * size + x0) * count;
    let b = r.vis_offset + u32(y0 * size + x1) * count;
    let c = r.vis_offset + u32(y1 * size + x0) * count;
    let d = r.vis_offset + u32(y1 * size + x1) * count;
    var v: array<f32, 36>;
    for (var i = 0u; i < count; i++) {
        let top = coeffs[a + i] * (1.0 - f.x) + coeffs[b + i] * f.x;
        let bottom = coeffs[c + i] * (1.0 - f.x) + coeffs[d + i] * f.x;
        v[i] = top * (1.0 - f.y) + bottom * f.y;
    }
    return v;
}

// Coefficient i of the lighting table at the cells `c` (CPU twin: lighting_lookup). Only
// receivers without visibility read the table per pixel (its first coefficient); the others
// read the irradiance the visibility stage stored per vertex or texel.
fn table_coefficient(c: TableCells, i: u32) -> vec3<f32> {
    let count = BANDS * BANDS;
    return table[c.index.x * count + i].xyz * c.weight.x
        + table[c.index.y * count + i].xyz * c.weight.y
        + table[c.index.z * count + i].xyz * c.weight.z
        + table[c.index.w * count + i].xyz * c.weight.w;
}

// The stored irradiance at a pixel: `interpolated` from the vertices, or bilinear in the
// instance's UV atlas (as crepuscular_env_coefficients).
fn stored_irradiance(r: Receiver, interpolated: vec4<f32>, uv: vec2<f32>) -> vec4<f32> {
    if r.atlas_size == 0u {
        return interpolated;
    }
    let size = i32(r.atlas_size);
    let t = uv * f32(size) - 0.5;
    let t0 = floor(t);
    let f = t - t0;
    let x0 = clamp(i32(t0.x), 0, size - 1);
    let x1 = clamp(i32(t0.x) + 1, 0, size - 1);
    let y0 = clamp(i32(t0.y), 0, size - 1);
    let y1 = clamp(i32(t0.y) + 1, 0, size - 1);
    let base = r.irradiance_offset;
    let top = irradiance[base + u32(y0 * size + x0)] * (1.0 - f.x)
        + irradiance[base + u32(y0 * size + x1)] * f.x;
    let bottom = irradiance[base + u32(y1 * size + x0)] * (1.0 - f.x)
        + irradiance[base + u32(y1 * size + x1)] * f.x;
    return top * (1.0 - f.y) + bottom * f.y;
}

// A receiver with V ≡ 1: the unshadowed irradiance 2√π·T_0(n), one coefficient.
fn unshadowed_irradiance(n: vec3<f32>) -> vec3<f32> {
    let c = table_cells(n, fu.table_size);
    return max(table_coefficient(c, 0u) * (2.0 * sqrt(ENV_PI)), vec3<f32>(0.0));
}

fn crepuscular_env_visibility(v: ptr<function, array<f32, 36>>, direction: vec3<f32>) -> f32 {
    return clamp(sh_dot(v, direction), 0.0, 1.0);
}

fn crepuscular_env_vertex_visibility(instance: u32, vertex: u32, direction: vec3<f32>) -> f32 {
    var v = crepuscular_env_vertex_coefficients(instance, vertex);
    return crepuscular_env_visibility(&v, direction);
}

// a_l(s) = (s + 1)·∫₀¹ t^s·P_l(t) dt, the band-l factor of the normalised lobe
// (s + 1)/(2π)·cos^s about its axis (a_0 = 1), from P_l's coefficients and
// ∫₀¹ t^(s+k) dt = 1/(s + k + 1) (CPU twin: env::cpu::lobe_bands).
fn lobe_band(l: u32, s: f32) -> f32 {
    let j1 = (s + 1.0) / (s + 2.0);
    let j2 = (s + 1.0) / (s + 3.0);
    let j3 = (s + 1.0) / (s + 4.0);
    let j4 = (s + 1.0) / (s + 5.0);
    let j5 = (s + 1.0) / (s + 6.0);
    switch l {
        case 0u: { return 1.0; }
        case 1u: { return j1; }
        case 2u: { return (3.0 * j2 - 1.0) / 2.0; }
        case 3u: { return (5.0 * j3 - 3.0 * j1) / 2.0; }
        case 4u: { return (35.0 * j4 - 30.0 * j2 + 3.0) / 8.0; }
        default: { return (63.0 * j5 - 70.0 * j3 + 15.0 * j1) / 8.0; }
    }
}

// V̄ = clamp(Σ_l a_l(s)·Σ_m v_lm·y_lm(axis), 0, 1): the SH visibility convolved with the
// normalised cos^s lobe about `axis` (the convolution is diagonal per band), once per pixel
// (CPU twin: env::cpu::lobe_visibility).
fn crepuscular_env_lobe_visibility(
    v: ptr<function, array<f32, 36>>,
    axis: vec3<f32>,
    s: f32,
) -> f32 {
    var c: array<f32, 36>;
    for (var l = 0u; l < BANDS; l++) {
        let a = lobe_band(l, s);
        for (var i = l * l; i < (l + 1u) * (l + 1u); i++) {
            c[i] = (*v)[i] * a;
        }
    }
    return clamp(sh_dot(&c, axis), 0.0, 1.0);
}

// The 2×2 PCF test of map k, whose direction is `d`, for world point p with unit normal n
// (1 without casters).
fn lit_by(k: u32, d: Direction, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let t = shadow_coords(d.view_proj, biased_point(p, n, d.dir, d.texel));
    if fu.has_shadows == 1u && in_map(t) {
        return textureSampleCompareLevel(shadow_maps, shadow_sampler, t.xy, k, t.z);
    }
    return 1.0;
}

// The sun's per-pixel shadow: Σ_r R_r·max(0, n·ω_r)·(V_r − V_SH(ω̄)), the sun's share of the
// SH irradiance (what the SH visibility gave it at the cluster's mean direction) replaced by
// its representatives' shadow-map tests at this pixel (CPU twin: env::cpu::sun_term).
fn sun_term(v_sh: f32, p: vec3<f32>, n: vec3<f32>) -> vec3<f32> {
    if fu.sun_count == 0u {
        return vec3<f32>(0.0);
    }
    var sum = vec3<f32>(0.0);
    for (var r = 0u; r < fu.sun_count; r++) {
        let light = fu.sun[r];
        let d = fu.sun_maps[r];
        let c = dot(n, d.dir);
        if c <= 0.0 {
            continue;
        }
        sum += light.xyz * (c * (lit_by(u32(light.w), d, p, n) - v_sh));
    }
    return sum;
}

// The diffuse irradiance at a point of receiver `instance`: the SH term Σ v_i·T_i(n) and
// V_SH(ω̄), stored per vertex (`stored`: crepuscular_env_vertex_irradiance, interpolated) or
// per atlas texel (looked up at `uv`) by the visibility stage (constant time in the band
// count; V ≡ 1: the unshadowed table entry), plus the sun's per-pixel shadow, ≥ 0.
fn crepuscular_env_irradiance(
    instance: u32,
    stored: vec4<f32>,
    uv: vec2<f32>,
    position: vec3<f32>,
    n: vec3<f32>,
) -> vec3<f32> {
    return receiver_irradiance(receivers[instance], stored, uv, position, n);
}

// crepuscular_env_irradiance of receiver `r` (the built-in shading passes its draw's copy,
// which saves a storage-buffer load per pixel).
fn receiver_irradiance(
    r: Receiver,
    stored: vec4<f32>,
    uv: vec2<f32>,
    position: vec3<f32>,
    n: vec3<f32>,
) -> vec3<f32> {
    // The table lookup only where nothing is stored (a uniform branch: one instance per draw).
    var e: vec4<f32>;
    if r.vis_offset != NO_VISIBILITY {
        e = stored_irradiance(r, stored, uv);
    } else {
        e = vec4<f32>(unshadowed_irradiance(n), 1.0);
    }
    return max(e.xyz + sun_term(e.w, position, n), vec3<f32>(0.0));
}

fn world_to_map(w: vec3<f32>) -> vec3<f32> {
    return fu.to_map * w;
}

// The mip level of filtered importance sampling (CPU twin: EnvironmentMap::fis_level).
fn fis_level(d: vec3<f32>, pdf: f32) -> f32 {
    let w = fu.env_size.x;
    let h = fu.env_size.y;
    let max_level = fu.max_level;
    let min_sin = sin(ENV_PI / (2.0 * h));
    let sin_theta = max(sqrt(max(1.0 - d.z * d.z, 0.0)), min_sin);
    let omega_p = 2.0 * ENV_PI * ENV_PI * sin_theta / (w * h);
    let omega_s = 1.0 / (f32(fu.glossy_samples) * pdf);
    let l = 0.5 * log2(omega_s / omega_p) + 1.0;
    if l >= 0.0 && l <= max_level {
        return l;
    }
    if l < 0.0 {
        return 0.0;
    }
    return max_level;
}

fn crepuscular_env_radiance(wi: vec3<f32>, pdf: f32) -> vec3<f32> {
    let d = normalize(world_to_map(wi));
    var phi = atan2(d.y, d.x);
    if phi < 0.0 {
        phi += 2.0 * ENV_PI;
    }
    let uv = vec2<f32>(phi / (2.0 * ENV_PI), acos(clamp(d.z, -1.0, 1.0)) / ENV_PI);
    return textureSampleLevel(env_map, env_sampler, uv, fis_level(d, pdf)).xyz;
}
