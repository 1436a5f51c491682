//! Time and error of `VolumetricShadowPass` on the current adapter: brute force against the
//! hybrid, full against reduced resolution, and the hybrid's speed-up at equal error, on the
//! issue's sphere scene and a self-shadowing sculpture (point lights) and the sphere under a
//! textured spotlight; where the textured hybrid stops paying off as the spotlight's frustum
//! widens (the crossover sweep); and what variance shadow maps cost and save. Everything is
//! measured against the exact CPU reference. Writes images and a Markdown report (see
//! `docs/volumetric_bench.md`).
//!
//! ```text
//! cargo run --release --example volumetric_bench -- [--out DIR] [--width W] [--height H]
//!     [--frames N] [--crossover-frames N] [--scene sphere,sculpture,spotlights,crossover]
//!     [--verbose] [--docs PATH] [--quick]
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
//!   `reference::render_inscatter` (point lights) or `reference::render_spot_inscatter`
//!   (spotlights) at the same size (rel_tol 1e-5, cached in DIR): RMSE over the reference mean,
//!   and the 99th percentile and maximum of the per-pixel relative error over pixels above 1%
//!   of the mean.
//! - **Spotlights**: `LightTexture::cookie(64)` projected by a square frustum aimed at the
//!   sphere, uploaded with `create_light_texture`; brute force with equal steps over the
//!   frustum stretch (`StepPlacement::Uniform`) and with the seed's sampling planes
//!   (`SeedPlanes`), the textured hybrid with the planes, `lit_steps` = the method's steps.
//!   The crossover sweep repeats the three at 150 steps over fields of view from 10° to 90°
//!   (`--crossover-frames` frames, by default as many as `--frames`) and reports the fraction
//!   of the view the frustum reaches.
//! - **Variance shadow maps**: the hybrid at a few step counts on a second pass built with
//!   `ShadowFilter::Vsm { bleed_reduction: 0.2 }`, against the PCF pass: the moments pass's
//!   timestamp, the difference in pass time, and where the PCF sweep reaches VSM's error.
//! - **Outputs** in DIR per scene and method: `NAME.png` (composite over a Lambert-shaded scene,
//!   tone-mapped), `NAME_inscatter.exr` (linear in-scattering alone) and `NAME_scene.json`,
//!   plus the OBJs and the spotlight texture (`spotlights_cookie.exr`) the scene files name and
//!   `volumetric_bench.md`; a full run (neither `--quick` nor `--scene`) also writes
//!   `docs/volumetric_bench.md`.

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
use common::scenes::{
    SPOT_POSITION, SPOT_TARGET, SceneDesc, sculpture_scene, sphere_scene, spotlight_scene,
};
use crepuscular::gpu::{GpuContext, GpuTimer, ScopeTiming, create_light_texture};
use crepuscular::reference::{Bvh, frustum_interval};
use crepuscular::scene::{LightTexture, PointLight, SpotLight};
use crepuscular::volumetric::{
    Decision, Light, Method, Occluder, Scale, ShadowFilter, Stage, StepPlacement, Upsample,
    VolumetricFrame, VolumetricPlan, VolumetricShadowConfig, VolumetricShadowPass,
    VolumetricTargets,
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
        name: "--crossover-frames",
        takes_value: true,
        help: "timed frames per mode in the crossover sweep (default: as --frames)",
    },
    Opt {
        name: "--scene",
        takes_value: true,
        help: "only these, comma-separated: sphere, sculpture, spotlights, crossover (default all; docs/ is then not written unless --docs)",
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
    /// Variance shadow maps (`ShadowFilter::Vsm`) instead of PCF: a pass of its own.
    vsm: bool,
    /// Under a textured spotlight: the seed's sampling planes (`StepPlacement::SeedPlanes`)
    /// rather than equal steps (`Uniform`). Point lights ignore it.
    planes: bool,
}

impl Variant {
    /// Brute force with `steps` steps at full resolution; under a textured spotlight, `steps`
    /// equal steps over the ray's whole stretch inside the frustum (the seed's "150 ray samples
    /// per pixel").
    const fn brute(steps: u32) -> Variant {
        Variant {
            method: Some(Method::BruteForce { steps }),
            scale: Scale::Full,
            vsm: false,
            planes: false,
        }
    }

    /// Brute force under a textured spotlight with the seed's sampling planes over the ray's
    /// whole stretch inside the frustum (steps of Δ/`steps`, shadow-tested everywhere).
    const fn brute_planes(steps: u32) -> Variant {
        Variant {
            planes: true,
            ..Variant::brute(steps)
        }
    }

    /// The hybrid with `steps` steps at `scale` (under a textured spotlight, with the seed's
    /// sampling planes).
    const fn hybrid(steps: u32, scale: Scale) -> Variant {
        Variant {
            method: Some(Method::Hybrid { steps }),
            scale,
            vsm: false,
            planes: true,
        }
    }

    /// The hybrid with `steps` steps at full resolution, with variance shadow maps.
    const fn hybrid_vsm(steps: u32) -> Variant {
        Variant {
            vsm: true,
            ..Variant::hybrid(steps, Scale::Full)
        }
    }

    /// The name in tables.
    fn label(&self) -> &'static str {
        match self.method {
            None => "no volumetrics",
            Some(Method::BruteForce { .. }) if self.planes => "brute force, planes",
            Some(Method::BruteForce { .. }) => "brute force",
            Some(Method::Hybrid { .. }) if self.vsm => "hybrid, VSM",
            Some(Method::Hybrid { .. }) => "hybrid",
        }
    }

    /// Which of [`SceneGpu::passes`] measures it: one per scale with PCF, then the VSM pass.
    fn pass_index(&self) -> usize {
        if self.vsm { 3 } else { scale_index(self.scale) }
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

    /// The file stem, without the scene: `none`, `brute150`, `hybrid50_half`, `hybrid8_vsm`, ...
    fn stem(&self) -> String {
        let base = match self.method {
            None => return "none".into(),
            Some(Method::BruteForce { steps }) => format!("brute{steps}"),
            Some(Method::Hybrid { steps }) => format!("hybrid{steps}"),
        };
        let base = match (self.vsm, self.planes, self.method) {
            (true, _, _) => format!("{base}_vsm"),
            (false, true, Some(Method::BruteForce { .. })) => format!("{base}_planes"),
            _ => base,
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
    /// The variance-shadow-map moments (0 with PCF).
    moments: f64,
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
            } else if s.name == "moments" {
                &mut t.moments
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
        t.total =
            t.shadow_map + t.moments + t.volumes + t.f_prime + t.scattering + t.composite + t.other;
        t
    }

    /// The median of every field over `frames`.
    fn median_of(frames: &[StageTimes]) -> StageTimes {
        let m = |f: fn(&StageTimes) -> f64| median(&frames.iter().map(f).collect::<Vec<_>>());
        StageTimes {
            shadow_map: m(|t| t.shadow_map),
            moments: m(|t| t.moments),
            volumes: m(|t| t.volumes),
            f_prime: m(|t| t.f_prime),
            scattering: m(|t| t.scattering),
            composite: m(|t| t.composite),
            other: m(|t| t.other),
            total: m(|t| t.total),
            wall: m(|t| t.wall),
        }
    }

    /// "shadow map / volumes / F′ / scattering / composite" in ms (VSM moments and scopes of
    /// other names appended when there are any).
    fn breakdown(&self) -> String {
        let mut other = String::new();
        if self.moments > 0.0 {
            other += &format!(" (+ {} moments)", ms(self.moments));
        }
        if self.other > 0.0 {
            other += &format!(" (+ {} other)", ms(self.other));
        }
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
    /// The pass time of each timed frame in round order: (every stage runs, steady). Frame k
    /// of every variant of a scene ran in the same round, so ratios of the k-th frames of two
    /// variants pair frames that ran moments apart.
    per_round: (Vec<f64>, Vec<f64>),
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
    setup: Setup,
    triangles: usize,
    scene_render_ms: f64,
    reference_seconds: f64,
    reference_cached: bool,
    /// Spotlights: how much of the view the frustum reaches.
    coverage: Option<Coverage>,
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
                    Method::Hybrid { steps } | Method::BruteForce { steps } => steps,
                },
                placement: if variant.planes {
                    StepPlacement::SeedPlanes
                } else {
                    StepPlacement::Uniform
                },
            },
        };
        VolumetricFrame {
            camera: scene.camera,
            light,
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
        let light_view = gpu.light_view.clone();
        let frame = self.frame(
            scene,
            &occluders,
            light_view.as_ref(),
            variant,
            scene.light.position,
        );
        let (plan, _, _) = self.timed_frame(gpu, variant.pass_index(), &frame);
        let inscatter = rgba_to_rgb(&read_rgba(ctx, &gpu.black));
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
                plan: None,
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
            plan: run.plan,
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

/// The variants of the point-light scenes' main table.
const MAIN: [Variant; 5] = [
    NO_FOG,
    Variant::brute(150),
    Variant::hybrid(50, Scale::Full),
    Variant::hybrid(50, Scale::Half),
    Variant::hybrid(50, Scale::Quarter),
];
/// The scene without the pass.
const NO_FOG: Variant = Variant {
    method: None,
    scale: Scale::Full,
    vsm: false,
    planes: false,
};
/// The seed's brute force: what every speed-up is relative to.
const BASELINE: Variant = Variant::brute(150);
/// The seed's textured-light hybrid (150 steps; the point-light hybrid used 50).
const TEXTURED_HYBRID: Variant = Variant::hybrid(150, Scale::Full);
/// The light-bleeding reduction of the variance-shadow-map variants.
const VSM_BLEED: f32 = 0.2;
/// The full angle of the "spotlights" scene's frustum, degrees.
const SPOT_FOV: f32 = 35.0;

/// Which comparison a scene serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// A point light: brute force 150, hybrid 50 at three scales, the equal-error sweep.
    Point,
    /// The textured spotlight: brute force 150 against the textured hybrid 150, the sweep.
    Spot,
    /// One field of view of the crossover sweep: brute force 150 and the textured hybrid 150.
    Crossover,
}

/// What to measure on one scene.
#[derive(Clone, Debug)]
struct Setup {
    kind: Kind,
    /// The rows of the main table, measured first, in this order.
    main: Vec<Variant>,
    /// The seed's hybrid configuration for this light: 50 steps for a point light, 150 for a
    /// textured spotlight.
    seed_hybrid: Variant,
    /// Step counts of the equal-error sweep at scale 1: (brute force, hybrid); empty: none.
    sweep: (Vec<u32>, Vec<u32>),
    /// Step counts of brute force with the sampling planes (textured spotlights); empty: none.
    planes_sweep: Vec<u32>,
    /// Hybrid step counts measured both with PCF and with variance shadow maps; empty: none.
    vsm_steps: Vec<u32>,
    /// Timed frames per mode.
    frames: usize,
}

impl Setup {
    /// A point-light scene (the original benchmark), with VSM pairs at `vsm_steps`.
    fn point(quick: bool, frames: usize, vsm_steps: Vec<u32>) -> Setup {
        Setup {
            kind: Kind::Point,
            main: MAIN.to_vec(),
            seed_hybrid: Variant::hybrid(50, Scale::Full),
            sweep: if quick {
                (vec![16, 150, 300], vec![8, 50])
            } else {
                (vec![16, 32, 64, 150, 300], vec![4, 8, 16, 32, 50, 100])
            },
            planes_sweep: Vec::new(),
            vsm_steps,
            frames,
        }
    }

    /// The textured-spotlight scene.
    fn spot(quick: bool, frames: usize) -> Setup {
        Setup {
            kind: Kind::Spot,
            main: vec![
                NO_FOG,
                BASELINE,
                Variant::brute_planes(150),
                TEXTURED_HYBRID,
            ],
            seed_hybrid: TEXTURED_HYBRID,
            sweep: if quick {
                (vec![16, 150], vec![8, 150])
            } else {
                (vec![16, 32, 64, 150, 300], vec![8, 16, 32, 64, 150])
            },
            planes_sweep: if quick {
                vec![16, 150]
            } else {
                vec![16, 32, 64, 150, 300]
            },
            vsm_steps: if quick { vec![8] } else { vec![8, 16, 64] },
            frames,
        }
    }

    /// One field of view of the crossover sweep.
    fn crossover(frames: usize) -> Setup {
        Setup {
            kind: Kind::Crossover,
            main: vec![BASELINE, Variant::brute_planes(150), TEXTURED_HYBRID],
            seed_hybrid: TEXTURED_HYBRID,
            sweep: (Vec::new(), Vec::new()),
            planes_sweep: Vec::new(),
            vsm_steps: Vec::new(),
            frames,
        }
    }

    /// Every variant once: the main table's, the sweep's, then the PCF / VSM pairs.
    fn variants(&self) -> Vec<Variant> {
        let mut out: Vec<Variant> = Vec::new();
        let all = self
            .main
            .iter()
            .copied()
            .chain(self.sweep.0.iter().map(|&n| Variant::brute(n)))
            .chain(self.planes_sweep.iter().map(|&n| Variant::brute_planes(n)))
            .chain(
                self.sweep
                    .1
                    .iter()
                    .map(|&n| Variant::hybrid(n, Scale::Full)),
            )
            .chain(
                self.vsm_steps
                    .iter()
                    .flat_map(|&n| [Variant::hybrid(n, Scale::Full), Variant::hybrid_vsm(n)]),
            );
        for v in all {
            if !out.contains(&v) {
                out.push(v);
            }
        }
        out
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
///
/// The brute-force curve is the sweep's equal steps, or with `planes` its sampling-plane
/// counterpart (textured spotlights); the target is that curve's error at 150 steps, or with
/// `at_hybrid` the error of the seed's hybrid configuration (for when the hybrid cannot reach
/// brute force's).
fn equal_error_row(
    report: &SceneReport,
    metric: &str,
    error_of: fn(&ErrorStats) -> f64,
    steady: bool,
    planes: bool,
    at_hybrid: bool,
) -> (String, Option<(f64, Bound)>) {
    let sweep = &report.setup.sweep;
    let (brute_of, brute_steps, baseline): (fn(u32) -> Variant, &[u32], Variant) = if planes {
        (
            Variant::brute_planes,
            &report.setup.planes_sweep,
            Variant::brute_planes(150),
        )
    } else {
        (Variant::brute, &sweep.0, BASELINE)
    };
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
    let brute = curve(brute_steps.iter().map(|&s| brute_of(s)).collect());
    let hybrid = curve(
        sweep
            .1
            .iter()
            .map(|&s| Variant::hybrid(s, Scale::Full))
            .collect(),
    );
    let target_variant = if at_hybrid {
        report.setup.seed_hybrid
    } else {
        baseline
    };
    let target = error_of(&report.get(target_variant).error);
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
    // A curve already at the target with its fewest steps gives an upper bound on its time:
    // a lower bound on the speed-up for the hybrid, an upper bound for brute force.
    let bound = match (rb, rh) {
        (Reach::AtFewest { .. }, Reach::AtFewest { .. }) => Bound::Unknown,
        (_, Reach::AtFewest { .. }) => Bound::AtLeast,
        (Reach::AtFewest { .. }, _) => Bound::AtMost,
        _ => Bound::Exact,
    };
    let speedup_text = match (speedup, rh) {
        (Some(s), _) => format!("{}×{s:.2}", bound.symbol()),
        (None, Reach::NotReached { .. }) => "none: the hybrid does not reach it".into(),
        (None, _) => "none: brute force does not reach it".into(),
    };
    let row = format!(
        "| {}{} | {metric} | {} | {target:.4}{} | {} | {} | {speedup_text} |",
        report.scene.name,
        if planes {
            " (brute force with the planes)"
        } else {
            ""
        },
        if steady { "steady" } else { "every stage runs" },
        if at_hybrid {
            format!(
                " (the {} {})",
                target_variant.label(),
                target_variant.steps().unwrap_or(0)
            )
        } else {
            String::new()
        },
        describe(rb),
        describe(rh),
    );
    (row, speedup.map(|x| (x, bound)))
}

/// How exact an equal-error speed-up is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Bound {
    /// Both curves interpolated.
    Exact,
    /// The hybrid is already there at its fewest steps: the speed-up is at least this.
    AtLeast,
    /// Brute force is already there at its fewest steps: the speed-up is at most this.
    AtMost,
    /// Both are already there: neither bound holds.
    Unknown,
}

impl Bound {
    /// "", "≥ ", "≤ " or "~ " before a ratio.
    fn symbol(self) -> &'static str {
        match self {
            Bound::Exact => "",
            Bound::AtLeast => "≥ ",
            Bound::AtMost => "≤ ",
            Bound::Unknown => "~ ",
        }
    }

    /// The same in words.
    fn words(self) -> &'static str {
        match self {
            Bound::Exact => "",
            Bound::AtLeast => "at least ",
            Bound::AtMost => "at most ",
            Bound::Unknown => "roughly (both curves at their fewest steps) ",
        }
    }
}

/// How much of the view a spotlight reaches.
#[derive(Clone, Copy, Debug)]
struct Coverage {
    /// The fraction of pixels whose reference in-scattering is non-zero (any channel).
    lit: f64,
    /// The fraction whose ray, up to its first surface or the far plane, meets the frustum at
    /// all (exactly, `reference::frustum_interval`).
    inside: f64,
    /// Over those rays, the mean number of steps the seed's sampling planes take with N = 150
    /// (the march's formula, `march_planes` in `shaders/volumetric/march.wgsl`, evaluated on the
    /// CPU in f64: steps of Δ/N with Δ = 6·d·sin φ, d the light's distance to the frustum entry,
    /// at least (exit − entry)/(8N), at most 8N).
    plane_steps: f64,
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
    if let Some(spot) = &scene.spot {
        // The scene file's texture must be the one measured, texel for texel.
        let path = bench.out.join(&spot.texture_file);
        let back = LightTexture::load(&path).map_err(|e| e.to_string())?;
        if back != spot.texture {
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

    // One pass per scale with PCF, and one with variance shadow maps where they are measured.
    let vsm_config = VolumetricShadowConfig {
        shadow_filter: ShadowFilter::Vsm {
            bleed_reduction: VSM_BLEED,
        },
        ..*config
    };
    let mut configs = vec![config; 3];
    if !setup.vsm_steps.is_empty() {
        configs.push(&vsm_config);
    }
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
    let light_view = scene.spot.as_ref().map(|s| {
        create_light_texture(&ctx.device, &ctx.queue, &s.texture).create_view(&Default::default())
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
        scene,
        setup,
        triangles,
        scene_render_ms,
        reference_seconds,
        reference_cached,
        coverage,
        results,
    })
}

/// The main table of one scene.
fn main_table(report: &SceneReport) -> String {
    let base = report.get(BASELINE);
    let mut s = String::from(
        "| method | steps | scale | pass ms, every stage runs (median) | pass ms, steady | stage timestamps: shadow map / volumes / F′ / scattering / composite (ms, every stage runs) | timestamps / wall | prepare ms (CPU) | rel RMSE | p99 rel err | max rel err | speed-up vs brute force 150 (every stage / steady) |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for &v in &report.setup.main {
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
fn sweep_table(report: &SceneReport) -> String {
    let sweep = &report.setup.sweep;
    let mut s = String::from(
        "| method | steps | pass ms, every stage runs | pass ms, steady | scattering timestamp ms | timestamps / wall | rel RMSE | p99 rel err |\n|---|---|---|---|---|---|---|---|\n",
    );
    let variants = sweep
        .0
        .iter()
        .map(|&n| Variant::brute(n))
        .chain(
            report
                .setup
                .planes_sweep
                .iter()
                .map(|&n| Variant::brute_planes(n)),
        )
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
fn discussion(reports: &[&SceneReport], equal_error: &[String]) -> String {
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

/// The equal-error table rows of one scene (rel RMSE and p99, every stage and steady) and a
/// sentence for each; `seed` is the seed's speed-up range for this light, if it gives one.
fn equal_error_rows(
    r: &SceneReport,
    seed: Option<(f64, f64)>,
    planes: bool,
    at_hybrid: bool,
) -> (Vec<String>, Vec<String>) {
    let mut rows = Vec::new();
    let mut lines = Vec::new();
    for (metric, f) in [
        (
            "rel RMSE",
            (|e: &ErrorStats| e.rel_rmse) as fn(&ErrorStats) -> f64,
        ),
        ("p99 rel err", |e: &ErrorStats| e.p99_rel),
    ] {
        for steady in [false, true] {
            let (row, speedup) = equal_error_row(r, metric, f, steady, planes, at_hybrid);
            rows.push(row);
            let mode = if steady {
                "steady"
            } else {
                "every stage running"
            };
            let (baseline, brute) = if planes {
                (Variant::brute_planes(150), "brute force with the planes")
            } else {
                (BASELINE, "brute force")
            };
            let (target_variant, whose) = if at_hybrid {
                let h = r.setup.seed_hybrid;
                (h, format!("the hybrid {}'s", h.steps().unwrap_or(0)))
            } else {
                (baseline, format!("{brute} 150's"))
            };
            let target = f(&r.get(target_variant).error);
            lines.push(match speedup {
                Some((x, bound)) => format!(
                    "**{}**, at {whose} {metric} ({target:.4}), {mode}: the hybrid is {}×{x:.2} as fast as {brute}{}.",
                    r.scene.name,
                    bound.words(),
                    seed.map_or(String::new(), |(lo, hi)| format!(" ({})", against(x, lo, hi)))
                ),
                None => format!(
                    "**{}**, at {whose} {metric} ({target:.4}), {mode}: no speed-up can be given, because a curve does not reach that error (see the table).",
                    r.scene.name
                ),
            });
        }
    }
    (rows, lines)
}

/// The header of an equal-error table.
const EQUAL_ERROR_HEADER: &str = "| scene | error | timing | target (brute force 150) | brute force reaches it at | hybrid reaches it at | speed-up |\n|---|---|---|---|---|---|---|";

/// "×a / ×b": brute force over hybrid, every stage running and steady.
fn speedups(b: &Measured, h: &Measured) -> (f64, f64) {
    (
        b.pass_ms(false) / h.pass_ms(false),
        b.pass_ms(true) / h.pass_ms(true),
    )
}

/// Brute force's time over the hybrid's frame by frame, pairing the frames of the same round
/// (which ran moments apart, so a slow spell of the machine hits both): (median, smallest,
/// largest) over the rounds, every stage running or steady.
fn paired(b: &Measured, h: &Measured, steady: bool) -> (f64, f64, f64) {
    let (bt, ht) = if steady {
        (&b.per_round.1, &h.per_round.1)
    } else {
        (&b.per_round.0, &h.per_round.0)
    };
    let ratios: Vec<f64> = bt.iter().zip(ht).map(|(b, h)| b / h).collect();
    (
        median(&ratios),
        ratios.iter().copied().fold(f64::INFINITY, f64::min),
        ratios.iter().copied().fold(0.0, f64::max),
    )
}

/// The section of the textured-spotlight scene; `sphere` is the point-light sphere scene's
/// report, when it was measured, for the comparison the seed makes.
fn spot_section(r: &SceneReport, sphere: Option<&SceneReport>) -> String {
    let mut s = String::new();
    let light = r.scene.spot_light().expect("a spotlight scene");
    let desc = r.scene.spot.as_ref().expect("a spotlight scene");
    let c = r.coverage.expect("a spotlight scene has its coverage");
    let _ = writeln!(
        s,
        "## Scene \"{}\": a textured spotlight, {} triangles\n",
        r.scene.name, r.triangles
    );
    let _ = writeln!(
        s,
        "The sphere scene's geometry and camera under a textured spotlight instead of the point light: apex at {}, aimed at {} (the sphere's centre), a square frustum of {}°, intensity {}, β = {}, projecting `LightTexture::cookie({})` (four coloured sectors split by a dark cross, black outside a disc; written as `{}` next to the scene files, uploaded as Rgba16Float with `gpu::create_light_texture`). {:.0}% of the pixels receive in-scattering ({:.0}% of the rays meet the frustum before their surface); the sphere's shadow runs down the middle of four coloured shafts. The caller's own scene render takes {} ms. Reference: the exact `reference::render_spot_inscatter` (rel_tol {REFERENCE_REL_TOL:e}), {}.\n",
        light.position,
        SPOT_TARGET,
        light.fov_deg,
        light.intensity,
        r.scene.medium.beta,
        desc.texture.width(),
        desc.texture_file,
        100.0 * c.lit,
        100.0 * c.inside,
        ms(r.scene_render_ms),
        if r.reference_cached {
            "read from the cache".to_string()
        } else {
            format!("rendered in {:.0} s", r.reference_seconds)
        }
    );
    let _ = writeln!(
        s,
        "Three renderers, all the same shader (`march_brute` / `march_hybrid`), none marching anything outside the frustum, all with `lit_steps` equal to their steps:\n\n\
         - **brute force** (`StepPlacement::Uniform`): N equal steps over each ray's whole stretch inside the frustum, each shadow-tested and textured: the seed's \"150 ray samples per pixel\", and the baseline of the speed-ups.\n\
         - **brute force, planes** (`StepPlacement::SeedPlanes`): the seed's sampling planes over the same stretch, every step shadow-tested. The step is Δ/N with Δ = 6·d·sin φ (d: the light's distance to the frustum entry), so the number of steps follows the stretch's length, not N: with N = 150 it is {:.0} steps on average over the rays that meet the frustum here (computed on the CPU from the shader's formula).\n\
         - **textured hybrid** (`SeedPlanes`): the same plane grid on a ray that crosses a shadow volume, shadow-tested only between the crossings; `lit_steps` equal steps with no shadow test on a ray that crosses none (the seed's textured-light hybrid; N = 150 is its configuration).\n",
        c.plane_steps
    );
    s += &main_table(r);
    let _ = writeln!(
        s,
        "\nEqual-error sweep (scale 1; the hybrid rows are the textured hybrid):\n"
    );
    s += &sweep_table(r);
    let (mut rows, mut lines) = (Vec::new(), Vec::new());
    for (planes, at_hybrid) in [(false, false), (false, true), (true, false)] {
        let (more_rows, more_lines) = equal_error_rows(r, None, planes, at_hybrid);
        rows.extend(more_rows);
        lines.extend(more_lines);
    }
    let _ = writeln!(
        s,
        "\nSpeed-up at equal error, computed as for the point lights (brute force at steps {:?}, with the planes at {:?}, textured hybrid at {:?}). The target is brute force 150's error as for the point lights; where the hybrid cannot reach it, the rows named *the hybrid 150* take the hybrid 150's own error as the target instead, and ask how fast brute force gets there:\n\n{EQUAL_ERROR_HEADER}",
        r.setup.sweep.0, r.setup.planes_sweep, r.setup.sweep.1
    );
    for row in rows {
        let _ = writeln!(s, "{row}");
    }
    let b = r.get(BASELINE);
    let bp = r.get(Variant::brute_planes(150));
    let h = r.get(TEXTURED_HYBRID);
    let (every, steady) = speedups(b, h);
    let (every_p, steady_p) = speedups(bp, h);
    let _ = writeln!(s, "\nDiscussion:\n");
    let _ = writeln!(
        s,
        "- Textured hybrid 150 against brute force 150 (the seed's two configurations for textured light): ×{every:.2} with every stage running (×{:.2} between the fastest frames of each; paired round by round ×{:.2}, range ×{:.2}–×{:.2}), ×{steady:.2} in the steady state — but at rel RMSE {:.4} against {:.4} and p99 rel err {:.4} against {:.4}: at equal step counts the hybrid is the less accurate of the two, because its plane grid takes far fewer steps than brute force's 150. Against brute force with the same planes it is ×{every_p:.2} / ×{steady_p:.2} (every stage / steady), at rel RMSE {:.4} for brute force.",
        b.fastest / h.fastest,
        paired(b, h, false).0,
        paired(b, h, false).1,
        paired(b, h, false).2,
        h.error.rel_rmse,
        b.error.rel_rmse,
        h.error.p99_rel,
        b.error.p99_rel,
        bp.error.rel_rmse
    );
    let _ = writeln!(
        s,
        "- Stage timestamps, every stage running: the scattering stage takes {} ms for brute force, {} ms for brute force with the planes and {} ms for the textured hybrid, plus {} ms of shadow volumes ({} triangles) for the hybrid. The hybrid's march costs more than brute force's with the planes although it shadow-tests fewer steps: by construction, its rays that cross no shadow volume take `lit_steps` = 150 equal steps instead of the plane grid's few (the two kinds of ray are not timed apart).",
        ms(b.rebuild.scattering),
        ms(bp.rebuild.scattering),
        ms(h.rebuild.scattering),
        ms(h.rebuild.volumes),
        h.plan.as_ref().map_or(0, |p| p.volume_triangles),
    );
    if let Some(p) = sphere {
        let (pe, ps) = speedups(p.get(BASELINE), p.get(Variant::hybrid(50, Scale::Full)));
        let _ = writeln!(
            s,
            "- Against the point light on the same geometry: there hybrid 50 against brute force 150 is ×{pe:.2} / ×{ps:.2} (every stage / steady, scene \"sphere\" above), here the textured hybrid 150 against brute force 150 is ×{every:.2} / ×{steady:.2}: {}.",
            if every < pe && steady < ps {
                "smaller, as the seed says (\"somewhat less pronounced\")"
            } else if every > pe && steady > ps {
                "larger, unlike what the seed says (\"somewhat less pronounced\")"
            } else {
                "smaller in one mode and larger in the other, so the seed's \"somewhat less pronounced\" is neither confirmed nor contradicted at these step counts"
            }
        );
    }
    // The rows say where a curve does not reach a target; the lines give the speed-ups.
    let unreached = lines
        .iter()
        .filter(|l| l.contains("no speed-up can be given"))
        .count();
    if unreached > 0 {
        let best = |f: fn(&ErrorStats) -> f64| {
            r.setup
                .sweep
                .1
                .iter()
                .map(|&n| f(&r.get(Variant::hybrid(n, Scale::Full)).error))
                .fold(f64::INFINITY, f64::min)
        };
        let _ = writeln!(
            s,
            "- In {unreached} of the {} rows one curve never reaches the target (see the table): the textured hybrid's best errors in the sweep are rel RMSE {:.4} and p99 rel err {:.4}, against brute force 150's {:.4} and {:.4}.",
            lines.len(),
            best(|e| e.rel_rmse),
            best(|e| e.p99_rel),
            b.error.rel_rmse,
            b.error.p99_rel
        );
    }
    for line in lines
        .iter()
        .filter(|l| !l.contains("no speed-up can be given"))
    {
        let _ = writeln!(s, "- {line}");
    }
    let _ = writeln!(
        s,
        "- Why, by construction (`shaders/volumetric/march.wgsl`): under a textured light every step samples the texture, so unlike a point light the lit stretches are not analytic and the hybrid cannot skip them; what it saves is the shadow-map lookups outside [t_a, t_b] (and, against equal steps, whatever the plane grid leaves out). The crossover below shows how the gain depends on the frustum's size."
    );
    s
}

/// One field of view of the crossover sweep, for the words under its table.
struct CrossoverPoint {
    fov: f32,
    coverage: f64,
    /// The hybrid's speed-up over brute force, every stage running: median over the rounds
    /// of the paired ratio, and its smallest and largest.
    paired: (f64, f64, f64),
    /// The same, steady.
    paired_steady: (f64, f64, f64),
}

impl CrossoverPoint {
    /// "35° (31% coverage, ×1.50)".
    fn describe(&self) -> String {
        format!(
            "{}° ({:.0}% coverage, ×{:.2})",
            self.fov,
            100.0 * self.coverage,
            self.paired.0
        )
    }

    /// Whether every round agrees on which method is faster.
    fn resolved(&self) -> bool {
        self.paired.1 > 1.0 || self.paired.2 < 1.0
    }
}

/// The crossover section: brute force 150 against the textured hybrid 150 as the frustum
/// widens. `main` is the "spotlights" scene's report, when measured: the same configuration as
/// one of the sweep's fields of view, so the two say how much the run's timing drifts.
fn crossover_section(reports: &[&SceneReport], main: Option<&SceneReport>) -> String {
    let mut s = String::new();
    let frames = reports.first().map_or(0, |r| r.setup.frames);
    let fovs: Vec<String> = reports
        .iter()
        .filter_map(|r| r.scene.spot.as_ref().map(|d| format!("{}°", d.fov_deg)))
        .collect();
    let _ = writeln!(
        s,
        "## Crossover: the textured hybrid against brute force as the frustum widens\n\n\
         The \"spotlights\" scene with the frustum's full angle at {}, the light always at {} aimed at the sphere's centre; brute force 150 (equal steps), brute force 150 with the planes and the textured hybrid 150 (scale 1, `lit_steps` 150), each field of view against its own exact reference, {frames} timed frames per mode, interleaved round by round. Coverage is the fraction of pixels whose reference in-scattering is non-zero (the cookie's black border and cross make it smaller than the fraction of rays that meet the frustum, the next column). The speed-ups are at equal step counts (the seed's configurations); the errors beside them say how far from equal error they are. Because this machine's speed drifts during a run (see the spread), the speed-ups are *paired*: brute force's time over the hybrid's in the same round (frames moments apart), the median over the rounds with the smallest and largest in brackets; the ratio of the medians is given too.\n",
        fovs.join(", "),
        SPOT_POSITION
    );
    let _ = writeln!(
        s,
        "| field of view | coverage (in-scattering > 0) | rays meeting the frustum | plane steps per such ray (N = 150) | brute force 150 ms, every stage / steady | brute force, planes 150 ms | textured hybrid 150 ms | hybrid: volumes / scattering timestamps ms | brute force: scattering timestamp ms | hybrid's speed-up over brute force, paired, every stage (range) | paired, steady (range) | ratio of the medians, every stage / steady | hybrid over brute force with the planes (ratio of medians, every stage / steady) | rel RMSE: brute force / planes / hybrid | p99 rel err: brute force / planes / hybrid |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let mut points = Vec::new();
    for r in reports {
        let (Some(c), Some(d)) = (r.coverage, r.scene.spot.as_ref()) else {
            continue;
        };
        let b = r.get(BASELINE);
        let bp = r.get(Variant::brute_planes(150));
        let h = r.get(TEXTURED_HYBRID);
        let (every, steady) = speedups(b, h);
        let (every_p, steady_p) = speedups(bp, h);
        let point = CrossoverPoint {
            fov: d.fov_deg,
            coverage: c.lit,
            paired: paired(b, h, false),
            paired_steady: paired(b, h, true),
        };
        let _ = writeln!(
            s,
            "| {}° | {:.1}% | {:.1}% | {:.0} | {} / {} | {} / {} | {} / {} | {} / {} | {} | ×{:.2} (×{:.2}–×{:.2}) | ×{:.2} (×{:.2}–×{:.2}) | ×{every:.2} / ×{steady:.2} | ×{every_p:.2} / ×{steady_p:.2} | {:.4} / {:.4} / {:.4} | {:.4} / {:.4} / {:.4} |",
            d.fov_deg,
            100.0 * c.lit,
            100.0 * c.inside,
            c.plane_steps,
            ms(b.pass_ms(false)),
            ms(b.pass_ms(true)),
            ms(bp.pass_ms(false)),
            ms(bp.pass_ms(true)),
            ms(h.pass_ms(false)),
            ms(h.pass_ms(true)),
            ms(h.rebuild.volumes),
            ms(h.rebuild.scattering),
            ms(b.rebuild.scattering),
            point.paired.0,
            point.paired.1,
            point.paired.2,
            point.paired_steady.0,
            point.paired_steady.1,
            point.paired_steady.2,
            b.error.rel_rmse,
            bp.error.rel_rmse,
            h.error.rel_rmse,
            b.error.p99_rel,
            bp.error.p99_rel,
            h.error.p99_rel,
        );
        points.push(point);
    }
    if points.is_empty() {
        return s;
    }
    let _ = writeln!(s);
    let list = |ps: &[&CrossoverPoint]| {
        ps.iter()
            .map(|p| p.describe())
            .collect::<Vec<_>>()
            .join(", ")
    };
    // Faster or slower in every round, or level within the machine's noise.
    let faster: Vec<&CrossoverPoint> = points
        .iter()
        .filter(|p| p.resolved() && p.paired.0 > 1.0)
        .collect();
    let slower: Vec<&CrossoverPoint> = points
        .iter()
        .filter(|p| p.resolved() && p.paired.0 < 1.0)
        .collect();
    let level: Vec<&CrossoverPoint> = points.iter().filter(|p| !p.resolved()).collect();
    let mut groups = Vec::new();
    if !faster.is_empty() {
        groups.push(format!(
            "every round has the textured hybrid faster than brute force at {}",
            list(&faster)
        ));
    }
    if !level.is_empty() {
        groups.push(format!(
            "the rounds disagree at {} (the paired range straddles 1: level within this machine's noise)",
            list(&level)
        ));
    }
    if !slower.is_empty() {
        groups.push(format!(
            "every round has brute force faster at {}",
            list(&slower)
        ));
    }
    let not_faster: Vec<f32> = level.iter().chain(&slower).map(|p| p.fov).collect();
    let fmin = faster.iter().map(|p| p.fov).fold(f32::MAX, f32::min);
    let fmax = faster.iter().map(|p| p.fov).fold(f32::MIN, f32::max);
    let nmin = not_faster.iter().copied().fold(f32::MAX, f32::min);
    let nmax = not_faster.iter().copied().fold(f32::MIN, f32::max);
    let crossing = if faster.is_empty() {
        "On our implementation the hybrid does not pay off at any field of view measured."
            .to_string()
    } else if not_faster.is_empty() {
        "On our implementation it pays off at every field of view measured: there is no crossover between the narrowest and the widest frustum.".to_string()
    } else if fmin > nmax {
        format!(
            "On our implementation it pays off from {fmin}° on and does not stop paying off as the frustum widens, up to the widest measured: the crossover is on the narrow side, between {nmax}° and {fmin}°, and below it the hybrid is at best level with brute force."
        )
    } else if fmax < nmin {
        format!(
            "On our implementation it stops paying off as the frustum widens, between {fmax}° and {nmin}°."
        )
    } else {
        "The fields of view where it pays off and where it does not interleave: there is no single crossover.".to_string()
    };
    let verdict = format!(
        "At equal step counts, with every stage running, {}. {crossing}",
        groups.join("; ")
    );
    let (narrow, wide) = (&points[0], points.last().expect("points"));
    let peak = points
        .iter()
        .max_by(|a, b| a.paired.0.total_cmp(&b.paired.0))
        .expect("points");
    let drift = main.and_then(|m| {
        let fov = m.scene.spot.as_ref()?.fov_deg;
        let twin = reports
            .iter()
            .find(|r| r.scene.spot.as_ref().is_some_and(|d| d.fov_deg == fov))?;
        let (mb, mh) = (m.get(BASELINE), m.get(TEXTURED_HYBRID));
        let (tb, th) = (twin.get(BASELINE), twin.get(TEXTURED_HYBRID));
        Some(format!(
            "\n- The {fov}° row repeats the configuration of the \"spotlights\" scene above, measured earlier in the same run: there brute force 150 and the hybrid 150 took {} and {} ms (paired ×{:.2}), here {} and {} ms (paired ×{:.2}). The difference is the machine's drift between the two, and a fair measure of how far single numbers here can be trusted.",
            ms(mb.pass_ms(false)),
            ms(mh.pass_ms(false)),
            paired(mb, mh, false).0,
            ms(tb.pass_ms(false)),
            ms(th.pass_ms(false)),
            paired(tb, th, false).0
        ))
    });
    let _ = writeln!(
        s,
        "- {verdict}\n\
         - Against the seed (\"less pronounced, especially in scenes where the light frustum covers most of the view\"): from the narrowest frustum ({}) to the widest ({}) the paired speed-up {}; it is largest at {}. In the steady state it goes from ×{:.2} to ×{:.2}.\n\
         - At equal error the picture is different: the hybrid's plane grid is much coarser than brute force's 150 equal steps (compare the errors), and the equal-error table of the \"spotlights\" scene shows what that costs there. An equal-error sweep at every field of view would take several times this section's run time and is not measured.{}",
        narrow.describe(),
        wide.describe(),
        if wide.paired.0 < narrow.paired.0 * 0.9 {
            "falls, as the seed says"
        } else if wide.paired.0 > narrow.paired.0 * 1.1 {
            "rises, unlike what the seed says"
        } else {
            "stays about the same (within 10%)"
        },
        peak.describe(),
        narrow.paired_steady.0,
        wide.paired_steady.0,
        drift.unwrap_or_default()
    );
    s
}

/// The variance-shadow-map section: the moments pass's cost and the steps it saves.
fn vsm_section(reports: &[&SceneReport]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## Variance shadow maps: what they cost and what they save\n\n\
         `ShadowFilter::Vsm {{ bleed_reduction: {VSM_BLEED} }}` on a pass of its own, against the PCF pass, the hybrid at scale 1 (for the spotlight, the textured hybrid with the sampling planes). The moments pass runs whenever the shadow map does (every frame of a moving light) and is reused with it (steady). *VSM − PCF* is the difference of the median pass times, *paired* the median over the rounds of the difference between frames of the same round (less exposed to the machine's drift); *moments* is the moments pass's own timestamp (median, every stage running).\n"
    );
    let _ = writeln!(
        s,
        "| scene | steps | PCF ms, every stage | VSM ms, every stage | VSM − PCF (paired) | moments timestamp ms | PCF ms, steady | VSM ms, steady | VSM − PCF, steady (paired) | rel RMSE, PCF / VSM | p99 rel err, PCF / VSM |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in reports {
        for &n in &r.setup.vsm_steps {
            let p = r.get(Variant::hybrid(n, Scale::Full));
            let v = r.get(Variant::hybrid_vsm(n));
            let paired_delta = |a: &[f64], b: &[f64]| {
                median(&a.iter().zip(b).map(|(x, y)| x - y).collect::<Vec<_>>())
            };
            let _ = writeln!(
                s,
                "| {} | {n} | {} | {} | {:+.1} ({:+.1}) | {} | {} | {} | {:+.1} ({:+.1}) | {:.4} / {:.4} | {:.4} / {:.4} |",
                r.scene.name,
                ms(p.pass_ms(false)),
                ms(v.pass_ms(false)),
                v.pass_ms(false) - p.pass_ms(false),
                paired_delta(&v.per_round.0, &p.per_round.0),
                ms(v.rebuild.moments),
                ms(p.pass_ms(true)),
                ms(v.pass_ms(true)),
                v.pass_ms(true) - p.pass_ms(true),
                paired_delta(&v.per_round.1, &p.per_round.1),
                p.error.rel_rmse,
                v.error.rel_rmse,
                p.error.p99_rel,
                v.error.p99_rel
            );
        }
    }
    let _ = writeln!(
        s,
        "\nWhat it saves: for each VSM step count, the PCF hybrid's sweep (the step counts of the scene's sweep above) is interpolated, as for the equal-error speed-ups, to where it reaches the same error, and its time there is compared with VSM's. *Moments free* is VSM's every-stage time less its moments timestamp: an engine that already has the variance shadow map (the seed's exception) pays only the rest. A ratio above 1 means VSM is faster at that error.\n"
    );
    let _ = writeln!(
        s,
        "| scene | VSM steps | error | VSM's error | PCF reaches it at | PCF ms there, every stage / steady | VSM ms, every stage / moments free / steady | PCF time / VSM time: every stage / moments free / steady |\n|---|---|---|---|---|---|---|---|"
    );
    let mut verdicts: Vec<(String, [Vec<f64>; 3], Vec<String>)> = Vec::new();
    for r in reports {
        let mut ratios: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
        let mut notes = Vec::new();
        for (metric, f) in [
            (
                "rel RMSE",
                (|e: &ErrorStats| e.rel_rmse) as fn(&ErrorStats) -> f64,
            ),
            ("p99 rel err", |e: &ErrorStats| e.p99_rel),
        ] {
            let curve = |steady: bool| -> Vec<(u32, f64, f64)> {
                r.setup
                    .sweep
                    .1
                    .iter()
                    .map(|&n| {
                        let m = r.get(Variant::hybrid(n, Scale::Full));
                        (n, f(&m.error), m.pass_ms(steady))
                    })
                    .collect()
            };
            for &n in &r.setup.vsm_steps {
                let v = r.get(Variant::hybrid_vsm(n));
                let target = f(&v.error);
                let (every, steady) = (reach(&curve(false), target), reach(&curve(true), target));
                let v_every = v.pass_ms(false);
                let v_free = v_every - v.rebuild.moments;
                let v_steady = v.pass_ms(true);
                let (where_, pcf, ratio) = match (every, steady) {
                    (Reach::Interpolated { steps, ms: te }, Reach::Interpolated { ms: ts, .. }) => {
                        let r3 = [te / v_every, te / v_free, ts / v_steady];
                        for (k, x) in r3.iter().enumerate() {
                            ratios[k].push(*x);
                        }
                        (
                            format!("{steps:.0} steps"),
                            format!("{} / {}", ms(te), ms(ts)),
                            format!("×{:.2} / ×{:.2} / ×{:.2}", r3[0], r3[1], r3[2]),
                        )
                    }
                    (
                        Reach::AtFewest { steps, ms: te },
                        Reach::AtFewest { ms: ts, .. } | Reach::Interpolated { ms: ts, .. },
                    ) => {
                        notes.push(format!(
                            "at {n} VSM steps ({metric}) PCF is as accurate already with its fewest steps ({steps}), so VSM saves at most ×{:.2} / ×{:.2} / ×{:.2} there",
                            te / v_every,
                            te / v_free,
                            ts / v_steady
                        ));
                        (
                            format!("already at {steps} steps (fewest measured)"),
                            format!("≤ {} / ≤ {}", ms(te), ms(ts)),
                            format!(
                                "≤ ×{:.2} / ≤ ×{:.2} / ≤ ×{:.2}",
                                te / v_every,
                                te / v_free,
                                ts / v_steady
                            ),
                        )
                    }
                    (Reach::NotReached { best_error, steps }, _)
                    | (_, Reach::NotReached { best_error, steps }) => {
                        notes.push(format!(
                            "at {n} VSM steps ({metric}) PCF never gets as accurate (best {best_error:.4} at {steps} steps)"
                        ));
                        (
                            format!("not reached (best {best_error:.4} at {steps} steps)"),
                            "—".into(),
                            "VSM only".into(),
                        )
                    }
                    _ => ("—".into(), "—".into(), "—".into()),
                };
                let _ = writeln!(
                    s,
                    "| {} | {n} | {metric} | {target:.4} | {where_} | {pcf} | {} / {} / {} | {ratio} |",
                    r.scene.name,
                    ms(v_every),
                    ms(v_free),
                    ms(v_steady)
                );
            }
        }
        verdicts.push((r.scene.name.clone(), ratios, notes));
    }
    let _ = writeln!(s);
    let word = |x: f64| {
        if x < 0.9 {
            "VSM costs more than it saves"
        } else if x > 1.1 {
            "VSM saves more than it costs"
        } else {
            "roughly break-even (within 10%)"
        }
    };
    for r in reports {
        let pairs: Vec<(u32, &Measured, &Measured)> = r
            .setup
            .vsm_steps
            .iter()
            .map(|&n| {
                (
                    n,
                    r.get(Variant::hybrid(n, Scale::Full)),
                    r.get(Variant::hybrid_vsm(n)),
                )
            })
            .collect();
        let worse = pairs
            .iter()
            .filter(|(_, p, v)| v.error.rel_rmse > p.error.rel_rmse)
            .count();
        let moments: Vec<f64> = pairs.iter().map(|(_, _, v)| v.rebuild.moments).collect();
        let share: Vec<f64> = pairs
            .iter()
            .map(|(_, p, v)| v.rebuild.moments / p.pass_ms(false))
            .collect();
        let same = pairs.iter().all(|(_, p, v)| {
            (v.error.rel_rmse - p.error.rel_rmse).abs() <= 0.01 * p.error.rel_rmse
        });
        let _ = writeln!(
            s,
            "- **{}**: the moments pass takes {} ms (median over the step counts; {:.0}% of the PCF hybrid's every-stage time at those steps). At equal steps VSM's rel RMSE is above PCF's at {worse} of {} step counts ({}).{}",
            r.scene.name,
            ms(median(&moments)),
            100.0 * median(&share),
            pairs.len(),
            pairs
                .iter()
                .map(|(n, p, v)| format!(
                    "{n}: {:.4} against {:.4}",
                    v.error.rel_rmse, p.error.rel_rmse
                ))
                .collect::<Vec<_>>()
                .join("; "),
            if same {
                " The two agree to within 1% at every step count: the shadow boundaries do not limit the error here (the steps and the texture do), so VSM cannot save steps, and the comparison below measures only what it costs."
            } else {
                ""
            }
        );
    }
    for (name, ratios, notes) in &verdicts {
        let modes = [
            "building the moments every frame",
            "with the moments already there",
            "steady (shadow map and moments reused)",
        ];
        let parts: Vec<String> = ratios
            .iter()
            .zip(modes)
            .filter(|(v, _)| !v.is_empty())
            .map(|(v, mode)| {
                let m = median(v);
                format!(
                    "{mode}: median ×{m:.2} (range ×{:.2}–×{:.2}), {}",
                    v.iter().copied().fold(f64::INFINITY, f64::min),
                    v.iter().copied().fold(0.0, f64::max),
                    word(m)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "- **{name}**, PCF time over VSM time at equal error over the step counts and both error measures where both curves reach it — {}.{}",
            if parts.is_empty() {
                "no comparison was possible".to_string()
            } else {
                parts.join("; ")
            },
            if notes.is_empty() {
                String::new()
            } else {
                format!(" Not in these figures: {}.", notes.join("; "))
            }
        );
    }
    let _ = writeln!(
        s,
        "- The seed found the moments' cost \"roughly equal to the performance gained by using fewer samples\", with a gain where VSMs already exist. The lines above are the measured counterparts; note that the reference has exact, hard shadows, so VSM's softer boundaries count as error here, whereas the seed judged by eye (aliasing), where softening helps."
    );
    s
}

/// The scene groups `--scene` accepts.
const SCENE_GROUPS: [&str; 4] = ["sphere", "sculpture", "spotlights", "crossover"];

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
        } else if quick || only.is_some() {
            None
        } else {
            Some(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/volumetric_bench.md"))
        },
        only,
        verbose: args.flag("--verbose"),
        csv: args
            .has("--csv")
            .then(|| PathBuf::from(args.value("--csv", String::new()))),
    };
    if options.size.0 == 0
        || options.size.1 == 0
        || options.frames == 0
        || options.crossover_frames == 0
    {
        eprintln!("error: --width, --height, --frames and --crossover-frames must be positive");
        std::process::exit(2);
    }
    if let Err(e) = run(&args, &options, started) {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

/// One line per (scene, variant): what `examples/report.rs` reads. Columns: scene, method,
/// steps, scale, vsm, planes, the pass time per frame with every stage running and steady (ms,
/// on the run's basis), relative RMSE, p99 relative error, the image's file stem, and the
/// scene render's own time (ms; the "no volumetrics" frame).
fn write_csv(path: &Path, reports: &[SceneReport]) -> Result<(), String> {
    let mut out = String::from(
        "scene,method,steps,scale,vsm,planes,rebuild_ms,steady_ms,rel_rmse,p99_rel,stem,scene_ms\n",
    );
    for r in reports {
        for m in &r.results {
            let v = m.variant;
            let _ = writeln!(
                out,
                "{},{},{},{},{},{},{:.6},{:.6},{:.6e},{:.6e},{}_{},{:.6}",
                r.scene.name,
                v.label().replace(", ", " + "),
                v.steps().unwrap_or(0),
                v.scale_label(),
                v.vsm,
                v.planes,
                m.pass_ms(false),
                m.pass_ms(true),
                m.error.rel_rmse,
                m.error.p99_rel,
                r.scene.name,
                v.stem(),
                r.scene_render_ms
            );
        }
    }
    std::fs::write(path, out).map_err(|e| format!("{}: {e}", path.display()))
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
    if wanted("spotlights") {
        jobs.push((
            spotlight_scene("spotlights", SPOT_FOV),
            Setup::spot(quick, frames),
        ));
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
        basis.describe(),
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
    if let Some(csv) = &options.csv {
        write_csv(csv, &reports)?;
    }
    let of_kind =
        |k: Kind| -> Vec<&SceneReport> { reports.iter().filter(|r| r.setup.kind == k).collect() };
    let (point, spot, crossover) = (
        of_kind(Kind::Point),
        of_kind(Kind::Spot),
        of_kind(Kind::Crossover),
    );
    let with_vsm: Vec<&SceneReport> = reports
        .iter()
        .filter(|r| !r.setup.vsm_steps.is_empty())
        .collect();

    // Equal error, point lights.
    let mut eq_rows = Vec::new();
    let mut eq_lines = Vec::new();
    for r in &point {
        let (rows, lines) = equal_error_rows(r, Some((3.0, 8.0)), false, false);
        eq_rows.extend(rows);
        eq_lines.extend(lines);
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
        .flat_map(|r| r.results.iter().map(move |m| (r.scene.name.as_str(), m)))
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
    let references: Vec<String> = reports
        .iter()
        .filter(|r| !r.reference_cached)
        .map(|r| format!("{} {:.0} s", r.scene.name, r.reference_seconds))
        .collect();

    let elapsed = started.elapsed().as_secs_f64();
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# volumetric_bench: time and error of `VolumetricShadowPass`\n\n\
         Generated by `examples/volumetric_bench.rs` (run `cargo run --release --example volumetric_bench` to regenerate this file; images, EXRs and scene files go to `out/volumetric_bench/`).\n"
    );
    let _ = writeln!(md, "- adapter: {adapter}");
    let _ = writeln!(md, "- date: {}", common::provenance::today());
    let _ = writeln!(
        md,
        "- crate revision: {}",
        common::provenance::crate_revision()
    );
    let _ = writeln!(md, "- command: `{}`", args.command_line);
    let _ = writeln!(
        md,
        "- resolution: {}×{}; frames: {frames} timed per mode after one warm-up frame ({} in the crossover sweep), medians reported",
        size.0, size.1, options.crossover_frames
    );
    let _ = writeln!(
        md,
        "- pass time: {} (see the notes below)",
        basis.describe()
    );
    let _ = writeln!(
        md,
        "- pass configuration: the defaults (cube shadow map {}² per face, F′ table {}×{}, bias {}, shadow filter {:?}), colour target {color_format:?}, depth Depth32Float, upsampling {:?}; spotlights: one {}² shadow-map face, `LightTexture::cookie(64)` as Rgba16Float, `StepPlacement::Uniform` for brute force and `SeedPlanes` for the hybrid and for brute force \"with the planes\", `lit_steps` = the method's steps; VSM rows: `ShadowFilter::Vsm {{ bleed_reduction: {VSM_BLEED} }}` on a pass of their own",
        config.shadow_map_size,
        config.f_prime_size.0,
        config.f_prime_size.1,
        config.shadow_bias,
        config.shadow_filter,
        Upsample::default(),
        config.shadow_map_size
    );
    let _ = writeln!(
        md,
        "- reference: the exact `reference::render_inscatter` (point lights) and `reference::render_spot_inscatter` (spotlights; exact visibility, adaptive quadrature, rel_tol {REFERENCE_REL_TOL:e}) at the same size, cached in the output folder"
    );
    let _ = writeln!(
        md,
        "- whole run: {elapsed:.0} s ({})\n",
        if references.is_empty() {
            "every reference read from the cache".to_string()
        } else {
            format!("references rendered: {}", references.join(", "))
        }
    );
    let _ = writeln!(md, "## What the columns mean\n");
    let _ = writeln!(
        md,
        "- **pass ms**: {}, median over the frames. *Every stage runs*: the light moves (by k·10⁻⁴ along (1, 1, 1) in frame k) before every frame, so the shadow map and the F′ table are rebuilt every frame (a moving light; the speed-ups use these unless marked steady). *Steady*: the light stays put, so the plan reuses the shadow map and F′ (`Decision::Reuse`) and only the shadow volumes, scattering and composite run.\n\
         - **stage timestamps**: per stage, from `record_timed` with a `GpuTimer` (timestamp queries around each of the pass's render and compute passes), medians over the every-stage-runs frames; *shadow map* sums the six cube faces (one face for a spotlight), *volumes* the nearest and farthest crossing passes; the upsampling filter is part of the composite. **timestamps / wall**: how much of the wall-clock time the timestamps account for (median over all timed frames of both modes; see the notes on why it is about 50% for brute force on lavapipe).\n\
         - **prepare ms (CPU)**: `prepare` on the CPU, which for the hybrid includes building the shadow-volume polygons (stage 2); it is in neither the pass time nor the speed-ups.\n\
         - **errors**: of the in-scattering the composite adds to a black colour target (read back from {color_format:?}), against the reference: RMSE over all pixels and channels divided by the reference mean; 99th percentile and maximum of the per-pixel relative error over the pixels whose reference exceeds 1% of the mean. The maximum is one pixel at a shadow edge and says little. *No volumetrics* is the error of leaving the fog out (every pixel 100% wrong), and its pass time is 0 because the pass is not recorded.\n",
        basis.describe()
    );
    for r in &point {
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
        md += &sweep_table(r);
        md += "\n";
    }
    if let Some(first) = point.first() {
        let _ = writeln!(
            md,
            "## Speed-up of the hybrid over brute force at equal error\n\n\
             For each curve (brute force at steps {:?}, hybrid at {:?}, scale 1), log-time is interpolated linearly against log-error between the first two step counts that bracket the error brute force reaches with 150 steps; a curve that never gets there is reported as such, not extrapolated.\n",
            first.setup.sweep.0, first.setup.sweep.1
        );
        let _ = writeln!(md, "{EQUAL_ERROR_HEADER}");
        for row in &eq_rows {
            let _ = writeln!(md, "{row}");
        }
        let _ = writeln!(md, "\n## Discussion\n");
        md += &discussion(&point, &eq_lines);
        md += "\n";
    }
    let sphere_report = point.iter().copied().find(|r| r.scene.name == "sphere");
    for r in &spot {
        md += &spot_section(r, sphere_report);
        md += "\n";
    }
    if !crossover.is_empty() {
        md += &crossover_section(&crossover, spot.first().copied());
        md += "\n";
    }
    if !with_vsm.is_empty() {
        md += &vsm_section(&with_vsm);
        md += "\n";
    }
    for r in &reports {
        let unexpected = r.results.iter().filter(|m| !m.reuse_as_expected).count();
        if unexpected > 0 {
            let _ = writeln!(
                md,
                "Warning: {}: {unexpected} variants did not rebuild / reuse the shadow map and F′ as intended.\n",
                r.scene.name
            );
        }
    }
    let _ = writeln!(md, "## What was measured, and what it is worth\n");
    if ctx.info.device_type == wgpu::DeviceType::Cpu {
        let _ = writeln!(
            md,
            "- This adapter is a CPU rasteriser (lavapipe / llvmpipe): every \"GPU\" stage runs on the CPU's cores. Ratios between methods mean something (the same work on the same processor); the absolute milliseconds say nothing about a GPU. Rasterisation-heavy work (the shadow volumes' large overlapping polygons, six shadow-map faces) costs relatively more here than on a GPU with fixed-function rasterisers and hierarchical depth, and the march relatively less, so the hybrid's advantage on a GPU may well differ, in either direction. The same holds for the moments pass (a small compute pass, cheap anywhere) against the march's texture and shadow-map reads.\n\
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
        "- Timing noise: the frame-to-frame spread ((max − min) / median of the every-stage-runs frames) is {:.0}% for the median variant and {:.0}% for the worst; ratios closer to 1 than that are not resolved. The machine is a 2-core virtual machine whose speed varied during the run; nothing else of this benchmark's ran beside it, but other work may have shared its cores.\n\
         - The seed claims the hybrid is 3–8× faster than brute force \"at equal samples\" and that reduced resolution adds another 25–100%. The lines above give the measured counterparts: hybrid 50 against brute force 150 (the seed's two configurations), equal step counts, equal error from the sweep, and scales 1/2 and 1/4 against 1. Equal error is the fair comparison: at equal step counts the hybrid is also more accurate (its steps cover only the shadowed stretch), which a same-steps ratio hides.\n\
         - `prepare`'s CPU time (validation, the hybrid's shadow-volume polygons, uploads) is listed apart and is not in the speed-ups; in an engine it overlaps the GPU's previous frame.\n\
         - Where a curve flattens with more steps, what remains is the shadow map's resolution at shadow edges and the F′ table's interpolation, not the steps. {}\n\
         - The spotlight's texture is uploaded as Rgba16Float, which rounds the cookie's 0.2, 0.3 and 0.9 by less than 2.5·10⁻⁴ relative; the reference uses the f32 cookie, so this is part of the spotlight errors (far below them).\n\
         - The every-stage-runs frames move the light by at most about 0.01, which changes the in-scattering far less than the errors measured; the errors come from each variant's first frame, at the scene's own light. The timed frames of all variants of a scene are interleaved round by round.\n\
         - The surfaces in the PNGs are lit without shadows (Lambert, the light attenuated by e^(−β·d), times the spotlight's texture inside its frustum); the pass shadows only the air.",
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
