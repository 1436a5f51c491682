//! Twin of `shaders/volumetric/march.wgsl`, line for line: the scattering of each coarse
//! texel's eye ray, analytic where the light's visibility is known and marched through the
//! shadow map (PCF or variance shadow map) elsewhere, for point lights, spotlights and textured
//! spotlights. The light kind and the shadow filter, override constants on the GPU, are read
//! from the uniforms' `light_kind` and `shadow_filter`, which are set from the same value.

use super::common::{camera_ray, view_depth_from_depth};
use crate::airlight::AIRLIGHT_F32_MIN_SIN;
use crate::volumetric::plan::ScatteringKind;
use crate::volumetric::uniforms::{FilterKind, LightKind, ShadowFaces, VolumetricUniforms};
use glam::{Mat4, Vec2, Vec3, Vec4};
use std::f32::consts::PI;

/// RGBA f32 texels, row-major, and their (width, height).
pub type TexelsRgba<'a> = (&'a [[f32; 4]], (u32, u32));

/// The inputs of the scattering stage, as the GPU sees them.
#[derive(Clone, Copy, Debug)]
pub struct MarchInputs<'a> {
    /// The uniforms of the frame ([`crate::volumetric::VolumetricShadowPass::uniforms`]).
    pub uniforms: &'a VolumetricUniforms,
    /// The caller's depth buffer at full resolution, row-major.
    pub scene_depth: &'a [f32],
    /// The F′ table and its size.
    pub f_prime: (&'a [f32], (u32, u32)),
    /// The cube-face matrices and the six shadow-map faces (face-major, row-major each).
    pub shadow: Option<(&'a ShadowFaces, &'a [f32])>,
    /// The nearest and farthest shadow-volume depths at the scattering resolution.
    pub volumes: Option<(&'a [f32], &'a [f32])>,
    /// The variance-shadow-map moments as the GPU holds them (face-major, row-major), when the
    /// pass uses `ShadowFilter::Vsm` (`uniforms.shadow_filter == 1`).
    pub moments: Option<&'a [[f32; 2]]>,
    /// A textured spotlight's texture as the GPU reads it (linear RGBA texels, row-major, row 0
    /// at the top) and its size; `None` reads as the 1×1 white texture.
    pub light_texture: Option<TexelsRgba<'a>>,
}

struct Ray {
    dir: Vec3,
    len: f32,
    t_end: f32,
    col: u32,
    col_w: f32,
    inv_sin: f32,
}

/// The full-resolution pixel a coarse texel stands for.
pub(super) fn sample_pixel(u: &VolumetricUniforms, coarse: (u32, u32)) -> (u32, u32) {
    let s = u.scale as u32;
    let (w, h) = (u.width as u32, u.height as u32);
    (
        (coarse.0 * s + s / 2).min(w - 1),
        (coarse.1 * s + s / 2).min(h - 1),
    )
}

fn setup_ray(inp: &MarchInputs<'_>, coarse: (u32, u32)) -> Ray {
    let u = inp.uniforms;
    let pix = sample_pixel(u, coarse);
    let (dir, len) = camera_ray(u, Vec2::new(pix.0 as f32 + 0.5, pix.1 as f32 + 0.5));
    let w_full = u.width as u32;
    let depth = inp.scene_depth[(pix.1 * w_full + pix.0) as usize];
    let t_end = view_depth_from_depth(u, depth) * len;
    let to_light = Vec3::from_array(u.light) - Vec3::from_array(u.eye);
    let dist = to_light.length();
    let l = to_light / dist.max(1e-30);
    let sin_gamma = dir.cross(l).length();
    let gamma = sin_gamma.atan2(dir.dot(l));
    let mut inv_sin = 1.0 / sin_gamma.max(AIRLIGHT_F32_MIN_SIN);
    if u.light_kind == LightKind::Directional as u32 {
        // Parallel light: no 1/sin γ (the closed form needs none).
        inv_sin = 1.0;
    }

    let width = inp.f_prime.1.0;
    let fx = (gamma / PI).clamp(0.0, 1.0) * (width - 1) as f32;
    let col = (fx.floor() as u32).min(width - 2);
    let col_w = (fx - col as f32).clamp(0.0, 1.0);
    Ray {
        dir,
        len,
        t_end,
        col,
        col_w,
        inv_sin,
    }
}

/// The airlight from 0 to x up to a constant (the WGSL `f_prime_at`): F′, or −e^(−β·x) for a
/// directional light.
fn f_prime_at(inp: &MarchInputs<'_>, ray: &Ray, x: f32) -> f32 {
    if inp.uniforms.light_kind == LightKind::Directional as u32 {
        return -(-inp.uniforms.beta * x).exp();
    }
    let (table, (width, height)) = inp.f_prime;
    let fy = (x / (x + inp.uniforms.light_distance)).clamp(0.0, 1.0) * (height - 1) as f32;
    let j0 = (fy.floor() as u32).min(height - 2);
    let ty = (fy - j0 as f32).clamp(0.0, 1.0);
    let at = |i: u32, j: u32| table[(j * width + i) as usize];
    let a = at(ray.col, j0);
    let b = at(ray.col + 1, j0);
    let c = at(ray.col, j0 + 1);
    let d = at(ray.col + 1, j0 + 1);
    let lo = a + ray.col_w * (b - a);
    let hi = c + ray.col_w * (d - c);
    lo + ty * (hi - lo)
}

/// Which cube face sees direction v from the light (the WGSL `cube_face`).
pub fn cube_face(v: Vec3) -> usize {
    let a = v.abs();
    if a.x >= a.y && a.x >= a.z {
        return if v.x > 0.0 { 0 } else { 1 };
    }
    if a.y >= a.z {
        return if v.y > 0.0 { 2 } else { 3 };
    }
    if v.z > 0.0 { 4 } else { 5 }
}

fn vsm_visibility(inp: &MarchInputs<'_>, base: Vec2, f: Vec2, face: usize, reach: f32) -> f32 {
    let u = inp.uniforms;
    let moments = inp.moments.expect("a VSM pass needs its moments");
    let n = u.shadow_map_size as usize;
    let limit = u.shadow_map_size as i32 - 1;
    let mut m = [Vec2::ZERO; 4];
    for (k, mk) in m.iter_mut().enumerate() {
        let tx = (base.x as i32 + (k & 1) as i32).clamp(0, limit) as usize;
        let ty = (base.y as i32 + (k >> 1) as i32).clamp(0, limit) as usize;
        *mk = Vec2::from_array(moments[face * n * n + ty * n + tx]);
    }
    let top = m[0] + f.x * (m[1] - m[0]);
    let bottom = m[2] + f.x * (m[3] - m[2]);
    let mean = top + f.y * (bottom - top);
    let t = reach / u.vsm_range;
    if t <= mean.x {
        return 1.0;
    }
    let variance = (mean.y - mean.x * mean.x).max(1e-7);
    let dt = t - mean.x;
    let p = variance / (variance + dt * dt);
    let k = u.vsm_bleed_reduction;
    ((p - k) / (1.0 - k)).clamp(0.0, 1.0)
}

/// A planar block's comparison may err by this fraction of the depth (the WGSL `PLANE_EPS`).
const PLANE_EPS: f32 = 1e-5;
/// The most a planar block's 1/z may change per texel, as a fraction of its largest 1/z.
const PLANE_MAX_STEP: f32 = 0.25;

/// 1/z of a texel's occluder, z its depth along the face's axis (0: nothing there), from the
/// radial distance `stored` the map holds (the WGSL `inverse_depth`).
fn inverse_depth(stored: f32, texel: (i32, i32), res: f32, tan_half: f32) -> f32 {
    let c = (Vec2::new(texel.0 as f32, texel.1 as f32) + Vec2::splat(0.5)) / res;
    let ndc = Vec2::new(c.x * 2.0 - 1.0, 1.0 - c.y * 2.0) * tan_half;
    if stored < 1e30 {
        (1.0 + ndc.dot(ndc)).sqrt() / stored
    } else {
        0.0
    }
}

/// The light's visibility at p (the WGSL `light_visibility`): against the surface itself
/// where the 2×2 texels around p hold one smooth surface, else bilinear PCF with the bias.
fn light_visibility(inp: &MarchInputs<'_>, p: Vec3) -> f32 {
    let u = inp.uniforms;
    let Some((faces, texels)) = inp.shadow else {
        return 1.0;
    };
    if u.light_kind == LightKind::Directional as u32 {
        return sun_visibility(inp, faces, texels, p);
    }
    let v = p - Vec3::from_array(u.light);
    let dist = v.length();
    let (face, tan_half) = if u.light_kind == LightKind::Point as u32 {
        (cube_face(v), 1.0)
    } else {
        (0, u.tan_half_fov)
    };
    let clip = Mat4::from_cols_array(&faces.view_proj[face]) * p.extend(1.0);
    let ndc = Vec2::new(clip.x, clip.y) / clip.w;
    let res = u.shadow_map_size as f32;
    let st = Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * res - Vec2::splat(0.5);
    let base = st.floor();
    let f = st - base;
    let limit = u.shadow_map_size as i32 - 1;
    let reach = dist - u.shadow_bias * dist;
    if u.shadow_filter == FilterKind::Vsm as u32 {
        return vsm_visibility(inp, base, f, face, reach);
    }
    let n = u.shadow_map_size as usize;
    let stored_at = |tx: i32, ty: i32| texels[face * n * n + ty as usize * n + tx as usize];
    let inner = (
        (base.x as i32).clamp(0, (limit - 1).max(0)),
        (base.y as i32).clamp(0, (limit - 1).max(0)),
    );
    let g = st - Vec2::new(inner.0 as f32, inner.1 as f32);
    let mut w = [0.0f32; 4];
    for (k, wk) in w.iter_mut().enumerate() {
        let tx = (inner.0 + (k & 1) as i32).min(limit);
        let ty = (inner.1 + (k >> 1) as i32).min(limit);
        *wk = inverse_depth(stored_at(tx, ty), (tx, ty), res, tan_half);
    }
    let w_max = w[0].max(w[1]).max(w[2].max(w[3]));
    let w_min = w[0].min(w[1]).min(w[2].min(w[3]));
    let step = ((w[1] - w[0]).abs().max((w[3] - w[2]).abs()))
        .max((w[2] - w[0]).abs().max((w[3] - w[1]).abs()));
    let twist = (w[0] + w[3] - w[1] - w[2]).abs();
    if w_min > 0.0 && step <= PLANE_MAX_STEP * w_max && twist <= 1e-3 * w_max {
        let top = w[0] + g.x * (w[1] - w[0]);
        let bottom = w[2] + g.x * (w[3] - w[2]);
        let w_p = top + g.y * (bottom - top);
        return if clip.w * w_p <= 1.0 + PLANE_EPS {
            1.0
        } else {
            0.0
        };
    }
    let mut lit = [0.0f32; 4];
    for (k, l) in lit.iter_mut().enumerate() {
        let tx = (base.x as i32 + (k & 1) as i32).clamp(0, limit);
        let ty = (base.y as i32 + (k >> 1) as i32).clamp(0, limit);
        *l = if reach <= stored_at(tx, ty) { 1.0 } else { 0.0 };
    }
    let top = lit[0] + f.x * (lit[1] - lit[0]);
    let bottom = lit[2] + f.x * (lit[3] - lit[2]);
    top + f.y * (bottom - top)
}

/// The WGSL `SUN_PLANE_MAX_STEP`.
const SUN_PLANE_MAX_STEP: f32 = 0.05;

/// A directional light's visibility at p from its orthographic map (the WGSL
/// `sun_visibility`).
fn sun_visibility(inp: &MarchInputs<'_>, faces: &ShadowFaces, texels: &[f32], p: Vec3) -> f32 {
    let u = inp.uniforms;
    let clip = Mat4::from_cols_array(&faces.view_proj[0]) * p.extend(1.0);
    if clip.x.abs() > 1.0 || clip.y.abs() > 1.0 {
        return 1.0;
    }
    let res = u.shadow_map_size as f32;
    let st = Vec2::new(clip.x * 0.5 + 0.5, 0.5 - clip.y * 0.5) * res - Vec2::splat(0.5);
    let base = st.floor();
    let f = st - base;
    let limit = u.shadow_map_size as i32 - 1;
    let range = u.vsm_range;
    let depth = (p - Vec3::from_array(u.light)).dot(Vec3::from_array(u.spot_forward));
    let reach = depth - u.shadow_bias * range;
    if u.shadow_filter == FilterKind::Vsm as u32 {
        // Air beyond the map's far plane compares as at it (the moments clamp to the range).
        return vsm_visibility(inp, base, f, 0, reach.min(range));
    }
    let n = u.shadow_map_size as usize;
    let stored_at = |tx: i32, ty: i32| texels[ty as usize * n + tx as usize];
    let inner = (
        (base.x as i32).clamp(0, (limit - 1).max(0)),
        (base.y as i32).clamp(0, (limit - 1).max(0)),
    );
    let g = st - Vec2::new(inner.0 as f32, inner.1 as f32);
    let mut z = [0.0f32; 4];
    for (k, zk) in z.iter_mut().enumerate() {
        *zk = stored_at(
            (inner.0 + (k & 1) as i32).min(limit),
            (inner.1 + (k >> 1) as i32).min(limit),
        );
    }
    let z_max = z[0].max(z[1]).max(z[2].max(z[3]));
    let step = ((z[1] - z[0]).abs().max((z[3] - z[2]).abs()))
        .max((z[2] - z[0]).abs().max((z[3] - z[1]).abs()));
    let twist = (z[0] + z[3] - z[1] - z[2]).abs();
    if z_max < 1e30 && step <= SUN_PLANE_MAX_STEP * range && twist <= 1e-3 * range {
        let top = z[0] + g.x * (z[1] - z[0]);
        let bottom = z[2] + g.x * (z[3] - z[2]);
        let z_p = top + g.y * (bottom - top);
        return if depth <= z_p + PLANE_EPS * range {
            1.0
        } else {
            0.0
        };
    }
    let mut lit = [0.0f32; 4];
    for (k, l) in lit.iter_mut().enumerate() {
        let tx = (base.x as i32 + (k & 1) as i32).clamp(0, limit);
        let ty = (base.y as i32 + (k >> 1) as i32).clamp(0, limit);
        *l = if reach <= stored_at(tx, ty) { 1.0 } else { 0.0 };
    }
    let top = lit[0] + f.x * (lit[1] - lit[0]);
    let bottom = lit[2] + f.x * (lit[3] - lit[2]);
    top + f.y * (bottom - top)
}

fn light_interval(inp: &MarchInputs<'_>, ray: &Ray) -> (f32, f32) {
    let u = inp.uniforms;
    if u.light_kind == LightKind::Point as u32 || u.light_kind == LightKind::Directional as u32 {
        return (0.0, ray.t_end);
    }
    spot_interval(u, ray.dir, ray.t_end)
}

/// `spot_interval` of `spot.wgsl`: the part of [0, t_end] of the ray along `dir` inside the
/// spotlight's square frustum (empty when hi < lo).
pub(super) fn spot_interval(u: &VolumetricUniforms, dir: Vec3, t_end: f32) -> (f32, f32) {
    let o = Vec3::from_array(u.eye) - Vec3::from_array(u.light);
    let t = u.tan_half_fov;
    let (fwd, right, up) = (
        Vec3::from_array(u.spot_forward),
        Vec3::from_array(u.spot_right),
        Vec3::from_array(u.spot_up),
    );
    let mut lo = 0.0f32;
    let mut hi = t_end;
    for k in 0..4u32 {
        let axis = if k < 2 { right } else { up };
        let sign = if k & 1 == 0 { 1.0 } else { -1.0 };
        let n = t * fwd + sign * axis;
        let a = o.dot(n);
        let b = dir.dot(n);
        if b.abs() < 1e-30 {
            if a < 0.0 {
                hi = -1.0;
            }
        } else if b > 0.0 {
            lo = lo.max(-a / b);
        } else {
            hi = hi.min(-a / b);
        }
    }
    (lo, hi)
}

fn emission(inp: &MarchInputs<'_>, p: Vec3) -> Vec3 {
    let u = inp.uniforms;
    if u.light_kind != LightKind::TexturedSpot as u32 {
        return Vec3::ONE;
    }
    spot_emission(u, inp.light_texture, p)
}

/// `spot_emission` of `spot.wgsl`: the texture's bilinear, edge-clamped weight at p (the white
/// texel for `None`) times the cone falloff.
pub(super) fn spot_emission(
    u: &VolumetricUniforms,
    light_texture: Option<TexelsRgba<'_>>,
    p: Vec3,
) -> Vec3 {
    let white = [[1.0f32; 4]];
    let (texels, (w, h)) = light_texture.unwrap_or((&white, (1, 1)));
    let d = p - Vec3::from_array(u.light);
    let pf = d.dot(Vec3::from_array(u.spot_forward)).max(1e-30);
    let scale = 2.0 * u.tan_half_fov * pf;
    let uv = Vec2::new(
        0.5 + d.dot(Vec3::from_array(u.spot_right)) / scale,
        0.5 - d.dot(Vec3::from_array(u.spot_up)) / scale,
    );
    let st = (uv * Vec2::new(w as f32, h as f32) - Vec2::splat(0.5))
        .clamp(Vec2::ZERO, Vec2::new((w - 1) as f32, (h - 1) as f32));
    let (bx, by) = (st.x.floor() as u32, st.y.floor() as u32);
    let f = st - Vec2::new(bx as f32, by as f32);
    let (nx, ny) = ((bx + 1).min(w - 1), (by + 1).min(h - 1));
    let at = |x: u32, y: u32| Vec4::from_array(texels[(y * w + x) as usize]).truncate();
    let top = at(bx, by).lerp(at(nx, by), f.x);
    let bottom = at(bx, ny).lerp(at(nx, ny), f.x);
    let c = d.dot(Vec3::from_array(u.spot_forward)) / d.length().max(1e-30);
    top.lerp(bottom, f.y) * crate::scene::cone_weight(c, u.cos_inner, u.cos_outer)
}

/// `walk_crossing`/`line_walk` of `spot.wgsl`: the texel-centre lines of one texture
/// axis, in the order the ray meets them.
#[derive(Clone, Copy)]
struct LineWalk {
    next: i32,
    dir: i32,
    size: i32,
    a: f32,
    b: f32,
    af: f32,
    bf: f32,
    tan_half: f32,
}

impl LineWalk {
    fn new(
        c0: f32,
        dir: i32,
        size: u32,
        (a, b, af, bf): (f32, f32, f32, f32),
        tan_half: f32,
    ) -> LineWalk {
        let s = c0 * size as f32 - 0.5;
        let mut next = if dir < 0 {
            s.floor() as i32
        } else {
            s.ceil() as i32
        };
        if next as f32 == s {
            next += dir;
        }
        LineWalk {
            next: next.clamp(-1, size as i32),
            dir,
            size: size as i32,
            a,
            b,
            af,
            bf,
            tan_half,
        }
    }

    fn crossing(&self, after: f32) -> f32 {
        if self.next < 0 || self.next >= self.size {
            return 3.0e38;
        }
        let k = 2.0 * self.tan_half * ((self.next as f32 + 0.5) / self.size as f32 - 0.5);
        let x = (k * self.af - self.a) / (self.b - k * self.bf);
        if x.is_finite() && x.abs() < 3.0e38 {
            x.max(after)
        } else {
            3.0e38
        }
    }
}

/// `cone_cuts`: where the ray crosses the cone falloff's two cones inside (lo, hi), sorted,
/// 3e38 after the last; none without a falloff.
fn cone_cuts(u: &VolumetricUniforms, dir: Vec3, lo: f32, hi: f32) -> [f32; 4] {
    let mut cuts = [3.0e38f32; 4];
    let o = Vec3::from_array(u.eye) - Vec3::from_array(u.light);
    let fwd = Vec3::from_array(u.spot_forward);
    let (af, bf) = (o.dot(fwd), dir.dot(fwd));
    let (od, oo) = (o.dot(dir), o.dot(o));
    let mut n = 0;
    for c in [u.cos_inner, u.cos_outer] {
        if c <= 0.0 {
            continue;
        }
        let c2 = c * c;
        let a = bf * bf - c2;
        let b = af * bf - c2 * od;
        let e = af * af - c2 * oo;
        let mut roots = [3.0e38f32; 2];
        let disc = b * b - a * e;
        if a.abs() < 1e-12 {
            if b.abs() > 0.0 {
                roots[0] = -0.5 * e / b;
            }
        } else if disc >= 0.0 {
            let q = -(b + if b >= 0.0 { 1.0 } else { -1.0 } * disc.sqrt());
            roots[0] = q / a;
            roots[1] = if q != 0.0 { e / q } else { 3.0e38 };
        }
        for x in roots {
            if x > lo && x < hi && af + x * bf > 0.0 {
                let mut j = n;
                while j > 0 && cuts[j - 1] > x {
                    cuts[j] = cuts[j - 1];
                    j -= 1;
                }
                cuts[j] = x;
                n += 1;
            }
        }
    }
    cuts
}

/// `SpotCuts` of `spot.wgsl`: where the emission creases along the ray inside [lo, hi] (the
/// texture's texel-centre lines, the cone falloff's cones), in order.
pub(super) struct SpotCuts {
    walk_u: LineWalk,
    walk_v: LineWalk,
    next_u: f32,
    next_v: f32,
    cones: [f32; 4],
    cone: usize,
}

impl SpotCuts {
    /// `spot_cuts`.
    pub(super) fn new(
        u: &VolumetricUniforms,
        light_texture: Option<TexelsRgba<'_>>,
        dir: Vec3,
        lo: f32,
        hi: f32,
    ) -> SpotCuts {
        let o = Vec3::from_array(u.eye) - Vec3::from_array(u.light);
        let (fwd, right, up) = (
            Vec3::from_array(u.spot_forward),
            Vec3::from_array(u.spot_right),
            Vec3::from_array(u.spot_up),
        );
        let size = light_texture.map_or((1, 1), |t| t.1);
        let (af, bf) = (o.dot(fwd), dir.dot(fwd));
        let (ar, br) = (o.dot(right), dir.dot(right));
        let (au, bu) = (-o.dot(up), -dir.dot(up));
        let scale = 2.0 * u.tan_half_fov;
        let f_lo = (af + lo * bf).max(1e-30);
        let f_hi = (af + hi * bf).max(1e-30);
        let u_lo = 0.5 + (ar + lo * br) / (scale * f_lo);
        let u_hi = 0.5 + (ar + hi * br) / (scale * f_hi);
        let v_lo = 0.5 + (au + lo * bu) / (scale * f_lo);
        let v_hi = 0.5 + (au + hi * bu) / (scale * f_hi);
        let way = |a: f32, b: f32| if b >= a { 1 } else { -1 };
        let t = u.tan_half_fov;
        let walk_u = LineWalk::new(u_lo, way(u_lo, u_hi), size.0, (ar, br, af, bf), t);
        let walk_v = LineWalk::new(v_lo, way(v_lo, v_hi), size.1, (au, bu, af, bf), t);
        SpotCuts {
            next_u: walk_u.crossing(lo),
            next_v: walk_v.crossing(lo),
            walk_u,
            walk_v,
            cones: cone_cuts(u, dir, lo, hi),
            cone: 0,
        }
    }

    /// `spot_cuts_next`: the next cut (3e38: none left).
    pub(super) fn next(&self) -> f32 {
        let cone = if self.cone < 4 {
            self.cones[self.cone]
        } else {
            3.0e38
        };
        cone.min(self.next_u.min(self.next_v))
    }

    /// `spot_cuts_pass`: moves every cut at or before x on.
    pub(super) fn pass(&mut self, x: f32) {
        if self.next_u <= x {
            self.walk_u.next += self.walk_u.dir;
            self.next_u = self.walk_u.crossing(x);
        }
        if self.next_v <= x {
            self.walk_v.next += self.walk_v.dir;
            self.next_v = self.walk_v.crossing(x);
        }
        if self.cone < 4 && self.cones[self.cone] <= x {
            self.cone += 1;
        }
    }

    /// `spot_cuts_count`: at most how many cuts a ray has, and a margin.
    pub(super) fn count(light_texture: Option<TexelsRgba<'_>>) -> u32 {
        let size = light_texture.map_or((1, 1), |t| t.1);
        size.0 + size.1 + 6
    }
}

/// `EMPTY_STRETCH` of `march.wgsl`: a stretch with b − a ≤ 10⁻⁶·b marches nothing.
const EMPTY_STRETCH: f32 = 1e-6;

fn empty_stretch(a: f32, b: f32) -> bool {
    b - a <= EMPTY_STRETCH * b.abs()
}

/// `march_shadowed`: `steps` equal steps over [a, b], each the F′ difference of the step times
/// the emission and the light's visibility at its middle.
fn march_shadowed(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32, steps_in: u32) -> Vec3 {
    // An empty stretch (a crossing clamped onto the surface, or none at all) marches nothing.
    if empty_stretch(a, b) {
        return Vec3::ZERO;
    }
    let steps = steps_in.max(1);
    let dt = (b - a) / steps as f32;
    let mut prev = f_prime_at(inp, ray, a);
    let mut sum = Vec3::ZERO;
    let eye = Vec3::from_array(inp.uniforms.eye);
    for k in 0..steps {
        let x1 = if k + 1 == steps {
            b
        } else {
            a + (k + 1) as f32 * dt
        };
        let next = f_prime_at(inp, ray, x1);
        let p = eye + (a + (k as f32 + 0.5) * dt) * ray.dir;
        sum += emission(inp, p) * light_visibility(inp, p) * (next - prev);
        prev = next;
    }
    sum
}

/// `spot_lit_pieces` of `spot.wgsl`: the emission-weighted airlight over [a, b] of the ray along
/// `dir`, `steps` equal steps each also ended at the `cuts` inside it, each piece its F′
/// difference (`f_prime`) times the emission at its middle. `prev` holds F′(a) on entry and
/// F′(b) on return; the cuts are passed up to b.
#[allow(clippy::too_many_arguments)]
pub(super) fn spot_lit_pieces(
    u: &VolumetricUniforms,
    light_texture: Option<TexelsRgba<'_>>,
    f_prime: impl Fn(f32) -> f32,
    dir: Vec3,
    a: f32,
    b: f32,
    steps: u32,
    cuts: &mut SpotCuts,
    prev: &mut f32,
) -> Vec3 {
    let dt = (b - a) / steps as f32;
    let eye = Vec3::from_array(u.eye);
    let mut x0 = a;
    let mut sum = Vec3::ZERO;
    let mut k = 1;
    let pieces = steps + SpotCuts::count(light_texture);
    let mut n = 0;
    while n < pieces && k <= steps {
        let grid = if k == steps { b } else { a + k as f32 * dt };
        let x1 = grid.min(cuts.next());
        if x1 > x0 {
            let next = f_prime(x1);
            let p = eye + (0.5 * (x0 + x1)) * dir;
            sum += spot_emission(u, light_texture, p) * (next - *prev);
            *prev = next;
            x0 = x1;
        }
        if x1 >= grid {
            k += 1;
        }
        cuts.pass(x1);
        n += 1;
    }
    sum
}

/// `march_lit`: a lit stretch of a textured spotlight ([`spot_lit_pieces`]; only light kind 2
/// marches one, for which [`emission`] is [`spot_emission`]).
fn march_lit(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32, steps: u32) -> Vec3 {
    let u = inp.uniforms;
    let mut cuts = SpotCuts::new(u, inp.light_texture, ray.dir, a, b);
    let mut prev = f_prime_at(inp, ray, a);
    let f_prime = |x| f_prime_at(inp, ray, x);
    spot_lit_pieces(
        u,
        inp.light_texture,
        f_prime,
        ray.dir,
        a,
        b,
        steps.max(1),
        &mut cuts,
        &mut prev,
    )
}

fn lit_segment(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32) -> Vec3 {
    if b <= a {
        return Vec3::ZERO;
    }
    if inp.uniforms.light_kind == LightKind::TexturedSpot as u32 {
        return march_lit(inp, ray, a, b, inp.uniforms.lit_steps);
    }
    Vec3::splat(f_prime_at(inp, ray, b) - f_prime_at(inp, ray, a))
}

fn march_planes(
    inp: &MarchInputs<'_>,
    ray: &Ray,
    (lo, hi): (f32, f32),
    t_a: f32,
    t_b: f32,
    v: Vec2,
) -> Vec3 {
    let u = inp.uniforms;
    let steps = u.steps.max(1);
    let eye = Vec3::from_array(u.eye);
    let d0 = (eye + lo * ray.dir - Vec3::from_array(u.light)).length();
    let delta = (6.0 * d0 * u.sin_fov).min(hi - lo);
    let dt = (delta / steps as f32).max((hi - lo) / (8 * steps) as f32);
    let n = (((hi - lo) / dt).ceil() as u32).min(8 * steps);
    let mut prev = f_prime_at(inp, ray, lo);
    let mut sum = Vec3::ZERO;
    for k in 0..n {
        let x0 = lo + k as f32 * dt;
        let x1 = if k + 1 == n { hi } else { (x0 + dt).min(hi) };
        let next = f_prime_at(inp, ray, x1);
        let mid = 0.5 * (x0 + x1);
        let p = eye + mid * ray.dir;
        let mut w = emission(inp, p);
        if mid < t_a && v.x >= 0.0 {
            w *= v.x;
        } else if mid > t_b && v.y >= 0.0 {
            w *= v.y;
        } else {
            w *= light_visibility(inp, p);
        }
        sum += w * (next - prev);
        prev = next;
    }
    sum
}

fn stretch_visibility(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32) -> f32 {
    if empty_stretch(a, b) {
        return 1.0;
    }
    light_visibility(
        inp,
        Vec3::from_array(inp.uniforms.eye) + (0.5 * (a + b)) * ray.dir,
    )
}

/// `MIXED_STRETCH` of march.wgsl: a last stretch whose two lookups disagree, marched.
const MIXED_STRETCH: f32 = -1.0;

fn last_stretch_visibility(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32) -> f32 {
    let v0 = stretch_visibility(inp, ray, a, b);
    if inp.uniforms.aprons < 0.5 || empty_stretch(a, b) {
        return v0;
    }
    let h = 0.5 / inp.uniforms.steps.max(1) as f32;
    let eye = Vec3::from_array(inp.uniforms.eye);
    let v1 = light_visibility(inp, eye + (a + (b - a) * (1.0 - h)) * ray.dir);
    if (v1 - v0).abs() <= 1e-3 {
        0.5 * (v0 + v1)
    } else {
        MIXED_STRETCH
    }
}

fn outer_stretch(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32, v: f32) -> Vec3 {
    if v < 0.0 {
        return march_shadowed(inp, ray, a, b, inp.uniforms.steps);
    }
    v * lit_segment(inp, ray, a, b)
}

fn scatter_between(
    inp: &MarchInputs<'_>,
    ray: &Ray,
    reach: (f32, f32),
    t_a: f32,
    t_b: f32,
    v: Vec2,
) -> Vec3 {
    if inp.uniforms.light_kind == LightKind::TexturedSpot as u32 && inp.uniforms.seed_planes > 0.5 {
        return march_planes(inp, ray, reach, t_a, t_b, v);
    }
    let mut sum = outer_stretch(inp, ray, reach.0, t_a, v.x);
    sum += march_shadowed(inp, ray, t_a, t_b, inp.uniforms.steps);
    sum += outer_stretch(inp, ray, t_b, reach.1, v.y);
    sum
}

fn scatter(inp: &MarchInputs<'_>, ray: &Ray, t_a_in: f32, t_b_in: f32) -> Vec3 {
    let (lo, hi) = light_interval(inp, ray);
    if hi <= lo {
        return Vec3::ZERO;
    }
    let t_a = t_a_in.clamp(lo, hi);
    let t_b = t_b_in.clamp(t_a, hi);
    scatter_between(inp, ray, (lo, hi), t_a, t_b, Vec2::ONE)
}

fn scatter_split(inp: &MarchInputs<'_>, ray: &Ray, t_a_in: f32, t_b_in: f32) -> Vec3 {
    let (lo, hi) = light_interval(inp, ray);
    if hi <= lo {
        return Vec3::ZERO;
    }
    let t_a = t_a_in.clamp(lo, hi);
    let t_b = t_b_in.clamp(t_a, hi);
    let v = Vec2::new(
        stretch_visibility(inp, ray, lo, t_a),
        last_stretch_visibility(inp, ray, t_b, hi),
    );
    scatter_between(inp, ray, (lo, hi), t_a, t_b, v)
}

fn scatter_lit(inp: &MarchInputs<'_>, ray: &Ray) -> Vec3 {
    let (lo, hi) = light_interval(inp, ray);
    lit_segment(inp, ray, lo, hi)
}

/// Twin of the `march_*` entry points (`shaders/volumetric/march.wgsl`) for the light kind in
/// `uniforms.light_kind`: the coarse scattering image, rgba per texel (rgb in-scattering, a ray
/// length), row-major.
pub fn march(inp: &MarchInputs<'_>, kind: ScatteringKind) -> Vec<[f32; 4]> {
    let u = inp.uniforms;
    let (w, h) = (u.scattering_size[0], u.scattering_size[1]);
    let intensity = Vec3::from_array(u.intensity);
    let mut out = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let ray = setup_ray(inp, (i, j));
            let scaled = match kind {
                ScatteringKind::None => Vec3::ZERO,
                ScatteringKind::LightVolume => {
                    panic!(
                        "march.wgsl does not run the light volume: its twin is cpu::light_volume"
                    )
                }
                ScatteringKind::Analytic => scatter_lit(inp, &ray),
                ScatteringKind::BruteForce { .. } => scatter(inp, &ray, 0.0, ray.t_end),
                ScatteringKind::Hybrid { .. } => {
                    let (near_d, far_d) = inp.volumes.expect("the hybrid needs volume depths");
                    let mut t_a = ray.t_end;
                    let mut t_b = ray.t_end;
                    let near_depth = near_d[(j * w + i) as usize];
                    if near_depth > 0.0 {
                        let far_depth = far_d[(j * w + i) as usize];
                        t_a = u.near / near_depth * ray.len;
                        t_b = u.near / far_depth.max(1e-30) * ray.len;
                    }
                    scatter_split(inp, &ray, t_a, t_b)
                }
            };
            let radiance = intensity * (scaled.max(Vec3::ZERO) * ray.inv_sin);
            out.push([radiance.x, radiance.y, radiance.z, ray.t_end]);
        }
    }
    out
}

/// The unit-intensity airlight over [0, x] of a ray at angle `gamma` from the light, looked up in
/// an F′ table exactly as the scattering shader does (bilinear in the table, divided by the
/// clamped sin γ). `table` is [`f_prime_table`](super::f_prime_table)`(beta, light_distance, width, height)`.
pub fn f_prime_lookup(
    table: &[f32],
    size: (u32, u32),
    light_distance: f32,
    gamma: f32,
    x: f32,
) -> f32 {
    let (width, _) = size;
    let fx = (gamma / PI).clamp(0.0, 1.0) * (width - 1) as f32;
    let col = (fx.floor() as u32).min(width - 2);
    let col_w = (fx - col as f32).clamp(0.0, 1.0);
    let uniforms = VolumetricUniforms {
        light_distance,
        ..Default::default()
    };
    let inp = MarchInputs {
        uniforms: &uniforms,
        scene_depth: &[],
        f_prime: (table, size),
        shadow: None,
        volumes: None,
        moments: None,
        light_texture: None,
    };
    let inv_sin = 1.0 / gamma.sin().max(AIRLIGHT_F32_MIN_SIN);
    let ray = Ray {
        dir: Vec3::ZERO,
        len: 1.0,
        t_end: x,
        col,
        col_w,
        inv_sin,
    };
    (f_prime_at(&inp, &ray, x) - f_prime_at(&inp, &ray, 0.0)) * inv_sin
}
