//! Exact ray casting in f64, which stands in for rasterisation in the twins of the two
//! rasterising stages (the shadow map and the shadow-volume depths): the same sample points,
//! hit exactly.

use glam::Vec3;

/// Möller–Trumbore in f64: the ray parameter of the hit, both faces, if any.
pub(super) fn ray_triangle(o: Vec3, d: Vec3, tri: [Vec3; 3]) -> Option<f64> {
    let (o, d) = (o.as_dvec3(), d.as_dvec3());
    let [a, b, c] = tri.map(|v| v.as_dvec3());
    let e1 = b - a;
    let e2 = c - a;
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let t = o - a;
    let u = t.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = t.cross(e1);
    let v = d.dot(q) * inv;
    if v < 0.0 || u + v > 1.0 {
        return None;
    }
    Some(e2.dot(q) * inv)
}
