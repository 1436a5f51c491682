//! Exact ray casting in f64, which stands in for rasterisation in the twins of the two
//! rasterising stages (the shadow map and the shadow-volume depths): the same sample points,
//! hit exactly.

use glam::{DMat4, Vec3, Vec4};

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

/// The ray parameter t where the ray o + t·d meets the triangle of homogeneous vertices `tri`
/// (w = 1 finite, w = 0 a point at infinity), both faces, if any: the solution of
/// a·V0 + b·V1 + c·V2 = (o + t·d, 1) with a, b, c ≥ 0, in f64. For three finite vertices this
/// is the ordinary triangle (a + b + c = 1); a vertex at infinity makes it the infinite wedge
/// that the crossing passes rasterise.
pub(super) fn ray_triangle_homogeneous(o: Vec3, d: Vec3, tri: [Vec4; 3]) -> Option<f64> {
    let [v0, v1, v2] = tri.map(|v| v.as_dvec4());
    let m = DMat4::from_cols(v0, v1, v2, -d.as_dvec3().extend(0.0));
    let det = m.determinant();
    if det.abs() < 1e-300 {
        return None;
    }
    let x = m.inverse() * o.as_dvec3().extend(1.0);
    (x.x >= 0.0 && x.y >= 0.0 && x.z >= 0.0).then_some(x.w)
}
