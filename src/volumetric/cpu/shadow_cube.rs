//! Twin of `shaders/volumetric/shadow_cube.wgsl`: a shadow-map texel, ray-cast from the light
//! through the texel's centre (or, for a directional light, along the light's direction from
//! the texel's centre on the orthographic map's near plane).

use super::raycast::ray_triangle;
use crate::volumetric::geometry::{SHADOW_CLEAR, cube_face_view_proj};
use crate::volumetric::{ShadowFaces, VolumetricUniforms};
use glam::{Mat4, Vec2, Vec3, Vec4};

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

/// Twin of a directional light's orthographic shadow-map face (`shadow_cube.wgsl` with a
/// direction in `axis`): the depth along the light's direction, from the map's near plane, of
/// the nearest world-space triangle on the ray through the centre of texel (x, y), or the
/// clear value 3e38. `faces` and `uniforms` are the pass's ([`ShadowFaces`] face 0 is the
/// map; the uniforms' `light` is its origin and `spot_forward` the light's direction).
pub fn sun_shadow_map_texel(
    faces: &ShadowFaces,
    uniforms: &VolumetricUniforms,
    x: u32,
    y: u32,
    size: u32,
    triangles: &[[Vec3; 3]],
) -> f32 {
    let vp = Mat4::from_cols_array(&faces.view_proj[0]);
    let ndc = Vec2::new(
        2.0 * (x as f32 + 0.5) / size as f32 - 1.0,
        1.0 - 2.0 * (y as f32 + 0.5) / size as f32,
    );
    // NDC z = 1 is the near plane through the origin (reverse-Z).
    let world = vp.inverse() * Vec4::new(ndc.x, ndc.y, 1.0, 1.0);
    let start = world.truncate() / world.w;
    let dir = Vec3::from_array(uniforms.spot_forward);
    let origin = Vec3::from_array(uniforms.light);
    let mut best = f64::INFINITY;
    for t in triangles {
        if let Some(s) = ray_triangle(start, dir, *t)
            && s >= 0.0
        {
            best = best.min(s);
        }
    }
    if best.is_finite() {
        // The start lies on the near plane (to rounding): its own depth is ≈ 0.
        (best + f64::from((start - origin).dot(dir))) as f32
    } else {
        SHADOW_CLEAR
    }
}
