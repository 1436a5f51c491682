//! The volumetric bench's measurements: what `examples/volumetric_bench.rs` measures of
//! `VolumetricShadowPass` on each scene and variant (time per stage, error against the exact
//! reference, the plan's reuse), written as CSV tables ([`tables`]) and turned into the Markdown
//! report ([`report`], from `dev/templates/volumetric_bench.md`). The bench measures and writes
//! the tables; the report reads only the tables, so it can be made again from a run's files
//! without measuring (`volumetric_bench --report-only`).

mod equal_error;
pub mod report;
mod sections;
pub mod tables;

use crate::metrics::{ErrorStats, format_ms, median};
use crate::provenance::Provenance;
use crepuscular::gpu::ScopeTiming;
use crepuscular::volumetric::{Method, Scale};
use glam::Vec3;

/// Quadrature tolerance of the reference.
pub const REFERENCE_REL_TOL: f64 = 1e-5;

/// One configuration of the pass, or none.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variant {
    /// `None`: the pass is not recorded (the scene without fog).
    pub method: Option<Method>,
    /// The scattering resolution.
    pub scale: Scale,
    /// Variance shadow maps (`ShadowFilter::Vsm`) instead of PCF: a pass of its own.
    pub vsm: bool,
    /// Under a textured spotlight: the seed's sampling planes (`StepPlacement::SeedPlanes`)
    /// rather than equal steps (`Uniform`). Point lights ignore it.
    pub planes: bool,
    /// The hybrid with `HybridEdges::Aprons`: a pass of its own.
    pub aprons: bool,
    /// The light volume under a textured spotlight: its `lit_steps` (the steps of each ray's
    /// table of the texture's cumulative airlight); 0 elsewhere.
    pub lit: u32,
}

impl Variant {
    /// Brute force with `steps` steps at full resolution; under a textured spotlight, `steps`
    /// equal steps over the ray's whole stretch inside the frustum (the seed's "150 ray samples
    /// per pixel").
    pub const fn brute(steps: u32) -> Variant {
        Variant {
            method: Some(Method::BruteForce { steps }),
            scale: Scale::Full,
            vsm: false,
            planes: false,
            aprons: false,
            lit: 0,
        }
    }

    /// Brute force under a textured spotlight with the seed's sampling planes over the ray's
    /// whole stretch inside the frustum (steps of Δ/`steps`, shadow-tested everywhere).
    pub const fn brute_planes(steps: u32) -> Variant {
        Variant {
            planes: true,
            ..Variant::brute(steps)
        }
    }

    /// The hybrid with `steps` steps at `scale` (under a textured spotlight, with the seed's
    /// sampling planes).
    pub const fn hybrid(steps: u32, scale: Scale) -> Variant {
        Variant {
            method: Some(Method::Hybrid { steps }),
            scale,
            vsm: false,
            planes: true,
            aprons: false,
            lit: 0,
        }
    }

    /// `Method::LightVolume` (exact up to the shadow map; no steps) at full resolution.
    pub const fn light_volume() -> Variant {
        Variant {
            method: Some(Method::LightVolume),
            scale: Scale::Full,
            vsm: false,
            planes: false,
            aprons: false,
            lit: 0,
        }
    }

    /// `Method::LightVolume` under a textured spotlight, its table integrated with `lit_steps`
    /// steps per ray.
    pub const fn light_volume_lit(lit_steps: u32) -> Variant {
        Variant {
            lit: lit_steps,
            ..Variant::light_volume()
        }
    }

    /// The hybrid with `steps` steps at full resolution, with variance shadow maps.
    pub const fn hybrid_vsm(steps: u32) -> Variant {
        Variant {
            vsm: true,
            ..Variant::hybrid(steps, Scale::Full)
        }
    }

    /// The hybrid with `steps` steps at full resolution, with `HybridEdges::Aprons` (under a
    /// textured spotlight, with the seed's sampling planes).
    pub const fn hybrid_aprons(steps: u32) -> Variant {
        Variant {
            aprons: true,
            ..Variant::hybrid(steps, Scale::Full)
        }
    }

    /// The name in tables.
    pub fn label(&self) -> &'static str {
        match self.method {
            None => "no volumetrics",
            Some(Method::BruteForce { .. }) if self.planes => "brute force, planes",
            Some(Method::BruteForce { .. }) => "brute force",
            Some(Method::Hybrid { .. }) if self.vsm => "hybrid, VSM",
            Some(Method::Hybrid { .. }) if self.aprons => "hybrid, aprons",
            Some(Method::Hybrid { .. }) => "hybrid",
            Some(Method::LightVolume) => "light volume",
            Some(Method::Auto { .. }) => "auto",
        }
    }

    /// Which of [`SceneGpu::passes`] measures it: one per scale with PCF, then the VSM pass,
    /// then the pass with aprons.
    pub fn pass_index(&self) -> usize {
        if self.vsm {
            3
        } else if self.aprons {
            4
        } else {
            scale_index(self.scale)
        }
    }

    /// The step count (`None` without the pass).
    pub fn steps(&self) -> Option<u32> {
        match self.method {
            None => None,
            Some(Method::BruteForce { steps } | Method::Hybrid { steps }) => Some(steps),
            Some(Method::Auto { steps }) => Some(steps),
            Some(Method::LightVolume) => (self.lit > 0).then_some(self.lit),
        }
    }

    /// "1", "1/2" or "1/4".
    pub fn scale_label(&self) -> &'static str {
        match self.scale {
            Scale::Full => "1",
            Scale::Half => "1/2",
            Scale::Quarter => "1/4",
        }
    }

    /// The file stem, without the scene: `none`, `brute150`, `hybrid50_half`, `hybrid8_vsm`, ...
    pub fn stem(&self) -> String {
        let base = match self.method {
            None => return "none".into(),
            Some(Method::BruteForce { steps }) => format!("brute{steps}"),
            Some(Method::Hybrid { steps }) => format!("hybrid{steps}"),
            Some(Method::LightVolume) if self.lit > 0 => format!("lightvolume{}", self.lit),
            Some(Method::LightVolume) => "lightvolume".into(),
            Some(Method::Auto { steps }) => format!("auto{steps}"),
        };
        let base = match (self.vsm, self.planes, self.method) {
            (true, _, _) => format!("{base}_vsm"),
            (false, _, _) if self.aprons => format!("{base}_aprons"),
            (false, true, Some(Method::BruteForce { .. })) => format!("{base}_planes"),
            _ => base,
        };
        match self.scale {
            Scale::Full => base,
            Scale::Half => format!("{base}_half"),
            Scale::Quarter => format!("{base}_quarter"),
        }
    }

    /// The variant of a [`Variant::stem`].
    pub fn from_stem(stem: &str) -> Option<Variant> {
        if stem == "none" {
            return Some(NO_FOG);
        }
        let (rest, scale) = if let Some(r) = stem.strip_suffix("_half") {
            (r, Scale::Half)
        } else if let Some(r) = stem.strip_suffix("_quarter") {
            (r, Scale::Quarter)
        } else {
            (stem, Scale::Full)
        };
        let (rest, vsm) = rest
            .strip_suffix("_vsm")
            .map_or((rest, false), |r| (r, true));
        let (rest, aprons) = rest
            .strip_suffix("_aprons")
            .map_or((rest, false), |r| (r, true));
        let (rest, planes) = rest
            .strip_suffix("_planes")
            .map_or((rest, false), |r| (r, true));
        let base = if rest == "lightvolume" {
            Variant::light_volume()
        } else if let Some(n) = rest.strip_prefix("lightvolume") {
            Variant::light_volume_lit(n.parse().ok()?)
        } else if let Some(n) = rest.strip_prefix("brute") {
            Variant {
                planes,
                ..Variant::brute(n.parse().ok()?)
            }
        } else {
            let n = rest.strip_prefix("hybrid")?.parse().ok()?;
            Variant {
                vsm,
                aprons,
                ..Variant::hybrid(n, Scale::Full)
            }
        };
        let v = Variant { scale, ..base };
        (v.stem() == stem).then_some(v)
    }
}

/// Per-stage GPU milliseconds of one frame (or the medians over frames).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    /// The shadow map (every cube face, or a spotlight's one face).
    pub shadow_map: f64,
    /// The variance-shadow-map moments (0 with PCF).
    pub moments: f64,
    /// The shadow volumes' nearest and farthest crossings.
    pub volumes: f64,
    /// The F′ table.
    pub f_prime: f64,
    /// The scattering (the march).
    pub scattering: f64,
    /// The composite (and the upsampling filter).
    pub composite: f64,
    /// Scopes under any other name (stages added to the pass after this benchmark was written).
    pub other: f64,
    /// The sum of the stages (per frame; for medians, the median of the per-frame sums).
    pub total: f64,
    /// Wall-clock time from `queue.submit` until the device is idle again.
    pub wall: f64,
}

impl StageTimes {
    /// Sums one frame's timer scopes into stages (the wall time is set by the caller).
    pub fn from_scopes(scopes: &[ScopeTiming]) -> StageTimes {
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
    pub fn median_of(frames: &[StageTimes]) -> StageTimes {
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
}

/// Which of the bench's passes serves `scale` (one per scale with PCF, then the VSM pass).
pub fn scale_index(scale: Scale) -> usize {
    match scale {
        Scale::Full => 0,
        Scale::Half => 1,
        Scale::Quarter => 2,
    }
}

/// What one variant measured on one scene.
#[derive(Clone, Debug)]
pub struct Measured {
    /// What was measured.
    pub variant: Variant,
    /// The error of its first frame against the reference.
    pub error: ErrorStats,
    /// Medians over the frames in which every stage ran (light nudged each frame).
    pub rebuild: StageTimes,
    /// Medians over the frames with an unchanged light (shadow map and F′ reused).
    pub steady: StageTimes,
    /// Median CPU time of `prepare` in the rebuild frames.
    pub prepare_ms: f64,
    /// The shadow-volume triangles of the error frame's plan (the first frame; `None` without
    /// the pass).
    pub volume_triangles: Option<usize>,
    /// Whether every rebuild frame ran the shadow map and F′, and every steady frame reused them.
    pub reuse_as_expected: bool,
    /// Median over the timed frames of (sum of the stage timestamps) / (wall-clock time).
    pub coverage: f64,
    /// (max − min) / median of the pass time over the every-stage-runs frames: how noisy the
    /// median is.
    pub spread: f64,
    /// The fastest every-stage-runs frame (the least disturbed by other work on the machine).
    pub fastest: f64,
    /// The pass time of each timed frame in round order: (every stage runs, steady). Frame k
    /// of every variant of a scene ran in the same round, so ratios of the k-th frames of two
    /// variants pair frames that ran moments apart.
    pub per_round: (Vec<f64>, Vec<f64>),
    /// Timed frames whose stage timestamps add up to less than half their wall-clock time.
    pub short_frames: usize,
    /// Timed frames (every stage runs, and steady).
    pub timed_frames: usize,
    /// Which time [`Measured::pass_ms`] reports.
    pub basis: Basis,
}

impl Measured {
    /// The pass's time per frame on the run's [`Basis`]: every stage running, or steady.
    pub fn pass_ms(&self, steady: bool) -> f64 {
        self.basis
            .of(if steady { &self.steady } else { &self.rebuild })
    }
}

/// What "pass time" means in this run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Basis {
    /// The sum of the stages' GPU timestamps (a real GPU).
    Timestamps,
    /// The wall-clock time from submit until the device is idle: on a CPU adapter the device
    /// *is* the CPU, so this is exact, while its timestamps can miss work (see the report).
    Wall,
}

impl Basis {
    /// The time of `t` on this basis.
    pub fn of(self, t: &StageTimes) -> f64 {
        match self {
            Basis::Timestamps => t.total,
            Basis::Wall => t.wall,
        }
    }
}

/// The variants of the point-light scenes' main table.
pub const MAIN: [Variant; 5] = [
    NO_FOG,
    Variant::brute(150),
    Variant::hybrid(50, Scale::Full),
    Variant::hybrid(50, Scale::Half),
    Variant::hybrid(50, Scale::Quarter),
];
/// The scene without the pass.
pub const NO_FOG: Variant = Variant {
    method: None,
    scale: Scale::Full,
    vsm: false,
    planes: false,
    aprons: false,
    lit: 0,
};
/// The seed's brute force: what every speed-up is relative to.
pub const BASELINE: Variant = Variant::brute(150);
/// The seed's textured-light hybrid (150 steps; the point-light hybrid used 50).
pub const TEXTURED_HYBRID: Variant = Variant::hybrid(150, Scale::Full);
/// The light-bleeding reduction of the variance-shadow-map variants.
pub const VSM_BLEED: f32 = 0.2;
/// The full angle of the "spotlights" scene's frustum, degrees.
pub const SPOT_FOV: f32 = 35.0;

/// Which comparison a scene serves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A point light: brute force 150, hybrid 50 at three scales, the equal-error sweep.
    Point,
    /// The textured spotlight: brute force 150 against the textured hybrid 150, the sweep.
    Spot,
    /// One field of view of the crossover sweep: brute force 150 and the textured hybrid 150.
    Crossover,
}

/// What to measure on one scene.
#[derive(Clone, Debug)]
pub struct Setup {
    /// Which comparison the scene serves.
    pub kind: Kind,
    /// The rows of the main table, measured first, in this order.
    pub main: Vec<Variant>,
    /// The seed's hybrid configuration for this light: 50 steps for a point light, 150 for a
    /// textured spotlight.
    pub seed_hybrid: Variant,
    /// Step counts of the equal-error sweep at scale 1: (brute force, hybrid); empty: none.
    pub sweep: (Vec<u32>, Vec<u32>),
    /// Step counts of brute force with the sampling planes (textured spotlights); empty: none.
    pub planes_sweep: Vec<u32>,
    /// Hybrid step counts measured both with PCF and with variance shadow maps; empty: none.
    pub vsm_steps: Vec<u32>,
    /// Timed frames per mode.
    pub frames: usize,
}

impl Setup {
    /// A point-light scene (the original benchmark), with VSM pairs at `vsm_steps`, and the
    /// light volume.
    pub fn point(quick: bool, frames: usize, vsm_steps: Vec<u32>) -> Setup {
        Setup {
            kind: Kind::Point,
            // The light volume (exact, no steps) after the seed's rows.
            main: MAIN
                .iter()
                .copied()
                .chain([Variant::light_volume()])
                .chain(if quick {
                    vec![Variant::hybrid_aprons(50)]
                } else {
                    vec![Variant::hybrid_aprons(50), Variant::hybrid_aprons(100)]
                })
                .collect(),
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
    pub fn spot(quick: bool, frames: usize) -> Setup {
        Setup {
            kind: Kind::Spot,
            main: vec![
                NO_FOG,
                BASELINE,
                Variant::brute_planes(150),
                TEXTURED_HYBRID,
                Variant::hybrid_aprons(150),
            ]
            .into_iter()
            .chain(if quick {
                vec![Variant::light_volume_lit(32)]
            } else {
                vec![
                    Variant::light_volume_lit(32),
                    Variant::light_volume_lit(64),
                    Variant::light_volume_lit(150),
                ]
            })
            .collect(),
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
    pub fn crossover(frames: usize) -> Setup {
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
    pub fn variants(&self) -> Vec<Variant> {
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

/// How much of the view a spotlight reaches.
#[derive(Clone, Copy, Debug)]
pub struct Coverage {
    /// The fraction of pixels whose reference in-scattering is non-zero (any channel).
    pub lit: f64,
    /// The fraction whose ray, up to its first surface or the far plane, meets the frustum at
    /// all (exactly, `reference::frustum_interval`).
    pub inside: f64,
    /// Over those rays, the mean number of steps the seed's sampling planes take with N = 150
    /// (the march's formula, `march_planes` in `shaders/volumetric/march.wgsl`, evaluated on the
    /// CPU in f64: steps of Δ/N with Δ = 6·d·sin φ, d the light's distance to the frustum entry,
    /// at least (exit − entry)/(8N), at most 8N).
    pub plane_steps: f64,
}

/// What the report needs of a scene (the bench keeps its `SceneDesc`).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneSummary {
    /// The scene's name (the prefix of its files).
    pub name: String,
    /// The light's position (a spotlight's apex).
    pub light_position: Vec3,
    /// The light's intensity.
    pub intensity: Vec3,
    /// The medium's β.
    pub beta: f32,
    /// A textured spotlight's frustum and texture; `None` for a point light.
    pub spot: Option<SpotSummary>,
}

/// What the report says of a textured spotlight.
#[derive(Clone, Debug, PartialEq)]
pub struct SpotSummary {
    /// The frustum's full angle, degrees.
    pub fov_deg: f32,
    /// The texture's width in texels (0: untextured).
    pub texture_side: u32,
    /// The texture's file, next to the scene files.
    pub texture_file: String,
}

impl SceneSummary {
    /// The summary of `scene`.
    pub fn of(scene: &crate::scenes::SceneDesc) -> SceneSummary {
        SceneSummary {
            name: scene.name.clone(),
            light_position: scene.light.position,
            intensity: scene.light.intensity,
            beta: scene.medium.beta,
            spot: scene.spot.as_ref().map(|s| SpotSummary {
                fov_deg: s.fov_deg,
                texture_side: s.texture.as_ref().map_or(0, |t| t.width()),
                texture_file: s.texture_file.clone(),
            }),
        }
    }
}

/// Everything measured on one scene.
#[derive(Clone, Debug)]
pub struct SceneReport {
    /// The scene.
    pub scene: SceneSummary,
    /// What was measured on it.
    pub setup: Setup,
    /// Its triangles.
    pub triangles: usize,
    /// The caller's own scene render (depth + Lambert), GPU milliseconds.
    pub scene_render_ms: f64,
    /// Seconds to get the reference (to read it, when cached).
    pub reference_seconds: f64,
    /// Whether the reference came from the cache.
    pub reference_cached: bool,
    /// Spotlights: how much of the view the frustum reaches.
    pub coverage: Option<Coverage>,
    /// One measurement per variant of the setup, in [`Setup::variants`] order.
    pub results: Vec<Measured>,
}

impl SceneReport {
    /// The measurement of `v` (every variant asked for is there).
    pub fn get(&self, v: Variant) -> &Measured {
        self.results
            .iter()
            .find(|m| m.variant == v)
            .expect("every variant asked for was measured")
    }
}

/// What the report says of the run as a whole.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The adapter, the date, the revision and the command.
    pub provenance: Provenance,
    /// Image size.
    pub size: (u32, u32),
    /// Timed frames per mode.
    pub frames: usize,
    /// Timed frames per mode in the crossover sweep.
    pub crossover_frames: usize,
    /// What "pass time" means in this run.
    pub basis: Basis,
    /// The colour target's format (its `Debug` name).
    pub color_format: String,
    /// The pass's shadow-map side.
    pub shadow_map_size: u32,
    /// The pass's F′ table size.
    pub f_prime_size: (u32, u32),
    /// The pass's shadow bias (as `Display` writes it).
    pub shadow_bias: String,
    /// The pass's shadow filter (its `Debug` text).
    pub shadow_filter: String,
    /// The upsampling filter (its `Debug` text).
    pub upsample: String,
    /// Seconds the whole run took.
    pub elapsed_s: f64,
}

/// A run's measurements: what the tables hold.
#[derive(Clone, Debug)]
pub struct Measurements {
    /// The run.
    pub run: RunInfo,
    /// Every scene, in the order measured.
    pub scenes: Vec<SceneReport>,
}

/// Milliseconds as [`format_ms`] writes them, "—" for none (NaN) and "0" for nothing.
pub fn ms(v: f64) -> String {
    if v.is_nan() {
        "—".into()
    } else if v == 0.0 {
        "0".into()
    } else {
        format_ms(v)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_variant_reads_back_from_its_stem() {
        let mut all = vec![NO_FOG, BASELINE, TEXTURED_HYBRID];
        for n in [4, 16, 150] {
            all.extend([
                Variant::brute(n),
                Variant::brute_planes(n),
                Variant::hybrid(n, Scale::Full),
                Variant::hybrid(n, Scale::Half),
                Variant::hybrid(n, Scale::Quarter),
                Variant::hybrid_vsm(n),
            ]);
        }
        for v in all {
            assert_eq!(Variant::from_stem(&v.stem()), Some(v), "{}", v.stem());
        }
        assert_eq!(Variant::from_stem("brute150_vsm"), None);
        assert_eq!(Variant::from_stem("fog"), None);
    }
}
