//! The caller's own scene render, one copy for the examples, the benches, the tests and the
//! stability sweep: depth with `Camera::projection` (the buffer the volumetric pass reads) and,
//! unless it is a depth-only render, a simple Lambert-shaded HDR colour.
//!
//! [`SceneRenderer`] follows the library's pattern: `new` builds the pipeline and uploads the
//! triangles once, [`SceneRenderer::prepare`] writes the per-frame uniform, and
//! [`SceneRenderer::record`] only encodes into the caller's encoder. [`render_depth`] is the
//! tests' depth-only frame of bare triangles; [`render_depth_as`] the same as an engine would
//! have it: any [`CameraMatrices`] (standard or reverse-Z, jittered, off-axis) and a sample
//! count (4: a multisampled depth buffer).
//!
//! The shading is the pass's light, unshadowed: Lambert with albedo ρ lit by the point light
//! through the medium, L = ρ/π · I · max(0, n·l) · e^(−β·d)/d² (d the distance to the light),
//! times, for a textured spotlight, its texture at the point (0 outside the frustum: the
//! lookup of `SpotLight::texture_uv` and `LightTexture::sample`, as the pass's march does it),
//! two-sided (the normal is turned towards the eye, so open meshes shade on both faces), flat
//! per triangle except on spheres. Surfaces receive no shadows: the volumetric pass darkens only
//! the air, and the colour's own attenuation towards the eye, e^(−β·t), is the pass's
//! composite's job. The sky is black.

use crate::scenes::{SceneDesc, Shape};
use crate::targets::{DEPTH_FORMAT, depth_target_samples};
use crepuscular::gpu::{GpuContext, GpuTimer, create_light_texture, depth_compare};
use crepuscular::scene::{
    Camera, CameraMatrices, DepthConvention, LightTexture, Medium, Mesh, PointLight, SpotLight,
};
use crepuscular::volumetric::{Occluder, VolumetricShadowPass};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt as _;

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

/// One vertex of the scene render: world position, normal and Lambert albedo (non-indexed, so
/// each triangle has its own normals).
type SceneVertex = [f32; 9];

/// The scene's own render: depth with [`Camera::projection`] and, unless depth-only,
/// Lambert-shaded colour (see the [module docs](self)).
pub struct SceneRenderer {
    pipeline: wgpu::RenderPipeline,
    /// The spotlight's texture (1×1 white for a point light), bound with the uniforms; `None`
    /// for a depth-only render.
    _light_texture: Option<wgpu::Texture>,
    uniforms: wgpu::Buffer,
    group: wgpu::BindGroup,
    vertices: wgpu::Buffer,
    vertex_count: u32,
    /// The depth test and clear value.
    depth: DepthConvention,
}

impl SceneRenderer {
    /// Builds the pipeline for `color_format` and uploads the world-space triangles of `scene`
    /// (position, normal, albedo per vertex: non-indexed, so each triangle has its own normal)
    /// and a spotlight's texture.
    pub fn new(ctx: &GpuContext, scene: &SceneDesc, color_format: wgpu::TextureFormat) -> Self {
        let mut data: Vec<SceneVertex> = Vec::new();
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
        let white = LightTexture::new(1, 1, vec![Vec3::ONE]).expect("a 1×1 texture is valid");
        let texture = scene.spot_texture().map_or(&white, |(t, _)| t);
        Self::build(
            ctx,
            &data,
            Some((color_format, texture)),
            DepthConvention::Standard,
            1,
        )
    }

    /// A depth-only render of world-space triangles (no colour target, no shading), as the
    /// tests' depth buffer: [`SceneRenderer::prepare_depth`], then
    /// [`SceneRenderer::record`] with no colour.
    pub fn depth_only(ctx: &GpuContext, triangles: &[[Vec3; 3]]) -> Self {
        Self::depth_only_as(ctx, triangles, DepthConvention::Standard, 1)
    }

    /// [`SceneRenderer::depth_only`] with depth convention `depth` (its compare and clear) into
    /// a depth target of `samples` samples per pixel.
    pub fn depth_only_as(
        ctx: &GpuContext,
        triangles: &[[Vec3; 3]],
        depth: DepthConvention,
        samples: u32,
    ) -> Self {
        let data: Vec<SceneVertex> = triangles
            .iter()
            .flatten()
            .map(|p| [p.x, p.y, p.z, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect();
        Self::build(ctx, &data, None, depth, samples)
    }

    /// The pipeline, buffers and bind group of `vertices`, shaded into `color` (its format and
    /// the spotlight's texture) or depth-only.
    fn build(
        ctx: &GpuContext,
        vertices: &[SceneVertex],
        color: Option<(wgpu::TextureFormat, &LightTexture)>,
        depth: DepthConvention,
        samples: u32,
    ) -> Self {
        let device = &ctx.device;
        let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("scene vertices"),
            contents: bytemuck::cast_slice(vertices),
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
        let targets = color.map(|(format, _)| [Some(format.into())]);
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("scene lambert"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_scene"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: size_of::<SceneVertex>() as u64,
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
                depth_compare: Some(depth_compare(depth)),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: samples,
                ..Default::default()
            },
            fragment: targets.as_ref().map(|targets| wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_scene"),
                compilation_options: Default::default(),
                targets,
            }),
            multiview_mask: None,
            cache: None,
        });
        // A depth-only pipeline's layout (derived from its vertex stage) has the uniforms
        // alone; the shaded one also the spotlight's texture.
        let light_texture = color.map(|(_, t)| create_light_texture(device, &ctx.queue, t));
        let texture_view = light_texture
            .as_ref()
            .map(|t| t.create_view(&Default::default()));
        let mut entries = vec![wgpu::BindGroupEntry {
            binding: 0,
            resource: uniforms.as_entire_binding(),
        }];
        if let Some(view) = &texture_view {
            entries.push(wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::TextureView(view),
            });
        }
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("scene uniforms"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        SceneRenderer {
            pipeline,
            _light_texture: light_texture,
            uniforms,
            group,
            vertices: vertex_buffer,
            vertex_count: vertices.len() as u32,
            depth,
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
        let (right, up, forward, tan_half, is_spot) = match spot {
            Some(s) => {
                let (r, u, f) = s.basis();
                (r, u, f, s.tan_half_fov(), 1.0)
            }
            None => (Vec3::X, Vec3::Y, Vec3::Z, 1.0, 0.0),
        };
        let u = SceneUniforms {
            view_proj: view_proj(camera, size),
            eye: camera.eye.extend(1.0).to_array(),
            light: light.position.extend(medium.beta).to_array(),
            intensity: light.intensity.extend(0.0).to_array(),
            spot_right: right.extend(is_spot).to_array(),
            spot_up: up.extend(tan_half).to_array(),
            spot_forward: forward.extend(0.0).to_array(),
        };
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
    }

    /// Writes the frame's camera for a `size` target: all a depth-only render reads.
    pub fn prepare_depth(&self, queue: &wgpu::Queue, camera: &Camera, size: (u32, u32)) {
        self.prepare_depth_view_proj(queue, Mat4::from_cols_array(&view_proj(camera, size)));
    }

    /// Writes world → clip `view_proj`: all a depth-only render reads.
    pub fn prepare_depth_view_proj(&self, queue: &wgpu::Queue, view_proj: Mat4) {
        let u = SceneUniforms {
            view_proj: view_proj.to_cols_array(),
            ..bytemuck::Zeroable::zeroed()
        };
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&u));
    }

    /// Records the scene into `depth` (cleared to its far value: 1, or 0 for reverse-Z) and `color` (cleared to black; `None` for
    /// a depth-only render), timed as the scope `scene` when a timer is given.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        depth: &wgpu::TextureView,
        color: Option<&wgpu::TextureView>,
        timer: Option<&mut GpuTimer>,
    ) {
        let color_attachment = color.map(|view| wgpu::RenderPassColorAttachment {
            view,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                store: wgpu::StoreOp::Store,
            },
        });
        let color_attachments = [color_attachment];
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("scene"),
            color_attachments: if color.is_some() {
                &color_attachments
            } else {
                &[]
            },
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(self.depth.far_value()),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timer.and_then(|t| t.render_pass("scene")),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        if self.vertex_count > 0 {
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.draw(0..self.vertex_count, 0..1);
        }
    }

    /// Triangles drawn per frame.
    pub fn triangle_count(&self) -> u32 {
        self.vertex_count / 3
    }
}

/// The camera's view-projection for a `size` target, column-major.
fn view_proj(camera: &Camera, size: (u32, u32)) -> [f32; 16] {
    (camera.projection(size.0 as f32 / size.1 as f32) * camera.view()).to_cols_array()
}

/// A depth-only render of world-space `triangles` with `camera.projection` into a new
/// [`depth_target`] of `size` (`Depth32Float`, `TEXTURE_BINDING | RENDER_ATTACHMENT |
/// COPY_SRC`), submitted: the caller's depth buffer in the tests.
pub fn render_depth(
    ctx: &GpuContext,
    camera: &Camera,
    triangles: &[[Vec3; 3]],
    size: (u32, u32),
) -> wgpu::Texture {
    let view_proj = Mat4::from_cols_array(&view_proj(camera, size));
    depth_render(
        ctx,
        view_proj,
        DepthConvention::Standard,
        triangles,
        size,
        1,
    )
}

/// [`render_depth`] as an engine has it: world-space `triangles` seen by `camera` (its depth
/// convention's compare and clear) into a new depth target of `size` with `samples` samples
/// per pixel ([`depth_target_samples`]), submitted.
pub fn render_depth_as(
    ctx: &GpuContext,
    camera: &CameraMatrices,
    triangles: &[[Vec3; 3]],
    size: (u32, u32),
    samples: u32,
) -> wgpu::Texture {
    depth_render(
        ctx,
        camera.view_proj(),
        camera.depth_convention(),
        triangles,
        size,
        samples,
    )
}

/// `triangles` through `view_proj` with `depth`'s compare and clear into a new depth target of
/// `size` and `samples` samples per pixel, submitted.
fn depth_render(
    ctx: &GpuContext,
    view_proj: Mat4,
    depth: DepthConvention,
    triangles: &[[Vec3; 3]],
    size: (u32, u32),
    samples: u32,
) -> wgpu::Texture {
    let renderer = SceneRenderer::depth_only_as(ctx, triangles, depth, samples);
    renderer.prepare_depth_view_proj(&ctx.queue, view_proj);
    let target = depth_target_samples(ctx, size, samples);
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    renderer.record(
        &mut encoder,
        &target.create_view(&Default::default()),
        None,
        None,
    );
    ctx.queue.submit([encoder.finish()]);
    target
}

/// `meshes` (each a mesh and its model → world transform) inserted into `pass` in order, as
/// occluders, and their world-space triangles (for the depth buffer and the reference): what a
/// fog test over a hand-built scene does before its first frame.
pub fn insert_meshes(
    pass: &mut VolumetricShadowPass,
    device: &wgpu::Device,
    meshes: &[(Mesh, Mat4)],
) -> (Vec<Occluder>, Vec<[Vec3; 3]>) {
    let mut occluders = Vec::with_capacity(meshes.len());
    let mut triangles = Vec::new();
    for (m, t) in meshes {
        occluders.push(Occluder {
            mesh: pass.insert_mesh(device, m),
            transform: *t,
        });
        triangles.extend(m.world_triangles(t));
    }
    (occluders, triangles)
}

/// The occluders of `scene` inserted into `pass` (each mesh once, at its transform): what a
/// fog test does before its first frame.
pub fn insert_occluders(
    pass: &mut VolumetricShadowPass,
    device: &wgpu::Device,
    scene: &SceneDesc,
) -> Vec<Occluder> {
    scene
        .occluders
        .iter()
        .map(|o| Occluder {
            mesh: pass.insert_mesh(device, &o.mesh),
            transform: o.transform,
        })
        .collect()
}
