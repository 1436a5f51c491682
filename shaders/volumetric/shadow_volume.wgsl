// Stages 2–3: shadow-volume polygons (built on the CPU, src/volumetric/volumes.rs) rasterised
// depth-only at the scattering resolution, twice: once keeping the nearest crossing (compare
// Greater, cleared to 0) and once the farthest (compare Less, cleared to 1). The projection is
// the camera's with an infinite far plane and reversed depth, so no polygon is clipped by a far
// plane and depth = near / view depth. CPU twin: `cpu::volume_depths` (src/volumetric/cpu/shadow_volume.rs) ray-casts the
// polygons.

// Mirrors `VolumeUniform` in src/volumetric/uniforms.rs.
struct VolumeUniform {
    // World → clip at the scattering resolution (`volume_view_proj` in geometry.rs).
    view_proj: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> volume: VolumeUniform;

@vertex
fn vs_volume(@location(0) position: vec3<f32>) -> @builtin(position) vec4<f32> {
    return volume.view_proj * vec4<f32>(position, 1.0);
}
