//! Unit tests of [`decide`](super::decide): what the cache of one frame makes of the next.

use super::*;
use crate::scene::{Camera, Medium, PointLight};
use crate::volumetric::{Occluder, Scale};
use glam::{Mat4, Vec3};

fn camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 2.0, 8.0),
        target: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.1,
        far: 100.0,
    }
}

fn frame<'a>(occluders: &'a [Occluder], light: Vec3, method: Method) -> LightFrame<'a> {
    LightFrame {
        camera: camera().into(),
        light: Light::Point(PointLight {
            position: light,
            intensity: Vec3::splat(40.0),
        }),
        medium: Medium { beta: 0.05 },
        occluders,
        method,
        scale: Scale::Half,
        upsample: Upsample::default(),
        size: (96, 64),
    }
}

fn sphere() -> Vec<ShadowCaster> {
    let mesh = Mesh::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 16, 8);
    vec![ShadowCaster::owned(&mesh)]
}

/// The cache a decision leaves is what the next decision reuses; anything the shadow map
/// or the F′ table depends on changing makes them run again.
#[test]
fn the_cache_of_one_frame_is_what_the_next_reuses() {
    let casters = sphere();
    let occluders = [Occluder {
        mesh: MeshId(0, 0),
        transform: Mat4::IDENTITY,
    }];
    let config = VolumetricShadowConfig::default();
    let light = Vec3::new(2.0, 5.0, 1.0);
    let fr = frame(&occluders, light, Method::Hybrid { steps: 8 });
    let first = decide(&fr, &config, &casters, &PlanCache::default(), true);
    assert!(first.plan.runs(Stage::ShadowMap) && first.plan.runs(Stage::FPrimeTable));
    assert!(first.plan.runs(Stage::ShadowVolumes) && first.plan.volume_triangles > 0);
    assert_eq!(
        first.volume.as_ref().map_or(0, |v| v.triangle_count()),
        first.plan.volume_triangles
    );
    assert_eq!(first.composite, Some(CompositeMode::Tent));

    let again = decide(&fr, &config, &casters, &first.cache, true);
    assert_eq!(again.plan.decision(Stage::ShadowMap), Decision::Reuse);
    assert_eq!(again.plan.decision(Stage::FPrimeTable), Decision::Reuse);
    assert_eq!(again.cache, first.cache);

    let moved = frame(&occluders, light + Vec3::X, Method::Hybrid { steps: 8 });
    let moved = decide(&moved, &config, &casters, &first.cache, true);
    assert!(moved.plan.runs(Stage::ShadowMap) && moved.plan.runs(Stage::FPrimeTable));
    assert_ne!(moved.cache, first.cache);
}

/// Frames that record nothing, or only the attenuation, leave the cache as it was.
#[test]
fn frames_without_scattering_leave_the_cache_alone() {
    let casters = sphere();
    let occluders = [Occluder {
        mesh: MeshId(0, 0),
        transform: Mat4::IDENTITY,
    }];
    let config = VolumetricShadowConfig::default();
    let light = Vec3::new(2.0, 5.0, 1.0);
    let fr = frame(&occluders, light, Method::BruteForce { steps: 8 });
    let cache = decide(&fr, &config, &casters, &PlanCache::default(), true).cache;
    assert!(cache.shadow_map.is_some() && cache.f_prime.is_some());

    let mut clear = fr;
    clear.medium.beta = 0.0;
    let d = decide(&clear, &config, &casters, &cache, true);
    assert!(d.plan.records_nothing() && d.composite.is_none());
    assert_eq!(d.cache, cache);

    let mut dark = fr;
    dark.light = Light::Point(PointLight {
        position: light,
        intensity: Vec3::ZERO,
    });
    let d = decide(&dark, &config, &casters, &cache, true);
    assert_eq!(d.plan.scattering, ScatteringKind::None);
    assert_eq!(d.composite, Some(CompositeMode::Attenuate));
    assert_eq!(d.cache, cache);
}

/// `Method::LightVolume` runs the light volume and no shadow volumes or moments; `Auto` picks
/// it for an untextured light on a device that blends R32Float, and the hybrid (with its
/// steps, and the reason in the plan) without `FLOAT32_BLENDABLE`.
#[test]
fn the_plan_says_which_method_runs_and_why() {
    let casters = sphere();
    let occluders = [Occluder {
        mesh: MeshId(0, 0),
        transform: Mat4::IDENTITY,
    }];
    let config = VolumetricShadowConfig {
        shadow_filter: ShadowFilter::Vsm {
            bleed_reduction: 0.2,
        },
        ..Default::default()
    };
    let light = Vec3::new(2.0, 5.0, 1.0);
    let cache = PlanCache::default();
    let lv = decide(
        &frame(&occluders, light, Method::LightVolume),
        &config,
        &casters,
        &cache,
        true,
    );
    assert_eq!(lv.plan.scattering, ScatteringKind::LightVolume);
    assert!(lv.plan.runs(Stage::LightVolume) && lv.plan.runs(Stage::Scattering));
    assert!(!lv.plan.runs(Stage::ShadowVolumes) && !lv.plan.runs(Stage::Moments));
    assert!(lv.plan.runs(Stage::ShadowMap) && lv.plan.runs(Stage::FPrimeTable));
    assert_eq!(lv.plan.volume_triangles, 0);

    let auto = frame(&occluders, light, Method::Auto { steps: 40 });
    let picked = decide(&auto, &config, &casters, &cache, true);
    assert_eq!(picked.plan.scattering, ScatteringKind::LightVolume);
    assert!(format!("{}", picked.plan).contains("Auto chose the light volume"));
    let fallback = decide(&auto, &config, &casters, &cache, false);
    assert_eq!(
        fallback.plan.scattering,
        ScatteringKind::Hybrid { steps: 40 }
    );
    assert!(!fallback.plan.runs(Stage::LightVolume));
    assert!(fallback.plan.runs(Stage::ShadowVolumes) && fallback.plan.runs(Stage::Moments));
    assert!(format!("{}", fallback.plan).contains("FLOAT32_BLENDABLE"));

    // No occluders: analytic, whatever the method.
    let clear = decide(
        &frame(&[], light, Method::LightVolume),
        &config,
        &[],
        &cache,
        true,
    );
    assert_eq!(clear.plan.scattering, ScatteringKind::Analytic);
    assert!(!clear.plan.runs(Stage::LightVolume));
}

/// A spotlight with a cone falloff (LIGHT_KIND 2, as a texture): `Method::LightVolume` runs
/// with its per-ray table, and the plan gives the table's nodes, steps and size; `Auto` keeps
/// the hybrid and says why; an occluder in the engine's buffer gets the light volume instead of
/// brute force on a device that blends into float targets.
#[test]
fn a_cone_falloff_spotlight_s_light_volume_keeps_a_table_per_ray() {
    let casters = sphere();
    let occluders = [Occluder {
        mesh: MeshId(0, 0),
        transform: Mat4::IDENTITY,
    }];
    let spot = |method| LightFrame {
        light: Light::Spot {
            light: crate::scene::SpotLight {
                position: Vec3::new(0.0, 5.0, 0.0),
                direction: -Vec3::Y,
                up: Vec3::Z,
                fov_deg: 50.0,
                intensity: Vec3::splat(40.0),
                falloff: Some(crate::scene::ConeFalloff {
                    inner_deg: 5.0,
                    outer_deg: 20.0,
                }),
            },
            texture: None,
            lit_steps: 40,
            placement: Default::default(),
        },
        ..frame(&occluders, Vec3::ZERO, method)
    };
    let config = VolumetricShadowConfig::default();
    let cache = PlanCache::default();
    let lv = decide(&spot(Method::LightVolume), &config, &casters, &cache, true);
    assert_eq!(lv.plan.scattering, ScatteringKind::LightVolume);
    // 96×64 at scale ½: 48×32 texels, 33 layers of 16 bytes; 40 steps round up to 64.
    let row = lv.plan.reason(Stage::LightVolume);
    assert!(row.contains("32 nodes, 64 steps"), "{row}");
    assert!(row.contains("48×32×33 Rgba32Float, 0.8 MiB"), "{row}");
    assert!(lv.plan.reason(Stage::Scattering).contains("sums of C"));

    let auto = decide(
        &spot(Method::Auto { steps: 30 }),
        &config,
        &casters,
        &cache,
        true,
    );
    assert_eq!(auto.plan.scattering, ScatteringKind::Hybrid { steps: 30 });
    assert!(format!("{}", auto.plan).contains("cone falloff"));

    let buffer = [ShadowCaster::Buffer {
        bounds: (Vec3::splat(-1.0), Vec3::splat(1.0)),
    }];
    let hybrid = spot(Method::Hybrid { steps: 30 });
    let swapped = decide(&hybrid, &config, &buffer, &cache, true);
    assert_eq!(swapped.plan.scattering, ScatteringKind::LightVolume);
    assert!(format!("{}", swapped.plan).contains("engine's buffer"));
    let brute = decide(&hybrid, &config, &buffer, &cache, false);
    assert_eq!(
        brute.plan.scattering,
        ScatteringKind::BruteForce { steps: 30 }
    );
}

/// [`combine`]: exactly one composite attenuates (the first light that scatters, else light
/// 0's attenuation-only draw), the further scattering lights only add, the other lights left
/// out record nothing, and the plan says so per light.
#[test]
fn several_lights_attenuate_once() {
    let casters = sphere();
    let occluders = [Occluder {
        mesh: MeshId(0, 0),
        transform: Mat4::IDENTITY,
    }];
    let config = VolumetricShadowConfig::default();
    let cache = PlanCache::default();
    let lit = frame(
        &occluders,
        Vec3::new(2.0, 5.0, 1.0),
        Method::Hybrid { steps: 8 },
    );
    let mut dark = lit;
    dark.light = Light::Point(PointLight {
        position: Vec3::new(-2.0, 5.0, 1.0),
        intensity: Vec3::ZERO,
    });
    let d = |f: &LightFrame<'_>| decide(f, &config, &casters, &cache, true);

    // dark, lit, lit: light 1 attenuates, light 2 adds, light 0 is left out entirely.
    let mut plans = vec![d(&dark), d(&lit), d(&lit)];
    let plan = combine(&mut plans, false);
    assert_eq!(plan.lights.len(), 3);
    let attenuating: Vec<bool> = plan.lights.iter().map(|l| l.attenuates).collect();
    assert_eq!(attenuating, [false, true, false]);
    assert_eq!(
        plan.lights[0].left_out.as_deref(),
        Some("the light's intensity is 0")
    );
    assert!(
        plan.lights[0]
            .stages
            .iter()
            .all(|s| s.decision == Decision::Skip)
    );
    assert!(plans[0].composite.is_none());
    assert!(plan.lights[0].reason(Stage::Composite).contains("left out"));
    assert!(plan.lights[1].runs(Stage::Composite) && plans[1].attenuates);
    assert!(plan.lights[2].runs(Stage::Composite) && !plans[2].attenuates);
    assert!(plan.lights[2].reason(Stage::Composite).contains("added"));
    assert!(plan.runs(Stage::ShadowMap) && plan.reason(Stage::ShadowMap) == "light 1, 2 run it");
    assert_eq!(plan.scattering, ScatteringKind::Hybrid { steps: 8 });
    assert_eq!(
        plan.volume_triangles,
        plans[1].plan.volume_triangles + plans[2].plan.volume_triangles
    );
    assert!(format!("{plan}").contains("left out: the light's intensity is 0"));

    // Every light left out: light 0's composite attenuates, alone.
    let mut plans = vec![d(&dark), d(&dark)];
    let plan = combine(&mut plans, false);
    assert_eq!(plans[0].composite, Some(CompositeMode::Attenuate));
    assert!(plans[0].attenuates && plans[1].composite.is_none());
    assert!(plan.runs(Stage::Composite) && !plan.runs(Stage::Scattering));
    assert_eq!(plan.scattering, ScatteringKind::None);

    // One light: its plan, unchanged.
    let mut plans = vec![d(&lit)];
    let alone = plans[0].plan.clone();
    let plan = combine(&mut plans, false);
    assert_eq!(plan.stages, alone.stages);
    assert_eq!(plan.lights.len(), 1);

    // No light (one dark placeholder): attenuation only, and no light listed.
    let mut plans = vec![d(&dark)];
    let plan = combine(&mut plans, true);
    assert!(plan.lights.is_empty());
    assert_eq!(
        plan.reason(Stage::Composite),
        "no lights: attenuation e^(−β·t) only"
    );
    assert_eq!(plan.reason(Stage::ShadowMap), "no lights");
}

/// A directional light: brute force whatever the method asks for (with the reason), no F′
/// table (and the slot's table left as it is), its map fitted around the occluders and
/// reused while the direction and the occluders hold, analytic without occluders, and left
/// out below `min_radiance`.
#[test]
fn a_directional_light_is_planned_as_parallel_light() {
    use crate::scene::DirectionalLight;
    let casters = sphere();
    let occluders = [Occluder {
        mesh: MeshId(0, 0),
        transform: Mat4::from_translation(Vec3::new(3.0, 0.0, 0.0)),
    }];
    let config = VolumetricShadowConfig::default();
    let sun = |direction: Vec3| {
        let mut fr = frame(&occluders, Vec3::ZERO, Method::Hybrid { steps: 8 });
        fr.light = Light::Directional(DirectionalLight {
            direction,
            irradiance: Vec3::splat(10.0),
        });
        fr
    };
    // A point light's frame first: its F′ key must survive the directional frame.
    let point = decide(
        &frame(
            &occluders,
            Vec3::new(2.0, 5.0, 1.0),
            Method::Hybrid { steps: 8 },
        ),
        &config,
        &casters,
        &PlanCache::default(),
        true,
    );
    let fr = sun(Vec3::new(1.0, -0.5, 0.2));
    let first = decide(&fr, &config, &casters, &point.cache, true);
    assert_eq!(
        first.plan.scattering,
        ScatteringKind::BruteForce { steps: 8 }
    );
    assert!(
        first
            .plan
            .reason(Stage::Scattering)
            .contains("built for a light at a point")
    );
    assert_eq!(first.plan.decision(Stage::FPrimeTable), Decision::Skip);
    assert_eq!(first.plan.decision(Stage::ShadowVolumes), Decision::Skip);
    assert!(first.plan.runs(Stage::ShadowMap));
    assert_eq!(first.cache.f_prime, point.cache.f_prime);
    assert!(first.volume.is_none());
    // The map: around the moved sphere (centre (3, 1, 0), radius 1, its 16×8 vertices a
    // little inside the sphere's bounds), its axes orthonormal.
    let map = first.geometry.sun.expect("a fitted map");
    assert!((map.half_extent - 1.01).abs() < 0.05, "{map:?}");
    assert!((map.depth - 2.02).abs() < 0.05, "{map:?}");
    let centre = map.origin + 0.5 * map.depth * map.direction;
    assert!(
        (centre - Vec3::new(3.0, 1.0, 0.0)).length() < 0.05,
        "{map:?}"
    );
    assert!(map.right.dot(map.direction).abs() < 1e-6 && map.up.dot(map.direction).abs() < 1e-6);
    // The sphere's centre projects to the middle of the map, at half its depth (reverse-Z).
    let c = map.view_proj() * Vec3::new(3.0, 1.0, 0.0).extend(1.0);
    assert!(
        c.x.abs() < 0.05 && c.y.abs() < 0.05 && (c.z - 0.5).abs() < 0.05,
        "{c}"
    );

    let again = decide(&fr, &config, &casters, &first.cache, true);
    assert_eq!(again.plan.decision(Stage::ShadowMap), Decision::Reuse);
    let turned = decide(
        &sun(Vec3::new(1.0, -0.6, 0.2)),
        &config,
        &casters,
        &first.cache,
        true,
    );
    assert!(turned.plan.runs(Stage::ShadowMap));

    let mut auto = sun(Vec3::new(1.0, -0.5, 0.2));
    auto.method = Method::Auto { steps: 12 };
    let auto = decide(&auto, &config, &casters, &first.cache, true);
    assert_eq!(
        auto.plan.scattering,
        ScatteringKind::BruteForce { steps: 12 }
    );
    assert_eq!(auto.plan.decision(Stage::LightVolume), Decision::Skip);

    let mut bare = sun(Vec3::new(1.0, -0.5, 0.2));
    bare.occluders = &[];
    let bare = decide(&bare, &config, &casters, &PlanCache::default(), true);
    assert_eq!(bare.plan.scattering, ScatteringKind::Analytic);
    assert!(!bare.plan.runs(Stage::ShadowMap) && !bare.plan.runs(Stage::FPrimeTable));
    assert!(bare.geometry.sun.is_none());

    // Its bound is E/(4π): 10/(4π) ≈ 0.796.
    let dim = |min_radiance: f32| {
        let config = VolumetricShadowConfig {
            min_radiance,
            ..Default::default()
        };
        decide(&fr, &config, &casters, &PlanCache::default(), true).left_out
    };
    assert!(dim(0.79).is_none());
    assert!(dim(0.80).is_some());
}
