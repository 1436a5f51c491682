//! Latitude–longitude HDR environment maps for image-based lighting: the path
//! `crepuscular::envmap::EnvironmentMap`, kept for callers that used it. The type lives in
//! [`crate::scene`] (`scene/environment.rs`) beside the other scene inputs.

pub use crate::scene::EnvironmentMap;
