//! The sun of [`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky): the compact, bright
//! cluster of the sampled directions (CPU only, [`find_sun`], decided per frame by
//! `env::plan::decide`), and the CPU twin of `sun_term` in `shaders/env/material.wgsl`, which
//! gives it per-pixel shadows.
//!
//! Why: the SH projection weighs each direction by its solid angle 1/p_k, so the many
//! directions that land in a small sun (21 of 64 in the boxes' 3° sun) together weigh less
//! than the sun's disk (0.0077 sr): an occluded sun barely lowers the projected visibility,
//! although it brings half the irradiance. The sun is therefore shadowed per pixel:
//!
//! E(p, n) = E_stored(p, n) + Σ_r R_r·max(0, n·ω_r)·(V_r(p) − v),
//!
//! with ω_r a few representatives of the cluster, R_r = Σ_{k→r} L_k/(N·p_k) the light of the
//! cluster's members nearest to each (the brute-force estimate of the same light), V_r the 2×2
//! PCF test of representative r's shadow map, and E_stored and v what the visibility stage
//! stored: the radiance-weighted irradiance, which holds the sun's unshadowed light and none of
//! its shadow, and v = 1 ([`radiance_weighted_irradiance`](super::radiance_weighted_irradiance)).
//! (The first version kept the SH irradiance Σ_i v_i·T_i(n) with v = V_SH(ω̄) =
//! clamp(Σ_i v_i·y_i(ω̄), 0, 1), the SH visibility at the cluster's mean direction: what the SH
//! term had given the sun.)

use super::SampledDirection;
use glam::Vec3;

/// The most representatives of a sun evaluated per pixel (the WGSL `FrameUniform::sun`).
pub const SUN_LIGHTS: usize = 8;
/// A direction belongs to the sun when its density is at least this fraction of the densest
/// direction's …
pub const SUN_DENSITY_FRACTION: f32 = 0.25;
/// … and it lies within this angle (degrees) of the densest direction.
pub const SUN_RADIUS_DEG: f32 = 10.0;
/// A cluster is a sun only if its densest direction is at least this many times denser than
/// a uniform density 1/(4π) (a constant map has none; the boxes' sky sun is about 200×).
pub const SUN_CONTRAST: f32 = 8.0;

/// One representative of the sun, evaluated per pixel with its own shadow map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunLight {
    /// The index of its direction (and shadow map).
    pub index: usize,
    /// R_r = Σ L_k/(N·p_k) over the cluster's members nearest to it (RGB).
    pub radiance: Vec3,
}

/// The sun cluster of a set of sampled directions.
#[derive(Clone, Debug, PartialEq)]
pub struct SunCluster {
    /// The indices of its directions.
    pub members: Vec<usize>,
    /// ω̄, the normalised mean of the members' directions.
    pub mean: Vec3,
    /// At most [`SUN_LIGHTS`] representatives; their radiances sum to the members'.
    pub lights: Vec<SunLight>,
}

/// The compact, bright cluster of `directions`, if there is one: the directions within
/// [`SUN_RADIUS_DEG`] of the densest one whose density is at least [`SUN_DENSITY_FRACTION`] of
/// its, provided the densest is [`SUN_CONTRAST`] times 1/(4π). The representatives are
/// evenly spaced members (in sampling order, which the Hammersley points stratify), each
/// carrying the light of the members nearest to it.
pub fn find_sun(directions: &[SampledDirection]) -> Option<SunCluster> {
    let n = directions.len();
    if n == 0 {
        return None;
    }
    let densest = (0..n).max_by(|&a, &b| directions[a].pdf.total_cmp(&directions[b].pdf))?;
    let p_max = directions[densest].pdf;
    let uniform = 1.0 / (4.0 * std::f32::consts::PI);
    if !(p_max.is_finite() && p_max >= SUN_CONTRAST * uniform) {
        return None;
    }
    let centre = directions[densest].dir;
    let cos_radius = SUN_RADIUS_DEG.to_radians().cos();
    let members: Vec<usize> = (0..n)
        .filter(|&k| {
            let d = &directions[k];
            d.pdf >= SUN_DENSITY_FRACTION * p_max && d.dir.dot(centre) >= cos_radius
        })
        .collect();
    let mean = members
        .iter()
        .map(|&k| directions[k].dir)
        .sum::<Vec3>()
        .normalize_or(centre);
    let count = members.len().min(SUN_LIGHTS);
    let reps: Vec<usize> = (0..count)
        .map(|j| members[(2 * j + 1) * members.len() / (2 * count)])
        .collect();
    let mut lights: Vec<SunLight> = reps
        .iter()
        .map(|&index| SunLight {
            index,
            radiance: Vec3::ZERO,
        })
        .collect();
    for &k in &members {
        let d = &directions[k];
        let nearest = (0..lights.len())
            .max_by(|&a, &b| {
                let da = directions[lights[a].index].dir.dot(d.dir);
                let db = directions[lights[b].index].dir.dot(d.dir);
                da.total_cmp(&db)
            })
            .unwrap_or(0);
        lights[nearest].radiance += d.radiance / (n as f32 * d.pdf);
    }
    Some(SunCluster {
        members,
        mean,
        lights,
    })
}

/// The twin of `sun_term` in `shaders/env/material.wgsl`: the per-pixel correction
/// Σ_r R_r·max(0, n·ω_r)·(V_r − v) added to the stored irradiance of a receiver with unit
/// normal `n`, where `v` (`v_sh`) is the sun's stored visibility, interpolated: 1 under
/// [`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky), whose stored irradiance holds
/// the sun's unshadowed light ([`radiance_weighted_irradiance`](super::radiance_weighted_irradiance)),
/// or V_SH(ω̄) after an SH store ([`stored_irradiance`](super::stored_irradiance)); `lit(k)`
/// is the PCF test of map k at the pixel (1 where the map holds no caster).
pub fn sun_term(
    v_sh: f32,
    sun: &SunCluster,
    directions: &[SampledDirection],
    n: Vec3,
    lit: impl Fn(usize) -> f32,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for light in &sun.lights {
        let w = directions[light.index].dir;
        let c = n.dot(w);
        if c <= 0.0 {
            continue;
        }
        sum += light.radiance * (c * (lit(light.index) - v_sh));
    }
    sum
}
