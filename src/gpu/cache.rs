//! What both passes' stages share for building GPU objects: the typed pipeline cache and the
//! bind-group-layout helper.

use std::collections::HashMap;
use std::hash::Hash;

/// Pipelines built on first use, keyed by what specialises them (entry point, light kind,
/// filter, bands, formats …), as glyphon's `cache.rs` does: a frame that needs a pipeline builds
/// it once, and later frames find it by its key.
pub(crate) struct PipelineCache<K, P> {
    pipelines: HashMap<K, P>,
}

impl<K: Copy + Eq + Hash, P> PipelineCache<K, P> {
    /// An empty cache.
    pub fn new() -> Self {
        PipelineCache {
            pipelines: HashMap::new(),
        }
    }

    /// Builds the pipeline of `key` with `build` unless it exists.
    pub fn ensure(
        &mut self,
        key: K,
        build: impl FnOnce(K) -> Result<P, crate::Error>,
    ) -> Result<(), crate::Error> {
        if let std::collections::hash_map::Entry::Vacant(slot) = self.pipelines.entry(key) {
            slot.insert(build(key)?);
        }
        Ok(())
    }

    /// The pipeline of `key`, if it was built.
    pub fn get(&self, key: &K) -> Option<&P> {
        self.pipelines.get(key)
    }

    /// The keys built so far.
    pub fn keys(&self) -> impl Iterator<Item = &K> {
        self.pipelines.keys()
    }
}

/// A bind-group layout with `entries`.
pub(crate) fn layout(
    device: &wgpu::Device,
    label: &str,
    entries: &[wgpu::BindGroupLayoutEntry],
) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries,
    })
}
