//! The volumetric bench's Markdown report, made from its measurements alone (what
//! [`super::tables`] reads back) and the prose of `dev/templates/volumetric_bench.md`: the run,
//! each point-light scene's tables, the speed-ups at equal error and their discussion, then the
//! spotlight, crossover and variance-shadow-map sections ([`super::sections`]) and the notes.

use super::equal_error::{against, equal_error_rows};
use super::sections::{crossover_section, spot_section, vsm_section};
use super::{
    BASELINE, Basis, Kind, Measured, Measurements, REFERENCE_REL_TOL, SceneReport, StageTimes,
    VSM_BLEED, Variant, ms,
};
use crate::fill;
use crate::metrics::median;
use crate::template::Template;
use crepuscular::volumetric::Scale;
use std::fmt::Write as _;
use std::sync::LazyLock;

/// The report's prose.
pub(super) static T: LazyLock<Template> = LazyLock::new(|| {
    Template::parse(
        "volumetric_bench.md",
        include_str!("../../templates/volumetric_bench.md"),
    )
});

/// What "pass time" means, in words.
pub fn basis_words(basis: Basis) -> String {
    T.text(match basis {
        Basis::Timestamps => "basis.timestamps",
        Basis::Wall => "basis.wall",
    })
}

/// "read from the cache" or "rendered in N s".
pub(super) fn reference_words(r: &SceneReport) -> String {
    if r.reference_cached {
        T.text("reference.cached")
    } else {
        fill!(
            T,
            "reference.rendered",
            seconds = format!("{:.0}", r.reference_seconds)
        )
    }
}

/// "shadow map / volumes / F′ / scattering / composite" in ms (VSM moments and scopes of other
/// names appended when there are any).
fn breakdown(t: &StageTimes) -> String {
    let mut other = String::new();
    if t.moments > 0.0 {
        other += &fill!(T, "stages.moments", ms = ms(t.moments));
    }
    if t.other > 0.0 {
        other += &fill!(T, "stages.other", ms = ms(t.other));
    }
    format!(
        "{} / {} / {} / {} / {}{other}",
        ms(t.shadow_map),
        ms(t.volumes),
        ms(t.f_prime),
        ms(t.scattering),
        ms(t.composite)
    )
}

/// The main table of one scene.
pub(super) fn main_table(report: &SceneReport) -> String {
    let base = report.get(BASELINE);
    let mut s = T.text("table.main") + "\n";
    for &v in &report.setup.main {
        let m = report.get(v);
        let speedup = if v.method.is_none() {
            T.text("table.main.not_recorded")
        } else {
            format!(
                "×{:.2} / ×{:.2}",
                base.pass_ms(false) / m.pass_ms(false),
                base.pass_ms(true) / m.pass_ms(true)
            )
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.3} | {speedup} |",
            v.label(),
            v.steps().map_or("—".into(), |n| n.to_string()),
            v.scale_label(),
            ms(m.pass_ms(false)),
            ms(m.pass_ms(true)),
            if v.method.is_none() {
                "—".into()
            } else {
                breakdown(&m.rebuild)
            },
            if m.coverage.is_nan() {
                "—".into()
            } else {
                format!("{:.0}%", 100.0 * m.coverage)
            },
            ms(m.prepare_ms),
            m.error.rel_rmse,
            m.error.p99_rel,
            m.error.max_rel
        );
    }
    s
}

/// The sweep table of one scene.
pub(super) fn sweep_table(report: &SceneReport) -> String {
    let sweep = &report.setup.sweep;
    let mut s = T.text("table.sweep") + "\n";
    let variants = sweep
        .0
        .iter()
        .map(|&n| Variant::brute(n))
        .chain(
            report
                .setup
                .planes_sweep
                .iter()
                .map(|&n| Variant::brute_planes(n)),
        )
        .chain(sweep.1.iter().map(|&n| Variant::hybrid(n, Scale::Full)));
    for v in variants {
        let m = report.get(v);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.0}% | {:.4} | {:.4} |",
            v.label(),
            v.steps().unwrap_or(0),
            ms(m.pass_ms(false)),
            ms(m.pass_ms(true)),
            ms(m.rebuild.scattering),
            100.0 * m.coverage,
            m.error.rel_rmse,
            m.error.p99_rel
        );
    }
    s
}

/// The seed's claims against this run, in words with the numbers.
fn discussion(reports: &[&SceneReport], equal_error: &[String]) -> String {
    let mut s = String::new();
    for r in reports {
        let b = r.get(BASELINE);
        let h1 = r.get(Variant::hybrid(50, Scale::Full));
        let h2 = r.get(Variant::hybrid(50, Scale::Half));
        let h4 = r.get(Variant::hybrid(50, Scale::Quarter));
        let same_steps: Vec<String> = [16u32, 32]
            .iter()
            .filter(|&&n| {
                r.results
                    .iter()
                    .any(|m| m.variant == Variant::hybrid(n, Scale::Full))
                    && r.results.iter().any(|m| m.variant == Variant::brute(n))
            })
            .map(|&n| {
                let hb = r.get(Variant::hybrid(n, Scale::Full));
                let bb = r.get(Variant::brute(n));
                fill!(
                    T,
                    "discussion.same_steps",
                    ratio = format!("{:.2}", bb.pass_ms(false) / hb.pass_ms(false)),
                    steps = n,
                    hybrid_rmse = format!("{:.4}", hb.error.rel_rmse),
                    brute_rmse = format!("{:.4}", bb.error.rel_rmse)
                )
            })
            .collect();
        let seed_ratio = b.pass_ms(false) / h1.pass_ms(false);
        let half = 100.0 * (h1.pass_ms(false) / h2.pass_ms(false) - 1.0);
        let quarter = 100.0 * (h1.pass_ms(false) / h4.pass_ms(false) - 1.0);
        let volumes_share = 100.0 * h1.rebuild.volumes / h1.rebuild.total;
        let _ = writeln!(
            s,
            "{}",
            fill!(
                T,
                "discussion.point",
                name = r.scene.name,
                seed_ratio = format!("{seed_ratio:.2}"),
                against = against(seed_ratio, 3.0, 8.0),
                fastest_ratio = format!("{:.2}", b.fastest / h1.fastest),
                steady_ratio = format!("{:.2}", b.pass_ms(true) / h1.pass_ms(true)),
                hybrid_rmse = format!("{:.4}", h1.error.rel_rmse),
                brute_rmse = format!("{:.4}", b.error.rel_rmse),
                same_steps = if same_steps.is_empty() {
                    T.text("discussion.same_steps.none")
                } else {
                    same_steps.join(", ")
                },
                volume_triangles = h1.volume_triangles.unwrap_or(0),
                volumes_share = format!("{volumes_share:.0}"),
                half = format!("{half:+.0}"),
                against_half = against(half, 25.0, 100.0),
                quarter = format!("{quarter:+.0}"),
                against_quarter = against(quarter, 25.0, 100.0),
                half_rmse = format!("{:.4}", h2.error.rel_rmse),
                quarter_rmse = format!("{:.4}", h4.error.rel_rmse),
                half_fastest = format!("{:+.0}", 100.0 * (h1.fastest / h2.fastest - 1.0)),
                quarter_fastest = format!("{:+.0}", 100.0 * (h1.fastest / h4.fastest - 1.0))
            )
        );
    }
    for line in equal_error {
        let _ = writeln!(s, "- {line}");
    }
    s
}

/// The report of `m`.
pub fn markdown(m: &Measurements) -> String {
    let run = &m.run;
    let reports = &m.scenes;
    let of_kind =
        |k: Kind| -> Vec<&SceneReport> { reports.iter().filter(|r| r.setup.kind == k).collect() };
    let (point, spot, crossover) = (
        of_kind(Kind::Point),
        of_kind(Kind::Spot),
        of_kind(Kind::Crossover),
    );
    let with_vsm: Vec<&SceneReport> = reports
        .iter()
        .filter(|r| !r.setup.vsm_steps.is_empty())
        .collect();

    // Equal error, point lights.
    let mut eq_rows = Vec::new();
    let mut eq_lines = Vec::new();
    for r in &point {
        let (rows, lines) = equal_error_rows(r, Some((3.0, 8.0)), false, false);
        eq_rows.extend(rows);
        eq_lines.extend(lines.into_iter().map(|l| l.text));
    }

    let timed: Vec<&Measured> = reports
        .iter()
        .flat_map(|r| &r.results)
        .filter(|m| m.variant.method.is_some())
        .collect();
    let coverage: Vec<f64> = timed.iter().map(|m| m.coverage).collect();
    let spread: Vec<f64> = timed.iter().map(|m| m.spread).collect();
    let worst_spread = spread.iter().copied().fold(0.0, f64::max);
    let short_total: usize = timed.iter().map(|m| m.short_frames).sum();
    let frames_total: usize = timed.iter().map(|m| m.timed_frames).sum();
    let short_list: Vec<String> = reports
        .iter()
        .flat_map(|r| r.results.iter().map(move |m| (r.scene.name.as_str(), m)))
        .filter(|(_, m)| m.short_frames > 0)
        .map(|(scene, m)| {
            fill!(
                T,
                "notes.short.variant",
                scene = scene,
                label = m.variant.label(),
                steps = m.variant.steps().unwrap_or(0),
                scale = if m.variant.scale == Scale::Full {
                    String::new()
                } else {
                    fill!(T, "notes.short.scale", scale = m.variant.scale_label())
                },
                short = m.short_frames,
                frames = m.timed_frames
            )
        })
        .collect();
    let short = if short_total == 0 {
        T.text("notes.short.none")
    } else {
        fill!(
            T,
            "notes.short",
            short = short_total,
            frames = frames_total,
            list = short_list.join(", ")
        )
    };
    let coverage_range = (
        coverage.iter().copied().fold(f64::INFINITY, f64::min),
        coverage.iter().copied().fold(0.0, f64::max),
    );
    let references: Vec<String> = reports
        .iter()
        .filter(|r| !r.reference_cached)
        .map(|r| {
            fill!(
                T,
                "references.one",
                scene = r.scene.name,
                seconds = format!("{:.0}", r.reference_seconds)
            )
        })
        .collect();

    let mut md = fill!(
        T,
        "header",
        adapter = run.provenance.adapter,
        date = run.provenance.date,
        revision = run.provenance.revision,
        command = run.provenance.command,
        width = run.size.0,
        height = run.size.1,
        frames = run.frames,
        crossover_frames = run.crossover_frames,
        basis = basis_words(run.basis),
        shadow_map_size = run.shadow_map_size,
        f_prime_width = run.f_prime_size.0,
        f_prime_height = run.f_prime_size.1,
        shadow_bias = run.shadow_bias,
        shadow_filter = run.shadow_filter,
        color_format = run.color_format,
        upsample = run.upsample,
        vsm_bleed = VSM_BLEED,
        rel_tol = format!("{REFERENCE_REL_TOL:e}"),
        elapsed = format!("{:.0}", run.elapsed_s),
        references = if references.is_empty() {
            T.text("references.cached")
        } else {
            fill!(T, "references.rendered", list = references.join(", "))
        }
    );
    md += "\n\n";
    for r in &point {
        let _ = writeln!(
            md,
            "{}\n",
            fill!(
                T,
                "point.intro",
                name = r.scene.name,
                triangles = r.triangles,
                position = r.scene.light_position,
                intensity = r.scene.intensity,
                beta = r.scene.beta,
                scene_ms = ms(r.scene_render_ms),
                reference = reference_words(r)
            )
        );
        md += &main_table(r);
        let _ = writeln!(md, "\n{}\n", T.text("point.sweep"));
        md += &sweep_table(r);
        md += "\n";
    }
    if let Some(first) = point.first() {
        let _ = writeln!(
            md,
            "{}\n",
            fill!(
                T,
                "equal_error.intro",
                brute_steps = format!("{:?}", first.setup.sweep.0),
                hybrid_steps = format!("{:?}", first.setup.sweep.1)
            )
        );
        let _ = writeln!(md, "{}", T.text("table.equal_error"));
        for row in &eq_rows {
            let _ = writeln!(md, "{row}");
        }
        let _ = writeln!(md, "\n{}\n", T.text("discussion"));
        md += &discussion(&point, &eq_lines);
        md += "\n";
    }
    let sphere_report = point.iter().copied().find(|r| r.scene.name == "sphere");
    for r in &spot {
        md += &spot_section(r, sphere_report);
        md += "\n";
    }
    if !crossover.is_empty() {
        md += &crossover_section(&crossover, spot.first().copied());
        md += "\n";
    }
    if !with_vsm.is_empty() {
        md += &vsm_section(&with_vsm);
        md += "\n";
    }
    for r in reports {
        let unexpected = r.results.iter().filter(|m| !m.reuse_as_expected).count();
        if unexpected > 0 {
            let _ = writeln!(
                md,
                "{}\n",
                fill!(T, "warning.reuse", name = r.scene.name, count = unexpected)
            );
        }
    }
    let _ = writeln!(md, "{}\n", T.text("notes"));
    if run.provenance.cpu_adapter {
        let _ = writeln!(
            md,
            "{}",
            fill!(
                T,
                "notes.cpu",
                short = short,
                coverage_min = format!("{:.0}", 100.0 * coverage_range.0),
                coverage_max = format!("{:.0}", 100.0 * coverage_range.1),
                breakdown = T.text(if coverage_range.0 >= 0.8 {
                    "notes.breakdown.most"
                } else {
                    "notes.breakdown.lower_bounds"
                })
            )
        );
    } else {
        let _ = writeln!(md, "{}", T.text("notes.gpu"));
    }
    let _ = writeln!(
        md,
        "{}",
        fill!(
            T,
            "notes.common",
            spread_median = format!("{:.0}", 100.0 * median(&spread)),
            spread_worst = format!("{:.0}", 100.0 * worst_spread),
            color_target = T.text(if run.color_format == "Rgba32Float" {
                "notes.color.f32"
            } else {
                "notes.color.f16"
            })
        )
    );
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_template_parses_and_names_its_sections() {
        let names: Vec<&str> = T.sections().collect();
        for section in [
            "header",
            "table.main",
            "spot.intro",
            "vsm.seed",
            "notes.common",
        ] {
            assert!(names.contains(&section), "{section}");
        }
    }
}
