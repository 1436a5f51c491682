// Shared by the environment-light shaders: the real SH basis (CPU twin: crate::sh::eval_basis,
// via env::cpu::sh_basis_f32), the frame's directions and the 2×2 PCF shadow test (CPU twin:
// env::cpu::shadow_lit / biased_point), and the structs shared with the CPU (env/uniforms.wgsl).

//!include "env/uniforms.wgsl"

const ENV_PI: f32 = 3.14159265358979;
const SQRT2: f32 = 1.41421356237;
const MAX_COEFFS: u32 = 36u;

// Bands L of the visibility expansion (2..6): L² coefficients.
override BANDS: u32 = 4u;

// K_l^m = √((2l + 1)/(4π) · (l − m)!/(l + m)!) for 0 ≤ m ≤ l < 6, at l(l + 1)/2 + m.
var<private> SH_K: array<f32, 21> = array<f32, 21>(
    2.820947918e-01, 4.886025119e-01, 3.454941495e-01, 6.307831305e-01, 2.575161347e-01,
    1.287580673e-01, 7.463526652e-01, 2.154534561e-01, 6.813236510e-02, 2.781492158e-02,
    8.462843753e-01, 1.892349392e-01, 4.460310290e-02, 1.192068068e-02, 4.214597071e-03,
    9.356025796e-01, 1.708168792e-01, 3.228135587e-02, 6.589404174e-03, 1.553137459e-03,
    4.911451888e-04,
);

fn sh_k(l: u32, m: u32) -> f32 {
    return SH_K[l * (l + 1u) / 2u + m];
}

// Every basis function of BANDS bands at `dir` (index l(l + 1) + m). Written with
// P̃_l^m = P_l^m / sin^m θ and (x + iy)^m = sin^m θ·e^{imφ}, so there is no atan2 and the poles
// need no special case.
fn sh_basis(dir: vec3<f32>) -> array<f32, 36> {
    var out: array<f32, 36>;
    let len = length(dir);
    if !(len > 0.0) {
        return out;
    }
    let d = dir / len;
    let z = clamp(d.z, -1.0, 1.0);
    var c = 1.0;
    var s = 0.0;
    var pmm = 1.0;
    for (var m = 0u; m < BANDS; m++) {
        if m > 0u {
            let c2 = c * d.x - s * d.y;
            s = c * d.y + s * d.x;
            c = c2;
            pmm *= f32(2u * m - 1u);
        }
        var prev2 = 0.0;
        var prev1 = 0.0;
        for (var l = m; l < BANDS; l++) {
            var p: f32;
            if l == m {
                p = pmm;
            } else if l == m + 1u {
                p = z * f32(2u * m + 1u) * pmm;
            } else {
                p = (z * f32(2u * l - 1u) * prev1 - f32(l + m - 1u) * prev2) / f32(l - m);
            }
            prev2 = prev1;
            prev1 = p;
            let k = sh_k(l, m);
            let base = l * (l + 1u);
            if m == 0u {
                out[base] = k * p;
            } else {
                out[base + m] = SQRT2 * k * p * c;
                out[base - m] = SQRT2 * k * p * s;
            }
        }
    }
    return out;
}

// Σ_i v_i·y_i(dir) over BANDS bands: the expansion `v` evaluated at `dir`, the same
// recurrence as sh_basis without storing the basis (and `v` by pointer, not copied).
fn sh_dot(v: ptr<function, array<f32, 36>>, dir: vec3<f32>) -> f32 {
    let len = length(dir);
    if !(len > 0.0) {
        return 0.0;
    }
    let d = dir / len;
    let z = clamp(d.z, -1.0, 1.0);
    var c = 1.0;
    var s = 0.0;
    var pmm = 1.0;
    var sum = 0.0;
    for (var m = 0u; m < BANDS; m++) {
        if m > 0u {
            let c2 = c * d.x - s * d.y;
            s = c * d.y + s * d.x;
            c = c2;
            pmm *= f32(2u * m - 1u);
        }
        var prev2 = 0.0;
        var prev1 = 0.0;
        for (var l = m; l < BANDS; l++) {
            var p: f32;
            if l == m {
                p = pmm;
            } else if l == m + 1u {
                p = z * f32(2u * m + 1u) * pmm;
            } else {
                p = (z * f32(2u * l - 1u) * prev1 - f32(l + m - 1u) * prev2) / f32(l - m);
            }
            prev2 = prev1;
            prev1 = p;
            let k = sh_k(l, m) * p;
            let base = l * (l + 1u);
            if m == 0u {
                sum += (*v)[base] * k;
            } else {
                sum += SQRT2 * k * ((*v)[base + m] * c + (*v)[base - m] * s);
            }
        }
    }
    return sum;
}

// The four nodes (row-major cell indices) and bilinear weights of the lighting table around
// world normal n (CPU twin: env::cpu::lighting_lookup). The table's nodes are at
// φ = 2π·x/w, θ = π·y/(h − 1) in the frame g = (n.z, n.x, n.y): poles on the world's up axis
// (env::cpu::table_normal).
struct TableCells {
    index: vec4<u32>,
    weight: vec4<f32>,
}

fn table_cells(n: vec3<f32>, size: vec2<u32>) -> TableCells {
    let g = n.zxy;
    let theta = acos(clamp(g.z, -1.0, 1.0));
    var phi = atan2(g.y, g.x);
    if phi < 0.0 {
        phi += 2.0 * ENV_PI;
    }
    let tx = phi / (2.0 * ENV_PI) * f32(size.x);
    let ty = theta / ENV_PI * f32(max(size.y, 1u) - 1u);
    let x0 = floor(tx);
    let y0 = floor(ty);
    let fx = tx - x0;
    let fy = ty - y0;
    let w = i32(size.x);
    let h = i32(size.y);
    let xa = u32(((i32(x0) % w) + w) % w);
    let xb = u32(((i32(x0) + 1) % w + w) % w);
    let ya = u32(clamp(i32(y0), 0, h - 1));
    let yb = u32(clamp(i32(y0) + 1, 0, h - 1));
    var c: TableCells;
    c.index = vec4<u32>(ya * size.x + xa, ya * size.x + xb, yb * size.x + xa, yb * size.x + xb);
    c.weight = vec4<f32>((1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy);
    return c;
}

// The receiver point a shadow test looks up: offset along the normal and towards the light,
// in texels of that map.
const NORMAL_OFFSET_TEXELS: f32 = 1.5;
const LIGHT_OFFSET_TEXELS: f32 = 1.0;

fn biased_point(p: vec3<f32>, n: vec3<f32>, dir: vec3<f32>, texel: f32) -> vec3<f32> {
    return p + n * (NORMAL_OFFSET_TEXELS * texel) + dir * (LIGHT_OFFSET_TEXELS * texel);
}

// Clip-space position in map `view_proj` → (uv, depth); the caller tests the rectangle
// (in_map). The depth is clamped to the map's range [0, 1]: the range is fitted to the casters,
// so a receiver beyond its far end is behind every caster (shadowed wherever the map holds
// one, lit where it was cleared to 1), and one in front of its near end is lit.
fn shadow_coords(view_proj: mat4x4<f32>, p: vec3<f32>) -> vec3<f32> {
    let c = view_proj * vec4<f32>(p, 1.0);
    return vec3<f32>(0.5 * c.x + 0.5, 0.5 - 0.5 * c.y, clamp(c.z, 0.0, 1.0));
}

// Whether the point falls in the map's rectangle (outside it no caster can be in the way).
fn in_map(t: vec3<f32>) -> bool {
    return t.x >= 0.0 && t.x <= 1.0 && t.y >= 0.0 && t.y <= 1.0;
}
