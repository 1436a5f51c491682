//! The reduced stability sweep in CI: every stiff and extreme case of `crepuscular_dev::stability`
//! (the same definition `examples/stability.rs` runs at full size for
//! `docs/report/stability.md`), at 16–20 pixels a side: NaN = Inf = 0 in every image the pass
//! writes, and the error against the CPU ground truth within the case's bound.

use crepuscular::gpu::GpuContext;
use crepuscular_dev::stability::{self, CaseResult, env_cases, run_case, volumetric_cases};

fn run_all(cases: Vec<stability::Case>) {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let start = std::time::Instant::now();
    let results: Vec<CaseResult> = cases
        .iter()
        .map(|c| {
            let r = run_case(&ctx, c);
            println!(
                "{:?} {:36} NaN {} Inf {} of {} px | {} | {:.2} + {:.2} s",
                r.pass,
                r.name,
                r.nan_count,
                r.inf_count,
                r.pixels,
                r.summary(),
                r.gpu_seconds,
                r.reference_seconds
            );
            r
        })
        .collect();
    println!("{}: {:.1} s", ctx.describe(), start.elapsed().as_secs_f64());
    let failed: Vec<String> = results
        .iter()
        .filter(|r| !r.passed())
        .map(|r| {
            format!(
                "{}: NaN {} Inf {}, {}",
                r.name,
                r.nan_count,
                r.inf_count,
                r.summary()
            )
        })
        .collect();
    assert!(failed.is_empty(), "failed cases:\n{}", failed.join("\n"));
}

#[test]
fn volumetric_extreme_cases_are_finite_and_bounded() {
    run_all(volumetric_cases(false));
}

#[test]
fn env_extreme_cases_are_finite_and_bounded() {
    run_all(env_cases(false));
}

/// Found by this sweep: `env::cpu::lighting_table` used to sum the lighting level at its texel
/// centres, which for a map of a few texels misplaces the light badly (a 1×1 map gave an upward
/// normal 1.23 instead of π·L, 5× too dark; a 4×2 map 40% too bright). It now integrates
/// sub-cells of each texel (`env::cpu::lighting_subdivisions`). Under a constant map of
/// radiance L with no occlusion, E(n) = 2√π·T_0(n) must be π·L for every map size. CPU only.
#[test]
fn the_lighting_table_of_a_tiny_map_is_its_irradiance() {
    use crepuscular::env::cpu;
    use crepuscular::envmap::EnvironmentMap;
    use glam::{Mat3, Vec3};
    let y_up = Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2);
    let size = (32, 16);
    let mut report = Vec::new();
    for (w, h) in [(32u32, 16u32), (4, 2), (2, 1), (1, 1)] {
        let env = EnvironmentMap::constant(w, h, Vec3::splat(2.0));
        let level = cpu::lighting_level(&env, 64);
        let table = cpu::lighting_table(&level, y_up, 4, size);
        let t = cpu::lighting_lookup(&table, size, 4, Vec3::Y);
        let e = 2.0 * std::f32::consts::PI.sqrt() * t[0].x;
        let want = std::f32::consts::PI * 2.0;
        report.push(format!("{w}×{h}: E(up) = {e:.4}, want π·L = {want:.4}"));
        if (e - want).abs() > 0.02 * want {
            report.push("  ^ wrong".into());
        }
    }
    let text = report.join("\n");
    println!("{text}");
    assert!(!text.contains("wrong"), "{text}");
}
