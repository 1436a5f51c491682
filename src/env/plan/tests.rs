//! Unit tests of `decide`: plans made without a GPU, from mesh facts and hand-made directions.

use super::*;
use crate::env::{EnvInstance, EnvMeshId};
use crate::scene::{Camera, FrameCamera};
use glam::Mat4;

/// A unit box (convex) and a non-convex mesh, per vertex, and one with an atlas.
const MESHES: [MeshFacts; 3] = [
    MeshFacts {
        bounds: (Vec3::splat(-0.5), Vec3::splat(0.5)),
        convex: true,
        vertex_count: 24,
        atlas: 0,
    },
    MeshFacts {
        bounds: (Vec3::splat(-0.5), Vec3::splat(0.5)),
        convex: false,
        vertex_count: 100,
        atlas: 0,
    },
    MeshFacts {
        bounds: (Vec3::new(-5.0, -0.01, -5.0), Vec3::new(5.0, 0.0, 5.0)),
        convex: true,
        vertex_count: 4,
        atlas: 16,
    },
];

fn instance(mesh: u32, at: Vec3, material: Material) -> EnvInstance {
    EnvInstance {
        mesh: EnvMeshId(mesh, 0),
        transform: Mat4::from_translation(at),
        material: material.into(),
        casts: true,
        receives: true,
        shadow_mesh: None,
    }
}

fn lambert() -> Material {
    Material::Lambert {
        albedo: Vec3::splat(0.5),
    }
}

fn frame(instances: &[EnvInstance], method: EnvMethod) -> EnvFrame<'_> {
    EnvFrame {
        camera: FrameCamera::LookAt(Camera {
            eye: Vec3::new(0.0, 2.0, 6.0),
            target: Vec3::ZERO,
            up: Vec3::Y,
            fov_y_deg: 45.0,
            near: 0.1,
            far: 100.0,
        }),
        instances,
        method,
        size: (16, 16),
    }
}

/// Two directions from above (the map's sky).
fn directions() -> Vec<SampledDirection> {
    [Vec3::new(0.2, 1.0, 0.1), Vec3::new(-0.3, 1.0, -0.2)]
        .map(|d| SampledDirection {
            dir: d.normalize(),
            pdf: 0.5,
            radiance: Vec3::ONE,
            weight: 2.0 * std::f32::consts::PI,
        })
        .to_vec()
}

fn decide_with(
    f: &EnvFrame<'_>,
    dirs: &[SampledDirection],
    generation: u64,
    cache: &PlanCache,
) -> FramePlan {
    let config = EnvShadowConfig::default();
    decide(
        &FrameInput {
            frame: f,
            meshes: &MESHES,
            directions: dirs,
            generation,
            lighting_ms: 1.0,
            quality: None,
            config: &config,
        },
        cache,
    )
}

#[test]
fn a_static_frame_runs_once_then_reuses() {
    // A box above a ground plane (atlas) that does not cast: the ground is in the box's
    // shadow.
    let mut instances = [
        instance(2, Vec3::ZERO, lambert()),
        instance(0, Vec3::new(0.0, 1.0, 0.0), lambert()),
    ];
    instances[0].casts = false;
    let f = frame(&instances, EnvMethod::ShVisibility);
    let dirs = directions();
    let first = decide_with(&f, &dirs, 1, &PlanCache::default());
    for stage in [
        EnvStage::Directions,
        EnvStage::LightingTable,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
        EnvStage::Diffuse,
    ] {
        assert!(first.plan.runs(stage), "{stage:?}\n{}", first.plan);
    }
    assert!(first.run_shadow_maps && first.run_visibility);
    // The ground per texel of its 16² atlas; the convex box alone above it is reached by
    // no other caster.
    assert_eq!(first.plan.object(0), Decision::Run);
    assert!(
        first.plan.objects[0]
            .reason
            .contains("per texel of a 16² atlas")
    );
    assert_eq!(first.plan.object(1), Decision::Skip, "{}", first.plan);
    assert_eq!(
        first.visibility,
        vec![VisibilityJob {
            instance: 0,
            mesh: 2,
            offset: 0,
            sh: true
        }]
    );
    assert_eq!(first.coefficient_floats, 16 * 16 * 16);
    assert_eq!(first.draws[0].vis_offset, Some(0));
    assert_eq!(first.draws[1].vis_offset, None);
    assert_eq!(first.casters, [1]);
    assert_eq!(first.caster_corners.len(), 8);

    // The same frame again: everything reused, the cache unchanged.
    let again = decide_with(&f, &dirs, 1, &first.next);
    for stage in [
        EnvStage::Directions,
        EnvStage::LightingTable,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
    ] {
        assert_eq!(again.plan.decision(stage), Decision::Reuse, "{stage:?}");
    }
    assert_eq!(again.plan.object(0), Decision::Reuse);
    assert!(!again.run_shadow_maps && !again.run_visibility);
    assert_eq!(again.next, first.next);

    // A nudge of the box far below a texel is still a change.
    let mut moved = instances;
    moved[1].transform = Mat4::from_translation(Vec3::new(1e-6, 1.0, 0.0));
    let m = decide_with(
        &frame(&moved, EnvMethod::ShVisibility),
        &dirs,
        1,
        &again.next,
    );
    assert!(m.run_shadow_maps && m.run_visibility);
    assert_eq!(m.plan.decision(EnvStage::LightingTable), Decision::Reuse);

    // A new map runs the table and the maps again.
    let fresh = decide_with(&f, &dirs, 2, &again.next);
    assert!(fresh.plan.runs(EnvStage::LightingTable) && fresh.run_shadow_maps);

    // Another method over the same maps: the default stores the radiance-weighted irradiance,
    // so the receiver's visibility runs again (the maps are kept), and once more on the way
    // back; the same method again reuses it.
    let under_sun = |instances: &[EnvInstance], cache: &PlanCache| {
        decide_with(&frame(instances, EnvMethod::SunAndSky), &dirs, 1, cache)
    };
    let sun = under_sun(&instances, &again.next);
    assert!(!sun.run_shadow_maps && sun.run_visibility, "{}", sun.plan);
    assert!(
        sun.plan.objects[0]
            .reason
            .contains("the method stores another irradiance"),
        "{}",
        sun.plan
    );
    let sun_again = under_sun(&instances, &sun.next);
    assert!(!sun_again.run_visibility, "{}", sun_again.plan);
    let back = decide_with(&f, &dirs, 1, &sun_again.next);
    assert!(back.run_visibility, "{}", back.plan);
    // Under the default the Lambert ground's SH coefficients are not projected (nothing reads
    // them); made glossy, it needs them, and its visibility runs again.
    assert!(!sun.visibility[0].sh && back.visibility[0].sh);
    assert!(
        sun.plan.objects[0].reason.contains("radiance only"),
        "{}",
        sun.plan
    );
    let mut glossy = instances;
    glossy[0].material = Material::Ggx {
        albedo: Vec3::splat(0.5),
        f0: Vec3::splat(0.04),
        roughness: 0.5,
    }
    .into();
    let g = under_sun(&glossy, &sun_again.next);
    assert!(g.visibility[0].sh && g.run_visibility, "{}", g.plan);
    assert!(
        g.plan.objects[0]
            .reason
            .contains("its material now needs its SH coefficients"),
        "{}",
        g.plan
    );
}

#[test]
fn shaders_follow_the_method_and_the_material() {
    let phong = Material::Phong {
        albedo: Vec3::splat(0.2),
        specular: Vec3::splat(0.5),
        exponent: 50.0,
    };
    let instances = [
        instance(1, Vec3::ZERO, lambert()),
        instance(0, Vec3::new(3.0, 0.0, 0.0), phong),
    ];
    let dirs = directions();
    let sh = decide_with(
        &frame(&instances, EnvMethod::ShVisibility),
        &dirs,
        1,
        &PlanCache::default(),
    );
    let shaders: Vec<ShadeShader> = sh.draws.iter().map(|d| d.shader).collect();
    assert_eq!(shaders, [ShadeShader::Lambert, ShadeShader::Phong]);
    assert!(sh.plan.runs(EnvStage::Diffuse) && sh.plan.runs(EnvStage::Glossy));
    // The non-convex caster shadows itself; the far box is reached by nothing.
    assert_eq!(sh.plan.object(0), Decision::Run);
    assert!(sh.plan.objects[0].reason.contains("not convex"));
    assert_eq!(sh.plan.object(1), Decision::Skip);

    let brute = decide_with(
        &frame(&instances, EnvMethod::BruteForce),
        &dirs,
        1,
        &sh.next,
    );
    assert!(
        brute
            .draws
            .iter()
            .all(|d| d.shader == ShadeShader::BruteForce)
    );
    assert!(brute.draws.iter().all(|d| d.vis_offset.is_none()));
    assert!(brute.plan.runs(EnvStage::BruteForce));
    for stage in [
        EnvStage::LightingTable,
        EnvStage::Visibility,
        EnvStage::Diffuse,
        EnvStage::Glossy,
    ] {
        assert_eq!(brute.plan.decision(stage), Decision::Skip, "{stage:?}");
    }
    // The maps were made for these casters under this map: brute force reuses them.
    assert_eq!(brute.plan.decision(EnvStage::ShadowMaps), Decision::Reuse);
}

#[test]
fn a_black_map_or_no_caster_needs_no_shadows() {
    let mut instances = [instance(1, Vec3::ZERO, lambert())];
    let f = frame(&instances, EnvMethod::ShVisibility);
    let black = decide_with(&f, &[], 1, &PlanCache::default());
    assert_eq!(black.plan.directions, 0);
    for stage in [
        EnvStage::Directions,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
    ] {
        assert_eq!(black.plan.decision(stage), Decision::Skip, "{stage:?}");
    }
    assert!(!black.has_shadows && black.visibility.is_empty());

    instances[0].casts = false;
    let f = frame(&instances, EnvMethod::ShVisibility);
    let lone = decide_with(&f, &directions(), 1, &PlanCache::default());
    assert_eq!(lone.plan.decision(EnvStage::ShadowMaps), Decision::Skip);
    assert_eq!(lone.plan.object(0), Decision::Skip);
    assert!(!lone.has_shadows);
    // Nothing ran: the cache still knows no maps.
    assert_eq!(lone.next.shadow_key, None);
    assert_eq!(lone.next.visibility_key, None);
}

#[test]
fn the_sun_is_planned_only_by_the_sun_method_and_only_for_a_compact_bright_cluster() {
    let instances = [
        instance(2, Vec3::ZERO, lambert()),
        instance(0, Vec3::new(0.0, 1.0, 0.0), lambert()),
    ];
    // Ten directions 1° apart round (0.3, 1, 0.2), dense (a sun), and four spread, sparse.
    let centre = Vec3::new(0.3, 1.0, 0.2).normalize();
    let t = centre.any_orthonormal_vector();
    let mut dirs: Vec<SampledDirection> = (0..10)
        .map(|k| SampledDirection {
            dir: (centre + t * (0.017 * (k as f32 - 4.5))).normalize(),
            pdf: 500.0,
            radiance: Vec3::splat(1000.0),
            weight: 0.01,
        })
        .collect();
    dirs.extend(directions());
    let sun = decide_with(
        &frame(&instances, EnvMethod::SunAndSky),
        &dirs,
        1,
        &PlanCache::default(),
    );
    let cluster = sun.sun.as_ref().expect("a sun");
    assert_eq!(cluster.members, (0..10).collect::<Vec<_>>());
    assert_eq!(cluster.lights.len(), 8);
    assert!(
        reason(&sun.plan, EnvStage::Diffuse).contains("the sun: 8 of its 10 directions"),
        "{}",
        sun.plan
    );
    let sh = decide_with(
        &frame(&instances, EnvMethod::ShVisibility),
        &dirs,
        1,
        &PlanCache::default(),
    );
    assert_eq!(sh.sun, None);
    // Only the sparse directions: no sun, and the plan says so.
    let none = decide_with(
        &frame(&instances, EnvMethod::SunAndSky),
        &directions(),
        1,
        &PlanCache::default(),
    );
    assert_eq!(none.sun, None);
    assert!(reason(&none.plan, EnvStage::Diffuse).contains("no compact sun"));
}

fn reason(plan: &EnvShadowPlan, stage: EnvStage) -> &str {
    plan.stages
        .iter()
        .find(|s| s.stage == stage)
        .map_or("", |s| s.reason.as_str())
}

#[test]
fn a_moving_caster_is_drawn_over_the_static_maps_and_only_receivers_it_reaches_rerun() {
    use Decision::{Reuse, Run, Skip};
    // A casting ground (atlas), a convex box on it and a non-convex one further off.
    let mut instances = [
        instance(2, Vec3::ZERO, lambert()),
        instance(0, Vec3::new(0.0, 1.0, 0.0), lambert()),
        instance(1, Vec3::new(4.0, 0.5, 0.0), lambert()),
    ];
    let dirs = directions();
    let sh = EnvMethod::ShVisibility;
    let first = decide_with(&frame(&instances, sh), &dirs, 1, &PlanCache::default());
    assert!(first.plan.runs(EnvStage::ShadowMaps));
    assert_eq!(first.plan.static_maps, Skip, "{}", first.plan);
    assert_eq!(first.shadow_work.draw, [0, 1, 2]);
    assert!(first.shadow_work.bake_static.is_empty() && !first.shadow_work.copy_static);
    for i in 0..3 {
        assert_eq!(first.plan.caster(i), Run);
        assert_eq!(first.plan.object(i), Run, "{}", first.plan);
    }

    // The box moves: the static maps are made of the two others, the box is drawn over them;
    // the ground (in its shadow) and the box (moved) rerun, the far box keeps its visibility.
    instances[1].transform = Mat4::from_translation(Vec3::new(0.1, 1.0, 0.0));
    let second = decide_with(&frame(&instances, sh), &dirs, 1, &first.next);
    assert_eq!(second.plan.static_maps, Run, "{}", second.plan);
    assert_eq!(second.shadow_work.bake_static, [0, 2]);
    assert!(second.shadow_work.copy_static);
    assert_eq!(second.shadow_work.draw, [1]);
    assert!(second.plan.casters[1].reason.contains("moving"));
    assert_eq!(second.plan.object(0), Run);
    assert_eq!(second.plan.object(1), Run);
    assert_eq!(second.plan.object(2), Reuse, "{}", second.plan);
    assert_eq!(second.rerun, [true, true, false]);
    assert!(second.plan.objects[2].reason.contains("no changed caster"));

    // It moves again: the static maps are kept and copied, only the box is drawn.
    instances[1].transform = Mat4::from_translation(Vec3::new(0.2, 1.0, 0.0));
    let third = decide_with(&frame(&instances, sh), &dirs, 1, &second.next);
    assert_eq!(third.plan.static_maps, Reuse, "{}", third.plan);
    assert!(third.shadow_work.bake_static.is_empty() && third.shadow_work.copy_static);
    assert_eq!(third.shadow_work.draw, [1]);
    assert_eq!(
        (0..3).map(|i| third.plan.caster(i)).collect::<Vec<_>>(),
        [Reuse, Run, Reuse]
    );
    assert_eq!(third.rerun, [true, true, false]);
    // The same offsets as before: the kept block is where it was.
    assert_eq!(third.visibility, second.visibility);

    // It stops: nothing runs.
    let still = decide_with(&frame(&instances, sh), &dirs, 1, &third.next);
    assert_eq!(still.plan.decision(EnvStage::ShadowMaps), Reuse);
    assert_eq!(still.plan.decision(EnvStage::Visibility), Reuse);
    assert!(!still.run_shadow_maps && !still.run_visibility);

    // The far box moves: the static maps are made again, the stopped box now among them.
    instances[2].transform = Mat4::from_translation(Vec3::new(4.0, 0.6, 0.0));
    let other = decide_with(&frame(&instances, sh), &dirs, 1, &still.next);
    assert_eq!(other.shadow_work.bake_static, [0, 1]);
    assert_eq!(other.shadow_work.draw, [2]);
    // The ground is reached by the far box's shadow; the first box is not.
    assert_eq!(other.rerun, [true, false, true], "{}", other.plan);

    // Leaving the casters' bounding box changes every fit: everything reruns.
    instances[2].transform = Mat4::from_translation(Vec3::new(4.0, 9.0, 0.0));
    let out = decide_with(&frame(&instances, sh), &dirs, 1, &other.next);
    assert_eq!(out.plan.static_maps, Run);
    assert!(
        reason(&out.plan, EnvStage::ShadowMaps).contains("fit changed"),
        "{}",
        out.plan
    );
    assert_eq!(out.rerun, [true, true, true]);
}

#[test]
fn a_shadow_mesh_is_what_casts() {
    let dirs = directions();
    let decide_sh = |instances: &[EnvInstance], cache: &PlanCache| {
        decide_with(&frame(instances, EnvMethod::ShVisibility), &dirs, 1, cache)
    };
    // A convex box alone: it cannot shadow itself.
    let plain = [instance(0, Vec3::ZERO, lambert())];
    let first = decide_sh(&plain, &PlanCache::default());
    assert_eq!(first.plan.object(0), Decision::Skip, "{}", first.plan);
    assert!(
        first
            .caster_corners
            .iter()
            .all(|c| c.abs().max_element() <= 0.5 + 1e-6)
    );
    // The same box casting a non-convex mesh's shadow can shadow itself, and changing what it
    // casts renders the maps again (they are not kept for the old caster mesh).
    let mut proxied = plain;
    proxied[0].shadow_mesh = Some(EnvMeshId(1, 0));
    let second = decide_sh(&proxied, &first.next);
    assert!(second.run_shadow_maps, "{}", second.plan);
    assert_eq!(second.plan.object(0), Decision::Run, "{}", second.plan);
    assert!(
        second.plan.objects[0]
            .reason
            .contains("it can shadow itself")
    );
    let again = decide_sh(&proxied, &second.next);
    assert!(!again.run_shadow_maps, "{}", again.plan);
    // The maps are fitted to the caster mesh's bounds: the 10-wide ground as the box's shadow
    // mesh widens them to ±5.
    proxied[0].shadow_mesh = Some(EnvMeshId(2, 0));
    let wide = decide_sh(&proxied, &again.next);
    assert!(wide.run_shadow_maps);
    let reach = wide
        .caster_corners
        .iter()
        .map(|c| c.x.abs())
        .fold(0.0, f32::max);
    assert!((reach - 5.0).abs() < 1e-4, "{:?}", wide.caster_corners);
}
