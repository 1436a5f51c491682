//! Tutorial: Sun et al.'s F table, how exact it is, and why the stable airlight exists.
//!
//! ```sh
//! cargo run --release --example ftable_demo -- --out out/ftable [--width 1024 --height 256 --u-max 32]
//! ```
//!
//! It writes, into `--out`:
//! - `f_table.exr` / `f_table.png` (log scale, 1e-3 to π/2): F(u, v) over u ∈ [0, u_max] (x) and v ∈ [0, π/2] (y, v = 0 at
//!   the bottom), the texels exactly as the GPU receives them (`FTable::texels`);
//! - `f_table_error.exr` / `f_table_error.png` (log scale, 1e-8 to 1e-2): |lookup − F| on a grid twice as fine, where
//!   `lookup` is the bilinear interpolation the shader does (`FTable::lookup`);
//! - `ftable.png`: both side by side (the README picture);
//! - `accuracy.md`: the table of stiff and extreme airlight cases in `docs/airlight.md`: Sun's
//!   closed form in f32 and f64 and the stable form in f64 and f32, against direct quadrature of
//!   the physical integral (`crepuscular::reference::airlight_physical`).
//!
//! Everything here is CPU-only; the GPU evaluates the same f32 form (`shaders/airlight.wgsl`),
//! which `tests/airlight_gpu.rs` checks on lavapipe.

use crepuscular::airlight::{AIRLIGHT_F32_MIN_SIN, FTable, airlight, airlight_f32, naive, sun_f};
use crepuscular::reference::airlight_physical;
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

struct Args {
    out: PathBuf,
    width: u32,
    height: u32,
    u_max: f32,
}

fn parse_args() -> Result<Args, String> {
    let mut args = Args {
        out: PathBuf::from("out/ftable"),
        width: FTable::DEFAULT_WIDTH,
        height: FTable::DEFAULT_HEIGHT,
        u_max: FTable::DEFAULT_U_MAX,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--out" => args.out = PathBuf::from(value()?),
            "--width" => args.width = value()?.parse().map_err(|e| format!("--width: {e}"))?,
            "--height" => args.height = value()?.parse().map_err(|e| format!("--height: {e}"))?,
            "--u-max" => args.u_max = value()?.parse().map_err(|e| format!("--u-max: {e}"))?,
            "--help" | "-h" => {
                return Err(
                    "usage: ftable_demo [--out DIR] [--width W] [--height H] [--u-max U]".into(),
                );
            }
            other => return Err(format!("unknown flag {other}")),
        }
    }
    Ok(args)
}

/// A perceptual-ish colour ramp (black → purple → orange → yellow) for t ∈ [0, 1].
fn ramp(t: f32) -> [u8; 3] {
    const STOPS: [[f32; 3]; 5] = [
        [0.0, 0.0, 0.02],
        [0.33, 0.06, 0.43],
        [0.73, 0.21, 0.33],
        [0.98, 0.55, 0.04],
        [0.99, 1.0, 0.64],
    ];
    let t = t.clamp(0.0, 1.0) * 4.0;
    let i = (t.floor() as usize).min(3);
    let f = t - i as f32;
    let mut rgb = [0u8; 3];
    for c in 0..3 {
        let v = STOPS[i][c] + f * (STOPS[i + 1][c] - STOPS[i][c]);
        rgb[c] = (v * 255.0).round() as u8;
    }
    rgb
}

/// Writes a single-channel field as an RGB f32 EXR (the value in every channel), flipped so that
/// row 0 of `data` (v = 0) is at the bottom of the image.
fn write_exr(path: &std::path::Path, w: u32, h: u32, data: &[f32]) -> Result<(), String> {
    let mut img = image::Rgb32FImage::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let v = data[((h - 1 - y) * w + x) as usize];
            img.put_pixel(x, y, image::Rgb([v, v, v]));
        }
    }
    img.save(path)
        .map_err(|e| format!("{}: {e}", path.display()))
}

/// Colour-maps a field (already normalised to [0, 1]) to an 8-bit image, v = 0 at the bottom.
fn to_png(w: u32, h: u32, data: &[f32]) -> image::RgbImage {
    image::RgbImage::from_fn(w, h, |x, y| {
        image::Rgb(ramp(data[((h - 1 - y) * w + x) as usize]))
    })
}

/// The stiff and extreme cases of `docs/airlight.md`: (name, β, D_sv, D_vp, γ).
fn cases() -> Vec<(&'static str, f64, f64, f64, f64)> {
    vec![
        ("ordinary fog", 0.1, 5.0, 10.0, 1.0),
        ("light behind, thin", 0.1, 5.0, 20.0, 2.6),
        ("light behind, T_sv = 10", 0.5, 20.0, 30.0, 2.6),
        ("light behind, T_sv = 20", 1.0, 20.0, 30.0, 2.6),
        ("optically thick, T_sv = 200", 10.0, 20.0, 10.0, 3.0),
        ("γ = 1e-6, light on the ray", 0.1, 2.0, 5.0, 1e-6),
        ("γ = 1e-6, light beyond the ray", 0.1, 2.0, 1.0, 1e-6),
        ("γ = 0, light beyond the ray", 0.1, 2.0, 1.0, 0.0),
        ("γ = π − 1e-6", 0.1, 2.0, 5.0, PI - 1e-6),
        ("γ = π", 0.1, 2.0, 5.0, PI),
        ("thin, β = 1e-9", 1e-9, 3.0, 20.0, 1.5),
        ("viewer 1e-6 from the light", 0.1, 1e-6, 10.0, 1.5),
        ("long empty ray, 1e7", 1e-5, 10.0, 1e7, 1.2),
    ]
}

fn rel_err(got: f64, want: f64) -> String {
    if !got.is_finite() {
        return format!("{got}");
    }
    let e = if got == want {
        0.0
    } else {
        (got - want).abs() / want.abs()
    };
    format!("{e:.1e}")
}

fn accuracy_table() -> String {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "| case | β | D_sv | D_vp | γ | reference | Sun's form, f32 | Sun's form, f64 | stable, f64 | stable, f32 |"
    );
    let _ = writeln!(md, "|---|---|---|---|---|---|---|---|---|---|");
    for (name, beta, d, d_vp, g) in cases() {
        let truth = airlight_physical(beta, d, d_vp, g);
        let n32 = f64::from(naive::airlight_closed_form_f32(
            beta as f32,
            d as f32,
            d_vp as f32,
            g as f32,
        ));
        let n64 = naive::airlight_closed_form_f64(beta, d, d_vp, g);
        let ours = airlight(beta, d, d_vp, g);
        let (s, c) = (g.sin() as f32, g.cos() as f32);
        let ours32 = f64::from(airlight_f32(beta as f32, d as f32, d_vp as f32, c, s));
        let ours32_text = if ours32 == 0.0 && truth < 1e-38 {
            "0 (below f32 range)".to_string()
        } else if s < AIRLIGHT_F32_MIN_SIN && c > 0.0 && d_vp >= d {
            format!("{} (the γ ≥ 1e-5 clamp)", rel_err(ours32, truth))
        } else {
            rel_err(ours32, truth)
        };
        let _ = writeln!(
            md,
            "| {name} | {beta:e} | {d:e} | {d_vp:e} | {g:.7} | {truth:.4e} | {} | {} | {} | {} |",
            rel_err(n32, truth),
            rel_err(n64, truth),
            rel_err(ours, truth),
            ours32_text,
        );
    }
    md.push_str(
        "\nEach entry after the reference is the relative error |L − L_ref|/L_ref; `NaN` and `inf` are\n\
         what the form returned. The reference is direct adaptive quadrature of the physical integral\n\
         in x (`reference::airlight_physical`, relative tolerance 1e-12). The f32 columns take their\n\
         inputs rounded to f32, so part of their error is the rounding of γ itself.\n",
    );
    md
}

fn main() {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    if let Err(e) = run(&args) {
        eprintln!("ftable_demo: {e}");
        std::process::exit(1);
    }
}

fn run(args: &Args) -> Result<(), String> {
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;
    let t0 = Instant::now();
    let table = FTable::new(args.width, args.height, args.u_max).map_err(|e| e.to_string())?;
    let build = t0.elapsed();
    let (w, h) = (table.width(), table.height());
    println!(
        "F table {w}×{h}, u ∈ [0, {}], v ∈ [0, π/2]: built in {:.0} ms",
        table.u_max(),
        build.as_secs_f64() * 1e3
    );
    write_exr(&args.out.join("f_table.exr"), w, h, table.texels())?;
    // log10 F from 1e-3 (black) to π/2 (yellow): F falls like 1/u, so a linear ramp hides it.
    let top = std::f32::consts::FRAC_PI_2.log10();
    let norm: Vec<f32> = table
        .texels()
        .iter()
        .map(|&f| (f.max(1e-6).log10() + 3.0) / (top + 3.0))
        .collect();
    let table_png = to_png(w, h, &norm);
    table_png
        .save(args.out.join("f_table.png"))
        .map_err(|e| e.to_string())?;

    // Error of the lookup on a grid twice as fine, offset from the texel centres.
    let (ew, eh) = (2 * (w - 1), 2 * (h - 1));
    let mut err = vec![0.0f32; (ew * eh) as usize];
    let mut max_abs = 0.0f64;
    for j in 0..eh {
        let v = (FRAC_PI_2 * (f64::from(j) + 0.5) / f64::from(eh)) as f32;
        for i in 0..ew {
            let u = (f64::from(table.u_max()) * (f64::from(i) + 0.5) / f64::from(ew)) as f32;
            let e = (f64::from(table.lookup(u, v)) - sun_f(f64::from(u), f64::from(v))).abs();
            max_abs = max_abs.max(e);
            err[(j * ew + i) as usize] = e as f32;
        }
    }
    println!("bilinear lookup: max |lookup − F| = {max_abs:.3e} on a {ew}×{eh} grid");
    write_exr(&args.out.join("f_table_error.exr"), ew, eh, &err)?;
    // log10 error from 1e-8 (black) to 1e-2 (yellow).
    let log_err: Vec<f32> = err
        .iter()
        .map(|&e| (e.max(1e-12).log10() + 8.0) / 6.0)
        .collect();
    let err_png = to_png(ew, eh, &log_err);
    err_png
        .save(args.out.join("f_table_error.png"))
        .map_err(|e| e.to_string())?;

    // Side by side, both resampled to 512×256.
    let left = image::imageops::resize(&table_png, 512, 256, image::imageops::FilterType::Triangle);
    let right = image::imageops::resize(&err_png, 512, 256, image::imageops::FilterType::Triangle);
    let mut sheet = image::RgbImage::new(1024 + 8, 256);
    image::imageops::replace(&mut sheet, &left, 0, 0);
    image::imageops::replace(&mut sheet, &right, 512 + 8, 0);
    sheet
        .save(args.out.join("ftable.png"))
        .map_err(|e| e.to_string())?;

    let t1 = Instant::now();
    let md = accuracy_table();
    println!(
        "\nAirlight: stiff and extreme cases ({:.0} ms)\n\n{md}",
        t1.elapsed().as_secs_f64() * 1e3
    );
    std::fs::write(args.out.join("accuracy.md"), &md).map_err(|e| e.to_string())?;
    println!("wrote {}", args.out.display());
    Ok(())
}
