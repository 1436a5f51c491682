//! # crepuscular
//!
//! Two real-time shadow techniques from *ShaderX7* on wgpu, with exact CPU references:
//!
//! - [`volumetric::VolumetricShadowPass`]: light shafts through fog from a point light (Wyman &
//!   Ramsey 2008), with every unshadowed stretch of every eye ray integrated analytically by a
//!   numerically stable form of the Sun et al. 2005 airlight ([`airlight`]).
//! - [`env::EnvShadowPass`]: dynamic shadows for image-based lighting (Colbert & Křivánek
//!   2008): shadow maps from directions importance-sampled from an HDR map ([`sampling`]),
//!   folded into per-vertex spherical-harmonic visibility ([`sh`]), SH diffuse and filtered
//!   importance sampling for glossy lobes.
//!
//! The passes record into a `wgpu::CommandEncoder` that you own and never submit:
//!
//! ```no_run
//! use crepuscular::scene::{Camera, Medium, Mesh, PointLight};
//! use crepuscular::volumetric::*;
//! use glam::{Mat4, Vec3};
//! # fn frame(device: &wgpu::Device, queue: &wgpu::Queue, depth: &wgpu::TextureView,
//! #          hdr: &wgpu::TextureView) -> Result<(), crepuscular::Error> {
//! // Once: the pass and its shadow casters.
//! let mut pass = VolumetricShadowPass::new(device, &VolumetricShadowConfig::default())?;
//! let sphere = pass.insert_mesh(device, &Mesh::uv_sphere(Vec3::Y, 1.0, 48, 24));
//! let occluders = [Occluder { mesh: sphere, transform: Mat4::IDENTITY }];
//!
//! // Every frame, after drawing the scene into `hdr` and `depth` with `camera.projection()`:
//! let camera = Camera { eye: Vec3::new(0.0, 2.0, 8.0), target: Vec3::Y, up: Vec3::Y,
//!                       fov_y_deg: 45.0, near: 0.1, far: 100.0 };
//! let plan = pass.prepare(device, queue, &VolumetricFrame {
//!     camera: camera.into(), // or an engine's CameraMatrices (docs/engine.md)
//!     lights: PointLight { position: Vec3::new(2.0, 5.0, 1.0), intensity: Vec3::splat(40.0) }.into(),
//!     medium: Medium { beta: 0.05 },
//!     occluders: &occluders,
//!     method: Method::Hybrid { steps: 50 },
//!     scale: Scale::Half,
//!     upsample: Upsample::default(),
//!     size: (1280, 720),
//! })?;
//! println!("{plan}"); // which stages run, and why the others do not
//! let mut encoder = device.create_command_encoder(&Default::default());
//! pass.record(&mut encoder, &VolumetricTargets { depth, color: hdr })?;
//! queue.submit([encoder.finish()]);
//! # Ok(()) }
//! ```
//!
//! A textured spotlight, here with a smooth cone falloff too, is the same frame with another
//! light (nothing outside its frustum is lit or marched):
//!
//! ```no_run
//! # use crepuscular::scene::*; use crepuscular::volumetric::*; use glam::Vec3;
//! # fn f(device: &wgpu::Device, queue: &wgpu::Queue) -> Result<(), crepuscular::Error> {
//! let cookie = LightTexture::load(std::path::Path::new("cookie.png"))?;
//! let texture = crepuscular::gpu::create_light_texture(device, queue, &cookie);
//! let view = texture.create_view(&Default::default());
//! let light = Light::Spot {
//!     light: SpotLight { position: Vec3::new(2.5, 5.0, 1.5), direction: Vec3::new(-2.5, -5.0, -1.5),
//!                        up: Vec3::Z, fov_deg: 50.0, intensity: Vec3::splat(60.0),
//!                        falloff: Some(ConeFalloff { inner_deg: 15.0, outer_deg: 25.0 }) },
//!     texture: Some(&view),
//!     lit_steps: 150,
//!     placement: StepPlacement::SeedPlanes,
//! };
//! # let _ = light; Ok(()) }
//! ```
//!
//! Environment light works the same way: a map and its rotation once, then per frame the
//! instances, `prepare` and `record`. The pass draws the receivers into your HDR colour and
//! depth targets:
//!
//! ```no_run
//! use crepuscular::env::*;
//! use crepuscular::envmap::EnvironmentMap;
//! use crepuscular::scene::{Camera, Material};
//! use glam::{Mat3, Mat4, Vec3};
//! # fn frame(device: &wgpu::Device, queue: &wgpu::Queue, depth: &wgpu::TextureView,
//! #          hdr: &wgpu::TextureView) -> Result<(), crepuscular::Error> {
//! // Once: the pass, the meshes, and the map (z up in the file; y up in this world).
//! let mut pass = EnvShadowPass::new(device, &EnvShadowConfig::default())?;
//! let ground = pass.insert_mesh(device, &EnvMesh::plane(Vec3::ZERO, Vec3::Y, 4.0, 48));
//! let cube = pass.insert_mesh(device, &EnvMesh::cuboid(Vec3::ZERO, Vec3::ONE, 6));
//! let sky = EnvironmentMap::sky(512, 256, Vec3::new(0.4, 0.3, 0.85), 3.0, 300.0);
//! pass.set_environment(device, queue, &sky, Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2))?;
//!
//! // Every frame: where things are, then prepare and record.
//! let grey = EnvMaterial::from(Material::Lambert { albedo: Vec3::splat(0.5) });
//! let instances = [
//!     EnvInstance { mesh: ground, transform: Mat4::IDENTITY, material: grey, casts: true,
//!                   receives: true, shadow_mesh: None },
//!     EnvInstance { mesh: cube, transform: Mat4::from_translation(Vec3::new(-0.5, 0.0, -0.5)),
//!                   material: grey, casts: true, receives: true, shadow_mesh: None },
//! ];
//! let camera = Camera { eye: Vec3::new(3.0, 3.0, 4.0), target: Vec3::ZERO, up: Vec3::Y,
//!                       fov_y_deg: 40.0, near: 0.1, far: 50.0 };
//! let plan = pass.prepare(device, queue, &EnvFrame {
//!     camera: camera.into(), instances: &instances, method: EnvMethod::ShVisibility, size: (1280, 720),
//! })?;
//! println!("{plan}"); // a static scene reuses its shadow maps and visibility next frame
//! let mut encoder = device.create_command_encoder(&Default::default());
//! pass.record(&mut encoder, &EnvTargets { color: hdr, depth, clear: Some(wgpu::Color::BLACK) })?;
//! queue.submit([encoder.finish()]);
//! # Ok(()) }
//! ```
//!
//! In an engine (its own camera matrices, reverse-Z or multisampled depth, meshes it updates,
//! wgpu-profiler): [`engine`], also `docs/engine.md`.
//!
//! Modules: [`airlight`], [`sampling`], [`sh`] and [`scene`] (camera, lights and medium,
//! meshes, materials, images and environment maps; [`envmap`] is kept as a path to the last)
//! are pure mathematics; [`plan`] is the vocabulary both passes' plans share; [`gpu`] is the
//! wgpu plumbing (headless context, WGSL embedded and validated by `build.rs`, timestamp
//! timing); [`volumetric`] and [`env`](mod@env) are the passes, each split into a pure plan,
//! named uniforms, one file per stage and one CPU twin per shader ([`volumetric::cpu`],
//! [`env::cpu`]); [`reference`](mod@reference) holds the slow exact ground truths that the
//! tests and reports measure against (no pass imports it, and it imports no pass). The passes,
//! their configurations, frames, targets and plans are also re-exported here at the root. Bad
//! input gives an [`Error`], never a panic, a NaN or a wgpu validation error.
#![warn(missing_docs)]
pub mod airlight;
#[doc = include_str!("../docs/engine.md")]
pub mod engine {}
pub mod env;
pub mod envmap;
pub mod error;
mod f16;
pub mod gpu;
pub mod plan;
mod quad;
pub mod reference;
pub mod sampling;
pub mod scene;
pub mod sh;
pub mod volumetric;

pub use error::Error;
pub use plan::Decision;
/// The `wgpu-profiler` the passes' `record_profiled` takes (feature `wgpu-profiler`), so that
/// an engine names the same version.
#[cfg(feature = "wgpu-profiler")]
pub use wgpu_profiler;

// The two passes, their configurations, frames, targets and plans at the crate root; the
// module paths (`crepuscular::volumetric::VolumetricShadowPass`, …) stay as they are.
pub use env::{EnvFrame, EnvShadowConfig, EnvShadowPass, EnvShadowPlan, EnvTargets};
pub use volumetric::{
    VolumetricFrame, VolumetricPlan, VolumetricShadowConfig, VolumetricShadowPass,
    VolumetricTargets,
};
