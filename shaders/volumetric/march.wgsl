// Stage 5: scattering per coarse pixel (the seed's step 4, and its brute-force baseline).
//
// Each coarse texel (i, j) stands for the full-resolution pixel at (i·s + s/2, j·s + s/2): its ray
// and its scene depth are that pixel's. The ray [0, t_end] is first clipped to where the light
// reaches: all of it for a point light, the part inside the frustum [f0, f1] for a spotlight
// (outside it the light gives nothing and nothing is marched). That is split into
//   [f0, t_a]     lit: F′(t_a) − F′(f0), analytic (a textured spotlight marches it instead,
//                 `lit_steps` steps, each step's airlight times the texture at its middle);
//   [t_a, t_b]    marched: N equal steps, each adding V(mid)·T(mid)·(F′(b) − F′(a)), the exact
//                 airlight of the step times the shadow-map visibility (bilinear PCF of four
//                 depth comparisons) and the texture (1 without one) at its middle;
//   [t_b, f1]     lit, as [f0, t_a].
// Entry points: `march_analytic` (no occluders: no shadowed stretch), `march_brute` (t_a = f0,
// t_b = f1: the brute-force baseline, the same renderer otherwise) and `march_hybrid` (t_a, t_b
// from the nearest and farthest shadow-volume crossings in front of the surface). No crossing
// lies in [f0, t_a] or [t_b, f1], so the light's visibility is constant on each: the hybrid
// reads it once, at the stretch's midpoint, and scales that stretch by it (an eye in shadow
// reads 0 there, per pixel). A ray with no crossing at all is one stretch [f0, f1] with one
// lookup. An empty stretch (b − a ≤ 10⁻⁶·b) costs nothing. The override constant LIGHT_KIND
// specialises each for point lights (0), spotlights (1), textured spotlights (2: a texture,
// a cone falloff or both, everything that varies inside the frustum) and directional lights
// (3: parallel light, whose airlight over [a, b] is closed form, e^(−β·a) − e^(−β·b) times
// `u.intensity` = E/(4π), so F′ is never read; an orthographic shadow map). Output:
// rgb = in-scattered radiance, a = t_end.
// CPU twin: `cpu::march` (src/volumetric/cpu/march.rs), line for line.

//!include "common/constants.wgsl"
//!include "volumetric/common.wgsl"
//!include "airlight.wgsl"
//!include "volumetric/ray.wgsl"
//!include "volumetric/spot.wgsl"

@group(0) @binding(0) var<uniform> u: VolumetricUniforms;
@group(0) @binding(1) var scene_depth: texture_depth_2d;
@group(0) @binding(2) var f_prime: texture_2d<f32>;
@group(0) @binding(3) var out_scatter: texture_storage_2d<rgba32float, write>;

@group(1) @binding(0) var<uniform> faces: ShadowFaces;
@group(1) @binding(1) var shadow_map: texture_2d_array<f32>;
// Variance shadow map moments (vsm.wgsl); read only when SHADOW_FILTER = 1.
@group(1) @binding(2) var moments: texture_2d_array<f32>;

// The crossing depths (shadow_volume.wgsl): Depth32Float targets, or R32Float ones where the
// volumes are drawn in one blended pass; either is read as an unfilterable float.
@group(2) @binding(0) var volume_near: texture_2d<f32>;
@group(2) @binding(1) var volume_far: texture_2d<f32>;

// The spotlight's projected texture (a 1×1 white texture when there is none).
@group(3) @binding(0) var light_texture: texture_2d<f32>;

// The pipeline's specialisation. Both constants are set from the same `Specialisation`
// (src/volumetric/uniforms.rs) as the uniforms' `light_kind` and `shadow_filter`, which hold
// the same values for the CPU twin; the shader reads only the constants.
// 0: point light; 1: spotlight; 2: textured spotlight; 3: directional light.
override LIGHT_KIND: u32 = 0u;
// 0: 2×2 PCF of depth comparisons; 1: variance shadow map.
override SHADOW_FILTER: u32 = 0u;

// The coarse texel's ray and F′ along it (ray.wgsl).
fn setup_ray(coarse: vec2<u32>) -> Ray {
    var ray = texel_ray(u, scene_depth, f_prime, coarse);
    if LIGHT_KIND == 3u {
        // Parallel light: no 1/sin γ (the closed form needs none).
        ray.inv_sin = 1.0;
    }
    return ray;
}

// The airlight from 0 to x, up to a constant, of a unit light: F′ (bilinear in the table), or
// for a directional light −e^(−β·x), whose difference over [a, b] is the closed form
// e^(−β·a) − e^(−β·b).
fn f_prime_at(ray: Ray, x: f32) -> f32 {
    if LIGHT_KIND == 3u {
        return -exp(-u.beta * x);
    }
    return f_prime_along(f_prime, u.light_distance, ray, x, 1.0);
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

// Chebyshev's upper bound on the lit fraction from bilinearly interpolated moments, with the
// light-bleeding reduction p ↦ clamp((p − k)/(1 − k), 0, 1), k = u.vsm_bleed_reduction.
fn vsm_visibility(base: vec2<f32>, f: vec2<f32>, face: i32, limit: i32, reach: f32) -> f32 {
    var m = array<vec2<f32>, 4>(vec2<f32>(0.0), vec2<f32>(0.0), vec2<f32>(0.0), vec2<f32>(0.0));
    for (var k = 0; k < 4; k++) {
        let texel = clamp(vec2<i32>(base) + vec2<i32>(k & 1, k >> 1u), vec2<i32>(0), vec2<i32>(limit));
        m[k] = textureLoad(moments, texel, face, 0).rg;
    }
    let top = m[0] + f.x * (m[1] - m[0]);
    let bottom = m[2] + f.x * (m[3] - m[2]);
    let mean = top + f.y * (bottom - top);
    let t = reach / u.vsm_range;
    if t <= mean.x {
        return 1.0;
    }
    let variance = max(mean.y - mean.x * mean.x, 1e-7);
    let dt = t - mean.x;
    let p = variance / (variance + dt * dt);
    let k = u.vsm_bleed_reduction;
    return clamp((p - k) / (1.0 - k), 0.0, 1.0);
}

// A planar block's comparison may err by this fraction of the depth (rounding only).
const PLANE_EPS: f32 = 1e-5;
// The most a planar block's 1/z may change from one texel to the next, as a fraction of its
// largest 1/z (a grazing quad 10 units off changes 2%; a silhouette over a background more).
const PLANE_MAX_STEP: f32 = 0.25;

// 1/z of texel `texel`'s occluder, z its depth along the face's axis (0: nothing there). The
// map holds the radial distance d = z·√(1 + T²·|ndc|²), T the face's tan(half field of view).
fn inverse_depth(texel: vec2<i32>, face: i32, res: f32, tan_half: f32) -> f32 {
    let stored = textureLoad(shadow_map, texel, face, 0).r;
    let c = (vec2<f32>(texel) + vec2<f32>(0.5)) / res;
    let ndc = vec2<f32>(c.x * 2.0 - 1.0, 1.0 - c.y * 2.0) * tan_half;
    return select(0.0, sqrt(1.0 + dot(ndc, ndc)) / stored, stored < 1e30);
}

// 1 if the light sees p, 0 if an occluder is in between. In the medium the comparison must not
// lean either way: a constant bias counts a slab of air behind every occluder as lit, which
// under a large occluder near the light (the canopy) is the brightest air in the scene. So,
// where the 2×2 texels around p hold one smooth surface (1/z is linear in the face's NDC for a
// plane, so planar to rounding, and no texel empty or a step apart), p is compared with that
// surface itself: 1/z interpolated at p, against p's own depth along the face's axis. Elsewhere
// (a silhouette, a step in depth), bilinear PCF of four comparisons with the constant bias.
fn light_visibility(p: vec3<f32>) -> f32 {
    if LIGHT_KIND == 3u {
        return sun_visibility(p);
    }
    let v = p - u.light;
    let dist = length(v);
    var face = 0u;
    var tan_half = 1.0;
    if LIGHT_KIND == 0u {
        face = cube_face(v);
    } else {
        tan_half = u.tan_half_fov;
    }
    let clip = faces.view_proj[face] * vec4<f32>(p, 1.0);
    let ndc = clip.xy / clip.w;
    let res = f32(u.shadow_map_size);
    let st = vec2<f32>(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * res - vec2<f32>(0.5);
    let base = floor(st);
    let f = st - base;
    let limit = i32(u.shadow_map_size) - 1;
    let reach = dist - u.shadow_bias * dist;
    if SHADOW_FILTER == 1u {
        return vsm_visibility(base, f, i32(face), limit, reach);
    }
    // The block, moved inside the map at its edges (p then lies up to half a texel outside it,
    // where the plane is extrapolated).
    let inner = clamp(vec2<i32>(base), vec2<i32>(0), vec2<i32>(max(limit - 1, 0)));
    let g = st - vec2<f32>(inner);
    var w = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    for (var k = 0; k < 4; k++) {
        let texel = min(inner + vec2<i32>(k & 1, k >> 1u), vec2<i32>(limit));
        w[k] = inverse_depth(texel, i32(face), res, tan_half);
    }
    let w_max = max(max(w[0], w[1]), max(w[2], w[3]));
    let w_min = min(min(w[0], w[1]), min(w[2], w[3]));
    let step = max(max(abs(w[1] - w[0]), abs(w[3] - w[2])), max(abs(w[2] - w[0]), abs(w[3] - w[1])));
    let twist = abs(w[0] + w[3] - w[1] - w[2]);
    if w_min > 0.0 && step <= PLANE_MAX_STEP * w_max && twist <= 1e-3 * w_max {
        let top = w[0] + g.x * (w[1] - w[0]);
        let bottom = w[2] + g.x * (w[3] - w[2]);
        let w_p = top + g.y * (bottom - top);
        return select(0.0, 1.0, clip.w * w_p <= 1.0 + PLANE_EPS);
    }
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

// A directional light's planar block may change its depth by at most this fraction of the
// map's depth range from one texel to the next (a plane 3° from the light's direction, at
// 512² texels).
const SUN_PLANE_MAX_STEP: f32 = 0.05;

// A directional light's visibility at p, from its orthographic map (face 0, fitted to the
// occluders: u.light its origin, u.spot_forward the light's direction, u.vsm_range its depth
// range). Texels hold depths along the direction, which are linear across the map for a
// plane, so where the 2×2 texels around p hold one smooth surface (none empty, no step, no
// twist) p is compared with that surface interpolated at p, with no bias, as for the other
// lights; elsewhere bilinear PCF with the bias, a fraction of the depth range. Air outside the
// map's footprint is lit.
fn sun_visibility(p: vec3<f32>) -> f32 {
    let clip = faces.view_proj[0] * vec4<f32>(p, 1.0);
    if abs(clip.x) > 1.0 || abs(clip.y) > 1.0 {
        return 1.0;
    }
    let res = f32(u.shadow_map_size);
    let st = vec2<f32>(clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5) * res - vec2<f32>(0.5);
    let base = floor(st);
    let f = st - base;
    let limit = i32(u.shadow_map_size) - 1;
    let range = u.vsm_range;
    let depth = dot(p - u.light, u.spot_forward);
    let reach = depth - u.shadow_bias * range;
    if SHADOW_FILTER == 1u {
        // The moments clamp the stored depths to the range (an empty texel reads 1): air beyond
        // the map's far plane compares as at it, lit where nothing is in the way.
        return vsm_visibility(base, f, 0, limit, min(reach, range));
    }
    let inner = clamp(vec2<i32>(base), vec2<i32>(0), vec2<i32>(max(limit - 1, 0)));
    let g = st - vec2<f32>(inner);
    var z = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    for (var k = 0; k < 4; k++) {
        let texel = min(inner + vec2<i32>(k & 1, k >> 1u), vec2<i32>(limit));
        z[k] = textureLoad(shadow_map, texel, 0, 0).r;
    }
    let z_max = max(max(z[0], z[1]), max(z[2], z[3]));
    let step = max(max(abs(z[1] - z[0]), abs(z[3] - z[2])), max(abs(z[2] - z[0]), abs(z[3] - z[1])));
    let twist = abs(z[0] + z[3] - z[1] - z[2]);
    if z_max < 1e30 && step <= SUN_PLANE_MAX_STEP * range && twist <= 1e-3 * range {
        let top = z[0] + g.x * (z[1] - z[0]);
        let bottom = z[2] + g.x * (z[3] - z[2]);
        let z_p = top + g.y * (bottom - top);
        return select(0.0, 1.0, depth <= z_p + PLANE_EPS * range);
    }
    var lit = array<f32, 4>(0.0, 0.0, 0.0, 0.0);
    for (var k = 0; k < 4; k++) {
        let texel = clamp(vec2<i32>(base) + vec2<i32>(k & 1, k >> 1u), vec2<i32>(0), vec2<i32>(limit));
        let stored = textureLoad(shadow_map, texel, 0, 0).r;
        lit[k] = select(0.0, 1.0, reach <= stored);
    }
    let top = lit[0] + f.x * (lit[1] - lit[0]);
    let bottom = lit[2] + f.x * (lit[3] - lit[2]);
    return top + f.y * (bottom - top);
}

// The part of [0, t_end] that the light reaches: all of it for a point light, the part inside
// the square frustum for a spotlight (spot.wgsl), all of it for a directional light.
fn light_interval(ray: Ray) -> vec2<f32> {
    if LIGHT_KIND == 0u || LIGHT_KIND == 3u {
        return vec2<f32>(0.0, ray.t_end);
    }
    return spot_interval(u, ray);
}

// The texture's weight times the cone falloff at p for a textured spotlight (spot.wgsl); 1 for
// LIGHT_KIND 0, 1 and 3.
fn emission(p: vec3<f32>) -> vec3<f32> {
    if LIGHT_KIND != 2u {
        return vec3<f32>(1.0);
    }
    return spot_emission(u, light_texture, p);
}

// Whether [a, b] is too short to hold any airlight worth a step: b − a ≤ 10⁻⁶·b (a stretch
// collapsed to a point by the clamps is exactly empty). Such a stretch costs nothing.
const EMPTY_STRETCH: f32 = 1e-6;

fn empty_stretch(a: f32, b: f32) -> bool {
    return b - a <= EMPTY_STRETCH * abs(b);
}

// `steps` equal steps over [a, b], each the exact airlight of the step (an F′ difference) times
// the texture at its middle and (march_shadowed) the light's visibility there. Two functions,
// not one with a flag: march_lit never touches the shadow map, so `march_analytic` needs no
// shadow bindings.
fn march_shadowed(ray: Ray, a: f32, b: f32, steps_in: u32) -> vec3<f32> {
    // An empty stretch (a crossing clamped onto the surface, or none at all) marches nothing.
    if empty_stretch(a, b) {
        return vec3<f32>(0.0);
    }
    let steps = max(steps_in, 1u);
    let dt = (b - a) / f32(steps);
    var prev = f_prime_at(ray, a);
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < steps; k++) {
        let x1 = select(a + f32(k + 1u) * dt, b, k + 1u == steps);
        let next = f_prime_at(ray, x1);
        let p = u.eye + (a + (f32(k) + 0.5) * dt) * ray.dir;
        sum += emission(p) * light_visibility(p) * (next - prev);
        prev = next;
    }
    return sum;
}

// A lit stretch of a textured spotlight: `steps` equal steps, each also cut where the
// emission creases (`spot_cuts`: the texture's texel-centre lines and the falloff's cones), so
// that a ray whose airlight is concentrated where the texture changes fast (near the apex)
// still integrates it piece by smooth piece; each piece its F′ difference times the emission
// at its middle (`spot_lit_pieces`; only LIGHT_KIND 2 marches a lit stretch, for which
// `f_prime_at` and `emission` are F′ and `spot_emission`).
fn march_lit(ray: Ray, a: f32, b: f32, steps_in: u32) -> vec3<f32> {
    var cuts = spot_cuts(u, light_texture, ray, a, b);
    var prev = f_prime_at(ray, a);
    return spot_lit_pieces(u, light_texture, f_prime, ray, a, b, max(steps_in, 1u), 1.0, &cuts, &prev);
}

// A stretch known to be lit: analytic, or marched for its texture.
fn lit_segment(ray: Ray, a: f32, b: f32) -> vec3<f32> {
    if b <= a {
        return vec3<f32>(0.0);
    }
    if LIGHT_KIND == 2u {
        return march_lit(ray, a, b, u.lit_steps);
    }
    return vec3<f32>(f_prime_at(ray, b) - f_prime_at(ray, a));
}

// The seed's sampling planes for textured spotlights: one grid of steps of length
// Δ/N, Δ = min(6·d·sin φ, the ray's path through the frustum) (6·d·sin φ is the seed's
// approximation of its interval; d the distance from the light to where the ray enters the
// frustum), anchored at the frustum entry and run to the exit, each step shadow-tested
// between the crossings and scaled by its stretch's visibility outside them. The grid depends
// on the entry point and the path's length, never on the crossings, so the sampling planes do
// not crease where the farthest crossing jumps (as uniform subdivision of [t_a, t_b] does).
// Between N and 8N steps: a longer stretch gets longer steps.
// The visibilities v.x of [lo, t_a] and v.y of [t_b, hi] scale the steps outside [t_a, t_b]
// (a `MIXED_STRETCH` one is shadow-tested step by step).
fn march_planes(ray: Ray, lo: f32, hi: f32, t_a: f32, t_b: f32, v: vec2<f32>) -> vec3<f32> {
    let steps = max(u.steps, 1u);
    let d0 = length(u.eye + lo * ray.dir - u.light);
    // The seed's interval Δ, clamped by the ray's path through the frustum (issue 11): a
    // short path gets its N steps, not the few that Δ/N leaves it.
    let delta = min(6.0 * d0 * u.sin_fov, hi - lo);
    let dt = max(delta / f32(steps), (hi - lo) / f32(8u * steps));
    let n = min(u32(ceil((hi - lo) / dt)), 8u * steps);
    var prev = f_prime_at(ray, lo);
    var sum = vec3<f32>(0.0);
    for (var k = 0u; k < n; k++) {
        let x0 = lo + f32(k) * dt;
        let x1 = select(min(x0 + dt, hi), hi, k + 1u == n);
        let next = f_prime_at(ray, x1);
        let mid = 0.5 * (x0 + x1);
        let p = u.eye + mid * ray.dir;
        var w = emission(p);
        if mid < t_a && v.x >= 0.0 {
            w *= v.x;
        } else if mid > t_b && v.y >= 0.0 {
            w *= v.y;
        } else {
            w *= light_visibility(p);
        }
        sum += w * (next - prev);
        prev = next;
    }
    return sum;
}

// The light's visibility of a stretch [a, b] that no shadow-volume boundary crosses: one
// lookup at its midpoint (none for an empty stretch, whose airlight is nothing).
fn stretch_visibility(ray: Ray, a: f32, b: f32) -> f32 {
    if empty_stretch(a, b) {
        return 1.0;
    }
    return light_visibility(u.eye + (0.5 * (a + b)) * ray.dir);
}

// The same for the stretch after the last crossing, [t_b, surface]. With aprons
// (HybridEdges::Aprons, u.aprons = 1): two lookups, at its middle and at the middle of its
// last of `u.steps` equal steps. No boundary crosses it, so they agree unless the surface lies
// inside an apron (`VolumeGeometry::add_instance_with_apron`), where the shadow map's own edge
// can reach a texel or two beyond the exact boundary: then the stretch is `MIXED_STRETCH` and
// is marched. (The stretch before the first crossing keeps one lookup: it ends on that
// crossing, and with the eye in a shadow that is the exact boundary, where the map's edge may
// err either way.)
const MIXED_STRETCH: f32 = -1.0;

fn last_stretch_visibility(ray: Ray, a: f32, b: f32) -> f32 {
    let v0 = stretch_visibility(ray, a, b);
    if u.aprons < 0.5 || empty_stretch(a, b) {
        return v0;
    }
    let h = 0.5 / f32(max(u.steps, 1u));
    let v1 = light_visibility(u.eye + mix(a, b, 1.0 - h) * ray.dir);
    return select(MIXED_STRETCH, 0.5 * (v0 + v1), abs(v1 - v0) <= 1e-3);
}

// A stretch outside [t_a, t_b] with visibility v: v times its airlight, or marched where it is
// `MIXED_STRETCH`.
fn outer_stretch(ray: Ray, a: f32, b: f32, v: f32) -> vec3<f32> {
    if v < 0.0 {
        return march_shadowed(ray, a, b, u.steps);
    }
    return v * lit_segment(ray, a, b);
}

// The ray within the light's reach, marched with shadows over [t_a, t_b]; the stretches before
// and after have the constant visibilities v.x and v.y (1: lit; see `scatter_split`).
fn scatter_between(ray: Ray, reach: vec2<f32>, t_a: f32, t_b: f32, v: vec2<f32>) -> vec3<f32> {
    if LIGHT_KIND == 2u && u.seed_planes > 0.5 {
        return march_planes(ray, reach.x, reach.y, t_a, t_b, v);
    }
    var sum = outer_stretch(ray, reach.x, t_a, v.x);
    sum += march_shadowed(ray, t_a, t_b, u.steps);
    sum += outer_stretch(ray, t_b, reach.y, v.y);
    return sum;
}

// The ray within the light's reach, marched with shadows over [t_a, t_b] and lit elsewhere
// (the brute force: t_a = 0 and t_b = t_end, nothing elsewhere).
fn scatter(ray: Ray, t_a_in: f32, t_b_in: f32) -> vec3<f32> {
    let reach = light_interval(ray);
    if reach.y <= reach.x {
        return vec3<f32>(0.0);
    }
    let t_a = clamp(t_a_in, reach.x, reach.y);
    let t_b = clamp(t_b_in, t_a, reach.y);
    return scatter_between(ray, reach, t_a, t_b, vec2<f32>(1.0));
}

// The hybrid: marched over [t_a, t_b], and the stretches before and after, which no crossing
// cuts, scaled by their visibility at their midpoints.
fn scatter_split(ray: Ray, t_a_in: f32, t_b_in: f32) -> vec3<f32> {
    let reach = light_interval(ray);
    if reach.y <= reach.x {
        return vec3<f32>(0.0);
    }
    let t_a = clamp(t_a_in, reach.x, reach.y);
    let t_b = clamp(t_b_in, t_a, reach.y);
    let v = vec2<f32>(stretch_visibility(ray, reach.x, t_a), last_stretch_visibility(ray, t_b, reach.y));
    return scatter_between(ray, reach, t_a, t_b, v);
}

// The ray within the light's reach, all lit (no occluders).
fn scatter_lit(ray: Ray) -> vec3<f32> {
    let reach = light_interval(ray);
    return lit_segment(ray, reach.x, reach.y);
}

// `scaled`: sin γ times the airlight of a unit light (differences of F′); clamps the
// rounding-level negatives of differences of a monotone table.
fn store(coarse: vec2<u32>, ray: Ray, scaled: vec3<f32>) {
    let radiance = u.intensity * (max(scaled, vec3<f32>(0.0)) * ray.inv_sin);
    textureStore(out_scatter, coarse, vec4<f32>(radiance, ray.t_end));
}

@compute @workgroup_size(8, 8)
fn march_analytic(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.scattering_size.x || id.y >= u.scattering_size.y {
        return;
    }
    let ray = setup_ray(id.xy);
    store(id.xy, ray, scatter_lit(ray));
}

@compute @workgroup_size(8, 8)
fn march_brute(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.scattering_size.x || id.y >= u.scattering_size.y {
        return;
    }
    let ray = setup_ray(id.xy);
    store(id.xy, ray, scatter(ray, 0.0, ray.t_end));
}

@compute @workgroup_size(8, 8)
fn march_hybrid(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.scattering_size.x || id.y >= u.scattering_size.y {
        return;
    }
    let ray = setup_ray(id.xy);
    // The crossings in front of the surface (shadow_volume.wgsl); none: t_a = t_b = t_end,
    // one stretch [0, t_end].
    var t_a = ray.t_end;
    var t_b = ray.t_end;
    let near_depth = textureLoad(volume_near, id.xy, 0).r;
    if near_depth > 0.0 {
        let far_depth = textureLoad(volume_far, id.xy, 0).r;
        t_a = u.near / near_depth * ray.len;
        t_b = u.near / max(far_depth, 1e-30) * ray.len;
    }
    store(id.xy, ray, scatter_split(ray, t_a, t_b));
}
