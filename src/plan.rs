//! The vocabulary both passes' plans share: whether a stage runs this frame.
//!
//! Each pass has its own stage list and plan type (`volumetric::VolumetricPlan`,
//! `env::EnvShadowPlan`); both say per stage one [`Decision`] and a reason in words.

/// Whether a stage records work this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Decision {
    /// The stage records GPU work.
    Run,
    /// The stage's output from an earlier frame is still valid and is used as it is.
    Reuse,
    /// The stage is not needed by this frame.
    Skip,
}
