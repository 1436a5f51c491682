//! Several multi-coloured textured spotlights in fog: a sphere and two pillars lit by a
//! four-colour cookie, colour stripes and a gradient grid, each a square-frustum spotlight
//! projecting its texture, each casting its own shafts and shadows through the same medium.
//!
//! ```text
//! cargo run --release --example fog_spotlights -- [--width 512] [--height 512] [--out out]
//! ```
//!
//! Writes `fog_spotlights.png`, `fog_spotlights_inscatter.exr` (the three lights'
//! in-scattering, summed), `fog_spotlights_scene.json` (all three lights) and the OBJ and
//! texture files it names into the output folder.
//!
//! It renders with `FogSettings::paper("spotlights")`: the hybrid with 50 steps at full
//! resolution, 1.6% relative RMSE from the exact reference at 512² (`tests/paper_defaults.rs`;
//! at half resolution the upsampling smears the lights' apexes and frustum edges: 3.9%, at
//! about half the time; `docs/volumetric.md`, "The examples' defaults").
//!
//! # Step by step
//!
//! The steps are those of `fog_sphere` (its docs walk through them; the code is `render_fog`
//! in `crepuscular_dev::fog`), once per light:
//!
//! 1. a `GpuContext`; upload each light's texture with `gpu::create_light_texture` (a
//!    `LightTexture`, e.g. `LightTexture::load("slide.png")`) and take a view of it;
//! 2. render the scene's depth, and its surfaces lit by **this** light, into a colour target of
//!    this light's own;
//! 3. a `VolumetricShadowPass` per light (each keeps that light's shadow map and F′ table, so a
//!    light that does not move reuses them), the same meshes inserted into each;
//! 4. `prepare` with `Light::Spot { light, texture: Some(&view), lit_steps, placement }`, and
//!    read the plan;
//! 5. `record` into your encoder over this light's target; submit; read back;
//! 6. **add the lights' targets.**
//!
//! # Combining the lights
//!
//! Each pass here handles one light, and its composite both attenuates what is in the target by the
//! transmittance T = e^(−β·t) and adds the light's in-scattering S_k. Compositing all three
//! passes into one target would attenuate the surfaces three times, and the first light's
//! shafts by the passes after it. Instead each light's pass composites over the surfaces lit by
//! that light alone (L_k), and the three results are added:
//! Σ (T·L_k + S_k) = T·(L_1 + L_2 + L_3) + S_1 + S_2 + S_3, which is the physically right
//! image: the surfaces attenuated once, the in-scattering of every light added. (An engine
//! that shades all lights in one scene pass would instead hand all three lights to one pass,
//! `VolumetricFrame { lights: (&lights).into(), .. }`, which composites them over the scene
//! with one attenuation; see `docs/engine.md`.) The module docs of `crepuscular_dev::fog` say
//! the same with the details.

use crepuscular_dev::args::{self, Args, Opt};
use crepuscular_dev::fog::{FogSettings, render_fog, write_fog_outputs};
use crepuscular_dev::scenes::spotlights_scene;
use std::path::{Path, PathBuf};

const OPTS: &[Opt] = &[args::WIDTH, args::HEIGHT, args::OUT];

fn main() {
    let args = Args::parse("Three textured spotlights in fog.", OPTS);
    let size = args.size(512);
    let out = PathBuf::from(args.value("--out", "out".to_string()));
    if let Err(e) = run(size, &out) {
        eprintln!("fog_spotlights: {e}");
        std::process::exit(1);
    }
}

fn run(size: (u32, u32), out: &Path) -> Result<(), String> {
    // With FLOAT32_BLENDABLE where the adapter has it: the hybrid's shadow volumes then
    // take one depth-tested pass instead of two.
    let ctx = crepuscular_dev::targets::context_with_float32_blending()?;
    let lights = spotlights_scene("fog_spotlights");
    let image = render_fog(&ctx, &lights, size, &FogSettings::paper("spotlights"))?;
    for (k, (plan, ms)) in image.plans.iter().zip(&image.gpu_ms).enumerate() {
        let file = lights[k]
            .spot
            .as_ref()
            .map_or("", |s| s.texture_file.as_str());
        println!("light {} ({file}): GPU {ms:.1} ms\n{plan}", k + 1);
    }
    for path in write_fog_outputs(out, "fog_spotlights", &lights, &image)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}
