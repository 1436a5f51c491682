//! CPU twin of `shaders/env/shade.wgsl`: SH diffuse (Σ v_i·T_i(n), clamped), filtered
//! importance sampling of the Phong and GGX lobes weighted by the SH visibility (at every
//! sample, or once per pixel convolved with the lobe: [`lobe_visibility`]), and the
//! brute-force baseline (`fs_brute`).

use super::common::sh_basis_f32;
use super::directions::SampledDirection;
use super::environment::EnvMips;
use crate::scene::Material;
use glam::{Mat3, Vec3};
use std::f32::consts::PI;

/// Shadowed irradiance from visibility coefficients and the looked-up table:
/// clamp(Σ v_i T_i, 0, 2√π·T_0) per channel.
pub fn shadowed_irradiance(v: &[f32], t: &[Vec3]) -> Vec3 {
    let e: Vec3 = v.iter().zip(t).map(|(a, b)| *b * *a).sum();
    let unshadowed = (t[0] * (2.0 * PI.sqrt())).max(Vec3::ZERO);
    e.clamp(Vec3::ZERO, unshadowed)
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
    /// The looked-up lighting coefficients T_i(n) ([`lighting_lookup`](super::lighting_lookup)).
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

/// a_l(s) = (s + 1)·∫₀¹ t^s·P_l(t) dt for l < `bands` (at most 6): the band factors of the
/// normalised lobe (s + 1)/(2π)·cos^s about its axis, so that the lobe's convolution with an
/// SH expansion is Σ_l a_l·Σ_m v_lm·y_lm(axis) (a_0 = 1; a_1 = (s+1)/(s+2); a_2 = s/(s+3)).
/// WGSL `lobe_band`, written the same way.
pub fn lobe_bands(bands: usize, s: f32) -> Vec<f32> {
    let j = |k: f32| (s + 1.0) / (s + 1.0 + k);
    let all = [
        1.0,
        j(1.0),
        (3.0 * j(2.0) - 1.0) / 2.0,
        (5.0 * j(3.0) - 3.0 * j(1.0)) / 2.0,
        (35.0 * j(4.0) - 30.0 * j(2.0) + 3.0) / 8.0,
        (63.0 * j(5.0) - 70.0 * j(3.0) + 15.0 * j(1.0)) / 8.0,
    ];
    all[..bands.min(6)].to_vec()
}

/// V̄ = clamp(Σ_l a_l(s)·Σ_m v_lm·y_lm(axis), 0, 1): the SH visibility `v` convolved with the
/// normalised cos^s lobe about `axis` ([`lobe_bands`]), what [`shade_with`] weighs every
/// glossy sample by when asked for one visibility per pixel.
pub fn lobe_visibility(v: &[f32], axis: Vec3, s: f32) -> f32 {
    let bands = (v.len() as f64).sqrt() as usize;
    let a = lobe_bands(bands, s);
    let y = sh_basis_f32(bands, axis);
    let mut sum = 0.0f32;
    for (l, al) in a.iter().enumerate() {
        for i in l * l..(l + 1) * (l + 1) {
            sum += v[i] * al * y[i];
        }
    }
    sum.clamp(0.0, 1.0)
}

/// The cos^s exponent about the mirror direction that stands for a GGX lobe of α² = `a2`
/// (WGSL `ggx_lobe_exponent`): Walter et al.'s Phong NDF s_h = 2/α² − 2 about the half vector,
/// whose angles double about the mirror direction, s = s_h/4 (≥ 0).
pub fn ggx_lobe_exponent(a2: f32) -> f32 {
    (0.5 / a2 - 0.5).max(0.0)
}

fn frame(n: Vec3) -> (Vec3, Vec3) {
    let t = n.any_orthonormal_vector();
    (t, n.cross(t))
}

/// The shading of `shaders/env/shade.wgsl` (SH visibility): SH diffuse plus, for Phong and GGX,
/// the filtered-importance-sampled lobe attenuated by the SH visibility at every sample (the
/// paper's, [`EnvMethod::ShVisibility`](crate::env::EnvMethod::ShVisibility)).
pub fn shade(inp: &ShadeInputs<'_>) -> Vec3 {
    shade_with(inp, false)
}

/// [`shade`], with `lobe_visibility`: every glossy sample weighted by the pixel's one
/// lobe-convolved visibility ([`lobe_visibility`]; the default method's glossy shading) instead
/// of V_SH at the sample.
pub fn shade_with(inp: &ShadeInputs<'_>, lobe_visibility: bool) -> Vec3 {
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
            let lobe = lobe_visibility.then(|| self::lobe_visibility(inp.visibility, r, exponent));
            let v_at = |wi: Vec3| lobe.unwrap_or_else(|| visibility_in(inp.visibility, bands, wi));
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
                sum += lookup(wi, pdf) * (weight * v_at(wi));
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
            let lobe = lobe_visibility.then(|| {
                let r = 2.0 * cos_o * n - wo;
                self::lobe_visibility(inp.visibility, r, ggx_lobe_exponent(a2))
            });
            let v_at = |wi: Vec3| lobe.unwrap_or_else(|| visibility_in(inp.visibility, bands, wi));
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
                sum += lookup(wi, pdf) * weight * v_at(wi);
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
