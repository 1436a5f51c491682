//! Ground truths: slow, simple, exact computations that the tests and the error reports measure
//! the passes against. The passes never call them.
//!
//! - [`airlight_physical`]: the single-scattering integral of a point light by direct adaptive
//!   quadrature along the ray, with none of the algebra of [`crate::airlight`].

mod airlight;

pub use airlight::airlight_physical;
