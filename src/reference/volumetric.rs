//! Ground truth for volumetric shadows from a point light: the single-scattered radiance along
//! each view ray with *exact* visibility. Wyman & Ramsey 2008 approximate this quantity on the
//! GPU (a hybrid of shadow volumes and ray marching, with Sun et al. 2005's airlight as the
//! scattering model); `VolumetricShadowPass` is measured against this reference.
//!
//! # The integral
//! A view ray o + x·ω (|ω| = 1) ends at its first surface hit or where it reaches the far plane,
//! at x = t_end. An isotropic point light of intensity I sits at s, in a homogeneous medium whose
//! scattering and extinction coefficients are both β, with the isotropic phase function 1/(4π).
//! With d(x) = |o + x·ω − s| the distance from the light, the radiance scattered towards the eye
//! is
//!
//! ```text
//! L = I · ∫₀^{t_end} V(x) · β/(4π) · e^(−β·d(x)) / d(x)² · e^(−β·x) dx,
//! ```
//!
//! where V(x) = 0 if the open segment from o + x·ω to s meets a triangle (the point is in
//! shadow) and 1 otherwise. With V ≡ 1 this is Sun et al.'s airlight
//! ([`crate::airlight::airlight`]).
//!
//! # How it is evaluated (nothing is sampled)
//! 1. **Ray end**: the nearest hit of exact Möller–Trumbore tests in f64 (both faces count),
//!    through a [`Bvh`].
//! 2. **Shadowed set**: the points shadowed by one triangle (v₀, v₁, v₂) form a convex region:
//!    the cone from s through the triangle (three half-spaces bounded by the planes through s
//!    and each edge), beyond the triangle's plane (a fourth half-space). Its intersection with
//!    the ray is one interval, found by clipping the ray's parameter against the four planes in
//!    f64. The shadowed set is the union of these intervals (sorted and merged); the BVH visits
//!    only triangles that can meet the triangle (s, o, o + t_end·ω), the union of all the
//!    segments from the ray to the light.
//! 3. **Lit parts**: V = 1 on the complement of the shadowed set in [0, t_end]; each lit interval
//!    is integrated by adaptive Gauss–Kronrod quadrature with graded breakpoints
//!    ([`airlight_physical_segment`]).
//!
//! The result is exact up to the quadrature tolerance (relative, per lit interval) and the
//! rounding of the f32 scene to f64. Triangles seen exactly edge-on from the light (the light in
//! their plane) cast no volumetric shadow: the region is flat, of measure zero.

use super::airlight::airlight_physical_segment;
use super::bvh::{Bvh, moller_trumbore, unit_ray};
use super::intervals::{merge_intervals, shadow_interval};
use crate::Error;
use crate::scene::{Camera, Medium, PointLight};
use glam::{DVec3, Vec3};

/// The largest image side [`render_inscatter`] accepts.
const MAX_SIDE: u32 = 16384;

/// A scene for the volumetric-shadow reference: a camera, one point light, a homogeneous medium
/// and a triangle soup in world space (the occluders, which also end the view rays).
#[derive(Clone, Debug, PartialEq)]
pub struct VolumetricScene {
    /// The pinhole camera ([`Camera::ray`] gives each pixel's ray).
    pub camera: Camera,
    /// The isotropic point light.
    pub light: PointLight,
    /// The medium (scattering = extinction = `beta`).
    pub medium: Medium,
    /// World-space triangles (either face blocks light and ends view rays; may be empty).
    pub triangles: Vec<[Vec3; 3]>,
}

impl VolumetricScene {
    /// Checks that every value is finite, the camera is valid, `beta >= 0` and every intensity
    /// channel is `>= 0`.
    pub fn validate(&self) -> Result<(), Error> {
        self.camera.validate()?;
        let bad = |name: &'static str, reason: String| Err(Error::InvalidArgument { name, reason });
        if !self.light.position.is_finite() {
            return bad("light.position", "must be finite".into());
        }
        let i = self.light.intensity;
        if !(i.is_finite() && i.min_element() >= 0.0) {
            return bad(
                "light.intensity",
                format!("every channel must be finite and >= 0, got {i}"),
            );
        }
        check_medium_and_triangles(&self.medium, &self.triangles)
    }
}

/// Options of [`render_inscatter`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ReferenceOptions {
    /// Relative tolerance of the quadrature over each lit interval, in [1e-14, 1). Default 1e-6.
    pub rel_tol: f64,
    /// Worker threads; 0 means one per available core. The result does not depend on it.
    pub threads: usize,
}

impl Default for ReferenceOptions {
    fn default() -> Self {
        ReferenceOptions {
            rel_tol: 1e-6,
            threads: 0,
        }
    }
}

impl ReferenceOptions {
    /// Checks that `rel_tol` lies in [1e-14, 1).
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.rel_tol >= 1e-14 && self.rel_tol < 1.0) {
            return Err(Error::InvalidArgument {
                name: "rel_tol",
                reason: format!("must be in [1e-14, 1), got {}", self.rel_tol),
            });
        }
        Ok(())
    }
}

/// The checks every volumetric reference scene shares: `beta` finite and ≥ 0, every vertex
/// finite.
pub(super) fn check_medium_and_triangles(
    medium: &Medium,
    triangles: &[[Vec3; 3]],
) -> Result<(), Error> {
    let bad = |name: &'static str, reason: String| Err(Error::InvalidArgument { name, reason });
    let beta = medium.beta;
    if !(beta.is_finite() && beta >= 0.0) {
        return bad(
            "medium.beta",
            format!("must be finite and >= 0, got {beta}"),
        );
    }
    if let Some(k) = triangles
        .iter()
        .position(|t| !t.iter().all(|v| v.is_finite()))
    {
        return bad("triangles", format!("triangle {k} has a non-finite vertex"));
    }
    Ok(())
}

/// The common start of a per-ray reference integral: the unit ray in f64 (`None` for a zero or
/// non-finite direction), where it ends (the first hit within `t_max`, NaN read as 0), and the
/// quadrature tolerance clamped to [1e-14, 0.5] (NaN read as 1e-6).
pub(super) fn ray_prologue(
    bvh: &Bvh,
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    rel_tol: f64,
) -> Option<(DVec3, DVec3, f64, f64)> {
    let (o, d) = unit_ray(origin, dir)?;
    let t_max = if t_max.is_nan() {
        0.0
    } else {
        f64::from(t_max.clamp(0.0, f32::MAX))
    };
    let rel_tol = if rel_tol.is_nan() {
        1e-6
    } else {
        rel_tol.clamp(1e-14, 0.5)
    };
    let t_end = bvh.first_hit_f64(o, d, t_max).unwrap_or(t_max);
    Some((o, d, t_end, rel_tol))
}

/// The in-scattered radiance of every pixel, and where each pixel's ray ends.
#[derive(Clone, Debug, PartialEq)]
pub struct InscatterImage {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// In-scattered radiance per pixel (RGB), row-major, row j = 0 at the top.
    pub inscatter: Vec<Vec3>,
    /// Per pixel, the distance from the eye to where its ray ends (the first surface hit, or
    /// the far plane), same layout.
    pub ray_length: Vec<f32>,
}

impl InscatterImage {
    /// The in-scattered radiance of pixel (i, j).
    pub fn at(&self, i: u32, j: u32) -> Vec3 {
        self.inscatter[(j * self.width + i) as usize]
    }
}

/// Renders the in-scattered radiance of `scene` at `width × height` (see the module docs for
/// the integral), one row at a time on `options.threads` threads. Deterministic: the result is
/// bit-identical for every thread count.
///
/// Errors: an invalid scene ([`VolumetricScene::validate`]) or options
/// ([`ReferenceOptions::validate`]), or a side outside 1..=16384.
pub fn render_inscatter(
    scene: &VolumetricScene,
    width: u32,
    height: u32,
    options: &ReferenceOptions,
) -> Result<InscatterImage, Error> {
    scene.validate()?;
    check_image_args(width, height, options)?;
    let bvh = Bvh::new(&scene.triangles);
    render_image(&scene.camera, width, height, options, |o, d, t_far| {
        inscatter_along_ray(scene, &bvh, o, d, t_far, options.rel_tol)
    })
}

/// Renders `per_ray(origin, dir, t_far)` (the radiance and the ray's end) for every pixel ray of
/// `camera` ([`Camera::ray`]), one row at a time on `options.threads` threads. Each pixel is
/// computed by the same call whichever thread runs it, so the image is bit-identical for every
/// thread count.
///
/// Errors: those of [`check_image_args`].
pub(super) fn render_image(
    camera: &Camera,
    width: u32,
    height: u32,
    options: &ReferenceOptions,
    per_ray: impl Fn(Vec3, Vec3, f32) -> (Vec3, f32) + Sync,
) -> Result<InscatterImage, Error> {
    check_image_args(width, height, options)?;
    let rows = super::parallel_rows(
        height,
        options.threads,
        |j| {
            (0..width)
                .map(|i| {
                    let (o, d, t_far) = camera.ray(i, j, width, height);
                    per_ray(o, d, t_far)
                })
                .collect::<Vec<_>>()
        },
        &|_| {},
    );
    let (inscatter, ray_length) = rows.into_iter().flatten().unzip();
    let image = InscatterImage {
        width,
        height,
        inscatter,
        ray_length,
    };
    Ok(image)
}

/// Errors for invalid `options` ([`ReferenceOptions::validate`]) or a side outside 1..=16384.
pub(super) fn check_image_args(
    width: u32,
    height: u32,
    options: &ReferenceOptions,
) -> Result<(), Error> {
    options.validate()?;
    if !(1..=MAX_SIDE).contains(&width) || !(1..=MAX_SIDE).contains(&height) {
        return Err(Error::InvalidSize(format!(
            "image sides must be in 1..={MAX_SIDE}, got {width}×{height}"
        )));
    }
    Ok(())
}

/// The in-scattered radiance along one ray, and the distance at which the ray ends: its first
/// hit in `bvh` (which must be built from `scene.triangles`) within `t_max`, or `t_max`.
///
/// `dir` is normalised here, so `t_max` and the returned end are distances from `origin`.
/// `t_max` is clamped to [0, f32::MAX] (NaN counts as 0) and `rel_tol` to [1e-14, 0.5] (NaN
/// counts as 1e-6). A non-finite ray or a zero `dir` gives (0, 0); β = 0 or a black light give
/// zero radiance without any shadow computation. Only `scene.light` and `scene.medium` are read
/// (the camera is not: the ray is given). If the ray passes exactly through the light while lit
/// the integral diverges and the radiance is +∞.
pub fn inscatter_along_ray(
    scene: &VolumetricScene,
    bvh: &Bvh,
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    rel_tol: f64,
) -> (Vec3, f32) {
    let Some((o, d, t_end, rel_tol)) = ray_prologue(bvh, origin, dir, t_max, rel_tol) else {
        return (Vec3::ZERO, 0.0);
    };
    let beta = f64::from(scene.medium.beta);
    let intensity = scene.light.intensity;
    let light = scene.light.position;
    if beta <= 0.0 || beta.is_nan() || intensity == Vec3::ZERO || t_end == 0.0 || !light.is_finite()
    {
        return (Vec3::ZERO, t_end as f32);
    }
    let light = light.as_dvec3();
    let lit = |a: f64, b: f64| airlight_physical_segment(beta, o, d, light, a, b, rel_tol);
    // Walk the merged shadowed intervals, integrating the gaps between them.
    let mut sum = 0.0;
    let mut x = 0.0;
    for (a, b) in bvh.shadowed_intervals_f64(light, o, d, t_end) {
        if a > x {
            sum += lit(x, a);
        }
        x = b;
    }
    if t_end > x {
        sum += lit(x, t_end);
    }
    let radiance = intensity.as_dvec3() * sum;
    (radiance.as_vec3(), t_end as f32)
}

/// The shadowed part of the segment origin + t·dir̂, t ∈ [0, `t_end`] (dir̂ = `dir`
/// normalised, so t is a distance), for a point light at `light` and the occluders
/// `triangles`: the set of t for which the open segment from the point to the light meets a
/// triangle. Returned as disjoint intervals, sorted, merged where they touch, each of positive
/// length and within [0, `t_end`].
///
/// Exact (up to f64 rounding of the clip planes): each triangle contributes the one interval in
/// which the ray crosses its convex shadow region (see the module docs). Every triangle is
/// visited; [`Bvh::shadowed_intervals`] gives the same set faster. A non-finite input, a zero
/// `dir` or `t_end <= 0` gives no interval.
pub fn shadowed_intervals(
    light: Vec3,
    triangles: &[[Vec3; 3]],
    origin: Vec3,
    dir: Vec3,
    t_end: f64,
) -> Vec<(f64, f64)> {
    let Some((o, d)) = unit_ray(origin, dir) else {
        return Vec::new();
    };
    if !(light.is_finite() && t_end > 0.0 && t_end.is_finite()) {
        return Vec::new();
    }
    let light = light.as_dvec3();
    let intervals = triangles
        .iter()
        .filter(|t| t.iter().all(|v| v.is_finite()))
        .filter_map(|t| shadow_interval(&t.map(|v| v.as_dvec3()), light, o, d, t_end))
        .collect();
    merge_intervals(intervals)
}

/// Whether `p` is in shadow: whether the open segment from `p` to `light` meets one of
/// `triangles` (closed triangles, either face; exact Möller–Trumbore in f64). A triangle seen
/// edge-on along the segment (the segment in its plane) does not count.
pub fn point_in_shadow(p: Vec3, light: Vec3, triangles: &[[Vec3; 3]]) -> bool {
    let (p, l) = (p.as_dvec3(), light.as_dvec3());
    let d = l - p;
    triangles.iter().any(|t| {
        moller_trumbore(p, d, &t.map(|v| v.as_dvec3())).is_some_and(|t| t > 0.0 && t < 1.0)
    })
}
