//! Twin of `shaders/volumetric/composite.wgsl`, blend included: the upsampling filters and the
//! composite over the caller's colour.

use super::common::{camera_ray, view_depth_from_depth};
pub use crate::volumetric::plan::CompositeMode;
use crate::volumetric::uniforms::VolumetricUniforms;
use glam::{Vec2, Vec3, Vec4};

fn coarse_load(u: &VolumetricUniforms, scatter: &[[f32; 4]], c: (i32, i32)) -> Vec4 {
    let (w, h) = (u.scattering_size[0] as i32, u.scattering_size[1] as i32);
    let x = c.0.clamp(0, w - 1);
    let y = c.1.clamp(0, h - 1);
    Vec4::from_array(scatter[(y * w + x) as usize])
}

fn nearest_depth_texel(
    u: &VolumetricUniforms,
    scatter: &[[f32; 4]],
    center: (i32, i32),
    t: f32,
) -> Vec3 {
    let mut best = coarse_load(u, scatter, center);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let c = coarse_load(u, scatter, (center.0 + dx, center.1 + dy));
            if (c.w - t).abs() < (best.w - t).abs() {
                best = c;
            }
        }
    }
    best.truncate()
}

/// Twin of `shaders/volumetric/composite.wgsl` including the blend: returns, per full-resolution
/// pixel, `background·T + min(inscatter, OUTPUT_MAX)` in rgb and the background's alpha
/// (`OUTPUT_MAX` = 65504, the Rgba16Float target's largest value).
pub fn composite(
    u: &VolumetricUniforms,
    scene_depth: &[f32],
    scatter: &[[f32; 4]],
    mode: CompositeMode,
    background: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    let (w, h) = (u.width as u32, u.height as u32);
    let s = u.scale;
    let beta = u.beta;
    let output_max = 65504.0f32;
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (_, len) = camera_ray(u, Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            let t = view_depth_from_depth(u, scene_depth[(y * w + x) as usize]) * len;
            let c = (Vec2::new(x as f32, y as f32) - Vec2::splat((s / 2.0).floor())) / s;
            let inscatter = match mode {
                CompositeMode::Attenuate => Vec3::ZERO,
                CompositeMode::Direct => {
                    Vec4::from_array(scatter[(y * u.scattering_size[0] + x) as usize]).truncate()
                }
                CompositeMode::Tent => {
                    let base = c.floor();
                    let f = c - base;
                    let threshold = u.depth_threshold * t;
                    let mut sum = Vec3::ZERO;
                    let mut weight = 0.0;
                    for k in 0..4i32 {
                        let o = (k & 1, k >> 1);
                        let texel =
                            coarse_load(u, scatter, (base.x as i32 + o.0, base.y as i32 + o.1));
                        let wx = if o.0 == 1 { f.x } else { 1.0 - f.x };
                        let wy = if o.1 == 1 { f.y } else { 1.0 - f.y };
                        let wgt = if (texel.w - t).abs() <= threshold {
                            wx * wy
                        } else {
                            0.0
                        };
                        sum += wgt * texel.truncate();
                        weight += wgt;
                    }
                    if weight > 1e-6 {
                        sum / weight
                    } else {
                        nearest_depth_texel(
                            u,
                            scatter,
                            ((c.x + 0.5).floor() as i32, (c.y + 0.5).floor() as i32),
                            t,
                        )
                    }
                }
                CompositeMode::Bilateral => {
                    let center = ((c.x + 0.5).floor() as i32, (c.y + 0.5).floor() as i32);
                    let inv_space =
                        1.0 / (2.0 * u.bilateral_spatial_sigma * u.bilateral_spatial_sigma);
                    let sigma_t = (u.bilateral_depth_sigma * t).max(1e-6);
                    let inv_range = 1.0 / (2.0 * sigma_t * sigma_t);
                    let mut sum = Vec3::ZERO;
                    let mut weight = 0.0;
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let q = (center.0 + dx, center.1 + dy);
                            let texel = coarse_load(u, scatter, q);
                            let d = Vec2::new(q.0 as f32, q.1 as f32) - c;
                            let dt = texel.w - t;
                            let wgt = (-d.dot(d) * inv_space - dt * dt * inv_range).exp();
                            sum += wgt * texel.truncate();
                            weight += wgt;
                        }
                    }
                    if weight > 1e-6 {
                        sum / weight
                    } else {
                        nearest_depth_texel(u, scatter, center, t)
                    }
                }
            };
            let transmittance = (-beta * t).exp();
            let bg = Vec4::from_array(background[(y * w + x) as usize]);
            let rgb = bg.truncate() * transmittance + inscatter.min(Vec3::splat(output_max));
            out.push([rgb.x, rgb.y, rgb.z, bg.w]);
        }
    }
    out
}
