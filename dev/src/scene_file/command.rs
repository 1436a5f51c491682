//! What `examples/render_scene.rs` does, as a function the tests call: read a scene file,
//! render it with the method asked for, write PNG, EXR and the scene file, and with
//! `--reference` the exact reference, the error image and the relative RMSE.

use super::{Method, RenderOptions, SceneFile, reference_error, render, write_outputs};
use crate::args::{Args, Opt};
use crate::fog::{FogSettings, parse_scale};
use crate::image_io::{write_exr, write_png_tonemapped};
use crepuscular::env::ShWindow;
use crepuscular::gpu::GpuContext;
use crepuscular::volumetric::Scale;
use std::path::{Path, PathBuf};

/// `render_scene`'s options (after the scene file).
pub const OPTS: &[Opt] = &[
    Opt {
        name: "--method",
        takes_value: true,
        help: "hybrid, brute-force, light-volume, auto (fog); sun-and-sky, sh, env-brute-force (environment); default: the pass's",
    },
    Opt {
        name: "--steps",
        takes_value: true,
        help: "the march's steps (default 50)",
    },
    Opt {
        name: "--scale",
        takes_value: true,
        help: "fog scattering resolution: full, half, quarter (default half)",
    },
    Opt {
        name: "--shadow-map",
        takes_value: true,
        help: "fog: the side of each shadow-map face (default 512)",
    },
    Opt {
        name: "--directions",
        takes_value: true,
        help: "environment: shadow directions N (default 64)",
    },
    Opt {
        name: "--bands",
        takes_value: true,
        help: "environment: SH bands, 2..=6 (default 4)",
    },
    Opt {
        name: "--window",
        takes_value: true,
        help: "environment: SH window none, hanning, lanczos (default hanning)",
    },
    Opt {
        name: "--glossy-samples",
        takes_value: true,
        help: "environment: glossy samples (default: the pass's)",
    },
    Opt {
        name: "--width",
        takes_value: true,
        help: "image width (default: the file's)",
    },
    Opt {
        name: "--height",
        takes_value: true,
        help: "image height (default: the file's)",
    },
    Opt {
        name: "--samples",
        takes_value: true,
        help: "environment reference: samples per pixel (default 256)",
    },
    crate::args::OUT,
    Opt {
        name: "--reference",
        takes_value: false,
        help: "also render the exact reference, the error image and its relative RMSE",
    },
];

/// A `render_scene` run.
#[derive(Clone, Debug)]
pub struct RenderSceneArgs {
    /// The scene file.
    pub file: PathBuf,
    /// The method asked for (`None`: the pass's default); it must be the scene's pass's.
    pub method: Option<Method>,
    /// How to render it (the method included). A fog file's `"render"` block replaces
    /// `options.fog`, and then the fog flags given on the command line (`method`, `scale`,
    /// `shadow_map_size`) override it.
    pub options: RenderOptions,
    /// `--scale`, when given.
    pub scale: Option<Scale>,
    /// `--shadow-map`, when given.
    pub shadow_map_size: Option<u32>,
    /// The output folder.
    pub out: PathBuf,
    /// Whether to compare with the exact reference.
    pub reference: bool,
}

impl RenderSceneArgs {
    /// From the command line: the scene file, then [`OPTS`]. `Ok(None)`: `--help`.
    pub fn parse(argv: &[String]) -> Result<Option<RenderSceneArgs>, String> {
        let file = argv
            .get(1)
            .filter(|a| !a.starts_with('-'))
            .ok_or("the first argument is the scene file (NAME_scene.json)")?;
        let rest: Vec<String> = std::iter::once(argv[0].clone())
            .chain(argv[2..].iter().cloned())
            .collect();
        let Some(args) = Args::parse_from(&rest, OPTS)? else {
            return Ok(None);
        };
        let get = |name: &str| -> Option<String> {
            args.has(name).then(|| args.value(name, String::new()))
        };
        let num = |name: &str| -> Result<Option<u32>, String> {
            get(name)
                .map(|v| {
                    v.parse()
                        .map_err(|_| format!("{name}: not a number: {v:?}"))
                })
                .transpose()
        };
        let mut options = RenderOptions::default();
        let steps = num("--steps")?.unwrap_or(50);
        let method = match get("--method") {
            Some(m) => Some(Method::parse(&m, steps)?),
            None => num("--steps")?
                .map(|steps| Method::Fog(crepuscular::volumetric::Method::Hybrid { steps })),
        };
        if let Some(m) = method {
            options.set_method(m);
        }
        let scale = match get("--scale") {
            None => None,
            Some(s) => Some(
                parse_scale(&s)
                    .ok_or_else(|| format!("--scale: full, half or quarter, got {s:?}"))?,
            ),
        };
        let shadow_map_size = num("--shadow-map")?;
        let c = &mut options.env_config;
        c.directions = num("--directions")?.unwrap_or(c.directions);
        c.bands = num("--bands")?.unwrap_or(c.bands);
        c.glossy_samples = num("--glossy-samples")?.unwrap_or(c.glossy_samples);
        if let Some(w) = get("--window") {
            c.window = match w.as_str() {
                "none" => ShWindow::None,
                "hanning" => ShWindow::Hanning,
                "lanczos" => ShWindow::Lanczos,
                _ => return Err(format!("--window: none, hanning or lanczos, got {w:?}")),
            };
        }
        options.env_samples = num("--samples")?.unwrap_or(options.env_samples);
        options.size = match (num("--width")?, num("--height")?) {
            (None, None) => None,
            (Some(w), Some(h)) => Some((w, h)),
            _ => return Err("give both --width and --height, or neither".into()),
        };
        let mut parsed = RenderSceneArgs {
            file: PathBuf::from(file),
            method,
            options,
            scale,
            shadow_map_size,
            out: PathBuf::from(args.value("--out", "out/render_scene".to_string())),
            reference: args.flag("--reference"),
        };
        parsed.options.fog = parsed.fog_settings(parsed.options.fog);
        Ok(Some(parsed))
    }

    /// `base` with the fog flags given on the command line (method, scale, shadow-map size).
    pub fn fog_settings(&self, base: FogSettings) -> FogSettings {
        let mut fog = base;
        if let Some(Method::Fog(m)) = self.method {
            fog.method = m;
        }
        fog.scale = self.scale.unwrap_or(fog.scale);
        fog.shadow_map_size = self.shadow_map_size.unwrap_or(fog.shadow_map_size);
        fog
    }
}

/// What a run did.
#[derive(Clone, Debug)]
pub struct RenderSceneReport {
    /// The files written (PNG, EXR, scene file; then reference EXR, error EXR and PNG).
    pub written: Vec<PathBuf>,
    /// The plans, printed.
    pub plans: String,
    /// The relative RMSE against the reference (with `--reference`).
    pub rel_rmse: Option<f64>,
}

/// Reads, renders and writes as the [module docs](self) say; `progress` gets the reference's
/// fraction done.
pub fn render_scene(
    ctx: &GpuContext,
    args: &RenderSceneArgs,
    progress: &(dyn Fn(f32) + Sync),
) -> Result<RenderSceneReport, String> {
    let mut scene = SceneFile::read(&args.file)?;
    let mut options = args.options.clone();
    if let SceneFile::Fog { render, .. } = &mut scene {
        // What the file was rendered with, then what the command line asks for; the file
        // written records what this run renders.
        let fog = args.fog_settings(render.unwrap_or(options.fog));
        options.fog = fog;
        *render = Some(fog);
    }
    match (args.method, scene.is_fog()) {
        (Some(Method::Env(m)), true) => {
            return Err(format!(
                "{m:?} is an environment-light method, and {} is a fog scene",
                args.file.display()
            ));
        }
        (Some(Method::Fog(m)), false) => {
            return Err(format!(
                "{m:?} is a fog method, and {} is an environment-light scene",
                args.file.display()
            ));
        }
        _ => {}
    }
    let rendered = render(ctx, &scene, &options)?;
    let stem = scene.name().to_string();
    let mut written = write_outputs(&args.out, &stem, &scene, &rendered)?;
    let mut rel_rmse = None;
    if args.reference {
        let e = reference_error(&scene, &rendered, &options, progress)?;
        let (w, h) = rendered.size;
        let file =
            |suffix: &str| -> PathBuf { Path::new(&args.out).join(format!("{stem}_{suffix}")) };
        let reference = file("reference.exr");
        write_exr(&reference, w, h, &e.reference)?;
        let error = file("error.exr");
        write_exr(&error, w, h, &e.error)?;
        let error_png = file("error.png");
        write_png_tonemapped(&error_png, w, h, &e.error, rendered.exposure * 4.0)?;
        written.extend([reference, error, error_png]);
        rel_rmse = Some(e.rel_rmse);
    }
    Ok(RenderSceneReport {
        written,
        plans: rendered.plans,
        rel_rmse,
    })
}
