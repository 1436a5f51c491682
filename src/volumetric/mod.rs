//! `VolumetricShadowPass`: light shafts through fog from point lights, spotlights and
//! directional lights (up to
//! [`MAX_LIGHTS`] in one frame), after Wyman & Ramsey,
//! *Interactive Volumetric Shadows in Participating Media with Single-Scattering* (2008), with
//! the analytic airlight of Sun et al. 2005 for every unshadowed stretch of every eye ray.
//!
//! The medium is homogeneous, scatters and extinguishes with one coefficient β, and scatters
//! isotropically. For each pixel the pass adds the in-scattered radiance
//! `I·∫₀^t β/(4π)·V(x)·e^(−β·d(x))/d(x)²·e^(−β·x) dx` (V: the light's visibility, d: the distance
//! to the light, t: the distance to the surface in the caller's depth buffer) of each light to
//! the caller's HDR colour, and multiplies what was there by e^(−β·t), once per frame whatever
//! the number of lights ([`Lights`]).
//!
//! A directional light ([`Light::Directional`]) of irradiance E, whose light reaches the fog
//! unattenuated, adds `E·∫₀^t β/(4π)·V(x)·e^(−β·x) dx`: on each lit stretch [a, b] the closed
//! form `E/(4π)·(e^(−β·a) − e^(−β·b))`, with V from one orthographic shadow map.
//!
//! # Stages (one shader and one CPU twin each)
//! | stage | shader | CPU twin |
//! |---|---|---|
//! | 1. cube shadow map of the light | `volumetric/shadow_cube.wgsl` | [`cpu::shadow_map_texel`] |
//! | 2. shadow-volume polygons (CPU, [`volumes`]) | — | — |
//! | 3. nearest / farthest crossing depths | `volumetric/shadow_volume.wgsl` | [`cpu::volume_depths`] |
//! | 4. F′(γ, x) table | `volumetric/f_prime.wgsl` | [`cpu::f_prime_table`] |
//! | 4′. light volume: signed F′ at each crossing ([`Method::LightVolume`]) | `volumetric/light_volume.wgsl` | [`cpu::light_volume`] |
//! | 5. scattering: analytic, hybrid, brute force | `volumetric/march.wgsl` | [`cpu::march`] |
//! | 6. upsample and composite | `volumetric/composite.wgsl` | [`cpu::composite`] |
//!
//! # Several lights
//! Each light of a frame has a slot in the pass (its uniforms, shadow map, volumes, F′ table,
//! light volume, scattering target and reuse cache); the pipelines and the occluder meshes are
//! shared. Stages 1–5 run per light; the composite of the first light that scatters attenuates
//! and adds, those of the other lights only add. The plan has one [`LightPlan`] per light.
//!
//! # Leaving out what a frame does not need
//! [`VolumetricShadowPass::prepare`] returns a [`VolumetricPlan`] that says, per [`Stage`],
//! whether it runs, is reused from an earlier frame, or is skipped, and why. β = 0 records
//! nothing; a light of zero intensity, a spotlight whose frustum misses the view, or a light
//! whose largest possible contribution to any pixel is at or below
//! [`VolumetricShadowConfig::min_radiance`] is left out (with no other light, only the
//! attenuation is recorded); no occluders
//! means no shadow map, no volumes and a fully analytic scattering pass; brute force needs no
//! volumes; an unchanged light and occluder set reuses the shadow map; an unchanged light
//! distance and β reuse the F′ table; scale 1 needs no upsampling filter. Pipelines are built
//! the first time a frame needs them, each keyed by what specialises it (entry point, light
//! kind, shadow filter, target format).
//!
//! # Layout
//! [`VolumetricShadowPass::prepare`] is validate → decide → pack → each stage's prepare, and
//! `record` replays what `prepare` left, stage by stage:
//! - `plan.rs`: the plan types and a pure `decide(frame, …, cache)` (no GPU): every run, reuse
//!   and skip decision and its reason;
//! - `uniforms.rs`: the `Pod` structs that mirror the WGSL structs, and their packing;
//! - `geometry.rs`: the frame's ray extent, the light's and the camera's projections;
//! - `validate.rs`: the checks on the configuration and the frame;
//! - `pass.rs`: [`VolumetricShadowPass`];
//! - `stages/`: one file per stage (shadow map and moments, volumes, F′, march, composite),
//!   each owning its targets, its pipelines (by a typed key) and its `encode`;
//! - [`cpu`]: one CPU twin per shader, which depends on no stage;
//! - [`volumes`]: the CPU construction of the shadow-volume polygons.

pub mod cpu;
mod geometry;
mod pass;
mod plan;
mod stages;
mod uniforms;
mod validate;
pub mod volumes;

pub use geometry::LIGHT_VOLUME_COOKIE_NODES;
pub use pass::VolumetricShadowPass;
pub use plan::{Decision, LightPlan, ScatteringKind, Stage, StagePlan, VolumetricPlan};
pub use uniforms::{ShadowFaces, VolumetricUniforms};

use crate::scene::{DirectionalLight, FrameCamera, Medium, PointLight, SpotLight};
use glam::{Mat4, Vec3};

/// A mesh inserted into a [`VolumetricShadowPass`] ([`VolumetricShadowPass::insert_mesh`]):
/// its slot and the slot's generation. Once the mesh is removed
/// ([`VolumetricShadowPass::remove_mesh`]) the id is stale, and using it is an error, even
/// after a new mesh reuses the slot.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct MeshId(pub(crate) u32, pub(crate) u32);

/// A shadow-casting mesh whose vertices are in a buffer **the engine owns and writes**, for
/// [`VolumetricShadowPass::insert_buffer_mesh`] (e.g. the output of the engine's GPU skinning,
/// the same buffer [`EnvShadowPass::insert_buffer_mesh`](crate::env::EnvShadowPass::insert_buffer_mesh)
/// reads). The shadow maps draw from it; nothing is copied.
#[derive(Clone, Copy, Debug)]
pub struct VolumetricBufferMesh<'a> {
    /// The vertices, with `VERTEX` usage (and whatever the engine writes it with).
    pub vertices: &'a wgpu::Buffer,
    /// The distance in bytes from one vertex to the next (a multiple of 4, at least 12):
    /// 12 for packed positions, 32 for [`EnvVertex`](crate::env::EnvVertex).
    pub stride: u32,
    /// Where the first vertex's position (three `f32`, model space) starts in the buffer, in
    /// bytes (a multiple of 4): 0 for packed positions and for `EnvVertex`.
    pub position_offset: u32,
    /// How many vertices the buffer holds.
    pub vertex_count: u32,
    /// u32 triangle indices, copied by the pass.
    pub indices: &'a [u32],
    /// A model-space box (min, max) that holds every pose the engine will write: a
    /// directional light's orthographic map is fitted to it.
    pub bounds: (Vec3, Vec3),
}

/// How the scattering integral along each eye ray is evaluated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Method {
    /// The hybrid: only the stretch between the nearest and farthest shadow-volume crossing is
    /// marched, with `steps` steps; the rest is analytic. The seed used 50 steps. Its shadow
    /// volumes are built from triangles on the CPU: a frame with an occluder from
    /// [`VolumetricShadowPass::insert_buffer_mesh`] runs the light volume or brute force
    /// instead (the plan says which).
    Hybrid {
        /// Steps between the crossings (1..=4096).
        steps: u32,
    },
    /// The whole ray is marched with `steps` steps, with the same shadow map and the same exact
    /// per-step airlight: the baseline every comparison is made against. The seed used 150.
    BruteForce {
        /// Steps over the whole ray (1..=4096).
        steps: u32,
    },
    /// Exact single scattering with no march (Billeter, Sintorn & Assarsson, HPG 2010): the
    /// light volume, a closed mesh displaced from the shadow map, is rasterised with each
    /// crossing adding ±F′ at its depth (see `docs/volumetric.md`). Exact up to the shadow
    /// map's resolution, for any number of occluders, with no step count. Needs
    /// `FLOAT32_BLENDABLE`; a directional light is an error. Under a spotlight with a texture
    /// or a [`ConeFalloff`](crate::scene::ConeFalloff) each ray first tabulates its
    /// emission-weighted airlight along its path through the frustum (`lit_steps` steps, cut
    /// at every texel-centre line of the texture it crosses, kept at
    /// [`LIGHT_VOLUME_COOKIE_NODES`](crate::volumetric::LIGHT_VOLUME_COOKIE_NODES) + 1 nodes:
    /// 528 bytes per scattering texel), and the crossings add ±that instead of ±F′.
    LightVolume,
    /// [`Method::LightVolume`] for a light with neither texture nor cone falloff on a device
    /// with `FLOAT32_BLENDABLE`, else the hybrid with `steps` steps (a textured or cone-falloff
    /// spotlight: the light volume's table is memory the caller should ask for); the plan says
    /// which ran and why.
    Auto {
        /// The hybrid's steps, where the hybrid runs (1..=4096).
        steps: u32,
    },
}

impl Method {
    /// The steps of the march: between the crossings (hybrid, and the hybrid of `Auto`) or
    /// over the whole ray (brute force); 0 for [`Method::LightVolume`], which does not march.
    pub fn steps(self) -> u32 {
        match self {
            Method::Hybrid { steps } | Method::BruteForce { steps } | Method::Auto { steps } => {
                steps
            }
            Method::LightVolume => 0,
        }
    }
}

impl Method {
    /// The method that runs under `light`, and why when it is not the one asked for: under
    /// `Auto`, the light volume for an untextured light on a device that can blend into
    /// `R32Float` (`blendable`), the hybrid otherwise; brute force for a directional light under
    /// [`Method::Auto`] or [`Method::Hybrid`]. Where an occluder's vertices are in the
    /// engine's buffer (`triangles` false: the CPU cannot build its shadow volumes), the
    /// hybrid gives way to the light volume where that can run, brute force otherwise.
    pub(crate) fn chosen(
        self,
        light: &Light<'_>,
        blendable: bool,
        triangles: bool,
    ) -> (Method, &'static str) {
        let (method, why) = self.chosen_for_light(light, blendable);
        let Method::Hybrid { steps } = method else {
            return (method, why);
        };
        if triangles {
            return (method, why);
        }
        // The light volume runs under any light at a point (a directional light's hybrid is
        // brute force already) on a device that blends into float targets.
        if blendable {
            (
                Method::LightVolume,
                "the light volume instead of the hybrid: an occluder's vertices are in the engine's buffer, and the hybrid builds its shadow volumes from triangles on the CPU",
            )
        } else {
            (
                Method::BruteForce { steps },
                "brute force instead of the hybrid: an occluder's vertices are in the engine's buffer, the hybrid builds its shadow volumes from triangles on the CPU, and the light volume cannot run here (no FLOAT32_BLENDABLE)",
            )
        }
    }

    /// [`Method::chosen`] when every occluder's triangles are on the CPU.
    fn chosen_for_light(self, light: &Light<'_>, blendable: bool) -> (Method, &'static str) {
        if let Light::Directional(_) = light {
            return match self {
                Method::Hybrid { steps } => (
                    Method::BruteForce { steps },
                    "a directional light is marched by brute force: the hybrid's shadow volumes are built for a light at a point",
                ),
                Method::Auto { steps } => (
                    Method::BruteForce { steps },
                    "Auto chose brute force: the hybrid's shadow volumes and the light volume are built for a light at a point",
                ),
                m => (m, ""),
            };
        }
        match self {
            Method::Auto { steps } => {
                if uniforms::LightKind::of(light) == uniforms::LightKind::TexturedSpot {
                    (
                        Method::Hybrid { steps },
                        "Auto chose the hybrid: under a spotlight with a texture or a cone falloff the light volume keeps a table of 33 Rgba32Float texels per scattering texel (ask for Method::LightVolume to take it)",
                    )
                } else if !blendable {
                    (
                        Method::Hybrid { steps },
                        "Auto chose the hybrid: the device lacks FLOAT32_BLENDABLE, which the light volume's sums need",
                    )
                } else {
                    (
                        Method::LightVolume,
                        "Auto chose the light volume: an untextured light",
                    )
                }
            }
            m => (m, ""),
        }
    }
}

impl Default for Method {
    fn default() -> Self {
        Method::Hybrid { steps: 50 }
    }
}

/// The resolution scattering is computed at, relative to the targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Scale {
    /// Full resolution: no upsampling.
    Full,
    /// Half the width and height.
    #[default]
    Half,
    /// A quarter of the width and height (the seed: 256² for 1024² images).
    Quarter,
}

impl Scale {
    /// The divisor: 1, 2 or 4.
    pub fn factor(self) -> u32 {
        match self {
            Scale::Full => 1,
            Scale::Half => 2,
            Scale::Quarter => 4,
        }
    }
}

/// The edge-preserving filter that brings coarse scattering back to full resolution.
///
/// The default is the depth-threshold tent with a threshold of 0.5: on the test scenes a tighter
/// threshold (0.05) drops valid neighbours on surfaces seen at grazing angles, where depth
/// changes fast from texel to texel, and does worse than no depth test; 0.5 still rejects the
/// jump from an object to what lies well behind it (`tests/volumetric_accuracy.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Upsample {
    /// The seed demo's filter: the 2×2 nearest coarse texels with tent (bilinear) weights, each
    /// dropped when its depth differs from the pixel's by more than `relative`·depth.
    DepthThreshold {
        /// The threshold as a fraction of the pixel's distance (> 0).
        relative: f32,
    },
    /// A 3×3 bilateral filter (Tomasi & Manduchi 1998): Gaussian in screen distance (σ in
    /// coarse texels) times Gaussian in depth difference (σ as a fraction of the distance).
    Bilateral {
        /// Spatial σ, in coarse texels (> 0).
        spatial_sigma: f32,
        /// Range σ, as a fraction of the pixel's distance (> 0).
        depth_sigma: f32,
    },
}

impl Default for Upsample {
    fn default() -> Self {
        Upsample::DepthThreshold { relative: 0.5 }
    }
}

/// How the march queries the shadow map for the light's visibility.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShadowFilter {
    /// Bilinear percentage-closer filtering of four depth comparisons (binary visibility,
    /// smoothed over one texel).
    Pcf,
    /// Variance shadow maps (Donnelly & Lauritzen 2006): a moments pass (3×3 box-filtered
    /// first and second moments of the distance) after the shadow map, and Chebyshev's bound at
    /// each step, with light-bleeding reduction `bleed_reduction` ∈ [0, 1) (0: none). Softer
    /// shadow boundaries, so fewer steps alias less; the seed found the extra pass roughly
    /// break-even unless VSMs already exist.
    Vsm {
        /// The light-bleeding reduction k: p ↦ clamp((p − k)/(1 − k), 0, 1).
        bleed_reduction: f32,
    },
}

/// How the hybrid ([`Method::Hybrid`]) draws the edges of shadows, where the shadow map and the
/// exact shadow volumes disagree: the map's shadow reaches up to a texel or two past the exact
/// boundary (its texels, its filter's ramp), or falls short of it. See docs/volumetric.md,
/// "The hybrid's edges".
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum HybridEdges {
    /// The march runs only between the exact volumes' nearest and farthest crossings and takes
    /// the rest of the ray as lit or shadowed throughout, so the volumes clip the map's shadow
    /// to the exact one: where the map's shadow reaches past the boundary (a wide occluder seen
    /// at a grazing angle: the canopy) that is exact, but the half of a soft edge's ramp that
    /// falls inside the exact shadow is marched and the half outside is not, so soft edges are
    /// a little too bright (the sphere at 512²: rel RMSE 0.00073 against brute force 300's
    /// 0.00017). The cheapest.
    #[default]
    Clipped,
    /// Beside every edge quad of the volumes, on the side away from its occluder, an **apron**
    /// turned outwards by 1.5 texels of the shadow map (2.5 with variance shadow maps), closed
    /// toward the edge: the map's whole edge lies between the crossings and is marched, and a
    /// last stretch that ends inside an apron (two lookups disagree) is marched too. Soft edges
    /// are then as brute force draws them, with no bias (the sphere: 0.00015; the canopy
    /// 0.0006), at the cost of twice the edge quads' fragments and the steps of the aprons
    /// (×1.5–2 on the many-edged sculpture, for no gain there).
    Aprons,
}

/// Construction-time options of a [`VolumetricShadowPass`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumetricShadowConfig {
    /// Format of the caller's HDR colour target: `Rgba16Float`, or `Rgba32Float` where the
    /// device supports `FLOAT32_BLENDABLE`.
    pub color_format: wgpu::TextureFormat,
    /// Format of the caller's depth buffer: `Depth32Float` or `Depth24Plus`, written with the
    /// frame's camera (its depth convention) and created with `TEXTURE_BINDING`.
    pub depth_format: wgpu::TextureFormat,
    /// Samples per pixel of the caller's depth buffer: 1, or 4 for a multisampled one, which
    /// the pass reads at **sample 0** (copied into a single-sample target first, one
    /// full-screen draw; at a silhouette that is one of the surfaces the pixel covers, never
    /// a blend of two).
    pub depth_samples: u32,
    /// Size of each face of the light's cube shadow map (16..=4096).
    pub shadow_map_size: u32,
    /// F′ table size: (γ samples, distance samples), each 2..=4096.
    pub f_prime_size: (u32, u32),
    /// Shadow-map comparison bias, as a fraction of the distance to the light (0..0.5). Used
    /// only where the 2×2 texels around a sample of the air are not one smooth surface
    /// (silhouettes, steps in depth) and by the variance shadow map; elsewhere the sample is
    /// compared with the surface reconstructed from the texels, with no bias (see
    /// docs/volumetric.md, "The shadow-map comparison in the medium").
    pub shadow_bias: f32,
    /// A light whose largest possible contribution to any pixel is at or below this radiance
    /// records no scattering (only attenuation). 0 skips only what underflows to 0.
    pub min_radiance: f32,
    /// The shadow-map query of the march.
    pub shadow_filter: ShadowFilter,
    /// How the hybrid draws the edges of shadows (ignored by the other methods).
    pub hybrid_edges: HybridEdges,
}

impl Default for VolumetricShadowConfig {
    fn default() -> Self {
        VolumetricShadowConfig {
            color_format: wgpu::TextureFormat::Rgba16Float,
            depth_format: wgpu::TextureFormat::Depth32Float,
            depth_samples: 1,
            shadow_map_size: 512,
            f_prime_size: (256, 512),
            shadow_bias: 0.004,
            min_radiance: 0.0,
            shadow_filter: ShadowFilter::Pcf,
            hybrid_edges: HybridEdges::Clipped,
        }
    }
}

/// What [`VolumetricShadowPass::set_quality`] changes without rebuilding the pass: the parts of
/// [`VolumetricShadowConfig`] that trade quality for time and memory (same ranges and
/// defaults), as opposed to the formats of the caller's targets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumetricQuality {
    /// The side of each light's shadow-map faces ([`VolumetricShadowConfig::shadow_map_size`]).
    pub shadow_map_size: u32,
    /// The F′ table's size ([`VolumetricShadowConfig::f_prime_size`]).
    pub f_prime_size: (u32, u32),
    /// The march's shadow-map query ([`VolumetricShadowConfig::shadow_filter`]).
    pub shadow_filter: ShadowFilter,
    /// The hybrid's shadow edges ([`VolumetricShadowConfig::hybrid_edges`]).
    pub hybrid_edges: HybridEdges,
}

impl Default for VolumetricQuality {
    fn default() -> Self {
        VolumetricShadowConfig::default().quality()
    }
}

impl VolumetricShadowConfig {
    /// The configuration's [`VolumetricQuality`].
    pub fn quality(&self) -> VolumetricQuality {
        VolumetricQuality {
            shadow_map_size: self.shadow_map_size,
            f_prime_size: self.f_prime_size,
            shadow_filter: self.shadow_filter,
            hybrid_edges: self.hybrid_edges,
        }
    }

    /// The configuration with `quality`'s fields in place of its own.
    pub fn with_quality(&self, quality: VolumetricQuality) -> VolumetricShadowConfig {
        VolumetricShadowConfig {
            shadow_map_size: quality.shadow_map_size,
            f_prime_size: quality.f_prime_size,
            shadow_filter: quality.shadow_filter,
            hybrid_edges: quality.hybrid_edges,
            ..*self
        }
    }
}

/// One shadow-casting instance: a mesh inserted with [`VolumetricShadowPass::insert_mesh`] and
/// its model-to-world transform.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Occluder {
    /// The mesh.
    pub mesh: MeshId,
    /// Model → world.
    pub transform: Mat4,
}

/// The light of a frame.
#[derive(Clone, Copy, Debug)]
pub enum Light<'a> {
    /// An isotropic point light: a cube shadow map, and every lit stretch analytic.
    Point(PointLight),
    /// A spotlight (see [`SpotLight`] for the frustum, texture and falloff conventions):
    /// nothing outside its frustum is lit or marched. With a texture or a
    /// [`ConeFalloff`](crate::scene::ConeFalloff) its intensity varies along each ray, and the
    /// lit stretches inside the frustum are marched (`lit_steps`), as for a texture.
    Spot {
        /// The light.
        light: SpotLight,
        /// The projected texture: `Rgba16Float`, `Rgba8Unorm` or `Rgba8UnormSrgb`, with
        /// `TEXTURE_BINDING`, read linearly (sRGB decoded). `None`: untextured, and the lit
        /// stretches inside the frustum stay analytic.
        texture: Option<&'a wgpu::TextureView>,
        /// With a texture or a cone falloff, the steps of each lit stretch before the first and
        /// after the last shadow-volume crossing (the stretch between them uses the method's
        /// steps), 1..=4096. Under [`Method::LightVolume`]: the steps of each ray's table,
        /// rounded up to a multiple of [`LIGHT_VOLUME_COOKIE_NODES`], besides its cuts at the
        /// texture's texel lines.
        lit_steps: u32,
        /// Where a textured spotlight's steps go (ignored without a texture or falloff).
        placement: StepPlacement,
    },
    /// A directional light (the sun; see [`DirectionalLight`] for its conventions): one
    /// orthographic shadow map fitted to the occluders' world bounds (air outside its
    /// footprint is lit), and the closed-form airlight of parallel light,
    /// `E/(4π)·(e^(−β·a) − e^(−β·b))` per lit stretch [a, b], so no F′ table. Its rays are
    /// marched by brute force (`Method::Hybrid` and `Method::Auto` map onto
    /// `Method::BruteForce` with their steps, and the plan says so); `Method::LightVolume` is
    /// an error. Without occluders every ray is analytic (no march step).
    Directional(DirectionalLight),
}

/// Where the steps of a textured spotlight's march go.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum StepPlacement {
    /// Each stretch (before, between and after the shadow-volume crossings) cut into equal
    /// steps: `lit_steps`, the method's steps, `lit_steps`. Where the farthest crossing jumps
    /// from pixel to pixel, so do the sampling planes: under a textured light that shows as a
    /// crease. The default: on our measurements it is the more accurate at equal steps
    /// (`docs/report/llvmpipe-llvm-15-0-6-256-bits/volumetric_bench.md`).
    #[default]
    Uniform,
    /// The seed's sampling planes: one grid of steps of length Δ/N with Δ = 6·d·sin φ (d: the
    /// light's distance to where the ray enters the frustum, φ: the field of view, N: the
    /// method's steps), anchored at the frustum entry, shadow-tested between the crossings.
    /// Continuous from pixel to pixel; some steps are wasted. Taken literally, the seed's Δ is
    /// long: at N = 150 a ray through our test frustum gets about 16 steps, so at equal N the
    /// planes are less accurate than `Uniform` (`docs/report/llvmpipe-llvm-15-0-6-256-bits/volumetric_bench.md`); their gain is
    /// the missing crease, small on our test scene.
    SeedPlanes,
}

impl Light<'_> {
    /// The light's position (the spotlight's apex). A directional light, at infinity, has
    /// none: `Vec3::ZERO`.
    pub fn position(&self) -> Vec3 {
        match self {
            Light::Point(p) => p.position,
            Light::Spot { light, .. } => light.position,
            Light::Directional(_) => Vec3::ZERO,
        }
    }

    /// The light's radiant intensity (times the texture, for a textured spotlight); a
    /// directional light's irradiance E.
    pub fn intensity(&self) -> Vec3 {
        match self {
            Light::Point(p) => p.intensity,
            Light::Spot { light, .. } => light.intensity,
            Light::Directional(d) => d.irradiance,
        }
    }

    /// 0: point light; 1: spotlight; 2: spotlight with a texture or a cone falloff;
    /// 3: directional light (`LIGHT_KIND` in the shader).
    pub fn kind(&self) -> u32 {
        uniforms::LightKind::of(self) as u32
    }
}

impl From<PointLight> for Light<'_> {
    fn from(light: PointLight) -> Self {
        Light::Point(light)
    }
}

/// The most lights one frame may carry ([`VolumetricFrame::lights`]); more is
/// [`Error::InvalidArgument`](crate::Error::InvalidArgument).
pub const MAX_LIGHTS: usize = 64;

/// The lights of a frame: one light (`light.into()`, the convenience most callers use) or a
/// slice of them (`lights.as_slice().into()`), at most [`MAX_LIGHTS`].
///
/// All the lights of a frame share one composite that attenuates the caller's colour
/// **once**: the target becomes colour·e^(−β·t) + S₁ + … + Sₙ (Sₖ: light k's in-scattering).
/// An empty list records only the attenuation colour·e^(−β·t) (a fog with no light in it).
#[derive(Clone, Copy, Debug)]
pub enum Lights<'a> {
    /// One light.
    One(Light<'a>),
    /// Several lights (or none).
    Many(&'a [Light<'a>]),
}

impl<'a> Lights<'a> {
    /// The lights, in order (light k of the plan is `as_slice()[k]`).
    pub fn as_slice(&self) -> &[Light<'a>] {
        match self {
            Lights::One(light) => std::slice::from_ref(light),
            Lights::Many(lights) => lights,
        }
    }

    /// How many lights.
    pub fn len(&self) -> usize {
        self.as_slice().len()
    }

    /// Whether there is no light.
    pub fn is_empty(&self) -> bool {
        self.as_slice().is_empty()
    }
}

impl<'a> From<Light<'a>> for Lights<'a> {
    fn from(light: Light<'a>) -> Self {
        Lights::One(light)
    }
}

impl From<DirectionalLight> for Light<'_> {
    fn from(light: DirectionalLight) -> Self {
        Light::Directional(light)
    }
}

impl From<DirectionalLight> for Lights<'_> {
    fn from(light: DirectionalLight) -> Self {
        Lights::One(Light::Directional(light))
    }
}

impl From<PointLight> for Lights<'_> {
    fn from(light: PointLight) -> Self {
        Lights::One(Light::Point(light))
    }
}

impl<'a> From<&'a [Light<'a>]> for Lights<'a> {
    fn from(lights: &'a [Light<'a>]) -> Self {
        Lights::Many(lights)
    }
}

impl<'a, const N: usize> From<&'a [Light<'a>; N]> for Lights<'a> {
    fn from(lights: &'a [Light<'a>; N]) -> Self {
        Lights::Many(lights)
    }
}

impl<'a> From<&'a Vec<Light<'a>>> for Lights<'a> {
    fn from(lights: &'a Vec<Light<'a>>) -> Self {
        Lights::Many(lights)
    }
}

/// Everything a frame of the pass depends on.
#[derive(Clone, Copy, Debug)]
pub struct VolumetricFrame<'a> {
    /// The camera the caller's depth buffer was rendered with: a look-at [`Camera`]
    /// (`camera.into()`, standard depth) or an engine's matrices
    /// ([`CameraMatrices`](crate::scene::CameraMatrices), standard or reverse-Z, finite or
    /// infinite far, off-axis, jittered). The depth buffer is read through its depth convention.
    ///
    /// [`Camera`]: crate::scene::Camera
    pub camera: FrameCamera,
    /// The lights: `light.into()` for one, a slice for several (at most [`MAX_LIGHTS`]), all
    /// composited with one attenuation (see [`Lights`]). Each light keeps its own shadow map,
    /// shadow volumes, F′ table and scattering target (and what of them a later frame reuses)
    /// in the slot of its index.
    pub lights: Lights<'a>,
    /// The medium.
    pub medium: Medium,
    /// Shadow casters (shared by every light).
    pub occluders: &'a [Occluder],
    /// Hybrid or brute force, and the step count (for every light).
    pub method: Method,
    /// Scattering resolution.
    pub scale: Scale,
    /// Upsampling filter (unused at [`Scale::Full`]).
    pub upsample: Upsample,
    /// Size of the caller's targets, in pixels.
    pub size: (u32, u32),
}

impl<'a> VolumetricFrame<'a> {
    /// The frame of light `light` alone (what each light slot's stages see).
    pub(crate) fn with_light(&self, light: Light<'a>) -> LightFrame<'a> {
        LightFrame {
            camera: self.camera,
            light,
            medium: self.medium,
            occluders: self.occluders,
            method: self.method,
            scale: self.scale,
            upsample: self.upsample,
            size: self.size,
        }
    }
}

/// A [`VolumetricFrame`] seen by one light's stages: the same fields, one light.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LightFrame<'a> {
    pub camera: FrameCamera,
    pub light: Light<'a>,
    pub medium: Medium,
    pub occluders: &'a [Occluder],
    pub method: Method,
    pub scale: Scale,
    pub upsample: Upsample,
    pub size: (u32, u32),
}

/// The caller's views the pass reads and writes in `record`.
#[derive(Clone, Copy, Debug)]
pub struct VolumetricTargets<'a> {
    /// The scene depth, `config.depth_format`, with `TEXTURE_BINDING` usage.
    pub depth: &'a wgpu::TextureView,
    /// The HDR colour, `config.color_format`, with `RENDER_ATTACHMENT` usage; the pass blends
    /// into it (colour·e^(−β·t) + in-scattering).
    pub color: &'a wgpu::TextureView,
}
