//! The spotlight ground truth (`reference::render_spot_inscatter`, `frustum_interval`) against
//! independent computations: the point-light reference for rays wholly inside the frustum,
//! dense point tests of `SpotLight::texture_uv`, textures whose answer is known (constant, two
//! colours split at a plane computed by hand), brute-force sums with the scene's own f32
//! conventions, differences of the stable analytic airlight over hand-computed and
//! independently computed lit intervals, and robustness at extreme parameters.

use crepuscular::airlight::airlight;
use crepuscular::reference::{
    Bvh, InscatterImage, ReferenceOptions, SpotScene, VolumetricScene, airlight_physical_segment,
    frustum_interval, render_inscatter, render_spot_inscatter, shadowed_intervals,
    spot_inscatter_along_ray,
};
use crepuscular::scene::{Camera, LightTexture, Medium, Mesh, PointLight, SpotLight};
use crepuscular_dev::rng::Rng;
use glam::{DVec3, Mat4, Vec3};
use std::time::Instant;

fn camera(eye: Vec3, target: Vec3) -> Camera {
    Camera {
        eye,
        target,
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.1,
        far: 30.0,
    }
}

const INTENSITY: Vec3 = Vec3::new(3.0, 1.5, 0.75);

fn spot(position: Vec3, target: Vec3, fov_deg: f32) -> SpotLight {
    SpotLight {
        position,
        direction: target - position,
        up: Vec3::Y,
        fov_deg,
        intensity: INTENSITY,
        falloff: None,
    }
}

fn world(mesh: &Mesh) -> Vec<[Vec3; 3]> {
    mesh.world_triangles(&Mat4::IDENTITY)
}

/// A unit sphere at (0, 1, 0) over a ground quad of half-size 10.
fn sphere_over_ground(segments: u32, rings: u32) -> Vec<[Vec3; 3]> {
    let mut tris = world(&Mesh::uv_sphere(
        Vec3::new(0.0, 1.0, 0.0),
        1.0,
        segments,
        rings,
    ));
    tris.extend(world(&Mesh::quad(Vec3::ZERO, Vec3::Y, 10.0)));
    tris
}

fn spot_scene(
    camera: Camera,
    light: SpotLight,
    texture: Option<LightTexture>,
    beta: f32,
    triangles: Vec<[Vec3; 3]>,
) -> SpotScene {
    SpotScene {
        camera,
        light,
        texture,
        medium: Medium { beta },
        triangles,
    }
}

/// The point light at the spotlight's apex, for the same camera, medium and triangles.
fn point_scene(s: &SpotScene) -> VolumetricScene {
    VolumetricScene {
        camera: s.camera,
        light: PointLight {
            position: s.light.position,
            intensity: s.light.intensity,
        },
        medium: s.medium,
        triangles: s.triangles.clone(),
    }
}

/// Unit-intensity airlight over [0, t] of the ray (o, d) for a light at `l`, from the stable
/// analytic form (no quadrature).
fn airlight_to(beta: f64, o: DVec3, d: DVec3, l: DVec3, t: f64) -> f64 {
    let rel = l - o;
    let gamma = d.cross(rel).length().atan2(d.dot(rel));
    airlight(beta, rel.length(), t, gamma)
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn opts(rel_tol: f64) -> ReferenceOptions {
    ReferenceOptions {
        rel_tol,
        threads: 0,
    }
}

/// The five frustum constraints of `light` at p (≥ 0 inside), computed here from the light's own
/// f32 frame, in f64: tan·p_f ∓ p_r, tan·p_f ∓ p_u, p_f.
fn constraints(light: &SpotLight, p: DVec3) -> [f64; 5] {
    let (r, u, f) = light.basis();
    let t = f64::from(light.tan_half_fov());
    let rel = p - light.position.as_dvec3();
    let (pr, pu, pf) = (
        rel.dot(r.as_dvec3()),
        rel.dot(u.as_dvec3()),
        rel.dot(f.as_dvec3()),
    );
    [t * pf - pr, t * pf + pr, t * pf - pu, t * pf + pu, pf]
}

#[test]
fn rays_inside_the_frustum_see_the_point_light_and_rays_outside_see_nothing() {
    let tris = sphere_over_ground(16, 8);
    let (w, h) = (48, 32);
    let light_pos = Vec3::new(0.0, 5.0, 10.0);
    let aim = Vec3::new(0.0, 0.5, 0.0);
    let cases = [
        // The eye inside the frustum (most rays end on the ground inside it).
        (
            "eye inside, fov 60",
            camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0)),
            spot(light_pos, aim, 60.0),
        ),
        (
            "eye inside, fov 170",
            camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0)),
            spot(light_pos, aim, 170.0),
        ),
        // The eye outside, looking across a narrow beam.
        (
            "eye outside, fov 40",
            camera(Vec3::new(6.0, 2.5, 6.0), Vec3::new(0.0, 0.8, 0.0)),
            spot(Vec3::new(-2.0, 6.0, -1.0), Vec3::new(-1.0, 0.0, 0.0), 40.0),
        ),
    ];
    for (name, cam, light) in cases {
        let sc = spot_scene(cam, light, None, 0.15, tris.clone());
        let spot_img = render_spot_inscatter(&sc, w, h, &opts(1e-8)).unwrap();
        let point_img = render_inscatter(&point_scene(&sc), w, h, &opts(1e-8)).unwrap();
        assert_eq!(spot_img.ray_length, point_img.ray_length, "{name}");
        let (mut inside, mut outside, mut partial, mut worst) = (0, 0, 0, 0.0f64);
        for j in 0..h {
            for i in 0..w {
                let (o, d, _) = cam.ray(i, j, w, h);
                let k = (j * w + i) as usize;
                let end = o + d * spot_img.ray_length[k];
                let (got, point) = (spot_img.inscatter[k], point_img.inscatter[k]);
                // The frustum is convex: both ends well inside ⇒ the whole segment inside.
                let well_inside = |p: Vec3| {
                    light
                        .texture_uv(p)
                        .is_some_and(|uv| uv.min_element() > 2e-3 && uv.max_element() < 1.0 - 2e-3)
                };
                // Both ends beyond the same face plane ⇒ the whole segment outside.
                let (co, ce) = (
                    constraints(&light, o.as_dvec3()),
                    constraints(&light, end.as_dvec3()),
                );
                let separated = (0..5).any(|m| co[m] < -1e-4 && ce[m] < -1e-4);
                if well_inside(o) && well_inside(end) {
                    inside += 1;
                    for c in 0..3 {
                        let e = rel_err(f64::from(got[c]), f64::from(point[c]));
                        worst = worst.max(e);
                        assert!(e < 1e-6, "{name} ({i}, {j}): spot {got} vs point {point}");
                    }
                } else if separated {
                    outside += 1;
                    assert_eq!(got, Vec3::ZERO, "{name} ({i}, {j}): outside but lit");
                } else {
                    partial += 1;
                    for c in 0..3 {
                        assert!(got[c] <= point[c] * (1.0 + 1e-6), "{name} ({i}, {j})");
                    }
                }
            }
        }
        println!(
            "{name}: {inside} rays inside (worst relative error {worst:.1e}), {outside} \
             outside, {partial} partly inside"
        );
        if name.starts_with("eye inside") {
            assert!(inside > 300, "{name}: only {inside} rays wholly inside");
        } else {
            assert!(
                outside > 300 && partial > 100,
                "{name}: {outside} rays outside, {partial} partly inside"
            );
        }
    }
}

#[test]
fn frustum_interval_agrees_with_point_tests_of_texture_uv() {
    let mut rng = Rng::new(3);
    let fovs = [0.5f32, 10.0, 45.0, 90.0, 150.0, 170.0];
    let samples = 1000;
    let (mut rays, mut met, mut partial, mut checked) = (0usize, 0usize, 0usize, 0usize);
    for (l, &fov) in fovs.iter().cycle().take(24).enumerate() {
        let position = rng.in_box(2.0);
        let direction = rng.unit();
        let up = loop {
            let u = rng.unit();
            if u.cross(direction).length() > 0.2 {
                break u;
            }
        };
        let light = SpotLight {
            position,
            direction: direction * rng.range(0.5, 3.0),
            up,
            fov_deg: fov,
            intensity: Vec3::ONE,
            falloff: None,
        };
        light.validate().unwrap();
        let (r, u, f) = light.basis();
        let t = light.tan_half_fov();
        let inside_point = |rng: &mut Rng| {
            let a = rng.range(-0.95, 0.95) * t;
            let b = rng.range(-0.95, 0.95) * t;
            position + rng.range(0.05, 4.0) * (f + a * r + b * u).normalize()
        };
        for ray in 0..60 {
            let (origin, dir) = match ray % 6 {
                // Anywhere, any direction.
                0 => (position + rng.in_box(5.0), rng.unit()),
                // The eye inside the frustum.
                1 => (inside_point(&mut rng), rng.unit()),
                // The eye outside, looking through the frustum.
                2 => {
                    let o = loop {
                        let o = position + rng.in_box(5.0);
                        if light.texture_uv(o).is_none() {
                            break o;
                        }
                    };
                    (o, (inside_point(&mut rng) - o).normalize())
                }
                // Through the apex (as exactly as f32 allows), or just past it.
                3 => {
                    let d = rng.unit();
                    let near = if ray % 12 == 3 {
                        Vec3::ZERO
                    } else {
                        1e-3 * rng.in_box(1.0)
                    };
                    (position + near - rng.range(0.5, 4.0) * d, d)
                }
                // Parallel to a side face (along an edge direction of the pyramid, tilted in
                // the face), from inside or outside.
                4 => {
                    let s = if rng.f() < 0.5 { 1.0 } else { -1.0 };
                    let d = (f + s * t * r + rng.range(-0.9, 0.9) * t * u).normalize();
                    (position + rng.in_box(2.0), d)
                }
                // Perpendicular to the axis: parallel to the forward plane.
                _ => (position + rng.in_box(3.0), r * rng.range(-1.0, 1.0) + u),
            };
            let t_end = f64::from(rng.range(0.5, 12.0));
            rays += 1;
            let iv = frustum_interval(&light, origin, dir, t_end);
            let d = dir.normalize();
            if let Some((a, b)) = iv {
                assert!(
                    a.is_finite() && b.is_finite() && 0.0 <= a && a < b && b <= t_end,
                    "light {l}, ray {ray}: bad interval {a} {b}"
                );
                met += 1;
                partial += usize::from(a > 0.0 || b < t_end);
                // The ends that clip lie on the frustum's boundary.
                for (x, clips) in [(a, a > 0.0), (b, b < t_end)] {
                    if clips {
                        let p = origin.as_dvec3() + x * d.as_dvec3();
                        let m = constraints(&light, p).into_iter().fold(f64::MAX, f64::min);
                        let scale = 1.0 + p.length() + position.as_dvec3().length();
                        assert!(m.abs() < 1e-5 * scale, "light {l}, ray {ray}: end {x}: {m}");
                    }
                }
            }
            for k in 0..samples {
                let x = (k as f64 + 0.5) / samples as f64 * t_end;
                let p = origin + d * x as f32;
                // Skip points too close to the boundary for the f32 test to decide.
                let m = constraints(&light, p.as_dvec3())
                    .into_iter()
                    .fold(f64::MAX, f64::min);
                let scale =
                    (1.0 + f64::from(t)) * (1.0 + f64::from(p.length() + position.length()));
                if m.abs() < 1e-5 * scale {
                    continue;
                }
                let brute = light.texture_uv(p).is_some();
                let said = iv.is_some_and(|(a, b)| a < x && x < b);
                assert_eq!(
                    said, brute,
                    "light {l} (fov {fov}), ray {ray}: {origin} + t·{d}, t = {x}: interval \
                     {iv:?} says {said}, texture_uv says {brute}"
                );
                checked += 1;
            }
        }
    }
    println!(
        "frustum_interval: {rays} rays, {met} meet the frustum ({partial} clipped), {checked} \
         points checked"
    );
    assert!(
        met * 3 > rays && partial * 4 > rays,
        "too few rays meet the frustum"
    );

    // Exact cases: along the axis through the apex; parallel to the forward plane (the
    // direction's forward component exactly 0); degenerate input.
    let light = SpotLight {
        position: Vec3::new(1.0, 2.0, 3.0),
        direction: Vec3::NEG_Y,
        up: Vec3::Z,
        fov_deg: 90.0,
        intensity: Vec3::ONE,
        falloff: None,
    };
    let (a, b) = frustum_interval(&light, Vec3::new(1.0, 5.0, 3.0), Vec3::NEG_Y, 10.0).unwrap();
    assert_eq!((a, b), (3.0, 10.0));
    let (a, b) = frustum_interval(&light, Vec3::new(-5.0, 0.0, 3.5), Vec3::X, 20.0).unwrap();
    assert!((a - 4.0).abs() < 1e-9 && (b - 8.0).abs() < 1e-9, "{a} {b}");
    assert_eq!(
        frustum_interval(&light, Vec3::new(-5.0, 3.0, 3.0), Vec3::X, 20.0),
        None
    );
    assert_eq!(
        frustum_interval(&light, Vec3::new(-5.0, 2.0, 3.0), Vec3::X, 20.0),
        None,
        "in the apex's plane"
    );
    for (o, d, t) in [
        (Vec3::NAN, Vec3::X, 1.0),
        (Vec3::ZERO, Vec3::ZERO, 1.0),
        (Vec3::ZERO, Vec3::NEG_Y, f64::NAN),
        (Vec3::ZERO, Vec3::NEG_Y, 0.0),
        (Vec3::ZERO, Vec3::NEG_Y, -1.0),
    ] {
        assert_eq!(frustum_interval(&light, o, d, t), None, "{o} {d} {t}");
    }
    let mut bad = light;
    bad.fov_deg = 171.0;
    assert_eq!(frustum_interval(&bad, Vec3::ZERO, Vec3::NEG_Y, 1.0), None);
    // An infinite segment is allowed.
    let (a, b) =
        frustum_interval(&light, Vec3::new(1.0, 5.0, 3.0), Vec3::NEG_Y, f64::INFINITY).unwrap();
    assert_eq!((a, b), (3.0, f64::INFINITY));
}

/// The shadow-test scene: a spotlight looking down at a ground square (y = 0, |x|, |z| ≤ 12), a
/// floating square occluder under it (y = 2, |x|, |z| ≤ 1), and a camera outside the frustum
/// looking across it.
fn occluder_scene(texture: Option<LightTexture>, fov: f32) -> SpotScene {
    let s = |x: f32, z: f32| Vec3::new(x, 2.0, z);
    let mut tris = vec![
        [s(-1.0, -1.0), s(1.0, -1.0), s(1.0, 1.0)],
        [s(-1.0, -1.0), s(1.0, 1.0), s(-1.0, 1.0)],
    ];
    let g = |x: f32, z: f32| Vec3::new(12.0 * x, 0.0, 12.0 * z);
    tris.push([g(-1.0, -1.0), g(1.0, -1.0), g(1.0, 1.0)]);
    tris.push([g(-1.0, -1.0), g(1.0, 1.0), g(-1.0, 1.0)]);
    spot_scene(
        camera(Vec3::new(0.5, 1.5, 9.0), Vec3::new(0.0, 1.2, 0.0)),
        SpotLight {
            position: Vec3::new(0.0, 4.0, 0.0),
            direction: Vec3::NEG_Y,
            up: Vec3::NEG_Z,
            fov_deg: fov,
            intensity: INTENSITY,
            falloff: None,
        },
        texture,
        0.2,
        tris,
    )
}

#[test]
fn a_constant_texture_scales_the_untextured_light() {
    let c = Vec3::new(0.25, 0.5, 1.0);
    let texture = LightTexture::new(5, 3, vec![c; 15]).unwrap();
    let plain = occluder_scene(None, 90.0);
    let textured = occluder_scene(Some(texture), 90.0);
    let (w, h) = (40, 30);
    let a = render_spot_inscatter(&plain, w, h, &opts(1e-9)).unwrap();
    let b = render_spot_inscatter(&textured, w, h, &opts(1e-9)).unwrap();
    let (mut worst, mut lit) = (0.0f64, 0);
    for (k, (p, t)) in a.inscatter.iter().zip(&b.inscatter).enumerate() {
        for ch in 0..3 {
            let want = f64::from(p[ch]) * f64::from(c[ch]);
            let e = (f64::from(t[ch]) - want).abs() / want.max(1e-30);
            worst = worst.max(e);
            assert!(e < 1e-6, "pixel {k}, channel {ch}: {} vs {want}", t[ch]);
        }
        lit += usize::from(p.x > 0.0);
    }
    println!("constant texture: {lit} lit pixels, worst relative error {worst:.1e}");
    assert!(lit > 300, "only {lit} lit pixels");
}

/// ∫ₐᵇ of the unit airlight integrand along (o, d) for a light at `l`: by differences of the
/// analytic airlight.
fn air_between(beta: f64, o: DVec3, d: DVec3, l: DVec3, a: f64, b: f64) -> f64 {
    airlight_to(beta, o, d, l, b) - airlight_to(beta, o, d, l, a)
}

#[test]
fn a_two_colour_texture_splits_the_ray_where_computed_by_hand() {
    // The light at (0, 4, 0) looks down (−y) with its texture's up along −z, so right is +x:
    // u < ½ ⇔ x < 0 and v < ½ ⇔ z < 0. Red on one half, green on the other, either across
    // (the left columns red) or down (the top rows red). The texture is 2048 texels along the
    // split, so the bilinear blend between the two middle texels spans only |u − ½| ≤ 1/4096:
    // it replaces the step by a ramp that is antisymmetric about the split, changing each
    // channel by at most max|g′|·δ²/2 (δ the ramp's half-width along the ray, g the
    // integrand), which the test bounds and adds to its tolerance (about 1e-8 relative here).
    let n = 2048u32;
    let red = Vec3::X;
    let green = Vec3::Y;
    let across = LightTexture::new(
        n,
        2,
        (0..2 * n)
            .map(|k| if k % n < n / 2 { red } else { green })
            .collect(),
    )
    .unwrap();
    let down = LightTexture::new(
        2,
        n,
        (0..2 * n)
            .map(|k| if k / 2 < n / 2 { red } else { green })
            .collect(),
    )
    .unwrap();
    let beta = 0.1f32;
    let light = SpotLight {
        position: Vec3::new(0.0, 4.0, 0.0),
        direction: Vec3::NEG_Y,
        up: Vec3::NEG_Z,
        fov_deg: 90.0,
        intensity: Vec3::ONE,
        falloff: None,
    };
    let apex = light.position.as_dvec3();
    // (texture, ray origin, direction, the split plane's normal: the split is where the ray
    // crosses the plane through the apex with that normal).
    let cases = [
        // Horizontal along x at depth 4 below the apex (p_f constant: an affine projection):
        // inside for x ∈ [−4, 4], t ∈ [2, 10]; split at x = 0, t = 6.
        (
            "across, horizontal",
            &across,
            Vec3::new(-6.0, 0.0, 1.0),
            Vec3::X,
            DVec3::X,
        ),
        // Descending obliquely (p_f varies: a projective mapping).
        (
            "across, oblique",
            &across,
            Vec3::new(-3.0, 1.5, -1.5),
            Vec3::new(1.0, -0.35, 0.4),
            DVec3::X,
        ),
        // The same with the split across the texture's rows.
        (
            "down, horizontal",
            &down,
            Vec3::new(1.0, 0.0, -6.0),
            Vec3::Z,
            DVec3::Z,
        ),
        (
            "down, oblique",
            &down,
            Vec3::new(-1.2, 1.0, -3.0),
            Vec3::new(0.3, -0.3, 1.0),
            DVec3::Z,
        ),
    ];
    for (name, texture, origin, dir, normal) in cases {
        let sc = spot_scene(
            camera(Vec3::ZERO, Vec3::X),
            light,
            Some(texture.clone()),
            beta,
            Vec::new(),
        );
        let bvh = Bvh::new(&[]);
        let t_max = 30.0;
        let (got, end) = spot_inscatter_along_ray(&sc, &bvh, origin, dir, t_max, 1e-11);
        assert_eq!(end, t_max);
        let (o, d) = (origin.as_dvec3(), dir.as_dvec3().normalize());
        let (a, b) = frustum_interval(&light, origin, dir, f64::from(t_max)).unwrap();
        // The plane normal·(p − apex) = 0, by hand: t_split = normal·(apex − o)/normal·d.
        let split = normal.dot(apex - o) / normal.dot(d);
        assert!(a < split && split < b, "{name}: {a} {split} {b}");
        let beta = f64::from(beta);
        let first = air_between(beta, o, d, apex, a, split);
        let second = air_between(beta, o, d, apex, split, b);
        // Along this ray, which colour comes first?
        let p_first = o + 0.5 * (a + split) * d;
        let first_is_red = normal.dot(p_first - apex) < 0.0;
        let (want_red, want_green) = if first_is_red {
            (first, second)
        } else {
            (second, first)
        };
        // The blend: the ramp's half-width along the ray (u within half a texel of ½ ⇔
        // |p_r| ≤ tan·p_f/n), and |g′| bounded by differences on a fine grid around the split.
        let p_split = o + split * d;
        let pf = apex.y - p_split.y;
        let delta = pf / f64::from(n) / normal.dot(d).abs() * 1.01 + 1e-12;
        let g = |x: f64| air_between(beta, o, d, apex, x - 1e-4, x + 1e-4) / 2e-4;
        let slope = (0..=20)
            .map(|k| split - 4.0 * delta + 0.4 * delta * f64::from(k))
            .map(|x| ((g(x + delta) - g(x - delta)) / (2.0 * delta)).abs())
            .fold(0.0, f64::max);
        let blend = 2.0 * slope * delta * delta / 2.0;
        for (ch, want) in [(0, want_red), (1, want_green)] {
            let e = (f64::from(got[ch]) - want).abs();
            assert!(
                e <= 1e-6 * want + blend,
                "{name}, channel {ch}: {} vs {want} (blend bound {blend:e})",
                got[ch]
            );
        }
        assert_eq!(got.z, 0.0, "{name}: no blue anywhere");
        // Red and green sum to 1 everywhere: together they are the untextured light.
        let both = f64::from(got.x) + f64::from(got.y);
        let whole = airlight_physical_segment(beta, o, d, apex, a, b, 1e-12);
        assert!(rel_err(both, whole) < 1e-6, "{name}: {both} vs {whole}");
        println!(
            "{name}: lit [{a:.4}, {b:.4}], split at {split:.4}; red {:.6e} green {:.6e} \
             (blend bound {:.1e} relative)",
            got.x,
            got.y,
            blend / want_red.min(want_green)
        );
        assert!(want_red > 0.2 * want_green && want_green > 0.2 * want_red);
    }
}

#[test]
fn a_random_texture_matches_brute_force_sums_with_the_scene_conventions() {
    // Independent of the reference's f64 texture walk: midpoint sums of the integrand with the
    // scene's own f32 `SpotLight::texture_uv` and `LightTexture::sample`.
    let mut rng = Rng::new(5);
    let (tw, th) = (6u32, 4u32);
    let texels = (0..tw * th)
        .map(|_| Vec3::new(rng.f(), rng.f(), rng.f()))
        .collect();
    let texture = LightTexture::new(tw, th, texels).unwrap();
    let light = SpotLight {
        position: Vec3::new(0.3, 4.0, -0.2),
        direction: Vec3::new(0.2, -1.0, 0.1),
        up: Vec3::new(0.3, 0.0, -1.0),
        fov_deg: 70.0,
        intensity: Vec3::ONE,
        falloff: None,
    };
    let beta = 0.3f32;
    let sc = spot_scene(
        camera(Vec3::ZERO, Vec3::X),
        light,
        Some(texture.clone()),
        beta,
        Vec::new(),
    );
    let bvh = Bvh::new(&[]);
    let apex = light.position.as_dvec3();
    let mut worst = 0.0f64;
    for r in 0..8 {
        let origin = Vec3::new(rng.range(-5.0, 5.0), rng.range(-1.0, 1.5), -6.0);
        let target = Vec3::new(
            rng.range(-1.5, 1.5),
            rng.range(-0.5, 1.0),
            rng.range(-1.5, 1.5),
        );
        let dir = (target - origin).normalize();
        let t_max = 15.0f32;
        let (got, _) = spot_inscatter_along_ray(&sc, &bvh, origin, dir, t_max, 1e-9);
        let (o, d) = (origin.as_dvec3(), dir.as_dvec3());
        let samples = 400_000;
        let hstep = f64::from(t_max) / f64::from(samples);
        let mut sum = DVec3::ZERO;
        for k in 0..samples {
            let x = (f64::from(k) + 0.5) * hstep;
            let p = o + x * d;
            if let Some(uv) = light.texture_uv(p.as_vec3()) {
                let dist = (p - apex).length();
                let g = f64::from(beta) / (4.0 * std::f64::consts::PI)
                    * (-f64::from(beta) * (x + dist)).exp()
                    / (dist * dist);
                sum += g * hstep * texture.sample(uv).as_dvec3();
            }
        }
        assert!(sum.min_element() > 0.0, "ray {r} misses the frustum");
        for c in 0..3 {
            let e = rel_err(f64::from(got[c]), sum[c]);
            worst = worst.max(e);
            assert!(
                e < 2e-4,
                "ray {r}, channel {c}: {} vs brute force {}",
                got[c],
                sum[c]
            );
        }
    }
    println!("random texture: worst relative difference from midpoint sums {worst:.1e}");
}

#[test]
fn occluders_shadow_part_of_the_frustum() {
    // By hand: the square y = 2, |x|, |z| ≤ 1 under the apex (0, 4, 0). A point (x, 0, z) sees
    // the apex through y = 2 half way, at (x/2, 2, z/2): shadowed iff |x|, |z| ≤ 2. Along
    // x = −6 + t at z = 0.5 the frustum (fov 90°: |x| ≤ 4) is t ∈ [2, 10] and the shadow
    // t ∈ [4, 8].
    let sc = occluder_scene(None, 90.0);
    let bvh = Bvh::new(&sc.triangles);
    let beta = f64::from(sc.medium.beta);
    let apex = sc.light.position.as_dvec3();
    let (origin, dir) = (Vec3::new(-6.0, 0.001, 0.5), Vec3::X);
    let (got, _) = spot_inscatter_along_ray(&sc, &bvh, origin, dir, 30.0, 1e-10);
    let (o, d) = (origin.as_dvec3(), dir.as_dvec3());
    // (At y = 0.001, off the ground, the depth below the apex is p_f = 3.999: the frustum's
    // half-width is p_f and the shadow's p_f/2, since y = 2 is 2/p_f of the way to the point.)
    let (fw, sw) = (4.0 - 0.001, (4.0 - 0.001) / 2.0);
    let lit = air_between(beta, o, d, apex, 6.0 - fw, 6.0 - sw)
        + air_between(beta, o, d, apex, 6.0 + sw, 6.0 + fw);
    let unshadowed = air_between(beta, o, d, apex, 6.0 - fw, 6.0 + fw);
    for c in 0..3 {
        let want = f64::from(sc.light.intensity[c]) * lit;
        assert!(
            rel_err(f64::from(got[c]), want) < 1e-6,
            "{} vs {want}",
            got[c]
        );
    }
    println!(
        "square occluder: lit fraction {:.4} of the frustum's airlight",
        lit / unshadowed
    );
    assert!(lit < 0.7 * unshadowed);

    // A whole image: every pixel against the analytic airlight over the frustum interval minus
    // the brute-force shadowed intervals, up to where the ray meets one of the two squares
    // (computed here in f64; the image's ray lengths are f32).
    let (w, h) = (48, 32);
    let img = render_spot_inscatter(&sc, w, h, &opts(1e-10)).unwrap();
    let (mut worst, mut darkened, mut skipped) = (0.0f64, 0, 0);
    'pixels: for j in 0..h {
        for i in 0..w {
            let (o, d, t_far) = sc.camera.ray(i, j, w, h);
            let k = (j * w + i) as usize;
            let (o64, d64) = (o.as_dvec3(), d.as_dvec3().normalize());
            let mut t_end = f64::from(t_far);
            for (y, half) in [(0.0, 12.0), (2.0, 1.0)] {
                let t = (y - o64.y) / d64.y;
                let p = o64 + t * d64;
                let edge = half - p.x.abs().max(p.z.abs());
                if t > 0.0 && t < t_end && edge.abs() < 1e-4 {
                    skipped += 1;
                    continue 'pixels; // too close to the square's border to say
                }
                if t > 0.0 && t < t_end && edge > 0.0 {
                    t_end = t;
                }
            }
            assert!(
                rel_err(f64::from(img.ray_length[k]), t_end) < 1e-6,
                "({i}, {j})"
            );
            let got = f64::from(img.inscatter[k].x) / f64::from(sc.light.intensity.x);
            let Some((a, b)) = frustum_interval(&sc.light, o, d, t_end) else {
                assert_eq!(got, 0.0, "({i}, {j})");
                continue;
            };
            let shadows = shadowed_intervals(sc.light.position, &sc.triangles, o, d, t_end);
            let (mut lit, mut x) = (0.0, a);
            for (s0, s1) in shadows {
                let (s0, s1) = (s0.clamp(a, b), s1.clamp(a, b));
                if s0 > x {
                    lit += air_between(beta, o64, d64, apex, x, s0);
                }
                x = x.max(s1);
            }
            if b > x {
                lit += air_between(beta, o64, d64, apex, x, b);
            }
            let full = air_between(beta, o64, d64, apex, a, b);
            let e = (got - lit).abs() / (lit + 1e-9 * full);
            worst = worst.max(e);
            assert!(e < 1e-6, "({i}, {j}): {got} vs {lit} (frustum {full})");
            darkened += usize::from(lit < 0.9 * full);
        }
    }
    println!(
        "occluded spotlight: {darkened} pixels in partial shadow ({skipped} skipped at square \
         borders), worst relative error {worst:.1e}"
    );
    assert!(darkened > 100, "only {darkened} pixels show the shadow");
}

fn bits(img: &InscatterImage) -> Vec<u32> {
    img.inscatter
        .iter()
        .flat_map(|v| v.to_array())
        .chain(img.ray_length.iter().copied())
        .map(f32::to_bits)
        .collect()
}

#[test]
fn any_thread_count_gives_the_same_bits() {
    let sc = occluder_scene(Some(LightTexture::cookie(16)), 80.0);
    let render = |threads| {
        render_spot_inscatter(
            &sc,
            32,
            24,
            &ReferenceOptions {
                rel_tol: 1e-6,
                threads,
            },
        )
        .unwrap()
    };
    let one = render(1);
    assert_eq!(bits(&one), bits(&render(2)));
    assert_eq!(bits(&one), bits(&render(3)));
    assert!(one.inscatter.iter().any(|c| c.x > 0.0));
}

#[test]
fn invalid_input_is_an_error() {
    let good = occluder_scene(Some(LightTexture::cookie(8)), 60.0);
    let o = ReferenceOptions::default();
    assert!(render_spot_inscatter(&good, 4, 3, &o).is_ok());
    for (w, h) in [(0, 3), (4, 0), (16385, 1), (1, 16385)] {
        assert!(
            matches!(
                render_spot_inscatter(&good, w, h, &o),
                Err(crepuscular::Error::InvalidSize(_))
            ),
            "{w}×{h}"
        );
    }
    let mut bad: Vec<(&str, SpotScene)> = Vec::new();
    let mut edit = |name, f: &dyn Fn(&mut SpotScene)| {
        let mut s = good.clone();
        f(&mut s);
        bad.push((name, s));
    };
    edit("fov 0", &|s| s.light.fov_deg = 0.0);
    edit("fov 171", &|s| s.light.fov_deg = 171.0);
    edit("fov NaN", &|s| s.light.fov_deg = f32::NAN);
    edit("direction 0", &|s| s.light.direction = Vec3::ZERO);
    edit("up ∥ direction", &|s| {
        s.light.up = -3.0 * s.light.direction
    });
    edit("intensity < 0", &|s| s.light.intensity.y = -1.0);
    edit("position NaN", &|s| s.light.position.x = f32::NAN);
    edit("beta NaN", &|s| s.medium.beta = f32::NAN);
    edit("beta < 0", &|s| s.medium.beta = -0.1);
    edit("beta ∞", &|s| s.medium.beta = f32::INFINITY);
    edit("vertex ∞", &|s| s.triangles[1][2].y = f32::INFINITY);
    edit("far = near", &|s| s.camera.far = s.camera.near);
    for (name, s) in &bad {
        assert!(s.validate().is_err(), "{name}");
        assert!(
            matches!(
                render_spot_inscatter(s, 4, 3, &o),
                Err(crepuscular::Error::InvalidArgument { .. })
            ),
            "{name}"
        );
    }
    for rel_tol in [0.0, -1e-6, f64::NAN, 1.0, 1e-20] {
        let o = ReferenceOptions {
            rel_tol,
            threads: 1,
        };
        assert!(render_spot_inscatter(&good, 4, 3, &o).is_err(), "{rel_tol}");
    }
    let bvh = Bvh::new(&good.triangles);
    let r = spot_inscatter_along_ray(&good, &bvh, Vec3::NAN, Vec3::X, 5.0, 1e-6);
    assert_eq!(r, (Vec3::ZERO, 0.0));
    let r = spot_inscatter_along_ray(&good, &bvh, Vec3::ZERO, Vec3::ZERO, 5.0, 1e-6);
    assert_eq!(r, (Vec3::ZERO, 0.0));
}

#[test]
fn extreme_parameters_give_finite_values() {
    let tris = sphere_over_ground(16, 8);
    let cam = camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0));
    let centre = Vec3::new(0.0, 1.0, 0.0);
    let cube = world(&Mesh::cuboid(Vec3::splat(-3.0), Vec3::splat(3.0)));
    let inside_box = camera(Vec3::new(0.3, 0.2, 1.0), Vec3::new(0.0, 0.0, -1.0));
    let cookie = || Some(LightTexture::cookie(32));
    let black = LightTexture::new(3, 3, vec![Vec3::ZERO; 9]).unwrap();
    let from_above = Vec3::new(2.0, 5.0, 2.0);
    let cases: Vec<(&str, SpotScene)> = vec![
        (
            "fov 0.01",
            spot_scene(cam, spot(from_above, centre, 0.01), None, 0.3, tris.clone()),
        ),
        (
            "fov 0.01, textured",
            spot_scene(
                cam,
                spot(from_above, centre, 0.01),
                cookie(),
                0.3,
                tris.clone(),
            ),
        ),
        (
            "fov 170",
            spot_scene(
                cam,
                spot(from_above, centre, 170.0),
                None,
                0.3,
                tris.clone(),
            ),
        ),
        (
            "fov 170, textured",
            spot_scene(
                cam,
                spot(from_above, centre, 170.0),
                cookie(),
                0.3,
                tris.clone(),
            ),
        ),
        (
            "beta 0",
            spot_scene(
                cam,
                spot(from_above, centre, 60.0),
                cookie(),
                0.0,
                tris.clone(),
            ),
        ),
        (
            "beta 50",
            spot_scene(
                cam,
                spot(Vec3::new(0.2, 2.1, 6.8), centre, 90.0),
                cookie(),
                50.0,
                tris.clone(),
            ),
        ),
        (
            "black texture",
            spot_scene(
                cam,
                spot(from_above, centre, 60.0),
                Some(black),
                0.3,
                tris.clone(),
            ),
        ),
        (
            "light in box, eye outside",
            spot_scene(
                cam,
                spot(Vec3::new(0.5, 0.5, 0.5), Vec3::new(0.0, 0.0, 3.0), 120.0),
                cookie(),
                0.3,
                cube.clone(),
            ),
        ),
        (
            "light and eye in box",
            spot_scene(
                inside_box,
                spot(Vec3::new(-1.0, 2.0, 0.5), Vec3::new(0.0, -1.0, -2.0), 120.0),
                cookie(),
                0.3,
                cube.clone(),
            ),
        ),
    ];
    let (w, h) = (24, 16);
    for (name, sc) in &cases {
        let start = Instant::now();
        let img = render_spot_inscatter(sc, w, h, &ReferenceOptions::default()).unwrap();
        for (k, (c, t)) in img.inscatter.iter().zip(&img.ray_length).enumerate() {
            assert!(
                c.is_finite() && c.min_element() >= 0.0 && t.is_finite() && *t > 0.0,
                "{name}, pixel {k}: inscatter {c}, ray length {t}"
            );
        }
        let max = img
            .inscatter
            .iter()
            .map(|c| c.max_element())
            .fold(0.0, f32::max);
        println!(
            "{name}: max inscatter {max:e} ({:.3} s)",
            start.elapsed().as_secs_f64()
        );
        match *name {
            "beta 0" | "black texture" => assert_eq!(max, 0.0, "{name}"),
            // The beam is far thinner than a pixel: no pixel's ray need meet it (checked below).
            "fov 0.01" | "fov 0.01, textured" => {}
            // Every point the rays reach is outside the closed box, in its shadow.
            "light in box, eye outside" => assert!(max < 1e-9, "{name}"),
            _ => assert!(max > 0.0, "{name}: all black"),
        }
    }
}

#[test]
fn an_eye_at_the_apex_sees_infinity_but_never_nan() {
    // Every ray from the apex into the frustum passes through the point source: ∫ dx/x²
    // diverges at x = 0. The documented result is +∞ where the light (times the texture in the
    // ray's direction) is non-zero and exactly 0 where it is black (the cookie's dark cross and
    // rim, a black intensity channel, or outside the frustum): never NaN.
    let cam = camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0));
    let mut light = spot(cam.eye, Vec3::new(0.0, 0.8, 0.0), 40.0);
    light.intensity = Vec3::new(2.0, 0.0, 1.0);
    for texture in [None, Some(LightTexture::cookie(32))] {
        let textured = texture.is_some();
        let sc = spot_scene(cam, light, texture, 0.3, sphere_over_ground(16, 8));
        let img = render_spot_inscatter(&sc, 24, 16, &ReferenceOptions::default()).unwrap();
        let (mut inf, mut zero) = (0, 0);
        for c in &img.inscatter {
            assert!(
                !c.is_nan() && c.min_element() >= 0.0,
                "textured {textured}: {c}"
            );
            assert_eq!(c.y, 0.0, "a black channel stays black");
            assert!(c.x.is_infinite() == c.z.is_infinite() && (c.x == 0.0) == (c.z == 0.0));
            inf += usize::from(c.x.is_infinite());
            zero += usize::from(c.x == 0.0);
        }
        println!("eye at the apex (textured {textured}): {inf} pixels +∞, {zero} pixels 0");
        assert!(inf > 20 && zero > 20 && inf + zero == img.inscatter.len());
    }
}

#[test]
fn a_thin_beam_is_integrated_across_its_width() {
    // fov 0.01°, straight down from (0, 4, 0); a ray along x at y = 0 crosses the beam's axis
    // at t = 3, 4 below the apex, where the beam is 2·tan(0.005°)·4 ≈ 7e-4 wide. Without a
    // texture the radiance is the integrand there times that width (to about (width/4)² ≈
    // 3e-8 relative); with one, a midpoint sum over the beam with the scene's own f32
    // `texture_uv` and `sample` (a million points: the beam's edges cost at most 1e-6).
    let beta = 0.3f32;
    let light = SpotLight {
        position: Vec3::new(0.0, 4.0, 0.0),
        direction: Vec3::NEG_Y,
        up: Vec3::Z,
        fov_deg: 0.01,
        intensity: INTENSITY,
        falloff: None,
    };
    let b = f64::from(beta);
    // The integrand along the ray: the apex is 4 above the point at t = 3.
    let g = |x: f64| {
        let dist = (x - 3.0).hypot(4.0);
        b / (4.0 * std::f64::consts::PI) * (-b * (x + dist)).exp() / (dist * dist)
    };
    let width = 2.0 * (0.005f64).to_radians().tan() * 4.0;
    let white = LightTexture::new(2, 2, vec![Vec3::ONE; 4]).unwrap();
    for texture in [None, Some(white), Some(LightTexture::cookie(4))] {
        let sc = spot_scene(
            camera(Vec3::ZERO, Vec3::X),
            light,
            texture,
            beta,
            Vec::new(),
        );
        let bvh = Bvh::new(&[]);
        let origin = Vec3::new(-3.0, 0.0, 0.0);
        let (got, _) = spot_inscatter_along_ray(&sc, &bvh, origin, Vec3::X, 20.0, 1e-9);
        let unit = match &sc.texture {
            None => DVec3::splat(g(3.0) * width),
            Some(t) => {
                let (n, span) = (1_000_000, 1.2 * width);
                let step = span / f64::from(n);
                (0..n)
                    .map(|k| {
                        let x = 3.0 - 0.5 * span + (f64::from(k) + 0.5) * step;
                        let p = origin.as_dvec3() + x * DVec3::X;
                        light
                            .texture_uv(p.as_vec3())
                            .map_or(DVec3::ZERO, |uv| g(x) * step * t.sample(uv).as_dvec3())
                    })
                    .sum::<DVec3>()
            }
        };
        for c in 0..3 {
            let want = f64::from(INTENSITY[c]) * unit[c];
            assert!(
                rel_err(f64::from(got[c]), want) < 1e-5,
                "texture {:?}, channel {c}: {} vs {want}",
                sc.texture.as_ref().map(|t| t.width()),
                got[c]
            );
        }
    }
}

/// The timing of a small textured render: 128×128 of a 32×16 UV sphere over a ground quad, lit
/// by a cookie spotlight that the camera looks across.
#[test]
fn timing_of_a_small_textured_render() {
    let tris = sphere_over_ground(32, 16);
    let cam = camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0));
    let light = spot(Vec3::new(-3.0, 5.0, -1.0), Vec3::new(0.0, 0.5, 0.0), 50.0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    for (name, texture, rel_tol) in [
        ("untextured", None, 1e-6),
        ("untextured", None, 1e-10),
        ("cookie 64²", Some(LightTexture::cookie(64)), 1e-6),
        ("cookie 64²", Some(LightTexture::cookie(64)), 1e-10),
        ("cookie 256²", Some(LightTexture::cookie(256)), 1e-6),
    ] {
        let sc = spot_scene(cam, light, texture, 0.1, tris.clone());
        let start = Instant::now();
        let img = render_spot_inscatter(&sc, 128, 128, &opts(rel_tol)).unwrap();
        let secs = start.elapsed().as_secs_f64();
        assert!(img.inscatter.iter().all(|c| c.is_finite()));
        println!(
            "render_spot_inscatter, {name}: 128×128, {} triangles, rel_tol {rel_tol:e}, \
             {threads} threads: {secs:.3} s (≈ {:.1} s for 512×512)",
            sc.triangles.len(),
            16.0 * secs
        );
    }
}
