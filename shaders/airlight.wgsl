// The Sun et al. 2005 airlight of a point light, in the stable form, and the F-table lookup.
// Functions only: include with
//     //!include "airlight.wgsl"
// CPU twins: `crepuscular::airlight::airlight_f32` (src/airlight/gpu_twin.rs) and
// `FTable::lookup` (src/airlight/ftable.rs). Keep them line for line.
//
// Stable form (derivation in docs/airlight.md): with h = sin γ, p0 = 1 − cos γ, lengths in units
// of the light distance D, T = β·D and p the excess path x + d(x) − 1,
//   L = β·e^(−T)/(2π·D·h) ∫₀^Δ exp(−2T·sin(γ/2)·sin φ / sin ψ(φ)) dφ,
//   Δ = atan2(p_max·h, h² + p0·(p_max + p0)),  ψ(φ) = ψ_end + (Δ − φ),  ψ_end = atan2(h, p_max + p0).
// The integrand lies in (0, 1]; the sum is formed in the log domain, so nothing overflows.

//!include "common/constants.wgsl"

// Smallest sin γ used (AIRLIGHT_F32_MIN_SIN on the CPU): the documented finite clamp at γ = 0.
const AIRLIGHT_MIN_SIN: f32 = 1e-5;
// β·p past which the integrand (< e^-30) is dropped.
const AIRLIGHT_BETA_P_CUT: f32 = 30.0;
// Ray lengths are capped at this many light distances.
const AIRLIGHT_X_CAP: f32 = 1e15;
// Smallest light distance (the viewer at the light gives a finite clamp).
const AIRLIGHT_D_MIN: f32 = 1e-20;
// Largest log-radiance returned (e^80): never +Inf.
const AIRLIGHT_LOG_MAX: f32 = 80.0;

// The excess path p = x + d(x) − 1 (units of D), each branch a sum of positive terms.
fn airlight_excess_path(x: f32, cos_g: f32, h: f32, s_half: f32) -> f32 {
    let dx = x - cos_g;
    let d = sqrt(dx * dx + h * h);
    if x <= 1.0 {
        return 4.0 * x * s_half * s_half / (d + 1.0 - x);
    }
    return 2.0 * x * (x + d - cos_g) / (x + d + 1.0);
}

// The integrand at τ ∈ [0, 1] of [0, Δ].
fn airlight_integrand(tau: f32, delta: f32, psi_end: f32, k: f32) -> f32 {
    let phi = delta * tau;
    let psi = psi_end + delta * (1.0 - tau);
    return exp(-k * sin(phi) / sin(psi));
}

// 8-point Gauss–Legendre on the panel [lo, hi] of τ (nodes in the order of the CPU twin).
fn airlight_panel(lo: f32, hi: f32, delta: f32, psi_end: f32, k: f32) -> f32 {
    let half = 0.5 * (hi - lo);
    let mid = 0.5 * (hi + lo);
    var sum = 0.0;
    sum += 0.36268378 * airlight_integrand(mid - half * 0.18343464, delta, psi_end, k);
    sum += 0.36268378 * airlight_integrand(mid + half * 0.18343464, delta, psi_end, k);
    sum += 0.31370665 * airlight_integrand(mid - half * 0.5255324, delta, psi_end, k);
    sum += 0.31370665 * airlight_integrand(mid + half * 0.5255324, delta, psi_end, k);
    sum += 0.22238103 * airlight_integrand(mid - half * 0.7966665, delta, psi_end, k);
    sum += 0.22238103 * airlight_integrand(mid + half * 0.7966665, delta, psi_end, k);
    sum += 0.10122854 * airlight_integrand(mid - half * 0.96028985, delta, psi_end, k);
    sum += 0.10122854 * airlight_integrand(mid + half * 0.96028985, delta, psi_end, k);
    return sum * half;
}

// Single-scattered radiance of a unit-intensity isotropic point light at distance d_sv, along a
// ray of length d_vp at angle γ (given as cos γ and sin γ, unnormalised is fine) from the
// direction to the light, in a medium with scattering = extinction = beta. Never NaN or Inf.
fn airlight(beta: f32, d_sv: f32, d_vp: f32, cos_gamma: f32, sin_gamma: f32) -> f32 {
    if !(beta > 0.0) || !(d_vp > 0.0) || !(d_sv >= 0.0) {
        return 0.0;
    }
    let r = sqrt(cos_gamma * cos_gamma + sin_gamma * sin_gamma);
    if !(r > 0.0) || !(r < 3.0e38) || !(beta < 3.0e38) {
        return 0.0;
    }
    let s = max(abs(sin_gamma) / r, AIRLIGHT_MIN_SIN);
    let c = select(-1.0, 1.0, cos_gamma >= 0.0) * sqrt(max(1.0 - s * s, 0.0));
    var sh: f32;
    if c >= 0.0 {
        let ch = sqrt(0.5 * (1.0 + c));
        sh = s / (2.0 * ch);
    } else {
        sh = sqrt(0.5 * (1.0 - c));
    }
    let d = max(d_sv, AIRLIGHT_D_MIN);
    let t = beta * d;
    let x1 = min(d_vp / d, AIRLIGHT_X_CAP);
    let h = s;
    let p0 = 2.0 * sh * sh;
    let p1 = airlight_excess_path(x1, c, h, sh);
    let p_max = min(min(p1, AIRLIGHT_BETA_P_CUT / t), AIRLIGHT_X_CAP);
    let delta = atan2(p_max * h, h * h + p0 * (p_max + p0));
    let psi_end = atan2(h, p_max + p0);
    let k = 2.0 * t * sh;
    var panels = array<f32, 11>(
        0.0, 1.0 / 256.0, 1.0 / 64.0, 1.0 / 16.0, 0.25, 0.5,
        0.75, 15.0 / 16.0, 63.0 / 64.0, 255.0 / 256.0, 1.0,
    );
    var j = 0.0;
    for (var p = 0u; p < 10u; p++) {
        j += airlight_panel(panels[p], panels[p + 1u], delta, psi_end, k);
    }
    j *= delta;
    let log_l = log(beta) - log(TWO_PI) - log(d) - log(h) - t + log(j);
    return exp(min(log_l, AIRLIGHT_LOG_MAX));
}

// Bilinear interpolation of the F table inside u ∈ [0, u_max], v ∈ [0, π/2]. Texel (i, j) holds
// F(u_max·i/(w − 1), (π/2)·j/(h − 1)) (FTable::texels()). Loads, not the sampler, so the CPU
// twin can reproduce it exactly.
fn f_table_bilinear(table: texture_2d<f32>, u_max: f32, u: f32, v: f32) -> f32 {
    let size = textureDimensions(table);
    let fx = u / u_max * f32(size.x - 1u);
    let fy = v / HALF_PI * f32(size.y - 1u);
    let i0 = min(u32(floor(fx)), size.x - 2u);
    let j0 = min(u32(floor(fy)), size.y - 2u);
    let tx = clamp(fx - f32(i0), 0.0, 1.0);
    let ty = clamp(fy - f32(j0), 0.0, 1.0);
    let f00 = textureLoad(table, vec2<u32>(i0, j0), 0).r;
    let f10 = textureLoad(table, vec2<u32>(i0 + 1u, j0), 0).r;
    let f01 = textureLoad(table, vec2<u32>(i0, j0 + 1u), 0).r;
    let f11 = textureLoad(table, vec2<u32>(i0 + 1u, j0 + 1u), 0).r;
    let f0 = f00 + tx * (f10 - f00);
    let f1 = f01 + tx * (f11 - f01);
    return f0 + ty * (f1 - f0);
}

// Sun's F(u, v) from the table: bilinear inside the range, v clamped to [0, π/2], u < 0 as 0,
// and past u_max the 1/u rule F(u, v) ≈ (u_max/u)·F(u_max, atan(u·tan v/u_max)).
fn f_table_lookup(table: texture_2d<f32>, u_max: f32, u_in: f32, v_in: f32) -> f32 {
    let v = clamp(v_in, 0.0, HALF_PI);
    let u = max(u_in, 0.0);
    if u <= u_max {
        return f_table_bilinear(table, u_max, u, v);
    }
    let v_scaled = min(atan2(u * sin(v), u_max * cos(v)), HALF_PI);
    return (u_max / u) * f_table_bilinear(table, u_max, u_max, v_scaled);
}
