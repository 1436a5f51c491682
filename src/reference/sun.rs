//! Ground truth for volumetric shadows from a directional light (the sun): the single-scattered
//! radiance along each view ray with *exact* visibility, in closed form.
//!
//! # The integral
//! A view ray o + x·ω (|ω| = 1) ends at its first surface hit or the far plane, at x = t_end.
//! Parallel light of irradiance E travels along the unit direction l through a homogeneous
//! medium of coefficient β (scattering = extinction), isotropic phase 1/(4π), and reaches the
//! fog unattenuated ([`DirectionalLight`]). The radiance scattered towards the eye is
//!
//! ```text
//! L = E · ∫₀^{t_end} V(x) · β/(4π) · e^(−β·x) dx = E/(4π) · Σ (e^(−β·a) − e^(−β·b)),
//! ```
//!
//! the sum over the lit intervals [a, b] of the ray, V(x) = 0 where the half-line from
//! o + x·ω towards the sun (−l) meets a triangle.
//!
//! # How it is evaluated (nothing is sampled)
//! 1. **Ray end**: the nearest hit of exact Möller–Trumbore tests in f64, through a [`Bvh`].
//! 2. **Shadowed set**: the points shadowed by one triangle form a convex region, the prism
//!    swept by the triangle along +l: three half-spaces bounded by the planes through each
//!    edge parallel to l, and the far side of the triangle's plane. Its intersection with the
//!    ray is one interval, clipped in f64 ([`sun_shadow_interval`]); the shadowed set is their
//!    union (sorted and merged, the point light's machinery in `intervals.rs`). Every triangle
//!    is visited.
//! 3. **Lit parts**: the complement in [0, t_end], each integrated in closed form in f64.
//!
//! Exact up to f64 rounding. A triangle seen edge-on by the light casts no shadow.

use super::bvh::{Bvh, unit_ray};
use super::intervals::{clip_to_half_spaces, merge_intervals};
use super::volumetric::{
    InscatterImage, ReferenceOptions, check_medium_and_triangles, ray_prologue, render_image,
};
use crate::Error;
use crate::scene::{Camera, DirectionalLight, Medium};
use glam::{DVec3, Vec3};

/// A scene for the directional-light reference: a camera, the light, a homogeneous medium and
/// a triangle soup in world space (the occluders, which also end the view rays).
#[derive(Clone, Debug, PartialEq)]
pub struct SunScene {
    /// The pinhole camera ([`Camera::ray`] gives each pixel's ray).
    pub camera: Camera,
    /// The directional light.
    pub light: DirectionalLight,
    /// The medium (scattering = extinction = `beta`).
    pub medium: Medium,
    /// World-space triangles (either face blocks light and ends view rays; may be empty).
    pub triangles: Vec<[Vec3; 3]>,
}

impl SunScene {
    /// Checks the camera, the light ([`DirectionalLight::validate`]), β ≥ 0 and the vertices.
    pub fn validate(&self) -> Result<(), Error> {
        self.camera.validate()?;
        self.light.validate()?;
        check_medium_and_triangles(&self.medium, &self.triangles)
    }
}

/// The interval of t ∈ [0, `t_end`] in which o + t·d (d unit) lies in the shadow of `tri` for
/// parallel light travelling along the unit direction `l`, if it has positive length: the
/// prism {p + λ·l : p in the triangle, λ > 0}, the intersection of four half-spaces, each
/// linear in t (no division by zero, no NaN). A degenerate triangle, or one seen edge-on by the
/// light (|n·l| ≤ 1e-12·|n|), casts a shadow of measure zero: `None`.
pub fn sun_shadow_interval(
    tri: &[DVec3; 3],
    l: DVec3,
    o: DVec3,
    d: DVec3,
    t_end: f64,
) -> Option<(f64, f64)> {
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    let n_len = n.length();
    let nl = n.dot(l);
    if !(n_len > 0.0 && nl.abs() > 1e-12 * n_len) {
        return None;
    }
    // (normal m, a point on the plane): inside ⇔ m·(q − p) ≥ 0, m turned towards the inside.
    let edge = |k: usize| {
        let (a, b, c) = (tri[k], tri[(k + 1) % 3], tri[(k + 2) % 3]);
        let m = (b - a).cross(l);
        (if m.dot(c - a) < 0.0 { -m } else { m }, a)
    };
    let planes = [edge(0), edge(1), edge(2), (nl.signum() * n, tri[0])];
    clip_to_half_spaces(o, d, t_end, planes)
}

/// The shadowed part of origin + t·dir̂, t ∈ [0, `t_end`], for parallel light travelling along
/// `direction` through `triangles`: disjoint intervals, sorted and merged. A non-finite input,
/// a zero vector or `t_end <= 0` gives none.
pub fn sun_shadowed_intervals(
    direction: Vec3,
    triangles: &[[Vec3; 3]],
    origin: Vec3,
    dir: Vec3,
    t_end: f64,
) -> Vec<(f64, f64)> {
    let Some((o, d)) = unit_ray(origin, dir) else {
        return Vec::new();
    };
    let l = direction.as_dvec3().normalize_or_zero();
    if l == DVec3::ZERO || !l.is_finite() || !(t_end > 0.0 && t_end.is_finite()) {
        return Vec::new();
    }
    let intervals = triangles
        .iter()
        .filter(|t| t.iter().all(|v| v.is_finite()))
        .filter_map(|t| sun_shadow_interval(&t.map(|v| v.as_dvec3()), l, o, d, t_end))
        .collect();
    merge_intervals(intervals)
}

/// The in-scattered radiance along one ray and where it ends (its first hit in `bvh`, built
/// from `scene.triangles`, within `t_max`). `dir` is normalised here; `t_max` is clamped to
/// [0, f32::MAX] (NaN: 0). A non-finite ray or a zero `dir` gives (0, 0).
pub fn sun_inscatter_along_ray(
    scene: &SunScene,
    bvh: &Bvh,
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
) -> (Vec3, f32) {
    let Some((_, _, t_end, _)) = ray_prologue(bvh, origin, dir, t_max, 1e-6) else {
        return (Vec3::ZERO, 0.0);
    };
    let beta = f64::from(scene.medium.beta);
    let e = scene.light.irradiance;
    if beta <= 0.0 || beta.is_nan() || e == Vec3::ZERO || t_end == 0.0 {
        return (Vec3::ZERO, t_end as f32);
    }
    // e^(−β·a) − e^(−β·b), without cancellation.
    let lit = |a: f64, b: f64| (-beta * a).exp() * -(-beta * (b - a)).exp_m1();
    let mut sum = 0.0;
    let mut x = 0.0;
    for (a, b) in
        sun_shadowed_intervals(scene.light.direction, &scene.triangles, origin, dir, t_end)
    {
        if a > x {
            sum += lit(x, a);
        }
        x = b;
    }
    if t_end > x {
        sum += lit(x, t_end);
    }
    let radiance = e.as_dvec3() * (sum / (4.0 * std::f64::consts::PI));
    (radiance.as_vec3(), t_end as f32)
}

/// Renders the in-scattered radiance of `scene` at `width × height` (see the module docs),
/// one row at a time on `options.threads` threads (`options.rel_tol` is unused: the integral
/// is closed form). Deterministic for every thread count.
///
/// Errors: an invalid scene ([`SunScene::validate`]) or options, or a side outside 1..=16384.
pub fn render_sun_inscatter(
    scene: &SunScene,
    width: u32,
    height: u32,
    options: &ReferenceOptions,
) -> Result<InscatterImage, Error> {
    scene.validate()?;
    let bvh = Bvh::new(&scene.triangles);
    render_image(&scene.camera, width, height, options, |o, d, t_far| {
        sun_inscatter_along_ray(scene, &bvh, o, d, t_far)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_triangle_shadows_the_prism_below_it() {
        // Light straight down; a triangle at y = 1 spanning x ∈ [−1, 1] at z = 0; a ray along
        // x at y = 0.5, z = 0 is shadowed where |x| ≤ 1 (x from −5: t ∈ [4, 6]).
        let tri = [
            DVec3::new(-1.0, 1.0, -1.0),
            DVec3::new(1.0, 1.0, -1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        let o = DVec3::new(-5.0, 0.5, -0.5);
        let iv = sun_shadow_interval(&tri, DVec3::NEG_Y, o, DVec3::X, 10.0).unwrap();
        assert!(
            (iv.0 - 4.25).abs() < 1e-12 && (iv.1 - 5.75).abs() < 1e-12,
            "{iv:?}"
        );
        // Above the triangle: lit. Light parallel to the triangle: no shadow.
        let above = DVec3::new(-5.0, 1.5, -0.5);
        assert_eq!(
            sun_shadow_interval(&tri, DVec3::NEG_Y, above, DVec3::X, 10.0),
            None
        );
        assert_eq!(sun_shadow_interval(&tri, DVec3::X, o, DVec3::X, 10.0), None);
        // Winding does not matter.
        let flipped = [tri[0], tri[2], tri[1]];
        assert_eq!(
            sun_shadow_interval(&flipped, DVec3::NEG_Y, o, DVec3::X, 10.0),
            Some(iv)
        );
    }
}
