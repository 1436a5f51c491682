//! `wgpu-profiler` scopes around each stage a pass records (the `wgpu-profiler` feature): the
//! engine's own [`GpuProfiler`] gets one query per stage, opened and closed on the engine's
//! encoder, at the top level of the profiler's tree (wgpu-profiler nests queries only through
//! its own `Scope`s, which the pass is not handed). Timed where the device has
//! `TIMESTAMP_QUERY_INSIDE_ENCODERS` (wgpu-profiler's rule); on other devices the scopes still
//! appear, untimed.

use super::timing::StageScopes;
use wgpu_profiler::{GpuProfiler, GpuProfilerQuery};

/// The open stage queries of one `record_profiled` call.
pub(crate) struct ProfilerScopes<'p> {
    profiler: &'p GpuProfiler,
    open: Vec<GpuProfilerQuery>,
}

impl<'p> ProfilerScopes<'p> {
    /// Scopes into `profiler`.
    pub fn new(profiler: &'p GpuProfiler) -> Self {
        ProfilerScopes {
            profiler,
            open: Vec::new(),
        }
    }

    /// Ends every query still open (a stage that returned an error left its scope open).
    pub fn close(mut self, encoder: &mut wgpu::CommandEncoder) {
        while !self.open.is_empty() {
            self.end(encoder);
        }
    }
}

impl StageScopes for ProfilerScopes<'_> {
    fn begin(&mut self, encoder: &mut wgpu::CommandEncoder, stage: &'static str) {
        let query = self.profiler.begin_query(stage, encoder);
        self.open.push(query);
    }

    fn end(&mut self, encoder: &mut wgpu::CommandEncoder) {
        if let Some(query) = self.open.pop() {
            self.profiler.end_query(encoder, query);
        }
    }
}
