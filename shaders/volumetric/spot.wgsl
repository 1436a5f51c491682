// A spotlight's frustum and emission along an eye ray, shared by march.wgsl and
// light_volume.wgsl: the uniforms and the texture (the 1×1 white texture without one) are
// parameters, so that this file stands alone. CPU twins: `spot_interval` and `spot_emission`
// in src/volumetric/cpu/march.rs.

//!include "volumetric/ray.wgsl"

// The part of [0, t_end] inside the spotlight's square frustum: 4 half-spaces through the apex
// (empty when hi < lo).
fn spot_interval(u: VolumetricUniforms, ray: Ray) -> vec2<f32> {
    let o = u.eye - u.light;
    let t = u.tan_half_fov;
    var lo = 0.0;
    var hi = ray.t_end;
    for (var k = 0u; k < 4u; k++) {
        let axis = select(u.spot_up, u.spot_right, k < 2u);
        let sign = select(-1.0, 1.0, (k & 1u) == 0u);
        let n = t * u.spot_forward + sign * axis;
        let a = dot(o, n);
        let b = dot(ray.dir, n);
        if abs(b) < 1e-30 {
            if a < 0.0 {
                hi = -1.0;
            }
        } else if b > 0.0 {
            lo = max(lo, -a / b);
        } else {
            hi = min(hi, -a / b);
        }
    }
    return vec2<f32>(lo, hi);
}

// The texture's weight at p (SpotLight::texture_uv, then the bilinear, edge-clamped lookup of
// LightTexture::sample) times the cone falloff.
fn spot_emission(u: VolumetricUniforms, light_texture: texture_2d<f32>, p: vec3<f32>) -> vec3<f32> {
    let d = p - u.light;
    let pf = max(dot(d, u.spot_forward), 1e-30);
    let scale = 2.0 * u.tan_half_fov * pf;
    let uv = vec2<f32>(0.5 + dot(d, u.spot_right) / scale, 0.5 - dot(d, u.spot_up) / scale);
    let size = textureDimensions(light_texture);
    let st = clamp(uv * vec2<f32>(size) - vec2<f32>(0.5), vec2<f32>(0.0), vec2<f32>(size - vec2<u32>(1u)));
    let base = vec2<u32>(floor(st));
    let f = st - vec2<f32>(base);
    let next = min(base + vec2<u32>(1u), size - vec2<u32>(1u));
    let a = textureLoad(light_texture, base, 0).rgb;
    let b = textureLoad(light_texture, vec2<u32>(next.x, base.y), 0).rgb;
    let c = textureLoad(light_texture, vec2<u32>(base.x, next.y), 0).rgb;
    let e = textureLoad(light_texture, next, 0).rgb;
    return mix(mix(a, b, f.x), mix(c, e, f.x), f.y) * cone_falloff(u, d);
}

// A spotlight's cone falloff towards d = p − apex (ConeFalloff::weight): the smoothstep of
// cos θ between cos outer and cos inner, 1 everywhere without a falloff (cos_inner = −1,
// cos_outer = −2).
fn cone_falloff(u: VolumetricUniforms, d: vec3<f32>) -> f32 {
    let c = dot(d, u.spot_forward) / max(length(d), 1e-30);
    let t = clamp((c - u.cos_outer) / (u.cos_inner - u.cos_outer), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}
