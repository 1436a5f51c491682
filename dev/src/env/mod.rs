//! What the environment-light examples (`env_boxes`, `env_robot`, `env_bench`, `paper_scenes`),
//! the environment tests and the stability sweep do around `EnvShadowPass`: load a scene into a
//! pass, render a frame into the caller's colour and depth targets and read it back (one copy
//! of the caller's frame), write the images and the scene file ([`files`]), and compare against
//! the ground truth (`reference::render_env_radiance`, cached by [`crate::reference`]).
//!
//! # Errors
//!
//! [`env_errors`]: relative RMSE √(Σ(Y − Y_ref)²/ΣY_ref²) of the luminance Y (Rec. 709) over
//! the pixels the reference's rays hit, and the 99th percentile of |Y − Y_ref| over the same
//! pixels (radiance units). Both are computable from `NAME_radiance.exr` and a reference
//! rendered from `NAME_scene.json` (the bench also writes the reference it used as EXR).

use crate::args::{Args, Opt};
use crate::image_io::rgba_to_rgb;
use crate::metrics::percentile;
use crate::scenes::env::EnvSceneDesc;
use crate::targets::{DEPTH_FORMAT, color_target, depth_target, read_texels, wait_idle};
use crepuscular::env::{
    EnvFrame, EnvInstance, EnvMethod, EnvShadowConfig, EnvShadowPass, EnvShadowPlan, EnvTargets,
};
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming};
use crepuscular::reference::EnvScene;
use crepuscular::scene::FrameCamera;
use glam::{Mat3, Vec3};
use std::path::{Path, PathBuf};
use std::time::Instant;

mod files;

pub use files::{env_scene_json, write_env_assets, write_env_json, write_env_outputs};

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
        scene: crate::scenes::env::boxes(48),
        env: env.unwrap_or_else(default_sky),
        exposure: 0.7,
    }
}

/// The robot scene (`scenes::robot(16)`) under `env` (default: the procedural studio).
pub fn robot_setup(env: Option<EnvironmentMap>) -> EnvSetup {
    EnvSetup {
        name: "robot".into(),
        scene: crate::scenes::env::robot(16),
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

/// The default configuration with the examples' colour format ([`COLOR_FORMAT`]: 64
/// directions, 4 bands).
pub fn default_config() -> EnvShadowConfig {
    EnvShadowConfig {
        color_format: COLOR_FORMAT,
        depth_format: DEPTH_FORMAT,
        ..Default::default()
    }
}

/// [`default_config`] with `directions` and `bands`.
pub fn env_config(directions: u32, bands: u32) -> EnvShadowConfig {
    EnvShadowConfig {
        directions,
        bands,
        ..default_config()
    }
}

/// Creates a pass with `config` and inserts every object's mesh and textures of `scene`; the
/// environment is not set (`set_environment_ms` is 0).
pub fn load_scene(
    ctx: &GpuContext,
    config: &EnvShadowConfig,
    scene: &EnvSceneDesc,
) -> Result<LoadedEnv, String> {
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut pass = EnvShadowPass::new(device, config).map_err(|e| e.to_string())?;
    let instances = scene.insert_into(&mut pass, device, queue);
    Ok(LoadedEnv {
        pass,
        instances,
        set_environment_ms: 0.0,
    })
}

/// [`load_scene`] of the setup's scene, and its environment set (map +z at world +y).
pub fn load_env(
    ctx: &GpuContext,
    config: &EnvShadowConfig,
    setup: &EnvSetup,
) -> Result<LoadedEnv, String> {
    let mut loaded = load_scene(ctx, config, &setup.scene)?;
    let start = Instant::now();
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &setup.env, to_world())
        .map_err(|e| e.to_string())?;
    loaded.set_environment_ms = start.elapsed().as_secs_f64() * 1e3;
    Ok(loaded)
}

/// The caller's targets: colour ([`COLOR_FORMAT`] in the examples) and `Depth32Float` depth.
pub struct EnvTargetSet {
    /// Colour (`COPY_SRC`, read back by [`read_env_radiance`]).
    pub color: wgpu::Texture,
    /// Depth.
    pub depth: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
}

/// Targets of `size`, the colour in `format`.
pub fn env_targets(
    ctx: &GpuContext,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> EnvTargetSet {
    let color = color_target(ctx, "env colour", size, format);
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

/// One frame: `prepare` (`camera`, `loaded.instances`, `method`), `record` (or `record_timed`)
/// over targets cleared to black, submit, wait until idle.
pub fn render_env_frame(
    ctx: &GpuContext,
    loaded: &mut LoadedEnv,
    camera: impl Into<FrameCamera>,
    method: EnvMethod,
    targets: &EnvTargetSet,
    timer: Option<&mut GpuTimer>,
) -> Result<EnvFrameResult, String> {
    let size = (targets.color.width(), targets.color.height());
    let frame = EnvFrame {
        camera: camera.into(),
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

/// The colour target's RGB (three values per pixel, row 0 at the top; `Rgba32Float` or
/// `Rgba16Float`).
pub fn read_env_radiance(ctx: &GpuContext, targets: &EnvTargetSet) -> Vec<f32> {
    rgba_to_rgb(&read_texels(ctx, &targets.color))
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
    let targets = env_targets(ctx, size, config.color_format);
    let result = render_env_frame(ctx, &mut loaded, setup.scene.camera, method, &targets, None)?;
    let rgb = read_env_radiance(ctx, &targets);
    Ok((result, rgb))
}

/// The tests' frame: `render_env_frame` with the scene's camera into new [`COLOR_FORMAT`]
/// targets of `size`, and the radiance read back (one RGB per pixel). Panics on an error.
pub fn render_frame(
    ctx: &GpuContext,
    loaded: &mut LoadedEnv,
    scene: &EnvSceneDesc,
    method: EnvMethod,
    size: (u32, u32),
) -> (EnvShadowPlan, Vec<Vec3>) {
    let targets = env_targets(ctx, size, COLOR_FORMAT);
    let frame =
        render_env_frame(ctx, loaded, scene.camera, method, &targets, None).expect("a frame");
    let pixels = read_env_radiance(ctx, &targets)
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    (frame.plan, pixels)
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

/// The options of `env_boxes` and `env_robot`.
pub const EXAMPLE_OPTS: &[Opt] = &[
    crate::args::WIDTH,
    crate::args::HEIGHT,
    crate::args::OUT,
    Opt {
        name: "--env",
        takes_value: true,
        help: "environment map, .hdr or .exr, lat-long, z up (default: procedural)",
    },
];

/// The whole of `env_boxes` and `env_robot`: parse the options, build the scene under its map,
/// render one frame with the paper's method, print the plan and write the files as `stem`.
pub fn env_example_main(stem: &str, about: &str, make: fn(Option<EnvironmentMap>) -> EnvSetup) {
    let args = Args::parse(about, EXAMPLE_OPTS);
    let size = args.size(512);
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
        let (frame, rgb) = render_env_image(&ctx, &setup, &config, EnvMethod::default(), size)?;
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
