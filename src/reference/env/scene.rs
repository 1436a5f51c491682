//! The scene of the image-based-lighting reference: a camera, an environment map as the only
//! light, the rotation that places the map in the world, and the objects; with its checks, its
//! shadow-ray offset ε and its re-orthonormalised rotation.

use crate::Error;
use crate::scene::EnvironmentMap;
use crate::scene::{Camera, Material};
use glam::{DMat3, DVec3, Mat3, Vec3};
// Named only in the docs.
#[cfg(doc)]
use {
    super::{EnvIntegrator, env_radiance_at},
    crate::reference::bvh::Bvh,
};

/// How far from a rotation [`EnvScene::to_world`] may be: every entry of RᵀR − I within this.
const ROTATION_TOLERANCE: f32 = 1e-3;

/// One object: a triangle soup in world space with one material.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvObject {
    /// World-space triangles; either face can be hit, and every triangle blocks light.
    pub triangles: Vec<[Vec3; 3]>,
    /// Shading normals: per triangle, its three vertices' world normals, interpolated at a hit
    /// by its barycentric coordinates (what a rasteriser's interpolated vertex normal gives), or
    /// empty for the geometric normal of every triangle (flat shading). When not empty it has one
    /// entry per triangle; where the interpolated normal has (almost) zero length the triangle
    /// is shaded flat. Shadow rays start off the surface along the shading normal; light from
    /// below the triangle's own plane is then, as a rule, blocked by the triangle itself.
    pub normals: Vec<[Vec3; 3]>,
    /// The BRDF of every triangle of the object.
    pub material: Material,
}

/// A scene for the image-based-lighting reference: a camera, an environment map as the only
/// light, the rotation that places the map in the world, and the objects (which cast and
/// receive shadows).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvScene {
    /// The pinhole camera ([`Camera::ray`] gives each pixel's ray).
    pub camera: Camera,
    /// The lat-long map, in its own z-up convention (see [`crate::envmap`]).
    pub environment: EnvironmentMap,
    /// The rotation R taking the map's z-up directions to world directions: the world
    /// direction ω sees radiance `environment.radiance(Rᵀ·ω)`. For a y-up world with the
    /// map's +z at +y, `Mat3::from_rotation_x(-FRAC_PI_2)`. Must be a rotation within 10⁻³
    /// (every entry of RᵀR − I, and det R > 0); its columns are re-orthonormalised
    /// (Gram–Schmidt, x then y) before use.
    pub to_world: Mat3,
    /// The objects (may be empty: then every pixel is black).
    pub objects: Vec<EnvObject>,
}

impl EnvScene {
    /// Checks the camera, that `to_world` is a rotation (see its docs), that every texel is
    /// finite and ≥ 0, that every material is valid ([`Material::validate`]), that every
    /// vertex is finite, and that an object's normals are finite and one triple per triangle
    /// (or none).
    pub fn validate(&self) -> Result<(), Error> {
        self.camera.validate()?;
        let r = self.to_world;
        let off = (r.transpose() * r - Mat3::IDENTITY).to_cols_array();
        if !(r.is_finite()
            && off.iter().all(|e| e.abs() <= ROTATION_TOLERANCE)
            && r.determinant() > 0.0)
        {
            return Err(Error::InvalidArgument {
                name: "to_world",
                reason: format!(
                    "must be a rotation (RᵀR = I within {ROTATION_TOLERANCE}, det > 0), got {r}"
                ),
            });
        }
        if self
            .environment
            .texels()
            .iter()
            .any(|t| !(t.is_finite() && t.min_element() >= 0.0))
        {
            return Err(Error::InvalidArgument {
                name: "environment",
                reason: "every texel must be finite and ≥ 0".into(),
            });
        }
        let objects = |reason: String| Error::InvalidArgument {
            name: "objects",
            reason,
        };
        // The first triple with a non-finite vector.
        let non_finite = |triples: &[[Vec3; 3]]| {
            triples
                .iter()
                .position(|t| !t.iter().all(|v| v.is_finite()))
        };
        for (k, object) in self.objects.iter().enumerate() {
            object.material.validate()?;
            if let Some(t) = non_finite(&object.triangles) {
                return Err(objects(format!(
                    "triangle {t} of object {k} has a non-finite vertex"
                )));
            }
            if !object.normals.is_empty() && object.normals.len() != object.triangles.len() {
                return Err(objects(format!(
                    "object {k} has {} triangles but {} normal triples (need as many, or none)",
                    object.triangles.len(),
                    object.normals.len()
                )));
            }
            if let Some(t) = non_finite(&object.normals) {
                return Err(objects(format!(
                    "normal triple {t} of object {k} is not finite"
                )));
            }
        }
        Ok(())
    }

    /// Every object's triangles, object by object: what the [`Bvh`] for
    /// [`env_radiance_at`] and [`EnvIntegrator::new`] is built from.
    pub fn all_triangles(&self) -> Vec<[Vec3; 3]> {
        self.objects
            .iter()
            .flat_map(|o| o.triangles.iter().copied())
            .collect()
    }

    /// ε, the distance along n by which shadow rays start off the surface:
    /// 10⁻⁴·(diagonal of the objects' bounding box) + 10⁻⁶·(its largest |coordinate|), in f64
    /// (0 without finite vertices).
    pub fn shadow_epsilon(&self) -> f64 {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for v in self
            .objects
            .iter()
            .flat_map(|o| o.triangles.iter().flatten())
        {
            if v.is_finite() {
                lo = lo.min(v.as_dvec3());
                hi = hi.max(v.as_dvec3());
            }
        }
        if lo.x > hi.x {
            return 0.0;
        }
        1e-4 * (hi - lo).length() + 1e-6 * lo.abs().max(hi.abs()).max_element()
    }

    /// `to_world` with its columns made orthonormal (Gram–Schmidt: x, then y, then z = x × y).
    pub(super) fn rotation(&self) -> DMat3 {
        let r = self.to_world.as_dmat3();
        let x = r.x_axis.normalize_or(DVec3::X);
        let y = (r.y_axis - r.y_axis.dot(x) * x).normalize_or(x.any_orthonormal_vector());
        DMat3::from_cols(x, y, x.cross(y))
    }
}
