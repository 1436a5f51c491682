//! The wgpu side of [`VolumetricShadowPass`]: resources, pipelines, `prepare` and `record`.

use super::plan::{Decision, ScatteringKind, Stage, VolumetricPlan};
use super::volumes::{EdgeAdjacency, VolumeGeometry, segment_blocked};
use super::{
    Light, Method, ShadowFilter, Upsample, VolumetricFrame, VolumetricShadowConfig,
    VolumetricTargets,
};
use crate::Error;
use crate::gpu::bind_group;
use crate::gpu::targets::check_target;
use crate::gpu::{GpuTimer, create_shader_module};
use crate::scene::{Camera, Mesh, SpotLight};
use glam::{Mat4, Vec3, Vec4};
use std::collections::HashMap;
use wgpu::util::DeviceExt;

/// A mesh inserted into a [`VolumetricShadowPass`] ([`VolumetricShadowPass::insert_mesh`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(u32);

/// The uniform block of every volumetric stage (`VolumetricUniforms` in
/// `shaders/volumetric/common.wgsl`; the field comments there say what each lane holds).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VolumetricUniforms {
    /// xyz eye; w near.
    pub eye: [f32; 4],
    /// xyz light; w far.
    pub light: [f32; 4],
    /// rgb intensity; w β.
    pub intensity: [f32; 4],
    /// xyz right·tan(fov/2)·aspect; w full width.
    pub right: [f32; 4],
    /// xyz up·tan(fov/2); w full height.
    pub up: [f32; 4],
    /// xyz forward; w scale.
    pub forward: [f32; 4],
    /// x distance eye–light; y steps; z march from eye; w shadow bias.
    pub march: [f32; 4],
    /// x depth threshold; y bilateral depth σ; z bilateral spatial σ; w unused.
    pub upsample: [f32; 4],
    /// x, y scattering size; z shadow-map face size; w light kind (0 point, 1 spot, 2 textured).
    pub sizes: [u32; 4],
    /// xyz the spotlight's right axis.
    pub spot_right: [f32; 4],
    /// xyz the spotlight's up axis.
    pub spot_up: [f32; 4],
    /// xyz the spotlight's forward axis; w tan(φ/2).
    pub spot_forward: [f32; 4],
    /// x steps per lit stretch of a textured spotlight.
    pub spot: [f32; 4],
}

/// World → clip of the six cube faces (`ShadowFaces` in the WGSL).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowFaces {
    /// Column-major matrices, face order +x, −x, +y, −y, +z, −z.
    pub view_proj: [[f32; 16]; 6],
}

/// One cube face's uniform for the shadow-map draw, padded to the 256-byte dynamic offset.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FaceUniform {
    view_proj: [f32; 16],
    light: [f32; 4],
    _pad: [f32; 44],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FPrimeParams {
    beta: f32,
    light_distance: f32,
    _unused: f32,
    _pad: f32,
    size: [u32; 2],
    _pad2: [u32; 2],
}

const FACE_STRIDE: u64 = 256;
/// The shadow map's "nothing here" distance.
pub(crate) const SHADOW_CLEAR: f32 = 3.0e38;

/// Face directions and up vectors of the cube shadow map, in the WGSL's face order.
pub(crate) const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// World → clip of cube face `k` around `light`: 90° reverse-Z infinite perspective.
pub(crate) fn cube_face_view_proj(light: Vec3, k: usize, near: f32) -> Mat4 {
    let (dir, up) = CUBE_FACES[k];
    let view = glam::camera::rh::view::look_to_mat4(light, dir, up);
    let proj = glam::camera::rh::proj::directx::perspective_infinite_reverse(
        std::f32::consts::FRAC_PI_2,
        1.0,
        near,
    );
    proj * view
}

/// The camera's world → clip at the scattering resolution, for the shadow-volume passes:
/// infinite reverse-Z perspective (depth = near / view depth), shifted so that coarse texel
/// (i, j) samples exactly the full-resolution pixel centre (i·s + s/2 + ½, j·s + s/2 + ½).
pub(crate) fn volume_view_proj(
    camera: &Camera,
    full: (u32, u32),
    coarse: (u32, u32),
    s: u32,
) -> Mat4 {
    let (w, h) = (full.0 as f32, full.1 as f32);
    let (wc, hc) = (coarse.0 as f32, coarse.1 as f32);
    let s_f = s as f32;
    let o = (s / 2) as f32 + 0.5 - 0.5 * s_f;
    let ax = w / (wc * s_f);
    let bx = ax - 2.0 * o / (wc * s_f) - 1.0;
    let ay = h / (hc * s_f);
    let by = 1.0 - ay + 2.0 * o / (hc * s_f);
    let shift = Mat4::from_cols(
        Vec4::new(ax, 0.0, 0.0, 0.0),
        Vec4::new(0.0, ay, 0.0, 0.0),
        Vec4::Z,
        Vec4::new(bx, by, 0.0, 1.0),
    );
    let proj = glam::camera::rh::proj::directx::perspective_infinite_reverse(
        camera.fov_y_deg.to_radians(),
        w / h,
        camera.near,
    );
    shift * proj * camera.view()
}

/// World → clip of a spotlight's frustum (its one shadow-map face): the same basis as
/// [`SpotLight::texture_uv`], reverse-Z infinite perspective.
pub(crate) fn spot_view_proj(light: &SpotLight, near: f32) -> Mat4 {
    let (_, up, f) = light.basis();
    let view = glam::camera::rh::view::look_to_mat4(light.position, f, up);
    let proj = glam::camera::rh::proj::directx::perspective_infinite_reverse(
        light.fov_deg.to_radians(),
        1.0,
        near,
    );
    proj * view
}

/// Whether a spotlight's frustum (truncated at `range`) certainly misses the camera's view
/// frustum: some face plane of one polytope has every corner of the other outside it
/// (conservative: "false" may still miss).
pub(crate) fn spot_misses_view(light: &SpotLight, cam: &Camera, aspect: f32, range: f32) -> bool {
    let (r, u, f) = light.basis();
    let t = light.tan_half_fov();
    let mut spot_pts = vec![light.position];
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        spot_pts.push(light.position + range * (f + t * sx * r + t * sy * u));
    }
    let (cr, cu, cf) = cam.basis();
    let ty = (0.5 * cam.fov_y_deg.to_radians()).tan();
    let tx = ty * aspect;
    let mut cam_pts = Vec::new();
    for d in [cam.near, cam.far] {
        for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            cam_pts.push(cam.eye + d * (cf + tx * sx * cr + ty * sy * cu));
        }
    }
    // Inward planes through an apex: n·(p − apex) ≥ 0 inside.
    let separated = |apex: Vec3, normals: &[Vec3], pts: &[Vec3]| {
        normals
            .iter()
            .any(|n| pts.iter().all(|p| n.dot(*p - apex) < 0.0))
    };
    let spot_normals = [t * f - r, t * f + r, t * f - u, t * f + u];
    let cam_normals = [tx * cf - cr, tx * cf + cr, ty * cf - cu, ty * cf + cu, cf];
    let beyond_far = spot_pts.iter().all(|p| cf.dot(*p - cam.eye) > cam.far);
    separated(light.position, &spot_normals, &cam_pts)
        || separated(cam.eye, &cam_normals, &spot_pts)
        || beyond_far
}

/// Length of the corner ray's direction per unit view depth: ray lengths never exceed far × it.
pub(crate) fn max_ray_stretch(camera: &Camera, aspect: f32) -> f32 {
    let t = (0.5 * camera.fov_y_deg.to_radians()).tan();
    (1.0 + t * t * (1.0 + aspect * aspect)).sqrt()
}

struct GpuMesh {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    adjacency: EdgeAdjacency,
    mesh: Mesh,
}

struct Layouts {
    march0: wgpu::BindGroupLayout,
    march1: wgpu::BindGroupLayout,
    march2: wgpu::BindGroupLayout,
    march3: wgpu::BindGroupLayout,
    moments: wgpu::BindGroupLayout,
    f_prime: wgpu::BindGroupLayout,
    shadow_cube: wgpu::BindGroupLayout,
    volume: wgpu::BindGroupLayout,
    composite: wgpu::BindGroupLayout,
}

struct SizedTargets {
    full: (u32, u32),
    scale: u32,
    coarse: (u32, u32),
    scatter_view: wgpu::TextureView,
    volume_near_view: wgpu::TextureView,
    volume_far_view: wgpu::TextureView,
    volume_textures: (wgpu::Texture, wgpu::Texture),
    volume_group: wgpu::BindGroup,
    /// Kept so tests and tools can read the coarse scattering back.
    scatter: wgpu::Texture,
}

struct ShadowTargets {
    size: u32,
    texture: wgpu::Texture,
    /// Variance-shadow-map moments (Rg32Float, six layers), filled only with `ShadowFilter::Vsm`.
    moments: wgpu::Texture,
    moments_group: wgpu::BindGroup,
    layer_views: Vec<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    shadow_group: wgpu::BindGroup,
}

struct FPrimeTarget {
    size: (u32, u32),
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    group: wgpu::BindGroup,
}

/// What `record` replays: the plan and the draw lists of the last `prepare`.
struct Prepared {
    plan: VolumetricPlan,
    full: (u32, u32),
    draws: Vec<(MeshId, u32)>,
    volume_vertex_count: u32,
    march_entry: &'static str,
    composite_entry: &'static str,
    /// The light kind the scattering pipeline is specialised for, and the spotlight's texture.
    kind: u32,
    light_texture: Option<wgpu::TextureView>,
    /// Shadow-map faces to render: 6 for a point light, 1 for a spotlight.
    faces: u32,
}

/// Volumetric shadows from a point light in fog (see the [module docs](super)).
///
/// `new` creates layouts and small buffers; `prepare` validates the frame, decides the
/// [`VolumetricPlan`], builds shadow volumes, uploads uniforms and builds whatever textures and
/// pipelines that plan needs; `record` encodes into the caller's encoder and never submits.
pub struct VolumetricShadowPass {
    /// Kept to make the record-time bind groups that hold the caller's views.
    device: wgpu::Device,
    /// A 1×1 white texture bound in place of a spotlight texture when there is none (made by
    /// the first `prepare` that runs scattering).
    white_view: Option<wgpu::TextureView>,
    config: VolumetricShadowConfig,
    meshes: Vec<GpuMesh>,
    layouts: Layouts,
    compute_pipelines: HashMap<(&'static str, u32), wgpu::ComputePipeline>,
    render_pipelines: HashMap<&'static str, wgpu::RenderPipeline>,
    uniforms: wgpu::Buffer,
    faces: wgpu::Buffer,
    face_uniforms: wgpu::Buffer,
    volume_uniform: wgpu::Buffer,
    volume_group: wgpu::BindGroup,
    f_prime_params: wgpu::Buffer,
    models: Option<(wgpu::Buffer, usize, wgpu::BindGroup)>,
    volume_vertices: Option<(wgpu::Buffer, usize)>,
    sized: Option<SizedTargets>,
    shadow: Option<ShadowTargets>,
    f_prime: Option<FPrimeTarget>,
    shadow_key: Option<Vec<u32>>,
    f_prime_key: Option<[u32; 4]>,
    prepared: Option<Prepared>,
    last_uniforms: VolumetricUniforms,
    last_faces: Option<ShadowFaces>,
    last_shadow_near: f32,
    last_volume: VolumeGeometry,
    /// Set by `record` once the shadow map / F′ table of the current keys has been encoded:
    /// only then may a later frame reuse them.
    shadow_recorded: std::sync::atomic::AtomicBool,
    f_prime_recorded: std::sync::atomic::AtomicBool,
}

fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name,
        reason: reason.into(),
    }
}

fn tex_entry(
    binding: u32,
    sample: wgpu::TextureSampleType,
    dim: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: sample,
            view_dimension: dim,
            multisampled: false,
        },
        count: None,
    }
}

fn uniform_entry(
    binding: u32,
    stages: wgpu::ShaderStages,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: stages,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

fn storage_tex_entry(binding: u32, format: wgpu::TextureFormat) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    }
}

const UNFILTERED: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: false };
const D2: wgpu::TextureViewDimension = wgpu::TextureViewDimension::D2;

impl VolumetricShadowPass {
    /// Creates the pass: bind-group layouts and uniform buffers. No pipeline is built until a
    /// frame needs it.
    ///
    /// Errors: an unsupported colour or depth format, or sizes out of range.
    pub fn new(device: &wgpu::Device, config: &VolumetricShadowConfig) -> Result<Self, Error> {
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
        let cs = wgpu::ShaderStages::COMPUTE;
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let layout = |label: &str, entries: &[wgpu::BindGroupLayoutEntry]| {
            device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some(label),
                entries,
            })
        };
        let layouts = Layouts {
            march0: layout(
                "volumetric march 0",
                &[
                    uniform_entry(0, cs, false),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                    storage_tex_entry(3, wgpu::TextureFormat::Rgba32Float),
                ],
            ),
            march1: layout(
                "volumetric march 1 (shadow map)",
                &[
                    uniform_entry(0, cs, false),
                    tex_entry(1, UNFILTERED, wgpu::TextureViewDimension::D2Array),
                    tex_entry(2, UNFILTERED, wgpu::TextureViewDimension::D2Array),
                ],
            ),
            moments: layout(
                "volumetric moments",
                &[
                    uniform_entry(0, cs, false),
                    tex_entry(1, UNFILTERED, wgpu::TextureViewDimension::D2Array),
                    wgpu::BindGroupLayoutEntry {
                        binding: 2,
                        visibility: wgpu::ShaderStages::COMPUTE,
                        ty: wgpu::BindingType::StorageTexture {
                            access: wgpu::StorageTextureAccess::WriteOnly,
                            format: wgpu::TextureFormat::Rg32Float,
                            view_dimension: wgpu::TextureViewDimension::D2Array,
                        },
                        count: None,
                    },
                ],
            ),
            march2: layout(
                "volumetric march 2 (volume depths)",
                &[
                    tex_entry(0, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                ],
            ),
            march3: layout(
                "volumetric march 3 (light texture)",
                &[tex_entry(0, UNFILTERED, D2)],
            ),
            f_prime: layout(
                "volumetric f_prime",
                &[
                    uniform_entry(0, cs, false),
                    storage_tex_entry(1, wgpu::TextureFormat::R32Float),
                ],
            ),
            shadow_cube: layout(
                "volumetric shadow cube",
                &[
                    uniform_entry(0, vf, true),
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: wgpu::ShaderStages::VERTEX,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Storage { read_only: true },
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                ],
            ),
            volume: layout(
                "volumetric volume",
                &[uniform_entry(0, wgpu::ShaderStages::VERTEX, false)],
            ),
            composite: layout(
                "volumetric composite",
                &[
                    uniform_entry(0, wgpu::ShaderStages::FRAGMENT, false),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                ],
            ),
        };
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let u = wgpu::BufferUsages::UNIFORM;
        let volume_uniform = buffer("volumetric volume uniform", 64, u);
        let volume_group = bind_group(
            device,
            "volumetric volume",
            &layouts.volume,
            &[volume_uniform.as_entire_binding()],
        );
        Ok(VolumetricShadowPass {
            device: device.clone(),
            white_view: None,
            config: *config,
            meshes: Vec::new(),
            layouts,
            compute_pipelines: HashMap::new(),
            render_pipelines: HashMap::new(),
            uniforms: buffer(
                "volumetric uniforms",
                size_of::<VolumetricUniforms>() as u64,
                u,
            ),
            faces: buffer(
                "volumetric shadow faces",
                size_of::<ShadowFaces>() as u64,
                u,
            ),
            face_uniforms: buffer("volumetric face uniforms", 6 * FACE_STRIDE, u),
            volume_uniform,
            volume_group,
            f_prime_params: buffer(
                "volumetric f_prime params",
                size_of::<FPrimeParams>() as u64,
                u,
            ),
            models: None,
            volume_vertices: None,
            sized: None,
            shadow: None,
            f_prime: None,
            shadow_key: None,
            f_prime_key: None,
            prepared: None,
            last_uniforms: VolumetricUniforms::default(),
            last_faces: None,
            last_shadow_near: 0.0,
            last_volume: VolumeGeometry::default(),
            shadow_recorded: Default::default(),
            f_prime_recorded: Default::default(),
        })
    }

    /// The configuration the pass was created with.
    pub fn config(&self) -> &VolumetricShadowConfig {
        &self.config
    }

    /// Uploads a shadow-casting mesh and builds its edge adjacency (once per mesh).
    pub fn insert_mesh(&mut self, device: &wgpu::Device, mesh: &Mesh) -> MeshId {
        let positions: Vec<[f32; 3]> = mesh.positions().iter().map(|p| p.to_array()).collect();
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("volumetric mesh vertices"),
            contents: bytemuck::cast_slice(&positions),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("volumetric mesh indices"),
            contents: bytemuck::cast_slice(mesh.indices()),
            usage: wgpu::BufferUsages::INDEX,
        });
        self.meshes.push(GpuMesh {
            vertices,
            indices,
            index_count: mesh.indices().len() as u32,
            adjacency: EdgeAdjacency::new(mesh),
            mesh: mesh.clone(),
        });
        MeshId(self.meshes.len() as u32 - 1)
    }

    /// Names of the pipelines built so far (entry points), sorted: what the frames so far
    /// have needed, and nothing else.
    /// Light-specialised scattering pipelines are named `entry[spot]` and
    /// `entry[textured spot]`.
    pub fn built_pipelines(&self) -> Vec<String> {
        let kinds = ["", "[spot]", "[textured spot]"];
        let mut names: Vec<String> = self
            .compute_pipelines
            .keys()
            .map(|(e, k)| {
                let vsm = if k >> 4 == 1 { "[vsm]" } else { "" };
                format!("{e}{}{vsm}", kinds[(k & 0xf) as usize])
            })
            .chain(self.render_pipelines.keys().map(|e| e.to_string()))
            .collect();
        names.sort_unstable();
        names
    }

    /// The uniforms of the last `prepare` (for the CPU twins).
    pub fn uniforms(&self) -> VolumetricUniforms {
        self.last_uniforms
    }

    /// The near plane of the cube-face projections of the last `prepare` with a shadow map.
    pub fn shadow_near(&self) -> f32 {
        self.last_shadow_near
    }

    /// The shadow-volume polygons of the last hybrid `prepare` (world space).
    pub fn volume_geometry(&self) -> &VolumeGeometry {
        &self.last_volume
    }

    /// The nearest and farthest shadow-volume depth textures (Depth32Float, reverse-Z,
    /// `COPY_SRC`), at the scattering resolution.
    pub fn volume_depth_textures(&self) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.sized
            .as_ref()
            .map(|s| (&s.volume_textures.0, &s.volume_textures.1))
    }

    /// The cube-face matrices of the last `prepare` that used a shadow map (for the CPU twins).
    pub fn shadow_faces(&self) -> Option<ShadowFaces> {
        self.last_faces
    }

    /// The coarse scattering texture (Rgba32Float: rgb in-scattering, a ray length), with
    /// `COPY_SRC`, for inspection and tests.
    pub fn scattering_texture(&self) -> Option<&wgpu::Texture> {
        self.sized.as_ref().map(|s| &s.scatter)
    }

    /// The F′ table texture (R32Float, γ along x, distance along y), with `COPY_SRC`.
    pub fn f_prime_texture(&self) -> Option<&wgpu::Texture> {
        self.f_prime.as_ref().map(|f| &f.texture)
    }

    /// The variance-shadow-map moments (Rg32Float, six layers; filled with `ShadowFilter::Vsm`
    /// only), `COPY_SRC`.
    pub fn moments_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow.as_ref().map(|s| &s.moments)
    }

    /// The cube shadow map (R32Float, six layers, distance to the nearest occluder), `COPY_SRC`.
    pub fn shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow.as_ref().map(|s| &s.texture)
    }

    fn validate(&self, device: &wgpu::Device, frame: &VolumetricFrame<'_>) -> Result<(), Error> {
        frame.camera.validate()?;
        let (w, h) = frame.size;
        let max_2d = device.limits().max_texture_dimension_2d;
        if w == 0 || h == 0 || w > max_2d || h > max_2d {
            return Err(Error::InvalidSize(format!(
                "frame size {w}×{h} must be within 1..={max_2d}"
            )));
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
                let t = view.texture();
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
            }
        }
        let beta = frame.medium.beta;
        if !(beta.is_finite() && beta >= 0.0) {
            return Err(invalid(
                "medium.beta",
                format!("must be finite and ≥ 0, got {beta}"),
            ));
        }
        let steps = match frame.method {
            Method::Hybrid { steps } | Method::BruteForce { steps } => steps,
        };
        if !(1..=4096).contains(&steps) {
            return Err(invalid(
                "method.steps",
                format!("must be in 1..=4096, got {steps}"),
            ));
        }
        match frame.upsample {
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
        for o in frame.occluders {
            if o.mesh.0 as usize >= self.meshes.len() {
                return Err(invalid(
                    "occluders",
                    format!("{:?} was not inserted into this pass", o.mesh),
                ));
            }
            if !o.transform.is_finite() {
                return Err(invalid("occluders", "every transform must be finite"));
            }
        }
        // The F′ range must stay representable.
        let x_max = frame.camera.far * max_ray_stretch(&frame.camera, w as f32 / h as f32);
        let span = (frame.camera.eye - position).length() + x_max;
        if !(span.is_finite() && span < 1e30 && (beta * span).is_finite()) {
            return Err(invalid("frame", "the scene extent overflows f32"));
        }
        Ok(())
    }

    /// Validates the frame, decides and returns the [`VolumetricPlan`], and uploads and builds
    /// what the plan needs. Nothing is recorded or submitted.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &VolumetricFrame<'_>,
    ) -> Result<VolumetricPlan, Error> {
        self.prepared = None;
        self.validate(device, frame)?;
        let cam = &frame.camera;
        let (w, h) = frame.size;
        let s = frame.scale.factor();
        let coarse = (w.div_ceil(s), h.div_ceil(s));
        let beta = frame.medium.beta;
        let light_pos = frame.light.position();
        let intensity = frame.light.intensity();
        let kind = frame.light.kind();
        let aspect = w as f32 / h as f32;
        let stretch = max_ray_stretch(cam, aspect);
        let x_max = cam.far * stretch;
        let d_light = (light_pos - cam.eye).length();

        let mut plan = VolumetricPlan::all_skipped("", coarse);
        if beta == 0.0 {
            let plan = VolumetricPlan::all_skipped(
                "β = 0: the medium neither scatters nor attenuates",
                coarse,
            );
            self.prepared = Some(Prepared {
                plan: plan.clone(),
                full: frame.size,
                draws: Vec::new(),
                volume_vertex_count: 0,
                march_entry: "",
                composite_entry: "",
                kind: 0,
                light_texture: None,
                faces: 0,
            });
            return Ok(plan);
        }
        // The largest contribution any pixel can get: the unshadowed airlight of the ray that
        // passes closest to the light, and infinitely long.
        let (_, _, forward) = cam.basis();
        let half_diag = (stretch.recip()).acos();
        let to_light = (light_pos - cam.eye).normalize_or_zero();
        let gamma_min = (forward.dot(to_light).clamp(-1.0, 1.0).acos() - half_diag).max(0.0);
        let bound = f64::from(intensity.max_element())
            * crate::airlight::airlight(
                f64::from(beta),
                f64::from(d_light),
                f64::INFINITY,
                f64::from(gamma_min),
            );
        let misses = match frame.light {
            Light::Spot { light, .. } => {
                spot_misses_view(&light, cam, aspect, d_light + x_max * 1.01 + 1.0)
            }
            Light::Point(_) => false,
        };
        let scatter_reason: Option<&str> = if intensity.max_element() == 0.0 {
            Some("the light's intensity is 0")
        } else if misses {
            Some("the spotlight's frustum misses the view")
        } else if bound <= f64::from(self.config.min_radiance) {
            Some(
                "the light's largest possible contribution to any visible pixel is at or below min_radiance",
            )
        } else {
            None
        };

        let occluded = !frame.occluders.is_empty();
        let mut draws = Vec::new();
        let mut volume = VolumeGeometry::default();
        let mut march_from_eye = false;
        let (march_entry, composite_entry);
        if let Some(reason) = scatter_reason {
            for stage in [
                Stage::ShadowMap,
                Stage::Moments,
                Stage::ShadowVolumes,
                Stage::FPrimeTable,
                Stage::Scattering,
                Stage::Upsample,
            ] {
                plan.set(stage, Decision::Skip, reason);
            }
            plan.set(
                Stage::Composite,
                Decision::Run,
                format!("{reason}: attenuation e^(−β·t) only"),
            );
            march_entry = "";
            composite_entry = "fs_attenuate";
        } else {
            let steps = match frame.method {
                Method::Hybrid { steps } | Method::BruteForce { steps } => steps,
            };
            if !occluded {
                plan.scattering = ScatteringKind::Analytic;
                plan.set(Stage::ShadowMap, Decision::Skip, "no occluders");
                plan.set(Stage::Moments, Decision::Skip, "no occluders");
                plan.set(Stage::ShadowVolumes, Decision::Skip, "no occluders");
                plan.set(
                    Stage::Scattering,
                    Decision::Run,
                    "analytic: no occluders, every ray is lit end to end",
                );
                march_entry = "march_analytic";
            } else {
                for (k, o) in frame.occluders.iter().enumerate() {
                    draws.push((o.mesh, k as u32));
                }
                let key = shadow_key(frame, self.config.shadow_map_size);
                let recorded = self
                    .shadow_recorded
                    .load(std::sync::atomic::Ordering::Acquire);
                if self.shadow.is_some() && recorded && self.shadow_key.as_ref() == Some(&key) {
                    plan.set(
                        Stage::ShadowMap,
                        Decision::Reuse,
                        "the light and the occluders did not change",
                    );
                } else {
                    plan.set(Stage::ShadowMap, Decision::Run, "occluders present");
                    self.shadow_recorded
                        .store(false, std::sync::atomic::Ordering::Release);
                }
                self.shadow_key = Some(key);
                let shadow_decision = plan.decision(Stage::ShadowMap);
                if matches!(self.config.shadow_filter, ShadowFilter::Vsm { .. }) {
                    let why = if shadow_decision == Decision::Run {
                        "variance shadow map: moments of the new shadow map"
                    } else {
                        "the shadow map, and so its moments, did not change"
                    };
                    plan.set(Stage::Moments, shadow_decision, why);
                } else {
                    plan.set(
                        Stage::Moments,
                        Decision::Skip,
                        "PCF shadow queries need no moments",
                    );
                }
                match frame.method {
                    Method::BruteForce { .. } => {
                        plan.scattering = ScatteringKind::BruteForce { steps };
                        plan.set(
                            Stage::ShadowVolumes,
                            Decision::Skip,
                            "brute force marches the whole ray",
                        );
                        plan.set(
                            Stage::Scattering,
                            Decision::Run,
                            format!("brute force, {steps} steps over the whole ray"),
                        );
                        march_entry = "march_brute";
                    }
                    Method::Hybrid { .. } => {
                        let extent = d_light + x_max * 1.01 + 1.0;
                        for o in frame.occluders {
                            let m = &self.meshes[o.mesh.0 as usize];
                            volume.add_instance(&m.adjacency, &o.transform, light_pos, extent);
                        }
                        // The eye in shadow, or shadow polygons within the near plane's reach
                        // (they would be clipped): march from the eye.
                        let tris = frame.occluders.iter().flat_map(|o| {
                            self.meshes[o.mesh.0 as usize]
                                .mesh
                                .world_triangles(&o.transform)
                        });
                        let eye_in_shadow = segment_blocked(cam.eye, light_pos, tris);
                        let near_reach = cam.near * stretch * 1.01;
                        march_from_eye = eye_in_shadow || volume.distance_to(cam.eye) <= near_reach;
                        plan.scattering = ScatteringKind::Hybrid { steps };
                        plan.march_from_eye = march_from_eye;
                        plan.volume_triangles = volume.triangle_count();
                        plan.set(
                            Stage::ShadowVolumes,
                            Decision::Run,
                            format!(
                                "{} triangles ({} caps, {} edge quads)",
                                volume.triangle_count(),
                                volume.caps,
                                volume.edge_quads
                            ),
                        );
                        plan.set(
                            Stage::Scattering,
                            Decision::Run,
                            format!(
                                "hybrid, {steps} steps between the shadow-volume crossings{}",
                                if eye_in_shadow {
                                    "; the eye is in shadow, so the march starts at the eye"
                                } else if march_from_eye {
                                    "; the near plane cuts a shadow volume, so the march starts at the eye"
                                } else {
                                    ""
                                }
                            ),
                        );
                        march_entry = "march_hybrid";
                    }
                }
            }
            let fkey = [
                beta.to_bits(),
                d_light.to_bits(),
                self.config.f_prime_size.0,
                self.config.f_prime_size.1,
            ];
            let recorded = self
                .f_prime_recorded
                .load(std::sync::atomic::Ordering::Acquire);
            if self.f_prime.is_some() && recorded && self.f_prime_key == Some(fkey) {
                plan.set(
                    Stage::FPrimeTable,
                    Decision::Reuse,
                    "the light distance and β did not change",
                );
            } else {
                plan.set(
                    Stage::FPrimeTable,
                    Decision::Run,
                    "the light distance or β changed",
                );
                self.f_prime_recorded
                    .store(false, std::sync::atomic::Ordering::Release);
            }
            self.f_prime_key = Some(fkey);
            if s == 1 {
                plan.set(
                    Stage::Upsample,
                    Decision::Skip,
                    "scale 1: scattering is at full resolution",
                );
                composite_entry = "fs_direct";
            } else {
                let (name, entry) = match frame.upsample {
                    Upsample::DepthThreshold { .. } => ("depth-threshold tent filter", "fs_tent"),
                    Upsample::Bilateral { .. } => ("3×3 bilateral filter", "fs_bilateral"),
                };
                plan.set(Stage::Upsample, Decision::Run, format!("{name}, ×{s}"));
                composite_entry = entry;
            }
            plan.set(
                Stage::Composite,
                Decision::Run,
                "in-scattering and attenuation into the colour target",
            );
        }

        // Uniforms.
        let (right, up, fwd) = cam.basis();
        let tan_half = (0.5 * cam.fov_y_deg.to_radians()).tan();
        let steps = match frame.method {
            Method::Hybrid { steps } | Method::BruteForce { steps } => steps,
        };
        let (thr, dsig, ssig) = match frame.upsample {
            Upsample::DepthThreshold { relative } => (relative, 0.0, 0.0),
            Upsample::Bilateral {
                spatial_sigma,
                depth_sigma,
            } => (0.0, depth_sigma, spatial_sigma),
        };
        let mut uniforms = VolumetricUniforms {
            eye: cam.eye.extend(cam.near).to_array(),
            light: light_pos.extend(cam.far).to_array(),
            intensity: intensity.extend(beta).to_array(),
            right: (right * tan_half * aspect).extend(w as f32).to_array(),
            up: (up * tan_half).extend(h as f32).to_array(),
            forward: fwd.extend(s as f32).to_array(),
            march: [
                d_light,
                steps as f32,
                if march_from_eye { 1.0 } else { 0.0 },
                self.config.shadow_bias,
            ],
            upsample: [thr, dsig, ssig, 0.0],
            sizes: [coarse.0, coarse.1, self.config.shadow_map_size, kind],
            spot_right: [0.0; 4],
            spot_up: [0.0; 4],
            spot_forward: [0.0; 4],
            spot: [0.0; 4],
        };
        // Variance shadow maps normalise distances by the shadow volumes' range.
        uniforms.spot[1] = d_light + x_max * 1.01 + 1.0;
        let filter = match self.config.shadow_filter {
            ShadowFilter::Pcf => 0u32,
            ShadowFilter::Vsm { bleed_reduction } => {
                uniforms.spot[2] = 1.0;
                uniforms.spot[3] = bleed_reduction;
                1
            }
        };
        if let Light::Spot {
            light, lit_steps, ..
        } = frame.light
        {
            let (r, up_axis, f) = light.basis();
            uniforms.spot_right = r.extend(0.0).to_array();
            uniforms.spot_up = up_axis.extend(0.0).to_array();
            uniforms.spot_forward = f.extend(light.tan_half_fov()).to_array();
            uniforms.spot[0] = lit_steps as f32;
            if let Light::Spot {
                placement: super::StepPlacement::SeedPlanes,
                ..
            } = frame.light
            {
                uniforms.spot_right[3] = 1.0;
            }
            uniforms.spot_up[3] = light.fov_deg.to_radians().sin();
        }
        self.last_uniforms = uniforms;
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));

        // Resources and pipelines for what runs.
        if plan.decision(Stage::Composite) == Decision::Run {
            self.ensure_sized(device, frame.size, s, coarse);
            self.ensure_render_pipeline(device, composite_entry)?;
        }
        if plan.decision(Stage::Scattering) == Decision::Run {
            self.ensure_compute_pipeline(device, march_entry, kind | (filter << 4))?;
            if self.white_view.is_none() {
                let white = texture_2d(
                    device,
                    "volumetric white texel",
                    (1, 1),
                    1,
                    wgpu::TextureFormat::Rgba8Unorm,
                    wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
                );
                queue.write_texture(
                    white.as_image_copy(),
                    &[255; 4],
                    wgpu::TexelCopyBufferLayout {
                        offset: 0,
                        bytes_per_row: Some(4),
                        rows_per_image: Some(1),
                    },
                    wgpu::Extent3d {
                        width: 1,
                        height: 1,
                        depth_or_array_layers: 1,
                    },
                );
                self.white_view = Some(white.create_view(&Default::default()));
            }
        }
        if plan.decision(Stage::FPrimeTable) != Decision::Skip {
            self.ensure_f_prime(device);
            self.ensure_compute_pipeline(device, "build_f_prime", 0)?;
            let (fw, fh) = self.config.f_prime_size;
            let params = FPrimeParams {
                beta,
                light_distance: d_light,
                _unused: 0.0,
                _pad: 0.0,
                size: [fw, fh],
                _pad2: [0; 2],
            };
            queue.write_buffer(&self.f_prime_params, 0, bytemuck::bytes_of(&params));
        }
        if plan.decision(Stage::ShadowMap) != Decision::Skip {
            self.ensure_shadow(device);
            self.ensure_render_pipeline(device, "vs_shadow")?;
            if plan.decision(Stage::Moments) != Decision::Skip {
                self.ensure_compute_pipeline(device, "build_moments", 0)?;
            }
            let near = 1e-5 * (d_light + x_max);
            let mut faces = ShadowFaces {
                view_proj: [[0.0; 16]; 6],
            };
            let mut face_data = vec![0u8; 6 * FACE_STRIDE as usize];
            for k in 0..6 {
                // A spotlight uses one face: its own frustum (the march never looks outside it).
                let vp = match frame.light {
                    Light::Spot { light, .. } => spot_view_proj(&light, near),
                    Light::Point(_) => cube_face_view_proj(light_pos, k, near),
                };
                faces.view_proj[k] = vp.to_cols_array();
                let fu = FaceUniform {
                    view_proj: vp.to_cols_array(),
                    light: light_pos.extend(1.0).to_array(),
                    _pad: [0.0; 44],
                };
                let at = k * FACE_STRIDE as usize;
                face_data[at..at + size_of::<FaceUniform>()]
                    .copy_from_slice(bytemuck::bytes_of(&fu));
            }
            self.last_faces = Some(faces);
            self.last_shadow_near = near;
            queue.write_buffer(&self.faces, 0, bytemuck::bytes_of(&faces));
            queue.write_buffer(&self.face_uniforms, 0, &face_data);
            let models: Vec<[f32; 16]> = frame
                .occluders
                .iter()
                .map(|o| o.transform.to_cols_array())
                .collect();
            self.ensure_models(device, models.len());
            if let Some((buf, _, _)) = &self.models {
                queue.write_buffer(buf, 0, bytemuck::cast_slice(&models));
            }
        }
        let mut volume_vertex_count = 0;
        if plan.decision(Stage::ShadowVolumes) == Decision::Run {
            self.ensure_render_pipeline(device, "volume_near")?;
            self.ensure_render_pipeline(device, "volume_far")?;
            let vp = volume_view_proj(cam, frame.size, coarse, s);
            queue.write_buffer(
                &self.volume_uniform,
                0,
                bytemuck::bytes_of(&vp.to_cols_array()),
            );
            let verts: Vec<[f32; 3]> = volume.vertices.iter().map(|v| v.to_array()).collect();
            self.ensure_volume_vertices(device, verts.len().max(3));
            if let Some((buf, _)) = &self.volume_vertices {
                queue.write_buffer(buf, 0, bytemuck::cast_slice(&verts));
            }
            volume_vertex_count = verts.len() as u32;
        }
        self.last_volume = volume;
        self.prepared = Some(Prepared {
            plan: plan.clone(),
            full: frame.size,
            draws,
            volume_vertex_count,
            march_entry,
            composite_entry,
            kind: kind | (filter << 4),
            light_texture: match frame.light {
                Light::Spot {
                    texture: Some(t), ..
                } => Some(t.clone()),
                _ => None,
            },
            faces: if kind == 0 { 6 } else { 1 },
        });
        Ok(plan)
    }

    fn ensure_sized(
        &mut self,
        device: &wgpu::Device,
        full: (u32, u32),
        scale: u32,
        coarse: (u32, u32),
    ) {
        if self
            .sized
            .as_ref()
            .is_some_and(|s| s.full == full && s.scale == scale)
        {
            return;
        }
        let scatter = texture_2d(
            device,
            "volumetric scattering",
            (coarse.0, coarse.1),
            1,
            wgpu::TextureFormat::Rgba32Float,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let depth = |label: &str| {
            texture_2d(
                device,
                label,
                (coarse.0, coarse.1),
                1,
                wgpu::TextureFormat::Depth32Float,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            )
        };
        let near_tex = depth("volumetric volume nearest");
        let far_tex = depth("volumetric volume farthest");
        let near = near_tex.create_view(&Default::default());
        let far = far_tex.create_view(&Default::default());
        let volume_group = bind_group(
            device,
            "volumetric march 2",
            &self.layouts.march2,
            &[
                wgpu::BindingResource::TextureView(&near),
                wgpu::BindingResource::TextureView(&far),
            ],
        );
        self.sized = Some(SizedTargets {
            full,
            scale,
            coarse,
            scatter_view: scatter.create_view(&Default::default()),
            volume_near_view: near,
            volume_far_view: far,
            volume_textures: (near_tex, far_tex),
            volume_group,
            scatter,
        });
    }

    fn ensure_shadow(&mut self, device: &wgpu::Device) {
        let size = self.config.shadow_map_size;
        if self.shadow.as_ref().is_some_and(|s| s.size == size) {
            return;
        }
        let texture = texture_2d(
            device,
            "volumetric cube shadow map",
            (size, size),
            6,
            wgpu::TextureFormat::R32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let layer_views = (0..6)
            .map(|k| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("volumetric shadow face"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: k,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("volumetric shadow array"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let depth = texture_2d(
            device,
            "volumetric shadow depth",
            (size, size),
            1,
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let moments = texture_2d(
            device,
            "volumetric VSM moments",
            (size, size),
            6,
            wgpu::TextureFormat::Rg32Float,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let moments_view = moments.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        let moments_group = bind_group(
            device,
            "volumetric moments",
            &self.layouts.moments,
            &[
                self.uniforms.as_entire_binding(),
                wgpu::BindingResource::TextureView(&array_view),
                wgpu::BindingResource::TextureView(&moments_view),
            ],
        );
        let shadow_group = bind_group(
            device,
            "volumetric march 1",
            &self.layouts.march1,
            &[
                self.faces.as_entire_binding(),
                wgpu::BindingResource::TextureView(&array_view),
                wgpu::BindingResource::TextureView(&moments_view),
            ],
        );
        self.shadow = Some(ShadowTargets {
            size,
            texture,
            moments,
            moments_group,
            layer_views,
            depth_view: depth.create_view(&Default::default()),
            shadow_group,
        });
    }

    fn ensure_f_prime(&mut self, device: &wgpu::Device) {
        let size = self.config.f_prime_size;
        if self.f_prime.as_ref().is_some_and(|f| f.size == size) {
            return;
        }
        let texture = texture_2d(
            device,
            "volumetric F′ table",
            (size.0, size.1),
            1,
            wgpu::TextureFormat::R32Float,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let view = texture.create_view(&Default::default());
        let group = bind_group(
            device,
            "volumetric f_prime",
            &self.layouts.f_prime,
            &[
                self.f_prime_params.as_entire_binding(),
                wgpu::BindingResource::TextureView(&view),
            ],
        );
        self.f_prime = Some(FPrimeTarget {
            size,
            texture,
            view,
            group,
        });
    }

    fn ensure_models(&mut self, device: &wgpu::Device, count: usize) {
        if self.models.as_ref().is_some_and(|m| m.1 >= count) {
            return;
        }
        let capacity = count.next_power_of_two().max(4);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric model matrices"),
            size: (capacity * 64) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = bind_group(
            device,
            "volumetric shadow cube",
            &self.layouts.shadow_cube,
            &[
                wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.face_uniforms,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<FaceUniform>() as u64),
                }),
                buffer.as_entire_binding(),
            ],
        );
        self.models = Some((buffer, capacity, group));
    }

    fn ensure_volume_vertices(&mut self, device: &wgpu::Device, count: usize) {
        if self.volume_vertices.as_ref().is_some_and(|v| v.1 >= count) {
            return;
        }
        let capacity = count.next_power_of_two();
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric shadow-volume vertices"),
            size: (capacity * 12) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.volume_vertices = Some((buffer, capacity));
    }

    /// Builds (once) the compute pipeline of `entry`, specialised for light kind `kind` through
    /// the `LIGHT_KIND` override constant of `march.wgsl`.
    fn ensure_compute_pipeline(
        &mut self,
        device: &wgpu::Device,
        entry: &'static str,
        kind: u32,
    ) -> Result<(), Error> {
        if self.compute_pipelines.contains_key(&(entry, kind)) {
            return Ok(());
        }
        let l = &self.layouts;
        let (shader, groups): (&str, Vec<Option<&wgpu::BindGroupLayout>>) = match entry {
            "build_f_prime" => ("volumetric/f_prime.wgsl", vec![Some(&l.f_prime)]),
            "build_moments" => ("volumetric/vsm.wgsl", vec![Some(&l.moments)]),
            "march_analytic" => (
                "volumetric/march.wgsl",
                vec![Some(&l.march0), None, None, Some(&l.march3)],
            ),
            "march_brute" => (
                "volumetric/march.wgsl",
                vec![Some(&l.march0), Some(&l.march1), None, Some(&l.march3)],
            ),
            "march_hybrid" => (
                "volumetric/march.wgsl",
                vec![
                    Some(&l.march0),
                    Some(&l.march1),
                    Some(&l.march2),
                    Some(&l.march3),
                ],
            ),
            other => return Err(invalid("entry", format!("unknown compute entry {other}"))),
        };
        let module = create_shader_module(device, shader)?;
        let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some(entry),
            bind_group_layouts: &groups,
            immediate_size: 0,
        });
        // `kind`: the light kind in the low bits, the shadow filter from bit 4.
        let constants = [
            ("LIGHT_KIND", f64::from(kind & 0xf)),
            ("SHADOW_FILTER", f64::from(kind >> 4)),
        ];
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: Some(&layout),
            module: &module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: if !entry.starts_with("march") {
                    &[]
                } else {
                    &constants
                },
                ..Default::default()
            },
            cache: None,
        });
        self.compute_pipelines.insert((entry, kind), pipeline);
        Ok(())
    }

    fn ensure_render_pipeline(
        &mut self,
        device: &wgpu::Device,
        entry: &'static str,
    ) -> Result<(), Error> {
        if self.render_pipelines.contains_key(entry) {
            return Ok(());
        }
        let position_layout = wgpu::VertexBufferLayout {
            array_stride: 12,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &[wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 0,
                shader_location: 0,
            }],
        };
        let depth_state = |compare| wgpu::DepthStencilState {
            format: wgpu::TextureFormat::Depth32Float,
            depth_write_enabled: Some(true),
            depth_compare: Some(compare),
            stencil: Default::default(),
            bias: Default::default(),
        };
        let pipeline = match entry {
            "vs_shadow" => {
                let module = create_shader_module(device, "volumetric/shadow_cube.wgsl")?;
                let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(entry),
                    bind_group_layouts: &[Some(&self.layouts.shadow_cube)],
                    immediate_size: 0,
                });
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some("volumetric shadow cube"),
                    layout: Some(&layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_shadow"),
                        compilation_options: Default::default(),
                        buffers: &[Some(position_layout)],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: Some(depth_state(wgpu::CompareFunction::Greater)),
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some("fs_shadow"),
                        compilation_options: Default::default(),
                        targets: &[Some(wgpu::ColorTargetState {
                            format: wgpu::TextureFormat::R32Float,
                            blend: None,
                            write_mask: wgpu::ColorWrites::RED,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            }
            "volume_near" | "volume_far" => {
                let module = create_shader_module(device, "volumetric/shadow_volume.wgsl")?;
                let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(entry),
                    bind_group_layouts: &[Some(&self.layouts.volume)],
                    immediate_size: 0,
                });
                let compare = if entry == "volume_near" {
                    wgpu::CompareFunction::Greater
                } else {
                    wgpu::CompareFunction::Less
                };
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_volume"),
                        compilation_options: Default::default(),
                        buffers: &[Some(position_layout)],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: Some(depth_state(compare)),
                    multisample: Default::default(),
                    fragment: None,
                    multiview_mask: None,
                    cache: None,
                })
            }
            "fs_direct" | "fs_tent" | "fs_bilateral" | "fs_attenuate" => {
                let module = create_shader_module(device, "volumetric/composite.wgsl")?;
                let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                    label: Some(entry),
                    bind_group_layouts: &[Some(&self.layouts.composite)],
                    immediate_size: 0,
                });
                // The in-scattering is clamped to what the target can hold (never +Inf).
                let output_max = match self.config.color_format {
                    wgpu::TextureFormat::Rgba16Float => 65504.0,
                    _ => f64::from(f32::MAX),
                };
                // colour·T + inscatter, with T in the source alpha; the target's alpha is kept.
                let blend = wgpu::BlendState {
                    color: wgpu::BlendComponent {
                        src_factor: wgpu::BlendFactor::One,
                        dst_factor: wgpu::BlendFactor::SrcAlpha,
                        operation: wgpu::BlendOperation::Add,
                    },
                    alpha: wgpu::BlendComponent {
                        src_factor: wgpu::BlendFactor::Zero,
                        dst_factor: wgpu::BlendFactor::One,
                        operation: wgpu::BlendOperation::Add,
                    },
                };
                device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                    label: Some(entry),
                    layout: Some(&layout),
                    vertex: wgpu::VertexState {
                        module: &module,
                        entry_point: Some("vs_fullscreen"),
                        compilation_options: Default::default(),
                        buffers: &[],
                    },
                    primitive: wgpu::PrimitiveState::default(),
                    depth_stencil: None,
                    multisample: Default::default(),
                    fragment: Some(wgpu::FragmentState {
                        module: &module,
                        entry_point: Some(entry),
                        compilation_options: wgpu::PipelineCompilationOptions {
                            constants: &[("OUTPUT_MAX", output_max)],
                            ..Default::default()
                        },
                        targets: &[Some(wgpu::ColorTargetState {
                            format: self.config.color_format,
                            blend: Some(blend),
                            write_mask: wgpu::ColorWrites::ALL,
                        })],
                    }),
                    multiview_mask: None,
                    cache: None,
                })
            }
            other => return Err(invalid("entry", format!("unknown render entry {other}"))),
        };
        self.render_pipelines.insert(entry, pipeline);
        Ok(())
    }

    fn check_targets(
        &self,
        targets: &VolumetricTargets<'_>,
        full: (u32, u32),
    ) -> Result<(), Error> {
        check_target(
            "targets.depth",
            targets.depth.texture(),
            self.config.depth_format,
            wgpu::TextureUsages::TEXTURE_BINDING,
            full,
        )?;
        check_target(
            "targets.color",
            targets.color.texture(),
            self.config.color_format,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            full,
        )
    }

    /// Records the prepared frame into `encoder`. It never submits.
    ///
    /// Errors: `prepare` was not called (or failed), or the targets' formats, usages or sizes do
    /// not match the configuration and the prepared frame.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &VolumetricTargets<'_>,
    ) -> Result<(), Error> {
        self.record_timed(encoder, targets, None)
    }

    /// [`record`](Self::record), with each stage's GPU time measured into `timer` (scopes named
    /// after the stages: `shadow_map`, `volume_near`, `volume_far`, `f_prime`, `scattering`,
    /// `composite`).
    pub fn record_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &VolumetricTargets<'_>,
        mut timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let prepared = self
            .prepared
            .as_ref()
            .ok_or_else(|| invalid("record", "call prepare (successfully) before record"))?;
        let plan = &prepared.plan;
        if plan.records_nothing() {
            return Ok(());
        }
        self.check_targets(targets, prepared.full)?;
        let device_missing = || invalid("record", "internal resources missing: prepare again");
        let sized = self.sized.as_ref().ok_or_else(device_missing)?;

        if plan.runs(Stage::ShadowMap) {
            let shadow = self.shadow.as_ref().ok_or_else(device_missing)?;
            let pipeline = &self.render_pipelines["vs_shadow"];
            let (_, _, group) = self.models.as_ref().ok_or_else(device_missing)?;
            for k in 0..prepared.faces {
                let name = [
                    "shadow_map +x",
                    "shadow_map -x",
                    "shadow_map +y",
                    "shadow_map -y",
                    "shadow_map +z",
                    "shadow_map -z",
                ][k as usize];
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(name),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &shadow.layer_views[k as usize],
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color {
                                r: f64::from(SHADOW_CLEAR),
                                g: 0.0,
                                b: 0.0,
                                a: 0.0,
                            }),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &shadow.depth_view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(0.0),
                            store: wgpu::StoreOp::Discard,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: timer.as_deref_mut().and_then(|t| t.render_pass(name)),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, group, &[k * FACE_STRIDE as u32]);
                for &(mesh, instance) in &prepared.draws {
                    let m = &self.meshes[mesh.0 as usize];
                    pass.set_vertex_buffer(0, m.vertices.slice(..));
                    pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                    pass.draw_indexed(0..m.index_count, 0, instance..instance + 1);
                }
            }
        }

        if plan.runs(Stage::Moments) {
            let shadow = self.shadow.as_ref().ok_or_else(device_missing)?;
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("moments"),
                timestamp_writes: timer.as_deref_mut().and_then(|t| t.compute_pass("moments")),
            });
            pass.set_pipeline(&self.compute_pipelines[&("build_moments", 0)]);
            pass.set_bind_group(0, &shadow.moments_group, &[]);
            let n = shadow.size.div_ceil(8);
            pass.dispatch_workgroups(n, n, prepared.faces);
        }
        if plan.runs(Stage::ShadowMap) {
            self.shadow_recorded
                .store(true, std::sync::atomic::Ordering::Release);
        }
        if plan.runs(Stage::ShadowVolumes) {
            let (buffer, _) = self.volume_vertices.as_ref().ok_or_else(device_missing)?;
            for (entry, view, clear) in [
                ("volume_near", &sized.volume_near_view, 0.0f32),
                ("volume_far", &sized.volume_far_view, 1.0f32),
            ] {
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some(entry),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view,
                        depth_ops: Some(wgpu::Operations {
                            load: wgpu::LoadOp::Clear(clear),
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: timer.as_deref_mut().and_then(|t| t.render_pass(entry)),
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(&self.render_pipelines[entry]);
                pass.set_bind_group(0, &self.volume_group, &[]);
                pass.set_vertex_buffer(0, buffer.slice(..));
                pass.draw(0..prepared.volume_vertex_count, 0..1);
            }
        }

        if plan.runs(Stage::FPrimeTable) {
            let f = self.f_prime.as_ref().ok_or_else(device_missing)?;
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("f_prime"),
                timestamp_writes: timer.as_deref_mut().and_then(|t| t.compute_pass("f_prime")),
            });
            pass.set_pipeline(&self.compute_pipelines[&("build_f_prime", 0)]);
            pass.set_bind_group(0, &f.group, &[]);
            pass.dispatch_workgroups(f.size.0.div_ceil(8), f.size.1.div_ceil(8), 1);
            drop(pass);
            self.f_prime_recorded
                .store(true, std::sync::atomic::Ordering::Release);
        }

        if plan.runs(Stage::Scattering) {
            let f = self.f_prime.as_ref().ok_or_else(device_missing)?;
            let group0 = bind_group(
                &self.device,
                "volumetric march 0",
                &self.layouts.march0,
                &[
                    self.uniforms.as_entire_binding(),
                    wgpu::BindingResource::TextureView(targets.depth),
                    wgpu::BindingResource::TextureView(&f.view),
                    wgpu::BindingResource::TextureView(&sized.scatter_view),
                ],
            );
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("scattering"),
                timestamp_writes: timer
                    .as_deref_mut()
                    .and_then(|t| t.compute_pass("scattering")),
            });
            let white = self.white_view.as_ref().ok_or_else(device_missing)?;
            let texture_view = prepared.light_texture.as_ref().unwrap_or(white);
            let group3 = bind_group(
                &self.device,
                "volumetric march 3",
                &self.layouts.march3,
                &[wgpu::BindingResource::TextureView(texture_view)],
            );
            pass.set_pipeline(&self.compute_pipelines[&(prepared.march_entry, prepared.kind)]);
            pass.set_bind_group(0, &group0, &[]);
            pass.set_bind_group(3, &group3, &[]);
            if prepared.march_entry != "march_analytic" {
                let shadow = self.shadow.as_ref().ok_or_else(device_missing)?;
                pass.set_bind_group(1, &shadow.shadow_group, &[]);
            }
            if prepared.march_entry == "march_hybrid" {
                pass.set_bind_group(2, &sized.volume_group, &[]);
            }
            pass.dispatch_workgroups(sized.coarse.0.div_ceil(8), sized.coarse.1.div_ceil(8), 1);
        }

        if plan.runs(Stage::Composite) {
            let group = bind_group(
                &self.device,
                "volumetric composite",
                &self.layouts.composite,
                &[
                    self.uniforms.as_entire_binding(),
                    wgpu::BindingResource::TextureView(targets.depth),
                    wgpu::BindingResource::TextureView(&sized.scatter_view),
                ],
            );
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("composite"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: targets.color,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Load,
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: timer.and_then(|t| t.render_pass("composite")),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.render_pipelines[prepared.composite_entry]);
            pass.set_bind_group(0, &group, &[]);
            pass.draw(0..3, 0..1);
        }
        Ok(())
    }
}

/// The key that decides whether the shadow map can be reused.
fn shadow_key(frame: &VolumetricFrame<'_>, size: u32) -> Vec<u32> {
    let mut key = vec![size, frame.light.kind()];
    key.extend(frame.light.position().to_array().map(f32::to_bits));
    if let Light::Spot { light, .. } = frame.light {
        key.extend(light.direction.to_array().map(f32::to_bits));
        key.extend(light.up.to_array().map(f32::to_bits));
        key.push(light.fov_deg.to_bits());
    }
    for o in frame.occluders {
        key.push(o.mesh.0);
        key.extend(o.transform.to_cols_array().map(f32::to_bits));
    }
    key
}

/// A single-mip, single-sample 2D texture with `layers` array layers.
fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    layers: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}
