//! Twin of `shaders/volumetric/common.wgsl`: the camera ray of a full-resolution pixel and the
//! view depth of a depth-buffer value (standard or reverse-Z), as every volumetric shader
//! computes them.

use crate::volumetric::uniforms::VolumetricUniforms;
use glam::{Vec2, Vec3};

/// The unit ray through the continuous full-resolution pixel position `px` (pixel centres at
/// +0.5; row 0 at the top), and the factor by which its length exceeds its view depth.
pub(super) fn camera_ray(u: &VolumetricUniforms, px: Vec2) -> (Vec3, f32) {
    let sx = 2.0 * px.x / u.width - 1.0 + u.ndc_offset[0];
    let sy = 1.0 - 2.0 * px.y / u.height + u.ndc_offset[1];
    let d =
        Vec3::from_array(u.forward) + sx * Vec3::from_array(u.right) + sy * Vec3::from_array(u.up);
    let len = d.length();
    (d / len, len)
}

/// View depth from a depth-buffer value written with the camera's projection: 1 / view depth
/// is linear in it, 1/near at the near value (0 standard, 1 reverse-Z, told by the slope's
/// sign); clamped to `far`.
pub(super) fn view_depth_from_depth(u: &VolumetricUniforms, depth: f32) -> f32 {
    let near_value = if u.inv_depth_slope > 0.0 { 1.0 } else { 0.0 };
    let inv = 1.0 / u.near + u.inv_depth_slope * (depth - near_value);
    if inv <= 1.0 / u.far { u.far } else { 1.0 / inv }
}
