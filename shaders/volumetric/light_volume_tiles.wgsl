// Stage 4′, between the light volume's build and its raster (Method::LightVolume): which tiles
// of the light-volume mesh are drawn, and how, so that the raster meets only the triangles that
// matter. Each face grid of (N + 1)² quads is cut into tiles (`tile_start`: a one-quad strip at
// each face edge, 16 × 16 quads between them).
//   classify_tiles  per tile, when the mesh was built again: coarse (bit 0) where every vertex
//                   is far (nothing within `radius`) or all lie on one plane (within
//                   LIGHT_VOLUME_PLANAR_TOL of their distance), the tile is no strip and at
//                   least 2 × 2 quads; and the tile's bounding box.
//   emit_tiles      per tile, every frame, one indexed-indirect draw: nothing where the tile is
//                   not visible (every corner of its box outside one and the same clip plane);
//                   a fine tile draws its fixed slot of the index buffer (two triangles per
//                   quad); a coarse tile writes a fan from an interior vertex through its
//                   boundary, where an edge shared with another coarse tile keeps only its two
//                   corners and any other edge keeps every vertex.
// Exact and watertight: a tile outside the view frustum rasterises nothing; a planar tile's fan
// covers the same plane polygon as its quads (the tile is the central projection of a square
// onto that plane, so convex and star-shaped from any interior vertex); a far tile's flat
// triangles stay beyond `radius` (`far_radius`), where every ray has ended and F′ is clamped to
// the surface; every edge is split the same way from both sides, with the same vertex indices
// (no T-junction), and no coarse tile touches a face's edge, so the seams are the full grid's.
// Fans are wound as the quads: counter-clockwise seen from outside.
// CPU twin: `cpu::light_volume_tiles` (src/volumetric/cpu/light_volume_tiles.rs).

//!include "volumetric/light_volume_params.wgsl"

// LIGHT_VOLUME_PLANAR_TOL in src/volumetric/geometry.rs.
const PLANAR_TOL: f32 = 1e-4;

@group(0) @binding(0) var<uniform> params: LightVolumeParams;
@group(0) @binding(1) var<storage, read> vertices: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read_write> flags: array<u32>;
@group(0) @binding(3) var<storage, read_write> indices: array<u32>;
// Five words per tile: index count, instance count, first index, base vertex, first instance.
@group(0) @binding(4) var<storage, read_write> draws: array<u32>;
// Two words per tile: the bounding box's low and high corners (w unused).
@group(0) @binding(5) var<storage, read_write> bounds: array<vec4<f32>>;

struct Tile {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    // Index of the tile's flags and draw: (face · tiles + y) · tiles + x.
    index: u32,
    // The face's first vertex.
    base: u32,
}

fn tile_of(id: vec3<u32>) -> Tile {
    let m = params.tiles;
    var t: Tile;
    t.x0 = tile_start(id.x, m, params.grid);
    t.x1 = tile_start(id.x + 1u, m, params.grid);
    t.y0 = tile_start(id.y, m, params.grid);
    t.y1 = tile_start(id.y + 1u, m, params.grid);
    t.index = (id.z * m + id.y) * m + id.x;
    let side = params.grid + 2u;
    t.base = id.z * side * side;
    return t;
}

// Not a strip, and at least two quads each way (`LightVolumeTiles::may_be_coarse`).
fn may_be_coarse(k: u32) -> bool {
    let m = params.tiles;
    return k > 0u && k + 1u < m
        && tile_start(k + 1u, m, params.grid) - tile_start(k, m, params.grid) >= 2u;
}

// The clip planes of the view a clip-space point lies outside of, one bit each.
fn outside(c: vec4<f32>) -> u32 {
    return select(0u, 1u, c.x > c.w) | select(0u, 2u, c.x < -c.w) | select(0u, 4u, c.y > c.w)
        | select(0u, 8u, c.y < -c.w) | select(0u, 16u, c.z > c.w) | select(0u, 32u, c.z < 0.0);
}

@compute @workgroup_size(8, 8)
fn classify_tiles(@builtin(global_invocation_id) id: vec3<u32>) {
    let m = params.tiles;
    if id.x >= m || id.y >= m || id.z >= params.faces {
        return;
    }
    let t = tile_of(id);
    let side = params.grid + 2u;
    let p00 = vertices[t.base + t.y0 * side + t.x0];
    let px = vertices[t.base + t.y0 * side + t.x1];
    let py = vertices[t.base + t.y1 * side + t.x0];
    let n = cross(px.xyz - p00.xyz, py.xyz - p00.xyz);
    let len = length(n);
    let nh = n / max(len, 1e-30);
    var far = true;
    var planar = len > 0.0;
    var lo = p00.xyz;
    var hi = p00.xyz;
    for (var j = t.y0; j <= t.y1; j++) {
        for (var i = t.x0; i <= t.x1; i++) {
            let p = vertices[t.base + j * side + i];
            far = far && p.w >= params.radius;
            planar = planar && abs(dot(nh, p.xyz - p00.xyz)) <= PLANAR_TOL * p.w;
            lo = min(lo, p.xyz);
            hi = max(hi, p.xyz);
        }
    }
    let coarse = params.coarse == 1u && may_be_coarse(id.x) && may_be_coarse(id.y)
        && (far || planar);
    flags[t.index] = select(0u, 1u, coarse);
    bounds[2u * t.index] = vec4<f32>(lo, 0.0);
    bounds[2u * t.index + 1u] = vec4<f32>(hi, 0.0);
}

// Whether some point of the box [lo, hi] may be inside the view: not all eight corners
// outside one and the same clip plane.
fn box_visible(lo: vec3<f32>, hi: vec3<f32>) -> bool {
    var out_all = 63u;
    for (var k = 0u; k < 8u; k++) {
        let p = select(lo, hi, vec3<bool>((k & 1u) != 0u, (k & 2u) != 0u, (k & 4u) != 0u));
        out_all &= outside(params.view_proj * vec4<f32>(p, 1.0));
    }
    return out_all == 0u;
}

fn is_coarse(x: u32, y: u32, face: u32) -> bool {
    let m = params.tiles;
    return (flags[(face * m + y) * m + x] & 1u) != 0u;
}

// The fan being written: its centre, first and previous boundary vertex, and where it is.
struct Fan {
    centre: u32,
    first: u32,
    prev: u32,
    at: u32,
    started: bool,
}

fn fan_push(fan: ptr<function, Fan>, v: u32) {
    if !(*fan).started {
        (*fan).started = true;
        (*fan).first = v;
    } else {
        indices[(*fan).at] = (*fan).centre;
        indices[(*fan).at + 1u] = (*fan).prev;
        indices[(*fan).at + 2u] = v;
        (*fan).at += 3u;
    }
    (*fan).prev = v;
}

@compute @workgroup_size(8, 8)
fn emit_tiles(@builtin(global_invocation_id) id: vec3<u32>) {
    let m = params.tiles;
    if id.x >= m || id.y >= m || id.z >= params.faces {
        return;
    }
    let t = tile_of(id);
    var count = 0u;
    var first = 0u;
    if box_visible(bounds[2u * t.index].xyz, bounds[2u * t.index + 1u].xyz) {
        if is_coarse(id.x, id.y, id.z) {
            // Coarse tiles are inside the face, so all four neighbours exist.
            let side = params.grid + 2u;
            let slot = 12u * LIGHT_VOLUME_TILE;
            first = params.fan_base + t.index * slot;
            var fan: Fan;
            fan.centre = (t.y0 + (t.y1 - t.y0) / 2u) * side + t.x0 + (t.x1 - t.x0) / 2u;
            fan.at = first;
            fan.started = false;
            // Top edge left to right, right edge down, bottom edge right to left, left edge up.
            if is_coarse(id.x, id.y - 1u, id.z) {
                fan_push(&fan, t.y0 * side + t.x0);
            } else {
                for (var i = t.x0; i < t.x1; i++) {
                    fan_push(&fan, t.y0 * side + i);
                }
            }
            if is_coarse(id.x + 1u, id.y, id.z) {
                fan_push(&fan, t.y0 * side + t.x1);
            } else {
                for (var j = t.y0; j < t.y1; j++) {
                    fan_push(&fan, j * side + t.x1);
                }
            }
            if is_coarse(id.x, id.y + 1u, id.z) {
                fan_push(&fan, t.y1 * side + t.x1);
            } else {
                for (var i = t.x1; i > t.x0; i--) {
                    fan_push(&fan, t.y1 * side + i);
                }
            }
            if is_coarse(id.x - 1u, id.y, id.z) {
                fan_push(&fan, t.y1 * side + t.x0);
            } else {
                for (var j = t.y1; j > t.y0; j--) {
                    fan_push(&fan, j * side + t.x0);
                }
            }
            fan_push(&fan, fan.first);
            count = fan.at - first;
        } else {
            first = (id.y * m + id.x) * 6u * LIGHT_VOLUME_TILE * LIGHT_VOLUME_TILE;
            count = 6u * (t.x1 - t.x0) * (t.y1 - t.y0);
        }
    }
    let d = 5u * t.index;
    draws[d] = count;
    draws[d + 1u] = 1u;
    draws[d + 2u] = first;
    draws[d + 3u] = t.base;
    draws[d + 4u] = 0u;
}
