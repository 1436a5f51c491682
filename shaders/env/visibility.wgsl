// Stage 3: SH visibility (CPU twins: env::cpu::vertex_visibility, and atlas_source /
// texel_visibility for the texel entry). For each vertex of one
// receiving instance (`visibility`), or each texel of its UV atlas (`visibility_texel`, from
// the world positions and normals env/atlas.wgsl rasterised into the atlas):
// v = P(1) − Σ_k w_k·(1 − V_k)·y(ω_k) over the directions above the point's horizon, V_k the
// 2×2 PCF test of map k, then the ringing window per band. With the coefficients it stores the
// point's diffuse irradiance clamp(Σ v_i·T_i(n), 0, E_unshadowed(n)) from the lighting table
// and V_SH(ω̄) = clamp(Σ v_i·y_i(ω̄), 0, 1) at the sun's mean direction (CPU twin:
// env::cpu::stored_irradiance), so that shading costs the same at every band count; or, with
// params.radiance_weighted (EnvMethod::SunAndSky), the radiance-weighted irradiance
// clamp(E_unshadowed(n) − Σ_{k ∉ sun} (1 − V_k)·L_k·max(0, n·ω_k)/(N·p_k), 0, E_unshadowed(n))
// and 1 in place of V_SH(ω̄) (the sun's directions are shadowed per pixel by the shade stage;
// CPU twin: env::cpu::radiance_weighted_irradiance). When
// only some casters changed since the coefficients were made (params.changed_count > 0), a
// point none of their spheres can shadow keeps what it holds (CPU twin: env::cpu::point_reached).

//!include "env/common.wgsl"

@group(0) @binding(0) var<uniform> params: VisParams;
@group(0) @binding(1) var<storage, read> models: array<Model>;
// Every direction (the first direction_count used), as one uniform block: per point the loops
// over the directions read each map's transform, and uniform loads cost far less than storage
// loads on some devices (llvmpipe).
@group(0) @binding(2) var<uniform> dirs: array<Direction, 256>;
@group(0) @binding(3) var shadow_maps: texture_depth_2d_array;
@group(0) @binding(4) var shadow_sampler: sampler_comparison;
@group(0) @binding(5) var<storage, read_write> coeffs: array<f32>;
@group(0) @binding(6) var<storage, read> table: array<vec4<f32>>;
// Per vertex or texel, at out_offset / L² + index: Σ v_i·T_i(n) (xyz) and V_SH(ω̄) (w).
@group(0) @binding(7) var<storage, read_write> irradiance: array<vec4<f32>>;
// Interleaved vertices: position (3), normal (3), uv (2).
@group(1) @binding(0) var<storage, read> vertices: array<f32>;
// The atlas: world position (w = 1 where a triangle covers the texel) and world normal.
@group(2) @binding(0) var atlas_position: texture_2d<f32>;
@group(2) @binding(1) var atlas_normal: texture_2d<f32>;

// Whether direction k belongs to the sun (params.sun_members).
fn in_sun(k: u32) -> bool {
    return ((params.sun_members[k / 128u][(k / 32u) % 4u] >> (k % 32u)) & 1u) == 1u;
}

// The windowed visibility coefficients of world point p with unit normal n; `occluded` gets
// the light the point's shadow tests take away from the directions outside the sun,
// Σ_{k ∉ sun} (1 − V_k)·L_k·max(0, n·ω_k)/(N·p_k).
fn visibility_at(p: vec3<f32>, n: vec3<f32>, occluded: ptr<function, vec3<f32>>) -> array<f32, 36> {
    var v: array<f32, 36>;
    let count = BANDS * BANDS;
    for (var k = 0u; k < params.direction_count; k++) {
        // A sun direction adds nothing when no coefficients are projected (the sun is shadowed
        // per pixel): its test is left out.
        let sun = in_sun(k);
        if params.project_sh == 0u && sun {
            continue;
        }
        let d = dirs[k];
        let w = d.dir;
        if dot(n, w) <= 0.0 {
            continue;
        }
        let t = shadow_coords(d.view_proj, biased_point(p, n, w, d.texel));
        if !in_map(t) {
            continue;
        }
        let lit = textureSampleCompareLevel(shadow_maps, shadow_sampler, t.xy, k, t.z);
        let occlusion = 1.0 - lit;
        if occlusion > 0.0 {
            if params.project_sh == 1u {
                let y = sh_basis(w);
                for (var i = 0u; i < count; i++) {
                    v[i] -= d.weight * occlusion * y[i];
                }
            }
            if !sun {
                *occluded += d.radiance * (occlusion * dot(n, w));
            }
        }
    }
    v[0] += 2.0 * sqrt(ENV_PI);
    for (var l = 0u; l < BANDS; l++) {
        let f = params.window[l / 4u][l % 4u];
        for (var i = l * l; i < (l + 1u) * (l + 1u); i++) {
            v[i] *= f;
        }
    }
    return v;
}

// A changed caster's texels reach a point's shadow test in map k if its sphere comes within
// this many texels of the ray from the biased point towards ω_k (the normal and light offsets,
// the 2×2 PCF footprint and the rasterised edge).
const REACH_TEXELS: f32 = 4.0;

// Whether one of the changed casters (params.changed) can change a shadow test of the point
// p with normal n: true as well when every point is computed.
fn reached(p: vec3<f32>, n: vec3<f32>) -> bool {
    if params.changed_count == 0u {
        return true;
    }
    for (var k = 0u; k < params.direction_count; k++) {
        let d = dirs[k];
        let w = d.dir;
        if dot(n, w) <= 0.0 {
            continue;
        }
        let q = biased_point(p, n, w, d.texel);
        for (var j = 0u; j < params.changed_count; j++) {
            let s = params.changed[j];
            let t = max(dot(s.xyz - q, w), 0.0);
            if length(q + t * w - s.xyz) <= s.w + REACH_TEXELS * d.texel {
                return true;
            }
        }
    }
    return false;
}

fn store(index: u32, v_in: array<f32, 36>, n: vec3<f32>, occluded: vec3<f32>) {
    var v = v_in;
    let count = BANDS * BANDS;
    let out = params.out_offset + index * count;
    for (var i = 0u; i < count; i++) {
        coeffs[out + i] = v[i];
    }
    let c = table_cells(n, params.table_size);
    // The radiance-weighted store needs only T_0 (the unshadowed irradiance); the paper's
    // reads every coefficient of the table.
    var terms = count;
    if params.radiance_weighted == 1u {
        terms = 1u;
    }
    var e = vec3<f32>(0.0);
    var t0 = vec3<f32>(0.0);
    for (var i = 0u; i < terms; i++) {
        let t = table[c.index.x * count + i].xyz * c.weight.x
            + table[c.index.y * count + i].xyz * c.weight.y
            + table[c.index.z * count + i].xyz * c.weight.z
            + table[c.index.w * count + i].xyz * c.weight.w;
        if i == 0u {
            t0 = t;
        }
        e += t * v[i];
    }
    let unshadowed = max(t0 * (2.0 * sqrt(ENV_PI)), vec3<f32>(0.0));
    var stored = vec4<f32>(0.0);
    if params.radiance_weighted == 1u {
        stored = vec4<f32>(clamp(unshadowed - occluded, vec3<f32>(0.0), unshadowed), 1.0);
    } else {
        let v_sun = clamp(sh_dot(&v, params.sun_mean), 0.0, 1.0);
        stored = vec4<f32>(clamp(e, vec3<f32>(0.0), unshadowed), v_sun);
    }
    irradiance[params.out_offset / count + index] = stored;
}

@compute @workgroup_size(64)
fn visibility(@builtin(global_invocation_id) id: vec3<u32>) {
    let vi = id.x;
    if vi >= params.vertex_count {
        return;
    }
    let m = models[params.instance];
    let b = vi * 8u;
    let p = (m.model * vec4<f32>(vertices[b], vertices[b + 1u], vertices[b + 2u], 1.0)).xyz;
    let n = normalize(m.normal * vec3<f32>(vertices[b + 3u], vertices[b + 4u], vertices[b + 5u]));
    if !reached(p, n) {
        return;
    }
    var occluded = vec3<f32>(0.0);
    let v = visibility_at(p, n, &occluded);
    store(vi, v, n, occluded);
}

// One atlas texel. Texels no triangle covers take the nearest covered texel within 2 (so that
// bilinear lookups at chart edges do not mix in empty texels); texels with none stay
// unoccluded.
@compute @workgroup_size(64)
fn visibility_texel(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = params.atlas_size;
    if id.x >= size * size {
        return;
    }
    let x = i32(id.x % size);
    let y = i32(id.x / size);
    var best = vec2<i32>(-1, -1);
    var best_d = 1000;
    for (var dy = -2; dy <= 2; dy++) {
        for (var dx = -2; dx <= 2; dx++) {
            let q = vec2<i32>(x + dx, y + dy);
            if q.x < 0 || q.y < 0 || q.x >= i32(size) || q.y >= i32(size) {
                continue;
            }
            let d = dx * dx + dy * dy;
            if d < best_d && textureLoad(atlas_position, q, 0).w > 0.0 {
                best = q;
                best_d = d;
            }
        }
    }
    if best.x < 0 {
        var free: array<f32, 36>;
        free[0] = 2.0 * sqrt(ENV_PI);
        store(id.x, free, vec3<f32>(0.0, 1.0, 0.0), vec3<f32>(0.0));
        return;
    }
    let p = textureLoad(atlas_position, best, 0).xyz;
    let n = normalize(textureLoad(atlas_normal, best, 0).xyz);
    if !reached(p, n) {
        return;
    }
    var occluded = vec3<f32>(0.0);
    let v = visibility_at(p, n, &occluded);
    store(id.x, v, n, occluded);
}
