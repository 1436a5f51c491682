//! What the environment-light examples (`env_boxes`, `env_robot`, `env_bench`, `paper_scenes`)
//! do around `EnvShadowPass`: load a scene into a pass, render a frame into an `Rgba32Float`
//! colour and `Depth32Float` depth target and read it back, write the images and the scene
//! file, and compare against the cached ground truth (`reference::render_env_radiance`).
//!
//! # Files
//!
//! [`write_env_outputs`] writes, for a render called NAME:
//! - `NAME_radiance.exr`: the reflected radiance, linear RGB, 32-bit float, black where no
//!   object is hit (the background is not drawn);
//! - `NAME.png`: the same, tone-mapped ([`super::image_io::write_png_tonemapped`]);
//! - `NAME_scene.json`: the scene, and the files it names, beside it.
//!
//! The scene file (right-handed, y up, pixel centres, row j = 0 at the top; the camera block is
//! the fog scenes' one, see [`super::scenes`]):
//!
//! ```json
//! { "width": 512, "height": 512,
//!   "camera": { "eye": [3.2, 3, 4.6], "target": [0, 0.4, 0], "up": [0, 1, 0], "fov_y_deg": 40, "near": 0.1, "far": 50 },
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
//!   diffuse albedo of a glossy BRDF). `obj` names a Wavefront OBJ (`v`, `vt`, `f a/a b/b c/c`,
//!   world space) with the exact triangles and UVs both the pass and the ground truth used:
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
//!     triangle's centroid UV (per triangle, see `env::scenes::reference_objects`); the pass
//!     filters it bilinearly per pixel, which is part of its error at texel edges.
//!
//! # Errors
//!
//! [`env_errors`]: relative RMSE √(Σ(Y − Y_ref)²/ΣY_ref²) of the luminance Y (Rec. 709) over
//! the pixels the reference's rays hit, and the 99th percentile of |Y − Y_ref| over the same
//! pixels (radiance units). Both are computable from `NAME_radiance.exr` and a reference
//! rendered from `NAME_scene.json` (the bench also writes the reference it used as EXR).
//!
//! # The reference cache
//!
//! [`cached_env_reference`] keeps the ground truth in `DIR/cache/` as a raw f32 file (RGB and
//! the hit flag per pixel), named after the scene, size and sample count and keyed by a hash of
//! everything it depends on (camera, map texels, rotation, every triangle and material, size,
//! samples, seed).

use super::image_io::{read_f32_file, write_exr, write_f32_file, write_png_tonemapped};
use super::metrics::percentile;
use super::render::{depth_target, wait_idle};
use crepuscular::env::scenes::{EnvSceneDesc, SceneObject, Shape};
use crepuscular::env::{
    EnvFrame, EnvInstance, EnvMethod, EnvShadowConfig, EnvShadowPass, EnvShadowPlan, EnvTargets,
};
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming};
use crepuscular::reference::{
    EnvReferenceOptions, EnvScene, render_env_radiance, render_env_radiance_with_progress,
};
use crepuscular::scene::{LightTexture, Material};
use glam::{Mat3, Vec2, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The colour format the examples render into (read back exactly).
pub const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// The map's +z at world +y (the examples' worlds are y-up).
pub fn to_world() -> Mat3 {
    Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

/// A scene with its environment, ready to render and describe.
#[derive(Clone, Debug)]
pub struct EnvSetup {
    /// The scene's short name ("boxes", "robot"): the prefix of its asset files.
    pub name: String,
    /// Camera and objects.
    pub scene: EnvSceneDesc,
    /// The lat-long map (z up).
    pub env: EnvironmentMap,
    /// Exposure for the tone-mapped PNG.
    pub exposure: f32,
}

impl EnvSetup {
    /// The map's file name in the scene file.
    pub fn env_file(&self) -> String {
        format!("{}_env.exr", self.name)
    }

    /// The ground-truth scene.
    pub fn reference_scene(&self) -> EnvScene {
        self.scene.reference_scene(&self.env, to_world())
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.scene
            .objects
            .iter()
            .map(|o| o.mesh.triangle_count())
            .sum()
    }
}

/// The map of `--env FILE` (`.hdr` or `.exr`), or `default` when none was given.
pub fn environment_from(
    path: Option<&str>,
    default: EnvironmentMap,
) -> Result<EnvironmentMap, String> {
    match path {
        None => Ok(default),
        Some(p) => EnvironmentMap::load(Path::new(p)).map_err(|e| e.to_string()),
    }
}

/// The boxes scene (`scenes::boxes(48)`) under `env` (default: the procedural sky).
pub fn boxes_setup(env: Option<EnvironmentMap>) -> EnvSetup {
    EnvSetup {
        name: "boxes".into(),
        scene: crepuscular::env::scenes::boxes(48),
        env: env.unwrap_or_else(default_sky),
        exposure: 0.7,
    }
}

/// The robot scene (`scenes::robot(16)`) under `env` (default: the procedural studio).
pub fn robot_setup(env: Option<EnvironmentMap>) -> EnvSetup {
    EnvSetup {
        name: "robot".into(),
        scene: crepuscular::env::scenes::robot(16),
        env: env.unwrap_or_else(default_studio),
        exposure: 1.0,
    }
}

/// `EnvironmentMap::sky(512, 256, (0.4, 0.3, 0.85), 3°, 300)`.
pub fn default_sky() -> EnvironmentMap {
    EnvironmentMap::sky(512, 256, Vec3::new(0.4, 0.3, 0.85), 3.0, 300.0)
}

/// `EnvironmentMap::studio(512, 256, 20)`.
pub fn default_studio() -> EnvironmentMap {
    EnvironmentMap::studio(512, 256, 20.0)
}

/// A pass holding a scene's meshes and textures, with its environment set, and the instances
/// that draw the scene.
pub struct LoadedEnv {
    /// The pass.
    pub pass: EnvShadowPass,
    /// One instance per object, in the scene's order (all cast and receive).
    pub instances: Vec<EnvInstance>,
    /// `set_environment`'s CPU milliseconds (directions, mip chain, lighting table).
    pub set_environment_ms: f64,
}

/// The default configuration with the examples' colour format, and `directions` and `bands`.
pub fn env_config(directions: u32, bands: u32) -> EnvShadowConfig {
    EnvShadowConfig {
        directions,
        bands,
        color_format: COLOR_FORMAT,
        depth_format: super::render::DEPTH_FORMAT,
        ..Default::default()
    }
}

/// Creates a pass with `config`, inserts every object's mesh and textures, and sets the
/// environment (map +z at world +y).
pub fn load_env(
    ctx: &GpuContext,
    config: &EnvShadowConfig,
    setup: &EnvSetup,
) -> Result<LoadedEnv, String> {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut pass = EnvShadowPass::new(device, config).map_err(|e| e.to_string())?;
    let instances = setup.scene.insert_into(&mut pass, device, queue);
    let start = Instant::now();
    pass.set_environment(device, queue, &setup.env, to_world())
        .map_err(|e| e.to_string())?;
    Ok(LoadedEnv {
        pass,
        instances,
        set_environment_ms: start.elapsed().as_secs_f64() * 1e3,
    })
}

/// The caller's targets: `Rgba32Float` colour and `Depth32Float` depth.
pub struct EnvTargetSet {
    /// Colour (`COPY_SRC`, read back by [`read_env_radiance`]).
    pub color: wgpu::Texture,
    /// Depth.
    pub depth: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
}

/// Targets of `size`.
pub fn env_targets(ctx: &GpuContext, size: (u32, u32)) -> EnvTargetSet {
    let color = super::render::color_target(ctx, "env colour", size, COLOR_FORMAT);
    let depth = depth_target(ctx, size);
    EnvTargetSet {
        color_view: color.create_view(&Default::default()),
        depth_view: depth.create_view(&Default::default()),
        color,
        depth,
    }
}

/// What one frame did.
pub struct EnvFrameResult {
    /// The plan `prepare` returned.
    pub plan: EnvShadowPlan,
    /// `prepare`'s CPU milliseconds.
    pub prepare_ms: f64,
    /// Wall-clock milliseconds from `queue.submit` until the device is idle.
    pub wall_ms: f64,
    /// The timer's scopes ("shadow k", "visibility", "shade"), when a timer was given.
    pub scopes: Vec<ScopeTiming>,
}

/// One frame: `prepare` (the scene's camera, `loaded.instances`, `method`), `record` (or
/// `record_timed`) over targets cleared to black, submit, wait until idle.
pub fn render_env_frame(
    ctx: &GpuContext,
    loaded: &mut LoadedEnv,
    setup: &EnvSetup,
    method: EnvMethod,
    targets: &EnvTargetSet,
    timer: Option<&mut GpuTimer>,
) -> Result<EnvFrameResult, String> {
    let size = (targets.color.width(), targets.color.height());
    let frame = EnvFrame {
        camera: setup.scene.camera,
        instances: &loaded.instances,
        method,
        size,
    };
    let start = Instant::now();
    let plan = loaded
        .pass
        .prepare(&ctx.device, &ctx.queue, &frame)
        .map_err(|e| e.to_string())?;
    let prepare_ms = start.elapsed().as_secs_f64() * 1e3;
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    let t = EnvTargets {
        color: &targets.color_view,
        depth: &targets.depth_view,
        clear: Some(wgpu::Color::BLACK),
    };
    let mut timer = timer;
    match timer.as_deref_mut() {
        Some(timer) => {
            loaded
                .pass
                .record_timed(&mut encoder, &t, timer)
                .map_err(|e| e.to_string())?;
            timer.resolve(&mut encoder);
        }
        None => loaded
            .pass
            .record(&mut encoder, &t)
            .map_err(|e| e.to_string())?,
    }
    let start = Instant::now();
    ctx.queue.submit([encoder.finish()]);
    wait_idle(ctx);
    let wall_ms = start.elapsed().as_secs_f64() * 1e3;
    let scopes = match timer {
        Some(timer) => timer.read(&ctx.device).map_err(|e| e.to_string())?,
        None => Vec::new(),
    };
    Ok(EnvFrameResult {
        plan,
        prepare_ms,
        wall_ms,
        scopes,
    })
}

/// The colour target's RGB (three values per pixel, row 0 at the top).
pub fn read_env_radiance(ctx: &GpuContext, targets: &EnvTargetSet) -> Result<Vec<f32>, String> {
    let data = ctx
        .read_texture_f32(&targets.color)
        .map_err(|e| e.to_string())?;
    Ok(super::image_io::rgba_to_rgb(&data))
}

/// Loads `setup` with `config`, renders one frame with `method` at `size`, and reads it back.
pub fn render_env_image(
    ctx: &GpuContext,
    setup: &EnvSetup,
    config: &EnvShadowConfig,
    method: EnvMethod,
    size: (u32, u32),
) -> Result<(EnvFrameResult, Vec<f32>), String> {
    let mut loaded = load_env(ctx, config, setup)?;
    let targets = env_targets(ctx, size);
    let result = render_env_frame(ctx, &mut loaded, setup, method, &targets, None)?;
    let rgb = read_env_radiance(ctx, &targets)?;
    Ok((result, rgb))
}

fn vec3(v: Vec3) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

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
    let c = &setup.scene.camera;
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

/// Writes an object's world-space triangles and UVs as OBJ (`v`, `vt`, `f a/a b/b c/c`).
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
    for t in o.mesh.indices().chunks_exact(3) {
        let (a, b, c) = (t[0] + 1, t[1] + 1, t[2] + 1);
        let _ = writeln!(s, "f {a}/{a} {b}/{b} {c}/{c}");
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

/// How far a render is from the ground truth (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvErrors {
    /// √(Σ(Y − Y_ref)²/ΣY_ref²) over the reference's hit pixels.
    pub rel_rmse: f64,
    /// 99th percentile of |Y − Y_ref| over the same pixels.
    pub p99_abs: f64,
    /// The mean reference luminance over them (to put `p99_abs` in scale).
    pub mean_ref: f64,
}

/// Rec. 709 luminance.
pub fn luminance(rgb: &[f32]) -> f64 {
    0.2126 * f64::from(rgb[0]) + 0.7152 * f64::from(rgb[1]) + 0.0722 * f64::from(rgb[2])
}

/// The errors of `got` (RGB) against `reference` (RGB) over the pixels where `hit`.
pub fn env_errors(got: &[f32], reference: &[f32], hit: &[bool]) -> EnvErrors {
    assert_eq!(got.len(), reference.len(), "env_errors: sizes differ");
    let (mut num, mut den, mut sum) = (0.0, 0.0, 0.0);
    let mut abs = Vec::new();
    for ((g, r), h) in got.chunks_exact(3).zip(reference.chunks_exact(3)).zip(hit) {
        if *h {
            let (yg, yr) = (luminance(g), luminance(r));
            num += (yg - yr).powi(2);
            den += yr * yr;
            sum += yr;
            abs.push((yg - yr).abs());
        }
    }
    abs.sort_by(f64::total_cmp);
    EnvErrors {
        rel_rmse: (num / den.max(1e-300)).sqrt(),
        p99_abs: percentile(&abs, 0.99),
        mean_ref: sum / abs.len().max(1) as f64,
    }
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

fn material_floats(m: &Material) -> Vec<f32> {
    match *m {
        Material::Lambert { albedo } => vec![0.0, albedo.x, albedo.y, albedo.z],
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => [1.0]
            .into_iter()
            .chain(albedo.to_array())
            .chain(specular.to_array())
            .chain([exponent])
            .collect(),
        Material::Ggx {
            albedo,
            f0,
            roughness,
        } => [2.0]
            .into_iter()
            .chain(albedo.to_array())
            .chain(f0.to_array())
            .chain([roughness])
            .collect(),
    }
}

/// The cache key of a reference image.
pub fn env_cache_key(
    scene: &EnvScene,
    width: u32,
    height: u32,
    options: &EnvReferenceOptions,
) -> u64 {
    let mut floats: Vec<f32> = Vec::new();
    let c = &scene.camera;
    floats.extend(c.eye.to_array());
    floats.extend(c.target.to_array());
    floats.extend(c.up.to_array());
    floats.extend([c.fov_y_deg, c.near, c.far]);
    floats.extend(scene.to_world.to_cols_array());
    floats.extend([
        scene.environment.width() as f32,
        scene.environment.height() as f32,
    ]);
    floats.extend(scene.environment.rgb_floats());
    for o in &scene.objects {
        floats.extend(material_floats(&o.material));
        floats.push(o.triangles.len() as f32);
        for t in &o.triangles {
            for v in t {
                floats.extend(v.to_array());
            }
        }
    }
    let mut h = fnv1a(b"crepuscular env reference v1", 0xcbf2_9ce4_8422_2325);
    for v in [width, height, options.samples] {
        h = fnv1a(&v.to_le_bytes(), h);
    }
    h = fnv1a(&options.seed.to_le_bytes(), h);
    h = fnv1a(format!("{:?}", options.strategy).as_bytes(), h);
    fnv1a(bytemuck::cast_slice(&floats), h)
}

/// The ground truth of `setup` at `size` with `samples` samples per pixel: RGB (three values
/// per pixel) and the hit mask, read from `dir/cache/` when cached, else rendered on every
/// core and stored. Prints what it does, with an estimate of the total from a 32×32 pilot
/// render, and shows a progress bar over the rows while rendering (on a terminal). Returns the image, the mask
/// and whether it came from the cache.
pub fn cached_env_reference(
    dir: &Path,
    setup: &EnvSetup,
    size: (u32, u32),
    samples: u32,
) -> Result<(Vec<f32>, Vec<bool>, bool), String> {
    let (w, h) = size;
    let scene = setup.reference_scene();
    let options = EnvReferenceOptions {
        samples,
        ..Default::default()
    };
    let key = env_cache_key(&scene, w, h, &options);
    let cache = dir.join("cache");
    std::fs::create_dir_all(&cache).map_err(|e| format!("{}: {e}", cache.display()))?;
    let path = cache.join(format!(
        "env_reference_{}_{w}x{h}_{samples}spp_{key:016x}.f32",
        setup.name
    ));
    let n = (w * h) as usize;
    if let Some(values) = read_f32_file(&path, 4 * n) {
        println!("  reference: cached in {}", path.display());
        let rgb = values
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect();
        let hit = values.chunks_exact(4).map(|c| c[3] > 0.5).collect();
        return Ok((rgb, hit, true));
    }
    // A pilot at 32×32 (1/256 of 512²) for the estimate.
    let pilot_start = Instant::now();
    render_env_radiance(&scene, 32, 32, &options).map_err(|e| e.to_string())?;
    let estimate = pilot_start.elapsed().as_secs_f64() * f64::from(w * h) / 1024.0;
    println!(
        "  reference: rendering {w}×{h} at {samples} samples, {} triangles, about {estimate:.0} s (cache: {})",
        scene.all_triangles().len(),
        path.display()
    );
    let start = Instant::now();
    let bar = super::progress::bar(u64::from(h), "reference rows");
    let image = render_env_radiance_with_progress(&scene, w, h, &options, &|done| {
        bar.set_position(u64::from(done))
    })
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    println!(
        "  reference: done in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let mut values = Vec::with_capacity(4 * n);
    for (l, hit) in image.radiance.iter().zip(&image.hit) {
        values.extend([l.x, l.y, l.z, if *hit { 1.0 } else { 0.0 }]);
    }
    write_f32_file(&path, &values)?;
    let rgb = image.radiance.iter().flat_map(|v| v.to_array()).collect();
    Ok((rgb, image.hit, false))
}

/// The options of `env_boxes` and `env_robot`.
pub const EXAMPLE_OPTS: &[super::args::Opt] = &[
    super::args::Opt {
        name: "--width",
        takes_value: true,
        help: "image width (default 512)",
    },
    super::args::Opt {
        name: "--height",
        takes_value: true,
        help: "image height (default 512)",
    },
    super::args::Opt {
        name: "--out",
        takes_value: true,
        help: "output folder (default out)",
    },
    super::args::Opt {
        name: "--env",
        takes_value: true,
        help: "environment map, .hdr or .exr, lat-long, z up (default: procedural)",
    },
];

/// The whole of `env_boxes` and `env_robot`: parse the options, build the scene under its map,
/// render one frame with the paper's method, print the plan and write the files as `stem`.
pub fn env_example_main(stem: &str, about: &str, make: fn(Option<EnvironmentMap>) -> EnvSetup) {
    let args = super::args::Args::parse(about, EXAMPLE_OPTS);
    let size = (args.value("--width", 512), args.value("--height", 512));
    let out = PathBuf::from(args.value("--out", "out".to_string()));
    let env_path: Option<String> = args
        .has("--env")
        .then(|| args.value("--env", String::new()));
    let run = || -> Result<(), String> {
        let env = match env_path.as_deref() {
            Some(p) => Some(environment_from(
                Some(p),
                EnvironmentMap::constant(1, 1, Vec3::ONE),
            )?),
            None => None,
        };
        let setup = make(env);
        // Step 1: a context.
        let ctx = GpuContext::new().map_err(|e| e.to_string())?;
        println!("{}", ctx.describe());
        // Steps 2–7: pass, meshes, environment, prepare, record, submit, read back.
        let config = env_config(64, 4);
        let (frame, rgb) = render_env_image(&ctx, &setup, &config, EnvMethod::ShVisibility, size)?;
        print!("{}", frame.plan);
        println!(
            "{}: {} objects, {} triangles, map {}×{}; prepare {:.1} ms, frame {:.0} ms (wall clock, submit to idle) at {}×{}",
            stem,
            setup.scene.objects.len(),
            setup.triangle_count(),
            setup.env.width(),
            setup.env.height(),
            frame.prepare_ms,
            frame.wall_ms,
            size.0,
            size.1
        );
        // Step 8: the files.
        for p in write_env_outputs(&out, stem, &setup, size, &rgb)? {
            println!("wrote {}", p.display());
        }
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("{stem}: {e}");
        std::process::exit(1);
    }
}
