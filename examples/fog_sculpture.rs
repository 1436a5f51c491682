//! A complex self-shadowing mesh in fog: the benchmark's sculpture (five stacked, pleated
//! crowns under a louvre of 24 slats, 5,088 triangles, lit from above so that the slats cut the
//! light into sheets that fall through the fog onto the crowns), or your own OBJ.
//!
//! ```text
//! cargo run --release --example fog_sculpture -- [--mesh model.obj] [--width 512] [--height 512] [--out out]
//! ```
//!
//! Writes `fog_sculpture.png`, `fog_sculpture_inscatter.exr`, `fog_sculpture_scene.json` and
//! the OBJ files it names into the output folder.
//!
//! It renders with `FogSettings::paper("sculpture")`: the hybrid with 100 steps at full
//! resolution and 1024² shadow-map faces, 1.8% relative RMSE from the exact reference at 512²
//! (`tests/paper_defaults.rs`; the seed's hybrid 50 at half resolution is 4.4%, in about a
//! third of the time; `docs/volumetric.md`, "The examples' defaults").
//!
//! # Step by step
//!
//! The steps are those of `fog_sphere` (its docs walk through them; the code is `render_fog`
//! in `crepuscular_dev::fog`): a `GpuContext`, the application's own depth and colour,
//! `VolumetricShadowPass::new` and one `insert_mesh` per mesh, `prepare` (read the plan),
//! `record` into your encoder after the scene, submit, read back. What changes with a complex
//! mesh:
//!
//! - **Any triangle soup works.** `insert_mesh` builds the mesh's edge adjacency once (vertices
//!   welded by exact position); the shadow volumes need neither closed nor manifold meshes, nor
//!   consistent winding, so an OBJ can be used as it is. `--mesh` reads `v` and `f` lines
//!   (polygons become fans), scales the model so that its largest extent is 3, and stands it
//!   on the ground under the sculpture's light.
//! - **The plan shows the cost.** The CPU builds one shadow-volume polygon per silhouette or
//!   boundary edge and two caps per triangle each time the light or the occluders move;
//!   `prepare` takes longer than for the sphere, and the march, between the nearest and
//!   farthest crossing only, covers more of each ray. An unchanged light reuses the shadow map.

use crepuscular_dev::args::{self, Args, Opt};
use crepuscular_dev::fog::{FogSettings, render_fog, write_fog_outputs};
use crepuscular_dev::scenes::{mesh_sculpture_scene, read_obj, sculpture_scene};
use std::path::{Path, PathBuf};
use std::time::Instant;

const OPTS: &[Opt] = &[
    Opt {
        name: "--mesh",
        takes_value: true,
        help: "a Wavefront OBJ to use instead of the procedural sculpture",
    },
    args::WIDTH,
    args::HEIGHT,
    args::OUT,
];

fn main() {
    let args = Args::parse("A self-shadowing sculpture (or an OBJ) in fog.", OPTS);
    let size = args.size(512);
    let out = PathBuf::from(args.value("--out", "out".to_string()));
    let mesh = args
        .has("--mesh")
        .then(|| PathBuf::from(args.value("--mesh", String::new())));
    if let Err(e) = run(size, &out, mesh.as_deref()) {
        eprintln!("fog_sculpture: {e}");
        std::process::exit(1);
    }
}

fn run(size: (u32, u32), out: &Path, mesh: Option<&Path>) -> Result<(), String> {
    let scene = match mesh {
        None => sculpture_scene(),
        Some(path) => {
            let file = path
                .file_name()
                .map_or("mesh.obj".into(), |f| f.to_string_lossy());
            let mesh = read_obj(path)?;
            println!("{}: {} triangles", path.display(), mesh.triangle_count());
            mesh_sculpture_scene("fog_sculpture", mesh, &format!("fog_sculpture_{file}"))
        }
    };
    println!("{} triangles in all", scene.triangle_count());
    // With FLOAT32_BLENDABLE where the adapter has it: the hybrid's shadow volumes then
    // take one depth-tested pass instead of two.
    let ctx = crepuscular_dev::targets::context_with_float32_blending()?;
    let lights = [scene];
    let start = Instant::now();
    let image = render_fog(&ctx, &lights, size, &FogSettings::paper("sculpture"))?;
    print!("{}", image.plans[0]);
    println!(
        "GPU: {:.1} ms at {}×{}; the whole frame with set-up {:.0} ms",
        image.gpu_ms[0],
        size.0,
        size.1,
        start.elapsed().as_secs_f64() * 1e3
    );
    for path in write_fog_outputs(out, "fog_sculpture", &lights, &image)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
