//! Scene description shared by the passes, the ground-truth references, the examples and the
//! tests: cameras, lights, media and triangle meshes, with the conventions of the scene files.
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

/// A spotlight's projected texture on the CPU: linear RGB texels, row-major, row 0 at the top.
/// The GPU pass takes a texture view of the same image; [`LightTexture::sample`] is the lookup
/// both use: bilinear between texel centres, clamped to the edge.
#[derive(Clone, Debug, PartialEq)]
pub struct LightTexture {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl LightTexture {
    /// A texture from linear RGB texels. Errors: a zero size, a length mismatch, or a negative
    /// or non-finite texel.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Result<LightTexture, Error> {
        if width == 0 || height == 0 || texels.len() != (width as usize) * (height as usize) {
            return Err(Error::InvalidSize(format!(
                "a {width}×{height} light texture needs {} texels, got {}",
                width as usize * height as usize,
                texels.len()
            )));
        }
        if texels
            .iter()
            .any(|t| !(t.is_finite() && t.min_element() >= 0.0))
        {
            return Err(Error::InvalidArgument {
                name: "texels",
                reason: "every texel must be finite and ≥ 0".into(),
            });
        }
        Ok(LightTexture {
            width,
            height,
            texels,
        })
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major, row 0 at the top.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// Bilinear lookup at uv ∈ [0, 1]² (texel centres at ((i + ½)/w, (j + ½)/h)), clamped to the
    /// edge.
    pub fn sample(&self, uv: glam::Vec2) -> Vec3 {
        let x = (uv.x * self.width as f32 - 0.5).clamp(0.0, (self.width - 1) as f32);
        let y = (uv.y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor() as u32, y.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let at = |i: u32, j: u32| self.texels[(j * self.width + i) as usize];
        let top = at(x0, y0).lerp(at(x1, y0), fx);
        let bottom = at(x0, y1).lerp(at(x1, y1), fx);
        top.lerp(bottom, fy)
    }

    /// Loads a texture with the `image` crate (PNG, Radiance HDR, OpenEXR). 8- and 16-bit
    /// images are sRGB-decoded to linear; float images are taken as linear.
    pub fn load(path: &std::path::Path) -> Result<LightTexture, Error> {
        let img =
            image::open(path).map_err(|e| Error::Image(format!("{}: {e}", path.display())))?;
        let linear_float = matches!(
            img.color(),
            image::ColorType::Rgb32F | image::ColorType::Rgba32F
        );
        let rgb = img.to_rgb32f();
        let decode = |c: f32| {
            if linear_float {
                c
            } else if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let texels = rgb
            .pixels()
            .map(|p| Vec3::new(decode(p[0]), decode(p[1]), decode(p[2])))
            .collect();
        LightTexture::new(rgb.width(), rgb.height(), texels)
    }

    /// A procedural multi-coloured "cookie": a disc split into coloured sectors with a dark
    /// cross, the kind of slide the seed's Figure 4.2.5 projects.
    pub fn cookie(size: u32) -> LightTexture {
        let size = size.max(2);
        let colours = [
            Vec3::new(1.0, 0.2, 0.1),
            Vec3::new(0.2, 1.0, 0.2),
            Vec3::new(0.2, 0.3, 1.0),
            Vec3::new(1.0, 0.9, 0.2),
        ];
        let mut texels = Vec::with_capacity((size * size) as usize);
        for j in 0..size {
            for i in 0..size {
                let x = 2.0 * (i as f32 + 0.5) / size as f32 - 1.0;
                let y = 1.0 - 2.0 * (j as f32 + 0.5) / size as f32;
                let r = (x * x + y * y).sqrt();
                let sector = ((y.atan2(x) + std::f32::consts::PI) / std::f32::consts::FRAC_PI_2)
                    as usize
                    % 4;
                let bar = x.abs() < 0.06 || y.abs() < 0.06;
                let c = if r > 0.95 || bar {
                    Vec3::ZERO
                } else {
                    colours[sector]
                };
                texels.push(c);
            }
        }
        LightTexture::new(size, size, texels).expect("the cookie is a valid texture")
    }
}

/// A homogeneous participating medium with scattering = extinction = `beta` and an isotropic
/// phase function (Sun et al. 2005's model).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Medium {
    /// Scattering (= extinction) coefficient, per unit length, ≥ 0.
    pub beta: f32,
}

/// An indexed triangle mesh in its own (model) space.
///
/// Meshes need not be closed or manifold: the passes and the references handle open meshes,
/// boundary edges and edges shared by more than two triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<Vec3>,
    indices: Vec<u32>,
}

impl Mesh {
    /// A mesh from positions and a triangle list (three indices per triangle).
    ///
    /// Errors: no triangles, an index count that is not a multiple of 3, an index out of range,
    /// or a non-finite position.
    pub fn new(positions: Vec<Vec3>, indices: Vec<u32>) -> Result<Mesh, Error> {
        if indices.is_empty() || !indices.len().is_multiple_of(3) {
            return Err(Error::InvalidSize(format!(
                "a mesh needs a non-empty triangle list (indices a multiple of 3), got {} indices",
                indices.len()
            )));
        }
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(Error::InvalidArgument {
                name: "indices",
                reason: format!(
                    "index {i} is out of range for {} positions",
                    positions.len()
                ),
            });
        }
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(Error::InvalidArgument {
                name: "positions",
                reason: "every position must be finite".into(),
            });
        }
        Ok(Mesh { positions, indices })
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangle list, three indices per triangle.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The triangles, transformed by `transform`, as world-space vertex triples.
    pub fn world_triangles(&self, transform: &Mat4) -> Vec<[Vec3; 3]> {
        self.indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| transform.transform_point3(self.positions[t[k] as usize])))
            .collect()
    }

    /// A UV sphere (closed, outward-facing, counter-clockwise seen from outside).
    pub fn uv_sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> Mesh {
        let (segments, rings) = (segments.max(3), rings.max(2));
        let mut positions = Vec::new();
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                // The seam column repeats column 0 and the poles are exact, so that seam and
                // pole vertices are bit-identical (a closed mesh once welded: no crack).
                let phi = std::f32::consts::TAU * (s % segments) as f32 / segments as f32;
                let dir = if r == 0 {
                    Vec3::Y
                } else if r == rings {
                    Vec3::NEG_Y
                } else {
                    Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.cos(),
                        theta.sin() * phi.sin(),
                    )
                };
                positions.push(center + radius * dir);
            }
        }
        let stride = segments + 1;
        let mut indices = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let a = r * stride + s;
                let b = a + stride;
                if r != 0 {
                    indices.extend_from_slice(&[a, a + 1, b]);
                }
                if r != rings - 1 {
                    indices.extend_from_slice(&[a + 1, b + 1, b]);
                }
            }
        }
        Mesh::new(positions, indices).expect("a UV sphere is a valid mesh")
    }

    /// A square of side `2·half_size` centred at `center`, facing `normal` (an open mesh of two
    /// triangles). Infinite planes of the scene files are tessellated with this.
    pub fn quad(center: Vec3, normal: Vec3, half_size: f32) -> Mesh {
        let n = normal.normalize();
        let t = n.any_orthonormal_vector();
        let b = n.cross(t);
        let positions = vec![
            center + half_size * (-t - b),
            center + half_size * (t - b),
            center + half_size * (t + b),
            center + half_size * (-t + b),
        ];
        Mesh::new(positions, vec![0, 1, 2, 0, 2, 3]).expect("a quad is a valid mesh")
    }

    /// An axis-aligned box (closed, outward-facing).
    pub fn cuboid(min: Vec3, max: Vec3) -> Mesh {
        let c = |x: bool, y: bool, z: bool| {
            Vec3::new(
                if x { max.x } else { min.x },
                if y { max.y } else { min.y },
                if z { max.z } else { min.z },
            )
        };
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        // Each face: four corners, counter-clockwise seen from outside.
        let faces = [
            [
                c(true, false, false),
                c(true, true, false),
                c(true, true, true),
                c(true, false, true),
            ],
            [
                c(false, false, true),
                c(false, true, true),
                c(false, true, false),
                c(false, false, false),
            ],
            [
                c(false, true, false),
                c(false, true, true),
                c(true, true, true),
                c(true, true, false),
            ],
            [
                c(false, false, true),
                c(false, false, false),
                c(true, false, false),
                c(true, false, true),
            ],
            [
                c(true, false, true),
                c(true, true, true),
                c(false, true, true),
                c(false, false, true),
            ],
            [
                c(false, false, false),
                c(false, true, false),
                c(true, true, false),
                c(true, false, false),
            ],
        ];
        for f in faces {
            let base = positions.len() as u32;
            positions.extend_from_slice(&f);
            indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        Mesh::new(positions, indices).expect("a box is a valid mesh")
    }

    /// A concave, self-shadowing open mesh: a "crown" — a ring of `n` upright fins on a
    /// shallow cone, open at top and bottom, of radius `radius` and height `height`.
    pub fn crown(center: Vec3, radius: f32, height: f32, n: u32) -> Mesh {
        let n = n.max(3);
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for k in 0..n {
            let a0 = std::f32::consts::TAU * k as f32 / n as f32;
            let a1 = std::f32::consts::TAU * (k as f32 + 0.5) / n as f32;
            let rim = |a: f32, r: f32, y: f32| center + Vec3::new(r * a.cos(), y, r * a.sin());
            let base = positions.len() as u32;
            // A zig-zag band: alternate inner and outer radius, so the band folds in and out.
            positions.push(rim(a0, radius, 0.0));
            positions.push(rim(a1, 0.6 * radius, 0.0));
            positions.push(rim(a0, radius, height));
            positions.push(rim(a1, 0.6 * radius, height));
            let next = ((k + 1) % n) * 4;
            indices.extend_from_slice(&[base, base + 1, base + 3, base, base + 3, base + 2]);
            indices.extend_from_slice(&[base + 1, next, next + 2, base + 1, next + 2, base + 3]);
        }
        Mesh::new(positions, indices).expect("a crown is a valid mesh")
    }
}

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

    #[test]
    fn meshes_validate_their_input() {
        assert!(Mesh::new(vec![Vec3::ZERO; 3], vec![0, 1]).is_err());
        assert!(Mesh::new(vec![Vec3::ZERO; 3], vec![0, 1, 3]).is_err());
        assert!(Mesh::new(vec![Vec3::NAN, Vec3::ZERO, Vec3::ONE], vec![0, 1, 2]).is_err());
        assert!(Mesh::new(vec![], vec![]).is_err());
        assert_eq!(
            Mesh::uv_sphere(Vec3::ZERO, 1.0, 16, 8).triangle_count(),
            16 * (2 * 8 - 2)
        );
        assert_eq!(Mesh::cuboid(Vec3::ZERO, Vec3::ONE).triangle_count(), 12);
    }
}
