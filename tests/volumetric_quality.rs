//! `VolumetricShadowPass::set_quality` (issue 13, "Quality changes"): a pass built with one
//! quality and moved to another renders what a pass built with the other renders (bit for bit,
//! for each field: the shadow-map size, the F′ table size, the shadow filter), with two lights
//! (two light slots); only what a change affects runs again (the plan says `set_quality: …`)
//! and is reallocated; a bad quality is an error and changes nothing.

use crepuscular::Error;
use crepuscular::gpu::GpuContext;
use crepuscular::scene::{Camera, Medium, PointLight, SpotLight};
use crepuscular::volumetric::{
    Decision, HybridEdges, Light, Method, Occluder, Scale, ShadowFilter, Stage, StepPlacement,
    Upsample, VolumetricFrame, VolumetricPlan, VolumetricQuality, VolumetricShadowConfig,
    VolumetricShadowPass, VolumetricTargets,
};
use crepuscular_dev::render::{insert_meshes, render_depth};
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::{
    color_target, context_with_float32_blending, read_texels, record_clear,
};
use glam::Vec3;

const SIZE: (u32, u32) = (64, 48);

fn context() -> Option<GpuContext> {
    GpuContext::for_tests()?;
    Some(context_with_float32_blending().expect("a device"))
}

fn quality_a() -> VolumetricQuality {
    VolumetricQuality {
        shadow_map_size: 32,
        f_prime_size: (16, 16),
        shadow_filter: ShadowFilter::Pcf,
        hybrid_edges: HybridEdges::Clipped,
    }
}

fn quality_b() -> VolumetricQuality {
    VolumetricQuality {
        shadow_map_size: 128,
        f_prime_size: (256, 512),
        shadow_filter: ShadowFilter::Vsm {
            bleed_reduction: 0.2,
        },
        hybrid_edges: HybridEdges::Aprons,
    }
}

/// Two lights: a point light above the sphere and a spotlight aimed at it.
fn lights() -> Vec<Light<'static>> {
    let position = Vec3::new(-2.5, 4.0, 1.5);
    vec![
        Light::Point(PointLight {
            position: Vec3::new(2.0, 5.0, 1.0),
            intensity: Vec3::splat(40.0),
        }),
        Light::Spot {
            light: SpotLight {
                position,
                direction: Vec3::new(0.0, 0.5, 0.0) - position,
                up: Vec3::Z,
                fov_deg: 50.0,
                intensity: Vec3::new(30.0, 20.0, 10.0),
                falloff: None,
            },
            texture: None,
            lit_steps: 32,
            placement: StepPlacement::Uniform,
        },
    ]
}

struct Setup {
    ctx: GpuContext,
    camera: Camera,
    pass: VolumetricShadowPass,
    occluders: Vec<Occluder>,
    depth: wgpu::Texture,
}

fn setup(quality: VolumetricQuality) -> Option<Setup> {
    let ctx = context()?;
    let (camera, meshes) = test_sphere_scene();
    let config = VolumetricShadowConfig {
        color_format: wgpu::TextureFormat::Rgba32Float,
        ..Default::default()
    }
    .with_quality(quality);
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config).expect("new");
    let (occluders, triangles) = insert_meshes(&mut pass, &ctx.device, &meshes);
    let depth = render_depth(&ctx, &camera, &triangles, SIZE);
    Some(Setup {
        ctx,
        camera,
        pass,
        occluders,
        depth,
    })
}

impl Setup {
    /// Prepares and records the two lights over a cleared colour target: the plan and the
    /// target's texels.
    fn render(&mut self, method: Method) -> (VolumetricPlan, Vec<f32>) {
        let lights = lights();
        let frame = VolumetricFrame {
            camera: self.camera.into(),
            lights: lights.as_slice().into(),
            medium: Medium { beta: 0.06 },
            occluders: &self.occluders,
            method,
            scale: Scale::Half,
            upsample: Upsample::default(),
            size: SIZE,
        };
        let ctx = &self.ctx;
        let plan = self
            .pass
            .prepare(&ctx.device, &ctx.queue, &frame)
            .expect("prepare");
        let color = color_target(ctx, "colour", SIZE, wgpu::TextureFormat::Rgba32Float);
        let (depth_view, color_view) = (
            self.depth.create_view(&Default::default()),
            color.create_view(&Default::default()),
        );
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        record_clear(&mut encoder, &color_view, [0.3, 0.2, 0.1, 1.0]);
        self.pass
            .record(
                &mut encoder,
                &VolumetricTargets {
                    depth: &depth_view,
                    color: &color_view,
                },
            )
            .expect("record");
        ctx.queue.submit([encoder.finish()]);
        let texels = read_texels(ctx, &color);
        assert!(
            texels.iter().all(|v| v.is_finite()),
            "a texel is not finite"
        );
        (plan, texels)
    }

    fn set(&mut self, quality: VolumetricQuality) {
        let ctx = &self.ctx;
        self.pass
            .set_quality(&ctx.device, &ctx.queue, quality)
            .expect("set_quality");
        assert_eq!(self.pass.config().quality(), quality);
    }
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .fold(0.0f32, |m, (p, q)| m.max((p - q).abs()))
}

/// How many texels (of four channels) differ.
fn texels_differing(a: &[f32], b: &[f32]) -> usize {
    a.chunks(4).zip(b.chunks(4)).filter(|(p, q)| p != q).count()
}

const HYBRID: Method = Method::Hybrid { steps: 16 };

/// For each field alone, and for all four: built with A, rendered, moved to B and rendered
/// is bit-identical to built with B and rendered; and moved back to A, to A. Both lights
/// (both slots) are in every frame.
#[test]
fn a_pass_moved_to_a_quality_renders_what_a_pass_built_with_it_renders() {
    let (a, b) = (quality_a(), quality_b());
    let cases = [
        (
            "shadow_map_size",
            VolumetricQuality {
                shadow_map_size: b.shadow_map_size,
                ..a
            },
        ),
        (
            "f_prime_size",
            VolumetricQuality {
                f_prime_size: b.f_prime_size,
                ..a
            },
        ),
        (
            "shadow_filter",
            VolumetricQuality {
                shadow_filter: b.shadow_filter,
                ..a
            },
        ),
        (
            "hybrid_edges",
            VolumetricQuality {
                hybrid_edges: b.hybrid_edges,
                ..a
            },
        ),
        ("all four", b),
    ];
    for method in [HYBRID, Method::LightVolume] {
        let Some(mut moved) = setup(a) else {
            return;
        };
        let (_, at_a) = moved.render(method);
        for (name, to) in cases {
            moved.set(to);
            let (plan, after) = moved.render(method);
            assert_eq!(plan.lights.len(), 2);
            assert_eq!(moved.pass.light_slots(), 2);
            let mut built = setup(to).expect("a device");
            let (_, at_to) = built.render(method);
            // The largest colour channel (alpha is 1 throughout).
            let scale = at_to
                .chunks(4)
                .fold(0.0f32, |m, t| m.max(t[0]).max(t[1]).max(t[2]));
            let quality_matters = max_diff(&at_a, &at_to);
            let d = max_diff(&at_to, &after);
            println!(
                "{method:?}, {name}: max |built − moved| = {d:e}; A vs this quality differ by up to {quality_matters:.3e} in {} texels (colour max {scale:.3})",
                texels_differing(&at_a, &at_to)
            );
            assert!(scale > 0.1);
            assert_eq!(after, at_to, "{method:?}, {name}: moved differs from built");
            if method == HYBRID || !matches!(name, "shadow_filter" | "hybrid_edges") {
                // The light volume reads distances, not the filter, and has no shadow volumes.
                assert!(
                    quality_matters > 1e-4 * scale,
                    "{method:?}, {name}: the field must change the image"
                );
            }
            moved.set(a);
            let (_, back) = moved.render(method);
            assert_eq!(back, at_a, "{method:?}, {name}: back at A differs from A");
        }
    }
}

fn reason(plan: &VolumetricPlan, light: usize, stage: Stage) -> &str {
    plan.lights[light].reason(stage)
}

fn decision(plan: &VolumetricPlan, light: usize, stage: Stage) -> Decision {
    plan.lights[light].decision(stage)
}

/// Each field alone: the stages it affects run again in both slots, with `set_quality: …` in
/// their reasons, and nothing else does; only the affected textures are new.
#[test]
fn only_what_a_quality_change_affects_runs_again() {
    use Decision::{Reuse, Run, Skip};
    let Some(mut s) = setup(quality_a()) else {
        return;
    };
    s.render(HYBRID);
    let (plan, _) = s.render(HYBRID);
    for k in 0..2 {
        assert_eq!(decision(&plan, k, Stage::ShadowMap), Reuse);
        assert_eq!(decision(&plan, k, Stage::FPrimeTable), Reuse);
        assert_eq!(decision(&plan, k, Stage::Moments), Skip);
    }
    let map = s.pass.shadow_map_texture().expect("map").clone();
    let table = s.pass.f_prime_texture().expect("table").clone();
    let mut q = quality_a();

    // The F′ size: the tables again, the shadow maps kept.
    q.f_prime_size = (64, 128);
    s.set(q);
    let (plan, _) = s.render(HYBRID);
    println!("F′ size:\n{plan}");
    for k in 0..2 {
        assert_eq!(decision(&plan, k, Stage::FPrimeTable), Run);
        assert!(
            reason(&plan, k, Stage::FPrimeTable).contains("set_quality: F′ table 16×16 → 64×128"),
            "{}",
            reason(&plan, k, Stage::FPrimeTable)
        );
        assert_eq!(decision(&plan, k, Stage::ShadowMap), Reuse);
        assert_eq!(decision(&plan, k, Stage::ShadowVolumes), Run);
    }
    assert_eq!(s.pass.shadow_map_texture(), Some(&map));
    let resized = s.pass.f_prime_texture().expect("table").clone();
    assert_ne!(resized, table);
    assert_eq!((resized.width(), resized.height()), (64, 128));
    let (plan, _) = s.render(HYBRID);
    assert_eq!(decision(&plan, 1, Stage::FPrimeTable), Reuse);
    assert_eq!(s.pass.f_prime_texture(), Some(&resized));

    // The filter: moments of the kept shadow maps, the march for the new filter.
    q.shadow_filter = ShadowFilter::Vsm {
        bleed_reduction: 0.2,
    };
    s.set(q);
    let (plan, _) = s.render(HYBRID);
    println!("filter:\n{plan}");
    for k in 0..2 {
        assert_eq!(decision(&plan, k, Stage::ShadowMap), Reuse);
        assert_eq!(decision(&plan, k, Stage::FPrimeTable), Reuse);
        assert_eq!(decision(&plan, k, Stage::Moments), Run);
        assert!(
            reason(&plan, k, Stage::Moments).contains("set_quality: shadow filter Pcf → Vsm"),
            "{}",
            reason(&plan, k, Stage::Moments)
        );
        assert!(reason(&plan, k, Stage::Scattering).contains("set_quality: shadow filter"));
    }
    assert_eq!(s.pass.shadow_map_texture(), Some(&map));
    assert!(
        s.pass
            .built_pipelines()
            .iter()
            .any(|p| p.ends_with("[vsm]"))
    );
    // The moments are kept from then on.
    let (plan, _) = s.render(HYBRID);
    assert_eq!(decision(&plan, 0, Stage::Moments), Reuse);
    assert!(!reason(&plan, 0, Stage::Scattering).contains("set_quality"));

    // The hybrid's edges: its shadow volumes again, with aprons; maps and tables kept.
    q.hybrid_edges = HybridEdges::Aprons;
    s.set(q);
    let (plan, _) = s.render(HYBRID);
    println!("hybrid edges:\n{plan}");
    for k in 0..2 {
        assert_eq!(decision(&plan, k, Stage::ShadowMap), Reuse);
        assert_eq!(decision(&plan, k, Stage::FPrimeTable), Reuse);
        let why = reason(&plan, k, Stage::ShadowVolumes);
        assert!(
            why.contains("aprons of") && why.contains("set_quality: hybrid edges Clipped → Aprons"),
            "{why}"
        );
    }
    assert_eq!(s.pass.shadow_map_texture(), Some(&map));
    let (plan, _) = s.render(HYBRID);
    assert!(reason(&plan, 0, Stage::ShadowVolumes).contains("reused"));

    // The map size: the shadow maps (and moments) reallocated and rendered, the tables kept.
    q.shadow_map_size = 64;
    s.set(q);
    let (plan, _) = s.render(HYBRID);
    println!("map size:\n{plan}");
    for k in 0..2 {
        assert_eq!(decision(&plan, k, Stage::ShadowMap), Run);
        assert!(
            reason(&plan, k, Stage::ShadowMap).contains("set_quality: shadow map 32² → 64²"),
            "{}",
            reason(&plan, k, Stage::ShadowMap)
        );
        assert_eq!(decision(&plan, k, Stage::Moments), Run);
        assert_eq!(decision(&plan, k, Stage::FPrimeTable), Reuse);
    }
    let big = s.pass.shadow_map_texture().expect("map");
    assert_eq!(big.width(), 64);
    assert_eq!(s.pass.moments_texture().expect("moments").width(), 64);
    assert_eq!(s.pass.f_prime_texture(), Some(&resized));

    // Two changes before one frame: the reasons say what changed since the last frame.
    s.set(VolumetricQuality {
        shadow_map_size: 128,
        ..q
    });
    s.set(VolumetricQuality {
        shadow_map_size: 256,
        ..q
    });
    let (plan, _) = s.render(HYBRID);
    assert!(reason(&plan, 1, Stage::ShadowMap).contains("shadow map 64² → 256²"));
    q.shadow_map_size = 256;

    // There and back before a frame, or the same quality again: nothing runs again.
    s.set(VolumetricQuality {
        f_prime_size: (32, 32),
        ..q
    });
    s.set(q);
    s.set(q);
    let (plan, _) = s.render(HYBRID);
    for k in 0..2 {
        for stage in [Stage::ShadowMap, Stage::Moments, Stage::FPrimeTable] {
            assert_eq!(decision(&plan, k, stage), Reuse, "{stage:?}");
        }
    }
    assert!(!format!("{plan}").contains("set_quality"), "{plan}");
}

/// A light slot that a frame leaves unused says what changed when it is next used.
#[test]
fn an_unused_slot_says_what_changed_when_it_is_used_again() {
    let Some(mut s) = setup(quality_a()) else {
        return;
    };
    s.render(HYBRID);
    let lights = lights();
    let one = VolumetricFrame {
        camera: s.camera.into(),
        lights: lights[..1].into(),
        medium: Medium { beta: 0.06 },
        occluders: &s.occluders,
        method: HYBRID,
        scale: Scale::Half,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let q = VolumetricQuality {
        shadow_map_size: 64,
        ..quality_a()
    };
    s.pass.set_quality(&s.ctx.device, &s.ctx.queue, q).unwrap();
    let plan = s.pass.prepare(&s.ctx.device, &s.ctx.queue, &one).unwrap();
    assert!(plan.reason(Stage::ShadowMap).contains("set_quality"));
    let (plan, _) = s.render(HYBRID);
    assert_eq!(decision(&plan, 0, Stage::ShadowMap), Decision::Reuse);
    assert_eq!(decision(&plan, 1, Stage::ShadowMap), Decision::Run);
    assert!(reason(&plan, 1, Stage::ShadowMap).contains("set_quality: shadow map 32² → 64²"));
}

#[test]
fn a_bad_quality_is_an_error_and_changes_nothing() {
    let Some(mut s) = setup(quality_a()) else {
        return;
    };
    let (_, before) = s.render(HYBRID);
    let a = quality_a();
    let bad = [
        VolumetricQuality {
            shadow_map_size: 8,
            ..a
        },
        VolumetricQuality {
            shadow_map_size: 8192,
            ..a
        },
        VolumetricQuality {
            f_prime_size: (1, 16),
            ..a
        },
        VolumetricQuality {
            f_prime_size: (16, 5000),
            ..a
        },
        VolumetricQuality {
            shadow_filter: ShadowFilter::Vsm {
                bleed_reduction: 1.0,
            },
            ..a
        },
        VolumetricQuality {
            shadow_filter: ShadowFilter::Vsm {
                bleed_reduction: f32::NAN,
            },
            ..a
        },
    ];
    let map = s.pass.shadow_map_texture().expect("map").clone();
    for q in bad {
        let e = s.pass.set_quality(&s.ctx.device, &s.ctx.queue, q);
        assert!(
            matches!(e, Err(Error::InvalidArgument { .. })),
            "{q:?}: {e:?}"
        );
        assert_eq!(s.pass.config().quality(), a);
    }
    assert_eq!(s.pass.shadow_map_texture(), Some(&map));
    let (plan, after) = s.render(HYBRID);
    for k in 0..2 {
        assert_eq!(decision(&plan, k, Stage::ShadowMap), Decision::Reuse);
        assert_eq!(decision(&plan, k, Stage::FPrimeTable), Decision::Reuse);
    }
    assert_eq!(before, after);
}

/// A frame prepared before `set_quality` must be prepared again: `record` says so.
#[test]
fn a_frame_prepared_before_set_quality_is_not_recorded() {
    let Some(mut s) = setup(quality_a()) else {
        return;
    };
    s.render(HYBRID);
    let lights = lights();
    let frame = VolumetricFrame {
        camera: s.camera.into(),
        lights: lights.as_slice().into(),
        medium: Medium { beta: 0.06 },
        occluders: &s.occluders,
        method: HYBRID,
        scale: Scale::Half,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let (device, queue) = (&s.ctx.device, &s.ctx.queue);
    s.pass.prepare(device, queue, &frame).unwrap();
    s.pass
        .set_quality(
            device,
            queue,
            VolumetricQuality {
                shadow_map_size: 64,
                ..quality_a()
            },
        )
        .unwrap();
    let color = color_target(&s.ctx, "colour", SIZE, wgpu::TextureFormat::Rgba32Float);
    let (depth_view, color_view) = (
        s.depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let mut encoder = device.create_command_encoder(&Default::default());
    let e = s.pass.record(
        &mut encoder,
        &VolumetricTargets {
            depth: &depth_view,
            color: &color_view,
        },
    );
    assert!(
        matches!(e, Err(Error::InvalidArgument { name: "record", .. })),
        "{e:?}"
    );
}
