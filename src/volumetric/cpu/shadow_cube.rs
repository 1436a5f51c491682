//! Twin of `shaders/volumetric/shadow_cube.wgsl`: a shadow-map texel, ray-cast from the light
//! through the texel's centre.

use super::raycast::ray_triangle;
use crate::volumetric::geometry::{SHADOW_CLEAR, cube_face_view_proj};
use glam::{Vec2, Vec3, Vec4};

/// Twin of the shadow-map face render (`shaders/volumetric/shadow_cube.wgsl`): the distance
/// from the light to the nearest world-space triangle through the centre of texel (x, y) of
/// face `face`, or the clear value 3e38. `near` is the faces' near plane.
pub fn shadow_map_texel(
    light: Vec3,
    near: f32,
    face: usize,
    x: u32,
    y: u32,
    size: u32,
    triangles: &[[Vec3; 3]],
) -> f32 {
    let vp = cube_face_view_proj(light, face, near);
    let ndc = Vec2::new(
        2.0 * (x as f32 + 0.5) / size as f32 - 1.0,
        1.0 - 2.0 * (y as f32 + 0.5) / size as f32,
    );
    let world = vp.inverse() * Vec4::new(ndc.x, ndc.y, 0.5, 1.0);
    let dir = (world.truncate() / world.w - light).normalize();
    let mut best = f64::INFINITY;
    for t in triangles {
        if let Some(s) = ray_triangle(light, dir, *t)
            && s > f64::from(near)
        {
            best = best.min(s);
        }
    }
    if best.is_finite() {
        best as f32
    } else {
        SHADOW_CLEAR
    }
}
