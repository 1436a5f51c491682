// Stage 4: the per-frame table F′(γ, x) of Wyman & Ramsey's reparameterisation. Texel (i, j)
// holds sin γ_i times the airlight of a unit point light along the first x_j = x_max·j/(h − 1)
// of a ray at angle γ_i = π·i/(w − 1) from the direction to the light, at the current light
// distance and β: the stable closed form of `airlight()` (shaders/airlight.wgsl). A lit stretch
// [x0, x1] of a ray at angle γ costs (F′(γ, x1) − F′(γ, x0)) / sin γ, with no overflow or
// cancellation at γ > π/2 in thick media. The sin γ factor (clamped at 1e-5, as `airlight`
// clamps) makes the table bounded and smooth in γ: the airlight itself grows like 1/γ towards
// the light, which no interpolation in γ (or cos γ) can follow. The table is uniform in γ, not
// cos γ, for resolution near the light. Rebuilt only when the light distance, β or x_max
// change. CPU twin: `cpu::f_prime_table`.

//!include "airlight.wgsl"

struct FPrimeParams {
    beta: f32,
    light_distance: f32,
    x_max: f32,
    _pad: f32,
    size: vec2<u32>,
    _pad2: vec2<u32>,
}

@group(0) @binding(0) var<uniform> params: FPrimeParams;
@group(0) @binding(1) var table: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8)
fn build_f_prime(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= params.size.x || id.y >= params.size.y {
        return;
    }
    let gamma = PI * f32(id.x) / f32(params.size.x - 1u);
    let x = params.x_max * f32(id.y) / f32(params.size.y - 1u);
    let s = max(sin(gamma), AIRLIGHT_MIN_SIN);
    let c = airlight(params.beta, params.light_distance, x, cos(gamma), sin(gamma));
    textureStore(table, id.xy, vec4<f32>(s * c, 0.0, 0.0, 0.0));
}
