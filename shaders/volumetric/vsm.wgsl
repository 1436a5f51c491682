// Variance shadow maps (Donnelly & Lauritzen 2006), built from the distance shadow map: each
// texel of each face gets the first two moments (m1, m2) of the normalised distance
// d = min(stored, E)/E over its 3×3 neighbourhood (clamped at the face's edges), E the range of
// the shadow volumes (uniform `vsm_range`). The march then bounds the lit fraction with
// Chebyshev's inequality (`light_visibility` with SHADOW_FILTER = 1). CPU twin: `cpu::moments`.

//!include "volumetric/common.wgsl"

@group(0) @binding(0) var<uniform> u: VolumetricUniforms;
@group(0) @binding(1) var shadow_map: texture_2d_array<f32>;
@group(0) @binding(2) var moments: texture_storage_2d_array<rg32float, write>;

@compute @workgroup_size(8, 8)
fn build_moments(@builtin(global_invocation_id) id: vec3<u32>) {
    let size = i32(u.shadow_map_size);
    if id.x >= u.shadow_map_size || id.y >= u.shadow_map_size {
        return;
    }
    let range = u.vsm_range;
    var m1 = 0.0;
    var m2 = 0.0;
    for (var dy = -1; dy <= 1; dy++) {
        for (var dx = -1; dx <= 1; dx++) {
            let texel = clamp(vec2<i32>(id.xy) + vec2<i32>(dx, dy), vec2<i32>(0), vec2<i32>(size - 1));
            let d = min(textureLoad(shadow_map, texel, i32(id.z), 0).r, range) / range;
            m1 += d;
            m2 += d * d;
        }
    }
    textureStore(moments, id.xy, id.z, vec4<f32>(m1 / 9.0, m2 / 9.0, 0.0, 0.0));
}
