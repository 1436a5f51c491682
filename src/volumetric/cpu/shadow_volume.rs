//! Twin of `shaders/volumetric/shadow_volume.wgsl`: the nearest and farthest shadow-volume
//! crossing depths of each coarse texel's eye ray, ray-cast against the polygons.

use super::common::camera_ray;
use super::march::sample_pixel;
use super::raycast::ray_triangle;
use crate::volumetric::uniforms::VolumetricUniforms;
use crate::volumetric::volumes::VolumeGeometry;
use glam::{Vec2, Vec3};

/// Twin of the two shadow-volume depth passes: per coarse texel, the reverse-Z depth
/// (near / view depth) of the nearest and of the farthest polygon crossing in front of the near
/// plane, or the clear values 0 and 1 where there is none.
pub fn volume_depths(u: &VolumetricUniforms, geometry: &VolumeGeometry) -> (Vec<f32>, Vec<f32>) {
    let (w, h) = (u.scattering_size[0], u.scattering_size[1]);
    let eye = Vec3::from_array(u.eye);
    let near = u.near;
    let mut nearest = vec![0.0f32; (w * h) as usize];
    let mut farthest = vec![1.0f32; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            let pix = sample_pixel(u, (i, j));
            let (dir, len) = camera_ray(u, Vec2::new(pix.0 as f32 + 0.5, pix.1 as f32 + 0.5));
            for tri in geometry.vertices.chunks_exact(3) {
                if let Some(t) = ray_triangle(eye, dir, [tri[0], tri[1], tri[2]]) {
                    let view_depth = t as f32 / len;
                    if view_depth >= near {
                        let d = near / view_depth;
                        let k = (j * w + i) as usize;
                        nearest[k] = nearest[k].max(d);
                        farthest[k] = farthest[k].min(d);
                    }
                }
            }
        }
    }
    (nearest, farthest)
}
