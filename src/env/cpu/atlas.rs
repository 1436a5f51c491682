//! CPU twin of `shaders/env/atlas.wgsl`: a receiver rasterised into its UV atlas, each texel
//! centre a triangle covers holding the world position and the world unit normal there.
//!
//! The shader draws every triangle at its texture coordinates (u → x, v → y, v = 0 the top
//! row) with w = 1, so attributes interpolate linearly in UV: a texel centre
//! c = ((x + ½)/size, (y + ½)/size) inside triangle (a, b, c) with barycentrics (λ₀, λ₁, λ₂)
//! gets p = Σ λ_i·(M·p_i) and n = normalize(Σ λ_i·(N·n_i)), N the inverse transpose of M's 3×3.

use crate::env::EnvMesh;
use glam::{Mat3, Mat4, Vec2, Vec3};

/// One covered atlas texel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AtlasTexel {
    /// World position at the texel centre.
    pub position: Vec3,
    /// World unit normal there.
    pub normal: Vec3,
}

/// The `size`² atlas of `mesh` placed by `model`, row-major, row 0 at v = 0; `None` where no
/// triangle covers the texel centre. A centre on an edge shared by two triangles is given to
/// the later one here, while the GPU's fill rule picks one of the two: compare texels away
/// from the triangles' edges, or with a tolerance (positions are continuous across edges).
pub fn rasterize_atlas(mesh: &EnvMesh, model: Mat4, size: u32) -> Vec<Option<AtlasTexel>> {
    let normal_matrix = Mat3::from_mat4(model).inverse().transpose();
    let vertices = mesh.vertices();
    let s = size as f32;
    let mut out = vec![None; (size * size) as usize];
    for tri in mesh.indices().chunks_exact(3) {
        let v = [0, 1, 2].map(|k| &vertices[tri[k] as usize]);
        let uv = v.map(|x| Vec2::from(x.uv) * s);
        let area = cross(uv[1] - uv[0], uv[2] - uv[0]);
        if area == 0.0 {
            continue;
        }
        let lo = uv[0].min(uv[1]).min(uv[2]);
        let hi = uv[0].max(uv[1]).max(uv[2]);
        let (x0, x1) = (texel_floor(lo.x, size), texel_floor(hi.x, size));
        let (y0, y1) = (texel_floor(lo.y, size), texel_floor(hi.y, size));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                // λ_i: the signed areas opposite each corner over the whole.
                let l0 = cross(uv[1] - c, uv[2] - c) / area;
                let l1 = cross(uv[2] - c, uv[0] - c) / area;
                let l2 = 1.0 - l0 - l1;
                if l0 < 0.0 || l1 < 0.0 || l2 < 0.0 {
                    continue;
                }
                let lambda = [l0, l1, l2];
                let position: Vec3 = (0..3)
                    .map(|k| model.transform_point3(Vec3::from(v[k].position)) * lambda[k])
                    .sum();
                let normal: Vec3 = (0..3)
                    .map(|k| normal_matrix * Vec3::from(v[k].normal) * lambda[k])
                    .sum();
                out[(y * size + x) as usize] = Some(AtlasTexel {
                    position,
                    normal: normal.normalize_or_zero(),
                });
            }
        }
    }
    out
}

/// The 2D cross product a.x·b.y − a.y·b.x (twice the signed area of the triangle 0, a, b).
fn cross(a: Vec2, b: Vec2) -> f32 {
    a.x * b.y - a.y * b.x
}

/// The texel whose centre range holds coordinate `t` (in texels), clamped to the atlas.
fn texel_floor(t: f32, size: u32) -> u32 {
    (t - 0.5).floor().clamp(0.0, size.saturating_sub(1) as f32) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plane_fills_its_atlas_with_an_affine_chart() {
        // EnvMesh::plane maps uv affinely onto the square; every texel centre is covered and
        // the position is affine in the centre's uv.
        let mesh = EnvMesh::plane(Vec3::ZERO, Vec3::Y, 3.0, 2);
        let model = Mat4::from_translation(Vec3::new(1.0, 2.0, 3.0));
        let size = 16;
        let atlas = rasterize_atlas(&mesh, model, size);
        let at = |x: u32, y: u32| atlas[(y * size + x) as usize].expect("covered");
        let (a, b, c) = (at(0, 0), at(15, 0), at(0, 15));
        for y in 0..size {
            for x in 0..size {
                let t = at(x, y);
                let (fx, fy) = (x as f32 / 15.0, y as f32 / 15.0);
                let want =
                    a.position + (b.position - a.position) * fx + (c.position - a.position) * fy;
                assert!((t.position - want).length() < 1e-4, "({x}, {y})");
                assert!((t.normal - Vec3::Y).length() < 1e-5);
                assert!((t.position.y - 2.0).abs() < 1e-5);
            }
        }
        // The texels span the plane: 16 centres over 6 world units.
        assert!(((b.position - a.position).length() - 6.0 * 15.0 / 16.0).abs() < 1e-4);
    }

    #[test]
    fn uncovered_texels_stay_empty() {
        // One triangle over the lower-left half of uv space.
        let vertex = |p: [f32; 3], uv: [f32; 2]| crate::env::EnvVertex {
            position: p,
            normal: [0.0, 0.0, 1.0],
            uv,
        };
        let mesh = EnvMesh::new(
            vec![
                vertex([0.0, 0.0, 0.0], [0.0, 0.0]),
                vertex([1.0, 0.0, 0.0], [1.0, 0.0]),
                vertex([0.0, 1.0, 0.0], [0.0, 1.0]),
            ],
            vec![0, 1, 2],
        )
        .unwrap();
        let size = 8;
        let atlas = rasterize_atlas(&mesh, Mat4::IDENTITY, size);
        for y in 0..size {
            for x in 0..size {
                // Centres on the hypotenuse (x + y = size − 1) are left out of the check.
                let got = atlas[(y * size + x) as usize].is_some();
                if x + y < size - 1 {
                    assert!(got, "({x}, {y}) covered");
                } else if x + y > size - 1 {
                    assert!(!got, "({x}, {y}) empty");
                }
            }
        }
    }
}
