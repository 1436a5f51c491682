//! The comparison of the image regression tests: a rendered 8-bit sRGB image against
//! `tests/reference_images/NAME.png` by NVIDIA's FLIP (the `nv-flip` crate: the reference
//! implementation's LDR metric at its default 67 pixels per degree; 0 for identical pixels, 1
//! for the largest perceptible difference). `CREPUSCULAR_BLESS=1` writes the reference instead;
//! on failure the actual image and the FLIP error map (magma colours) go to
//! `target/tmp/TEST/` (the test's `CARGO_TARGET_TMPDIR`) and their paths are printed.

use std::path::{Path, PathBuf};

/// What an image may differ from its reference by: the mean and the 99th percentile of the
/// per-pixel FLIP error. The largest single pixel is printed, not tested.
#[derive(Clone, Copy, Debug)]
pub struct Thresholds {
    /// The mean of the per-pixel FLIP error at most this.
    pub mean: f32,
    /// Its 99th percentile at most this.
    pub p99: f32,
}

/// `tests/reference_images/NAME.png` of the crepuscular checkout this crate sits in.
fn reference_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("dev/ sits in the crepuscular checkout")
        .join("tests/reference_images")
        .join(format!("{name}.png"))
}

fn save_png(path: &Path, (w, h): (u32, u32), rgb8: Vec<u8>) {
    image::RgbImage::from_raw(w, h, rgb8)
        .expect("width·height·3 bytes")
        .save(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
}

/// The per-pixel FLIP error's mean, 99th percentile and maximum.
#[derive(Clone, Copy, Debug)]
pub struct FlipStats {
    /// The mean.
    pub mean: f32,
    /// The 99th percentile.
    pub p99: f32,
    /// The largest pixel.
    pub max: f32,
}

/// The FLIP error map of `actual` against `reference` (both RGB8 of `size`) and its
/// statistics.
fn flip_error(
    reference: &[u8],
    actual: &[u8],
    (w, h): (u32, u32),
) -> (nv_flip::FlipImageFloat, FlipStats) {
    let error = nv_flip::flip(
        nv_flip::FlipImageRgb8::with_data(w, h, reference),
        nv_flip::FlipImageRgb8::with_data(w, h, actual),
        nv_flip::DEFAULT_PIXELS_PER_DEGREE,
    );
    let mut pool = nv_flip::FlipPool::from_image(&error);
    let stats = FlipStats {
        mean: pool.mean(),
        p99: pool.get_percentile(0.99, false),
        max: pool.max_value(),
    };
    (error, stats)
}

/// The FLIP statistics of `actual` against `reference`, both RGB8 of `size`: two renders
/// compared in memory (no reference file).
pub fn flip_stats(reference: &[u8], actual: &[u8], size: (u32, u32)) -> FlipStats {
    flip_error(reference, actual, size).1
}

/// Compares `actual` (RGB8, `size`) with the reference `name` of test binary `test`, whose
/// `CARGO_TARGET_TMPDIR` is `tmp`; blesses instead under `CREPUSCULAR_BLESS`. Panics (after
/// writing the images into `tmp/TEST/`) above `limit`.
pub fn compare(
    test: &str,
    tmp: &Path,
    name: &str,
    size: (u32, u32),
    actual: Vec<u8>,
    limit: Thresholds,
    note: &str,
) {
    let path = reference_path(name);
    if std::env::var_os("CREPUSCULAR_BLESS").is_some_and(|v| !v.is_empty()) {
        std::fs::create_dir_all(path.parent().expect("a folder")).expect("reference folder");
        save_png(&path, size, actual);
        println!("{name}: blessed {}", path.display());
        return;
    }
    let reference = image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: {e}; create it with CREPUSCULAR_BLESS=1 cargo test --release --test {test}",
                path.display()
            )
        })
        .to_rgb8();
    assert_eq!(reference.dimensions(), size, "{}: size", path.display());
    let (error, FlipStats { mean, p99, max }) = flip_error(reference.as_raw(), &actual, size);
    println!(
        "{name}: FLIP mean {mean:.5} (≤ {}), p99 {p99:.5} (≤ {}), max {max:.5}{note}",
        limit.mean, limit.p99
    );
    if mean > limit.mean || p99 > limit.p99 {
        let dir = tmp.join(test);
        std::fs::create_dir_all(&dir).expect("failure folder");
        let actual_path = dir.join(format!("{name}_actual.png"));
        let flip_path = dir.join(format!("{name}_flip.png"));
        save_png(&actual_path, size, actual);
        save_png(
            &flip_path,
            size,
            error.apply_color_lut(&nv_flip::magma_lut()).to_vec(),
        );
        panic!(
            "{name} differs from {}: FLIP mean {mean:.5} (max {}), p99 {p99:.5} (max {}).\n  \
             actual: {}\n  FLIP error map: {}\nIf the change is intended, regenerate with \
             CREPUSCULAR_BLESS=1 (see the test's docs).",
            path.display(),
            limit.mean,
            limit.p99,
            actual_path.display(),
            flip_path.display()
        );
    }
}
