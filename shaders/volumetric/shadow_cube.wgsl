// Stage 1: the light's omnidirectional shadow map (one face for a spotlight, one orthographic
// face for a directional light, which stores depths along its direction). Each of the six
// faces of a cube around the light is rendered from the occluder meshes (one draw per
// instance, model matrices in a storage buffer); each texel stores the distance from the light to the nearest occluder, in
// world units (cleared to 3e38: nothing there). CPU twin: `cpu::shadow_map_texel` ray-casts
// the same texel centres (src/volumetric/cpu/shadow_cube.rs (tests/volumetric_gpu.rs).

// Mirrors `FaceUniform` in src/volumetric/uniforms.rs (which pads it to the 256-byte dynamic
// offset).
struct FaceUniform {
    // World → clip of this face (reverse-Z infinite perspective, 90° field of view).
    view_proj: mat4x4<f32>,
    // xyz: light position (a directional light's map origin).
    light: vec4<f32>,
    // A directional light's unit direction, w 1: the texel stores the depth along it from
    // `light` (an orthographic map). w 0: the distance from `light`.
    axis: vec4<f32>,
}

@group(0) @binding(0) var<uniform> face: FaceUniform;
@group(0) @binding(1) var<storage, read> models: array<mat4x4<f32>>;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) world: vec3<f32>,
}

@vertex
fn vs_shadow(@location(0) position: vec3<f32>, @builtin(instance_index) instance: u32) -> VsOut {
    let world = models[instance] * vec4<f32>(position, 1.0);
    var out: VsOut;
    out.clip = face.view_proj * world;
    out.world = world.xyz;
    return out;
}

@fragment
fn fs_shadow(in: VsOut) -> @location(0) f32 {
    let v = in.world - face.light.xyz;
    if face.axis.w > 0.5 {
        return dot(v, face.axis.xyz);
    }
    return length(v);
}
