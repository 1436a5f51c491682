//! Time and error of `EnvShadowPass` on the current adapter: the paper's SH visibility
//! (`EnvMethod::ShVisibility`) against brute force (`EnvMethod::BruteForce`, every pixel tests
//! all N shadow maps) over the number of directions N, and the SH band count, on the boxes
//! (diffuse) and robot (glossy, textured) scenes, each against its ground truth
//! (`reference::render_env_radiance`, cached). Writes images, the measurements as CSV and a
//! Markdown report made from them (the report's copy: `docs/report/<adapter>/env_bench.md`).
//!
//! ```text
//! cargo run --release --example env_bench -- [--out DIR] [--width W] [--height H]
//!     [--samples S] [--frames F] [--scene boxes,robot] [--docs PATH] [--csv PATH] [--quick]
//!     [--report-only]
//! ```
//!
//! This file measures; `crepuscular_dev::env_bench` holds the rows, writes and reads the
//! measurement tables and makes the report from the tables alone with the prose of
//! `dev/templates/env_bench.md`. `--report-only` makes the report again from the tables of an
//! earlier run in `--out`, measuring nothing.
//!
//! Defaults: `out/env_bench`, 512×512, 256 reference samples per pixel, 5 timed frames,
//! both scenes, `docs/env_bench.md`.
//!
//! # What is measured
//!
//! - **Rows**: for N ∈ {8, 16, 32, 64, 128, 256} the SH method with 4 bands and brute force;
//!   for bands ∈ {2, 3, 4, 5, 6} the SH method and the default with N = 64. Each row is a pass of its own
//!   (N and the bands are part of `EnvShadowConfig`), with its own `set_environment`.
//! - **Time**: one untimed frame (which also gives the image), then `--frames` timed frames
//!   with `record_timed` and a `GpuTimer`. Before every timed frame one box's transform
//!   alternates between the identity and a translation by 10⁻⁶ along x (a moved caster, far
//!   below a shadow-map texel) and `EnvShadowPass::invalidate` forgets every kept output, so
//!   the plan runs the shadow maps and the visibility of every object every frame (the bench
//!   checks the plan says `Run`): the *every-stage* frame.
//! - **One box moving** (the default method, 4 bands, every N; method column `sun moving`):
//!   no `invalidate`; before every timed frame the box alternates between its place and a
//!   translation by 0.05 along x, everything else still, so the pass keeps the static
//!   casters' maps (the bench checks the plan says `Reuse` for them and `Run` for the box),
//!   copies them and draws the box over them, and keeps the visibility of the receivers the
//!   box cannot reach. Its image (and error) is a further frame with the box moved back to
//!   its place, still through the kept maps. The copy has no timestamp scope: only *wall*
//!   counts it. *Shadow maps* is the sum of the N "shadow k" scopes;
//!   *visibility* and *shade* are their scopes. *Wall* is the wall clock from `queue.submit`
//!   until the device is idle: on a CPU adapter (lavapipe) the timestamps can miss work, so
//!   both are given. Medians over the timed frames. `prepare`'s CPU time and
//!   `set_environment`'s (directions, mip chain, CPU lighting table; only when the map
//!   changes) are given apart.
//! - **Error**: of the untimed frame (identity transforms), read back from `Rgba32Float`,
//!   against the reference at the same size: relative RMSE of the luminance over the pixels
//!   the reference hits, and the 99th percentile of the absolute luminance error there
//!   (`crepuscular_dev::env::env_errors`).
//! - **Files** in DIR: per row `ROW_radiance.exr` and `ROW_scene.json` (the JSON and the
//!   assets it names, `SCENE_env.exr`, `SCENE_K.obj` and textures, are the same for every row
//!   of a scene), so each error can be recomputed from the row's two files and a ground truth
//!   rendered from the scene file; `SCENE_reference_radiance.exr` is the reference used
//!   (hit mask: non-zero pixels, or re-render), `ROW.png` for the N = 64 rows, the
//!   measurement tables (`env_bench_rows.csv`, `env_bench_scenes.csv`, `env_bench_run.csv`:
//!   see `crepuscular_dev::env_bench::tables`) and `env_bench.md`. A run with all defaults
//!   also writes `docs/env_bench.md` (or `--docs`).

use crepuscular::env::{Decision, EnvMethod, EnvStage};
use crepuscular::gpu::{GpuContext, GpuTimer};
use crepuscular_dev::args::{self, Args, Opt};
use crepuscular_dev::env::{
    COLOR_FORMAT, EnvFrameResult, EnvSetup, env_config, env_errors, env_targets, load_env,
    read_env_radiance, render_env_frame, write_env_assets, write_env_json,
};
use crepuscular_dev::env_bench::{
    BANDS, DIRECTIONS, Measured, Measurements, RunInfo, SceneReport, report, tables,
};
use crepuscular_dev::image_io::{write_exr, write_png_tonemapped};
use crepuscular_dev::metrics::median;
use crepuscular_dev::provenance::Provenance;
use crepuscular_dev::reference::cached_env_reference;
use glam::{Mat4, Vec3};
use std::path::{Path, PathBuf};
use std::time::Instant;

const OPTS: &[Opt] = &[
    Opt {
        name: "--out",
        takes_value: true,
        help: "output folder (default out/env_bench)",
    },
    args::WIDTH,
    args::HEIGHT,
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
        name: "--report-only",
        takes_value: false,
        help: "measure nothing: make the report again from the tables of an earlier run in --out (docs/ only with --docs)",
    },
    Opt {
        name: "--docs",
        takes_value: true,
        help: "also write the report here (default docs/env_bench.md for a default run)",
    },
];

/// The translation that alternates on one caster before every timed frame.
const NUDGE: f32 = 1e-6;
/// The instance nudged (a box in both scenes; 0 is the ground plane).
const NUDGED: usize = 1;
/// How far the moving box of the one-box-moving rows moves along x between frames.
const MOVE: f32 = 0.05;

fn main() {
    let args = Args::parse(
        "Time and error of EnvShadowPass: SH visibility against brute force.",
        OPTS,
    );
    let out = PathBuf::from(args.value("--out", "out/env_bench".to_string()));
    let size = args.size(512);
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
        && !args.has("--quick")
        && !args.has("--report-only");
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
    let result = if args.flag("--report-only") {
        tables::read(&out).and_then(|m| write_report(&m, &out, docs.as_deref()))
    } else {
        run(&args, &out, &options, &scenes, docs.as_deref())
    };
    if let Err(e) = result {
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
            "boxes" => crepuscular_dev::env::boxes_setup(None),
            "robot" => crepuscular_dev::env::robot_setup(None),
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
    let measured = Measurements {
        run: RunInfo {
            provenance: Provenance::of_run(&ctx, &args.command_line),
            size,
            samples,
            frames,
            total_s: started.elapsed().as_secs_f64(),
        },
        scenes: reports,
    };
    // The report is made from the tables as written, as `--report-only` makes it.
    tables::write(out, &measured)?;
    let measured = tables::read(out)?;
    if let Some(csv) = &options.csv {
        tables::curves_table(&measured, out).write(csv)?;
    }
    write_report(&measured, out, docs)?;
    println!("whole run: {:.0} s", measured.run.total_s);
    Ok(())
}

/// Makes the report of `m` and writes it into `out` (and `docs`).
fn write_report(m: &Measurements, out: &Path, docs: Option<&Path>) -> Result<(), String> {
    let md = report::markdown(m);
    let local = out.join("env_bench.md");
    std::fs::write(&local, &md).map_err(|e| format!("{}: {e}", local.display()))?;
    println!("wrote {}", local.display());
    if let Some(d) = docs {
        std::fs::write(d, &md).map_err(|e| format!("{}: {e}", d.display()))?;
        println!("wrote {}", d.display());
    }
    Ok(())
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

    let mut configs: Vec<(EnvMethod, u32, u32, bool)> = Vec::new();
    for &n in DIRECTIONS.iter().filter(|&&n| !quick || n == 8 || n == 64) {
        configs.push((EnvMethod::SunAndSky, n, 4, false));
        configs.push((EnvMethod::SunAndSky, n, 4, true));
        configs.push((EnvMethod::ShVisibility, n, 4, false));
        configs.push((EnvMethod::BruteForce, n, 4, false));
    }
    for &b in BANDS.iter().filter(|&&b| !quick || b == 2) {
        if b != 4 {
            configs.push((EnvMethod::ShVisibility, 64, b, false));
            configs.push((EnvMethod::SunAndSky, 64, b, false));
        }
    }
    let targets = env_targets(ctx, size, COLOR_FORMAT);
    let mut timer = GpuTimer::new(&ctx.device, &ctx.queue, 300);
    let mut rows = Vec::new();
    // A row's image (EXR) and scene file.
    let write_files = |stem: &str, rgb: &[f32]| -> Result<(), String> {
        write_exr(
            &out.join(format!("{stem}_radiance.exr")),
            size.0,
            size.1,
            rgb,
        )?;
        write_env_json(out, stem, &setup, size.0, size.1).map(|_| ())
    };
    for (method, n, bands, moving) in configs {
        let stem = match method {
            EnvMethod::SunAndSky => format!("{name}_sun_n{n}_b{bands}"),
            EnvMethod::ShVisibility => format!("{name}_sh_n{n}_b{bands}"),
            EnvMethod::BruteForce => format!("{name}_bf_n{n}"),
        };
        let stem = if moving { stem + "_moving" } else { stem };
        let config = env_config(n, bands);
        let mut loaded = load_env(ctx, &config, &setup)?;
        let base = loaded.instances[NUDGED].transform;
        // The untimed frame: the image and its error.
        let camera = setup.scene.camera;
        let first = render_env_frame(ctx, &mut loaded, camera, method, &targets, None)?;
        let rgb = read_env_radiance(ctx, &targets);
        let errors = env_errors(&rgb, &reference, &hit);
        if moving {
            let row = bench_moving(
                ctx,
                &mut loaded,
                camera,
                method,
                &targets,
                &mut timer,
                frames,
            )?;
            let rgb = read_env_radiance(ctx, &targets);
            write_files(&stem, &rgb)?;
            let row = Measured {
                method,
                directions: n,
                bands,
                moving,
                stem,
                set_environment_ms: loaded.set_environment_ms,
                errors: env_errors(&rgb, &reference, &hit),
                ..row
            };
            print_row(&row);
            rows.push(row);
            continue;
        }
        write_files(&stem, &rgb)?;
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
            loaded.pass.invalidate();
            let f = render_env_frame(ctx, &mut loaded, camera, method, &targets, Some(&mut timer))?;
            let must_run: &[EnvStage] = match method {
                EnvMethod::SunAndSky | EnvMethod::ShVisibility => {
                    &[EnvStage::ShadowMaps, EnvStage::Visibility]
                }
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
            let (s, v, h) = stage_sums(&f);
            shadow.push(s);
            vis.push(v);
            shade.push(h);
            wall.push(f.wall_ms);
            prep.push(f.prepare_ms);
        }
        let row = Measured {
            method,
            directions: n,
            bands,
            moving,
            stem,
            shadow_ms: median(&shadow),
            visibility_ms: median(&vis),
            shade_ms: median(&shade),
            wall_ms: median(&wall),
            prepare_ms: median(&prep),
            set_environment_ms: loaded.set_environment_ms,
            errors,
        };
        print_row(&row);
        rows.push(row);
    }
    Ok(SceneReport {
        name,
        objects: setup.scene.objects.len(),
        triangles: setup.triangle_count(),
        map_size: (setup.env.width(), setup.env.height()),
        reference_s,
        reference_cached: cached,
        rows,
    })
}

fn print_row(row: &Measured) {
    println!(
        "  {:<25} shadow {:8.2} ms  visibility {:7.2} ms  shade {:8.2} ms  wall {:8.1} ms  rel RMSE {:.4}  p99 {:.4}",
        row.stem,
        row.shadow_ms,
        row.visibility_ms,
        row.shade_ms,
        row.wall_ms,
        row.errors.rel_rmse,
        row.errors.p99_abs
    );
}

/// The sums of a frame's "shadow …" scopes (static maps and maps), its "visibility" and its
/// "shade" scopes, ms.
fn stage_sums(f: &EnvFrameResult) -> (f64, f64, f64) {
    let sum = |pred: &dyn Fn(&str) -> bool| -> f64 {
        f.scopes
            .iter()
            .filter(|s| pred(&s.name))
            .map(|s| s.ms)
            .sum::<f64>()
            + 0.0
    };
    (
        sum(&|s| s.starts_with("shadow ")),
        sum(&|s| s == "visibility"),
        sum(&|s| s == "shade"),
    )
}

/// The one-box-moving row's times (its method, N, bands, stem and errors are the caller's to
/// fill in): one untimed frame with the box moved (the static maps are made), `frames` timed
/// frames with the box alternating between its place and a move of [`MOVE`] (the plan must
/// keep the static maps and draw the box), then an untimed frame with the box back in its place
/// (the image the caller reads back).
fn bench_moving(
    ctx: &GpuContext,
    loaded: &mut crepuscular_dev::env::LoadedEnv,
    camera: crepuscular::scene::Camera,
    method: EnvMethod,
    targets: &crepuscular_dev::env::EnvTargetSet,
    timer: &mut GpuTimer,
    frames: usize,
) -> Result<Measured, String> {
    let base = loaded.instances[NUDGED].transform;
    let place = |loaded: &mut crepuscular_dev::env::LoadedEnv, k: usize| {
        let dx = if k.is_multiple_of(2) { MOVE } else { 0.0 };
        loaded.instances[NUDGED].transform = Mat4::from_translation(Vec3::new(dx, 0.0, 0.0)) * base;
    };
    place(loaded, 0);
    render_env_frame(ctx, loaded, camera, method, targets, None)?;
    let (mut shadow, mut vis, mut shade, mut wall, mut prep) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for k in 1..=frames {
        place(loaded, k);
        let f = render_env_frame(ctx, loaded, camera, method, targets, Some(&mut *timer))?;
        if f.plan.static_maps != Decision::Reuse || f.plan.caster(NUDGED) != Decision::Run {
            return Err(format!(
                "one box moving: timed frame {k} did not keep the static maps:\n{}",
                f.plan
            ));
        }
        if k == 1 {
            print!("{}", f.plan);
        }
        let (s, v, h) = stage_sums(&f);
        shadow.push(s);
        vis.push(v);
        shade.push(h);
        wall.push(f.wall_ms);
        prep.push(f.prepare_ms);
    }
    loaded.instances[NUDGED].transform = base;
    render_env_frame(ctx, loaded, camera, method, targets, None)?;
    Ok(Measured {
        method,
        directions: 0,
        bands: 0,
        moving: true,
        stem: String::new(),
        shadow_ms: median(&shadow),
        visibility_ms: median(&vis),
        shade_ms: median(&shade),
        wall_ms: median(&wall),
        prepare_ms: median(&prep),
        set_environment_ms: 0.0,
        errors: crepuscular_dev::env::EnvErrors {
            rel_rmse: f64::NAN,
            p99_abs: f64::NAN,
            mean_ref: f64::NAN,
        },
    })
}
