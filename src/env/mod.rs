//! Dynamic shadows for image-based lighting (Colbert & Křivánek, ShaderX7 4.3): objects lit by
//! an HDR environment map, with shadows that follow moving geometry.
//!
//! # A frame
//! 1. **Directions** (CPU, only when the map changes): N directions ω_k drawn ∝ luminance·sin θ
//!    with [`EnvMapSampler`](crate::sampling::EnvMapSampler) and the folded Hammersley points
//!    ([`folded_hammersley`](crate::sampling::folded_hammersley)), turned to the world by the
//!    environment's rotation ([`EnvShadowPass::set_environment`]). [`cpu::draw_directions`].
//! 2. **Shadow maps**: one orthographic depth map per direction, fitted to the projected
//!    bounds of the casters, in one `Depth32Float` texture array ([`cpu::fit_shadow_map`]).
//! 3. **Visibility** (compute): for each receiving object, at each vertex, the N maps are
//!    tested (2×2 PCF) and the occlusion O = 1 − V is projected onto `bands` bands of real
//!    spherical harmonics ([`crate::sh`]):
//!    `v = P(1) − Σ_k w_k·O_k·y(ω_k)`, `w_k = 4π·(1/p_k)/Σ_j(1/p_j)`, with P(1) the exact
//!    projection of V ≡ 1 (2√π in coefficient 0). So an unoccluded vertex gets exactly P(1),
//!    and the self-normalised weights make the projection of a constant exact whatever the
//!    directions. Directions below a vertex's horizon (n·ω ≤ 0) count as visible: they reach
//!    no shading, and leaving them unoccluded removes the largest step (the horizon) from the
//!    projected function, and so most of the ringing. The coefficients are then windowed
//!    ([`ShWindow`]). [`cpu::vertex_visibility`].
//! 4. **Diffuse**: `E(n) = Σ_i v_i·T_i(n)`, with T_i(n) the SH projection of
//!    L(ω)·max(0, n·ω), tabulated over world normals on the CPU when the map changes
//!    ([`cpu::lighting_table`], multi-threaded: a compute-shader version loops over every map
//!    texel per normal, and llvmpipe silently stops a loop after 65535 iterations, see
//!    `tests/gpu_context.rs`), clamped to [0, E_unshadowed(n)]. Radiance is albedo/π·E.
//!    With V ≡ 1 this is the exact unshadowed irradiance at every band count.
//! 5. **Glossy**: filtered importance sampling (GPU Gems 3 ch. 20): M samples of the Phong or
//!    GGX lobe, each looked up in the mip-mapped map at l = max(½·log₂(Ω_s/Ω_p) + 1, 0) and
//!    weighted by clamp(V_SH(ω), 0, 1). [`cpu::shade()`].
//!
//! [`EnvMethod::BruteForce`] replaces 3–5 by the N directions as N shadow-mapped directional
//! lights evaluated at every pixel: the baseline the bench measures against.
//!
//! `docs/env_shadows.md` has the design, the choices made where the paper is silent, and the
//! measured error.

//!
//! # Layout
//! `pass.rs` ([`EnvShadowPass`]: `new`, `prepare` = validate → decide → pack → stages, `record`);
//! `plan.rs` (the pure `decide`; `plan/types.rs` the plan types, `plan/moved.rs` what a moving
//! caster costs: the static maps and the receivers it reaches); `recording.rs` (what `record`
//! encodes, built by `prepare`); `uniforms.rs` (the Pod structs that
//! mirror `shaders/env/uniforms.wgsl`, with their packing); `stages/` (shadow maps, atlas,
//! visibility, shade: one file per stage, each with its targets, pipelines and encode);
//! `environment.rs` (the map upload); [`cpu`] (one CPU twin per shader, independent of the
//! GPU code).

pub mod cpu;
mod environment;
pub mod material;
mod mesh;
mod pass;
mod plan;
mod recording;
mod stages;
mod uniforms;

pub use crate::plan::Decision;
pub use material::material_wgsl;
pub use mesh::{EnvMesh, EnvVertex};
pub use pass::EnvShadowPass;
pub use plan::{CasterPlan, EnvShadowPlan, EnvStage, ObjectPlan, StagePlan};

use crate::Error;
use crate::scene::{FrameCamera, Material};
use glam::Mat4;

/// A mesh uploaded with [`EnvShadowPass::insert_mesh`]: its slot and the slot's generation.
/// Once the mesh is removed ([`EnvShadowPass::remove_mesh`]) the id is stale, and using it is
/// an error, even after a new mesh reuses the slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EnvMeshId(pub(crate) u32, pub(crate) u32);

/// A mesh whose vertices are in a buffer the engine owns and writes, for
/// [`EnvShadowPass::insert_buffer_mesh`] (e.g. the output of the engine's GPU skinning).
#[derive(Clone, Copy, Debug)]
pub struct EnvBufferMesh<'a> {
    /// `vertex_count` [`EnvVertex`]es (32 bytes each, model space), with `VERTEX` and
    /// `STORAGE` usage (and whatever the engine writes it with, e.g. `COPY_DST` or `STORAGE`
    /// for a compute pass).
    pub vertices: &'a wgpu::Buffer,
    /// How many vertices the buffer holds (from its start).
    pub vertex_count: u32,
    /// u32 triangle indices (counter-clockwise seen from outside), copied by the pass.
    pub indices: &'a [u32],
    /// A model-space box (min, max) that holds every pose the engine will write.
    pub bounds: (glam::Vec3, glam::Vec3),
    /// Whether every pose is convex: a convex mesh cannot shadow itself, so where no other
    /// caster reaches it the plan skips its visibility (V ≡ 1). `false` is always safe.
    pub convex: bool,
}

/// A material texture uploaded with [`EnvShadowPass::insert_texture`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct EnvTextureId(pub(crate) u32);

/// The ringing window applied to the visibility coefficients (see [`crate::sh`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ShWindow {
    /// No window: the plain truncated expansion.
    None,
    /// σ_l = ½(1 + cos(πl/L)) ([`crate::sh::hanning_window`]): the default at every band
    /// count. Measured on the boxes under a sky, a studio and a constant map (relative RMSE
    /// against the reference, `tests/env_sun.rs`), it has the smallest worst-case error at 2,
    /// 4 and 6 bands; no window is better under the sky at 4 bands (0.098 against 0.104) but
    /// rings badly under the studio (0.405 against 0.165).
    #[default]
    Hanning,
    /// σ_l = sinc(l/L) ([`crate::sh::lanczos_window`]).
    Lanczos,
}

impl ShWindow {
    /// The per-band factors for `bands` bands.
    pub fn factors(self, bands: usize) -> Vec<f64> {
        match self {
            ShWindow::None => vec![1.0; bands],
            ShWindow::Hanning => crate::sh::hanning_window(bands),
            ShWindow::Lanczos => crate::sh::lanczos_window(bands),
        }
    }
}

/// How shadowed lighting is computed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum EnvMethod {
    /// The default: per-pixel shadows for the map's sun (its compact, bright cluster of
    /// sampled directions, [`cpu::find_sun`]: a few representative directions of the cluster,
    /// each tested against its own shadow map at every pixel, [`cpu::sun_term`]), and for the
    /// rest of the map a diffuse irradiance stored per vertex (or atlas texel) by radiance: the
    /// unshadowed irradiance less the light the other directions' shadow maps block
    /// ([`cpu::radiance_weighted_irradiance`]). Glossy lobes take the SH visibility convolved
    /// with the lobe, once per pixel ([`cpu::lobe_visibility`]). The paper's SH projection
    /// weighs directions by solid angle, so on its own it loses a small sun's shadow
    /// ([`EnvMethod::ShVisibility`]); with no sun in the map there is no per-pixel term.
    #[default]
    SunAndSky,
    /// The paper's method: per-vertex SH visibility, SH diffuse, filtered importance sampling
    /// for glossy lobes.
    ShVisibility,
    /// The baseline: every pixel evaluates all N shadow maps and treats the N directions as
    /// directional lights of radiance L(ω_k)/(N·p_k) (diffuse and glossy alike).
    BruteForce,
}

/// The pass's fixed configuration (see [`EnvShadowPass::new`]).
#[derive(Clone, Debug, PartialEq)]
pub struct EnvShadowConfig {
    /// N, the number of sampled directions and shadow maps (1 to 256; default 64: at 64 the
    /// bench's boxes scene is within 10% of its converged shadow error, and 64 maps of 256² are
    /// 16 MiB).
    pub directions: u32,
    /// The side of each orthographic shadow map (16 to 4096; default 256).
    pub shadow_map_size: u32,
    /// SH bands L for visibility (2 to 6; default 4, 16 coefficients).
    pub bands: u32,
    /// The ringing window (default Hanning).
    pub window: ShWindow,
    /// Samples per pixel of the glossy lobe (1 to 1024; default 32).
    pub glossy_samples: u32,
    /// The size of the diffuse lighting table over world normals: w×h nodes of a lat-long grid
    /// with its poles on the world's up axis, φ = 2π·x/w, θ = π·y/(h − 1) (default 32×17: an
    /// odd h puts the walls' normals on a row; see [`cpu::table_normal`]).
    pub lighting_table_size: (u32, u32),
    /// The widest map level integrated into the lighting table (default 64: the table is
    /// computed from the first mip level at most this wide).
    pub lighting_env_width: u32,
    /// The caller's colour target format: `Rgba16Float` or `Rgba32Float`.
    pub color_format: wgpu::TextureFormat,
    /// The caller's depth target format: `Depth32Float` or `Depth24Plus`. Depth is standard
    /// (0 near, 1 far, compare `Less`), as [`Camera::projection`](crate::scene::Camera::projection) gives.
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel of the caller's colour and depth targets: 1, or 4 for multisampled
    /// targets, which the receivers are drawn into at 4 samples (the engine resolves them).
    /// 4 needs an `Rgba16Float` colour format (WebGPU guarantees 4× multisampling for it, not
    /// for `Rgba32Float`).
    pub samples: u32,
}

impl Default for EnvShadowConfig {
    fn default() -> Self {
        EnvShadowConfig {
            directions: 64,
            shadow_map_size: 256,
            bands: 4,
            window: ShWindow::Hanning,
            glossy_samples: 32,
            lighting_table_size: (32, 17),
            lighting_env_width: 64,
            color_format: wgpu::TextureFormat::Rgba16Float,
            depth_format: wgpu::TextureFormat::Depth32Float,
            samples: 1,
        }
    }
}

/// The most directions N a pass takes.
const MAX_DIRECTIONS: u64 = 256;
/// The directions' uniform block (`array<Direction, 256>` in `shaders/env/visibility.wgsl` and
/// `material.wgsl`): the visibility stage and brute force read every direction's map transform
/// per point, and on llvmpipe uniform loads cost far less than storage loads (brute force's
/// shade stage at N = 64, 512²: 1316 → 331 ms; visibility 45 → 25 ms).
pub(crate) const DIRECTIONS_UNIFORM_BYTES: u64 = MAX_DIRECTIONS * 96;

impl EnvShadowConfig {
    /// Checks the formats and sizes against the documented ranges and the device's `limits`
    /// (among them a uniform binding of [`DIRECTIONS_UNIFORM_BYTES`]).
    pub(crate) fn check(&self, limits: &wgpu::Limits) -> Result<(), Error> {
        let config = self;
        let invalid = |name: &'static str, reason: String| Error::InvalidArgument { name, reason };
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
        if !matches!(config.samples, 1 | 4) {
            return Err(invalid(
                "samples",
                format!("must be 1 or 4, got {}", config.samples),
            ));
        }
        if config.samples == 4 && config.color_format != wgpu::TextureFormat::Rgba16Float {
            return Err(invalid(
                "samples",
                format!(
                    "4× multisampled targets need the Rgba16Float colour format (WebGPU does not guarantee multisampling for {:?})",
                    config.color_format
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
        if limits.max_uniform_buffer_binding_size < DIRECTIONS_UNIFORM_BYTES {
            return Err(invalid(
                "device",
                format!(
                    "its max_uniform_buffer_binding_size is {} bytes; the pass binds the {} \
                     directions' shadow-map transforms as one uniform block of {} bytes \
                     (wgpu's default limits allow 65536; its downlevel limits do not)",
                    limits.max_uniform_buffer_binding_size,
                    MAX_DIRECTIONS,
                    DIRECTIONS_UNIFORM_BYTES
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
        Ok(())
    }
}

/// What [`EnvShadowPass::set_quality`] changes without rebuilding the pass: the parts of
/// [`EnvShadowConfig`] that trade quality for time (same ranges and defaults).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EnvQuality {
    /// N, the sampled directions and shadow maps ([`EnvShadowConfig::directions`]).
    pub directions: u32,
    /// SH bands of the visibility ([`EnvShadowConfig::bands`]).
    pub bands: u32,
    /// The side of each shadow map ([`EnvShadowConfig::shadow_map_size`]).
    pub shadow_map_size: u32,
    /// Glossy samples per pixel ([`EnvShadowConfig::glossy_samples`]).
    pub glossy_samples: u32,
    /// The ringing window ([`EnvShadowConfig::window`]).
    pub window: ShWindow,
}

impl Default for EnvQuality {
    fn default() -> Self {
        EnvShadowConfig::default().quality()
    }
}

impl EnvShadowConfig {
    /// The configuration's [`EnvQuality`].
    pub fn quality(&self) -> EnvQuality {
        EnvQuality {
            directions: self.directions,
            bands: self.bands,
            shadow_map_size: self.shadow_map_size,
            glossy_samples: self.glossy_samples,
            window: self.window,
        }
    }

    /// The configuration with `quality`'s fields in place of its own.
    pub fn with_quality(&self, quality: EnvQuality) -> EnvShadowConfig {
        EnvShadowConfig {
            directions: quality.directions,
            bands: quality.bands,
            shadow_map_size: quality.shadow_map_size,
            glossy_samples: quality.glossy_samples,
            window: quality.window,
            ..self.clone()
        }
    }
}

/// A material: a BRDF, optionally varied over the surface by textures looked up at the
/// mesh's UVs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvMaterial {
    /// The BRDF ([`Material`]; Lambert, Phong or GGX).
    pub brdf: Material,
    /// Multiplies the BRDF's albedo per channel (RGB, linear).
    pub albedo_texture: Option<EnvTextureId>,
    /// Its red channel multiplies the Phong exponent or the GGX roughness (the roughness is
    /// then clamped to \[0.01, 1\]); ignored for Lambert.
    pub gloss_texture: Option<EnvTextureId>,
}

impl From<Material> for EnvMaterial {
    fn from(brdf: Material) -> Self {
        EnvMaterial {
            brdf,
            albedo_texture: None,
            gloss_texture: None,
        }
    }
}

/// One object of a frame: a mesh placed in the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvInstance {
    /// The mesh ([`EnvShadowPass::insert_mesh`]).
    pub mesh: EnvMeshId,
    /// Model → world (must be invertible).
    pub transform: Mat4,
    /// The material.
    pub material: EnvMaterial,
    /// Whether it is drawn into the shadow maps.
    pub casts: bool,
    /// Whether it is drawn (shaded) into the caller's targets.
    pub receives: bool,
    /// What is drawn into the shadow maps in its place when it casts (with the same
    /// transform): a simpler mesh of the same shape, as engines give shadow casters a lower
    /// level of detail. A receiver is subdivided for where its visibility is computed (its
    /// vertices, or atlas texels), which its shadow does not need: a ground subdivided 48 × 48
    /// casts the shadow of its 2-triangle quad, a box subdivided per face that of its 12
    /// triangles, and the maps cost in proportion to the triangles drawn. `None`: `mesh` itself.
    /// The maps are fitted to this mesh's bounds, and the caster's reach is tested with them.
    pub shadow_mesh: Option<EnvMeshId>,
}

impl EnvInstance {
    /// The mesh drawn into the shadow maps: [`shadow_mesh`](Self::shadow_mesh), else
    /// [`mesh`](Self::mesh).
    pub fn caster_mesh(&self) -> EnvMeshId {
        self.shadow_mesh.unwrap_or(self.mesh)
    }
}

/// Everything one frame needs.
#[derive(Clone, Copy, Debug)]
pub struct EnvFrame<'a> {
    /// The camera: a look-at [`Camera`](crate::scene::Camera) (`camera.into()`: rendered with
    /// `camera.projection(width/height) · camera.view()`, standard depth), or an engine's
    /// [`CameraMatrices`](crate::scene::CameraMatrices). The pass draws into the caller's depth
    /// with its depth convention: compare `Less` and clear to 1 for standard depth, `Greater`
    /// and 0 for reverse-Z.
    pub camera: FrameCamera,
    /// The objects.
    pub instances: &'a [EnvInstance],
    /// SH visibility (the paper) or the brute-force baseline.
    pub method: EnvMethod,
    /// The size of the caller's targets.
    pub size: (u32, u32),
}

/// The caller's targets.
#[derive(Clone, Copy, Debug)]
pub struct EnvTargets<'a> {
    /// HDR colour ([`EnvShadowConfig::color_format`]), `RENDER_ATTACHMENT`.
    pub color: &'a wgpu::TextureView,
    /// Depth ([`EnvShadowConfig::depth_format`]), `RENDER_ATTACHMENT`.
    pub depth: &'a wgpu::TextureView,
    /// `Some(colour)`: clear colour to it and depth to 1 first; `None`: draw over what is there.
    pub clear: Option<wgpu::Color>,
}
