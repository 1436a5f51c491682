//! The wgpu side of the environment-light pass.

use super::cpu::{self, SampledDirection};
use super::plan::{EnvShadowPlan, EnvStage, ObjectPlan};
use super::{Decision, EnvFrame, EnvMesh, EnvMethod, EnvShadowConfig, EnvTargets, EnvVertex};
use crate::Error;
use crate::envmap::EnvironmentMap;
use crate::gpu::bind_group;
use crate::gpu::targets::check_target;
use crate::gpu::{GpuTimer, create_shader_module, f32_to_f16};
use crate::scene::{LightTexture, Material};
use glam::{Mat3, Mat4, Vec3, Vec4};
use std::collections::HashMap;

/// A mesh uploaded with [`EnvShadowPass::insert_mesh`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EnvMeshId(u32);

/// A material texture uploaded with [`EnvShadowPass::insert_texture`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EnvTextureId(u32);

/// Dynamic-offset stride of the per-layer, per-dispatch and per-draw uniforms.
const STRIDE: u64 = 256;
/// `vis_offset` meaning V ≡ 1.
const NO_VISIBILITY: u32 = u32::MAX;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuModel {
    model: [f32; 16],
    normal: [[f32; 4]; 3],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct GpuDirection {
    view_proj: [f32; 16],
    dir: [f32; 4],
    radiance: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct VisParams {
    instance: u32,
    vertex_count: u32,
    out_offset: u32,
    direction_count: u32,
    window: [[f32; 4]; 2],
    atlas: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [f32; 16],
    eye: [f32; 4],
    env_info: [f32; 4],
    to_map: [[f32; 4]; 3],
    table_info: [u32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawUniform {
    instance: u32,
    vis_offset: u32,
    kind: u32,
    atlas: u32,
    albedo: [f32; 4],
    specular: [f32; 4],
    params: [f32; 4],
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    vertex_count: u32,
    bounds: (Vec3, Vec3),
    convex: bool,
    group: wgpu::BindGroup,
    /// 0: visibility per vertex; else per texel of a `atlas`² UV atlas.
    atlas: u32,
}

/// One receiver's UV atlas: world position and normal per texel, rasterised each frame its
/// visibility runs.
struct Atlas {
    size: u32,
    position: wgpu::TextureView,
    normal: wgpu::TextureView,
    group: wgpu::BindGroup,
}

struct Layouts {
    shadow: wgpu::BindGroupLayout,
    vis: wgpu::BindGroupLayout,
    mesh: wgpu::BindGroupLayout,
    atlas_draw: wgpu::BindGroupLayout,
    atlas: wgpu::BindGroupLayout,
    frame: wgpu::BindGroupLayout,
    draw: wgpu::BindGroupLayout,
}

/// What `set_environment` built.
struct Environment {
    generation: u64,
    to_world: Mat3,
    directions: Vec<SampledDirection>,
    size: (u32, u32),
    levels: u32,
    view: wgpu::TextureView,
    _texture: wgpu::Texture,
    /// How long the CPU lighting table took.
    lighting_ms: f64,
}

struct ShadowMaps {
    layers: u32,
    size: u32,
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    array_view: wgpu::TextureView,
}

/// A growable GPU buffer.
struct Grow {
    buffer: wgpu::Buffer,
    size: u64,
}

struct DrawCmd {
    mesh: usize,
    instance: u32,
    offset: u32,
    entry: &'static str,
    textures: (u32, u32),
}

struct Prepared {
    plan: EnvShadowPlan,
    size: (u32, u32),
    run_shadow: bool,
    shadow_draws: Vec<(usize, u32)>,
    /// (mesh, parameter offset, invocations, atlas instance).
    vis_dispatches: Vec<(usize, u32, u32, Option<usize>)>,
    draws: Vec<DrawCmd>,
    shadow_key: Vec<u32>,
    vis_key: Vec<u32>,
}

/// Dynamic shadows for image-based lighting (see the [module docs](super)).
///
/// `new` creates layouts and samplers; `set_environment` draws the directions and uploads the
/// map; `prepare` validates a frame, fits the shadow maps, decides the [`EnvShadowPlan`] and
/// uploads what changed; `record` encodes into the caller's encoder and never submits.
pub struct EnvShadowPass {
    config: EnvShadowConfig,
    layouts: Layouts,
    meshes: Vec<GpuMesh>,
    textures: Vec<wgpu::TextureView>,
    white: wgpu::TextureView,
    /// 1×1 white, bound where a material has no texture (filled by the first `prepare`).
    white_texture: wgpu::Texture,
    white_ready: bool,
    last_fits: Vec<cpu::ShadowFit>,
    /// The environment generation the last `prepare` saw.
    last_generation: u64,
    env_sampler: wgpu::Sampler,
    shadow_sampler: wgpu::Sampler,
    material_sampler: wgpu::Sampler,
    env: Option<Environment>,
    generation: u64,
    table: wgpu::Buffer,
    shadow: Option<ShadowMaps>,
    models: Grow,
    dirs: Grow,
    layer_uniforms: Grow,
    vis_params: Grow,
    coeffs: Grow,
    draw_uniforms: Grow,
    frame_uniform: wgpu::Buffer,
    shadow_group: Option<wgpu::BindGroup>,
    vis_group: Option<wgpu::BindGroup>,
    frame_group: Option<wgpu::BindGroup>,
    draw_groups: HashMap<(u32, u32), wgpu::BindGroup>,
    atlases: HashMap<usize, Atlas>,
    atlas_draw_group: Option<wgpu::BindGroup>,
    render_pipelines: HashMap<&'static str, wgpu::RenderPipeline>,
    compute_pipelines: HashMap<&'static str, wgpu::ComputePipeline>,
    prepared: Option<Prepared>,
    /// The keys of the last recorded shadow maps and visibility.
    recorded_shadow_key: std::sync::Mutex<Option<Vec<u32>>>,
    recorded_vis_key: std::sync::Mutex<Option<Vec<u32>>>,
}

fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name,
        reason: reason.into(),
    }
}

fn entry(
    binding: u32,
    stages: wgpu::ShaderStages,
    ty: wgpu::BindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: stages,
        ty,
        count: None,
    }
}

fn uniform(dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

fn storage(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

fn texture(
    sample_type: wgpu::TextureSampleType,
    dim: wgpu::TextureViewDimension,
) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type,
        view_dimension: dim,
        multisampled: false,
    }
}

fn layout(
    device: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries,
    })
}

/// A uniform slice of one `T` at a dynamic offset.
fn dynamic_binding<T>(buffer: &wgpu::Buffer) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer,
        offset: 0,
        size: wgpu::BufferSize::new(std::mem::size_of::<T>() as u64),
    })
}

impl Grow {
    fn new(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, size: u64) -> Grow {
        let size = size.max(256);
        Grow {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            }),
            size,
        }
    }

    /// Makes room for `bytes`; true if the buffer was replaced (bind groups must be rebuilt).
    fn ensure(&mut self, device: &wgpu::Device, bytes: u64) -> bool {
        if bytes <= self.size {
            return false;
        }
        // Room to grow, but never past what one storage binding may hold (the buffers are bound
        // whole).
        let limits = device.limits();
        let cap = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let size = bytes.next_power_of_two().max(256).min(cap).max(bytes);
        self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("crepuscular env buffer"),
            size,
            usage: self.buffer.usage(),
            mapped_at_creation: false,
        });
        self.size = size;
        true
    }
}

/// `Material` → (kind, albedo, specular, param).
fn material_uniform(m: &Material) -> (u32, Vec3, Vec3, f32) {
    match *m {
        Material::Lambert { albedo } => (0, albedo, Vec3::ZERO, 0.0),
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => (1, albedo, specular, exponent),
        Material::Ggx {
            albedo,
            f0,
            roughness,
        } => (2, albedo, f0, roughness),
    }
}

fn cols3(m: Mat3) -> [[f32; 4]; 3] {
    [
        m.x_axis.extend(0.0).into(),
        m.y_axis.extend(0.0).into(),
        m.z_axis.extend(0.0).into(),
    ]
}

/// World bounding sphere of a box under a transform.
fn world_sphere(bounds: (Vec3, Vec3), t: &Mat4) -> (Vec3, f32, [Vec3; 8]) {
    let (lo, hi) = bounds;
    let corners = [0, 1, 2, 3, 4, 5, 6, 7].map(|k| {
        t.transform_point3(Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        ))
    });
    let (mut a, mut b) = (corners[0], corners[0]);
    for c in &corners {
        a = a.min(*c);
        b = b.max(*c);
    }
    (0.5 * (a + b), 0.5 * (b - a).length(), corners)
}

impl EnvShadowPass {
    /// Creates the pass: layouts, samplers and small buffers. No pipeline is built until a
    /// frame needs it.
    ///
    /// Errors: unsupported formats, or sizes out of the documented ranges or the device's
    /// limits.
    pub fn new(device: &wgpu::Device, config: &EnvShadowConfig) -> Result<Self, Error> {
        let limits = device.limits();
        if !matches!(
            config.color_format,
            wgpu::TextureFormat::Rgba16Float | wgpu::TextureFormat::Rgba32Float
        ) {
            return Err(invalid(
                "color_format",
                format!(
                    "must be Rgba16Float or Rgba32Float, got {:?}",
                    config.color_format
                ),
            ));
        }
        if !matches!(
            config.depth_format,
            wgpu::TextureFormat::Depth32Float | wgpu::TextureFormat::Depth24Plus
        ) {
            return Err(invalid(
                "depth_format",
                format!(
                    "must be Depth32Float or Depth24Plus, got {:?}",
                    config.depth_format
                ),
            ));
        }
        if !(1..=256).contains(&config.directions)
            || config.directions > limits.max_texture_array_layers
        {
            return Err(invalid(
                "directions",
                format!(
                    "must be in 1..=256 and ≤ the device's {} array layers, got {}",
                    limits.max_texture_array_layers, config.directions
                ),
            ));
        }
        if !(16..=4096).contains(&config.shadow_map_size)
            || config.shadow_map_size > limits.max_texture_dimension_2d
        {
            return Err(invalid(
                "shadow_map_size",
                format!("must be in 16..=4096, got {}", config.shadow_map_size),
            ));
        }
        if !(2..=6).contains(&config.bands) {
            return Err(invalid(
                "bands",
                format!("must be in 2..=6, got {}", config.bands),
            ));
        }
        if !(1..=1024).contains(&config.glossy_samples) {
            return Err(invalid(
                "glossy_samples",
                format!("must be in 1..=1024, got {}", config.glossy_samples),
            ));
        }
        let (tw, th) = config.lighting_table_size;
        if !(1..=512).contains(&tw)
            || !(1..=512).contains(&th)
            || !(1..=1024).contains(&config.lighting_env_width)
        {
            return Err(invalid(
                "lighting_table_size",
                format!(
                    "table sides and lighting_env_width must be in 1..=512 / 1..=1024, got {tw}×{th}, {}",
                    config.lighting_env_width
                ),
            ));
        }
        use wgpu::ShaderStages as S;
        let vf = S::VERTEX | S::FRAGMENT;
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let d2 = wgpu::TextureViewDimension::D2;
        let d2a = wgpu::TextureViewDimension::D2Array;
        let depth = wgpu::TextureSampleType::Depth;
        let cmp = wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison);
        let filt = wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering);
        let layouts = Layouts {
            shadow: layout(
                device,
                "env shadow",
                &[
                    entry(0, S::VERTEX, uniform(true)),
                    entry(1, S::VERTEX, storage(true)),
                ],
            ),
            vis: layout(
                device,
                "env visibility",
                &[
                    entry(0, S::COMPUTE, uniform(true)),
                    entry(1, S::COMPUTE, storage(true)),
                    entry(2, S::COMPUTE, storage(true)),
                    entry(3, S::COMPUTE, texture(depth, d2a)),
                    entry(4, S::COMPUTE, cmp),
                    entry(5, S::COMPUTE, storage(false)),
                ],
            ),
            mesh: layout(device, "env mesh", &[entry(0, S::COMPUTE, storage(true))]),
            atlas_draw: layout(
                device,
                "env atlas draw",
                &[entry(0, S::VERTEX, storage(true))],
            ),
            atlas: layout(
                device,
                "env atlas",
                &[
                    entry(
                        0,
                        S::COMPUTE,
                        texture(wgpu::TextureSampleType::Float { filterable: false }, d2),
                    ),
                    entry(
                        1,
                        S::COMPUTE,
                        texture(wgpu::TextureSampleType::Float { filterable: false }, d2),
                    ),
                ],
            ),
            frame: layout(
                device,
                "env frame",
                &[
                    entry(0, vf, uniform(false)),
                    entry(1, vf, storage(true)),
                    entry(2, vf, storage(true)),
                    entry(3, S::FRAGMENT, storage(true)),
                    entry(4, S::FRAGMENT, texture(float, d2)),
                    entry(5, S::FRAGMENT, filt),
                    entry(6, S::FRAGMENT, storage(true)),
                    entry(7, S::FRAGMENT, texture(depth, d2a)),
                    entry(8, S::FRAGMENT, cmp),
                ],
            ),
            draw: layout(
                device,
                "env draw",
                &[
                    entry(0, vf, uniform(true)),
                    entry(1, S::FRAGMENT, texture(float, d2)),
                    entry(2, S::FRAGMENT, texture(float, d2)),
                    entry(3, S::FRAGMENT, filt),
                ],
            ),
        };
        let sampler = |label, u, compare, mip| {
            device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some(label),
                address_mode_u: u,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: mip,
                compare,
                ..Default::default()
            })
        };
        let env_sampler = sampler(
            "env map",
            wgpu::AddressMode::Repeat,
            None,
            wgpu::MipmapFilterMode::Linear,
        );
        let shadow_sampler = sampler(
            "env shadow",
            wgpu::AddressMode::ClampToEdge,
            Some(wgpu::CompareFunction::LessEqual),
            wgpu::MipmapFilterMode::Nearest,
        );
        let material_sampler = sampler(
            "env material",
            wgpu::AddressMode::Repeat,
            None,
            wgpu::MipmapFilterMode::Nearest,
        );
        let white_tex = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("env white"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let u = wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST;
        let st = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let table_bytes = u64::from(tw * th) * u64::from(config.bands * config.bands) * 16;
        let pass = EnvShadowPass {
            config: config.clone(),
            table: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("env lighting table"),
                size: table_bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            frame_uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("env frame"),
                size: std::mem::size_of::<FrameUniform>() as u64,
                usage: u,
                mapped_at_creation: false,
            }),
            models: Grow::new(device, "env models", st, 4096),
            dirs: Grow::new(device, "env directions", st, 96 * 256),
            layer_uniforms: Grow::new(device, "env layers", u, STRIDE * 64),
            vis_params: Grow::new(device, "env visibility params", u, STRIDE * 16),
            coeffs: Grow::new(
                device,
                "env coefficients",
                st | wgpu::BufferUsages::COPY_SRC,
                1 << 16,
            ),
            draw_uniforms: Grow::new(device, "env draws", u, STRIDE * 16),
            white: white_tex.create_view(&Default::default()),
            white_texture: white_tex,
            white_ready: false,
            last_fits: Vec::new(),
            last_generation: 0,
            layouts,
            meshes: Vec::new(),
            textures: Vec::new(),
            env_sampler,
            shadow_sampler,
            material_sampler,
            env: None,
            generation: 0,
            shadow: None,
            shadow_group: None,
            vis_group: None,
            frame_group: None,
            draw_groups: HashMap::new(),
            atlases: HashMap::new(),
            atlas_draw_group: None,
            render_pipelines: HashMap::new(),
            compute_pipelines: HashMap::new(),
            prepared: None,
            recorded_shadow_key: std::sync::Mutex::new(None),
            recorded_vis_key: std::sync::Mutex::new(None),
        };
        Ok(pass)
    }

    /// The configuration.
    pub fn config(&self) -> &EnvShadowConfig {
        &self.config
    }

    /// Uploads a mesh (vertex buffer, index buffer, and the storage view the visibility pass
    /// reads).
    pub fn insert_mesh(&mut self, device: &wgpu::Device, mesh: &EnvMesh) -> EnvMeshId {
        use wgpu::util::DeviceExt;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("env mesh vertices"),
            contents: bytemuck::cast_slice(mesh.vertices()),
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("env mesh indices"),
            contents: bytemuck::cast_slice(mesh.indices()),
            usage: wgpu::BufferUsages::INDEX,
        });
        let group = bind_group(
            device,
            "env mesh",
            &self.layouts.mesh,
            &[vertices.as_entire_binding()],
        );
        self.meshes.push(GpuMesh {
            vertices,
            indices,
            index_count: mesh.indices().len() as u32,
            vertex_count: mesh.vertices().len() as u32,
            bounds: mesh.bounds(),
            convex: mesh.is_convex(),
            group,
            atlas: 0,
        });
        EnvMeshId(self.meshes.len() as u32 - 1)
    }

    /// Uploads a receiver whose visibility is computed **per texel** of a `size`² UV atlas (the
    /// paper's alternative to per-vertex visibility) instead of per vertex: its UVs must lie in
    /// \[0, 1\]² and must not overlap (each surface point its own texel). Shading looks the
    /// coefficients up bilinearly at the pixel's UV, so shadows no longer need dense vertices.
    ///
    /// Errors: `size` outside 4..=4096 or the device's texture limit, or a UV outside \[0, 1\].
    pub fn insert_mesh_with_atlas(
        &mut self,
        device: &wgpu::Device,
        mesh: &EnvMesh,
        size: u32,
    ) -> Result<EnvMeshId, Error> {
        if !(4..=4096).contains(&size) || size > device.limits().max_texture_dimension_2d {
            return Err(invalid(
                "size",
                format!("the atlas side must be in 4..=4096, got {size}"),
            ));
        }
        if let Some(v) = mesh
            .vertices()
            .iter()
            .find(|v| !v.uv.iter().all(|c| (0.0..=1.0).contains(c)))
        {
            return Err(invalid(
                "mesh",
                format!("atlas UVs must lie in [0, 1]², got {:?}", v.uv),
            ));
        }
        let id = self.insert_mesh(device, mesh);
        self.meshes[id.0 as usize].atlas = size;
        Ok(id)
    }

    /// Uploads a material texture (linear RGB, as `Rgba16Float`; see [`super::EnvMaterial`]).
    pub fn insert_texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        image: &LightTexture,
    ) -> EnvTextureId {
        let texture = crate::gpu::create_light_texture(device, queue, image);
        self.textures.push(texture.create_view(&Default::default()));
        EnvTextureId(self.textures.len() as u32 - 1)
    }

    /// Sets the environment: draws the N directions (folded Hammersley, ∝ luminance), uploads
    /// the mip-mapped map (f16, saturating at 65504) and the level the lighting table integrates.
    /// The next frame rebuilds the lighting table, the shadow maps and the visibility.
    ///
    /// `to_world` takes the map's z-up directions to the world (for a y-up world with the map's
    /// +z at +y: `Mat3::from_rotation_x(-FRAC_PI_2)`); it must be a rotation within 10⁻³.
    ///
    /// Errors: a map wider or taller than the device allows, or a `to_world` that is not a
    /// rotation. An all-black map is valid: everything it lights is black.
    pub fn set_environment(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        env: &EnvironmentMap,
        to_world: Mat3,
    ) -> Result<(), Error> {
        let max = device.limits().max_texture_dimension_2d;
        if env.width() > max || env.height() > max {
            return Err(invalid(
                "environment",
                format!(
                    "{}×{} exceeds the device's {max} texels",
                    env.width(),
                    env.height()
                ),
            ));
        }
        let off = (to_world.transpose() * to_world - Mat3::IDENTITY).to_cols_array();
        if !(to_world.is_finite()
            && off.iter().all(|e| e.abs() <= 1e-3)
            && to_world.determinant() > 0.0)
        {
            return Err(invalid(
                "to_world",
                format!("must be a rotation, got {to_world}"),
            ));
        }
        let to_world = crate::sh::orthonormal(to_world).as_mat3();
        let directions = cpu::draw_directions(env, to_world, self.config.directions)?;
        // The mip-mapped copy.
        let chain = env.mip_chain();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("env map"),
            size: wgpu::Extent3d {
                width: env.width(),
                height: env.height(),
                depth_or_array_layers: 1,
            },
            mip_level_count: chain.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (k, level) in chain.iter().enumerate() {
            let halves: Vec<u16> = level
                .texels()
                .iter()
                .flat_map(|t| [t.x, t.y, t.z, 1.0].map(|c| f32_to_f16(c.min(cpu::ENV_TEXTURE_MAX))))
                .collect();
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: k as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                bytemuck::cast_slice(&halves),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(8 * level.width()),
                    rows_per_image: Some(level.height()),
                },
                wgpu::Extent3d {
                    width: level.width(),
                    height: level.height(),
                    depth_or_array_layers: 1,
                },
            );
        }
        // The diffuse lighting table, on the CPU (see `cpu::lighting_table`).
        let started = std::time::Instant::now();
        let level = cpu::lighting_level(env, self.config.lighting_env_width);
        let table = cpu::lighting_table(
            &level,
            to_world,
            self.config.bands as usize,
            self.config.lighting_table_size,
        );
        let texels: Vec<[f32; 4]> = table.iter().map(|t| t.extend(0.0).into()).collect();
        queue.write_buffer(&self.table, 0, bytemuck::cast_slice(&texels));
        let lighting_ms = started.elapsed().as_secs_f64() * 1e3;
        self.generation += 1;
        self.env = Some(Environment {
            generation: self.generation,
            to_world,
            directions,
            size: (env.width(), env.height()),
            levels: chain.len() as u32,
            view: texture.create_view(&Default::default()),
            _texture: texture,
            lighting_ms,
        });
        self.frame_group = None;
        Ok(())
    }

    /// The directions of the current environment (empty before `set_environment` or for a
    /// black map).
    pub fn directions(&self) -> &[SampledDirection] {
        self.env.as_ref().map_or(&[], |e| &e.directions)
    }

    /// The pipelines built so far, by entry point.
    pub fn built_pipelines(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .render_pipelines
            .keys()
            .chain(self.compute_pipelines.keys())
            .map(|s| s.to_string())
            .collect();
        v.sort();
        v
    }

    /// The shadow-map array (`Depth32Float`, one layer per direction), once built.
    pub fn shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow.as_ref().map(|s| &s.texture)
    }

    /// The world → clip matrices of the last prepared frame's shadow maps.
    pub fn shadow_fits(&self) -> &[cpu::ShadowFit] {
        &self.last_fits
    }

    fn validate(&self, device: &wgpu::Device, frame: &EnvFrame<'_>) -> Result<(), Error> {
        frame.camera.validate()?;
        let max = device.limits().max_texture_dimension_2d;
        let (w, h) = frame.size;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(Error::InvalidSize(format!(
                "target {w}×{h}: each side must be in 1..={max}"
            )));
        }
        for (i, inst) in frame.instances.iter().enumerate() {
            if inst.mesh.0 as usize >= self.meshes.len() {
                return Err(invalid(
                    "instances",
                    format!("instance {i}: unknown mesh {:?}", inst.mesh),
                ));
            }
            let det = Mat3::from_mat4(inst.transform).determinant();
            if !(inst.transform.is_finite() && det.is_finite() && det.abs() > 1e-12) {
                return Err(invalid(
                    "instances",
                    format!(
                        "instance {i}: the transform must be finite and invertible, got {}",
                        inst.transform
                    ),
                ));
            }
            inst.material.brdf.validate()?;
            for t in [inst.material.albedo_texture, inst.material.gloss_texture]
                .into_iter()
                .flatten()
            {
                if t.0 as usize >= self.textures.len() {
                    return Err(invalid(
                        "instances",
                        format!("instance {i}: unknown texture {t:?}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Validates the frame, decides the [`EnvShadowPlan`], fits the shadow maps and uploads
    /// what changed. Nothing is recorded here.
    ///
    /// Errors: no environment yet, an invalid camera, size, transform, material or id.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &EnvFrame<'_>,
    ) -> Result<EnvShadowPlan, Error> {
        if self.env.is_none() {
            return Err(invalid(
                "environment",
                "call set_environment before prepare",
            ));
        }
        self.validate(device, frame)?;
        if !self.white_ready {
            let one = f32_to_f16(1.0);
            queue.write_texture(
                self.white_texture.as_image_copy(),
                bytemuck::cast_slice(&[one; 4]),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(8),
                    rows_per_image: Some(1),
                },
                wgpu::Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 1,
                },
            );
            self.white_ready = true;
        }
        let env = self.env.as_ref().expect("checked above");
        let generation = env.generation;
        let n = env.directions.len() as u32;
        let bands = self.config.bands;
        let b2 = bands * bands;
        let size = self.config.shadow_map_size;
        let brute = frame.method == EnvMethod::BruteForce;
        let mut dirty = self.frame_group.is_none();

        // Models.
        let models: Vec<GpuModel> = frame
            .instances
            .iter()
            .map(|i| GpuModel {
                model: i.transform.to_cols_array(),
                normal: cols3(Mat3::from_mat4(i.transform).inverse().transpose()),
            })
            .collect();
        let bytes = (models.len().max(1) * std::mem::size_of::<GpuModel>()) as u64;
        dirty |= self.models.ensure(device, bytes);
        if !models.is_empty() {
            queue.write_buffer(&self.models.buffer, 0, bytemuck::cast_slice(&models));
        }

        // Shadow-map fits to the casters' world boxes.
        let spheres: Vec<(Vec3, f32, [Vec3; 8])> = frame
            .instances
            .iter()
            .map(|i| world_sphere(self.meshes[i.mesh.0 as usize].bounds, &i.transform))
            .collect();
        let casters: Vec<usize> = (0..frame.instances.len())
            .filter(|&i| frame.instances[i].casts)
            .collect();
        let corners: Vec<Vec3> = casters.iter().flat_map(|&i| spheres[i].2).collect();
        let fits: Vec<cpu::ShadowFit> = env
            .directions
            .iter()
            .map(|d| cpu::fit_shadow_map(d.dir, &corners, size))
            .collect();
        let gpu_dirs: Vec<GpuDirection> = env
            .directions
            .iter()
            .zip(&fits)
            .map(|(d, f)| GpuDirection {
                view_proj: f.view_proj.to_cols_array(),
                dir: d.dir.extend(d.weight).into(),
                radiance: (d.radiance / (n as f32 * d.pdf)).extend(f.texel).into(),
            })
            .collect();
        dirty |= self
            .dirs
            .ensure(device, (gpu_dirs.len().max(1) * 96) as u64);
        if !gpu_dirs.is_empty() {
            queue.write_buffer(&self.dirs.buffer, 0, bytemuck::cast_slice(&gpu_dirs));
        }
        let layers = n.max(1);
        let mut shadow_new = false;
        if !self
            .shadow
            .as_ref()
            .is_some_and(|s| s.layers == layers && s.size == size)
        {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("env shadow maps"),
                size: wgpu::Extent3d {
                    width: size,
                    height: size,
                    depth_or_array_layers: layers,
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
            let layer_views = (0..layers)
                .map(|k| {
                    texture.create_view(&wgpu::TextureViewDescriptor {
                        label: Some("env shadow layer"),
                        dimension: Some(wgpu::TextureViewDimension::D2),
                        base_array_layer: k,
                        array_layer_count: Some(1),
                        ..Default::default()
                    })
                })
                .collect();
            let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
                label: Some("env shadow array"),
                dimension: Some(wgpu::TextureViewDimension::D2Array),
                ..Default::default()
            });
            self.shadow = Some(ShadowMaps {
                layers,
                size,
                texture,
                layer_views,
                array_view,
            });
            shadow_new = true;
            dirty = true;
        }
        dirty |= self
            .layer_uniforms
            .ensure(device, u64::from(layers) * STRIDE);
        for (k, f) in fits.iter().enumerate() {
            queue.write_buffer(
                &self.layer_uniforms.buffer,
                k as u64 * STRIDE,
                bytemuck::cast_slice(&f.view_proj.to_cols_array()),
            );
        }

        // The plan.
        let mut plan = EnvShadowPlan::new(n, bands);
        if n == 0 {
            plan.set(
                EnvStage::Directions,
                Decision::Skip,
                "the map is black: no directions, every receiver is black",
            );
        } else if generation != self.last_generation {
            plan.set(
                EnvStage::Directions,
                Decision::Run,
                format!("{n} directions drawn by set_environment for the new map"),
            );
        } else {
            plan.set(
                EnvStage::Directions,
                Decision::Reuse,
                "the map has not changed",
            );
        }
        // The table is built and uploaded by `set_environment`, like the directions.
        if brute {
            plan.set(
                EnvStage::LightingTable,
                Decision::Skip,
                "brute force lights every pixel from the N directions",
            );
        } else if generation == self.last_generation {
            plan.set(
                EnvStage::LightingTable,
                Decision::Reuse,
                "the map has not changed",
            );
        } else {
            plan.set(
                EnvStage::LightingTable,
                Decision::Run,
                format!(
                    "new map (computed on the CPU by set_environment in {:.1} ms)",
                    env.lighting_ms
                ),
            );
        }
        let mut shadow_key = vec![generation as u32, (generation >> 32) as u32, size, n];
        for &i in &casters {
            shadow_key.push(frame.instances[i].mesh.0);
            shadow_key.extend(
                frame.instances[i]
                    .transform
                    .to_cols_array()
                    .map(f32::to_bits),
            );
        }
        let recorded_shadow = self
            .recorded_shadow_key
            .lock()
            .map(|k| k.clone())
            .unwrap_or(None);
        let shadow_valid = !shadow_new && recorded_shadow.as_ref() == Some(&shadow_key);
        let has_shadows = n > 0 && !casters.is_empty();
        let run_shadow;
        if n == 0 {
            plan.set(EnvStage::ShadowMaps, Decision::Skip, "the map is black");
            run_shadow = false;
        } else if casters.is_empty() {
            plan.set(
                EnvStage::ShadowMaps,
                Decision::Skip,
                "no instance casts: V ≡ 1",
            );
            run_shadow = false;
        } else if shadow_valid {
            plan.set(
                EnvStage::ShadowMaps,
                Decision::Reuse,
                "casters and map unchanged",
            );
            run_shadow = false;
        } else {
            plan.set(
                EnvStage::ShadowMaps,
                Decision::Run,
                format!("{n} maps of {size}² from {} casters", casters.len()),
            );
            run_shadow = true;
        }

        // Which receivers need visibility.
        let mut needs = Vec::new();
        for (i, inst) in frame.instances.iter().enumerate() {
            if !inst.receives {
                continue;
            }
            let (decision, reason) = if brute {
                (
                    Decision::Skip,
                    "brute force tests the maps per pixel".to_string(),
                )
            } else if !has_shadows {
                (Decision::Skip, "no shadow maps: V ≡ 1".to_string())
            } else {
                let mesh = &self.meshes[inst.mesh.0 as usize];
                let own = inst.casts && !mesh.convex;
                let other = casters.iter().any(|&c| {
                    c != i
                        && env.directions.iter().any(|d| {
                            cpu::caster_reaches(
                                (spheres[i].0, spheres[i].1),
                                (spheres[c].0, spheres[c].1),
                                d.dir,
                            )
                        })
                });
                if own || other {
                    needs.push(i);
                    let per = match mesh.atlas {
                        0 => "per vertex".to_string(),
                        a => format!("per texel of a {a}² atlas"),
                    };
                    (
                        Decision::Run,
                        format!(
                            "{}, {per}",
                            if other {
                                "other casters reach it"
                            } else {
                                "it can shadow itself (not convex)"
                            }
                        ),
                    )
                } else {
                    (
                        Decision::Skip,
                        if inst.casts && mesh.convex {
                            "convex, and no other caster reaches it in any sampled direction: V ≡ 1"
                        } else {
                            "no caster reaches it in any sampled direction: V ≡ 1"
                        }
                        .to_string(),
                    )
                }
            };
            plan.objects.push(ObjectPlan {
                instance: i,
                visibility: decision,
                reason,
            });
        }
        let mut vis_key = shadow_key.clone();
        vis_key.push(u32::MAX);
        let mut offsets = HashMap::new();
        let mut total = 0u64;
        for &i in &needs {
            let inst = &frame.instances[i];
            vis_key.push(i as u32);
            vis_key.push(inst.mesh.0);
            vis_key.extend(inst.transform.to_cols_array().map(f32::to_bits));
            offsets.insert(i, total as u32);
            let mesh = &self.meshes[inst.mesh.0 as usize];
            let points = if mesh.atlas > 0 {
                u64::from(mesh.atlas) * u64::from(mesh.atlas)
            } else {
                u64::from(mesh.vertex_count)
            };
            total += points * u64::from(b2);
        }
        let limits = device.limits();
        let max_binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        if total * 4 > max_binding {
            return Err(invalid(
                "instances",
                format!(
                    "the receivers' visibility needs {} MiB of coefficients, more than the device's {} MiB storage binding (fewer vertices, smaller atlases or fewer bands)",
                    (total * 4) >> 20,
                    max_binding >> 20
                ),
            ));
        }
        let coeffs_new = self.coeffs.ensure(device, total.max(1) * 4);
        dirty |= coeffs_new;
        let recorded_vis = self
            .recorded_vis_key
            .lock()
            .map(|k| k.clone())
            .unwrap_or(None);
        let vis_valid = !coeffs_new && !run_shadow && recorded_vis.as_ref() == Some(&vis_key);
        let run_vis = !needs.is_empty() && !vis_valid;
        if needs.is_empty() {
            plan.set(
                EnvStage::Visibility,
                Decision::Skip,
                if brute {
                    "brute force"
                } else {
                    "no receiver needs visibility"
                },
            );
        } else if vis_valid {
            plan.set(
                EnvStage::Visibility,
                Decision::Reuse,
                "shadow maps and receivers unchanged",
            );
            for o in &mut plan.objects {
                if o.visibility == Decision::Run {
                    o.visibility = Decision::Reuse;
                    o.reason = "unchanged since the last frame".into();
                }
            }
        } else {
            plan.set(
                EnvStage::Visibility,
                Decision::Run,
                format!(
                    "{} receivers, {} vertices",
                    needs.len(),
                    total / u64::from(b2)
                ),
            );
        }
        // Visibility dispatch parameters.
        let window = self.config.window.factors(bands as usize);
        let mut wv = [[0.0f32; 4]; 2];
        for (l, f) in window.iter().enumerate() {
            wv[l / 4][l % 4] = *f as f32;
        }
        dirty |= self
            .vis_params
            .ensure(device, (needs.len().max(1) as u64) * STRIDE);
        let mut vis_dispatches = Vec::new();
        for &i in &needs {
            let size = self.meshes[frame.instances[i].mesh.0 as usize].atlas;
            if size > 0 && self.atlases.get(&i).is_none_or(|a| a.size != size) {
                let target = |label| {
                    device
                        .create_texture(&wgpu::TextureDescriptor {
                            label: Some(label),
                            size: wgpu::Extent3d {
                                width: size,
                                height: size,
                                depth_or_array_layers: 1,
                            },
                            mip_level_count: 1,
                            sample_count: 1,
                            dimension: wgpu::TextureDimension::D2,
                            format: wgpu::TextureFormat::Rgba32Float,
                            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                                | wgpu::TextureUsages::TEXTURE_BINDING
                                | wgpu::TextureUsages::COPY_SRC,
                            view_formats: &[],
                        })
                        .create_view(&Default::default())
                };
                let (position, normal) = (target("env atlas position"), target("env atlas normal"));
                let group = bind_group(
                    device,
                    "env atlas",
                    &self.layouts.atlas,
                    &[
                        wgpu::BindingResource::TextureView(&position),
                        wgpu::BindingResource::TextureView(&normal),
                    ],
                );
                self.atlases.insert(
                    i,
                    Atlas {
                        size,
                        position,
                        normal,
                        group,
                    },
                );
            }
        }
        for (k, &i) in needs.iter().enumerate() {
            let mesh = &self.meshes[frame.instances[i].mesh.0 as usize];
            let p = VisParams {
                instance: i as u32,
                vertex_count: mesh.vertex_count,
                out_offset: offsets[&i],
                direction_count: n,
                window: wv,
                atlas: [mesh.atlas, 0, 0, 0],
            };
            queue.write_buffer(
                &self.vis_params.buffer,
                k as u64 * STRIDE,
                bytemuck::bytes_of(&p),
            );
            vis_dispatches.push((
                frame.instances[i].mesh.0 as usize,
                (k as u64 * STRIDE) as u32,
                if mesh.atlas > 0 {
                    mesh.atlas * mesh.atlas
                } else {
                    mesh.vertex_count
                },
                (mesh.atlas > 0).then_some(i),
            ));
        }

        // Draws.
        let receivers: Vec<usize> = (0..frame.instances.len())
            .filter(|&i| frame.instances[i].receives)
            .collect();
        let draw_bytes = (receivers.len().max(1) as u64) * STRIDE;
        if self.draw_uniforms.ensure(device, draw_bytes) {
            self.draw_groups.clear();
        }
        let mut draws = Vec::new();
        let (mut lambert, mut glossy) = (0, 0);
        for (k, &i) in receivers.iter().enumerate() {
            let inst = &frame.instances[i];
            let (kind, albedo, specular, param) = material_uniform(&inst.material.brdf);
            let entry = if brute {
                "fs_brute"
            } else if kind == 0 {
                lambert += 1;
                "fs_lambert"
            } else {
                glossy += 1;
                if kind == 1 { "fs_phong" } else { "fs_ggx" }
            };
            let vis_offset = if brute {
                NO_VISIBILITY
            } else {
                offsets.get(&i).copied().unwrap_or(NO_VISIBILITY)
            };
            let u = DrawUniform {
                instance: i as u32,
                vis_offset,
                kind,
                atlas: self.meshes[inst.mesh.0 as usize].atlas,
                albedo: albedo.extend(0.0).into(),
                specular: specular.extend(0.0).into(),
                params: Vec4::new(param, 0.0, 0.0, 0.0).into(),
            };
            queue.write_buffer(
                &self.draw_uniforms.buffer,
                k as u64 * STRIDE,
                bytemuck::bytes_of(&u),
            );
            let tex = |t: Option<super::EnvTextureId>| t.map_or(u32::MAX, |t| t.0);
            draws.push(DrawCmd {
                mesh: inst.mesh.0 as usize,
                instance: i as u32,
                offset: (k as u64 * STRIDE) as u32,
                entry,
                textures: (
                    tex(inst.material.albedo_texture),
                    tex(inst.material.gloss_texture),
                ),
            });
        }
        if brute {
            plan.set(
                EnvStage::BruteForce,
                if receivers.is_empty() {
                    Decision::Skip
                } else {
                    Decision::Run
                },
                format!("{} receivers × {n} maps per pixel", receivers.len()),
            );
            plan.set(EnvStage::Diffuse, Decision::Skip, "brute force");
            plan.set(EnvStage::Glossy, Decision::Skip, "brute force");
        } else {
            plan.set(EnvStage::BruteForce, Decision::Skip, "SH visibility");
            if lambert > 0 {
                plan.set(
                    EnvStage::Diffuse,
                    Decision::Run,
                    format!("{lambert} Lambert receivers"),
                );
            } else {
                plan.set(EnvStage::Diffuse, Decision::Skip, "no Lambert receivers");
            }
            if glossy > 0 {
                plan.set(
                    EnvStage::Glossy,
                    Decision::Run,
                    format!(
                        "{glossy} Phong/GGX receivers, {} samples each",
                        self.config.glossy_samples
                    ),
                );
            } else {
                plan.set(
                    EnvStage::Glossy,
                    Decision::Skip,
                    "diffuse-only scene: no glossy pipeline",
                );
            }
        }

        // The frame uniform.
        let env = self.env.as_ref().expect("checked above");
        let cam = frame.camera;
        let aspect = frame.size.0 as f32 / frame.size.1 as f32;
        let fu = FrameUniform {
            view_proj: (cam.projection(aspect) * cam.view()).to_cols_array(),
            eye: cam.eye.extend(1.0).into(),
            env_info: [
                env.size.0 as f32,
                env.size.1 as f32,
                (env.levels - 1) as f32,
                self.config.glossy_samples as f32,
            ],
            to_map: cols3(env.to_world.transpose()),
            table_info: [
                self.config.lighting_table_size.0,
                self.config.lighting_table_size.1,
                n,
                u32::from(has_shadows),
            ],
        };
        queue.write_buffer(&self.frame_uniform, 0, bytemuck::bytes_of(&fu));

        // Pipelines and bind groups.
        if run_vis {
            self.ensure_compute(device, "visibility")?;
            if needs
                .iter()
                .any(|&i| self.meshes[frame.instances[i].mesh.0 as usize].atlas > 0)
            {
                self.ensure_compute(device, "visibility_texel")?;
                self.ensure_render(device, "atlas")?;
            }
        }
        if run_shadow {
            self.ensure_render(device, "shadow")?;
        }
        for d in &draws {
            self.ensure_render(device, d.entry)?;
        }
        if dirty {
            self.rebuild_groups(device);
        }
        for d in &draws {
            if !self.draw_groups.contains_key(&d.textures) {
                let view = |t: u32| {
                    if t == u32::MAX {
                        &self.white
                    } else {
                        &self.textures[t as usize]
                    }
                };
                let g = bind_group(
                    device,
                    "env draw",
                    &self.layouts.draw,
                    &[
                        dynamic_binding::<DrawUniform>(&self.draw_uniforms.buffer),
                        wgpu::BindingResource::TextureView(view(d.textures.0)),
                        wgpu::BindingResource::TextureView(view(d.textures.1)),
                        wgpu::BindingResource::Sampler(&self.material_sampler),
                    ],
                );
                self.draw_groups.insert(d.textures, g);
            }
        }
        let shadow_draws = if run_shadow {
            casters
                .iter()
                .map(|&i| (frame.instances[i].mesh.0 as usize, i as u32))
                .collect()
        } else {
            Vec::new()
        };
        self.last_fits = fits;
        self.last_generation = generation;
        self.prepared = Some(Prepared {
            plan: plan.clone(),
            size: frame.size,
            run_shadow,
            shadow_draws,
            vis_dispatches: if run_vis { vis_dispatches } else { Vec::new() },
            draws,
            shadow_key,
            vis_key,
        });
        Ok(plan)
    }

    fn rebuild_groups(&mut self, device: &wgpu::Device) {
        let (Some(env), Some(shadow)) = (self.env.as_ref(), self.shadow.as_ref()) else {
            return;
        };
        self.atlas_draw_group = Some(bind_group(
            device,
            "env atlas draw",
            &self.layouts.atlas_draw,
            &[self.models.buffer.as_entire_binding()],
        ));
        self.shadow_group = Some(bind_group(
            device,
            "env shadow",
            &self.layouts.shadow,
            &[
                dynamic_binding::<[f32; 16]>(&self.layer_uniforms.buffer),
                self.models.buffer.as_entire_binding(),
            ],
        ));
        self.vis_group = Some(bind_group(
            device,
            "env visibility",
            &self.layouts.vis,
            &[
                dynamic_binding::<VisParams>(&self.vis_params.buffer),
                self.models.buffer.as_entire_binding(),
                self.dirs.buffer.as_entire_binding(),
                wgpu::BindingResource::TextureView(&shadow.array_view),
                wgpu::BindingResource::Sampler(&self.shadow_sampler),
                self.coeffs.buffer.as_entire_binding(),
            ],
        ));
        self.frame_group = Some(bind_group(
            device,
            "env frame",
            &self.layouts.frame,
            &[
                self.frame_uniform.as_entire_binding(),
                self.models.buffer.as_entire_binding(),
                self.coeffs.buffer.as_entire_binding(),
                self.table.as_entire_binding(),
                wgpu::BindingResource::TextureView(&env.view),
                wgpu::BindingResource::Sampler(&self.env_sampler),
                self.dirs.buffer.as_entire_binding(),
                wgpu::BindingResource::TextureView(&shadow.array_view),
                wgpu::BindingResource::Sampler(&self.shadow_sampler),
            ],
        ));
    }

    fn ensure_compute(&mut self, device: &wgpu::Device, entry: &'static str) -> Result<(), Error> {
        if self.compute_pipelines.contains_key(entry) {
            return Ok(());
        }
        let layouts: Vec<Option<&wgpu::BindGroupLayout>> = if entry == "visibility_texel" {
            vec![Some(&self.layouts.vis), None, Some(&self.layouts.atlas)]
        } else {
            vec![Some(&self.layouts.vis), Some(&self.layouts.mesh)]
        };
        let module = create_shader_module(device, "env/visibility.wgsl")?;
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(entry),
            bind_group_layouts: &layouts,
            immediate_size: 0,
        });
        let constants = [("BANDS", f64::from(self.config.bands))];
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        });
        self.compute_pipelines.insert(entry, pipeline);
        Ok(())
    }

    fn ensure_render(&mut self, device: &wgpu::Device, entry: &'static str) -> Result<(), Error> {
        if self.render_pipelines.contains_key(entry) {
            return Ok(());
        }
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
        let vertex_layout = wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<EnvVertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: if entry == "shadow" {
                &attributes[..1]
            } else {
                &attributes
            },
        };
        let constants = [("BANDS", f64::from(self.config.bands))];
        let pipeline = if entry == "atlas" {
            let module = create_shader_module(device, "env/atlas.wgsl")?;
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(&self.layouts.atlas_draw)],
                immediate_size: 0,
            });
            let target = Some(wgpu::ColorTargetState {
                format: wgpu::TextureFormat::Rgba32Float,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("env atlas"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_atlas"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertex_layout)],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_atlas"),
                    compilation_options: Default::default(),
                    targets: &[target.clone(), target],
                }),
                multiview_mask: None,
                cache: None,
            })
        } else if entry == "shadow" {
            let module = create_shader_module(device, "env/shadow.wgsl")?;
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(&self.layouts.shadow)],
                immediate_size: 0,
            });
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("env shadow"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_shadow"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    buffers: &[Some(vertex_layout)],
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
            })
        } else {
            let module = create_shader_module(device, "env/shade.wgsl")?;
            let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some(entry),
                bind_group_layouts: &[Some(&self.layouts.frame), Some(&self.layouts.draw)],
                immediate_size: 0,
            });
            let output_max = if self.config.color_format == wgpu::TextureFormat::Rgba16Float {
                65504.0
            } else {
                f64::from(f32::MAX)
            };
            let fs_constants = [
                ("BANDS", f64::from(self.config.bands)),
                ("OUTPUT_MAX", output_max),
            ];
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some(entry),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_shade"),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &constants,
                        ..Default::default()
                    },
                    buffers: &[Some(vertex_layout)],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: self.config.depth_format,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some(entry),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &fs_constants,
                        ..Default::default()
                    },
                    targets: &[Some(wgpu::ColorTargetState {
                        format: self.config.color_format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        self.render_pipelines.insert(entry, pipeline);
        Ok(())
    }

    fn check_targets(&self, targets: &EnvTargets<'_>, size: (u32, u32)) -> Result<(), Error> {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        check_target(
            "color",
            targets.color.texture(),
            self.config.color_format,
            usage,
            size,
        )?;
        check_target(
            "depth",
            targets.depth.texture(),
            self.config.depth_format,
            usage,
            size,
        )
    }

    /// Records the prepared frame into `encoder` (never submits).
    ///
    /// Errors: no `prepare` before, or targets whose format, size or usage do not match.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &EnvTargets<'_>,
    ) -> Result<(), Error> {
        self.record_inner(encoder, targets, None)
    }

    /// [`record`](Self::record) with timestamp queries around each pass: scopes
    /// "shadow k" (one per map), "visibility" and "shade".
    pub fn record_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &EnvTargets<'_>,
        timer: &mut GpuTimer,
    ) -> Result<(), Error> {
        self.record_inner(encoder, targets, Some(timer))
    }

    fn record_inner(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &EnvTargets<'_>,
        mut timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let p = self
            .prepared
            .as_ref()
            .ok_or_else(|| invalid("record", "call prepare first"))?;
        self.check_targets(targets, p.size)?;
        if p.run_shadow {
            let (Some(shadow), Some(group)) = (self.shadow.as_ref(), self.shadow_group.as_ref())
            else {
                return Err(invalid("record", "shadow maps missing"));
            };
            let pipeline = &self.render_pipelines["shadow"];
            for k in 0..p.plan.directions {
                let name = format!("shadow {k}");
                let ts = timer.as_mut().and_then(|t| t.render_pass(&name));
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("env shadow map"),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &shadow.layer_views[k as usize],
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(1.0),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: ts,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, group, &[(u64::from(k) * STRIDE) as u32]);
                for &(mesh, instance) in &p.shadow_draws {
                    let m = &self.meshes[mesh];
                    pass.set_vertex_buffer(0, m.vertices.slice(..));
                    pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..m.index_count, 0, instance..instance + 1);
                }
            }
        }
        for &(mesh, _, _, atlas) in &p.vis_dispatches {
            let Some(instance) = atlas else { continue };
            let (Some(a), Some(group)) =
                (self.atlases.get(&instance), self.atlas_draw_group.as_ref())
            else {
                return Err(invalid("record", "atlas targets missing"));
            };
            let clear = wgpu::Operations {
                load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                store: wgpu::StoreOp::Store,
            };
            let attachment = |view| {
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: clear,
                })
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("env atlas"),
                color_attachments: &[attachment(&a.position), attachment(&a.normal)],
                depth_stencil_attachment: None,
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            let m = &self.meshes[mesh];
            pass.set_pipeline(&self.render_pipelines["atlas"]);
            pass.set_bind_group(0, group, &[]);
            pass.set_vertex_buffer(0, m.vertices.slice(..));
            pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
            let instance = instance as u32;
            pass.draw_indexed(0..m.index_count, 0, instance..instance + 1);
        }
        if !p.vis_dispatches.is_empty() {
            let group = self
                .vis_group
                .as_ref()
                .ok_or_else(|| invalid("record", "visibility group missing"))?;
            let pipeline = &self.compute_pipelines["visibility"];
            let ts = timer.as_mut().and_then(|t| t.compute_pass("visibility"));
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("env visibility"),
                timestamp_writes: ts,
            });
            for &(mesh, offset, count, atlas) in &p.vis_dispatches {
                match atlas.and_then(|i| self.atlases.get(&i)) {
                    Some(a) => {
                        pass.set_pipeline(&self.compute_pipelines["visibility_texel"]);
                        pass.set_bind_group(0, group, &[offset]);
                        pass.set_bind_group(2, &a.group, &[]);
                    }
                    None => {
                        pass.set_pipeline(pipeline);
                        pass.set_bind_group(0, group, &[offset]);
                        pass.set_bind_group(1, &self.meshes[mesh].group, &[]);
                    }
                }
                pass.dispatch_workgroups(count.div_ceil(64), 1, 1);
            }
        }
        {
            let frame_group = self
                .frame_group
                .as_ref()
                .ok_or_else(|| invalid("record", "frame group missing"))?;
            let ts = timer.as_mut().and_then(|t| t.render_pass("shade"));
            let (color_load, depth_load) = match targets.clear {
                Some(c) => (wgpu::LoadOp::Clear(c), wgpu::LoadOp::Clear(1.0)),
                None => (wgpu::LoadOp::Load, wgpu::LoadOp::Load),
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("env shade"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: targets.color,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: color_load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: targets.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: depth_load,
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: ts,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, frame_group, &[]);
            for d in &p.draws {
                let m = &self.meshes[d.mesh];
                pass.set_pipeline(&self.render_pipelines[d.entry]);
                pass.set_bind_group(1, &self.draw_groups[&d.textures], &[d.offset]);
                pass.set_vertex_buffer(0, m.vertices.slice(..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.index_count, 0, d.instance..d.instance + 1);
            }
        }
        if p.run_shadow
            && let Ok(mut k) = self.recorded_shadow_key.lock()
        {
            *k = Some(p.shadow_key.clone());
        }
        if !p.vis_dispatches.is_empty()
            && let Ok(mut k) = self.recorded_vis_key.lock()
        {
            *k = Some(p.vis_key.clone());
        }
        Ok(())
    }

    /// The UV-atlas targets (world position with w = 1 where covered, world normal;
    /// `Rgba32Float`) of receiving instance `instance`, once its texel visibility has run.
    pub fn atlas_textures(&self, instance: usize) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.atlases
            .get(&instance)
            .map(|a| (a.position.texture(), a.normal.texture()))
    }

    /// The plan of the last `prepare`.
    pub fn plan(&self) -> Option<&EnvShadowPlan> {
        self.prepared.as_ref().map(|p| &p.plan)
    }

    /// The visibility coefficients buffer (f32, `bands²` per vertex of each receiver that ran
    /// visibility, in instance order), for tests and tools.
    pub fn coefficients_buffer(&self) -> &wgpu::Buffer {
        &self.coeffs.buffer
    }

    /// The lighting table buffer (`vec4<f32>` per coefficient; see [`cpu::lighting_table`]).
    pub fn lighting_table_buffer(&self) -> &wgpu::Buffer {
        &self.table
    }
}
