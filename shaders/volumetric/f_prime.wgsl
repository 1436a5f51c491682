// Stage 4: the per-frame table F′ of Wyman & Ramsey's reparameterisation, in the form that
// stays exact near the light and for any far plane. Column i is the ray at angle
// γ_i = π·i/(w − 1) from the direction to the light; row j is the distance
// x_j = D·s_j/(1 − s_j), s_j = j/(h − 1), along it (D: the light's distance; row h − 1 is x = ∞).
// Texel (i, j) holds sin γ_i times the airlight of a unit point light over [0, x_j], from the
// stable closed form `airlight()` (shaders/airlight.wgsl). A lit stretch [x0, x1] of a ray at
// angle γ then costs (F′(γ, s(x1)) − F′(γ, s(x0))) / sin γ, s(x) = x/(x + D).
// Why these coordinates: the airlight grows like 1/γ towards the light, but sin γ times it is
// bounded and smooth in γ (the seed's cos γ columns and plain airlight cannot follow the glow
// around the light); and s = x/(x + D) spends half the rows within one light distance of the
// eye and still reaches x = ∞, so no far plane is needed and none is too large.
// Depends only on D and β: rebuilt only when they change. CPU twin: `cpu::f_prime_table` (src/volumetric/cpu/f_prime.rs).

//!include "airlight.wgsl"

// Mirrors `FPrimeParams` in src/volumetric/uniforms.rs.
struct FPrimeParams {
    beta: f32,
    // D: the distance from the eye to the light.
    light_distance: f32,
    // The table's size (gamma samples, distance samples).
    size: vec2<u32>,
}

@group(0) @binding(0) var<uniform> params: FPrimeParams;
@group(0) @binding(1) var table: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8)
fn build_f_prime(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.size.x || id.y >= params.size.y {
        return;
    }
    let gamma = PI * f32(id.x) / f32(params.size.x - 1u);
    let row = f32(id.y) / f32(params.size.y - 1u);
    let s = max(sin(gamma), AIRLIGHT_MIN_SIN);
    var x = 3.0e38;
    if id.y + 1u < params.size.y {
        x = params.light_distance * row / (1.0 - row);
    }
    let c = airlight(params.beta, params.light_distance, x, cos(gamma), sin(gamma));
    textureStore(table, id.xy, vec4<f32>(s * c, 0.0, 0.0, 0.0));
}
