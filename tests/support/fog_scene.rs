//! What a caller does around `VolumetricShadowPass` in the tests: render the scene's depth with
//! the camera's projection, clear an HDR colour target, read images back.
#![allow(dead_code)]

use crepuscular::gpu::GpuContext;
use crepuscular::scene::{Camera, Mesh};
use glam::{Mat4, Vec3};

/// A depth-only render of world-space triangles with `camera.projection` (Depth32Float,
/// TEXTURE_BINDING | RENDER_ATTACHMENT | COPY_SRC), as the caller's depth buffer.
pub fn render_depth(
    ctx: &GpuContext,
    camera: &Camera,
    triangles: &[[Vec3; 3]],
    size: (u32, u32),
) -> wgpu::Texture {
    let device = &ctx.device;
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test scene depth"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Depth32Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::TEXTURE_BINDING
            | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view_proj = camera.projection(size.0 as f32 / size.1 as f32) * camera.view();
    let verts: Vec<[f32; 3]> = triangles
        .iter()
        .flat_map(|t| t.map(|v| v.to_array()))
        .collect();
    let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("test depth"),
        source: wgpu::ShaderSource::Wgsl(
            "@group(0) @binding(0) var<uniform> vp: mat4x4<f32>;
             @vertex fn vs(@location(0) p: vec3<f32>) -> @builtin(position) vec4<f32> { return vp * vec4<f32>(p, 1.0); }"
                .into(),
        ),
    });
    let uniform = ctx.uniform_buffer("test vp", &view_proj.to_cols_array());
    let vbuf = ctx.storage_buffer_with_usage(&verts);
    let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("test depth"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &shader,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(wgpu::VertexBufferLayout {
                array_stride: 12,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &[wgpu::VertexAttribute {
                    format: wgpu::VertexFormat::Float32x3,
                    offset: 0,
                    shader_location: 0,
                }],
            })],
        },
        primitive: wgpu::PrimitiveState::default(),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: None,
        multiview_mask: None,
        cache: None,
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: uniform.as_entire_binding(),
        }],
    });
    let view = texture.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("test depth"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if !verts.is_empty() {
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.set_vertex_buffer(0, vbuf.slice(..));
            pass.draw(0..verts.len() as u32, 0..1);
        }
    }
    ctx.queue.submit([encoder.finish()]);
    texture
}

/// Extension helpers on the test context.
pub trait TestGpu {
    /// A VERTEX | COPY_DST buffer (at least 12 bytes).
    fn storage_buffer_with_usage(&self, data: &[[f32; 3]]) -> wgpu::Buffer;
}

impl TestGpu for GpuContext {
    fn storage_buffer_with_usage(&self, data: &[[f32; 3]]) -> wgpu::Buffer {
        use wgpu::util::DeviceExt;
        let bytes: &[u8] = if data.is_empty() {
            &[0u8; 12]
        } else {
            bytemuck::cast_slice(data)
        };
        self.device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("test vertices"),
                contents: bytes,
                usage: wgpu::BufferUsages::VERTEX,
            })
    }
}

/// Reads a 4-byte-per-texel texture (Depth32Float, R32Float) or Rgba16Float/Rgba32Float
/// texture back as f32 texels (all layers).
pub fn read_texels(ctx: &GpuContext, texture: &wgpu::Texture) -> Vec<f32> {
    let (bpp, channels, half, aspect) = match texture.format() {
        wgpu::TextureFormat::Depth32Float => (4u32, 1usize, false, wgpu::TextureAspect::DepthOnly),
        wgpu::TextureFormat::R32Float => (4, 1, false, wgpu::TextureAspect::All),
        wgpu::TextureFormat::Rg32Float => (8, 2, false, wgpu::TextureAspect::All),
        wgpu::TextureFormat::Rgba32Float => (16, 4, false, wgpu::TextureAspect::All),
        wgpu::TextureFormat::Rgba16Float => (8, 4, true, wgpu::TextureAspect::All),
        other => panic!("read_texels: unsupported {other:?}"),
    };
    let (w, h, layers) = (
        texture.width(),
        texture.height(),
        texture.depth_or_array_layers(),
    );
    let row = (w * bpp).div_ceil(256) * 256;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("test readback"),
        size: u64::from(row * h * layers),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &buffer,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(row),
                rows_per_image: Some(h),
            },
        },
        wgpu::Extent3d {
            width: w,
            height: h,
            depth_or_array_layers: layers,
        },
    );
    ctx.queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.expect("map"));
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("poll");
    let data = slice.get_mapped_range().expect("mapped range");
    let mut out = Vec::with_capacity((w * h * layers) as usize * channels);
    for l in 0..(h * layers) {
        let bytes = &data[(l * row) as usize..(l * row + w * bpp) as usize];
        if half {
            for c in bytes.chunks_exact(2) {
                out.push(crepuscular::gpu::f16_to_f32(u16::from_le_bytes([
                    c[0], c[1],
                ])));
            }
        } else {
            out.extend(
                bytes
                    .chunks_exact(4)
                    .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])),
            );
        }
    }
    out
}

/// An HDR colour target (Rgba16Float, RENDER_ATTACHMENT | COPY_SRC | COPY_DST) filled with
/// `value`.
pub fn color_target(ctx: &GpuContext, size: (u32, u32), value: [f64; 4]) -> wgpu::Texture {
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some("test colour"),
        size: wgpu::Extent3d {
            width: size.0,
            height: size.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba16Float,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT
            | wgpu::TextureUsages::COPY_SRC
            | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("test clear"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: &view,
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
    ctx.queue.submit([encoder.finish()]);
    texture
}

/// The example scene: a unit sphere at (0, 1, 0) over the ground plane y = 0, a point
/// light at (2, 5, 1) with intensity 40, β = 0.05, camera at (0, 2, 8) looking at (0, 1, 0).
pub fn sphere_scene() -> (Camera, Vec<(Mesh, Mat4)>) {
    let camera = Camera {
        eye: Vec3::new(0.0, 2.0, 8.0),
        target: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Y,
        fov_y_deg: 45.0,
        near: 0.1,
        far: 100.0,
    };
    let meshes = vec![
        (
            Mesh::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 48, 24),
            Mat4::IDENTITY,
        ),
        (Mesh::quad(Vec3::ZERO, Vec3::Y, 200.0), Mat4::IDENTITY),
    ];
    (camera, meshes)
}
