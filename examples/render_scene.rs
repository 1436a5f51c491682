//! Renders any scene file (`NAME_scene.json`, fog or environment light, as the examples, the
//! benches and the viewer write them; schema in `docs/scene_files.md`) with any method, and
//! writes `NAME.png`, `NAME.exr` and the scene file of what was rendered; with `--reference`
//! also the exact reference (`NAME_reference.exr`), the error image (`NAME_error.exr`,
//! `NAME_error.png`) and the relative RMSE.
//!
//! ```text
//! cargo run --release --example render_scene -- out/fog_sphere_scene.json --method brute-force --steps 150 --reference
//! ```

use crepuscular_dev::scene_file::command::{OPTS, RenderSceneArgs, render_scene};
use crepuscular_dev::targets::context_with_float32_blending;

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    let args = match RenderSceneArgs::parse(&argv) {
        Ok(Some(args)) => args,
        Ok(None) => {
            println!(
                "Renders a scene file with any method.\n\nusage: render_scene FILE [options]\n{}",
                crepuscular_dev::args::usage("render_scene FILE", OPTS)
            );
            return;
        }
        Err(e) => {
            eprintln!("render_scene: {e}");
            std::process::exit(2);
        }
    };
    let run = || -> Result<(), String> {
        let ctx = context_with_float32_blending()?;
        println!("{}", ctx.describe());
        let bar = crepuscular_dev::progress::bar(1000, "reference");
        let progress = |f: f32| bar.set_position((f * 1000.0) as u64);
        let report = render_scene(&ctx, &args, &progress)?;
        bar.finish_and_clear();
        print!("{}", report.plans);
        if let Some(e) = report.rel_rmse {
            println!("relative RMSE against the exact reference: {e:.5}");
        }
        for p in &report.written {
            println!("wrote {}", p.display());
        }
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("render_scene: {e}");
        std::process::exit(1);
    }
}
