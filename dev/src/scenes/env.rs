//! The seed's two environment-light scenes (ShaderX7 Figure 4.3.1), built in code so that the
//! examples, the tests and the bench share them: boxes on a ground plane (diffuse) and a
//! robot-like figure with spatially varying glossy materials. They are example content, so
//! they live here rather than in the library.
//!
//! A [`SceneObject`] holds what the pass needs (mesh, transform, material and its texture
//! images) and what the ground truth needs ([`reference_objects`] turns each object into
//! [`EnvObject`]s, one per distinct textured material, at triangle granularity).

use crepuscular::env::{EnvInstance, EnvMaterial, EnvMesh, EnvShadowPass};
use crepuscular::envmap::EnvironmentMap;
use crepuscular::reference::{EnvObject, EnvScene};
use crepuscular::scene::{Camera, LightTexture, Material};
use glam::{Mat3, Mat4, Vec2, Vec3};

/// What an object is, for the scene file (`NAME_scene.json`).
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An axis-aligned box.
    Box {
        /// Centre.
        center: Vec3,
        /// Half extents.
        half_extents: Vec3,
    },
    /// A sphere (tessellated).
    Sphere {
        /// Centre.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// A square piece of a plane (the scene file calls it a plane; it is larger than what the
    /// camera sees).
    Plane {
        /// Centre.
        point: Vec3,
        /// Unit normal.
        normal: Vec3,
        /// Half size of the square.
        half_size: f32,
    },
}

impl Shape {
    /// The fewest triangles of this shape, for the shadow maps ([`EnvInstance::shadow_mesh`]):
    /// a plane's 2, a box's 12; `None` for a sphere (its tessellation is its shadow's shape).
    pub fn shadow_proxy(&self) -> Option<EnvMesh> {
        match *self {
            Shape::Box {
                center,
                half_extents,
            } => Some(EnvMesh::cuboid(
                center - half_extents,
                center + half_extents,
                1,
            )),
            Shape::Plane {
                point,
                normal,
                half_size,
            } => Some(EnvMesh::plane(point, normal, half_size, 1)),
            Shape::Sphere { .. } => None,
        }
    }
}

/// One object of a scene.
#[derive(Clone, Debug)]
pub struct SceneObject {
    /// The analytic shape it tessellates.
    pub shape: Shape,
    /// The mesh (model space).
    pub mesh: EnvMesh,
    /// Model → world.
    pub transform: Mat4,
    /// The BRDF (before textures).
    pub material: Material,
    /// Multiplies the albedo (nearest texel per triangle in the reference; see
    /// [`reference_objects`]).
    pub albedo_texture: Option<LightTexture>,
    /// Its red channel multiplies the exponent or roughness.
    pub gloss_texture: Option<LightTexture>,
}

/// A scene: a camera and objects (every object casts and receives).
#[derive(Clone, Debug)]
pub struct EnvSceneDesc {
    /// The camera.
    pub camera: Camera,
    /// The objects.
    pub objects: Vec<SceneObject>,
}

impl EnvSceneDesc {
    /// Inserts every object's mesh and textures into `pass` and returns the instances of the
    /// scene, in object order (every object casts and receives). A box or a plane casts with
    /// its shape's fewest triangles ([`Shape::shadow_proxy`], where its mesh spans the same
    /// bounds): its mesh is subdivided for where visibility is computed, which its shadow
    /// does not need.
    pub fn insert_into(
        &self,
        pass: &mut EnvShadowPass,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
    ) -> Vec<EnvInstance> {
        self.objects
            .iter()
            .map(|o| {
                let mesh = pass.insert_mesh(device, &o.mesh);
                let mut texture = |t: &Option<LightTexture>| {
                    t.as_ref().map(|t| pass.insert_texture(device, queue, t))
                };
                let (albedo_texture, gloss_texture) =
                    (texture(&o.albedo_texture), texture(&o.gloss_texture));
                let same_bounds = |p: &EnvMesh| {
                    let ((a, b), (c, d)) = (p.bounds(), o.mesh.bounds());
                    a.abs_diff_eq(c, 1e-5) && b.abs_diff_eq(d, 1e-5)
                };
                let shadow_mesh = o
                    .shape
                    .shadow_proxy()
                    .filter(same_bounds)
                    .map(|p| pass.insert_mesh(device, &p));
                EnvInstance {
                    mesh,
                    transform: o.transform,
                    material: EnvMaterial {
                        brdf: o.material,
                        albedo_texture,
                        gloss_texture,
                    },
                    casts: true,
                    receives: true,
                    shadow_mesh,
                }
            })
            .collect()
    }

    /// The ground-truth scene ([`EnvScene`]) of this scene under `environment`, placed in the
    /// world by `to_world`.
    pub fn reference_scene(&self, environment: &EnvironmentMap, to_world: Mat3) -> EnvScene {
        EnvScene {
            camera: self.camera,
            environment: environment.clone(),
            to_world,
            objects: reference_objects(&self.objects),
        }
    }
}

fn lambert(c: f32) -> Material {
    Material::Lambert {
        albedo: Vec3::splat(c),
    }
}

/// Boxes on a ground plane, Lambertian: the seed's first scene. `subdivisions` is the ground
/// plane's (vertices are where visibility is computed; 48 by default in the bench).
pub fn boxes(subdivisions: u32) -> EnvSceneDesc {
    let camera = Camera {
        eye: Vec3::new(3.2, 3.0, 4.6),
        target: Vec3::new(0.0, 0.4, 0.0),
        up: Vec3::Y,
        fov_y_deg: 40.0,
        near: 0.1,
        far: 50.0,
    };
    let mut objects = vec![SceneObject {
        shape: Shape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
            half_size: 3.0,
        },
        mesh: EnvMesh::plane(Vec3::ZERO, Vec3::Y, 3.0, subdivisions),
        transform: Mat4::IDENTITY,
        material: lambert(0.5),
        albedo_texture: None,
        gloss_texture: None,
    }];
    let face = (subdivisions / 6).max(2);
    for (center, half, albedo) in [
        (
            Vec3::new(-0.7, 0.5, -0.3),
            Vec3::new(0.5, 0.5, 0.5),
            Vec3::new(0.8, 0.3, 0.25),
        ),
        (
            Vec3::new(0.8, 0.35, 0.4),
            Vec3::new(0.35, 0.35, 0.35),
            Vec3::new(0.3, 0.7, 0.35),
        ),
        (
            Vec3::new(0.2, 0.8, -1.3),
            Vec3::new(0.3, 0.8, 0.3),
            Vec3::new(0.3, 0.4, 0.8),
        ),
    ] {
        objects.push(SceneObject {
            shape: Shape::Box {
                center,
                half_extents: half,
            },
            mesh: EnvMesh::cuboid(center - half, center + half, face),
            transform: Mat4::IDENTITY,
            material: Material::Lambert { albedo },
            albedo_texture: None,
            gloss_texture: None,
        });
    }
    EnvSceneDesc { camera, objects }
}

/// A block texture: `blocks`×`blocks` squares of `texels` texels each, colour `f(i, j)`.
fn blocks(blocks: u32, texels: u32, f: impl Fn(u32, u32) -> Vec3) -> LightTexture {
    let side = blocks * texels;
    let data = (0..side * side)
        .map(|k| f((k % side) / texels, (k / side) / texels))
        .collect();
    LightTexture::new(side, side, data).expect("a valid texture")
}

/// A robot-like figure on a ground plane: a GGX body with a roughness pattern, a Phong head with
/// an exponent pattern, GGX arms and legs, textured albedo. The seed's second scene, built
/// from boxes and spheres.
pub fn robot(subdivisions: u32) -> EnvSceneDesc {
    let camera = Camera {
        eye: Vec3::new(2.2, 2.4, 4.2),
        target: Vec3::new(0.0, 1.1, 0.0),
        up: Vec3::Y,
        fov_y_deg: 40.0,
        near: 0.1,
        far: 50.0,
    };
    let s = subdivisions.max(4);
    // Blocks of 8×8 texels, aligned with the face grids (4 blocks per face side).
    let stripes = blocks(4, 8, |i, j| {
        if (i + j) % 2 == 0 {
            Vec3::new(0.85, 0.85, 0.9)
        } else {
            Vec3::new(0.9, 0.45, 0.1)
        }
    });
    let gloss = blocks(4, 8, |i, _| {
        Vec3::splat(if i % 2 == 0 { 1.0 } else { 0.35 })
    });
    let ggx = |albedo: Vec3, roughness: f32| Material::Ggx {
        albedo,
        f0: Vec3::splat(0.6),
        roughness,
    };
    let part = |min: Vec3, max: Vec3, material: Material, textured: bool| SceneObject {
        shape: Shape::Box {
            center: 0.5 * (min + max),
            half_extents: 0.5 * (max - min),
        },
        mesh: EnvMesh::cuboid(min, max, s),
        transform: Mat4::IDENTITY,
        material,
        albedo_texture: textured.then(|| stripes.clone()),
        gloss_texture: textured.then(|| gloss.clone()),
    };
    let mut objects = vec![SceneObject {
        shape: Shape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
            half_size: 3.0,
        },
        mesh: EnvMesh::plane(Vec3::ZERO, Vec3::Y, 3.0, 48),
        transform: Mat4::IDENTITY,
        material: lambert(0.5),
        albedo_texture: None,
        gloss_texture: None,
    }];
    objects.push(part(
        Vec3::new(-0.45, 0.8, -0.25),
        Vec3::new(0.45, 1.7, 0.25),
        ggx(Vec3::ONE, 0.5),
        true,
    ));
    for x in [-0.3f32, 0.1] {
        objects.push(part(
            Vec3::new(x, 0.0, -0.15),
            Vec3::new(x + 0.2, 0.8, 0.15),
            ggx(Vec3::splat(0.3), 0.3),
            false,
        ));
    }
    for x in [-0.65f32, 0.45] {
        objects.push(part(
            Vec3::new(x, 0.9, -0.1),
            Vec3::new(x + 0.2, 1.6, 0.1),
            ggx(Vec3::new(0.2, 0.25, 0.6), 0.15),
            false,
        ));
    }
    let head_c = Vec3::new(0.0, 2.05, 0.0);
    objects.push(SceneObject {
        shape: Shape::Sphere {
            center: head_c,
            radius: 0.32,
        },
        mesh: EnvMesh::sphere(head_c, 0.32, 32, 16),
        transform: Mat4::IDENTITY,
        material: Material::Phong {
            albedo: Vec3::new(0.5, 0.5, 0.55),
            specular: Vec3::splat(0.4),
            exponent: 60.0,
        },
        albedo_texture: None,
        gloss_texture: None,
    });
    EnvSceneDesc { camera, objects }
}

/// The material of one triangle: the object's BRDF with its textures looked up (nearest texel)
/// at the triangle's centroid UV.
pub fn triangle_material(object: &SceneObject, uv: Vec2) -> Material {
    let a = object
        .albedo_texture
        .as_ref()
        .map_or(Vec3::ONE, |t| nearest(t, uv));
    let g = object
        .gloss_texture
        .as_ref()
        .map_or(1.0, |t| nearest(t, uv).x);
    match object.material {
        Material::Lambert { albedo } => Material::Lambert { albedo: albedo * a },
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => Material::Phong {
            albedo: albedo * a,
            specular,
            exponent: exponent * g,
        },
        Material::Ggx {
            albedo,
            f0,
            roughness,
        } => Material::Ggx {
            albedo: albedo * a,
            f0,
            roughness: (roughness * g).clamp(0.01, 1.0),
        },
    }
}

fn nearest(t: &LightTexture, uv: Vec2) -> Vec3 {
    let x = ((uv.x.rem_euclid(1.0)) * t.width() as f32) as u32;
    let y = ((uv.y.rem_euclid(1.0)) * t.height() as f32) as u32;
    t.texels()[(y.min(t.height() - 1) * t.width() + x.min(t.width() - 1)) as usize]
}

/// The ground-truth objects of `objects`: world triangles grouped by their (textured) material,
/// with the meshes' vertex normals as shading normals.
pub fn reference_objects(objects: &[SceneObject]) -> Vec<EnvObject> {
    let mut out: Vec<EnvObject> = Vec::new();
    for o in objects {
        let tris = o.mesh.world_triangles(&o.transform);
        let v = o.mesh.vertices();
        // World normals, as the pass's vertex shader gives them (the inverse transpose).
        let normal_matrix = Mat3::from_mat4(o.transform).inverse().transpose();
        let world_normal = |i: u32| normal_matrix * Vec3::from(v[i as usize].normal);
        for (k, t) in o.mesh.indices().chunks_exact(3).enumerate() {
            let uv = (Vec2::from(v[t[0] as usize].uv)
                + Vec2::from(v[t[1] as usize].uv)
                + Vec2::from(v[t[2] as usize].uv))
                / 3.0;
            let m = triangle_material(o, uv);
            let normals = [0, 1, 2].map(|j| world_normal(t[j]));
            match out.iter_mut().find(|e| e.material == m) {
                Some(e) => {
                    e.triangles.push(tris[k]);
                    e.normals.push(normals);
                }
                None => out.push(EnvObject {
                    triangles: vec![tris[k]],
                    normals: vec![normals],
                    material: m,
                }),
            }
        }
    }
    out
}

/// The ground plane of [`boxes`]`(24)` with a sphere of radius 0.7 resting on it in place of
/// the boxes (`EnvMesh::sphere` 48×24), of `material`: the glossy tests' and the stability
/// sweep's scene.
pub fn sphere_on_plane(material: Material) -> EnvSceneDesc {
    let mut s = boxes(24);
    s.objects.truncate(1);
    let c = Vec3::new(0.0, 0.7, 0.0);
    s.objects.push(SceneObject {
        shape: Shape::Sphere {
            center: c,
            radius: 0.7,
        },
        mesh: EnvMesh::sphere(c, 0.7, 48, 24),
        transform: Mat4::IDENTITY,
        material,
        albedo_texture: None,
        gloss_texture: None,
    });
    s
}
