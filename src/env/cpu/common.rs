//! CPU twin of the functions `shaders/env/common.wgsl` gives every stage: the real SH basis
//! and the 2×2 PCF shadow-map test with its receiver offsets.

use crate::sh;
use glam::{Mat4, Vec3};

/// The receiver's offset along its normal before a shadow-map test, in texels of that map.
pub const NORMAL_OFFSET_TEXELS: f32 = 1.5;
/// The receiver's offset towards the light before a shadow-map test, in texels of that map.
pub const LIGHT_OFFSET_TEXELS: f32 = 1.0;

/// The 2×2 PCF test of `shaders/env/common.wgsl`: the fraction of the four texels around the
/// point's projection (bilinear weights, clamped to the edge) whose stored depth is ≥ the
/// point's depth. 1 (lit) outside the map's rectangle. The point's depth is clamped to the
/// map's range \[0, 1\]: the range is fitted to the casters, so a receiver beyond its far end
/// is behind every caster (shadowed where the map holds one, lit where it was cleared to 1).
/// `depth` is one layer, row 0 at the top (clip y = +1).
pub fn shadow_lit(depth: &[f32], size: u32, view_proj: &Mat4, p: Vec3) -> f32 {
    let c = *view_proj * p.extend(1.0);
    let uv = glam::Vec2::new(0.5 * c.x + 0.5, 0.5 - 0.5 * c.y);
    if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0) {
        return 1.0;
    }
    let z = c.z.clamp(0.0, 1.0);
    let t = uv * size as f32 - 0.5;
    let i0 = t.floor();
    let f = t - i0;
    let at = |x: f32, y: f32| {
        let xi = (x as i64).clamp(0, size as i64 - 1) as usize;
        let yi = (y as i64).clamp(0, size as i64 - 1) as usize;
        if z <= depth[yi * size as usize + xi] {
            1.0
        } else {
            0.0
        }
    };
    let a = at(i0.x, i0.y) * (1.0 - f.x) + at(i0.x + 1.0, i0.y) * f.x;
    let b = at(i0.x, i0.y + 1.0) * (1.0 - f.x) + at(i0.x + 1.0, i0.y + 1.0) * f.x;
    a * (1.0 - f.y) + b * f.y
}

/// The point a shadow-map test looks up for a receiver at `p` with unit normal `n`, towards
/// `dir`, in a map whose texels are `texel` wide: offset along the normal and towards the light.
pub fn biased_point(p: Vec3, n: Vec3, dir: Vec3, texel: f32) -> Vec3 {
    p + n * (NORMAL_OFFSET_TEXELS * texel) + dir * (LIGHT_OFFSET_TEXELS * texel)
}

/// The twin of `sh_basis` in `shaders/env/common.wgsl`: [`sh::eval_basis`] in f64, rounded to
/// f32. (The shader runs the same recurrence in f32, written with (x + iy)^m in place of
/// sin^m θ·e^{imφ}; the twin tests bound the difference.)
pub fn sh_basis_f32(bands: usize, dir: Vec3) -> Vec<f32> {
    let mut out = vec![0.0f64; bands * bands];
    sh::eval_basis(bands, dir.as_dvec3(), &mut out);
    out.into_iter().map(|x| x as f32).collect()
}
