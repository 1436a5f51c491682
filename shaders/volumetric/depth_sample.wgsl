// Stage 0 (only for a multisampled depth buffer): sample 0 of each pixel of the caller's
// multisampled depth, written as the depth of a single-sample Depth32Float target, which every
// later stage then reads in place of the caller's buffer. Sample 0 is the sample the passes
// read, documented: at a silhouette it is one of the surfaces the pixel covers, never a blend
// of two (a resolve by averaging would put the pixel's depth in the air between them).
// CPU twin: `cpu::depth_sample` (src/volumetric/cpu/depth_sample.rs).

@group(0) @binding(0) var msaa_depth: texture_depth_multisampled_2d;

@vertex
fn vs_fullscreen(@builtin(vertex_index) index: u32) -> @builtin(position) vec4<f32> {
    // One triangle covering the viewport.
    let uv = vec2<f32>(f32((index << 1u) & 2u), f32(index & 2u));
    return vec4<f32>(uv * 2.0 - vec2<f32>(1.0), 0.0, 1.0);
}

@fragment
fn fs_sample_zero(@builtin(position) frag: vec4<f32>) -> @builtin(frag_depth) f32 {
    return textureLoad(msaa_depth, vec2<u32>(frag.xy), 0);
}
