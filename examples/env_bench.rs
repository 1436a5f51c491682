//! Time and error of `EnvShadowPass` on the current adapter: the paper's SH visibility
//! (`EnvMethod::ShVisibility`) against brute force (`EnvMethod::BruteForce`, every pixel tests
//! all N shadow maps) over the number of directions N, and the SH band count, on the boxes
//! (diffuse) and robot (glossy, textured) scenes, each against its ground truth
//! (`reference::render_env_radiance`, cached). Writes images and a Markdown report
//! (`docs/env_bench.md`).
//!
//! ```text
//! cargo run --release --example env_bench -- [--out DIR] [--width W] [--height H]
//!     [--samples S] [--frames F] [--scene boxes,robot] [--docs PATH]
//! ```
//!
//! Defaults: `out/env_bench`, 512×512, 256 reference samples per pixel, 5 timed frames,
//! both scenes, `docs/env_bench.md`.
//!
//! # What is measured
//!
//! - **Rows**: for N ∈ {8, 16, 32, 64, 128, 256} the SH method with 4 bands and brute force;
//!   for bands ∈ {2, 3, 4, 5, 6} the SH method with N = 64. Each row is a pass of its own
//!   (N and the bands are part of `EnvShadowConfig`), with its own `set_environment`.
//! - **Time**: one untimed frame (which also gives the image), then `--frames` timed frames
//!   with `record_timed` and a `GpuTimer`. Before every timed frame one box's transform
//!   alternates between the identity and a translation by 10⁻⁶ along x (a moved caster, far
//!   below a shadow-map texel), so `prepare` sees changed casters and the plan runs the shadow
//!   maps and the visibility every frame (the bench checks the plan says `Run`): these are the
//!   times of a scene whose objects move. *Shadow maps* is the sum of the N "shadow k" scopes;
//!   *visibility* and *shade* are their scopes. *Wall* is the wall clock from `queue.submit`
//!   until the device is idle: on a CPU adapter (lavapipe) the timestamps can miss work, so
//!   both are given. Medians over the timed frames. `prepare`'s CPU time and
//!   `set_environment`'s (directions, mip chain, CPU lighting table; only when the map
//!   changes) are given apart.
//! - **Error**: of the untimed frame (identity transforms), read back from `Rgba32Float`,
//!   against the reference at the same size: relative RMSE of the luminance over the pixels
//!   the reference hits, and the 99th percentile of the absolute luminance error there
//!   (`common::env::env_errors`).
//! - **Files** in DIR: per row `ROW_radiance.exr` and `ROW_scene.json` (the JSON and the
//!   assets it names, `SCENE_env.exr`, `SCENE_K.obj` and textures, are the same for every row
//!   of a scene), so each error can be recomputed from the row's two files and a ground truth
//!   rendered from the scene file; `SCENE_reference_radiance.exr` is the reference used
//!   (hit mask: non-zero pixels, or re-render), `ROW.png` for the N = 64 rows, and
//!   `env_bench.md`. A run with all defaults also writes `docs/env_bench.md` (or `--docs`).

#[path = "common/mod.rs"]
mod common;

use common::args::{Args, Opt};
use common::env::{
    EnvErrors, EnvSetup, cached_env_reference, env_config, env_errors, env_targets, load_env,
    read_env_radiance, render_env_frame, write_env_assets, write_env_json,
};
use common::image_io::{write_exr, write_png_tonemapped};
use common::metrics::median;
use crepuscular::env::{EnvMethod, EnvStage};
use crepuscular::gpu::{GpuContext, GpuTimer};
use crepuscular::volumetric::Decision;
use glam::{Mat4, Vec3};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

const OPTS: &[Opt] = &[
    Opt {
        name: "--out",
        takes_value: true,
        help: "output folder (default out/env_bench)",
    },
    Opt {
        name: "--width",
        takes_value: true,
        help: "image width (default 512)",
    },
    Opt {
        name: "--height",
        takes_value: true,
        help: "image height (default 512)",
    },
    Opt {
        name: "--samples",
        takes_value: true,
        help: "reference samples per pixel (default 256)",
    },
    Opt {
        name: "--frames",
        takes_value: true,
        help: "timed frames per row (default 5)",
    },
    Opt {
        name: "--scene",
        takes_value: true,
        help: "comma-separated scenes: boxes,robot (default both)",
    },
    Opt {
        name: "--csv",
        takes_value: true,
        help: "also write one line per row here (what the report command reads)",
    },
    Opt {
        name: "--quick",
        takes_value: false,
        help: "a smoke run: N ∈ {8, 64}, bands {2, 4}",
    },
    Opt {
        name: "--docs",
        takes_value: true,
        help: "also write the report here (default docs/env_bench.md for a default run)",
    },
];

const DIRECTIONS: [u32; 6] = [8, 16, 32, 64, 128, 256];
const BANDS: [u32; 5] = [2, 3, 4, 5, 6];
/// The translation that alternates on one caster before every timed frame.
const NUDGE: f32 = 1e-6;
/// The instance nudged (a box in both scenes; 0 is the ground plane).
const NUDGED: usize = 1;

/// One measured configuration.
struct Row {
    method: EnvMethod,
    directions: u32,
    bands: u32,
    /// The file stem of its images.
    stem: String,
    shadow_ms: f64,
    visibility_ms: f64,
    shade_ms: f64,
    wall_ms: f64,
    prepare_ms: f64,
    set_environment_ms: f64,
    errors: EnvErrors,
}

impl Row {
    fn timestamps_ms(&self) -> f64 {
        self.shadow_ms + self.visibility_ms + self.shade_ms
    }
}

struct SceneReport {
    setup: EnvSetup,
    reference_s: f64,
    reference_cached: bool,
    rows: Vec<Row>,
}

impl SceneReport {
    fn get(&self, method: EnvMethod, directions: u32, bands: u32) -> Option<&Row> {
        self.rows.iter().find(|r| {
            r.method == method
                && r.directions == directions
                && (method == EnvMethod::BruteForce || r.bands == bands)
        })
    }
}

fn main() {
    let args = Args::parse(
        "Time and error of EnvShadowPass: SH visibility against brute force.",
        OPTS,
    );
    let out = PathBuf::from(args.value("--out", "out/env_bench".to_string()));
    let size = (
        args.value("--width", 512u32),
        args.value("--height", 512u32),
    );
    let samples = args.value("--samples", 256u32);
    let frames = args.value("--frames", 5usize).max(1);
    let scenes: String = args.value("--scene", "boxes,robot".to_string());
    let quick = args.flag("--quick");
    let csv = args
        .has("--csv")
        .then(|| PathBuf::from(args.value("--csv", String::new())));
    let default_run = !args.has("--scene")
        && !args.has("--width")
        && !args.has("--height")
        && !args.has("--samples")
        && !args.has("--frames")
        && !args.has("--quick");
    let docs = if args.has("--docs") {
        Some(PathBuf::from(args.value("--docs", String::new())))
    } else if default_run {
        Some(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/env_bench.md"))
    } else {
        None
    };
    let options = RunOptions {
        size,
        samples,
        frames,
        quick,
        csv,
    };
    if let Err(e) = run(&args, &out, &options, &scenes, docs.as_deref()) {
        eprintln!("env_bench: {e}");
        std::process::exit(1);
    }
}

/// What `main` parsed besides the output paths.
struct RunOptions {
    size: (u32, u32),
    samples: u32,
    frames: usize,
    /// N ∈ {8, 64} and bands {2, 4} only: a smoke run (the report's `--quick`).
    quick: bool,
    /// Also write one line per row here (what `examples/report.rs` reads).
    csv: Option<PathBuf>,
}

fn run(
    args: &Args,
    out: &Path,
    options: &RunOptions,
    scenes: &str,
    docs: Option<&Path>,
) -> Result<(), String> {
    let (size, samples, frames) = (options.size, options.samples, options.frames);
    let started = Instant::now();
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let ctx = GpuContext::new().map_err(|e| e.to_string())?;
    let adapter = ctx.describe();
    println!("{adapter}");
    let mut reports = Vec::new();
    for name in scenes.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let setup = match name {
            "boxes" => common::env::boxes_setup(None),
            "robot" => common::env::robot_setup(None),
            other => return Err(format!("unknown scene {other:?} (boxes, robot)")),
        };
        reports.push(bench_scene(
            &ctx,
            out,
            setup,
            size,
            samples,
            frames,
            options.quick,
        )?);
    }
    if let Some(csv) = &options.csv {
        write_csv(
            csv,
            out,
            &reports,
            ctx.info.device_type == wgpu::DeviceType::Cpu,
        )?;
    }
    let total_s = started.elapsed().as_secs_f64();
    let md = report(args, &adapter, size, samples, frames, &reports, total_s);
    let local = out.join("env_bench.md");
    std::fs::write(&local, &md).map_err(|e| format!("{}: {e}", local.display()))?;
    println!("wrote {}", local.display());
    if let Some(d) = docs {
        std::fs::write(d, &md).map_err(|e| format!("{}: {e}", d.display()))?;
        println!("wrote {}", d.display());
    }
    println!("whole run: {total_s:.0} s");
    Ok(())
}

/// One line per measured row for `examples/report.rs`: scene, curve ("SH N sweep",
/// "SH bands sweep (N = 64)", "brute force N sweep"), param (N or bands), time per frame
/// (wall-clock on a CPU adapter, whose timestamps miss work; else the stages' timestamps), the
/// relative RMSE, the p99 absolute error, the image and the reference EXR. The row N = 64,
/// 4 bands belongs to both SH curves.
fn write_csv(path: &Path, out: &Path, reports: &[SceneReport], wall: bool) -> Result<(), String> {
    let mut text = String::from("scene,curve,param,time_ms,rel_rmse,p99,image,reference\n");
    for r in reports {
        let name = &r.setup.name;
        let reference = out.join(format!("{name}_reference_radiance.exr"));
        for row in &r.rows {
            let time = if wall {
                row.wall_ms
            } else {
                row.timestamps_ms()
            };
            let mut curves = Vec::new();
            match row.method {
                EnvMethod::BruteForce => curves.push(("brute force N sweep", row.directions)),
                EnvMethod::ShVisibility => {
                    if row.bands == 4 {
                        curves.push(("SH N sweep", row.directions));
                    }
                    if row.directions == 64 {
                        curves.push(("SH bands sweep (N = 64)", row.bands));
                    }
                }
            }
            for (curve, param) in curves {
                text += &format!(
                    "{name},{curve},{param},{time:.6},{:.6e},{:.6e},{},{}\n",
                    row.errors.rel_rmse,
                    row.errors.p99_abs,
                    out.join(format!("{}_radiance.exr", row.stem)).display(),
                    reference.display()
                );
            }
        }
    }
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

fn bench_scene(
    ctx: &GpuContext,
    out: &Path,
    setup: EnvSetup,
    size: (u32, u32),
    samples: u32,
    frames: usize,
    quick: bool,
) -> Result<SceneReport, String> {
    let name = setup.name.clone();
    println!(
        "scene {name}: {} objects, {} triangles, map {}×{}",
        setup.scene.objects.len(),
        setup.triangle_count(),
        setup.env.width(),
        setup.env.height()
    );
    write_env_assets(out, &setup)?;
    let start = Instant::now();
    let (reference, hit, cached) = cached_env_reference(out, &setup, size, samples)?;
    let reference_s = start.elapsed().as_secs_f64();
    write_exr(
        &out.join(format!("{name}_reference_radiance.exr")),
        size.0,
        size.1,
        &reference,
    )?;
    write_png_tonemapped(
        &out.join(format!("{name}_reference.png")),
        size.0,
        size.1,
        &reference,
        setup.exposure,
    )?;
    write_env_json(out, &format!("{name}_reference"), &setup, size.0, size.1)?;

    let mut configs: Vec<(EnvMethod, u32, u32)> = Vec::new();
    for &n in DIRECTIONS.iter().filter(|&&n| !quick || n == 8 || n == 64) {
        configs.push((EnvMethod::ShVisibility, n, 4));
        configs.push((EnvMethod::BruteForce, n, 4));
    }
    for &b in BANDS.iter().filter(|&&b| !quick || b == 2) {
        if b != 4 {
            configs.push((EnvMethod::ShVisibility, 64, b));
        }
    }
    let targets = env_targets(ctx, size);
    let mut timer = GpuTimer::new(&ctx.device, &ctx.queue, 300);
    let mut rows = Vec::new();
    for (method, n, bands) in configs {
        let stem = match method {
            EnvMethod::ShVisibility => format!("{name}_sh_n{n}_b{bands}"),
            EnvMethod::BruteForce => format!("{name}_bf_n{n}"),
        };
        let config = env_config(n, bands);
        let mut loaded = load_env(ctx, &config, &setup)?;
        let base = loaded.instances[NUDGED].transform;
        // The untimed frame: the image and its error.
        let first = render_env_frame(ctx, &mut loaded, &setup, method, &targets, None)?;
        let rgb = read_env_radiance(ctx, &targets)?;
        let errors = env_errors(&rgb, &reference, &hit);
        write_exr(
            &out.join(format!("{stem}_radiance.exr")),
            size.0,
            size.1,
            &rgb,
        )?;
        write_env_json(out, &stem, &setup, size.0, size.1)?;
        if n == 64 && bands == 4 {
            write_png_tonemapped(
                &out.join(format!("{stem}.png")),
                size.0,
                size.1,
                &rgb,
                setup.exposure,
            )?;
            print!("{}", first.plan);
        }
        // The timed frames, a caster nudged before each.
        let (mut shadow, mut vis, mut shade, mut wall, mut prep) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for k in 0..frames {
            let dx = if k % 2 == 0 { NUDGE } else { 0.0 };
            loaded.instances[NUDGED].transform =
                Mat4::from_translation(Vec3::new(dx, 0.0, 0.0)) * base;
            let f = render_env_frame(ctx, &mut loaded, &setup, method, &targets, Some(&mut timer))?;
            let must_run: &[EnvStage] = match method {
                EnvMethod::ShVisibility => &[EnvStage::ShadowMaps, EnvStage::Visibility],
                EnvMethod::BruteForce => &[EnvStage::ShadowMaps],
            };
            for &s in must_run {
                if f.plan.decision(s) != Decision::Run {
                    return Err(format!(
                        "{stem}: timed frame {k}: {s:?} did not run:\n{}",
                        f.plan
                    ));
                }
            }
            let sum = |pred: &dyn Fn(&str) -> bool| -> f64 {
                f.scopes
                    .iter()
                    .filter(|s| pred(&s.name))
                    .map(|s| s.ms)
                    .sum::<f64>()
                    + 0.0
            };
            shadow.push(sum(&|s| s.starts_with("shadow ")));
            vis.push(sum(&|s| s == "visibility"));
            shade.push(sum(&|s| s == "shade"));
            wall.push(f.wall_ms);
            prep.push(f.prepare_ms);
        }
        let row = Row {
            method,
            directions: n,
            bands,
            stem,
            shadow_ms: median(&shadow),
            visibility_ms: median(&vis),
            shade_ms: median(&shade),
            wall_ms: median(&wall),
            prepare_ms: median(&prep),
            set_environment_ms: loaded.set_environment_ms,
            errors,
        };
        println!(
            "  {:<18} shadow {:8.2} ms  visibility {:7.2} ms  shade {:8.2} ms  wall {:8.1} ms  rel RMSE {:.4}  p99 {:.4}",
            row.stem,
            row.shadow_ms,
            row.visibility_ms,
            row.shade_ms,
            row.wall_ms,
            row.errors.rel_rmse,
            row.errors.p99_abs
        );
        rows.push(row);
    }
    Ok(SceneReport {
        setup,
        reference_s,
        reference_cached: cached,
        rows,
    })
}

fn ms(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// For an SH row: the brute-force row of smallest wall time whose rel RMSE is at most the SH
/// row's, if any.
fn equal_error_brute<'a>(report: &'a SceneReport, sh: &Row) -> Option<&'a Row> {
    report
        .rows
        .iter()
        .filter(|r| r.method == EnvMethod::BruteForce && r.errors.rel_rmse <= sh.errors.rel_rmse)
        .min_by(|a, b| a.wall_ms.total_cmp(&b.wall_ms))
}

fn report(
    args: &Args,
    adapter: &str,
    size: (u32, u32),
    samples: u32,
    frames: usize,
    reports: &[SceneReport],
    total_s: f64,
) -> String {
    let mut s = String::from("# env_bench: time and error of `EnvShadowPass`\n\n");
    let _ = writeln!(
        s,
        "Generated by `examples/env_bench.rs` (run `cargo run --release --example env_bench` to regenerate this file; images, EXRs and scene files go to `out/env_bench/`).\n"
    );
    let _ = writeln!(s, "- adapter: {adapter}");
    let _ = writeln!(s, "- date: {}", common::provenance::today());
    let _ = writeln!(
        s,
        "- crate revision: {}",
        common::provenance::crate_revision()
    );
    let _ = writeln!(s, "- command: `{}`", args.command_line);
    let _ = writeln!(
        s,
        "- resolution: {}×{}; frames: {frames} timed per row after one untimed frame (the image), medians reported",
        size.0, size.1
    );
    let _ = writeln!(
        s,
        "- pass configuration: the defaults (shadow maps 256² per direction, Hanning window, 32 glossy samples, lighting table 32×16 from the map's ≤ 64-wide level) with N and the bands of each row; colour Rgba32Float, depth Depth32Float"
    );
    let _ = writeln!(
        s,
        "- reference: `reference::render_env_radiance` (exact ray-traced visibility, MIS of the map and the BRDF), {samples} samples per pixel at the same size, cached in the output folder's `cache/`"
    );
    let _ = writeln!(s, "- whole run: {total_s:.0} s\n");
    s += "## What the columns mean\n\n";
    s += "- **every frame runs the shadow maps and the visibility**: before each timed frame one box (instance 1) alternates between its place and a translation by 10⁻⁶ along x, so the casters changed and `prepare` plans `Run` for the shadow maps and (SH) the visibility; the bench checks this. A static scene would reuse both and pay only *shade*.\n";
    s += "- **shadow maps**: the sum of the N \"shadow k\" timestamp scopes; **visibility** and **shade**: their scopes (GPU timestamps via `record_timed` and `GpuTimer`). **wall**: wall clock from `queue.submit` to the device being idle, which on lavapipe also counts work the timestamps miss. Medians over the timed frames.\n";
    s += "- **prepare**: `prepare`'s CPU time (fits, uploads, plan). **set_environment** (CPU, only when the map changes: directions, mip chain, the SH lighting table) is in the notes.\n";
    s += "- **errors**: luminance over the pixels the reference hits: relative RMSE √(Σ(Y − Y_ref)²/ΣY_ref²), and the 99th percentile of |Y − Y_ref| (radiance units; the mean reference luminance is given per scene). Each row's `ROW_radiance.exr` and `ROW_scene.json` in the output folder reproduce it.\n\n";
    for r in reports {
        let m = &r.setup;
        let mean = r.rows.first().map_or(0.0, |r| r.errors.mean_ref);
        let _ = writeln!(
            s,
            "## Scene \"{}\": {} objects, {} triangles, map {}×{}\n",
            m.name,
            m.scene.objects.len(),
            m.triangle_count(),
            m.env.width(),
            m.env.height()
        );
        let _ = writeln!(
            s,
            "Reference: {} ({:.0} s). Mean reference luminance over the hit pixels: {mean:.4}. `set_environment`: {} ms (median over the rows).\n",
            if r.reference_cached {
                "read from the cache"
            } else {
                "rendered"
            },
            r.reference_s,
            ms(median(
                &r.rows
                    .iter()
                    .map(|x| x.set_environment_ms)
                    .collect::<Vec<_>>()
            ))
        );
        s += "### Directions N (SH: 4 bands)\n\n";
        s += "| N | SH: shadow maps / visibility / shade ms (timestamps) | SH wall ms (Σ timestamps) | SH prepare ms | SH rel RMSE | SH p99 abs | brute force: shadow maps / shade ms (timestamps) | BF wall ms (Σ timestamps) | BF rel RMSE | BF p99 abs | wall BF / SH |\n|---|---|---|---|---|---|---|---|---|---|---|\n";
        for &n in &DIRECTIONS {
            let (Some(a), Some(b)) = (
                r.get(EnvMethod::ShVisibility, n, 4),
                r.get(EnvMethod::BruteForce, n, 4),
            ) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {n} | {} / {} / {} | {} ({}) | {} | {:.4} | {:.4} | {} / {} | {} ({}) | {:.4} | {:.4} | ×{:.2} |",
                ms(a.shadow_ms),
                ms(a.visibility_ms),
                ms(a.shade_ms),
                ms(a.wall_ms),
                ms(a.timestamps_ms()),
                ms(a.prepare_ms),
                a.errors.rel_rmse,
                a.errors.p99_abs,
                ms(b.shadow_ms),
                ms(b.shade_ms),
                ms(b.wall_ms),
                ms(b.timestamps_ms()),
                b.errors.rel_rmse,
                b.errors.p99_abs,
                b.wall_ms / a.wall_ms
            );
        }
        s += "\n### SH bands (N = 64)\n\n";
        s += "| bands | coefficients | shadow maps / visibility / shade ms (timestamps) | wall ms | rel RMSE | p99 abs |\n|---|---|---|---|---|---|\n";
        for &b in &BANDS {
            let Some(a) = r.get(EnvMethod::ShVisibility, 64, b) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {b} | {} | {} / {} / {} | {} | {:.4} | {:.4} |",
                b * b,
                ms(a.shadow_ms),
                ms(a.visibility_ms),
                ms(a.shade_ms),
                ms(a.wall_ms),
                a.errors.rel_rmse,
                a.errors.p99_abs
            );
        }
        s += "\n### At equal error\n\n";
        s += "For each SH row (4 bands), the fastest brute-force row (by wall time) whose rel RMSE is at most the SH row's:\n\n";
        for &n in &DIRECTIONS {
            let Some(a) = r.get(EnvMethod::ShVisibility, n, 4) else {
                continue;
            };
            let _ = match equal_error_brute(r, a) {
                Some(b) => writeln!(
                    s,
                    "- SH N = {n} (rel RMSE {:.4}, {} ms wall): brute force N = {} reaches {:.4} in {} ms: SH is ×{:.2} {}.",
                    a.errors.rel_rmse,
                    ms(a.wall_ms),
                    b.directions,
                    b.errors.rel_rmse,
                    ms(b.wall_ms),
                    if b.wall_ms >= a.wall_ms {
                        b.wall_ms / a.wall_ms
                    } else {
                        a.wall_ms / b.wall_ms
                    },
                    if b.wall_ms >= a.wall_ms {
                        "faster"
                    } else {
                        "slower"
                    }
                ),
                None => writeln!(
                    s,
                    "- SH N = {n} (rel RMSE {:.4}, {} ms wall): no brute-force row is as accurate.",
                    a.errors.rel_rmse,
                    ms(a.wall_ms)
                ),
            };
        }
        s += "\n";
    }
    s
}
