//! GPU plumbing shared by the passes, the tests, the examples and the benchmarks.
//!
//! - [`context`]: [`GpuContext`], a headless adapter/device/queue chosen from `WGPU_BACKEND` and
//!   `WGPU_ADAPTER_NAME`, with read-back helpers; [`GpuContext::for_tests`] skips or fails
//!   loudly when there is no adapter.
//! - [`shaders`]: the crate's WGSL files, embedded in one table ([`SHADERS`]), with a
//!   `//!include "common/x.wgsl"` mechanism and naga validation.
//! - [`timing`]: [`GpuTimer`], timestamp queries around named passes, for benchmarks.
//! - [`tables`]: the CPU tables (Sun's F, spotlight textures) as GPU textures.
//! - `profiler.rs` (feature `wgpu-profiler`): one wgpu-profiler scope per recorded stage.
//! - `slots.rs`: mesh ids with generations (removed ids go stale, slots are reused);
//!   `targets.rs`: the target checks and [`depth_compare`].
//!
//! The pure-math modules never use this one.

pub(crate) mod cache;
pub mod context;
#[cfg(feature = "wgpu-profiler")]
pub(crate) mod profiler;
pub mod shaders;
pub(crate) mod slots;
pub mod tables;
pub(crate) mod targets;
pub mod timing;

pub use crate::f16::{f16_to_f32, f32_to_f16};
pub use context::GpuContext;
pub use shaders::{
    SHADERS, create_shader_module, expand_includes, raw_shader_source, shader_source, validate_wgsl,
};
pub use tables::{create_f_table_texture, create_light_texture};
pub use targets::depth_compare;
pub use timing::{GpuTimer, ScopeTiming};

/// A bind group whose entries are `resources` at bindings 0, 1, 2, … (the passes' helper).
pub(crate) fn bind_group(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::BindGroupLayout,
    resources: &[wgpu::BindingResource<'_>],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry<'_>> = resources
        .iter()
        .enumerate()
        .map(|(k, resource)| wgpu::BindGroupEntry {
            binding: k as u32,
            resource: resource.clone(),
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}
