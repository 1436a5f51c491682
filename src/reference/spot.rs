//! Ground truth for volumetric shadows from a spotlight, with or without a projected colour
//! texture (the seed's second lighting case: Wyman & Ramsey 2008 light the fog with spotlights
//! that project multi-coloured "cookies"). The exact counterpart of [`super::render_inscatter`]
//! for a [`SpotLight`].
//!
//! # The integral
//! A view ray o + x·ω (|ω| = 1) ends at x = t_end (its first surface hit, or the far plane).
//! The spotlight's apex s is a point source whose radiant intensity towards a point p is
//! I(p) = `intensity` × T(uv(p)) × w(θ(p)) inside its square frustum and 0 outside (w the
//! optional [`ConeFalloff`]'s smoothstep of cos θ, θ the angle from the axis; w ≡ 1 without
//! one), with uv(p) the
//! projective texture coordinate of [`SpotLight::texture_uv`] and T the bilinear, edge-clamped
//! lookup of [`LightTexture::sample`] (T ≡ 1 without a texture). With d(x) = |o + x·ω − s|,
//!
//! ```text
//! L = ∫₀^{t_end} V(x) · I(o + x·ω) · β/(4π) · e^(−β·d(x)) / d(x)² · e^(−β·x) dx,
//! ```
//!
//! V the exact visibility of the apex, as for a point light. So the integral runs over the
//! **lit intervals**: the part of [0, t_end] inside the frustum minus the shadowed intervals.
//!
//! # How it is evaluated (nothing is sampled)
//! 1. **Ray end** and **shadowed set** exactly as for a point light at the apex (a [`Bvh`],
//!    Möller–Trumbore, convex per-triangle shadow regions), the shadow query restricted to the
//!    ray's segment inside the frustum.
//! 2. **Frustum interval** ([`frustum_interval`]): the frustum is a convex pyramid, the
//!    intersection of five closed half-spaces through the apex — tan(φ/2)·p_f ∓ p_r ≥ 0,
//!    tan(φ/2)·p_f ∓ p_u ≥ 0 and p_f ≥ 0 in the light's frame — each linear in x, so the ray is
//!    clipped against them in f64 as the shadow regions are.
//! 3. **Untextured**: each lit interval is [`airlight_physical_segment`] times `intensity`: for
//!    a ray wholly inside the frustum the result is bit for bit that of the point light.
//! 4. **Textured** (or with a [`ConeFalloff`]; the texture factor is then 1, or both): along
//!    the ray, u(x) = ½ + p_r(x)/(2·tan(φ/2)·p_f(x)) is a ratio of linear
//!    functions of x (and so is v), monotone where p_f > 0, and the bilinear lookup is smooth
//!    except where u or v crosses a texel-centre line, u = (k + ½)/W or v = (k + ½)/H (the
//!    first and last lines included: the clamp starts there). Each such line is a plane through
//!    the apex, (r − c_k·f)·(p − s) = 0, so its crossing is one linear equation in x, solved
//!    exactly. Between those breakpoints and the graded breakpoints of
//!    [`airlight_physical_segment`] (shared, not copied) the integrand is smooth, and each
//!    channel is integrated by adaptive Gauss–Kronrod quadrature over all of them. A cone
//!    falloff multiplies the integrand by its smoothstep of cos θ = p_f/|p|, smooth except
//!    where the ray crosses the inner or the outer cone (p_f² = cos²α·|p|², a quadratic in x,
//!    solved in f64): those crossings are breakpoints too.
//!
//! # Accuracy and cost
//! Exact up to the quadrature's relative tolerance `rel_tol` (per lit interval, per channel)
//! and the rounding of the f32 scene to f64. The light's frame, tan(φ/2), the texture
//! coordinates and the bilinear weights are computed in f64 from the f32 fields and texels
//! (the GPU and [`SpotLight::texture_uv`] work in f32: their frustum boundary and texel lines
//! agree with these to about 1e-7 relative). A textured lit interval costs at least 15
//! integrand evaluations per channel for each piece between breakpoints — about 40 graded
//! pieces plus one per texel-centre line crossed (at most W + H) — and adaptive bisection on
//! top until the tolerance is met; an untextured one costs what a point light's does. The
//! breakpoints resolve the integrand so well that the first pass usually meets the tolerance:
//! `rel_tol` 1e-10 costs about what 1e-6 does, and the texture's resolution sets the price.
//! Measured (`tests/reference_spot.rs`, 2 busy cores, 128×128, 962 triangles, a 50° spot across
//! the view): 0.05 s untextured, 0.3–0.5 s with a 64² cookie, 1.1–2.2 s with a 256² cookie
//! (about 20–35 s at 512×512).

use super::airlight::{
    MAX_INTERVALS, airlight_physical_segment, diverges, foot_and_height, physical_integrand,
    push_graded_breakpoints,
};
use super::bvh::{Bvh, unit_ray};
use super::volumetric::{
    InscatterImage, ReferenceOptions, check_image_args, check_medium_and_triangles, ray_prologue,
    render_image,
};
use crate::Error;
use crate::quad::integrate_breaks;
use crate::scene::{Camera, ConeFalloff, LightTexture, Medium, SpotLight};
use glam::{DVec3, Vec3};

/// A scene for the spotlight reference: a camera, one spotlight (optionally textured), a
/// homogeneous medium and a triangle soup in world space (the occluders, which also end the
/// view rays).
#[derive(Clone, Debug, PartialEq)]
pub struct SpotScene {
    /// The pinhole camera ([`Camera::ray`] gives each pixel's ray).
    pub camera: Camera,
    /// The spotlight (its apex is the point source whose visibility counts).
    pub light: SpotLight,
    /// The projected texture, or `None` for a uniform spotlight.
    pub texture: Option<LightTexture>,
    /// The medium (scattering = extinction = `beta`).
    pub medium: Medium,
    /// World-space triangles (either face blocks light and ends view rays; may be empty).
    pub triangles: Vec<[Vec3; 3]>,
}

impl SpotScene {
    /// Checks the camera ([`Camera::validate`]) and the light ([`SpotLight::validate`]), that
    /// `beta` is finite and `>= 0`, and that every vertex is finite. (A [`LightTexture`] is valid
    /// by construction.)
    pub fn validate(&self) -> Result<(), Error> {
        self.camera.validate()?;
        self.light.validate()?;
        check_medium_and_triangles(&self.medium, &self.triangles)
    }
}

/// Renders the in-scattered radiance of a spotlit `scene` at `width × height` (see the module
/// docs for the integral): the same image type and pixel and ray conventions as
/// [`super::render_inscatter`], one row at a time on `options.threads` threads, bit-identical
/// for every thread count.
///
/// Errors: an invalid scene ([`SpotScene::validate`]) or options
/// ([`ReferenceOptions::validate`]), or a side outside 1..=16384.
pub fn render_spot_inscatter(
    scene: &SpotScene,
    width: u32,
    height: u32,
    options: &ReferenceOptions,
) -> Result<InscatterImage, Error> {
    scene.validate()?;
    check_image_args(width, height, options)?;
    let bvh = Bvh::new(&scene.triangles);
    render_image(&scene.camera, width, height, options, |o, d, t_far| {
        spot_inscatter_along_ray(scene, &bvh, o, d, t_far, options.rel_tol)
    })
}

/// The in-scattered radiance of a spotlit scene along one ray, and the distance at which the ray
/// ends: its first hit in `bvh` (which must be built from `scene.triangles`) within `t_max`, or
/// `t_max`. The spotlight counterpart of [`super::inscatter_along_ray`], with the same handling
/// of its arguments: `dir` is normalised, `t_max` clamped to [0, f32::MAX] (NaN counts as 0),
/// `rel_tol` clamped to [1e-14, 0.5] (NaN counts as 1e-6); a non-finite ray or a zero `dir`
/// gives (0, 0); β = 0 or a black light give zero radiance without any shadow computation.
/// Only `scene.light`, `scene.texture` and `scene.medium` are read, and the light is not
/// validated here ([`render_spot_inscatter`] does that; a light whose frame is not finite
/// gives zero radiance).
///
/// If the ray passes exactly through the apex into the lit frustum the integral diverges: the
/// radiance is +∞ in each channel whose intensity (times the texture in that direction) is
/// non-zero, and 0 in the others.
pub fn spot_inscatter_along_ray(
    scene: &SpotScene,
    bvh: &Bvh,
    origin: Vec3,
    dir: Vec3,
    t_max: f32,
    rel_tol: f64,
) -> (Vec3, f32) {
    let Some((o, d, t_end, rel_tol)) = ray_prologue(bvh, origin, dir, t_max, rel_tol) else {
        return (Vec3::ZERO, 0.0);
    };
    let beta = f64::from(scene.medium.beta);
    let intensity = scene.light.intensity;
    let dark = (Vec3::ZERO, t_end as f32);
    if !(beta > 0.0 && beta.is_finite()) || intensity == Vec3::ZERO || t_end == 0.0 {
        return dark;
    }
    let Some(frustum) = Frustum::new(&scene.light) else {
        return dark;
    };
    let Some((a, b)) = frustum.clip(o, d, t_end) else {
        return dark;
    };
    let apex = frustum.apex;
    // The shadowed set, queried over the frustum's segment only, shifted back to the ray's
    // parameter (for a ray wholly inside, a = 0 and this is the point light's query).
    let shadows = bvh.shadowed_intervals_f64(apex, o + a * d, d, b - a);
    let mut lit = Vec::with_capacity(shadows.len() + 1);
    let mut x = a;
    for (s0, s1) in shadows {
        let (s0, s1) = (a + s0, a + s1);
        if s0 > x {
            lit.push((x, s0));
        }
        x = x.max(s1);
    }
    if b > x {
        lit.push((x, b));
    }

    let mut sum = DVec3::ZERO;
    match (&scene.texture, scene.light.falloff) {
        (None, None) => {
            let mut s = 0.0;
            for &(x0, x1) in &lit {
                s += airlight_physical_segment(beta, o, d, apex, x0, x1, rel_tol);
            }
            sum = DVec3::splat(s);
        }
        (texture, falloff) => {
            let ray = TexturedRay::new(&frustum, texture.as_ref(), falloff, o, d);
            let mut crossings = ray.texel_line_crossings(a, b);
            crossings.extend(ray.cone_crossings(a, b));
            crossings.sort_by(f64::total_cmp);
            crossings.dedup();
            let (foot, h) = foot_and_height(o, d, apex);
            let mut pts = Vec::with_capacity(64 + crossings.len());
            let mut memo: Vec<(f64, [f64; 3])> = Vec::new();
            for &(x0, x1) in &lit {
                if diverges(beta, foot, h, x0, x1) {
                    // Through the apex: uv is constant on the lit side, so each channel is
                    // ∞ × its texel value there.
                    let mid = 0.5 * (x0 + x1);
                    for c in 0..3 {
                        if ray.sample_rgb(mid)[c] > 0.0 {
                            sum[c] = f64::INFINITY;
                        }
                    }
                    continue;
                }
                pts.clear();
                push_graded_breakpoints(beta, foot, h, x0, x1, &mut pts);
                let lo = crossings.partition_point(|&t| t <= x0);
                let hi = crossings.partition_point(|&t| t < x1);
                pts.extend_from_slice(&crossings[lo..hi]);
                pts.sort_by(f64::total_cmp);
                pts.dedup();
                // The channels are integrated one after the other over the same breakpoints,
                // so their first passes visit the same nodes in the same order: the first
                // channel records g·T(x) for all three, the others replay it while their nodes
                // match (bit for bit) and evaluate afresh from their first refinement on. The
                // values are the same either way; only the work is shared.
                let eval = |x: f64| {
                    let g = physical_integrand(beta, foot, h, x);
                    let t = ray.sample_rgb(x);
                    (x, [g * t[0], g * t[1], g * t[2]])
                };
                memo.clear();
                let mut first = true;
                for c in 0..3 {
                    if intensity[c] == 0.0 {
                        continue;
                    }
                    let q = if first {
                        first = false;
                        let record = |x: f64| {
                            let (x, v) = eval(x);
                            memo.push((x, v));
                            v[c]
                        };
                        integrate_breaks(record, &pts, rel_tol, 0.0, pts.len() + MAX_INTERVALS)
                    } else {
                        let mut cursor = 0;
                        let replay = |x: f64| match memo.get(cursor) {
                            Some(&(mx, v)) if mx.to_bits() == x.to_bits() => {
                                cursor += 1;
                                v[c]
                            }
                            _ => {
                                cursor = usize::MAX;
                                eval(x).1[c]
                            }
                        };
                        integrate_breaks(replay, &pts, rel_tol, 0.0, pts.len() + MAX_INTERVALS)
                    };
                    sum[c] += q.value;
                }
            }
        }
    }
    // A black channel stays 0 even where the integral diverges (no 0·∞).
    let radiance = Vec3::from_array(std::array::from_fn(|c| {
        if intensity[c] == 0.0 {
            0.0
        } else {
            (f64::from(intensity[c]) * sum[c]) as f32
        }
    }));
    (radiance, t_end as f32)
}

/// The part of the segment origin + t·dir̂, t ∈ [0, `t_end`] (dir̂ = `dir` normalised, so t is a
/// distance), inside `light`'s square frustum (closed; see [`SpotLight`]'s conventions), if it
/// has positive length. `t_end` may be +∞.
///
/// Exact in f64: the frustum is the intersection of the five half-spaces
/// tan(φ/2)·p_f − p_r ≥ 0, tan(φ/2)·p_f + p_r ≥ 0, the same with p_u, and p_f ≥ 0 (p_r, p_u, p_f
/// the coordinates of p − apex in the light's frame, computed in f64 from the f32 fields), and
/// the ray is clipped against each as a linear function of t. A ray parallel to a plane keeps
/// or loses the whole segment, by the sign of its offset (no division by zero); a ray through
/// the apex is clipped at the apex. `None` for an invalid light ([`SpotLight::validate`]), a
/// non-finite ray, a zero `dir`, `t_end <= 0` or NaN, or a segment that misses the frustum or
/// only touches it.
pub fn frustum_interval(
    light: &SpotLight,
    origin: Vec3,
    dir: Vec3,
    t_end: f64,
) -> Option<(f64, f64)> {
    if light.validate().is_err() || t_end.is_nan() || t_end <= 0.0 {
        return None;
    }
    let (o, d) = unit_ray(origin, dir)?;
    Frustum::new(light)?.clip(o, d, t_end)
}

/// A spotlight's frustum in f64: the apex, the light's orthonormal frame (right, up, forward,
/// as [`SpotLight::basis`]) and tan(φ/2).
struct Frustum {
    apex: DVec3,
    right: DVec3,
    up: DVec3,
    forward: DVec3,
    tan_half: f64,
}

impl Frustum {
    /// The frustum of `light`, if its frame is finite.
    fn new(light: &SpotLight) -> Option<Frustum> {
        let forward = light.direction.as_dvec3().normalize();
        let right = forward.cross(light.up.as_dvec3()).normalize();
        let up = right.cross(forward);
        let tan_half = (0.5 * f64::from(light.fov_deg).to_radians()).tan();
        let apex = light.position.as_dvec3();
        let finite = apex.is_finite()
            && forward.is_finite()
            && right.is_finite()
            && up.is_finite()
            && tan_half.is_finite()
            && tan_half > 0.0;
        finite.then_some(Frustum {
            apex,
            right,
            up,
            forward,
            tan_half,
        })
    }

    /// The part of o + t·d (d unit), t ∈ [0, t_end], inside the frustum, if of positive length.
    fn clip(&self, o: DVec3, d: DVec3, t_end: f64) -> Option<(f64, f64)> {
        let (t, f) = (self.tan_half, self.forward);
        // Inside ⇔ m·(q − apex) ≥ 0 for each inward normal m.
        let planes = [
            t * f - self.right,
            t * f + self.right,
            t * f - self.up,
            t * f + self.up,
            f,
        ];
        let rel = o - self.apex;
        let (mut lo, mut hi) = (0.0f64, t_end);
        for m in planes {
            // m·(o + t·d − apex) = alpha·t + offset.
            let alpha = m.dot(d);
            let offset = m.dot(rel);
            if alpha.is_nan() || offset.is_nan() {
                return None;
            }
            if alpha > 0.0 {
                lo = lo.max(-offset / alpha);
            } else if alpha < 0.0 {
                hi = hi.min(-offset / alpha);
            } else if offset < 0.0 {
                return None;
            }
            if lo >= hi {
                return None;
            }
        }
        Some((lo, hi))
    }
}

/// A ray's coordinates in a textured spotlight's frame, linear in the ray parameter x:
/// p_r(x) = `r0` + x·`dr`, and so on.
struct TexturedRay<'a> {
    /// `None`: untextured (the texture factor is 1).
    texture: Option<&'a LightTexture>,
    /// The cone falloff's (cos inner, cos outer) in f64, if any.
    falloff: Option<(f64, f64)>,
    tan_half: f64,
    r0: f64,
    u0: f64,
    f0: f64,
    dr: f64,
    du: f64,
    df: f64,
}

impl<'a> TexturedRay<'a> {
    fn new(
        frustum: &Frustum,
        texture: Option<&'a LightTexture>,
        falloff: Option<ConeFalloff>,
        o: DVec3,
        d: DVec3,
    ) -> TexturedRay<'a> {
        let rel = o - frustum.apex;
        TexturedRay {
            texture,
            falloff: falloff.map(|f| {
                (
                    f64::from(f.inner_deg).to_radians().cos(),
                    f64::from(f.outer_deg).to_radians().cos(),
                )
            }),
            tan_half: frustum.tan_half,
            r0: frustum.right.dot(rel),
            u0: frustum.up.dot(rel),
            f0: frustum.forward.dot(rel),
            dr: frustum.right.dot(d),
            du: frustum.up.dot(d),
            df: frustum.forward.dot(d),
        }
    }

    /// The texture coordinate at ray parameter x: uv = (½ + p_r/(2·tan·p_f), ½ − p_u/(2·tan·p_f)).
    /// At the apex (p_f ≤ 0 by rounding) it is the limit along the ray, the uv of ±d.
    fn uv(&self, x: f64) -> (f64, f64) {
        let (mut pr, mut pu, mut pf) = (
            self.r0 + x * self.dr,
            self.u0 + x * self.du,
            self.f0 + x * self.df,
        );
        if pf.is_nan() || pf <= 0.0 {
            let s = if self.df >= 0.0 { 1.0 } else { -1.0 };
            (pr, pu, pf) = (s * self.dr, s * self.du, s * self.df);
            if pf.is_nan() || pf <= 0.0 {
                return (0.5, 0.5);
            }
        }
        let k = 0.5 / (self.tan_half * pf);
        (0.5 + pr * k, 0.5 - pu * k)
    }

    /// The cone falloff at ray parameter x (in f64, [`ConeFalloff::weight`]'s smoothstep of
    /// cos θ = p_f/|p|; 1 without a falloff, and at the apex).
    fn falloff_weight(&self, x: f64) -> f64 {
        let Some((ci, co)) = self.falloff else {
            return 1.0;
        };
        let (pr, pu, pf) = (
            self.r0 + x * self.dr,
            self.u0 + x * self.du,
            self.f0 + x * self.df,
        );
        let len = (pr * pr + pu * pu + pf * pf).sqrt();
        if len.is_nan() || len <= 0.0 {
            return 1.0;
        }
        let t = ((pf / len - co) / (ci - co)).clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    }

    /// The ray parameters in (a, b) at which the ray crosses the falloff's inner or outer cone,
    /// where the weight's smoothstep starts or stops (cos θ = c ⇔ p_f² = c²·|p|² with p_f ≥ 0,
    /// a quadratic in x; a root on the cone's mirror image is a harmless extra breakpoint).
    fn cone_crossings(&self, a: f64, b: f64) -> Vec<f64> {
        let Some((ci, co)) = self.falloff else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for c in [ci, co] {
            let c2 = c * c;
            let qa = self.df * self.df
                - c2 * (self.dr * self.dr + self.du * self.du + self.df * self.df);
            let qb = 2.0
                * (self.f0 * self.df
                    - c2 * (self.r0 * self.dr + self.u0 * self.du + self.f0 * self.df));
            let qc = self.f0 * self.f0
                - c2 * (self.r0 * self.r0 + self.u0 * self.u0 + self.f0 * self.f0);
            let roots: Vec<f64> = if qa.abs() < 1e-300 {
                if qb != 0.0 { vec![-qc / qb] } else { vec![] }
            } else {
                let disc = qb * qb - 4.0 * qa * qc;
                if disc < 0.0 {
                    vec![]
                } else {
                    // The stable pair: q = −(b + sign(b)·√disc)/2, roots q/a and c/q.
                    let q = -0.5 * (qb + qb.signum() * disc.sqrt());
                    let mut r = vec![q / qa];
                    if q != 0.0 {
                        r.push(qc / q);
                    }
                    r
                }
            };
            out.extend(
                roots
                    .into_iter()
                    .filter(|x| x.is_finite() && *x > a && *x < b),
            );
        }
        out
    }

    /// The bilinear, edge-clamped lookup at ray parameter x (in f64, the same lookup as
    /// [`LightTexture::sample`]; 1 without a texture), times the cone falloff.
    fn sample_rgb(&self, x: f64) -> [f64; 3] {
        let w = self.falloff_weight(x);
        match self.texture {
            None => [w; 3],
            Some(texture) => self.texel_rgb(texture, x).map(|v| v * w),
        }
    }

    /// The bilinear, edge-clamped lookup of `texture` at ray parameter x.
    fn texel_rgb(&self, texture: &LightTexture, x: f64) -> [f64; 3] {
        let (u, v) = self.uv(x);
        let (w, h) = (texture.width(), texture.height());
        let tx = texel_space(u, w);
        let ty = texel_space(v, h);
        let (x0, y0) = (tx.floor() as u32, ty.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
        let (fx, fy) = (tx - f64::from(x0), ty - f64::from(y0));
        let texels = texture.texels();
        let at = |i: u32, j: u32| texels[(j * w + i) as usize].as_dvec3();
        let lerp = |a: DVec3, b: DVec3, s: f64| a + (b - a) * s;
        let top = lerp(at(x0, y0), at(x1, y0), fx);
        let bottom = lerp(at(x0, y1), at(x1, y1), fx);
        lerp(top, bottom, fy).to_array()
    }

    /// The ray parameters in (a, b), sorted, at which u or v crosses a texel-centre line.
    /// [a, b] must lie inside the frustum (so p_f > 0 inside it and u, v are monotone).
    ///
    /// Column line k: u = (k + ½)/W ⇔ p_r = c·p_f with c = 2·tan·((k + ½)/W − ½), so
    /// x = (c·f0 − r0)/(dr − c·df). Row line k: v = (k + ½)/H ⇔ p_u = c·p_f with
    /// c = 2·tan·(½ − (k + ½)/H).
    fn texel_line_crossings(&self, a: f64, b: f64) -> Vec<f64> {
        let mut out = Vec::new();
        let Some(texture) = self.texture else {
            return out;
        };
        let (w, h) = (texture.width(), texture.height());
        let ends = [self.uv(a), self.uv(b)];
        let lines = [
            (w, ends.map(|e| e.0), self.r0, self.dr, 1.0),
            (h, ends.map(|e| e.1), self.u0, self.du, -1.0),
        ];
        for (n, [ua, ub], p0, dp, sign) in lines {
            if n < 2 {
                continue; // One texel across: constant along this axis.
            }
            let last = f64::from(n - 1);
            // Only the lines between the ends' coordinates can be crossed (u is monotone);
            // one line of margin on each side absorbs rounding, and the filter below decides.
            let (sa, sb) = (f64::from(n) * ua - 0.5, f64::from(n) * ub - 0.5);
            let (k_lo, k_hi) = if sa.is_finite() && sb.is_finite() {
                (
                    (sa.min(sb).floor() - 1.0).clamp(0.0, last),
                    (sa.max(sb).ceil() + 1.0).clamp(0.0, last),
                )
            } else {
                (0.0, last)
            };
            for k in k_lo as u32..=k_hi as u32 {
                let c = sign * 2.0 * self.tan_half * ((f64::from(k) + 0.5) / f64::from(n) - 0.5);
                let den = dp - c * self.df;
                let x = (c * self.f0 - p0) / den;
                if den != 0.0 && x > a && x < b {
                    out.push(x);
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup();
        out
    }
}

/// A texture coordinate in texel space, clamped to the texel centres: (t·n − ½) in [0, n − 1]
/// (NaN counts as 0).
fn texel_space(t: f64, n: u32) -> f64 {
    let x = t * f64::from(n) - 0.5;
    if x.is_nan() {
        0.0
    } else {
        x.clamp(0.0, f64::from(n - 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn down_light(fov_deg: f32) -> SpotLight {
        SpotLight {
            position: Vec3::new(0.0, 4.0, 0.0),
            direction: Vec3::NEG_Y,
            up: Vec3::NEG_Z,
            fov_deg,
            intensity: Vec3::ONE,
            falloff: None,
        }
    }

    #[test]
    fn a_horizontal_ray_is_clipped_where_computed_by_hand() {
        // fov 90°: at y = 0 (4 below the apex) the frustum spans |x|, |z| ≤ 4 (up to tan 45°
        // rounding). The ray is parallel to the forward plane (alpha exactly 0 there).
        let (a, b) =
            frustum_interval(&down_light(90.0), Vec3::new(-6.0, 0.0, 1.0), Vec3::X, 100.0).unwrap();
        assert!(
            (a - 2.0).abs() < 1e-12 && (b - 10.0).abs() < 1e-12,
            "{a} {b}"
        );
        // Through the apex along the axis: clipped at the apex. Through it at 45° to the axis,
        // outside the 15° half-angle: only the apex itself, of length zero.
        let (a, b) = frustum_interval(
            &down_light(30.0),
            Vec3::new(0.0, 9.0, 0.0),
            Vec3::NEG_Y,
            20.0,
        )
        .unwrap();
        assert_eq!((a, b), (5.0, 20.0));
        assert_eq!(
            frustum_interval(
                &down_light(30.0),
                Vec3::new(-1.0, 5.0, 0.0),
                Vec3::new(1.0, -1.0, 0.0),
                20.0
            ),
            None
        );
    }

    #[test]
    fn texel_lines_are_crossed_where_the_texture_coordinate_says() {
        let light = down_light(60.0);
        let frustum = Frustum::new(&light).unwrap();
        let texture = LightTexture::cookie(7);
        let o = DVec3::new(-5.0, 0.3, 0.7);
        let d = DVec3::new(1.0, -0.1, -0.2).normalize();
        let (a, b) = frustum.clip(o, d, 100.0).unwrap();
        let ray = TexturedRay::new(&frustum, Some(&texture), None, o, d);
        let xs = ray.texel_line_crossings(a, b);
        assert!(xs.len() >= 6, "{xs:?}");
        for x in xs {
            let (u, v) = ray.uv(x);
            let (su, sv) = (7.0 * u - 0.5, 7.0 * v - 0.5);
            let on_line = (su - su.round()).abs() < 1e-9 || (sv - sv.round()).abs() < 1e-9;
            assert!(on_line, "x = {x}: texel coordinates ({su}, {sv})");
        }
    }
}
