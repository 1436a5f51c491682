// Stages 4–5: drawing the receivers into the caller's HDR colour and depth (CPU twins:
// env::cpu::shade and env::cpu::shade_brute_force).
//
// vs_shade interpolates the vertex's SH visibility (9 vec4 varyings, up to 6 bands).
// fs_lambert: albedo/π·clamp(Σ v_i T_i(n), 0, E_unshadowed(n)), T from the lighting table.
// fs_phong / fs_ggx: the same diffuse term plus filtered importance sampling of the lobe:
//   M samples, each looked up at mip level l = max(½·log₂(Ω_s/Ω_p) + 1, 0) and attenuated by
//   clamp(V_SH(ω), 0, 1) (fu.lobe_visibility = 0, the paper's), or all by one lobe-convolved
//   visibility V̄ = clamp(Σ_l a_l(s)·Σ_m v_lm·y_lm(r), 0, 1) about the lobe's axis r, a_l(s)
//   the band-l factor of a normalised cos^s lobe (fu.lobe_visibility = 1; CPU twin:
//   env::cpu::lobe_visibility).
// fs_brute: the N directions as shadow-mapped directional lights, evaluated per pixel.
// sun_term (EnvMethod::SunAndSky, when fu.sun_count > 0; CPU twin: env::cpu::sun_term): the
//   map's sun shadowed per pixel, Σ_r R_r·max(0, n·ω_r)·(V_r − V_SH(ω̄)), added to the SH
//   irradiance of the three SH entry points.
//
// The diffuse irradiance, the visibility, the sun term and the environment lookups are the
// material module's (env/material.wgsl, group 0), which engines include in their own shaders:
// the built-in shading is one of its users.

//!include "env/material.wgsl"

// The largest value written (the colour target's finite range).
override OUTPUT_MAX: f32 = 65504.0;

@group(1) @binding(0) var<uniform> draw: Draw;
@group(1) @binding(1) var albedo_tex: texture_2d<f32>;
@group(1) @binding(2) var gloss_tex: texture_2d<f32>;
@group(1) @binding(3) var material_sampler: sampler;

@group(2) @binding(0) var<storage, read> models: array<Model>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @location(3) v0: vec4<f32>,
    @location(4) v1: vec4<f32>,
    @location(5) v2: vec4<f32>,
    @location(6) v3: vec4<f32>,
    @location(7) v4: vec4<f32>,
    @location(8) v5: vec4<f32>,
    @location(9) v6: vec4<f32>,
    @location(10) v7: vec4<f32>,
    @location(11) v8: vec4<f32>,
    @location(12) irr: vec4<f32>,
}

@vertex
fn vs_shade(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) uv: vec2<f32>,
    @builtin(vertex_index) vi: u32,
) -> VsOut {
    let m = models[draw.instance];
    let world = m.model * vec4<f32>(position, 1.0);
    var out: VsOut;
    out.clip = fu.view_proj * world;
    out.world = world.xyz;
    out.normal = m.normal * normal;
    out.uv = uv;
    // Only the glossy lobes evaluate the expansion per pixel.
    var v: array<f32, 36>;
    if draw.brdf_kind != BRDF_LAMBERT {
        v = crepuscular_env_vertex_coefficients(draw.instance, vi);
    }
    out.irr = crepuscular_env_vertex_irradiance(draw.instance, vi);
    out.v0 = vec4<f32>(v[0], v[1], v[2], v[3]);
    out.v1 = vec4<f32>(v[4], v[5], v[6], v[7]);
    out.v2 = vec4<f32>(v[8], v[9], v[10], v[11]);
    out.v3 = vec4<f32>(v[12], v[13], v[14], v[15]);
    out.v4 = vec4<f32>(v[16], v[17], v[18], v[19]);
    out.v5 = vec4<f32>(v[20], v[21], v[22], v[23]);
    out.v6 = vec4<f32>(v[24], v[25], v[26], v[27]);
    out.v7 = vec4<f32>(v[28], v[29], v[30], v[31]);
    out.v8 = vec4<f32>(v[32], v[33], v[34], v[35]);
    return out;
}

fn unpack(in: VsOut) -> array<f32, 36> {
    var v: array<f32, 36>;
    let q = array<vec4<f32>, 9>(in.v0, in.v1, in.v2, in.v3, in.v4, in.v5, in.v6, in.v7, in.v8);
    for (var i = 0u; i < 9u; i++) {
        v[4u * i] = q[i].x;
        v[4u * i + 1u] = q[i].y;
        v[4u * i + 2u] = q[i].z;
        v[4u * i + 3u] = q[i].w;
    }
    return v;
}

// The visibility coefficients at a pixel (the module's, from the interpolated vertices).
fn coefficients(in: VsOut) -> array<f32, 36> {
    return crepuscular_env_coefficients(draw.instance, unpack(in), in.uv);
}

// The visibility of glossy sample wi: V_SH(wi), or the pixel's lobe-convolved `lobe` (≥ 0)
// when fu.lobe_visibility is set.
fn sample_visibility(v: ptr<function, array<f32, 36>>, wi: vec3<f32>, lobe: f32) -> f32 {
    if fu.lobe_visibility != 0u {
        return lobe;
    }
    return crepuscular_env_visibility(v, wi);
}

// The diffuse irradiance of a pixel (the module's: stored SH term plus the sun's shadow).
fn diffuse_irradiance(in: VsOut, n: vec3<f32>) -> vec3<f32> {
    // The draw's copy of the instance's entry of `receivers` (irradiance_offset = vis_offset /
    // L², as ReceiverUniform has it): a uniform read, not a storage load per pixel.
    let r = Receiver(draw.vis_offset, draw.atlas_size, draw.vis_offset / (BANDS * BANDS), 0u);
    return receiver_irradiance(r, in.irr, in.uv, in.world, n);
}

fn lobe_point(i: u32, m: u32) -> vec2<f32> {
    return vec2<f32>((f32(i) + 0.5) / f32(m), f32(reverseBits(i)) * 2.3283064365386963e-10);
}

fn orthonormal(n: vec3<f32>) -> mat2x3<f32> {
    // glam's any_orthonormal_vector (Frisvad / Duff et al.), so the CPU twin picks the same frame.
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let t = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    return mat2x3<f32>(t, cross(n, t));
}

struct Surface {
    n: vec3<f32>,
    wo: vec3<f32>,
    albedo: vec3<f32>,
    gloss: f32,
}

fn surface(in: VsOut, front: bool) -> Surface {
    var s: Surface;
    var n = normalize(in.normal);
    if !front {
        n = -n;
    }
    s.n = n;
    s.wo = normalize(fu.eye - in.world);
    s.albedo = draw.albedo.xyz * textureSample(albedo_tex, material_sampler, in.uv).xyz;
    s.gloss = textureSample(gloss_tex, material_sampler, in.uv).x;
    return s;
}

fn finish(c: vec3<f32>) -> vec4<f32> {
    // Never NaN, never beyond the target's range.
    let safe = select(c, vec3<f32>(0.0), c != c);
    return vec4<f32>(clamp(safe, vec3<f32>(0.0), vec3<f32>(OUTPUT_MAX)), 1.0);
}

@fragment
fn fs_lambert(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    let e = diffuse_irradiance(in, s.n);
    return finish(s.albedo / ENV_PI * e);
}

@fragment
fn fs_phong(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    var v = coefficients(in);
    let n = s.n;
    let wo = s.wo;
    let cos_o = max(dot(n, wo), 1e-6);
    let exponent = draw.lobe * s.gloss;
    let r = 2.0 * cos_o * n - wo;
    let frame = orthonormal(r);
    let m = fu.glossy_samples;
    var lobe = 1.0;
    if fu.lobe_visibility != 0u {
        lobe = crepuscular_env_lobe_visibility(&v, r, exponent);
    }
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < m; i++) {
        let xi = lobe_point(i, m);
        let cos_a = pow(xi.x, 1.0 / (exponent + 1.0));
        let sin_a = sqrt(max(1.0 - cos_a * cos_a, 0.0));
        let phi = 2.0 * ENV_PI * xi.y;
        let wi = frame[0] * (sin_a * cos(phi)) + frame[1] * (sin_a * sin(phi)) + r * cos_a;
        let cos_i = dot(n, wi);
        if cos_i <= 0.0 {
            continue;
        }
        let pdf = (exponent + 1.0) / (2.0 * ENV_PI) * pow(cos_a, exponent);
        let weight = (exponent + 2.0) / (exponent + 1.0) * cos_i;
        sum += crepuscular_env_radiance(wi, pdf) * (weight * sample_visibility(&v, wi, lobe));
    }
    let e = diffuse_irradiance(in, n);
    return finish(s.albedo / ENV_PI * e + draw.specular.xyz * sum / f32(m));
}

@fragment
fn fs_ggx(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    var v = coefficients(in);
    let n = s.n;
    let wo = s.wo;
    let cos_o = max(dot(n, wo), 1e-6);
    let roughness = clamp(draw.lobe * s.gloss, 0.01, 1.0);
    let alpha = roughness * roughness;
    let a2 = alpha * alpha;
    let f0 = draw.specular.xyz;
    let frame = orthonormal(n);
    let m = fu.glossy_samples;
    var lobe = 1.0;
    if fu.lobe_visibility != 0u {
        lobe = crepuscular_env_lobe_visibility(&v, 2.0 * cos_o * n - wo, ggx_lobe_exponent(a2));
    }
    var sum = vec3<f32>(0.0);
    for (var i = 0u; i < m; i++) {
        let xi = lobe_point(i, m);
        let tan2 = a2 * xi.x / (1.0 - xi.x);
        let cos_h = 1.0 / sqrt(1.0 + tan2);
        let sin_h = sqrt(max(1.0 - cos_h * cos_h, 0.0));
        let phi = 2.0 * ENV_PI * xi.y;
        let h = frame[0] * (sin_h * cos(phi)) + frame[1] * (sin_h * sin(phi)) + n * cos_h;
        let oh = dot(wo, h);
        let wi = 2.0 * oh * h - wo;
        let cos_i = dot(n, wi);
        if cos_i <= 0.0 || oh <= 0.0 {
            continue;
        }
        let denom = cos_h * cos_h * a2 + sin_h * sin_h;
        let d = a2 / (ENV_PI * denom * denom);
        let pdf = d * cos_h / (4.0 * oh);
        let fresnel = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - clamp(dot(wi, h), 0.0, 1.0), 5.0);
        let vis = 0.5 / (cos_i * sqrt(cos_o * cos_o * (1.0 - a2) + a2)
            + cos_o * sqrt(cos_i * cos_i * (1.0 - a2) + a2));
        let weight = fresnel * (4.0 * vis * cos_i * oh / cos_h);
        sum += crepuscular_env_radiance(wi, pdf) * weight * sample_visibility(&v, wi, lobe);
    }
    let f_view = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - cos_o, 5.0);
    let e = diffuse_irradiance(in, n);
    return finish(s.albedo / ENV_PI * (vec3<f32>(1.0) - f_view) * e + sum / f32(m));
}

// The exponent s of the cos^s lobe about the mirror direction that stands for a GGX lobe of
// α² = a2: the Phong NDF of Walter et al. (s_h = 2/α² − 2) about the half vector, whose
// angles double about the mirror direction (s = s_h/4), ≥ 0.
fn ggx_lobe_exponent(a2: f32) -> f32 {
    return max(0.5 / a2 - 0.5, 0.0);
}

// Material::brdf in f32 (zero unless both cosines are positive).
fn brdf(n: vec3<f32>, wi: vec3<f32>, wo: vec3<f32>, albedo: vec3<f32>, gloss: f32) -> vec3<f32> {
    let cos_i = dot(n, wi);
    let cos_o = dot(n, wo);
    if !(cos_i > 0.0 && cos_o > 0.0) {
        return vec3<f32>(0.0);
    }
    if draw.brdf_kind == BRDF_LAMBERT {
        return albedo / ENV_PI;
    }
    if draw.brdf_kind == BRDF_PHONG {
        let e = draw.lobe * gloss;
        let c = dot(2.0 * cos_o * n - wo, wi);
        var lobe = 0.0;
        if c > 0.0 {
            lobe = (e + 2.0) / (2.0 * ENV_PI) * pow(c, e);
        }
        return albedo / ENV_PI + draw.specular.xyz * lobe;
    }
    let roughness = clamp(draw.lobe * gloss, 0.01, 1.0);
    let alpha = roughness * roughness;
    let a2 = alpha * alpha;
    let h = normalize(wi + wo);
    let cos_h = dot(n, h);
    let sin2_h = max(1.0 - cos_h * cos_h, 0.0);
    let denom = cos_h * cos_h * a2 + sin2_h;
    let d = a2 / (ENV_PI * denom * denom);
    let vis = 0.5 / (cos_i * sqrt(cos_o * cos_o * (1.0 - a2) + a2)
        + cos_o * sqrt(cos_i * cos_i * (1.0 - a2) + a2));
    let f0 = draw.specular.xyz;
    let fresnel = f0 + (vec3<f32>(1.0) - f0) * pow(1.0 - clamp(dot(wi, h), 0.0, 1.0), 5.0);
    return albedo / ENV_PI * (vec3<f32>(1.0) - fresnel) + fresnel * (d * vis);
}

@fragment
fn fs_brute(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let s = surface(in, front);
    var sum = vec3<f32>(0.0);
    let count = fu.direction_count;
    for (var k = 0u; k < count; k++) {
        let d = dirs[k];
        let w = d.dir;
        let c = dot(s.n, w);
        if c <= 0.0 {
            continue;
        }
        let t = shadow_coords(d.view_proj, biased_point(in.world, s.n, w, d.texel));
        var lit = 1.0;
        if fu.has_shadows == 1u && in_map(t) {
            lit = textureSampleCompareLevel(shadow_maps, shadow_sampler, t.xy, k, t.z);
        }
        if lit <= 0.0 {
            continue;
        }
        sum += brdf(s.n, w, s.wo, s.albedo, s.gloss) * d.radiance * (c * lit);
    }
    return finish(sum);
}
