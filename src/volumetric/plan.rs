//! What a frame will record, and why: the plan `VolumetricShadowPass::prepare` returns.

pub use crate::plan::Decision;
use std::fmt;

/// A stage of the volumetric pass, in recording order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// The light's shadow map (a cube for point lights, one face for spotlights), rendered
    /// from the occluders.
    ShadowMap,
    /// The variance-shadow-map moments, from the shadow map.
    Moments,
    /// Shadow-volume polygons (CPU) rasterised into nearest and farthest crossing depths.
    ShadowVolumes,
    /// The per-frame F′(γ, x) table.
    FPrimeTable,
    /// Scattering at the reduced resolution: analytic, hybrid march or brute-force march.
    Scattering,
    /// The depth-aware upsampling filter (part of the composite draw).
    Upsample,
    /// The full-resolution draw that adds in-scattering and applies e^(−β·t) to the colour.
    Composite,
}

impl Stage {
    /// Every stage, in recording order.
    pub const ALL: [Stage; 7] = [
        Stage::ShadowMap,
        Stage::Moments,
        Stage::ShadowVolumes,
        Stage::FPrimeTable,
        Stage::Scattering,
        Stage::Upsample,
        Stage::Composite,
    ];
}

/// How the scattering stage integrates each ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScatteringKind {
    /// No in-scattering is computed.
    None,
    /// Every ray is lit end to end: F′(t_end) − F′(0).
    Analytic,
    /// Analytic outside the shadow-volume crossings, marched with `steps` steps between them.
    Hybrid {
        /// Steps between the nearest and farthest crossing.
        steps: u32,
    },
    /// The whole ray marched with `steps` steps (the baseline).
    BruteForce {
        /// Steps over the whole ray.
        steps: u32,
    },
}

/// One stage's decision and the reason for it.
#[derive(Clone, Debug, PartialEq)]
pub struct StagePlan {
    /// The stage.
    pub stage: Stage,
    /// Run, reuse or skip.
    pub decision: Decision,
    /// Why, in words a user can act on.
    pub reason: String,
}

/// What `prepare` decided for a frame: which stages run and why the others do not.
///
/// Plain data: print it (`Display`), or assert it in tests.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumetricPlan {
    /// One entry per [`Stage`], in recording order.
    pub stages: Vec<StagePlan>,
    /// How each ray is integrated.
    pub scattering: ScatteringKind,
    /// The resolution scattering is computed at.
    pub scattering_size: (u32, u32),
    /// Whether the march starts at the eye because the eye, or the near plane, may be inside a
    /// shadow volume (hybrid only).
    pub march_from_eye: bool,
    /// Shadow-volume triangles rasterised (hybrid only).
    pub volume_triangles: usize,
}

impl VolumetricPlan {
    /// The decision for `stage`.
    pub fn decision(&self, stage: Stage) -> Decision {
        self.stages
            .iter()
            .find(|s| s.stage == stage)
            .map_or(Decision::Skip, |s| s.decision)
    }

    /// Whether `stage` records GPU work this frame.
    pub fn runs(&self, stage: Stage) -> bool {
        self.decision(stage) == Decision::Run
    }

    /// Whether the frame records nothing at all.
    pub fn records_nothing(&self) -> bool {
        self.stages.iter().all(|s| s.decision != Decision::Run)
    }

    pub(crate) fn set(&mut self, stage: Stage, decision: Decision, reason: impl Into<String>) {
        if let Some(s) = self.stages.iter_mut().find(|s| s.stage == stage) {
            s.decision = decision;
            s.reason = reason.into();
        }
    }

    pub(crate) fn all_skipped(reason: &str, scattering_size: (u32, u32)) -> VolumetricPlan {
        VolumetricPlan {
            stages: Stage::ALL
                .iter()
                .map(|&stage| StagePlan {
                    stage,
                    decision: Decision::Skip,
                    reason: reason.to_string(),
                })
                .collect(),
            scattering: ScatteringKind::None,
            scattering_size,
            march_from_eye: false,
            volume_triangles: 0,
        }
    }
}

impl fmt::Display for VolumetricPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "volumetric plan: {:?} at {}×{}{}",
            self.scattering,
            self.scattering_size.0,
            self.scattering_size.1,
            if self.march_from_eye {
                ", march from the eye"
            } else {
                ""
            }
        )?;
        for s in &self.stages {
            writeln!(
                f,
                "  {:<14} {:<6} {}",
                format!("{:?}", s.stage),
                format!("{:?}", s.decision),
                s.reason
            )?;
        }
        Ok(())
    }
}
