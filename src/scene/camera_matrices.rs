//! An engine's camera as its view and projection matrices ([`CameraMatrices`]), its depth
//! convention ([`DepthConvention`]), and the camera a frame names ([`FrameCamera`]: these
//! matrices, or a [`Camera`] look-at helper turned into them).
//!
//! Pure mathematics: nothing here knows about wgpu.
//!
//! # What is accepted
//! Any right-handed pinhole perspective in wgpu's clip space (depth in [0, 1]): standard depth
//! (0 at near, compare `Less`) or reverse-Z (1 at near, compare `Greater`), a finite or an
//! infinite far plane, off-axis (an asymmetric frustum) and jittered for TAA (a sub-pixel
//! offset in the projection's third column). Written out, the projection must be, up to one
//! positive scale,
//!
//! ```text
//! | A  0  C  0 |     A, B > 0: the focal lengths; C, D: the off-axis offset and jitter (NDC)
//! | 0  B  D  0 |     a, b: the depth mapping, depth = −a + b / s at view depth s
//! | 0  0  a  b |
//! | 0  0 −1  0 |     clip w = view depth (the camera looks down −z)
//! ```
//!
//! and the view a rigid transform (rotation and translation). Orthographic projections, left-
//! handed ones (clip w = +z) and views with scale or shear are an [`Error`].
//!
//! # How the passes read it
//! The depth convention is **stated** by the caller and **checked** against the projection:
//! stating [`DepthConvention::Standard`] for a reverse-Z projection is an error, not a silent
//! flip. From the matrices, once per frame on the CPU:
//! - the eye and the view's unit axes from the inverse view;
//! - the ray through NDC (x, y), per unit view depth: `forward + (x + C)/A · right + (y + D)/B
//!   · up` ([`CameraMatrices::ray_direction`]), the same line as the inverse view-projection
//!   unprojects to ([`CameraMatrices::world_position`]);
//! - the view depth s of a depth value d: 1/s is linear in d for every accepted projection,
//!   1/s = (d + a)/b ([`CameraMatrices::view_depth`]), clamped to [`CameraMatrices::far`], the
//!   view depth at which rays that hit nothing end (the far plane, or the caller's distance for
//!   an infinite projection).

use super::Camera;
use crate::Error;
use glam::{Mat4, Vec2, Vec3, Vec4};

/// Which depth value the near plane has, and so which compare function keeps the nearer
/// surface.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum DepthConvention {
    /// Depth 0 at the near plane, 1 at the far plane (or at infinity): compare `Less`, clear
    /// to 1. [`Camera::projection`]'s convention.
    #[default]
    Standard,
    /// Reverse-Z: depth 1 at the near plane, 0 at the far plane (or at infinity): compare
    /// `Greater`, clear to 0. Bevy's and most engines' convention.
    Reverse,
}

impl DepthConvention {
    /// The depth value of the near plane (0 or 1).
    pub fn near_value(self) -> f32 {
        match self {
            DepthConvention::Standard => 0.0,
            DepthConvention::Reverse => 1.0,
        }
    }

    /// The depth value of the far plane, which is also the value a depth buffer is cleared to
    /// (1 or 0).
    pub fn far_value(self) -> f32 {
        1.0 - self.near_value()
    }

    /// Whether depth value `a` is nearer the eye than `b` (the depth test: `Less` or
    /// `Greater`).
    pub fn nearer(self, a: f32, b: f32) -> bool {
        match self {
            DepthConvention::Standard => a < b,
            DepthConvention::Reverse => a > b,
        }
    }
}

/// A camera given as a view and a projection matrix, checked and with what the passes derive
/// from it (module docs: what is accepted and how it is read).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraMatrices {
    view: Mat4,
    projection: Mat4,
    depth: DepthConvention,
    far: f32,
    eye: Vec3,
    axes: [Vec3; 3],
    focal: Vec2,
    offset: Vec2,
    depth_map: Vec2,
    near: f32,
}

/// The largest relative size of the entries a pinhole projection must have at 0, and of the
/// view's departure from a rigid transform.
const TOLERANCE: f32 = 1e-4;

fn invalid(reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name: "camera",
        reason: reason.into(),
    }
}

impl CameraMatrices {
    /// A camera from an engine's `view` (world → view) and `projection` (view → clip) with the
    /// stated depth convention. `far`: the view depth at which rays that hit nothing end (the
    /// fog's extent); `None` takes the projection's far plane, and is an error for an infinite
    /// one. A `far` beyond a finite far plane is clamped to it.
    ///
    /// Errors: non-finite or non-invertible matrices, a view that is not rigid, a projection
    /// that is not a right-handed pinhole perspective (module docs), one whose depth runs the
    /// other way from `depth`, a non-positive near plane, or a `far` that is not finite and
    /// beyond the near plane.
    pub fn new(
        view: Mat4,
        projection: Mat4,
        depth: DepthConvention,
        far: Option<f32>,
    ) -> Result<CameraMatrices, Error> {
        if !(view.is_finite() && projection.is_finite()) {
            return Err(invalid("view and projection must be finite"));
        }
        let det = view.determinant();
        if !(det.is_finite() && det.abs() > 1e-12) {
            return Err(invalid(format!(
                "the view is not invertible (determinant {det})"
            )));
        }
        let r = Mat4::from_mat3(glam::Mat3::from_mat4(view));
        let gram = r.transpose() * r;
        if !gram.abs_diff_eq(Mat4::IDENTITY, TOLERANCE) || det < 0.0 {
            return Err(invalid(
                "the view must be a rigid transform (a rotation and a translation)",
            ));
        }
        let pdet = projection.determinant();
        if !(pdet.is_finite() && pdet.abs() > 1e-30) {
            return Err(invalid(format!(
                "the projection is not invertible (determinant {pdet})"
            )));
        }
        let w_row = projection.row(3);
        let k = -w_row.z;
        let scale = projection.row(0).abs().max_element().max(k.abs());
        let zero = |x: f32| x.abs() <= TOLERANCE * scale;
        if !(k > 0.0 && zero(w_row.x) && zero(w_row.y) && zero(w_row.w)) {
            return Err(invalid(
                "the projection must be a right-handed perspective: clip w = −view z \
                 (orthographic and left-handed projections are not supported)",
            ));
        }
        let p = projection * (1.0 / k);
        let (r0, r1, r2) = (p.row(0), p.row(1), p.row(2));
        let zero = |x: f32| x.abs() <= TOLERANCE * p.row(0).abs().max_element().max(1.0);
        let focal_lengths_positive = r0.x > 0.0 && r1.y > 0.0;
        let pinhole_xy = zero(r0.y) && zero(r0.w) && zero(r1.x) && zero(r1.w);
        let depth_of_z_only = zero(r2.x) && zero(r2.y);
        if !(focal_lengths_positive && pinhole_xy && depth_of_z_only) {
            return Err(invalid(
                "the projection must be a pinhole perspective: positive focal lengths, no \
                 shear, no translation in x or y, depth independent of x and y",
            ));
        }
        let m = Self::derive(view, p, depth, f32::INFINITY);
        // 1/s = (d + a)/b at the near value must be a positive view depth, and the far value
        // farther (or at infinity: 1/s = 0).
        let inv_near = m.inverse_view_depth(depth.near_value());
        let inv_far = m.inverse_view_depth(depth.far_value());
        if !(inv_near.is_finite() && inv_near > 0.0 && m.near.is_finite()) {
            return Err(invalid(format!(
                "the projection puts no positive near plane at depth {} ({:?} depth); is its \
                 depth convention the other one?",
                depth.near_value(),
                depth
            )));
        }
        let infinite = inv_far <= inv_near * 1e-7;
        if !infinite && inv_far >= inv_near {
            return Err(invalid(format!(
                "the projection's depth runs the other way from {depth:?}: depth {} is nearer \
                 than depth {}",
                depth.far_value(),
                depth.near_value()
            )));
        }
        let plane = if infinite {
            f32::INFINITY
        } else {
            1.0 / inv_far
        };
        let far = match far {
            Some(f) if f.is_finite() && f > m.near => f.min(plane),
            Some(f) => {
                return Err(invalid(format!(
                    "far must be finite and beyond the near plane {}, got {f}",
                    m.near
                )));
            }
            None if infinite => {
                return Err(invalid(
                    "an infinite projection needs `far`: the view depth at which rays that \
                     hit nothing end",
                ));
            }
            None => plane,
        };
        Ok(CameraMatrices { far, ..m })
    }

    /// The matrices of a look-at `camera` for targets of aspect `aspect` (width / height):
    /// [`Camera::view`] and [`Camera::projection`], standard depth, rays ending at
    /// `camera.far`. Errors: an invalid camera ([`Camera::validate`]) or aspect.
    pub fn from_look_at(camera: &Camera, aspect: f32) -> Result<CameraMatrices, Error> {
        camera.validate()?;
        if !(aspect.is_finite() && aspect > 0.0) {
            return Err(invalid(format!(
                "aspect must be finite and > 0, got {aspect}"
            )));
        }
        CameraMatrices::new(
            camera.view(),
            camera.projection(aspect),
            DepthConvention::Standard,
            Some(camera.far),
        )
    }

    /// The derived quantities, unchecked (the projection already divided by its w scale).
    fn derive(view: Mat4, p: Mat4, depth: DepthConvention, far: f32) -> CameraMatrices {
        let inv = view.inverse();
        let axes = [
            inv.x_axis.truncate(),
            inv.y_axis.truncate(),
            -inv.z_axis.truncate(),
        ];
        let (r0, r1, r2) = (p.row(0), p.row(1), p.row(2));
        let depth_map = Vec2::new(r2.z, r2.w);
        let mut m = CameraMatrices {
            view,
            projection: p,
            depth,
            far,
            eye: inv.w_axis.truncate(),
            axes,
            focal: Vec2::new(r0.x, r1.y),
            offset: Vec2::new(r0.z, r1.z),
            depth_map,
            near: 0.0,
        };
        m.near = 1.0 / m.inverse_view_depth(depth.near_value());
        m
    }

    /// With the projection multiplied by a sub-pixel translation of `pixels` (x right, y down)
    /// in targets of `size`: TAA's jitter. The rays move with it; the depth mapping does not.
    pub fn jittered(&self, pixels: Vec2, size: (u32, u32)) -> CameraMatrices {
        let t = Mat4::from_translation(Vec3::new(
            2.0 * pixels.x / size.0 as f32,
            -2.0 * pixels.y / size.1 as f32,
            0.0,
        ));
        Self::derive(self.view, t * self.projection, self.depth, self.far)
    }

    /// World → view.
    pub fn view(&self) -> Mat4 {
        self.view
    }

    /// View → clip, scaled so that clip w is the view depth.
    pub fn projection(&self) -> Mat4 {
        self.projection
    }

    /// World → clip.
    pub fn view_proj(&self) -> Mat4 {
        self.projection * self.view
    }

    /// Clip → world: the inverse view-projection.
    pub fn inverse_view_proj(&self) -> Mat4 {
        self.view_proj().inverse()
    }

    /// The stated (and checked) depth convention.
    pub fn depth_convention(&self) -> DepthConvention {
        self.depth
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        self.eye
    }

    /// The view's unit axes in world space: (right, up, forward).
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        (self.axes[0], self.axes[1], self.axes[2])
    }

    /// The near plane's view depth.
    pub fn near(&self) -> f32 {
        self.near
    }

    /// The view depth at which rays that hit nothing end.
    pub fn far(&self) -> f32 {
        self.far
    }

    /// The off-axis offset and jitter (C, D) and the focal lengths (A, B) of the projection
    /// (module docs): the ray through NDC (x, y) runs along
    /// `forward + (x + C)/A · right + (y + D)/B · up`.
    pub fn ndc_offset_and_focal(&self) -> (Vec2, Vec2) {
        (self.offset, self.focal)
    }

    /// The ray through NDC `ndc` per unit view depth (so its length is the ray length per unit
    /// view depth).
    pub fn ray_direction(&self, ndc: Vec2) -> Vec3 {
        let [r, u, f] = self.axes;
        let s = (ndc + self.offset) / self.focal;
        f + s.x * r + s.y * u
    }

    /// 1 / view depth of depth value `depth` (linear in it): (d + a) / b.
    pub fn inverse_view_depth(&self, depth: f32) -> f32 {
        (depth + self.depth_map.x) / self.depth_map.y
    }

    /// The slope of [`CameraMatrices::inverse_view_depth`] per unit depth, 1/b: negative for
    /// standard depth, positive for reverse-Z.
    pub fn inverse_depth_slope(&self) -> f32 {
        1.0 / self.depth_map.y
    }

    /// The view depth of depth value `depth`, at most [`CameraMatrices::far`].
    pub fn view_depth(&self, depth: f32) -> f32 {
        let inv = self.inverse_view_depth(depth);
        if inv <= 1.0 / self.far {
            self.far
        } else {
            1.0 / inv
        }
    }

    /// The world position at NDC `ndc` and depth value `depth`, through the inverse
    /// view-projection (not clamped to `far`).
    pub fn world_position(&self, ndc: Vec2, depth: f32) -> Vec3 {
        let h = self.inverse_view_proj() * Vec4::new(ndc.x, ndc.y, depth, 1.0);
        h.truncate() / h.w
    }

    /// The rays through the view's four NDC corners, per unit view depth, counter-clockwise
    /// from (−1, −1).
    pub fn corner_directions(&self) -> [Vec3; 4] {
        [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .map(|(x, y)| self.ray_direction(Vec2::new(x, y)))
    }

    /// The longest ray per unit view depth over the view (at a corner): rays never exceed
    /// `far` times it.
    pub fn max_ray_stretch(&self) -> f32 {
        self.corner_directions()
            .iter()
            .map(|d| d.length())
            .fold(1.0, f32::max)
    }
}

/// The camera a frame was rendered with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FrameCamera {
    /// A look-at camera with [`Camera::projection`] at the frame's aspect: standard depth.
    LookAt(Camera),
    /// An engine's matrices.
    Matrices(CameraMatrices),
}

impl From<Camera> for FrameCamera {
    fn from(camera: Camera) -> Self {
        FrameCamera::LookAt(camera)
    }
}

impl From<CameraMatrices> for FrameCamera {
    fn from(camera: CameraMatrices) -> Self {
        FrameCamera::Matrices(camera)
    }
}

impl FrameCamera {
    /// The matrices at aspect `aspect` (width / height; a look-at camera's projection depends
    /// on it). Errors: an invalid look-at camera or aspect.
    pub fn matrices(&self, aspect: f32) -> Result<CameraMatrices, Error> {
        match self {
            FrameCamera::LookAt(c) => CameraMatrices::from_look_at(c, aspect),
            FrameCamera::Matrices(m) => Ok(*m),
        }
    }

    /// The matrices of a camera already checked by [`FrameCamera::matrices`], recomputed
    /// without the checks.
    pub(crate) fn resolved(&self, aspect: f32) -> CameraMatrices {
        match self {
            FrameCamera::LookAt(c) => CameraMatrices::derive(
                c.view(),
                c.projection(aspect),
                DepthConvention::Standard,
                c.far,
            ),
            FrameCamera::Matrices(m) => *m,
        }
    }

    /// The eye position.
    pub fn eye(&self) -> Vec3 {
        match self {
            FrameCamera::LookAt(c) => c.eye,
            FrameCamera::Matrices(m) => m.eye,
        }
    }

    /// The view's unit axes in world space: (right, up, forward).
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        match self {
            FrameCamera::LookAt(c) => c.basis(),
            FrameCamera::Matrices(m) => m.basis(),
        }
    }

    /// The depth convention the caller's depth buffer uses.
    pub fn depth_convention(&self) -> DepthConvention {
        match self {
            FrameCamera::LookAt(_) => DepthConvention::Standard,
            FrameCamera::Matrices(m) => m.depth,
        }
    }
}

#[cfg(test)]
mod tests;
