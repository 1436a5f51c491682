//! CPU twin of `shaders/env/visibility.wgsl`: the windowed SH visibility of one point,
//! v = P(1) − Σ_k w_k·(1 − V_k)·y(ω_k) over the directions above its horizon, and which points
//! a frame in which only some casters changed computes again ([`point_reached`]).

use super::common::{biased_point, sh_basis_f32};
use super::directions::SampledDirection;
use glam::{Vec3, Vec4};
use std::f32::consts::PI;

/// The visibility coefficients of one vertex at world position `p`, unit normal `n`:
/// v = P(1) − Σ_k w_k·(1 − V_k)·y(ω_k) over directions above the horizon, windowed. `lit(k, q)`
/// is the PCF test of map k at point q ([`shadow_lit`](super::shadow_lit) on read-back maps), `texels[k]` map k's
/// texel size. (A dispatch that does not project, a Lambert receiver under
/// [`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky), leaves P(1), windowed: what this
/// gives with every test lit.)
pub fn vertex_visibility(
    bands: usize,
    window: &[f64],
    p: Vec3,
    n: Vec3,
    directions: &[SampledDirection],
    texels: &[f32],
    lit: impl Fn(usize, Vec3) -> f32,
) -> Vec<f32> {
    let count = bands * bands;
    let mut v = vec![0.0f32; count];
    for (_, d, occlusion) in blocked(p, n, directions, texels, lit) {
        let y = sh_basis_f32(bands, d.dir);
        for i in 0..count {
            v[i] -= d.weight * occlusion * y[i];
        }
    }
    v[0] += 2.0 * PI.sqrt();
    for l in 0..bands {
        for c in &mut v[l * l..(l + 1) * (l + 1)] {
            *c *= window[l] as f32;
        }
    }
    v
}

/// The directions above the horizon of the point `p` with unit normal `n` whose shadow test
/// blocks some light: (k, direction k, occlusion 1 − V_k > 0), in order, as the loop of
/// `visibility_at` in `shaders/env/visibility.wgsl` visits them.
fn blocked<'a>(
    p: Vec3,
    n: Vec3,
    directions: &'a [SampledDirection],
    texels: &'a [f32],
    lit: impl Fn(usize, Vec3) -> f32 + 'a,
) -> impl Iterator<Item = (usize, &'a SampledDirection, f32)> + 'a {
    directions
        .iter()
        .enumerate()
        .filter(move |(_, d)| n.dot(d.dir) > 0.0)
        .map(move |(k, d)| (k, d, 1.0 - lit(k, biased_point(p, n, d.dir, texels[k]))))
        .filter(|(_, _, occlusion)| *occlusion > 0.0)
}

/// How near (in texels of map k) a changed caster's bounding sphere must come to the ray from
/// a point's biased position towards ω_k to reach its shadow test (WGSL `REACH_TEXELS`): the
/// normal (1.5) and light (1) offsets, the 2×2 PCF footprint and the rasterised edge.
pub const REACH_TEXELS: f32 = 4.0;

/// Whether a caster that changed (bounding sphere centre, radius in `changed`) can change a
/// shadow test of the point `p` with unit normal `n` (WGSL `reached`): some direction above
/// its horizon whose ray {q + t·ω_k, t ≥ 0} from the biased point q passes within the sphere's
/// radius plus [`REACH_TEXELS`] texels. A caster behind the point (t < 0) cannot: the depth
/// test keeps the nearer depth, and the point is shadowed only by what lies between it and
/// the light. `changed` empty: every point is computed (true).
pub fn point_reached(
    p: Vec3,
    n: Vec3,
    directions: &[SampledDirection],
    texels: &[f32],
    changed: &[(Vec3, f32)],
) -> bool {
    if changed.is_empty() {
        return true;
    }
    directions.iter().zip(texels).any(|(d, &texel)| {
        if n.dot(d.dir) <= 0.0 {
            return false;
        }
        let q = biased_point(p, n, d.dir, texel);
        changed.iter().any(|&(c, r)| {
            let t = (c - q).dot(d.dir).max(0.0);
            (q + t * d.dir - c).length() <= r + REACH_TEXELS * texel
        })
    })
}

/// The atlas texel whose point `visibility_texel` uses for texel (x, y) of a `size`² atlas
/// (`covered[y·size + x]` where a triangle covers it): the texel itself if covered, else the
/// nearest covered texel within 2 (in x then y scan order among equals, as the shader finds
/// the first strictly nearer one), else `None`.
pub fn atlas_source(covered: &[bool], size: u32, x: u32, y: u32) -> Option<(u32, u32)> {
    let (x, y, s) = (i64::from(x), i64::from(y), i64::from(size));
    let mut best = None;
    let mut best_d = 1000;
    for dy in -2..=2i64 {
        for dx in -2..=2i64 {
            let (qx, qy) = (x + dx, y + dy);
            if qx < 0 || qy < 0 || qx >= s || qy >= s {
                continue;
            }
            let d = dx * dx + dy * dy;
            if d < best_d && covered[(qy * s + qx) as usize] {
                best = Some((qx as u32, qy as u32));
                best_d = d;
            }
        }
    }
    best
}

/// The coefficients `visibility_texel` stores for an atlas texel whose [`atlas_source`] is
/// `source` (its world point and unit normal): [`vertex_visibility`] there, or for a texel
/// with no covered texel near it the unoccluded P(1) = 2√π in coefficient 0 (not windowed).
pub fn texel_visibility(
    bands: usize,
    window: &[f64],
    source: Option<(Vec3, Vec3)>,
    directions: &[SampledDirection],
    texels: &[f32],
    lit: impl Fn(usize, Vec3) -> f32,
) -> Vec<f32> {
    match source {
        Some((p, n)) => vertex_visibility(bands, window, p, n, directions, texels, lit),
        None => {
            let mut v = vec![0.0f32; bands * bands];
            v[0] = 2.0 * PI.sqrt();
            v
        }
    }
}

/// The twin of `store` in `shaders/env/visibility.wgsl`: what the visibility stage stores
/// besides the coefficients `v` (`bands` bands) of a point with lighting coefficients
/// `lighting` (T_i(n), [`lighting_lookup`](super::lighting_lookup) at its normal):
/// clamp(Σ v_i·T_i(n), 0, E_unshadowed(n)) in xyz and V_SH(ω̄) = clamp(Σ v_i·y_i(ω̄), 0, 1) at
/// the sun's mean direction `sun_mean` in w. Shading reads these (interpolated) instead of the
/// table, so its cost does not grow with the band count.
pub fn stored_irradiance(v: &[f32], bands: usize, lighting: &[Vec3], sun_mean: Vec3) -> Vec4 {
    let e = super::shadowed_irradiance(v, lighting);
    e.extend(super::visibility_in(v, bands, sun_mean))
}

/// The twin of the radiance-weighted `store` in `shaders/env/visibility.wgsl`
/// ([`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky)): what the visibility stage
/// stores for a point at `p` with unit normal `n` and lighting coefficients `lighting` (T_i(n)
/// at its normal): in xyz the unshadowed irradiance E_u(n) = 2√π·T_0(n) less the light that the
/// point's shadow tests take from the directions outside the sun,
/// clamp(E_u − Σ_{k ∉ sun} (1 − V_k)·L_k·max(0, n·ω_k)/(N·p_k), 0, E_u), and 1 in w (the sun's
/// directions are shadowed per pixel, [`sun_term`](super::sun_term), against a stored
/// visibility of 1). A control variate: E_u is exact (the lighting table's), and only the
/// blocked light is estimated from the N directions, so an unshadowed point is exact.
/// `in_sun(k)`: direction k belongs to the sun; `lit(k, q)` and `texels` as in
/// [`vertex_visibility`].
pub fn radiance_weighted_irradiance(
    lighting: &[Vec3],
    p: Vec3,
    n: Vec3,
    directions: &[SampledDirection],
    texels: &[f32],
    in_sun: impl Fn(usize) -> bool,
    lit: impl Fn(usize, Vec3) -> f32,
) -> Vec4 {
    let count = directions.len() as f32;
    let unshadowed = (lighting[0] * (2.0 * PI.sqrt())).max(Vec3::ZERO);
    let occluded: Vec3 = blocked(p, n, directions, texels, lit)
        .filter(|(k, _, _)| !in_sun(*k))
        .map(|(_, d, occlusion)| d.radiance / (count * d.pdf) * (occlusion * n.dot(d.dir)))
        .sum();
    (unshadowed - occluded)
        .clamp(Vec3::ZERO, unshadowed)
        .extend(1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_empty_texel_takes_the_nearest_covered_one_within_two() {
        let size = 8;
        let mut covered = vec![false; 64];
        covered[3 * 8 + 3] = true;
        covered[3 * 8 + 6] = true;
        assert_eq!(atlas_source(&covered, size, 3, 3), Some((3, 3)));
        assert_eq!(atlas_source(&covered, size, 4, 3), Some((3, 3)));
        assert_eq!(atlas_source(&covered, size, 5, 4), Some((6, 3)));
        // (1, 1) is 2 away diagonally from (3, 3): d² = 8 is within the 5×5 window.
        assert_eq!(atlas_source(&covered, size, 1, 1), Some((3, 3)));
        assert_eq!(atlas_source(&covered, size, 0, 0), None);
        assert_eq!(atlas_source(&covered, size, 3, 7), None);
    }

    #[test]
    fn a_texel_far_from_every_chart_is_unoccluded() {
        let v = texel_visibility(3, &[0.5; 3], None, &[], &[], |_, _| 0.0);
        assert_eq!(v.len(), 9);
        assert!((v[0] - 2.0 * PI.sqrt()).abs() < 1e-6);
        assert!(v[1..].iter().all(|&c| c == 0.0));
    }
}
