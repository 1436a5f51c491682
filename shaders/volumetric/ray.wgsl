// The eye ray of a coarse texel and the airlight F′ along it, shared by march.wgsl (the
// march) and light_volume.wgsl (the signed sums): the textures and uniforms are parameters,
// so that this file stands alone. CPU twin: `cpu::march` (`setup_ray`, `f_prime_lookup`) and
// `cpu::light_volume`.

//!include "common/constants.wgsl"
//!include "volumetric/common.wgsl"
//!include "airlight.wgsl"

struct Ray {
    dir: vec3<f32>,
    // Length of the unnormalised direction (forward component 1): distance per view depth.
    len: f32,
    t_end: f32,
    // F′ column and weight for this ray's γ, and 1 / max(sin γ, 1e-5).
    col: u32,
    col_w: f32,
    inv_sin: f32,
}

// The full-resolution pixel a coarse texel stands for.
fn sample_pixel(u: VolumetricUniforms, coarse: vec2<u32>) -> vec2<u32> {
    let s = u32(u.scale);
    let full = vec2<u32>(u32(u.width), u32(u.height));
    return min(coarse * s + vec2<u32>(s / 2u), full - vec2<u32>(1u));
}

// The ray of coarse texel `coarse`: its direction, its surface distance from `scene_depth`
// and its column of the F′ table `f_prime`.
fn texel_ray(
    u: VolumetricUniforms,
    scene_depth: texture_depth_2d,
    f_prime: texture_2d<f32>,
    coarse: vec2<u32>,
) -> Ray {
    let pix = sample_pixel(u, coarse);
    let r = camera_ray(u, vec2<f32>(pix) + vec2<f32>(0.5));
    var ray: Ray;
    ray.dir = r.xyz;
    ray.len = r.w;
    let depth = textureLoad(scene_depth, pix, 0);
    ray.t_end = view_depth_from_depth(u, depth) * r.w;
    let to_light = u.light - u.eye;
    let dist = length(to_light);
    let l = to_light / max(dist, 1e-30);
    let sin_gamma = length(cross(ray.dir, l));
    let gamma = atan2(sin_gamma, dot(ray.dir, l));
    ray.inv_sin = 1.0 / max(sin_gamma, AIRLIGHT_MIN_SIN);

    let width = textureDimensions(f_prime).x;
    let fx = clamp(gamma / PI, 0.0, 1.0) * f32(width - 1u);
    ray.col = min(u32(floor(fx)), width - 2u);
    ray.col_w = clamp(fx - f32(ray.col), 0.0, 1.0);
    return ray;
}

// 2³²: what the light volume's signed sums carry F′ in (undone by its resolve, a compute pass).
const F_PRIME_FRAGMENT_SCALE: f32 = 4294967296.0;

// F′(γ, x): bilinear in the table (loads, not the sampler, so the CPU twin matches), at the
// row s = x/(x + D), D the eye's distance to the light.
// `scale` (a power of two: exact) multiplies the table's values before they are interpolated:
// the light volume's fragment shader passes F_PRIME_FRAGMENT_SCALE, because in a dense medium
// (β·D ≳ 80) the values lie within 2⁷ of f32's smallest normal, their differences between
// columns are subnormal, and a fragment shader may flush those to zero (llvmpipe does), which
// snaps F′ to one column.
fn f_prime_along(f_prime: texture_2d<f32>, light_distance: f32, ray: Ray, x: f32, scale: f32) -> f32 {
    let height = textureDimensions(f_prime).y;
    let fy = clamp(x / (x + light_distance), 0.0, 1.0) * f32(height - 1u);
    let j0 = min(u32(floor(fy)), height - 2u);
    let ty = clamp(fy - f32(j0), 0.0, 1.0);
    let a = scale * textureLoad(f_prime, vec2<u32>(ray.col, j0), 0).r;
    let b = scale * textureLoad(f_prime, vec2<u32>(ray.col + 1u, j0), 0).r;
    let c = scale * textureLoad(f_prime, vec2<u32>(ray.col, j0 + 1u), 0).r;
    let d = scale * textureLoad(f_prime, vec2<u32>(ray.col + 1u, j0 + 1u), 0).r;
    let lo = a + ray.col_w * (b - a);
    let hi = c + ray.col_w * (d - c);
    return lo + ty * (hi - lo);
}
