//! Lights and the medium they shine through: an isotropic point light, a square-frustum
//! spotlight (optionally textured, the seed's multi-coloured "cookies"), and the homogeneous
//! fog of Sun et al. 2005.
//!
//! Pure mathematics: nothing here knows about wgpu. A spotlight's texture is a
//! [`LightTexture`](super::LightTexture) (`scene/image.rs`).

use crate::Error;
use glam::Vec3;

/// An isotropic point light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PointLight {
    /// World position.
    pub position: Vec3,
    /// Radiant intensity per colour channel (W/sr, or any consistent unit).
    pub intensity: Vec3,
}

/// A spotlight whose light fills a square frustum (a pyramid with its apex at `position`),
/// optionally projecting a colour texture (multi-coloured "cookies", the seed's textured
/// spotlights). Outside the frustum it gives no light.
///
/// # Conventions
/// The frustum looks along `direction` with `up` giving the texture's "up" (neither needs to be
/// unit; `up` must not be parallel to `direction`). A point p is inside when, in the light's
/// frame (right r, up u, forward f, right-handed: r = f × u),
/// `|p_r| ≤ tan(φ/2)·p_f` and `|p_u| ≤ tan(φ/2)·p_f` with p_f > 0, φ = `fov_deg`. Its texture
/// coordinate is `uv = (½ + p_r/(2·tan(φ/2)·p_f), ½ − p_u/(2·tan(φ/2)·p_f))`: u to the right, v
/// down, so texel row 0 is the top of the projected image ([`SpotLight::texture_uv`]). The
/// radiant intensity towards p is `intensity × texture(uv)` (linear RGB, bilinear, clamped to
/// the edge), or `intensity` without a texture.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpotLight {
    /// World position (the frustum's apex).
    pub position: Vec3,
    /// The direction the light points in.
    pub direction: Vec3,
    /// The texture's up direction.
    pub up: Vec3,
    /// Full field of view of the square frustum, in degrees, in (0, 170].
    pub fov_deg: f32,
    /// Radiant intensity per colour channel, multiplied by the texture when there is one.
    pub intensity: Vec3,
}

impl SpotLight {
    /// Checks that every field is finite and consistent.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |reason: String| {
            Err(Error::InvalidArgument {
                name: "spot light",
                reason,
            })
        };
        if !(self.position.is_finite() && self.direction.is_finite() && self.up.is_finite()) {
            return bad("position, direction and up must be finite".into());
        }
        if self.direction.length_squared() < 1e-20
            || self.direction.normalize().cross(self.up).length_squared() < 1e-12
        {
            return bad("direction must be non-zero and not parallel to up".into());
        }
        if !(self.fov_deg > 0.0 && self.fov_deg <= 170.0) {
            return bad(format!("fov_deg must be in (0, 170], got {}", self.fov_deg));
        }
        if !(self.intensity.is_finite() && self.intensity.min_element() >= 0.0) {
            return bad(format!(
                "intensity must be finite and ≥ 0, got {}",
                self.intensity
            ));
        }
        Ok(())
    }

    /// The light's orthonormal frame (right, up, forward).
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let f = self.direction.normalize();
        let r = f.cross(self.up).normalize();
        (r, r.cross(f), f)
    }

    /// tan(φ/2).
    pub fn tan_half_fov(&self) -> f32 {
        (0.5 * self.fov_deg.to_radians()).tan()
    }

    /// The texture coordinate of world point p when p is inside the frustum (see the type's
    /// conventions), or `None` outside it.
    pub fn texture_uv(&self, p: Vec3) -> Option<glam::Vec2> {
        let (r, u, f) = self.basis();
        let d = p - self.position;
        let (pr, pu, pf) = (d.dot(r), d.dot(u), d.dot(f));
        let t = self.tan_half_fov();
        if !(pf > 0.0 && pr.abs() <= t * pf && pu.abs() <= t * pf) {
            return None;
        }
        Some(glam::Vec2::new(
            0.5 + pr / (2.0 * t * pf),
            0.5 - pu / (2.0 * t * pf),
        ))
    }
}

/// A homogeneous participating medium with scattering = extinction = `beta` and an isotropic
/// phase function (Sun et al. 2005's model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Scattering (= extinction) coefficient, per unit length, ≥ 0.
    pub beta: f32,
}
