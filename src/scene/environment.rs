//! Latitude–longitude HDR environment maps for image-based lighting (Colbert & Křivánek,
//! ShaderX7 4.3): loading (.hdr, .exr), two procedural maps that need no downloads, saving as
//! EXR, lookup, a mip chain, and the filtered-importance-sampling level of GPU Gems 3 ch. 20.
//!
//! Pure mathematics and file I/O: nothing here knows about wgpu.
//!
//! # Conventions
//! The same as [`crate::sampling::EnvMapSampler`]: texel (x, y), row 0 on top, covers
//! φ ∈ [2πx/w, 2π(x+1)/w] and θ ∈ [πy/h, π(y+1)/h], direction (sin θ cos φ, sin θ sin φ, cos θ),
//! z up. A `to_world` rotation (engines are y-up) is applied by the caller.

use super::image::{check_texels, open_image};
use crate::Error;
use glam::Vec3;
use std::f32::consts::PI;
use std::path::Path;

/// A latitude–longitude map of linear RGB radiance.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvironmentMap {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl EnvironmentMap {
    /// A map from row-major linear RGB texels. Errors: a zero size, a length mismatch, or a
    /// negative or non-finite texel.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Result<EnvironmentMap, Error> {
        check_texels("environment map", width, height, &texels)?;
        Ok(EnvironmentMap {
            width,
            height,
            texels,
        })
    }

    /// Loads a Radiance `.hdr` or OpenEXR `.exr` file (or any float image `image` reads) as
    /// linear RGB.
    pub fn load(path: &Path) -> Result<EnvironmentMap, Error> {
        let rgb = open_image(path)?.to_rgb32f();
        let texels = rgb.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
        EnvironmentMap::new(rgb.width(), rgb.height(), texels)
    }

    /// Saves the map as an RGB f32 OpenEXR file.
    pub fn save_exr(&self, path: &Path) -> Result<(), Error> {
        let mut img = image::Rgb32FImage::new(self.width, self.height);
        for (p, t) in img.pixels_mut().zip(&self.texels) {
            *p = image::Rgb([t.x, t.y, t.z]);
        }
        img.save(path)
            .map_err(|e| Error::Image(format!("{}: {e}", path.display())))
    }

    /// Width in texels (φ).
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels (θ).
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major, row 0 at θ = 0 (+z).
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// The texels as `width·height·3` floats, the layout [`crate::sampling::EnvMapSampler::new`]
    /// takes.
    pub fn rgb_floats(&self) -> Vec<f32> {
        self.texels.iter().flat_map(|t| t.to_array()).collect()
    }

    /// The texel holding direction `dir` (normalised here; a degenerate direction maps to the
    /// +z pole).
    pub fn texel_of(&self, dir: Vec3) -> (u32, u32) {
        let d = dir.normalize_or(Vec3::Z);
        let theta = d.z.clamp(-1.0, 1.0).acos();
        let mut phi = d.y.atan2(d.x);
        if phi < 0.0 {
            phi += 2.0 * PI;
        }
        let x = ((phi / (2.0 * PI)) * self.width as f32) as u32;
        let y = ((theta / PI) * self.height as f32) as u32;
        (x.min(self.width - 1), y.min(self.height - 1))
    }

    /// The radiance in direction `dir`: the texel holding it (nearest, so that it matches the
    /// piecewise-constant density of the sampler exactly).
    pub fn radiance(&self, dir: Vec3) -> Vec3 {
        let (x, y) = self.texel_of(dir);
        self.texels[(y * self.width + x) as usize]
    }

    /// A uniform map of radiance `c` (ambient-occlusion-like lighting).
    pub fn constant(width: u32, height: u32, c: Vec3) -> EnvironmentMap {
        EnvironmentMap {
            width: width.max(1),
            height: height.max(1),
            texels: vec![c; width.max(1) as usize * height.max(1) as usize],
        }
    }

    /// A procedural sky: a blue gradient over a darker ground, with a small, very bright sun
    /// (angular radius `sun_radius_deg`) in direction `sun_dir` (z up).
    pub fn sky(
        width: u32,
        height: u32,
        sun_dir: Vec3,
        sun_radius_deg: f32,
        sun_radiance: f32,
    ) -> EnvironmentMap {
        let sun = sun_dir.normalize_or(Vec3::Z);
        let cos_sun = sun_radius_deg.to_radians().cos();
        Self::from_fn(width, height, |d| {
            let sky = if d.z > 0.0 {
                Vec3::new(0.25, 0.45, 0.9).lerp(Vec3::new(0.7, 0.8, 1.0), 1.0 - d.z)
            } else {
                Vec3::new(0.12, 0.1, 0.08)
            };
            if d.dot(sun) >= cos_sun {
                Vec3::new(1.0, 0.95, 0.85) * sun_radiance
            } else {
                sky
            }
        })
    }

    /// A procedural studio: a dim grey dome with three rectangular soft boxes (key, fill and
    /// rim), each of radiance `box_radiance` at its centre.
    pub fn studio(width: u32, height: u32, box_radiance: f32) -> EnvironmentMap {
        // (centre direction, half extent in φ and θ, radiance scale).
        let boxes = [
            (Vec3::new(0.6, -0.5, 0.62), 0.25f32, 0.18f32, 1.0f32),
            (Vec3::new(-0.7, -0.3, 0.45), 0.3, 0.2, 0.4),
            (Vec3::new(-0.2, 0.9, 0.4), 0.15, 0.3, 0.7),
        ];
        Self::from_fn(width, height, |d| {
            let mut c = Vec3::splat(0.05);
            for (centre, hp, ht, scale) in boxes {
                let centre = centre.normalize();
                let (pc, tc) = (centre.y.atan2(centre.x), centre.z.acos());
                let (p, t) = (d.y.atan2(d.x), d.z.clamp(-1.0, 1.0).acos());
                let mut dp = (p - pc).abs();
                if dp > PI {
                    dp = 2.0 * PI - dp;
                }
                if dp <= hp && (t - tc).abs() <= ht {
                    c += Vec3::splat(box_radiance * scale);
                }
            }
            c
        })
    }

    /// A map whose texel (x, y) is f at the texel's centre direction.
    pub fn from_fn(width: u32, height: u32, f: impl Fn(Vec3) -> Vec3) -> EnvironmentMap {
        let (w, h) = (width.max(1), height.max(1));
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        for y in 0..h {
            let theta = PI * (y as f32 + 0.5) / h as f32;
            for x in 0..w {
                let phi = 2.0 * PI * (x as f32 + 0.5) / w as f32;
                let d = Vec3::new(
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                );
                texels.push(f(d));
            }
        }
        EnvironmentMap {
            width: w,
            height: h,
            texels,
        }
    }

    /// The next mip level: each output texel is the solid-angle-weighted mean of its 2×2
    /// parents (rows near the poles cover less solid angle). A side of 1 stays 1.
    pub fn downsample(&self) -> EnvironmentMap {
        let (w, h) = ((self.width / 2).max(1), (self.height / 2).max(1));
        let (fx, fy) = (self.width / w, self.height / h);
        let row_weight = |y: u32| {
            let t0 = PI * y as f32 / self.height as f32;
            let t1 = PI * (y + 1) as f32 / self.height as f32;
            t0.cos() - t1.cos()
        };
        let mut texels = Vec::with_capacity(w as usize * h as usize);
        for y in 0..h {
            for x in 0..w {
                let (mut sum, mut weight) = (Vec3::ZERO, 0.0);
                for dy in 0..fy {
                    let yy = y * fy + dy;
                    let rw = row_weight(yy);
                    for dx in 0..fx {
                        sum += self.texels[(yy * self.width + x * fx + dx) as usize] * rw;
                        weight += rw;
                    }
                }
                texels.push(if weight > 0.0 {
                    sum / weight
                } else {
                    Vec3::ZERO
                });
            }
        }
        EnvironmentMap {
            width: w,
            height: h,
            texels,
        }
    }

    /// The full mip chain, level 0 first, down to 1×1.
    pub fn mip_chain(&self) -> Vec<EnvironmentMap> {
        let mut chain = vec![self.clone()];
        while chain.last().is_some_and(|m| m.width > 1 || m.height > 1) {
            let next = chain
                .last()
                .map(EnvironmentMap::downsample)
                .expect("non-empty");
            chain.push(next);
        }
        chain
    }

    /// The filtered-importance-sampling mip level (GPU Gems 3 ch. 20, Eq. 13):
    /// l = max(½·log₂(Ω_s/Ω_p) + 1, 0), with Ω_s = 1/(N·p) the solid angle a sample stands for
    /// (p: its density per steradian, N: the number of samples) and Ω_p = 2π²·sin θ/(w·h) the
    /// solid angle of a level-0 texel at the sample's latitude; sin θ is clamped at the texel
    /// row nearest the pole, and l at `max_level`. Non-finite or non-positive input gives
    /// `max_level` (the widest filter) rather than NaN.
    pub fn fis_level(&self, dir: Vec3, pdf: f32, samples: u32, max_level: f32) -> f32 {
        let d = dir.normalize_or(Vec3::Z);
        let min_sin = (PI / (2.0 * self.height as f32)).sin();
        let sin_theta = (1.0 - d.z * d.z).max(0.0).sqrt().max(min_sin);
        let omega_p = 2.0 * PI * PI * sin_theta / (self.width as f32 * self.height as f32);
        let omega_s = 1.0 / (samples.max(1) as f32 * pdf);
        let l = 0.5 * (omega_s / omega_p).log2() + 1.0;
        if l.is_finite() {
            l.clamp(0.0, max_level)
        } else {
            max_level
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lookup_follows_the_sampler_convention() {
        let m = EnvironmentMap::from_fn(64, 32, |d| d.abs());
        for d in [
            Vec3::X,
            Vec3::Y,
            Vec3::Z,
            Vec3::NEG_Z,
            Vec3::new(0.3, -0.8, 0.2),
        ] {
            let got = m.radiance(d);
            assert!((got - d.normalize().abs()).length() < 0.12, "{d}: {got}");
        }
        assert_eq!(m.texel_of(Vec3::ZERO), m.texel_of(Vec3::Z));
        assert_eq!(m.texel_of(Vec3::Z).1, 0);
        assert_eq!(m.texel_of(Vec3::NEG_Z).1, 31);
    }

    #[test]
    fn mips_preserve_the_mean_radiance_over_the_sphere() {
        let m = EnvironmentMap::sky(128, 64, Vec3::new(0.3, 0.2, 0.9), 3.0, 500.0);
        let mean = |m: &EnvironmentMap| {
            let mut sum = Vec3::ZERO;
            for y in 0..m.height {
                let t0 = PI * y as f32 / m.height as f32;
                let t1 = PI * (y + 1) as f32 / m.height as f32;
                let w = (t0.cos() - t1.cos()) * 2.0 * PI / m.width as f32;
                for x in 0..m.width {
                    sum += m.texels[(y * m.width + x) as usize] * w;
                }
            }
            sum / (4.0 * PI)
        };
        let chain = m.mip_chain();
        assert_eq!(chain.last().map(|l| (l.width, l.height)), Some((1, 1)));
        let m0 = mean(&chain[0]);
        for level in &chain {
            assert!(
                (mean(level) - m0).length() < 1e-3 * m0.length(),
                "{}×{}",
                level.width,
                level.height
            );
        }
    }

    #[test]
    fn fis_level_is_monotone_and_clamped() {
        let m = EnvironmentMap::constant(256, 128, Vec3::ONE);
        let d = Vec3::new(1.0, 0.0, 0.2);
        let mut prev = f32::INFINITY;
        for k in 0..20 {
            let pdf = 0.01 * 2f32.powi(k);
            let l = m.fis_level(d, pdf, 64, 8.0);
            assert!(l <= prev && (0.0..=8.0).contains(&l));
            prev = l;
        }
        // At the pole the clamp keeps it finite; degenerate input gives the widest filter.
        assert!(m.fis_level(Vec3::Z, 1.0, 64, 8.0).is_finite());
        assert_eq!(m.fis_level(d, 0.0, 64, 8.0), 8.0);
        assert_eq!(m.fis_level(d, f32::NAN, 64, 8.0), 8.0);
    }

    #[test]
    fn bad_maps_are_errors_and_exr_round_trips() {
        assert!(EnvironmentMap::new(0, 4, vec![]).is_err());
        assert!(EnvironmentMap::new(2, 2, vec![Vec3::ONE; 3]).is_err());
        assert!(EnvironmentMap::new(1, 1, vec![Vec3::new(-1.0, 0.0, 0.0)]).is_err());
        assert!(EnvironmentMap::new(1, 1, vec![Vec3::NAN]).is_err());
        let m = EnvironmentMap::studio(32, 16, 20.0);
        let path =
            std::env::temp_dir().join(format!("crepuscular-envmap-{}.exr", std::process::id()));
        m.save_exr(&path).unwrap();
        let back = EnvironmentMap::load(&path).unwrap();
        let _ = std::fs::remove_file(&path);
        assert_eq!(back, m);
        assert!(EnvironmentMap::load(Path::new("/nonexistent/map.hdr")).is_err());
    }
}
