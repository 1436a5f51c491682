//! Twin of `shaders/volumetric/depth_sample.wgsl`: the depth the passes read from a
//! multisampled depth buffer is each pixel's sample 0.

/// Sample 0 of each pixel of `depth`, `samples` values per pixel, pixel-major (pixel p's
/// samples at `p·samples .. (p + 1)·samples`).
pub fn depth_sample_zero(depth: &[f32], samples: usize) -> Vec<f32> {
    depth.chunks_exact(samples.max(1)).map(|s| s[0]).collect()
}
