//! The data the volumetric shaders read, field for field: `#[repr(C)] Pod` structs that mirror
//! the WGSL structs (`VolumetricUniforms` and `ShadowFaces` in `shaders/volumetric/common.wgsl`,
//! `FaceUniform`, `FPrimeParams` and `VolumeUniform` in their stages' files), and the packing of
//! a frame into them. The unit tests below parse the WGSL with naga and check that every field
//! has the same name and offset on both sides.
//!
//! The scattering pipeline is specialised by two override constants, `LIGHT_KIND` and
//! `SHADOW_FILTER` (`march.wgsl`). Both come from one [`Specialisation`]: it gives the pipeline
//! its constants ([`Specialisation::constants`]) and the uniforms their `light_kind` and
//! `shadow_filter` fields, which the CPU twins read in place of the constants.

use super::geometry::{
    FrameGeometry, LightVolumeTiles, SunMap, cube_face_view_proj, spot_view_proj,
};
use super::{
    HybridEdges, Light, LightFrame, ShadowFilter, StepPlacement, Upsample, VolumetricShadowConfig,
};
use glam::{Mat4, Vec3};

/// The light, as the scattering shader is specialised for it (`LIGHT_KIND`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum LightKind {
    /// An isotropic point light: six cube faces, every ray inside the light's reach.
    Point = 0,
    /// An untextured spotlight: one face, rays clipped to its frustum.
    Spot = 1,
    /// A spotlight whose intensity varies inside its frustum, by a texture, a cone falloff
    /// or both: lit stretches are marched for it.
    TexturedSpot = 2,
    /// A directional light: one orthographic face, every ray inside the light's reach, the
    /// closed-form airlight of parallel light (no F′ table).
    Directional = 3,
}

impl LightKind {
    /// The kind of `light`.
    pub fn of(light: &Light<'_>) -> LightKind {
        match light {
            Light::Point(_) => LightKind::Point,
            Light::Spot {
                texture: None,
                light,
                ..
            } if light.falloff.is_none() => LightKind::Spot,
            Light::Spot { .. } => LightKind::TexturedSpot,
            Light::Directional(_) => LightKind::Directional,
        }
    }

    /// The faces of the light's shadow map: six for a point light, one (the frustum, or the
    /// orthographic map) for a spotlight or a directional light.
    pub fn shadow_faces(self) -> u32 {
        if self == LightKind::Point { 6 } else { 1 }
    }
}

/// The shadow-map query, as the scattering shader is specialised for it (`SHADOW_FILTER`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum FilterKind {
    /// Bilinear PCF of four depth comparisons.
    Pcf = 0,
    /// Chebyshev's bound on the variance-shadow-map moments.
    Vsm = 1,
}

impl FilterKind {
    /// The kind of `filter`.
    pub fn of(filter: ShadowFilter) -> FilterKind {
        match filter {
            ShadowFilter::Pcf => FilterKind::Pcf,
            ShadowFilter::Vsm { .. } => FilterKind::Vsm,
        }
    }
}

/// What the scattering pipeline is specialised for: the one source of its override constants
/// and of the uniforms' `light_kind` and `shadow_filter`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct Specialisation {
    /// `LIGHT_KIND`.
    pub light: LightKind,
    /// `SHADOW_FILTER`.
    pub filter: FilterKind,
}

impl Specialisation {
    /// The override constants of `march.wgsl`.
    pub fn constants(self) -> [(&'static str, f64); 2] {
        [
            ("LIGHT_KIND", f64::from(self.light as u32)),
            ("SHADOW_FILTER", f64::from(self.filter as u32)),
        ]
    }
}

/// The uniform block of every volumetric stage (`VolumetricUniforms` in
/// `shaders/volumetric/common.wgsl`, in the same order with the same names). Each `[f32; 3]`
/// is a WGSL `vec3<f32>` (16-byte aligned) and the scalar after it fills its fourth lane.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VolumetricUniforms {
    /// The eye (camera position).
    pub eye: [f32; 3],
    /// The camera's near plane (view depth).
    pub near: f32,
    /// The light's position (a spotlight's apex).
    pub light: [f32; 3],
    /// The view depth at which rays that hit nothing end (the far plane, or the caller's
    /// distance for an infinite projection); view depths are clamped to it.
    pub far: f32,
    /// The light's radiant intensity.
    pub intensity: [f32; 3],
    /// The medium's scattering and extinction coefficient β.
    pub beta: f32,
    /// The camera's right axis divided by the projection's focal length A (tan(fov_y/2)·aspect
    /// for a symmetric frustum).
    pub right: [f32; 3],
    /// The full-resolution width, in pixels.
    pub width: f32,
    /// The camera's up axis divided by the projection's focal length B (tan(fov_y/2) for a
    /// symmetric frustum).
    pub up: [f32; 3],
    /// The full-resolution height, in pixels.
    pub height: f32,
    /// The camera's forward axis (unit).
    pub forward: [f32; 3],
    /// The scattering scale s (1, 2 or 4).
    pub scale: f32,
    /// The distance from the eye to the light.
    pub light_distance: f32,
    /// The method's march steps.
    pub steps: u32,
    /// The hybrid's crossing passes keep only crossings in front of the caller's surface:
    /// closer than (1 − surface_margin) times its view depth (the crate packs 10⁻³), so that an
    /// occluder's own surface is not a crossing.
    pub surface_margin: f32,
    /// The shadow-map bias, as a fraction of the distance to the light.
    pub shadow_bias: f32,
    /// The depth-threshold upsampling's threshold, relative to the pixel's distance.
    pub depth_threshold: f32,
    /// The bilateral upsampling's range σ, relative to the pixel's distance.
    pub bilateral_depth_sigma: f32,
    /// The bilateral upsampling's spatial σ, in coarse texels.
    pub bilateral_spatial_sigma: f32,
    /// The range E that variance shadow maps normalise distances by: how far from the light
    /// anything the frame looks at can be (`d_light + 1.01·x_max + 1`).
    pub vsm_range: f32,
    /// The scattering resolution (width, height).
    pub scattering_size: [u32; 2],
    /// The size of each shadow-map face.
    pub shadow_map_size: u32,
    /// The `LIGHT_KIND` the scattering pipeline is specialised with: 0 point light,
    /// 1 spotlight, 2 textured spotlight.
    pub light_kind: u32,
    /// A spotlight's right axis ([`SpotLight::basis`](crate::scene::SpotLight::basis)).
    pub spot_right: [f32; 3],
    /// 1 for a textured spotlight's seed sampling planes ([`StepPlacement::SeedPlanes`]),
    /// else 0.
    pub seed_planes: f32,
    /// A spotlight's up axis.
    pub spot_up: [f32; 3],
    /// sin φ of a spotlight's field of view φ.
    pub sin_fov: f32,
    /// A spotlight's forward axis.
    pub spot_forward: [f32; 3],
    /// tan(φ/2) of a spotlight's field of view φ.
    pub tan_half_fov: f32,
    /// A textured spotlight's steps per lit stretch.
    pub lit_steps: u32,
    /// The `SHADOW_FILTER` the scattering pipeline is specialised with: 0 PCF, 1 variance
    /// shadow map.
    pub shadow_filter: u32,
    /// The variance shadow map's light-bleeding reduction k.
    pub vsm_bleed_reduction: f32,
    /// The slope of 1/view depth per unit depth value (`CameraMatrices::inverse_depth_slope`):
    /// negative for standard depth, positive for reverse-Z.
    pub inv_depth_slope: f32,
    /// The projection's off-axis offset and jitter (C, D), in NDC: the ray through NDC (x, y)
    /// is `forward + (x + C)·right + (y + D)·up`.
    pub ndc_offset: [f32; 2],
    /// cos of a spotlight's [`ConeFalloff`](crate::scene::ConeFalloff) inner angle (−1
    /// without a falloff).
    pub cos_inner: f32,
    /// cos of its outer angle (−2 without a falloff: the smoothstep is then 1 everywhere).
    pub cos_outer: f32,
    /// 1 with [`HybridEdges::Aprons`](crate::volumetric::HybridEdges::Aprons): the hybrid's
    /// last stretch is looked up twice and marched where the two disagree; else 0.
    pub aprons: f32,
    /// Padding to 16 bytes.
    pub _pad0: f32,
    /// Padding.
    pub _pad1: f32,
    /// Padding.
    pub _pad2: f32,
}

/// How far in front of the caller's surface, relative to its view depth, a shadow-volume
/// crossing must be to count (`VolumetricUniforms::surface_margin`): 10⁻³. It is well above
/// the depth buffer's precision at the far plane (about 10⁻⁵ relative for a 10⁻³ near/far
/// ratio), so an occluder's own near cap never counts, and it ignores at most the crossings in
/// the last 0.1% of a ray, whose stretch then takes the visibility of its midpoint.
pub(crate) const SURFACE_MARGIN: f32 = 1e-3;

impl VolumetricUniforms {
    /// The uniforms of `frame`: camera, light, medium, method, upsampling and spotlight,
    /// specialised for `spec`.
    pub(crate) fn pack(
        frame: &LightFrame<'_>,
        config: &VolumetricShadowConfig,
        geometry: &FrameGeometry,
        spec: Specialisation,
    ) -> VolumetricUniforms {
        let cam = &geometry.camera;
        let (w, h) = frame.size;
        let (right, up, forward) = cam.basis();
        let (offset, focal) = cam.ndc_offset_and_focal();
        let (depth_threshold, bilateral_depth_sigma, bilateral_spatial_sigma) = match frame.upsample
        {
            Upsample::DepthThreshold { relative } => (relative, 0.0, 0.0),
            Upsample::Bilateral {
                spatial_sigma,
                depth_sigma,
            } => (0.0, depth_sigma, spatial_sigma),
        };
        let vsm_bleed_reduction = match config.shadow_filter {
            ShadowFilter::Pcf => 0.0,
            ShadowFilter::Vsm { bleed_reduction } => bleed_reduction,
        };
        let mut u = VolumetricUniforms {
            eye: cam.eye().to_array(),
            near: cam.near(),
            light: frame.light.position().to_array(),
            far: cam.far(),
            intensity: frame.light.intensity().to_array(),
            beta: frame.medium.beta,
            right: (right / focal.x).to_array(),
            width: w as f32,
            up: (up / focal.y).to_array(),
            height: h as f32,
            forward: forward.to_array(),
            scale: geometry.scale as f32,
            light_distance: geometry.d_light,
            steps: frame.method.steps(),
            surface_margin: SURFACE_MARGIN,
            shadow_bias: config.shadow_bias,
            depth_threshold,
            bilateral_depth_sigma,
            bilateral_spatial_sigma,
            vsm_range: geometry.ray_extent(),
            scattering_size: [geometry.coarse.0, geometry.coarse.1],
            shadow_map_size: config.shadow_map_size,
            light_kind: spec.light as u32,
            shadow_filter: spec.filter as u32,
            vsm_bleed_reduction,
            inv_depth_slope: cam.inverse_depth_slope(),
            ndc_offset: offset.to_array(),
            cos_inner: -1.0,
            cos_outer: -2.0,
            aprons: f32::from(u8::from(config.hybrid_edges == HybridEdges::Aprons)),
            ..Default::default()
        };
        if let Light::Spot {
            light,
            lit_steps,
            placement,
            ..
        } = frame.light
        {
            let (r, up_axis, f) = light.basis();
            u.spot_right = r.to_array();
            u.spot_up = up_axis.to_array();
            u.spot_forward = f.to_array();
            u.tan_half_fov = light.tan_half_fov();
            u.sin_fov = light.fov_deg.to_radians().sin();
            u.lit_steps = lit_steps;
            if let Some(falloff) = light.falloff {
                (u.cos_inner, u.cos_outer) = falloff.cosines();
            }
            if placement == StepPlacement::SeedPlanes {
                u.seed_planes = 1.0;
            }
        }
        if let Light::Directional(sun) = frame.light {
            // The closed-form airlight of parallel light, E/(4π)·(e^(−β·a) − e^(−β·b)): the
            // march sums the exponentials' differences and multiplies by `intensity`.
            u.intensity = (sun.irradiance / (4.0 * std::f32::consts::PI)).to_array();
            u.spot_forward = sun.unit_direction().to_array();
            if let Some(map) = geometry.sun {
                // The map's origin and its depth range, which the bias and the variance
                // shadow map's moments are relative to.
                u.light = map.origin.to_array();
                u.spot_right = map.right.to_array();
                u.spot_up = map.up.to_array();
                u.vsm_range = map.depth;
            }
        }
        u
    }
}

/// World → clip of the six cube faces (`ShadowFaces` in the WGSL).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct ShadowFaces {
    /// Column-major matrices, face order +x, −x, +y, −y, +z, −z.
    pub view_proj: [[f32; 16]; 6],
}

impl ShadowFaces {
    /// The faces of `light` with near plane `near`: the six cube faces of a point light, or a
    /// spotlight's frustum or a directional light's orthographic map `sun` in every slot
    /// (they use face 0 only).
    pub(crate) fn of(light: &Light<'_>, near: f32, sun: Option<&SunMap>) -> ShadowFaces {
        let mut faces = ShadowFaces {
            view_proj: [[0.0; 16]; 6],
        };
        for (k, vp) in faces.view_proj.iter_mut().enumerate() {
            let m: Mat4 = match light {
                Light::Spot { light, .. } => spot_view_proj(light, near),
                Light::Point(p) => cube_face_view_proj(p.position, k, near),
                Light::Directional(_) => sun.map_or(Mat4::IDENTITY, SunMap::view_proj),
            };
            *vp = m.to_cols_array();
        }
        faces
    }
}

/// The dynamic-offset stride of [`FaceUniform`]s in their buffer.
pub(crate) const FACE_STRIDE: u64 = 256;

/// One shadow-map face's uniform (`FaceUniform` in `shadow_cube.wgsl`), padded to the
/// 256-byte dynamic offset.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct FaceUniform {
    /// World → clip of this face.
    pub view_proj: [f32; 16],
    /// The light's position (a directional light's map origin); w 1.
    pub light: [f32; 4],
    /// A directional light's unit direction, w 1: texels store the depth along it from
    /// `light`. w 0 for the other lights, whose texels store the distance from `light`.
    pub axis: [f32; 4],
    /// Up to [`FACE_STRIDE`].
    pub _pad: [f32; 40],
}

impl FaceUniform {
    /// The six face uniforms of `faces` around `light` (`axis`: a directional light's
    /// direction, see [`FaceUniform::axis`]), each at its [`FACE_STRIDE`] offset.
    pub fn pack_all(faces: &ShadowFaces, light: Vec3, axis: Option<Vec3>) -> Vec<u8> {
        let mut data = vec![0u8; 6 * FACE_STRIDE as usize];
        for (k, vp) in faces.view_proj.iter().enumerate() {
            let face = FaceUniform {
                view_proj: *vp,
                light: light.extend(1.0).to_array(),
                axis: axis.map_or([0.0; 4], |a| a.extend(1.0).to_array()),
                _pad: [0.0; 40],
            };
            let at = k * FACE_STRIDE as usize;
            data[at..at + size_of::<FaceUniform>()].copy_from_slice(bytemuck::bytes_of(&face));
        }
        data
    }
}

/// The F′ table's parameters (`FPrimeParams` in `f_prime.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct FPrimeParams {
    /// β.
    pub beta: f32,
    /// The light's distance D from the eye.
    pub light_distance: f32,
    /// The table's size (γ samples, distance samples).
    pub size: [u32; 2],
}

/// The shadow-volume passes' projection (`VolumeUniform` in `shadow_volume.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct VolumeUniform {
    /// World → clip at the scattering resolution
    /// ([`volume_view_proj`](super::geometry::volume_view_proj)).
    pub view_proj: [f32; 16],
}

/// The light volume's parameters (`LightVolumeParams` in `light_volume_params.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct LightVolumeParams {
    /// World → clip at the scattering resolution
    /// ([`volume_view_proj`](crate::volumetric::geometry::volume_view_proj)).
    pub view_proj: [f32; 16],
    /// Beyond everything the view reaches: the frame's ray extent.
    pub radius: f32,
    /// The shadow map's face size N (N + 2 vertices per face side).
    pub grid: u32,
    /// 6 (point light) or 1 (spotlight).
    pub faces: u32,
    /// Where unoccluded directions are displaced to
    /// ([`LightVolumeTiles::far_radius`], or `radius` where no tile may be coarse).
    pub far_radius: f32,
    /// Tiles per face side.
    pub tiles: u32,
    /// 1 where tiles may be drawn coarse.
    pub coarse: u32,
    /// The first index of the fan region.
    pub fan_base: u32,
    /// Padding.
    pub _pad: u32,
}

impl LightVolumeParams {
    /// The parameters of a light volume of `faces` faces of `grid`² texels, displaced to
    /// `radius`, on a face spanning `tan_half` (1 for a cube face), seen through `view_proj`.
    pub fn new(view_proj: [f32; 16], radius: f32, grid: u32, faces: u32, tan_half: f32) -> Self {
        let tiles = LightVolumeTiles::new(grid);
        let far = tiles.far_radius(radius, tan_half);
        LightVolumeParams {
            view_proj,
            radius,
            grid,
            faces,
            far_radius: far.unwrap_or(radius),
            tiles: tiles.tiles,
            coarse: u32::from(far.is_some()),
            fan_base: tiles.fan_base(),
            _pad: 0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader_source;
    use std::mem::offset_of;

    /// The (name, offset) of every member of WGSL struct `name` in shader `file`, and its size.
    fn wgsl_members(file: &str, name: &str) -> (Vec<(String, u32)>, u32) {
        let source = shader_source(file).unwrap();
        let module = naga::front::wgsl::parse_str(&source).unwrap();
        for (_, ty) in module.types.iter() {
            if ty.name.as_deref() == Some(name)
                && let naga::TypeInner::Struct { members, span } = &ty.inner
            {
                let members = members
                    .iter()
                    .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                    .collect();
                return (members, *span);
            }
        }
        panic!("no struct {name} in {file}");
    }

    /// Checks that the Rust fields (padding, named `_…`, left out) are the WGSL members, in
    /// order, at the same offsets.
    fn check(file: &str, name: &str, rust: &[(&str, usize)]) -> u32 {
        let (wgsl, span) = wgsl_members(file, name);
        let wgsl: Vec<(String, u32)> = wgsl.into_iter().filter(|m| !m.0.starts_with('_')).collect();
        let rust: Vec<(String, u32)> = rust
            .iter()
            .filter(|f| !f.0.starts_with('_'))
            .map(|&(n, o)| (n.to_string(), o as u32))
            .collect();
        assert_eq!(rust, wgsl, "{name}: Rust fields and offsets vs {file}");
        span
    }

    macro_rules! fields {
        ($t:ty; $($f:ident),* $(,)?) => {
            &[$((stringify!($f), offset_of!($t, $f))),*]
        };
    }

    #[test]
    fn volumetric_uniforms_mirror_common_wgsl() {
        let span = check(
            "volumetric/common.wgsl",
            "VolumetricUniforms",
            fields!(VolumetricUniforms; eye, near, light, far, intensity, beta, right, width,
                up, height, forward, scale, light_distance, steps, surface_margin, shadow_bias,
                depth_threshold, bilateral_depth_sigma, bilateral_spatial_sigma, vsm_range,
                scattering_size, shadow_map_size, light_kind, spot_right, seed_planes, spot_up,
                sin_fov, spot_forward, tan_half_fov, lit_steps, shadow_filter,
                vsm_bleed_reduction, inv_depth_slope, ndc_offset, cos_inner, cos_outer, aprons,
                _pad0, _pad1, _pad2),
        );
        assert_eq!(span as usize, size_of::<VolumetricUniforms>());
        let span = check(
            "volumetric/common.wgsl",
            "ShadowFaces",
            fields!(ShadowFaces; view_proj),
        );
        assert_eq!(span as usize, size_of::<ShadowFaces>());
    }

    #[test]
    fn stage_uniforms_mirror_their_wgsl() {
        let span = check(
            "volumetric/shadow_cube.wgsl",
            "FaceUniform",
            fields!(FaceUniform; view_proj, light, axis, _pad),
        );
        assert!(span as usize <= size_of::<FaceUniform>());
        assert_eq!(size_of::<FaceUniform>() as u64, FACE_STRIDE);
        let span = check(
            "volumetric/f_prime.wgsl",
            "FPrimeParams",
            fields!(FPrimeParams; beta, light_distance, size),
        );
        assert_eq!(span as usize, size_of::<FPrimeParams>());
        let span = check(
            "volumetric/shadow_volume.wgsl",
            "VolumeUniform",
            fields!(VolumeUniform; view_proj),
        );
        assert_eq!(span as usize, size_of::<VolumeUniform>());
    }
}
