//! The environment bench's Markdown report, made from its measurements alone (what
//! [`super::tables`] reads back) and the prose of `dev/templates/env_bench.md`: the run, then
//! per scene the N sweep, the default method (every stage and one box moving), the band sweep
//! and the rows at equal error.

use super::{BANDS, DIRECTIONS, Measured, Measurements, SceneReport};
use crate::fill;
use crate::metrics::{format_ms as ms, median};
use crate::template::Template;
use crepuscular::env::EnvMethod;
use std::fmt::Write as _;
use std::sync::LazyLock;

/// The report's prose.
static T: LazyLock<Template> =
    LazyLock::new(|| Template::parse("env_bench.md", include_str!("../../templates/env_bench.md")));

/// For an SH row: the brute-force row of smallest wall time whose rel RMSE is at most the SH
/// row's, if any.
fn equal_error_brute<'a>(report: &'a SceneReport, sh: &Measured) -> Option<&'a Measured> {
    report
        .rows
        .iter()
        .filter(|r| r.method == EnvMethod::BruteForce && r.errors.rel_rmse <= sh.errors.rel_rmse)
        .min_by(|a, b| a.wall_ms.total_cmp(&b.wall_ms))
}

/// The report of `m`.
pub fn markdown(m: &Measurements) -> String {
    let run = &m.run;
    let mut s = fill!(
        T,
        "header",
        adapter = run.provenance.adapter,
        date = run.provenance.date,
        revision = run.provenance.revision,
        command = run.provenance.command,
        width = run.size.0,
        height = run.size.1,
        frames = run.frames,
        samples = run.samples,
        total = format!("{:.0}", run.total_s)
    );
    s += "\n\n";
    for r in &m.scenes {
        let mean = r.rows.first().map_or(0.0, |r| r.errors.mean_ref);
        let set_environment: Vec<f64> = r.rows.iter().map(|x| x.set_environment_ms).collect();
        let _ = writeln!(
            s,
            "{}\n",
            fill!(
                T,
                "scene",
                name = r.name,
                objects = r.objects,
                triangles = r.triangles,
                map_width = r.map_size.0,
                map_height = r.map_size.1,
                reference = T.text(if r.reference_cached {
                    "reference.cached"
                } else {
                    "reference.rendered"
                }),
                seconds = format!("{:.0}", r.reference_s),
                mean = format!("{mean:.4}"),
                set_environment = ms(median(&set_environment))
            )
        );
        s += &T.text("directions");
        s += "\n";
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
        let _ = writeln!(s, "\n{}", T.text("default"));
        for &n in &DIRECTIONS {
            let (Some(a), Some(b)) = (
                r.get(EnvMethod::SunAndSky, n, 4),
                r.get_moving(EnvMethod::SunAndSky, n, 4),
            ) else {
                continue;
            };
            let _ = writeln!(
                s,
                "| {n} | {} / {} / {} | {} | {:.4} | {:.4} | {} / {} / {} | {} | ×{:.2} |",
                ms(a.shadow_ms),
                ms(a.visibility_ms),
                ms(a.shade_ms),
                ms(a.wall_ms),
                a.errors.rel_rmse,
                a.errors.p99_abs,
                ms(b.shadow_ms),
                ms(b.visibility_ms),
                ms(b.shade_ms),
                ms(b.wall_ms),
                b.wall_ms / a.wall_ms
            );
        }
        for (method, section) in [
            (EnvMethod::ShVisibility, "bands"),
            (EnvMethod::SunAndSky, "bands_sun"),
        ] {
            let Some(two) = r.get(method, 64, 2) else {
                continue;
            };
            let _ = writeln!(s, "\n{}", T.text(section));
            for &b in &BANDS {
                let Some(a) = r.get(method, 64, b) else {
                    continue;
                };
                let _ = writeln!(
                    s,
                    "| {b} | {} | {} / {} / {} | ×{:.2} | {} | {:.4} | {:.4} |",
                    b * b,
                    ms(a.shadow_ms),
                    ms(a.visibility_ms),
                    ms(a.shade_ms),
                    a.shade_ms / two.shade_ms.max(1e-9),
                    ms(a.wall_ms),
                    a.errors.rel_rmse,
                    a.errors.p99_abs
                );
            }
        }
        let _ = writeln!(s, "\n{}\n", T.text("equal_error"));
        for &n in &DIRECTIONS {
            let Some(a) = r.get(EnvMethod::ShVisibility, n, 4) else {
                continue;
            };
            let line = match equal_error_brute(r, a) {
                Some(b) => {
                    let faster = b.wall_ms >= a.wall_ms;
                    fill!(
                        T,
                        "equal_error.row",
                        n = n,
                        rmse = format!("{:.4}", a.errors.rel_rmse),
                        wall = ms(a.wall_ms),
                        brute_n = b.directions,
                        brute_rmse = format!("{:.4}", b.errors.rel_rmse),
                        brute_wall = ms(b.wall_ms),
                        ratio = format!(
                            "{:.2}",
                            if faster {
                                b.wall_ms / a.wall_ms
                            } else {
                                a.wall_ms / b.wall_ms
                            }
                        ),
                        faster = T.text(if faster {
                            "equal_error.faster"
                        } else {
                            "equal_error.slower"
                        })
                    )
                }
                None => fill!(
                    T,
                    "equal_error.none",
                    n = n,
                    rmse = format!("{:.4}", a.errors.rel_rmse),
                    wall = ms(a.wall_ms)
                ),
            };
            let _ = writeln!(s, "{line}");
        }
        s += "\n";
    }
    s
}
