//! Checks on caller-owned target views, shared by both passes' `record`, and the depth test
//! of a caller's depth convention.

use crate::Error;
use crate::scene::DepthConvention;

/// The depth test that keeps the nearer surface under `depth`: `Less` for standard depth,
/// `Greater` for reverse-Z.
pub fn depth_compare(depth: DepthConvention) -> wgpu::CompareFunction {
    match depth {
        DepthConvention::Standard => wgpu::CompareFunction::Less,
        DepthConvention::Reverse => wgpu::CompareFunction::Greater,
    }
}

/// Checks that the texture behind a caller's view has the configured `format`, the `usage` the
/// pass needs, the `size` the frame was prepared for, and one sample. `name` is the field of
/// the targets struct, used in the error.
pub(crate) fn check_target(
    name: &'static str,
    texture: &wgpu::Texture,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    size: (u32, u32),
) -> Result<(), Error> {
    check_target_samples(name, texture, format, usage, size, 1)
}

/// [`check_target`] for a target of `samples` samples per pixel.
pub(crate) fn check_target_samples(
    name: &'static str,
    texture: &wgpu::Texture,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
    size: (u32, u32),
    samples: u32,
) -> Result<(), Error> {
    let invalid = |reason: String| Error::InvalidArgument { name, reason };
    if texture.format() != format {
        return Err(invalid(format!(
            "format {:?}, expected {format:?}",
            texture.format()
        )));
    }
    if !texture.usage().contains(usage) {
        return Err(invalid(format!(
            "usage {:?} lacks {usage:?}",
            texture.usage()
        )));
    }
    if (texture.width(), texture.height()) != size {
        return Err(invalid(format!(
            "size {}×{}, but the frame was prepared for {}×{}",
            texture.width(),
            texture.height(),
            size.0,
            size.1
        )));
    }
    if texture.sample_count() != samples {
        return Err(invalid(if samples == 1 {
            "multisampled targets are not supported".into()
        } else {
            format!(
                "{} sample(s) per pixel, but the pass was configured for {samples}",
                texture.sample_count()
            )
        }));
    }
    Ok(())
}
