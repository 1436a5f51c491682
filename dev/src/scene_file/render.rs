//! Renders any scene file with any method (what `examples/render_scene.rs` and the viewer do),
//! writes its images, and measures it against the exact reference.

use super::SceneFile;
use crate::env::{env_errors, env_targets, load_env, read_env_radiance, render_env_frame};
use crate::fog::{FogSettings, render_fog_timed};
use crate::image_io::{write_exr, write_png_tonemapped};
use crate::metrics::relative_rmse_mae;
use crate::reference::{
    render_spot_with_progress, render_with_progress, spot_scene, volumetric_scene,
};
use crepuscular::env::{EnvMethod, EnvShadowConfig};
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming};
use crepuscular::reference::{EnvReferenceOptions, render_env_radiance_with_progress};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU32, Ordering};

/// The method of either pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// The volumetric pass's method (fog scenes).
    Fog(crepuscular::volumetric::Method),
    /// The environment pass's method (environment scenes).
    Env(EnvMethod),
}

impl Method {
    /// Parses `hybrid`, `brute-force`, `light-volume`, `auto` (fog, with `steps`) or
    /// `sun-and-sky`, `sh`, `env-brute-force` (environment).
    pub fn parse(name: &str, steps: u32) -> Result<Method, String> {
        use crepuscular::volumetric::Method as V;
        Ok(match name {
            "hybrid" => Method::Fog(V::Hybrid { steps }),
            "brute-force" => Method::Fog(V::BruteForce { steps }),
            "light-volume" => Method::Fog(V::LightVolume),
            "auto" => Method::Fog(V::Auto { steps }),
            "sun-and-sky" => Method::Env(EnvMethod::SunAndSky),
            "sh" => Method::Env(EnvMethod::ShVisibility),
            "env-brute-force" => Method::Env(EnvMethod::BruteForce),
            other => {
                return Err(format!(
                    "unknown method {other:?}: hybrid, brute-force, light-volume, auto (fog); sun-and-sky, sh, env-brute-force (environment)"
                ));
            }
        })
    }
}

/// How to render a scene file.
#[derive(Clone, Debug)]
pub struct RenderOptions {
    /// A fog scene's method, scale, filter and lit steps.
    pub fog: FogSettings,
    /// An environment scene's method.
    pub env_method: EnvMethod,
    /// An environment scene's configuration (directions N, bands, window, glossy samples).
    pub env_config: EnvShadowConfig,
    /// The image size; `None`: the file's.
    pub size: Option<(u32, u32)>,
    /// The environment reference's samples per pixel.
    pub env_samples: u32,
    /// The fog reference's relative tolerance.
    pub fog_rel_tol: f64,
}

impl Default for RenderOptions {
    /// Each pass's defaults, the examples' formats, the reference at 256 samples / 1e-5.
    fn default() -> Self {
        RenderOptions {
            fog: FogSettings::default(),
            env_method: EnvMethod::default(),
            env_config: crate::env::default_config(),
            size: None,
            env_samples: 256,
            fog_rel_tol: 1e-5,
        }
    }
}

impl RenderOptions {
    /// Sets the method of whichever pass `method` belongs to.
    pub fn set_method(&mut self, method: Method) {
        match method {
            Method::Fog(m) => self.fog.method = m,
            Method::Env(m) => self.env_method = m,
        }
    }
}

/// A rendered scene file.
#[derive(Clone, Debug)]
pub struct Rendered {
    /// Width and height.
    pub size: (u32, u32),
    /// The final image, linear RGB, row 0 at the top.
    pub color: Vec<f32>,
    /// What the exact reference computes: a fog scene's in-scattering, an environment scene's
    /// radiance (its `color`).
    pub measured: Vec<f32>,
    /// Every plan, printed (one per light for fog).
    pub plans: String,
    /// Exposure of the tone-mapped image.
    pub exposure: f32,
}

/// Renders `scene` with `options`.
pub fn render(
    ctx: &GpuContext,
    scene: &SceneFile,
    options: &RenderOptions,
) -> Result<Rendered, String> {
    render_timed(ctx, scene, options, None).map(|(r, _)| r)
}

/// [`render`], with the pass's stages timed by `timer` (the scopes, in order; empty without a
/// timer or timestamps).
pub fn render_timed(
    ctx: &GpuContext,
    scene: &SceneFile,
    options: &RenderOptions,
    timer: Option<&mut GpuTimer>,
) -> Result<(Rendered, Vec<ScopeTiming>), String> {
    let size = options.size.unwrap_or(scene.size());
    match scene {
        SceneFile::Fog { lights, .. } => {
            let (image, scopes) = render_fog_timed(ctx, lights, size, &options.fog, timer)?;
            let plans = image.plans.iter().map(|p| p.to_string()).collect();
            let r = Rendered {
                size,
                color: image.color,
                measured: image.inscatter,
                plans,
                exposure: scene.exposure(),
            };
            Ok((r, scopes))
        }
        SceneFile::Env { setup, .. } => {
            let mut loaded = load_env(ctx, &options.env_config, setup)?;
            let targets = env_targets(ctx, size, options.env_config.color_format);
            let camera = setup.scene.camera;
            let frame = render_env_frame(
                ctx,
                &mut loaded,
                camera,
                options.env_method,
                &targets,
                timer,
            )?;
            let rgb = read_env_radiance(ctx, &targets);
            let r = Rendered {
                size,
                measured: rgb.clone(),
                color: rgb,
                plans: frame.plan.to_string(),
                exposure: scene.exposure(),
            };
            Ok((r, frame.scopes))
        }
    }
}

/// Writes `dir/STEM.png` (tone-mapped), `dir/STEM.exr` (linear), `dir/STEM_scene.json` at the
/// rendered size and the files it names. Returns the paths, the PNG first.
pub fn write_outputs(
    dir: &Path,
    stem: &str,
    scene: &SceneFile,
    r: &Rendered,
) -> Result<Vec<PathBuf>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (w, h) = r.size;
    let png = dir.join(format!("{stem}.png"));
    write_png_tonemapped(&png, w, h, &r.color, r.exposure)?;
    let exr = dir.join(format!("{stem}.exr"));
    write_exr(&exr, w, h, &r.color)?;
    let json = scene.write(dir, stem, r.size)?;
    Ok(vec![png, exr, json])
}

/// A render against the exact reference.
#[derive(Clone, Debug)]
pub struct ErrorImage {
    /// The reference of [`Rendered::measured`], RGB.
    pub reference: Vec<f32>,
    /// |measured − reference| per channel, RGB.
    pub error: Vec<f32>,
    /// Relative RMSE: fog √(Σ(a − b)²/Σb²) over every channel; environment over the luminance
    /// of the pixels the reference's rays hit (`env::env_errors`).
    pub rel_rmse: f64,
}

/// The exact reference of `r` (rendered from `scene` at `r.size`), uncached, calling
/// `progress(fraction done)` as rows finish (from any thread).
pub fn reference_error(
    scene: &SceneFile,
    r: &Rendered,
    options: &RenderOptions,
    progress: &(dyn Fn(f32) + Sync),
) -> Result<ErrorImage, String> {
    let (w, h) = r.size;
    let done = AtomicU32::new(0);
    let (reference, rel_rmse) = match scene {
        SceneFile::Fog { lights, .. } => {
            let rows = (h as usize * lights.len()) as f32;
            let mut sum = vec![0.0f32; (w * h * 3) as usize];
            for light in lights {
                let tick = |_: u32| {
                    let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                    progress(d as f32 / rows);
                };
                let values = match spot_scene(light) {
                    None => render_with_progress(
                        &volumetric_scene(light),
                        w,
                        h,
                        options.fog_rel_tol,
                        tick,
                    ),
                    Some(s) => render_spot_with_progress(&s, w, h, options.fog_rel_tol, tick),
                };
                sum.iter_mut().zip(&values).for_each(|(a, b)| *a += b);
            }
            let rel = relative_rmse_mae(&r.measured, &sum).0;
            (sum, rel)
        }
        SceneFile::Env { setup, .. } => {
            let env_options = EnvReferenceOptions {
                samples: options.env_samples,
                ..Default::default()
            };
            let tick = |_: u32| {
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                progress(d as f32 / h as f32);
            };
            let image = render_env_radiance_with_progress(
                &setup.reference_scene(),
                w,
                h,
                &env_options,
                &tick,
            )
            .map_err(|e| e.to_string())?;
            let rgb: Vec<f32> = image.radiance.iter().flat_map(|v| v.to_array()).collect();
            let rel = env_errors(&r.measured, &rgb, &image.hit).rel_rmse;
            (rgb, rel)
        }
    };
    let error = r
        .measured
        .iter()
        .zip(&reference)
        .map(|(a, b)| (a - b).abs())
        .collect();
    Ok(ErrorImage {
        reference,
        error,
        rel_rmse,
    })
}
