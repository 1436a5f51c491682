// The light volume's parameters and tiling, shared by light_volume.wgsl (the mesh, the signed
// sums) and light_volume_tiles.wgsl (which tiles are drawn, and how). Mirrors
// `LightVolumeParams` in src/volumetric/stages/light_volume.rs and `LightVolumeTiles` in
// src/volumetric/geometry.rs.

const LIGHT_VOLUME_TILE: u32 = 16u;

struct LightVolumeParams {
    // World → clip at the scattering resolution (`volume_view_proj` in geometry.rs).
    view_proj: mat4x4<f32>,
    // Beyond everything the view reaches (the frame's ray extent): a direction whose occluder
    // is at least this far is unoccluded.
    radius: f32,
    // The shadow map's face size N (N + 2 vertices per face side).
    grid: u32,
    // 6 (point light) or 1 (spotlight).
    faces: u32,
    // Where unoccluded directions are displaced to: beyond `radius` by enough that a coarse
    // tile's flat triangles stay beyond it (`LightVolumeTiles::far_radius`).
    far_radius: f32,
    // Tiles per face side.
    tiles: u32,
    // 1 where tiles may be drawn coarse (the tiles are narrow enough), else 0.
    coarse: u32,
    // The first index of the fan region.
    fan_base: u32,
    _pad: u32,
}

// The first quad (= vertex) index of tile k along a face side: a one-quad strip at each edge,
// tiles of LIGHT_VOLUME_TILE quads between them; k = tiles gives N + 1.
fn tile_start(k: u32, tiles: u32, grid: u32) -> u32 {
    if k == 0u {
        return 0u;
    }
    if k >= tiles {
        return grid + 1u;
    }
    return min(1u + (k - 1u) * LIGHT_VOLUME_TILE, grid);
}
