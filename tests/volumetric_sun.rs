//! A directional light (the sun) in `VolumetricShadowPass`: its stages against their CPU twins
//! (the orthographic shadow map, the brute-force march with the closed-form airlight), its
//! plan and errors, the exact reference (`reference::render_sun_inscatter`), and a sun and a
//! point light in one pass against the sum of each alone.

use crepuscular::gpu::GpuContext;
use crepuscular::reference::{ReferenceOptions, SunScene, render_sun_inscatter};
use crepuscular::scene::{Camera, DirectionalLight, Medium, Mesh, PointLight};
use crepuscular::volumetric::cpu::{self, MarchInputs};
use crepuscular::volumetric::{
    Decision, Light, Method, Occluder, Scale, ScatteringKind, ShadowFilter, Stage, Upsample,
    VolumetricFrame, VolumetricShadowConfig, VolumetricShadowPass,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::image_io::write_png_tonemapped;
use crepuscular_dev::metrics::error_stats;
use crepuscular_dev::render::render_depth;
use crepuscular_dev::scenes::{ground, issue_camera};
use crepuscular_dev::targets::read_texels;
use glam::{Mat4, Vec3};

const SIZE: (u32, u32) = (96, 64);
const BETA: f32 = 0.1;

/// A low sun (about 23° above the horizon), from behind the sphere's left.
fn sun() -> DirectionalLight {
    DirectionalLight {
        direction: Vec3::new(1.0, -0.45, 0.35),
        irradiance: Vec3::new(40.0, 36.0, 30.0),
    }
}

struct Fixture {
    camera: Camera,
    /// The sphere: the only occluder (the ground under the sun shadows no air above it, and
    /// would widen the orthographic map 200-fold).
    occluders: Vec<Occluder>,
    sphere: Vec<[Vec3; 3]>,
    /// The sphere and the ground: what ends the view rays.
    all: Vec<[Vec3; 3]>,
    depth: wgpu::Texture,
}

fn fixture(ctx: &GpuContext, config: &VolumetricShadowConfig) -> (VolumetricShadowPass, Fixture) {
    let camera = issue_camera();
    let sphere_mesh = Mesh::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 48, 24);
    let mut pass = VolumetricShadowPass::new(&ctx.device, config).expect("pass");
    let occluders = vec![Occluder {
        mesh: pass.insert_mesh(&ctx.device, &sphere_mesh),
        transform: Mat4::IDENTITY,
    }];
    let sphere = sphere_mesh.world_triangles(&Mat4::IDENTITY);
    let mut all = sphere.clone();
    all.extend(ground().mesh.world_triangles(&Mat4::IDENTITY));
    let depth = render_depth(ctx, &camera, &all, SIZE);
    (
        pass,
        Fixture {
            camera,
            occluders,
            sphere,
            all,
            depth,
        },
    )
}

fn frame<'a>(f: &'a Fixture, lights: &'a [Light<'a>], method: Method) -> VolumetricFrame<'a> {
    VolumetricFrame {
        camera: f.camera.into(),
        lights: lights.into(),
        medium: Medium { beta: BETA },
        occluders: &f.occluders,
        method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    }
}

fn rgba(v: &[f32]) -> Vec<[f32; 4]> {
    v.chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect()
}

fn rgb(v: &[f32]) -> Vec<f32> {
    v.chunks_exact(4).flat_map(|c| [c[0], c[1], c[2]]).collect()
}

/// Fraction of entries with |a − b| ≤ rel·max(|b|, floor).
fn agreement(a: &[f32], b: &[f32], rel: f32, floor: f32) -> f64 {
    assert_eq!(a.len(), b.len());
    let ok = a
        .iter()
        .zip(b)
        .filter(|(x, y)| (*x - *y).abs() <= rel * y.abs().max(floor))
        .count();
    ok as f64 / a.len() as f64
}

/// Writes `rgb` as a PNG in the test's output directory, its contrast stretched from `range`
/// (the same for images to compare) to [0, 1], so that the shafts show.
fn out_png(name: &str, rgb: &[f32], range: (f32, f32)) {
    let path = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let stretched: Vec<f32> = rgb
        .iter()
        .map(|v| ((v - range.0) / (range.1 - range.0)).clamp(0.0, 1.0))
        .collect();
    write_png_tonemapped(&path, SIZE.0, SIZE.1, &stretched, 4.0).expect("png");
    println!("wrote {}", path.display());
}

#[test]
fn sun_stages_match_their_cpu_twins() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    for filter in [
        ShadowFilter::Pcf,
        ShadowFilter::Vsm {
            bleed_reduction: 0.2,
        },
    ] {
        let config = VolumetricShadowConfig {
            shadow_map_size: 128,
            shadow_filter: filter,
            ..Default::default()
        };
        let (mut pass, f) = fixture(&ctx, &config);
        let lights = [Light::Directional(sun())];
        let fr = frame(&f, &lights, Method::BruteForce { steps: 64 });
        let (plan, _) = pass_frame(&ctx, &mut pass, &fr, &f.depth, [0.0; 4]);
        assert_eq!(plan.scattering, ScatteringKind::BruteForce { steps: 64 });
        assert!(plan.runs(Stage::ShadowMap) && plan.runs(Stage::Scattering));
        assert!(!plan.runs(Stage::ShadowVolumes) && !plan.runs(Stage::LightVolume));
        assert_eq!(plan.decision(Stage::FPrimeTable), Decision::Skip);
        assert!(plan.reason(Stage::FPrimeTable).contains("closed form"));
        let u = pass.uniforms();
        assert_eq!(u.light_kind, 3);
        let faces = pass.shadow_faces().unwrap();

        // The orthographic map: rasterised against ray-cast texel centres (face 0).
        let sm = read_texels(&ctx, pass.shadow_map_texture().unwrap());
        let (mut ok, mut n, mut covered) = (0, 0, 0);
        for y in (0..128).step_by(3) {
            for x in (0..128).step_by(3) {
                let want = cpu::sun_shadow_map_texel(&faces, &u, x, y, 128, &f.sphere);
                let got = sm[(y * 128 + x) as usize];
                n += 1;
                covered += usize::from(want < 1e30);
                if (got - want).abs() <= 1e-3 * u.vsm_range {
                    ok += 1;
                } else if n - ok < 5 {
                    println!("sun texel ({x}, {y}): GPU {got} vs ray-cast {want}");
                }
            }
        }
        assert!(
            ok as f64 / n as f64 > 0.99,
            "sun shadow map agreement {ok}/{n}"
        );
        // The sphere's disc fills its fitted square map (π/4 of it), and not its edges.
        assert!(
            covered * 10 > 7 * n && covered * 10 < 8 * n,
            "{covered}/{n} covered"
        );

        // The march: the twin given exactly the GPU's inputs (the F′ table is bound, never read).
        let fp = pass.f_prime_texture().unwrap();
        let fp_texels = read_texels(&ctx, fp);
        let scene_depth = read_texels(&ctx, &f.depth);
        let moments = matches!(filter, ShadowFilter::Vsm { .. }).then(|| {
            read_texels(&ctx, pass.moments_texture().unwrap())
                .chunks_exact(2)
                .map(|c| [c[0], c[1]])
                .collect::<Vec<_>>()
        });
        let inputs = MarchInputs {
            uniforms: &u,
            scene_depth: &scene_depth,
            f_prime: (&fp_texels, (fp.width(), fp.height())),
            shadow: Some((&faces, &sm)),
            volumes: None,
            moments: moments.as_deref(),
            light_texture: None,
        };
        let want = cpu::march(&inputs, plan.scattering);
        let got = rgba(&read_texels(&ctx, pass.scattering_texture().unwrap()));
        let flat = |v: &[[f32; 4]]| v.iter().flatten().copied().collect::<Vec<f32>>();
        let peak = want.iter().map(|p| p[0]).fold(0.0f32, f32::max);
        let a = agreement(&flat(&got), &flat(&want), 2e-3, 1e-3 * peak);
        assert!(a > 0.99, "sun march ({filter:?}) agreement {a}");
        // The shadow shows: the darkest sky-ray texel is well below the brightest.
        let lowest = want.iter().map(|p| p[0]).fold(f32::INFINITY, f32::min);
        assert!(peak > 0.0 && lowest < 0.9 * peak, "{lowest} vs {peak}");
        println!(
            "{}: sun ({filter:?}) agrees with its twins: map {ok}/{n}, march {a}",
            ctx.describe()
        );
    }
}

#[test]
fn sun_plans_and_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 64,
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    let lights = [Light::Directional(sun())];
    // The hybrid and Auto map onto brute force, and say why.
    for (method, why) in [
        (Method::Hybrid { steps: 20 }, "built for a light at a point"),
        (Method::Auto { steps: 20 }, "Auto chose brute force"),
    ] {
        let plan = pass
            .prepare(&ctx.device, &ctx.queue, &frame(&f, &lights, method))
            .expect("prepare");
        assert_eq!(plan.scattering, ScatteringKind::BruteForce { steps: 20 });
        assert!(
            plan.reason(Stage::Scattering).contains(why),
            "{method:?}: {}",
            plan.reason(Stage::Scattering)
        );
        pass.invalidate();
    }
    // No occluders: fully analytic, no shadow map, no F′ table, no march step.
    let mut fr = frame(&f, &lights, Method::BruteForce { steps: 20 });
    fr.occluders = &[];
    let (plan, color) = pass_frame(&ctx, &mut pass, &fr, &f.depth, [0.0; 4]);
    assert_eq!(plan.scattering, ScatteringKind::Analytic);
    assert!(!plan.runs(Stage::ShadowMap) && !plan.runs(Stage::FPrimeTable));
    // … and each pixel is the closed form E/(4π)·(1 − e^(−β·t)) of its ray.
    let got = read_texels(&ctx, &color);
    let u = pass.uniforms();
    let depth = read_texels(&ctx, &f.depth);
    let (mut worst, mut sum) = (0.0f32, 0.0f64);
    for j in 0..SIZE.1 {
        for i in 0..SIZE.0 {
            let (_, dir, _) = f.camera.ray(i, j, SIZE.0, SIZE.1);
            let (_, _, fwd) = f.camera.basis();
            let d = depth[(j * SIZE.0 + i) as usize];
            // Standard depth of a perspective camera: view depth from the depth value.
            let (n, far) = (f.camera.near, f.camera.far);
            let z = n * far / (far - d * (far - n));
            let t = z / dir.normalize().dot(fwd);
            let want =
                sun().irradiance.x / (4.0 * std::f32::consts::PI) * (1.0 - (-BETA * t).exp());
            let k = ((j * SIZE.0 + i) * 4) as usize;
            worst = worst.max((got[k] - want).abs() / want);
            sum += f64::from(got[k]);
        }
    }
    assert!(worst < 2e-3, "analytic sun: worst relative error {worst}");
    assert!(sum > 0.0 && u.light_kind == 3);
    // Errors, not panics.
    let mut bad = |light: DirectionalLight, method: Method| {
        let lights = [Light::Directional(light)];
        pass.prepare(&ctx.device, &ctx.queue, &frame(&f, &lights, method))
            .is_err()
    };
    let zero = DirectionalLight {
        direction: Vec3::ZERO,
        ..sun()
    };
    let nan = DirectionalLight {
        direction: Vec3::new(f32::NAN, -1.0, 0.0),
        ..sun()
    };
    let negative = DirectionalLight {
        irradiance: Vec3::new(-1.0, 0.0, 0.0),
        ..sun()
    };
    assert!(bad(zero, Method::BruteForce { steps: 8 }));
    assert!(bad(nan, Method::BruteForce { steps: 8 }));
    assert!(bad(negative, Method::BruteForce { steps: 8 }));
    assert!(bad(sun(), Method::LightVolume));
    assert!(!bad(sun(), Method::BruteForce { steps: 8 }));
}

#[test]
fn sun_shafts_match_the_exact_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // PCF (the default), and the variance shadow map, whose moments clamp the stored depths to
    // the map's range: air beyond its far plane must still be lit where nothing is in the way.
    // (Without that clamp the VSM's shafts measured 0.024 here; both measure about 0.001.)
    for (filter, bound) in [
        (ShadowFilter::Pcf, 0.02),
        (
            ShadowFilter::Vsm {
                bleed_reduction: 0.2,
            },
            0.01,
        ),
    ] {
        compare_with_reference(&ctx, filter, bound);
    }
}

/// Brute force 200 steps at 512² with `filter` against the exact reference: relative RMSE
/// within `bound` over the image and on the pixels whose rays cross the shadow.
fn compare_with_reference(ctx: &GpuContext, filter: ShadowFilter, bound: f64) {
    let config = VolumetricShadowConfig {
        shadow_map_size: 512,
        shadow_filter: filter,
        ..Default::default()
    };
    let (mut pass, f) = fixture(ctx, &config);
    let lights = [Light::Directional(sun())];
    // A denser fog than the twins' tests: the shafts near the sphere weigh more.
    let beta = 0.2;
    let mut fr = frame(&f, &lights, Method::BruteForce { steps: 200 });
    fr.medium = Medium { beta };
    let (_, color) = pass_frame(ctx, &mut pass, &fr, &f.depth, [0.0; 4]);
    let got = rgb(&read_texels(ctx, &color));
    let scene = SunScene {
        camera: f.camera,
        light: sun(),
        medium: Medium { beta },
        triangles: f.all.clone(),
    };
    let reference = render_sun_inscatter(&scene, SIZE.0, SIZE.1, &ReferenceOptions::default())
        .expect("reference");
    let want: Vec<f32> = reference
        .inscatter
        .iter()
        .flat_map(|v| v.to_array())
        .collect();
    // The same scene with no shadow at all: the test must be able to tell them apart.
    let unshadowed = SunScene {
        triangles: Vec::new(),
        ..scene.clone()
    };
    let bvh = crepuscular::reference::Bvh::new(&scene.triangles);
    let lit: Vec<f32> = (0..SIZE.1)
        .flat_map(|j| (0..SIZE.0).map(move |i| (i, j)))
        .flat_map(|(i, j)| {
            let (o, d, t_far) = f.camera.ray(i, j, SIZE.0, SIZE.1);
            let t = reference.ray_length[(j * SIZE.0 + i) as usize];
            let (v, _) = crepuscular::reference::sun_inscatter_along_ray(
                &unshadowed,
                &bvh,
                o,
                d,
                t.min(t_far),
            );
            v.to_array()
        })
        .collect();
    let range = (
        want.iter().copied().fold(f32::INFINITY, f32::min),
        want.iter().copied().fold(0.0f32, f32::max),
    );
    let tag = if filter == ShadowFilter::Pcf {
        "pcf"
    } else {
        "vsm"
    };
    out_png(&format!("volumetric_sun_gpu_{tag}.png"), &got, range);
    out_png("volumetric_sun_reference.png", &want, range);
    let stats = error_stats(&got, &want);
    let unshadowed_stats = error_stats(&lit, &want);
    // The pixels whose rays cross the sphere's shadow (the reference darker than with no
    // shadow by more than 1%): there the shadow must be right, not only on average.
    let shafts: Vec<usize> = (0..want.len() / 3)
        .filter(|&k| (0..3).any(|c| want[3 * k + c] < 0.99 * lit[3 * k + c]))
        .collect();
    let pick = |v: &[f32]| -> Vec<f32> {
        shafts
            .iter()
            .flat_map(|&k| v[3 * k..3 * k + 3].to_vec())
            .collect()
    };
    let (in_shaft, in_shaft_unshadowed) = (
        error_stats(&pick(&got), &pick(&want)),
        error_stats(&pick(&lit), &pick(&want)),
    );
    println!(
        "{}: sun brute force (200 steps, 512² map, {filter:?}, β {beta}) vs exact reference: relative RMSE {:.4}, p99 {:.4}; on the {} pixels crossing the shadow {:.4} (no shadows at all: {:.4} there, {:.4} overall)",
        ctx.describe(),
        stats.rel_rmse,
        stats.p99_rel,
        shafts.len(),
        in_shaft.rel_rmse,
        in_shaft_unshadowed.rel_rmse,
        unshadowed_stats.rel_rmse,
    );
    assert!(
        shafts.len() > 300,
        "the sphere's shadow must cross many rays: {}",
        shafts.len()
    );
    assert!(
        in_shaft_unshadowed.rel_rmse > 0.05,
        "the shadow must matter where it is: {}",
        in_shaft_unshadowed.rel_rmse
    );
    assert!(
        stats.rel_rmse < bound,
        "{filter:?}: relative RMSE {}",
        stats.rel_rmse
    );
    assert!(
        in_shaft.rel_rmse < bound,
        "{filter:?}: relative RMSE in the shafts {}",
        in_shaft.rel_rmse
    );
}

#[test]
fn a_sun_and_a_point_light_add_up() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 128,
        f_prime_size: (128, 256),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    let point = Light::Point(PointLight {
        position: Vec3::new(-1.5, 3.5, 1.0),
        intensity: Vec3::new(20.0, 25.0, 30.0),
    });
    let method = Method::BruteForce { steps: 48 };
    let background = [0.25, 0.5, 1.0, 1.0];
    let run = |pass: &mut VolumetricShadowPass, lights: &[Light<'_>], clear: [f64; 4]| {
        let (plan, color) = pass_frame(&ctx, pass, &frame(&f, lights, method), &f.depth, clear);
        (plan, rgb(&read_texels(&ctx, &color)))
    };
    let (plan, both) = run(&mut pass, &[Light::Directional(sun()), point], background);
    assert_eq!(plan.lights.len(), 2);
    assert!(plan.lights[0].attenuates && !plan.lights[1].attenuates);
    assert_eq!(plan.lights[0].decision(Stage::FPrimeTable), Decision::Skip);
    assert!(plan.lights[1].runs(Stage::FPrimeTable));
    let mut solo = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
    let sphere = Mesh::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 48, 24);
    let id = solo.insert_mesh(&ctx.device, &sphere);
    assert_eq!(id, f.occluders[0].mesh);
    let (_, sun_alone) = run(&mut solo, &[Light::Directional(sun())], background);
    let (_, point_alone) = run(&mut solo, &[point], [0.0; 4]);
    let sum: Vec<f32> = sun_alone
        .iter()
        .zip(&point_alone)
        .map(|(a, b)| a + b)
        .collect();
    let peak = sum.iter().copied().fold(0.0f32, f32::max);
    // Rgba16Float targets: half-float rounding (2⁻¹¹ relative) of each part.
    let a = agreement(&both, &sum, 2e-3, 1e-2 * peak);
    assert!(a > 0.999, "sun + point vs the sum of each alone: {a}");
    let sun_only_peak = sun_alone.iter().copied().fold(0.0f32, f32::max);
    let point_only_peak = point_alone.iter().copied().fold(0.0f32, f32::max);
    assert!(sun_only_peak > 0.0 && point_only_peak > 0.0);
    let low = both.iter().copied().fold(f32::INFINITY, f32::min);
    out_png("volumetric_sun_and_point.png", &both, (low, peak));
    println!(
        "{}: sun + point light in one pass equals the sum of each alone ({a})",
        ctx.describe()
    );
}
