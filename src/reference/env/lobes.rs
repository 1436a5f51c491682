//! BRDF sampling for the reference estimator: the mixture of a diffuse (cosine) lobe and a
//! specular lobe (Phong about the mirror direction, or GGX visible normals), the probability of
//! each, and the mixture's density per steradian.

use crate::scene::Material;
use glam::{DVec2, DVec3, Vec3};
use std::f64::consts::PI;

/// The BRDF-sampling distribution at one point: a diffuse (cosine) lobe and a specular lobe,
/// the latter chosen with probability `p_spec`.
pub(super) struct Lobes {
    n: DVec3,
    /// Tangent and bitangent completing n to an orthonormal frame.
    frame: (DVec3, DVec3),
    wo: DVec3,
    p_spec: f64,
    specular: Specular,
}

/// The specular lobe to sample.
enum Specular {
    None,
    /// (e + 1)/(2π)·max(0, r·ω)^e around the mirror direction r.
    Phong {
        r: DVec3,
        exponent: f64,
    },
    /// GGX visible normals with α = roughness².
    Ggx {
        alpha: f64,
    },
}

impl Lobes {
    pub(super) fn new(material: &Material, n: DVec3, wo: DVec3) -> Lobes {
        let cos_o = n.dot(wo);
        let (p_spec, specular) = match *material {
            Material::Lambert { .. } => (0.0, Specular::None),
            Material::Phong {
                albedo,
                specular,
                exponent,
            } => {
                let (s, d) = (luminance(specular.as_dvec3()), luminance(albedo.as_dvec3()));
                let lobe = Specular::Phong {
                    r: (2.0 * cos_o * n - wo).normalize(),
                    exponent: f64::from(exponent),
                };
                (lobe_probability(s, d), lobe)
            }
            Material::Ggx {
                albedo,
                f0,
                roughness,
            } => {
                let f0 = f0.as_dvec3();
                let fresnel = f0 + (DVec3::ONE - f0) * (1.0 - cos_o.clamp(0.0, 1.0)).powi(5);
                let s = luminance(fresnel);
                let d = luminance(albedo.as_dvec3()) * (1.0 - s);
                // The GGX lobe is never identically zero (F > 0 away from ωi·h = 1).
                let p = if albedo == Vec3::ZERO {
                    1.0
                } else {
                    lobe_probability(s.max(f64::MIN_POSITIVE), d)
                };
                let alpha = f64::from(roughness) * f64::from(roughness);
                (p, Specular::Ggx { alpha })
            }
        };
        Lobes {
            n,
            frame: orthonormal_basis(n),
            wo,
            p_spec,
            specular,
        }
    }

    /// The local frame's coordinates of world direction `w` (z along n).
    fn to_local(&self, w: DVec3) -> DVec3 {
        DVec3::new(w.dot(self.frame.0), w.dot(self.frame.1), w.dot(self.n))
    }

    fn to_world(&self, v: DVec3) -> DVec3 {
        v.x * self.frame.0 + v.y * self.frame.1 + v.z * self.n
    }

    /// A direction from the mixture, from u ∈ \[0,1)²: u.x < p_spec picks the specular lobe
    /// and is stretched back to \[0, 1). `None` where the lobe gives no direction.
    pub(super) fn sample(&self, u: DVec2) -> Option<DVec3> {
        let below_one = 1.0 - f64::EPSILON / 2.0;
        if u.x < self.p_spec {
            let u = DVec2::new((u.x / self.p_spec).min(below_one), u.y);
            match self.specular {
                Specular::None => None,
                Specular::Phong { r, exponent } => {
                    // cos α = (1 − u₁)^(1/(e+1)) > 0: density (e + 1)/(2π)·cos^e α about r.
                    let cos_a = (1.0 - u.x).powf(1.0 / (exponent + 1.0));
                    let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                    let (s, c) = (2.0 * PI * u.y).sin_cos();
                    let (t, b) = orthonormal_basis(r);
                    Some((sin_a * c * t + sin_a * s * b + cos_a * r).normalize())
                }
                Specular::Ggx { alpha } => {
                    let m = sample_ggx_vnd(self.to_local(self.wo), alpha, u)?;
                    let m = self.to_world(m);
                    let w = 2.0 * self.wo.dot(m) * m - self.wo;
                    Some(w.normalize_or_zero()).filter(|w| *w != DVec3::ZERO)
                }
            }
        } else {
            let u = DVec2::new(
                ((u.x - self.p_spec) / (1.0 - self.p_spec)).min(below_one),
                u.y,
            );
            // Malley: uniform on the disc, lifted to the hemisphere; density cos θ/π.
            let r = u.x.sqrt();
            let (s, c) = (2.0 * PI * u.y).sin_cos();
            let local = DVec3::new(r * c, r * s, (1.0 - u.x).max(0.0).sqrt());
            Some(self.to_world(local).normalize())
        }
    }

    /// The mixture's density per steradian at unit direction `w` (the whole sphere: directions
    /// below the surface that a lobe can produce count too).
    pub(super) fn pdf(&self, w: DVec3) -> f64 {
        let diffuse = w.dot(self.n).max(0.0) / PI;
        let lobe = match self.specular {
            Specular::None => 0.0,
            Specular::Phong { r, exponent } => {
                let c = r.dot(w);
                if c > 0.0 {
                    (exponent + 1.0) / (2.0 * PI) * c.powf(exponent)
                } else {
                    0.0
                }
            }
            Specular::Ggx { alpha } => self.ggx_pdf(w, alpha),
        };
        (1.0 - self.p_spec) * diffuse + self.p_spec * lobe
    }

    /// The density of reflecting ωo about a visible normal h: D_ωo(h)/(4·ωo·h) with
    /// D_ωo(h) = G₁(ωo)·max(0, ωo·h)·D(h)/(n·ωo), i.e. D(h)/(2·((n·ωo) + √(α² + (1 − α²)(n·ωo)²))).
    fn ggx_pdf(&self, w: DVec3, alpha: f64) -> f64 {
        let h = (w + self.wo).normalize_or_zero();
        let cos_h = h.dot(self.n);
        if cos_h <= 0.0 || h.dot(self.wo) <= 0.0 {
            return 0.0;
        }
        let a2 = alpha * alpha;
        let sin2_h = self.n.cross(h).length_squared();
        let denom = cos_h * cos_h * a2 + sin2_h;
        let d = a2 / (PI * denom * denom);
        let cos_o = self.n.dot(self.wo);
        d / (2.0 * (cos_o + (a2 + (1.0 - a2) * cos_o * cos_o).sqrt()))
    }
}

/// A GGX visible normal in the local frame (z = n) for the local view direction `v`
/// (Heitz 2018, "Sampling the GGX distribution of visible normals"), isotropic α.
fn sample_ggx_vnd(v: DVec3, alpha: f64, u: DVec2) -> Option<DVec3> {
    // The view direction in the hemisphere configuration (α stretched to 1).
    let vh = DVec3::new(alpha * v.x, alpha * v.y, v.z).normalize_or_zero();
    if vh == DVec3::ZERO {
        return None;
    }
    let len2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if len2 > 0.0 {
        DVec3::new(-vh.y, vh.x, 0.0) / len2.sqrt()
    } else {
        DVec3::X
    };
    let t2 = vh.cross(t1);
    // A point on the projected half disc.
    let r = u.x.sqrt();
    let (s, c) = (2.0 * PI * u.y).sin_cos();
    let p1 = r * c;
    let mut p2 = r * s;
    let blend = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - blend) * (1.0 - p1 * p1).max(0.0).sqrt() + blend * p2;
    let nh = p1 * t1 + p2 * t2 + (1.0 - p1 * p1 - p2 * p2).max(0.0).sqrt() * vh;
    // Back to the ellipsoid configuration.
    let m = DVec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize_or_zero();
    (m != DVec3::ZERO).then_some(m)
}

/// The specular lobe's probability from the lobes' luminance weights `s` and `d`: s/(s + d)
/// clamped to \[0.1, 0.9\] when both are positive; 0 without a specular weight, 1 without a
/// diffuse one, ½ when both are zero (then f ≡ 0).
fn lobe_probability(s: f64, d: f64) -> f64 {
    match (s > 0.0, d > 0.0) {
        (true, true) => (s / (s + d)).clamp(0.1, 0.9),
        (true, false) => 1.0,
        (false, true) => 0.0,
        (false, false) => 0.5,
    }
}

/// Rec. 709 luminance.
fn luminance(c: DVec3) -> f64 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// Tangent and bitangent completing the unit vector `n` to a right-handed orthonormal frame
/// (Duff et al. 2017).
fn orthonormal_basis(n: DVec3) -> (DVec3, DVec3) {
    let sign = 1f64.copysign(n.z);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        DVec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        DVec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}
#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::hammersley;

    /// ∫ p_brdf dω over the sphere by a midpoint rule in (cos θ, φ) about `axis`, fine enough
    /// for lobes a few degrees wide.
    fn integrate_pdf(lobes: &Lobes, axis: DVec3) -> f64 {
        let (t, b) = orthonormal_basis(axis);
        let (nz, nphi) = (4000, 256);
        let mut sum = 0.0;
        for i in 0..nz {
            // Denser near the axis: cos θ = 1 − 2·s², s uniform.
            let (s0, s1) = (i as f64 / nz as f64, (i + 1) as f64 / nz as f64);
            let (z0, z1) = (1.0 - 2.0 * s0 * s0, 1.0 - 2.0 * s1 * s1);
            let z = 0.5 * (z0 + z1);
            let r = (1.0 - z * z).max(0.0).sqrt();
            for k in 0..nphi {
                let phi = 2.0 * PI * (k as f64 + 0.5) / nphi as f64;
                let w = r * phi.cos() * t + r * phi.sin() * b + z * axis;
                sum += lobes.pdf(w) * (z0 - z1) * 2.0 * PI / nphi as f64;
            }
        }
        sum
    }

    #[test]
    fn brdf_sampling_densities_integrate_to_one() {
        let n = DVec3::new(0.2, 0.9, -0.3).normalize();
        let wo = DVec3::new(-0.6, 0.7, 0.2).normalize();
        let materials = [
            Material::Lambert {
                albedo: Vec3::splat(0.5),
            },
            Material::Phong {
                albedo: Vec3::splat(0.5),
                specular: Vec3::splat(0.3),
                exponent: 0.0,
            },
            Material::Phong {
                albedo: Vec3::ZERO,
                specular: Vec3::splat(0.3),
                exponent: 200.0,
            },
            Material::Ggx {
                albedo: Vec3::splat(0.5),
                f0: Vec3::splat(0.04),
                roughness: 1.0,
            },
            Material::Ggx {
                albedo: Vec3::ZERO,
                f0: Vec3::ONE,
                roughness: 0.3,
            },
        ];
        for m in materials {
            let lobes = Lobes::new(&m, n, wo);
            let axis = match lobes.specular {
                Specular::Phong { r, .. } if lobes.p_spec == 1.0 => r,
                _ => n,
            };
            let total = integrate_pdf(&lobes, axis);
            assert!((total - 1.0).abs() < 2e-3, "{m:?}: {total}");
            // Every sampled direction has a positive density.
            for i in 0..256 {
                let u = hammersley(i, 256).as_dvec2();
                if let Some(w) = lobes.sample(u) {
                    assert!((w.length() - 1.0).abs() < 1e-12);
                    assert!(lobes.pdf(w) > 0.0, "{m:?} {u}");
                }
            }
        }
    }

    #[test]
    fn lobe_probabilities_follow_the_documented_rule() {
        let n = DVec3::Z;
        let p = |m: Material| Lobes::new(&m, n, n).p_spec;
        let phong = |a: f32, s: f32| Material::Phong {
            albedo: Vec3::splat(a),
            specular: Vec3::splat(s),
            exponent: 10.0,
        };
        assert_eq!(p(phong(0.5, 0.0)), 0.0);
        assert_eq!(p(phong(0.0, 0.5)), 1.0);
        assert!((p(phong(0.3, 0.1)) - 0.25).abs() < 1e-7);
        assert_eq!(p(phong(1.0, 0.01)), 0.1);
        let ggx = |a: f32, f0: f32| Material::Ggx {
            albedo: Vec3::splat(a),
            f0: Vec3::splat(f0),
            roughness: 0.5,
        };
        assert_eq!(p(ggx(0.0, 0.0)), 1.0);
        // At normal view F = f0: 0.5/(0.5 + 0.6·0.5).
        assert!((p(ggx(0.6, 0.5)) - 0.625).abs() < 1e-7);
        assert_eq!(p(ggx(0.6, 0.0)), 0.1);
    }
}
