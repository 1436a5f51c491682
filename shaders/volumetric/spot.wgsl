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

// Where the ray o + x·ω next crosses a texel-centre line of the texture at or after x = `after`,
// along one axis: the line u = c (or v = c) is the plane through the apex
// (axis − 2·T·(c − ½)·forward)·(p − apex) = 0 (v's axis is −up), one linear equation in x.
// Lines are c_i = (i + ½)/size for i in 0..size (the clamp starts at the first and the last),
// taken in the order the ray meets them (`dir` = ±1); past the last: no crossing (∞).
struct LineWalk {
    // Next line index (may run off either end: then there is no crossing left).
    next: i32,
    dir: i32,
    size: i32,
    // (axis·o, axis·ω, forward·o, forward·ω), o = eye − apex.
    a: f32,
    b: f32,
    af: f32,
    bf: f32,
    // The frustum's tan(½ field of view).
    tan_half: f32,
}

fn walk_crossing(w: LineWalk, after: f32) -> f32 {
    if w.next < 0 || w.next >= w.size {
        return 3.0e38;
    }
    let k = 2.0 * w.tan_half * ((f32(w.next) + 0.5) / f32(w.size) - 0.5);
    let x = (k * w.af - w.a) / (w.b - k * w.bf);
    // Rounding may put a crossing a hair before the last one: never go back.
    return select(3.0e38, max(x, after), x == x && abs(x) < 3.0e38);
}

// The walk along one axis from x = lo, where the texture coordinate is `c0` (u or v), moving
// by `dir`.
fn line_walk(c0: f32, dir: i32, size: u32, a: f32, b: f32, af: f32, bf: f32, tan_half: f32) -> LineWalk {
    let s = c0 * f32(size) - 0.5;
    // The first line strictly ahead of s in the ray's direction.
    var next = select(i32(ceil(s)), i32(floor(s)), dir < 0);
    if f32(next) == s {
        next += dir;
    }
    next = clamp(next, -1, i32(size));
    return LineWalk(next, dir, i32(size), a, b, af, bf, tan_half);
}

// Where the ray crosses the cone falloff's two cones (cos θ = cos inner and cos outer about the
// axis, where its smoothstep creases) inside (lo, hi), sorted, 3e38 after the last: the roots
// of (f·d)² = cos²·|d|², d = o + x·ω, on the cone's forward nappe (f·d > 0). None without a
// falloff (cos_inner = −1, cos_outer = −2).
fn cone_cuts(u: VolumetricUniforms, ray: Ray, lo: f32, hi: f32) -> array<f32, 4> {
    var cuts = array<f32, 4>(3.0e38, 3.0e38, 3.0e38, 3.0e38);
    let o = u.eye - u.light;
    let af = dot(o, u.spot_forward);
    let bf = dot(ray.dir, u.spot_forward);
    let od = dot(o, ray.dir);
    let oo = dot(o, o);
    var n = 0u;
    for (var k = 0u; k < 2u; k++) {
        let c = select(u.cos_outer, u.cos_inner, k == 0u);
        if c <= 0.0 {
            continue;
        }
        // a·x² + 2·b·x + e = 0.
        let c2 = c * c;
        let a = bf * bf - c2;
        let b = af * bf - c2 * od;
        let e = af * af - c2 * oo;
        var roots = array<f32, 2>(3.0e38, 3.0e38);
        let disc = b * b - a * e;
        if abs(a) < 1e-12 {
            if abs(b) > 0.0 {
                roots[0] = -0.5 * e / b;
            }
        } else if disc >= 0.0 {
            let q = -(b + select(-1.0, 1.0, b >= 0.0) * sqrt(disc));
            roots[0] = q / a;
            roots[1] = select(3.0e38, e / q, q != 0.0);
        }
        for (var r = 0u; r < 2u; r++) {
            let x = roots[r];
            if x > lo && x < hi && af + x * bf > 0.0 {
                // Insert, keeping the cuts sorted.
                var j = n;
                while j > 0u && cuts[j - 1u] > x {
                    cuts[j] = cuts[j - 1u];
                    j -= 1u;
                }
                cuts[j] = x;
                n += 1u;
            }
        }
    }
    return cuts;
}

// Where the emission creases along the ray inside [lo, hi]: the texel-centre lines of both
// axes (`line_walk`) and the cones (`cone_cuts`), taken in order by `spot_cuts_next` and
// passed by `spot_cuts_pass`. Between two cuts the bilinear texture and the smoothstep are
// smooth, so a march that ends its pieces on them integrates the emission as a smooth function.
struct SpotCuts {
    walk_u: LineWalk,
    walk_v: LineWalk,
    next_u: f32,
    next_v: f32,
    cones: array<f32, 4>,
    cone: u32,
}

fn spot_cuts(u: VolumetricUniforms, light_texture: texture_2d<f32>, ray: Ray, lo: f32, hi: f32) -> SpotCuts {
    let o = u.eye - u.light;
    let size = textureDimensions(light_texture);
    let af = dot(o, u.spot_forward);
    let bf = dot(ray.dir, u.spot_forward);
    let ar = dot(o, u.spot_right);
    let br = dot(ray.dir, u.spot_right);
    let au = -dot(o, u.spot_up);
    let bu = -dot(ray.dir, u.spot_up);
    let scale = 2.0 * u.tan_half_fov;
    let f_lo = max(af + lo * bf, 1e-30);
    let f_hi = max(af + hi * bf, 1e-30);
    let u_lo = 0.5 + (ar + lo * br) / (scale * f_lo);
    let u_hi = 0.5 + (ar + hi * br) / (scale * f_hi);
    let v_lo = 0.5 + (au + lo * bu) / (scale * f_lo);
    let v_hi = 0.5 + (au + hi * bu) / (scale * f_hi);
    let t = u.tan_half_fov;
    let walk_u = line_walk(u_lo, select(-1, 1, u_hi >= u_lo), size.x, ar, br, af, bf, t);
    let walk_v = line_walk(v_lo, select(-1, 1, v_hi >= v_lo), size.y, au, bu, af, bf, t);
    return SpotCuts(walk_u, walk_v, walk_crossing(walk_u, lo), walk_crossing(walk_v, lo), cone_cuts(u, ray, lo, hi), 0u);
}

// The next cut (3e38: none left).
fn spot_cuts_next(c: SpotCuts) -> f32 {
    let cone = select(3.0e38, c.cones[min(c.cone, 3u)], c.cone < 4u);
    return min(cone, min(c.next_u, c.next_v));
}

// Moves every cut at or before x on.
fn spot_cuts_pass(c: ptr<function, SpotCuts>, x: f32) {
    if (*c).next_u <= x {
        (*c).walk_u.next += (*c).walk_u.dir;
        (*c).next_u = walk_crossing((*c).walk_u, x);
    }
    if (*c).next_v <= x {
        (*c).walk_v.next += (*c).walk_v.dir;
        (*c).next_v = walk_crossing((*c).walk_v, x);
    }
    if (*c).cone < 4u && (*c).cones[(*c).cone] <= x {
        (*c).cone += 1u;
    }
}

// At most how many cuts a ray has (W + H lines, 4 cone crossings) and a margin: a loop that
// ends each piece on a step or a cut and passes one of them per piece stops within
// steps + this.
fn spot_cuts_count(light_texture: texture_2d<f32>) -> u32 {
    let size = textureDimensions(light_texture);
    return size.x + size.y + 6u;
}

// The emission-weighted airlight over [a, b] of the ray: `steps` equal steps, each also ended
// at the `cuts` inside it, each piece its F′ difference (F′ times `scale`) times the emission at
// its middle. On entry `prev` holds F′(a) and `cuts` have been passed up to a; on return
// `prev` holds F′(b) and the cuts are passed up to b, so consecutive stretches of one ray
// share both (the light volume's table, node by node).
fn spot_lit_pieces(
    u: VolumetricUniforms,
    light_texture: texture_2d<f32>,
    f_prime: texture_2d<f32>,
    ray: Ray,
    a: f32,
    b: f32,
    steps: u32,
    scale: f32,
    cuts: ptr<function, SpotCuts>,
    prev: ptr<function, f32>,
) -> vec3<f32> {
    let dt = (b - a) / f32(steps);
    var x0 = a;
    var sum = vec3<f32>(0.0);
    var k = 1u;
    // Each piece ends on a step boundary or a cut, and each moves one of them on.
    let pieces = steps + spot_cuts_count(light_texture);
    for (var n = 0u; n < pieces && k <= steps; n++) {
        let grid = select(a + f32(k) * dt, b, k == steps);
        let x1 = min(grid, spot_cuts_next(*cuts));
        if x1 > x0 {
            let next = f_prime_along(f_prime, u.light_distance, ray, x1, scale);
            let p = u.eye + (0.5 * (x0 + x1)) * ray.dir;
            sum += spot_emission(u, light_texture, p) * (next - *prev);
            *prev = next;
            x0 = x1;
        }
        if x1 >= grid {
            k += 1u;
        }
        spot_cuts_pass(cuts, x1);
    }
    return sum;
}
