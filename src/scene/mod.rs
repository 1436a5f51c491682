//! Scene description shared by the passes, the ground-truth references, the examples and the
//! tests, one kind of thing per file:
//!
//! - `camera.rs`: [`Camera`], the pinhole camera and the pixel → ray convention.
//! - `camera_matrices.rs`: [`CameraMatrices`], an engine's view and projection (standard or
//!   reverse-Z depth, [`DepthConvention`]), and [`FrameCamera`], the camera a frame names.
//! - `lights.rs`: [`PointLight`], [`SpotLight`] (with its [`ConeFalloff`]), [`DirectionalLight`] and the fog they shine through, [`Medium`].
//! - `mesh.rs`: [`Mesh`], indexed triangles in model space, and the scenes' shapes.
//! - `material.rs`: [`Material`], the BRDFs of image-based lighting.
//! - `image.rs`: [`LightTexture`] (a spotlight's projected texture), image loading, and the
//!   one texel check that every image of the crate makes.
//! - `environment.rs`: [`EnvironmentMap`], latitude–longitude HDR maps (also at
//!   [`crate::envmap`]).
//!
//! Pure mathematics and file I/O: nothing here knows about wgpu.

mod camera;
mod camera_matrices;
mod environment;
mod image;
mod lights;
mod material;
mod mesh;

pub use camera::Camera;
pub use camera_matrices::{CameraMatrices, DepthConvention, FrameCamera};
pub use environment::EnvironmentMap;
pub use image::LightTexture;
pub(crate) use lights::cone_weight;
pub use lights::{ConeFalloff, DirectionalLight, Medium, PointLight, SpotLight};
pub use material::Material;
pub use mesh::Mesh;
pub(crate) use mesh::{box_corners, check_buffer_bounds, check_buffer_indices};
