//! Meshes for the environment-light pass: positions, normals and UVs.

use crate::Error;
use crate::scene::Mesh;
use glam::{Mat4, Vec2, Vec3};
use std::f32::consts::PI;

/// One vertex: 32 bytes, the layout of the pass's vertex buffers.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct EnvVertex {
    /// Model-space position.
    pub position: [f32; 3],
    /// Model-space unit normal.
    pub normal: [f32; 3],
    /// Texture coordinate (materials' textures; v = 0 is the top row).
    pub uv: [f32; 2],
}

/// An indexed triangle mesh with normals and UVs.
///
/// Visibility is computed **per vertex** and interpolated, so a receiver needs vertices where
/// its shadows change: the constructors here take a subdivision count.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvMesh {
    vertices: Vec<EnvVertex>,
    indices: Vec<u32>,
    convex: bool,
}

/// Above this many vertex × triangle tests, [`EnvMesh::new`] assumes a mesh is not convex.
const CONVEXITY_BUDGET: usize = 20_000_000;

impl EnvMesh {
    /// A mesh from vertices and a triangle list. Normals are normalised here.
    ///
    /// Errors: no triangles, an index count that is not a multiple of 3, an index out of range,
    /// a non-finite value or a zero normal.
    pub fn new(mut vertices: Vec<EnvVertex>, indices: Vec<u32>) -> Result<EnvMesh, Error> {
        let bad = |reason: String| Error::InvalidArgument {
            name: "mesh",
            reason,
        };
        if indices.is_empty() || !indices.len().is_multiple_of(3) {
            return Err(bad(format!(
                "need a non-empty triangle list, got {} indices",
                indices.len()
            )));
        }
        if let Some(i) = indices.iter().find(|&&i| i as usize >= vertices.len()) {
            return Err(bad(format!(
                "index {i} out of range ({} vertices)",
                vertices.len()
            )));
        }
        for v in &mut vertices {
            let n = Vec3::from(v.normal);
            let ok = Vec3::from(v.position).is_finite()
                && Vec2::from(v.uv).is_finite()
                && n.is_finite()
                && n.length() > 0.0;
            if !ok {
                return Err(bad(format!("vertex not finite or zero normal: {v:?}")));
            }
            v.normal = n.normalize().into();
        }
        let mut mesh = EnvMesh {
            vertices,
            indices,
            convex: false,
        };
        mesh.convex = mesh.compute_convex();
        Ok(mesh)
    }

    /// Every vertex lies on or behind the plane of every triangle (within 10⁻⁵ of the size):
    /// then the mesh cannot shadow itself above any vertex's horizon.
    fn compute_convex(&self) -> bool {
        if self.vertices.len() * self.triangle_count() > CONVEXITY_BUDGET {
            return false;
        }
        let (lo, hi) = self.bounds();
        let tol = 1e-5 * (hi - lo).length().max(f32::MIN_POSITIVE);
        self.indices.chunks_exact(3).all(|t| {
            let [a, b, c] = [0, 1, 2].map(|k| Vec3::from(self.vertices[t[k] as usize].position));
            let n = (b - a).cross(c - a);
            if n.length() == 0.0 {
                return true;
            }
            let n = n.normalize();
            // Outward: the triangle's normal agrees with its vertex normals.
            let vn: Vec3 = [0, 1, 2]
                .map(|k| Vec3::from(self.vertices[t[k] as usize].normal))
                .iter()
                .sum();
            let n = if n.dot(vn) < 0.0 { -n } else { n };
            self.vertices
                .iter()
                .all(|v| n.dot(Vec3::from(v.position) - a) <= tol)
        })
    }

    /// One degenerate triangle at the origin: what a removed mesh's slot holds on the GPU.
    pub(crate) fn placeholder() -> EnvMesh {
        let v = EnvVertex {
            normal: [0.0, 1.0, 0.0],
            ..Default::default()
        };
        EnvMesh {
            vertices: vec![v; 3],
            indices: vec![0, 1, 2],
            convex: true,
        }
    }

    /// The vertices.
    pub fn vertices(&self) -> &[EnvVertex] {
        &self.vertices
    }

    /// The triangle list.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// The number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Whether the mesh is convex (and so never shadows itself; see [`EnvMesh::new`]). A flat
    /// mesh is convex. Meshes too large to test cheaply count as not convex.
    pub fn is_convex(&self) -> bool {
        self.convex
    }

    /// The model-space bounding box (min, max).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.vertices.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(v.position.into()), hi.max(v.position.into())),
        )
    }

    /// The triangles transformed to the world.
    pub fn world_triangles(&self, transform: &Mat4) -> Vec<[Vec3; 3]> {
        self.indices
            .chunks_exact(3)
            .map(|t| {
                [0, 1, 2].map(|k| {
                    transform.transform_point3(Vec3::from(self.vertices[t[k] as usize].position))
                })
            })
            .collect()
    }

    /// A flat-shaded copy of a [`Mesh`]: three vertices per triangle with its face normal, UV 0.
    pub fn from_mesh_flat(mesh: &Mesh) -> EnvMesh {
        let mut vertices = Vec::with_capacity(mesh.indices().len());
        for t in mesh.indices().chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| mesh.positions()[t[k] as usize]);
            let n = (b - a).cross(c - a).normalize_or(Vec3::Y);
            for p in [a, b, c] {
                vertices.push(EnvVertex {
                    position: p.into(),
                    normal: n.into(),
                    uv: [0.0; 2],
                });
            }
        }
        let indices = (0..vertices.len() as u32).collect();
        EnvMesh::new(vertices, indices)
            .unwrap_or_else(|_| EnvMesh::grid(Vec3::ZERO, Vec3::X, Vec3::Z, 1))
    }

    /// A parallelogram centred at `center` spanning ±`u` and ±`v`, facing u × v, split into
    /// `subdivisions`² quads; UVs run over \[0, 1\]² (u along `u`, v against `v`).
    pub fn grid(center: Vec3, u: Vec3, v: Vec3, subdivisions: u32) -> EnvMesh {
        let mut out = Builder::default();
        out.grid(center, u, v, subdivisions.max(1));
        out.finish()
    }

    /// A square of half size `half_size` through `center` facing `normal`, subdivided.
    pub fn plane(center: Vec3, normal: Vec3, half_size: f32, subdivisions: u32) -> EnvMesh {
        let n = normal.normalize_or(Vec3::Y);
        let t = n.any_orthonormal_vector();
        let b = n.cross(t);
        EnvMesh::grid(center, t * half_size, b * half_size, subdivisions)
    }

    /// An axis-aligned box with flat faces, each subdivided into `subdivisions`² quads; each
    /// face's UVs cover \[0, 1\]².
    pub fn cuboid(min: Vec3, max: Vec3, subdivisions: u32) -> EnvMesh {
        let c = 0.5 * (min + max);
        let h = 0.5 * (max - min);
        let mut out = Builder::default();
        let s = subdivisions.max(1);
        for (axis, sign) in [
            (0, 1.0),
            (0, -1.0),
            (1, 1.0),
            (1, -1.0),
            (2, 1.0),
            (2, -1.0),
        ] {
            let mut n = Vec3::ZERO;
            n[axis] = sign;
            let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut u = Vec3::ZERO;
            let mut v = Vec3::ZERO;
            u[a1] = h[a1];
            v[a2] = h[a2];
            // Orient so that u × v points along n.
            if u.cross(v).dot(n) < 0.0 {
                std::mem::swap(&mut u, &mut v);
            }
            out.grid(c + n * h[axis], u, v, s);
        }
        out.finish()
    }

    /// A UV sphere with smooth normals: `segments` around, `rings` from pole to pole; u = φ/2π,
    /// v = θ/π from the +y pole (the seam is duplicated).
    pub fn sphere(center: Vec3, radius: f32, segments: u32, rings: u32) -> EnvMesh {
        let (segments, rings) = (segments.max(3), rings.max(2));
        let mut vertices = Vec::new();
        for r in 0..=rings {
            let theta = PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let phi = 2.0 * PI * s as f32 / segments as f32;
                let n = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                );
                vertices.push(EnvVertex {
                    position: (center + radius * n).into(),
                    normal: n.into(),
                    uv: [s as f32 / segments as f32, r as f32 / rings as f32],
                });
            }
        }
        let row = segments + 1;
        let mut indices = Vec::new();
        for r in 0..rings {
            for s in 0..segments {
                let (a, b, c, d) = (
                    r * row + s,
                    r * row + s + 1,
                    (r + 1) * row + s,
                    (r + 1) * row + s + 1,
                );
                if r > 0 {
                    indices.extend([a, c, b]);
                }
                if r + 1 < rings {
                    indices.extend([b, c, d]);
                }
            }
        }
        EnvMesh::new(vertices, indices)
            .unwrap_or_else(|_| EnvMesh::grid(center, Vec3::X, Vec3::Z, 1))
    }
}

#[derive(Default)]
struct Builder {
    vertices: Vec<EnvVertex>,
    indices: Vec<u32>,
}

impl Builder {
    fn grid(&mut self, center: Vec3, u: Vec3, v: Vec3, s: u32) {
        let n = u.cross(v).normalize_or(Vec3::Y);
        let base = self.vertices.len() as u32;
        for j in 0..=s {
            for i in 0..=s {
                let (fu, fv) = (i as f32 / s as f32, j as f32 / s as f32);
                let p = center + u * (2.0 * fu - 1.0) + v * (2.0 * fv - 1.0);
                self.vertices.push(EnvVertex {
                    position: p.into(),
                    normal: n.into(),
                    uv: [fu, 1.0 - fv],
                });
            }
        }
        let row = s + 1;
        for j in 0..s {
            for i in 0..s {
                let a = base + j * row + i;
                self.indices
                    .extend([a, a + 1, a + row + 1, a, a + row + 1, a + row]);
            }
        }
    }

    fn finish(self) -> EnvMesh {
        let mut mesh = EnvMesh {
            vertices: self.vertices,
            indices: self.indices,
            convex: false,
        };
        mesh.convex = mesh.compute_convex();
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constructors_give_outward_normals_and_convexity() {
        let b = EnvMesh::cuboid(Vec3::ZERO, Vec3::new(1.0, 2.0, 3.0), 3);
        assert_eq!(b.triangle_count(), 6 * 9 * 2);
        assert!(b.is_convex());
        for t in b.indices().chunks_exact(3) {
            let [p0, p1, p2] = [0, 1, 2].map(|k| Vec3::from(b.vertices()[t[k] as usize].position));
            let n = Vec3::from(b.vertices()[t[0] as usize].normal);
            assert!(
                (p1 - p0).cross(p2 - p0).dot(n) > 0.0,
                "winding agrees with the normal"
            );
            assert!((p0 - Vec3::new(0.5, 1.0, 1.5)).dot(n) > 0.0, "outward");
        }
        assert!(EnvMesh::sphere(Vec3::ONE, 2.0, 16, 8).is_convex());
        let plane = EnvMesh::plane(Vec3::ZERO, Vec3::Y, 3.0, 4);
        assert!(plane.is_convex());
        for t in plane.indices().chunks_exact(3) {
            let [p0, p1, p2] =
                [0, 1, 2].map(|k| Vec3::from(plane.vertices()[t[k] as usize].position));
            assert!((p1 - p0).cross(p2 - p0).y > 0.0, "front face up");
            assert_eq!(Vec3::from(plane.vertices()[t[0] as usize].normal), Vec3::Y);
        }
        let crown = EnvMesh::from_mesh_flat(&Mesh::crown(Vec3::ZERO, 1.0, 1.0, 12));
        assert!(!crown.is_convex());
        assert!(
            EnvMesh::new(vec![EnvVertex::default(); 3], vec![0, 1, 2]).is_err(),
            "zero normal"
        );
        assert!(EnvMesh::new(vec![], vec![]).is_err());
    }
}
