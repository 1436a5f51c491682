//! The volumetric bench's measurements as three CSV tables in its output folder, which the
//! report reads back:
//!
//! - `volumetric_bench.csv`, one line per (scene, variant): `scene`, `method`, `steps`,
//!   `scale`, `vsm`, `planes`, the pass time per frame with every stage running and steady
//!   (`rebuild_ms`, `steady_ms`: ms on the run's basis), `rel_rmse`, `p99_rel`, the image's
//!   file `stem` and the scene render's own time (`scene_ms`) — what `examples/report.rs`
//!   reads — then the rest of what was measured: `max_rel`, `reference_mean`, `prepare_ms`,
//!   the medians of every stage and of the wall clock over the every-stage-runs frames
//!   (`rebuild_STAGE_ms`) and the steady frames (`steady_STAGE_ms`), `timestamps_over_wall`,
//!   `spread`, `fastest_ms`, the pass time of every round (`rounds_rebuild_ms`,
//!   `rounds_steady_ms`, space-separated), `short_frames`, `timed_frames`,
//!   `reuse_as_expected` and `volume_triangles` (empty without the pass);
//! - `volumetric_bench_scenes.csv`, one line per scene: what the scene is and what was
//!   measured on it (the variants as [`Variant::stem`]s);
//! - `volumetric_bench_run.csv`: `key,value` lines about the run (adapter, date, command,
//!   size, frames, the pass configuration, the timing basis, the run time).
//!
//! Every number is written exactly (see [`crate::csv`]).

use super::{
    Basis, Coverage, Kind, Measured, Measurements, RunInfo, SceneReport, SceneSummary, Setup,
    SpotSummary, StageTimes, Variant,
};
use crate::csv::{Row, Table, key_values, list};
use crate::metrics::ErrorStats;
use crate::provenance::Provenance;
use glam::Vec3;
use std::path::Path;

/// The per-variant table's file (also what `--csv` writes for `examples/report.rs`).
pub const VARIANTS_FILE: &str = "volumetric_bench.csv";
/// The per-scene table's file.
pub const SCENES_FILE: &str = "volumetric_bench_scenes.csv";
/// The run's table's file.
pub const RUN_FILE: &str = "volumetric_bench_run.csv";

/// The stage columns, in [`StageTimes`] order.
const STAGES: [&str; 9] = [
    "shadow_map",
    "moments",
    "volumes",
    "f_prime",
    "scattering",
    "composite",
    "other",
    "total",
    "wall",
];

fn stage_values(t: &StageTimes) -> [f64; 9] {
    [
        t.shadow_map,
        t.moments,
        t.volumes,
        t.f_prime,
        t.scattering,
        t.composite,
        t.other,
        t.total,
        t.wall,
    ]
}

fn stages_from(row: &Row, prefix: &str) -> Result<StageTimes, String> {
    let v = |stage: &str| row.parse::<f64>(&format!("{prefix}_{stage}_ms"));
    Ok(StageTimes {
        shadow_map: v("shadow_map")?,
        moments: v("moments")?,
        volumes: v("volumes")?,
        f_prime: v("f_prime")?,
        scattering: v("scattering")?,
        composite: v("composite")?,
        other: v("other")?,
        total: v("total")?,
        wall: v("wall")?,
    })
}

/// The per-variant table of `reports`.
pub fn variants_table(reports: &[SceneReport]) -> Table {
    let mut header: Vec<String> = [
        "scene",
        "method",
        "steps",
        "scale",
        "vsm",
        "planes",
        "rebuild_ms",
        "steady_ms",
        "rel_rmse",
        "p99_rel",
        "stem",
        "scene_ms",
        "max_rel",
        "reference_mean",
        "prepare_ms",
    ]
    .map(String::from)
    .to_vec();
    for mode in ["rebuild", "steady"] {
        header.extend(STAGES.iter().map(|s| format!("{mode}_{s}_ms")));
    }
    header.extend(
        [
            "timestamps_over_wall",
            "spread",
            "fastest_ms",
            "rounds_rebuild_ms",
            "rounds_steady_ms",
            "short_frames",
            "timed_frames",
            "reuse_as_expected",
            "volume_triangles",
        ]
        .map(String::from),
    );
    let header: Vec<&str> = header.iter().map(String::as_str).collect();
    let mut table = Table::new(&header);
    for r in reports {
        for m in &r.results {
            let v = m.variant;
            let mut row = vec![
                r.scene.name.clone(),
                v.label().replace(", ", " + "),
                v.steps().unwrap_or(0).to_string(),
                v.scale_label().to_string(),
                v.vsm.to_string(),
                v.planes.to_string(),
                m.pass_ms(false).to_string(),
                m.pass_ms(true).to_string(),
                m.error.rel_rmse.to_string(),
                m.error.p99_rel.to_string(),
                format!("{}_{}", r.scene.name, v.stem()),
                r.scene_render_ms.to_string(),
                m.error.max_rel.to_string(),
                m.error.reference_mean.to_string(),
                m.prepare_ms.to_string(),
            ];
            for t in [&m.rebuild, &m.steady] {
                row.extend(stage_values(t).iter().map(f64::to_string));
            }
            row.extend([
                m.coverage.to_string(),
                m.spread.to_string(),
                m.fastest.to_string(),
                list(&m.per_round.0),
                list(&m.per_round.1),
                m.short_frames.to_string(),
                m.timed_frames.to_string(),
                m.reuse_as_expected.to_string(),
                m.volume_triangles.map_or(String::new(), |n| n.to_string()),
            ]);
            table.push(row);
        }
    }
    table
}

fn vec3_text(v: Vec3) -> String {
    list(&v.to_array())
}

fn vec3_from(row: &Row, name: &str) -> Result<Vec3, String> {
    let v: Vec<f32> = row.list(name)?;
    (v.len() == 3)
        .then(|| Vec3::new(v[0], v[1], v[2]))
        .ok_or_else(|| format!("column {name:?}: not three numbers"))
}

fn stems(variants: &[Variant]) -> String {
    variants
        .iter()
        .map(Variant::stem)
        .collect::<Vec<_>>()
        .join(" ")
}

fn variant_of(stem: &str) -> Result<Variant, String> {
    Variant::from_stem(stem).ok_or_else(|| format!("not a variant: {stem:?}"))
}

fn kind_name(kind: Kind) -> &'static str {
    match kind {
        Kind::Point => "point",
        Kind::Spot => "spot",
        Kind::Crossover => "crossover",
    }
}

/// The per-scene table of `reports`.
pub fn scenes_table(reports: &[SceneReport]) -> Table {
    let mut table = Table::new(&[
        "scene",
        "kind",
        "triangles",
        "light_position",
        "intensity",
        "beta",
        "spot_fov_deg",
        "spot_texture_side",
        "spot_texture_file",
        "scene_render_ms",
        "reference_seconds",
        "reference_cached",
        "coverage_lit",
        "coverage_inside",
        "coverage_plane_steps",
        "main",
        "seed_hybrid",
        "sweep_brute",
        "sweep_hybrid",
        "planes_sweep",
        "vsm_steps",
        "frames",
    ]);
    for r in reports {
        let s = &r.scene;
        let spot = s.spot.as_ref();
        let c = r.coverage;
        let opt = |v: Option<String>| v.unwrap_or_default();
        table.push(vec![
            s.name.clone(),
            kind_name(r.setup.kind).into(),
            r.triangles.to_string(),
            vec3_text(s.light_position),
            vec3_text(s.intensity),
            s.beta.to_string(),
            opt(spot.map(|p| p.fov_deg.to_string())),
            opt(spot.map(|p| p.texture_side.to_string())),
            opt(spot.map(|p| p.texture_file.clone())),
            r.scene_render_ms.to_string(),
            r.reference_seconds.to_string(),
            r.reference_cached.to_string(),
            opt(c.map(|c| c.lit.to_string())),
            opt(c.map(|c| c.inside.to_string())),
            opt(c.map(|c| c.plane_steps.to_string())),
            stems(&r.setup.main),
            r.setup.seed_hybrid.stem(),
            list(&r.setup.sweep.0),
            list(&r.setup.sweep.1),
            list(&r.setup.planes_sweep),
            list(&r.setup.vsm_steps),
            r.setup.frames.to_string(),
        ]);
    }
    table
}

/// The run's table.
pub fn run_table(run: &RunInfo) -> Table {
    let basis = match run.basis {
        Basis::Timestamps => "timestamps",
        Basis::Wall => "wall",
    };
    let mut pairs = run.provenance.pairs();
    pairs.extend([
        ("width", run.size.0.to_string()),
        ("height", run.size.1.to_string()),
        ("frames", run.frames.to_string()),
        ("crossover_frames", run.crossover_frames.to_string()),
        ("basis", basis.into()),
        ("color_format", run.color_format.clone()),
        ("shadow_map_size", run.shadow_map_size.to_string()),
        ("f_prime_width", run.f_prime_size.0.to_string()),
        ("f_prime_height", run.f_prime_size.1.to_string()),
        ("shadow_bias", run.shadow_bias.clone()),
        ("shadow_filter", run.shadow_filter.clone()),
        ("upsample", run.upsample.clone()),
        ("elapsed_s", run.elapsed_s.to_string()),
    ]);
    key_values(pairs)
}

/// Writes the three tables of `m` into `dir`.
pub fn write(dir: &Path, m: &Measurements) -> Result<(), String> {
    variants_table(&m.scenes).write(&dir.join(VARIANTS_FILE))?;
    scenes_table(&m.scenes).write(&dir.join(SCENES_FILE))?;
    run_table(&m.run).write(&dir.join(RUN_FILE))
}

/// Reads the three tables in `dir` back.
pub fn read(dir: &Path) -> Result<Measurements, String> {
    let run =
        read_run(&Table::read(&dir.join(RUN_FILE))?).map_err(|e| format!("{RUN_FILE}: {e}"))?;
    let variants = Table::read(&dir.join(VARIANTS_FILE))?;
    let mut scenes = Vec::new();
    for row in Table::read(&dir.join(SCENES_FILE))?.rows() {
        scenes.push(read_scene(&row, &variants, run.basis)?);
    }
    Ok(Measurements { run, scenes })
}

fn read_run(t: &Table) -> Result<RunInfo, String> {
    let text = |key: &str| t.value(key).map(str::to_string);
    Ok(RunInfo {
        provenance: Provenance::read(t)?,
        size: (t.parse_value("width")?, t.parse_value("height")?),
        frames: t.parse_value("frames")?,
        crossover_frames: t.parse_value("crossover_frames")?,
        basis: match t.value("basis")? {
            "timestamps" => Basis::Timestamps,
            "wall" => Basis::Wall,
            other => return Err(format!("basis {other:?}")),
        },
        color_format: text("color_format")?,
        shadow_map_size: t.parse_value("shadow_map_size")?,
        f_prime_size: (
            t.parse_value("f_prime_width")?,
            t.parse_value("f_prime_height")?,
        ),
        shadow_bias: text("shadow_bias")?,
        shadow_filter: text("shadow_filter")?,
        upsample: text("upsample")?,
        elapsed_s: t.parse_value("elapsed_s")?,
    })
}

fn read_scene(row: &Row, variants: &Table, basis: Basis) -> Result<SceneReport, String> {
    let name = row.get("scene")?.to_string();
    let kind = match row.get("kind")? {
        "point" => Kind::Point,
        "spot" => Kind::Spot,
        "crossover" => Kind::Crossover,
        other => return Err(format!("{SCENES_FILE}: kind {other:?}")),
    };
    let spot = if row.get("spot_fov_deg")?.is_empty() {
        None
    } else {
        Some(SpotSummary {
            fov_deg: row.parse("spot_fov_deg")?,
            texture_side: row.parse("spot_texture_side")?,
            texture_file: row.get("spot_texture_file")?.to_string(),
        })
    };
    let coverage = if row.get("coverage_lit")?.is_empty() {
        None
    } else {
        Some(Coverage {
            lit: row.parse("coverage_lit")?,
            inside: row.parse("coverage_inside")?,
            plane_steps: row.parse("coverage_plane_steps")?,
        })
    };
    let setup = Setup {
        kind,
        main: row
            .get("main")?
            .split_whitespace()
            .map(variant_of)
            .collect::<Result<_, _>>()?,
        seed_hybrid: variant_of(row.get("seed_hybrid")?)?,
        sweep: (row.list("sweep_brute")?, row.list("sweep_hybrid")?),
        planes_sweep: row.list("planes_sweep")?,
        vsm_steps: row.list("vsm_steps")?,
        frames: row.parse("frames")?,
    };
    let prefix = format!("{name}_");
    let mut results = Vec::new();
    for v in variants
        .rows()
        .filter(|v| v.get("scene").is_ok_and(|s| s == name))
    {
        let stem = v.get("stem")?;
        let variant = variant_of(stem.strip_prefix(&prefix).unwrap_or(stem))?;
        results.push(read_measured(&v, variant, basis)?);
    }
    Ok(SceneReport {
        scene: SceneSummary {
            name,
            light_position: vec3_from(row, "light_position")?,
            intensity: vec3_from(row, "intensity")?,
            beta: row.parse("beta")?,
            spot,
        },
        setup,
        triangles: row.parse("triangles")?,
        scene_render_ms: row.parse("scene_render_ms")?,
        reference_seconds: row.parse("reference_seconds")?,
        reference_cached: row.parse("reference_cached")?,
        coverage,
        results,
    })
}

fn read_measured(row: &Row, variant: Variant, basis: Basis) -> Result<Measured, String> {
    let triangles = row.get("volume_triangles")?;
    Ok(Measured {
        variant,
        error: ErrorStats {
            rel_rmse: row.parse("rel_rmse")?,
            p99_rel: row.parse("p99_rel")?,
            max_rel: row.parse("max_rel")?,
            reference_mean: row.parse("reference_mean")?,
        },
        rebuild: stages_from(row, "rebuild")?,
        steady: stages_from(row, "steady")?,
        prepare_ms: row.parse("prepare_ms")?,
        volume_triangles: if triangles.is_empty() {
            None
        } else {
            Some(row.parse("volume_triangles")?)
        },
        reuse_as_expected: row.parse("reuse_as_expected")?,
        coverage: row.parse("timestamps_over_wall")?,
        spread: row.parse("spread")?,
        fastest: row.parse("fastest_ms")?,
        per_round: (
            row.list("rounds_rebuild_ms")?,
            row.list("rounds_steady_ms")?,
        ),
        short_frames: row.parse("short_frames")?,
        timed_frames: row.parse("timed_frames")?,
        basis,
    })
}
