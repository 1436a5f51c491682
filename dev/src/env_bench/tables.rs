//! The environment bench's measurements as three CSV tables in its output folder, which the
//! report reads back: `env_bench_rows.csv` (one line per measured row: scene, method, N,
//! bands, stem, the stage and wall medians, prepare and set_environment times, the errors),
//! `env_bench_scenes.csv` (one line per scene) and `env_bench_run.csv` (`key,value` lines
//! about the run). Every number is written exactly (see [`crate::csv`]).
//!
//! [`curves_table`] is the other view of the same rows that `examples/report.rs` reads
//! (`--csv`): one line per point of a curve.

use super::{Measured, Measurements, RunInfo, SceneReport};
use crate::csv::{Row, Table, key_values};
use crate::env::EnvErrors;
use crate::provenance::Provenance;
use crepuscular::env::EnvMethod;
use std::path::Path;

/// The rows' table's file.
pub const ROWS_FILE: &str = "env_bench_rows.csv";
/// The scenes' table's file.
pub const SCENES_FILE: &str = "env_bench_scenes.csv";
/// The run's table's file.
pub const RUN_FILE: &str = "env_bench_run.csv";

/// The `method` column: the method's name, and " moving" for a one-box-moving row.
fn method_name(m: EnvMethod, moving: bool) -> String {
    let name = match m {
        EnvMethod::SunAndSky => "sun",
        EnvMethod::ShVisibility => "sh",
        EnvMethod::BruteForce => "brute",
    };
    if moving {
        format!("{name} moving")
    } else {
        name.to_string()
    }
}

/// Writes the three tables of `m` into `dir`.
pub fn write(dir: &Path, m: &Measurements) -> Result<(), String> {
    let mut rows = Table::new(&[
        "scene",
        "method",
        "directions",
        "bands",
        "stem",
        "shadow_ms",
        "visibility_ms",
        "shade_ms",
        "wall_ms",
        "prepare_ms",
        "set_environment_ms",
        "rel_rmse",
        "p99_abs",
        "mean_ref",
    ]);
    let mut scenes = Table::new(&[
        "scene",
        "objects",
        "triangles",
        "map_width",
        "map_height",
        "reference_s",
        "reference_cached",
    ]);
    for s in &m.scenes {
        scenes.push(vec![
            s.name.clone(),
            s.objects.to_string(),
            s.triangles.to_string(),
            s.map_size.0.to_string(),
            s.map_size.1.to_string(),
            s.reference_s.to_string(),
            s.reference_cached.to_string(),
        ]);
        for r in &s.rows {
            rows.push(vec![
                s.name.clone(),
                method_name(r.method, r.moving),
                r.directions.to_string(),
                r.bands.to_string(),
                r.stem.clone(),
                r.shadow_ms.to_string(),
                r.visibility_ms.to_string(),
                r.shade_ms.to_string(),
                r.wall_ms.to_string(),
                r.prepare_ms.to_string(),
                r.set_environment_ms.to_string(),
                r.errors.rel_rmse.to_string(),
                r.errors.p99_abs.to_string(),
                r.errors.mean_ref.to_string(),
            ]);
        }
    }
    let run = &m.run;
    let mut pairs = run.provenance.pairs();
    pairs.extend([
        ("width", run.size.0.to_string()),
        ("height", run.size.1.to_string()),
        ("samples", run.samples.to_string()),
        ("frames", run.frames.to_string()),
        ("total_s", run.total_s.to_string()),
    ]);
    let run_table = key_values(pairs);
    rows.write(&dir.join(ROWS_FILE))?;
    scenes.write(&dir.join(SCENES_FILE))?;
    run_table.write(&dir.join(RUN_FILE))
}

fn read_row(r: &Row) -> Result<Measured, String> {
    let column = r.get("method")?;
    let (name, moving) = match column.strip_suffix(" moving") {
        Some(name) => (name, true),
        None => (column, false),
    };
    Ok(Measured {
        moving,
        method: match name {
            "sun" => EnvMethod::SunAndSky,
            "sh" => EnvMethod::ShVisibility,
            "brute" => EnvMethod::BruteForce,
            other => return Err(format!("method {other:?}")),
        },
        directions: r.parse("directions")?,
        bands: r.parse("bands")?,
        stem: r.get("stem")?.to_string(),
        shadow_ms: r.parse("shadow_ms")?,
        visibility_ms: r.parse("visibility_ms")?,
        shade_ms: r.parse("shade_ms")?,
        wall_ms: r.parse("wall_ms")?,
        prepare_ms: r.parse("prepare_ms")?,
        set_environment_ms: r.parse("set_environment_ms")?,
        errors: EnvErrors {
            rel_rmse: r.parse("rel_rmse")?,
            p99_abs: r.parse("p99_abs")?,
            mean_ref: r.parse("mean_ref")?,
        },
    })
}

/// Reads the three tables in `dir` back.
pub fn read(dir: &Path) -> Result<Measurements, String> {
    let t = Table::read(&dir.join(RUN_FILE))?;
    let run = (|| -> Result<RunInfo, String> {
        Ok(RunInfo {
            provenance: Provenance::read(&t)?,
            size: (t.parse_value("width")?, t.parse_value("height")?),
            samples: t.parse_value("samples")?,
            frames: t.parse_value("frames")?,
            total_s: t.parse_value("total_s")?,
        })
    })()
    .map_err(|e| format!("{RUN_FILE}: {e}"))?;
    let rows = Table::read(&dir.join(ROWS_FILE))?;
    let mut scenes = Vec::new();
    for s in Table::read(&dir.join(SCENES_FILE))?.rows() {
        let name = s.get("scene")?;
        let measured = rows
            .rows()
            .filter(|r| r.get("scene").is_ok_and(|n| n == name))
            .map(|r| read_row(&r).map_err(|e| format!("{ROWS_FILE}: {e}")))
            .collect::<Result<_, _>>()?;
        scenes.push(SceneReport {
            name: name.to_string(),
            objects: s.parse("objects")?,
            triangles: s.parse("triangles")?,
            map_size: (s.parse("map_width")?, s.parse("map_height")?),
            reference_s: s.parse("reference_s")?,
            reference_cached: s.parse("reference_cached")?,
            rows: measured,
        });
    }
    Ok(Measurements { run, scenes })
}

/// One line per point of a curve, for `examples/report.rs`: scene, curve ("SH N sweep",
/// "SH bands sweep (N = 64)", "brute force N sweep", "sun + SH N sweep", "sun + SH N
/// sweep, one box moving" and "sun + SH bands sweep (N = 64)"), param (N or bands), time per frame
/// (wall-clock on a CPU adapter, whose timestamps miss work; else the stages' timestamps), the
/// relative RMSE, the p99 absolute error, the image and the reference EXR in `out`. The row
/// N = 64, 4 bands belongs to both curves of its method.
pub fn curves_table(m: &Measurements, out: &Path) -> Table {
    let mut table = Table::new(&[
        "scene",
        "curve",
        "param",
        "time_ms",
        "rel_rmse",
        "p99",
        "image",
        "reference",
    ]);
    for r in &m.scenes {
        let name = &r.name;
        let reference = out.join(format!("{name}_reference_radiance.exr"));
        for row in &r.rows {
            let time = if m.run.provenance.cpu_adapter {
                row.wall_ms
            } else {
                row.timestamps_ms()
            };
            let mut curves = Vec::new();
            match row.method {
                EnvMethod::BruteForce => curves.push(("brute force N sweep", row.directions)),
                EnvMethod::SunAndSky => {
                    if row.bands == 4 && row.moving {
                        curves.push(("sun + SH N sweep, one box moving", row.directions));
                    } else if row.bands == 4 {
                        curves.push(("sun + SH N sweep", row.directions));
                    }
                    if row.directions == 64 && !row.moving {
                        curves.push(("sun + SH bands sweep (N = 64)", row.bands));
                    }
                }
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
                table.push(vec![
                    name.clone(),
                    curve.into(),
                    param.to_string(),
                    format!("{time:.6}"),
                    format!("{:.6e}", row.errors.rel_rmse),
                    format!("{:.6e}", row.errors.p99_abs),
                    out.join(format!("{}_radiance.exr", row.stem))
                        .display()
                        .to_string(),
                    reference.display().to_string(),
                ]);
            }
        }
    }
    table
}
