//! Indexed triangle meshes in model space, and the shapes the scenes are built from (UV
//! sphere, quad, box, a concave "crown").
//!
//! Pure mathematics: nothing here knows about wgpu.

use crate::Error;
use glam::{Mat4, Vec3};

/// An indexed triangle mesh in its own (model) space.
///
/// Meshes need not be closed or manifold: the passes and the references handle open meshes,
/// boundary edges and edges shared by more than two triangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Mesh {
    positions: Vec<Vec3>,
    indices: Vec<u32>,
}

impl Mesh {
    /// A mesh from positions and a triangle list (three indices per triangle).
    ///
    /// Errors: no triangles, an index count that is not a multiple of 3, an index out of range,
    /// or a non-finite position.
    pub fn new(positions: Vec<Vec3>, indices: Vec<u32>) -> Result<Mesh, Error> {
        if indices.is_empty() || !indices.len().is_multiple_of(3) {
            return Err(Error::InvalidSize(format!(
                "a mesh needs a non-empty triangle list (indices a multiple of 3), got {} indices",
                indices.len()
            )));
        }
        if let Some(&i) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(Error::InvalidArgument {
                name: "indices",
                reason: format!(
                    "index {i} is out of range for {} positions",
                    positions.len()
                ),
            });
        }
        if positions.iter().any(|p| !p.is_finite()) {
            return Err(Error::InvalidArgument {
                name: "positions",
                reason: "every position must be finite".into(),
            });
        }
        Ok(Mesh { positions, indices })
    }

    /// Vertex positions.
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// Triangle list, three indices per triangle.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// The triangles, transformed by `transform`, as world-space vertex triples.
    pub fn world_triangles(&self, transform: &Mat4) -> Vec<[Vec3; 3]> {
        self.indices
            .chunks_exact(3)
            .map(|t| [0, 1, 2].map(|k| transform.transform_point3(self.positions[t[k] as usize])))
            .collect()
    }

    /// A UV sphere (closed, outward-facing, counter-clockwise seen from outside).
    pub fn uv_sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> Mesh {
        let (segments, rings) = (segments.max(3), rings.max(2));
        let mut positions = Vec::new();
        for r in 0..=rings {
            let theta = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                // The seam column repeats column 0 and the poles are exact, so that seam and
                // pole vertices are bit-identical (a closed mesh once welded: no crack).
                let phi = std::f32::consts::TAU * (s % segments) as f32 / segments as f32;
                let dir = if r == 0 {
                    Vec3::Y
                } else if r == rings {
                    Vec3::NEG_Y
                } else {
                    Vec3::new(
                        theta.sin() * phi.cos(),
                        theta.cos(),
                        theta.sin() * phi.sin(),
                    )
                };
                positions.push(center + radius * dir);
            }
        }
        let stride = segments + 1;
        let mut indices = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let a = r * stride + s;
                let b = a + stride;
                if r != 0 {
                    indices.extend_from_slice(&[a, a + 1, b]);
                }
                if r != rings - 1 {
                    indices.extend_from_slice(&[a + 1, b + 1, b]);
                }
            }
        }
        Mesh::new(positions, indices).expect("a UV sphere is a valid mesh")
    }

    /// A square of side `2·half_size` centred at `center`, facing `normal` (an open mesh of two
    /// triangles). Infinite planes of the scene files are tessellated with this.
    pub fn quad(center: Vec3, normal: Vec3, half_size: f32) -> Mesh {
        let n = normal.normalize();
        let t = n.any_orthonormal_vector();
        let b = n.cross(t);
        let positions = vec![
            center + half_size * (-t - b),
            center + half_size * (t - b),
            center + half_size * (t + b),
            center + half_size * (-t + b),
        ];
        Mesh::new(positions, vec![0, 1, 2, 0, 2, 3]).expect("a quad is a valid mesh")
    }

    /// An axis-aligned box (closed, outward-facing).
    pub fn cuboid(min: Vec3, max: Vec3) -> Mesh {
        let c = |x: bool, y: bool, z: bool| {
            Vec3::new(
                if x { max.x } else { min.x },
                if y { max.y } else { min.y },
                if z { max.z } else { min.z },
            )
        };
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        // Each face: four corners, counter-clockwise seen from outside.
        let faces = [
            [
                c(true, false, false),
                c(true, true, false),
                c(true, true, true),
                c(true, false, true),
            ],
            [
                c(false, false, true),
                c(false, true, true),
                c(false, true, false),
                c(false, false, false),
            ],
            [
                c(false, true, false),
                c(false, true, true),
                c(true, true, true),
                c(true, true, false),
            ],
            [
                c(false, false, true),
                c(false, false, false),
                c(true, false, false),
                c(true, false, true),
            ],
            [
                c(true, false, true),
                c(true, true, true),
                c(false, true, true),
                c(false, false, true),
            ],
            [
                c(false, false, false),
                c(false, true, false),
                c(true, true, false),
                c(true, false, false),
            ],
        ];
        for f in faces {
            let base = positions.len() as u32;
            positions.extend_from_slice(&f);
            indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        Mesh::new(positions, indices).expect("a box is a valid mesh")
    }

    /// A concave, self-shadowing open mesh: a "crown" — a ring of `n` upright fins on a
    /// shallow cone, open at top and bottom, of radius `radius` and height `height`.
    pub fn crown(center: Vec3, radius: f32, height: f32, n: u32) -> Mesh {
        let n = n.max(3);
        let mut positions = Vec::new();
        let mut indices = Vec::new();
        for k in 0..n {
            let a0 = std::f32::consts::TAU * k as f32 / n as f32;
            let a1 = std::f32::consts::TAU * (k as f32 + 0.5) / n as f32;
            let rim = |a: f32, r: f32, y: f32| center + Vec3::new(r * a.cos(), y, r * a.sin());
            let base = positions.len() as u32;
            // A zig-zag band: alternate inner and outer radius, so the band folds in and out.
            positions.push(rim(a0, radius, 0.0));
            positions.push(rim(a1, 0.6 * radius, 0.0));
            positions.push(rim(a0, radius, height));
            positions.push(rim(a1, 0.6 * radius, height));
            let next = ((k + 1) % n) * 4;
            indices.extend_from_slice(&[base, base + 1, base + 3, base, base + 3, base + 2]);
            indices.extend_from_slice(&[base + 1, next, next + 2, base + 1, next + 2, base + 3]);
        }
        Mesh::new(positions, indices).expect("a crown is a valid mesh")
    }
}

/// The eight corners of the box (min, max), corner k taking max on axis i where bit i of k is
/// set.
pub(crate) fn box_corners((lo, hi): (Vec3, Vec3)) -> [Vec3; 8] {
    [0, 1, 2, 3, 4, 5, 6, 7].map(|k| {
        Vec3::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        )
    })
}

/// The mesh error of the passes' `insert_buffer_mesh` and `vertices_changed`.
fn buffer_mesh_error(reason: String) -> Error {
    Error::InvalidArgument {
        name: "mesh",
        reason,
    }
}

/// A buffer mesh's indices (both passes' `insert_buffer_mesh`): a non-zero multiple of 3, each
/// below `vertex_count`.
pub(crate) fn check_buffer_indices(indices: &[u32], vertex_count: u32) -> Result<(), Error> {
    if indices.is_empty() || !indices.len().is_multiple_of(3) {
        return Err(buffer_mesh_error(format!(
            "the index count must be a non-zero multiple of 3, got {}",
            indices.len()
        )));
    }
    if let Some(i) = indices.iter().find(|&&i| i >= vertex_count) {
        return Err(buffer_mesh_error(format!(
            "index {i} is out of range for {vertex_count} vertices"
        )));
    }
    Ok(())
}

/// A buffer mesh's model-space bounds (both passes): finite, with min ≤ max on every axis.
pub(crate) fn check_buffer_bounds((lo, hi): (Vec3, Vec3)) -> Result<(), Error> {
    if !(lo.is_finite() && hi.is_finite() && lo.cmple(hi).all()) {
        return Err(buffer_mesh_error(format!(
            "bounds must be finite with min ≤ max, got {lo} .. {hi}"
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn meshes_validate_their_input() {
        assert!(Mesh::new(vec![Vec3::ZERO; 3], vec![0, 1]).is_err());
        assert!(Mesh::new(vec![Vec3::ZERO; 3], vec![0, 1, 3]).is_err());
        assert!(Mesh::new(vec![Vec3::NAN, Vec3::ZERO, Vec3::ONE], vec![0, 1, 2]).is_err());
        assert!(Mesh::new(vec![], vec![]).is_err());
        assert_eq!(
            Mesh::uv_sphere(Vec3::ZERO, 1.0, 16, 8).triangle_count(),
            16 * (2 * 8 - 2)
        );
        assert_eq!(Mesh::cuboid(Vec3::ZERO, Vec3::ONE).triangle_count(), 12);
    }
}
