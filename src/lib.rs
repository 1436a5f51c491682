//! crepuscular (work in progress skeleton)
pub mod airlight;
pub mod error;
pub mod gpu;
mod quad;
pub mod reference;
pub mod sampling;
pub mod scene;
pub mod volumetric;

pub use error::Error;
