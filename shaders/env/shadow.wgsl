// Stage 2: the N orthographic shadow maps (one render pass per layer of a Depth32Float array).
// Depth only; both faces are drawn so that open meshes cast. CPU twin of the fit:
// env::cpu::fit_shadow_map.

//!include "env/common.wgsl"

@group(0) @binding(0) var<uniform> layer: Layer;
@group(0) @binding(1) var<storage, read> models: array<Model>;

@vertex
fn vs_shadow(@location(0) position: vec3<f32>, @builtin(instance_index) instance: u32) -> @builtin(position) vec4<f32> {
    return layer.view_proj * (models[instance].model * vec4<f32>(position, 1.0));
}
