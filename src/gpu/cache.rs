//! What both passes' stages share for building GPU objects: the typed pipeline cache and the
//! bind-group-layout helper.

use std::collections::HashMap;
use std::hash::Hash;
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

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

/// What [`SharedPipelines`] and [`SharedPipeline`] lock: a poisoned lock (a panic elsewhere
/// while it was held) still holds valid pipelines, so it is used as it is.
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A [`PipelineCache`] that its clones share: the volumetric pass's light slots each hold a
/// clone, so a pipeline one light builds serves every light (their layouts are clones too).
/// `get` hands out a clone of the pipeline (a reference-counted handle).
pub(crate) struct SharedPipelines<K, P> {
    pipelines: Arc<Mutex<HashMap<K, P>>>,
}

impl<K, P> Clone for SharedPipelines<K, P> {
    fn clone(&self) -> Self {
        SharedPipelines {
            pipelines: Arc::clone(&self.pipelines),
        }
    }
}

impl<K: Copy + Eq + Hash, P: Clone> SharedPipelines<K, P> {
    /// An empty cache.
    pub fn new() -> Self {
        SharedPipelines {
            pipelines: Arc::new(Mutex::new(HashMap::new())),
        }
    }

    /// Builds the pipeline of `key` with `build` unless it exists.
    pub fn ensure(
        &self,
        key: K,
        build: impl FnOnce(K) -> Result<P, crate::Error>,
    ) -> Result<(), crate::Error> {
        if lock(&self.pipelines).contains_key(&key) {
            return Ok(());
        }
        // Built outside the lock (pipeline creation is slow); a racing build of the same key
        // keeps the first.
        let pipeline = build(key)?;
        lock(&self.pipelines).entry(key).or_insert(pipeline);
        Ok(())
    }

    /// The pipeline of `key`, if it was built.
    pub fn get(&self, key: &K) -> Option<P> {
        lock(&self.pipelines).get(key).cloned()
    }

    /// The keys built so far.
    pub fn keys(&self) -> Vec<K> {
        lock(&self.pipelines).keys().copied().collect()
    }
}

/// One pipeline (or one set of pipelines), built on first use and shared by the clones.
pub(crate) struct SharedPipeline<P> {
    pipeline: Arc<Mutex<Option<P>>>,
}

impl<P> Clone for SharedPipeline<P> {
    fn clone(&self) -> Self {
        SharedPipeline {
            pipeline: Arc::clone(&self.pipeline),
        }
    }
}

impl<P: Clone> SharedPipeline<P> {
    /// Not built yet.
    pub fn new() -> Self {
        SharedPipeline {
            pipeline: Arc::new(Mutex::new(None)),
        }
    }

    /// Builds the pipeline with `build` unless it exists.
    pub fn ensure(
        &self,
        build: impl FnOnce() -> Result<P, crate::Error>,
    ) -> Result<(), crate::Error> {
        if lock(&self.pipeline).is_some() {
            return Ok(());
        }
        let pipeline = build()?;
        lock(&self.pipeline).get_or_insert(pipeline);
        Ok(())
    }

    /// The pipeline, if it was built.
    pub fn get(&self) -> Option<P> {
        lock(&self.pipeline).clone()
    }

    /// Whether it was built.
    pub fn is_built(&self) -> bool {
        lock(&self.pipeline).is_some()
    }
}
