//! Uploading the crate's CPU tables as GPU textures.

use crate::airlight::FTable;
use crate::f16::f32_to_f16;

/// Creates an `R32Float` 2D texture holding `table.texels()` (texel (i, j) = F(u_i, v_j)), for
/// `f_table_lookup` in `shaders/airlight.wgsl`. The shader reads it with `textureLoad`, so no
/// sampler (and no `FLOAT32_FILTERABLE`) is needed. CPU and GPU share this one source.
pub fn create_f_table_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    table: &FTable,
) -> wgpu::Texture {
    let size = wgpu::Extent3d {
        width: table.width(),
        height: table.height(),
        depth_or_array_layers: 1,
    };
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("crepuscular F table"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::R32Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    queue.write_texture(
        wgpu::TexelCopyTextureInfo {
            texture: &texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        bytemuck::cast_slice(table.texels()),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4 * table.width()),
            rows_per_image: Some(table.height()),
        },
        size,
    );
    texture
}

/// Creates an `Rgba16Float` texture (TEXTURE_BINDING | COPY_SRC | COPY_DST) holding a
/// spotlight's projected texture, for [`crate::volumetric::Light::Spot`]. Values are rounded to
/// f16 (round to nearest even; above 65504 they saturate).
pub fn create_light_texture(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    texture: &crate::scene::LightTexture,
) -> wgpu::Texture {
    let size = wgpu::Extent3d {
        width: texture.width(),
        height: texture.height(),
        depth_or_array_layers: 1,
    };
    let gpu = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("crepuscular light texture"),
        size,
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let halves: Vec<u16> = texture
        .texels()
        .iter()
        .flat_map(|t| [t.x, t.y, t.z, 1.0].map(f32_to_f16))
        .collect();
    queue.write_texture(
        gpu.as_image_copy(),
        bytemuck::cast_slice(&halves),
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(8 * texture.width()),
            rows_per_image: Some(texture.height()),
        },
        size,
    );
    gpu
}
