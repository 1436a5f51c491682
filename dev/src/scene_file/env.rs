//! Reads an environment-light scene file: its map, objects, materials and textures, and the
//! objects' OBJ files (positions, UVs and normals, world space).

use super::fog::read_light_texture;
use super::json::Obj;
use super::{SPHERE_RINGS, SPHERE_SEGMENTS};
use crate::env::{EnvSetup, to_world};
use crate::scenes::env::{EnvSceneDesc, SceneObject, Shape};
use crate::scenes::read_obj;
use crepuscular::env::{EnvMesh, EnvVertex};
use crepuscular::envmap::EnvironmentMap;
use crepuscular::scene::{Camera, LightTexture, Material};
use glam::{Mat3, Mat4, Vec3};
use std::collections::HashMap;
use std::path::Path;

/// Face subdivisions of a box, and of a plane, read without an OBJ (the examples' boxes use
/// 8, their ground 48).
const DEFAULT_BOX_SUBDIVISIONS: u32 = 8;
const DEFAULT_PLANE_SUBDIVISIONS: u32 = 48;

/// The setup of an environment file.
pub(super) fn read(
    root: &Obj<'_>,
    dir: &Path,
    name: String,
    camera: Camera,
) -> Result<EnvSetup, String> {
    let e = root.obj("environment")?;
    let map_path = dir.join(e.str("exr")?);
    let env =
        EnvironmentMap::load(&map_path).map_err(|err| format!("{}: {err}", map_path.display()))?;
    if e.opt("to_world").is_some() {
        let m = e.mat3("to_world")?;
        let want = to_world();
        if !m.abs_diff_eq(want, 1e-5) {
            return Err("environment.to_world: only the map's +z at world +y ([1, 0, 0, 0, 0, -1, 0, 1, 0]) is supported".into());
        }
    }
    let objects = root
        .array("objects")?
        .iter()
        .enumerate()
        .map(|(k, v)| object(v, k, dir))
        .collect::<Result<Vec<_>, _>>()?;
    if objects.is_empty() {
        return Err("objects must name at least one object".into());
    }
    Ok(EnvSetup {
        name,
        scene: EnvSceneDesc { camera, objects },
        env,
        exposure: root.f32_or("exposure", 1.0)?,
    })
}

impl Obj<'_> {
    /// The 9 column-major floats of `key`.
    fn mat3(&self, key: &str) -> Result<Mat3, String> {
        let v = self.get(key)?;
        let a: Vec<f32> = v
            .as_array()
            .filter(|a| a.len() == 9)
            .and_then(|a| a.iter().map(|x| x.as_f64().map(|x| x as f32)).collect())
            .ok_or_else(|| format!("{key} must be an array of 9 numbers"))?;
        Ok(Mat3::from_cols_slice(&a))
    }
}

fn object(v: &serde_json::Value, k: usize, dir: &Path) -> Result<SceneObject, String> {
    let at = format!("objects[{k}]");
    let (kind, o) = Obj::tagged(v, &at)?;
    let albedo = o.vec3_or("albedo", Vec3::splat(0.5))?;
    let from_obj = match o.opt("obj") {
        Some(_) => Some(read_env_obj(&dir.join(o.str("obj")?))?),
        None => None,
    };
    let (shape, tessellated, transform) = match kind {
        "box" => {
            let (center, half) = (o.vec3("center")?, o.vec3("half_extents")?);
            if half.min_element() <= 0.0 {
                return Err(format!("{at}: half_extents must be > 0"));
            }
            let s = o
                .u32_or("subdivisions", DEFAULT_BOX_SUBDIVISIONS)?
                .clamp(1, 256);
            let shape = Shape::Box {
                center,
                half_extents: half,
            };
            (
                shape,
                EnvMesh::cuboid(center - half, center + half, s),
                Mat4::IDENTITY,
            )
        }
        "sphere" => {
            let (center, radius) = (o.vec3("center")?, o.f32("radius")?);
            if radius <= 0.0 {
                return Err(format!("{at}: radius must be > 0"));
            }
            let (s, r) = (
                o.u32_or("segments", SPHERE_SEGMENTS)?.clamp(3, 4096),
                o.u32_or("rings", SPHERE_RINGS)?.clamp(2, 4096),
            );
            let shape = Shape::Sphere { center, radius };
            (shape, EnvMesh::sphere(center, radius, s, r), Mat4::IDENTITY)
        }
        "plane" => {
            let (point, normal) = (o.vec3("point")?, o.vec3("normal")?);
            let normal = normal
                .try_normalize()
                .ok_or_else(|| format!("{at}: the plane's normal is zero"))?;
            let half_size = o.f32("half_size")?;
            if half_size <= 0.0 {
                return Err(format!("{at}: half_size must be > 0"));
            }
            let s = o
                .u32_or("subdivisions", DEFAULT_PLANE_SUBDIVISIONS)?
                .clamp(1, 1024);
            let shape = Shape::Plane {
                point,
                normal,
                half_size,
            };
            (
                shape,
                EnvMesh::plane(point, normal, half_size, s),
                Mat4::IDENTITY,
            )
        }
        "mesh" => {
            let mesh = from_obj
                .clone()
                .ok_or_else(|| format!("{at}: a mesh needs \"obj\""))?;
            let (lo, hi) = mesh.bounds();
            // The scene files' shapes have no "mesh"; it is drawn as its bounding box's
            // shape only where a shape is needed (nowhere in the pass or the reference).
            let shape = Shape::Box {
                center: 0.5 * (lo + hi),
                half_extents: 0.5 * (hi - lo),
            };
            (shape, mesh, o.mat4_or_identity("transform")?)
        }
        other => {
            return Err(format!(
                "{at}: kind {other:?}: \"box\", \"sphere\", \"plane\" or \"mesh\" expected"
            ));
        }
    };
    // The OBJ is the mesh actually drawn (world space): it wins over the tessellation.
    let (mesh, transform) = match (kind, from_obj) {
        ("mesh", Some(m)) => (m, transform),
        (_, Some(m)) => (m, Mat4::IDENTITY),
        (_, None) => (tessellated, transform),
    };
    let (material, albedo_texture, gloss_texture) = match o.opt("material") {
        None => (Material::Lambert { albedo }, None, None),
        Some(_) => material(&o.obj("material")?, dir)?,
    };
    Ok(SceneObject {
        shape,
        mesh,
        transform,
        material,
        albedo_texture,
        gloss_texture,
    })
}

type Textures = (Material, Option<LightTexture>, Option<LightTexture>);

fn material(m: &Obj<'_>, dir: &Path) -> Result<Textures, String> {
    let albedo = m.vec3("albedo")?;
    let material = match m.str("kind")? {
        "lambert" => Material::Lambert { albedo },
        "phong" => Material::Phong {
            albedo,
            specular: m.vec3("specular")?,
            exponent: m.f32("exponent")?,
        },
        "ggx" => Material::Ggx {
            albedo,
            f0: m.vec3("f0")?,
            roughness: m.f32("roughness")?,
        },
        other => {
            return Err(format!(
                "material kind {other:?}: \"lambert\", \"phong\" or \"ggx\" expected"
            ));
        }
    };
    let texture = |key: &str| -> Result<Option<LightTexture>, String> {
        match m.opt(key) {
            None => Ok(None),
            Some(_) => read_light_texture(&dir.join(m.str(key)?)).map(Some),
        }
    };
    Ok((
        material,
        texture("albedo_texture")?,
        texture("gloss_texture")?,
    ))
}

/// Reads an OBJ with `v`, `vt` and `vn` lines and `f a/t/n …` faces (fans for polygons): one
/// vertex per distinct (position, UV, normal) triple. An OBJ without normals gets flat ones
/// (and no UVs) through `EnvMesh::from_mesh_flat`.
pub(super) fn read_env_obj(path: &Path) -> Result<EnvMesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    if !text.lines().any(|l| l.starts_with("vn ")) {
        return Ok(EnvMesh::from_mesh_flat(&read_obj(path)?));
    }
    let (mut p, mut t, mut n) = (Vec::new(), Vec::new(), Vec::new());
    let mut vertices: Vec<EnvVertex> = Vec::new();
    let mut seen: HashMap<(usize, usize, usize), u32> = HashMap::new();
    let mut indices = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let bad = |what: &str| format!("{}:{}: {what}", path.display(), number + 1);
        let mut words = line.split_whitespace();
        let floats = |words: std::str::SplitWhitespace<'_>, k: usize| -> Result<Vec<f32>, String> {
            let v: Vec<f32> = words
                .take(k)
                .map(|w| w.parse().map_err(|_| bad("bad number")))
                .collect::<Result<_, _>>()?;
            (v.len() == k)
                .then_some(v)
                .ok_or_else(|| bad("too few numbers"))
        };
        match words.next() {
            Some("v") => p.push(floats(words, 3)?),
            Some("vt") => t.push(floats(words, 2)?),
            Some("vn") => n.push(floats(words, 3)?),
            Some("f") => {
                let face = words
                    .map(|w| {
                        let mut parts = w.split('/');
                        let mut index = |len: usize| -> Result<usize, String> {
                            let k: i64 = parts
                                .next()
                                .filter(|s| !s.is_empty())
                                .and_then(|s| s.parse().ok())
                                .ok_or_else(|| bad("a face vertex needs v/vt/vn"))?;
                            let k = if k < 0 { len as i64 + k } else { k - 1 };
                            usize::try_from(k)
                                .ok()
                                .filter(|&k| k < len)
                                .ok_or_else(|| bad("face index out of range"))
                        };
                        let key = (index(p.len())?, index(t.len())?, index(n.len())?);
                        let next = vertices.len() as u32;
                        let id = *seen.entry(key).or_insert(next);
                        if id == next {
                            let (pp, tt, nn) = (&p[key.0], &t[key.1], &n[key.2]);
                            vertices.push(EnvVertex {
                                position: [pp[0], pp[1], pp[2]],
                                normal: [nn[0], nn[1], nn[2]],
                                uv: [tt[0], tt[1]],
                            });
                        }
                        Ok(id)
                    })
                    .collect::<Result<Vec<u32>, String>>()?;
                for k in 1..face.len().saturating_sub(1) {
                    indices.extend_from_slice(&[face[0], face[k], face[k + 1]]);
                }
            }
            _ => {}
        }
    }
    EnvMesh::new(vertices, indices).map_err(|e| format!("{}: {e}", path.display()))
}
