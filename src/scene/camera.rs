//! Pinhole cameras: the conventions by which a pixel becomes a ray (the references) and a
//! view and a projection matrix (the passes).
//!
//! Pure mathematics: nothing here knows about wgpu.
//!
//! # Conventions
//! Right-handed, y up. Pixel (i, j) of a `width × height` image, with j = 0 the **top** row, is
//! the ray through the centre of that pixel of a symmetric perspective frustum with vertical field
//! of view `fov_y_deg` and aspect `width / height` ([`Camera::ray`]). A ray ends at its first
//! surface hit, or at view depth `far` (so at distance `far / cos` of its angle to the view axis).
//! The GPU side uses [`Camera::view`] and [`Camera::projection`]: glam's right-handed
//! `camera::rh::view::look_at_mat4` and `camera::rh::proj::directx::perspective` (wgpu's NDC:
//! y up, depth 0 at `near` and 1 at `far`).

use crate::Error;
use glam::{Mat4, Vec3};

/// A pinhole camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// The eye position.
    pub eye: Vec3,
    /// A point the camera looks at.
    pub target: Vec3,
    /// The up direction (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_y_deg: f32,
    /// Near plane distance (view depth), > 0.
    pub near: f32,
    /// Far plane distance (view depth), > `near`: rays that hit nothing end at this view depth.
    pub far: f32,
}

impl Camera {
    /// Checks that every field is finite and consistent.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |reason: String| {
            Err(Error::InvalidArgument {
                name: "camera",
                reason,
            })
        };
        if !(self.eye.is_finite() && self.target.is_finite() && self.up.is_finite()) {
            return bad("eye, target and up must be finite".into());
        }
        let forward = self.target - self.eye;
        if forward.length_squared() < 1e-20 {
            return bad("target must differ from eye".into());
        }
        if forward.normalize().cross(self.up).length_squared() < 1e-12 {
            return bad("up must not be parallel to the view direction".into());
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 179.0) {
            return bad(format!(
                "fov_y_deg must be in (0, 179), got {}",
                self.fov_y_deg
            ));
        }
        if !(self.near > 0.0 && self.far > self.near && self.far.is_finite()) {
            return bad(format!(
                "need 0 < near < far < ∞, got near {} far {}",
                self.near, self.far
            ));
        }
        Ok(())
    }

    /// The world-to-view matrix (right-handed look-at).
    pub fn view(&self) -> Mat4 {
        glam::camera::rh::view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// The view-to-clip matrix (wgpu NDC, depth in [0, 1]).
    pub fn projection(&self, aspect: f32) -> Mat4 {
        glam::camera::rh::proj::directx::perspective(
            self.fov_y_deg.to_radians(),
            aspect,
            self.near,
            self.far,
        )
    }

    /// The orthonormal camera basis (right, up, forward), world space.
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let forward = (self.target - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        (right, up, forward)
    }

    /// The ray through the centre of pixel (i, j) (j = 0 at the top): (origin, unit direction,
    /// the distance at which it reaches view depth `far`).
    pub fn ray(&self, i: u32, j: u32, width: u32, height: u32) -> (Vec3, Vec3, f32) {
        let (right, up, forward) = self.basis();
        let tan_half = (0.5 * self.fov_y_deg.to_radians()).tan();
        let aspect = width as f32 / height as f32;
        let sx = (2.0 * (i as f32 + 0.5) / width as f32 - 1.0) * tan_half * aspect;
        let sy = (1.0 - 2.0 * (j as f32 + 0.5) / height as f32) * tan_half;
        let d = forward + sx * right + sy * up;
        let len = d.length();
        (self.eye, d / len, self.far * len)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_follow_the_conventions() {
        let cam = Camera {
            eye: Vec3::new(0.0, 2.0, 8.0),
            target: Vec3::new(0.0, 1.0, 0.0),
            up: Vec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
        };
        cam.validate().unwrap();
        // The centre of a 2×2 image's pixels are symmetric about the view axis.
        let (_, d00, _) = cam.ray(0, 0, 2, 2);
        let (_, d11, _) = cam.ray(1, 1, 2, 2);
        let (_, f, _) = (0, (cam.target - cam.eye).normalize(), 0);
        assert!(((d00 + d11).normalize() - f).length() < 1e-5);
        // j = 0 is the top row: its ray points up relative to the view axis.
        let (_, top, _) = cam.ray(0, 0, 1, 3);
        let (_, bottom, _) = cam.ray(0, 2, 1, 3);
        assert!(top.y > bottom.y);
        // The ray's end lies at view depth far, and projects to depth 1.
        let (o, d, t) = cam.ray(3, 1, 7, 5);
        let p = o + t * d;
        let clip = cam.projection(7.0 / 5.0) * cam.view() * p.extend(1.0);
        assert!((clip.z / clip.w - 1.0).abs() < 1e-4);
    }
}
