//! Twin of `shaders/volumetric/light_volume.wgsl`: the light volume built on the CPU from the
//! same shadow map, vertex for vertex as `build_light_volume` builds it, tiled as the tile pass
//! draws it ([`super::light_volume_tiles`]), then ray-cast (in place of the rasteriser) per coarse texel, each crossing adding ±F′(γ, min(t, t_surface)) as
//! `fs_light_volume` does, and resolved as `resolve_light_volume` does. Crossings nearer than
//! the light volume's near plane ([`clip_near`]) are left out, as the GPU clips them. A textured
//! spotlight's (`light_kind` 2) per-ray table is [`cookie_prefix`] (`cookie_prefix`), and its
//! crossings add ±C(min(t, t_surface)) in rgb ([`cookie_at`], `fs_light_volume_cookie`).

use super::common::{camera_ray, view_depth_from_depth};
use super::light_volume_tiles::{TileInputs, classify, emit, initial_indices};
use super::march::{SpotCuts, TexelsRgba, spot_interval, spot_lit_pieces};
use crate::airlight::AIRLIGHT_F32_MIN_SIN;
use crate::volumetric::geometry::{LIGHT_VOLUME_COOKIE_NODES, LIGHT_VOLUME_STEP};
use crate::volumetric::uniforms::{LightKind, VolumetricUniforms};
use glam::{Mat4, Vec2, Vec3, Vec4};
use std::f32::consts::PI;

/// The inputs of the light-volume stage, as the GPU sees them.
#[derive(Clone, Copy, Debug)]
pub struct LightVolumeInputs<'a> {
    /// The frame's uniforms ([`crate::volumetric::VolumetricShadowPass::uniforms`]); the light
    /// volume's radius is their `vsm_range`, the frame's ray extent.
    pub uniforms: &'a VolumetricUniforms,
    /// The shadow map's faces (six for a point light, one for a spotlight), face-major,
    /// row-major each.
    pub shadow_map: &'a [f32],
    /// The F′ table and its width and height.
    pub f_prime: (&'a [f32], u32, u32),
    /// The caller's depth buffer at full resolution, row-major.
    pub depth: &'a [f32],
    /// The view's world → clip, for culling tiles outside it as the tile pass does; `None`:
    /// every tile is kept (the result is the same: a culled tile is hit by no ray).
    pub view_proj: Option<Mat4>,
    /// A textured spotlight's texture as the GPU reads it (linear RGBA texels, row-major, row 0
    /// at the top) and its size; `None` reads as the 1×1 white texture.
    pub light_texture: Option<TexelsRgba<'a>>,
}

impl LightVolumeInputs<'_> {
    /// What the tile pass reads.
    pub fn tile_inputs(&self) -> TileInputs {
        let u = self.uniforms;
        let faces = if u.light_kind == 0 { 6 } else { 1 };
        TileInputs {
            radius: u.vsm_range,
            grid: u.shadow_map_size,
            faces,
            tan_half: if faces == 1 { u.tan_half_fov } else { 1.0 },
            view_proj: self.view_proj,
        }
    }
}

/// Face directions and up vectors of the cube shadow map (`CUBE_DIR`, `CUBE_UP`).
const CUBE: [([f32; 3], [f32; 3]); 6] = [
    ([1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
    ([-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]),
    ([0.0, 1.0, 0.0], [0.0, 0.0, 1.0]),
    ([0.0, -1.0, 0.0], [0.0, 0.0, -1.0]),
    ([0.0, 0.0, 1.0], [0.0, -1.0, 0.0]),
    ([0.0, 0.0, -1.0], [0.0, -1.0, 0.0]),
];

/// `face_axes`: right, up, forward of cube face `k`.
fn face_axes(k: usize) -> [Vec3; 3] {
    let f = Vec3::from_array(CUBE[k].0);
    let s = f.cross(Vec3::from_array(CUBE[k].1));
    [s, s.cross(f), f]
}

/// `texel_distance`: the texel of face `layer` holding face coordinates (x, y), or
/// `far_radius` where nothing is within the radius.
fn texel_distance(inp: &LightVolumeInputs<'_>, x: f32, y: f32, layer: usize) -> f32 {
    let u = inp.uniforms;
    let n = u.shadow_map_size as f32;
    let last = u.shadow_map_size as i32 - 1;
    let tx = (((x + 1.0) * 0.5 * n).floor() as i32).clamp(0, last);
    let ty = (((1.0 - y) * 0.5 * n).floor() as i32).clamp(0, last);
    texel_at(inp, tx, ty, layer)
}

/// `grid_coord`: −1, (2k − 1 − N)/N, +1.
fn grid_coord(k: u32, n: u32) -> f32 {
    if k == 0 {
        return -1.0;
    }
    if k == n + 1 {
        return 1.0;
    }
    (2 * k as i32 - 1 - n as i32) as f32 / n as f32
}

/// `texel_at`: the distance of texel (x, y) of `layer`, or `far_radius` where nothing is
/// within the radius.
fn texel_at(inp: &LightVolumeInputs<'_>, x: i32, y: i32, layer: usize) -> f32 {
    let u = inp.uniforms;
    let nn = u.shadow_map_size as usize;
    let d = inp.shadow_map[(layer * nn + y as usize) * nn + x as usize];
    if d >= u.vsm_range {
        inp.tile_inputs().far_radius().0
    } else {
        d
    }
}

/// `is_step`: two neighbouring texels' distances on different surfaces.
fn is_step(d0: f32, d1: f32) -> bool {
    (d0 - d1).abs() > LIGHT_VOLUME_STEP * d0.min(d1)
}

/// `direction_length`: |v| at face coordinates (a, b).
fn direction_length(inp: &LightVolumeInputs<'_>, faces: u32, a: f32, b: f32) -> f32 {
    if faces == 1 {
        let t = inp.uniforms.tan_half_fov;
        (1.0 + t * t * (a * a + b * b)).sqrt()
    } else {
        (1.0 + a * a + b * b).sqrt()
    }
}

/// `step_toward`: texel (x, y)'s move toward its neighbours that are steps, in texels (x to
/// the right, y down): half the mean of the unit vectors toward them, the midpoint contour.
fn step_toward(inp: &LightVolumeInputs<'_>, x: i32, y: i32, layer: usize) -> Vec2 {
    let n = inp.uniforms.shadow_map_size as i32;
    let at = |x: i32, y: i32| texel_at(inp, x, y, layer);
    let around = [
        at((x - 1).max(0), y),
        at((x + 1).min(n - 1), y),
        at(x, (y - 1).max(0)),
        at(x, (y + 1).min(n - 1)),
    ];
    let has = [x > 0, x + 1 < n, y > 0, y + 1 < n];
    toward_steps(at(x, y), around, has)
}

/// `toward_steps`: [`step_toward`] from a texel's distance `d0`, its four neighbours' (−x, +x,
/// −y, +y) and which of them exist.
fn toward_steps(d0: f32, around: [f32; 4], has: [bool; 4]) -> Vec2 {
    let step: [bool; 4] = std::array::from_fn(|k| has[k] && is_step(d0, around[k]));
    let one = |s: bool| if s { 1.0f32 } else { 0.0 };
    let count = step.iter().map(|&s| one(s)).sum::<f32>();
    let toward = Vec2::new(one(step[1]) - one(step[0]), one(step[3]) - one(step[2]));
    0.5 * toward / count.max(1.0)
}

/// `smoothed_toward`: the mean of the midpoint-contour points ([`step_toward`]) of texel
/// (x, y) and of its eight neighbours on its own side of the steps that move too, relative to
/// (x, y), in texels: the contour's staircase averaged over three texels along it. `d0` and
/// `m0`: the texel's distance and its own [`step_toward`].
fn smoothed_toward(
    inp: &LightVolumeInputs<'_>,
    (x, y): (i32, i32),
    layer: usize,
    d0: f32,
    m0: Vec2,
) -> Vec2 {
    if m0 == Vec2::ZERO {
        return m0;
    }
    let n = inp.uniforms.shadow_map_size as i32;
    let mut sum = m0;
    let mut count = 1.0f32;
    for dy in -1..=1 {
        for dx in -1..=1 {
            let (qx, qy) = (x + dx, y + dy);
            if (dx == 0 && dy == 0) || qx < 0 || qy < 0 || qx >= n || qy >= n {
                continue;
            }
            if is_step(d0, texel_at(inp, qx, qy, layer)) {
                continue;
            }
            let mq = step_toward(inp, qx, qy, layer);
            if mq != Vec2::ZERO {
                sum += Vec2::new(dx as f32, dy as f32) + mq;
                count += 1.0;
            }
        }
    }
    sum / count
}

/// `moved_vertex`: an interior vertex (texel (x, y) of `layer`, at face coordinates (a, b))
/// moved onto the silhouette's contour ([`smoothed_toward`]); its distance continues its own
/// surface; (a′, b′, d′).
fn moved_vertex(
    inp: &LightVolumeInputs<'_>,
    faces: u32,
    (x, y): (i32, i32),
    layer: usize,
    (a, b): (f32, f32),
) -> [f32; 3] {
    let u = inp.uniforms;
    let n = u.shadow_map_size as i32;
    let at = |x: i32, y: i32| texel_at(inp, x, y, layer);
    let d0 = at(x, y);
    let (lo_x, hi_x) = (at((x - 1).max(0), y), at((x + 1).min(n - 1), y));
    let (lo_y, hi_y) = (at(x, (y - 1).max(0)), at(x, (y + 1).min(n - 1)));
    let has = [x > 0, x + 1 < n, y > 0, y + 1 < n];
    let m0 = toward_steps(d0, [lo_x, hi_x, lo_y, hi_y], has);
    let m = smoothed_toward(inp, (x, y), layer, d0, m0);
    let texel = 2.0 / u.shadow_map_size as f32;
    let a1 = a + m.x * texel;
    let b1 = b - m.y * texel;
    if d0 >= u.vsm_range || (m.x == 0.0 && m.y == 0.0) {
        return [a1, b1, d0];
    }
    let (opp_x, has_x) = if m.x > 0.0 {
        (lo_x, has[0])
    } else {
        (hi_x, has[1])
    };
    let (opp_y, has_y) = if m.y > 0.0 {
        (lo_y, has[2])
    } else {
        (hi_y, has[3])
    };
    let weight_x = if has_x { m.x.abs() } else { 0.0 };
    let weight_y = if has_y { m.y.abs() } else { 0.0 };
    let len = |a: f32, b: f32| direction_length(inp, faces, a, b);
    let w0 = len(a, b) / d0;
    let wx = len(a - sign(m.x) * texel, b) / opp_x;
    let wy = len(a, b + sign(m.y) * texel) / opp_y;
    let w1 = w0 + weight_x * (w0 - wx) + weight_y * (w0 - wy);
    let d1 = len(a1, b1) / w1;
    let ok = w1 > 0.0 && d1 < u.vsm_range && d1 > 0.5 * d0 && d1 < 2.0 * d0;
    [a1, b1, if ok { d1 } else { d0 }]
}

/// WGSL's `sign`: −1, 0 or 1 (Rust's `signum` gives 1 for +0).
fn sign(v: f32) -> f32 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// `light_volume_vertex`: vertex (i, j) of face `face`, and its distance in w.
fn vertex(inp: &LightVolumeInputs<'_>, faces: u32, face: usize, i: u32, j: u32) -> Vec4 {
    let u = inp.uniforms;
    let n = u.shadow_map_size;
    let (a, b) = (grid_coord(i, n), -grid_coord(j, n));
    let light = Vec3::from_array(u.light);
    let interior = i > 0 && j > 0 && i <= n && j <= n;
    let texel = (i as i32 - 1, j as i32 - 1);
    if faces == 1 {
        let t = u.tan_half_fov;
        let [a, b, d] = if interior {
            moved_vertex(inp, faces, texel, 0, (a, b))
        } else {
            [a, b, texel_distance(inp, a, b, 0)]
        };
        let v = Vec3::from_array(u.spot_forward)
            + t * (a * Vec3::from_array(u.spot_right) + b * Vec3::from_array(u.spot_up));
        return (light + v.normalize() * d).extend(d);
    }
    let axes = face_axes(face);
    if interior {
        let [a, b, d] = moved_vertex(inp, faces, texel, face, (a, b));
        let v = axes[2] + a * axes[0] + b * axes[1];
        return (light + v.normalize() * d).extend(d);
    }
    let v = axes[2] + a * axes[0] + b * axes[1];
    let home = super::cube_face(v);
    let h = face_axes(home);
    let d = texel_distance(inp, v.dot(h[0]), v.dot(h[1]), home);
    (light + v.normalize() * d).extend(d)
}

/// What `build_light_volume` writes: each face's (N + 2)² vertices, then a spotlight's apex.
pub fn light_volume_vertices(inp: &LightVolumeInputs<'_>) -> Vec<Vec4> {
    let u = inp.uniforms;
    let faces = inp.tile_inputs().faces;
    let side = u.shadow_map_size + 2;
    let mut verts = Vec::with_capacity((faces * side * side + 1) as usize);
    for face in 0..faces {
        for j in 0..side {
            for i in 0..side {
                verts.push(vertex(inp, faces, face as usize, i, j));
            }
        }
    }
    verts.push(Vec3::from_array(u.light).extend(0.0));
    verts
}

/// The light volume's triangles in world space, each wound counter-clockwise seen from outside
/// (away from the light): what `build_light_volume` and the index list give the rasteriser.
pub fn light_volume_triangles(inp: &LightVolumeInputs<'_>) -> Vec<[Vec3; 3]> {
    let verts = light_volume_vertices(inp);
    let tiles = inp.tile_inputs();
    let (flags, bounds) = classify(&tiles, &verts);
    let (mut indices, sides) = initial_indices(tiles.grid, tiles.faces);
    let draws = emit(&tiles, &flags, &bounds, &mut indices);
    let mut out = Vec::new();
    let tri = |base: u32, t: [u32; 3]| t.map(|k| verts[(base + k) as usize].truncate());
    for [count, _, first, base, _] in draws {
        for t in indices[first as usize..(first + count) as usize]
            .as_chunks::<3>()
            .0
        {
            out.push(tri(base, *t));
        }
    }
    if tiles.faces == 1 {
        for t in indices[sides as usize..].as_chunks::<3>().0 {
            out.push(tri(0, *t));
        }
    }
    out
}

/// The near plane the GPU rasterises the light volume with: a thousandth of the eye's
/// distance to the light, at most the camera's near plane (at least a millionth of it).
pub fn clip_near(u: &VolumetricUniforms) -> f32 {
    crate::volumetric::geometry::light_volume_near(
        u.near,
        Vec3::from_array(u.eye),
        Vec3::from_array(u.light),
    )
}

/// The in-scattering per coarse texel (the red channel's value for a grey light, as
/// `u.intensity.x`), row-major: the light volume's signed F′ sums resolved. The red channel of
/// [`scatter_rgb`].
pub fn scatter(inp: &LightVolumeInputs<'_>) -> Vec<f32> {
    scatter_rgb(inp).into_iter().map(|c| c[0]).collect()
}

/// The in-scattering per coarse texel in rgb, row-major: the signed sums of F′ (untextured) or
/// of a textured spotlight's C ([`cookie_at`]) resolved, times `u.intensity`.
pub fn scatter_rgb(inp: &LightVolumeInputs<'_>) -> Vec<[f32; 3]> {
    let u = inp.uniforms;
    let (w, h) = (u.scattering_size[0], u.scattering_size[1]);
    let eye = Vec3::from_array(u.eye);
    let forward = Vec3::from_array(u.forward);
    let (right, up) = (Vec3::from_array(u.right), Vec3::from_array(u.up));
    let s = u.scale as u32;
    let mut sums = vec![Vec3::ZERO; (w * h) as usize];
    let textured = u.light_kind == LightKind::TexturedSpot as u32;
    let table = if textured {
        cookie_prefix(inp)
    } else {
        Vec::new()
    };
    let near = clip_near(u);
    // The coarse texels whose sample rays may cross `t`: its projected bounding box (the whole
    // view when it reaches behind the near plane).
    let texel_range = |t: &[Vec3; 3]| -> Option<(u32, u32, u32, u32)> {
        let mut lo = Vec2::splat(f32::INFINITY);
        let mut hi = Vec2::splat(f32::NEG_INFINITY);
        let depth = |p: &Vec3| (*p - eye).dot(forward);
        if t.iter().all(|p| depth(p) < near) {
            // Wholly nearer than the near plane: clipped.
            return None;
        }
        for p in t {
            let d = *p - eye;
            let z = d.dot(forward);
            if z <= near {
                return Some((0, w - 1, 0, h - 1));
            }
            let sx = d.dot(right) / (z * right.length_squared());
            let sy = d.dot(up) / (z * up.length_squared());
            let px = Vec2::new((sx + 1.0) * 0.5 * u.width, (1.0 - sy) * 0.5 * u.height);
            lo = lo.min(px);
            hi = hi.max(px);
        }
        // Sample pixel centres c·s + s/2 + ½ within [lo − 1, hi + 1].
        let to_coarse = |x: f32| (x - 0.5 - (s / 2) as f32) / s as f32;
        let (x0, x1) = (to_coarse(lo.x - 1.0).ceil(), to_coarse(hi.x + 1.0).floor());
        let (y0, y1) = (to_coarse(lo.y - 1.0).ceil(), to_coarse(hi.y + 1.0).floor());
        if x1 < 0.0 || y1 < 0.0 || x0 > (w - 1) as f32 || y0 > (h - 1) as f32 {
            return None;
        }
        Some((
            x0.max(0.0) as u32,
            (x1 as u32).min(w - 1),
            y0.max(0.0) as u32,
            (y1 as u32).min(h - 1),
        ))
    };
    let rays: Vec<Ray> = (0..h)
        .flat_map(|j| (0..w).map(move |i| (i, j)))
        .map(|c| setup_ray(inp, c))
        .collect();
    for t in light_volume_triangles(inp) {
        let Some((x0, x1, y0, y1)) = texel_range(&t) else {
            continue;
        };
        let normal = (t[1] - t[0]).cross(t[2] - t[0]);
        for j in y0..=y1 {
            for i in x0..=x1 {
                let ray = &rays[(j * w + i) as usize];
                let Some(dist) = intersect(eye, ray.dir, &t) else {
                    continue;
                };
                if dist / ray.len < near {
                    continue;
                }
                let t = dist.min(ray.t_end);
                let f = if textured {
                    cookie_at(inp, &table, (i, j), t)
                } else {
                    Vec3::splat(f_prime_at(inp, ray, t))
                };
                // Front face (the normal towards the eye): the ray enters the lit region.
                let front = normal.dot(ray.dir) < 0.0;
                sums[(j * w + i) as usize] += if front { -f } else { f };
            }
        }
    }
    let mut out = Vec::with_capacity(sums.len());
    for j in 0..h {
        for i in 0..w {
            let ray = &rays[(j * w + i) as usize];
            let c = Vec3::from_array(u.intensity)
                * (sums[(j * w + i) as usize].max(Vec3::ZERO) * ray.inv_sin);
            out.push(c.to_array());
        }
    }
    out
}

/// Möller–Trumbore: the distance along the unit ray `o + t·d` to triangle `t`, if it hits.
fn intersect(o: Vec3, d: Vec3, t: &[Vec3; 3]) -> Option<f32> {
    let e1 = t[1] - t[0];
    let e2 = t[2] - t[0];
    let p = d.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-30 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - t[0];
    let a = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&a) {
        return None;
    }
    let q = s.cross(e1);
    let b = d.dot(q) * inv;
    if b < 0.0 || a + b > 1.0 {
        return None;
    }
    let dist = e2.dot(q) * inv;
    (dist > 0.0).then_some(dist)
}

struct Ray {
    dir: Vec3,
    len: f32,
    t_end: f32,
    col: u32,
    col_w: f32,
    inv_sin: f32,
}

/// `setup_ray`.
fn setup_ray(inp: &LightVolumeInputs<'_>, coarse: (u32, u32)) -> Ray {
    let u = inp.uniforms;
    let pix = super::march::sample_pixel(u, coarse);
    let (dir, len) = camera_ray(u, Vec2::new(pix.0 as f32 + 0.5, pix.1 as f32 + 0.5));
    let depth = inp.depth[(pix.1 * u.width as u32 + pix.0) as usize];
    let t_end = view_depth_from_depth(u, depth) * len;
    let to_light = Vec3::from_array(u.light) - Vec3::from_array(u.eye);
    let l = to_light / to_light.length().max(1e-30);
    let sin_gamma = dir.cross(l).length();
    let gamma = sin_gamma.atan2(dir.dot(l));
    let width = inp.f_prime.1;
    let fx = (gamma / PI).clamp(0.0, 1.0) * (width - 1) as f32;
    let col = (fx.floor() as u32).min(width - 2);
    Ray {
        dir,
        len,
        t_end,
        col,
        col_w: (fx - col as f32).clamp(0.0, 1.0),
        inv_sin: 1.0 / sin_gamma.max(AIRLIGHT_F32_MIN_SIN),
    }
}

/// `f_prime_at`. The shader's fragments carry F′ times 2³² (`F_PRIME_FRAGMENT_SCALE` in
/// ray.wgsl, undone by the resolve) so that no difference between columns is subnormal where
/// the fragment stage flushes subnormals; a power of two is exact in f32 and the CPU does not
/// flush, so the twin sums F′ itself.
fn f_prime_at(inp: &LightVolumeInputs<'_>, ray: &Ray, x: f32) -> f32 {
    let (table, width, height) = inp.f_prime;
    let fy = (x / (x + inp.uniforms.light_distance)).clamp(0.0, 1.0) * (height - 1) as f32;
    let j0 = (fy.floor() as u32).min(height - 2);
    let ty = (fy - j0 as f32).clamp(0.0, 1.0);
    let at = |i: u32, j: u32| table[(j * width + i) as usize];
    let lo = at(ray.col, j0) + ray.col_w * (at(ray.col + 1, j0) - at(ray.col, j0));
    let hi = at(ray.col, j0 + 1) + ray.col_w * (at(ray.col + 1, j0 + 1) - at(ray.col, j0 + 1));
    lo + ty * (hi - lo)
}

/// What `cookie_prefix` writes for a textured spotlight: per coarse texel, layers
/// k = 0..=[`LIGHT_VOLUME_COOKIE_NODES`] of (C(x_k), F′(x_k)) at the nodes x_k cutting its ray's
/// part inside the frustum into equal nodes, C the emission-weighted airlight from the frustum
/// entry, the integral cut at ⌈lit_steps / nodes⌉ equal steps per node, at every
/// texel-centre line the ray crosses and at the cone falloff's cones ([`SpotCuts`]), each piece its F′
/// difference times the emission at its middle; zeros for a ray that misses the frustum. Layer-major, then row-major (the 3D
/// texture's order). The GPU's values are these times `F_PRIME_FRAGMENT_SCALE` (2³²).
pub fn cookie_prefix(inp: &LightVolumeInputs<'_>) -> Vec<[f32; 4]> {
    let u = inp.uniforms;
    let (w, h) = (u.scattering_size[0], u.scattering_size[1]);
    let nodes = LIGHT_VOLUME_COOKIE_NODES;
    let plane = (w * h) as usize;
    let mut out = vec![[0.0f32; 4]; plane * (nodes as usize + 1)];
    for j in 0..h {
        for i in 0..w {
            let ray = setup_ray(inp, (i, j));
            let (lo, hi) = spot_interval(u, ray.dir, ray.t_end);
            if hi <= lo {
                continue;
            }
            let at = |k: u32| (k as usize) * plane + (j * w + i) as usize;
            let sub = u.lit_steps.div_ceil(nodes).max(1);
            let node = (hi - lo) / nodes as f32;
            let mut cuts = SpotCuts::new(u, inp.light_texture, ray.dir, lo, hi);
            let mut prev = f_prime_at(inp, &ray, lo);
            let mut sum = Vec3::ZERO;
            out[at(0)] = [0.0, 0.0, 0.0, prev];
            for k in 0..nodes {
                let x0 = lo + k as f32 * node;
                let x1 = if k + 1 == nodes {
                    hi
                } else {
                    lo + (k + 1) as f32 * node
                };
                let f_prime = |x| f_prime_at(inp, &ray, x);
                sum += spot_lit_pieces(
                    u,
                    inp.light_texture,
                    f_prime,
                    ray.dir,
                    x0,
                    x1,
                    sub,
                    &mut cuts,
                    &mut prev,
                );
                out[at(k + 1)] = [sum.x, sum.y, sum.z, prev];
            }
        }
    }
    out
}

/// `cookie_at`: C(t) along the ray of coarse texel `coarse` from its `table` ([`cookie_prefix`]):
/// 0 before the frustum, C(hi) after it, inside node k the node's mean emission times the
/// airlight from x_k to t.
pub fn cookie_at(
    inp: &LightVolumeInputs<'_>,
    table: &[[f32; 4]],
    coarse: (u32, u32),
    t: f32,
) -> Vec3 {
    let u = inp.uniforms;
    let ray = setup_ray(inp, coarse);
    let (lo, hi) = spot_interval(u, ray.dir, ray.t_end);
    if hi <= lo || t <= lo {
        return Vec3::ZERO;
    }
    let nodes = LIGHT_VOLUME_COOKIE_NODES;
    let x = t.min(hi);
    let s = (x - lo) / (hi - lo) * nodes as f32;
    let k = (s.max(0.0) as u32).min(nodes - 1);
    let plane = (u.scattering_size[0] * u.scattering_size[1]) as usize;
    let texel = (coarse.1 * u.scattering_size[0] + coarse.0) as usize;
    let n0 = Vec4::from_array(table[k as usize * plane + texel]);
    let n1 = Vec4::from_array(table[(k as usize + 1) * plane + texel]);
    let f = f_prime_at(inp, &ray, x);
    let den = n1.w - n0.w;
    let w = if den > 0.0 {
        (f - n0.w) / den
    } else {
        s - k as f32
    };
    n0.truncate() + w.clamp(0.0, 1.0) * (n1.truncate() - n0.truncate())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point light's uniforms as the mesh reads them.
    fn point_uniforms(light: [f32; 3], n: u32, radius: f32) -> VolumetricUniforms {
        VolumetricUniforms {
            light,
            shadow_map_size: n,
            light_kind: 0,
            vsm_range: radius,
            ..Default::default()
        }
    }

    /// A spotlight at (0, 4, 0) looking down (right +x, up −z, tan ½fov = 0.5) with an n² map
    /// and radius 30, as the mesh reads it.
    fn spot_uniforms(n: u32) -> VolumetricUniforms {
        VolumetricUniforms {
            light: [0.0, 4.0, 0.0],
            shadow_map_size: n,
            light_kind: 1,
            vsm_range: 30.0,
            spot_right: [1.0, 0.0, 0.0],
            spot_up: [0.0, 0.0, -1.0],
            spot_forward: [0.0, -1.0, 0.0],
            tan_half_fov: 0.5,
            ..Default::default()
        }
    }

    /// The inputs that building the mesh reads (no F′ table, no depth, no culling).
    fn mesh_inputs<'a>(u: &'a VolumetricUniforms, shadow: &'a [f32]) -> LightVolumeInputs<'a> {
        LightVolumeInputs {
            light_texture: None,
            uniforms: u,
            shadow_map: shadow,
            f_prime: (&[], 2, 2),
            depth: &[],
            view_proj: None,
        }
    }

    /// Every directed edge of `tris` (but degenerate ones) has its reverse as often, at
    /// bit-identical positions: the mesh is closed and watertight.
    fn assert_closed(tris: &[[Vec3; 3]]) {
        let key = |p: Vec3| p.to_array().map(f32::to_bits);
        let mut edges = std::collections::HashMap::new();
        for t in tris {
            for k in 0..3 {
                let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
                *edges.entry((a, b)).or_insert(0i32) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            if a == b {
                continue;
            }
            let back = edges.get(&(b, a)).copied().unwrap_or(0);
            assert_eq!(
                count, back,
                "edge {a:?} → {b:?}: {count} one way, {back} back"
            );
        }
    }

    /// Every edge of the point light's volume is shared by exactly two triangles, in opposite
    /// directions, at bit-identical positions: the mesh is closed and watertight (the seams of
    /// the cube faces included), for a shadow map with occluders on every face and seam.
    #[test]
    fn the_point_light_volume_is_closed_and_watertight() {
        let n = 8u32;
        let shadow: Vec<f32> = (0..6 * n * n)
            .map(|k| {
                if k % 3 == 0 {
                    3.0e38
                } else {
                    1.0 + (k % 7) as f32 * 0.37
                }
            })
            .collect();
        let u = point_uniforms([0.3, 1.7, -0.2], n, 50.0);
        let inp = mesh_inputs(&u, &shadow);
        let tris = light_volume_triangles(&inp);
        assert_eq!(tris.len(), (6 * 2 * (n + 1) * (n + 1)) as usize);
        assert_closed(&tris);
    }

    /// The spotlight's volume (one face and the frustum's sides) is closed too.
    #[test]
    fn the_spotlight_volume_is_closed() {
        let n = 6u32;
        let shadow: Vec<f32> = (0..n * n)
            .map(|k| if k % 2 == 0 { 3.0e38 } else { 2.0 })
            .collect();
        let u = spot_uniforms(n);
        let inp = mesh_inputs(&u, &shadow);
        let tris = light_volume_triangles(&inp);
        let key = |p: Vec3| p.to_array().map(f32::to_bits);
        let mut edges = std::collections::HashMap::new();
        for t in &tris {
            for k in 0..3 {
                *edges
                    .entry((key(t[k]), key(t[(k + 1) % 3])))
                    .or_insert(0i32) += 1;
            }
        }
        for (&(a, b), &count) in &edges {
            assert_eq!(count, edges.get(&(b, a)).copied().unwrap_or(0));
        }
        // Outward: the signed volume (divergence theorem) is positive.
        let volume: f32 = tris.iter().map(|t| t[0].dot(t[1].cross(t[2])) / 6.0).sum();
        assert!(volume > 0.0, "signed volume {volume}");
    }

    /// The unnormalised direction of texel (tx, ty) of `spot_uniforms(n)`'s map (y = −1).
    fn texel_direction(n: u32, tx: f32, ty: f32) -> Vec3 {
        let a = (tx + 0.5) / n as f32 * 2.0 - 1.0;
        let b = 1.0 - (ty + 0.5) / n as f32 * 2.0;
        Vec3::new(0.5 * a, -1.0, -0.5 * b)
    }

    /// A map of `spot_uniforms(n)`: the plane y = 3 (one unit below the light) where
    /// `covered(tx, ty)`, nothing in the way elsewhere.
    fn plane_map(n: u32, covered: impl Fn(u32, u32) -> bool) -> Vec<f32> {
        (0..n * n)
            .map(|k| {
                let (tx, ty) = (k % n, k / n);
                if covered(tx, ty) {
                    texel_direction(n, tx as f32, ty as f32).length()
                } else {
                    3.0e38
                }
            })
            .collect()
    }

    /// Vertices `near` (on the plane y = 3) and `far` of row `j`, either side of a step
    /// between texel columns 3 and 4 of `spot_uniforms(8)`: in the same direction from the
    /// light, on the texel edge a = 0 (no component along spot_right), `near` on its plane.
    fn assert_on_the_middle_texel_edge(light: Vec3, near: Vec4, far: Vec4, j: usize) {
        let (dn, df) = (
            (near.truncate() - light).normalize(),
            (far.truncate() - light).normalize(),
        );
        assert!(dn.abs_diff_eq(df, 1e-6), "row {j}: {dn} and {df} differ");
        assert!(dn.x.abs() < 1e-6, "row {j}: {dn} is not on the texel edge");
        assert!(
            (near.y - 3.0).abs() < 1e-5,
            "row {j}: {near} is off its plane"
        );
    }

    /// Across a silhouette the two vertices either side meet on the texels' shared edge, so
    /// that the wall between them is radial (the shadow's boundary is the texel edge at every
    /// distance from the light, not a wall leaning across a texel), and the occluder's vertex
    /// stays on the occluder's plane; vertices away from the step are not moved.
    #[test]
    fn vertices_either_side_of_a_silhouette_meet_on_the_texel_edge() {
        let n = 8u32;
        let u = spot_uniforms(n);
        let light = Vec3::from_array(u.light);
        // The plane y = 3 (one unit below the light) over the left half of the frustum
        // (texel columns 0..3), nothing in the way over the right half.
        let dir = |tx: f32, ty: f32| texel_direction(n, tx, ty).normalize();
        let shadow = plane_map(n, |tx, _| tx < 4);
        let inp = mesh_inputs(&u, &shadow);
        let verts = light_volume_vertices(&inp);
        let side = (n + 2) as usize;
        let at = |i: usize, j: usize| verts[j * side + i];
        for j in 1..=n as usize {
            // Vertex i sits on texel i − 1: texel 3 is the plane's last, texel 4 the first far.
            let (near, far) = (at(4, j), at(5, j));
            assert_on_the_middle_texel_edge(light, near, far, j);
            assert!(far.w >= u.vsm_range, "row {j}: {far}");
            // One texel from the step, nothing moves: vertex 3 stays at its texel's centre.
            let centre = dir(2.0, (j - 1) as f32);
            let got = (at(3, j).truncate() - light).normalize();
            assert!(
                got.abs_diff_eq(centre, 1e-6),
                "row {j}: {got} moved from {centre}"
            );
        }
        assert_closed(&light_volume_triangles(&inp));
    }

    /// A diagonal silhouette (texels with x + y ≤ 7 on the plane, the rest far): the vertices
    /// either side of it meet on the straight line through the midpoints of the grid edges
    /// that cross it (x + y = 7.5 in texel-centre units), not on a staircase of texel corners.
    #[test]
    fn a_diagonal_silhouette_is_straight() {
        let n = 8u32;
        let u = spot_uniforms(n);
        let light = Vec3::from_array(u.light);
        let shadow = plane_map(n, |tx, ty| tx + ty <= 7);
        let inp = mesh_inputs(&u, &shadow);
        let verts = light_volume_vertices(&inp);
        let side = (n + 2) as usize;
        let mut on_line = 0;
        for j in 1..=n as usize {
            for i in 1..=n as usize {
                let (tx, ty) = (i - 1, j - 1);
                if tx + ty != 7 && tx + ty != 8 {
                    continue;
                }
                let v = verts[j * side + i].truncate() - light;
                // Face coordinates back from the direction (forward −y, right +x, up −z).
                let a = v.x / (0.5 * -v.y);
                let b = -v.z / (0.5 * -v.y);
                let x = (a + 1.0) * 0.5 * n as f32 - 0.5;
                let y = (1.0 - b) * 0.5 * n as f32 - 0.5;
                assert!(
                    (x + y - 7.5).abs() < 1e-4,
                    "texel ({tx}, {ty}): vertex at ({x}, {y}), off the line x + y = 7.5"
                );
                on_line += 1;
            }
        }
        assert_eq!(on_line, 15);
        assert_closed(&light_volume_triangles(&inp));
    }

    /// An occluder only 10% nearer the light than what lies behind it (as where a sphere rests
    /// on the ground) is a step too: the vertices either side meet on the texel edge, and each
    /// stays on its own plane. (With steps at 25% the wall leaned from one texel centre to the
    /// next there, and the sphere scene's light volume was 0.00022 off where brute force 300 is
    /// 0.00017; 0.00014 now.)
    #[test]
    fn a_silhouette_against_a_near_background_is_a_step() {
        let n = 8u32;
        let u = spot_uniforms(n);
        let light = Vec3::from_array(u.light);
        // The plane y = 3 over texel columns 0..3, the plane y = 2.9 (10% farther) elsewhere.
        let shadow: Vec<f32> = (0..n * n)
            .map(|k| {
                let (tx, ty) = (k % n, k / n);
                let d = texel_direction(n, tx as f32, ty as f32).length();
                if tx < 4 { d } else { 1.1 * d }
            })
            .collect();
        let inp = mesh_inputs(&u, &shadow);
        let verts = light_volume_vertices(&inp);
        let side = (n + 2) as usize;
        for j in 1..=n as usize {
            let (near, far) = (verts[j * side + 4], verts[j * side + 5]);
            assert_on_the_middle_texel_edge(light, near, far, j);
            assert!(
                (far.y - 2.9).abs() < 1e-5,
                "row {j}: {far} is off its plane"
            );
        }
        assert_closed(&light_volume_triangles(&inp));
    }

    /// A straight silhouette at a slope of 1:3 (texel centres below y = x/3 + 2.2 covered): the
    /// midpoint contour is a staircase around the line, and the smoothed contour the vertices
    /// move onto lies nearer it, on both sides of the step.
    #[test]
    fn a_shallow_silhouette_is_smoothed_toward_its_line() {
        let n = 16u32;
        let u = spot_uniforms(n);
        let line = |x: f32| x / 3.0 + 2.2;
        let shadow = plane_map(n, |tx, ty| (ty as f32) < line(tx as f32));
        let inp = mesh_inputs(&u, &shadow);
        let off = |p: Vec2| (p.y - line(p.x)).abs() / (1.0f32 + 1.0 / 9.0).sqrt();
        let (mut stair, mut smooth, mut worst, mut count) = (0.0f32, 0.0f32, 0.0f32, 0);
        for y in 0..n as i32 {
            for x in 2..n as i32 - 2 {
                let m = step_toward(&inp, x, y, 0);
                if m == Vec2::ZERO {
                    continue;
                }
                let centre = Vec2::new(x as f32, y as f32);
                let s = off(centre + smoothed_toward(&inp, (x, y), 0, texel_at(&inp, x, y, 0), m));
                stair += off(centre + m);
                smooth += s;
                worst = worst.max(s);
                count += 1;
            }
        }
        let (stair, smooth) = (stair / count as f32, smooth / count as f32);
        assert!(count >= 20, "{count} texels next to the step");
        assert!(
            smooth < 0.6 * stair && worst < 0.3,
            "mean distance from the line: staircase {stair}, smoothed {smooth} (worst {worst})"
        );
        assert_closed(&light_volume_triangles(&inp));
    }

    /// With a ground plane under the light and an occluder's step in it, most tiles of a
    /// 64² cube are drawn coarse (far or planar), and the mesh stays closed and watertight,
    /// with every edge split the same way from both sides.
    #[test]
    fn coarse_tiles_keep_the_volume_closed() {
        let n = 64u32;
        let light = Vec3::new(0.3, 2.0, -0.2);
        let mut shadow = Vec::new();
        for k in 0..6 {
            let axes = face_axes(k);
            for ty in 0..n {
                for tx in 0..n {
                    let x = (tx as f32 + 0.5) / n as f32 * 2.0 - 1.0;
                    let y = 1.0 - (ty as f32 + 0.5) / n as f32 * 2.0;
                    let v = (axes[2] + x * axes[0] + y * axes[1]).normalize();
                    // The ground y = 0; a box's top at y = 1 where the ray meets it first.
                    let mut d = if v.y < 0.0 { -light.y / v.y } else { 3.0e38 };
                    let top = (1.0 - light.y) / v.y;
                    let p = light + v * top;
                    if v.y < 0.0 && p.x.abs() < 0.4 && p.z.abs() < 0.3 {
                        d = top;
                    }
                    shadow.push(d);
                }
            }
        }
        let u = point_uniforms(light.to_array(), n, 60.0);
        let inp = mesh_inputs(&u, &shadow);
        let (flags, _) = classify(&inp.tile_inputs(), &light_volume_vertices(&inp));
        let coarse = flags.iter().filter(|f| **f & 1 != 0).count();
        let tris = light_volume_triangles(&inp);
        let fine = (6 * 2 * (n + 1) * (n + 1)) as usize;
        println!(
            "{coarse} of {} tiles coarse, {} triangles (full grid {fine})",
            flags.len(),
            tris.len()
        );
        assert!(coarse * 4 >= flags.len(), "{coarse} coarse tiles");
        assert!(tris.len() * 2 < fine, "{} triangles", tris.len());
        assert_closed(&tris);
        let volume: f32 = tris
            .iter()
            .map(|t| (t[0] - light).dot((t[1] - light).cross(t[2] - light)) / 6.0)
            .sum();
        assert!(volume > 0.0, "signed volume {volume}");
    }
}
