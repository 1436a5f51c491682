//! Speed-ups at equal error: where a step-count curve (error and time against steps) reaches a
//! target error, by log–log interpolation between the measured step counts, and the ratio of
//! the two curves' times there; and the plain ratios the report quotes beside them.

use super::report::T;
use super::{BASELINE, Measured, SceneReport, Variant, ms};
use crate::fill;
use crate::metrics::{ErrorStats, median};
use crepuscular::volumetric::Scale;

/// Where a step-count curve reaches an error.
#[derive(Clone, Copy, Debug)]
pub(super) enum Reach {
    /// Between two measured step counts: (log-log interpolated steps, time in ms).
    Interpolated { steps: f64, ms: f64 },
    /// Already at the fewest steps measured: the time there is an upper bound.
    AtFewest { steps: u32, ms: f64 },
    /// Never, within the step counts measured: the best error reached, and where.
    NotReached { best_error: f64, steps: u32 },
}

/// Interpolates log-time (and log-steps) against log-error between the first pair of
/// consecutive step counts whose errors bracket `target`. `points`: (steps, error, ms), sorted
/// by steps.
pub(super) fn reach(points: &[(u32, f64, f64)], target: f64) -> Reach {
    for (i, &(steps, err, t)) in points.iter().enumerate() {
        if err <= target {
            if i == 0 {
                return Reach::AtFewest { steps, ms: t };
            }
            let (s0, e0, t0) = points[i - 1];
            let f = if (err.ln() - e0.ln()).abs() > 0.0 {
                (target.ln() - e0.ln()) / (err.ln() - e0.ln())
            } else {
                1.0
            };
            let lerp = |a: f64, b: f64| (a.ln() + f * (b.ln() - a.ln())).exp();
            return Reach::Interpolated {
                steps: lerp(f64::from(s0), f64::from(steps)),
                ms: lerp(t0, t),
            };
        }
    }
    let best = points
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a curve has points");
    Reach::NotReached {
        best_error: best.1,
        steps: best.0,
    }
}

/// How exact an equal-error speed-up is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Bound {
    /// Both curves interpolated.
    Exact,
    /// The hybrid is already there at its fewest steps: the speed-up is at least this.
    AtLeast,
    /// Brute force is already there at its fewest steps: the speed-up is at most this.
    AtMost,
    /// Both are already there: neither bound holds.
    Unknown,
}

impl Bound {
    /// "", "≥ ", "≤ " or "~ " before a ratio.
    fn symbol(self) -> &'static str {
        match self {
            Bound::Exact => "",
            Bound::AtLeast => "≥ ",
            Bound::AtMost => "≤ ",
            Bound::Unknown => "~ ",
        }
    }

    /// The same in words ("at least ", …; empty when exact).
    fn words(self) -> String {
        let section = match self {
            Bound::Exact => return String::new(),
            Bound::AtLeast => "bound.at_least",
            Bound::AtMost => "bound.at_most",
            Bound::Unknown => "bound.unknown",
        };
        format!("{} ", T.text(section))
    }
}

/// An error measure of the report: its name's section and how to read it.
pub(super) type Metric = (&'static str, fn(&ErrorStats) -> f64);

/// Relative RMSE, then the 99th percentile of the relative error.
pub(super) const METRICS: [Metric; 2] = [
    ("metric.rel_rmse", |e: &ErrorStats| e.rel_rmse),
    ("metric.p99", |e: &ErrorStats| e.p99_rel),
];

/// Where `x` falls against the seed's range `lo..=hi`, in words.
pub(super) fn against(x: f64, lo: f64, hi: f64) -> String {
    T.text(if x < lo {
        "against.below"
    } else if x > hi {
        "against.above"
    } else {
        "against.within"
    })
}

/// A [`Reach`] in a table cell.
fn describe(r: Reach) -> String {
    match r {
        Reach::Interpolated { steps, ms: t } => fill!(
            T,
            "equal_error.interpolated",
            steps = format!("{steps:.0}"),
            ms = ms(t)
        ),
        Reach::AtFewest { steps, ms: t } => {
            fill!(T, "equal_error.at_fewest", steps = steps, ms = ms(t))
        }
        Reach::NotReached { best_error, steps } => fill!(
            T,
            "equal_error.not_reached",
            error = format!("{best_error:.4}"),
            steps = steps
        ),
    }
}

/// One line of the equal-error table, and the speed-up (or why there is none).
///
/// The brute-force curve is the sweep's equal steps, or with `planes` its sampling-plane
/// counterpart (textured spotlights); the target is that curve's error at 150 steps, or with
/// `at_hybrid` the error of the seed's hybrid configuration (for when the hybrid cannot reach
/// brute force's).
fn equal_error_row(
    report: &SceneReport,
    metric: Metric,
    steady: bool,
    planes: bool,
    at_hybrid: bool,
) -> (String, Option<(f64, Bound)>) {
    let (metric_section, error_of) = metric;
    let sweep = &report.setup.sweep;
    let (brute_of, brute_steps, baseline): (fn(u32) -> Variant, &[u32], Variant) = if planes {
        (
            Variant::brute_planes,
            &report.setup.planes_sweep,
            Variant::brute_planes(150),
        )
    } else {
        (Variant::brute, &sweep.0, BASELINE)
    };
    let time_of = |m: &Measured| m.pass_ms(steady);
    let curve = |variants: Vec<Variant>| -> Vec<(u32, f64, f64)> {
        variants
            .into_iter()
            .map(|v| {
                let m = report.get(v);
                (v.steps().unwrap_or(0), error_of(&m.error), time_of(m))
            })
            .collect()
    };
    let brute = curve(brute_steps.iter().map(|&s| brute_of(s)).collect());
    let hybrid = curve(
        sweep
            .1
            .iter()
            .map(|&s| Variant::hybrid(s, Scale::Full))
            .collect(),
    );
    let target_variant = if at_hybrid {
        report.setup.seed_hybrid
    } else {
        baseline
    };
    let target = error_of(&report.get(target_variant).error);
    let (rb, rh) = (reach(&brute, target), reach(&hybrid, target));
    let time = |r: Reach| match r {
        Reach::Interpolated { ms, .. } | Reach::AtFewest { ms, .. } => Some(ms),
        Reach::NotReached { .. } => None,
    };
    let speedup = match (time(rb), time(rh)) {
        (Some(b), Some(h)) if h > 0.0 => Some(b / h),
        _ => None,
    };
    // A curve already at the target with its fewest steps gives an upper bound on its time:
    // a lower bound on the speed-up for the hybrid, an upper bound for brute force.
    let bound = match (rb, rh) {
        (Reach::AtFewest { .. }, Reach::AtFewest { .. }) => Bound::Unknown,
        (_, Reach::AtFewest { .. }) => Bound::AtLeast,
        (Reach::AtFewest { .. }, _) => Bound::AtMost,
        _ => Bound::Exact,
    };
    let speedup_text = match (speedup, rh) {
        (Some(s), _) => format!("{}×{s:.2}", bound.symbol()),
        (None, Reach::NotReached { .. }) => T.text("equal_error.hybrid_does_not_reach"),
        (None, _) => T.text("equal_error.brute_does_not_reach"),
    };
    let row = format!(
        "| {}{} | {} | {} | {target:.4}{} | {} | {} | {speedup_text} |",
        report.scene.name,
        if planes {
            T.text("equal_error.row.planes")
        } else {
            String::new()
        },
        T.text(metric_section),
        T.text(if steady {
            "timing.steady"
        } else {
            "timing.every"
        }),
        if at_hybrid {
            fill!(
                T,
                "equal_error.row.target",
                label = target_variant.label(),
                steps = target_variant.steps().unwrap_or(0)
            )
        } else {
            String::new()
        },
        describe(rb),
        describe(rh),
    );
    (row, speedup.map(|x| (x, bound)))
}

/// A sentence about one equal-error row: the speed-up, or why there is none.
pub(super) struct Line {
    /// The sentence.
    pub text: String,
    /// Whether both curves reach the target (a speed-up is given).
    pub reached: bool,
}

/// The equal-error table rows of one scene (rel RMSE and p99, every stage and steady) and a
/// sentence for each; `seed` is the seed's speed-up range for this light, if it gives one.
pub(super) fn equal_error_rows(
    r: &SceneReport,
    seed: Option<(f64, f64)>,
    planes: bool,
    at_hybrid: bool,
) -> (Vec<String>, Vec<Line>) {
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    for metric in METRICS {
        for steady in [false, true] {
            let (row, speedup) = equal_error_row(r, metric, steady, planes, at_hybrid);
            rows.push(row);
            let mode = T.text(if steady { "mode.steady" } else { "mode.every" });
            let (baseline, brute) = if planes {
                (Variant::brute_planes(150), T.text("brute.planes"))
            } else {
                (BASELINE, T.text("brute"))
            };
            let (target_variant, whose) = if at_hybrid {
                let h = r.setup.seed_hybrid;
                (
                    h,
                    fill!(
                        T,
                        "equal_error.whose.hybrid",
                        steps = h.steps().unwrap_or(0)
                    ),
                )
            } else {
                (baseline, fill!(T, "equal_error.whose.brute", brute = brute))
            };
            let target = format!("{:.4}", (metric.1)(&r.get(target_variant).error));
            let metric_name = T.text(metric.0);
            lines.push(match speedup {
                Some((x, bound)) => Line {
                    text: fill!(
                        T,
                        "equal_error.speedup",
                        scene = r.scene.name,
                        whose = whose,
                        metric = metric_name,
                        target = target,
                        mode = mode,
                        bound = bound.words(),
                        speedup = format!("{x:.2}"),
                        brute = brute,
                        seed = seed.map_or(String::new(), |(lo, hi)| fill!(
                            T,
                            "equal_error.seed",
                            against = against(x, lo, hi)
                        ))
                    ),
                    reached: true,
                },
                None => Line {
                    text: fill!(
                        T,
                        "equal_error.no_speedup",
                        scene = r.scene.name,
                        whose = whose,
                        metric = metric_name,
                        target = target,
                        mode = mode
                    ),
                    reached: false,
                },
            });
        }
    }
    (rows, lines)
}

/// Brute force over hybrid, every stage running and steady (ratios of the medians).
pub(super) fn speedups(b: &Measured, h: &Measured) -> (f64, f64) {
    (
        b.pass_ms(false) / h.pass_ms(false),
        b.pass_ms(true) / h.pass_ms(true),
    )
}

/// Brute force's time over the hybrid's frame by frame, pairing the frames of the same round
/// (which ran moments apart, so a slow spell of the machine hits both): (median, smallest,
/// largest) over the rounds, every stage running or steady.
pub(super) fn paired(b: &Measured, h: &Measured, steady: bool) -> (f64, f64, f64) {
    let (bt, ht) = if steady {
        (&b.per_round.1, &h.per_round.1)
    } else {
        (&b.per_round.0, &h.per_round.0)
    };
    let ratios: Vec<f64> = bt.iter().zip(ht).map(|(b, h)| b / h).collect();
    (
        median(&ratios),
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max),
    )
}
