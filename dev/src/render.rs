//! The caller's side of a frame: the scene's own render (depth, and a simple Lambert-shaded HDR
//! colour), the targets the volumetric pass reads and writes, clears, copies and read-back.
//!
//! [`SceneRenderer`] follows the library's pattern: `new` builds the pipeline and uploads the
//! triangles once, [`SceneRenderer::prepare`] writes the per-frame uniform, and
//! [`SceneRenderer::record`] only encodes into the caller's encoder.
//!
//! The shading is the pass's light, unshadowed: Lambert with albedo ρ lit by the point light
//! through the medium, L = ρ/π · I · max(0, n·l) · e^(−β·d)/d² (d the distance to the light),
//! times, for a textured spotlight, its texture at the point (0 outside the frustum: the
//! lookup of `SpotLight::texture_uv` and `LightTexture::sample`, as the pass's march does it),
//! two-sided (the normal is turned towards the eye, so open meshes shade on both faces), flat
//! per triangle except on spheres. Surfaces receive no shadows: the volumetric pass darkens only
//! the air, and the colour's own attenuation towards the eye, e^(−β·t), is the pass's
//! composite's job. The sky is black.

use super::scenes::{SceneDesc, Shape};
use crepuscular::gpu::f16_to_f32;
use crepuscular::gpu::{GpuContext, GpuTimer, create_light_texture};
use crepuscular::scene::{Camera, LightTexture, Medium, PointLight, SpotLight};
use glam::Vec3;
use wgpu::util::DeviceExt as _;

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

fn texture_2d(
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

/// Reads an `Rgba16Float` or `Rgba32Float` texture (with `COPY_SRC`) back as RGBA `f32`s, row
/// 0 at the top. Waits for the device.
pub fn read_rgba(ctx: &GpuContext, texture: &wgpu::Texture) -> Vec<f32> {
    let half = match texture.format() {
        wgpu::TextureFormat::Rgba16Float => true,
        wgpu::TextureFormat::Rgba32Float => false,
        other => panic!("read_rgba: unsupported format {other:?}"),
    };
    let bpp = if half { 8 } else { 16 };
    let (w, h) = (texture.width(), texture.height());
    let row =
        (w * bpp).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
    let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("read_rgba"),
        size: u64::from(row * h),
        usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_texture_to_buffer(
        texture.as_image_copy(),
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
            depth_or_array_layers: 1,
        },
    );
    ctx.queue.submit([encoder.finish()]);
    let slice = buffer.slice(..);
    slice.map_async(wgpu::MapMode::Read, |r| r.expect("read_rgba: map failed"));
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("read_rgba: poll failed");
    let data = slice.get_mapped_range().expect("read_rgba: mapped range");
    let mut out = Vec::with_capacity((w * h * 4) as usize);
    for r in 0..h {
        let bytes = &data[(r * row) as usize..(r * row + w * bpp) as usize];
        if half {
            out.extend(
                bytes
                    .chunks_exact(2)
                    .map(|c| f16_to_f32(u16::from_le_bytes([c[0], c[1]]))),
            );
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

/// Submits nothing new; waits until everything submitted so far has finished.
pub fn wait_idle(ctx: &GpuContext) {
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .expect("device poll failed");
}

/// `SceneUniforms` in [`SHADER`].
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct SceneUniforms {
    view_proj: [f32; 16],
    eye: [f32; 4],
    /// xyz light position; w β.
    light: [f32; 4],
    intensity: [f32; 4],
    /// The spotlight's frame: right (w: 1 for a spotlight, 0 for a point light), up (w: tan φ/2)
    /// and forward.
    spot_right: [f32; 4],
    spot_up: [f32; 4],
    spot_forward: [f32; 4],
}

const SHADER: &str = r#"
struct SceneUniforms {
    view_proj: mat4x4<f32>,
    eye: vec4<f32>,
    light: vec4<f32>,      // xyz position, w beta
    intensity: vec4<f32>,
    spot_right: vec4<f32>,   // w: 1 for a spotlight
    spot_up: vec4<f32>,      // w: tan(fov / 2)
    spot_forward: vec4<f32>,
}
@group(0) @binding(0) var<uniform> u: SceneUniforms;
// The spotlight's texture (1×1 white for a point light).
@group(0) @binding(1) var light_texture: texture_2d<f32>;

// The spotlight's texture at p, 0 outside its frustum (SpotLight::texture_uv, then the
// bilinear, edge-clamped LightTexture::sample); 1 for a point light.
fn emission(p: vec3<f32>) -> vec3<f32> {
    if u.spot_right.w < 0.5 {
        return vec3<f32>(1.0);
    }
    let d = p - u.light.xyz;
    let pf = dot(d, u.spot_forward.xyz);
    let pr = dot(d, u.spot_right.xyz);
    let pu = dot(d, u.spot_up.xyz);
    let t = u.spot_up.w;
    if !(pf > 0.0 && abs(pr) <= t * pf && abs(pu) <= t * pf) {
        return vec3<f32>(0.0);
    }
    let uv = vec2<f32>(0.5 + pr / (2.0 * t * pf), 0.5 - pu / (2.0 * t * pf));
    let size = textureDimensions(light_texture);
    let st = clamp(uv * vec2<f32>(size) - vec2<f32>(0.5), vec2<f32>(0.0), vec2<f32>(size - vec2<u32>(1u)));
    let base = vec2<u32>(floor(st));
    let f = st - vec2<f32>(base);
    let next = min(base + vec2<u32>(1u), size - vec2<u32>(1u));
    let a = textureLoad(light_texture, base, 0).rgb;
    let b = textureLoad(light_texture, vec2<u32>(next.x, base.y), 0).rgb;
    let c = textureLoad(light_texture, vec2<u32>(base.x, next.y), 0).rgb;
    let e = textureLoad(light_texture, next, 0).rgb;
    return mix(mix(a, b, f.x), mix(c, e, f.x), f.y);
}

struct Varyings {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) albedo: vec3<f32>,
}

@vertex
fn vs_scene(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @location(2) a: vec3<f32>) -> Varyings {
    return Varyings(u.view_proj * vec4<f32>(p, 1.0), p, n, a);
}

@fragment
fn fs_scene(v: Varyings) -> @location(0) vec4<f32> {
    var n = normalize(v.normal);
    if dot(n, u.eye.xyz - v.world) < 0.0 {
        n = -n;
    }
    let to_light = u.light.xyz - v.world;
    let d = length(to_light);
    let cos_i = max(dot(n, to_light / d), 0.0);
    let irradiance = u.intensity.rgb * emission(v.world) * cos_i * exp(-u.light.w * d) / (d * d);
    return vec4<f32>(v.albedo * irradiance * 0.31830988618, 1.0);
}
"#;

/// The scene's own render: depth with [`Camera::projection`] and Lambert-shaded colour (see
/// the [module docs](self)).
pub struct SceneRenderer {
    pipeline: wgpu::RenderPipeline,
    /// The spotlight's texture (1×1 white for a point light), bound with the uniforms.
    _light_texture: wgpu::Texture,
    uniforms: wgpu::Buffer,
    group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    vertex_count: u32,
}

impl SceneRenderer {
    /// Builds the pipeline for `color_format` and uploads the world-space triangles of `scene`
    /// (position, normal, albedo per vertex: non-indexed, so each triangle has its own normal)
    /// and a spotlight's texture.
    pub fn new(ctx: &GpuContext, scene: &SceneDesc, color_format: wgpu::TextureFormat) -> Self {
        let device = &ctx.device;
        let mut data: Vec<[f32; 9]> = Vec::new();
        for o in &scene.occluders {
            for t in o.mesh.world_triangles(&o.transform) {
                let face = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or(Vec3::Y);
                for p in t {
                    let n = match o.shape {
                        Shape::Sphere { center, .. } => (p - center).normalize_or(face),
                        _ => face,
                    };
                    data.push([
                        p.x, p.y, p.z, n.x, n.y, n.z, o.albedo.x, o.albedo.y, o.albedo.z,
                    ]);
                }
            }
        }
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene vertices"),
            contents: bytemuck::cast_slice(&data),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("scene uniforms"),
            size: size_of::<SceneUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("scene lambert"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("scene lambert"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_scene"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: 36,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![
                        0 => Float32x3, 1 => Float32x3, 2 => Float32x3
                    ],
                })],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: DEPTH_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_scene"),
                compilation_options: Default::default(),
                targets: &[Some(color_format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let white = LightTexture::new(1, 1, vec![Vec3::ONE]).expect("a 1×1 texture is valid");
        let light_texture = create_light_texture(
            device,
            &ctx.queue,
            scene.spot.as_ref().map_or(&white, |s| &s.texture),
        );
        let texture_view = light_texture.create_view(&Default::default());
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene uniforms"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: uniforms.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::TextureView(&texture_view),
                },
            ],
        });
        SceneRenderer {
            pipeline,
            _light_texture: light_texture,
            uniforms,
            group,
            vertices,
            vertex_count: data.len() as u32,
        }
    }

    /// Writes the frame's camera, light and medium for a `size` target: a point light, or,
    /// with `spot`, the spotlight at `light.position` (whose texture `new` uploaded).
    pub fn prepare(
        &self,
        queue: &wgpu::Queue,
        camera: &Camera,
        light: &PointLight,
        spot: Option<&SpotLight>,
        medium: &Medium,
        size: (u32, u32),
    ) {
        let view_proj = camera.projection(size.0 as f32 / size.1 as f32) * camera.view();
        let (right, up, forward, tan_half, is_spot) = match spot {
            Some(s) => {
                let (r, u, f) = s.basis();
                (r, u, f, s.tan_half_fov(), 1.0)
            }
            None => (Vec3::X, Vec3::Y, Vec3::Z, 1.0, 0.0),
        };
        let u = SceneUniforms {
            view_proj: view_proj.to_cols_array(),
            eye: camera.eye.extend(1.0).to_array(),
            light: light.position.extend(medium.beta).to_array(),
            intensity: light.intensity.extend(0.0).to_array(),
            spot_right: right.extend(is_spot).to_array(),
            spot_up: up.extend(tan_half).to_array(),
            spot_forward: forward.extend(0.0).to_array(),
        };
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
    }

    /// Records the scene into `depth` (cleared to 1) and `color` (cleared to black), timed as
    /// the scope `scene` when a timer is given.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        depth: &wgpu::TextureView,
        color: &wgpu::TextureView,
        timer: Option<&mut GpuTimer>,
    ) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timer.and_then(|t| t.render_pass("scene")),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.group, &[]);
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.draw(0..self.vertex_count, 0..1);
    }

    /// Triangles drawn per frame.
    pub fn triangle_count(&self) -> u32 {
        self.vertex_count / 3
    }
}
