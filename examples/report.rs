//! `report`: the error-against-run-time report, in one command.
//!
//! ```sh
//! cargo run --release --example report            # docs/report/<adapter>/…, 512², 5 frames
//! cargo run --release --example report -- --quick # 128², 2 frames: a smoke run (to out/report)
//! ```
//!
//! It runs, on the adapter `GpuContext::new` picks (`WGPU_ADAPTER_NAME` selects another):
//!
//! 1. `volumetric_bench` (every fog scene with every method over its sweep: brute-force and
//!    hybrid step counts, scattering at 1, 1/2 and 1/4, spotlight planes, VSM), timed with
//!    timestamp queries over several frames (the median), each against its exact reference
//!    (cached on disk, with progress while it builds);
//! 2. `env_bench` (the boxes and robot scenes: N ∈ {8 … 256}, bands 2 to 6, and brute force,
//!    against the converged Monte Carlo ground truth, cached);
//! 3. `stability` (the stiff and extreme cases of both passes: maximum error and NaN/Inf count);
//!
//! each as a child `cargo run`, reads their CSV files and writes into
//! `docs/report/<adapter>/`: `README.md` (adapter, driver and date; the seed's Table 4.2.1 as
//! we measure it; log–log plots of error against time with one curve per method, PNG; a
//! gallery of images and difference images; the speed-up at equal error read off the curves),
//! the benches' own reports, `stability.md`, `plots/` and `gallery/`. Then it rewrites
//! `docs/report/README.md` and `docs/report/stability.md` as indexes of every adapter's
//! report found there, so a run on another adapter lands beside the first with nothing edited
//! by hand. The prose of these files is `dev/templates/report.md` (`crepuscular_dev::template`),
//! the plots are `crepuscular_dev::plot`'s.
//!
//! The plots need a TrueType font for their labels: `DejaVuSans.ttf` from `fonts-dejavu-core`
//! (`apt-get install fonts-dejavu-core`), or any file named by `CREPUSCULAR_FONT`.

use crepuscular::gpu::GpuContext;
use crepuscular_dev::args::{Args, Opt};
use crepuscular_dev::csv::{Row, Table};
use crepuscular_dev::fill;
use crepuscular_dev::plot::{PlotPoint, load_font, plot};
use crepuscular_dev::template::REPORT as T;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

const OPTS: &[Opt] = &[
    Opt {
        name: "--out",
        takes_value: true,
        help: "report root (default docs/report; out/report with --quick)",
    },
    Opt {
        name: "--width",
        takes_value: true,
        help: "image side (default 512; 128 with --quick)",
    },
    Opt {
        name: "--frames",
        takes_value: true,
        help: "timed frames per method (default 5; 2 with --quick)",
    },
    Opt {
        name: "--samples",
        takes_value: true,
        help: "ground-truth samples per pixel of the environment scenes (default 256)",
    },
    Opt {
        name: "--skip-benches",
        takes_value: false,
        help: "only rebuild the report from the CSV files already in the output folder",
    },
    Opt {
        name: "--quick",
        takes_value: false,
        help: "a smoke run: 128², 2 frames, the benches' short sweeps",
    },
];

/// One measured point: a method at one setting on one scene.
#[derive(Clone, Debug)]
struct Point {
    scene: String,
    /// The curve it belongs to ("hybrid, 1/2", "SH N sweep", …).
    curve: String,
    /// The setting along the curve (steps, N or bands).
    param: u32,
    time_ms: f64,
    rel_rmse: f64,
    p99: f64,
    /// Image and reference EXR paths (for the gallery).
    image: Option<PathBuf>,
    reference: Option<PathBuf>,
    /// The scene render's own time (volumetric scenes).
    scene_ms: f64,
}

fn main() {
    let args = Args::parse("The error-against-run-time report of both passes.", OPTS);
    let quick = args.flag("--quick");
    let root = PathBuf::from(args.value(
        "--out",
        if quick {
            "out/report".to_string()
        } else {
            format!("{}/docs/report", env!("CARGO_MANIFEST_DIR"))
        },
    ));
    let side: u32 = args.value("--width", if quick { 128 } else { 512 });
    let frames: u32 = args.value("--frames", if quick { 2 } else { 5 });
    let samples: u32 = args.value("--samples", 256);
    if let Err(e) = run(
        &root,
        side,
        frames,
        samples,
        quick,
        args.flag("--skip-benches"),
    ) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// A file-name-safe name for the adapter: "llvmpipe", "nvidia-h100-80gb-hbm3", …
fn slug(name: &str) -> String {
    let mut s: String = name
        .to_lowercase()
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect();
    while s.contains("--") {
        s = s.replace("--", "-");
    }
    s.trim_matches('-').chars().take(40).collect()
}

fn cargo_example(name: &str, args: &[String]) -> Result<(), String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    println!(
        "report: cargo run --release --example {name} -- {}",
        args.join(" ")
    );
    let status = Command::new(cargo)
        .args(["run", "--release", "--example", name, "--"])
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .status()
        .map_err(|e| format!("running {name}: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("{name} failed: {status}"))
    }
}

fn run(
    root: &Path,
    side: u32,
    frames: u32,
    samples: u32,
    quick: bool,
    skip: bool,
) -> Result<(), String> {
    let ctx = GpuContext::new().map_err(|e| e.to_string())?;
    let adapter = ctx.adapter.get_info();
    let folder = root.join(slug(&adapter.name));
    let work = folder.join("work");
    for d in [
        &folder,
        &work,
        &folder.join("plots"),
        &folder.join("gallery"),
    ] {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: {e}", d.display()))?;
    }
    // Paths relative to the crate when they are inside it (the children run there), so that
    // the reports name no machine's folders.
    let s = |p: &Path| {
        p.strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .unwrap_or(p)
            .display()
            .to_string()
    };
    if !skip {
        let mut vol = vec![
            "--out".into(),
            s(&work.join("volumetric")),
            "--width".into(),
            side.to_string(),
            "--height".into(),
            side.to_string(),
            "--frames".into(),
            frames.to_string(),
            "--csv".into(),
            s(&work.join("volumetric.csv")),
        ];
        let mut env = vec![
            "--out".into(),
            s(&work.join("env")),
            "--width".into(),
            side.to_string(),
            "--height".into(),
            side.to_string(),
            "--samples".into(),
            samples.to_string(),
            "--csv".into(),
            s(&work.join("env.csv")),
            "--docs".into(),
            s(&folder.join("env_bench.md")),
        ];
        if quick {
            vol.push("--quick".into());
            env.push("--quick".into());
        } else {
            vol.extend(["--docs".into(), s(&folder.join("volumetric_bench.md"))]);
        }
        cargo_example("volumetric_bench", &vol)?;
        cargo_example("env_bench", &env)?;
        let mut stab = vec!["--out".into(), s(&folder)];
        if quick {
            stab.push("--quick".into());
        }
        cargo_example("stability", &stab)?;
    }
    let mut points = read_volumetric(&work.join("volumetric.csv"), &work.join("volumetric"))?;
    points.extend(read_env(&work.join("env.csv"))?);
    // Scenes with at least one curve of two or more points (the volumetric bench's frustum
    // crossover scenes measure one setting per method; they are in volumetric_bench.md).
    let scenes: Vec<String> = {
        let mut v: Vec<String> = points.iter().map(|p| p.scene.clone()).collect();
        v.dedup();
        v.retain(|scene| {
            let mut curves: Vec<&str> = points
                .iter()
                .filter(|p| &p.scene == scene)
                .map(|p| p.curve.as_str())
                .collect();
            curves.sort();
            curves.windows(2).any(|w| w[0] == w[1])
        });
        v
    };
    points.retain(|p| scenes.contains(&p.scene));
    let font = load_font();
    let mut md = String::new();
    let date = crepuscular_dev::provenance::today();
    let args: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| a != "--skip-benches")
        .collect();
    md += &fill!(
        T,
        "title",
        adapter = adapter.name,
        device_type = format!("{:?}", adapter.device_type),
        backend = format!("{:?}", adapter.backend),
        driver = adapter.driver,
        driver_info = adapter.driver_info,
        date = date,
        args = if args.is_empty() {
            String::new()
        } else {
            format!(" -- {}", args.join(" "))
        },
        side = side,
        frames = frames,
        samples = samples
    );
    md += "\n\n";
    md += &table_4_2_1(&points);
    let _ = writeln!(md, "\n{}\n", T.text("plots"));
    for scene in &scenes {
        let path = folder.join("plots").join(format!("{scene}.png"));
        let of: Vec<&Point> = points.iter().filter(|p| &p.scene == scene).collect();
        let plotted: Vec<PlotPoint> = of
            .iter()
            .map(|p| PlotPoint {
                curve: &p.curve,
                param: p.param,
                time_ms: p.time_ms,
                rel_rmse: p.rel_rmse,
            })
            .collect();
        plot(&path, scene, &plotted, font.as_deref())?;
        let _ = writeln!(md, "{}\n", fill!(T, "plot", scene = scene));
        md += &speedup_table(&of);
    }
    let _ = writeln!(md, "\n{}\n", T.text("gallery"));
    md += &gallery(&folder, &points)?;
    std::fs::write(folder.join("README.md"), &md).map_err(|e| e.to_string())?;
    write_indexes(root)?;
    println!("report: wrote {}", folder.join("README.md").display());
    Ok(())
}

/// Column `key` of `row` as a number (NaN where it is missing or not a number).
fn num(row: &Row, key: &str) -> f64 {
    row.parse(key).unwrap_or(f64::NAN)
}

/// Column `key` of `row` ("" where it is missing).
fn text(row: &Row, key: &str) -> String {
    row.get(key).unwrap_or_default().to_string()
}

fn read_volumetric(csv: &Path, dir: &Path) -> Result<Vec<Point>, String> {
    Ok(Table::read(csv)?
        .rows()
        .map(|r| {
            let scale = text(&r, "scale");
            let method = text(&r, "method");
            let curve = if method == "no volumetrics" || scale == "1" {
                method.clone()
            } else {
                format!("{method}, {scale}")
            };
            Point {
                scene: text(&r, "scene"),
                curve,
                param: num(&r, "steps") as u32,
                time_ms: num(&r, "rebuild_ms"),
                rel_rmse: num(&r, "rel_rmse"),
                p99: num(&r, "p99_rel"),
                image: Some(dir.join(format!("{}_inscatter.exr", text(&r, "stem")))),
                reference: Some(dir.join(format!("{}_reference_inscatter.exr", text(&r, "scene")))),
                scene_ms: num(&r, "scene_ms"),
            }
        })
        .collect())
}

fn read_env(csv: &Path) -> Result<Vec<Point>, String> {
    if !csv.exists() {
        eprintln!(
            "report: {} is missing: no environment scenes",
            csv.display()
        );
        return Ok(Vec::new());
    }
    Ok(Table::read(csv)?
        .rows()
        .map(|r| Point {
            scene: format!("env_{}", text(&r, "scene")),
            curve: text(&r, "curve"),
            param: num(&r, "param") as u32,
            time_ms: num(&r, "time_ms"),
            rel_rmse: num(&r, "rel_rmse"),
            p99: num(&r, "p99"),
            image: r.get("image").ok().map(PathBuf::from),
            reference: r.get("reference").ok().map(PathBuf::from),
            scene_ms: 0.0,
        })
        .collect())
}

/// The seed's Table 4.2.1: frame time (and rate) of each fog scene with no volumetrics, brute
/// force, the point-light hybrid and the textured hybrid, at 150 steps (or the nearest run).
fn table_4_2_1(points: &[Point]) -> String {
    let mut out = format!(
        "{}\n\n{}\n",
        T.text("table_4_2_1.heading"),
        T.text("table_4_2_1")
    );
    let mut scenes: Vec<&str> = points
        .iter()
        .filter(|p| p.curve == "no volumetrics")
        .map(|p| p.scene.as_str())
        .collect();
    scenes.dedup();
    for scene in scenes {
        let of = |curve: &str| {
            points
                .iter()
                .filter(|p| p.scene == scene && p.curve == curve)
                .min_by_key(|p| (i64::from(p.param) - 150).abs())
        };
        let base = of("no volumetrics").map_or(0.0, |p| p.scene_ms);
        let time = |ms: f64, fps: f64, steps: u32| {
            fill!(
                T,
                "table_4_2_1.cell",
                ms = format!("{ms:.1}"),
                fps = format!("{fps:.0}"),
                steps = if steps > 0 {
                    fill!(T, "table_4_2_1.steps", steps = steps)
                } else {
                    String::new()
                }
            )
        };
        let cell = |p: Option<&Point>| match p {
            Some(p) => time(base + p.time_ms, 1e3 / (base + p.time_ms), p.param),
            None => "—".into(),
        };
        let spot = scene.contains("spot");
        let hybrid = of("hybrid");
        let _ = writeln!(
            out,
            "| {scene} | {} | {} | {} | {} |",
            time(base, 1e3 / base.max(1e-9), 0),
            cell(of("brute force")),
            if spot { "—".into() } else { cell(hybrid) },
            if spot { cell(hybrid) } else { "—".into() },
        );
    }
    let _ = writeln!(out, "\n{}", T.text("table_4_2_1.end"));
    out
}

/// Log-log interpolation of the `baseline` curve's time at error `e` (its points sorted by
/// time, taking the first segment whose errors bracket `e`).
fn time_at_error(baseline: &[&Point], e: f64) -> Option<f64> {
    let mut b: Vec<&&Point> = baseline.iter().collect();
    b.sort_by(|x, y| x.time_ms.total_cmp(&y.time_ms));
    for w in b.windows(2) {
        let (p, q) = (w[0], w[1]);
        let (lo, hi) = (p.rel_rmse.min(q.rel_rmse), p.rel_rmse.max(q.rel_rmse));
        if e >= lo && e <= hi && hi > lo {
            let t = (e.ln() - p.rel_rmse.ln()) / (q.rel_rmse.ln() - p.rel_rmse.ln());
            return Some((p.time_ms.ln() + t * (q.time_ms.ln() - p.time_ms.ln())).exp());
        }
    }
    None
}

/// The speed-up at equal error of every method's points over the scene's baseline (brute force).
fn speedup_table(of: &[&Point]) -> String {
    let baseline_name = if of.iter().any(|p| p.curve == "brute force") {
        "brute force"
    } else {
        "brute force N sweep"
    };
    let baseline: Vec<&Point> = of
        .iter()
        .filter(|p| p.curve == baseline_name)
        .copied()
        .collect();
    if baseline.len() < 2 {
        return String::new();
    }
    let mut out = fill!(T, "speedup", baseline = baseline_name) + "\n";
    for p in of
        .iter()
        .filter(|p| p.curve != baseline_name && p.curve != "no volumetrics")
    {
        let (t, s) = match time_at_error(&baseline, p.rel_rmse) {
            Some(t) => (format!("{t:.1}"), format!("×{:.2}", t / p.time_ms)),
            None => ("—".into(), "—".into()),
        };
        let _ = writeln!(
            out,
            "| {} | {} | {:.1} | {:.4} | {:.4} | {t} | {s} |",
            p.curve, p.param, p.time_ms, p.rel_rmse, p.p99
        );
    }
    out.push('\n');
    out
}

fn read_exr(path: &Path) -> Option<(u32, u32, Vec<f32>)> {
    let img = image::open(path).ok()?.to_rgb32f();
    Some((img.width(), img.height(), img.into_raw()))
}

/// Tone-mapped image and difference image PNGs for one row of the gallery per scene.
fn gallery(folder: &Path, points: &[Point]) -> Result<String, String> {
    let mut md = String::new();
    let mut scenes: Vec<&str> = points.iter().map(|p| p.scene.as_str()).collect();
    scenes.dedup();
    for scene in scenes {
        // One image per curve: the point closest to the median time of that curve.
        let mut picks: Vec<&Point> = Vec::new();
        let mut curves: Vec<&str> = points
            .iter()
            .filter(|p| p.scene == scene && p.curve != "no volumetrics")
            .map(|p| p.curve.as_str())
            .collect();
        curves.sort();
        curves.dedup();
        for c in curves {
            let mut of: Vec<&Point> = points
                .iter()
                .filter(|p| p.scene == scene && p.curve == c && p.image.is_some())
                .collect();
            of.sort_by(|a, b| a.time_ms.total_cmp(&b.time_ms));
            if let Some(p) = of.get(of.len() / 2) {
                picks.push(p);
            }
        }
        let Some(reference) = picks
            .iter()
            .find_map(|p| p.reference.as_ref())
            .and_then(|r| read_exr(r))
        else {
            continue;
        };
        let (w, h, refv) = reference;
        let mean = (refv.iter().map(|&v| f64::from(v)).sum::<f64>() / refv.len().max(1) as f64)
            .max(1e-30) as f32;
        let exposure = 0.5 / mean;
        // Writes `gallery/SCENE_NAME.png` from RGB8 bytes; the Markdown path.
        let save = |name: &str, bytes: Vec<u8>| -> Result<String, String> {
            let file = format!("gallery/{scene}_{name}.png");
            image::RgbImage::from_raw(w, h, bytes)
                .ok_or("image size")?
                .save(folder.join(&file))
                .map_err(|e| e.to_string())?;
            Ok(file)
        };
        let reffile = save(
            "reference",
            crepuscular_dev::image_io::tone_map_srgb8(&refv, exposure),
        )?;
        // Each pick's image is read once, for its tone-mapped tile and its difference tile.
        let (mut images, mut diffs) = (Vec::new(), Vec::new());
        for p in &picks {
            let name = format!("{}_{}", p.curve.replace([' ', ',', '/'], "_"), p.param);
            match p.image.as_ref().and_then(|i| read_exr(i)) {
                Some((iw, ih, img)) if (iw, ih) == (w, h) => {
                    images.push(
                        save(
                            &name,
                            crepuscular_dev::image_io::tone_map_srgb8(&img, exposure),
                        )
                        .map(|f| format!("![{name}]({f})"))
                        .unwrap_or_default(),
                    );
                    let bytes: Vec<u8> = img
                        .iter()
                        .zip(&refv)
                        .map(|(a, b)| (((a - b).abs() / (0.1 * mean)).min(1.0) * 255.0) as u8)
                        .collect();
                    diffs.push(
                        save(&format!("{name}_diff"), bytes)
                            .map(|f| {
                                fill!(
                                    T,
                                    "gallery.difference",
                                    name = name,
                                    file = f,
                                    rmse = format!("{:.4}", p.rel_rmse)
                                )
                            })
                            .unwrap_or_else(|_| "—".into()),
                    );
                }
                _ => {
                    images.push("—".into());
                    diffs.push("—".into());
                }
            }
        }
        let _ = writeln!(
            md,
            "### {scene}\n\n| reference | {} |\n|---|{}\n| ![reference]({reffile}) | {} |\n| | {} |\n",
            picks
                .iter()
                .map(|p| format!("{} {}", p.curve, p.param))
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(picks.len()),
            images.join(" | "),
            diffs.join(" | ")
        );
    }
    Ok(md)
}

/// `docs/report/README.md` and `docs/report/stability.md`: every adapter folder's report,
/// linked, with its Table 4.2.1 and its stability tables inlined.
fn write_indexes(root: &Path) -> Result<(), String> {
    let mut folders: Vec<PathBuf> = std::fs::read_dir(root)
        .map_err(|e| e.to_string())?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("README.md").exists())
        .collect();
    folders.sort();
    let mut index = T.text("index") + "\n\n";
    let mut stability = T.text("stability") + "\n\n";
    for f in &folders {
        let name = f
            .file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default();
        let text = std::fs::read_to_string(f.join("README.md")).unwrap_or_default();
        let title = text
            .lines()
            .next()
            .unwrap_or("")
            .trim_start_matches("# ")
            .to_string();
        let adapter_line = text
            .lines()
            .find(|l| l.starts_with("Adapter:"))
            .unwrap_or("")
            .to_string();
        let table: String = text
            .split(T.text("table_4_2_1.heading").as_str())
            .nth(1)
            .map(|t| t.split("\n## ").next().unwrap_or("").to_string())
            .unwrap_or_default();
        let _ = writeln!(
            index,
            "{}\n",
            fill!(
                T,
                "index.adapter",
                name = name,
                title = title,
                adapter_line = adapter_line,
                table = table
            )
        );
        if let Ok(s) = std::fs::read_to_string(f.join("stability.md")) {
            let body: String = s.lines().skip(1).collect::<Vec<_>>().join("\n");
            let _ = writeln!(stability, "## [{name}]({name}/stability.md)\n{body}\n");
        }
    }
    std::fs::write(root.join("README.md"), index).map_err(|e| e.to_string())?;
    std::fs::write(root.join("stability.md"), stability).map_err(|e| e.to_string())
}
