//! Glossy lobes with one lobe-convolved visibility per pixel (issue 12): the default method
//! weighs every glossy sample by V̄ = Σ_l a_l(s)·Σ_m v_lm·y_lm(r), the SH visibility convolved
//! with the lobe, instead of evaluating V_SH at every sample (the paper's method, kept as
//! `EnvMethod::ShVisibility`). Checked against the convolution computed by quadrature, and on
//! glossy scenes against the exact reference.

use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::Material;
use crepuscular_dev::env::{default_config, load_scene, render_frame, to_world};
use crepuscular_dev::metrics::relative_rmse;
use crepuscular_dev::reference::env_reference;
use crepuscular_dev::scenes::env as scenes;
use glam::Vec3;
use std::f32::consts::PI;

/// The 4-band projection of the visibility of a cap of half-angle 50° about `c` being blocked,
/// by quadrature (a smooth-ish, realistic V_SH).
fn cap_visibility(c: Vec3) -> Vec<f32> {
    let (nt, np) = (200, 400);
    let mut v = vec![0.0f32; 16];
    for i in 0..nt {
        let t = PI * (i as f32 + 0.5) / nt as f32;
        for j in 0..np {
            let p = 2.0 * PI * (j as f32 + 0.5) / np as f32;
            let w = Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos());
            let vis = if w.dot(c) > 50f32.to_radians().cos() {
                0.0
            } else {
                1.0
            };
            let d_omega = t.sin() * (PI / nt as f32) * (2.0 * PI / np as f32);
            for (o, y) in v.iter_mut().zip(cpu::sh_basis_f32(4, w)) {
                *o += vis * y * d_omega;
            }
        }
    }
    v
}

#[test]
fn the_lobe_visibility_is_the_sh_visibility_averaged_over_the_lobe() {
    // The band factors: a_0 = 1, a_1 = (s+1)/(s+2), a_2 = s/(s+3), and a_l → 1 as s grows.
    let a = cpu::lobe_bands(6, 10.0);
    assert_eq!(a[0], 1.0);
    assert!((a[1] - 11.0 / 12.0).abs() < 1e-6 && (a[2] - 10.0 / 13.0).abs() < 1e-6);
    assert!(
        cpu::lobe_bands(6, 1e5)
            .iter()
            .all(|x| (x - 1.0).abs() < 1e-3)
    );
    let v = cap_visibility(Vec3::new(0.3, 0.2, 0.93).normalize());
    for (axis, s) in [
        (Vec3::new(0.0, 0.0, 1.0), 1.0f32),
        (Vec3::new(0.6, 0.0, 0.8), 8.0),
        (Vec3::new(-0.2, 0.5, 0.84), 40.0),
        (Vec3::new(0.9, 0.1, 0.42), 300.0),
    ] {
        let axis = axis.normalize();
        // ∫ (s+1)/(2π)·max(0, r·ω)^s·V_SH(ω) dω about the axis, by quadrature.
        let (nt, np) = (2000, 256);
        let (t, b) = {
            let t = axis.any_orthonormal_vector();
            (t, axis.cross(t))
        };
        let mut sum = 0.0f64;
        for i in 0..nt {
            let th = 0.5 * PI * (i as f32 + 0.5) / nt as f32;
            for j in 0..np {
                let ph = 2.0 * PI * (j as f32 + 0.5) / np as f32;
                let w = axis * th.cos() + (t * ph.cos() + b * ph.sin()) * th.sin();
                let lobe = (s + 1.0) / (2.0 * PI) * th.cos().powf(s);
                let v_sh: f32 = v
                    .iter()
                    .zip(cpu::sh_basis_f32(4, w))
                    .map(|(a, b)| a * b)
                    .sum();
                let d_omega = th.sin() * (0.5 * PI / nt as f32) * (2.0 * PI / np as f32);
                sum += f64::from(lobe * v_sh * d_omega);
            }
        }
        let want = (sum as f32).clamp(0.0, 1.0);
        let got = cpu::lobe_visibility(&v, axis, s);
        println!("s = {s}: lobe visibility {got:.5}, quadrature {want:.5}");
        assert!((got - want).abs() < 2e-3, "s = {s}: {got} vs {want}");
    }
}

#[test]
fn glossy_lobes_with_one_visibility_per_pixel_match_the_ground_truth() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let env = EnvironmentMap::studio(128, 64, 20.0);
    let size = (96, 96);
    let scenes = [
        ("robot", scenes::robot(8)),
        (
            "ggx sphere r=0.3",
            scenes::sphere_on_plane(Material::Ggx {
                albedo: Vec3::splat(0.1),
                f0: Vec3::splat(0.9),
                roughness: 0.3,
            }),
        ),
        (
            "phong sphere e=30",
            scenes::sphere_on_plane(Material::Phong {
                albedo: Vec3::splat(0.1),
                specular: Vec3::splat(0.8),
                exponent: 30.0,
            }),
        ),
    ];
    for (name, scene) in scenes {
        let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, to_world())
            .unwrap();
        let (_, paper) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
        let (_, lobe) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::SunAndSky, size);
        assert!(lobe.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
        let (truth, hit) = env_reference(&scene, &env, size, 128);
        let e_paper = relative_rmse(&paper, &truth, &hit);
        let e_lobe = relative_rmse(&lobe, &truth, &hit);
        let differ = paper.iter().zip(&lobe).filter(|(a, b)| a != b).count();
        if name == "robot" {
            // For docs/env_shadows.md: the three images side by side.
            let mut side = Vec::new();
            for j in 0..size.1 as usize {
                for img in [&truth, &paper, &lobe] {
                    let row = &img[j * size.0 as usize..(j + 1) * size.0 as usize];
                    side.extend(row.iter().flat_map(|c| c.to_array()));
                }
            }
            let path =
                std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("env_glossy_robot.png");
            crepuscular_dev::image_io::write_png_tonemapped(&path, 3 * size.0, size.1, &side, 1.0)
                .unwrap();
        }
        println!(
            "{name}: relative RMSE per-sample V_SH {e_paper:.4}, lobe-convolved {e_lobe:.4} ({differ} pixels differ)"
        );
        // The studio has no compact sun, so the two methods differ only in the glossy
        // visibility: the convolved one must be no worse than a few percent over the paper's.
        assert!(differ > 0, "{name}: the lobe visibility changed nothing");
        assert!(
            e_lobe <= 1.05 * e_paper + 0.005,
            "{name}: {e_lobe} vs {e_paper}"
        );
    }
}
