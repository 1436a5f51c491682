//! A sphere over a ground plane under a point light in fog: the shortest complete use of
//! `VolumetricShadowPass`, and the issue's scene (unit sphere at (0, 1, 0), light at (2, 5, 1)
//! of intensity 40, β = 0.05, eye at (0, 2, 8)).
//!
//! ```text
//! cargo run --release --example fog_sphere -- [--width 512] [--height 512] [--out out]
//! ```
//!
//! Writes `fog_sphere.png` (tone-mapped), `fog_sphere_inscatter.exr` (the linear in-scattering
//! alone) and `fog_sphere_scene.json` (the scene and what it was rendered with, for other
//! renderers) into the output folder. The seed's hybrid 50 at half resolution
//! (`FogSettings::paper("sphere")`) is 0.2% relative RMSE from the exact reference at 512²
//! (`tests/paper_defaults.rs`).
//!
//! # Step by step
//!
//! The code of every step is in `crepuscular_dev::fog` (`render_fog`), shared with the other
//! fog examples and with the image regression test; this is what it does.
//!
//! 1. **A GPU context.** `GpuContext::new()` picks a headless adapter (`WGPU_BACKEND`,
//!    `WGPU_ADAPTER_NAME`) and gives `device` and `queue`; in an application, use your own.
//!    Here `context_with_float32_blending` asks for `FLOAT32_BLENDABLE` too where the adapter
//!    has it: the hybrid then draws its shadow volumes in one depth-tested pass instead of two
//!    (the same result), and `Method::Auto` may pick the light volume.
//! 2. **Your scene.** Render depth with `Camera::projection` into a `Depth32Float` texture with
//!    `TEXTURE_BINDING`, and HDR colour into an `Rgba16Float` target with `RENDER_ATTACHMENT`
//!    (here `SceneRenderer`: unshadowed Lambert surfaces under the same light).
//! 3. **The pass**, once:
//!    ```ignore
//!    let mut pass = VolumetricShadowPass::new(&device, &VolumetricShadowConfig::default())?;
//!    let sphere = pass.insert_mesh(&device, &Mesh::uv_sphere(Vec3::Y, 1.0, 64, 32));
//!    let occluders = [Occluder { mesh: sphere, transform: Mat4::IDENTITY }, /* ground */];
//!    ```
//! 4. **Prepare** each frame, and read the plan:
//!    ```ignore
//!    let frame = VolumetricFrame {
//!        camera: camera.into(), lights: light.into(), medium: Medium { beta: 0.05 },
//!        occluders: &occluders, method: Method::Hybrid { steps: 50 }, scale: Scale::Half,
//!        upsample: Upsample::default(), size: (width, height),
//!    };
//!    let plan = pass.prepare(&device, &queue, &frame)?;
//!    println!("{plan}"); // which stages run, are reused or skipped, and why
//!    ```
//!    Nothing is recorded yet: `prepare` builds the shadow volumes on the CPU, writes uniforms
//!    and builds the pipelines this frame needs.
//! 5. **Record** into your own encoder, after the scene, and **submit** yourself:
//!    ```ignore
//!    let mut encoder = device.create_command_encoder(&Default::default());
//!    // ... the scene's own passes ...
//!    pass.record(&mut encoder, &VolumetricTargets { depth: &depth_view, color: &hdr_view })?;
//!    queue.submit([encoder.finish()]);
//!    ```
//!    The pass blends colour·e^(−β·t) + in-scattering into `hdr_view`. Recording it over a
//!    target cleared to black gives the in-scattering alone (the EXR).
//! 6. **Read back** (`read_texels`), tone-map and write the files (`write_fog_outputs`).

use crepuscular_dev::args::{self, Args, Opt};
use crepuscular_dev::fog::{FogSettings, render_fog, write_fog_outputs};
use crepuscular_dev::scenes::sphere_scene;
use std::path::PathBuf;

const OPTS: &[Opt] = &[args::WIDTH, args::HEIGHT, args::OUT];

fn main() {
    let args = Args::parse("A sphere over a plane under a point light in fog.", OPTS);
    let size = args.size(512);
    let out = PathBuf::from(args.value("--out", "out".to_string()));
    if let Err(e) = run(size, &out) {
        eprintln!("fog_sphere: {e}");
        std::process::exit(1);
    }
}

fn run(size: (u32, u32), out: &std::path::Path) -> Result<(), String> {
    // Step 1: the context (prints the adapter it chose).
    // With FLOAT32_BLENDABLE where the adapter has it: the hybrid's shadow volumes then
    // take one depth-tested pass instead of two.
    let ctx = crepuscular_dev::targets::context_with_float32_blending()?;
    // Steps 2–5: scene, pass, prepare, record, submit, read back.
    let lights = [sphere_scene()];
    let image = render_fog(&ctx, &lights, size, &FogSettings::paper("sphere"))?;
    print!("{}", image.plans[0]);
    println!("GPU: {:.1} ms at {}×{}", image.gpu_ms[0], size.0, size.1);
    // Step 6: the files.
    for path in write_fog_outputs(out, "fog_sphere", &lights, &image)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
