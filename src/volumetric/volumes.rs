//! Stage 2 of the hybrid (Wyman & Ramsey 2008): shadow-volume polygons of the occluders with
//! respect to the point light, built on the CPU.
//!
//! # What the polygons are for
//! The march only needs, per pixel, the nearest and the farthest place where the eye ray crosses
//! the boundary of the shadowed region: everything before the first crossing and after the last
//! one has the light's visibility of the eye's end and the surface's end, and is integrated
//! analytically. So the polygons must satisfy one property: **every boundary point of the union
//! of the occluders' shadows lies on some polygon.** Facing, winding and stencil counts are never
//! used, which is what makes open and non-manifold meshes work.
//!
//! # Construction
//! The shadow of one triangle is the prism between the triangle (near cap) and the three quads
//! that extrude its edges away from the light **to infinity**: each quad has two finite
//! vertices and two vertices at infinity, `(p − light, 0)` in homogeneous coordinates, which the
//! crossing passes' infinite reverse-Z projection rasterises like any other (a point at infinity
//! lands at depth 0). The far cap of such a prism lies at infinity, behind every finite surface,
//! so it is never a crossing in front of one and is not emitted: no planar far cap can cut
//! through the shadow of a triangle that spans a wide angle seen from the light (issue 11's
//! canopy). The union of all prisms is the shadow of the mesh. Inside that union, the quad of an
//! edge shared by exactly two triangles that face the light the same way separates two prisms
//! that lie on opposite sides of it: it is interior and can be dropped. Every other edge — a
//! silhouette (the two faces disagree), a boundary edge (one face), a non-manifold edge (three
//! or more faces) — keeps its quad. A near cap is kept for every triangle. For a closed mesh
//! this is the classic silhouette volume plus front caps; for an open one it is still exact.
//!
//! # Aprons
//! The march reads the shadow map, whose shadow is not the exact one: it reaches up to a texel
//! or two past the exact boundary (the texels' centres, the filter's ramp) or falls short of
//! it. With [`HybridEdges::Aprons`](super::HybridEdges::Aprons) every kept edge quad gets an
//! apron on the side away from its occluder ([`VolumeGeometry::add_instance_with_apron`]): the
//! quad turned outwards about the line through the light along the edge, by 1.5 texels of the
//! map (2.5 with variance shadow maps), and a thin quad joining the two finite edges. With the
//! edge quad they close a wedge, so a ray through it has crossings on both sides and the map's
//! edge is marched; without them ([`HybridEdges::Clipped`](super::HybridEdges::Clipped)) the
//! exact volumes clip the map's shadow. Aprons add polygons but take nothing away, so the
//! property above still holds.
//!
//! # Why on the CPU
//! Silhouette extraction is a pass over the edge list per instance per frame (microseconds for
//! the paper's scenes, milliseconds for 100k triangles), and output size varies with the view
//! of the light, which a compute shader could only handle with atomics and an indirect draw.
//! The edge adjacency is built once per mesh ([`EdgeAdjacency::new`]); vertices are welded by
//! exact position, so seams with duplicated vertices do not turn into boundary edges.

use crate::scene::Mesh;
use glam::{Mat4, Quat, Vec3, Vec4};
use std::collections::HashMap;

/// The undirected edges of a mesh with the triangles adjacent to each (built once per mesh).
#[derive(Clone, Debug)]
pub struct EdgeAdjacency {
    /// (welded vertex a, welded vertex b, triangles using the edge), a < b.
    edges: Vec<(u32, u32, Vec<u32>)>,
    /// Welded vertex index of each triangle corner.
    corners: Vec<[u32; 3]>,
    /// Representative model-space position of each welded vertex.
    welded: Vec<Vec3>,
}

impl EdgeAdjacency {
    /// Welds vertices with bit-identical positions and collects the triangles of every edge.
    pub fn new(mesh: &Mesh) -> EdgeAdjacency {
        let mut map: HashMap<[u32; 3], u32> = HashMap::new();
        let mut welded = Vec::new();
        let remap: Vec<u32> = mesh
            .positions()
            .iter()
            .map(|p| {
                let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
                *map.entry(key).or_insert_with(|| {
                    welded.push(*p);
                    (welded.len() - 1) as u32
                })
            })
            .collect();
        let corners: Vec<[u32; 3]> = mesh
            .indices()
            .chunks_exact(3)
            .map(|t| {
                [
                    remap[t[0] as usize],
                    remap[t[1] as usize],
                    remap[t[2] as usize],
                ]
            })
            .collect();
        let mut edge_map: HashMap<(u32, u32), usize> = HashMap::new();
        let mut edges: Vec<(u32, u32, Vec<u32>)> = Vec::new();
        for (t, c) in corners.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (c[k], c[(k + 1) % 3]);
                if a == b {
                    continue;
                }
                let key = (a.min(b), a.max(b));
                let slot = *edge_map.entry(key).or_insert_with(|| {
                    edges.push((key.0, key.1, Vec::with_capacity(2)));
                    edges.len() - 1
                });
                edges[slot].2.push(t as u32);
            }
        }
        EdgeAdjacency {
            edges,
            corners,
            welded,
        }
    }

    /// Number of undirected edges.
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// Number of edges with other than two adjacent triangles (boundary or non-manifold).
    pub fn open_edge_count(&self) -> usize {
        self.edges.iter().filter(|e| e.2.len() != 2).count()
    }
}

/// Shadow-volume triangles in homogeneous world space, three vertices each, unindexed: finite
/// vertices have w = 1, the extruded ones are directions away from the light with w = 0.
#[derive(Clone, Debug, Default)]
pub struct VolumeGeometry {
    /// Homogeneous world positions, three per triangle.
    pub vertices: Vec<Vec4>,
    /// Quads kept (silhouette, boundary and non-manifold edges).
    pub edge_quads: usize,
    /// Caps (near caps only: the far caps lie at infinity).
    pub caps: usize,
    /// Aprons beside the edge quads ([`VolumeGeometry::add_instance_with_apron`]), two quads
    /// each.
    pub aprons: usize,
}

impl VolumeGeometry {
    /// Appends the shadow-volume polygons of one mesh instance: a near cap for every triangle
    /// and a quad extruded to infinity for every edge that is not interior (see the module
    /// docs). Triangles and edges with a vertex within 1e-6 of the light are skipped (their
    /// shadow is not defined).
    pub fn add_instance(&mut self, adj: &EdgeAdjacency, transform: &Mat4, light: Vec3) {
        self.add_instance_with_apron(adj, transform, light, 0.0);
    }

    /// [`add_instance`](Self::add_instance), and beside every kept edge quad, on the side away
    /// from the occluder, an **apron**: the quad turned outwards by `apron` radians about the
    /// line through the light along the edge, and the thin quad joining the two finite edges,
    /// so that with the edge quad they close a wedge around the outside of the shadow's
    /// boundary. A ray through the wedge crosses its walls on both sides, so its stretch there
    /// lies between its nearest and farthest crossings and is marched. The shadow map's shadow
    /// reaches up to a texel or two beyond the exact boundary (its texels, its filter); without
    /// the apron the hybrid marches only inside the exact shadow, treats that overhang as lit,
    /// and so draws the intersection of the two shadows: too bright along every edge (issue 11).
    /// `0` adds no apron. An edge whose triangles lie on both sides of its plane (non-manifold)
    /// gets one on each side.
    pub fn add_instance_with_apron(
        &mut self,
        adj: &EdgeAdjacency,
        transform: &Mat4,
        light: Vec3,
        apron: f32,
    ) {
        let world: Vec<Vec3> = adj
            .welded
            .iter()
            .map(|p| transform.transform_point3(*p))
            .collect();
        // The direction away from the light, as a point at infinity (w = 0).
        let far: Vec<Option<Vec4>> = world
            .iter()
            .map(|&p| {
                let d = p - light;
                (d.length() > 1e-6).then(|| d.normalize().extend(0.0))
            })
            .collect();
        // +1 / −1: which side of the triangle the light is on; 0 for degenerate triangles.
        let facing: Vec<i8> = adj
            .corners
            .iter()
            .map(|c| {
                let n = (world[c[1] as usize] - world[c[0] as usize])
                    .cross(world[c[2] as usize] - world[c[0] as usize]);
                let s = n.dot(light - world[c[0] as usize]);
                if s > 0.0 {
                    1
                } else if s < 0.0 {
                    -1
                } else {
                    0
                }
            })
            .collect();
        let finite = |i: u32| world[i as usize].extend(1.0);
        for c in &adj.corners {
            if c.iter().any(|&i| far[i as usize].is_none()) {
                continue;
            }
            self.vertices
                .extend_from_slice(&[finite(c[0]), finite(c[1]), finite(c[2])]);
            self.caps += 1;
        }
        for (a, b, tris) in &adj.edges {
            let interior = tris.len() == 2 && {
                let (fa, fb) = (facing[tris[0] as usize], facing[tris[1] as usize]);
                fa == fb && fa != 0
            };
            if interior {
                continue;
            }
            let (Some(fa), Some(fb)) = (far[*a as usize], far[*b as usize]) else {
                continue;
            };
            let (pa, pb) = (finite(*a), finite(*b));
            self.vertices.extend_from_slice(&[pa, pb, fb, pa, fb, fa]);
            self.edge_quads += 1;
            if apron > 0.0 {
                let (wa, wb) = (world[*a as usize], world[*b as usize]);
                // Which sides of the plane through the light and the edge the triangles lie on.
                let n = (wa - light).cross(wb - light);
                let (mut below, mut above) = (false, false);
                for &t in tris {
                    for &c in adj.corners[t as usize]
                        .iter()
                        .filter(|&&c| c != *a && c != *b)
                    {
                        let side = n.dot(world[c as usize] - light);
                        below |= side < 0.0;
                        above |= side > 0.0;
                    }
                }
                let axis = (wb - wa).normalize_or_zero();
                if axis == Vec3::ZERO {
                    continue;
                }
                // Turning by +apron about `axis` moves the edge toward +n.
                let toward_n = axis.cross((wa + wb) * 0.5 - light).dot(n) > 0.0;
                let mut turn = |angle: f32| {
                    let q = Quat::from_axis_angle(axis, angle);
                    let qa = (light + q * (wa - light)).extend(1.0);
                    let qb = (light + q * (wb - light)).extend(1.0);
                    let (ga, gb) = (
                        (q * fa.truncate()).extend(0.0),
                        (q * fb.truncate()).extend(0.0),
                    );
                    self.vertices
                        .extend_from_slice(&[qa, qb, gb, qa, gb, ga, pa, pb, qb, pa, qb, qa]);
                    self.aprons += 1;
                };
                let sign = if toward_n { 1.0 } else { -1.0 };
                // The occluder's side gets none; an edge with triangles on both sides, or on
                // neither (all in the plane), gets one on each.
                let both = above == below;
                if !above || both {
                    turn(sign * apron);
                }
                if !below || both {
                    turn(-sign * apron);
                }
            }
        }
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.vertices.len() / 3
    }

    /// The smallest distance from `p` to the finite part of the polygons: the near caps, and
    /// the segments that the edge quads start from (+∞ when there are none). The quads
    /// themselves reach infinity; this is what the near plane can come close to first only
    /// when `p` sees them edge-on, so it is used only as a hint in the plan.
    pub fn distance_to(&self, p: Vec3) -> f32 {
        self.vertices
            .chunks_exact(3)
            .map(|t| {
                let finite: Vec<Vec3> = t
                    .iter()
                    .filter(|v| v.w != 0.0)
                    .map(|v| v.truncate())
                    .collect();
                match finite[..] {
                    [a, b, c] => (closest_point_on_triangle(p, a, b, c) - p).length(),
                    [a, b] => (closest_point_on_triangle(p, a, b, b) - p).length(),
                    [a] => (a - p).length(),
                    _ => f32::INFINITY,
                }
            })
            .fold(f32::INFINITY, f32::min)
    }
}

/// The point of triangle abc closest to p (Ericson, *Real-Time Collision Detection*, 5.1.5).
pub fn closest_point_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return a + v * ab;
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return a + w * ac;
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return b + w * (c - b);
    }
    let denom = va + vb + vc;
    if denom.abs() < f32::MIN_POSITIVE {
        // Degenerate triangle: the nearest of its corners.
        return [a, b, c]
            .into_iter()
            .min_by(|x, y| {
                (*x - p)
                    .length_squared()
                    .total_cmp(&(*y - p).length_squared())
            })
            .unwrap_or(a);
    }
    let v = vb / denom;
    let w = vc / denom;
    a + ab * v + ac * w
}

/// Whether the open segment from `p` to `light` crosses any world-space triangle of the mesh
/// instances (exact Möller–Trumbore in f64): is `p` in shadow?
pub fn segment_blocked(p: Vec3, light: Vec3, triangles: impl Iterator<Item = [Vec3; 3]>) -> bool {
    let o = p.as_dvec3();
    let dir = light.as_dvec3() - o;
    for t in triangles {
        let [a, b, c] = t.map(|v| v.as_dvec3());
        let e1 = b - a;
        let e2 = c - a;
        let pv = dir.cross(e2);
        let det = e1.dot(pv);
        if det.abs() < 1e-300 {
            continue;
        }
        let inv = 1.0 / det;
        let tv = o - a;
        let u = tv.dot(pv) * inv;
        if !(0.0..=1.0).contains(&u) {
            continue;
        }
        let q = tv.cross(e1);
        let v = dir.dot(q) * inv;
        if v < 0.0 || u + v > 1.0 {
            continue;
        }
        let s = e2.dot(q) * inv;
        if s > 1e-9 && s < 1.0 - 1e-9 {
            return true;
        }
    }
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_closed_sphere_keeps_only_silhouette_quads() {
        let mesh = Mesh::uv_sphere(Vec3::ZERO, 1.0, 24, 12);
        let adj = EdgeAdjacency::new(&mesh);
        // Welding closes the seam and the poles: a closed manifold.
        assert_eq!(adj.open_edge_count(), 0);
        let mut g = VolumeGeometry::default();
        g.add_instance(&adj, &Mat4::IDENTITY, Vec3::new(0.0, 10.0, 0.0));
        assert_eq!(g.caps, mesh.triangle_count());
        // Seen from above, the silhouette is the equator ring of 24 edges (plus a few edges of
        // triangles exactly edge-on to the light).
        assert!(
            g.edge_quads >= 24 && g.edge_quads < 24 * 3,
            "{}",
            g.edge_quads
        );
    }

    #[test]
    fn an_open_quad_keeps_its_boundary() {
        let mesh = Mesh::quad(Vec3::ZERO, Vec3::Y, 1.0);
        let adj = EdgeAdjacency::new(&mesh);
        assert_eq!(adj.edge_count(), 5);
        assert_eq!(adj.open_edge_count(), 4);
        let mut g = VolumeGeometry::default();
        g.add_instance(&adj, &Mat4::IDENTITY, Vec3::new(0.0, 5.0, 0.0));
        assert_eq!(g.edge_quads, 4);
        // Two near caps and four quads; no far cap.
        assert_eq!(g.triangle_count(), 2 + 8);
        // Each quad has two finite vertices and two at infinity, pointing away from the light.
        for quad in g.vertices[6..].chunks_exact(6) {
            assert_eq!(quad.iter().filter(|v| v.w == 0.0).count(), 3);
            for v in quad.iter().filter(|v| v.w == 0.0) {
                assert!((v.truncate().length() - 1.0).abs() < 1e-6 && v.y < 0.0);
            }
        }
    }

    #[test]
    fn aprons_turn_outwards_by_their_angle() {
        let mesh = Mesh::quad(Vec3::ZERO, Vec3::Y, 1.0);
        let adj = EdgeAdjacency::new(&mesh);
        let light = Vec3::new(0.2, 5.0, -0.1);
        let angle = 0.01;
        let mut g = VolumeGeometry::default();
        g.add_instance_with_apron(&adj, &Mat4::IDENTITY, light, angle);
        assert_eq!((g.edge_quads, g.aprons), (4, 4));
        // Two near caps, then per edge: its quad (6 vertices), the turned quad (6) and the
        // quad joining the two finite edges (6).
        assert_eq!(g.vertices.len(), 6 + 4 * 18);
        for edge in g.vertices[6..].chunks_exact(18) {
            let (quad, turned, joint) = (&edge[..6], &edge[6..12], &edge[12..]);
            for (p, q) in [(quad[0], turned[0]), (quad[1], turned[1])] {
                assert!(p.w == 1.0 && q.w == 1.0);
                let (p, q) = (p.truncate(), q.truncate());
                // Turned about the line through the light: the same distance from it.
                assert!(((p - light).length() - (q - light).length()).abs() < 1e-5);
                // Outwards: away from the quad's centre.
                let out = |v: Vec3| Vec3::new(v.x, 0.0, v.z).length();
                assert!(out(q) > out(p), "{p} → {q} turns inwards");
            }
            // The turned quad's plane (through the light) is `angle` from the edge quad's.
            let normal = |a: Vec4, b: Vec4| (a.truncate() - light).cross(b.truncate() - light);
            let dihedral = normal(quad[0], quad[1]).angle_between(normal(turned[0], turned[1]));
            assert!((dihedral - angle).abs() < 1e-4, "{dihedral}");
            // The far vertices are the turned directions, at infinity.
            for v in [turned[2], turned[5]] {
                assert!(v.w == 0.0 && (v.truncate().length() - 1.0).abs() < 1e-5);
            }
            // The joint spans the two finite edges.
            assert_eq!(joint[0], quad[0]);
            assert_eq!(joint[2], turned[1]);
        }
        // No apron at angle 0 (HybridEdges::Clipped).
        let mut plain = VolumeGeometry::default();
        plain.add_instance_with_apron(&adj, &Mat4::IDENTITY, light, 0.0);
        assert_eq!((plain.aprons, plain.vertices.len()), (0, 6 + 4 * 6));
    }

    #[test]
    fn closest_point_and_segment_tests() {
        let (a, b, c) = (Vec3::ZERO, Vec3::X, Vec3::Y);
        let p = closest_point_on_triangle(Vec3::new(0.2, 0.2, 3.0), a, b, c);
        assert!((p - Vec3::new(0.2, 0.2, 0.0)).length() < 1e-6);
        assert_eq!(
            closest_point_on_triangle(Vec3::new(-1.0, -1.0, 0.0), a, b, c),
            a
        );
        assert!(
            (closest_point_on_triangle(Vec3::new(1.0, 1.0, 0.0), a, b, c)
                - Vec3::new(0.5, 0.5, 0.0))
            .length()
                < 1e-6
        );
        let tri = [[a, b, c]];
        assert!(segment_blocked(
            Vec3::new(0.2, 0.2, -1.0),
            Vec3::new(0.2, 0.2, 1.0),
            tri.into_iter()
        ));
        assert!(!segment_blocked(
            Vec3::new(2.0, 2.0, -1.0),
            Vec3::new(2.0, 2.0, 1.0),
            tri.into_iter()
        ));
    }
}
