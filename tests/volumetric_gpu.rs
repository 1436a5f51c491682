//! `VolumetricShadowPass` on the GPU (lavapipe in CI): every stage against its CPU twin, the plan
//! for each kind of frame, and the error paths.

use crepuscular::gpu::{GpuContext, create_light_texture};
use crepuscular::scene::{Camera, ConeFalloff, LightTexture, Medium, Mesh, PointLight, SpotLight};
use crepuscular::volumetric::cpu::{self, CompositeMode, MarchInputs};
use crepuscular::volumetric::{
    Decision, HybridEdges, Light, Method, Occluder, Scale, ScatteringKind, ShadowFilter, Stage,
    StepPlacement, Upsample, VolumetricFrame, VolumetricShadowConfig, VolumetricShadowPass,
    VolumetricTargets,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::render::render_depth;
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::{cleared_target, read_texels};
use glam::{Mat4, Vec3};

const SIZE: (u32, u32) = (96, 64);

struct Fixture {
    camera: Camera,
    occluders: Vec<Occluder>,
    triangles: Vec<[Vec3; 3]>,
    depth: wgpu::Texture,
}

fn fixture(ctx: &GpuContext, config: &VolumetricShadowConfig) -> (VolumetricShadowPass, Fixture) {
    let (camera, meshes) = test_sphere_scene();
    let mut pass = VolumetricShadowPass::new(&ctx.device, config).expect("pass");
    let mut occluders = Vec::new();
    let mut triangles = Vec::new();
    for (mesh, transform) in &meshes {
        occluders.push(Occluder {
            mesh: pass.insert_mesh(&ctx.device, mesh),
            transform: *transform,
        });
        triangles.extend(mesh.world_triangles(transform));
    }
    let depth = render_depth(ctx, &camera, &triangles, SIZE);
    (
        pass,
        Fixture {
            camera,
            occluders,
            triangles,
            depth,
        },
    )
}

fn light() -> PointLight {
    PointLight {
        position: Vec3::new(2.0, 5.0, 1.0),
        intensity: Vec3::new(40.0, 30.0, 20.0),
    }
}

fn frame<'a>(
    f: &'a Fixture,
    method: Method,
    scale: Scale,
    upsample: Upsample,
) -> VolumetricFrame<'a> {
    VolumetricFrame {
        camera: f.camera.into(),
        lights: light().into(),
        medium: Medium { beta: 0.05 },
        occluders: &f.occluders,
        method,
        scale,
        upsample,
        size: SIZE,
    }
}

/// prepare + record + submit; returns the plan and the colour target.
fn run(
    ctx: &GpuContext,
    pass: &mut VolumetricShadowPass,
    f: &Fixture,
    frame: &VolumetricFrame<'_>,
    background: f64,
) -> (crepuscular::volumetric::VolumetricPlan, wgpu::Texture) {
    pass_frame(
        ctx,
        pass,
        frame,
        &f.depth,
        [background, background, background, 1.0],
    )
}

fn rgba(v: &[f32]) -> Vec<[f32; 4]> {
    v.chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect()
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

#[test]
fn every_stage_matches_its_cpu_twin() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    for edges in [HybridEdges::Clipped, HybridEdges::Aprons] {
        every_stage_matches_its_cpu_twin_on(&ctx, edges);
    }
}

/// The same on a device with `FLOAT32_BLENDABLE`, where the shadow volumes are drawn in one
/// pass, depth-tested against each texel's limit and blended into R32Float targets
/// (`shadow_volume.wgsl`'s `fs_limit` and `fs_volume_both`) instead of two discarding
/// depth-only passes.
#[test]
fn every_stage_matches_its_cpu_twin_with_blended_volumes() {
    let Some(_) = GpuContext::for_tests() else {
        return;
    };
    let ctx = crepuscular_dev::targets::context_with_float32_blending().expect("a device");
    if !ctx
        .device
        .features()
        .contains(wgpu::Features::FLOAT32_BLENDABLE)
    {
        eprintln!("skipped: the adapter has no FLOAT32_BLENDABLE");
        return;
    }
    for edges in [HybridEdges::Clipped, HybridEdges::Aprons] {
        every_stage_matches_its_cpu_twin_on(&ctx, edges);
    }
}

/// With `HybridEdges::Aprons` the polygons gain the aprons (the twin ray-casts the same
/// polygons) and the march's last stretch its second lookup (`last_stretch_visibility`).
fn every_stage_matches_its_cpu_twin_on(ctx: &GpuContext, hybrid_edges: HybridEdges) {
    let config = VolumetricShadowConfig {
        shadow_map_size: 128,
        f_prime_size: (128, 256),
        hybrid_edges,
        ..Default::default()
    };
    let (mut pass, f) = fixture(ctx, &config);
    for (scale, upsample, mode) in [
        (
            Scale::Half,
            Upsample::DepthThreshold { relative: 0.05 },
            CompositeMode::Tent,
        ),
        (
            Scale::Quarter,
            Upsample::Bilateral {
                spatial_sigma: 0.8,
                depth_sigma: 0.05,
            },
            CompositeMode::Bilateral,
        ),
        (Scale::Full, Upsample::default(), CompositeMode::Direct),
    ] {
        let fr = frame(&f, Method::Hybrid { steps: 24 }, scale, upsample);
        let (plan, color) = run(ctx, &mut pass, &f, &fr, 0.25);
        assert_eq!(plan.scattering, ScatteringKind::Hybrid { steps: 24 });
        assert_eq!(
            plan.to_string().contains("aprons of"),
            hybrid_edges == HybridEdges::Aprons,
            "{plan}"
        );
        assert_eq!(
            pass.volume_geometry().aprons > 0,
            hybrid_edges == HybridEdges::Aprons
        );
        let blended = ctx
            .device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE);
        let volume_pass = if blended {
            "volume_both"
        } else {
            "volume_near"
        };
        assert!(
            pass.built_pipelines().iter().any(|p| p == volume_pass),
            "{:?}",
            pass.built_pipelines()
        );
        let u = pass.uniforms();

        // F′: the GPU table against the f32 twin of the same formula.
        let fp_gpu = read_texels(ctx, pass.f_prime_texture().unwrap());
        let d_light = (light().position - f.camera.eye).length();
        let fp_cpu = cpu::f_prime_table(0.05, d_light, 128, 256);
        let a = agreement(&fp_gpu, &fp_cpu, 1e-4, 1e-30);
        assert!(a == 1.0, "F′ agreement {a}");

        // Shadow map: rasterised against ray-cast texel centres (every 5th texel).
        let sm = read_texels(ctx, pass.shadow_map_texture().unwrap());
        let (mut ok, mut n) = (0, 0);
        for face in 0..6 {
            for y in (0..128).step_by(5) {
                for x in (0..128).step_by(5) {
                    let want = cpu::shadow_map_texel(
                        light().position,
                        pass.shadow_near(),
                        face,
                        x,
                        y,
                        128,
                        &f.triangles,
                    );
                    let got = sm[face * 128 * 128 + (y * 128 + x) as usize];
                    n += 1;
                    // Grazing texels of the 400-unit ground quad differ by about a texel's
                    // footprint (≈ 1e-3 relative) from the exact ray cast: allow 5e-3.
                    if (got - want).abs() <= 5e-3 * want.abs() {
                        ok += 1;
                    } else if n - ok < 5 {
                        println!(
                            "shadow texel face {face} ({x}, {y}): GPU {got} vs ray-cast {want}"
                        );
                    }
                }
            }
        }
        assert!(ok as f64 / n as f64 > 0.99, "shadow map agreement {ok}/{n}");

        // Shadow-volume depths: rasterised against ray-cast.
        let (vn, vf) = pass.volume_depth_textures().unwrap();
        let (vn_gpu, vf_gpu) = (read_texels(ctx, vn), read_texels(ctx, vf));
        let scene_depth = read_texels(ctx, &f.depth);
        let (vn_cpu, vf_cpu) = cpu::volume_depths(&u, &scene_depth, pass.volume_geometry());
        let (an, af) = (
            agreement(&vn_gpu, &vn_cpu, 1e-3, 1e-6),
            agreement(&vf_gpu, &vf_cpu, 1e-3, 1e-6),
        );
        assert!(
            an > 0.97 && af > 0.97,
            "volume depth agreement: nearest {an}, farthest {af}"
        );

        // Scattering: the twin given exactly the GPU's inputs.
        let faces = pass.shadow_faces().unwrap();
        let inputs = MarchInputs {
            uniforms: &u,
            scene_depth: &scene_depth,
            f_prime: (&fp_gpu, (128, 256)),
            shadow: Some((&faces, &sm)),
            volumes: Some((&vn_gpu, &vf_gpu)),
            moments: None,
            light_texture: None,
        };
        let scatter_cpu = cpu::march(&inputs, plan.scattering);
        let scatter_gpu = rgba(&read_texels(ctx, pass.scattering_texture().unwrap()));
        let flat = |v: &[[f32; 4]]| v.iter().flatten().copied().collect::<Vec<f32>>();
        let peak = scatter_cpu.iter().map(|p| p[0]).fold(0.0f32, f32::max);
        let a = agreement(&flat(&scatter_gpu), &flat(&scatter_cpu), 2e-3, 1e-3 * peak);
        assert!(a > 0.99, "scattering agreement {a} at scale {scale:?}");

        // Composite (with the blend): the twin on the GPU's coarse image, f16 output.
        let bg = vec![[0.25f32, 0.25, 0.25, 1.0]; (SIZE.0 * SIZE.1) as usize];
        let out_cpu = cpu::composite(&u, &scene_depth, &scatter_gpu, mode, &bg);
        let out_gpu = read_texels(ctx, &color);
        let out_cpu_flat = flat(&out_cpu);
        let mut shown = 0;
        for (k, (g, c)) in out_gpu.iter().zip(&out_cpu_flat).enumerate() {
            if (g - c).abs() > 4e-3 * c.abs().max(1e-3) && shown < 6 {
                shown += 1;
                let p = k / 4;
                println!(
                    "composite pixel ({}, {}) ch {}: GPU {g} CPU {c}",
                    p as u32 % SIZE.0,
                    p as u32 / SIZE.0,
                    k % 4
                );
            }
        }
        let a = agreement(&out_gpu, &out_cpu_flat, 4e-3, 1e-3);
        assert!(a > 0.995, "composite agreement {a} at scale {scale:?}");
        println!(
            "{}: stages agree with their CPU twins at {scale:?}, {hybrid_edges:?}",
            ctx.describe()
        );
    }
}

#[test]
fn the_plan_leaves_out_what_the_frame_does_not_need() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 64,
        f_prime_size: (64, 64),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    assert!(
        pass.built_pipelines().is_empty(),
        "new() builds no pipeline"
    );

    // β = 0: nothing at all.
    let mut fr = frame(&f, Method::default(), Scale::Half, Upsample::default());
    fr.medium.beta = 0.0;
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert!(plan.records_nothing(), "{plan}");
    assert!(pass.built_pipelines().is_empty());

    // Zero intensity: attenuation only.
    let mut fr = frame(&f, Method::default(), Scale::Half, Upsample::default());
    fr.lights = PointLight {
        intensity: Vec3::ZERO,
        ..light()
    }
    .into();
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert_eq!(plan.scattering, ScatteringKind::None);
    for s in [
        Stage::ShadowMap,
        Stage::ShadowVolumes,
        Stage::FPrimeTable,
        Stage::Scattering,
        Stage::Upsample,
    ] {
        assert_eq!(plan.decision(s), Decision::Skip, "{s:?}: {plan}");
    }
    assert!(plan.runs(Stage::Composite));
    assert_eq!(pass.built_pipelines(), vec!["fs_attenuate"]);

    // No occluders: analytic scattering only, and no shadow pipelines are ever built.
    let mut fr = frame(&f, Method::default(), Scale::Half, Upsample::default());
    fr.occluders = &[];
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert_eq!(plan.scattering, ScatteringKind::Analytic);
    assert_eq!(plan.decision(Stage::ShadowMap), Decision::Skip);
    assert_eq!(plan.decision(Stage::ShadowVolumes), Decision::Skip);
    assert!(
        plan.runs(Stage::FPrimeTable) && plan.runs(Stage::Scattering) && plan.runs(Stage::Upsample)
    );
    assert_eq!(
        pass.built_pipelines(),
        vec!["build_f_prime", "fs_attenuate", "fs_tent", "march_analytic"]
    );

    // The same frame again: the F′ table is reused.
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert_eq!(plan.decision(Stage::FPrimeTable), Decision::Reuse, "{plan}");

    // Brute force: shadow map, no volumes.
    let fr = frame(
        &f,
        Method::BruteForce { steps: 16 },
        Scale::Full,
        Upsample::default(),
    );
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert_eq!(plan.scattering, ScatteringKind::BruteForce { steps: 16 });
    assert!(plan.runs(Stage::ShadowMap));
    assert_eq!(plan.decision(Stage::ShadowVolumes), Decision::Skip);
    assert_eq!(
        plan.decision(Stage::Upsample),
        Decision::Skip,
        "scale 1 needs no filter"
    );
    assert!(!pass.built_pipelines().iter().any(|n| n == "volume_near"));

    // Hybrid with nothing changed but the method: the shadow map is reused, volumes run.
    let fr = frame(
        &f,
        Method::Hybrid { steps: 16 },
        Scale::Full,
        Upsample::default(),
    );
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert_eq!(plan.decision(Stage::ShadowMap), Decision::Reuse, "{plan}");
    assert!(plan.runs(Stage::ShadowVolumes));
    assert!(!plan.eye_in_shadow);
    assert!(plan.volume_triangles > 0);

    // The light moved: the shadow map and the F′ table are redone.
    let mut fr = frame(
        &f,
        Method::Hybrid { steps: 16 },
        Scale::Full,
        Upsample::default(),
    );
    fr.lights = PointLight {
        position: light().position + Vec3::new(0.5, 0.0, 0.0),
        ..light()
    }
    .into();
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.5);
    assert!(
        plan.runs(Stage::ShadowMap) && plan.runs(Stage::FPrimeTable),
        "{plan}"
    );

    // A light whose contribution cannot reach min_radiance records only attenuation.
    let config = VolumetricShadowConfig {
        min_radiance: 1e-3,
        shadow_map_size: 64,
        f_prime_size: (64, 64),
        ..Default::default()
    };
    let (mut pass_g, g) = fixture(&ctx, &config);
    let mut fr = frame(&g, Method::default(), Scale::Half, Upsample::default());
    fr.medium.beta = 3.0;
    // Behind the camera, 32 units away in thick fog.
    fr.lights = PointLight {
        position: Vec3::new(0.0, 2.0, 40.0),
        ..light()
    }
    .into();
    let (plan, _) = run(&ctx, &mut pass_g, &g, &fr, 0.5);
    assert_eq!(plan.scattering, ScatteringKind::None, "{plan}");
    println!("{plan}");
}

#[test]
fn the_eye_in_shadow_is_reported() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 64,
        f_prime_size: (64, 64),
        ..Default::default()
    };
    let (mut pass, mut f) = fixture(&ctx, &config);
    // A roof between the eye and the light.
    let roof = Mesh::quad(Vec3::new(0.0, 4.0, 6.0), Vec3::Y, 3.0);
    let id = pass.insert_mesh(&ctx.device, &roof);
    f.occluders.push(Occluder {
        mesh: id,
        transform: Mat4::IDENTITY,
    });
    let mut fr = frame(
        &f,
        Method::Hybrid { steps: 8 },
        Scale::Half,
        Upsample::default(),
    );
    fr.lights = PointLight {
        position: Vec3::new(0.0, 8.0, 7.0),
        ..light()
    }
    .into();
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.0);
    assert!(plan.eye_in_shadow, "{plan}");
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let bad_configs = [
        VolumetricShadowConfig {
            color_format: wgpu::TextureFormat::Rgba8Unorm,
            ..Default::default()
        },
        VolumetricShadowConfig {
            depth_format: wgpu::TextureFormat::R32Float,
            ..Default::default()
        },
        VolumetricShadowConfig {
            shadow_map_size: 0,
            ..Default::default()
        },
        VolumetricShadowConfig {
            f_prime_size: (1, 64),
            ..Default::default()
        },
        VolumetricShadowConfig {
            shadow_bias: f32::NAN,
            ..Default::default()
        },
        VolumetricShadowConfig {
            min_radiance: -1.0,
            ..Default::default()
        },
        VolumetricShadowConfig {
            shadow_filter: ShadowFilter::Vsm {
                bleed_reduction: 1.0,
            },
            ..Default::default()
        },
    ];
    for c in &bad_configs {
        assert!(VolumetricShadowPass::new(&ctx.device, c).is_err(), "{c:?}");
    }
    let config = VolumetricShadowConfig {
        shadow_map_size: 32,
        f_prime_size: (16, 16),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    // record before prepare
    let depth_view = f.depth.create_view(&Default::default());
    let color = cleared_target(&ctx, SIZE, [0.0; 4]);
    let color_view = color.create_view(&Default::default());
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    assert!(
        pass.record(
            &mut encoder,
            &VolumetricTargets {
                depth: &depth_view,
                color: &color_view
            }
        )
        .is_err()
    );
    let base = frame(&f, Method::default(), Scale::Half, Upsample::default());
    let mut frames = Vec::new();
    let mut fr = base;
    fr.medium.beta = f32::NAN;
    frames.push(fr);
    let mut fr = base;
    fr.medium.beta = -1.0;
    frames.push(fr);
    let mut fr = base;
    fr.lights = PointLight {
        position: Vec3::new(f32::INFINITY, 0.0, 0.0),
        ..light()
    }
    .into();
    frames.push(fr);
    let mut fr = base;
    fr.lights = PointLight {
        intensity: Vec3::new(1.0, -2.0, 1.0),
        ..light()
    }
    .into();
    frames.push(fr);
    let mut fr = base;
    fr.size = (0, 64);
    frames.push(fr);
    let mut fr = base;
    fr.method = Method::Hybrid { steps: 0 };
    frames.push(fr);
    let mut fr = base;
    let mut camera = f.camera;
    camera.near = 0.0;
    fr.camera = camera.into();
    frames.push(fr);
    let mut fr = base;
    let mut camera = f.camera;
    camera.target = camera.eye;
    fr.camera = camera.into();
    frames.push(fr);
    let mut fr = base;
    fr.upsample = Upsample::Bilateral {
        spatial_sigma: 0.0,
        depth_sigma: 1.0,
    };
    frames.push(fr);
    let bogus = [Occluder {
        mesh: f.occluders[0].mesh,
        transform: Mat4::from_scale(Vec3::splat(f32::NAN)),
    }];
    let mut fr = base;
    fr.occluders = &bogus;
    frames.push(fr);
    for fr in &frames {
        assert!(pass.prepare(&ctx.device, &ctx.queue, fr).is_err(), "{fr:?}");
    }
    // A target of the wrong size.
    pass.prepare(&ctx.device, &ctx.queue, &base).unwrap();
    let small = cleared_target(&ctx, (32, 32), [0.0; 4]);
    let small_view = small.create_view(&Default::default());
    assert!(
        pass.record(
            &mut encoder,
            &VolumetricTargets {
                depth: &depth_view,
                color: &small_view
            }
        )
        .is_err()
    );
    // The wrong depth format (a colour texture as depth).
    assert!(
        pass.record(
            &mut encoder,
            &VolumetricTargets {
                depth: &color_view,
                color: &color_view
            }
        )
        .is_err()
    );
}

/// What the scattering stage read on the GPU, read back for its CPU twin.
struct Readback {
    u: crepuscular::volumetric::VolumetricUniforms,
    f_prime: Vec<f32>,
    f_prime_size: (u32, u32),
    shadow: Vec<f32>,
    faces: crepuscular::volumetric::ShadowFaces,
    depth: Vec<f32>,
    near: Vec<f32>,
    far: Vec<f32>,
}

fn readback(ctx: &GpuContext, pass: &VolumetricShadowPass, f: &Fixture) -> Readback {
    let fp = pass.f_prime_texture().unwrap();
    let (vn, vf) = pass.volume_depth_textures().unwrap();
    Readback {
        u: pass.uniforms(),
        f_prime: read_texels(ctx, fp),
        f_prime_size: (fp.width(), fp.height()),
        shadow: read_texels(ctx, pass.shadow_map_texture().unwrap()),
        faces: pass.shadow_faces().unwrap(),
        depth: read_texels(ctx, &f.depth),
        near: read_texels(ctx, vn),
        far: read_texels(ctx, vf),
    }
}

impl Readback {
    /// The twin's inputs for a hybrid frame.
    fn inputs<'a>(
        &'a self,
        moments: Option<&'a [[f32; 2]]>,
        light_texture: Option<cpu::TexelsRgba<'a>>,
    ) -> MarchInputs<'a> {
        MarchInputs {
            uniforms: &self.u,
            scene_depth: &self.depth,
            f_prime: (&self.f_prime, self.f_prime_size),
            shadow: Some((&self.faces, &self.shadow)),
            volumes: Some((&self.near, &self.far)),
            moments,
            light_texture,
        }
    }
}

fn spot() -> SpotLight {
    SpotLight {
        position: Vec3::new(2.5, 5.0, 1.5),
        direction: Vec3::new(-2.5, -5.0, -1.5),
        up: Vec3::Z,
        fov_deg: 50.0,
        intensity: Vec3::new(60.0, 60.0, 60.0),
        falloff: None,
    }
}

#[test]
fn spotlight_stages_match_their_cpu_twins() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 128,
        f_prime_size: (128, 256),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    let cookie = LightTexture::cookie(32);
    let tex = create_light_texture(&ctx.device, &ctx.queue, &cookie);
    let tex_view = tex.create_view(&Default::default());
    let tex_texels = rgba(&read_texels(&ctx, &tex));
    let cone = Some(ConeFalloff {
        inner_deg: 8.0,
        outer_deg: 22.0,
    });
    for (textured, method, placement, falloff) in [
        (
            false,
            Method::Hybrid { steps: 24 },
            StepPlacement::Uniform,
            None,
        ),
        (
            true,
            Method::Hybrid { steps: 24 },
            StepPlacement::Uniform,
            None,
        ),
        (
            true,
            Method::Hybrid { steps: 24 },
            StepPlacement::SeedPlanes,
            None,
        ),
        (
            true,
            Method::BruteForce { steps: 48 },
            StepPlacement::Uniform,
            None,
        ),
        // A cone falloff, untextured and textured: marched like a texture.
        (
            false,
            Method::Hybrid { steps: 24 },
            StepPlacement::Uniform,
            cone,
        ),
        (
            true,
            Method::BruteForce { steps: 48 },
            StepPlacement::Uniform,
            cone,
        ),
    ] {
        let mut fr = frame(&f, method, Scale::Full, Upsample::default());
        fr.lights = Light::Spot {
            light: SpotLight { falloff, ..spot() },
            texture: textured.then_some(&tex_view),
            lit_steps: 16,
            placement,
        }
        .into();
        let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.0);
        let r = readback(&ctx, &pass, &f);
        let varies = textured || falloff.is_some();
        assert_eq!(r.u.light_kind, if varies { 2 } else { 1 });
        let inputs = r.inputs(None, textured.then_some((&tex_texels[..], (32, 32))));
        let cpu = cpu::march(&inputs, plan.scattering);
        let gpu = rgba(&read_texels(&ctx, pass.scattering_texture().unwrap()));
        let flat = |v: &[[f32; 4]]| v.iter().flatten().copied().collect::<Vec<f32>>();
        let peak = cpu.iter().map(|p| p[0].max(p[1])).fold(0.0f32, f32::max);
        let lit = cpu.iter().filter(|p| p[0] + p[1] + p[2] > 0.0).count();
        let dark = cpu.iter().filter(|p| p[0] + p[1] + p[2] == 0.0).count();
        assert!(
            lit > 100 && dark > 100,
            "the frustum must cover part of the view: {lit} lit, {dark} dark"
        );
        let a = agreement(&flat(&gpu), &flat(&cpu), 2e-3, 1e-3 * peak);
        assert!(
            a > 0.99,
            "spot (textured: {textured}, {method:?}, {placement:?}, {falloff:?}): agreement {a}"
        );
        println!(
            "{}: spotlight (textured: {textured}, {method:?}, falloff {falloff:?}) agrees with its twin ({a})",
            ctx.describe()
        );
    }
    let built = pass.built_pipelines();
    assert!(built.iter().any(|n| n == "march_hybrid[spot]"));
    assert!(built.iter().any(|n| n == "march_hybrid[textured spot]"));
}

#[test]
fn spotlight_plans_and_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 64,
        f_prime_size: (64, 64),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    // Untextured: no texture pipeline is built.
    let mut fr = frame(
        &f,
        Method::Hybrid { steps: 8 },
        Scale::Half,
        Upsample::default(),
    );
    fr.lights = Light::Spot {
        light: spot(),
        texture: None,
        lit_steps: 8,
        placement: StepPlacement::Uniform,
    }
    .into();
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.0);
    assert!(plan.runs(Stage::Scattering));
    assert!(
        !pass
            .built_pipelines()
            .iter()
            .any(|n| n.contains("textured"))
    );
    // A frustum pointing away from the view: attenuation only.
    let away = SpotLight {
        direction: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Z,
        fov_deg: 20.0,
        ..spot()
    };
    fr.lights = Light::Spot {
        light: away,
        texture: None,
        lit_steps: 8,
        placement: StepPlacement::Uniform,
    }
    .into();
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.0);
    assert_eq!(plan.scattering, ScatteringKind::None, "{plan}");
    assert!(plan.runs(Stage::Composite));
    // Bad spotlights and textures are errors.
    let bad_tex = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: 4,
            height: 4,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::R32Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let bad_view = bad_tex.create_view(&Default::default());
    for light in [
        Light::Spot {
            light: SpotLight {
                fov_deg: 0.0,
                ..spot()
            },
            texture: None,
            lit_steps: 8,
            placement: StepPlacement::Uniform,
        },
        Light::Spot {
            light: SpotLight {
                fov_deg: 175.0,
                ..spot()
            },
            texture: None,
            lit_steps: 8,
            placement: StepPlacement::Uniform,
        },
        Light::Spot {
            light: SpotLight {
                up: spot().direction,
                ..spot()
            },
            texture: None,
            lit_steps: 8,
            placement: StepPlacement::Uniform,
        },
        Light::Spot {
            light: SpotLight {
                direction: Vec3::ZERO,
                ..spot()
            },
            texture: None,
            lit_steps: 8,
            placement: StepPlacement::Uniform,
        },
        Light::Spot {
            light: spot(),
            texture: None,
            lit_steps: 0,
            placement: StepPlacement::Uniform,
        },
        Light::Spot {
            light: spot(),
            texture: Some(&bad_view),
            lit_steps: 8,
            placement: StepPlacement::Uniform,
        },
    ] {
        fr.lights = light.into();
        assert!(
            pass.prepare(&ctx.device, &ctx.queue, &fr).is_err(),
            "{light:?}"
        );
    }
}

#[test]
fn variance_shadow_maps_match_their_cpu_twins() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 128,
        f_prime_size: (128, 256),
        shadow_filter: ShadowFilter::Vsm {
            bleed_reduction: 0.2,
        },
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    let fr = frame(
        &f,
        Method::Hybrid { steps: 24 },
        Scale::Full,
        Upsample::default(),
    );
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.0);
    assert!(plan.runs(Stage::Moments), "{plan}");
    let r = readback(&ctx, &pass, &f);
    let m_gpu: Vec<f32> = read_texels(&ctx, pass.moments_texture().unwrap());
    let m_cpu = cpu::moments(&r.shadow, 128, 6, r.u.vsm_range);
    let m_cpu_flat: Vec<f32> = m_cpu.iter().flatten().copied().collect();
    let a = agreement(&m_gpu, &m_cpu_flat, 1e-5, 1e-6);
    assert!(a == 1.0, "moments agreement {a}");
    let m_pairs: Vec<[f32; 2]> = m_gpu.chunks_exact(2).map(|c| [c[0], c[1]]).collect();
    let inputs = r.inputs(Some(&m_pairs), None);
    let cpu_out = cpu::march(&inputs, plan.scattering);
    let gpu_out = rgba(&read_texels(&ctx, pass.scattering_texture().unwrap()));
    let flat = |v: &[[f32; 4]]| v.iter().flatten().copied().collect::<Vec<f32>>();
    let peak = cpu_out.iter().map(|p| p[0]).fold(0.0f32, f32::max);
    let a = agreement(&flat(&gpu_out), &flat(&cpu_out), 2e-3, 1e-3 * peak);
    assert!(a > 0.99, "VSM scattering agreement {a}");
    assert!(
        pass.built_pipelines()
            .iter()
            .any(|n| n == "march_hybrid[vsm]"),
        "{:?}",
        pass.built_pipelines()
    );
    // The same frame again: shadow map and moments are reused.
    let (plan, _) = run(&ctx, &mut pass, &f, &fr, 0.0);
    assert_eq!(plan.decision(Stage::Moments), Decision::Reuse, "{plan}");
    // A PCF pass has no moments pass.
    let (mut pcf, g) = fixture(
        &ctx,
        &VolumetricShadowConfig {
            shadow_map_size: 64,
            ..Default::default()
        },
    );
    let fr = frame(
        &g,
        Method::Hybrid { steps: 8 },
        Scale::Full,
        Upsample::default(),
    );
    let (plan, _) = run(&ctx, &mut pcf, &g, &fr, 0.0);
    assert_eq!(plan.decision(Stage::Moments), Decision::Skip, "{plan}");
    assert!(!pcf.built_pipelines().iter().any(|n| n == "build_moments"));
}

/// The seed's crease: under a textured spotlight, uniform subdivision between the crossings
/// moves the sampling planes wherever the farthest crossing jumps, and the error against a
/// many-step render jumps with it. The seed's sampling planes keep it continuous. Measured on
/// lavapipe at the seed's 150 steps: error total variation 0.0141 against 0.0147 and RMSE 0.026
/// against 0.028 — a small gain on this scene; at 32 steps the seed's Δ = 6·d·sin φ makes the
/// steps too long and the planes are worse (0.039 against 0.015), which is why the test uses 150.
#[test]
fn seed_sampling_planes_remove_the_crease() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 256,
        f_prime_size: (256, 512),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    let cookie = LightTexture::cookie(16);
    let tex = create_light_texture(&ctx.device, &ctx.queue, &cookie);
    let view = tex.create_view(&Default::default());
    let mut render = |method: Method, placement: StepPlacement| {
        let mut fr = frame(&f, method, Scale::Full, Upsample::default());
        fr.lights = Light::Spot {
            light: spot(),
            texture: Some(&view),
            lit_steps: 12,
            placement,
        }
        .into();
        run(&ctx, &mut pass, &f, &fr, 0.0);
        let s = read_texels(&ctx, pass.scattering_texture().unwrap());
        s.chunks_exact(4)
            .map(|c| c[0] + c[1] + c[2])
            .collect::<Vec<f32>>()
    };
    let reference = render(Method::BruteForce { steps: 2048 }, StepPlacement::Uniform);
    let uniform = render(Method::Hybrid { steps: 150 }, StepPlacement::Uniform);
    let planes = render(Method::Hybrid { steps: 150 }, StepPlacement::SeedPlanes);
    let mean = reference.iter().sum::<f32>() / reference.len() as f32;
    // The total variation of the error between neighbouring lit pixels (a crease adds a step
    // along a whole curve), and the RMSE, both relative to the reference's mean.
    let measure = |img: &[f32]| {
        let e: Vec<f32> = img.iter().zip(&reference).map(|(a, b)| a - b).collect();
        let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
        let (mut tv, mut pairs) = (0.0f64, 0usize);
        for y in 0..h {
            for x in 0..w {
                let k = y * w + x;
                for q in [k + 1, k + w] {
                    if (q == k + 1 && x + 1 == w)
                        || q >= w * h
                        || reference[k] <= 0.0
                        || reference[q] <= 0.0
                    {
                        continue;
                    }
                    tv += f64::from((e[k] - e[q]).abs());
                    pairs += 1;
                }
            }
        }
        let rmse = (e.iter().map(|v| v * v).sum::<f32>() / e.len() as f32).sqrt();
        ((tv / pairs as f64) as f32 / mean, rmse / mean)
    };
    let (ju, ru) = measure(&uniform);
    let (jp, rp) = measure(&planes);
    println!(
        "{}: crease: uniform steps jump {ju:.4} rmse {ru:.4}; seed planes jump {jp:.4} rmse {rp:.4}",
        ctx.describe()
    );
    assert!(
        jp < ju,
        "the sampling planes must reduce the largest error jump ({jp} vs {ju})"
    );
}

/// No output pixel is ever NaN or Inf: an absurdly bright light next to the eye saturates the
/// Rgba16Float target at its largest value instead of writing +Inf. (Lavapipe saturates f16
/// writes by itself, so here this checks the whole path for NaN and Inf; the composite's
/// OUTPUT_MAX clamp is what guarantees it on drivers that do not.)
#[test]
fn an_extreme_light_saturates_instead_of_overflowing() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 64,
        f_prime_size: (64, 64),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    for (position, intensity) in [
        (f.camera.eye + Vec3::new(1e-3, 0.0, 0.0), 1e30),
        (Vec3::new(2.0, 5.0, 1.0), 3e38),
    ] {
        for scale in [Scale::Full, Scale::Quarter] {
            let mut fr = frame(&f, Method::Hybrid { steps: 8 }, scale, Upsample::default());
            fr.lights = PointLight {
                position,
                intensity: Vec3::splat(intensity),
            }
            .into();
            let (_, color) = run(&ctx, &mut pass, &f, &fr, 1.0);
            let out = read_texels(&ctx, &color);
            assert!(
                out.iter().all(|v| v.is_finite()),
                "non-finite output at intensity {intensity}"
            );
            let max = out.iter().copied().fold(0.0f32, f32::max);
            assert!(max <= 65504.0 + 65504.0, "{max}");
        }
    }
}

/// A resize recreates only the size-dependent targets: pipelines, the F′ table and the shadow
/// map stay (and stay reusable); the same size twice recreates nothing.
#[test]
fn a_resize_rebuilds_only_what_depends_on_the_size() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let config = VolumetricShadowConfig {
        shadow_map_size: 64,
        f_prime_size: (64, 64),
        ..Default::default()
    };
    let (mut pass, f) = fixture(&ctx, &config);
    let fr = frame(
        &f,
        Method::Hybrid { steps: 8 },
        Scale::Half,
        Upsample::default(),
    );
    run(&ctx, &mut pass, &f, &fr, 0.0);
    let scatter = pass.scattering_texture().unwrap().clone();
    let f_prime = pass.f_prime_texture().unwrap().clone();
    let shadow = pass.shadow_map_texture().unwrap().clone();
    let pipelines = pass.built_pipelines();
    // The same size again: nothing is recreated.
    pass.prepare(&ctx.device, &ctx.queue, &fr).unwrap();
    assert!(pass.scattering_texture().unwrap() == &scatter);
    // A new size: only the size-dependent targets change.
    let mut bigger = fr;
    bigger.size = (128, 80);
    let plan = pass.prepare(&ctx.device, &ctx.queue, &bigger).unwrap();
    assert!(pass.scattering_texture().unwrap() != &scatter);
    assert_eq!(pass.scattering_texture().unwrap().width(), 64);
    assert!(pass.f_prime_texture().unwrap() == &f_prime);
    assert!(pass.shadow_map_texture().unwrap() == &shadow);
    assert_eq!(plan.decision(Stage::FPrimeTable), Decision::Reuse, "{plan}");
    assert_eq!(plan.decision(Stage::ShadowMap), Decision::Reuse, "{plan}");
    assert_eq!(pass.built_pipelines(), pipelines);
}
