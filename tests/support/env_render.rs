//! Renders an environment-light scene with `EnvShadowPass` and reads it back (shared by the
//! environment tests).

use crepuscular::env::scenes::EnvSceneDesc;
use crepuscular::env::*;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular::reference::{EnvReferenceOptions, render_env_radiance};
use glam::{Mat3, Vec3};

/// The y-up world with the map's +z at +y.
pub fn y_up() -> Mat3 {
    Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

/// A pass with the scene's meshes and textures inserted, and the instances of the scene.
pub struct Loaded {
    pub pass: EnvShadowPass,
    pub instances: Vec<EnvInstance>,
}

pub fn load(ctx: &GpuContext, config: &EnvShadowConfig, scene: &EnvSceneDesc) -> Loaded {
    let mut pass = EnvShadowPass::new(&ctx.device, config).expect("pass");
    let instances = scene.insert_into(&mut pass, &ctx.device, &ctx.queue);
    Loaded { pass, instances }
}

/// Colour (Rgba32Float) and depth targets of `size`.
pub fn targets(ctx: &GpuContext, size: (u32, u32)) -> (wgpu::Texture, wgpu::Texture) {
    let make = |format, label| {
        ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    (
        make(wgpu::TextureFormat::Rgba32Float, "test colour"),
        make(wgpu::TextureFormat::Depth32Float, "test depth"),
    )
}

/// Prepares, records and submits one frame; returns the plan and the radiance (RGB per pixel).
pub fn render(
    ctx: &GpuContext,
    loaded: &mut Loaded,
    scene: &EnvSceneDesc,
    method: EnvMethod,
    size: (u32, u32),
) -> (EnvShadowPlan, Vec<Vec3>) {
    let frame = EnvFrame {
        camera: scene.camera,
        instances: &loaded.instances,
        method,
        size,
    };
    let plan = loaded
        .pass
        .prepare(&ctx.device, &ctx.queue, &frame)
        .expect("prepare");
    let (color, depth) = targets(ctx, size);
    let (cv, dv) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    loaded
        .pass
        .record(
            &mut encoder,
            &EnvTargets {
                color: &cv,
                depth: &dv,
                clear: Some(wgpu::Color::BLACK),
            },
        )
        .expect("record");
    ctx.queue.submit([encoder.finish()]);
    let data = ctx.read_texture_f32(&color).expect("read back");
    let pixels = data
        .chunks_exact(4)
        .map(|c| Vec3::new(c[0], c[1], c[2]))
        .collect();
    (plan, pixels)
}

/// The ground truth of the same scene.
pub fn reference(
    scene: &EnvSceneDesc,
    env: &EnvironmentMap,
    size: (u32, u32),
    samples: u32,
) -> (Vec<Vec3>, Vec<bool>) {
    let s = scene.reference_scene(env, y_up());
    let img = render_env_radiance(
        &s,
        size.0,
        size.1,
        &EnvReferenceOptions {
            samples,
            ..Default::default()
        },
    )
    .expect("reference");
    (img.radiance.clone(), img.hit.clone())
}

/// Relative RMSE over pixels where both hit: √(Σ|a − b|²/Σ|b|²) on luminance.
pub fn relative_rmse(a: &[Vec3], b: &[Vec3], mask: &[bool]) -> f64 {
    let lum = |c: Vec3| f64::from(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z);
    let (mut num, mut den) = (0.0, 0.0);
    for ((x, y), m) in a.iter().zip(b).zip(mask) {
        if *m {
            num += (lum(*x) - lum(*y)).powi(2);
            den += lum(*y).powi(2);
        }
    }
    (num / den.max(1e-300)).sqrt()
}

/// The default configuration with an `Rgba32Float` colour target (read back exactly).
pub fn config() -> EnvShadowConfig {
    EnvShadowConfig {
        color_format: wgpu::TextureFormat::Rgba32Float,
        ..Default::default()
    }
}
