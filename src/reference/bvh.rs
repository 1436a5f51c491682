//! A bounding volume hierarchy over world-space triangles, for the exact ray casts of the
//! volumetric-shadow reference: nearest hits (Möller–Trumbore in f64, both faces) and the query
//! for every triangle that can shadow part of a ray segment.
//!
//! Built once per scene by a full-sweep surface-area heuristic over the triangles' centroids.
//! Boxes are padded by a relative 1e-9, so culling is conservative: the decisions are always
//! made by the exact per-triangle tests, never by a box.

use super::intervals::{merge_intervals, shadow_interval};
use glam::{DVec3, Vec3};

/// Triangles per leaf.
const LEAF_SIZE: usize = 4;

/// One node: a leaf holds `count > 0` triangles from `start`; an interior node (`count == 0`)
/// has its left child at the next index and its right child at `start`.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: DVec3,
    max: DVec3,
    start: u32,
    count: u32,
}

/// A bounding volume hierarchy over world-space triangles (stored in f64, in leaf order).
///
/// Triangles with a non-finite vertex are dropped at construction; degenerate (zero-area)
/// triangles are kept, and never hit anything.
#[derive(Clone, Debug)]
pub struct Bvh {
    triangles: Vec<[DVec3; 3]>,
    nodes: Vec<Node>,
}

/// A triangle being sorted into the tree, with its bounds and centroid.
struct Item {
    tri: [DVec3; 3],
    min: DVec3,
    max: DVec3,
    centroid: DVec3,
}

fn half_area(min: DVec3, max: DVec3) -> f64 {
    let e = (max - min).max(DVec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// Builds the hierarchy over `triangles` (world space).
    pub fn new(triangles: &[[Vec3; 3]]) -> Bvh {
        let mut items: Vec<Item> = triangles
            .iter()
            .filter(|t| t.iter().all(|v| v.is_finite()))
            .map(|t| {
                let tri = t.map(|v| v.as_dvec3());
                let min = tri[0].min(tri[1]).min(tri[2]);
                let max = tri[0].max(tri[1]).max(tri[2]);
                // Pad so rounding in the slab and plane tests never culls an exact hit.
                let pad = 1e-9
                    * (max - min)
                        .length()
                        .max(min.abs().max(max.abs()).max_element())
                    + 1e-300;
                Item {
                    tri,
                    min: min - pad,
                    max: max + pad,
                    centroid: (tri[0] + tri[1] + tri[2]) / 3.0,
                }
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * items.len() / LEAF_SIZE + 1);
        if !items.is_empty() {
            build(&mut items, 0, &mut nodes);
        }
        Bvh {
            triangles: items.into_iter().map(|it| it.tri).collect(),
            nodes,
        }
    }

    /// Number of triangles held (those with finite vertices).
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Whether the hierarchy holds no triangle.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The distance to the nearest triangle (either face) along the ray origin + t·dir̂ with
    /// dir̂ = `dir` normalised, for t in (0, `t_max`]; `None` if there is none (or the ray is
    /// not finite, or `dir` is zero). Exact Möller–Trumbore in f64; edges and vertices count.
    pub fn first_hit(&self, origin: Vec3, dir: Vec3, t_max: f32) -> Option<f32> {
        let (o, d) = unit_ray(origin, dir)?;
        self.first_hit_f64(o, d, f64::from(t_max)).map(|t| t as f32)
    }

    /// The shadowed part of the segment origin + t·dir̂, t ∈ [0, `t_end`], for a point light at
    /// `light`: exactly [`shadowed_intervals`](super::shadowed_intervals) over this hierarchy's
    /// triangles, but visiting only the triangles that can meet the triangle (light, origin,
    /// origin + t_end·dir̂) — the union of the segments from the ray's points to the light.
    pub fn shadowed_intervals(
        &self,
        light: Vec3,
        origin: Vec3,
        dir: Vec3,
        t_end: f64,
    ) -> Vec<(f64, f64)> {
        match unit_ray(origin, dir) {
            Some((o, d)) if light.is_finite() => {
                self.shadowed_intervals_f64(light.as_dvec3(), o, d, t_end)
            }
            _ => Vec::new(),
        }
    }

    /// [`Bvh::first_hit`] in f64, for a unit `d`.
    pub(crate) fn first_hit_f64(&self, o: DVec3, d: DVec3, t_max: f64) -> Option<f64> {
        if self.nodes.is_empty() || t_max.is_nan() || t_max <= 0.0 {
            return None;
        }
        let inv = d.recip();
        let mut best = t_max;
        let mut found = false;
        let mut stack: Vec<(u32, f64)> = Vec::with_capacity(64);
        if let Some(t) = ray_box(o, d, inv, &self.nodes[0], best) {
            stack.push((0, t));
        }
        while let Some((index, t_near)) = stack.pop() {
            if t_near > best {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                for tri in &self.triangles[range] {
                    if let Some(t) = moller_trumbore(o, d, tri)
                        && t > 0.0
                        && t <= best
                    {
                        best = t;
                        found = true;
                    }
                }
                continue;
            }
            let (l, r) = (index + 1, node.start);
            let hl = ray_box(o, d, inv, &self.nodes[l as usize], best);
            let hr = ray_box(o, d, inv, &self.nodes[r as usize], best);
            // Push the farther child first, so the nearer one is visited first.
            match (hl, hr) {
                (Some(a), Some(b)) if a <= b => {
                    stack.push((r, b));
                    stack.push((l, a));
                }
                (Some(a), Some(b)) => {
                    stack.push((l, a));
                    stack.push((r, b));
                }
                (Some(a), None) => stack.push((l, a)),
                (None, Some(b)) => stack.push((r, b)),
                (None, None) => {}
            }
        }
        found.then_some(best)
    }

    /// [`Bvh::shadowed_intervals`] in f64, for a unit `d`.
    pub(crate) fn shadowed_intervals_f64(
        &self,
        light: DVec3,
        o: DVec3,
        d: DVec3,
        t_end: f64,
    ) -> Vec<(f64, f64)> {
        let mut out = Vec::new();
        if self.nodes.is_empty() || !t_end.is_finite() || t_end <= 0.0 {
            return out;
        }
        // The triangle swept by the segments from the ray's points to the light.
        let e = o + t_end * d;
        let wedge_min = light.min(o).min(e);
        let wedge_max = light.max(o).max(e);
        let normal = (o - light).cross(e - light);
        let mut stack: Vec<u32> = Vec::with_capacity(64);
        stack.push(0);
        while let Some(index) = stack.pop() {
            let node = &self.nodes[index as usize];
            if node.min.cmpgt(wedge_max).any() || node.max.cmplt(wedge_min).any() {
                continue;
            }
            // Does the box straddle the plane of the wedge? (With the light on the ray's line
            // the normal is zero and every box passes.)
            let c = 0.5 * (node.min + node.max);
            let half = 0.5 * (node.max - node.min);
            let dist = normal.dot(c - light);
            let r = normal.abs().dot(half);
            let pad = 1e-9 * normal.length() * (half.length() + (c - light).length());
            if dist.abs() > r + pad {
                continue;
            }
            if node.count > 0 {
                let range = node.start as usize..(node.start + node.count) as usize;
                out.extend(
                    self.triangles[range]
                        .iter()
                        .filter_map(|tri| shadow_interval(tri, light, o, d, t_end)),
                );
            } else {
                stack.push(node.start);
                stack.push(index + 1);
            }
        }
        merge_intervals(out)
    }
}

/// Builds the subtree over `items` (whose first triangle goes to `offset` in leaf order) and
/// returns its node index.
fn build(items: &mut [Item], offset: usize, nodes: &mut Vec<Node>) -> u32 {
    let (min, max) = items.iter().fold(
        (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
        |(lo, hi), it| (lo.min(it.min), hi.max(it.max)),
    );
    let index = nodes.len() as u32;
    nodes.push(Node {
        min,
        max,
        start: offset as u32,
        count: items.len() as u32,
    });
    if items.len() <= LEAF_SIZE {
        return index;
    }
    // Full sweep: for each axis, sort by centroid and try every split position.
    let n = items.len();
    let mut best = (f64::INFINITY, 0usize, n / 2);
    let mut right_area = vec![0.0; n];
    for axis in 0..3 {
        items.sort_by(|p, q| p.centroid[axis].total_cmp(&q.centroid[axis]));
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for i in (1..n).rev() {
            lo = lo.min(items[i].min);
            hi = hi.max(items[i].max);
            right_area[i] = half_area(lo, hi);
        }
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for i in 1..n {
            lo = lo.min(items[i - 1].min);
            hi = hi.max(items[i - 1].max);
            let cost = half_area(lo, hi) * i as f64 + right_area[i] * (n - i) as f64;
            if cost < best.0 {
                best = (cost, axis, i);
            }
        }
    }
    let (_, axis, split) = best;
    items.sort_by(|p, q| p.centroid[axis].total_cmp(&q.centroid[axis]));
    let (left, right) = items.split_at_mut(split);
    build(left, offset, nodes);
    let r = build(right, offset + split, nodes);
    nodes[index as usize].count = 0;
    nodes[index as usize].start = r;
    index
}

/// The ray as f64 origin and unit direction, if it is finite and the direction is non-zero.
pub(crate) fn unit_ray(origin: Vec3, dir: Vec3) -> Option<(DVec3, DVec3)> {
    let d = dir.as_dvec3();
    let len = d.length();
    (origin.is_finite() && len > 0.0 && len.is_finite()).then(|| (origin.as_dvec3(), d / len))
}

/// The entry distance of the ray into the node's box, clipped to [0, `t_max`], if it enters.
fn ray_box(o: DVec3, d: DVec3, inv: DVec3, node: &Node, t_max: f64) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, t_max);
    for k in 0..3 {
        if d[k] == 0.0 {
            // Parallel to this slab: inside it or never.
            if o[k] < node.min[k] || o[k] > node.max[k] {
                return None;
            }
            continue;
        }
        let a = (node.min[k] - o[k]) * inv[k];
        let b = (node.max[k] - o[k]) * inv[k];
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
        if t0 > t1 {
            return None;
        }
    }
    Some(t0)
}

/// The ray parameter t of the intersection of o + t·d with the closed triangle (either face),
/// by Möller–Trumbore in f64; `None` when the ray misses it or is parallel to its plane (or the
/// triangle is degenerate). t may be negative: callers check the range they need.
pub(crate) fn moller_trumbore(o: DVec3, d: DVec3, tri: &[DVec3; 3]) -> Option<f64> {
    let e1 = tri[1] - tri[0];
    let e2 = tri[2] - tri[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri[0];
    let u = s.dot(p) * inv;
    // Written so that NaN fails every test.
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = e2.dot(q) * inv;
    t.is_finite().then_some(t)
}
