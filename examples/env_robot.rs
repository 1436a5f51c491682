//! A robot-like figure on a ground plane under a studio environment, with glossy, spatially
//! varying materials: the second scene of ShaderX7 Figure 4.3.1
//! (`crepuscular_dev::scenes::env::robot`). A GGX body with a textured albedo and a roughness
//! pattern, GGX arms and legs, a Phong head, a Lambert ground.
//!
//! ```text
//! cargo run --release --example env_robot -- [--width 512] [--height 512] [--out out] [--env studio.exr]
//! ```
//!
//! Without `--env` the map is the procedural `EnvironmentMap::studio(512, 256, 20)`: a dim
//! dome with three soft boxes (key, fill, rim), whose reflections show in the glossy parts.
//! Writes `env_robot.png`, `env_robot_radiance.exr` (linear, background black) and
//! `env_robot_scene.json` with its assets (`robot_env.exr`, one OBJ per object with UVs, and
//! the body's albedo and gloss textures as EXR; see `crepuscular_dev::env` for the
//! `"material"` block).
//!
//! # Step by step
//!
//! As in `env_boxes` (context, pass, `insert_mesh`, `set_environment`, `prepare`, print the
//! plan, `record`, submit, read back), plus the textures:
//!
//! ```ignore
//! let stripes = pass.insert_texture(&device, &queue, &albedo_texture); // LightTexture, linear RGB
//! let gloss = pass.insert_texture(&device, &queue, &gloss_texture);    // red channel used
//! let body = EnvInstance {
//!     mesh: pass.insert_mesh(&device, &EnvMesh::cuboid(min, max, 16)),
//!     transform: Mat4::IDENTITY,
//!     material: EnvMaterial {
//!         brdf: Material::Ggx { albedo: Vec3::ONE, f0: Vec3::splat(0.6), roughness: 0.5 },
//!         albedo_texture: Some(stripes), // multiplies the albedo at the mesh's UVs
//!         gloss_texture: Some(gloss),    // multiplies the roughness (Phong: the exponent)
//!     },
//!     casts: true, receives: true,
//!     shadow_mesh: None, // the body casts its own shadow
//! };
//! ```
//!
//! Glossy receivers are drawn with SH diffuse plus filtered importance sampling of the lobe
//! (`EnvShadowConfig::glossy_samples` lookups in the mip-mapped map, each weighted by the
//! interpolated SH visibility); the plan's `Glossy` line says how many instances use it.

fn main() {
    crepuscular_dev::env::env_example_main(
        "env_robot",
        "A robot with glossy, textured materials under a studio environment, with dynamic shadows.",
        crepuscular_dev::env::robot_setup,
    );
}
