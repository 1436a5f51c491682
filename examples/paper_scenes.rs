//! Renders every scene of the crate's two papers into one folder, and a contact sheet: the
//! fog scenes of Wyman & Ramsey 2008 (`fog_sphere`, `fog_sculpture`, `fog_spotlights`, through
//! `crepuscular_dev::fog`) and the environment-light scenes of ShaderX7 4.3 (`env_boxes`,
//! `env_robot`, through `crepuscular_dev::env`), each with the files its own example
//! writes. No references are computed, so it takes seconds.
//!
//! ```text
//! cargo run --release --example paper_scenes -- [--out out/paper_scenes] [--width 512] [--height 512]
//! ```
//!
//! `contact_sheet.png` tiles the tone-mapped images three to a row, in the order above (left
//! to right, top to bottom; the order is also written to `contact_sheet.txt`).

use crepuscular::env::EnvMethod;
use crepuscular_dev::args::{self, Args, Opt};
use crepuscular_dev::env::{
    boxes_setup, env_config, render_env_image, robot_setup, write_env_outputs,
};
use crepuscular_dev::fog::{FogSettings, render_fog, write_fog_outputs};
use crepuscular_dev::image_io::tone_map_srgb8;
use crepuscular_dev::scenes::{sculpture_scene, sphere_scene, spotlights_scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

const OPTS: &[Opt] = &[
    Opt {
        name: "--out",
        takes_value: true,
        help: "output folder (default out/paper_scenes)",
    },
    args::WIDTH,
    args::HEIGHT,
];

/// Tiles per row of the contact sheet.
const COLUMNS: u32 = 3;

fn main() {
    let args = Args::parse(
        "Renders every scene (fog and environment light) and a contact sheet.",
        OPTS,
    );
    let size = args.size(512);
    let out = PathBuf::from(args.value("--out", "out/paper_scenes".to_string()));
    if let Err(e) = run(size, &out) {
        eprintln!("paper_scenes: {e}");
        std::process::exit(1);
    }
}

fn run(size: (u32, u32), out: &Path) -> Result<(), String> {
    // With FLOAT32_BLENDABLE where the adapter has it: the hybrid's shadow volumes then
    // take one depth-tested pass instead of two.
    let ctx = crepuscular_dev::targets::context_with_float32_blending()?;
    println!("{}", ctx.describe());
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    // (name, tone-mapped sRGB8 tile).
    let mut tiles: Vec<(String, Vec<u8>)> = Vec::new();
    let fog = [
        ("fog_sphere", "sphere", vec![sphere_scene()]),
        ("fog_sculpture", "sculpture", vec![sculpture_scene()]),
        (
            "fog_spotlights",
            "spotlights",
            spotlights_scene("fog_spotlights"),
        ),
    ];
    for (name, paper, lights) in &fog {
        let start = Instant::now();
        // Each example's own defaults (`FogSettings::paper`).
        let image = render_fog(&ctx, lights, size, &FogSettings::paper(paper))?;
        write_fog_outputs(out, name, lights, &image)?;
        println!("{name}: {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
        tiles.push((
            name.to_string(),
            tone_map_srgb8(&image.color, lights[0].exposure),
        ));
    }
    for (name, setup) in [
        ("env_boxes", boxes_setup(None)),
        ("env_robot", robot_setup(None)),
    ] {
        let start = Instant::now();
        let (_, rgb) = render_env_image(
            &ctx,
            &setup,
            &env_config(64, 4),
            EnvMethod::default(), // SunAndSky: the sun keeps its shadows
            size,
        )?;
        write_env_outputs(out, name, &setup, size, &rgb)?;
        println!("{name}: {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
        tiles.push((name.to_string(), tone_map_srgb8(&rgb, setup.exposure)));
    }
    // The contact sheet.
    let (w, h) = size;
    let rows = (tiles.len() as u32).div_ceil(COLUMNS);
    let mut sheet = image::RgbImage::new(COLUMNS * w, rows * h);
    for (k, (_, tile)) in tiles.iter().enumerate() {
        let (cx, cy) = ((k as u32 % COLUMNS) * w, (k as u32 / COLUMNS) * h);
        for y in 0..h {
            for x in 0..w {
                let i = 3 * (y * w + x) as usize;
                sheet.put_pixel(
                    cx + x,
                    cy + y,
                    image::Rgb([tile[i], tile[i + 1], tile[i + 2]]),
                );
            }
        }
    }
    let path = out.join("contact_sheet.png");
    sheet
        .save(&path)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let order: Vec<&str> = tiles.iter().map(|(n, _)| n.as_str()).collect();
    let txt = out.join("contact_sheet.txt");
    std::fs::write(
        &txt,
        format!(
            "contact_sheet.png: {COLUMNS} tiles of {w}×{h} per row, left to right, top to bottom:\n{}\n",
            order.join("\n")
        ),
    )
    .map_err(|e| format!("{}: {e}", txt.display()))?;
    println!("wrote {} ({})", path.display(), order.join(", "));
    Ok(())
}
