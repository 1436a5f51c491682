//! crepuscular (work in progress skeleton)
pub mod airlight;
pub mod error;
pub mod gpu;
pub mod sampling;

pub use error::Error;
