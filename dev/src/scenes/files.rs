//! The fog scenes' files: `STEM_scene.json` (the format in the [module docs](super)), the OBJ
//! and texture files it names, and reading a user's OBJ.

use super::{SceneDesc, Shape};
use crate::image_io::write_exr;
use crepuscular::scene::{Camera, Mesh};
use glam::Vec3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

impl SceneDesc {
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
                "{{ \"kind\": \"spot\", \"position\": {}, \"direction\": {}, \"up\": {}, \"fov_deg\": {}, \"frustum\": \"square\", \"intensity\": {}{} }}",
                vec3(l.position),
                vec3(spot.direction),
                vec3(spot.up),
                spot.fov_deg,
                vec3(l.intensity),
                self.spot_texture()
                    .map_or(String::new(), |(_, file)| format!(
                        ", \"texture\": \"{file}\""
                    ))
            ),
        }
    }

    /// The scene file's JSON text with the camera, medium and occluders of `self` and the light
    /// of every scene in `lights` (a scene lit by several lights, each of which the volumetric
    /// pass renders on its own: see `fog::render_fog`).
    pub fn to_json_with_lights(&self, width: u32, height: u32, lights: &[SceneDesc]) -> String {
        let mut s = json_start(width, height, &self.camera);
        let _ = writeln!(
            s,
            "  \"name\": \"{}\", \"exposure\": {},",
            self.name, self.exposure
        );
        let _ = writeln!(s, "  \"medium\": {{ \"beta\": {} }},", self.medium.beta);
        let lights: Vec<String> = lights.iter().map(SceneDesc::light_json).collect();
        let _ = writeln!(s, "  \"lights\": [ {} ],", lights.join(",\n              "));
        let entries: Vec<String> = self
            .occluders
            .iter()
            .enumerate()
            .map(|(k, o)| {
                let albedo = vec3(o.albedo);
                match &o.shape {
                    Shape::Sphere { center, radius } => format!(
                        "{{ \"sphere\": {{ \"center\": {}, \"radius\": {radius}, \"albedo\": {albedo}, \"obj\": \"{}\" }} }}",
                        vec3(*center),
                        self.sphere_obj(k)
                    ),
                    Shape::Plane { point, normal } => format!(
                        "{{ \"plane\":  {{ \"point\": {}, \"normal\": {}, \"half_size\": {}, \"albedo\": {albedo} }} }}",
                        vec3(*point),
                        vec3(*normal),
                        quad_half_size(o, *point)
                    ),
                    Shape::Mesh { obj } => {
                        let m: Vec<String> = o
                            .transform
                            .to_cols_array()
                            .iter()
                            .map(|v| format!("{v}"))
                            .collect();
                        format!(
                            "{{ \"mesh\":   {{ \"obj\": \"{obj}\", \"transform\": [{}], \"albedo\": {albedo} }} }}",
                            m.join(", ")
                        )
                    }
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

    /// The OBJ file of occluder `k` when it is a sphere: the triangles actually drawn.
    fn sphere_obj(&self, k: usize) -> String {
        format!("{}_sphere_{k}.obj", self.name)
    }

    /// Writes the files `to_json` names into `dir`: the OBJ of every mesh occluder and of
    /// every sphere's tessellation, and a spotlight's texture (linear RGB, 32-bit float EXR, so it reads back exactly).
    pub fn write_assets(&self, dir: &Path) -> Result<(), String> {
        for (k, o) in self.occluders.iter().enumerate() {
            match &o.shape {
                Shape::Mesh { obj } => write_obj(&dir.join(obj), &o.mesh)?,
                // The tessellation actually drawn, in world space.
                Shape::Sphere { .. } => {
                    let positions: Vec<Vec3> = o
                        .mesh
                        .positions()
                        .iter()
                        .map(|&p| o.transform.transform_point3(p))
                        .collect();
                    let mesh = Mesh::new(positions, o.mesh.indices().to_vec())
                        .map_err(|e| e.to_string())?;
                    write_obj(&dir.join(self.sphere_obj(k)), &mesh)?;
                }
                Shape::Plane { .. } => {}
            }
        }
        if let Some((t, file)) = self.spot_texture() {
            let rgb: Vec<f32> = t.texels().iter().flat_map(|v| v.to_array()).collect();
            write_exr(&dir.join(file), t.width(), t.height(), &rgb)?;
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

/// The half size of a plane occluder's quad (its corners are `half_size·√2` from `point`),
/// rounded to 6 significant digits so that the ground's 200 reads as 200.
fn quad_half_size(o: &super::SceneOccluder, point: Vec3) -> f32 {
    let corner = o
        .mesh
        .world_triangles(&o.transform)
        .iter()
        .flatten()
        .map(|p| p.distance(point))
        .fold(0.0f32, f32::max);
    let h = f64::from(corner) / std::f64::consts::SQRT_2;
    let scale = 10f64.powi(5 - h.abs().max(1e-30).log10().floor() as i32);
    ((h * scale).round() / scale) as f32
}

/// The scene files' first lines, shared by the fog and the environment scenes: the opening
/// brace, the image size and the camera block, each line ending in a comma.
pub(crate) fn json_start(width: u32, height: u32, c: &Camera) -> String {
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
    s
}

/// `[x, y, z]` with the shortest decimal that reads back as the same f32.
pub(crate) fn vec3(v: Vec3) -> String {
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
