//! The environment-light pass's GPU data layouts: one `#[repr(C)]` Pod struct per struct of
//! `shaders/env/uniforms.wgsl`, field for field (same names, order and offsets; the sizes are
//! checked below at compile time), each with the packing that fills it.

use super::cpu::{self, SampledDirection, ShadowFit};
use super::plan::{FramePlan, MeshFacts};
use super::{EnvFrame, EnvShadowConfig};
use crate::scene::{FrameCamera, Material};
use glam::{Mat3, Mat4, Vec3};

/// Dynamic-offset stride of the per-layer, per-dispatch and per-draw uniforms (the WebGPU
/// `minUniformBufferOffsetAlignment` default).
pub(crate) const STRIDE: u64 = 256;
/// [`DrawUniform::vis_offset`] meaning V ≡ 1 (WGSL `NO_VISIBILITY`).
pub(crate) const NO_VISIBILITY: u32 = u32::MAX;
/// [`DrawUniform::brdf_kind`] of a Lambert material (WGSL `BRDF_LAMBERT`).
pub(crate) const BRDF_LAMBERT: u32 = 0;
/// [`DrawUniform::brdf_kind`] of a Phong material (WGSL `BRDF_PHONG`).
pub(crate) const BRDF_PHONG: u32 = 1;
/// [`DrawUniform::brdf_kind`] of a GGX material (WGSL `BRDF_GGX`).
pub(crate) const BRDF_GGX: u32 = 2;

/// WGSL `Model`: one instance's transforms (storage, indexed by instance).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ModelUniform {
    /// Model → world.
    pub model: [f32; 16],
    /// The inverse transpose of the model's 3×3 (`mat3x3<f32>`: three columns padded to 16
    /// bytes).
    pub normal: [[f32; 4]; 3],
}

impl ModelUniform {
    /// The transforms of an instance placed by `transform` (invertible).
    pub fn new(transform: Mat4) -> ModelUniform {
        ModelUniform {
            model: transform.to_cols_array(),
            normal: mat3_columns(Mat3::from_mat4(transform).inverse().transpose()),
        }
    }
}

/// WGSL `Direction`: one sampled direction and its shadow map (storage, indexed by direction).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct DirectionUniform {
    /// World → clip of the direction's shadow map.
    pub view_proj: [f32; 16],
    /// ω_k, the world unit direction towards the environment.
    pub dir: [f32; 3],
    /// The SH projection weight w_k.
    pub weight: f32,
    /// L(ω_k)/(N·p_k): the direction as one of N directional lights (brute force).
    pub radiance: [f32; 3],
    /// The map's texel size in world units.
    pub texel: f32,
}

impl DirectionUniform {
    /// Direction `d`, one of `count`, with its map's fit.
    pub fn new(d: &SampledDirection, fit: &ShadowFit, count: u32) -> DirectionUniform {
        DirectionUniform {
            view_proj: fit.view_proj.to_cols_array(),
            dir: d.dir.into(),
            weight: d.weight,
            radiance: (d.radiance / (count as f32 * d.pdf)).into(),
            texel: fit.texel,
        }
    }
}

/// WGSL `Layer`: the shadow-map pass of one direction (uniform, at dynamic offsets).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct LayerUniform {
    /// World → clip of the map.
    pub view_proj: [f32; 16],
}

impl LayerUniform {
    /// The layer of a map fitted by `fit`.
    pub fn new(fit: &ShadowFit) -> LayerUniform {
        LayerUniform {
            view_proj: fit.view_proj.to_cols_array(),
        }
    }
}

/// WGSL `VisParams`: one visibility dispatch (uniform, at dynamic offsets).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct VisParams {
    /// The receiving instance.
    pub instance: u32,
    /// Its mesh's vertex count.
    pub vertex_count: u32,
    /// Where its coefficients start in the coefficient buffer (floats).
    pub out_offset: u32,
    /// N.
    pub direction_count: u32,
    /// The ringing window's factor of band l at `[l / 4][l % 4]`.
    pub window: [[f32; 4]; 2],
    /// The side of its UV atlas (0: per vertex).
    pub atlas_size: u32,
    /// WGSL's implicit padding of `table_size` to 8 bytes.
    pub _padding: u32,
    /// The lighting table's size.
    pub table_size: [u32; 2],
    /// ω̄, the sun cluster's mean direction (world; +y without a sun).
    pub sun_mean: [f32; 3],
    /// 0: every point is computed; else only the points the first `changed_count` spheres of
    /// `changed` can shadow ([`cpu::point_reached`]).
    pub changed_count: u32,
    /// The changed casters' bounding spheres: centre xyz, radius w.
    pub changed: [[f32; 4]; MAX_CHANGED],
    /// Bit k (of word k / 32, `[k / 128][(k / 32) % 4]`): direction k belongs to the sun
    /// (its light is shadowed per pixel, not in the stored irradiance).
    pub sun_members: [[u32; 4]; 2],
    /// 1: the stored irradiance is radiance-weighted, E_unshadowed(n) − Σ_{k ∉ sun}
    /// (1 − V_k)·L_k·max(0, n·ω_k)/(N·p_k), and V_SH(ω̄) is stored as 1
    /// ([`cpu::radiance_weighted_irradiance`]; [`EnvMethod::SunAndSky`](super::EnvMethod::SunAndSky));
    /// 0: Σ v_i·T_i(n) and V_SH(ω̄) ([`cpu::stored_irradiance`]; the paper's).
    pub radiance_weighted: u32,
    /// 1: the SH coefficients are projected; 0: they are left at V ≡ 1 (P(1), windowed), for
    /// a receiver whose coefficients nothing reads (a Lambert receiver under the
    /// radiance-weighted store).
    pub project_sh: u32,
    /// WGSL's implicit padding of the struct to 16 bytes.
    pub _tail: [u32; 2],
}

/// The most changed casters a visibility dispatch can test per point (more: every point is
/// computed).
pub(crate) const MAX_CHANGED: usize = 8;

impl VisParams {
    /// The dispatch of `instance`, whose mesh has `vertex_count` vertices and an atlas of
    /// side `atlas_size` (0: none), writing at float `out_offset`, windowed by `window` (one
    /// factor per band, at most 8).
    pub fn new(
        instance: u32,
        vertex_count: u32,
        out_offset: u32,
        direction_count: u32,
        window: &[f64],
        atlas_size: u32,
    ) -> VisParams {
        let mut packed = [[0.0f32; 4]; 2];
        for (l, f) in window.iter().enumerate() {
            packed[l / 4][l % 4] = *f as f32;
        }
        VisParams {
            instance,
            vertex_count,
            out_offset,
            direction_count,
            window: packed,
            atlas_size,
            _padding: 0,
            table_size: [0, 0],
            sun_mean: [0.0, 1.0, 0.0],
            changed_count: 0,
            changed: [[0.0; 4]; MAX_CHANGED],
            sun_members: [[0; 4]; 2],
            radiance_weighted: 0,
            project_sh: 1,
            _tail: [0; 2],
        }
    }

    /// The same dispatch with the SH projection on (`true`, what `new` gives) or off.
    pub fn projecting_sh(self, project: bool) -> VisParams {
        VisParams {
            project_sh: u32::from(project),
            ..self
        }
    }

    /// The same dispatch storing the radiance-weighted irradiance, without the light of the
    /// directions `sun_members` (indices below 256) lists.
    pub fn radiance_weighted(self, sun_members: &[usize]) -> VisParams {
        let mut bits = [[0u32; 4]; 2];
        for &k in sun_members.iter().filter(|&&k| k < 256) {
            bits[k / 128][(k / 32) % 4] |= 1 << (k % 32);
        }
        VisParams {
            sun_members: bits,
            radiance_weighted: 1,
            ..self
        }
    }

    /// The same dispatch computing only the points that `spheres` (centre, radius; at most
    /// [`MAX_CHANGED`], else every point) can shadow; empty: every point.
    pub fn only_where(self, spheres: &[(Vec3, f32)]) -> VisParams {
        if spheres.len() > MAX_CHANGED {
            return self;
        }
        let mut changed = [[0.0f32; 4]; MAX_CHANGED];
        for (slot, (c, r)) in changed.iter_mut().zip(spheres) {
            *slot = [c.x, c.y, c.z, *r];
        }
        VisParams {
            changed_count: spheres.len() as u32,
            changed,
            ..self
        }
    }

    /// The same dispatch reading a lighting table of `table_size` and storing V_SH at the
    /// sun's mean direction `sun_mean`.
    pub fn with_lighting(self, table_size: (u32, u32), sun_mean: glam::Vec3) -> VisParams {
        VisParams {
            table_size: [table_size.0, table_size.1],
            sun_mean: sun_mean.into(),
            ..self
        }
    }
}

/// WGSL `FrameUniform`: what every draw of a frame shares.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct FrameUniform {
    /// World → clip of the caller's camera.
    pub view_proj: [f32; 16],
    /// The camera's world position.
    pub eye: [f32; 3],
    /// Glossy samples M per pixel.
    pub glossy_samples: u32,
    /// Level-0 size of the environment map.
    pub env_size: [f32; 2],
    /// The largest mip level of the environment map.
    pub max_level: f32,
    /// N.
    pub direction_count: u32,
    /// World → map rotation (`mat3x3<f32>`).
    pub to_map: [[f32; 4]; 3],
    /// The lighting table's size.
    pub table_size: [u32; 2],
    /// 1 if the shadow maps hold casters.
    pub has_shadows: u32,
    /// The number of sun representatives in `sun` (0: no sun term).
    pub sun_count: u32,
    /// ω̄, the sun cluster's mean direction (world).
    pub sun_mean: [f32; 3],
    /// 1: glossy lobes take one lobe-convolved visibility per pixel
    /// ([`cpu::lobe_visibility`]; `pack` sets it for the default method); 0 (what `new`
    /// gives): V_SH at every sample (the paper's).
    pub lobe_visibility: u32,
    /// The sun's representatives: R_r in xyz, the index of its direction in w.
    pub sun: [[f32; 4]; cpu::sun::SUN_LIGHTS],
    /// The representatives' directions (copies of their entries of the direction buffer),
    /// read per pixel by the sun term.
    pub sun_maps: [DirectionUniform; cpu::sun::SUN_LIGHTS],
}

/// The environment as [`FrameUniform`] needs it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MapInfo {
    /// Level-0 size.
    pub size: (u32, u32),
    /// Mip levels.
    pub levels: u32,
    /// Map → world rotation.
    pub to_world: Mat3,
}

impl FrameUniform {
    /// The frame seen by `camera` into targets of `size`, lit by `map` through `directions`
    /// (the sun's representatives' entries are copied into `sun_maps`).
    pub fn new(
        camera: &FrameCamera,
        size: (u32, u32),
        map: &MapInfo,
        config: &EnvShadowConfig,
        directions: &[DirectionUniform],
        has_shadows: bool,
        sun: Option<&cpu::SunCluster>,
    ) -> FrameUniform {
        let mut lights = [[0.0f32; 4]; cpu::sun::SUN_LIGHTS];
        let mut sun_maps = [bytemuck::Zeroable::zeroed(); cpu::sun::SUN_LIGHTS];
        let mut sun_count = 0;
        let mut sun_mean = [0.0, 1.0, 0.0];
        if let Some(s) = sun {
            for ((slot, map), l) in lights.iter_mut().zip(&mut sun_maps).zip(&s.lights) {
                *slot = [l.radiance.x, l.radiance.y, l.radiance.z, l.index as f32];
                if let Some(d) = directions.get(l.index) {
                    *map = *d;
                }
                sun_count += 1;
            }
            sun_mean = s.mean.into();
        }
        let camera = camera.resolved(size.0 as f32 / size.1 as f32);
        FrameUniform {
            view_proj: camera.view_proj().to_cols_array(),
            eye: camera.eye().into(),
            glossy_samples: config.glossy_samples,
            env_size: [map.size.0 as f32, map.size.1 as f32],
            max_level: (map.levels - 1) as f32,
            direction_count: directions.len() as u32,
            to_map: mat3_columns(map.to_world.transpose()),
            table_size: [config.lighting_table_size.0, config.lighting_table_size.1],
            has_shadows: u32::from(has_shadows),
            sun_count,
            sun_mean,
            lobe_visibility: 0,
            sun: lights,
            sun_maps,
        }
    }
}

/// WGSL `Draw`: one receiver's draw (uniform, at dynamic offsets).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct DrawUniform {
    /// The instance.
    pub instance: u32,
    /// Where its coefficients start (floats), or [`NO_VISIBILITY`].
    pub vis_offset: u32,
    /// [`BRDF_LAMBERT`], [`BRDF_PHONG`] or [`BRDF_GGX`].
    pub brdf_kind: u32,
    /// The side of its UV atlas (0: visibility per vertex).
    pub atlas_size: u32,
    /// The BRDF's albedo.
    pub albedo: [f32; 3],
    /// The Phong exponent or the GGX roughness.
    pub lobe: f32,
    /// Phong: the specular colour; GGX: f0.
    pub specular: [f32; 3],
    /// WGSL's implicit padding of the struct to 16 bytes.
    pub _padding: u32,
}

impl DrawUniform {
    /// The draw of `instance` in `material`, its visibility at float `vis_offset` (`None`:
    /// V ≡ 1) of an atlas of side `atlas_size` (0: per vertex).
    pub fn new(
        instance: u32,
        vis_offset: Option<u32>,
        material: &Material,
        atlas_size: u32,
    ) -> DrawUniform {
        let (brdf_kind, albedo, specular, lobe) = match *material {
            Material::Lambert { albedo } => (BRDF_LAMBERT, albedo, glam::Vec3::ZERO, 0.0),
            Material::Phong {
                albedo,
                specular,
                exponent,
            } => (BRDF_PHONG, albedo, specular, exponent),
            Material::Ggx {
                albedo,
                f0,
                roughness,
            } => (BRDF_GGX, albedo, f0, roughness),
        };
        DrawUniform {
            instance,
            vis_offset: vis_offset.unwrap_or(NO_VISIBILITY),
            brdf_kind,
            atlas_size,
            albedo: albedo.into(),
            lobe,
            specular: specular.into(),
            _padding: 0,
        }
    }
}

/// Where one instance's visibility lives, for the material module (WGSL `Receiver`, one per
/// frame instance in the `receivers` storage buffer).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct ReceiverUniform {
    /// Offset of its coefficients (floats), or [`NO_VISIBILITY`].
    pub vis_offset: u32,
    /// 0: per vertex; else the side of its UV atlas.
    pub atlas_size: u32,
    /// Offset of its stored irradiance (vec4s): `vis_offset / L²`.
    pub irradiance_offset: u32,
    pub _padding: u32,
}

impl ReceiverUniform {
    /// An instance without visibility (V ≡ 1, or not drawn).
    pub const NONE: ReceiverUniform = ReceiverUniform {
        vis_offset: NO_VISIBILITY,
        atlas_size: 0,
        irradiance_offset: 0,
        _padding: 0,
    };

    /// A receiver whose coefficients start at `vis_offset` (`None`: V ≡ 1) with `bands` bands.
    pub fn new(vis_offset: Option<u32>, atlas_size: u32, bands: u32) -> ReceiverUniform {
        match vis_offset {
            None => ReceiverUniform {
                atlas_size,
                ..ReceiverUniform::NONE
            },
            Some(o) => ReceiverUniform {
                vis_offset: o,
                atlas_size,
                irradiance_offset: o / (bands * bands),
                _padding: 0,
            },
        }
    }
}

/// Everything one frame uploads, packed from its plan.
pub(crate) struct Packed {
    /// One shadow-map fit per direction ([`cpu::fit_shadow_map`] to the casters' corners).
    pub fits: Vec<ShadowFit>,
    /// One per instance.
    pub models: Vec<ModelUniform>,
    /// One per direction.
    pub directions: Vec<DirectionUniform>,
    /// One per receiver in [`FramePlan::visibility`].
    pub visibility: Vec<VisParams>,
    /// One per draw in [`FramePlan::draws`].
    pub draws: Vec<DrawUniform>,
    /// One [`ReceiverUniform`] per frame instance (the material module's `receivers`).
    pub receivers: Vec<ReceiverUniform>,
    /// The frame's.
    pub frame: FrameUniform,
}

/// Packs `frame` as `plan` decided it, under the environment's `directions` and `map`.
pub(crate) fn pack(
    frame: &EnvFrame<'_>,
    plan: &FramePlan,
    directions: &[SampledDirection],
    map: &MapInfo,
    meshes: &[MeshFacts],
    config: &EnvShadowConfig,
) -> Packed {
    let n = directions.len() as u32;
    let fits: Vec<ShadowFit> = directions
        .iter()
        .map(|d| cpu::fit_shadow_map(d.dir, &plan.caster_corners, config.shadow_map_size))
        .collect();
    let window = config.window.factors(config.bands as usize);
    let direction_uniforms: Vec<DirectionUniform> = directions
        .iter()
        .zip(&fits)
        .map(|(d, f)| DirectionUniform::new(d, f, n))
        .collect();
    let frame_uniform = FrameUniform {
        lobe_visibility: u32::from(frame.method == super::EnvMethod::SunAndSky),
        ..FrameUniform::new(
            &frame.camera,
            frame.size,
            map,
            config,
            &direction_uniforms,
            plan.has_shadows,
            plan.sun.as_ref(),
        )
    };
    Packed {
        models: frame
            .instances
            .iter()
            .map(|i| ModelUniform::new(i.transform))
            .collect(),
        directions: direction_uniforms,
        visibility: plan
            .visibility
            .iter()
            .zip(&plan.rerun_where)
            .map(|(job, spheres)| {
                let mesh = &meshes[job.mesh];
                let p = VisParams::new(
                    job.instance as u32,
                    mesh.vertex_count,
                    job.offset,
                    n,
                    &window,
                    mesh.atlas,
                )
                .with_lighting(
                    config.lighting_table_size,
                    plan.sun.as_ref().map_or(glam::Vec3::Y, |s| s.mean),
                );
                let p = if frame.method == super::EnvMethod::SunAndSky {
                    p.radiance_weighted(plan.sun.as_ref().map_or(&[], |s| &s.members))
                } else {
                    p
                };
                p.projecting_sh(job.sh).only_where(spheres)
            })
            .collect(),
        draws: plan
            .draws
            .iter()
            .map(|d| {
                DrawUniform::new(
                    d.instance as u32,
                    d.vis_offset,
                    &frame.instances[d.instance].material.brdf,
                    meshes[d.mesh].atlas,
                )
            })
            .collect(),
        receivers: {
            let mut r = vec![ReceiverUniform::NONE; frame.instances.len()];
            for d in &plan.draws {
                r[d.instance] =
                    ReceiverUniform::new(d.vis_offset, meshes[d.mesh].atlas, config.bands);
            }
            r
        },
        frame: frame_uniform,
        fits,
    }
}

/// A 3×3 matrix as WGSL's `mat3x3<f32>` stores it: three columns, each padded to 16 bytes.
fn mat3_columns(m: Mat3) -> [[f32; 4]; 3] {
    [
        m.x_axis.extend(0.0).into(),
        m.y_axis.extend(0.0).into(),
        m.z_axis.extend(0.0).into(),
    ]
}

// The WGSL sizes of the structs above (naga's layout of shaders/env/uniforms.wgsl; the test
// `uniform_sizes_match_the_wgsl` checks them against naga).
const _: () = assert!(std::mem::size_of::<ModelUniform>() == 112);
const _: () = assert!(std::mem::size_of::<DirectionUniform>() == 96);
const _: () = assert!(
    crate::env::DIRECTIONS_UNIFORM_BYTES == 256 * std::mem::size_of::<DirectionUniform>() as u64
);
const _: () = assert!(std::mem::size_of::<LayerUniform>() == 64);
const _: () = assert!(std::mem::size_of::<VisParams>() == 256);
const _: () = assert!(std::mem::size_of::<FrameUniform>() == 1072);
const _: () = assert!(std::mem::size_of::<DrawUniform>() == 48);
const _: () = assert!(std::mem::size_of::<ReceiverUniform>() == 16);

#[cfg(test)]
mod tests {
    use super::*;

    /// Every struct's size and member offsets as naga lays out `shaders/env/uniforms.wgsl`.
    fn wgsl_layout(name: &str) -> (u32, Vec<(String, u32)>) {
        let source = crate::gpu::shader_source("env/uniforms.wgsl").expect("embedded");
        let module = naga::front::wgsl::parse_str(&source).expect("parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("layout");
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let _ = handle;
        (
            *span,
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
        )
    }

    macro_rules! check {
        ($wgsl:literal, $rust:ty, [$($field:ident),*]) => {{
            let (span, members) = wgsl_layout($wgsl);
            assert_eq!(span as usize, std::mem::size_of::<$rust>(), "{} size", $wgsl);
            let rust: Vec<(String, u32)> = vec![
                $((stringify!($field).to_string(), std::mem::offset_of!($rust, $field) as u32)),*
            ];
            assert_eq!(members, rust, "{} members", $wgsl);
        }};
    }

    #[test]
    fn uniform_sizes_match_the_wgsl() {
        check!("Model", ModelUniform, [model, normal]);
        check!(
            "Direction",
            DirectionUniform,
            [view_proj, dir, weight, radiance, texel]
        );
        check!("Layer", LayerUniform, [view_proj]);
        check!(
            "VisParams",
            VisParams,
            [
                instance,
                vertex_count,
                out_offset,
                direction_count,
                window,
                atlas_size,
                table_size,
                sun_mean,
                changed_count,
                changed,
                sun_members,
                radiance_weighted,
                project_sh
            ]
        );
        check!(
            "FrameUniform",
            FrameUniform,
            [
                view_proj,
                eye,
                glossy_samples,
                env_size,
                max_level,
                direction_count,
                to_map,
                table_size,
                has_shadows,
                sun_count,
                sun_mean,
                lobe_visibility,
                sun,
                sun_maps
            ]
        );
        check!(
            "Draw",
            DrawUniform,
            [
                instance, vis_offset, brdf_kind, atlas_size, albedo, lobe, specular
            ]
        );
        check!(
            "Receiver",
            ReceiverUniform,
            [vis_offset, atlas_size, irradiance_offset, _padding]
        );
    }

    #[test]
    fn the_window_is_packed_by_band() {
        let p = VisParams::new(3, 10, 32, 8, &[1.0, 0.75, 0.5, 0.25, 0.125], 0);
        assert_eq!(p.window, [[1.0, 0.75, 0.5, 0.25], [0.125, 0.0, 0.0, 0.0]]);
    }
}
