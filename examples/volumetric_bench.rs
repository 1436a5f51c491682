//! Time and error of `VolumetricShadowPass` on the current adapter: brute force against the
//! hybrid, full against reduced resolution, and the hybrid's speed-up at equal error, on the
//! issue's sphere scene and a self-shadowing sculpture, measured against the exact CPU
//! reference. Writes images and a Markdown report (see `docs/volumetric_bench.md`).
//!
//! ```text
//! cargo run --release --example volumetric_bench -- [--out DIR] [--width W] [--height H]
//!     [--frames N] [--scene sphere|sculpture] [--verbose] [--docs PATH] [--quick]
//! ```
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
//!     camera, light: Light::Point(light), medium: Medium { beta: 0.05 }, occluders: &occluders,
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
//!   `reference::render_inscatter` at the same size (rel_tol 1e-5, cached in DIR): RMSE over
//!   the reference mean, and the 99th percentile and maximum of the per-pixel relative error
//!   over pixels above 1% of the mean.
//! - **Outputs** in DIR per scene and method: `NAME.png` (composite over a Lambert-shaded scene,
//!   tone-mapped), `NAME_inscatter.exr` (linear in-scattering alone) and `NAME_scene.json`,
//!   plus the OBJs the sculpture's scene files name and `volumetric_bench.md`; a full run
//!   (not `--quick`) also writes `docs/volumetric_bench.md`.

#[path = "common/mod.rs"]
mod common;

use common::args::{Args, Opt};
use common::image_io::{rgba_to_rgb, write_exr, write_png_tonemapped};
use common::metrics::{ErrorStats, error_stats, median};
use common::reference::{cached_inscatter, check_matches_render_inscatter};
use common::render::{
    SceneRenderer, best_hdr_format, color_target, context_with_float32_blending, depth_target,
    read_rgba, record_clear, record_copy, wait_idle,
};
use common::scenes::{SceneDesc, sculpture_scene, sphere_scene};
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming};
use crepuscular::scene::PointLight;
use crepuscular::volumetric::{
    Decision, Light, Method, Occluder, Scale, Stage, Upsample, VolumetricFrame, VolumetricPlan,
    VolumetricShadowConfig, VolumetricShadowPass, VolumetricTargets,
};
use glam::Vec3;
use std::fmt::Write as _;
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
        name: "--scene",
        takes_value: true,
        help: "only this scene: sphere or sculpture (default both)",
    },
    Opt {
        name: "--verbose",
        takes_value: false,
        help: "print every timed frame: wall time, stage timestamps, plan decisions",
    },
    Opt {
        name: "--docs",
        takes_value: true,
        help: "also write the report here (default docs/volumetric_bench.md; not with --quick)",
    },
    Opt {
        name: "--quick",
        takes_value: false,
        help: "a small smoke run: 128×128, 2 frames, a shorter sweep; docs/ is not written",
    },
];

/// Quadrature tolerance of the reference.
const REFERENCE_REL_TOL: f64 = 1e-5;
/// The "every stage runs" frame number k (counted over all variants of a scene) moves the light
/// by k·NUDGE along (1, 1, 1): at most about 0.01 in a full run, so no frame repeats the light
/// of an earlier one and the in-scattering changes far less than the errors measured.
const NUDGE: f32 = 1e-4;

/// One configuration of the pass, or none.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Variant {
    /// `None`: the pass is not recorded (the scene without fog).
    method: Option<Method>,
    scale: Scale,
}

impl Variant {
    /// Brute force with `steps` steps, at full resolution.
    const fn brute(steps: u32) -> Variant {
        Variant {
            method: Some(Method::BruteForce { steps }),
            scale: Scale::Full,
        }
    }

    /// The hybrid with `steps` steps at `scale`.
    const fn hybrid(steps: u32, scale: Scale) -> Variant {
        Variant {
            method: Some(Method::Hybrid { steps }),
            scale,
        }
    }

    /// The name in tables.
    fn label(&self) -> &'static str {
        match self.method {
            None => "no volumetrics",
            Some(Method::BruteForce { .. }) => "brute force",
            Some(Method::Hybrid { .. }) => "hybrid",
        }
    }

    /// The step count (`None` without the pass).
    fn steps(&self) -> Option<u32> {
        match self.method {
            None => None,
            Some(Method::BruteForce { steps } | Method::Hybrid { steps }) => Some(steps),
        }
    }

    /// "1", "1/2" or "1/4".
    fn scale_label(&self) -> &'static str {
        match self.scale {
            Scale::Full => "1",
            Scale::Half => "1/2",
            Scale::Quarter => "1/4",
        }
    }

    /// The file stem, without the scene: `none`, `brute150`, `hybrid50_half`, ...
    fn stem(&self) -> String {
        let base = match self.method {
            None => return "none".into(),
            Some(Method::BruteForce { steps }) => format!("brute{steps}"),
            Some(Method::Hybrid { steps }) => format!("hybrid{steps}"),
        };
        match self.scale {
            Scale::Full => base,
            Scale::Half => format!("{base}_half"),
            Scale::Quarter => format!("{base}_quarter"),
        }
    }
}

/// Per-stage GPU milliseconds of one frame (or the medians over frames).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct StageTimes {
    shadow_map: f64,
    volumes: f64,
    f_prime: f64,
    scattering: f64,
    composite: f64,
    /// Scopes under any other name (stages added to the pass after this benchmark was written).
    other: f64,
    /// The sum of the stages (per frame; for medians, the median of the per-frame sums).
    total: f64,
    /// Wall-clock time from `queue.submit` until the device is idle again.
    wall: f64,
}

impl StageTimes {
    /// Sums one frame's timer scopes into stages (the wall time is set by the caller).
    fn from_scopes(scopes: &[ScopeTiming]) -> StageTimes {
        let mut t = StageTimes::default();
        for s in scopes {
            let slot = if s.name.starts_with("shadow_map") {
                &mut t.shadow_map
            } else if s.name.starts_with("volume_") {
                &mut t.volumes
            } else if s.name == "f_prime" {
                &mut t.f_prime
            } else if s.name == "scattering" {
                &mut t.scattering
            } else if s.name == "composite" {
                &mut t.composite
            } else {
                &mut t.other
            };
            *slot += s.ms;
        }
        t.total = t.shadow_map + t.volumes + t.f_prime + t.scattering + t.composite + t.other;
        t
    }

    /// The median of every field over `frames`.
    fn median_of(frames: &[StageTimes]) -> StageTimes {
        let m = |f: fn(&StageTimes) -> f64| median(&frames.iter().map(f).collect::<Vec<_>>());
        StageTimes {
            shadow_map: m(|t| t.shadow_map),
            volumes: m(|t| t.volumes),
            f_prime: m(|t| t.f_prime),
            scattering: m(|t| t.scattering),
            composite: m(|t| t.composite),
            other: m(|t| t.other),
            total: m(|t| t.total),
            wall: m(|t| t.wall),
        }
    }

    /// "shadow map / volumes / F′ / scattering / composite" in ms.
    fn breakdown(&self) -> String {
        let other = if self.other > 0.0 {
            format!(" (+ {} other)", ms(self.other))
        } else {
            String::new()
        };
        format!(
            "{} / {} / {} / {} / {}{other}",
            ms(self.shadow_map),
            ms(self.volumes),
            ms(self.f_prime),
            ms(self.scattering),
            ms(self.composite)
        )
    }
}

/// What one variant measured on one scene.
#[derive(Clone, Debug)]
struct Measured {
    variant: Variant,
    error: ErrorStats,
    /// Medians over the frames in which every stage ran (light nudged each frame).
    rebuild: StageTimes,
    /// Medians over the frames with an unchanged light (shadow map and F′ reused).
    steady: StageTimes,
    /// Median CPU time of `prepare` in the rebuild frames.
    prepare_ms: f64,
    /// The plan of the error frame (the first frame; `None` without the pass).
    plan: Option<VolumetricPlan>,
    /// Whether every rebuild frame ran the shadow map and F′, and every steady frame reused them.
    reuse_as_expected: bool,
    /// Median over the timed frames of (sum of the stage timestamps) / (wall-clock time).
    coverage: f64,
    /// (max − min) / median of the pass time over the every-stage-runs frames: how noisy the
    /// median is.
    spread: f64,
    /// The fastest every-stage-runs frame (the least disturbed by other work on the machine).
    fastest: f64,
    /// Timed frames whose stage timestamps add up to less than half their wall-clock time.
    short_frames: usize,
    /// Timed frames (every stage runs, and steady).
    timed_frames: usize,
    /// Which time [`Measured::pass_ms`] reports.
    basis: Basis,
}

impl Measured {
    /// The pass's time per frame on the run's [`Basis`]: every stage running, or steady.
    fn pass_ms(&self, steady: bool) -> f64 {
        self.basis
            .of(if steady { &self.steady } else { &self.rebuild })
    }
}

/// What "pass time" means in this run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Basis {
    /// The sum of the stages' GPU timestamps (a real GPU).
    Timestamps,
    /// The wall-clock time from submit until the device is idle: on a CPU adapter the device
    /// *is* the CPU, so this is exact, while its timestamps can miss work (see the report).
    Wall,
}

impl Basis {
    /// The time of `t` on this basis.
    fn of(self, t: &StageTimes) -> f64 {
        match self {
            Basis::Timestamps => t.total,
            Basis::Wall => t.wall,
        }
    }

    /// The basis in words, for the report.
    fn describe(self) -> &'static str {
        match self {
            Basis::Timestamps => "the sum of the stages' GPU timestamps",
            Basis::Wall => "wall-clock time from `queue.submit` until the device is idle",
        }
    }
}

/// Everything measured on one scene.
struct SceneReport {
    scene: SceneDesc,
    triangles: usize,
    scene_render_ms: f64,
    reference_seconds: f64,
    reference_cached: bool,
    results: Vec<Measured>,
}

impl SceneReport {
    /// The measurement of `v` (every variant asked for is there).
    fn get(&self, v: Variant) -> &Measured {
        self.results
            .iter()
            .find(|m| m.variant == v)
            .expect("every variant asked for was measured")
    }
}

/// Milliseconds with three significant figures or so.
fn ms(v: f64) -> String {
    if v.is_nan() {
        "—".into()
    } else if v == 0.0 {
        "0".into()
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// Everything a measurement needs that stays the same across variants of a scene.
struct Bench<'a> {
    ctx: &'a GpuContext,
    out: &'a Path,
    size: (u32, u32),
    frames: usize,
    timer: GpuTimer,
    basis: Basis,
    verbose: bool,
}

/// The GPU resources of one scene: one pass per scale (each keeps its own reduced-resolution
/// targets, shadow map and F′ table, so switching variants never reallocates), the scene's
/// depth and colour, and two targets the pass draws into.
struct SceneGpu {
    /// Indexed by [`scale_index`]; each holds the scene's meshes.
    passes: Vec<VolumetricShadowPass>,
    /// The occluders, with the same `MeshId`s in every pass (inserted in the same order).
    occluders: Vec<Occluder>,
    depth: wgpu::Texture,
    scene_color: wgpu::Texture,
    /// Cleared to black before each frame: after the pass it holds the in-scattering alone.
    black: wgpu::Texture,
    /// The scene colour copied in, then the pass composited over it (the PNG).
    composite: wgpu::Texture,
}

/// Which of [`SceneGpu::passes`] serves `scale`.
fn scale_index(scale: Scale) -> usize {
    match scale {
        Scale::Full => 0,
        Scale::Half => 1,
        Scale::Quarter => 2,
    }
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
        frame: &VolumetricFrame<'_>,
    ) -> (VolumetricPlan, f64, StageTimes) {
        let ctx = self.ctx;
        let depth = gpu.depth.create_view(&Default::default());
        let color = gpu.black.create_view(&Default::default());
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        record_clear(&mut encoder, &color, [0.0, 0.0, 0.0, 1.0]);
        ctx.queue.submit([encoder.finish()]);
        wait_idle(ctx);

        let pass = &mut gpu.passes[scale_index(frame.scale)];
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
            Some(&mut self.timer),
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

    /// The frame of `variant` (which must have a method) with the light at `light`.
    fn frame<'a>(
        &self,
        scene: &SceneDesc,
        occluders: &'a [Occluder],
        variant: Variant,
        light: PointLight,
    ) -> VolumetricFrame<'a> {
        VolumetricFrame {
            camera: scene.camera,
            light: Light::Point(light),
            medium: scene.medium,
            occluders,
            method: variant.method.expect("a variant with a method"),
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
            let scene_rgb = rgba_to_rgb(&read_rgba(ctx, &gpu.scene_color));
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
        let frame = self.frame(scene, &occluders, variant, scene.light);
        let (plan, _, _) = self.timed_frame(gpu, &frame);
        let inscatter = rgba_to_rgb(&read_rgba(ctx, &gpu.black));
        {
            let depth = gpu.depth.create_view(&Default::default());
            let color = gpu.composite.create_view(&Default::default());
            let mut encoder = ctx.device.create_command_encoder(&Default::default());
            record_copy(&mut encoder, &gpu.scene_color, &gpu.composite);
            gpu.passes[scale_index(variant.scale)]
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
        let composite = rgba_to_rgb(&read_rgba(ctx, &gpu.composite));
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
    fn timed_rounds(&mut self, scene: &SceneDesc, gpu: &mut SceneGpu, runs: &mut [InProgress]) {
        let occluders = gpu.occluders.clone();
        let mut counter = 0u32;
        for round in 0..self.frames {
            for run in runs.iter_mut().filter(|r| r.variant.method.is_some()) {
                // A new light position every frame, so no pass ever sees its previous light.
                counter += 1;
                let light = PointLight {
                    position: scene.light.position + Vec3::splat(NUDGE * counter as f32),
                    ..scene.light
                };
                let frame = self.frame(scene, &occluders, run.variant, light);
                let (plan, p_ms, t) = self.timed_frame(gpu, &frame);
                run.reuse_as_expected &=
                    plan.runs(Stage::ShadowMap) && plan.runs(Stage::FPrimeTable);
                run.rebuild.push(t);
                run.prepare.push(p_ms);
            }
            println!(
                "  timing: every stage runs, round {}/{}",
                round + 1,
                self.frames
            );
        }
        for scale in [Scale::Full, Scale::Half, Scale::Quarter] {
            if let Some(run) = runs
                .iter()
                .find(|r| r.variant.method.is_some() && r.variant.scale == scale)
            {
                let frame = self.frame(scene, &occluders, run.variant, scene.light);
                self.timed_frame(gpu, &frame);
            }
        }
        for round in 0..self.frames {
            for run in runs.iter_mut().filter(|r| r.variant.method.is_some()) {
                let frame = self.frame(scene, &occluders, run.variant, scene.light);
                let (plan, _, t) = self.timed_frame(gpu, &frame);
                run.reuse_as_expected &= plan.decision(Stage::ShadowMap) == Decision::Reuse
                    && plan.decision(Stage::FPrimeTable) == Decision::Reuse;
                run.steady.push(t);
            }
            println!("  timing: steady, round {}/{}", round + 1, self.frames);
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
                plan: None,
                reuse_as_expected: true,
                coverage: f64::NAN,
                spread: 0.0,
                fastest: 0.0,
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
            plan: run.plan,
            reuse_as_expected: run.reuse_as_expected,
            coverage: median(&coverage),
            spread: (hi - lo) / median(&times),
            fastest: lo,
            short_frames: coverage.iter().filter(|&&c| c < 0.5).count(),
            timed_frames: coverage.len(),
            basis: self.basis,
        }
    }

    /// `STEM.png`, `STEM_inscatter.exr` and `STEM_scene.json`.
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
        scene.write_json(self.out, stem, w, h)?;
        Ok(())
    }
}

/// The variants of the main table.
const MAIN: [Variant; 5] = [
    Variant {
        method: None,
        scale: Scale::Full,
    },
    Variant::brute(150),
    Variant::hybrid(50, Scale::Full),
    Variant::hybrid(50, Scale::Half),
    Variant::hybrid(50, Scale::Quarter),
];
const BASELINE: Variant = Variant::brute(150);

/// Step counts of the equal-error sweep (scale 1).
fn sweep_steps(quick: bool) -> (Vec<u32>, Vec<u32>) {
    if quick {
        (vec![16, 150, 300], vec![8, 50])
    } else {
        (vec![16, 32, 64, 150, 300], vec![4, 8, 16, 32, 50, 100])
    }
}

/// Where a step-count curve reaches an error.
#[derive(Clone, Copy, Debug)]
enum Reach {
    /// Between two measured step counts: (log-log interpolated steps, time in ms).
    Interpolated { steps: f64, ms: f64 },
    /// Already at the fewest steps measured: the time there is an upper bound.
    AtFewest { steps: u32, ms: f64 },
    /// Never, within the step counts measured: the best error reached, and where.
    NotReached { best_error: f64, steps: u32 },
}

/// Interpolates log-time (and log-steps) against log-error between the first pair of
/// consecutive step counts whose errors bracket `target`. `points`: (steps, error, ms), sorted
/// by steps.
fn reach(points: &[(u32, f64, f64)], target: f64) -> Reach {
    for (i, &(steps, err, t)) in points.iter().enumerate() {
        if err <= target {
            if i == 0 {
                return Reach::AtFewest { steps, ms: t };
            }
            let (s0, e0, t0) = points[i - 1];
            let f = if (err.ln() - e0.ln()).abs() > 0.0 {
                (target.ln() - e0.ln()) / (err.ln() - e0.ln())
            } else {
                1.0
            };
            let lerp = |a: f64, b: f64| (a.ln() + f * (b.ln() - a.ln())).exp();
            return Reach::Interpolated {
                steps: lerp(f64::from(s0), f64::from(steps)),
                ms: lerp(t0, t),
            };
        }
    }
    let best = points
        .iter()
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("a curve has points");
    Reach::NotReached {
        best_error: best.1,
        steps: best.0,
    }
}

/// One line of the equal-error table, and the speed-up (or why there is none).
fn equal_error_row(
    report: &SceneReport,
    sweep: &(Vec<u32>, Vec<u32>),
    metric: &str,
    error_of: fn(&ErrorStats) -> f64,
    steady: bool,
) -> (String, Option<f64>) {
    let time_of = |m: &Measured| m.pass_ms(steady);
    let curve = |variants: Vec<Variant>| -> Vec<(u32, f64, f64)> {
        variants
            .into_iter()
            .map(|v| {
                let m = report.get(v);
                (v.steps().unwrap_or(0), error_of(&m.error), time_of(m))
            })
            .collect()
    };
    let brute = curve(sweep.0.iter().map(|&s| Variant::brute(s)).collect());
    let hybrid = curve(
        sweep
            .1
            .iter()
            .map(|&s| Variant::hybrid(s, Scale::Full))
            .collect(),
    );
    let target = error_of(&report.get(BASELINE).error);
    let describe = |r: Reach| match r {
        Reach::Interpolated { steps, ms: t } => format!("{steps:.0} steps, {} ms", ms(t)),
        Reach::AtFewest { steps, ms: t } => {
            format!("already at {steps} steps (fewest measured), ≤ {} ms", ms(t))
        }
        Reach::NotReached { best_error, steps } => {
            format!("not reached (best {best_error:.4} at {steps} steps)")
        }
    };
    let (rb, rh) = (reach(&brute, target), reach(&hybrid, target));
    let time = |r: Reach| match r {
        Reach::Interpolated { ms, .. } | Reach::AtFewest { ms, .. } => Some(ms),
        Reach::NotReached { .. } => None,
    };
    let speedup = match (time(rb), time(rh)) {
        (Some(b), Some(h)) if h > 0.0 => Some(b / h),
        _ => None,
    };
    let speedup_text = match (speedup, rh) {
        (Some(s), Reach::AtFewest { .. }) => format!("≥ ×{s:.2}"),
        (Some(s), _) => format!("×{s:.2}"),
        (None, Reach::NotReached { .. }) => "none: the hybrid does not reach it".into(),
        (None, _) => "none: brute force does not reach it".into(),
    };
    let row = format!(
        "| {} | {metric} | {} | {target:.4} | {} | {} | {speedup_text} |",
        report.scene.name,
        if steady { "steady" } else { "every stage runs" },
        describe(rb),
        describe(rh),
    );
    (row, speedup)
}

/// Runs every variant on one scene.
fn run_scene(
    bench: &mut Bench<'_>,
    scene: SceneDesc,
    config: &VolumetricShadowConfig,
    variants: &[Variant],
) -> Result<SceneReport, String> {
    let ctx = bench.ctx;
    let (w, h) = bench.size;
    let triangles = scene.triangle_count();
    println!(
        "\n## {} ({} triangles, light at {}, intensity {}, β = {})",
        scene.name, triangles, scene.light.position, scene.light.intensity, scene.medium.beta
    );
    scene.write_objs(bench.out)?;

    // The exact reference (cached).
    check_matches_render_inscatter(&scene, 12, 8, REFERENCE_REL_TOL)?;
    let start = Instant::now();
    let (reference, reference_cached) =
        cached_inscatter(bench.out, &scene, w, h, REFERENCE_REL_TOL)?;
    let reference_seconds = start.elapsed().as_secs_f64();

    // The caller's scene render, once: depth and Lambert colour.
    let renderer = SceneRenderer::new(ctx, &scene, config.color_format);
    let depth = depth_target(ctx, bench.size);
    let scene_color = color_target(ctx, "scene colour", bench.size, config.color_format);
    renderer.prepare(
        &ctx.queue,
        &scene.camera,
        &scene.light,
        &scene.medium,
        bench.size,
    );
    let mut scene_ms = Vec::new();
    for _ in 0..bench.frames.max(1) + 1 {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        renderer.record(
            &mut encoder,
            &depth.create_view(&Default::default()),
            &scene_color.create_view(&Default::default()),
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

    let mut passes = Vec::new();
    let mut occluders = Vec::new();
    for _ in 0..3 {
        let mut pass = VolumetricShadowPass::new(&ctx.device, config).map_err(|e| e.to_string())?;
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
    let mut gpu = SceneGpu {
        passes,
        occluders,
        depth,
        scene_color,
        black: color_target(ctx, "in-scattering", bench.size, config.color_format),
        composite: color_target(ctx, "composite", bench.size, config.color_format),
    };
    let mut runs = Vec::new();
    for &v in variants {
        let run = bench.error_frame(&scene, &mut gpu, &reference, v)?;
        if (v == BASELINE || v == Variant::hybrid(50, Scale::Full))
            && let Some(plan) = &run.plan
        {
            print!("{plan}");
        }
        runs.push(run);
    }
    bench.timed_rounds(&scene, &mut gpu, &mut runs);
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
        scene,
        triangles,
        scene_render_ms,
        reference_seconds,
        reference_cached,
        results,
    })
}

/// The output of `date`, or "unknown".
fn shell_date() -> String {
    std::process::Command::new("date")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

/// The main table of one scene.
fn main_table(report: &SceneReport) -> String {
    let base = report.get(BASELINE);
    let mut s = String::from(
        "| method | steps | scale | pass ms, every stage runs (median) | pass ms, steady | stage timestamps: shadow map / volumes / F′ / scattering / composite (ms, every stage runs) | timestamps / wall | prepare ms (CPU) | rel RMSE | p99 rel err | max rel err | speed-up vs brute force 150 (every stage / steady) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for v in MAIN {
        let m = report.get(v);
        let speedup = if v.method.is_none() {
            "— (pass not recorded)".to_string()
        } else {
            format!(
                "×{:.2} / ×{:.2}",
                base.pass_ms(false) / m.pass_ms(false),
                base.pass_ms(true) / m.pass_ms(true)
            )
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {:.3} | {speedup} |",
            v.label(),
            v.steps().map_or("—".into(), |n| n.to_string()),
            v.scale_label(),
            ms(m.pass_ms(false)),
            ms(m.pass_ms(true)),
            if v.method.is_none() {
                "—".into()
            } else {
                m.rebuild.breakdown()
            },
            if m.coverage.is_nan() {
                "—".into()
            } else {
                format!("{:.0}%", 100.0 * m.coverage)
            },
            ms(m.prepare_ms),
            m.error.rel_rmse,
            m.error.p99_rel,
            m.error.max_rel
        );
    }
    s
}

/// The sweep table of one scene.
fn sweep_table(report: &SceneReport, sweep: &(Vec<u32>, Vec<u32>)) -> String {
    let mut s = String::from(
        "| method | steps | pass ms, every stage runs | pass ms, steady | scattering timestamp ms | timestamps / wall | rel RMSE | p99 rel err |\n|---|---|---|---|---|---|---|---|\n",
    );
    let variants = sweep
        .0
        .iter()
        .map(|&n| Variant::brute(n))
        .chain(sweep.1.iter().map(|&n| Variant::hybrid(n, Scale::Full)));
    for v in variants {
        let m = report.get(v);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {:.0}% | {:.4} | {:.4} |",
            v.label(),
            v.steps().unwrap_or(0),
            ms(m.pass_ms(false)),
            ms(m.pass_ms(true)),
            ms(m.rebuild.scattering),
            100.0 * m.coverage,
            m.error.rel_rmse,
            m.error.p99_rel
        );
    }
    s
}

/// Where `x` falls against the seed's range `lo..=hi`.
fn against(x: f64, lo: f64, hi: f64) -> &'static str {
    if x < lo {
        "below the seed's range"
    } else if x > hi {
        "above the seed's range"
    } else {
        "within the seed's range"
    }
}

/// The seed's claims against this run, in words with the numbers.
fn discussion(reports: &[SceneReport], equal_error: &[String]) -> String {
    let mut s = String::new();
    for r in reports {
        let b = r.get(BASELINE);
        let h1 = r.get(Variant::hybrid(50, Scale::Full));
        let h2 = r.get(Variant::hybrid(50, Scale::Half));
        let h4 = r.get(Variant::hybrid(50, Scale::Quarter));
        let same_steps: Vec<String> = [16u32, 32]
            .iter()
            .filter(|&&n| {
                r.results
                    .iter()
                    .any(|m| m.variant == Variant::hybrid(n, Scale::Full))
                    && r.results.iter().any(|m| m.variant == Variant::brute(n))
            })
            .map(|&n| {
                let hb = r.get(Variant::hybrid(n, Scale::Full));
                let bb = r.get(Variant::brute(n));
                format!(
                    "×{:.2} at {n} steps each (rel RMSE {:.4} vs {:.4})",
                    bb.pass_ms(false) / hb.pass_ms(false),
                    hb.error.rel_rmse,
                    bb.error.rel_rmse
                )
            })
            .collect();
        let seed_ratio = b.pass_ms(false) / h1.pass_ms(false);
        let half = 100.0 * (h1.pass_ms(false) / h2.pass_ms(false) - 1.0);
        let quarter = 100.0 * (h1.pass_ms(false) / h4.pass_ms(false) - 1.0);
        let volumes_share = 100.0 * h1.rebuild.volumes / h1.rebuild.total;
        let _ = writeln!(
            s,
            "- **{}**: hybrid 50 against brute force 150 (the seed's two configurations) is ×{seed_ratio:.2} \
             with every stage running ({}; ×{:.2} between the fastest frames of each) and ×{:.2} in the \
             steady state, at rel RMSE {:.4} against {:.4}. \
             At equal step counts: {}. The shadow volumes ({} triangles) are {volumes_share:.0}% of the \
             hybrid's timestamped time at scale 1. Reduced resolution on top of hybrid 50: scale 1/2 is \
             {half:+.0}% faster ({}), scale 1/4 {quarter:+.0}% ({}), at rel RMSE {:.4} and {:.4} \
             (fastest frames: {:+.0}% and {:+.0}%).",
            r.scene.name,
            against(seed_ratio, 3.0, 8.0),
            b.fastest / h1.fastest,
            b.pass_ms(true) / h1.pass_ms(true),
            h1.error.rel_rmse,
            b.error.rel_rmse,
            if same_steps.is_empty() {
                "not measured in this run".to_string()
            } else {
                same_steps.join(", ")
            },
            h1.plan.as_ref().map_or(0, |p| p.volume_triangles),
            against(half, 25.0, 100.0),
            against(quarter, 25.0, 100.0),
            h2.error.rel_rmse,
            h4.error.rel_rmse,
            100.0 * (h1.fastest / h2.fastest - 1.0),
            100.0 * (h1.fastest / h4.fastest - 1.0),
        );
    }
    for line in equal_error {
        let _ = writeln!(s, "- {line}");
    }
    s
}

/// The command line, parsed.
struct Options {
    out: PathBuf,
    size: (u32, u32),
    frames: usize,
    quick: bool,
    only: Option<String>,
    verbose: bool,
    docs: Option<PathBuf>,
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
    let options = Options {
        out: PathBuf::from(args.value("--out", "out/volumetric_bench".to_string())),
        size: (
            args.value("--width", default_side),
            args.value("--height", default_side),
        ),
        frames: args.value("--frames", if quick { 2 } else { 5 }),
        quick,
        only: args
            .has("--scene")
            .then(|| args.value("--scene", String::new())),
        verbose: args.flag("--verbose"),
        docs: if args.has("--docs") {
            Some(PathBuf::from(args.value("--docs", String::new())))
        } else if quick {
            None
        } else {
            Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/volumetric_bench.md"))
        },
    };
    if options.size.0 == 0 || options.size.1 == 0 || options.frames == 0 {
        eprintln!("error: --width, --height and --frames must be positive");
        std::process::exit(2);
    }
    if let Err(e) = run(&args, &options, started) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// `git describe` of the crate this example was built from, or why there is none.
fn crate_revision() -> String {
    std::process::Command::new("git")
        .args([
            "-C",
            env!("CARGO_MANIFEST_DIR"),
            "describe",
            "--always",
            "--dirty",
        ])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|| "unknown (not built from a git checkout)".into())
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
    let sweep = sweep_steps(quick);
    let mut variants: Vec<Variant> = MAIN.to_vec();
    for v in sweep
        .0
        .iter()
        .map(|&n| Variant::brute(n))
        .chain(sweep.1.iter().map(|&n| Variant::hybrid(n, Scale::Full)))
    {
        if !variants.contains(&v) {
            variants.push(v);
        }
    }
    println!(
        "# volumetric_bench\n{adapter}\n{}×{}, {frames} timed frames per mode after one warm-up, colour {color_format:?}, pass time = {}, out {}",
        size.0,
        size.1,
        basis.describe(),
        out.display()
    );
    let mut bench = Bench {
        ctx: &ctx,
        out,
        size,
        frames,
        timer: GpuTimer::new(&ctx.device, &ctx.queue, 32),
        basis,
        verbose: options.verbose,
    };
    let mut reports = Vec::new();
    for scene in [sphere_scene(), sculpture_scene()] {
        if options
            .only
            .as_deref()
            .is_some_and(|name| name != scene.name)
        {
            continue;
        }
        reports.push(run_scene(&mut bench, scene, &config, &variants)?);
    }
    if reports.is_empty() {
        return Err("--scene matches no scene (sphere, sculpture)".into());
    }

    // Equal error.
    let mut eq_rows = Vec::new();
    let mut eq_lines = Vec::new();
    for r in &reports {
        for (metric, f) in [
            (
                "rel RMSE",
                (|e: &ErrorStats| e.rel_rmse) as fn(&ErrorStats) -> f64,
            ),
            ("p99 rel err", |e: &ErrorStats| e.p99_rel),
        ] {
            for steady in [false, true] {
                let (row, speedup) = equal_error_row(r, &sweep, metric, f, steady);
                eq_rows.push(row);
                let mode = if steady {
                    "steady"
                } else {
                    "every stage running"
                };
                let target = f(&r.get(BASELINE).error);
                eq_lines.push(match speedup {
                    Some(x) => format!(
                        "**{}**, at brute force 150's {metric} ({target:.4}), {mode}: the hybrid is ×{x:.2} as fast as brute force ({}).",
                        r.scene.name,
                        against(x, 3.0, 8.0)
                    ),
                    None => format!(
                        "**{}**, at brute force 150's {metric} ({target:.4}), {mode}: no speed-up can be given, because a curve does not reach that error (see the table).",
                        r.scene.name
                    ),
                });
            }
        }
    }

    let timed: Vec<&Measured> = reports
        .iter()
        .flat_map(|r| &r.results)
        .filter(|m| m.variant.method.is_some())
        .collect();
    let coverage: Vec<f64> = timed.iter().map(|m| m.coverage).collect();
    let spread: Vec<f64> = timed.iter().map(|m| m.spread).collect();
    let worst_spread = spread.iter().copied().fold(0.0, f64::max);
    let short_total: usize = timed.iter().map(|m| m.short_frames).sum();
    let frames_total: usize = timed.iter().map(|m| m.timed_frames).sum();
    let short_list: Vec<String> = reports
        .iter()
        .flat_map(|r| r.results.iter().map(move |m| (r.scene.name, m)))
        .filter(|(_, m)| m.short_frames > 0)
        .map(|(scene, m)| {
            format!(
                "{scene} {} {}{} ({} of {})",
                m.variant.label(),
                m.variant.steps().unwrap_or(0),
                if m.variant.scale == Scale::Full {
                    String::new()
                } else {
                    format!(" at scale {}", m.variant.scale_label())
                },
                m.short_frames,
                m.timed_frames
            )
        })
        .collect();
    let short = if short_total == 0 {
        "In this run no frame's timestamps fell below half its wall time".to_string()
    } else {
        format!(
            "In this run {short_total} of {frames_total} timed frames had timestamps adding up to less than half their wall time: {}",
            short_list.join(", ")
        )
    };
    let coverage_range = (
        coverage.iter().copied().fold(f64::INFINITY, f64::min),
        coverage.iter().copied().fold(0.0, f64::max),
    );

    let elapsed = started.elapsed().as_secs_f64();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# volumetric_bench: time and error of `VolumetricShadowPass`\n\n\
         Generated by `examples/volumetric_bench.rs` (run `cargo run --release --example volumetric_bench` to regenerate this file; images, EXRs and scene files go to `out/volumetric_bench/`).\n"
    );
    let _ = writeln!(md, "- adapter: {adapter}");
    let _ = writeln!(md, "- date: {}", shell_date());
    let _ = writeln!(md, "- crate revision: {}", crate_revision());
    let _ = writeln!(md, "- command: `{}`", args.command_line);
    let _ = writeln!(
        md,
        "- resolution: {}×{}; frames: {frames} timed per mode after one warm-up frame, medians reported",
        size.0, size.1
    );
    let _ = writeln!(
        md,
        "- pass time: {} (see the notes below)",
        basis.describe()
    );
    let _ = writeln!(
        md,
        "- pass configuration: the defaults (cube shadow map {}² per face, F′ table {}×{}, bias {}, shadow filter {:?}), colour target {color_format:?}, depth Depth32Float, upsampling {:?}",
        config.shadow_map_size,
        config.f_prime_size.0,
        config.f_prime_size.1,
        config.shadow_bias,
        config.shadow_filter,
        Upsample::default()
    );
    let _ = writeln!(
        md,
        "- reference: the exact `reference::render_inscatter` (exact visibility, adaptive quadrature, rel_tol {REFERENCE_REL_TOL:e}) at the same size"
    );
    let _ = writeln!(md, "- whole run: {elapsed:.0} s\n");
    let _ = writeln!(md, "## What the columns mean\n");
    let _ = writeln!(
        md,
        "- **pass ms**: {}, median over the frames. *Every stage runs*: the light moves (by k·10⁻⁴ along (1, 1, 1) in frame k) before every frame, so the shadow map and the F′ table are rebuilt every frame (a moving light; the speed-ups use these unless marked steady). *Steady*: the light stays put, so the plan reuses the shadow map and F′ (`Decision::Reuse`) and only the shadow volumes, scattering and composite run.\n\
         - **stage timestamps**: per stage, from `record_timed` with a `GpuTimer` (timestamp queries around each of the pass's render and compute passes), medians over the every-stage-runs frames; *shadow map* sums the six cube faces, *volumes* the nearest and farthest crossing passes; the upsampling filter is part of the composite. **timestamps / wall**: how much of the wall-clock time the timestamps account for (median over all timed frames of both modes; see the notes on why it is about 50% for brute force on lavapipe).\n\
         - **prepare ms (CPU)**: `prepare` on the CPU, which for the hybrid includes building the shadow-volume polygons (stage 2); it is in neither the pass time nor the speed-ups.\n\
         - **errors**: of the in-scattering the composite adds to a black colour target (read back from {color_format:?}), against the reference: RMSE over all pixels and channels divided by the reference mean; 99th percentile and maximum of the per-pixel relative error over the pixels whose reference exceeds 1% of the mean. The maximum is one pixel at a shadow edge and says little. *No volumetrics* is the error of leaving the fog out (every pixel 100% wrong), and its pass time is 0 because the pass is not recorded.\n",
        basis.describe()
    );
    for r in &reports {
        let _ = writeln!(
            md,
            "## Scene \"{}\": {} triangles, light at {} of intensity {}, β = {}\n",
            r.scene.name,
            r.triangles,
            r.scene.light.position,
            r.scene.light.intensity,
            r.scene.medium.beta
        );
        let _ = writeln!(
            md,
            "The caller's own scene render (depth + Lambert, GPU timestamps) takes {} ms. Reference: {}.\n",
            ms(r.scene_render_ms),
            if r.reference_cached {
                "read from the cache".to_string()
            } else {
                format!("rendered in {:.0} s", r.reference_seconds)
            }
        );
        md += &main_table(r);
        let _ = writeln!(md, "\nEqual-error sweep (scale 1):\n");
        md += &sweep_table(r, &sweep);
        md += "\n";
        let unexpected = r.results.iter().filter(|m| !m.reuse_as_expected).count();
        if unexpected > 0 {
            let _ = writeln!(
                md,
                "Warning: {unexpected} variants did not rebuild / reuse the shadow map and F′ as intended.\n"
            );
        }
    }
    let _ = writeln!(
        md,
        "## Speed-up of the hybrid over brute force at equal error\n\n\
         For each curve (brute force at steps {:?}, hybrid at {:?}, scale 1), log-time is interpolated linearly against log-error between the first two step counts that bracket the error brute force reaches with 150 steps; a curve that never gets there is reported as such, not extrapolated.\n",
        sweep.0, sweep.1
    );
    let _ = writeln!(
        md,
        "| scene | error | timing | target (brute force 150) | brute force reaches it at | hybrid reaches it at | speed-up |\n|---|---|---|---|---|---|---|"
    );
    for row in &eq_rows {
        let _ = writeln!(md, "{row}");
    }
    let _ = writeln!(md, "\n## Discussion\n");
    md += &discussion(&reports, &eq_lines);
    let _ = writeln!(md, "\n### What was measured, and what it is worth\n");
    if ctx.info.device_type == wgpu::DeviceType::Cpu {
        let _ = writeln!(
            md,
            "- This adapter is a CPU rasteriser (lavapipe / llvmpipe): every \"GPU\" stage runs on the CPU's cores. Ratios between methods mean something (the same work on the same processor); the absolute milliseconds say nothing about a GPU. Rasterisation-heavy work (the shadow volumes' large overlapping polygons, six shadow-map faces) costs relatively more here than on a GPU with fixed-function rasterisers and hierarchical depth, and the march relatively less, so the hybrid's advantage on a GPU may well differ, in either direction.\n\
             - The pass time is the wall-clock time of the frame's submission, because on this device the CPU *is* the GPU and the wall clock is exact, whereas lavapipe's timestamps are not: a compute pass that is the first work of a submission (brute force in the steady state, where the reused shadow map and F′ leave the scattering pass first) is reported as about 0.1 ms while the wall clock says up to a second; with a render pass before it (every stage running, or the hybrid's volume passes) it is timed correctly. {short}. In this run the timestamps accounted for {:.0}–{:.0}% of the wall time (column *timestamps / wall*; the remainder is submission, and the clears, barriers and resolves between and around the timed passes). {}",
            100.0 * coverage_range.0,
            100.0 * coverage_range.1,
            if coverage_range.0 >= 0.8 {
                "The stage breakdown therefore accounts for most of each frame."
            } else {
                "Where the share is low the breakdown misses part of the frame, so read the stage columns as lower bounds."
            }
        );
    } else {
        let _ = writeln!(
            md,
            "- The pass time is the sum of the stages' GPU timestamps; the column *timestamps / wall* compares it with the wall-clock time of the submission (which adds submission and synchronisation)."
        );
    }
    let _ = writeln!(
        md,
        "- Timing noise: the frame-to-frame spread ((max − min) / median of the every-stage-runs frames) is {:.0}% for the median variant and {:.0}% for the worst; ratios closer to 1 than that are not resolved. The machine was not otherwise idle (other builds ran on its cores).\n\
         - The seed claims the hybrid is 3–8× faster than brute force \"at equal samples\" and that reduced resolution adds another 25–100%. The lines above give the measured counterparts: hybrid 50 against brute force 150 (the seed's two configurations), equal step counts, equal error from the sweep, and scales 1/2 and 1/4 against 1. Equal error is the fair comparison: at equal step counts the hybrid is also more accurate (its steps cover only the shadowed stretch), which a same-steps ratio hides.\n\
         - `prepare`'s CPU time (validation, the hybrid's shadow-volume polygons, uploads) is listed apart and is not in the speed-ups; in an engine it overlaps the GPU's previous frame.\n\
         - Where a curve flattens with more steps, what remains is the shadow map's resolution at shadow edges and the F′ table's interpolation, not the steps. {}\n\
         - The every-stage-runs frames move the light by at most about 0.01, which changes the in-scattering far less than the errors measured; the errors come from each variant's first frame, at the scene's own light. The timed frames of all variants are interleaved round by round.\n\
         - The surfaces in the PNGs are lit without shadows (Lambert, the light attenuated by e^(−β·d)); the pass shadows only the air.",
        100.0 * median(&spread),
        100.0 * worst_spread,
        if color_format == wgpu::TextureFormat::Rgba32Float {
            "The colour target is Rgba32Float (this example asks the adapter for FLOAT32_BLENDABLE, which `GpuContext` does not request), so the read-back adds no rounding of its own."
        } else {
            "The colour target is Rgba16Float (the device has no FLOAT32_BLENDABLE), whose rounding adds a relative error of up to 5·10⁻⁴ per pixel to every error."
        }
    );

    println!("\n{md}");
    std::fs::write(out.join("volumetric_bench.md"), &md)
        .map_err(|e| format!("{}: {e}", out.display()))?;
    if let Some(docs) = &options.docs {
        std::fs::write(docs, &md).map_err(|e| format!("{}: {e}", docs.display()))?;
        println!("wrote {}", docs.display());
    }
    println!(
        "wrote images, EXRs and scene files to {} in {:.0} s",
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
