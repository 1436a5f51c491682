//! The hybrid's crossings against the exact reference (`reference::render_inscatter`) on the
//! scenes that broke it before issue 11, at 96×64: the canopy (a planar far cap cut its
//! shadow), the eye under the louvre (the eye in a shadow), the ground as an occluder (its far
//! cap gave every ground pixel a crossing), and the rays without a crossing against brute force
//! (one visibility lookup instead of a march).

use crepuscular::gpu::GpuContext;
use crepuscular::reference::{Bvh, ReferenceOptions, VolumetricScene, render_inscatter};
use crepuscular::scene::Medium;
use crepuscular::volumetric::{
    HybridEdges, Method, Occluder, Scale, Upsample, VolumetricFrame, VolumetricPlan,
    VolumetricShadowConfig, VolumetricShadowPass,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::render::render_depth;
use crepuscular_dev::scenes::{SceneDesc, canopy_scene, louvre_eye_scene, sphere_scene};
use crepuscular_dev::targets::read_texels;

const SIZE: (u32, u32) = (96, 64);

/// What one hybrid or brute-force frame of `scene` at scale 1 gives: the in-scattering per
/// pixel (red channel), the plan, and the nearest-crossing depth per pixel (0: no crossing;
/// empty for brute force).
struct Run {
    inscatter: Vec<f32>,
    plan: VolumetricPlan,
    nearest: Vec<f32>,
}

fn run(ctx: &GpuContext, scene: &SceneDesc, method: Method) -> Run {
    run_at(ctx, scene, method, 1024, SIZE, HybridEdges::default())
}

/// [`run`] with `shadow_map_size` and `hybrid_edges`, at `size`.
fn run_at(
    ctx: &GpuContext,
    scene: &SceneDesc,
    method: Method,
    shadow_map_size: u32,
    size: (u32, u32),
    hybrid_edges: HybridEdges,
) -> Run {
    let config = VolumetricShadowConfig {
        shadow_map_size,
        hybrid_edges,
        f_prime_size: (512, 1024),
        ..Default::default()
    };
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
    let occluders: Vec<Occluder> = scene
        .occluders
        .iter()
        .map(|o| Occluder {
            mesh: pass.insert_mesh(&ctx.device, &o.mesh),
            transform: o.transform,
        })
        .collect();
    let depth = render_depth(ctx, &scene.camera, &scene.world_triangles(), size);
    let frame = VolumetricFrame {
        camera: scene.camera.into(),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders: &occluders,
        method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size,
    };
    let (plan, _) = pass_frame(ctx, &mut pass, &frame, &depth, [0.0; 4]);
    let s = read_texels(ctx, pass.scattering_texture().unwrap());
    let nearest = match method {
        Method::Hybrid { .. } => read_texels(ctx, pass.volume_depth_textures().unwrap().0),
        _ => Vec::new(),
    };
    Run {
        inscatter: s.chunks_exact(4).map(|c| c[0]).collect(),
        plan,
        nearest,
    }
}

/// The exact in-scattering (red channel) and each pixel's ray length.
fn reference(scene: &SceneDesc) -> (Vec<f32>, Vec<f32>) {
    reference_at(scene, SIZE)
}

/// [`reference`] at `size`.
fn reference_at(scene: &SceneDesc, size: (u32, u32)) -> (Vec<f32>, Vec<f32>) {
    let s = VolumetricScene {
        camera: scene.camera,
        light: scene.light,
        medium: Medium {
            beta: scene.medium.beta,
        },
        triangles: scene.world_triangles(),
    };
    let options = ReferenceOptions {
        rel_tol: 1e-6,
        threads: 0,
    };
    let img = render_inscatter(&s, size.0, size.1, &options).unwrap();
    (img.inscatter.iter().map(|v| v.x).collect(), img.ray_length)
}

/// RMSE over `pixels` divided by the reference's mean over them.
fn rel_rmse(got: &[f32], want: &[f32], pixels: impl Iterator<Item = usize>) -> f64 {
    let (mut n, mut sum, mut sq) = (0.0, 0.0, 0.0);
    for k in pixels {
        n += 1.0;
        sum += f64::from(want[k]);
        sq += (f64::from(got[k]) - f64::from(want[k])).powi(2);
    }
    (sq / n).sqrt() / (sum / n)
}

fn all() -> std::ops::Range<usize> {
    0..(SIZE.0 * SIZE.1) as usize
}

/// Issue 11, item 4: seen from under a 20×20 quad 1 unit below the light, the old planar far
/// cap cut the shadow and counted the air beyond it as lit (hybrid 50 was 75% too bright at
/// 512²; 0.82 relative RMSE here). With the quads extruded to infinity and no far cap, hybrid
/// 50 is within 2% of the reference (0.0006 measured on lavapipe).
#[test]
fn the_canopy_matches_the_exact_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = canopy_scene();
    let (truth, _) = reference(&scene);
    let hybrid = run(&ctx, &scene, Method::Hybrid { steps: 50 });
    let h = rel_rmse(&hybrid.inscatter, &truth, all());
    let brute: Vec<f64> = [150, 600]
        .map(|steps| {
            let b = run(&ctx, &scene, Method::BruteForce { steps });
            rel_rmse(&b.inscatter, &truth, all())
        })
        .to_vec();
    println!(
        "{}: canopy rel RMSE hybrid 50 {h:.4}, brute force 150 {:.4}, 600 {:.4}",
        ctx.describe(),
        brute[0],
        brute[1]
    );
    assert!(hybrid.inscatter.iter().all(|v| v.is_finite()));
    // Brute force is not asserted: its steps cross the shadow's boundary at grazing angles,
    // where the shadow map's texels spread it over several units (printed above).
    assert!(h <= 0.02, "canopy: hybrid 50 {h}");
}

/// Issue 11, item 5: the eye in the shadow of a slat of the sculpture's louvre. Each ray reads
/// the visibility of its stretch before the first crossing once, at its midpoint, so the
/// shadowed eye needs no march from the eye; the result is as exact as anywhere else.
#[test]
fn the_eye_under_the_louvre_matches_the_exact_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = louvre_eye_scene();
    let (truth, _) = reference(&scene);
    let hybrid = run(&ctx, &scene, Method::Hybrid { steps: 50 });
    let brute = run(&ctx, &scene, Method::BruteForce { steps: 300 });
    let (h, b) = (
        rel_rmse(&hybrid.inscatter, &truth, all()),
        rel_rmse(&brute.inscatter, &truth, all()),
    );
    println!(
        "{}: eye under the louvre rel RMSE hybrid 50 {h:.4}, brute force 300 {b:.4}\n{}",
        ctx.describe(),
        hybrid.plan
    );
    assert!(hybrid.plan.eye_in_shadow, "{}", hybrid.plan);
    assert!(hybrid.inscatter.iter().all(|v| v.is_finite()));
    // The louvre's sheets are 0.1 apart: the shadow map (1024² per face) and the steps leave a
    // few per cent on their edges for both methods; the hybrid must be no worse than brute
    // force 300.
    assert!(
        h <= 0.06 && h <= 1.25 * b,
        "louvre eye: hybrid {h}, brute force {b}"
    );
}

/// Issue 11, item 2: only crossings in front of the caller's surface count. The ground is an
/// occluder whose own surface, and whose shadow below it, lie at or behind every ground pixel:
/// a texel has a crossing only if its ray crosses a shadow boundary in front of its surface.
/// Before, the ground's far cap gave every ground pixel a crossing (and a march).
#[test]
fn the_ground_as_occluder_gives_no_crossing() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = sphere_scene();
    let (_, ray_length) = reference(&scene);
    let bvh = Bvh::new(&scene.world_triangles());
    let hybrid = run(&ctx, &scene, Method::Hybrid { steps: 50 });
    // The exact rays that cross a shadow boundary in front of their surface (an end of a
    // shadowed interval strictly inside (0, 0.998·t_surface)).
    let (mut exact, mut gpu, mut missed) = (0usize, 0usize, 0usize);
    for j in 0..SIZE.1 {
        for i in 0..SIZE.0 {
            let k = (j * SIZE.0 + i) as usize;
            let (o, d, _) = scene.camera.ray(i, j, SIZE.0, SIZE.1);
            let t_surf = f64::from(ray_length[k]);
            let crosses = bvh
                .shadowed_intervals(scene.light.position, o, d, t_surf)
                .iter()
                .flat_map(|&(a, b)| [a, b])
                .any(|t| t > 1e-3 && t < 0.998 * t_surf);
            let has = hybrid.nearest[k] > 0.0;
            exact += usize::from(crosses);
            gpu += usize::from(has);
            missed += usize::from(crosses && !has);
        }
    }
    let n = (SIZE.0 * SIZE.1) as f64;
    let (exact, gpu, missed) = (exact as f64 / n, gpu as f64 / n, missed as f64 / n);
    println!(
        "{}: sphere scene, texels with a crossing: GPU {gpu:.3}, exact {exact:.3}, missed {missed:.3}",
        ctx.describe()
    );
    // Texels on a shadow edge may differ (the polygons are tessellated, the sample is not):
    // allow 3% of the image either way.
    assert!(gpu <= exact + 0.03, "GPU crossings {gpu} vs exact {exact}");
    assert!(missed <= 0.03, "crossings missed on {missed} of the texels");
}

/// Issue 11, item 1: a ray without a crossing in front of its surface marches nothing (its
/// one stretch takes the light's visibility at its midpoint). On the sphere scene's lit ground
/// those rays must give what brute force gives; under the canopy, where they are shadowed all
/// the way, what the exact reference gives (brute force leaks light there: its last steps
/// before the canopy fall within the shadow map's bias, 1 unit from the light).
#[test]
fn rays_without_a_crossing_match_brute_force() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    for scene in [sphere_scene(), canopy_scene()] {
        let hybrid = run(&ctx, &scene, Method::Hybrid { steps: 4 });
        let (want, against) = if scene.name == "canopy" {
            (reference(&scene).0, "the reference")
        } else {
            let brute = run(&ctx, &scene, Method::BruteForce { steps: 300 });
            (brute.inscatter, "brute force 300")
        };
        let empty: Vec<usize> = all().filter(|&k| hybrid.nearest[k] <= 0.0).collect();
        // RMSE over the texels without a crossing, relative to the mean over the image.
        let n = empty.len() as f64;
        let mse = empty
            .iter()
            .map(|&k| (f64::from(hybrid.inscatter[k]) - f64::from(want[k])).powi(2))
            .sum::<f64>()
            / n;
        let mean = want.iter().map(|&v| f64::from(v)).sum::<f64>() / want.len() as f64;
        let e = mse.sqrt() / mean;
        println!(
            "{}: {}: {} of {} texels without a crossing, hybrid 4 vs {against} there: RMSE / mean {e:.5}",
            ctx.describe(),
            scene.name,
            empty.len(),
            SIZE.0 * SIZE.1
        );
        assert!(
            empty.len() > 1000,
            "{}: {} empty texels",
            scene.name,
            empty.len()
        );
        assert!(
            e <= 0.01,
            "{}: RMSE / mean {e} where nothing is marched",
            scene.name
        );
    }
}

/// Issue 11, leftover: brute force must converge with its steps under the canopy. Its samples
/// just under the quad, 1 unit from the light where the air is brightest, fell inside the
/// shadow map's constant bias (0.4% of the distance) and counted as lit: the more steps, the
/// more of them landed there (rel RMSE 0.45 at 150 steps, 2.19 at 600 on lavapipe before the
/// fix). The medium's samples are now compared with the occluder's surface reconstructed from
/// the map. Measured after: 0.160, 0.060, 0.026 at 150, 300, 600 steps, all of it on the rays
/// that reach the lit air beyond the far edge (the step that straddles the shadow's boundary);
/// on the rays the reference finds dark the error is below 0.2% of the image's mean.
#[test]
fn brute_force_converges_under_the_canopy() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let scene = canopy_scene();
    let (truth, _) = reference(&scene);
    let mean = truth.iter().map(|&v| f64::from(v)).sum::<f64>() / truth.len() as f64;
    let dark: Vec<usize> = all()
        .filter(|&k| f64::from(truth[k]) < 1e-3 * mean)
        .collect();
    let errors: Vec<(f64, f64)> = [150, 300, 600]
        .map(|steps| {
            let b = run(&ctx, &scene, Method::BruteForce { steps });
            assert!(b.inscatter.iter().all(|v| v.is_finite()));
            // The dark rays' share of the image's RMSE, relative to its mean: the leak.
            let leak = dark
                .iter()
                .map(|&k| (f64::from(b.inscatter[k]) - f64::from(truth[k])).powi(2))
                .sum::<f64>();
            let leak = (leak / truth.len() as f64).sqrt() / mean;
            (rel_rmse(&b.inscatter, &truth, all()), leak)
        })
        .to_vec();
    println!(
        "{}: canopy ({} of {} texels dark), brute force 150 / 300 / 600: rel RMSE {:.4} / {:.4} / {:.4}, leak on the dark texels {:.5} / {:.5} / {:.5}",
        ctx.describe(),
        dark.len(),
        truth.len(),
        errors[0].0,
        errors[1].0,
        errors[2].0,
        errors[0].1,
        errors[1].1,
        errors[2].1
    );
    assert!(dark.len() > truth.len() / 2, "{} dark texels", dark.len());
    for (steps, (_, leak)) in [150, 300, 600].iter().zip(&errors) {
        assert!(*leak <= 0.005, "canopy: brute force {steps} leaks {leak}");
    }
    assert!(
        errors[0].0 > errors[1].0 && errors[1].0 > errors[2].0,
        "canopy: brute force does not converge with its steps: {errors:?}"
    );
    assert!(
        errors[2].0 <= 0.04,
        "canopy: brute force 600 {}",
        errors[2].0
    );
}

/// Issue 11: the shadow map's shadow reaches up to a texel or two past the exact boundary (its
/// texels, its filter's ramp). With `HybridEdges::Clipped` the hybrid marches only between the
/// exact shadow volumes' crossings and takes the rest as lit, so it draws the intersection of
/// the two shadows: too bright along soft shadow edges (rel RMSE 0.00073 on the sphere, where
/// brute force 300 has 0.00017). With `HybridEdges::Aprons` the map's edge lies inside the
/// marched stretch, and a last stretch that ends inside an apron is marched too: brute force
/// 300's error, and no bias. At the bench's 512² with its 512² shadow map (3 s on lavapipe);
/// the bias is the mean signed error over the texels where any method is off by more than 0.1%
/// of the image's mean (the edges), relative to that mean.
#[test]
fn aprons_take_the_bias_off_the_hybrid_s_shadow_edges() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    const EDGE_SIZE: (u32, u32) = (512, 512);
    let scene = sphere_scene();
    let (truth, _) = reference_at(&scene, EDGE_SIZE);
    let mean = truth.iter().map(|&v| f64::from(v)).sum::<f64>() / truth.len() as f64;
    let hybrid = |edges| {
        run_at(
            &ctx,
            &scene,
            Method::Hybrid { steps: 50 },
            512,
            EDGE_SIZE,
            edges,
        )
    };
    let (clipped, aprons) = (hybrid(HybridEdges::Clipped), hybrid(HybridEdges::Aprons));
    let brute = run_at(
        &ctx,
        &scene,
        Method::BruteForce { steps: 300 },
        512,
        EDGE_SIZE,
        HybridEdges::Clipped,
    );
    let all = || 0..truth.len();
    let runs = [&clipped, &aprons, &brute];
    let edges: Vec<usize> = all()
        .filter(|&k| {
            let t = f64::from(truth[k]);
            runs.iter()
                .any(|r| (f64::from(r.inscatter[k]) - t).abs() > 1e-3 * mean)
        })
        .collect();
    let bias = |r: &Run| {
        edges
            .iter()
            .map(|&k| f64::from(r.inscatter[k]) - f64::from(truth[k]))
            .sum::<f64>()
            / edges.len().max(1) as f64
            / mean
    };
    let [ec, ea, eb] = runs.map(|r| rel_rmse(&r.inscatter, &truth, all()));
    let [bc, ba, bb] = runs.map(bias);
    println!(
        "{}: sphere rel RMSE hybrid 50 clipped {ec:.5}, with aprons {ea:.5}, brute force 300 {eb:.5}; on the {} edge texels, mean signed error / mean: {bc:+.5}, {ba:+.5}, {bb:+.5}\n{}",
        ctx.describe(),
        edges.len(),
        aprons.plan
    );
    assert!(
        runs.iter()
            .all(|r| r.inscatter.iter().all(|v| v.is_finite()))
    );
    assert!(
        aprons.plan.to_string().contains("aprons of"),
        "{}",
        aprons.plan
    );
    // Measured on lavapipe: clipped 0.00073, +0.0008 on the edges against brute force's
    // −0.0007; with aprons 0.00014, −0.0009.
    assert!(
        ea <= 1.1 * eb,
        "hybrid 50 with aprons {ea} against brute force 300 {eb}"
    );
    assert!(
        ba - bb <= 5e-4,
        "edge bias: with aprons {ba}, brute force {bb}: the hybrid is brighter on the edges"
    );
    // What the aprons are for: without them the edges are brighter than brute force's.
    assert!(ec > 2.0 * eb && bc - bb > 1e-3, "clipped: {ec}, bias {bc}");
}
