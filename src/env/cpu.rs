//! CPU twins of the environment-light pass's stages: the same arithmetic as the WGSL in
//! `shaders/env/`, in plain Rust, so that tests can compare the GPU's output with them on
//! small inputs (and so that the maths can be read without wgpu).
//!
//! | stage | shader | twin |
//! |---|---|---|
//! | directions | (CPU only) | [`draw_directions`] |
//! | shadow-map fit | `env/shadow.wgsl` | [`fit_shadow_map`] |
//! | PCF test | `env/common.wgsl` `shadow_lit` | [`shadow_lit`] |
//! | visibility | `env/visibility.wgsl` | [`vertex_visibility`] |
//! | lighting table | (CPU only, at `set_environment`) | [`lighting_table`]; [`lighting_lookup`] is `env/shade.wgsl`'s lookup |
//! | shading | `env/shade.wgsl` | [`shade`], [`shade_brute_force`] |

use crate::Error;
use crate::envmap::EnvironmentMap;
use crate::sampling::{EnvMapSampler, folded_hammersley};
use crate::scene::Material;
use crate::sh;
use glam::{DVec3, Mat3, Mat4, Vec3, Vec4};
use std::f32::consts::PI;

/// The receiver's offset along its normal before a shadow-map test, in texels of that map.
pub const NORMAL_OFFSET_TEXELS: f32 = 1.5;
/// The receiver's offset towards the light before a shadow-map test, in texels of that map.
pub const LIGHT_OFFSET_TEXELS: f32 = 1.0;
/// The largest radiance the mip-mapped environment copy holds (f16).
pub const ENV_TEXTURE_MAX: f32 = 65504.0;

/// One sampled direction of the environment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampledDirection {
    /// World-space unit direction (towards the environment).
    pub dir: Vec3,
    /// The sampler's density per steradian there.
    pub pdf: f32,
    /// The map's radiance there.
    pub radiance: Vec3,
    /// The SH projection weight w_k = 4π·(1/p_k)/Σ_j(1/p_j) (the weights sum to 4π).
    pub weight: f32,
}

/// Draws `n` directions ∝ luminance·sin θ with folded Hammersley points (i/n, Ψ₂(i)), turned to
/// the world by `to_world` (map z-up → world). An all-black map has no directions: the result
/// is empty (and everything it lights is black).
pub fn draw_directions(
    env: &EnvironmentMap,
    to_world: Mat3,
    n: u32,
) -> Result<Vec<SampledDirection>, Error> {
    if env.texels().iter().all(|t| t.max_element() <= 0.0) {
        return Ok(Vec::new());
    }
    let sampler = EnvMapSampler::new(
        &env.rgb_floats(),
        env.width() as usize,
        env.height() as usize,
    )?;
    let r = sh::orthonormal(to_world).as_mat3();
    let mut out: Vec<SampledDirection> = (0..n)
        .map(|i| {
            let (d, pdf) = sampler.sample(folded_hammersley(i, n));
            SampledDirection {
                dir: (r * d).normalize(),
                pdf,
                radiance: env.radiance(d),
                weight: 0.0,
            }
        })
        .collect();
    let inv_sum: f64 = out.iter().map(|s| 1.0 / f64::from(s.pdf)).sum();
    for s in &mut out {
        s.weight = (4.0 * std::f64::consts::PI / f64::from(s.pdf) / inv_sum) as f32;
    }
    Ok(out)
}

/// An orthographic shadow map's projection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowFit {
    /// World → clip (x, y in \[−1, 1\], depth in \[0, 1\] increasing away from the light).
    pub view_proj: Mat4,
    /// The world size of one texel (the larger of its two sides).
    pub texel: f32,
}

/// Fits an orthographic map looking along −`dir` to the points `corners` (the casters' world
/// bounding-box corners): the tight rectangle of their projection and their depth range, each
/// widened by 1% (and never thinner than 10⁻³ of the largest extent).
pub fn fit_shadow_map(dir: Vec3, corners: &[Vec3], size: u32) -> ShadowFit {
    let d = dir.normalize_or(Vec3::Y);
    let right = d.any_orthonormal_vector();
    let up = d.cross(right);
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for &p in corners {
        let q = Vec3::new(right.dot(p), up.dot(p), -d.dot(p));
        lo = lo.min(q);
        hi = hi.max(q);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        lo = Vec3::splat(-1.0);
        hi = Vec3::ONE;
    }
    let largest = (hi - lo).max_element().max(1e-6);
    let pad = (0.01 * (hi - lo)).max(Vec3::splat(1e-3 * largest));
    let (lo, hi) = (lo - pad, hi + pad);
    let ext = hi - lo;
    // Rows of the affine map q ↦ clip.
    let sx = 2.0 / ext.x;
    let sy = 2.0 / ext.y;
    let sz = 1.0 / ext.z;
    let row_x = Vec4::new(right.x * sx, right.y * sx, right.z * sx, -lo.x * sx - 1.0);
    let row_y = Vec4::new(up.x * sy, up.y * sy, up.z * sy, -lo.y * sy - 1.0);
    let row_z = Vec4::new(-d.x * sz, -d.y * sz, -d.z * sz, -lo.z * sz);
    let view_proj = Mat4::from_cols_array_2d(&[
        row_x.into(),
        row_y.into(),
        row_z.into(),
        [0.0, 0.0, 0.0, 1.0],
    ])
    .transpose();
    ShadowFit {
        view_proj,
        texel: ext.x.max(ext.y) / size.max(1) as f32,
    }
}

/// The 2×2 PCF test of `shaders/env/common.wgsl`: the fraction of the four texels around the
/// point's projection (bilinear weights, clamped to the edge) whose stored depth is ≥ the
/// point's depth. 1 (lit) outside the map's rectangle or depth range. `depth` is one layer,
/// row 0 at the top (clip y = +1).
pub fn shadow_lit(depth: &[f32], size: u32, view_proj: &Mat4, p: Vec3) -> f32 {
    let c = *view_proj * p.extend(1.0);
    let uv = glam::Vec2::new(0.5 * c.x + 0.5, 0.5 - 0.5 * c.y);
    if !(uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0 && c.z >= 0.0 && c.z <= 1.0) {
        return 1.0;
    }
    let t = uv * size as f32 - 0.5;
    let i0 = t.floor();
    let f = t - i0;
    let at = |x: f32, y: f32| {
        let xi = (x as i64).clamp(0, size as i64 - 1) as usize;
        let yi = (y as i64).clamp(0, size as i64 - 1) as usize;
        if c.z <= depth[yi * size as usize + xi] {
            1.0
        } else {
            0.0
        }
    };
    let a = at(i0.x, i0.y) * (1.0 - f.x) + at(i0.x + 1.0, i0.y) * f.x;
    let b = at(i0.x, i0.y + 1.0) * (1.0 - f.x) + at(i0.x + 1.0, i0.y + 1.0) * f.x;
    a * (1.0 - f.y) + b * f.y
}

/// The point a shadow-map test looks up for a receiver at `p` with unit normal `n`, towards
/// `dir`, in a map whose texels are `texel` wide: offset along the normal and towards the light.
pub fn biased_point(p: Vec3, n: Vec3, dir: Vec3, texel: f32) -> Vec3 {
    p + n * (NORMAL_OFFSET_TEXELS * texel) + dir * (LIGHT_OFFSET_TEXELS * texel)
}

/// The twin of `sh_basis` in `shaders/env/common.wgsl`: [`sh::eval_basis`] in f64, rounded to
/// f32. (The shader runs the same recurrence in f32, written with (x + iy)^m in place of
/// sin^m θ·e^{imφ}; the twin tests bound the difference.)
pub fn sh_basis_f32(bands: usize, dir: Vec3) -> Vec<f32> {
    let mut out = vec![0.0f64; bands * bands];
    sh::eval_basis(bands, dir.as_dvec3(), &mut out);
    out.into_iter().map(|x| x as f32).collect()
}

/// The visibility coefficients of one vertex at world position `p`, unit normal `n`:
/// v = P(1) − Σ_k w_k·(1 − V_k)·y(ω_k) over directions above the horizon, windowed. `lit(k, q)`
/// is the PCF test of map k at point q ([`shadow_lit`] on read-back maps), `texels[k]` map k's
/// texel size.
pub fn vertex_visibility(
    bands: usize,
    window: &[f64],
    p: Vec3,
    n: Vec3,
    directions: &[SampledDirection],
    texels: &[f32],
    lit: impl Fn(usize, Vec3) -> f32,
) -> Vec<f32> {
    let count = bands * bands;
    let mut v = vec![0.0f32; count];
    for (k, d) in directions.iter().enumerate() {
        if n.dot(d.dir) <= 0.0 {
            continue;
        }
        let occlusion = 1.0 - lit(k, biased_point(p, n, d.dir, texels[k]));
        if occlusion > 0.0 {
            let y = sh_basis_f32(bands, d.dir);
            for i in 0..count {
                v[i] -= d.weight * occlusion * y[i];
            }
        }
    }
    v[0] += 2.0 * PI.sqrt();
    for l in 0..bands {
        for c in &mut v[l * l..(l + 1) * (l + 1)] {
            *c *= window[l] as f32;
        }
    }
    v
}

/// The map level the lighting table integrates: the first mip level at most `max_width` wide.
pub fn lighting_level(env: &EnvironmentMap, max_width: u32) -> EnvironmentMap {
    let mut level = env.clone();
    while level.width() > max_width.max(1) {
        level = level.downsample();
    }
    level
}

/// The direction at the centre of texel (x, y) of a w×h lat-long grid (z up; the
/// [`EnvironmentMap`] convention).
pub fn texel_direction(x: u32, y: u32, w: u32, h: u32) -> Vec3 {
    let theta = PI * (y as f32 + 0.5) / h as f32;
    let phi = 2.0 * PI * (x as f32 + 0.5) / w as f32;
    Vec3::new(
        theta.sin() * phi.cos(),
        theta.sin() * phi.sin(),
        theta.cos(),
    )
}

/// Sub-cells per texel side that [`lighting_table`] integrates: enough that the level is
/// integrated on a grid of at least 64×32 cells (a texel of a coarse map spans a large part of
/// the hemisphere, and one point per texel misplaces its light badly: a 1×1 map would give
/// 1.23 instead of π under unit radiance).
pub fn lighting_subdivisions(width: u32, height: u32) -> (u32, u32) {
    (64u32.div_ceil(width.max(1)), 32u32.div_ceil(height.max(1)))
}

/// The diffuse lighting table: for each world normal n at the texel centres of a `size` lat-long
/// grid (z up), the SH coefficients T_i(n) = ∫ L(ω)·max(0, n·ω)·y_i(ω) dω of `level` (map
/// directions turned to the world by `to_world`), RGB, the map taken as piecewise constant per
/// texel and integrated over sub-cells of each texel ([`lighting_subdivisions`]), each at its
/// centre with its exact solid angle. Layout `[(ty·tw + tx)·L² + i]`. Rows of normals are
/// computed on all cores.
pub fn lighting_table(
    level: &EnvironmentMap,
    to_world: Mat3,
    bands: usize,
    size: (u32, u32),
) -> Vec<Vec3> {
    let r = sh::orthonormal(to_world).as_mat3();
    let (ew, eh) = (level.width(), level.height());
    let (sx, sy) = lighting_subdivisions(ew, eh);
    let (gw, gh) = (ew * sx, eh * sy);
    let count = bands * bands;
    // Every sub-cell's world direction, ΔΩ·L and basis.
    let mut cells = Vec::new();
    for gy in 0..gh {
        let t0 = PI * gy as f32 / gh as f32;
        let t1 = PI * (gy + 1) as f32 / gh as f32;
        let d_omega = 2.0 * PI / gw as f32 * (t0.cos() - t1.cos());
        for gx in 0..gw {
            let l = level.texels()[((gy / sy) * ew + gx / sx) as usize];
            if l.max_element() <= 0.0 {
                continue;
            }
            let w = r * texel_direction(gx, gy, gw, gh);
            cells.push((w, l * d_omega, sh_basis_f32(bands, w)));
        }
    }
    let row = |ty: u32| {
        let mut out = vec![Vec3::ZERO; size.0 as usize * count];
        for tx in 0..size.0 {
            let n = texel_direction(tx, ty, size.0, size.1);
            let base = tx as usize * count;
            for (w, l, y) in &cells {
                let c = n.dot(*w);
                if c <= 0.0 {
                    continue;
                }
                for i in 0..count {
                    out[base + i] += *l * (c * y[i]);
                }
            }
        }
        out
    };
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(size.1 as usize)
        .max(1);
    let mut rows: Vec<Vec<Vec3>> = vec![Vec::new(); size.1 as usize];
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let row = &row;
                scope.spawn(move || {
                    (0..size.1)
                        .filter(|ty| *ty as usize % threads == t)
                        .map(|ty| (ty, row(ty)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            for (ty, r) in h.join().unwrap_or_default() {
                rows[ty as usize] = r;
            }
        }
    });
    rows.into_iter().flatten().collect()
}

/// Bilinear lookup of [`lighting_table`] at world normal `n` (φ wraps, θ clamps), as
/// `shaders/env/shade.wgsl` does it.
pub fn lighting_lookup(table: &[Vec3], size: (u32, u32), bands: usize, n: Vec3) -> Vec<Vec3> {
    let count = bands * bands;
    let (cells, weights) = latlong_bilinear(n, size);
    (0..count)
        .map(|i| {
            cells
                .iter()
                .zip(weights)
                .map(|(c, w)| table[c * count + i] * w)
                .sum()
        })
        .collect()
}

/// The lat-long coordinates (u = φ/2π, v = θ/π, z up) of direction `d`.
fn latlong_uv(d: Vec3) -> glam::Vec2 {
    let d = d.normalize_or(Vec3::Z);
    let mut phi = d.y.atan2(d.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    glam::Vec2::new(phi / (2.0 * PI), d.z.clamp(-1.0, 1.0).acos() / PI)
}

/// The four texels (row-major indices) and bilinear weights of a `size` lat-long grid around
/// direction `d`, texel centres at (i + ½)/w, φ wrapping and θ clamping to the edge rows: the
/// lookups of `shaders/env/shade.wgsl` (the lighting table, and the sampler's filtering of
/// the mip chain).
fn latlong_bilinear(d: Vec3, size: (u32, u32)) -> ([usize; 4], [f32; 4]) {
    let uv = latlong_uv(d);
    let (w, h) = (i64::from(size.0), i64::from(size.1));
    let tx = uv.x * size.0 as f32 - 0.5;
    let ty = uv.y * size.1 as f32 - 0.5;
    let (x0, y0) = (tx.floor(), ty.floor());
    let (fx, fy) = (tx - x0, ty - y0);
    let cell = |x: f32, y: f32| {
        let xi = (x as i64).rem_euclid(w);
        let yi = (y as i64).clamp(0, h - 1);
        (yi * w + xi) as usize
    };
    (
        [
            cell(x0, y0),
            cell(x0 + 1.0, y0),
            cell(x0, y0 + 1.0),
            cell(x0 + 1.0, y0 + 1.0),
        ],
        [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ],
    )
}

/// Shadowed irradiance from visibility coefficients and the looked-up table:
/// clamp(Σ v_i T_i, 0, 2√π·T_0) per channel.
pub fn shadowed_irradiance(v: &[f32], t: &[Vec3]) -> Vec3 {
    let e: Vec3 = v.iter().zip(t).map(|(a, b)| *b * *a).sum();
    let unshadowed = (t[0] * (2.0 * PI.sqrt())).max(Vec3::ZERO);
    e.clamp(Vec3::ZERO, unshadowed)
}

/// The mip-mapped environment as the GPU samples it: f16-rounded levels, bilinear within a
/// level (φ wraps, θ clamps), linear between levels.
#[derive(Clone, Debug)]
pub struct EnvMips {
    levels: Vec<EnvironmentMap>,
}

impl EnvMips {
    /// The mip chain of `env`, each texel rounded to f16 and clamped to [`ENV_TEXTURE_MAX`].
    pub fn new(env: &EnvironmentMap) -> EnvMips {
        let levels = env
            .mip_chain()
            .into_iter()
            .map(|m| {
                let texels = m
                    .texels()
                    .iter()
                    .map(|t| {
                        Vec3::from(t.to_array().map(|c| {
                            crate::f16::f16_to_f32(crate::f16::f32_to_f16(c.min(ENV_TEXTURE_MAX)))
                        }))
                    })
                    .collect();
                EnvironmentMap::new(m.width(), m.height(), texels).unwrap_or(m)
            })
            .collect();
        EnvMips { levels }
    }

    /// The levels, 0 first.
    pub fn levels(&self) -> &[EnvironmentMap] {
        &self.levels
    }

    /// The largest level index.
    pub fn max_level(&self) -> f32 {
        (self.levels.len() - 1) as f32
    }

    /// Trilinear lookup in map direction `d` at level `level`.
    pub fn sample(&self, d: Vec3, level: f32) -> Vec3 {
        let level = level.clamp(0.0, self.max_level());
        let l0 = level.floor() as usize;
        let l1 = (l0 + 1).min(self.levels.len() - 1);
        let f = level - l0 as f32;
        let bilinear = |m: &EnvironmentMap| {
            let (cells, weights) = latlong_bilinear(d, (m.width(), m.height()));
            cells
                .iter()
                .zip(weights)
                .map(|(c, w)| m.texels()[*c] * w)
                .sum::<Vec3>()
        };
        bilinear(&self.levels[l0]) * (1.0 - f) + bilinear(&self.levels[l1]) * f
    }

    /// The FIS level for a sample of density `pdf` among `samples`, at map direction `d`
    /// ([`EnvironmentMap::fis_level`] on level 0).
    pub fn fis_level(&self, d: Vec3, pdf: f32, samples: u32) -> f32 {
        self.levels[0].fis_level(d, pdf, samples, self.max_level())
    }
}

/// Everything one pixel's shading needs (after texture lookups).
#[derive(Clone, Debug)]
pub struct ShadeInputs<'a> {
    /// The material, with textures already applied.
    pub material: Material,
    /// World unit normal (facing the viewer).
    pub n: Vec3,
    /// World unit direction towards the viewer.
    pub wo: Vec3,
    /// The interpolated visibility coefficients.
    pub visibility: &'a [f32],
    /// The looked-up lighting coefficients T_i(n) ([`lighting_lookup`]).
    pub lighting: &'a [Vec3],
    /// The mip-mapped environment.
    pub env: &'a EnvMips,
    /// World → map rotation (the transpose of `to_world`).
    pub to_map: Mat3,
    /// Glossy samples M.
    pub samples: u32,
}

/// The i-th of M lobe sample points, as the shader draws them: ((i + ½)/M, Φ₂(i)).
pub fn lobe_point(i: u32, m: u32) -> glam::Vec2 {
    glam::Vec2::new(
        (i as f32 + 0.5) / m as f32,
        (f64::from(i.reverse_bits()) * 2f64.powi(-32)) as f32,
    )
}

/// Evaluates the SH expansion and clamps it to [0, 1].
pub fn visibility_in(v: &[f32], bands: usize, dir: Vec3) -> f32 {
    let y = sh_basis_f32(bands, dir);
    v.iter()
        .zip(&y)
        .map(|(a, b)| a * b)
        .sum::<f32>()
        .clamp(0.0, 1.0)
}

fn frame(n: Vec3) -> (Vec3, Vec3) {
    let t = n.any_orthonormal_vector();
    (t, n.cross(t))
}

/// The shading of `shaders/env/shade.wgsl` (SH visibility): SH diffuse plus, for Phong and GGX,
/// the filtered-importance-sampled lobe attenuated by the SH visibility.
pub fn shade(inp: &ShadeInputs<'_>) -> Vec3 {
    let bands = (inp.visibility.len() as f64).sqrt() as usize;
    let e = shadowed_irradiance(inp.visibility, inp.lighting);
    let (n, wo) = (inp.n, inp.wo);
    let cos_o = n.dot(wo).max(1e-6);
    let m = inp.samples.max(1);
    let lookup = |wi: Vec3, pdf: f32| {
        let d = inp.to_map * wi;
        inp.env.sample(d, inp.env.fis_level(d, pdf, m))
    };
    match inp.material {
        Material::Lambert { albedo } => albedo / PI * e,
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => {
            let r = 2.0 * cos_o * n - wo;
            let (t, b) = frame(r);
            let mut sum = Vec3::ZERO;
            for i in 0..m {
                let xi = lobe_point(i, m);
                let cos_a = xi.x.powf(1.0 / (exponent + 1.0));
                let sin_a = (1.0 - cos_a * cos_a).max(0.0).sqrt();
                let phi = 2.0 * PI * xi.y;
                let wi = t * (sin_a * phi.cos()) + b * (sin_a * phi.sin()) + r * cos_a;
                let cos_i = n.dot(wi);
                if cos_i <= 0.0 {
                    continue;
                }
                let pdf = (exponent + 1.0) / (2.0 * PI) * cos_a.powf(exponent);
                let weight = (exponent + 2.0) / (exponent + 1.0) * cos_i;
                sum += lookup(wi, pdf) * (weight * visibility_in(inp.visibility, bands, wi));
            }
            albedo / PI * e + specular * sum / m as f32
        }
        Material::Ggx {
            albedo,
            f0,
            roughness,
        } => {
            let alpha = roughness * roughness;
            let a2 = alpha * alpha;
            let (t, b) = frame(n);
            let mut sum = Vec3::ZERO;
            for i in 0..m {
                let xi = lobe_point(i, m);
                let tan2 = a2 * xi.x / (1.0 - xi.x);
                let cos_h = 1.0 / (1.0 + tan2).sqrt();
                let sin_h = (1.0 - cos_h * cos_h).max(0.0).sqrt();
                let phi = 2.0 * PI * xi.y;
                let h = t * (sin_h * phi.cos()) + b * (sin_h * phi.sin()) + n * cos_h;
                let oh = wo.dot(h);
                let wi = 2.0 * oh * h - wo;
                let cos_i = n.dot(wi);
                if cos_i <= 0.0 || oh <= 0.0 {
                    continue;
                }
                let denom = cos_h * cos_h * a2 + sin_h * sin_h;
                let d = a2 / (PI * denom * denom);
                let pdf = d * cos_h / (4.0 * oh);
                let fresnel = f0 + (Vec3::ONE - f0) * (1.0 - wi.dot(h).clamp(0.0, 1.0)).powi(5);
                let vis = 0.5
                    / (cos_i * (cos_o * cos_o * (1.0 - a2) + a2).sqrt()
                        + cos_o * (cos_i * cos_i * (1.0 - a2) + a2).sqrt());
                let weight = fresnel * (4.0 * vis * cos_i * oh / cos_h);
                sum += lookup(wi, pdf) * weight * visibility_in(inp.visibility, bands, wi);
            }
            let f_view = f0 + (Vec3::ONE - f0) * (1.0 - cos_o).powi(5);
            albedo / PI * (Vec3::ONE - f_view) * e + sum / m as f32
        }
    }
}

/// The brute-force shading: Σ_k f(ω_k, ωo)·max(0, n·ω_k)·V_k·L_k/(N·p_k), with `lit(k)` the
/// pixel's PCF test against map k.
pub fn shade_brute_force(
    material: &Material,
    n: Vec3,
    wo: Vec3,
    directions: &[SampledDirection],
    lit: impl Fn(usize) -> f32,
) -> Vec3 {
    let count = directions.len().max(1) as f32;
    let mut sum = Vec3::ZERO;
    for (k, d) in directions.iter().enumerate() {
        let c = n.dot(d.dir);
        if c <= 0.0 {
            continue;
        }
        let v = lit(k);
        if v <= 0.0 {
            continue;
        }
        let f = material.brdf(n, d.dir, wo);
        sum += f * d.radiance * (c * v / (count * d.pdf));
    }
    sum
}

/// Whether a caster (bounding sphere `caster`) can shadow any point of a receiver (bounding
/// sphere `receiver`) from direction `dir`: the caster's shadow, the half-cylinder swept from
/// its sphere along −`dir`, meets the receiver's sphere.
pub fn caster_reaches(receiver: (Vec3, f32), caster: (Vec3, f32), dir: Vec3) -> bool {
    let (cr, rr) = (receiver.0.as_dvec3(), f64::from(receiver.1));
    let (cc, rc) = (caster.0.as_dvec3(), f64::from(caster.1));
    let d: DVec3 = dir.as_dvec3().normalize_or(DVec3::Y);
    let t = (-(cr - cc).dot(d)).max(0.0);
    let q = cc - t * d;
    (cr - q).length() <= rr + rc
}
