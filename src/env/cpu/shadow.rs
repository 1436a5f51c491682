//! CPU twin of `shaders/env/shadow.wgsl`'s inputs: the orthographic fit of each direction's
//! shadow map to the casters, and the test of whether a caster's shadow can reach a receiver.

use glam::{DVec3, Mat4, Vec3, Vec4};

/// An orthographic shadow map's projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFit {
    /// World → clip (x, y in \[−1, 1\], depth in \[0, 1\] increasing away from the light).
    pub view_proj: Mat4,
    /// The world size of one texel (the larger of its two sides).
    pub texel: f32,
}

/// Fits an orthographic map looking along −`dir` to the points `corners` (the casters' world
/// bounding-box corners): the tight rectangle of their projection and their depth range, each
/// widened by 1% (and never thinner than 10⁻³ of the largest extent).
pub fn fit_shadow_map(dir: Vec3, corners: &[Vec3], size: u32) -> ShadowFit {
    let d = dir.normalize_or(Vec3::Y);
    let right = d.any_orthonormal_vector();
    let up = d.cross(right);
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for &p in corners {
        let q = Vec3::new(right.dot(p), up.dot(p), -d.dot(p));
        lo = lo.min(q);
        hi = hi.max(q);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        lo = Vec3::splat(-1.0);
        hi = Vec3::ONE;
    }
    let largest = (hi - lo).max_element().max(1e-6);
    let pad = (0.01 * (hi - lo)).max(Vec3::splat(1e-3 * largest));
    let (lo, hi) = (lo - pad, hi + pad);
    let ext = hi - lo;
    // Rows of the affine map q ↦ clip.
    let sx = 2.0 / ext.x;
    let sy = 2.0 / ext.y;
    let sz = 1.0 / ext.z;
    let row_x = Vec4::new(right.x * sx, right.y * sx, right.z * sx, -lo.x * sx - 1.0);
    let row_y = Vec4::new(up.x * sy, up.y * sy, up.z * sy, -lo.y * sy - 1.0);
    let row_z = Vec4::new(-d.x * sz, -d.y * sz, -d.z * sz, -lo.z * sz);
    let view_proj = Mat4::from_cols_array_2d(&[
        row_x.into(),
        row_y.into(),
        row_z.into(),
        [0.0, 0.0, 0.0, 1.0],
    ])
    .transpose();
    ShadowFit {
        view_proj,
        texel: ext.x.max(ext.y) / size.max(1) as f32,
    }
}

/// Whether a caster (bounding sphere `caster`) can shadow any point of a receiver (bounding
/// sphere `receiver`) from direction `dir`: the caster's shadow, the half-cylinder swept from
/// its sphere along −`dir`, meets the receiver's sphere.
pub fn caster_reaches(receiver: (Vec3, f32), caster: (Vec3, f32), dir: Vec3) -> bool {
    let (cr, rr) = (receiver.0.as_dvec3(), f64::from(receiver.1));
    let (cc, rc) = (caster.0.as_dvec3(), f64::from(caster.1));
    let d: DVec3 = dir.as_dvec3().normalize_or(DVec3::Y);
    let t = (-(cr - cc).dot(d)).max(0.0);
    let q = cc - t * d;
    (cr - q).length() <= rr + rc
}

/// The world bounding sphere (centre, radius) of the box `bounds` (min, max) under transform
/// `t`, and the box's eight world corners: what [`caster_reaches`] tests and
/// [`fit_shadow_map`] fits.
pub fn bounding_sphere(bounds: (Vec3, Vec3), t: &Mat4) -> (Vec3, f32, [Vec3; 8]) {
    let corners = crate::scene::box_corners(bounds).map(|c| t.transform_point3(c));
    let (mut a, mut b) = (corners[0], corners[0]);
    for c in &corners {
        a = a.min(*c);
        b = b.max(*c);
    }
    (0.5 * (a + b), 0.5 * (b - a).length(), corners)
}
