//! Lights and the medium they shine through: an isotropic point light, a square-frustum
//! spotlight (optionally textured, the seed's multi-coloured "cookies"), a directional light
//! (the sun), and the homogeneous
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

/// A directional light: parallel rays from a source at infinity (the sun), of the same
/// irradiance everywhere it is not shadowed.
///
/// # Conventions
/// `direction` is the direction the light **travels**, from the sun towards the scene (the
/// sun's forward axis, as in most engines; the sun itself lies towards `-direction`). It need
/// not be unit, but must be finite and non-zero. `irradiance` E is the irradiance on a surface
/// facing the sun, per colour channel (W/m², or any consistent unit). The light reaches the
/// fog unattenuated (no extinction on the light's side: the sun is infinitely far, and the
/// fog's own attenuation towards it is folded into E), so the in-scattered radiance of a lit
/// stretch [a, b] of an eye ray in a medium of coefficient β is `E/(4π)·(e^(−β·a) − e^(−β·b))`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// The direction the light travels (from the sun towards the scene), non-zero.
    pub direction: Vec3,
    /// Irradiance per colour channel on a surface facing the light.
    pub irradiance: Vec3,
}

impl DirectionalLight {
    /// Checks that `direction` is finite and non-zero and `irradiance` finite and ≥ 0.
    pub fn validate(&self) -> Result<(), Error> {
        let bad = |reason: String| {
            Err(Error::InvalidArgument {
                name: "directional light",
                reason,
            })
        };
        if !(self.direction.is_finite() && self.direction.length_squared() > 1e-20) {
            return bad(format!(
                "direction must be finite and non-zero, got {}",
                self.direction
            ));
        }
        if !(self.irradiance.is_finite() && self.irradiance.min_element() >= 0.0) {
            return bad(format!(
                "irradiance must be finite and ≥ 0, got {}",
                self.irradiance
            ));
        }
        Ok(())
    }

    /// The unit direction the light travels.
    pub fn unit_direction(&self) -> Vec3 {
        self.direction.normalize()
    }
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
/// radiant intensity towards p is `intensity × texture(uv) × falloff(θ)` (linear RGB, bilinear,
/// clamped to the edge; the texture factor is 1 without a texture, the falloff factor 1 without
/// a [`ConeFalloff`]), θ the angle between p − position and the light's forward axis.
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
    /// A smooth falloff of the intensity with the angle from the axis, inside the frustum
    /// (`None`: none, the frustum's full intensity up to its sides).
    pub falloff: Option<ConeFalloff>,
}

/// A spotlight's smooth cone falloff: full intensity within `inner_deg` of the light's axis,
/// none beyond `outer_deg`, and in between the smoothstep of cos θ,
/// w = t²·(3 − 2t) with t = clamp((cos θ − cos outer)/(cos inner − cos outer), 0, 1)
/// (the falloff of most engines' spotlights). The square frustum still bounds the light: an
/// outer angle beyond the frustum's half-diagonal is cut by its sides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConeFalloff {
    /// The half-angle of the fully lit cone, in degrees, in [0, `outer_deg`).
    pub inner_deg: f32,
    /// The half-angle beyond which nothing is lit, in degrees, in (0, 90).
    pub outer_deg: f32,
}

impl ConeFalloff {
    /// Checks that 0 ≤ `inner_deg` < `outer_deg` < 90 (finite).
    pub fn validate(&self) -> Result<(), Error> {
        let (i, o) = (self.inner_deg, self.outer_deg);
        if !(i.is_finite() && o.is_finite() && 0.0 <= i && i < o && o < 90.0) {
            return Err(Error::InvalidArgument {
                name: "spot light falloff",
                reason: format!("need 0 ≤ inner_deg < outer_deg < 90, got inner {i}, outer {o}"),
            });
        }
        Ok(())
    }

    /// (cos inner, cos outer), what the shaders read.
    pub fn cosines(&self) -> (f32, f32) {
        (
            self.inner_deg.to_radians().cos(),
            self.outer_deg.to_radians().cos(),
        )
    }

    /// The weight at cos θ = `cos_theta` (in f32, as the shaders compute it).
    pub fn weight(&self, cos_theta: f32) -> f32 {
        let (ci, co) = self.cosines();
        cone_weight(cos_theta, ci, co)
    }
}

/// The smoothstep w = t²·(3 − 2t), t = clamp((c − cos_outer)/(cos_inner − cos_outer), 0, 1):
/// [`ConeFalloff::weight`], spelled as the shaders spell it (no falloff: cos_inner = −1 and
/// cos_outer = −2, which give exactly 1 for every c ≥ −1).
pub(crate) fn cone_weight(c: f32, cos_inner: f32, cos_outer: f32) -> f32 {
    let t = ((c - cos_outer) / (cos_inner - cos_outer)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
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
        if let Some(falloff) = self.falloff {
            falloff.validate()?;
        }
        Ok(())
    }

    /// The falloff factor towards world point p (1 without a [`ConeFalloff`], and at the apex).
    pub fn falloff_at(&self, p: Vec3) -> f32 {
        let Some(falloff) = self.falloff else {
            return 1.0;
        };
        let d = p - self.position;
        let len = d.length();
        if len == 0.0 {
            return 1.0;
        }
        falloff.weight(d.dot(self.basis().2) / len)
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
