//! Twin of `shaders/volumetric/vsm.wgsl`: the variance-shadow-map moments of the distance
//! shadow map.

/// Twin of `build_moments` (`shaders/volumetric/vsm.wgsl`): the first two moments of the
/// normalised distance d = min(stored, range)/range over each texel's 3×3 neighbourhood.
pub fn moments(shadow: &[f32], size: u32, layers: u32, range: f32) -> Vec<[f32; 2]> {
    let n = size as i32;
    let mut out = Vec::with_capacity((size * size * layers) as usize);
    for layer in 0..layers as usize {
        for y in 0..n {
            for x in 0..n {
                let (mut m1, mut m2) = (0.0f32, 0.0f32);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let tx = (x + dx).clamp(0, n - 1) as usize;
                        let ty = (y + dy).clamp(0, n - 1) as usize;
                        let stored = shadow[layer * (n * n) as usize + ty * n as usize + tx];
                        let d = stored.min(range) / range;
                        m1 += d;
                        m2 += d * d;
                    }
                }
                out.push([m1 / 9.0, m2 / 9.0]);
            }
        }
    }
    out
}
