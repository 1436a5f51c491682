//! CPU twins of the volumetric shaders, written to mirror the WGSL line for line (as Vello's
//! `vello_shaders/src/cpu`). Given the same inputs as the GPU stage, each returns what the stage
//! writes; `tests/volumetric_gpu.rs` runs both on lavapipe and compares them.
//!
//! Rasterisation has no line-for-line twin: [`shadow_map_texel`] and [`volume_depths`] ray-cast
//! the same sample points exactly, so they agree with the GPU everywhere but on the few texels
//! that straddle a triangle edge.

use super::gpu::{SHADOW_CLEAR, ShadowFaces, VolumetricUniforms, cube_face_view_proj};
use super::plan::ScatteringKind;
use super::volumes::VolumeGeometry;
use crate::airlight::{AIRLIGHT_F32_MIN_SIN, airlight_f32};
use glam::{Mat4, Vec2, Vec3, Vec4};
use std::f32::consts::PI;

/// Twin of `build_f_prime` (`shaders/volumetric/f_prime.wgsl`): the F′ table, row-major, γ along
/// x and distance along y.
pub fn f_prime_table(beta: f32, light_distance: f32, width: u32, height: u32) -> Vec<f32> {
    let mut out = vec![0.0; (width * height) as usize];
    for j in 0..height {
        for i in 0..width {
            let gamma = PI * i as f32 / (width - 1) as f32;
            let row = j as f32 / (height - 1) as f32;
            let s = gamma.sin().max(AIRLIGHT_F32_MIN_SIN);
            let x = if j + 1 < height {
                light_distance * row / (1.0 - row)
            } else {
                3.0e38
            };
            let c = airlight_f32(beta, light_distance, x, gamma.cos(), gamma.sin());
            out[(j * width + i) as usize] = s * c;
        }
    }
    out
}

/// RGBA f32 texels, row-major, and their (width, height).
pub type TexelsRgba<'a> = (&'a [[f32; 4]], (u32, u32));

/// The inputs of the scattering stage, as the GPU sees them.
#[derive(Clone, Copy, Debug)]
pub struct MarchInputs<'a> {
    /// The uniforms of the frame ([`super::VolumetricShadowPass::uniforms`]).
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
    /// pass uses `ShadowFilter::Vsm` (`uniforms.spot[2] == 1`).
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

fn camera_ray(u: &VolumetricUniforms, px: Vec2) -> (Vec3, f32) {
    let sx = 2.0 * px.x / u.right[3] - 1.0;
    let sy = 1.0 - 2.0 * px.y / u.up[3];
    let d = Vec3::from_slice(&u.forward)
        + sx * Vec3::from_slice(&u.right)
        + sy * Vec3::from_slice(&u.up);
    let len = d.length();
    (d / len, len)
}

fn view_depth_from_depth(u: &VolumetricUniforms, depth: f32) -> f32 {
    let near = u.eye[3];
    let far = u.light[3];
    near * far / (far - depth * (far - near))
}

fn sample_pixel(u: &VolumetricUniforms, coarse: (u32, u32)) -> (u32, u32) {
    let s = u.forward[3] as u32;
    let (w, h) = (u.right[3] as u32, u.up[3] as u32);
    (
        (coarse.0 * s + s / 2).min(w - 1),
        (coarse.1 * s + s / 2).min(h - 1),
    )
}

fn setup_ray(inp: &MarchInputs<'_>, coarse: (u32, u32)) -> Ray {
    let u = inp.uniforms;
    let pix = sample_pixel(u, coarse);
    let (dir, len) = camera_ray(u, Vec2::new(pix.0 as f32 + 0.5, pix.1 as f32 + 0.5));
    let w_full = u.right[3] as u32;
    let depth = inp.scene_depth[(pix.1 * w_full + pix.0) as usize];
    let t_end = view_depth_from_depth(u, depth) * len;
    let to_light = Vec3::from_slice(&u.light) - Vec3::from_slice(&u.eye);
    let dist = to_light.length();
    let l = to_light / dist.max(1e-30);
    let sin_gamma = dir.cross(l).length();
    let gamma = sin_gamma.atan2(dir.dot(l));
    let inv_sin = 1.0 / sin_gamma.max(AIRLIGHT_F32_MIN_SIN);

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

fn f_prime_at(inp: &MarchInputs<'_>, ray: &Ray, x: f32) -> f32 {
    let (table, (width, height)) = inp.f_prime;
    let fy = (x / (x + inp.uniforms.march[0])).clamp(0.0, 1.0) * (height - 1) as f32;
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
    let n = u.sizes[2] as usize;
    let limit = u.sizes[2] as i32 - 1;
    let mut m = [Vec2::ZERO; 4];
    for (k, mk) in m.iter_mut().enumerate() {
        let tx = (base.x as i32 + (k & 1) as i32).clamp(0, limit) as usize;
        let ty = (base.y as i32 + (k >> 1) as i32).clamp(0, limit) as usize;
        *mk = Vec2::from_array(moments[face * n * n + ty * n + tx]);
    }
    let top = m[0] + f.x * (m[1] - m[0]);
    let bottom = m[2] + f.x * (m[3] - m[2]);
    let mean = top + f.y * (bottom - top);
    let t = reach / u.spot[1];
    if t <= mean.x {
        return 1.0;
    }
    let variance = (mean.y - mean.x * mean.x).max(1e-7);
    let dt = t - mean.x;
    let p = variance / (variance + dt * dt);
    let k = u.spot[3];
    ((p - k) / (1.0 - k)).clamp(0.0, 1.0)
}

/// Twin of `build_moments` (`shaders/volumetric/vsm.wgsl`): the first two moments of the
/// normalised distance d = min(stored, range)/range over each texel's 3×3 neighbourhood.
pub fn moments(shadow: &[f32], size: u32, layers: u32, range: f32) -> Vec<[f32; 2]> {
    let n = size as i32;
    let mut out = Vec::with_capacity((size * size * layers) as usize);
    for layer in 0..layers as usize {
        for y in 0..n {
            for x in 0..n {
                let (mut m1, mut m2) = (0.0f32, 0.0f32);
                for dy in -1..=1 {
                    for dx in -1..=1 {
                        let tx = (x + dx).clamp(0, n - 1) as usize;
                        let ty = (y + dy).clamp(0, n - 1) as usize;
                        let stored = shadow[layer * (n * n) as usize + ty * n as usize + tx];
                        let d = stored.min(range) / range;
                        m1 += d;
                        m2 += d * d;
                    }
                }
                out.push([m1 / 9.0, m2 / 9.0]);
            }
        }
    }
    out
}

fn light_visibility(inp: &MarchInputs<'_>, p: Vec3) -> f32 {
    let u = inp.uniforms;
    let Some((faces, texels)) = inp.shadow else {
        return 1.0;
    };
    let v = p - Vec3::from_slice(&u.light);
    let dist = v.length();
    let face = if u.sizes[3] == 0 { cube_face(v) } else { 0 };
    let clip = Mat4::from_cols_array(&faces.view_proj[face]) * p.extend(1.0);
    let ndc = Vec2::new(clip.x, clip.y) / clip.w;
    let res = u.sizes[2] as f32;
    let st = Vec2::new(ndc.x * 0.5 + 0.5, 0.5 - ndc.y * 0.5) * res - Vec2::splat(0.5);
    let base = st.floor();
    let f = st - base;
    let limit = u.sizes[2] as i32 - 1;
    let reach = dist - u.march[3] * dist;
    if u.spot[2] == 1.0 {
        return vsm_visibility(inp, base, f, face, reach);
    }
    let n = u.sizes[2] as usize;
    let mut lit = [0.0f32; 4];
    for (k, l) in lit.iter_mut().enumerate() {
        let tx = (base.x as i32 + (k & 1) as i32).clamp(0, limit) as usize;
        let ty = (base.y as i32 + (k >> 1) as i32).clamp(0, limit) as usize;
        let stored = texels[face * n * n + ty * n + tx];
        *l = if reach <= stored { 1.0 } else { 0.0 };
    }
    let top = lit[0] + f.x * (lit[1] - lit[0]);
    let bottom = lit[2] + f.x * (lit[3] - lit[2]);
    top + f.y * (bottom - top)
}

fn light_interval(inp: &MarchInputs<'_>, ray: &Ray) -> (f32, f32) {
    let u = inp.uniforms;
    if u.sizes[3] == 0 {
        return (0.0, ray.t_end);
    }
    let o = Vec3::from_slice(&u.eye) - Vec3::from_slice(&u.light);
    let t = u.spot_forward[3];
    let (fwd, right, up) = (
        Vec3::from_slice(&u.spot_forward),
        Vec3::from_slice(&u.spot_right),
        Vec3::from_slice(&u.spot_up),
    );
    let mut lo = 0.0f32;
    let mut hi = ray.t_end;
    for k in 0..4u32 {
        let axis = if k < 2 { right } else { up };
        let sign = if k & 1 == 0 { 1.0 } else { -1.0 };
        let n = t * fwd + sign * axis;
        let a = o.dot(n);
        let b = ray.dir.dot(n);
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
    if u.sizes[3] != 2 {
        return Vec3::ONE;
    }
    let white = [[1.0f32; 4]];
    let (texels, (w, h)) = inp.light_texture.unwrap_or((&white, (1, 1)));
    let d = p - Vec3::from_slice(&u.light);
    let pf = d.dot(Vec3::from_slice(&u.spot_forward)).max(1e-30);
    let scale = 2.0 * u.spot_forward[3] * pf;
    let uv = Vec2::new(
        0.5 + d.dot(Vec3::from_slice(&u.spot_right)) / scale,
        0.5 - d.dot(Vec3::from_slice(&u.spot_up)) / scale,
    );
    let st = (uv * Vec2::new(w as f32, h as f32) - Vec2::splat(0.5))
        .clamp(Vec2::ZERO, Vec2::new((w - 1) as f32, (h - 1) as f32));
    let (bx, by) = (st.x.floor() as u32, st.y.floor() as u32);
    let f = st - Vec2::new(bx as f32, by as f32);
    let (nx, ny) = ((bx + 1).min(w - 1), (by + 1).min(h - 1));
    let at = |x: u32, y: u32| Vec4::from_array(texels[(y * w + x) as usize]).truncate();
    let top = at(bx, by).lerp(at(nx, by), f.x);
    let bottom = at(bx, ny).lerp(at(nx, ny), f.x);
    top.lerp(bottom, f.y)
}

fn march_segment(
    inp: &MarchInputs<'_>,
    ray: &Ray,
    a: f32,
    b: f32,
    steps_in: u32,
    shadowed: bool,
) -> Vec3 {
    let steps = steps_in.max(1);
    let dt = (b - a) / steps as f32;
    let mut prev = f_prime_at(inp, ray, a);
    let mut sum = Vec3::ZERO;
    let eye = Vec3::from_slice(&inp.uniforms.eye);
    for k in 0..steps {
        let x1 = if k + 1 == steps {
            b
        } else {
            a + (k + 1) as f32 * dt
        };
        let next = f_prime_at(inp, ray, x1);
        let p = eye + (a + (k as f32 + 0.5) * dt) * ray.dir;
        let mut w = emission(inp, p);
        if shadowed {
            w *= light_visibility(inp, p);
        }
        sum += w * (next - prev);
        prev = next;
    }
    sum
}

fn lit_segment(inp: &MarchInputs<'_>, ray: &Ray, a: f32, b: f32) -> Vec3 {
    if b <= a {
        return Vec3::ZERO;
    }
    if inp.uniforms.sizes[3] == 2 {
        return march_segment(inp, ray, a, b, inp.uniforms.spot[0] as u32, false);
    }
    Vec3::splat(f_prime_at(inp, ray, b) - f_prime_at(inp, ray, a))
}

fn march_planes(inp: &MarchInputs<'_>, ray: &Ray, lo: f32, hi: f32, t_a: f32, t_b: f32) -> Vec3 {
    let u = inp.uniforms;
    let steps = (u.march[1] as u32).max(1);
    let eye = Vec3::from_slice(&u.eye);
    let d0 = (eye + lo * ray.dir - Vec3::from_slice(&u.light)).length();
    let dt = (6.0 * d0 * u.spot_up[3] / steps as f32).max((hi - lo) / (8 * steps) as f32);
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
        if mid >= t_a && mid <= t_b {
            w *= light_visibility(inp, p);
        }
        sum += w * (next - prev);
        prev = next;
    }
    sum
}

fn scatter(inp: &MarchInputs<'_>, ray: &Ray, t_a_in: f32, t_b_in: f32) -> Vec3 {
    let (lo, hi) = light_interval(inp, ray);
    if hi <= lo {
        return Vec3::ZERO;
    }
    let t_a = t_a_in.clamp(lo, hi);
    let t_b = t_b_in.clamp(t_a, hi);
    if inp.uniforms.sizes[3] == 2 && inp.uniforms.spot_right[3] > 0.5 {
        return march_planes(inp, ray, lo, hi, t_a, t_b);
    }
    let mut sum = lit_segment(inp, ray, lo, t_a);
    sum += march_segment(inp, ray, t_a, t_b, inp.uniforms.march[1] as u32, true);
    sum += lit_segment(inp, ray, t_b, hi);
    sum
}

fn scatter_lit(inp: &MarchInputs<'_>, ray: &Ray) -> Vec3 {
    let (lo, hi) = light_interval(inp, ray);
    lit_segment(inp, ray, lo, hi)
}

/// Twin of the `march_*` entry points (`shaders/volumetric/march.wgsl`) for the light kind in
/// `uniforms.sizes[3]`: the coarse scattering image, rgba per texel (rgb in-scattering, a ray
/// length), row-major.
pub fn march(inp: &MarchInputs<'_>, kind: ScatteringKind) -> Vec<[f32; 4]> {
    let u = inp.uniforms;
    let (w, h) = (u.sizes[0], u.sizes[1]);
    let intensity = Vec3::from_slice(&u.intensity);
    let mut out = Vec::with_capacity((w * h) as usize);
    for j in 0..h {
        for i in 0..w {
            let ray = setup_ray(inp, (i, j));
            let scaled = match kind {
                ScatteringKind::None => Vec3::ZERO,
                ScatteringKind::Analytic => scatter_lit(inp, &ray),
                ScatteringKind::BruteForce { .. } => scatter(inp, &ray, 0.0, ray.t_end),
                ScatteringKind::Hybrid { .. } => {
                    let (near_d, far_d) = inp.volumes.expect("the hybrid needs volume depths");
                    let near_depth = near_d[(j * w + i) as usize];
                    if near_depth <= 0.0 {
                        if u.march[2] > 0.5 {
                            scatter(inp, &ray, 0.0, ray.t_end)
                        } else {
                            scatter_lit(inp, &ray)
                        }
                    } else {
                        let far_depth = far_d[(j * w + i) as usize];
                        let near = u.eye[3];
                        let mut t_a = near / near_depth * ray.len;
                        if u.march[2] > 0.5 {
                            t_a = 0.0;
                        }
                        let t_b = near / far_depth.max(1e-30) * ray.len;
                        scatter(inp, &ray, t_a, t_b)
                    }
                }
            };
            let radiance = intensity * (scaled.max(Vec3::ZERO) * ray.inv_sin);
            out.push([radiance.x, radiance.y, radiance.z, ray.t_end]);
        }
    }
    out
}

/// The composite entry point to mirror.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CompositeMode {
    /// `fs_direct`.
    Direct,
    /// `fs_tent`.
    Tent,
    /// `fs_bilateral`.
    Bilateral,
    /// `fs_attenuate`.
    Attenuate,
}

fn coarse_load(u: &VolumetricUniforms, scatter: &[[f32; 4]], c: (i32, i32)) -> Vec4 {
    let (w, h) = (u.sizes[0] as i32, u.sizes[1] as i32);
    let x = c.0.clamp(0, w - 1);
    let y = c.1.clamp(0, h - 1);
    Vec4::from_array(scatter[(y * w + x) as usize])
}

fn nearest_depth_texel(
    u: &VolumetricUniforms,
    scatter: &[[f32; 4]],
    center: (i32, i32),
    t: f32,
) -> Vec3 {
    let mut best = coarse_load(u, scatter, center);
    for dy in -1..=1 {
        for dx in -1..=1 {
            let c = coarse_load(u, scatter, (center.0 + dx, center.1 + dy));
            if (c.w - t).abs() < (best.w - t).abs() {
                best = c;
            }
        }
    }
    best.truncate()
}

/// Twin of `shaders/volumetric/composite.wgsl` including the blend: returns, per full-resolution
/// pixel, `background·T + min(inscatter, OUTPUT_MAX)` in rgb and the background's alpha
/// (`OUTPUT_MAX` = 65504, the Rgba16Float target's largest value).
pub fn composite(
    u: &VolumetricUniforms,
    scene_depth: &[f32],
    scatter: &[[f32; 4]],
    mode: CompositeMode,
    background: &[[f32; 4]],
) -> Vec<[f32; 4]> {
    let (w, h) = (u.right[3] as u32, u.up[3] as u32);
    let s = u.forward[3];
    let beta = u.intensity[3];
    let output_max = 65504.0f32;
    let mut out = Vec::with_capacity((w * h) as usize);
    for y in 0..h {
        for x in 0..w {
            let (_, len) = camera_ray(u, Vec2::new(x as f32 + 0.5, y as f32 + 0.5));
            let t = view_depth_from_depth(u, scene_depth[(y * w + x) as usize]) * len;
            let c = (Vec2::new(x as f32, y as f32) - Vec2::splat((s / 2.0).floor())) / s;
            let inscatter = match mode {
                CompositeMode::Attenuate => Vec3::ZERO,
                CompositeMode::Direct => {
                    Vec4::from_array(scatter[(y * u.sizes[0] + x) as usize]).truncate()
                }
                CompositeMode::Tent => {
                    let base = c.floor();
                    let f = c - base;
                    let threshold = u.upsample[0] * t;
                    let mut sum = Vec3::ZERO;
                    let mut weight = 0.0;
                    for k in 0..4i32 {
                        let o = (k & 1, k >> 1);
                        let texel =
                            coarse_load(u, scatter, (base.x as i32 + o.0, base.y as i32 + o.1));
                        let wx = if o.0 == 1 { f.x } else { 1.0 - f.x };
                        let wy = if o.1 == 1 { f.y } else { 1.0 - f.y };
                        let wgt = if (texel.w - t).abs() <= threshold {
                            wx * wy
                        } else {
                            0.0
                        };
                        sum += wgt * texel.truncate();
                        weight += wgt;
                    }
                    if weight > 1e-6 {
                        sum / weight
                    } else {
                        nearest_depth_texel(
                            u,
                            scatter,
                            ((c.x + 0.5).floor() as i32, (c.y + 0.5).floor() as i32),
                            t,
                        )
                    }
                }
                CompositeMode::Bilateral => {
                    let center = ((c.x + 0.5).floor() as i32, (c.y + 0.5).floor() as i32);
                    let inv_space = 1.0 / (2.0 * u.upsample[2] * u.upsample[2]);
                    let sigma_t = (u.upsample[1] * t).max(1e-6);
                    let inv_range = 1.0 / (2.0 * sigma_t * sigma_t);
                    let mut sum = Vec3::ZERO;
                    let mut weight = 0.0;
                    for dy in -1..=1 {
                        for dx in -1..=1 {
                            let q = (center.0 + dx, center.1 + dy);
                            let texel = coarse_load(u, scatter, q);
                            let d = Vec2::new(q.0 as f32, q.1 as f32) - c;
                            let dt = texel.w - t;
                            let wgt = (-d.dot(d) * inv_space - dt * dt * inv_range).exp();
                            sum += wgt * texel.truncate();
                            weight += wgt;
                        }
                    }
                    if weight > 1e-6 {
                        sum / weight
                    } else {
                        nearest_depth_texel(u, scatter, center, t)
                    }
                }
            };
            let transmittance = (-beta * t).exp();
            let bg = Vec4::from_array(background[(y * w + x) as usize]);
            let rgb = bg.truncate() * transmittance + inscatter.min(Vec3::splat(output_max));
            out.push([rgb.x, rgb.y, rgb.z, bg.w]);
        }
    }
    out
}

/// Möller–Trumbore in f64: the ray parameter of the hit, both faces, if any.
fn ray_triangle(o: Vec3, d: Vec3, tri: [Vec3; 3]) -> Option<f64> {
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

/// Twin of the shadow-map face render (`shaders/volumetric/shadow_cube.wgsl`): the distance
/// from the light to the nearest world-space triangle through the centre of texel (x, y) of
/// face `face`, or the clear value 3e38. `near` is the faces' near plane.
pub fn shadow_map_texel(
    light: Vec3,
    near: f32,
    face: usize,
    x: u32,
    y: u32,
    size: u32,
    triangles: &[[Vec3; 3]],
) -> f32 {
    let vp = cube_face_view_proj(light, face, near);
    let ndc = Vec2::new(
        2.0 * (x as f32 + 0.5) / size as f32 - 1.0,
        1.0 - 2.0 * (y as f32 + 0.5) / size as f32,
    );
    let world = vp.inverse() * Vec4::new(ndc.x, ndc.y, 0.5, 1.0);
    let dir = (world.truncate() / world.w - light).normalize();
    let mut best = f64::INFINITY;
    for t in triangles {
        if let Some(s) = ray_triangle(light, dir, *t)
            && s > f64::from(near)
        {
            best = best.min(s);
        }
    }
    if best.is_finite() {
        best as f32
    } else {
        SHADOW_CLEAR
    }
}

/// Twin of the two shadow-volume depth passes: per coarse texel, the reverse-Z depth
/// (near / view depth) of the nearest and of the farthest polygon crossing in front of the near
/// plane, or the clear values 0 and 1 where there is none.
pub fn volume_depths(u: &VolumetricUniforms, geometry: &VolumeGeometry) -> (Vec<f32>, Vec<f32>) {
    let (w, h) = (u.sizes[0], u.sizes[1]);
    let eye = Vec3::from_slice(&u.eye);
    let near = u.eye[3];
    let mut nearest = vec![0.0f32; (w * h) as usize];
    let mut farthest = vec![1.0f32; (w * h) as usize];
    for j in 0..h {
        for i in 0..w {
            let pix = sample_pixel(u, (i, j));
            let (dir, len) = camera_ray(u, Vec2::new(pix.0 as f32 + 0.5, pix.1 as f32 + 0.5));
            for tri in geometry.vertices.chunks_exact(3) {
                if let Some(t) = ray_triangle(eye, dir, [tri[0], tri[1], tri[2]]) {
                    let view_depth = t as f32 / len;
                    if view_depth >= near {
                        let d = near / view_depth;
                        let k = (j * w + i) as usize;
                        nearest[k] = nearest[k].max(d);
                        farthest[k] = farthest[k].min(d);
                    }
                }
            }
        }
    }
    (nearest, farthest)
}

/// The unit-intensity airlight over [0, x] of a ray at angle `gamma` from the light, looked up in
/// an F′ table exactly as the scattering shader does (bilinear in the table, divided by the
/// clamped sin γ). `table` is [`f_prime_table`]`(beta, light_distance, width, height)`.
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
        march: [light_distance, 0.0, 0.0, 0.0],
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airlight::airlight;

    /// The interpolation error of the default F′ table (256 × 512) against the f64 airlight, as
    /// stated in docs/volumetric.md.
    #[test]
    fn default_f_prime_table_error() {
        let (beta, d) = (0.08f32, 7.75f32);
        let size = (256, 512);
        let table = f_prime_table(beta, d, size.0, size.1);
        let mut worst = [0.0f64; 3];
        for &gamma in &[
            0.003f32, 0.005, 0.01, 0.02, 0.05, 0.1, 0.3, 1.0, 2.0, 3.0, 3.13,
        ] {
            for &x in &[
                0.01f32, 0.5, 3.0, 7.0, 7.75, 8.5, 12.0, 30.0, 100.0, 1e3, 1e5,
            ] {
                let got = f64::from(f_prime_lookup(&table, size, d, gamma, x));
                let want = airlight(
                    f64::from(beta),
                    f64::from(d),
                    f64::from(x),
                    f64::from(gamma),
                );
                let rel = (got - want).abs() / want;
                let band = if gamma < 0.0123 {
                    0
                } else if gamma < 0.1 {
                    1
                } else {
                    2
                };
                worst[band] = worst[band].max(rel);
            }
        }
        // Within one column of the light (the glow), within 0.1 rad, and elsewhere. Measured:
        // 3.8e-3, 1.9e-3, 1.3e-3 (the last near x ≈ D, where rows are 4D/511 apart and the
        // integrand peaks over D·sin γ).
        assert!(
            worst[0] < 1e-2 && worst[1] < 4e-3 && worst[2] < 3e-3,
            "{worst:?}"
        );
        println!("default F′ table, worst relative error: {worst:?}");
    }
}
