//! The BRDFs of opaque surfaces lit by an environment map (Lambert, normalised Phong, GGX
//! over a diffuse base), as the image-based-lighting ground truth and the GPU pass define them.
//!
//! Pure mathematics: nothing here knows about wgpu.

use crate::Error;
use glam::Vec3;

/// The BRDF of an opaque surface lit by an environment map (Colbert & Křivánek's second
/// technique), as the image-based-lighting ground truth ([`crate::reference::EnvScene`]) and
/// the GPU pass define it.
///
/// # Conventions
/// [`brdf`](Material::brdf)`(n, ωi, ωo)` takes the unit normal n, the direction towards the
/// light ωi and the direction towards the viewer ωo, both pointing away from the surface. It is
/// **zero unless n·ωi > 0 and n·ωo > 0** (no transmission, no light from behind). Each variant
/// below gives f for that case; Y(c) = 0.2126 c.r + 0.7152 c.g + 0.0722 c.b is luminance, used
/// only by the references' lobe choice.
///
/// Ranges ([`validate`](Material::validate)): `albedo`, `specular` and `f0` in \[0, 1\] per
/// channel, `exponent` ≥ 0, `roughness` in \[0.01, 1\]. They do not enforce energy
/// conservation (Phong with albedo + specular > 1 can reflect more than it receives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Material {
    /// Lambertian: f = albedo/π.
    Lambert {
        /// Diffuse reflectance ρ (f = ρ/π), per channel in \[0, 1\].
        albedo: Vec3,
    },
    /// Energy-normalised modified Phong (GPU Gems 3 ch. 20 shades with Phong):
    /// f = albedo/π + specular·(e + 2)/(2π)·max(0, r·ωi)^e, with r = 2(n·ωo)n − ωo the mirror
    /// reflection of ωo about n and e = `exponent`. The lobe is 0 wherever r·ωi ≤ 0, also for
    /// e = 0 (where it is specular/π on the half-space r·ωi > 0). At normal view the lobe
    /// reflects exactly `specular`: ∫ (e + 2)/(2π)·cos^e θ·cos θ dω = 1 over the hemisphere.
    Phong {
        /// Diffuse reflectance, per channel in \[0, 1\].
        albedo: Vec3,
        /// Specular reflectance (the lobe's weight), per channel in \[0, 1\].
        specular: Vec3,
        /// The Phong exponent e ≥ 0 (larger is sharper).
        exponent: f32,
    },
    /// A diffuse base under a GGX microfacet specular layer:
    /// f = albedo/π·(1 − F) + D·G·F/(4·(n·ωi)(n·ωo)), with h = (ωi + ωo)/|ωi + ωo|,
    /// α = roughness²,
    /// * D = α²/(π·((n·h)²(α² − 1) + 1)²) (GGX / Trowbridge–Reitz),
    /// * G = 1/(1 + Λ(ωi) + Λ(ωo)), Λ(ω) = (√(1 + α²·tan²θ_ω) − 1)/2 (Smith, height-correlated),
    /// * F = f0 + (1 − f0)·(1 − ωi·h)⁵ (Schlick), the same F in both terms.
    ///
    /// Evaluated in the equivalent, cancellation-free form D·F·V with
    /// V = G/(4(n·ωi)(n·ωo)) = ½/((n·ωi)·√((n·ωo)²(1 − α²) + α²) + (n·ωo)·√((n·ωi)²(1 − α²) + α²))
    /// and D written with sin²θ_h = |n × h|², in f64.
    Ggx {
        /// Diffuse reflectance of the base, per channel in \[0, 1\].
        albedo: Vec3,
        /// Specular reflectance at normal incidence (Schlick's F0), per channel in \[0, 1\].
        f0: Vec3,
        /// Perceptual roughness in \[0.01, 1\]; α = roughness².
        roughness: f32,
    },
}

impl Material {
    /// Checks the documented ranges: every colour finite and in \[0, 1\] per channel,
    /// `exponent` finite and ≥ 0, `roughness` in \[0.01, 1\].
    pub fn validate(&self) -> Result<(), Error> {
        let colour = |name: &'static str, c: Vec3| {
            if c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0 {
                Ok(())
            } else {
                Err(Error::InvalidArgument {
                    name,
                    reason: format!("every channel must be in [0, 1], got {c}"),
                })
            }
        };
        match *self {
            Material::Lambert { albedo } => colour("albedo", albedo),
            Material::Phong {
                albedo,
                specular,
                exponent,
            } => {
                colour("albedo", albedo)?;
                colour("specular", specular)?;
                if !(exponent.is_finite() && exponent >= 0.0) {
                    return Err(Error::InvalidArgument {
                        name: "exponent",
                        reason: format!("must be finite and ≥ 0, got {exponent}"),
                    });
                }
                Ok(())
            }
            Material::Ggx {
                albedo,
                f0,
                roughness,
            } => {
                colour("albedo", albedo)?;
                colour("f0", f0)?;
                if !(0.01..=1.0).contains(&roughness) {
                    return Err(Error::InvalidArgument {
                        name: "roughness",
                        reason: format!("must be in [0.01, 1], got {roughness}"),
                    });
                }
                Ok(())
            }
        }
    }

    /// The BRDF f(ωi, ωo) per colour channel (per steradian), as documented on each variant:
    /// `n`, `wi` (towards the light) and `wo` (towards the viewer) are normalised here; zero
    /// unless n·ωi > 0 and n·ωo > 0, or if a vector is zero or not finite. Computed in f64;
    /// a value beyond f32's range (a sharp lobe at grazing angles, where f·(n·ωi) is still
    /// small) saturates at `f32::MAX`.
    pub fn brdf(&self, n: Vec3, wi: Vec3, wo: Vec3) -> Vec3 {
        self.brdf_f64(n.as_dvec3(), wi.as_dvec3(), wo.as_dvec3())
            .min(glam::DVec3::splat(f64::from(f32::MAX)))
            .as_vec3()
    }

    /// [`Material::brdf`] in f64.
    pub(crate) fn brdf_f64(&self, n: glam::DVec3, wi: glam::DVec3, wo: glam::DVec3) -> glam::DVec3 {
        use glam::DVec3;
        use std::f64::consts::PI;
        let (n, wi, wo) = (
            n.normalize_or_zero(),
            wi.normalize_or_zero(),
            wo.normalize_or_zero(),
        );
        let (cos_i, cos_o) = (n.dot(wi), n.dot(wo));
        if !(cos_i > 0.0 && cos_o > 0.0) {
            return DVec3::ZERO;
        }
        match *self {
            Material::Lambert { albedo } => albedo.as_dvec3() / PI,
            Material::Phong {
                albedo,
                specular,
                exponent,
            } => {
                let e = f64::from(exponent);
                let c = (2.0 * cos_o * n - wo).dot(wi);
                let lobe = if c > 0.0 {
                    (e + 2.0) / (2.0 * PI) * c.powf(e)
                } else {
                    0.0
                };
                albedo.as_dvec3() / PI + specular.as_dvec3() * lobe
            }
            Material::Ggx {
                albedo,
                f0,
                roughness,
            } => {
                let alpha = f64::from(roughness) * f64::from(roughness);
                let a2 = alpha * alpha;
                let h = (wi + wo).normalize();
                // D = α²/(π((n·h)²(α² − 1) + 1)²) = α²/(π((n·h)²α² + sin²θ_h)²).
                let cos_h = n.dot(h);
                let sin2_h = n.cross(h).length_squared();
                let denom = cos_h * cos_h * a2 + sin2_h;
                let d = a2 / (PI * denom * denom);
                // V = G/(4(n·ωi)(n·ωo)), Smith height-correlated.
                let v = 0.5
                    / (cos_i * (cos_o * cos_o * (1.0 - a2) + a2).sqrt()
                        + cos_o * (cos_i * cos_i * (1.0 - a2) + a2).sqrt());
                let f0 = f0.as_dvec3();
                let fresnel = f0 + (DVec3::ONE - f0) * (1.0 - wi.dot(h).clamp(0.0, 1.0)).powi(5);
                albedo.as_dvec3() / PI * (DVec3::ONE - fresnel) + fresnel * (d * v)
            }
        }
    }
}
