//! Image and raw-data files: linear RGB EXR (the in-scattering for other tools), tone-mapped
//! sRGB PNG (for people), and raw little-endian f32 files (the reference cache).
//!
//! Every image here is row-major RGB `f32`, three values per pixel, row 0 at the **top** (the
//! crate's convention; EXR and PNG store the top row first too).

use std::io::{Read as _, Write as _};
use std::path::Path;

/// Writes `rgb` (width·height·3 linear values) as a 32-bit float RGB OpenEXR file.
pub fn write_exr(path: &Path, width: u32, height: u32, rgb: &[f32]) -> Result<(), String> {
    assert_eq!(rgb.len(), (width * height * 3) as usize, "write_exr: size");
    let w = width as usize;
    exr::prelude::write_rgb_file(path, w, height as usize, |x, y| {
        let k = 3 * (y * w + x);
        (rgb[k], rgb[k + 1], rgb[k + 2])
    })
    .map_err(|e| format!("{}: {e}", path.display()))
}

/// Narkowicz's fit of the ACES filmic curve, applied per channel after multiplying by
/// `exposure`: maps [0, ∞) to [0, 1) with a soft shoulder, so bright shafts near the light do
/// not clip flat.
pub fn tone_map(linear: f32, exposure: f32) -> f32 {
    let x = (linear * exposure).max(0.0);
    ((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14)).clamp(0.0, 1.0)
}

/// The sRGB transfer function (linear [0, 1] → encoded [0, 1]).
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Tone-maps ([`tone_map`] then [`srgb_encode`]) linear RGB to 8-bit sRGB and writes a PNG.
pub fn write_png_tonemapped(
    path: &Path,
    width: u32,
    height: u32,
    rgb: &[f32],
    exposure: f32,
) -> Result<(), String> {
    assert_eq!(rgb.len(), (width * height * 3) as usize, "write_png: size");
    image::RgbImage::from_raw(width, height, tone_map_srgb8(rgb, exposure))
        .expect("the buffer has width·height·3 bytes")
        .save(path)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// The 8-bit sRGB values [`write_png_tonemapped`] writes: [`tone_map`], [`srgb_encode`], then
/// rounded to 0..=255.
pub fn tone_map_srgb8(rgb: &[f32], exposure: f32) -> Vec<u8> {
    rgb.iter()
        .map(|&v| (srgb_encode(tone_map(v, exposure)) * 255.0 + 0.5) as u8)
        .collect()
}

/// Drops every fourth value: RGBA texels → RGB.
pub fn rgba_to_rgb(rgba: &[f32]) -> Vec<f32> {
    rgba.chunks_exact(4)
        .flat_map(|t| [t[0], t[1], t[2]])
        .collect()
}

const RAW_MAGIC: &[u8; 8] = b"CRPf32v1";

/// Writes `values` as raw little-endian f32 after an 8-byte magic and a u64 count, via a
/// temporary file and a rename, so an interrupted run never leaves a truncated file behind.
pub fn write_f32_file(path: &Path, values: &[f32]) -> Result<(), String> {
    let tmp = path.with_extension("tmp");
    let mut bytes = Vec::with_capacity(16 + 4 * values.len());
    bytes.extend_from_slice(RAW_MAGIC);
    bytes.extend_from_slice(&(values.len() as u64).to_le_bytes());
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    let mut f = std::fs::File::create(&tmp).map_err(|e| format!("{}: {e}", tmp.display()))?;
    f.write_all(&bytes)
        .map_err(|e| format!("{}: {e}", tmp.display()))?;
    drop(f);
    std::fs::rename(&tmp, path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Reads a file written by [`write_f32_file`]; `None` when it is missing, has the wrong magic
/// or does not hold exactly `expected_len` values.
pub fn read_f32_file(path: &Path, expected_len: usize) -> Option<Vec<f32>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .ok()?
        .read_to_end(&mut bytes)
        .ok()?;
    if bytes.len() != 16 + 4 * expected_len || &bytes[..8] != RAW_MAGIC {
        return None;
    }
    let n = u64::from_le_bytes(bytes[8..16].try_into().ok()?);
    if n != expected_len as u64 {
        return None;
    }
    Some(
        bytes[16..]
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
    )
}
