//! The environment bench's measurements: what `examples/env_bench.rs` measures of
//! `EnvShadowPass` (SH visibility against brute force over the number of directions N, and the
//! SH band count, each row timed per stage and against the ground truth), written as CSV tables
//! ([`tables`]) and turned into the Markdown report ([`report`], from
//! `dev/templates/env_bench.md`). The report reads only the tables, so it can be made again
//! from a run's files without measuring (`env_bench --report-only`).

pub mod report;
pub mod tables;

use crate::env::EnvErrors;
use crate::provenance::Provenance;
use crepuscular::env::EnvMethod;

/// The numbers of directions N of the rows (SH with 4 bands, and brute force).
pub const DIRECTIONS: [u32; 6] = [8, 16, 32, 64, 128, 256];
/// The SH band counts of the rows (N = 64).
pub const BANDS: [u32; 5] = [2, 3, 4, 5, 6];

/// One measured configuration (a row of the report's tables).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    /// SH visibility or brute force.
    pub method: EnvMethod,
    /// N.
    pub directions: u32,
    /// The SH bands (the configuration's, unused by brute force).
    pub bands: u32,
    /// False: every timed frame runs every stage (`EnvShadowPass::invalidate` before each);
    /// true: one box moves before each timed frame and everything else is still, so the pass
    /// keeps the static casters' maps and the visibility the box cannot reach.
    pub moving: bool,
    /// The file stem of its images.
    pub stem: String,
    /// The N shadow maps' timestamps, ms (median over the timed frames).
    pub shadow_ms: f64,
    /// The visibility stage's timestamp, ms.
    pub visibility_ms: f64,
    /// The shading stage's timestamp, ms.
    pub shade_ms: f64,
    /// Wall clock from submit until the device is idle, ms.
    pub wall_ms: f64,
    /// `prepare`'s CPU time, ms.
    pub prepare_ms: f64,
    /// `set_environment`'s CPU time, ms.
    pub set_environment_ms: f64,
    /// The untimed frame's errors against the reference.
    pub errors: EnvErrors,
}

impl Measured {
    /// The sum of the stages' timestamps, ms.
    pub fn timestamps_ms(&self) -> f64 {
        self.shadow_ms + self.visibility_ms + self.shade_ms
    }
}

/// What the report says of a scene, and its rows.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneReport {
    /// The scene's name ("boxes", "robot").
    pub name: String,
    /// Its objects.
    pub objects: usize,
    /// Its triangles.
    pub triangles: usize,
    /// The environment map's size.
    pub map_size: (u32, u32),
    /// Seconds to get the reference (to read it, when cached).
    pub reference_s: f64,
    /// Whether the reference came from the cache.
    pub reference_cached: bool,
    /// The measured rows, in the order measured.
    pub rows: Vec<Measured>,
}

impl SceneReport {
    /// The every-stage row of `method` with `directions` (and, for SH, `bands`).
    pub fn get(&self, method: EnvMethod, directions: u32, bands: u32) -> Option<&Measured> {
        self.find(method, directions, bands, false)
    }

    /// The one-box-moving row of `method` with `directions` and `bands`.
    pub fn get_moving(&self, method: EnvMethod, directions: u32, bands: u32) -> Option<&Measured> {
        self.find(method, directions, bands, true)
    }

    fn find(
        &self,
        method: EnvMethod,
        directions: u32,
        bands: u32,
        moving: bool,
    ) -> Option<&Measured> {
        self.rows.iter().find(|r| {
            r.method == method
                && r.moving == moving
                && r.directions == directions
                && (method == EnvMethod::BruteForce || r.bands == bands)
        })
    }
}

/// What the report says of the run as a whole.
#[derive(Clone, Debug, PartialEq)]
pub struct RunInfo {
    /// The adapter, the date, the revision and the command.
    pub provenance: Provenance,
    /// Image size.
    pub size: (u32, u32),
    /// Reference samples per pixel.
    pub samples: u32,
    /// Timed frames per row.
    pub frames: usize,
    /// Seconds the whole run took.
    pub total_s: f64,
}

/// A run's measurements: what the tables hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Measurements {
    /// The run.
    pub run: RunInfo,
    /// Every scene, in the order measured.
    pub scenes: Vec<SceneReport>,
}
