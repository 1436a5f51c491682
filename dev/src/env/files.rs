//! The environment scenes' files.
//!
//! [`write_env_outputs`] writes, for a render called NAME:
//! - `NAME_radiance.exr`: the reflected radiance, linear RGB, 32-bit float, black where no
//!   object is hit (the background is not drawn);
//! - `NAME.png`: the same, tone-mapped ([`crate::image_io::write_png_tonemapped`]);
//! - `NAME_scene.json`: the scene, and the files it names, beside it.
//!
//! The scene file (right-handed, y up, pixel centres, row j = 0 at the top; the camera block is
//! the fog scenes' one, see [`crate::scenes`]):
//!
//! ```json
//! { "width": 512, "height": 512,
//!   "camera": { "eye": [3.2, 3, 4.6], "target": [0, 0.4, 0], "up": [0, 1, 0], "fov_y_deg": 40, "near": 0.1, "far": 50 },
//!   "name": "boxes", "exposure": 0.7,
//!   "environment": { "exr": "boxes_env.exr", "to_world": [1, 0, 0, 0, 0, -1, 0, 1, 0] },
//!   "objects": [ { "plane":  { "point": [0, 0, 0], "normal": [0, 1, 0], "half_size": 3, "albedo": [0.5, 0.5, 0.5], "obj": "boxes_0.obj" } },
//!                { "box":    { "center": [-0.7, 0.5, -0.3], "half_extents": [0.5, 0.5, 0.5], "albedo": [0.8, 0.3, 0.25], "obj": "boxes_1.obj" } },
//!                { "sphere": { "center": [0, 2.05, 0], "radius": 0.32, "albedo": [0.5, 0.5, 0.55], "obj": "robot_6.obj",
//!                              "material": { "kind": "phong", "albedo": [0.5, 0.5, 0.55], "specular": [0.4, 0.4, 0.4], "exponent": 60 } } } ] }
//! ```
//!
//! - **environment**: `exr` is the lat-long map exactly as used (procedural or loaded, saved
//!   with `EnvironmentMap::save_exr`), in the map's own z-up convention
//!   (`crepuscular::envmap`); `to_world` is the column-major 3×3 rotation R taking map
//!   directions to the world: world direction ω sees `map(Rᵀ·ω)`. Here always
//!   `Mat3::from_rotation_x(-FRAC_PI_2)`, the map's +z at world +y.
//! - **objects**: every object casts and receives shadows; there is no interreflection. The
//!   block names the analytic shape (`box`: centre and half extents; `sphere`: centre and
//!   radius; `plane`: a point, the unit normal and `half_size`, the half side of the finite
//!   square actually rendered) and its `albedo` (linear RGB, the Lambert albedo, or the
//!   diffuse albedo of a glossy BRDF). `obj` names a Wavefront OBJ (`v`, `vt`, `vn`,
//!   `f a/a/a b/b/b c/c/c`, world space) with the exact triangles and UVs both the pass and the ground truth used:
//!   the sphere is tessellated, so its analytic block is only approximately what was rendered.
//!   A `mesh` entry (`{ "mesh": { "obj": ..., "transform": [16 floats, column-major] } }`) is
//!   accepted by the format but no scene here uses one.
//! - **material** (only for a non-Lambert or textured object): the BRDF of
//!   `crepuscular::scene::Material`:
//!   - `"kind": "lambert"`: `albedo` (f = albedo/π);
//!   - `"kind": "phong"`: `albedo`, `specular`, `exponent` (f = albedo/π +
//!     specular·(e + 2)/(2π)·max(0, r·ωi)^e, the normalised modified Phong of the crate);
//!   - `"kind": "ggx"`: `albedo`, `f0` (Schlick's Fresnel at normal incidence), `roughness`
//!     (f = albedo/π·(1 − F) + D·G·F/(4(n·ωi)(n·ωo)), GGX D with α = roughness², Smith
//!     height-correlated G, Schlick F at ωi·h; see `Material::Ggx`);
//!   - `albedo_texture`: an EXR (linear RGB) that multiplies `albedo` per channel at the
//!     mesh's UV; `gloss_texture`: an EXR whose red channel multiplies `exponent` or
//!     `roughness` (the roughness then clamped to \[0.01, 1\]). UV (0, 0) is the texture's
//!     top-left corner. The ground truth looks each texture up at the nearest texel of the
//!     triangle's centroid UV (per triangle, see `scenes::env::reference_objects`); the pass
//!     filters it bilinearly per pixel, which is part of its error at texel edges.

use super::{EnvSetup, to_world};
use crate::image_io::{write_exr, write_png_tonemapped};
use crate::scenes::env::{SceneObject, Shape};
use crate::scenes::{json_start, vec3};
use crepuscular::scene::{LightTexture, Material};
use glam::{Mat3, Vec2, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The file names of an object's textures: `NAME_K_albedo.exr`, `NAME_K_gloss.exr`.
fn texture_files(name: &str, k: usize, o: &SceneObject) -> (Option<String>, Option<String>) {
    (
        o.albedo_texture
            .as_ref()
            .map(|_| format!("{name}_{k}_albedo.exr")),
        o.gloss_texture
            .as_ref()
            .map(|_| format!("{name}_{k}_gloss.exr")),
    )
}

/// The `"material"` block of a non-Lambert or textured object (see the module docs).
fn material_json(name: &str, k: usize, o: &SceneObject) -> Option<String> {
    let (albedo_tex, gloss_tex) = texture_files(name, k, o);
    let mut s = match o.material {
        Material::Lambert { albedo } => {
            if albedo_tex.is_none() && gloss_tex.is_none() {
                return None;
            }
            format!("\"kind\": \"lambert\", \"albedo\": {}", vec3(albedo))
        }
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => format!(
            "\"kind\": \"phong\", \"albedo\": {}, \"specular\": {}, \"exponent\": {exponent}",
            vec3(albedo),
            vec3(specular)
        ),
        Material::Ggx {
            albedo,
            f0,
            roughness,
        } => format!(
            "\"kind\": \"ggx\", \"albedo\": {}, \"f0\": {}, \"roughness\": {roughness}",
            vec3(albedo),
            vec3(f0)
        ),
    };
    if let Some(f) = albedo_tex {
        let _ = write!(s, ", \"albedo_texture\": \"{f}\"");
    }
    if let Some(f) = gloss_tex {
        let _ = write!(s, ", \"gloss_texture\": \"{f}\"");
    }
    Some(format!("\"material\": {{ {s} }}"))
}

fn albedo_of(m: &Material) -> Vec3 {
    match *m {
        Material::Lambert { albedo }
        | Material::Phong { albedo, .. }
        | Material::Ggx { albedo, .. } => albedo,
    }
}

/// The scene file's text for a `width × height` image (see the module docs).
pub fn env_scene_json(setup: &EnvSetup, width: u32, height: u32) -> String {
    let mut s = json_start(width, height, &setup.scene.camera);
    let _ = writeln!(
        s,
        "  \"name\": \"{}\", \"exposure\": {},",
        setup.name, setup.exposure
    );
    let r: Vec<String> = to_world()
        .to_cols_array()
        .iter()
        .map(|v| format!("{}", if v.abs() < 1e-6 { 0.0 } else { v.round() }))
        .collect();
    let _ = writeln!(
        s,
        "  \"environment\": {{ \"exr\": \"{}\", \"to_world\": [{}] }},",
        setup.env_file(),
        r.join(", ")
    );
    let entries: Vec<String> = setup
        .scene
        .objects
        .iter()
        .enumerate()
        .map(|(k, o)| {
            let albedo = vec3(albedo_of(&o.material));
            let obj = format!("{}_{k}.obj", setup.name);
            let (kind, shape) = match &o.shape {
                Shape::Box {
                    center,
                    half_extents,
                } => (
                    "box",
                    format!(
                        "\"center\": {}, \"half_extents\": {}",
                        vec3(*center),
                        vec3(*half_extents)
                    ),
                ),
                Shape::Sphere { center, radius } => (
                    "sphere",
                    format!("\"center\": {}, \"radius\": {radius}", vec3(*center)),
                ),
                Shape::Plane {
                    point,
                    normal,
                    half_size,
                } => (
                    "plane",
                    format!(
                        "\"point\": {}, \"normal\": {}, \"half_size\": {half_size}",
                        vec3(*point),
                        vec3(*normal)
                    ),
                ),
            };
            let material = material_json(&setup.name, k, o)
                .map(|m| format!(", {m}"))
                .unwrap_or_default();
            format!(
                "{{ \"{kind}\": {{ {shape}, \"albedo\": {albedo}, \"obj\": \"{obj}\"{material} }} }}"
            )
        })
        .collect();
    let _ = writeln!(
        s,
        "  \"objects\": [ {} ] }}",
        entries.join(",\n               ")
    );
    s
}

/// Writes an object's world-space triangles, UVs and normals as OBJ (`v`, `vt`, `vn`,
/// `f a/a/a b/b/b c/c/c`): exactly the mesh drawn, which `scene_file` reads back.
fn write_env_obj(path: &Path, o: &SceneObject) -> Result<(), String> {
    let v = o.mesh.vertices();
    let mut s = format!(
        "# crepuscular env object: {} vertices, {} triangles (world space)\n",
        v.len(),
        o.mesh.indices().len() / 3
    );
    for vert in v {
        let p = o.transform.transform_point3(Vec3::from(vert.position));
        let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
    }
    for vert in v {
        let uv = Vec2::from(vert.uv);
        let _ = writeln!(s, "vt {} {}", uv.x, uv.y);
    }
    let normals = Mat3::from_mat4(o.transform).inverse().transpose();
    for vert in v {
        let n = (normals * Vec3::from(vert.normal)).normalize();
        let _ = writeln!(s, "vn {} {} {}", n.x, n.y, n.z);
    }
    for t in o.mesh.indices().chunks_exact(3) {
        let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
        let _ = writeln!(s, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}");
    }
    std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
}

fn write_texture(path: &Path, t: &LightTexture) -> Result<(), String> {
    let rgb: Vec<f32> = t.texels().iter().flat_map(|v| v.to_array()).collect();
    write_exr(path, t.width(), t.height(), &rgb)
}

/// Writes the files the scene file names into `dir`: the map (`NAME_env.exr`), one OBJ per
/// object and the material textures. Returns their paths.
pub fn write_env_assets(dir: &Path, setup: &EnvSetup) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut written = Vec::new();
    let env = dir.join(setup.env_file());
    setup.env.save_exr(&env).map_err(|e| e.to_string())?;
    written.push(env);
    for (k, o) in setup.scene.objects.iter().enumerate() {
        let obj = dir.join(format!("{}_{k}.obj", setup.name));
        write_env_obj(&obj, o)?;
        written.push(obj);
        let (a, g) = texture_files(&setup.name, k, o);
        for (file, tex) in [(a, &o.albedo_texture), (g, &o.gloss_texture)] {
            if let (Some(file), Some(tex)) = (file, tex) {
                let p = dir.join(file);
                write_texture(&p, tex)?;
                written.push(p);
            }
        }
    }
    Ok(written)
}

/// Writes `dir/STEM_scene.json` for a `width × height` image. Returns its path.
pub fn write_env_json(
    dir: &Path,
    stem: &str,
    setup: &EnvSetup,
    width: u32,
    height: u32,
) -> Result<PathBuf, String> {
    let path = dir.join(format!("{stem}_scene.json"));
    std::fs::write(&path, env_scene_json(setup, width, height))
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// Writes `STEM.png`, `STEM_radiance.exr`, `STEM_scene.json` and the assets it names. Returns
/// the paths, the PNG first.
pub fn write_env_outputs(
    dir: &Path,
    stem: &str,
    setup: &EnvSetup,
    size: (u32, u32),
    rgb: &[f32],
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let png = dir.join(format!("{stem}.png"));
    write_png_tonemapped(&png, size.0, size.1, rgb, setup.exposure)?;
    let exr = dir.join(format!("{stem}_radiance.exr"));
    write_exr(&exr, size.0, size.1, rgb)?;
    let json = write_env_json(dir, stem, setup, size.0, size.1)?;
    let mut out = vec![png, exr, json];
    out.extend(write_env_assets(dir, setup)?);
    Ok(out)
}
