// Uniforms and helpers shared by the volumetric stages. Mirrors `VolumetricUniforms` and
// `ShadowFaces` in src/volumetric/gpu.rs (one definition each side; the layouts are checked by
// tests/volumetric_gpu.rs through the CPU twins).

struct VolumetricUniforms {
    // xyz: eye position; w: camera near.
    eye: vec4<f32>,
    // xyz: light position; w: camera far (view depth).
    light: vec4<f32>,
    // rgb: light intensity; w: beta.
    intensity: vec4<f32>,
    // xyz: camera right · tan(fov_y/2) · aspect; w: full-resolution width.
    right: vec4<f32>,
    // xyz: camera up · tan(fov_y/2); w: full-resolution height.
    up: vec4<f32>,
    // xyz: camera forward (unit); w: scattering scale s (1, 2 or 4).
    forward: vec4<f32>,
    // x: distance from the eye to the light; y: march steps; z: 1 if the march starts at the eye;
    // w: shadow-map bias, as a fraction of the distance to the light.
    march: vec4<f32>,
    // x: upsample depth threshold (relative); y: bilateral range sigma (relative);
    // z: bilateral spatial sigma (coarse texels); w: unused.
    upsample: vec4<f32>,
    // x, y: scattering width and height; z: shadow-map face size; w: unused.
    sizes: vec4<u32>,
    // Spotlights: the light's right, up and forward axes (SpotLight::basis); forward.w holds
    // tan(φ/2), right.w 1 for the seed's sampling planes (else 0), up.w sin φ. Unused for point
    // lights.
    spot_right: vec4<f32>,
    spot_up: vec4<f32>,
    spot_forward: vec4<f32>,
    // x: steps in each lit segment of a textured spotlight; y: the range E that variance shadow
    // maps normalise distances by; z: unused; w: VSM light-bleeding reduction.
    spot: vec4<f32>,
}

// The six faces of the light's cube shadow map: world → clip of each face (reverse-Z, infinite).
struct ShadowFaces {
    view_proj: array<mat4x4<f32>, 6>,
}

// The unit ray through the continuous full-resolution pixel position `px` (pixel centres at
// +0.5; j = 0 the top row), and the factor by which its length exceeds its view depth.
fn camera_ray(u: VolumetricUniforms, px: vec2<f32>) -> vec4<f32> {
    let sx = 2.0 * px.x / u.right.w - 1.0;
    let sy = 1.0 - 2.0 * px.y / u.up.w;
    let d = u.forward.xyz + sx * u.right.xyz + sy * u.up.xyz;
    let len = length(d);
    return vec4<f32>(d / len, len);
}

// View depth from a depth-buffer value written with the camera's projection
// (Camera::projection: depth 0 at near, 1 at far).
fn view_depth_from_depth(u: VolumetricUniforms, depth: f32) -> f32 {
    let near = u.eye.w;
    let far = u.light.w;
    return near * far / (far - depth * (far - near));
}
