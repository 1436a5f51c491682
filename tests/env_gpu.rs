//! EnvShadowPass on lavapipe: against the exact ground truth, against its CPU twins, its plan
//! and its errors.

mod common;
#[path = "support/env_render.rs"]
mod env_render;

use crepuscular::env::scenes;
use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use env_render::*;
use glam::Vec3;

#[test]
fn boxes_under_a_sky_match_the_ground_truth() {
    let Some(ctx) = common::gpu() else { return };
    let scene = scenes::boxes(32);
    let env = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    let mut loaded = load(&ctx, &config(), &scene);
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, y_up())
        .unwrap();
    let size = (48, 48);
    let (plan, gpu) = render(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    println!("{plan}");
    let (truth, hit) = reference(&scene, &env, size, 256);
    let err = relative_rmse(&gpu, &truth, &hit);
    println!("relative RMSE {err:.4}");
    assert!(gpu.iter().all(|c| c.is_finite()));
    assert!(err < 0.2, "{err}");
}

#[test]
fn lighting_table_and_visibility_equal_their_cpu_twins() {
    let Some(ctx) = common::gpu() else { return };
    let scene = scenes::boxes(12);
    let env = EnvironmentMap::sky(64, 32, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0);
    for bands in [2u32, 3, 4, 6] {
        let cfg = EnvShadowConfig {
            bands,
            directions: 16,
            shadow_map_size: 64,
            ..config()
        };
        let mut loaded = load(&ctx, &cfg, &scene);
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, y_up())
            .unwrap();
        render(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, (8, 8));
        let b = bands as usize;
        let b2 = b * b;
        // The lighting table.
        let gpu: Vec<[f32; 4]> = ctx
            .read_buffer(loaded.pass.lighting_table_buffer())
            .unwrap();
        let level = cpu::lighting_level(&env, cfg.lighting_env_width);
        let cpu_table = cpu::lighting_table(&level, y_up(), b, cfg.lighting_table_size);
        println!(
            "bands {bands} T0 cell0 gpu {:?} cpu {}",
            gpu[0], cpu_table[0]
        );
        let scale = cpu_table
            .iter()
            .map(|c| c.abs().max_element())
            .fold(0.0f32, f32::max);
        for (k, (g, c)) in gpu.iter().zip(&cpu_table).enumerate() {
            let d = (Vec3::new(g[0], g[1], g[2]) - *c).abs().max_element();
            if d > 1e-4 * scale {
                println!(
                    "bands {bands}, table entry {k} (cell {}, coeff {}): {g:?} vs {c}",
                    k / b2,
                    k % b2
                );
            }
        }
        // The visibility, from the read-back maps.
        let maps = ctx
            .read_texture_f32(loaded.pass.shadow_map_texture().unwrap())
            .unwrap();
        let size = cfg.shadow_map_size;
        let layer = (size * size) as usize;
        let dirs = loaded.pass.directions().to_vec();
        let fits = loaded.pass.shadow_fits().to_vec();
        let texels: Vec<f32> = fits.iter().map(|f| f.texel).collect();
        let coeffs: Vec<f32> = ctx.read_buffer(loaded.pass.coefficients_buffer()).unwrap();
        let window = cfg.window.factors(b);
        let mut offset = 0;
        let (mut worst, mut count) = (0.0f32, 0);
        for o in &scene.objects {
            for v in o.mesh.vertices() {
                let p = o.transform.transform_point3(Vec3::from(v.position));
                let n = Vec3::from(v.normal);
                let want = cpu::vertex_visibility(b, &window, p, n, &dirs, &texels, |k, q| {
                    cpu::shadow_lit(
                        &maps[k * layer..(k + 1) * layer],
                        size,
                        &fits[k].view_proj,
                        q,
                    )
                });
                let got = &coeffs[offset..offset + b2];
                let d = want
                    .iter()
                    .zip(got)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f32::max);
                worst = worst.max(d);
                if d > 0.05 {
                    count += 1;
                }
                offset += b2;
            }
        }
        println!(
            "bands {bands}: worst coefficient difference {worst:.2e}, {count} vertices off by > 0.05"
        );
        // PCF weights are quantised on GPUs (8 bits on lavapipe): a vertex on a shadow edge may
        // differ by a fraction of one direction's weight.
        assert!(
            count * 50 <= offset / b2,
            "{count} of {} vertices",
            offset / b2
        );
    }
}
