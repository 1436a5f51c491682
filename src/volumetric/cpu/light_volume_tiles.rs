//! Twin of `shaders/volumetric/light_volume_tiles.wgsl`: which tiles of the light-volume mesh
//! are drawn and how (`classify_tiles`: coarse where far or planar, and each tile's bounding
//! box; `emit_tiles`: one indexed-indirect draw per tile, none where the box is outside one clip
//! plane, a fan for a coarse tile), line
//! for line, on the vertices `build_light_volume` wrote (xyz and the distance in w).

use crate::volumetric::geometry::{LIGHT_VOLUME_PLANAR_TOL, LightVolumeTiles};
use glam::{Mat4, Vec3, Vec4};

/// What the tile pass reads besides the vertices (`LightVolumeParams`).
#[derive(Clone, Copy, Debug)]
pub struct TileInputs {
    /// Beyond everything the view reaches (the frame's ray extent).
    pub radius: f32,
    /// The shadow map's face size N.
    pub grid: u32,
    /// 6 (point light) or 1 (spotlight).
    pub faces: u32,
    /// The tangent of half the face's field of view (1 for a cube face).
    pub tan_half: f32,
    /// World → clip of the view; `None`: every tile counts as visible.
    pub view_proj: Option<Mat4>,
}

impl TileInputs {
    fn tiles(&self) -> LightVolumeTiles {
        LightVolumeTiles::new(self.grid)
    }

    /// Where far vertices are displaced to (`far_radius`), and whether tiles may be coarse.
    pub fn far_radius(&self) -> (f32, bool) {
        match self.tiles().far_radius(self.radius, self.tan_half) {
            Some(r) => (r, true),
            None => (self.radius, false),
        }
    }

    /// Tiles per face side.
    pub fn tiles_per_side(&self) -> u32 {
        self.tiles().tiles
    }
}

/// The index buffer the tile pass starts from: each tile's fine slot, an empty fan region, a
/// spotlight's frustum sides (`light_volume_tile_indices`), and where the sides start.
pub fn initial_indices(grid: u32, faces: u32) -> (Vec<u32>, u32) {
    let tiles = LightVolumeTiles::new(grid);
    (
        crate::volumetric::geometry::light_volume_tile_indices(grid, faces),
        tiles.sides_base(faces),
    )
}

struct Tile {
    x0: u32,
    x1: u32,
    y0: u32,
    y1: u32,
    index: u32,
    base: u32,
}

fn tile_of(inp: &TileInputs, x: u32, y: u32, face: u32) -> Tile {
    let t = inp.tiles();
    let side = inp.grid + 2;
    Tile {
        x0: t.start(x),
        x1: t.start(x + 1),
        y0: t.start(y),
        y1: t.start(y + 1),
        index: (face * t.tiles + y) * t.tiles + x,
        base: face * side * side,
    }
}

/// `outside`: the clip planes a clip-space point lies outside of.
fn outside(c: Vec4) -> u32 {
    u32::from(c.x > c.w)
        | u32::from(c.x < -c.w) << 1
        | u32::from(c.y > c.w) << 2
        | u32::from(c.y < -c.w) << 3
        | u32::from(c.z > c.w) << 4
        | u32::from(c.z < 0.0) << 5
}

/// `classify_tiles`: one word per tile, face-major then row-major (bit 0: coarse), and each
/// tile's bounding box (low and high corners).
pub fn classify(inp: &TileInputs, vertices: &[Vec4]) -> (Vec<u32>, Vec<[Vec3; 2]>) {
    let t = inp.tiles();
    let m = t.tiles;
    let side = inp.grid + 2;
    let coarse_ok = inp.far_radius().1;
    let mut flags = vec![0u32; (inp.faces * m * m) as usize];
    let mut bounds = vec![[Vec3::ZERO; 2]; flags.len()];
    for face in 0..inp.faces {
        for y in 0..m {
            for x in 0..m {
                let tile = tile_of(inp, x, y, face);
                let at = |i: u32, j: u32| vertices[(tile.base + j * side + i) as usize];
                let p00 = at(tile.x0, tile.y0);
                let px = at(tile.x1, tile.y0);
                let py = at(tile.x0, tile.y1);
                let n = (px.truncate() - p00.truncate()).cross(py.truncate() - p00.truncate());
                let len = n.length();
                let nh = n / len.max(1e-30);
                let mut far = true;
                let mut planar = len > 0.0;
                let (mut lo, mut hi) = (p00.truncate(), p00.truncate());
                for j in tile.y0..=tile.y1 {
                    for i in tile.x0..=tile.x1 {
                        let p = at(i, j);
                        far = far && p.w >= inp.radius;
                        planar = planar
                            && nh.dot(p.truncate() - p00.truncate()).abs()
                                <= LIGHT_VOLUME_PLANAR_TOL * p.w;
                        lo = lo.min(p.truncate());
                        hi = hi.max(p.truncate());
                    }
                }
                let coarse = coarse_ok && t.may_be_coarse(x, y) && (far || planar);
                flags[tile.index as usize] = u32::from(coarse);
                bounds[tile.index as usize] = [lo, hi];
            }
        }
    }
    (flags, bounds)
}

/// `box_visible`: not all eight corners of the box outside one and the same clip plane
/// (always, without a view).
fn box_visible(view_proj: Option<Mat4>, [lo, hi]: [Vec3; 2]) -> bool {
    let Some(vp) = view_proj else {
        return true;
    };
    let mut out_all = 63u32;
    for k in 0..8u32 {
        let p = Vec3::select(glam::BVec3::new(k & 1 != 0, k & 2 != 0, k & 4 != 0), hi, lo);
        out_all &= outside(vp * p.extend(1.0));
    }
    out_all == 0
}

/// `emit_tiles`: one indexed-indirect draw per tile ([index count, instance count, first
/// index, base vertex, first instance]), writing the coarse tiles' fans into `indices`.
pub fn emit(
    inp: &TileInputs,
    flags: &[u32],
    bounds: &[[Vec3; 2]],
    indices: &mut [u32],
) -> Vec<[u32; 5]> {
    let t = inp.tiles();
    let m = t.tiles;
    let side = inp.grid + 2;
    let tile_q = crate::volumetric::geometry::LIGHT_VOLUME_TILE;
    let is_coarse = |x: u32, y: u32, face: u32| flags[((face * m + y) * m + x) as usize] & 1 != 0;
    let mut draws = vec![[0u32; 5]; flags.len()];
    for face in 0..inp.faces {
        for y in 0..m {
            for x in 0..m {
                let tile = tile_of(inp, x, y, face);
                let (mut count, mut first) = (0u32, 0u32);
                if box_visible(inp.view_proj, bounds[tile.index as usize]) {
                    if is_coarse(x, y, face) {
                        first = t.fan_base() + tile.index * LightVolumeTiles::fan_slot();
                        let centre = (tile.y0 + (tile.y1 - tile.y0) / 2) * side
                            + tile.x0
                            + (tile.x1 - tile.x0) / 2;
                        let mut boundary = Vec::new();
                        if is_coarse(x, y - 1, face) {
                            boundary.push(tile.y0 * side + tile.x0);
                        } else {
                            boundary.extend((tile.x0..tile.x1).map(|i| tile.y0 * side + i));
                        }
                        if is_coarse(x + 1, y, face) {
                            boundary.push(tile.y0 * side + tile.x1);
                        } else {
                            boundary.extend((tile.y0..tile.y1).map(|j| j * side + tile.x1));
                        }
                        if is_coarse(x, y + 1, face) {
                            boundary.push(tile.y1 * side + tile.x1);
                        } else {
                            boundary
                                .extend((tile.x0 + 1..=tile.x1).rev().map(|i| tile.y1 * side + i));
                        }
                        if is_coarse(x - 1, y, face) {
                            boundary.push(tile.y1 * side + tile.x0);
                        } else {
                            boundary
                                .extend((tile.y0 + 1..=tile.y1).rev().map(|j| j * side + tile.x0));
                        }
                        let mut at = first as usize;
                        for k in 0..boundary.len() {
                            let next = boundary[(k + 1) % boundary.len()];
                            indices[at..at + 3].copy_from_slice(&[centre, boundary[k], next]);
                            at += 3;
                        }
                        count = at as u32 - first;
                    } else {
                        first = (y * m + x) * 6 * tile_q * tile_q;
                        count = 6 * (tile.x1 - tile.x0) * (tile.y1 - tile.y0);
                    }
                }
                draws[tile.index as usize] = [count, 1, first, tile.base, 0];
            }
        }
    }
    draws
}
