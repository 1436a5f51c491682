//! The plan types `EnvShadowPass::prepare` returns: per stage, per caster and per receiving
//! object, run, reuse or skip, and why (plain data to print or assert).

use crate::plan::Decision;
use std::fmt;

/// A stage of the environment-light pass, in recording order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum EnvStage {
    /// N directions drawn from the map (CPU, at `set_environment`).
    Directions,
    /// The SH table of lighting × clamped cosine over world normals (CPU, uploaded).
    LightingTable,
    /// N orthographic shadow maps of the casters.
    ShadowMaps,
    /// Per-vertex SH visibility of the receivers (compute).
    Visibility,
    /// Drawing Lambert receivers (SH diffuse).
    Diffuse,
    /// Drawing Phong and GGX receivers (SH diffuse plus filtered importance sampling).
    Glossy,
    /// Drawing every receiver with all N shadow maps per pixel ([`super::EnvMethod::BruteForce`]).
    BruteForce,
}

impl EnvStage {
    /// Every stage, in recording order.
    pub const ALL: [EnvStage; 7] = [
        EnvStage::Directions,
        EnvStage::LightingTable,
        EnvStage::ShadowMaps,
        EnvStage::Visibility,
        EnvStage::Diffuse,
        EnvStage::Glossy,
        EnvStage::BruteForce,
    ];
}

/// One stage's decision and the reason for it.
#[derive(Clone, Debug, PartialEq)]
pub struct StagePlan {
    /// The stage.
    pub stage: EnvStage,
    /// Run, reuse or skip.
    pub decision: Decision,
    /// Why, in words a user can act on.
    pub reason: String,
}

/// The visibility decision for one receiving instance.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectPlan {
    /// Index into the frame's instances.
    pub instance: usize,
    /// Run: its SH visibility is computed this frame; Reuse: last frame's is valid; Skip: no
    /// caster can reach it (or the method needs none): V ≡ 1.
    pub visibility: Decision,
    /// Why.
    pub reason: String,
}

/// The shadow-map decision for one casting instance.
#[derive(Clone, Debug, PartialEq)]
pub struct CasterPlan {
    /// Index into the frame's instances.
    pub instance: usize,
    /// Run: drawn into the maps this frame (baked into the static maps, or drawn as a moving
    /// caster over them); Reuse: its depth is kept from an earlier frame.
    pub depth: Decision,
    /// Why.
    pub reason: String,
}

/// What `prepare` decided for a frame. Plain data: print it, or assert it in tests.
#[derive(Clone, Debug, PartialEq)]
pub struct EnvShadowPlan {
    /// One entry per [`EnvStage`], in recording order.
    pub stages: Vec<StagePlan>,
    /// One entry per receiving instance.
    pub objects: Vec<ObjectPlan>,
    /// One entry per casting instance (empty when the shadow maps are skipped).
    pub casters: Vec<CasterPlan>,
    /// The static depth maps (the casters that did not move, kept apart so that a moving
    /// caster costs only its own draws and a copy): Run when they are re-rendered this frame,
    /// Reuse when they are kept, Skip when not in use (every caster is static and drawn
    /// straight into the maps, or the maps are skipped or reused as a whole).
    pub static_maps: Decision,
    /// The number of shadow maps (directions) in use: 0 for a black map.
    pub directions: u32,
    /// SH bands of the visibility.
    pub bands: u32,
}

impl EnvShadowPlan {
    /// The decision for `stage`.
    pub fn decision(&self, stage: EnvStage) -> Decision {
        self.stages
            .iter()
            .find(|s| s.stage == stage)
            .map_or(Decision::Skip, |s| s.decision)
    }

    /// Whether `stage` records GPU work this frame.
    pub fn runs(&self, stage: EnvStage) -> bool {
        self.decision(stage) == Decision::Run
    }

    /// The shadow-map decision of instance `instance` (Skip if it does not cast or the maps are
    /// skipped).
    pub fn caster(&self, instance: usize) -> Decision {
        self.casters
            .iter()
            .find(|c| c.instance == instance)
            .map_or(Decision::Skip, |c| c.depth)
    }

    /// The visibility decision of instance `instance` (Skip if it is not a receiver).
    pub fn object(&self, instance: usize) -> Decision {
        self.objects
            .iter()
            .find(|o| o.instance == instance)
            .map_or(Decision::Skip, |o| o.visibility)
    }

    pub(crate) fn new(directions: u32, bands: u32) -> EnvShadowPlan {
        EnvShadowPlan {
            stages: EnvStage::ALL
                .iter()
                .map(|&stage| StagePlan {
                    stage,
                    decision: Decision::Skip,
                    reason: String::new(),
                })
                .collect(),
            objects: Vec::new(),
            casters: Vec::new(),
            static_maps: Decision::Skip,
            directions,
            bands,
        }
    }

    pub(crate) fn set(&mut self, stage: EnvStage, decision: Decision, reason: impl Into<String>) {
        if let Some(s) = self.stages.iter_mut().find(|s| s.stage == stage) {
            s.decision = decision;
            s.reason = reason.into();
        }
    }
}

impl fmt::Display for EnvShadowPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "environment plan: {} directions, {} SH bands",
            self.directions, self.bands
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
        for c in &self.casters {
            writeln!(
                f,
                "    caster {:<5} {:<6} {}",
                c.instance,
                format!("{:?}", c.depth),
                c.reason
            )?;
        }
        for o in &self.objects {
            writeln!(
                f,
                "    object {:<5} {:<6} {}",
                o.instance,
                format!("{:?}", o.visibility),
                o.reason
            )?;
        }
        Ok(())
    }
}
