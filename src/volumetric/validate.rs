//! The checks a [`VolumetricShadowConfig`] and a [`LightFrame`] must pass before the pass
//! builds or plans anything: formats, sizes, ranges and finiteness, each failure an
//! [`Error`] that names the field.

use super::geometry::FrameGeometry;
use super::{Light, LightFrame, Method, ShadowFilter, Upsample, VolumetricShadowConfig};
use crate::Error;
use crate::gpu::slots::Slots;

fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name,
        reason: reason.into(),
    }
}

/// Checks the construction-time options against `device`'s features and limits.
pub(crate) fn validate_config(
    device: &wgpu::Device,
    config: &VolumetricShadowConfig,
) -> Result<(), Error> {
    match config.color_format {
        wgpu::TextureFormat::Rgba16Float => {}
        wgpu::TextureFormat::Rgba32Float
            if device
                .features()
                .contains(wgpu::Features::FLOAT32_BLENDABLE) => {}
        other => {
            return Err(invalid(
                "config.color_format",
                format!(
                    "{other:?} is not supported: use Rgba16Float (or Rgba32Float with FLOAT32_BLENDABLE)"
                ),
            ));
        }
    }
    if !matches!(
        config.depth_format,
        wgpu::TextureFormat::Depth32Float | wgpu::TextureFormat::Depth24Plus
    ) {
        return Err(invalid(
            "config.depth_format",
            format!(
                "{:?} is not supported: use Depth32Float or Depth24Plus",
                config.depth_format
            ),
        ));
    }
    if !matches!(config.depth_samples, 1 | 4) {
        return Err(invalid(
            "config.depth_samples",
            format!("must be 1 or 4, got {}", config.depth_samples),
        ));
    }
    let max_2d = device.limits().max_texture_dimension_2d;
    if !(16..=4096.min(max_2d)).contains(&config.shadow_map_size) {
        return Err(invalid(
            "config.shadow_map_size",
            format!("must be in 16..=4096, got {}", config.shadow_map_size),
        ));
    }
    let (fw, fh) = config.f_prime_size;
    if !(2..=4096.min(max_2d)).contains(&fw) || !(2..=4096.min(max_2d)).contains(&fh) {
        return Err(invalid(
            "config.f_prime_size",
            format!("each side must be in 2..=4096, got {fw}×{fh}"),
        ));
    }
    if !(config.shadow_bias.is_finite() && (0.0..0.5).contains(&config.shadow_bias)) {
        return Err(invalid(
            "config.shadow_bias",
            format!("must be in [0, 0.5), got {}", config.shadow_bias),
        ));
    }
    if let ShadowFilter::Vsm { bleed_reduction } = config.shadow_filter
        && !(bleed_reduction.is_finite() && (0.0..1.0).contains(&bleed_reduction))
    {
        return Err(invalid(
            "config.shadow_filter",
            format!("bleed_reduction must be in [0, 1), got {bleed_reduction}"),
        ));
    }
    if !(config.min_radiance.is_finite() && config.min_radiance >= 0.0) {
        return Err(invalid("config.min_radiance", "must be finite and ≥ 0"));
    }
    Ok(())
}

/// What [`validate_frame`] checks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Checks {
    /// Everything.
    All,
    /// Only what depends on the light (the light, the method for it, the scene's extent from
    /// it): for a frame's further lights, once [`Checks::All`] passed for its first light, so a
    /// frame of L lights does not check its camera and occluders L times.
    LightOnly,
}

/// Checks a frame: camera, size (against `device`'s limits), light, medium, method,
/// upsampling, occluders (each mesh live in `meshes`, each transform finite), and that the scene's extent
/// stays representable in f32; with [`Checks::LightOnly`] only what depends on the light.
pub(crate) fn validate_frame(
    device: &wgpu::Device,
    frame: &LightFrame<'_>,
    meshes: &Slots,
    checks: Checks,
) -> Result<(), Error> {
    let all = checks == Checks::All;
    let (w, h) = frame.size;
    let max_2d = device.limits().max_texture_dimension_2d;
    if all && (w == 0 || h == 0 || w > max_2d || h > max_2d) {
        return Err(Error::InvalidSize(format!(
            "frame size {w}×{h} must be within 1..={max_2d}"
        )));
    }
    if all {
        frame.camera.matrices(w as f32 / h as f32)?;
    }
    let (position, intensity) = (frame.light.position(), frame.light.intensity());
    if !position.is_finite() {
        return Err(invalid("light.position", "must be finite"));
    }
    if !(intensity.is_finite() && intensity.min_element() >= 0.0) {
        return Err(invalid(
            "light.intensity",
            format!("must be finite and ≥ 0, got {intensity}"),
        ));
    }
    if let Light::Spot {
        light,
        texture,
        lit_steps,
        ..
    } = frame.light
    {
        light.validate()?;
        if !(1..=4096).contains(&lit_steps) {
            return Err(invalid(
                "light.lit_steps",
                format!("must be in 1..=4096, got {lit_steps}"),
            ));
        }
        if let Some(view) = texture {
            validate_light_texture(view.texture())?;
        }
    }
    if let Light::Directional(sun) = frame.light {
        sun.validate()?;
        if frame.method == Method::LightVolume {
            return Err(invalid(
                "method",
                "Method::LightVolume is built for a light at a point, not a directional light: use Method::BruteForce or Method::Auto (brute force for a directional light)",
            ));
        }
    }
    let beta = frame.medium.beta;
    if all && !(beta.is_finite() && beta >= 0.0) {
        return Err(invalid(
            "medium.beta",
            format!("must be finite and ≥ 0, got {beta}"),
        ));
    }
    let steps = frame.method.steps();
    if frame.method == Method::LightVolume {
        if all
            && !device
                .features()
                .contains(wgpu::Features::FLOAT32_BLENDABLE)
        {
            return Err(invalid(
                "method",
                "Method::LightVolume sums into an R32Float target (Rgba32Float under a textured or cone-falloff spotlight) with additive blending: the device needs FLOAT32_BLENDABLE (Method::Auto falls back to the hybrid without it)",
            ));
        }
    } else if all && !(1..=4096).contains(&steps) {
        return Err(invalid(
            "method.steps",
            format!("must be in 1..=4096, got {steps}"),
        ));
    }
    match frame.upsample {
        _ if !all => {}
        Upsample::DepthThreshold { relative } if !(relative.is_finite() && relative > 0.0) => {
            return Err(invalid("upsample.relative", "must be finite and > 0"));
        }
        Upsample::Bilateral {
            spatial_sigma,
            depth_sigma,
        } if !(spatial_sigma.is_finite()
            && spatial_sigma > 0.0
            && depth_sigma.is_finite()
            && depth_sigma > 0.0) =>
        {
            return Err(invalid("upsample sigmas", "must be finite and > 0"));
        }
        _ => {}
    }
    for o in frame.occluders.iter().filter(|_| all) {
        meshes.check("occluders", o.mesh.0, o.mesh.1)?;
        if !o.transform.is_finite() {
            return Err(invalid("occluders", "every transform must be finite"));
        }
    }
    // The F′ range must stay representable.
    let geometry = FrameGeometry::of(frame);
    let span = geometry.d_light + geometry.x_max;
    if !(span.is_finite() && span < 1e30 && (beta * span).is_finite()) {
        return Err(invalid("frame", "the scene extent overflows f32"));
    }
    Ok(())
}

/// A spotlight's texture: a single-sampled 2D `Rgba16Float`, `Rgba8Unorm` or `Rgba8UnormSrgb`
/// texture with `TEXTURE_BINDING`.
fn validate_light_texture(t: &wgpu::Texture) -> Result<(), Error> {
    if !matches!(
        t.format(),
        wgpu::TextureFormat::Rgba16Float
            | wgpu::TextureFormat::Rgba8Unorm
            | wgpu::TextureFormat::Rgba8UnormSrgb
    ) {
        return Err(invalid(
            "light.texture",
            format!(
                "format {:?}: use Rgba16Float, Rgba8Unorm or Rgba8UnormSrgb",
                t.format()
            ),
        ));
    }
    if !t.usage().contains(wgpu::TextureUsages::TEXTURE_BINDING) {
        return Err(invalid("light.texture", "needs TEXTURE_BINDING usage"));
    }
    if t.dimension() != wgpu::TextureDimension::D2 || t.sample_count() != 1 {
        return Err(invalid(
            "light.texture",
            "must be a single-sampled 2D texture",
        ));
    }
    Ok(())
}
