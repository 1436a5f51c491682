//! The report's sections on the textured spotlight (its scene, the crossover sweep as its
//! frustum widens) and on variance shadow maps (what they cost and what they save).

use super::equal_error::{METRICS, Reach, equal_error_rows, paired, reach, speedups};
use super::report::{T, main_table, reference_words, sweep_table};
use super::{
    BASELINE, Measured, REFERENCE_REL_TOL, SceneReport, TEXTURED_HYBRID, VSM_BLEED, Variant, ms,
};
use crate::fill;
use crate::metrics::median;
use crate::scenes::{SPOT_POSITION, SPOT_TARGET};
use crepuscular::volumetric::Scale;
use std::fmt::Write as _;

/// The section of the textured-spotlight scene; `sphere` is the point-light sphere scene's
/// report, when it was measured, for the comparison the seed makes.
pub(super) fn spot_section(r: &SceneReport, sphere: Option<&SceneReport>) -> String {
    let mut s = String::new();
    let desc = r.scene.spot.as_ref().expect("a spotlight scene");
    let c = r.coverage.expect("a spotlight scene has its coverage");
    let _ = writeln!(
        s,
        "{}\n",
        fill!(
            T,
            "spot.intro",
            name = r.scene.name,
            triangles = r.triangles,
            position = r.scene.light_position,
            target = SPOT_TARGET,
            fov = desc.fov_deg,
            intensity = r.scene.intensity,
            beta = r.scene.beta,
            texture_side = desc.texture_side,
            texture_file = desc.texture_file,
            lit = format!("{:.0}", 100.0 * c.lit),
            inside = format!("{:.0}", 100.0 * c.inside),
            scene_ms = ms(r.scene_render_ms),
            rel_tol = format!("{REFERENCE_REL_TOL:e}"),
            reference = reference_words(r)
        )
    );
    let _ = writeln!(
        s,
        "{}\n",
        fill!(
            T,
            "spot.renderers",
            plane_steps = format!("{:.0}", c.plane_steps)
        )
    );
    s += &main_table(r);
    let _ = writeln!(s, "\n{}\n", T.text("spot.sweep"));
    s += &sweep_table(r);
    let (mut rows, mut lines) = (Vec::new(), Vec::new());
    for (planes, at_hybrid) in [(false, false), (false, true), (true, false)] {
        let (more_rows, more_lines) = equal_error_rows(r, None, planes, at_hybrid);
        rows.extend(more_rows);
        lines.extend(more_lines);
    }
    let _ = writeln!(
        s,
        "\n{}\n\n{}",
        fill!(
            T,
            "spot.equal_error",
            brute_steps = format!("{:?}", r.setup.sweep.0),
            planes_steps = format!("{:?}", r.setup.planes_sweep),
            hybrid_steps = format!("{:?}", r.setup.sweep.1)
        ),
        T.text("table.equal_error")
    );
    for row in rows {
        let _ = writeln!(s, "{row}");
    }
    let b = r.get(BASELINE);
    let bp = r.get(Variant::brute_planes(150));
    let h = r.get(TEXTURED_HYBRID);
    let (every, steady) = speedups(b, h);
    let (every_p, steady_p) = speedups(bp, h);
    let _ = writeln!(s, "\n{}\n", T.text("spot.discussion"));
    let p = paired(b, h, false);
    let _ = writeln!(
        s,
        "{}",
        fill!(
            T,
            "spot.versus_brute",
            every = format!("{every:.2}"),
            fastest = format!("{:.2}", b.fastest / h.fastest),
            paired = format!("{:.2}", p.0),
            paired_min = format!("{:.2}", p.1),
            paired_max = format!("{:.2}", p.2),
            steady = format!("{steady:.2}"),
            hybrid_rmse = format!("{:.4}", h.error.rel_rmse),
            brute_rmse = format!("{:.4}", b.error.rel_rmse),
            hybrid_p99 = format!("{:.4}", h.error.p99_rel),
            brute_p99 = format!("{:.4}", b.error.p99_rel),
            every_planes = format!("{every_p:.2}"),
            steady_planes = format!("{steady_p:.2}"),
            planes_rmse = format!("{:.4}", bp.error.rel_rmse)
        )
    );
    let _ = writeln!(
        s,
        "{}",
        fill!(
            T,
            "spot.stages",
            brute = ms(b.rebuild.scattering),
            planes = ms(bp.rebuild.scattering),
            hybrid = ms(h.rebuild.scattering),
            volumes = ms(h.rebuild.volumes),
            volume_triangles = h.volume_triangles.unwrap_or(0)
        )
    );
    if let Some(p) = sphere {
        let (pe, ps) = speedups(p.get(BASELINE), p.get(Variant::hybrid(50, Scale::Full)));
        let verdict = if every < pe && steady < ps {
            "spot.versus_point.smaller"
        } else if every > pe && steady > ps {
            "spot.versus_point.larger"
        } else {
            "spot.versus_point.mixed"
        };
        let _ = writeln!(
            s,
            "{}",
            fill!(
                T,
                "spot.versus_point",
                point_every = format!("{pe:.2}"),
                point_steady = format!("{ps:.2}"),
                every = format!("{every:.2}"),
                steady = format!("{steady:.2}"),
                verdict = T.text(verdict)
            )
        );
    }
    // The rows say where a curve does not reach a target; the lines give the speed-ups.
    let unreached = lines.iter().filter(|l| !l.reached).count();
    if unreached > 0 {
        let best = |f: fn(&crate::metrics::ErrorStats) -> f64| {
            r.setup
                .sweep
                .1
                .iter()
                .map(|&n| f(&r.get(Variant::hybrid(n, Scale::Full)).error))
                .fold(f64::INFINITY, f64::min)
        };
        let _ = writeln!(
            s,
            "{}",
            fill!(
                T,
                "spot.unreached",
                unreached = unreached,
                rows = lines.len(),
                best_rmse = format!("{:.4}", best(METRICS[0].1)),
                best_p99 = format!("{:.4}", best(METRICS[1].1)),
                brute_rmse = format!("{:.4}", b.error.rel_rmse),
                brute_p99 = format!("{:.4}", b.error.p99_rel)
            )
        );
    }
    for line in lines.iter().filter(|l| l.reached) {
        let _ = writeln!(s, "- {}", line.text);
    }
    let _ = writeln!(s, "{}", T.text("spot.why"));
    s
}

/// One field of view of the crossover sweep, for the words under its table.
struct CrossoverPoint {
    fov: f32,
    coverage: f64,
    /// The hybrid's speed-up over brute force, every stage running: median over the rounds
    /// of the paired ratio, and its smallest and largest.
    paired: (f64, f64, f64),
    /// The same, steady.
    paired_steady: (f64, f64, f64),
}

impl CrossoverPoint {
    /// "35° (31% coverage, ×1.50)".
    fn describe(&self) -> String {
        fill!(
            T,
            "crossover.point",
            fov = self.fov,
            coverage = format!("{:.0}", 100.0 * self.coverage),
            paired = format!("{:.2}", self.paired.0)
        )
    }

    /// Whether every round agrees on which method is faster.
    fn resolved(&self) -> bool {
        self.paired.1 > 1.0 || self.paired.2 < 1.0
    }
}

/// The crossover section: brute force 150 against the textured hybrid 150 as the frustum
/// widens. `main` is the "spotlights" scene's report, when measured: the same configuration as
/// one of the sweep's fields of view, so the two say how much the run's timing drifts.
pub(super) fn crossover_section(reports: &[&SceneReport], main: Option<&SceneReport>) -> String {
    let mut s = String::new();
    let frames = reports.first().map_or(0, |r| r.setup.frames);
    let fovs: Vec<String> = reports
        .iter()
        .filter_map(|r| r.scene.spot.as_ref().map(|d| format!("{}°", d.fov_deg)))
        .collect();
    let _ = writeln!(
        s,
        "{}\n",
        fill!(
            T,
            "crossover.intro",
            fovs = fovs.join(", "),
            position = SPOT_POSITION,
            frames = frames
        )
    );
    let _ = writeln!(s, "{}", T.text("table.crossover"));
    let mut points = Vec::new();
    for r in reports {
        let (Some(c), Some(d)) = (r.coverage, r.scene.spot.as_ref()) else {
            continue;
        };
        let b = r.get(BASELINE);
        let bp = r.get(Variant::brute_planes(150));
        let h = r.get(TEXTURED_HYBRID);
        let (every, steady) = speedups(b, h);
        let (every_p, steady_p) = speedups(bp, h);
        let point = CrossoverPoint {
            fov: d.fov_deg,
            coverage: c.lit,
            paired: paired(b, h, false),
            paired_steady: paired(b, h, true),
        };
        let _ = writeln!(
            s,
            "| {}° | {:.1}% | {:.1}% | {:.0} | {} / {} | {} / {} | {} / {} | {} / {} | {} | ×{:.2} (×{:.2}–×{:.2}) | ×{:.2} (×{:.2}–×{:.2}) | ×{every:.2} / ×{steady:.2} | ×{every_p:.2} / ×{steady_p:.2} | {:.4} / {:.4} / {:.4} | {:.4} / {:.4} / {:.4} |",
            d.fov_deg,
            100.0 * c.lit,
            100.0 * c.inside,
            c.plane_steps,
            ms(b.pass_ms(false)),
            ms(b.pass_ms(true)),
            ms(bp.pass_ms(false)),
            ms(bp.pass_ms(true)),
            ms(h.pass_ms(false)),
            ms(h.pass_ms(true)),
            ms(h.rebuild.volumes),
            ms(h.rebuild.scattering),
            ms(b.rebuild.scattering),
            point.paired.0,
            point.paired.1,
            point.paired.2,
            point.paired_steady.0,
            point.paired_steady.1,
            point.paired_steady.2,
            b.error.rel_rmse,
            bp.error.rel_rmse,
            h.error.rel_rmse,
            b.error.p99_rel,
            bp.error.p99_rel,
            h.error.p99_rel,
        );
        points.push(point);
    }
    if points.is_empty() {
        return s;
    }
    let _ = writeln!(s);
    let list = |ps: &[&CrossoverPoint]| {
        ps.iter()
            .map(|p| p.describe())
            .collect::<Vec<_>>()
            .join(", ")
    };
    // Faster or slower in every round, or level within the machine's noise.
    let faster: Vec<&CrossoverPoint> = points
        .iter()
        .filter(|p| p.resolved() && p.paired.0 > 1.0)
        .collect();
    let slower: Vec<&CrossoverPoint> = points
        .iter()
        .filter(|p| p.resolved() && p.paired.0 < 1.0)
        .collect();
    let level: Vec<&CrossoverPoint> = points.iter().filter(|p| !p.resolved()).collect();
    let mut groups = Vec::new();
    for (section, of) in [
        ("crossover.faster", &faster),
        ("crossover.level", &level),
        ("crossover.slower", &slower),
    ] {
        if !of.is_empty() {
            groups.push(fill!(T, section, list = list(of)));
        }
    }
    let not_faster: Vec<f32> = level.iter().chain(&slower).map(|p| p.fov).collect();
    let fmin = faster.iter().map(|p| p.fov).fold(f32::MAX, f32::min);
    let fmax = faster.iter().map(|p| p.fov).fold(f32::MIN, f32::max);
    let nmin = not_faster.iter().copied().fold(f32::MAX, f32::min);
    let nmax = not_faster.iter().copied().fold(f32::MIN, f32::max);
    let crossing = if faster.is_empty() {
        T.text("crossover.never")
    } else if not_faster.is_empty() {
        T.text("crossover.always")
    } else if fmin > nmax {
        fill!(T, "crossover.from", from = fmin, below = nmax)
    } else if fmax < nmin {
        fill!(T, "crossover.until", until = fmax, above = nmin)
    } else {
        T.text("crossover.interleaved")
    };
    let verdict = fill!(
        T,
        "crossover.verdict",
        groups = groups.join("; "),
        crossing = crossing
    );
    let (narrow, wide) = (&points[0], points.last().expect("points"));
    let peak = points
        .iter()
        .max_by(|a, b| a.paired.0.total_cmp(&b.paired.0))
        .expect("points");
    let drift = main.and_then(|m| {
        let fov = m.scene.spot.as_ref()?.fov_deg;
        let twin = reports
            .iter()
            .find(|r| r.scene.spot.as_ref().is_some_and(|d| d.fov_deg == fov))?;
        let (mb, mh) = (m.get(BASELINE), m.get(TEXTURED_HYBRID));
        let (tb, th) = (twin.get(BASELINE), twin.get(TEXTURED_HYBRID));
        Some(fill!(
            T,
            "crossover.drift",
            fov = fov,
            main_brute = ms(mb.pass_ms(false)),
            main_hybrid = ms(mh.pass_ms(false)),
            main_paired = format!("{:.2}", paired(mb, mh, false).0),
            brute = ms(tb.pass_ms(false)),
            hybrid = ms(th.pass_ms(false)),
            paired = format!("{:.2}", paired(tb, th, false).0)
        ))
    });
    let trend = if wide.paired.0 < narrow.paired.0 * 0.9 {
        "crossover.falls"
    } else if wide.paired.0 > narrow.paired.0 * 1.1 {
        "crossover.rises"
    } else {
        "crossover.flat"
    };
    let _ = writeln!(
        s,
        "{}",
        fill!(
            T,
            "crossover.discussion",
            verdict = verdict,
            narrow = narrow.describe(),
            wide = wide.describe(),
            trend = T.text(trend),
            peak = peak.describe(),
            narrow_steady = format!("{:.2}", narrow.paired_steady.0),
            wide_steady = format!("{:.2}", wide.paired_steady.0),
            drift = drift.unwrap_or_default()
        )
    );
    s
}

/// The median of the round-by-round differences `a − b`.
fn paired_delta(a: &[f64], b: &[f64]) -> f64 {
    median(&a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<_>>())
}

/// The variance-shadow-map section: the moments pass's cost and the steps it saves.
pub(super) fn vsm_section(reports: &[&SceneReport]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "{}\n", fill!(T, "vsm.intro", vsm_bleed = VSM_BLEED));
    let _ = writeln!(s, "{}", T.text("table.vsm"));
    for r in reports {
        for &n in &r.setup.vsm_steps {
            let p = r.get(Variant::hybrid(n, Scale::Full));
            let v = r.get(Variant::hybrid_vsm(n));
            let _ = writeln!(
                s,
                "| {} | {n} | {} | {} | {:+.1} ({:+.1}) | {} | {} | {} | {:+.1} ({:+.1}) | {:.4} / {:.4} | {:.4} / {:.4} |",
                r.scene.name,
                ms(p.pass_ms(false)),
                ms(v.pass_ms(false)),
                v.pass_ms(false) - p.pass_ms(false),
                paired_delta(&v.per_round.0, &p.per_round.0),
                ms(v.rebuild.moments),
                ms(p.pass_ms(true)),
                ms(v.pass_ms(true)),
                v.pass_ms(true) - p.pass_ms(true),
                paired_delta(&v.per_round.1, &p.per_round.1),
                p.error.rel_rmse,
                v.error.rel_rmse,
                p.error.p99_rel,
                v.error.p99_rel
            );
        }
    }
    let _ = writeln!(s, "\n{}\n", T.text("vsm.saves"));
    let _ = writeln!(s, "{}", T.text("table.vsm_saves"));
    let mut verdicts: Vec<(String, [Vec<f64>; 3], Vec<String>)> = Vec::new();
    for r in reports {
        let mut ratios: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        let mut notes = Vec::new();
        for (metric_section, f) in METRICS {
            let metric = T.text(metric_section);
            let curve = |steady: bool| -> Vec<(u32, f64, f64)> {
                r.setup
                    .sweep
                    .1
                    .iter()
                    .map(|&n| {
                        let m = r.get(Variant::hybrid(n, Scale::Full));
                        (n, f(&m.error), m.pass_ms(steady))
                    })
                    .collect()
            };
            for &n in &r.setup.vsm_steps {
                let v = r.get(Variant::hybrid_vsm(n));
                let target = f(&v.error);
                let (every, steady) = (reach(&curve(false), target), reach(&curve(true), target));
                let v_every = v.pass_ms(false);
                let v_free = v_every - v.rebuild.moments;
                let v_steady = v.pass_ms(true);
                let (where_, pcf, ratio) = match (every, steady) {
                    (Reach::Interpolated { steps, ms: te }, Reach::Interpolated { ms: ts, .. }) => {
                        let r3 = [te / v_every, te / v_free, ts / v_steady];
                        for (k, x) in r3.iter().enumerate() {
                            ratios[k].push(*x);
                        }
                        (
                            fill!(T, "vsm.reach.steps", steps = format!("{steps:.0}")),
                            format!("{} / {}", ms(te), ms(ts)),
                            format!("×{:.2} / ×{:.2} / ×{:.2}", r3[0], r3[1], r3[2]),
                        )
                    }
                    (
                        Reach::AtFewest { steps, ms: te },
                        Reach::AtFewest { ms: ts, .. } | Reach::Interpolated { ms: ts, .. },
                    ) => {
                        let r3 = [te / v_every, te / v_free, ts / v_steady];
                        notes.push(fill!(
                            T,
                            "vsm.note.at_fewest",
                            n = n,
                            metric = metric,
                            steps = steps,
                            every = format!("{:.2}", r3[0]),
                            free = format!("{:.2}", r3[1]),
                            steady = format!("{:.2}", r3[2])
                        ));
                        (
                            fill!(T, "vsm.reach.at_fewest", steps = steps),
                            format!("≤ {} / ≤ {}", ms(te), ms(ts)),
                            format!("≤ ×{:.2} / ≤ ×{:.2} / ≤ ×{:.2}", r3[0], r3[1], r3[2]),
                        )
                    }
                    (Reach::NotReached { best_error, steps }, _)
                    | (_, Reach::NotReached { best_error, steps }) => {
                        let error = format!("{best_error:.4}");
                        notes.push(fill!(
                            T,
                            "vsm.note.not_reached",
                            n = n,
                            metric = metric,
                            error = error,
                            steps = steps
                        ));
                        (
                            fill!(T, "vsm.reach.not_reached", error = error, steps = steps),
                            "—".into(),
                            T.text("vsm.reach.vsm_only"),
                        )
                    }
                    _ => ("—".into(), "—".into(), "—".into()),
                };
                let _ = writeln!(
                    s,
                    "| {} | {n} | {metric} | {target:.4} | {where_} | {pcf} | {} / {} / {} | {ratio} |",
                    r.scene.name,
                    ms(v_every),
                    ms(v_free),
                    ms(v_steady)
                );
            }
        }
        verdicts.push((r.scene.name.clone(), ratios, notes));
    }
    let _ = writeln!(s);
    let word = |x: f64| {
        T.text(if x < 0.9 {
            "vsm.word.costs"
        } else if x > 1.1 {
            "vsm.word.saves"
        } else {
            "vsm.word.even"
        })
    };
    for r in reports {
        let pairs: Vec<(u32, &Measured, &Measured)> = r
            .setup
            .vsm_steps
            .iter()
            .map(|&n| {
                (
                    n,
                    r.get(Variant::hybrid(n, Scale::Full)),
                    r.get(Variant::hybrid_vsm(n)),
                )
            })
            .collect();
        let worse = pairs
            .iter()
            .filter(|(_, p, v)| v.error.rel_rmse > p.error.rel_rmse)
            .count();
        let moments: Vec<f64> = pairs.iter().map(|(_, _, v)| v.rebuild.moments).collect();
        let share: Vec<f64> = pairs
            .iter()
            .map(|(_, p, v)| v.rebuild.moments / p.pass_ms(false))
            .collect();
        let same = pairs.iter().all(|(_, p, v)| {
            (v.error.rel_rmse - p.error.rel_rmse).abs() <= 0.01 * p.error.rel_rmse
        });
        let list: Vec<String> = pairs
            .iter()
            .map(|(n, p, v)| {
                fill!(
                    T,
                    "vsm.scene.pair",
                    n = n,
                    vsm = format!("{:.4}", v.error.rel_rmse),
                    pcf = format!("{:.4}", p.error.rel_rmse)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "{}",
            fill!(
                T,
                "vsm.scene",
                name = r.scene.name,
                moments = ms(median(&moments)),
                share = format!("{:.0}", 100.0 * median(&share)),
                worse = worse,
                pairs = pairs.len(),
                list = list.join("; "),
                same = if same {
                    T.text("vsm.scene.same")
                } else {
                    String::new()
                }
            )
        );
    }
    for (name, ratios, notes) in &verdicts {
        let modes = ["vsm.mode.every", "vsm.mode.free", "vsm.mode.steady"];
        let parts: Vec<String> = ratios
            .iter()
            .zip(modes)
            .filter(|(v, _)| !v.is_empty())
            .map(|(v, mode)| {
                let m = median(v);
                fill!(
                    T,
                    "vsm.mode",
                    mode = T.text(mode),
                    median = format!("{m:.2}"),
                    min = format!("{:.2}", v.iter().copied().fold(f64::INFINITY, f64::min)),
                    max = format!("{:.2}", v.iter().copied().fold(0.0, f64::max)),
                    word = word(m)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "{}",
            fill!(
                T,
                "vsm.verdict",
                name = name,
                parts = if parts.is_empty() {
                    T.text("vsm.verdict.none")
                } else {
                    parts.join("; ")
                },
                notes = if notes.is_empty() {
                    String::new()
                } else {
                    fill!(T, "vsm.verdict.notes", notes = notes.join("; "))
                }
            )
        );
    }
    let _ = writeln!(s, "{}", T.text("vsm.seed"));
    s
}
