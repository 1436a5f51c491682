//! The caller's targets around the passes: the colour and depth formats the examples and tests
//! use, target creation, clears, copies and read-back. The pass reads the depth target and
//! blends into the colour target; nothing here submits except the read-back, [`cleared_target`]
//! and [`wait_idle`].

use crepuscular::gpu::{GpuContext, f16_to_f32};

/// The HDR colour format the examples use (the pass also accepts `Rgba32Float` on devices with
/// `FLOAT32_BLENDABLE`).
pub const HDR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba16Float;
/// The depth format the examples use (`VolumetricShadowConfig`'s default).
pub const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// [`GpuContext::new`], then, when the adapter offers `FLOAT32_BLENDABLE` but the context's
/// device was created without it (`GpuContext` does not ask for it), a second device from the
/// same adapter with the same features and limits plus `FLOAT32_BLENDABLE`, so that an
/// `Rgba32Float` colour target can be blended into (see [`best_hdr_format`]).
pub fn context_with_float32_blending() -> Result<GpuContext, String> {
    let ctx = GpuContext::new().map_err(|e| e.to_string())?;
    let blendable = wgpu::Features::FLOAT32_BLENDABLE;
    if ctx.device.features().contains(blendable) || !ctx.adapter.features().contains(blendable) {
        return Ok(ctx);
    }
    let (device, queue) = pollster::block_on(ctx.adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("crepuscular example (FLOAT32_BLENDABLE)"),
        required_features: ctx.device.features() | blendable,
        required_limits: ctx.device.limits(),
        ..Default::default()
    }))
    .map_err(|e| format!("request_device with FLOAT32_BLENDABLE: {e}"))?;
    Ok(GpuContext {
        adapter: ctx.adapter,
        device,
        queue,
        info: ctx.info,
    })
}

/// The colour format to use on this device: `Rgba32Float` if the device has
/// `FLOAT32_BLENDABLE` (so the pass can blend into it), else [`HDR_FORMAT`].
pub fn best_hdr_format(device: &wgpu::Device) -> wgpu::TextureFormat {
    if device
        .features()
        .contains(wgpu::Features::FLOAT32_BLENDABLE)
    {
        wgpu::TextureFormat::Rgba32Float
    } else {
        HDR_FORMAT
    }
}

/// A single-mip, single-sample 2D texture of `size`, `format` and `usage`.
pub fn texture_2d(
    ctx: &GpuContext,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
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
        usage,
        view_formats: &[],
    })
}

/// An HDR colour target: `RENDER_ATTACHMENT | TEXTURE_BINDING | COPY_SRC | COPY_DST`.
pub fn color_target(
    ctx: &GpuContext,
    label: &str,
    size: (u32, u32),
    format: wgpu::TextureFormat,
) -> wgpu::Texture {
    texture_2d(
        ctx,
        label,
        size,
        format,
        wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
    )
}

/// An [`HDR_FORMAT`] colour target ([`color_target`]) cleared to `value` (submitted).
pub fn cleared_target(ctx: &GpuContext, size: (u32, u32), value: [f64; 4]) -> wgpu::Texture {
    let texture = color_target(ctx, "cleared colour", size, HDR_FORMAT);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    record_clear(
        &mut encoder,
        &texture.create_view(&Default::default()),
        value,
    );
    ctx.queue.submit([encoder.finish()]);
    texture
}

/// A depth buffer the pass can read: [`DEPTH_FORMAT`], `RENDER_ATTACHMENT | TEXTURE_BINDING |
/// COPY_SRC`.
pub fn depth_target(ctx: &GpuContext, size: (u32, u32)) -> wgpu::Texture {
    texture_2d(
        ctx,
        "scene depth",
        size,
        DEPTH_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
    )
}

/// [`depth_target`] with `samples` samples per pixel (`RENDER_ATTACHMENT | TEXTURE_BINDING`,
/// and `COPY_SRC` when single-sampled).
pub fn depth_target_samples(ctx: &GpuContext, size: (u32, u32), samples: u32) -> wgpu::Texture {
    if samples == 1 {
        return depth_target(ctx, size);
    }
    ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("scene depth (multisampled)"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: samples,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    })
}

/// Records a clear of a colour target to `value` into `encoder`.
pub fn record_clear(encoder: &mut wgpu::CommandEncoder, view: &wgpu::TextureView, value: [f64; 4]) {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("clear"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: value[0],
                    g: value[1],
                    b: value[2],
                    a: value[3],
                }),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: None,
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
}

/// Records a whole-texture copy (same size and format) into `encoder`.
pub fn record_copy(encoder: &mut wgpu::CommandEncoder, src: &wgpu::Texture, dst: &wgpu::Texture) {
    encoder.copy_texture_to_texture(
        src.as_image_copy(),
        dst.as_image_copy(),
        wgpu::Extent3d {
            width: src.width(),
            height: src.height(),
            depth_or_array_layers: 1,
        },
    );
}

/// Reads mip level 0 of a texture back as `f32`s, every layer, row 0 at the top, texel by
/// texel, channel by channel: `R32Float`, `Rg32Float`, `Rgba32Float` and `Depth32Float`
/// through `GpuContext::read_texture_f32`, and `Rgba16Float` (which that does not read) as raw
/// halves converted here. Waits for the device; panics on another format or without
/// `COPY_SRC`.
pub fn read_texels(ctx: &GpuContext, texture: &wgpu::Texture) -> Vec<f32> {
    if texture.format() != wgpu::TextureFormat::Rgba16Float {
        return ctx
            .read_texture_f32(texture)
            .unwrap_or_else(|e| panic!("read_texels: {e}"));
    }
    let extent = texture.size();
    let (w, h, layers) = (extent.width, extent.height, extent.depth_or_array_layers);
    let row_bytes = w * 8;
    let padded =
        row_bytes.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read_texels f16"),
        size: u64::from(padded * h * layers),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(h),
            },
        },
        extent,
    );
    ctx.queue.submit([encoder.finish()]);
    let halves: Vec<u16> = ctx
        .read_buffer(&buffer)
        .unwrap_or_else(|e| panic!("read_texels: {e}"));
    halves
        .chunks_exact((padded / 2) as usize)
        .flat_map(|row| {
            row[..(row_bytes / 2) as usize]
                .iter()
                .map(|&v| f16_to_f32(v))
        })
        .collect()
}

/// Submits nothing new; waits until everything submitted so far has finished.
pub fn wait_idle(ctx: &GpuContext) {
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("device poll failed");
}
