// Every struct the environment-light pass shares with the CPU, defined once: each mirrors a
// `#[repr(C)]` Pod struct of src/env/uniforms.rs field for field (same names, same order, same
// offsets), and the packing is written next to the Rust side.

// brdf_kind of a Draw (Rust: uniforms::BRDF_LAMBERT, BRDF_PHONG, BRDF_GGX).
const BRDF_LAMBERT: u32 = 0u;
const BRDF_PHONG: u32 = 1u;
const BRDF_GGX: u32 = 2u;

// vis_offset of a Draw whose visibility is V ≡ 1 (Rust: uniforms::NO_VISIBILITY).
const NO_VISIBILITY: u32 = 0xffffffffu;

// One instance's transforms (storage, indexed by instance). Rust: ModelUniform.
struct Model {
    // Model → world.
    model: mat4x4<f32>,
    // The inverse transpose of the model's 3×3 (normals to the world).
    normal: mat3x3<f32>,
}

// One sampled direction and its orthographic shadow map (storage, indexed by direction).
// Rust: DirectionUniform.
struct Direction {
    // World → clip of the direction's shadow map.
    view_proj: mat4x4<f32>,
    // World unit direction towards the environment, ω_k.
    dir: vec3<f32>,
    // The SH projection weight w_k = 4π·(1/p_k)/Σ_j(1/p_j).
    weight: f32,
    // L(ω_k)/(N·p_k): the direction as a directional light (brute force).
    radiance: vec3<f32>,
    // The map's texel size in world units (the receiver offsets are in texels).
    texel: f32,
}

// The shadow-map pass of one direction (uniform, one per layer at dynamic offsets).
// Rust: LayerUniform.
struct Layer {
    view_proj: mat4x4<f32>,
}

// One visibility dispatch: one receiving instance (uniform, at dynamic offsets).
// Rust: VisParams.
struct VisParams {
    instance: u32,
    vertex_count: u32,
    // Where this instance's coefficients start in `coeffs` (in floats).
    out_offset: u32,
    direction_count: u32,
    // The ringing window's factor of band l in window[l / 4][l % 4].
    window: array<vec4<f32>, 2>,
    // The side of the instance's UV atlas (texel entry only; 0 per vertex).
    atlas_size: u32,
    // The lighting table's size (nodes).
    table_size: vec2<u32>,
    // The sun cluster's mean direction ω̄ (world; any unit vector without a sun).
    sun_mean: vec3<f32>,
    // 0: every point is computed; else only the points that one of the first `changed_count`
    // spheres of `changed` can shadow (casters that changed since the coefficients were made:
    // centre xyz, radius w), the others keep theirs.
    changed_count: u32,
    changed: array<vec4<f32>, 8>,
    // Bit k of sun_members[k / 128][(k / 32) % 4]: direction k belongs to the sun.
    sun_members: array<vec4<u32>, 2>,
    // 1: store the radiance-weighted irradiance E_unshadowed(n) − Σ_{k ∉ sun}
    // (1 − V_k)·L_k·max(0, n·ω_k)/(N·p_k) and V_SH(ω̄) = 1 (EnvMethod::SunAndSky);
    // 0: Σ v_i·T_i(n) and V_SH(ω̄) (the paper's).
    radiance_weighted: u32,
    // 1: project the SH coefficients; 0: leave them at V ≡ 1 (P(1), windowed): nothing reads
    // them (a Lambert receiver under the radiance-weighted store).
    project_sh: u32,
}

// What every draw of a frame shares (uniform). Rust: FrameUniform.
struct FrameUniform {
    // World → clip of the caller's camera.
    view_proj: mat4x4<f32>,
    // World position of the camera.
    eye: vec3<f32>,
    // Glossy samples M per pixel.
    glossy_samples: u32,
    // Level-0 size of the environment map (texels).
    env_size: vec2<f32>,
    // The largest mip level of the environment map.
    max_level: f32,
    // The number of directions N.
    direction_count: u32,
    // World → map rotation.
    to_map: mat3x3<f32>,
    // The lighting table's size (lat-long cells).
    table_size: vec2<u32>,
    // 1 if the shadow maps hold casters (else every direction is lit).
    has_shadows: u32,
    // The number of sun representatives in `sun` (0: no sun term; EnvMethod::SunAndSky).
    sun_count: u32,
    // The sun cluster's mean direction ω̄ (world).
    sun_mean: vec3<f32>,
    // 1: glossy lobes take one lobe-convolved visibility per pixel (EnvMethod::SunAndSky);
    // 0: V_SH at every sample (the paper's, EnvMethod::ShVisibility).
    lobe_visibility: u32,
    // The representatives: R_r in xyz, the index of its direction (and map) in w.
    sun: array<vec4<f32>, 8>,
    // The representatives' directions (copies of dirs[u32(sun[r].w)]): per pixel the sun term
    // reads its maps' transforms from here, since uniform loads are far cheaper than storage
    // loads on some devices (llvmpipe).
    sun_maps: array<Direction, 8>,
}

// One receiver's draw (uniform, at dynamic offsets). Rust: DrawUniform.
struct Draw {
    instance: u32,
    // Offset of the instance's coefficients in `coeffs` (floats), or NO_VISIBILITY.
    vis_offset: u32,
    // BRDF_LAMBERT, BRDF_PHONG or BRDF_GGX.
    brdf_kind: u32,
    // 0: visibility per vertex; else the side of the UV atlas holding it per texel.
    atlas_size: u32,
    albedo: vec3<f32>,
    // The Phong exponent or the GGX roughness (before the gloss texture).
    lobe: f32,
    // Phong: specular colour; GGX: f0.
    specular: vec3<f32>,
}

// Where one instance's visibility lives (storage, indexed by the frame's instance index; the
// material module's `receivers`). Rust: ReceiverUniform.
struct Receiver {
    // Offset of its coefficients in `coeffs` (floats), or NO_VISIBILITY (V ≡ 1).
    vis_offset: u32,
    // 0: visibility per vertex; else the side of the UV atlas holding it per texel.
    atlas_size: u32,
    // Offset of its stored irradiance in `irradiance` (vec4s): vis_offset / L².
    irradiance_offset: u32,
    _padding: u32,
}
