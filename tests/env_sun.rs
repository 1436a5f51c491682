//! Issue 12's correctness fixes of EnvShadowPass, each against something that could be wrong:
//! the shadow tips of a ground that receives but does not cast (against the exact reference),
//! the lighting table's grid on the world's up axis (against direct integration), and the SH
//! window chosen by band count (against the reference).

use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{default_config, load_scene, render_frame, to_world};
use crepuscular_dev::flip::{Thresholds, flip_stats};
use crepuscular_dev::image_io::tone_map_srgb8;
use crepuscular_dev::metrics::relative_rmse;
use crepuscular_dev::reference::env_reference;
use crepuscular_dev::scenes::env as scenes;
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
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(32);
    let env = sky();
    let size = (48, 48);
    let (truth, hit) = env_reference(&scene, &env, size, 256);
    let mut errors = Vec::new();
    for ground_casts in [true, false] {
        let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
        loaded.instances[0].casts = ground_casts;
        loaded
            .pass
            .set_environment(&ctx.device, &ctx.queue, &env, to_world())
            .unwrap();
        let (_, brute) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::BruteForce, size);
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
    let table = cpu::lighting_table(&level, to_world(), bands, cfg.lighting_table_size);
    let mut worst: f32 = 0.0;
    for n in [Vec3::Y, -Vec3::Y, Vec3::X, -Vec3::X, Vec3::Z, -Vec3::Z] {
        let want = transfer_at(&level, to_world(), bands, n);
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

/// The window that minimises the worst relative RMSE over the three maps at each band count.
/// Measured at 64², 64 directions, boxes(32), 256 reference samples (relative RMSE):
///
/// | bands | map | none | Hanning | Lanczos |
/// |---|---|---|---|---|
/// | 2 | sky / studio / constant | 0.127 / 0.153 / 0.058 | 0.121 / 0.116 / 0.079 | 0.121 / 0.125 / 0.069 |
/// | 4 | sky / studio / constant | 0.098 / 0.405 / 0.055 | 0.104 / 0.165 / 0.058 | 0.101 / 0.211 / 0.057 |
/// | 6 | sky / studio / constant | 0.114 / 0.521 / 0.056 | 0.095 / 0.324 / 0.056 | 0.094 / 0.388 / 0.056 |
///
/// The measurement (no window best at 4 bands) holds under the sky, but no window at
/// 4 bands rings badly under the studio's soft boxes; Hanning has the smallest worst case at
/// every band count, so the default stays Hanning whatever the band count.
#[test]
fn the_default_window_has_the_smallest_worst_error_at_each_band_count() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(32);
    let size = (64, 64);
    let maps = [
        ("sky", sky()),
        ("studio", EnvironmentMap::studio(128, 64, 20.0)),
        ("constant", EnvironmentMap::constant(32, 16, Vec3::ONE)),
    ];
    let truths: Vec<_> = maps
        .iter()
        .map(|(_, env)| env_reference(&scene, env, size, 256))
        .collect();
    for bands in [2u32, 4, 6] {
        let windows = [ShWindow::None, ShWindow::Hanning, ShWindow::Lanczos];
        let worst: Vec<f64> = windows
            .iter()
            .map(|&window| {
                let cfg = EnvShadowConfig {
                    bands,
                    window,
                    ..default_config()
                };
                maps.iter()
                    .zip(&truths)
                    .map(|((name, env), (truth, hit))| {
                        let mut loaded = load_scene(&ctx, &cfg, &scene).expect("load");
                        loaded
                            .pass
                            .set_environment(&ctx.device, &ctx.queue, env, to_world())
                            .unwrap();
                        let (_, img) =
                            render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
                        let e = relative_rmse(&img, truth, hit);
                        println!("{bands} bands, {window:?}, {name}: {e:.4}");
                        e
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        let default = EnvShadowConfig::default().window;
        let chosen = worst[windows.iter().position(|w| *w == default).unwrap()];
        let best = worst.iter().copied().fold(f64::INFINITY, f64::min);
        println!("{bands} bands: worst errors {worst:?}, default {default:?}");
        assert!(
            chosen <= 1.02 * best,
            "{bands} bands: {worst:?}, {default:?}"
        );
    }
}

#[test]
fn the_sun_cluster_of_a_sky_holds_its_light_and_a_constant_map_has_none() {
    let dirs = cpu::draw_directions(&sky(), to_world(), 64).unwrap();
    let sun = cpu::find_sun(&dirs).expect("the sky has a sun");
    let sun_dir = (to_world() * Vec3::new(0.4, 0.3, 0.85)).normalize();
    println!(
        "{} of 64 directions in the sun, {} lights",
        sun.members.len(),
        sun.lights.len()
    );
    // Every direction that landed in the 4° sun, and none beyond the texels it touches (the
    // 128×64 map's texels are 2.8° wide).
    let in_sun: Vec<usize> = (0..dirs.len())
        .filter(|&k| dirs[k].dir.dot(sun_dir) >= 4.0f32.to_radians().cos())
        .collect();
    assert!(in_sun.len() >= 10, "{}", in_sun.len());
    assert!(in_sun.iter().all(|k| sun.members.contains(k)));
    assert!(
        sun.members
            .iter()
            .all(|&k| dirs[k].dir.dot(sun_dir) >= 8.0f32.to_radians().cos())
    );
    assert!(sun.mean.dot(sun_dir) > 3f32.to_radians().cos());
    assert_eq!(sun.lights.len(), cpu::sun::SUN_LIGHTS.min(in_sun.len()));
    // The representatives carry exactly the members' light.
    let members: Vec3 = sun
        .members
        .iter()
        .map(|&k| dirs[k].radiance / (64.0 * dirs[k].pdf))
        .sum();
    let lights: Vec3 = sun.lights.iter().map(|l| l.radiance).sum();
    assert!((members - lights).abs().max_element() < 1e-4 * members.max_element());
    let flat =
        cpu::draw_directions(&EnvironmentMap::constant(32, 16, Vec3::ONE), to_world(), 64).unwrap();
    assert_eq!(cpu::find_sun(&flat), None);
    assert_eq!(cpu::find_sun(&[]), None);
}

/// The ground's (grid of `s`×`s` quads, half size `h`, through the origin facing +y)
/// per-vertex values (`b2` floats each) interpolated at world point `p` as the rasteriser
/// does (the grid's triangles split each quad along its (0, 0)–(1, 1) diagonal).
fn ground_values(coeffs: &[f32], b2: usize, s: u32, h: f32, p: Vec3) -> Vec<f32> {
    let t = Vec3::Y.any_orthonormal_vector();
    let b = Vec3::Y.cross(t);
    let (gu, gv) = (
        (p.dot(t) / h + 1.0) * 0.5 * s as f32,
        (p.dot(b) / h + 1.0) * 0.5 * s as f32,
    );
    let (i, j) = (
        (gu.floor() as u32).min(s - 1),
        (gv.floor() as u32).min(s - 1),
    );
    let (fu, fv) = (gu - i as f32, gv - j as f32);
    let row = s + 1;
    let at = |k: u32, c: usize| coeffs[k as usize * b2 + c];
    let a = j * row + i;
    (0..b2)
        .map(|c| {
            let (v00, v10, v01, v11) = (at(a, c), at(a + 1, c), at(a + row, c), at(a + row + 1, c));
            if fu >= fv {
                v00 + fu * (v10 - v00) + fv * (v11 - v10)
            } else {
                v00 + fv * (v01 - v00) + fu * (v11 - v01)
            }
        })
        .collect()
}

#[test]
fn the_sun_term_equals_its_cpu_twin() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // The boxes cast onto the ground; only the ground is drawn.
    let subdivisions = 4;
    let scene = scenes::boxes(subdivisions);
    let cfg = EnvShadowConfig {
        shadow_map_size: 128,
        ..default_config()
    };
    let env = sky();
    let mut loaded = load_scene(&ctx, &cfg, &scene).expect("load");
    for inst in &mut loaded.instances[1..] {
        inst.receives = false;
    }
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    let size = (32, 32);
    let (plan, img) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::SunAndSky, size);
    println!("{plan}");
    let b = cfg.bands as usize;
    let b2 = b * b;
    let maps = ctx
        .read_texture_f32(loaded.pass.shadow_map_texture().unwrap())
        .unwrap();
    let side = cfg.shadow_map_size;
    let layer = (side * side) as usize;
    let dirs = loaded.pass.directions().to_vec();
    let fits = loaded.pass.shadow_fits().to_vec();
    let stored: Vec<[f32; 4]> = ctx.read_buffer(loaded.pass.irradiance_buffer()).unwrap();
    let sun = cpu::find_sun(&dirs).expect("a sun");
    let level = cpu::lighting_level(&env, cfg.lighting_env_width);
    let table = cpu::lighting_table(&level, to_world(), b, cfg.lighting_table_size);
    let albedo = Vec3::splat(0.5);
    let n = Vec3::Y;
    let lighting = cpu::lighting_lookup(&table, cfg.lighting_table_size, b, n);
    let lit = |k: usize, q: Vec3| {
        cpu::shadow_lit(
            &maps[k * layer..(k + 1) * layer],
            side,
            &fits[k].view_proj,
            q,
        )
    };
    let texels: Vec<f32> = fits.iter().map(|f| f.texel).collect();
    // What the visibility stage stores per ground vertex (the radiance-weighted irradiance of
    // the directions outside the sun, and 1), against its twin from the read-back maps.
    let ground = &scene.objects[0];
    let vertices = ground.mesh.vertices();
    assert_eq!(
        vertices.len(),
        ((subdivisions + 1) * (subdivisions + 1)) as usize
    );
    // A stored value's difference from its twin: relative in xyz, absolute in w.
    let difference = |got: [f32; 4], want: glam::Vec4| {
        let got = glam::Vec4::from(got);
        let scale = want.truncate().max_element().max(1e-3);
        ((got.truncate() - want.truncate()).abs().max_element() / scale).max((got.w - want.w).abs())
    };
    let unshadowed = lighting[0] * (2.0 * std::f32::consts::PI.sqrt());
    let mut twin_stored = Vec::new();
    let (mut worst_stored, mut blocked): (f32, usize) = (0.0, 0);
    for (k, v) in vertices.iter().enumerate() {
        let p = ground.transform.transform_point3(Vec3::from(v.position));
        let want = cpu::radiance_weighted_irradiance(
            &lighting,
            p,
            n,
            &dirs,
            &texels,
            |j| sun.members.contains(&j),
            lit,
        );
        worst_stored = worst_stored.max(difference(stored[k], want));
        if want.truncate().max_element() < 0.98 * unshadowed.max_element() {
            blocked += 1;
        }
        twin_stored.extend(want.to_array());
    }
    println!(
        "stored irradiance: worst difference {worst_stored:.2e}; {blocked} of {} vertices lose sky light",
        vertices.len()
    );
    assert!(worst_stored < 1e-4, "{worst_stored}");
    assert!(blocked > 0, "the boxes take sky light from some vertices");
    // The Lambert ground's SH coefficients are not projected under the default (nothing reads
    // them): V ≡ 1, P(1) windowed.
    let coeffs: Vec<f32> = ctx.read_buffer(loaded.pass.coefficients_buffer()).unwrap();
    let w0 = cfg.window.factors(b)[0] as f32;
    let p1 = 2.0 * std::f32::consts::PI.sqrt() * w0;
    for k in 0..vertices.len() {
        let v = &coeffs[k * b2..(k + 1) * b2];
        assert!(
            (v[0] - p1).abs() < 1e-6 && v[1..].iter().all(|c| *c == 0.0),
            "vertex {k}: {v:?}"
        );
    }
    let (mut diffs, mut shadowed) = (Vec::new(), 0);
    for j in 0..size.1 {
        for i in 0..size.0 {
            let (o, d, _) = scene.camera.ray(i, j, size.0, size.1);
            let t = -o.y / d.y;
            let p = o + t * d;
            if !(t > 0.0 && p.x.abs() < 2.9 && p.z.abs() < 2.9) {
                continue;
            }
            let e = ground_values(&twin_stored, 4, subdivisions, 3.0, p);
            let e_sh = Vec3::new(e[0], e[1], e[2]);
            let sun_e = cpu::sun_term(e[3], &sun, &dirs, n, |k| {
                lit(k, cpu::biased_point(p, n, dirs[k].dir, fits[k].texel))
            });
            if sun_e.max_element() < -0.2 * e_sh.max_element() {
                shadowed += 1;
            }
            let want = albedo / std::f32::consts::PI * (e_sh + sun_e).max(Vec3::ZERO);
            let got = img[(j * size.0 + i) as usize];
            diffs.push((got - want).abs().max_element() / want.max_element().max(1e-3));
        }
    }
    diffs.sort_by(f32::total_cmp);
    let p99 = diffs[diffs.len() * 99 / 100];
    let median = diffs[diffs.len() / 2];
    println!(
        "{} ground pixels, {shadowed} in the sun's shadow; relative difference median {median:.2e}, p99 {p99:.2e}, max {:.2e}",
        diffs.len(),
        diffs[diffs.len() - 1]
    );
    assert!(
        shadowed > 10,
        "the sun shadows part of the ground: {shadowed}"
    );
    assert!(median < 1e-4 && p99 < 1e-2, "{median} {p99}");

    // The paper's method stores Σ v_i·T_i(n) and V_SH at +y instead (it plans no sun): its twin
    // from the GPU's coefficients (the same maps: only the visibility stage runs again).
    let (plan, _) = render_frame(&ctx, &mut loaded, &scene, EnvMethod::ShVisibility, size);
    assert_eq!(plan.decision(EnvStage::Visibility), Decision::Run, "{plan}");
    let coeffs: Vec<f32> = ctx.read_buffer(loaded.pass.coefficients_buffer()).unwrap();
    let stored: Vec<[f32; 4]> = ctx.read_buffer(loaded.pass.irradiance_buffer()).unwrap();
    let mut worst: f32 = 0.0;
    for k in 0..vertices.len() {
        let want = cpu::stored_irradiance(&coeffs[k * b2..(k + 1) * b2], b, &lighting, Vec3::Y);
        worst = worst.max(difference(stored[k], want));
    }
    println!("the paper's stored irradiance: worst difference {worst:.2e}");
    assert!(worst < 1e-4, "{worst}");
}

#[test]
fn the_default_keeps_the_sun_shadow_of_the_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = scenes::boxes(32);
    let env = sky();
    let size = (48, 48);
    let (truth, hit) = env_reference(&scene, &env, size, 256);
    let mut loaded = load_scene(&ctx, &default_config(), &scene).expect("load");
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &env, to_world())
        .unwrap();
    assert_eq!(EnvMethod::default(), EnvMethod::SunAndSky);
    let mut images = Vec::new();
    for method in [
        EnvMethod::SunAndSky,
        EnvMethod::ShVisibility,
        EnvMethod::BruteForce,
    ] {
        let (plan, img) = render_frame(&ctx, &mut loaded, &scene, method, size);
        assert!(img.iter().all(|c| c.is_finite() && c.min_element() >= 0.0));
        let err = relative_rmse(&img, &truth, &hit);
        println!("{method:?}: relative RMSE {err:.4}");
        if method == EnvMethod::SunAndSky {
            println!("{plan}");
        }
        images.push((err, img));
    }
    // Floor pixels in a box's sun shadow (the ray to the sun's centre meets a box; more than
    // 0.15 from every box, so not a contact shadow) and in the open (the ray meets none,
    // more than 0.6 from every box).
    let sun_dir = (to_world() * Vec3::new(0.4, 0.3, 0.85)).normalize();
    let boxes: Vec<(Vec3, Vec3)> = scene
        .objects
        .iter()
        .filter_map(|o| match o.shape {
            scenes::Shape::Box {
                center,
                half_extents,
            } => Some((center - half_extents, center + half_extents)),
            _ => None,
        })
        .collect();
    let blocked = |p: Vec3| {
        boxes.iter().any(|(lo, hi)| {
            let inv = sun_dir.recip();
            let (t0, t1) = ((*lo - p) * inv, (*hi - p) * inv);
            let near = t0.min(t1).max_element().max(0.0);
            near <= t0.max(t1).min_element()
        })
    };
    let distance = |p: Vec3| {
        boxes
            .iter()
            .map(|(lo, hi)| (p.clamp(*lo, *hi) - p).length())
            .fold(f32::INFINITY, f32::min)
    };
    let (mut shadow, mut lit) = (Vec::new(), Vec::new());
    for (k, &hit_k) in hit.iter().enumerate() {
        let (o, d, _) = scene.camera.ray(
            (k % size.0 as usize) as u32,
            (k / size.0 as usize) as u32,
            size.0,
            size.1,
        );
        let p = o - o.y / d.y * d;
        if !(hit_k && d.y < 0.0 && p.x.abs() < 2.9 && p.z.abs() < 2.9) {
            continue;
        }
        if boxes.iter().any(|(lo, hi)| {
            // Behind a box from the camera: not floor in the image.
            let inv = d.recip();
            let (t0, t1) = ((*lo - o) * inv, (*hi - o) * inv);
            t0.min(t1).max_element() <= t0.max(t1).min_element()
        }) {
            continue;
        }
        if blocked(p) && distance(p) > 0.15 {
            shadow.push(k);
        } else if !blocked(p) && distance(p) > 0.6 {
            lit.push(k);
        }
    }
    println!(
        "{} sun-shadow and {} lit floor pixels",
        shadow.len(),
        lit.len()
    );
    assert!(shadow.len() > 20 && lit.len() > 100);
    let lum = |c: Vec3| 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
    let mean = |img: &[Vec3], set: &[usize]| {
        set.iter().map(|&k| lum(img[k])).sum::<f32>() / set.len() as f32
    };
    for (name, (_, img)) in ["sun", "sh", "brute"].iter().zip(&images) {
        println!(
            "{name}: sun-shadowed / lit floor {:.3} (reference {:.3})",
            mean(img, &shadow) / mean(img, &lit),
            mean(&truth, &shadow) / mean(&truth, &lit)
        );
    }
    let ratio = |img: &[Vec3]| mean(img, &shadow) / mean(img, &lit);
    // The sun shadow is there, as dark as in the reference (the SH image's is not).
    assert!(ratio(&truth) < 0.5);
    assert!(
        ratio(&images[0].1) < ratio(&truth) + 0.1,
        "{}",
        ratio(&images[0].1)
    );
    assert!(
        ratio(&images[1].1) > ratio(&truth) + 0.2,
        "the paper's method loses it"
    );
    // And the error is the brute force's, not the SH map's.
    let (sun, sh, brute) = (images[0].0, images[1].0, images[2].0);
    assert!(sun < 0.6 * sh, "{sun} vs SH {sh}");
    assert!(sun < 2.0 * brute, "{sun} vs brute force {brute}");
    // And by FLIP against the reference (tone-mapped as the image tests do, exposure 1).
    let srgb = |img: &[Vec3]| {
        let rgb: Vec<f32> = img.iter().flat_map(|c| c.to_array()).collect();
        tone_map_srgb8(&rgb, 1.0)
    };
    let truth8 = srgb(&truth);
    let flips: Vec<_> = images
        .iter()
        .map(|(_, img)| flip_stats(&truth8, &srgb(img), size))
        .collect();
    for (name, f) in ["sun", "sh", "brute"].iter().zip(&flips) {
        println!(
            "{name}: FLIP against the reference mean {:.4}, p99 {:.4}",
            f.mean, f.p99
        );
    }
    let (sun, sh, brute) = (flips[0], flips[1], flips[2]);
    assert!(
        sun.mean <= FLIP_AGAINST_REFERENCE.mean && sun.p99 <= FLIP_AGAINST_REFERENCE.p99,
        "{sun:?}"
    );
    assert!(
        sh.mean > FLIP_AGAINST_REFERENCE.mean && sh.p99 > FLIP_AGAINST_REFERENCE.p99,
        "the paper's method fails it: {sh:?}"
    );
    assert!(
        sun.mean <= 1.5 * brute.mean,
        "{sun:?} vs brute force {brute:?}"
    );
}

/// What the default may differ from the exact reference by in FLIP (boxes under the sky, 48²,
/// mean / p99), about twice what it measures on lavapipe (Mesa 22.3.6): SunAndSky 0.0153 /
/// 0.104, ShVisibility 0.066 / 0.406 (no sun shadows: fails both), brute force N = 64
/// 0.0242 / 0.136 (its own noise).
const FLIP_AGAINST_REFERENCE: Thresholds = Thresholds {
    mean: 0.03,
    p99: 0.2,
};
