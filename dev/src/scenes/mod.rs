//! The examples' scenes, and their description files.
//!
//! A [`SceneDesc`] is what the pass, the reference and the scene render all need: a camera,
//! one light (a point light, or a textured spotlight: [`SceneDesc::spot`]), a medium and a list
//! of occluders, each a triangle mesh with a model → world transform, a Lambert albedo and the
//! analytic shape it stands for. The ground plane y = 0 is a [`Mesh::quad`] of half size 200,
//! which covers everything a ray can reach within the far plane (100), so it behaves as the
//! infinite plane the scene file names.
//!
//! [`SceneDesc::write_json`] writes `STEM_scene.json` in the format other renderers read
//! (right-handed, y up, pixel row j = 0 at the top):
//!
//! ```json
//! { "width": 512, "height": 512,
//!   "camera": { "eye": [0, 2, 8], "target": [0, 1, 0], "up": [0, 1, 0], "fov_y_deg": 45, "near": 0.1, "far": 100 },
//!   "medium": { "beta": 0.05 },
//!   "lights": [ { "kind": "point", "position": [2, 5, 1], "intensity": [40, 40, 40] } ],
//!   "occluders": [ { "sphere": { "center": [0, 1, 0], "radius": 1 } },
//!                  { "plane":  { "point": [0, 0, 0], "normal": [0, 1, 0] } },
//!                  { "mesh":   { "obj": "sculpture_crowns.obj", "transform": [16 floats, column-major] } } ] }
//! ```
//!
//! and [`SceneDesc::write_assets`] one OBJ (model space, `v` and `f` lines only) per mesh
//! occluder, next to it, and a spotlight's texture.
//!
//! A spotlight (the `spotlights` scenes) is written as
//!
//! ```json
//!   "lights": [ { "kind": "spot", "position": [2.5, 5, 1.5], "direction": [-2.5, -4, -1.5], "up": [0, 1, 0],
//!                 "fov_deg": 35, "frustum": "square", "intensity": [60, 60, 60], "texture": "spotlights_cookie.exr" } ],
//! ```
//!
//! with `crepuscular::scene::SpotLight`'s conventions: a square frustum (a pyramid with its
//! apex at `position`) of full angle `fov_deg` about `direction`, no light outside it; in the
//! light's frame (right r = f × u, up u, forward f) a point p has texture coordinate
//! uv = (½ + p_r/(2·tan(φ/2)·p_f), ½ − p_u/(2·tan(φ/2)·p_f)), texel row 0 at the top, bilinear
//! between texel centres and clamped to the edge; the radiant intensity towards p is
//! `intensity` × texture(uv). The texture file is linear RGB, 32-bit float OpenEXR.

use super::image_io::write_exr;
use crepuscular::scene::{Camera, LightTexture, Medium, Mesh, PointLight, SpotLight};
use glam::{Mat4, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What an occluder is, in the scene file.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An analytic sphere (tessellated by [`Mesh::uv_sphere`] in world space).
    Sphere {
        /// Centre, world space.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// An infinite plane (tessellated by a large [`Mesh::quad`] in world space).
    Plane {
        /// A point on the plane.
        point: Vec3,
        /// The unit normal.
        normal: Vec3,
    },
    /// A triangle mesh written to the OBJ file `obj` (a name relative to the scene file).
    Mesh {
        /// The OBJ's file name.
        obj: String,
    },
}

/// One occluder: its shape, the triangles that render it, and how it is shaded.
#[derive(Clone, Debug)]
pub struct SceneOccluder {
    /// What the scene file calls it.
    pub shape: Shape,
    /// The triangles (model space; world space for spheres and planes, whose transform is the
    /// identity).
    pub mesh: Mesh,
    /// Model → world.
    pub transform: Mat4,
    /// Lambert albedo (linear RGB) for the scene render.
    pub albedo: Vec3,
}

/// What makes a scene's light a textured spotlight: its frustum and its projected texture. The
/// apex and the intensity are the scene's [`SceneDesc::light`].
#[derive(Clone, Debug)]
pub struct SpotDesc {
    /// The direction the frustum points in.
    pub direction: Vec3,
    /// The texture's up direction.
    pub up: Vec3,
    /// Full field of view of the square frustum, degrees.
    pub fov_deg: f32,
    /// The projected texture (linear RGB).
    pub texture: LightTexture,
    /// The texture's file name, relative to the scene file (written by
    /// [`SceneDesc::write_assets`]).
    pub texture_file: String,
}

/// A complete scene for the volumetric pass, the reference and the scene render.
#[derive(Clone, Debug)]
pub struct SceneDesc {
    /// A short name used in file names ("sphere", "sculpture", "spotlights").
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// The light: a point light, or, with [`SceneDesc::spot`], the spotlight's apex and
    /// intensity.
    pub light: PointLight,
    /// `Some` for a textured spotlight at `light.position` (see [`SceneDesc::spot_light`]).
    pub spot: Option<SpotDesc>,
    /// The medium.
    pub medium: Medium,
    /// Everything that casts shadows and ends view rays.
    pub occluders: Vec<SceneOccluder>,
    /// Exposure for tone-mapped images of this scene.
    pub exposure: f32,
}

impl SceneDesc {
    /// Every triangle in world space (what the reference and the scene render consume).
    pub fn world_triangles(&self) -> Vec<[Vec3; 3]> {
        self.occluders
            .iter()
            .flat_map(|o| o.mesh.world_triangles(&o.transform))
            .collect()
    }

    /// The number of triangles over all occluders.
    pub fn triangle_count(&self) -> usize {
        self.occluders.iter().map(|o| o.mesh.triangle_count()).sum()
    }

    /// The spotlight (apex and intensity from [`SceneDesc::light`]), or `None` for a point light.
    pub fn spot_light(&self) -> Option<SpotLight> {
        self.spot.as_ref().map(|s| SpotLight {
            position: self.light.position,
            direction: s.direction,
            up: s.up,
            fov_deg: s.fov_deg,
            intensity: self.light.intensity,
        })
    }

    /// The scene file's JSON text for a `width × height` image (see the [module docs](self)).
    pub fn to_json(&self, width: u32, height: u32) -> String {
        self.to_json_with_lights(width, height, std::slice::from_ref(self))
    }

    /// This scene's `"lights"` entry: a point light, or a spotlight naming its texture file.
    fn light_json(&self) -> String {
        let l = &self.light;
        match &self.spot {
            None => format!(
                "{{ \"kind\": \"point\", \"position\": {}, \"intensity\": {} }}",
                vec3(l.position),
                vec3(l.intensity)
            ),
            Some(spot) => format!(
                "{{ \"kind\": \"spot\", \"position\": {}, \"direction\": {}, \"up\": {}, \"fov_deg\": {}, \"frustum\": \"square\", \"intensity\": {}, \"texture\": \"{}\" }}",
                vec3(l.position),
                vec3(spot.direction),
                vec3(spot.up),
                spot.fov_deg,
                vec3(l.intensity),
                spot.texture_file
            ),
        }
    }

    /// The scene file's JSON text with the camera, medium and occluders of `self` and the light
    /// of every scene in `lights` (a scene lit by several lights, each of which the volumetric
    /// pass renders on its own: see `fog::render_fog`).
    pub fn to_json_with_lights(&self, width: u32, height: u32, lights: &[SceneDesc]) -> String {
        let c = &self.camera;
        let mut s = format!("{{ \"width\": {width}, \"height\": {height},\n");
        let _ = writeln!(
            s,
            "  \"camera\": {{ \"eye\": {}, \"target\": {}, \"up\": {}, \"fov_y_deg\": {}, \"near\": {}, \"far\": {} }},",
            vec3(c.eye),
            vec3(c.target),
            vec3(c.up),
            c.fov_y_deg,
            c.near,
            c.far
        );
        let _ = writeln!(s, "  \"medium\": {{ \"beta\": {} }},", self.medium.beta);
        let lights: Vec<String> = lights.iter().map(SceneDesc::light_json).collect();
        let _ = writeln!(s, "  \"lights\": [ {} ],", lights.join(",\n              "));
        let entries: Vec<String> = self
            .occluders
            .iter()
            .map(|o| match &o.shape {
                Shape::Sphere { center, radius } => format!(
                    "{{ \"sphere\": {{ \"center\": {}, \"radius\": {radius} }} }}",
                    vec3(*center)
                ),
                Shape::Plane { point, normal } => format!(
                    "{{ \"plane\":  {{ \"point\": {}, \"normal\": {} }} }}",
                    vec3(*point),
                    vec3(*normal)
                ),
                Shape::Mesh { obj } => {
                    let m: Vec<String> = o
                        .transform
                        .to_cols_array()
                        .iter()
                        .map(|v| format!("{v}"))
                        .collect();
                    format!(
                        "{{ \"mesh\":   {{ \"obj\": \"{obj}\", \"transform\": [{}] }} }}",
                        m.join(", ")
                    )
                }
            })
            .collect();
        let _ = writeln!(
            s,
            "  \"occluders\": [ {} ] }}",
            entries.join(",\n                 ")
        );
        s
    }

    /// Writes the files `to_json` names into `dir`: the OBJ of every mesh occluder, and a
    /// spotlight's texture (linear RGB, 32-bit float EXR, so it reads back exactly).
    pub fn write_assets(&self, dir: &Path) -> Result<(), String> {
        for o in &self.occluders {
            if let Shape::Mesh { obj } = &o.shape {
                write_obj(&dir.join(obj), &o.mesh)?;
            }
        }
        if let Some(spot) = &self.spot {
            let t = &spot.texture;
            let rgb: Vec<f32> = t.texels().iter().flat_map(|v| v.to_array()).collect();
            write_exr(&dir.join(&spot.texture_file), t.width(), t.height(), &rgb)?;
        }
        Ok(())
    }

    /// Writes `dir/STEM_scene.json` (the files it names come from [`SceneDesc::write_assets`]).
    /// Returns its path.
    pub fn write_json(
        &self,
        dir: &Path,
        stem: &str,
        width: u32,
        height: u32,
    ) -> Result<PathBuf, String> {
        self.write_json_with_lights(dir, stem, width, height, std::slice::from_ref(self))
    }

    /// [`SceneDesc::write_json`] with the lights of every scene in `lights`
    /// ([`SceneDesc::to_json_with_lights`]).
    pub fn write_json_with_lights(
        &self,
        dir: &Path,
        stem: &str,
        width: u32,
        height: u32,
        lights: &[SceneDesc],
    ) -> Result<PathBuf, String> {
        let path = dir.join(format!("{stem}_scene.json"));
        std::fs::write(&path, self.to_json_with_lights(width, height, lights))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(path)
    }
}

/// `[x, y, z]` with the shortest decimal that reads back as the same f32.
fn vec3(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// Writes `mesh` as a Wavefront OBJ: `v x y z` lines, then `f a b c` (1-based) lines.
pub fn write_obj(path: &Path, mesh: &Mesh) -> Result<(), String> {
    let mut s = format!(
        "# crepuscular example mesh: {} vertices, {} triangles (model space)\n",
        mesh.positions().len(),
        mesh.triangle_count()
    );
    for p in mesh.positions() {
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for t in mesh.indices().chunks_exact(3) {
        let _ = writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

/// Concatenates meshes into one.
pub fn merge_meshes(meshes: &[Mesh]) -> Mesh {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for m in meshes {
        let base = positions.len() as u32;
        positions.extend_from_slice(m.positions());
        indices.extend(m.indices().iter().map(|i| i + base));
    }
    Mesh::new(positions, indices).expect("a union of valid meshes is valid")
}

/// The issue's camera: eye (0, 2, 8) looking at (0, 1, 0), y up, 45°, near 0.1, far 100.
pub fn issue_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 2.0, 8.0),
        target: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Y,
        fov_y_deg: 45.0,
        near: 0.1,
        far: 100.0,
    }
}

/// The ground plane y = 0 as a quad of half size 200.
pub fn ground() -> SceneOccluder {
    SceneOccluder {
        shape: Shape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
        },
        mesh: Mesh::quad(Vec3::ZERO, Vec3::Y, 200.0),
        transform: Mat4::IDENTITY,
        albedo: Vec3::splat(0.5),
    }
}

/// The issue's scene: a unit sphere at (0, 1, 0) (`uv_sphere` 64×32) over the plane y = 0, a
/// point light at (2, 5, 1) of intensity 40, β = 0.05, seen by [`issue_camera`].
pub fn sphere_scene() -> SceneDesc {
    let center = Vec3::new(0.0, 1.0, 0.0);
    SceneDesc {
        name: "sphere".into(),
        camera: issue_camera(),
        light: PointLight {
            position: Vec3::new(2.0, 5.0, 1.0),
            intensity: Vec3::splat(40.0),
        },
        spot: None,
        medium: Medium { beta: 0.05 },
        occluders: vec![
            SceneOccluder {
                shape: Shape::Sphere {
                    center,
                    radius: 1.0,
                },
                mesh: Mesh::uv_sphere(center, 1.0, 64, 32),
                transform: Mat4::IDENTITY,
                albedo: Vec3::new(0.7, 0.45, 0.3),
            },
            ground(),
        ],
        exposure: 2.0,
    }
}

/// A self-shadowing sculpture over the same plane, with the same camera and medium: five
/// stacked [`Mesh::crown`] rings of shrinking radius (240 pleats each, 4,800 triangles), turned
/// 20° about y, under a louvre of 24 thin slats (boxes) turned 10°. The light sits above the
/// louvre, so the slats cut the light into sheets that fall through the fog onto the crowns:
/// 5,088 triangles in two OBJ meshes, plus the ground.
pub fn sculpture_scene() -> SceneDesc {
    let crowns: Vec<Mesh> = (0..5)
        .map(|k| {
            let k = k as f32;
            Mesh::crown(
                Vec3::new(0.0, 0.05 + 0.55 * k, 0.0),
                1.5 - 0.2 * k,
                0.4,
                240,
            )
        })
        .collect();
    let (slats, pitch, half_width, half_thickness, y) = (24, 0.22f32, 0.06f32, 0.02f32, 3.3f32);
    let louvre: Vec<Mesh> = (0..slats)
        .map(|a| {
            let x = (a as f32 - 0.5 * (slats - 1) as f32) * pitch;
            Mesh::cuboid(
                Vec3::new(x - half_width, y - half_thickness, -2.6),
                Vec3::new(x + half_width, y + half_thickness, 2.6),
            )
        })
        .collect();
    SceneDesc {
        name: "sculpture".into(),
        camera: issue_camera(),
        light: PointLight {
            position: Vec3::new(0.4, 5.5, -0.6),
            intensity: Vec3::splat(80.0),
        },
        spot: None,
        medium: Medium { beta: 0.05 },
        occluders: vec![
            SceneOccluder {
                shape: Shape::Mesh {
                    obj: "sculpture_crowns.obj".into(),
                },
                mesh: merge_meshes(&crowns),
                transform: Mat4::from_rotation_y(20f32.to_radians()),
                albedo: Vec3::new(0.75, 0.6, 0.35),
            },
            SceneOccluder {
                shape: Shape::Mesh {
                    obj: "sculpture_louvre.obj".into(),
                },
                mesh: merge_meshes(&louvre),
                transform: Mat4::from_rotation_y(10f32.to_radians()),
                albedo: Vec3::new(0.35, 0.4, 0.5),
            },
            ground(),
        ],
        exposure: 2.0,
    }
}

/// Where the spotlight of [`spotlight_scene`] sits: above and to the side of the sphere, as in
/// the crate's spotlight accuracy test.
pub const SPOT_POSITION: Vec3 = Vec3::new(2.5, 5.0, 1.5);
/// What it is aimed at: the sphere's centre, which is also the camera's target.
pub const SPOT_TARGET: Vec3 = Vec3::new(0.0, 1.0, 0.0);

/// The issue's sphere over the plane, seen by [`issue_camera`], under a textured spotlight
/// instead of the point light: the square frustum of full angle `fov_deg` from
/// [`SPOT_POSITION`] aimed at [`SPOT_TARGET`], projecting [`LightTexture::cookie`]`(64)` (four
/// coloured sectors split by a dark cross, dark outside a disc) with intensity 60, β = 0.05. The
/// sphere's shadow runs down the middle of four coloured shafts. At 35° the frustum reaches
/// about a third of the view; at 90° nearly all of it.
pub fn spotlight_scene(name: &str, fov_deg: f32) -> SceneDesc {
    let center = Vec3::new(0.0, 1.0, 0.0);
    SceneDesc {
        name: name.into(),
        camera: issue_camera(),
        light: PointLight {
            position: SPOT_POSITION,
            intensity: Vec3::splat(60.0),
        },
        spot: Some(SpotDesc {
            direction: SPOT_TARGET - SPOT_POSITION,
            up: Vec3::Y,
            fov_deg,
            texture: LightTexture::cookie(64),
            texture_file: "spotlights_cookie.exr".into(),
        }),
        medium: Medium { beta: 0.05 },
        occluders: vec![
            SceneOccluder {
                shape: Shape::Sphere {
                    center,
                    radius: 1.0,
                },
                mesh: Mesh::uv_sphere(center, 1.0, 64, 32),
                transform: Mat4::IDENTITY,
                albedo: Vec3::new(0.7, 0.45, 0.3),
            },
            ground(),
        ],
        exposure: 2.0,
    }
}

/// Reads the triangles of a Wavefront OBJ file: `v x y z` and `f` lines (`f a b c …`, each
/// index optionally `a/t/n`, negative indices counted from the end); polygons are split into
/// triangle fans; every other line is ignored.
pub fn read_obj(path: &Path) -> Result<Mesh, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let bad = |what: &str| format!("{}:{}: {what}", path.display(), number + 1);
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let xyz: Vec<f32> = words
                    .take(3)
                    .map(|w| w.parse::<f32>().map_err(|_| bad("bad vertex")))
                    .collect::<Result<_, _>>()?;
                if xyz.len() != 3 {
                    return Err(bad("a vertex needs x y z"));
                }
                positions.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("f") => {
                let face: Vec<u32> = words
                    .map(|w| {
                        let k: i64 = w
                            .split('/')
                            .next()
                            .and_then(|i| i.parse().ok())
                            .ok_or_else(|| bad("bad face index"))?;
                        let n = positions.len() as i64;
                        let k = if k < 0 { n + k } else { k - 1 };
                        (0..n)
                            .contains(&k)
                            .then_some(k as u32)
                            .ok_or_else(|| bad("face index out of range"))
                    })
                    .collect::<Result<_, _>>()?;
                for k in 1..face.len().saturating_sub(1) {
                    indices.extend_from_slice(&[face[0], face[k], face[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Mesh::new(positions, indices).map_err(|e| format!("{}: {e}", path.display()))
}

/// The sculpture scene's camera, light and medium with a user's mesh instead of the crowns and
/// the louvre: the mesh scaled uniformly so that its largest extent is 3, centred on the y axis
/// and standing on the ground (written to the scene file as `obj`).
pub fn mesh_sculpture_scene(name: &str, mesh: Mesh, obj: &str) -> SceneDesc {
    let (lo, hi) = mesh.positions().iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let scale = 3.0 / (hi - lo).max_element().max(1e-12);
    let base = Vec3::new(0.5 * (lo.x + hi.x), lo.y, 0.5 * (lo.z + hi.z));
    let transform = Mat4::from_scale(Vec3::splat(scale)) * Mat4::from_translation(-base);
    let mut scene = sculpture_scene();
    scene.name = name.into();
    scene.occluders = vec![
        SceneOccluder {
            shape: Shape::Mesh { obj: obj.into() },
            mesh,
            transform,
            albedo: Vec3::new(0.75, 0.6, 0.35),
        },
        ground(),
    ];
    scene
}

/// A `size`² texture of vertical colour bands (magenta, cyan, white, orange) with dark gaps
/// between them: a "venetian blind" slide.
pub fn stripes_texture(size: u32) -> LightTexture {
    let colours = [
        Vec3::new(1.0, 0.15, 0.8),
        Vec3::new(0.1, 0.9, 1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(1.0, 0.5, 0.05),
    ];
    let texels = (0..size * size)
        .map(|k| {
            let band = 8.0 * ((k % size) as f32 + 0.5) / size as f32;
            if band.fract() < 0.3 {
                Vec3::ZERO
            } else {
                colours[band as usize % 4]
            }
        })
        .collect();
    LightTexture::new(size, size, texels).expect("a valid texture")
}

/// A `size`² texture: a blue-to-amber vertical gradient behind a dark 6 × 6 grid (a gobo).
pub fn grid_texture(size: u32) -> LightTexture {
    let texels = (0..size * size)
        .map(|k| {
            let (x, y) = (
                ((k % size) as f32 + 0.5) / size as f32,
                ((k / size) as f32 + 0.5) / size as f32,
            );
            let line = |t: f32| (6.0 * t).fract() < 0.18;
            if line(x) || line(y) {
                Vec3::ZERO
            } else {
                Vec3::new(0.2, 0.35, 1.0).lerp(Vec3::new(1.0, 0.6, 0.1), y)
            }
        })
        .collect();
    LightTexture::new(size, size, texels).expect("a valid texture")
}

/// Several textured spotlights on one stage: the sphere of [`sphere_scene`] and two square
/// pillars over the ground, seen by [`issue_camera`] through β = 0.05, lit by three spotlights
/// (a four-colour cookie from the front left, colour stripes from the right, a gradient grid
/// from behind). One [`SceneDesc`] per light, all with the same camera, medium and occluders:
/// the volumetric pass renders one light at a time (see `fog::render_fog`).
pub fn spotlights_scene(name: &str) -> Vec<SceneDesc> {
    let center = Vec3::new(0.0, 1.0, 0.0);
    let pillar = |x: f32, z: f32| SceneOccluder {
        shape: Shape::Mesh {
            obj: format!(
                "{name}_pillar_{}.obj",
                if x < 0.0 { "left" } else { "right" }
            ),
        },
        mesh: Mesh::cuboid(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 2.6, 0.2)),
        transform: Mat4::from_translation(Vec3::new(x, 0.0, z)),
        albedo: Vec3::splat(0.6),
    };
    let occluders = vec![
        SceneOccluder {
            shape: Shape::Sphere {
                center,
                radius: 1.0,
            },
            mesh: Mesh::uv_sphere(center, 1.0, 64, 32),
            transform: Mat4::IDENTITY,
            albedo: Vec3::new(0.7, 0.7, 0.7),
        },
        pillar(-2.0, -1.0),
        pillar(1.9, -1.4),
        ground(),
    ];
    let spot = |position: Vec3, target: Vec3, fov_deg: f32, intensity: f32, texture, file: &str| {
        SceneDesc {
            name: name.into(),
            camera: issue_camera(),
            light: PointLight {
                position,
                intensity: Vec3::splat(intensity),
            },
            spot: Some(SpotDesc {
                direction: target - position,
                up: Vec3::Y,
                fov_deg,
                texture,
                texture_file: format!("{name}_{file}.exr"),
            }),
            medium: Medium { beta: 0.05 },
            occluders: occluders.clone(),
            exposure: 2.0,
        }
    };
    vec![
        spot(
            Vec3::new(-2.5, 5.0, 2.0),
            Vec3::new(0.0, 0.5, 0.0),
            40.0,
            50.0,
            LightTexture::cookie(64),
            "cookie",
        ),
        spot(
            Vec3::new(3.5, 4.5, 0.0),
            Vec3::new(0.0, 0.8, -0.5),
            35.0,
            50.0,
            stripes_texture(64),
            "stripes",
        ),
        spot(
            Vec3::new(0.5, 6.0, -4.5),
            Vec3::new(0.0, 0.3, 0.5),
            38.0,
            70.0,
            grid_texture(64),
            "grid",
        ),
    ]
}
