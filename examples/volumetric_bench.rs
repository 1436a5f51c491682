//! Time and error of `VolumetricShadowPass` on the current adapter: brute force against the
//! hybrid, full against reduced resolution, and the hybrid's speed-up at equal error, on the
//! issue's sphere scene, a self-shadowing sculpture, the canopy and the eye under the louvre
//! (point lights), the sphere under a textured spotlight (the light volume with its per-ray
//! table among the methods) and under the same spotlight untextured (`spotlights_plain`);
//! where the textured hybrid stops
//! paying off as the spotlight's frustum widens (the crossover sweep); and what variance shadow
//! maps cost and save. Everything is measured against the exact CPU reference. Writes images, the measurements as CSV and a
//! Markdown report made from them (a full run writes `docs/volumetric_bench.md`; the report's copy is
//! `docs/report/<adapter>/volumetric_bench.md`).
//!
//! ```text
//! cargo run --release --example volumetric_bench -- [--out DIR] [--width W] [--height H]
//!     [--frames N] [--crossover-frames N]
//!     [--scene sphere,sculpture,canopy,louvre_eye,spotlights,spotlights_plain,crossover]
//!     [--verbose] [--docs PATH] [--csv PATH] [--quick] [--report-only]
//! ```
//!
//! This file measures; `crepuscular_dev::volumetric_bench` holds what it measures (variants,
//! stage times, errors), writes and reads the measurement tables, and makes the report from
//! the tables alone with the prose of `dev/templates/volumetric_bench.md`. `--report-only`
//! makes the report again from the tables of an earlier run in `--out`, measuring nothing.
//!
//! # Using the pass in an engine loop
//!
//! The pass fits into a frame the caller owns: it reads the caller's depth buffer, blends into
//! the caller's HDR colour target, and never submits. This is what `Bench::timed_frame` below
//! does:
//!
//! ```ignore
//! // Once: create the pass and give it the shadow-casting meshes.
//! let config = VolumetricShadowConfig::default(); // Rgba16Float colour, Depth32Float depth
//! let mut pass = VolumetricShadowPass::new(&device, &config)?;
//! let sphere = pass.insert_mesh(&device, &Mesh::uv_sphere(Vec3::Y, 1.0, 64, 32));
//! let occluders = [Occluder { mesh: sphere, transform: Mat4::IDENTITY }];
//!
//! // Every frame:
//! // 1. render the scene as usual: depth (with `Camera::projection`, TEXTURE_BINDING usage)
//! //    and HDR colour (RENDER_ATTACHMENT);
//! // 2. describe the frame and let the pass decide what it needs;
//! let frame = VolumetricFrame {
//!     camera: camera.into(), lights: light.into(), medium: Medium { beta: 0.05 }, occluders: &occluders,
//!     method: Method::Hybrid { steps: 50 }, scale: Scale::Half,
//!     upsample: Upsample::default(), size: (width, height),
//! };
//! let plan = pass.prepare(&device, &queue, &frame)?; // plain data: print it, assert on it
//! // 3. record after the scene, into the same encoder (or `record_timed` with a GpuTimer);
//! pass.record(&mut encoder, &VolumetricTargets { depth: &depth_view, color: &hdr_view })?;
//! // 4. tone-map `hdr_view` to the swapchain, then submit the encoder yourself.
//! queue.submit([encoder.finish()]);
//! ```
//!
//! `prepare` reuses the light's shadow map and the F′ table while the light, the occluders,
//! β and the light's distance stay the same (the plan says `Reuse`), so a static light costs
//! less than a moving one; this benchmark reports both.
//!
//! # What is measured
//!
//! - **Time**: the time of every stage, from `record_timed` with a [`GpuTimer`], and of the
//!   whole submission by the wall clock (the pass time on a CPU adapter, whose timestamps can
//!   miss work), median over `--frames` frames after one warm-up frame, twice: with the light
//!   moved by a multiple of 10⁻⁴ before every frame, so that every stage runs (a moving light),
//!   and with an unchanged light (steady state: shadow map and F′ reused). The frames of all
//!   variants are interleaved, round by round, so that a busy moment on the machine hits them
//!   alike. `prepare`'s CPU time (shadow-volume construction) is reported apart.
//! - **Error**: the in-scattering the pass adds to a black colour target, against
//!   `reference::render_inscatter` (point lights) or `reference::render_spot_inscatter`
//!   (spotlights) at the same size (rel_tol 1e-5, cached in DIR): RMSE over the reference mean,
//!   and the 99th percentile and maximum of the per-pixel relative error over pixels above 1%
//!   of the mean.
//! - **Spotlights**: `LightTexture::cookie(64)` projected by a square frustum aimed at the
//!   sphere, uploaded with `create_light_texture`; brute force with equal steps over the
//!   frustum stretch (`StepPlacement::Uniform`) and with the seed's sampling planes
//!   (`SeedPlanes`), the textured hybrid with the planes, `lit_steps` = the method's steps,
//!   and the light volume with its per-ray table at 32, 64 and 150 `lit_steps` (quick: 32).
//!   The crossover sweep repeats the three at 150 steps over fields of view from 10° to 90°
//!   (`--crossover-frames` frames, by default as many as `--frames`) and reports the fraction
//!   of the view the frustum reaches.
//! - **Variance shadow maps**: the hybrid at a few step counts on a second pass built with
//!   `ShadowFilter::Vsm { bleed_reduction: 0.2 }`, against the PCF pass: the moments pass's
//!   timestamp, the difference in pass time, and where the PCF sweep reaches VSM's error.
//! - **Outputs** in DIR per scene and method: `NAME.png` (composite over a Lambert-shaded scene,
//!   tone-mapped), `NAME_inscatter.exr` (linear in-scattering alone) and `NAME_scene.json`,
//!   plus the OBJs and the spotlight texture (`spotlights_cookie.exr`) the scene files name, the
//!   measurement tables (`volumetric_bench.csv`, `volumetric_bench_scenes.csv`,
//!   `volumetric_bench_run.csv`: see `crepuscular_dev::volumetric_bench::tables`) and
//!   `volumetric_bench.md`; a full run (neither `--quick` nor `--scene`) also writes
//!   `docs/volumetric_bench.md`.

use crepuscular::gpu::{GpuContext, GpuTimer, create_light_texture};
use crepuscular::reference::{Bvh, frustum_interval};
use crepuscular::scene::{LightTexture, PointLight, SpotLight};
use crepuscular::volumetric::{
    Decision, HybridEdges, Light, Method, Occluder, ShadowFilter, Stage, StepPlacement, Upsample,
    VolumetricFrame, VolumetricPlan, VolumetricShadowConfig, VolumetricShadowPass,
    VolumetricTargets,
};
use crepuscular_dev::args::{Args, Opt};
use crepuscular_dev::image_io::{rgba_to_rgb, write_exr, write_png_tonemapped};
use crepuscular_dev::metrics::{ErrorStats, error_stats, median};
use crepuscular_dev::provenance::Provenance;
use crepuscular_dev::reference::{cached_inscatter, check_matches_render_inscatter};
use crepuscular_dev::render::SceneRenderer;
use crepuscular_dev::scenes::{
    SceneDesc, canopy_scene, louvre_eye_scene, sculpture_scene, sphere_scene, spotlight_scene,
};
use crepuscular_dev::targets::{
    best_hdr_format, color_target, context_with_float32_blending, depth_target, read_texels,
    record_clear, record_copy, wait_idle,
};
use crepuscular_dev::volumetric_bench::{
    BASELINE, Basis, Coverage, Measured, Measurements, REFERENCE_REL_TOL, RunInfo, SPOT_FOV,
    SceneReport, SceneSummary, Setup, StageTimes, VSM_BLEED, Variant, ms, report, tables,
};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::time::Instant;

const OPTS: &[Opt] = &[
    Opt {
        name: "--out",
        takes_value: true,
        help: "output folder (default out/volumetric_bench)",
    },
    Opt {
        name: "--width",
        takes_value: true,
        help: "image width (default 512; 128 with --quick)",
    },
    Opt {
        name: "--height",
        takes_value: true,
        help: "image height (default 512; 128 with --quick)",
    },
    Opt {
        name: "--frames",
        takes_value: true,
        help: "timed frames per method and mode, after one warm-up (default 5; 2 with --quick)",
    },
    Opt {
        name: "--crossover-frames",
        takes_value: true,
        help: "timed frames per mode in the crossover sweep (default: as --frames)",
    },
    Opt {
        name: "--scene",
        takes_value: true,
        help: "only these, comma-separated: sphere, sculpture, canopy, louvre_eye, spotlights, spotlights_plain, crossover (default all; docs/ is then not written unless --docs)",
    },
    Opt {
        name: "--verbose",
        takes_value: false,
        help: "print every timed frame: wall time, stage timestamps, plan decisions",
    },
    Opt {
        name: "--docs",
        takes_value: true,
        help: "also write the report here (default docs/volumetric_bench.md; not with --quick or --scene)",
    },
    Opt {
        name: "--csv",
        takes_value: true,
        help: "also write one line per scene and method here (what the report command reads)",
    },
    Opt {
        name: "--quick",
        takes_value: false,
        help: "a small smoke run: 128×128, 2 frames, a shorter sweep; docs/ is not written",
    },
    Opt {
        name: "--report-only",
        takes_value: false,
        help: "measure nothing: make the report again from the tables of an earlier run in --out (docs/ only with --docs)",
    },
];

/// The "every stage runs" frame number k (counted over all variants of a scene) moves the light
/// by k·NUDGE along (1, 1, 1): at most about 0.01 in a full run, so no frame repeats the light
/// of an earlier one and the in-scattering changes far less than the errors measured.
const NUDGE: f32 = 1e-4;

/// Everything a measurement needs that stays the same across variants of a scene.
struct Bench<'a> {
    ctx: &'a GpuContext,
    out: &'a Path,
    size: (u32, u32),
    timer: GpuTimer,
    basis: Basis,
    verbose: bool,
}

/// The GPU resources of one scene: one pass per scale (each keeps its own reduced-resolution
/// targets, shadow map and F′ table, so switching variants never reallocates) and one with
/// variance shadow maps, the scene's depth and colour, a spotlight's texture, and two targets
/// the pass draws into.
struct SceneGpu {
    /// Indexed by [`Variant::pass_index`]: PCF at each scale, then (where the scene measures
    /// them) variance shadow maps at scale 1; each holds the scene's meshes.
    passes: Vec<VolumetricShadowPass>,
    /// The spotlight's projected texture (`create_light_texture`), if the light is one; the
    /// view keeps the texture alive.
    light_view: Option<wgpu::TextureView>,
    /// The occluders, with the same `MeshId`s in every pass (inserted in the same order).
    occluders: Vec<Occluder>,
    depth: wgpu::Texture,
    scene_color: wgpu::Texture,
    /// Cleared to black before each frame: after the pass it holds the in-scattering alone.
    black: wgpu::Texture,
    /// The scene colour copied in, then the pass composited over it (the PNG).
    composite: wgpu::Texture,
}

/// A variant while it is being measured: its error frame's results and its timed frames.
struct InProgress {
    variant: Variant,
    error: ErrorStats,
    plan: Option<VolumetricPlan>,
    rebuild: Vec<StageTimes>,
    steady: Vec<StageTimes>,
    prepare: Vec<f64>,
    reuse_as_expected: bool,
}

impl Bench<'_> {
    /// Prepares and records one frame of `frame` with the pass of its scale into the black
    /// target (cleared first, in a submission of its own) and returns its plan, the CPU time of
    /// `prepare` and the stage times (GPU timestamps, and the wall-clock time of the
    /// submission).
    fn timed_frame(
        &mut self,
        gpu: &mut SceneGpu,
        pass_index: usize,
        frame: &VolumetricFrame<'_>,
    ) -> (VolumetricPlan, f64, StageTimes) {
        let ctx = self.ctx;
        let depth = gpu.depth.create_view(&Default::default());
        let color = gpu.black.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        record_clear(&mut encoder, &color, [0.0, 0.0, 0.0, 1.0]);
        ctx.queue.submit([encoder.finish()]);
        wait_idle(ctx);

        let pass = &mut gpu.passes[pass_index];
        let start = Instant::now();
        let plan = pass
            .prepare(&ctx.device, &ctx.queue, frame)
            .expect("prepare");
        let prepare_ms = start.elapsed().as_secs_f64() * 1e3;
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        pass.record_timed(
            &mut encoder,
            &VolumetricTargets {
                depth: &depth,
                color: &color,
            },
            &mut self.timer,
        )
        .expect("record");
        self.timer.resolve(&mut encoder);
        let commands = encoder.finish();
        let submitted = Instant::now();
        ctx.queue.submit([commands]);
        wait_idle(ctx);
        let wall = submitted.elapsed().as_secs_f64() * 1e3;
        let scopes = self.timer.read(&ctx.device).expect("timer read");
        let mut times = StageTimes::from_scopes(&scopes);
        times.wall = wall;
        if self.verbose {
            let decisions: Vec<String> = plan
                .stages
                .iter()
                .map(|s| format!("{:?} {:?}", s.stage, s.decision))
                .collect();
            let scopes: Vec<String> = scopes
                .iter()
                .map(|s| format!("{} {:.2}", s.name, s.ms))
                .collect();
            println!(
                "    frame: wall {wall:.2} ms, timestamps {:.2} ms [{}] ({})",
                times.total,
                scopes.join(", "),
                decisions.join(", ")
            );
        }
        (plan, prepare_ms, times)
    }

    /// The frame of `variant` (which must have a method) with the light (a spotlight's apex)
    /// at `position`. A textured spotlight's `lit_steps` equal the method's steps, and its
    /// placement is the variant's.
    fn frame<'a>(
        &self,
        scene: &SceneDesc,
        occluders: &'a [Occluder],
        light_view: Option<&'a wgpu::TextureView>,
        variant: Variant,
        position: Vec3,
    ) -> VolumetricFrame<'a> {
        let method = variant.method.expect("a variant with a method");
        let light = match scene.spot_light() {
            None => Light::Point(PointLight {
                position,
                ..scene.light
            }),
            Some(spot) => Light::Spot {
                light: SpotLight { position, ..spot },
                texture: light_view,
                lit_steps: match method {
                    Method::Hybrid { steps }
                    | Method::BruteForce { steps }
                    | Method::Auto { steps } => steps,
                    // The table's steps of the textured light volume.
                    Method::LightVolume => variant.lit.max(1),
                },
                placement: if variant.planes {
                    StepPlacement::SeedPlanes
                } else {
                    StepPlacement::Uniform
                },
            },
        };
        VolumetricFrame {
            camera: scene.camera.into(),
            lights: light.into(),
            medium: scene.medium,
            occluders,
            method,
            scale: variant.scale,
            upsample: Upsample::default(),
            size: self.size,
        }
    }

    /// The first (warm-up) frame of `variant`: the in-scattering on black (the error and the
    /// EXR), and the same prepared frame over the Lambert-shaded scene (the PNG).
    fn error_frame(
        &mut self,
        scene: &SceneDesc,
        gpu: &mut SceneGpu,
        reference: &[f32],
        variant: Variant,
    ) -> Result<InProgress, String> {
        let ctx = self.ctx;
        let (w, h) = self.size;
        let stem = format!("{}_{}", scene.name, variant.stem());
        if variant.method.is_none() {
            // No fog at all: nothing is added, and the colour is the scene's own.
            let zeros = vec![0.0f32; (w * h * 3) as usize];
            let scene_rgb = rgba_to_rgb(&read_texels(ctx, &gpu.scene_color));
            self.write_outputs(scene, &stem, &zeros, &scene_rgb)?;
            return Ok(InProgress {
                variant,
                error: error_stats(&zeros, reference),
                plan: None,
                rebuild: Vec::new(),
                steady: Vec::new(),
                prepare: Vec::new(),
                reuse_as_expected: true,
            });
        }
        let occluders = gpu.occluders.clone();
        let light_view = gpu.light_view.clone();
        let frame = self.frame(
            scene,
            &occluders,
            light_view.as_ref(),
            variant,
            scene.light.position,
        );
        let (plan, _, _) = self.timed_frame(gpu, variant.pass_index(), &frame);
        let inscatter = rgba_to_rgb(&read_texels(ctx, &gpu.black));
        {
            let depth = gpu.depth.create_view(&Default::default());
            let color = gpu.composite.create_view(&Default::default());
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            record_copy(&mut encoder, &gpu.scene_color, &gpu.composite);
            gpu.passes[variant.pass_index()]
                .record(
                    &mut encoder,
                    &VolumetricTargets {
                        depth: &depth,
                        color: &color,
                    },
                )
                .map_err(|e| e.to_string())?;
            ctx.queue.submit([encoder.finish()]);
        }
        let composite = rgba_to_rgb(&read_texels(ctx, &gpu.composite));
        self.write_outputs(scene, &stem, &inscatter, &composite)?;
        let error = error_stats(&inscatter, reference);
        println!(
            "  {:<14} {:>4} steps, scale {:<3}: rel RMSE {:.4}, p99 rel err {:.4}, max rel err {:.3}",
            variant.label(),
            variant.steps().unwrap_or(0),
            variant.scale_label(),
            error.rel_rmse,
            error.p99_rel,
            error.max_rel
        );
        Ok(InProgress {
            variant,
            error,
            plan: Some(plan),
            rebuild: Vec::new(),
            steady: Vec::new(),
            prepare: Vec::new(),
            reuse_as_expected: true,
        })
    }

    /// The timed frames, interleaved across variants so that load changes on the machine hit
    /// every variant alike: `frames` rounds in which the light moves before every frame (every
    /// stage runs), then one untimed frame per pass at the scene's light, then `frames` rounds
    /// at that light (shadow map and F′ reused).
    fn timed_rounds(
        &mut self,
        scene: &SceneDesc,
        gpu: &mut SceneGpu,
        runs: &mut [InProgress],
        frames: usize,
    ) {
        let occluders = gpu.occluders.clone();
        let light_view = gpu.light_view.clone();
        let view = light_view.as_ref();
        let mut counter = 0u32;
        for round in 0..frames {
            for run in runs.iter_mut().filter(|r| r.variant.method.is_some()) {
                // A new light position every frame, so no pass ever sees its previous light.
                counter += 1;
                let position = scene.light.position + Vec3::splat(NUDGE * counter as f32);
                let frame = self.frame(scene, &occluders, view, run.variant, position);
                let (plan, p_ms, t) = self.timed_frame(gpu, run.variant.pass_index(), &frame);
                run.reuse_as_expected &=
                    plan.runs(Stage::ShadowMap) && plan.runs(Stage::FPrimeTable);
                run.rebuild.push(t);
                run.prepare.push(p_ms);
            }
            println!("  timing: every stage runs, round {}/{frames}", round + 1);
        }
        for index in 0..gpu.passes.len() {
            if let Some(run) = runs
                .iter()
                .find(|r| r.variant.method.is_some() && r.variant.pass_index() == index)
            {
                let frame = self.frame(scene, &occluders, view, run.variant, scene.light.position);
                self.timed_frame(gpu, index, &frame);
            }
        }
        for round in 0..frames {
            for run in runs.iter_mut().filter(|r| r.variant.method.is_some()) {
                let frame = self.frame(scene, &occluders, view, run.variant, scene.light.position);
                let (plan, _, t) = self.timed_frame(gpu, run.variant.pass_index(), &frame);
                run.reuse_as_expected &= plan.decision(Stage::ShadowMap) == Decision::Reuse
                    && plan.decision(Stage::FPrimeTable) == Decision::Reuse;
                run.steady.push(t);
            }
            println!("  timing: steady, round {}/{frames}", round + 1);
        }
    }

    /// The medians of a measured variant.
    fn finish(&self, run: InProgress) -> Measured {
        if run.variant.method.is_none() {
            return Measured {
                variant: run.variant,
                error: run.error,
                rebuild: StageTimes::default(),
                steady: StageTimes::default(),
                prepare_ms: 0.0,
                volume_triangles: None,
                reuse_as_expected: true,
                coverage: f64::NAN,
                spread: 0.0,
                fastest: 0.0,
                per_round: (Vec::new(), Vec::new()),
                short_frames: 0,
                timed_frames: 0,
                basis: self.basis,
            };
        }
        let coverage: Vec<f64> = run
            .rebuild
            .iter()
            .chain(&run.steady)
            .map(|t| t.total / t.wall)
            .collect();
        let times: Vec<f64> = run.rebuild.iter().map(|t| self.basis.of(t)).collect();
        let (lo, hi) = times.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
        Measured {
            variant: run.variant,
            error: run.error,
            rebuild: StageTimes::median_of(&run.rebuild),
            steady: StageTimes::median_of(&run.steady),
            prepare_ms: median(&run.prepare),
            volume_triangles: run.plan.as_ref().map(|p| p.volume_triangles),
            reuse_as_expected: run.reuse_as_expected,
            coverage: median(&coverage),
            spread: (hi - lo) / median(&times),
            fastest: lo,
            per_round: (
                times.clone(),
                run.steady.iter().map(|t| self.basis.of(t)).collect(),
            ),
            short_frames: coverage.iter().filter(|&&c| c < 0.5).count(),
            timed_frames: coverage.len(),
            basis: self.basis,
        }
    }

    /// `STEM.png`, `STEM_inscatter.exr`, `STEM_scene.json` and the files it names.
    fn write_outputs(
        &self,
        scene: &SceneDesc,
        stem: &str,
        inscatter: &[f32],
        composite: &[f32],
    ) -> Result<(), String> {
        let (w, h) = self.size;
        write_png_tonemapped(
            &self.out.join(format!("{stem}.png")),
            w,
            h,
            composite,
            scene.exposure,
        )?;
        write_exr(
            &self.out.join(format!("{stem}_inscatter.exr")),
            w,
            h,
            inscatter,
        )?;
        // The files the scene file names (meshes, spheres' tessellations, a spotlight's
        // texture), so that it reads back (`scene_file`, `render_scene`).
        scene.write_assets(self.out)?;
        scene.write_json(self.out, stem, w, h)?;
        Ok(())
    }
}

/// Field angles of the crossover sweep, degrees.
fn crossover_fovs(quick: bool) -> Vec<f32> {
    if quick {
        vec![10.0, 50.0, 90.0]
    } else {
        vec![10.0, 20.0, 35.0, 50.0, 70.0, 90.0]
    }
}

/// The [`Coverage`] of a spotlit scene, from its reference image; `None` for a point light.
fn spot_coverage(scene: &SceneDesc, reference: &[f32], size: (u32, u32)) -> Option<Coverage> {
    let spot = scene.spot_light()?;
    let (w, h) = size;
    let n = f64::from(w * h);
    let lit = reference
        .chunks_exact(3)
        .filter(|c| c.iter().any(|&v| v > 0.0))
        .count();
    let bvh = Bvh::new(&scene.world_triangles());
    let steps = f64::from(BASELINE.steps().unwrap_or(150));
    let sin_fov = f64::from(spot.fov_deg).to_radians().sin();
    let apex = spot.position.as_dvec3();
    let (mut inside, mut plane_steps) = (0usize, 0.0f64);
    for j in 0..h {
        for i in 0..w {
            let (o, d, t_far) = scene.camera.ray(i, j, w, h);
            let t_end = bvh.first_hit(o, d, t_far).unwrap_or(t_far);
            if let Some((lo, hi)) = frustum_interval(&spot, o, d, f64::from(t_end)) {
                inside += 1;
                let entry = o.as_dvec3() + lo * d.normalize().as_dvec3();
                let dt = (6.0 * (entry - apex).length() * sin_fov / steps)
                    .max((hi - lo) / (8.0 * steps));
                plane_steps += ((hi - lo) / dt).ceil().min(8.0 * steps);
            }
        }
    }
    Some(Coverage {
        lit: lit as f64 / n,
        inside: inside as f64 / n,
        plane_steps: plane_steps / inside.max(1) as f64,
    })
}

/// Runs every variant of `setup` on one scene.
fn run_scene(
    bench: &mut Bench<'_>,
    scene: SceneDesc,
    config: &VolumetricShadowConfig,
    setup: Setup,
) -> Result<SceneReport, String> {
    let ctx = bench.ctx;
    let (w, h) = bench.size;
    let triangles = scene.triangle_count();
    match scene.spot_light() {
        None => println!(
            "\n## {} ({} triangles, light at {}, intensity {}, β = {})",
            scene.name, triangles, scene.light.position, scene.light.intensity, scene.medium.beta
        ),
        Some(s) => println!(
            "\n## {} ({} triangles, textured spotlight at {} towards {}, {}°, intensity {}, β = {})",
            scene.name,
            triangles,
            s.position,
            s.direction,
            s.fov_deg,
            s.intensity,
            scene.medium.beta
        ),
    }
    scene.write_assets(bench.out)?;
    if let Some((texture, file)) = scene.spot_texture() {
        // The scene file's texture must be the one measured, texel for texel.
        let path = bench.out.join(file);
        let back = LightTexture::load(&path).map_err(|e| e.to_string())?;
        if back != *texture {
            return Err(format!(
                "{}: does not read back as the texture it was written from",
                path.display()
            ));
        }
    }

    // The exact reference (cached).
    check_matches_render_inscatter(&scene, 12, 8, REFERENCE_REL_TOL)?;
    let start = Instant::now();
    let (reference, reference_cached) =
        cached_inscatter(bench.out, &scene, w, h, REFERENCE_REL_TOL)?;
    let reference_seconds = start.elapsed().as_secs_f64();
    write_exr(
        &bench
            .out
            .join(format!("{}_reference_inscatter.exr", scene.name)),
        w,
        h,
        &reference,
    )?;
    let coverage = spot_coverage(&scene, &reference, bench.size);
    if let Some(c) = coverage {
        println!(
            "  frustum coverage: {:.1}% of the pixels have in-scattering, {:.1}% of the rays meet the frustum, {:.0} plane steps per such ray at N = 150",
            100.0 * c.lit,
            100.0 * c.inside,
            c.plane_steps
        );
    }

    // The caller's scene render, once: depth and Lambert colour.
    let renderer = SceneRenderer::new(ctx, &scene, config.color_format);
    let depth = depth_target(ctx, bench.size);
    let scene_color = color_target(ctx, "scene colour", bench.size, config.color_format);
    renderer.prepare(
        &ctx.queue,
        &scene.camera,
        &scene.light,
        scene.spot_light().as_ref(),
        &scene.medium,
        bench.size,
    );
    let mut scene_ms = Vec::new();
    for _ in 0..setup.frames.max(1) + 1 {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        renderer.record(
            &mut encoder,
            &depth.create_view(&Default::default()),
            Some(&scene_color.create_view(&Default::default())),
            Some(&mut bench.timer),
        );
        bench.timer.resolve(&mut encoder);
        ctx.queue.submit([encoder.finish()]);
        let scopes = bench.timer.read(&ctx.device).map_err(|e| e.to_string())?;
        scene_ms.push(scopes.iter().map(|s| s.ms).sum::<f64>());
    }
    let scene_render_ms = median(&scene_ms[1..]);
    println!(
        "  scene render (depth + Lambert, {} triangles): {} ms",
        renderer.triangle_count(),
        ms(scene_render_ms)
    );

    // One pass per scale with PCF, and one with variance shadow maps where they are measured.
    let vsm_config = VolumetricShadowConfig {
        shadow_filter: ShadowFilter::Vsm {
            bleed_reduction: VSM_BLEED,
        },
        ..*config
    };
    // ... and one with aprons on the hybrid's volumes (`HybridEdges::Aprons`).
    let aprons_config = VolumetricShadowConfig {
        hybrid_edges: HybridEdges::Aprons,
        ..*config
    };
    let mut configs = vec![config; 3];
    configs.push(&vsm_config);
    configs.push(&aprons_config);
    let mut passes = Vec::new();
    let mut occluders = Vec::new();
    for c in configs {
        let mut pass = VolumetricShadowPass::new(&ctx.device, c).map_err(|e| e.to_string())?;
        occluders = scene
            .occluders
            .iter()
            .map(|o| Occluder {
                mesh: pass.insert_mesh(&ctx.device, &o.mesh),
                transform: o.transform,
            })
            .collect();
        passes.push(pass);
    }
    let light_view = scene.spot_texture().map(|(t, _)| {
        create_light_texture(&ctx.device, &ctx.queue, t).create_view(&Default::default())
    });
    let mut gpu = SceneGpu {
        passes,
        occluders,
        light_view,
        depth,
        scene_color,
        black: color_target(ctx, "in-scattering", bench.size, config.color_format),
        composite: color_target(ctx, "composite", bench.size, config.color_format),
    };
    let mut runs = Vec::new();
    for v in setup.variants() {
        let run = bench.error_frame(&scene, &mut gpu, &reference, v)?;
        if (v == BASELINE || v == setup.seed_hybrid)
            && let Some(plan) = &run.plan
        {
            print!("{plan}");
        }
        runs.push(run);
    }
    bench.timed_rounds(&scene, &mut gpu, &mut runs, setup.frames);
    let results: Vec<Measured> = runs.into_iter().map(|r| bench.finish(r)).collect();
    for m in &results {
        if m.variant.method.is_none() {
            continue;
        }
        println!(
            "  {:<14} {:>4} steps, scale {:<3}: wall {:>7} ms, timestamps {:>7} ms (steady: wall {:>7}, timestamps {:>7}; prepare {:>5} ms CPU)",
            m.variant.label(),
            m.variant.steps().unwrap_or(0),
            m.variant.scale_label(),
            ms(m.rebuild.wall),
            ms(m.rebuild.total),
            ms(m.steady.wall),
            ms(m.steady.total),
            ms(m.prepare_ms),
        );
        if !m.reuse_as_expected {
            println!(
                "  warning: {} {:?}: the shadow map / F′ were not rebuilt and reused as expected",
                m.variant.label(),
                m.variant.steps()
            );
        }
    }
    Ok(SceneReport {
        scene: SceneSummary::of(&scene),
        setup,
        triangles,
        scene_render_ms,
        reference_seconds,
        reference_cached,
        coverage,
        results,
    })
}

/// The scene groups `--scene` accepts.
const SCENE_GROUPS: [&str; 7] = [
    "sphere",
    "sculpture",
    "canopy",
    "louvre_eye",
    "spotlights",
    "spotlights_plain",
    "crossover",
];

/// The command line, parsed.
struct Options {
    out: PathBuf,
    size: (u32, u32),
    frames: usize,
    crossover_frames: usize,
    quick: bool,
    /// `None`: every group of [`SCENE_GROUPS`].
    only: Option<Vec<String>>,
    verbose: bool,
    docs: Option<PathBuf>,
    csv: Option<PathBuf>,
    /// Only make the report from the tables in `out`.
    report_only: bool,
}

/// Parses the command line and runs the benchmark; exits with 1 on an error.
fn main() {
    let started = Instant::now();
    let args = Args::parse(
        "Time and error of VolumetricShadowPass against the exact reference.",
        OPTS,
    );
    let quick = args.flag("--quick");
    let default_side = if quick { 128 } else { 512 };
    let only: Option<Vec<String>> = args.has("--scene").then(|| {
        args.value("--scene", String::new())
            .split(',')
            .map(|g| g.trim().to_string())
            .collect()
    });
    if let Some(bad) = only
        .iter()
        .flatten()
        .find(|g| !SCENE_GROUPS.contains(&g.as_str()))
    {
        eprintln!(
            "error: --scene {bad:?}: use one or more of {} (comma-separated)",
            SCENE_GROUPS.join(", ")
        );
        std::process::exit(2);
    }
    let frames = args.value("--frames", if quick { 2 } else { 5 });
    let options = Options {
        out: PathBuf::from(args.value("--out", "out/volumetric_bench".to_string())),
        size: (
            args.value("--width", default_side),
            args.value("--height", default_side),
        ),
        frames,
        crossover_frames: args.value("--crossover-frames", frames),
        quick,
        docs: if args.has("--docs") {
            Some(PathBuf::from(args.value("--docs", String::new())))
        } else if quick || only.is_some() || args.flag("--report-only") {
            None
        } else {
            Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/volumetric_bench.md"))
        },
        only,
        verbose: args.flag("--verbose"),
        csv: args
            .has("--csv")
            .then(|| PathBuf::from(args.value("--csv", String::new()))),
        report_only: args.flag("--report-only"),
    };
    if options.size.0 == 0
        || options.size.1 == 0
        || options.frames == 0
        || options.crossover_frames == 0
    {
        eprintln!("error: --width, --height, --frames and --crossover-frames must be positive");
        std::process::exit(2);
    }
    let result = if options.report_only {
        tables::read(&options.out).and_then(|m| write_report(&m, &options))
    } else {
        run(&args, &options, started)
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// Measures every scene and variant, then prints and writes the report.
fn run(args: &Args, options: &Options, started: Instant) -> Result<(), String> {
    let (out, size, frames, quick) = (
        options.out.as_path(),
        options.size,
        options.frames,
        options.quick,
    );
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let ctx = context_with_float32_blending()?;
    let adapter = ctx.describe();
    let color_format = best_hdr_format(&ctx.device);
    let config = VolumetricShadowConfig {
        color_format,
        ..Default::default()
    };
    // On a CPU adapter the "GPU" is the CPU: wall-clock time is exact, and its timestamps were
    // seen to miss whole compute passes (see the report's notes).
    let basis = if ctx.info.device_type == wgpu::DeviceType::Cpu || !ctx.has_timestamps() {
        Basis::Wall
    } else {
        Basis::Timestamps
    };
    let wanted = |group: &str| {
        options
            .only
            .as_ref()
            .is_none_or(|o| o.iter().any(|g| g == group))
    };
    let mut jobs: Vec<(SceneDesc, Setup)> = Vec::new();
    if wanted("sphere") {
        let vsm = if quick { vec![8] } else { vec![8, 16, 50] };
        jobs.push((sphere_scene(), Setup::point(quick, frames, vsm)));
    }
    if wanted("sculpture") {
        jobs.push((sculpture_scene(), Setup::point(quick, frames, Vec::new())));
    }
    if wanted("canopy") {
        jobs.push((canopy_scene(), Setup::point(quick, frames, Vec::new())));
    }
    if wanted("louvre_eye") {
        jobs.push((louvre_eye_scene(), Setup::point(quick, frames, Vec::new())));
    }
    if wanted("spotlights") {
        jobs.push((
            spotlight_scene("spotlights", SPOT_FOV),
            Setup::spot(quick, frames),
        ));
    }
    if wanted("spotlights_plain") {
        // The spotlights scene without its texture: what the light volume can render, measured
        // as the point-light scenes are (brute force, the hybrid, the light volume).
        let mut scene = spotlight_scene("spotlights_plain", SPOT_FOV);
        if let Some(spot) = &mut scene.spot {
            spot.texture = None;
        }
        jobs.push((scene, Setup::point(quick, frames, Vec::new())));
    }
    if wanted("crossover") {
        for fov in crossover_fovs(quick) {
            jobs.push((
                spotlight_scene(&format!("spotlights_fov{fov}"), fov),
                Setup::crossover(options.crossover_frames),
            ));
        }
    }
    println!(
        "# volumetric_bench\n{adapter}\n{}×{}, {frames} timed frames per mode after one warm-up ({} in the crossover sweep), colour {color_format:?}, pass time = {}, out {}",
        size.0,
        size.1,
        options.crossover_frames,
        report::basis_words(basis),
        out.display()
    );
    let mut bench = Bench {
        ctx: &ctx,
        out,
        size,
        timer: GpuTimer::new(&ctx.device, &ctx.queue, 32),
        basis,
        verbose: options.verbose,
    };
    let mut reports = Vec::new();
    for (scene, setup) in jobs {
        reports.push(run_scene(&mut bench, scene, &config, setup)?);
    }
    let (shadow_map_size, f_prime_size) = (config.shadow_map_size, config.f_prime_size);
    let measured = Measurements {
        run: RunInfo {
            provenance: Provenance::of_run(&ctx, &args.command_line),
            size,
            frames,
            crossover_frames: options.crossover_frames,
            basis,
            color_format: format!("{color_format:?}"),
            shadow_map_size,
            f_prime_size,
            shadow_bias: config.shadow_bias.to_string(),
            shadow_filter: format!("{:?}", config.shadow_filter),
            upsample: format!("{:?}", Upsample::default()),
            elapsed_s: started.elapsed().as_secs_f64(),
        },
        scenes: reports,
    };
    // The report is made from the tables as written, as `--report-only` makes it.
    tables::write(out, &measured)?;
    if let Some(csv) = &options.csv {
        tables::variants_table(&measured.scenes).write(csv)?;
    }
    write_report(&tables::read(out)?, options)?;
    println!(
        "wrote images, EXRs, scene files and tables to {} in {:.0} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Makes the report of `m`, prints it and writes it into `--out` (and `--docs`).
fn write_report(m: &Measurements, options: &Options) -> Result<(), String> {
    let md = report::markdown(m);
    println!("\n{md}");
    let path = options.out.join("volumetric_bench.md");
    std::fs::write(&path, &md).map_err(|e| format!("{}: {e}", path.display()))?;
    if let Some(docs) = &options.docs {
        std::fs::write(docs, &md).map_err(|e| format!("{}: {e}", docs.display()))?;
        println!("wrote {}", docs.display());
    }
    Ok(())
}
