//! The viewer's device and screenshots: a context on an adapter that can present to the
//! window, and reading rectangles of the presented frame back into PNG files.

use crepuscular::gpu::GpuContext;
use std::path::Path;

/// A context on an adapter that can present to `surface`: the first whose name contains
/// `WGPU_ADAPTER_NAME` (case-insensitive) when set, with the features `GpuContext::new`
/// requests plus `FLOAT32_BLENDABLE` (for `Method::LightVolume`), each where offered.
pub(super) async fn context_for(
    instance: &wgpu::Instance,
    surface: &wgpu::Surface<'_>,
) -> Result<GpuContext, String> {
    let wanted = std::env::var("WGPU_ADAPTER_NAME")
        .ok()
        .map(|s| s.to_lowercase());
    let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
    let names: Vec<String> = adapters.iter().map(|a| a.get_info().name).collect();
    let adapter = adapters
        .into_iter()
        .filter(|a| a.is_surface_supported(surface))
        .find(|a| {
            wanted
                .as_ref()
                .is_none_or(|w| a.get_info().name.to_lowercase().contains(w))
        })
        .ok_or_else(|| {
            format!(
                "no adapter that can present to the window{} (adapters: {})",
                wanted
                    .as_ref()
                    .map(|w| format!(" matches WGPU_ADAPTER_NAME={w}"))
                    .unwrap_or_default(),
                names.join(", ")
            )
        })?;
    let optional = wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::TIMESTAMP_QUERY_INSIDE_ENCODERS
        | wgpu::Features::TIMESTAMP_QUERY_INSIDE_PASSES
        | wgpu::Features::FLOAT32_FILTERABLE
        | wgpu::Features::FLOAT32_BLENDABLE;
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor {
            label: Some("crepuscular viewer"),
            required_features: adapter.features() & optional,
            required_limits: adapter.limits(),
            ..Default::default()
        })
        .await
        .map_err(|e| format!("request_device: {e}"))?;
    let info = adapter.get_info();
    eprintln!(
        "viewer: adapter {} ({:?}, {})",
        info.name, info.backend, info.driver_info
    );
    Ok(GpuContext {
        adapter,
        device,
        queue,
        info,
    })
}

/// Bytes per row of a read-back of `width` 4-byte texels.
fn padded_row(width: u32) -> u32 {
    (width * 4).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT
}

/// Records a copy of the rectangle `[x, y, w, h]` of `texture` (4-byte texels) into a new
/// buffer.
pub(super) fn record_readback(
    device: &wgpu::Device,
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    [x, y, w, h]: [u32; 4],
) -> wgpu::Buffer {
    let buffer = device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("screenshot"),
        size: u64::from(padded_row(w) * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::COPY_SRC,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d { x, y, z: 0 },
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded_row(w)),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: 1,
        },
    );
    buffer
}

/// Writes a read-back of `size` 4-byte texels of `format` (BGRA or RGBA, 8 bits a channel) as
/// an RGB PNG.
pub(super) fn save_readback(
    path: &Path,
    bytes: &[u8],
    (w, h): (u32, u32),
    format: wgpu::TextureFormat,
) -> Result<(), String> {
    let bgra = matches!(
        format,
        wgpu::TextureFormat::Bgra8Unorm | wgpu::TextureFormat::Bgra8UnormSrgb
    );
    let mut rgb = Vec::with_capacity((w * h * 3) as usize);
    for row in bytes.chunks_exact(padded_row(w) as usize) {
        for px in row[..(w * 4) as usize].chunks_exact(4) {
            let (red, blue) = if bgra { (px[2], px[0]) } else { (px[0], px[2]) };
            rgb.extend([red, px[1], blue]);
        }
    }
    image::RgbImage::from_raw(w, h, rgb)
        .ok_or("screenshot: bad size")?
        .save(path)
        .map_err(|e| format!("{}: {e}", path.display()))
}
