//! Which triangle (and object) a hit of the reference's [`Bvh`] belongs to, its geometric
//! normal and its shading normal.

use super::scene::EnvScene;
use crate::reference::bvh::moller_trumbore;
// Named only in the docs.
#[cfg(doc)]
use crate::reference::bvh::Bvh;
use glam::DVec3;

/// Which triangle (and object) a [`Bvh`] hit belongs to: the [`Bvh`] reports only distances,
/// so the hit is looked up again among the triangles near it. Triangles are grouped into
/// spatial clusters of at most [`CLUSTER_SIZE`] (median splits along the widest axis); the
/// clusters whose padded box holds the hit point are searched by the same f64
/// Möller–Trumbore the [`Bvh`] runs, so the hit triangle reproduces the hit distance bit for
/// bit.
pub(super) struct TriangleLocator {
    /// (triangle, its owner), in cluster order.
    triangles: Vec<([DVec3; 3], Owner)>,
    /// (min, max, range into `triangles`).
    clusters: Vec<(DVec3, DVec3, std::ops::Range<usize>)>,
}

/// A triangle's object index and its vertex normals
/// ([`EnvObject::normals`](super::EnvObject::normals); `None` for a flat triangle).
type Owner = (usize, Option<[DVec3; 3]>);

/// Triangles per [`TriangleLocator`] cluster.
const CLUSTER_SIZE: usize = 16;

impl TriangleLocator {
    pub(super) fn new(scene: &EnvScene) -> TriangleLocator {
        let mut triangles: Vec<([DVec3; 3], Owner)> = scene
            .objects
            .iter()
            .enumerate()
            .flat_map(|(k, o)| {
                o.triangles.iter().enumerate().map(move |(i, t)| {
                    let normals = o.normals.get(i).map(|n| n.map(|v| v.as_dvec3()));
                    (t.map(|v| v.as_dvec3()), (k, normals))
                })
            })
            .filter(|(t, _)| t.iter().all(|v| v.is_finite()))
            .collect();
        let mut clusters = Vec::new();
        Self::split(&mut triangles, 0, &mut clusters);
        TriangleLocator {
            triangles,
            clusters,
        }
    }

    fn split(
        items: &mut [([DVec3; 3], Owner)],
        offset: usize,
        clusters: &mut Vec<(DVec3, DVec3, std::ops::Range<usize>)>,
    ) {
        if items.is_empty() {
            return;
        }
        let (lo, hi) = items.iter().flat_map(|(t, _)| t.iter()).fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), v| (lo.min(*v), hi.max(*v)),
        );
        if items.len() <= CLUSTER_SIZE {
            let pad = 1e-9 * (hi - lo).length().max(lo.abs().max(hi.abs()).max_element()) + 1e-300;
            clusters.push((lo - pad, hi + pad, offset..offset + items.len()));
            return;
        }
        let e = hi - lo;
        let axis = if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        };
        let centroid = |t: &[DVec3; 3]| t[0][axis] + t[1][axis] + t[2][axis];
        let mid = items.len() / 2;
        items.select_nth_unstable_by(mid, |a, b| centroid(&a.0).total_cmp(&centroid(&b.0)));
        let (left, right) = items.split_at_mut(mid);
        Self::split(left, offset, clusters);
        Self::split(right, offset + mid, clusters);
    }

    /// The object, the unit geometric normal (v₁ − v₀) × (v₂ − v₀) and the unit shading
    /// normal of the triangle that the ray o + t·d (d unit) hits at `t`: the triangle whose hit
    /// distance is closest to `t` (equal, for the triangle the [`Bvh`] found), the first in
    /// cluster order on ties. The shading normal is its vertex normals interpolated at the hit
    /// point's barycentric coordinates and turned to the geometric normal's side, or the
    /// geometric normal for a flat triangle (or where the interpolation vanishes).
    pub(super) fn find(&self, o: DVec3, d: DVec3, t: f64) -> Hit {
        let p = o + t * d;
        // (gap to `t`, index) of the closest hit so far.
        let consider = |best: Option<(f64, usize)>, k: usize| match moller_trumbore(
            o,
            d,
            &self.triangles[k].0,
        ) {
            Some(tk) if best.is_none_or(|(g, _)| (tk - t).abs() < g) => Some(((tk - t).abs(), k)),
            _ => best,
        };
        let mut best = self
            .clusters
            .iter()
            .filter(|(lo, hi, _)| p.cmpge(*lo).all() && p.cmple(*hi).all())
            .flat_map(|(_, _, range)| range.clone())
            .fold(None, consider);
        if best.is_none() {
            // Not reached when `t` comes from a Bvh over the same triangles; a backstop.
            best = (0..self.triangles.len()).fold(None, consider);
        }
        let k = best.map_or(0, |(_, k)| k);
        let Some(([a, b, c], (object, normals))) = self.triangles.get(k).copied() else {
            return Hit {
                object: 0,
                geometric: DVec3::Z,
                shading: DVec3::Z,
            };
        };
        let cross = (b - a).cross(c - a);
        let geometric = cross.normalize_or(DVec3::Z);
        let shading = normals
            .and_then(|[na, nb, nc]| {
                // Barycentrics of the hit point from the sub-triangles' areas.
                let area2 = cross.length_squared();
                if area2 <= 0.0 || !area2.is_finite() {
                    return None;
                }
                let wb = (p - a).cross(c - a).dot(cross) / area2;
                let wc = (b - a).cross(p - a).dot(cross) / area2;
                let wa = 1.0 - wb - wc;
                let n = wa * na + wb * nb + wc * nc;
                let n = n.try_normalize()?;
                Some(if n.dot(geometric) < 0.0 { -n } else { n })
            })
            .unwrap_or(geometric);
        Hit {
            object,
            geometric,
            shading,
        }
    }
}

/// What [`TriangleLocator::find`] finds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Hit {
    /// The object's index.
    pub object: usize,
    /// The triangle's unit geometric normal.
    pub geometric: DVec3,
    /// The unit shading normal, on the geometric normal's side.
    pub shading: DVec3,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reference::SplitMix64;
    use crate::reference::bvh::{Bvh, unit_ray};
    use crate::reference::env::EnvObject;
    use crate::scene::EnvironmentMap;
    use crate::scene::{Camera, Material};
    use glam::{Mat3, Vec3};

    #[test]
    fn the_locator_finds_the_triangle_the_bvh_hits() {
        // Many small triangles in two objects; every hit must come back with its own normal, and
        // the second object's (which has vertex normals) with its interpolated shading normal.
        let mut state = SplitMix64::new(17);
        state.next_u64();
        let mut objects = Vec::new();
        for k in 0..2 {
            let mut triangles = Vec::new();
            for _ in 0..300 {
                let c = DVec3::new(state.next_f64(), state.next_f64(), state.next_f64()) * 4.0;
                let v = |s: &mut SplitMix64| {
                    (c + DVec3::new(s.next_f64(), s.next_f64(), s.next_f64()) * 0.5).as_vec3()
                };
                triangles.push([v(&mut state), v(&mut state), v(&mut state)]);
            }
            let normals = if k == 1 {
                let mut n = || {
                    Vec3::new(state.next_f64() as f32, 1.0, state.next_f64() as f32 - 0.5)
                        .normalize()
                };
                (0..triangles.len()).map(|_| [n(), n(), n()]).collect()
            } else {
                Vec::new()
            };
            objects.push(EnvObject {
                triangles,
                normals,
                material: Material::Lambert {
                    albedo: Vec3::splat(0.1 * k as f32),
                },
            });
        }
        let scene = EnvScene {
            camera: Camera {
                eye: Vec3::new(2.0, 2.0, -6.0),
                target: Vec3::splat(2.0),
                up: Vec3::Y,
                fov_y_deg: 60.0,
                near: 0.1,
                far: 100.0,
            },
            environment: EnvironmentMap::constant(4, 2, Vec3::ONE),
            to_world: Mat3::IDENTITY,
            objects,
        };
        let all = scene.all_triangles();
        let bvh = Bvh::new(&all);
        let locator = TriangleLocator::new(&scene);
        let mut hits = 0;
        for j in 0..40 {
            for i in 0..40 {
                let (o, d, t_far) = scene.camera.ray(i, j, 40, 40);
                let (o, d) = unit_ray(o, d).unwrap();
                let Some(t) = bvh.first_hit_f64(o, d, f64::from(t_far)) else {
                    continue;
                };
                hits += 1;
                // Brute force: the nearest triangle, in scene order.
                let (k, _) = all
                    .iter()
                    .enumerate()
                    .filter_map(|(k, tri)| {
                        moller_trumbore(o, d, &tri.map(|v| v.as_dvec3()))
                            .filter(|&tk| tk > 0.0)
                            .map(|tk| (k, tk))
                    })
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .unwrap();
                let [a, b, c] = all[k].map(|v| v.as_dvec3());
                let normal = (b - a).cross(c - a).normalize();
                let hit = locator.find(o, d, t);
                assert_eq!(hit.object, k / 300);
                let found = hit.geometric;
                assert!(found.cross(normal).length() < 1e-9, "{found} vs {normal}");
                let want = if k < 300 {
                    normal
                } else {
                    // p = a + u·(b − a) + v·(c − a), solved by the normal equations.
                    let (e1, e2, q) = (b - a, c - a, o + t * d - a);
                    let (g11, g12, g22) = (e1.dot(e1), e1.dot(e2), e2.dot(e2));
                    let det = g11 * g22 - g12 * g12;
                    let u = (g22 * q.dot(e1) - g12 * q.dot(e2)) / det;
                    let v = (g11 * q.dot(e2) - g12 * q.dot(e1)) / det;
                    let [na, nb, nc] = scene.objects[1].normals[k - 300].map(|n| n.as_dvec3());
                    let n = ((1.0 - u - v) * na + u * nb + v * nc).normalize();
                    if n.dot(normal) < 0.0 { -n } else { n }
                };
                assert!(
                    (hit.shading - want).length() < 1e-6,
                    "{} vs {want}",
                    hit.shading
                );
            }
        }
        assert!(hits > 100, "{hits}");
    }
}
