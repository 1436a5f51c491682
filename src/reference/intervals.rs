//! The shadowed intervals of a ray for a point light, exactly: the one interval in which a ray
//! crosses the convex shadow region of one triangle, and the union (sorted, merged) of several.
//! Shared by the plain loop of [`super::shadowed_intervals`] and [`super::Bvh`]'s query, which
//! import this module and not each other.
//!
//! # The shadow region of a triangle
//! The points shadowed by one triangle (v₀, v₁, v₂) from a point light at s form a convex
//! region: the cone from s through the triangle (three half-spaces bounded by the planes
//! through s and each edge), beyond the triangle's plane (a fourth half-space). Its
//! intersection with a ray is one interval, found by clipping the ray's parameter against the
//! four planes in f64 ([`shadow_interval`]).

use glam::DVec3;

/// The interval of t ∈ [0, `t_end`] in which o + t·d (d unit) lies in the shadow region of
/// `tri` for a point light at `light`, if it has positive length.
///
/// The region is {s + λ·(p − s) : p in the triangle, λ > 1}, the intersection of four
/// half-spaces. With a = v₀ − s, b = v₁ − s, c = v₂ − s and det = a·(b × c) (the light's signed
/// distance from the triangle's plane, times twice the area):
/// - for each edge, cyclically (a, b), (b, c), (c, a): sign(det)·(a × b)·(q − s) ≥ 0 (the side
///   of the plane through s and the edge that holds the opposite vertex, since (a × b)·c = det);
/// - sign(det)·n·(q − v₀) > 0 with n = (v₁ − v₀) × (v₂ − v₀) (the far side of the triangle's
///   plane: n·(s − v₀) = −det).
///
/// Each is linear in t, α·t + β₀ ≥ 0, and clips [0, t_end] from one side, or (α = 0) keeps or
/// empties it: no division by zero, no NaN. A degenerate triangle, or one whose plane holds the
/// light (|det| ≤ 1e-12·|n|·max(|a|, |b|, |c|)), casts a shadow of measure zero: `None`.
pub(super) fn shadow_interval(
    tri: &[DVec3; 3],
    light: DVec3,
    o: DVec3,
    d: DVec3,
    t_end: f64,
) -> Option<(f64, f64)> {
    let [a, b, c] = tri.map(|v| v - light);
    let n = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
    let det = a.dot(b.cross(c));
    let n_len = n.length();
    let reach = a.length().max(b.length()).max(c.length());
    // Written so that NaN (from overflow at absurd coordinates) also gives `None`.
    let solid = n_len > 0.0 && det.abs() > 1e-12 * n_len * reach;
    if !solid {
        return None;
    }
    let sign = det.signum();
    // (plane normal m, a point on the plane, both relative to the light): inside ⇔
    // sign·m·(q − p) ≥ 0.
    let planes = [
        (a.cross(b), DVec3::ZERO),
        (b.cross(c), DVec3::ZERO),
        (c.cross(a), DVec3::ZERO),
        (n, a),
    ];
    clip_to_half_spaces(o - light, d, t_end, planes.map(|(m, p)| (sign * m, p)))
}

/// The part of t ∈ [0, `t_end`] in which o + t·d lies in every half-space m·(q − p) ≥ 0 of
/// `planes` (m, p), if it has positive length. Each half-space is linear in t, α·t + β₀ ≥ 0,
/// and clips the interval from one side, or (α = 0) keeps or empties it: no division by zero;
/// a NaN gives `None`. Shared by the point light's shadow cones ([`shadow_interval`]) and the
/// sun's shadow prisms (`super::sun`).
pub(super) fn clip_to_half_spaces(
    o: DVec3,
    d: DVec3,
    t_end: f64,
    planes: [(DVec3, DVec3); 4],
) -> Option<(f64, f64)> {
    let (mut lo, mut hi) = (0.0f64, t_end);
    for (m, p) in planes {
        let alpha = m.dot(d);
        let beta0 = m.dot(o - p);
        if alpha.is_nan() || beta0.is_nan() {
            return None;
        }
        if alpha > 0.0 {
            lo = lo.max(-beta0 / alpha);
        } else if alpha < 0.0 {
            hi = hi.min(-beta0 / alpha);
        } else if beta0 < 0.0 {
            return None;
        }
        if lo >= hi {
            return None;
        }
    }
    Some((lo, hi))
}

/// Sorts intervals and merges those that overlap or touch. The result depends only on the set
/// of input intervals, not on their order.
pub(super) fn merge_intervals(mut intervals: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    intervals.sort_by(|p, q| p.0.total_cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(intervals.len());
    for (a, b) in intervals {
        match out.last_mut() {
            Some(last) if a <= last.1 => last.1 = last.1.max(b),
            _ => out.push((a, b)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_triangle_shadows_the_part_behind_it() {
        // Light at the origin, triangle in the plane z = 1 around the z axis; a ray along x at
        // z = 2 is shadowed where |x| ≤ twice the triangle's half-width there.
        let tri = [
            DVec3::new(-1.0, -1.0, 1.0),
            DVec3::new(1.0, -1.0, 1.0),
            DVec3::new(0.0, 1.0, 1.0),
        ];
        let o = DVec3::new(-5.0, 0.0, 2.0);
        let iv = shadow_interval(&tri, DVec3::ZERO, o, DVec3::X, 10.0).unwrap();
        // At y = 0 the triangle spans |x| ≤ 0.5; projected to z = 2, |x| ≤ 1.
        assert!(
            (iv.0 - 4.0).abs() < 1e-12 && (iv.1 - 6.0).abs() < 1e-12,
            "{iv:?}"
        );
        // The same ray on the light's side of the plane is lit; a ray in the light's plane too.
        let front = DVec3::new(-5.0, 0.0, 0.5);
        assert_eq!(
            shadow_interval(&tri, DVec3::ZERO, front, DVec3::X, 10.0),
            None
        );
        let edge_on = [
            DVec3::new(-1.0, 0.0, 1.0),
            DVec3::new(1.0, 0.0, 1.0),
            DVec3::new(0.0, 0.0, 3.0),
        ];
        assert_eq!(
            shadow_interval(&edge_on, DVec3::ZERO, o, DVec3::X, 10.0),
            None
        );
        // Winding does not matter.
        let flipped = [tri[0], tri[2], tri[1]];
        assert_eq!(
            shadow_interval(&flipped, DVec3::ZERO, o, DVec3::X, 10.0),
            Some(iv)
        );
    }

    #[test]
    fn merging_is_order_independent() {
        let a = vec![(3.0, 4.0), (0.5, 1.0), (1.0, 2.0), (3.5, 3.6), (5.0, 6.0)];
        let mut b = a.clone();
        b.reverse();
        let m = merge_intervals(a);
        assert_eq!(m, vec![(0.5, 2.0), (3.0, 4.0), (5.0, 6.0)]);
        assert_eq!(merge_intervals(b), m);
    }
}
