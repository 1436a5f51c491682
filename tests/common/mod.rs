//! Shared set-up for GPU integration tests: `mod common;` then
//!
//! ```ignore
//! let Some(ctx) = common::gpu() else { return };
//! ```
//!
//! `gpu()` returns `None` (after a loud `SKIPPED: no GPU adapter` line on stderr) when there is
//! no adapter, and panics instead when `CI` or `CREPUSCULAR_REQUIRE_GPU=1` is set; see
//! `GpuContext::for_tests`. The chosen adapter's line (`crepuscular: adapter "…" on Vulkan, …`)
//! is printed by `GpuContext::new`, straight to stderr, so it shows in `cargo test` output.

#![allow(dead_code)] // Each test binary uses a different subset.

use crepuscular::gpu::GpuContext;

/// A GPU context for this test, or `None` to skip it (see the module docs).
pub fn gpu() -> Option<GpuContext> {
    GpuContext::for_tests()
}
