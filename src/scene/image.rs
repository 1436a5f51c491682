//! Images on the CPU: [`LightTexture`] (a spotlight's projected texture) and what every image
//! of the crate shares, whatever it holds: opening a file with the `image` crate, and the one
//! check of a texel array (a non-zero size, one texel per pixel, every texel finite and ≥ 0)
//! that both [`LightTexture::new`] and [`EnvironmentMap::new`](super::EnvironmentMap::new)
//! make.
//!
//! Pure mathematics and file I/O: nothing here knows about wgpu.

use crate::Error;
use glam::Vec3;
use std::path::Path;

/// Checks the texels of a `width × height` image of linear RGB, row-major: the size is
/// non-zero, there is one texel per pixel, and every texel is finite and ≥ 0. `what` names
/// the image in the size error ("light texture", "environment map").
///
/// Errors: [`Error::InvalidSize`] for a zero size or a length mismatch,
/// [`Error::InvalidArgument`] (`texels`) for a negative or non-finite texel.
pub(crate) fn check_texels(
    what: &str,
    width: u32,
    height: u32,
    texels: &[Vec3],
) -> Result<(), Error> {
    let needed = width as usize * height as usize;
    if width == 0 || height == 0 || texels.len() != needed {
        return Err(Error::InvalidSize(format!(
            "a {width}×{height} {what} needs {needed} texels, got {}",
            texels.len()
        )));
    }
    if texels
        .iter()
        .any(|t| !(t.is_finite() && t.min_element() >= 0.0))
    {
        return Err(Error::InvalidArgument {
            name: "texels",
            reason: "every texel must be finite and ≥ 0".into(),
        });
    }
    Ok(())
}

/// Opens an image file with the `image` crate (the format from the file); a failure is an
/// [`Error::Image`] that names the path.
pub(crate) fn open_image(path: &Path) -> Result<image::DynamicImage, Error> {
    image::open(path).map_err(|e| Error::Image(format!("{}: {e}", path.display())))
}

/// A spotlight's projected texture on the CPU: linear RGB texels, row-major, row 0 at the top.
/// The GPU pass takes a texture view of the same image; [`LightTexture::sample`] is the lookup
/// both use: bilinear between texel centres, clamped to the edge.
#[derive(Clone, Debug, PartialEq)]
pub struct LightTexture {
    width: u32,
    height: u32,
    texels: Vec<Vec3>,
}

impl LightTexture {
    /// A texture from linear RGB texels. Errors: a zero size, a length mismatch, or a negative
    /// or non-finite texel.
    pub fn new(width: u32, height: u32, texels: Vec<Vec3>) -> Result<LightTexture, Error> {
        check_texels("light texture", width, height, &texels)?;
        Ok(LightTexture {
            width,
            height,
            texels,
        })
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major, row 0 at the top.
    pub fn texels(&self) -> &[Vec3] {
        &self.texels
    }

    /// Bilinear lookup at uv ∈ [0, 1]² (texel centres at ((i + ½)/w, (j + ½)/h)), clamped to the
    /// edge.
    pub fn sample(&self, uv: glam::Vec2) -> Vec3 {
        let x = (uv.x * self.width as f32 - 0.5).clamp(0.0, (self.width - 1) as f32);
        let y = (uv.y * self.height as f32 - 0.5).clamp(0.0, (self.height - 1) as f32);
        let (x0, y0) = (x.floor() as u32, y.floor() as u32);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (fx, fy) = (x - x0 as f32, y - y0 as f32);
        let at = |i: u32, j: u32| self.texels[(j * self.width + i) as usize];
        let top = at(x0, y0).lerp(at(x1, y0), fx);
        let bottom = at(x0, y1).lerp(at(x1, y1), fx);
        top.lerp(bottom, fy)
    }

    /// Loads a texture with the `image` crate (PNG, Radiance HDR, OpenEXR). 8- and 16-bit
    /// images are sRGB-decoded to linear; float images are taken as linear.
    pub fn load(path: &Path) -> Result<LightTexture, Error> {
        let img = open_image(path)?;
        let linear_float = matches!(
            img.color(),
            image::ColorType::Rgb32F | image::ColorType::Rgba32F
        );
        let rgb = img.to_rgb32f();
        let decode = |c: f32| {
            if linear_float {
                c
            } else if c <= 0.04045 {
                c / 12.92
            } else {
                ((c + 0.055) / 1.055).powf(2.4)
            }
        };
        let texels = rgb
            .pixels()
            .map(|p| Vec3::new(decode(p[0]), decode(p[1]), decode(p[2])))
            .collect();
        LightTexture::new(rgb.width(), rgb.height(), texels)
    }

    /// A procedural multi-coloured "cookie": a disc split into coloured sectors with a dark
    /// cross, the kind of slide the seed's Figure 4.2.5 projects.
    pub fn cookie(size: u32) -> LightTexture {
        let size = size.max(2);
        let colours = [
            Vec3::new(1.0, 0.2, 0.1),
            Vec3::new(0.2, 1.0, 0.2),
            Vec3::new(0.2, 0.3, 1.0),
            Vec3::new(1.0, 0.9, 0.2),
        ];
        let mut texels = Vec::with_capacity((size * size) as usize);
        for j in 0..size {
            for i in 0..size {
                let x = 2.0 * (i as f32 + 0.5) / size as f32 - 1.0;
                let y = 1.0 - 2.0 * (j as f32 + 0.5) / size as f32;
                let r = (x * x + y * y).sqrt();
                let sector = ((y.atan2(x) + std::f32::consts::PI) / std::f32::consts::FRAC_PI_2)
                    as usize
                    % 4;
                let bar = x.abs() < 0.06 || y.abs() < 0.06;
                let c = if r > 0.95 || bar {
                    Vec3::ZERO
                } else {
                    colours[sector]
                };
                texels.push(c);
            }
        }
        LightTexture::new(size, size, texels).expect("the cookie is a valid texture")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::EnvironmentMap;

    #[test]
    fn light_textures_and_environment_maps_reject_the_same_texels() {
        assert_eq!(
            LightTexture::new(2, 2, vec![Vec3::ONE; 3])
                .unwrap_err()
                .to_string(),
            Error::InvalidSize("a 2×2 light texture needs 4 texels, got 3".into()).to_string()
        );
        for (width, height, texels) in [
            (0, 4, vec![]),
            (3, 0, vec![]),
            (2, 2, vec![Vec3::ONE; 3]),
            (1, 1, vec![Vec3::new(-1.0, 0.0, 0.0)]),
            (1, 1, vec![Vec3::NAN]),
            (2, 1, vec![Vec3::ONE, Vec3::splat(f32::INFINITY)]),
        ] {
            let light = LightTexture::new(width, height, texels.clone()).unwrap_err();
            let env = EnvironmentMap::new(width, height, texels).unwrap_err();
            match (&light, &env) {
                (Error::InvalidSize(a), Error::InvalidSize(b)) => {
                    assert_eq!(a.replace("light texture", "environment map"), *b)
                }
                (
                    Error::InvalidArgument { name, reason },
                    Error::InvalidArgument {
                        name: env_name,
                        reason: env_reason,
                    },
                ) => {
                    assert_eq!(*name, "texels");
                    assert_eq!((name, reason), (env_name, env_reason));
                }
                _ => panic!("{width}×{height}: {light} but {env}"),
            }
        }
        assert!(LightTexture::new(1, 1, vec![Vec3::ZERO]).is_ok());
        assert!(EnvironmentMap::new(1, 1, vec![Vec3::ZERO]).is_ok());
    }
}
