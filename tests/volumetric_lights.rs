//! Several lights in one `VolumetricShadowPass` (issue 13, "Lights"): 1, 4 and 16 lights in one
//! frame give the sum of the lights rendered alone (the colour attenuated once), and the sum of
//! the single-light exact references (`reference::render_inscatter` for point lights,
//! `reference::render_spot_inscatter` for spotlights); the plan leaves out a light that cannot
//! reach the view and says so; an empty list attenuates only; NaN in a light and too many
//! lights are errors. Small images (64×48), Rgba32Float targets (`FLOAT32_BLENDABLE`), so the
//! sums are not rounded to f16.

use crepuscular::gpu::GpuContext;
use crepuscular::reference::{
    ReferenceOptions, SpotScene, SunScene, VolumetricScene, render_inscatter,
    render_spot_inscatter, render_sun_inscatter,
};
use crepuscular::scene::{Camera, ConeFalloff, Medium, PointLight, SpotLight};
use crepuscular::volumetric::{
    Decision, Light, Lights, MAX_LIGHTS, Method, Occluder, Scale, ScatteringKind, Stage,
    StepPlacement, Upsample, VolumetricFrame, VolumetricPlan, VolumetricShadowConfig,
    VolumetricShadowPass, VolumetricTargets,
};
use crepuscular_dev::metrics::relative_rmse_mae;
use crepuscular_dev::render::{insert_meshes, render_depth};
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::{
    color_target, context_with_float32_blending, read_texels, record_clear,
};
use glam::Vec3;

const SIZE: (u32, u32) = (64, 48);
const BETA: f32 = 0.06;
/// What the colour target holds before the pass: a surface colour, attenuated once.
const CLEAR: [f64; 4] = [0.3, 0.2, 0.1, 1.0];

fn context() -> Option<GpuContext> {
    GpuContext::for_tests()?;
    let ctx = context_with_float32_blending().expect("a device");
    assert!(
        ctx.device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE),
        "these tests blend into Rgba32Float"
    );
    Some(ctx)
}

fn spot(position: Vec3, target: Vec3, fov_deg: f32, intensity: Vec3) -> SpotLight {
    let direction = target - position;
    SpotLight {
        position,
        direction,
        up: if direction.normalize().z.abs() > 0.9 {
            Vec3::Y
        } else {
            Vec3::Z
        },
        fov_deg,
        intensity,
        falloff: None,
    }
}

fn spot_light(light: SpotLight) -> Light<'static> {
    Light::Spot {
        light,
        texture: None,
        lit_steps: 32,
        placement: StepPlacement::Uniform,
    }
}

/// Sixteen lights that all reach the view: point lights on a ring above the sphere, and
/// spotlights aimed at it, in different colours.
fn lights16() -> Vec<Light<'static>> {
    (0..16)
        .map(|k| {
            let a = k as f32 * std::f32::consts::TAU / 16.0;
            let position = Vec3::new(3.0 * a.cos(), 4.0 + 0.25 * (k % 3) as f32, 3.0 * a.sin());
            let intensity = Vec3::new(
                6.0 + (k % 4) as f32,
                3.0 + (k % 3) as f32,
                2.0 + (k % 5) as f32,
            );
            if k % 2 == 0 {
                Light::Point(PointLight {
                    position,
                    intensity,
                })
            } else {
                spot_light(spot(position, Vec3::new(0.0, 0.5, 0.0), 50.0, intensity))
            }
        })
        .collect()
}

struct Setup {
    ctx: GpuContext,
    camera: Camera,
    pass: VolumetricShadowPass,
    occluders: Vec<Occluder>,
    triangles: Vec<[Vec3; 3]>,
    depth: wgpu::Texture,
}

fn setup(ctx: GpuContext, shadow_map_size: u32) -> Setup {
    let (camera, meshes) = test_sphere_scene();
    let config = VolumetricShadowConfig {
        color_format: wgpu::TextureFormat::Rgba32Float,
        shadow_map_size,
        f_prime_size: (512, 1024),
        ..Default::default()
    };
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
    let (occluders, triangles) = insert_meshes(&mut pass, &ctx.device, &meshes);
    let depth = render_depth(&ctx, &camera, &triangles, SIZE);
    Setup {
        ctx,
        camera,
        pass,
        occluders,
        triangles,
        depth,
    }
}

impl Setup {
    /// Prepares and records `lights` over a colour target cleared to `clear`; the plan and the
    /// target's texels (rgba f32).
    fn render(
        &mut self,
        lights: &[Light<'_>],
        method: Method,
        scale: Scale,
        clear: [f64; 4],
    ) -> (VolumetricPlan, Vec<f32>) {
        let frame = VolumetricFrame {
            camera: self.camera.into(),
            lights: lights.into(),
            medium: Medium { beta: BETA },
            occluders: &self.occluders,
            method,
            scale,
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
        record_clear(&mut encoder, &color_view, clear);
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
}

/// A frame of `lights` over the scene of `camera` and `occluders`.
fn frame_of<'a>(
    camera: Camera,
    occluders: &'a [Occluder],
    lights: Lights<'a>,
    method: Method,
    scale: Scale,
) -> VolumetricFrame<'a> {
    VolumetricFrame {
        camera: camera.into(),
        lights,
        medium: Medium { beta: BETA },
        occluders,
        method,
        scale,
        upsample: Upsample::default(),
        size: SIZE,
    }
}

/// The largest |a − b| over the rgb channels, and the largest |b|.
fn max_diff(a: &[f32], b: &[f32]) -> (f32, f32) {
    let mut diff = 0.0f32;
    let mut top = 0.0f32;
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        if k % 4 == 3 {
            continue;
        }
        diff = diff.max((x - y).abs());
        top = top.max(y.abs());
    }
    (diff, top)
}

/// 1, 4 and 16 lights in one frame against the lights rendered alone, each over a black target,
/// summed over the colour attenuated alone (an empty light list): the same image, to float
/// rounding (every light's scattering runs the same shaders on the same inputs; only the
/// blend's order of additions can differ). Then the same frame again: every light reuses its own
/// shadow map and F′ table.
#[test]
fn one_four_and_sixteen_lights_match_the_sum_of_single_light_renders() {
    let Some(ctx) = context() else {
        return;
    };
    let mut s = setup(ctx, 256);
    let all = lights16();
    let (empty_plan, attenuated) = s.render(&[], Method::Hybrid { steps: 24 }, Scale::Half, CLEAR);
    assert!(empty_plan.lights.is_empty());
    assert!(empty_plan.runs(Stage::Composite) && !empty_plan.runs(Stage::Scattering));
    assert_eq!(
        empty_plan.reason(Stage::Composite),
        "no lights: attenuation e^(−β·t) only"
    );
    // The colour is attenuated: below the clear colour wherever there is depth.
    assert!(attenuated[0] < CLEAR[0] as f32 && attenuated[0] > 0.0);
    let singles: Vec<Vec<f32>> = all
        .iter()
        .map(|l| {
            s.render(
                std::slice::from_ref(l),
                Method::Hybrid { steps: 24 },
                Scale::Half,
                [0.0; 4],
            )
            .1
        })
        .collect();
    for n in [1usize, 4, 16] {
        let lights = &all[..n];
        let (plan, got) = s.render(lights, Method::Hybrid { steps: 24 }, Scale::Half, CLEAR);
        let mut want = attenuated.clone();
        for single in &singles[..n] {
            for (w, v) in want.iter_mut().zip(single) {
                *w += v;
            }
        }
        let (diff, top) = max_diff(&got, &want);
        println!("{n} lights: max |multi − Σ single| = {diff:e} (image max {top})");
        assert!(diff <= 1e-5 * top, "{n} lights: {diff} of {top}\n{plan}");
        assert_eq!(plan.lights.len(), n);
        assert!(plan.lights.iter().all(|l| l.left_out.is_none()));
        let attenuating = plan.lights.iter().filter(|l| l.attenuates).count();
        assert_eq!(attenuating, 1, "{plan}");
        assert!(plan.lights[0].attenuates);
        for l in &plan.lights {
            // Light 0 was last rendered alone with the same slot: its shadow map is reused.
            assert_ne!(l.decision(Stage::ShadowMap), Decision::Skip, "{plan}");
            assert!(
                l.runs(Stage::ShadowVolumes) && l.runs(Stage::Scattering),
                "{plan}"
            );
            assert!(l.runs(Stage::Composite), "{plan}");
        }
        if n > 1 {
            assert!(plan.lights[1].reason(Stage::Composite).contains("added"));
        }
    }
    // The same 16 lights again: each slot reuses what it made the frame before.
    let (again, _) = s.render(&all, Method::Hybrid { steps: 24 }, Scale::Half, CLEAR);
    for l in &again.lights {
        assert_eq!(l.decision(Stage::ShadowMap), Decision::Reuse);
        assert_eq!(l.decision(Stage::FPrimeTable), Decision::Reuse);
    }
    assert_eq!(s.pass.light_slots(), 16);
    // Freeing the slots after the fourth: the next 16-light frame remakes what lights 4..16
    // hold, and lights 0..4 still reuse theirs.
    s.pass.release_light_slots(4);
    assert_eq!(s.pass.light_slots(), 4);
    let (remade, again_image) = s.render(&all, Method::Hybrid { steps: 24 }, Scale::Half, CLEAR);
    for l in &remade.lights {
        let want = if l.light < 4 {
            Decision::Reuse
        } else {
            Decision::Run
        };
        assert_eq!(l.decision(Stage::ShadowMap), want, "{remade}");
    }
    let mut want = attenuated.clone();
    for single in &singles {
        for (w, v) in want.iter_mut().zip(single) {
            *w += v;
        }
    }
    let (diff, top) = max_diff(&again_image, &want);
    assert!(diff <= 1e-5 * top, "after the release: {diff} of {top}");
    let names = s.pass.built_pipelines();
    assert!(names.iter().any(|n| n == "fs_tent") && names.iter().any(|n| n == "fs_tent[add]"));
}

/// The exact in-scattering of each light alone, summed over the lights (rgb per pixel).
fn reference_sum(s: &Setup, lights: &[Light<'_>]) -> Vec<f32> {
    let options = ReferenceOptions {
        rel_tol: 1e-6,
        threads: 0,
    };
    let medium = Medium { beta: BETA };
    let mut sum = vec![0.0f32; (SIZE.0 * SIZE.1 * 3) as usize];
    for light in lights {
        let img = match *light {
            Light::Point(light) => render_inscatter(
                &VolumetricScene {
                    camera: s.camera,
                    light,
                    medium,
                    triangles: s.triangles.clone(),
                },
                SIZE.0,
                SIZE.1,
                &options,
            ),
            Light::Spot { light, .. } => render_spot_inscatter(
                &SpotScene {
                    camera: s.camera,
                    light,
                    texture: None,
                    medium,
                    triangles: s.triangles.clone(),
                },
                SIZE.0,
                SIZE.1,
                &options,
            ),
            Light::Directional(light) => render_sun_inscatter(
                &SunScene {
                    camera: s.camera,
                    light,
                    medium,
                    triangles: s.triangles.clone(),
                },
                SIZE.0,
                SIZE.1,
                &options,
            ),
        }
        .expect("a valid scene");
        for (k, v) in img.inscatter.iter().enumerate() {
            for c in 0..3 {
                sum[3 * k + c] += v[c];
            }
        }
    }
    sum
}

/// 1, 4 and 16 lights (point lights and spotlights) in one frame at full resolution over a
/// black target against the sum of their exact single-light references. Relative RMSE ≤ 0.01
/// and MAE ≤ 0.002 (relative to the image mean; measured on lavapipe: RMSE 0.0038, 0.0015 and
/// 0.0005 for 1, 4 and 16 lights, MAE 1e-4): the remaining error is the shadow map's
/// resolution at shadow edges, the F′ table and the steps, per light.
#[test]
fn one_four_and_sixteen_lights_match_the_sum_of_exact_references() {
    let Some(ctx) = context() else {
        return;
    };
    let mut s = setup(ctx, 512);
    let all = lights16();
    for n in [1usize, 4, 16] {
        let lights = &all[..n];
        let (plan, got) = s.render(lights, Method::Hybrid { steps: 128 }, Scale::Full, [0.0; 4]);
        let got: Vec<f32> = got
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect();
        let want = reference_sum(&s, lights);
        let (rmse, mae) = relative_rmse_mae(&got, &want);
        println!("{n} lights vs Σ exact references: rel RMSE {rmse:.4} MAE {mae:.4}");
        assert_eq!(plan.lights.len(), n);
        assert!(
            rmse <= 0.01 && mae <= 0.002,
            "{n} lights: RMSE {rmse}, MAE {mae}"
        );
        // The image is not dark: the comparison means something.
        let mean = want.iter().map(|v| f64::from(*v)).sum::<f64>() / want.len() as f64;
        assert!(mean > 1e-3, "{n} lights: mean in-scattering {mean}");
    }
}

/// A spotlight aimed away from the view is left out (the plan says why, none of its stages
/// runs), and the frame is that of the other light alone, attenuated once even though the
/// light left out comes first. A point light so far that its largest contribution is below
/// `min_radiance` is left out too.
#[test]
fn lights_that_cannot_reach_the_view_are_left_out() {
    let Some(ctx) = context() else {
        return;
    };
    let mut s = setup(ctx, 256);
    let away = spot_light(spot(
        Vec3::new(0.0, 3.0, 12.0),
        Vec3::new(0.0, 3.0, 30.0),
        30.0,
        Vec3::splat(50.0),
    ));
    let lit = Light::Point(PointLight {
        position: Vec3::new(2.0, 5.0, 1.0),
        intensity: Vec3::splat(40.0),
    });
    let method = Method::Hybrid { steps: 24 };
    let (alone_plan, alone) = s.render(&[lit], method, Scale::Half, CLEAR);
    let (plan, got) = s.render(&[away, lit], method, Scale::Half, CLEAR);
    println!("{plan}");
    let l0 = &plan.lights[0];
    assert_eq!(
        l0.left_out.as_deref(),
        Some("the spotlight's frustum misses the view")
    );
    assert!(
        l0.stages.iter().all(|st| st.decision == Decision::Skip),
        "{plan}"
    );
    assert!(!l0.attenuates && plan.lights[1].attenuates);
    assert!(plan.lights[1].left_out.is_none());
    assert!(format!("{plan}").contains("left out: the spotlight's frustum misses the view"));
    let (diff, top) = max_diff(&got, &alone);
    assert!(diff <= 1e-6 * top, "{diff} of {top}\n{alone_plan}\n{plan}");

    // Only the light left out: the colour is attenuated once, nothing added.
    let (only, attenuated) = s.render(&[away, away], method, Scale::Half, CLEAR);
    assert!(only.lights[0].attenuates && only.lights[0].runs(Stage::Composite));
    assert!(!only.lights[1].runs(Stage::Composite));
    let (_, none) = s.render(&[], method, Scale::Half, CLEAR);
    let (diff, _) = max_diff(&attenuated, &none);
    assert_eq!(diff, 0.0);

    // min_radiance: a faint far light is left out, the bright one is not.
    let ctx = context().unwrap();
    let mut s = setup(ctx, 256);
    let config = VolumetricShadowConfig {
        min_radiance: 1e-3,
        ..*s.pass.config()
    };
    s.pass = VolumetricShadowPass::new(&s.ctx.device, &config).unwrap();
    s.occluders.clear();
    let faint = Light::Point(PointLight {
        position: Vec3::new(0.0, 60.0, -80.0),
        intensity: Vec3::splat(1e-3),
    });
    let (plan, _) = s.render(&[faint, lit], method, Scale::Half, CLEAR);
    assert!(
        plan.lights[0]
            .left_out
            .as_deref()
            .is_some_and(|r| r.contains("min_radiance")),
        "{plan}"
    );
    assert!(plan.lights[1].left_out.is_none() && plan.lights[1].attenuates);
}

/// Bad lights are errors naming the light, never panics: NaN in a position, an intensity or a
/// spotlight's direction, and more than `MAX_LIGHTS` lights.
#[test]
fn a_nan_light_and_too_many_lights_are_errors() {
    let Some(ctx) = context() else {
        return;
    };
    let mut s = setup(ctx, 64);
    let mut pass = std::mem::replace(
        &mut s.pass,
        VolumetricShadowPass::new(&s.ctx.device, &VolumetricShadowConfig::default()).unwrap(),
    );
    let good = Light::Point(PointLight {
        position: Vec3::new(2.0, 5.0, 1.0),
        intensity: Vec3::splat(40.0),
    });
    let nan_position = Light::Point(PointLight {
        position: Vec3::new(f32::NAN, 5.0, 1.0),
        intensity: Vec3::splat(40.0),
    });
    let nan_intensity = Light::Point(PointLight {
        position: Vec3::new(2.0, 5.0, 1.0),
        intensity: Vec3::new(1.0, f32::NAN, 1.0),
    });
    let nan_spot = spot_light(spot(
        Vec3::new(2.0, 5.0, 1.0),
        Vec3::new(f32::NAN, 0.0, 0.0),
        40.0,
        Vec3::ONE,
    ));
    for bad in [nan_position, nan_intensity, nan_spot] {
        let lights = [good, good, bad];
        let frame = frame_of(
            s.camera,
            &s.occluders,
            (&lights).into(),
            Method::Hybrid { steps: 8 },
            Scale::Half,
        );
        let err = pass
            .prepare(&s.ctx.device, &s.ctx.queue, &frame)
            .expect_err("NaN in a light");
        let text = err.to_string();
        assert!(text.contains("light 2"), "{text}");
        // Nothing was prepared: record is an error too, not a stale frame.
        let mut encoder = s.ctx.device.create_command_encoder(&Default::default());
        let color = color_target(&s.ctx, "c", SIZE, wgpu::TextureFormat::Rgba32Float);
        let (dv, cv) = (
            s.depth.create_view(&Default::default()),
            color.create_view(&Default::default()),
        );
        assert!(
            pass.record(
                &mut encoder,
                &VolumetricTargets {
                    depth: &dv,
                    color: &cv
                }
            )
            .is_err()
        );
    }
    let many = vec![good; MAX_LIGHTS + 1];
    let frame = frame_of(
        s.camera,
        &s.occluders,
        (&many).into(),
        Method::Hybrid { steps: 8 },
        Scale::Half,
    );
    let err = pass
        .prepare(&s.ctx.device, &s.ctx.queue, &frame)
        .expect_err("too many lights");
    assert!(err.to_string().contains("at most 64 lights"), "{err}");
    let most = vec![good; MAX_LIGHTS];
    let frame = frame_of(
        s.camera,
        &s.occluders,
        (&most).into(),
        Method::Hybrid { steps: 8 },
        Scale::Half,
    );
    let plan = pass
        .prepare(&s.ctx.device, &s.ctx.queue, &frame)
        .expect("64 lights");
    assert_eq!(plan.lights.len(), MAX_LIGHTS);
    // What is not a light's own is not blamed on one.
    let stale = [Occluder {
        mesh: s.occluders[0].mesh,
        transform: glam::Mat4::from_scale(Vec3::splat(f32::NAN)),
    }];
    let lights = [good, good];
    let frame = VolumetricFrame {
        occluders: &stale,
        ..frame_of(
            s.camera,
            &s.occluders,
            (&lights).into(),
            Method::Hybrid { steps: 8 },
            Scale::Half,
        )
    };
    let err = pass
        .prepare(&s.ctx.device, &s.ctx.queue, &frame)
        .expect_err("a NaN transform");
    assert!(!err.to_string().contains("light 0"), "{err}");
}

/// The test spotlight with a cone falloff: 50° frustum aimed at the sphere, full intensity
/// within 8° of the axis, none beyond 22°.
fn falloff_spot() -> SpotLight {
    SpotLight {
        falloff: Some(ConeFalloff {
            inner_deg: 8.0,
            outer_deg: 22.0,
        }),
        ..spot(
            Vec3::new(2.5, 5.0, 1.5),
            Vec3::new(0.0, 1.0, 0.0),
            50.0,
            Vec3::new(60.0, 40.0, 30.0),
        )
    }
}

/// A spotlight with a cone falloff against the exact reference (`render_spot_inscatter`, whose
/// quadrature includes the falloff, with the cone crossings as breakpoints), marched like a
/// textured spotlight by the hybrid and by brute force. The falloff changes the image by far
/// more than the error. `Method::Auto` falls back to the hybrid and says why;
/// `Method::LightVolume` integrates the falloff in its per-ray table.
#[test]
fn spotlight_cone_falloff_matches_the_exact_reference() {
    let Some(ctx) = context() else {
        return;
    };
    let mut s = setup(ctx, 512);
    let light = falloff_spot();
    let lit = |steps| Light::Spot {
        light,
        texture: None,
        lit_steps: steps,
        placement: StepPlacement::Uniform,
    };
    let want = reference_sum(&s, &[lit(64)]);
    let plain = reference_sum(
        &s,
        &[spot_light(SpotLight {
            falloff: None,
            ..light
        })],
    );
    let (effect, _) = relative_rmse_mae(&plain, &want);
    for method in [
        Method::Hybrid { steps: 128 },
        Method::BruteForce { steps: 512 },
    ] {
        let (plan, got) = s.render(&[lit(128)], method, Scale::Full, [0.0; 4]);
        let got: Vec<f32> = got
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect();
        let (rmse, mae) = relative_rmse_mae(&got, &want);
        println!(
            "cone falloff, {method:?}: rel RMSE {rmse:.4} MAE {mae:.4} (the falloff itself: {effect:.3})"
        );
        assert!(plan.runs(Stage::Scattering));
        assert!(
            rmse <= 0.02 && mae <= 0.01,
            "{method:?}: RMSE {rmse}, MAE {mae}"
        );
        assert!(
            rmse < 0.1 * effect,
            "{method:?}: {rmse} vs the falloff's {effect}"
        );
    }
    let (plan, _) = s.render(
        &[lit(32)],
        Method::Auto { steps: 40 },
        Scale::Half,
        [0.0; 4],
    );
    assert_eq!(
        plan.scattering,
        ScatteringKind::Hybrid { steps: 40 },
        "{plan}"
    );
    assert!(format!("{plan}").contains("cone falloff"), "{plan}");
    // The light volume integrates the falloff per ray (its table cuts at the two cones).
    let (plan, got) = s.render(&[lit(32)], Method::LightVolume, Scale::Full, [0.0; 4]);
    assert_eq!(plan.scattering, ScatteringKind::LightVolume, "{plan}");
    let got: Vec<f32> = got
        .chunks_exact(4)
        .flat_map(|c| [c[0], c[1], c[2]])
        .collect();
    let (rmse, mae) = relative_rmse_mae(&got, &want);
    println!("cone falloff, LightVolume (32 steps): rel RMSE {rmse:.4} MAE {mae:.4}");
    assert!(
        rmse <= 0.02 && mae <= 0.01,
        "LightVolume: RMSE {rmse}, MAE {mae}"
    );
    // A bad falloff is an error, not a NaN.
    for (inner_deg, outer_deg) in [(20.0, 10.0), (-1.0, 10.0), (10.0, 90.0), (f32::NAN, 10.0)] {
        let bad = [Light::Spot {
            light: SpotLight {
                falloff: Some(ConeFalloff {
                    inner_deg,
                    outer_deg,
                }),
                ..light
            },
            texture: None,
            lit_steps: 8,
            placement: StepPlacement::Uniform,
        }];
        let frame = frame_of(
            s.camera,
            &s.occluders,
            (&bad).into(),
            Method::Hybrid { steps: 8 },
            Scale::Half,
        );
        assert!(
            s.pass.prepare(&s.ctx.device, &s.ctx.queue, &frame).is_err(),
            "falloff {inner_deg}, {outer_deg}"
        );
    }
}

/// The reference's falloff path against its untextured exact path: a falloff whose inner cone
/// holds the whole frustum (inner 40° > the 50° frustum's half-diagonal, 33.4°) weighs every
/// point 1, so the quadrature with its cone breakpoints must give the analytic result.
#[test]
fn a_falloff_wider_than_the_frustum_changes_nothing_in_the_reference() {
    let (camera, meshes) = test_sphere_scene();
    let triangles: Vec<[Vec3; 3]> = meshes
        .iter()
        .flat_map(|(m, t)| m.world_triangles(t))
        .collect();
    let light = falloff_spot();
    let wide = SpotLight {
        falloff: Some(ConeFalloff {
            inner_deg: 40.0,
            outer_deg: 60.0,
        }),
        ..light
    };
    let options = ReferenceOptions {
        rel_tol: 1e-9,
        threads: 0,
    };
    let render = |light: SpotLight| {
        render_spot_inscatter(
            &SpotScene {
                camera,
                light,
                texture: None,
                medium: Medium { beta: BETA },
                triangles: triangles.clone(),
            },
            32,
            24,
            &options,
        )
        .unwrap()
    };
    let a = render(wide);
    let b = render(SpotLight {
        falloff: None,
        ..light
    });
    let mut worst = 0.0f32;
    let mut top = 0.0f32;
    for (x, y) in a.inscatter.iter().zip(&b.inscatter) {
        worst = worst.max((*x - *y).abs().max_element());
        top = top.max(y.max_element());
    }
    println!("wide falloff vs none: max difference {worst:e} of {top}");
    assert!(top > 0.0 && worst <= 1e-6 * top, "{worst} of {top}");
}
