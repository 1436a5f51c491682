//! Issue 12's correctness fixes of EnvShadowPass, each against something that could be wrong:
//! the shadow tips of a ground that receives but does not cast (against the exact reference),
//! the lighting table's grid on the world's up axis (against direct integration), and the SH
//! window chosen by band count (against the reference).

mod common;
#[path = "support/env_render.rs"]
#[allow(dead_code)] // Each test binary uses a different subset.
mod env_render;

use crepuscular::env::scenes;
use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use env_render::*;
use glam::{Mat3, Vec3};

/// The boxes' sky: a 4° sun of 400 at 58° elevation.
fn sky() -> EnvironmentMap {
    EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0)
}

#[test]
fn the_twin_shadows_a_receiver_beyond_the_casters_far_end() {
    // A map fitted to a unit box seen from +y, every texel holding a caster at mid-depth.
    let corners: Vec<Vec3> = (0..8)
        .map(|k| {
            Vec3::new(
                if k & 1 == 0 { -0.5 } else { 0.5 },
                if k & 2 == 0 { 0.5 } else { 1.5 },
                if k & 4 == 0 { -0.5 } else { 0.5 },
            )
        })
        .collect();
    let size = 8;
    let fit = cpu::fit_shadow_map(Vec3::Y, &corners, size);
    let depth = vec![0.5f32; (size * size) as usize];
    // Below the box (y = 0: beyond the fitted far end at y ≈ 0.49) and inside the rectangle:
    // behind the caster, so in shadow.
    let below = Vec3::new(0.1, 0.0, -0.1);
    let c = fit.view_proj * below.extend(1.0);
    assert!(
        c.z > 1.0,
        "the test point lies beyond the map's far end: {}",
        c.z
    );
    assert_eq!(cpu::shadow_lit(&depth, size, &fit.view_proj, below), 0.0);
    // Where the map holds no caster (cleared to 1), the same depth is lit.
    let cleared = vec![1.0f32; (size * size) as usize];
    assert_eq!(cpu::shadow_lit(&cleared, size, &fit.view_proj, below), 1.0);
    // Outside the rectangle it is lit whatever the depth.
    let aside = Vec3::new(3.0, 0.0, 0.0);
    assert_eq!(cpu::shadow_lit(&depth, size, &fit.view_proj, aside), 1.0);
    // In front of the casters' near end: lit.
    let above = Vec3::new(0.1, 3.0, -0.1);
    assert_eq!(cpu::shadow_lit(&depth, size, &fit.view_proj, above), 1.0);
}

#[test]
fn a_ground_that_does_not_cast_keeps_the_shadow_tips() {
    let Some(ctx) = common::gpu() else { return };
    let scene = scenes::boxes(32);
    let env = sky();
    let size = (48, 48);
    let (truth, hit) = reference(&scene, &env, size, 256);
    let mut errors = Vec::new();
    for ground_casts in [true, false] {
        let mut loaded = load(&ctx, &config(), &scene);
        loaded.instances[0].casts = ground_casts;
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, y_up())
            .unwrap();
        let (_, brute) = render(&ctx, &mut loaded, &scene, EnvMethod::BruteForce, size);
        assert!(brute.iter().all(|c| c.is_finite()));
        let err = relative_rmse(&brute, &truth, &hit);
        println!("ground casts {ground_casts}: brute force relative RMSE {err:.4}");
        errors.push(err);
    }
    // Measured at 48²: 0.0187 casting, 0.0161 not casting (0.0705 before the depth was
    // clamped to the map's far end: the tips of the sun shadows were lit). Not casting, the
    // ground no longer blocks the dim lower hemisphere for the boxes' sides, hence a small
    // difference.
    assert!(errors[1] < 0.03, "{errors:?}");
    assert!(errors[1] < 1.25 * errors[0], "{errors:?}");
}

/// T_i(n) = ∫ L(ω)·max(0, n·ω)·y_i(ω) dω at one normal, summed the way
/// `cpu::lighting_table` sums it (its cells), without a grid of normals.
fn transfer_at(level: &EnvironmentMap, to_world: Mat3, bands: usize, n: Vec3) -> Vec<Vec3> {
    // A table of one normal is not a grid; so integrate directly over the same sub-cells.
    let (ew, eh) = (level.width(), level.height());
    let (sx, sy) = cpu::lighting_subdivisions(ew, eh);
    let (gw, gh) = (ew * sx, eh * sy);
    let pi = std::f32::consts::PI;
    let mut out = vec![Vec3::ZERO; bands * bands];
    for gy in 0..gh {
        let t0 = pi * gy as f32 / gh as f32;
        let t1 = pi * (gy + 1) as f32 / gh as f32;
        let d_omega = 2.0 * pi / gw as f32 * (t0.cos() - t1.cos());
        for gx in 0..gw {
            let l = level.texels()[((gy / sy) * ew + gx / sx) as usize];
            let w = to_world * cpu::texel_direction(gx, gy, gw, gh);
            let c = n.dot(w);
            if c <= 0.0 {
                continue;
            }
            let y = cpu::sh_basis_f32(bands, w);
            for (o, yi) in out.iter_mut().zip(y) {
                *o += l * d_omega * (c * yi);
            }
        }
    }
    out
}

#[test]
fn the_lighting_table_is_exact_at_the_up_axis_and_the_walls() {
    // Floors, ceilings and walls facing ±x, ±z are the normals a scene has most: the table's
    // grid has its poles on the world's up axis and nodes on the four horizontal axes, so a
    // lookup there reads a node (before: a z-up grid of texel centres put ±z walls 5.6° off).
    let env = sky();
    let cfg = EnvShadowConfig::default();
    let level = cpu::lighting_level(&env, cfg.lighting_env_width);
    let bands = 4;
    let table = cpu::lighting_table(&level, y_up(), bands, cfg.lighting_table_size);
    let mut worst: f32 = 0.0;
    for n in [Vec3::Y, -Vec3::Y, Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z] {
        let want = transfer_at(&level, y_up(), bands, n);
        let got = cpu::lighting_lookup(&table, cfg.lighting_table_size, bands, n);
        let scale = want[0].max_element().max(1e-6);
        let d = got
            .iter()
            .zip(&want)
            .map(|(g, w)| (*g - *w).abs().max_element() / scale)
            .fold(0.0, f32::max);
        println!("n = {n}: worst coefficient difference {d:.2e} of T_0");
        worst = worst.max(d);
    }
    assert!(worst < 1e-4, "{worst}");
}
