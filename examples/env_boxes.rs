//! Boxes on a ground plane under an HDR environment, diffuse (Lambert): the shortest complete
//! use of `EnvShadowPass`, and the first scene of ShaderX7 Figure 4.3.1
//! (`crepuscular_dev::scenes::env::boxes`).
//!
//! ```text
//! cargo run --release --example env_boxes -- [--width 512] [--height 512] [--out out] [--env sky.hdr]
//! ```
//!
//! Without `--env` the map is the procedural `EnvironmentMap::sky(512, 256, (0.4, 0.3, 0.85),
//! 3°, 300)`: a blue sky over a dark ground with a small, bright sun, which gives sharp sun
//! shadows and soft sky shadows at once. Writes `env_boxes.png` (tone-mapped),
//! `env_boxes_radiance.exr` (linear, background black) and `env_boxes_scene.json` (the scene
//! for other renderers; the map it used as `boxes_env.exr`, the exact triangles as OBJ) into
//! the output folder.
//!
//! # Step by step
//!
//! The code is in `crepuscular_dev::env` (`dev/src/env/`: `load_env`, `render_env_frame`),
//! shared with `env_robot`, `env_bench` and `paper_scenes`; this is what it does.
//!
//! 1. **A GPU context.** `GpuContext::new()` picks a headless adapter; in an application, use
//!    your own `device` and `queue`.
//! 2. **The pass**, once, with its fixed configuration (N directions, SH bands, map size, the
//!    formats of your targets):
//!    ```ignore
//!    let config = EnvShadowConfig { color_format: Rgba32Float, ..Default::default() };
//!    let mut pass = EnvShadowPass::new(&device, &config)?;
//!    ```
//! 3. **Meshes** (and textures), once: `EnvMesh` has normals and UVs, and visibility lives at
//!    its vertices, so receivers need vertices where shadows change (the ground is a 48×48
//!    grid):
//!    ```ignore
//!    let ground = pass.insert_mesh(&device, &EnvMesh::plane(Vec3::ZERO, Vec3::Y, 3.0, 48));
//!    let ground_proxy = pass.insert_mesh(&device, &EnvMesh::plane(Vec3::ZERO, Vec3::Y, 3.0, 1));
//!    let instances = [EnvInstance { mesh: ground, transform: Mat4::IDENTITY,
//!        material: Material::Lambert { albedo: Vec3::splat(0.5) }.into(),
//!        casts: true, receives: true,
//!        // Its shadow is a quad's: the maps draw 2 triangles, not 4608.
//!        shadow_mesh: Some(ground_proxy) }, /* the boxes */];
//!    ```
//! 4. **The environment**, whenever it changes: draws the N directions ∝ luminance, uploads the
//!    mip-mapped map and tabulates the SH diffuse lighting on the CPU. `to_world` places the
//!    map's z-up directions in a y-up world:
//!    ```ignore
//!    pass.set_environment(&device, &queue, &env, Mat3::from_rotation_x(-FRAC_PI_2))?;
//!    ```
//! 5. **Prepare** each frame, and read the plan (which stages run, are reused or skipped, and
//!    why; per object, whether its visibility is computed):
//!    ```ignore
//!    let frame = EnvFrame { camera: camera.into(), instances: &instances, method: EnvMethod::ShVisibility,
//!                           size: (width, height) };
//!    let plan = pass.prepare(&device, &queue, &frame)?;
//!    println!("{plan}");
//!    ```
//! 6. **Record** into your own encoder and **submit** yourself; the pass draws the receivers
//!    into your colour and depth targets (cleared here, or drawn over your scene with
//!    `clear: None`):
//!    ```ignore
//!    let mut encoder = device.create_command_encoder(&Default::default());
//!    pass.record(&mut encoder, &EnvTargets { color: &color_view, depth: &depth_view,
//!                                            clear: Some(wgpu::Color::BLACK) })?;
//!    queue.submit([encoder.finish()]);
//!    ```
//!    A second frame with nothing moved reuses the shadow maps and the visibility; move an
//!    object (change its `transform`) and both run again.
//! 7. **Read back** the `Rgba32Float` colour (`GpuContext::read_texture_f32`).
//! 8. **Write** the PNG, the EXR and the scene file (`write_env_outputs`).

fn main() {
    crepuscular_dev::env::env_example_main(
        "env_boxes",
        "Boxes on a ground plane under an HDR environment (diffuse), with dynamic shadows.",
        crepuscular_dev::env::boxes_setup,
    );
}
