//! CPU twin of the diffuse lighting table (CPU only, built by `set_environment`) and of its
//! bilinear lookup in `shaders/env/shade.wgsl`: T_i(n) = ∫ L(ω)·max(0, n·ω)·y_i(ω) dω over
//! world normals on a lat-long grid whose poles lie on the world's up axis (+y).
//!
//! The grid's nodes are at θ = π·y/(h − 1) (both poles included) and φ = 2π·x/w, in the frame
//! g = (n.z, n.x, n.y) (grid z = world up). So floors and ceilings read a pole node exactly,
//! and with the default 32×17 walls facing ±x and ±z read a node on the equator: these are
//! the normals a scene has most. (The first version used a z-up grid of texel centres in a
//! y-up world: walls facing ±z were looked up 5.6° off, at the grid's first row.)

use super::common::sh_basis_f32;
use crate::scene::EnvironmentMap;
use crate::sh;
use glam::{Mat3, Vec3};
use std::f32::consts::PI;

/// The map level the lighting table integrates: the first mip level at most `max_width` wide.
pub fn lighting_level(env: &EnvironmentMap, max_width: u32) -> EnvironmentMap {
    let mut level = env.clone();
    while level.width() > max_width.max(1) {
        level = level.downsample();
    }
    level
}

/// The direction at the centre of texel (x, y) of a w×h lat-long grid (z up; the
/// [`EnvironmentMap`] convention).
pub fn texel_direction(x: u32, y: u32, w: u32, h: u32) -> Vec3 {
    let theta = PI * (y as f32 + 0.5) / h as f32;
    let phi = 2.0 * PI * (x as f32 + 0.5) / w as f32;
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// Sub-cells per texel side that [`lighting_table`] integrates: enough that the level is
/// integrated on a grid of at least 64×32 cells (a texel of a coarse map spans a large part of
/// the hemisphere, and one point per texel misplaces its light badly: a 1×1 map would give
/// 1.23 instead of π under unit radiance).
pub fn lighting_subdivisions(width: u32, height: u32) -> (u32, u32) {
    (64u32.div_ceil(width.max(1)), 32u32.div_ceil(height.max(1)))
}

/// The world normal at node (x, y) of a `size` lighting-table grid: θ = π·y/(h − 1) from the
/// world's up axis (+y; θ = π/2 for h = 1), φ = 2π·x/w about it, in the frame
/// g = (n.z, n.x, n.y).
pub fn table_normal(x: u32, y: u32, size: (u32, u32)) -> Vec3 {
    let theta = if size.1 > 1 {
        PI * y as f32 / (size.1 - 1) as f32
    } else {
        0.5 * PI
    };
    let phi = 2.0 * PI * x as f32 / size.0.max(1) as f32;
    let g = Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    );
    Vec3::new(g.y, g.z, g.x)
}

/// The diffuse lighting table: for each world normal n at the nodes of a `size` grid
/// ([`table_normal`]: poles on the world's up axis), the SH coefficients T_i(n) = ∫ L(ω)·max(0, n·ω)·y_i(ω) dω of `level` (map
/// directions turned to the world by `to_world`), RGB, the map taken as piecewise constant per
/// texel and integrated over sub-cells of each texel ([`lighting_subdivisions`]), each at its
/// centre with its exact solid angle. Layout `[(ty·tw + tx)·L² + i]`. Rows of normals are
/// computed on all cores.
pub fn lighting_table(
    level: &EnvironmentMap,
    to_world: Mat3,
    bands: usize,
    size: (u32, u32),
) -> Vec<Vec3> {
    let r = sh::orthonormal(to_world).as_mat3();
    let (ew, eh) = (level.width(), level.height());
    let (sx, sy) = lighting_subdivisions(ew, eh);
    let (gw, gh) = (ew * sx, eh * sy);
    let count = bands * bands;
    // Every sub-cell's world direction, ΔΩ·L and basis.
    let mut cells = Vec::new();
    for gy in 0..gh {
        let t0 = PI * gy as f32 / gh as f32;
        let t1 = PI * (gy + 1) as f32 / gh as f32;
        let d_omega = 2.0 * PI / gw as f32 * (t0.cos() - t1.cos());
        for gx in 0..gw {
            let l = level.texels()[((gy / sy) * ew + gx / sx) as usize];
            if l.max_element() <= 0.0 {
                continue;
            }
            let w = r * texel_direction(gx, gy, gw, gh);
            cells.push((w, l * d_omega, sh_basis_f32(bands, w)));
        }
    }
    let row = |ty: u32| {
        let mut out = vec![Vec3::ZERO; size.0 as usize * count];
        for tx in 0..size.0 {
            let n = table_normal(tx, ty, size);
            let base = tx as usize * count;
            for (w, l, y) in &cells {
                let c = n.dot(*w);
                if c <= 0.0 {
                    continue;
                }
                for i in 0..count {
                    out[base + i] += *l * (c * y[i]);
                }
            }
        }
        out
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(size.1 as usize)
        .max(1);
    let mut rows: Vec<Vec<Vec3>> = vec![Vec::new(); size.1 as usize];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let row = &row;
                scope.spawn(move || {
                    (0..size.1)
                        .filter(|ty| *ty as usize % threads == t)
                        .map(|ty| (ty, row(ty)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (ty, r) in h.join().unwrap_or_default() {
                rows[ty as usize] = r;
            }
        }
    });
    rows.into_iter().flatten().collect()
}

/// Bilinear lookup of [`lighting_table`] at world normal `n` between the grid's nodes
/// ([`table_normal`]; φ wraps, θ clamps), as `shaders/env/shade.wgsl` does it.
pub fn lighting_lookup(table: &[Vec3], size: (u32, u32), bands: usize, n: Vec3) -> Vec<Vec3> {
    let count = bands * bands;
    let (cells, weights) = table_bilinear(n, size);
    (0..count)
        .map(|i| {
            cells
                .iter()
                .zip(weights)
                .map(|(c, w)| table[c * count + i] * w)
                .sum()
        })
        .collect()
}

/// The four nodes (row-major indices) and bilinear weights of a `size` lighting-table grid
/// around world normal `n`: node (x, y) at φ = 2π·x/w, θ = π·y/(h − 1) in the frame
/// g = (n.z, n.x, n.y); φ wraps, θ clamps.
pub(crate) fn table_bilinear(n: Vec3, size: (u32, u32)) -> ([usize; 4], [f32; 4]) {
    let uv = latlong_uv(Vec3::new(n.z, n.x, n.y));
    let (w, h) = (i64::from(size.0), i64::from(size.1));
    let tx = uv.x * size.0 as f32;
    let ty = uv.y * (size.1.max(1) - 1) as f32;
    let (x0, y0) = (tx.floor(), ty.floor());
    let (fx, fy) = (tx - x0, ty - y0);
    let cell = |x: f32, y: f32| {
        let xi = (x as i64).rem_euclid(w);
        let yi = (y as i64).clamp(0, h - 1);
        (yi * w + xi) as usize
    };
    (
        [
            cell(x0, y0),
            cell(x0 + 1.0, y0),
            cell(x0, y0 + 1.0),
            cell(x0 + 1.0, y0 + 1.0),
        ],
        [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ],
    )
}

/// The lat-long coordinates (u = φ/2π, v = θ/π, z up) of direction `d`.
pub(crate) fn latlong_uv(d: Vec3) -> glam::Vec2 {
    let d = d.normalize_or(Vec3::Z);
    let mut phi = d.y.atan2(d.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    glam::Vec2::new(phi / (2.0 * PI), d.z.clamp(-1.0, 1.0).acos() / PI)
}

/// The four texels (row-major indices) and bilinear weights of a `size` lat-long grid around
/// direction `d`, texel centres at (i + ½)/w, φ wrapping and θ clamping to the edge rows: the
/// lookups of `shaders/env/shade.wgsl` (the lighting table, and the sampler's filtering of
/// the mip chain).
pub(crate) fn latlong_bilinear(d: Vec3, size: (u32, u32)) -> ([usize; 4], [f32; 4]) {
    let uv = latlong_uv(d);
    let (w, h) = (i64::from(size.0), i64::from(size.1));
    let tx = uv.x * size.0 as f32 - 0.5;
    let ty = uv.y * size.1 as f32 - 0.5;
    let (x0, y0) = (tx.floor(), ty.floor());
    let (fx, fy) = (tx - x0, ty - y0);
    let cell = |x: f32, y: f32| {
        let xi = (x as i64).rem_euclid(w);
        let yi = (y as i64).clamp(0, h - 1);
        (yi * w + xi) as usize
    };
    (
        [
            cell(x0, y0),
            cell(x0 + 1.0, y0),
            cell(x0, y0 + 1.0),
            cell(x0 + 1.0, y0 + 1.0),
        ],
        [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ],
    )
}
