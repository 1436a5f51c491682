// Uniforms and helpers shared by the volumetric stages. Mirrors `VolumetricUniforms` and
// `ShadowFaces` in src/volumetric/uniforms.rs (one definition each side, same names and order;
// its unit tests check every offset against this file). CPU twin of the helpers:
// src/volumetric/cpu/common.rs.

struct VolumetricUniforms {
    // The eye (camera position); the camera's near plane (view depth).
    eye: vec3<f32>,
    near: f32,
    // The light's position (a spotlight's apex); the view depth at which rays that hit nothing
    // end (the far plane, or the caller's distance for an infinite projection).
    light: vec3<f32>,
    far: f32,
    // The light's radiant intensity; the medium's coefficient beta.
    intensity: vec3<f32>,
    beta: f32,
    // Camera right / A (the projection's focal length: tan(fov_y/2) · aspect when symmetric);
    // the full-resolution width.
    right: vec3<f32>,
    width: f32,
    // Camera up / B (tan(fov_y/2) when symmetric); the full-resolution height.
    up: vec3<f32>,
    height: f32,
    // Camera forward (unit); the scattering scale s (1, 2 or 4).
    forward: vec3<f32>,
    scale: f32,
    // The distance from the eye to the light; the method's march steps; the relative margin by
    // which a shadow-volume crossing must lie in front of the caller's surface to count
    // (shadow_volume.wgsl); the shadow-map bias, as a fraction of the distance to the light.
    light_distance: f32,
    steps: u32,
    surface_margin: f32,
    shadow_bias: f32,
    // Upsampling: the depth threshold (relative), the bilateral range sigma (relative) and
    // spatial sigma (coarse texels). Then the range E that variance shadow maps normalise
    // distances by.
    depth_threshold: f32,
    bilateral_depth_sigma: f32,
    bilateral_spatial_sigma: f32,
    vsm_range: f32,
    // The scattering width and height; the shadow-map face size; the LIGHT_KIND the
    // scattering pipeline is specialised with (0 point, 1 spot, 2 textured spot; set from the
    // same value as the override constant, and read here by the CPU twins).
    scattering_size: vec2<u32>,
    shadow_map_size: u32,
    light_kind: u32,
    // Spotlights: the light's right, up and forward axes (SpotLight::basis); 1 for the seed's
    // sampling planes (else 0); sin phi; tan(phi/2). Unused for point lights.
    spot_right: vec3<f32>,
    seed_planes: f32,
    spot_up: vec3<f32>,
    sin_fov: f32,
    spot_forward: vec3<f32>,
    tan_half_fov: f32,
    // The steps in each lit segment of a textured spotlight; the SHADOW_FILTER the scattering
    // pipeline is specialised with (0 PCF, 1 VSM; as light_kind); the VSM light-bleeding
    // reduction.
    lit_steps: u32,
    shadow_filter: u32,
    vsm_bleed_reduction: f32,
    // The slope of 1 / view depth per unit depth value: negative for standard depth (0 at
    // near), positive for reverse-Z (1 at near). Then the projection's off-axis offset and
    // jitter (C, D) in NDC.
    inv_depth_slope: f32,
    ndc_offset: vec2<f32>,
    // A spotlight's cone falloff: cos of its inner and outer angles (-1 and -2 without one,
    // which make the smoothstep 1 everywhere).
    cos_inner: f32,
    cos_outer: f32,
    // 1: the hybrid's volumes have aprons (HybridEdges::Aprons), else 0.
    aprons: f32,
    _pad0: f32,
    _pad1: f32,
    _pad2: f32,
}

// The six faces of the light's cube shadow map: world → clip of each face (reverse-Z, infinite).
struct ShadowFaces {
    view_proj: array<mat4x4<f32>, 6>,
}

// The unit ray through the continuous full-resolution pixel position `px` (pixel centres at
// +0.5; j = 0 the top row), and the factor by which its length exceeds its view depth. The
// line the inverse view-projection unprojects NDC (x, y) to: forward + (x + C)·right +
// (y + D)·up per unit view depth (CameraMatrices::ray_direction).
fn camera_ray(u: VolumetricUniforms, px: vec2<f32>) -> vec4<f32> {
    let sx = 2.0 * px.x / u.width - 1.0 + u.ndc_offset.x;
    let sy = 1.0 - 2.0 * px.y / u.height + u.ndc_offset.y;
    let d = u.forward + sx * u.right + sy * u.up;
    let len = length(d);
    return vec4<f32>(d / len, len);
}

// View depth from a depth-buffer value written with the camera's projection. For every
// accepted projection (standard or reverse-Z, finite or infinite far) 1 / view depth is linear
// in the depth value: 1/near at the near value (0 standard, 1 reverse-Z: the slope's sign says
// which), and 0 at an infinite far plane. Clamped to `far`, where rays that hit nothing end.
fn view_depth_from_depth(u: VolumetricUniforms, depth: f32) -> f32 {
    let near_value = select(0.0, 1.0, u.inv_depth_slope > 0.0);
    let inv = 1.0 / u.near + u.inv_depth_slope * (depth - near_value);
    return select(1.0 / inv, u.far, inv <= 1.0 / u.far);
}
