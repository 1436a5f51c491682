//! One fog frame from a scene description to images: what the `fog_sphere`, `fog_sculpture`
//! and `fog_spotlights` examples do, and what `tests/image_regression_fog.rs` checks.
//!
//! [`render_fog`] goes through the steps an application takes around `VolumetricShadowPass`,
//! once per light:
//!
//! 1. render its own scene (here [`SceneRenderer`]: depth with `Camera::projection`, and a
//!    Lambert-shaded HDR colour lit by this light only);
//! 2. build a pass, hand it the shadow-casting meshes (`insert_mesh`), and describe the frame
//!    (`VolumetricFrame`: camera, light, medium, occluders, method, scale);
//! 3. `prepare`: the pass uploads what the frame needs and returns its `VolumetricPlan` (which
//!    stages run, are reused or skipped, and why);
//! 4. `record` into the application's own encoder, after the scene: the pass blends
//!    colour·e^(−β·t) + in-scattering into the colour target;
//! 5. submit, and read the targets back.
//!
//! # Several lights
//!
//! One pass can render several lights in one frame (`VolumetricFrame::lights`): it attenuates
//! the colour target once and adds every light's in-scattering. [`render_fog`] does not use
//! that, because it lights the surfaces per light (below). Each of its passes renders one
//! light: its composite multiplies what the colour target holds by the transmittance
//! T = e^(−β·t) along the eye ray and adds that light's in-scattering S_k. With n lights the
//! right image is
//!
//! ```text
//! final = T · (L_1 + … + L_n) + S_1 + … + S_n
//! ```
//!
//! (L_k: the surface radiance due to light k), with T applied **once** to the surfaces. Letting
//! every light's pass composite into one shared target would instead attenuate the surfaces n
//! times and light k's in-scattering by the passes after it. [`render_fog`] uses linearity:
//! light k's pass composites into a target of its own that holds the surfaces lit by light k
//! alone, giving T·L_k + S_k, and the targets are then added. The sum is exactly the image
//! above: T·L_1 + S_1 + … + T·L_n + S_n = T·(L_1 + … + L_n) + S_1 + … + S_n. (Light that is
//! no one light's, such as an ambient or emissive term, would go into exactly one of the
//! targets.) A target cleared to black gets 0·T + S_k = S_k, the in-scattering alone; that is
//! how the `_inscatter.exr` images are made, and it is the other way to combine lights in an
//! engine: composite the first light over the scene, and add the others' black-cleared targets
//! with an additive blend. This headless example adds the read-back images on the CPU.

use crate::image_io::rgba_to_rgb;
use crate::render::SceneRenderer;
use crate::scenes::SceneDesc;
use crate::targets::{
    HDR_FORMAT, cleared_target, color_target, depth_target, read_texels, record_clear, wait_idle,
};
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming, create_light_texture};
use crepuscular::volumetric::{
    Light, Method, Occluder, Scale, ShadowFilter, StepPlacement, Upsample, VolumetricFrame,
    VolumetricPlan, VolumetricShadowConfig, VolumetricShadowPass, VolumetricTargets,
};
use std::time::Instant;

/// The pass's per-frame choices, the same for every light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FogSettings {
    /// Hybrid or brute force, and the steps.
    pub method: Method,
    /// Scattering resolution.
    pub scale: Scale,
    /// The upsampling filter (unused at `Scale::Full`).
    pub upsample: Upsample,
    /// A textured spotlight's steps over each lit stretch outside the shadow volumes.
    pub lit_steps: u32,
    /// The shadow-map filter (PCF, or variance shadow maps).
    pub shadow_filter: ShadowFilter,
    /// The side of each shadow-map face (`VolumetricShadowConfig::shadow_map_size`).
    pub shadow_map_size: u32,
}

impl Default for FogSettings {
    /// The seed's hybrid (50 steps between the shadow-volume crossings) at half resolution,
    /// 50 steps over a textured spotlight's lit stretches.
    fn default() -> Self {
        FogSettings {
            method: Method::Hybrid { steps: 50 },
            scale: Scale::Half,
            upsample: Upsample::default(),
            lit_steps: 50,
            shadow_filter: VolumetricShadowConfig::default().shadow_filter,
            shadow_map_size: VolumetricShadowConfig::default().shadow_map_size,
        }
    }
}

impl FogSettings {
    /// The settings as a scene file's `"render"` block (`docs/scene_files.md`), one line.
    pub fn to_json(&self) -> String {
        let (method, steps) = match self.method {
            Method::Hybrid { steps } => ("hybrid", steps),
            Method::BruteForce { steps } => ("brute-force", steps),
            Method::Auto { steps } => ("auto", steps),
            Method::LightVolume => ("light-volume", 0),
        };
        let scale = scale_name(self.scale);
        let filter = match self.shadow_filter {
            ShadowFilter::Pcf => "\"shadow_filter\": \"pcf\"".to_string(),
            ShadowFilter::Vsm { bleed_reduction } => {
                format!("\"shadow_filter\": \"vsm\", \"bleed_reduction\": {bleed_reduction}")
            }
        };
        let upsample = match self.upsample {
            Upsample::DepthThreshold { relative } => {
                format!("\"upsample\": \"depth-threshold\", \"relative\": {relative}")
            }
            Upsample::Bilateral {
                spatial_sigma,
                depth_sigma,
            } => format!(
                "\"upsample\": \"bilateral\", \"spatial_sigma\": {spatial_sigma}, \"depth_sigma\": {depth_sigma}"
            ),
        };
        format!(
            "{{ \"method\": \"{method}\", \"steps\": {steps}, \"scale\": \"{scale}\", \"lit_steps\": {}, \"shadow_map_size\": {}, {filter}, {upsample} }}",
            self.lit_steps, self.shadow_map_size
        )
    }

    /// What each fog example renders its paper scene with by default (`sphere`, `sculpture`,
    /// `spotlights`; anything else: [`FogSettings::default`]), chosen so that each is within
    /// 2% relative RMSE of the exact reference at 512² (measured with `render_scene
    /// --reference` on the files they write; the numbers are in `docs/volumetric.md`):
    /// - `sphere`: the default, the seed's hybrid 50 at half resolution;
    /// - `spotlights`: the same at full resolution (at half, the upsampling smears each light's
    ///   bright apex and its frustum's edges, which no depth test can see);
    /// - `sculpture`: the hybrid with 100 steps at full resolution and 1024² shadow-map faces
    ///   (the louvre's thin sheets cast shafts a few texels wide).
    pub fn paper(scene: &str) -> FogSettings {
        let base = FogSettings::default();
        match scene {
            "spotlights" => FogSettings {
                scale: Scale::Full,
                ..base
            },
            "sculpture" => FogSettings {
                method: Method::Hybrid { steps: 100 },
                scale: Scale::Full,
                shadow_map_size: 1024,
                ..base
            },
            _ => base,
        }
    }
}

/// The name of `scale` in scene files and on `render_scene`'s command line.
pub fn scale_name(scale: Scale) -> &'static str {
    match scale {
        Scale::Full => "full",
        Scale::Half => "half",
        Scale::Quarter => "quarter",
    }
}

/// The scale named `name` ([`scale_name`]'s inverse), if it is one.
pub fn parse_scale(name: &str) -> Option<Scale> {
    [Scale::Full, Scale::Half, Scale::Quarter]
        .into_iter()
        .find(|&s| scale_name(s) == name)
}

/// Writes `dir/STEM_scene.json` for the fog scene `lights` at `size`, with `render` as its
/// `"render"` block when given (the files it names come from `SceneDesc::write_assets`).
/// Returns its path.
pub fn write_fog_scene_file(
    dir: &std::path::Path,
    stem: &str,
    (w, h): (u32, u32),
    lights: &[SceneDesc],
    render: Option<&FogSettings>,
) -> Result<std::path::PathBuf, String> {
    let Some(settings) = render else {
        return lights[0].write_json_with_lights(dir, stem, w, h, lights);
    };
    let path = dir.join(format!("{stem}_scene.json"));
    let json = lights[0].to_json_with_lights(w, h, lights);
    let body = json.trim_end();
    let body = body.strip_suffix('}').unwrap_or(body).trim_end();
    let text = format!("{body},\n  \"render\": {} }}\n", settings.to_json());
    std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path)
}

/// A rendered fog frame: linear RGB, three values per pixel, row 0 at the top.
pub struct FogImage {
    /// Width and height.
    pub size: (u32, u32),
    /// The final image: T·(surfaces) + the in-scattering of every light.
    pub color: Vec<f32>,
    /// The in-scattering of every light, summed (what the pass adds to a black target).
    pub inscatter: Vec<f32>,
    /// Each light's plan, in the order of the lights.
    pub plans: Vec<VolumetricPlan>,
    /// Wall-clock milliseconds of each light's submission (scene render and the pass recorded
    /// twice), from submit until the device is idle.
    pub gpu_ms: Vec<f64>,
    /// What it was rendered with (written into its scene file's `"render"` block).
    pub settings: FogSettings,
}

/// Renders `lights` (scenes sharing a camera, medium and occluders, one light each) at `size`
/// and combines them as the [module docs](self) explain.
pub fn render_fog(
    ctx: &GpuContext,
    lights: &[SceneDesc],
    size: (u32, u32),
    settings: &FogSettings,
) -> Result<FogImage, String> {
    render_fog_timed(ctx, lights, size, settings, None).map(|(image, _)| image)
}

/// [`render_fog`], with each light's pass (its record over the scene) timed by `timer`: the
/// scopes of every light, in order (empty without a timer, or on a device without timestamps).
pub fn render_fog_timed(
    ctx: &GpuContext,
    lights: &[SceneDesc],
    size: (u32, u32),
    settings: &FogSettings,
    mut timer: Option<&mut GpuTimer>,
) -> Result<(FogImage, Vec<ScopeTiming>), String> {
    let mut scopes = Vec::new();
    let (device, queue) = (&ctx.device, &ctx.queue);
    let n = (size.0 * size.1 * 3) as usize;
    let mut image = FogImage {
        size,
        color: vec![0.0; n],
        inscatter: vec![0.0; n],
        plans: Vec::new(),
        gpu_ms: Vec::new(),
        settings: *settings,
    };
    let depth = depth_target(ctx, size);
    let depth_view = depth.create_view(&Default::default());
    // Light k's surfaces, then T·L_k + S_k; and a black target that gets S_k alone.
    let lit = color_target(ctx, "lit by one light", size, HDR_FORMAT);
    let lit_view = lit.create_view(&Default::default());
    let alone = color_target(ctx, "in-scattering alone", size, HDR_FORMAT);
    let alone_view = alone.create_view(&Default::default());

    for scene in lights {
        // Step 1: the application's own scene renderer, lit by this light.
        let renderer = SceneRenderer::new(ctx, scene, HDR_FORMAT);
        let spot = scene.spot_light();
        renderer.prepare(
            queue,
            &scene.camera,
            &scene.light,
            spot.as_ref(),
            &scene.medium,
            size,
        );

        // Step 2: the pass, its occluders, and the frame.
        let config = VolumetricShadowConfig {
            color_format: HDR_FORMAT,
            shadow_filter: settings.shadow_filter,
            shadow_map_size: settings.shadow_map_size,
            ..Default::default()
        };
        let mut pass = VolumetricShadowPass::new(device, &config).map_err(|e| e.to_string())?;
        let occluders: Vec<Occluder> = scene
            .occluders
            .iter()
            .map(|o| Occluder {
                mesh: pass.insert_mesh(device, &o.mesh),
                transform: o.transform,
            })
            .collect();
        let texture = scene
            .spot_texture()
            .map(|(t, _)| create_light_texture(device, queue, t));
        let texture_view = texture.as_ref().map(|t| t.create_view(&Default::default()));
        let light = match spot {
            Some(light) => Light::Spot {
                light,
                texture: texture_view.as_ref(),
                lit_steps: settings.lit_steps,
                placement: StepPlacement::Uniform,
            },
            None => Light::Point(scene.light),
        };
        let frame = VolumetricFrame {
            camera: scene.camera.into(),
            lights: light.into(),
            medium: scene.medium,
            occluders: &occluders,
            method: settings.method,
            scale: settings.scale,
            upsample: settings.upsample,
            size,
        };

        // Step 3: prepare, and keep the plan (plain data: print it, test it).
        let plan = pass
            .prepare(device, queue, &frame)
            .map_err(|e| e.to_string())?;

        // Step 4: record the scene, then the pass, into one encoder of our own. The pass is
        // recorded twice: over the scene (T·L_k + S_k) and over black (S_k alone).
        let mut encoder = device.create_command_encoder(&Default::default());
        renderer.record(&mut encoder, &depth_view, Some(&lit_view), None);
        let lit_targets = VolumetricTargets {
            depth: &depth_view,
            color: &lit_view,
        };
        match timer.as_deref_mut() {
            Some(timer) => pass.record_timed(&mut encoder, &lit_targets, timer),
            None => pass.record(&mut encoder, &lit_targets),
        }
        .map_err(|e| e.to_string())?;
        if let Some(timer) = timer.as_deref() {
            timer.resolve(&mut encoder);
        }
        record_clear(&mut encoder, &alone_view, [0.0, 0.0, 0.0, 1.0]);
        pass.record(
            &mut encoder,
            &VolumetricTargets {
                depth: &depth_view,
                color: &alone_view,
            },
        )
        .map_err(|e| e.to_string())?;

        // Step 5: submit (the pass never does), wait, read back, and add this light's share.
        let start = Instant::now();
        queue.submit([encoder.finish()]);
        wait_idle(ctx);
        image.gpu_ms.push(start.elapsed().as_secs_f64() * 1e3);
        if let Some(timer) = timer.as_deref_mut() {
            scopes.extend(timer.read(device).map_err(|e| e.to_string())?);
        }
        let lit_rgb = rgba_to_rgb(&read_texels(ctx, &lit));
        let alone_rgb = rgba_to_rgb(&read_texels(ctx, &alone));
        for (sum, v) in image.color.iter_mut().zip(&lit_rgb) {
            *sum += v;
        }
        for (sum, v) in image.inscatter.iter_mut().zip(&alone_rgb) {
            *sum += v;
        }
        image.plans.push(plan);
    }
    Ok((image, scopes))
}

/// Writes `DIR/NAME.png` (tone-mapped with the scene's exposure), `DIR/NAME_inscatter.exr`
/// (linear), `DIR/NAME_scene.json` naming every light, and the OBJ and texture files it names.
/// Returns the paths written, the PNG first.
pub fn write_fog_outputs(
    dir: &std::path::Path,
    name: &str,
    lights: &[SceneDesc],
    image: &FogImage,
) -> Result<Vec<std::path::PathBuf>, String> {
    use crate::image_io::{write_exr, write_png_tonemapped};
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let (w, h) = image.size;
    let scene = &lights[0];
    let png = dir.join(format!("{name}.png"));
    write_png_tonemapped(&png, w, h, &image.color, scene.exposure)?;
    let exr = dir.join(format!("{name}_inscatter.exr"));
    write_exr(&exr, w, h, &image.inscatter)?;
    for light in lights {
        light.write_assets(dir)?;
    }
    let json = write_fog_scene_file(dir, name, (w, h), lights, Some(&image.settings))?;
    Ok(vec![png, exr, json])
}

/// The tests' and the stability sweep's frame of a pass: `prepare` `frame`, then `record` over
/// `depth` into a new colour target ([`HDR_FORMAT`], the frame's size) cleared to `clear`,
/// submitted. Returns the plan and the colour target; panics on an error.
pub fn pass_frame(
    ctx: &GpuContext,
    pass: &mut VolumetricShadowPass,
    frame: &VolumetricFrame<'_>,
    depth: &wgpu::Texture,
    clear: [f64; 4],
) -> (VolumetricPlan, wgpu::Texture) {
    let plan = pass
        .prepare(&ctx.device, &ctx.queue, frame)
        .expect("prepare");
    let color = cleared_target(ctx, frame.size, clear);
    let (depth_view, color_view) = (
        depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    pass.record(
        &mut encoder,
        &VolumetricTargets {
            depth: &depth_view,
            color: &color_view,
        },
    )
    .expect("record");
    ctx.queue.submit([encoder.finish()]);
    (plan, color)
}
