// Stage 4′ (Method::LightVolume): exact single scattering with no march, after Billeter,
// Sintorn & Assarsson, "Real-time volumetric shadows using polygonal light volumes" (HPG 2010).
//
// The lit air is the star-shaped region around the light bounded by the shadow map: along each
// direction v from the light, lit up to the distance d(v) of the nearest occluder (to `radius`,
// beyond everything the view reaches, where nothing is in the way). Its boundary is a closed
// mesh: per shadow-map face a grid of (N + 2)² vertices, one at each texel centre (that
// texel's distance) and a ring on the face's edges (the adjacent texel's), each displaced
// along its direction to d(v); for a spotlight one face plus the frustum's four sides, fanned
// to the apex. A vertex next to a silhouette (a step in distance between neighbouring texels)
// is moved toward it, onto the midpoint contour between the two surfaces' texel centres, so
// that the wall across the silhouette is radial and the shadow's boundary lies where PCF puts
// its middle (`moved_vertex`).
//   build_light_volume   (compute) writes the displaced vertices into a vertex buffer;
//   vs/fs_light_volume   rasterise that mesh, no culling, no depth test, additively into an
//                        R32Float target: each fragment adds ±F′(γ, min(t, t_surface)), − where
//                        the ray enters the lit region (front face), + where it leaves it;
//   resolve_light_volume (compute) turns the sum into the scattering texture, as march.wgsl's
//                        `store` does (times I / sin γ; a = t_end).
// Along a ray the lit stretches [a_k, b_k] give Σ F′(b_k) − F′(a_k): the exact airlight of the
// lit part of [0, t_surface]. A spotlight whose intensity varies inside its frustum (a texture,
// a cone falloff) replaces F′ by the ray's cumulative emission-weighted airlight C(t), which
// `cookie_prefix` tabulates per coarse texel (`cookie_at`); the sums are then rgb. F′(0) = 0, so an eye inside the lit region needs no first entry;
// crossings behind the surface clamp to t_surface and cancel in pairs (the same f32, so to the
// bit). Watertight: a vertex's distance is a function of its direction alone (its texel is
// found again on the direction's own cube face, the same way from every face that shares it),
// and the seam directions are exact (±1 and (2k − 1 − N)/N, negated exactly), so the faces
// share their seam vertices bit for bit.
// CPU twin: `cpu::light_volume` (src/volumetric/cpu/light_volume.rs).

//!include "common/constants.wgsl"
//!include "volumetric/common.wgsl"
//!include "airlight.wgsl"
//!include "volumetric/light_volume_params.wgsl"
//!include "volumetric/ray.wgsl"
//!include "volumetric/spot.wgsl"

// LIGHT_VOLUME_STEP in src/volumetric/geometry.rs.
const LIGHT_VOLUME_STEP: f32 = 0.05;

@group(0) @binding(0) var<uniform> u: VolumetricUniforms;
@group(0) @binding(1) var scene_depth: texture_depth_2d;
@group(0) @binding(2) var f_prime: texture_2d<f32>;
@group(0) @binding(3) var<uniform> params: LightVolumeParams;
@group(0) @binding(4) var out_scatter: texture_storage_2d<rgba32float, write>;
@group(0) @binding(5) var accum: texture_2d<f32>;
@group(0) @binding(6) var<storage, read_write> vertices: array<vec4<f32>>;
// A textured spotlight's (or one with a cone falloff): its texture (the 1×1 white texture
// without one), the prefix sums `cookie_prefix` writes and the fragments read.
@group(0) @binding(7) var light_texture: texture_2d<f32>;
@group(0) @binding(8) var cookie_out: texture_storage_3d<rgba32float, write>;
@group(0) @binding(9) var cookie: texture_3d<f32>;

@group(1) @binding(1) var shadow_map: texture_2d_array<f32>;

// ---- the mesh -------------------------------------------------------------------------------

// The right, up and forward axes of cube face k, as its look-to view matrix has them (s = f × up,
// u = s × f, with the face directions and up vectors of CUBE_FACES in geometry.rs): axis
// vectors, exact. A switch, not a constant array: an array indexed per invocation costs a
// local copy on lavapipe, and the face is uniform across a workgroup.
struct Axes {
    right: vec3<f32>,
    up: vec3<f32>,
    forward: vec3<f32>,
}

fn face_axes(k: u32) -> Axes {
    switch k {
        case 0u: {
            return Axes(vec3<f32>(0.0, 0.0, -1.0), vec3<f32>(0.0, -1.0, 0.0), vec3<f32>(1.0, 0.0, 0.0));
        }
        case 1u: {
            return Axes(vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, -1.0, 0.0), vec3<f32>(-1.0, 0.0, 0.0));
        }
        case 2u: {
            return Axes(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, 1.0), vec3<f32>(0.0, 1.0, 0.0));
        }
        case 3u: {
            return Axes(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, 0.0, -1.0), vec3<f32>(0.0, -1.0, 0.0));
        }
        case 4u: {
            return Axes(vec3<f32>(1.0, 0.0, 0.0), vec3<f32>(0.0, -1.0, 0.0), vec3<f32>(0.0, 0.0, 1.0));
        }
        default: {
            return Axes(vec3<f32>(-1.0, 0.0, 0.0), vec3<f32>(0.0, -1.0, 0.0), vec3<f32>(0.0, 0.0, -1.0));
        }
    }
}

// Which cube face sees the direction v from the light (march.wgsl's cube_face, same ties).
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

// The distance of texel (x, y) of layer `layer`, or `far_radius` where nothing is within
// `radius`.
fn texel_at(x: i32, y: i32, layer: u32) -> f32 {
    let d = textureLoad(shadow_map, vec2<i32>(x, y), i32(layer), 0).r;
    return select(d, params.far_radius, d >= params.radius);
}

// The distance of the texel of face `layer` that holds face coordinates (x, y) ∈ [−1, 1]²
// (x right, y up; the edges clamp to the edge texels), or `far_radius` where nothing is within
// `radius`.
fn texel_distance(x: f32, y: f32, layer: u32) -> f32 {
    let n = f32(params.grid);
    let last = vec2<i32>(i32(params.grid) - 1);
    let texel = clamp(vec2<i32>(floor(vec2<f32>(x + 1.0, 1.0 - y) * 0.5 * n)), vec2<i32>(0), last);
    return texel_at(texel.x, texel.y, layer);
}

// The grid coordinate of vertex k ∈ [0, N + 1]: −1, the texel centres (2k − 1 − N)/N, +1;
// exact negation between k and N + 1 − k.
fn grid_coord(k: u32) -> f32 {
    if k == 0u {
        return -1.0;
    }
    if k == params.grid + 1u {
        return 1.0;
    }
    return f32(2 * i32(k) - 1 - i32(params.grid)) / f32(params.grid);
}

// Whether two neighbouring texels' distances belong to different surfaces (a silhouette seen
// from the light): more than LIGHT_VOLUME_STEP apart, relative to the nearer.
fn is_step(d0: f32, d1: f32) -> bool {
    return abs(d0 - d1) > LIGHT_VOLUME_STEP * min(d0, d1);
}

// The length of the unnormalised direction at face coordinates (a, b): 1/z = |v|/d is affine
// in (a, b) over a plane.
fn direction_length(a: f32, b: f32) -> f32 {
    if params.faces == 1u {
        let t = u.tan_half_fov;
        return sqrt(1.0 + t * t * (a * a + b * b));
    }
    return sqrt(1.0 + a * a + b * b);
}

// Texel (x, y)'s move toward the neighbours (of its four) that are steps, in texels (x to
// the right, y down): half the mean of the unit vectors toward them, so that the vertices
// either side of a silhouette meet on the midpoint contour between the two surfaces' texel
// centres, and the wall between them lies on the radial surface through it. One step: onto
// the shared texel edge; two at a right angle (a corner of a diagonal silhouette): a quarter
// texel along each axis, on the straight line through the two edge midpoints, where the texel
// corner would make a staircase; steps on both sides of an axis cancel on it. A wall between
// two texel centres would lean across the texel instead, from the occluder's texel at its own
// distance to the neighbour's, and light up to a texel of the shadow next to the occluder,
// where the air is brightest.
fn step_toward(x: i32, y: i32, layer: u32) -> vec2<f32> {
    let n = i32(params.grid);
    let around = vec4<f32>(
        texel_at(max(x - 1, 0), y, layer),
        texel_at(min(x + 1, n - 1), y, layer),
        texel_at(x, max(y - 1, 0), layer),
        texel_at(x, min(y + 1, n - 1), layer),
    );
    let has = vec4<bool>(x > 0, x + 1 < n, y > 0, y + 1 < n);
    return toward_steps(texel_at(x, y, layer), around, has);
}

// `step_toward` from a texel's distance d0, its four neighbours' (−x, +x, −y, +y) and which of
// them exist.
fn toward_steps(d0: f32, around: vec4<f32>, has: vec4<bool>) -> vec2<f32> {
    let step = vec4<bool>(
        has.x && is_step(d0, around.x),
        has.y && is_step(d0, around.y),
        has.z && is_step(d0, around.z),
        has.w && is_step(d0, around.w),
    );
    let count = dot(select(vec4<f32>(0.0), vec4<f32>(1.0), step), vec4<f32>(1.0));
    let toward = vec2<f32>(
        select(0.0, 1.0, step.y) - select(0.0, 1.0, step.x),
        select(0.0, 1.0, step.w) - select(0.0, 1.0, step.z),
    );
    return 0.5 * toward / max(count, 1.0);
}

// The midpoint contour's staircase smoothed: the mean of the contour points (`step_toward`) of
// texel (x, y) and of those of its eight neighbours that lie on its own side of the steps and
// move too, relative to (x, y), in texels. A straight silhouette at any slope comes out nearer
// straight (three texels of staircase averaged), one along an axis or a diagonal stays where it
// was, and the two sides of a silhouette average points of the same contour, so their walls
// stay radial. Only a texel next to a step reads the 5×5 block around it. `d0` and `m0`: the
// texel's distance and its own `step_toward`.
fn smoothed_toward(x: i32, y: i32, layer: u32, d0: f32, m0: vec2<f32>) -> vec2<f32> {
    if m0.x == 0.0 && m0.y == 0.0 {
        return m0;
    }
    let n = i32(params.grid);
    var sum = m0;
    var count = 1.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let qx = x + dx;
            let qy = y + dy;
            if (dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= n || qy >= n {
                continue;
            }
            if is_step(d0, texel_at(qx, qy, layer)) {
                continue;
            }
            let mq = step_toward(qx, qy, layer);
            if mq.x != 0.0 || mq.y != 0.0 {
                sum += vec2<f32>(f32(dx), f32(dy)) + mq;
                count += 1.0;
            }
        }
    }
    return sum / count;
}

// An interior vertex (texel (x, y) of `layer`, at face coordinates (a, b)) moved onto the
// silhouette's smoothed contour (`smoothed_toward`). Its distance continues its own surface
// (1/z extrapolated from the opposite neighbour along each axis it moves on, which is no step;
// exact for a plane); a far texel stays at `far_radius`. Returns (a′, b′, d′).
fn moved_vertex(x: i32, y: i32, layer: u32, a: f32, b: f32) -> vec3<f32> {
    let n = i32(params.grid);
    let d0 = texel_at(x, y, layer);
    let lo_x = texel_at(max(x - 1, 0), y, layer);
    let hi_x = texel_at(min(x + 1, n - 1), y, layer);
    let lo_y = texel_at(x, max(y - 1, 0), layer);
    let hi_y = texel_at(x, min(y + 1, n - 1), layer);
    let has = vec4<bool>(x > 0, x + 1 < n, y > 0, y + 1 < n);
    // In texels, x with a, y against b (rows go down).
    let m0 = toward_steps(d0, vec4<f32>(lo_x, hi_x, lo_y, hi_y), has);
    let m = smoothed_toward(x, y, layer, d0, m0);
    let texel = 2.0 / f32(params.grid);
    let a1 = a + m.x * texel;
    let b1 = b - m.y * texel;
    if d0 >= params.radius || (m.x == 0.0 && m.y == 0.0) {
        return vec3<f32>(a1, b1, d0);
    }
    // The opposite neighbour along each axis the vertex moves on, where it exists.
    let opp_x = select(hi_x, lo_x, m.x > 0.0);
    let opp_y = select(hi_y, lo_y, m.y > 0.0);
    let weight_x = select(0.0, abs(m.x), select(has.y, has.x, m.x > 0.0));
    let weight_y = select(0.0, abs(m.y), select(has.w, has.z, m.y > 0.0));
    let w0 = direction_length(a, b) / d0;
    let wx = direction_length(a - sign(m.x) * texel, b) / opp_x;
    let wy = direction_length(a, b + sign(m.y) * texel) / opp_y;
    let w1 = w0 + weight_x * (w0 - wx) + weight_y * (w0 - wy);
    let d1 = direction_length(a1, b1) / w1;
    // A surface that turns away within half a texel: keep the texel's own distance.
    let ok = w1 > 0.0 && d1 < params.radius && d1 > 0.5 * d0 && d1 < 2.0 * d0;
    return vec3<f32>(a1, b1, select(d0, d1, ok));
}

// Vertex (i, j) of face `face` (i right, j down): its direction displaced to d(v) (xyz), and
// d(v) (w, which the tile pass reads). An interior vertex next to a silhouette is moved toward
// it (`moved_vertex`).
fn light_volume_vertex(face: u32, i: u32, j: u32) -> vec4<f32> {
    let interior = i > 0u && j > 0u && i <= params.grid && j <= params.grid;
    if params.faces == 1u {
        let t = u.tan_half_fov;
        var a = grid_coord(i);
        var b = -grid_coord(j);
        var d: f32;
        if interior {
            let m = moved_vertex(i32(i) - 1, i32(j) - 1, 0u, a, b);
            a = m.x;
            b = m.y;
            d = m.z;
        } else {
            d = texel_distance(a, b, 0u);
        }
        let v = u.spot_forward + t * (a * u.spot_right + b * u.spot_up);
        return vec4<f32>(u.light + normalize(v) * d, d);
    }
    let axes = face_axes(face);
    if interior {
        // Inside the face: v's own face is this one, and dot(v, right) = a, dot(v, up) = b
        // exactly (axis vectors), so its texel is (i − 1, j − 1) of this face.
        let m = moved_vertex(i32(i) - 1, i32(j) - 1, face, grid_coord(i), -grid_coord(j));
        let v = axes.forward + m.x * axes.right + m.y * axes.up;
        return vec4<f32>(u.light + normalize(v) * m.z, m.z);
    }
    // On the face's edge: the texel found again on v's own face, the same from every face that
    // shares v.
    let v = axes.forward + grid_coord(i) * axes.right - grid_coord(j) * axes.up;
    let home = cube_face(v);
    let h = face_axes(home);
    let d = texel_distance(dot(v, h.right), dot(v, h.up), home);
    return vec4<f32>(u.light + normalize(v) * d, d);
}

@compute @workgroup_size(8, 8)
fn build_light_volume(@builtin(global_invocation_id) id: vec3<u32>) {
    let side = params.grid + 2u;
    if id.x >= side || id.y >= side || id.z >= params.faces {
        return;
    }
    let index = (id.z * side + id.y) * side + id.x;
    vertices[index] = light_volume_vertex(id.z, id.x, id.y);
    if params.faces == 1u && index == 0u {
        // The apex, where the frustum's sides meet.
        vertices[side * side] = vec4<f32>(u.light, 0.0);
    }
}

// ---- the signed sums ------------------------------------------------------------------------

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    // 1 at a spotlight's apex and the vertices on its frustum's edge (the grid's outer ring),
    // −10⁷ elsewhere: above ½ over the frustum's four side walls only (with 0 elsewhere, the
    // cap's triangles along the ring would come within 10⁻⁴ of 1 in a band next to it).
    @location(1) wall: f32,
}

@vertex
fn vs_light_volume(@builtin(vertex_index) index: u32, @location(0) position: vec4<f32>) -> VsOut {
    var out: VsOut;
    out.clip = params.view_proj * vec4<f32>(position.xyz, 1.0);
    out.world = position.xyz;
    let side = params.grid + 2u;
    let i = index % side;
    let j = index / side;
    let ring = index == side * side || i == 0u || j == 0u || i == side - 1u || j == side - 1u;
    out.wall = select(-1.0e7, 1.0, params.faces == 1u && ring);
    return out;
}

// Where the eye ray crosses the light volume at this fragment, clamped to its surface. On a
// spotlight's side wall it is the ray's entry into (front face) or exit from (back face) the
// frustum, computed from the frustum's planes (`spot_interval`): the interpolated position of a
// wall triangle, which reaches from the apex to the far radius, is off along the ray near the
// apex, where the airlight is densest, and left a pixel noise of ±0.1% in the shaft. A
// fragment whose own crossing is more than 1% from the plane's keeps its own: without that
// guard two cases of the stability sweep (a spotlight in a thick medium, and one with a 2×2
// texture) went 6% and 11% off, from wall fragments whose plane crossing was not theirs (the
// cause is not found).
fn crossing(in: VsOut, front: bool, ray: Ray) -> f32 {
    let t = length(in.world - u.eye);
    if in.wall > 0.5 {
        let reach = spot_interval(u, ray);
        let plane = select(reach.y, reach.x, front);
        if abs(plane - t) <= 0.01 * t {
            return min(plane, ray.t_end);
        }
    }
    return min(t, ray.t_end);
}

// Front faces look away from the light (the mesh is wound outwards): the ray enters the lit
// region there, and leaves it at a back face.
@fragment
fn fs_light_volume(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) f32 {
    let ray = texel_ray(u, scene_depth, f_prime, vec2<u32>(in.clip.xy));
    let t = crossing(in, front, ray);
    let f = f_prime_along(f_prime, u.light_distance, ray, t, F_PRIME_FRAGMENT_SCALE);
    return select(f, -f, front);
}

@compute @workgroup_size(8, 8)
fn resolve_light_volume(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.scattering_size.x || id.y >= u.scattering_size.y {
        return;
    }
    let ray = texel_ray(u, scene_depth, f_prime, id.xy);
    let scaled = max(textureLoad(accum, id.xy, 0).r, 0.0) / F_PRIME_FRAGMENT_SCALE;
    let radiance = u.intensity * (scaled * ray.inv_sin);
    textureStore(out_scatter, id.xy, vec4<f32>(radiance, ray.t_end));
}

// ---- a textured spotlight: the cumulative emission-weighted airlight ------------------------

// LIGHT_VOLUME_COOKIE_NODES in src/volumetric/geometry.rs: the nodes of each ray's table.
const COOKIE_NODES: u32 = 32u;

// Per coarse texel, its ray's part inside the frustum [lo, hi] cut into COOKIE_NODES equal
// nodes x_k = lo + k·(hi − lo)/COOKIE_NODES; layer k holds (C(x_k), F′(x_k)), C(x) the airlight
// from lo to x weighted by the emission (texture × cone falloff), both times
// F_PRIME_FRAGMENT_SCALE. The integral is cut at every node, at ⌈lit_steps / COOKIE_NODES⌉
// equal steps per node and where the integrand creases (`spot_cuts` in spot.wgsl: every
// texel-centre line of the texture the ray crosses, and the cone falloff's cones), and each piece is its exact
// airlight (an F′ difference) times the emission at its middle. A ray that misses the frustum
// holds zeros.
@compute @workgroup_size(8, 8)
fn cookie_prefix(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.scattering_size.x || id.y >= u.scattering_size.y {
        return;
    }
    let ray = texel_ray(u, scene_depth, f_prime, id.xy);
    let reach = spot_interval(u, ray);
    if reach.y <= reach.x {
        for (var k = 0u; k <= COOKIE_NODES; k++) {
            textureStore(cookie_out, vec3<u32>(id.xy, k), vec4<f32>(0.0));
        }
        return;
    }
    let sub = max((u.lit_steps + COOKIE_NODES - 1u) / COOKIE_NODES, 1u);
    let node = (reach.y - reach.x) / f32(COOKIE_NODES);
    // Where the integrand creases: the texture's texel-centre lines and the falloff's cones.
    var cuts = spot_cuts(u, light_texture, ray, reach.x, reach.y);
    var prev = f_prime_along(f_prime, u.light_distance, ray, reach.x, F_PRIME_FRAGMENT_SCALE);
    var sum = vec3<f32>(0.0);
    textureStore(cookie_out, vec3<u32>(id.xy, 0u), vec4<f32>(sum, prev));
    for (var k = 0u; k < COOKIE_NODES; k++) {
        let x0 = reach.x + f32(k) * node;
        let x1 = select(reach.x + f32(k + 1u) * node, reach.y, k + 1u == COOKIE_NODES);
        sum += spot_lit_pieces(u, light_texture, f_prime, ray, x0, x1, sub, F_PRIME_FRAGMENT_SCALE, &cuts, &prev);
        textureStore(cookie_out, vec3<u32>(id.xy, k + 1u), vec4<f32>(sum, prev));
    }
}

// C(t) along the ray of coarse texel `coarse` from its table: 0 before the frustum, C(hi)
// after it, and inside node k the node's mean emission times the airlight from x_k to t,
// C(x_k) + (C(x_{k+1}) − C(x_k))·(F′(t) − F′(x_k))/(F′(x_{k+1}) − F′(x_k)) (t's fraction of the
// node where the node holds no airlight). Times F_PRIME_FRAGMENT_SCALE.
fn cookie_at(ray: Ray, coarse: vec2<u32>, t: f32) -> vec3<f32> {
    let reach = spot_interval(u, ray);
    if reach.y <= reach.x || t <= reach.x {
        return vec3<f32>(0.0);
    }
    let x = min(t, reach.y);
    let s = (x - reach.x) / (reach.y - reach.x) * f32(COOKIE_NODES);
    let k = min(u32(max(s, 0.0)), COOKIE_NODES - 1u);
    let n0 = textureLoad(cookie, vec3<u32>(coarse, k), 0);
    let n1 = textureLoad(cookie, vec3<u32>(coarse, k + 1u), 0);
    let f = f_prime_along(f_prime, u.light_distance, ray, x, F_PRIME_FRAGMENT_SCALE);
    let den = n1.a - n0.a;
    let w = select(s - f32(k), (f - n0.a) / den, den > 0.0);
    return n0.rgb + clamp(w, 0.0, 1.0) * (n1.rgb - n0.rgb);
}

// `fs_light_volume` for a textured spotlight: ±C(min(t, t_surface)) into an Rgba32Float target.
@fragment
fn fs_light_volume_cookie(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let coarse = vec2<u32>(in.clip.xy);
    let ray = texel_ray(u, scene_depth, f_prime, coarse);
    let t = crossing(in, front, ray);
    let c = cookie_at(ray, coarse, t);
    return vec4<f32>(select(c, -c, front), 0.0);
}

// `resolve_light_volume` for the rgb sums.
@compute @workgroup_size(8, 8)
fn resolve_light_volume_cookie(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= u.scattering_size.x || id.y >= u.scattering_size.y {
        return;
    }
    let ray = texel_ray(u, scene_depth, f_prime, id.xy);
    let scaled = max(textureLoad(accum, id.xy, 0).rgb, vec3<f32>(0.0)) / F_PRIME_FRAGMENT_SCALE;
    let radiance = u.intensity * (scaled * ray.inv_sin);
    textureStore(out_scatter, id.xy, vec4<f32>(radiance, ray.t_end));
}
