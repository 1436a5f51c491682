//! `Method::LightVolume` under a spotlight whose intensity varies inside its frustum (a
//! projected texture, a cone falloff, both): each ray's table of the emission-weighted
//! airlight (`cookie_prefix` in `shaders/volumetric/light_volume.wgsl`), cut at the texture's
//! texel-centre lines, and the light volume's signed sums of it. Against the exact reference
//! (`reference::render_spot_inscatter`, whose quadrature breaks at the same lines and at the
//! cone's crossings) at 96×64, beside brute force at the same steps and at many; the shader
//! against its CPU twin (`cpu::light_volume::scatter_rgb`); and the plan.

use crepuscular::gpu::create_light_texture;
use crepuscular::reference::{ReferenceOptions, SpotScene, render_spot_inscatter};
use crepuscular::scene::{ConeFalloff, LightTexture, Medium, SpotLight};
use crepuscular::volumetric::{
    Light, Method, Occluder, Scale, ScatteringKind, Stage, StepPlacement, Upsample,
    VolumetricFrame, VolumetricPlan, VolumetricShadowConfig, VolumetricShadowPass, cpu,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::metrics::{outliers_and_rest_rmse, relative_rmse_mae};
use crepuscular_dev::render::{insert_meshes, render_depth};
use crepuscular_dev::scenes::test_sphere_scene;
use crepuscular_dev::targets::{context_with_float32_blending, read_texels};
use glam::Vec3;

const SIZE: (u32, u32) = (96, 64);
const BETA: f32 = 0.05;

/// The spotlights of `volumetric_accuracy.rs`'s spotlight test: from above onto the sphere with
/// the eye outside the frustum, and from behind the eye (inside the frustum).
fn down() -> SpotLight {
    SpotLight {
        position: Vec3::new(2.5, 5.0, 1.5),
        direction: Vec3::new(-2.5, -5.0, -1.5),
        up: Vec3::Z,
        fov_deg: 50.0,
        intensity: Vec3::splat(60.0),
        falloff: None,
    }
}

fn behind() -> SpotLight {
    SpotLight {
        position: Vec3::new(0.5, 3.0, 10.0),
        direction: Vec3::new(-0.5, -2.0, -10.0),
        up: Vec3::Y,
        fov_deg: 40.0,
        intensity: Vec3::splat(80.0),
        falloff: None,
    }
}

const CONE: Option<ConeFalloff> = Some(ConeFalloff {
    inner_deg: 8.0,
    outer_deg: 22.0,
});

/// (name, light, textured)
fn cases() -> Vec<(&'static str, SpotLight, bool)> {
    vec![
        ("eye outside, textured", down(), true),
        ("eye inside the frustum, textured", behind(), true),
        (
            "cone falloff, untextured",
            SpotLight {
                falloff: CONE,
                ..down()
            },
            false,
        ),
        (
            "cone falloff, textured",
            SpotLight {
                falloff: CONE,
                ..behind()
            },
            true,
        ),
    ]
}

fn config() -> VolumetricShadowConfig {
    VolumetricShadowConfig {
        shadow_map_size: 1024,
        f_prime_size: (512, 1024),
        ..Default::default()
    }
}

struct Fixture {
    ctx: crepuscular::gpu::GpuContext,
    pass: VolumetricShadowPass,
    occluders: Vec<Occluder>,
    triangles: Vec<[Vec3; 3]>,
    depth: wgpu::Texture,
    camera: crepuscular::scene::Camera,
    cookie: LightTexture,
    view: wgpu::TextureView,
    /// The texture's texels as the GPU reads them (Rgba16Float, row 0 at the top).
    texels: Vec<[f32; 4]>,
}

fn fixture() -> Option<Fixture> {
    crepuscular::gpu::GpuContext::for_tests()?;
    let ctx = context_with_float32_blending().expect("a device");
    assert!(
        ctx.device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE),
        "the light volume blends into Rgba32Float"
    );
    let (camera, meshes) = test_sphere_scene();
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config()).unwrap();
    let (occluders, triangles) = insert_meshes(&mut pass, &ctx.device, &meshes);
    let depth = render_depth(&ctx, &camera, &triangles, SIZE);
    let cookie = LightTexture::cookie(64);
    let tex = create_light_texture(&ctx.device, &ctx.queue, &cookie);
    let view = tex.create_view(&Default::default());
    let texels = read_texels(&ctx, &tex)
        .chunks_exact(4)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    Some(Fixture {
        ctx,
        pass,
        occluders,
        triangles,
        depth,
        camera,
        cookie,
        view,
        texels,
    })
}

impl Fixture {
    /// A new pass with the same meshes inserted.
    fn renew_pass(&mut self) {
        self.pass = VolumetricShadowPass::new(&self.ctx.device, &config()).unwrap();
        let (_, meshes) = test_sphere_scene();
        (self.occluders, _) = insert_meshes(&mut self.pass, &self.ctx.device, &meshes);
    }

    /// One frame of `light` (textured with the cookie or not, `lit_steps`) by `method`: the
    /// plan and the scattering texture's rgb.
    fn render(
        &mut self,
        light: SpotLight,
        textured: bool,
        lit_steps: u32,
        method: Method,
    ) -> (VolumetricPlan, Vec<f32>) {
        let frame = VolumetricFrame {
            camera: self.camera.into(),
            lights: Light::Spot {
                light,
                texture: textured.then_some(&self.view),
                lit_steps,
                placement: StepPlacement::Uniform,
            }
            .into(),
            medium: Medium { beta: BETA },
            occluders: &self.occluders,
            method,
            scale: Scale::Full,
            upsample: Upsample::default(),
            size: SIZE,
        };
        let (plan, _) = pass_frame(&self.ctx, &mut self.pass, &frame, &self.depth, [0.0; 4]);
        let s = read_texels(&self.ctx, self.pass.scattering_texture().unwrap());
        let rgb = s.chunks_exact(4).flat_map(|c| [c[0], c[1], c[2]]).collect();
        (plan, rgb)
    }

    /// The exact in-scattering of `light`, rgb.
    fn reference(&self, light: SpotLight, textured: bool) -> Vec<f32> {
        let scene = SpotScene {
            camera: self.camera,
            light,
            texture: textured.then(|| self.cookie.clone()),
            medium: Medium { beta: BETA },
            triangles: self.triangles.clone(),
        };
        let truth = render_spot_inscatter(
            &scene,
            SIZE.0,
            SIZE.1,
            &ReferenceOptions {
                rel_tol: 1e-6,
                threads: 0,
            },
        )
        .unwrap();
        truth
            .inscatter
            .iter()
            .flat_map(|v| [v.x, v.y, v.z])
            .collect()
    }
}

/// Against the exact reference: within 2% rel RMSE with a table of 32 steps per ray, whatever
/// the texture does along the ray; and at those 32 steps at most half brute force 32's error
/// (the table's pieces end on the texture's texel lines, where the bilinear texture creases,
/// and brute force's equal steps do not), and within ×3 of brute force 600's (below it where
/// the texture, not a silhouette, limits the error).
#[test]
fn textured_light_volume_matches_the_exact_reference() {
    let Some(mut f) = fixture() else {
        return;
    };
    for (name, light, textured) in cases() {
        let truth = f.reference(light, textured);
        let (plan, lv) = f.render(light, textured, 32, Method::LightVolume);
        assert_eq!(plan.scattering, ScatteringKind::LightVolume, "{plan}");
        assert!(
            plan.reason(Stage::LightVolume).contains("table"),
            "{name}: {plan}"
        );
        assert!(
            lv.iter().all(|v| v.is_finite() && *v >= 0.0),
            "{name}: non-finite or negative"
        );
        let (_, brute32) = f.render(light, textured, 32, Method::BruteForce { steps: 32 });
        let (_, brute600) = f.render(light, textured, 600, Method::BruteForce { steps: 600 });
        let (lv_rmse, lv_mae) = relative_rmse_mae(&lv, &truth);
        let (b32, _) = relative_rmse_mae(&brute32, &truth);
        let (b600, _) = relative_rmse_mae(&brute600, &truth);
        println!(
            "{name:34} light volume (32) rel RMSE {lv_rmse:.4} MAE {lv_mae:.4} | brute force 32 {b32:.4} | brute force 600 {b600:.4}"
        );
        assert!(lv_rmse <= 0.02, "{name}: rel RMSE {lv_rmse}");
        assert!(
            lv_rmse <= 0.5 * b32,
            "{name}: {lv_rmse} vs brute 32's {b32}"
        );
        // Measured on lavapipe: 0.0012 / 0.0005 (the sphere's silhouette in the shadow map,
        // the light volume's floor, as untextured), 0.0006 / 0.0018, 0.0009 / 0.0006,
        // 0.0006 / 0.0030; against brute force 32: ×0.05 or less but for the untextured cone
        // falloff (×0.15), which creases nowhere.
        assert!(
            lv_rmse <= 3.0 * b600,
            "{name}: {lv_rmse} vs brute 600's {b600}"
        );
    }
}

/// The shader against its CPU twin (`cpu::light_volume::scatter_rgb`, which builds the same
/// mesh, tabulates each ray as `cookie_prefix` does and ray-casts the mesh in place of the
/// rasteriser): all but 0.1% of the pixels within 1e-3 of the mean (rays through a shared edge
/// of the mesh, which the twin's ray–triangle test may count twice or not at all), and a rel
/// RMSE of at most 1e-4 over the rest, in each channel.
#[test]
fn textured_light_volume_matches_its_cpu_twin() {
    let Some(mut f) = fixture() else {
        return;
    };
    for (name, light, textured) in cases() {
        for lit_steps in [32, 100] {
            let (_, got) = f.render(light, textured, lit_steps, Method::LightVolume);
            let ctx = &f.ctx;
            let shadow = read_texels(ctx, f.pass.shadow_map_texture().unwrap());
            let f_prime = read_texels(ctx, f.pass.f_prime_texture().unwrap());
            let depth = read_texels(ctx, &f.depth);
            let u = f.pass.uniforms();
            assert_eq!(u.lit_steps, lit_steps);
            let twin = cpu::light_volume::scatter_rgb(&cpu::light_volume::LightVolumeInputs {
                uniforms: &u,
                shadow_map: &shadow,
                f_prime: (&f_prime, 512, 1024),
                depth: &depth,
                view_proj: None,
                light_texture: textured.then_some((f.texels.as_slice(), (64, 64))),
            });
            let twin: Vec<f32> = twin.into_iter().flatten().collect();
            let mean = twin.iter().sum::<f32>() / twin.len() as f32;
            assert!(mean > 0.0, "{name}: nothing lit");
            let (outliers, rmse) = outliers_and_rest_rmse(&got, &twin, 1e-3 * mean);
            println!(
                "{name:34} lit_steps {lit_steps:3}: GPU vs twin, {outliers} values differ, rel RMSE of the rest {rmse:.2e}"
            );
            assert!(
                outliers * 1000 <= got.len(),
                "{name}: {outliers} values differ from the twin"
            );
            assert!(rmse <= 1e-4, "{name}: GPU vs twin rel RMSE {rmse}");
        }
    }
}

/// One pass moved from a textured spotlight to an untextured one and back renders what fresh
/// passes render, bit for bit: the sum target changes format (Rgba32Float ↔ R32Float), the
/// table is dropped and made again, and the pipelines are the right ones for each.
#[test]
fn a_pass_moves_between_textured_and_untextured_light_volumes() {
    let Some(mut f) = fixture() else {
        return;
    };
    let mut fresh = |textured: bool| {
        f.renew_pass();
        f.render(down(), textured, 32, Method::LightVolume).1
    };
    let textured_fresh = fresh(true);
    let plain_fresh = fresh(false);
    // The pass that rendered `plain_fresh` goes on: untextured → textured → untextured → textured.
    for (textured, want) in [
        (true, &textured_fresh),
        (false, &plain_fresh),
        (true, &textured_fresh),
    ] {
        let (plan, got) = f.render(down(), textured, 32, Method::LightVolume);
        assert_eq!(plan.scattering, ScatteringKind::LightVolume);
        assert_eq!(
            plan.reason(Stage::LightVolume).contains("table"),
            textured,
            "{plan}"
        );
        assert!(
            got == *want,
            "textured {textured}: differs from a fresh pass"
        );
    }
}
