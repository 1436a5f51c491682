//! The volumetric-shadow ground truth (`reference::render_inscatter` and its parts) against
//! independent computations: the stable analytic airlight where nothing shadows, brute-force
//! point-by-point shadow tests, hand-computed shadow intervals, a brute-force ray caster with a
//! different intersection algorithm, and robustness at extreme parameters.

use crepuscular::airlight::airlight;
use crepuscular::reference::{
    Bvh, ReferenceOptions, VolumetricScene, inscatter_along_ray, point_in_shadow, render_inscatter,
    shadowed_intervals,
};
use crepuscular::scene::{Camera, Medium, Mesh, PointLight};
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

fn scene(camera: Camera, light: Vec3, beta: f32, triangles: Vec<[Vec3; 3]>) -> VolumetricScene {
    VolumetricScene {
        camera,
        light: PointLight {
            position: light,
            intensity: Vec3::new(3.0, 1.5, 0.75),
        },
        medium: Medium { beta },
        triangles,
    }
}

fn world(mesh: &Mesh) -> Vec<[Vec3; 3]> {
    mesh.world_triangles(&Mat4::IDENTITY)
}

/// A ground square y = 0, |x|, |z| ≤ `half`, built by hand (so its extent is known exactly).
fn ground(half: f32) -> Vec<[Vec3; 3]> {
    let c = |x: f32, z: f32| Vec3::new(x * half, 0.0, z * half);
    vec![
        [c(-1.0, -1.0), c(1.0, -1.0), c(1.0, 1.0)],
        [c(-1.0, -1.0), c(1.0, 1.0), c(-1.0, 1.0)],
    ]
}

/// The sphere-over-ground scene of the timing and invariance tests.
fn sphere_over_ground(segments: u32, rings: u32) -> VolumetricScene {
    let mut tris = world(&Mesh::uv_sphere(
        Vec3::new(0.0, 1.0, 0.0),
        1.0,
        segments,
        rings,
    ));
    tris.extend(world(&Mesh::quad(Vec3::ZERO, Vec3::Y, 10.0)));
    scene(
        camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0)),
        // Behind the sphere, so its shadow reaches towards the camera.
        Vec3::new(1.0, 4.0, -3.0),
        0.1,
        tris,
    )
}

/// Unit-intensity airlight over [0, t] of the ray (o, d) for a light at `l`, from the stable
/// analytic form (angle by atan2, so it stays accurate near 0 and π).
fn airlight_to(beta: f64, o: DVec3, d: DVec3, l: DVec3, t: f64) -> f64 {
    let rel = l - o;
    let gamma = d.cross(rel).length().atan2(d.dot(rel));
    airlight(beta, rel.length(), t, gamma)
}

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

fn tight() -> ReferenceOptions {
    ReferenceOptions {
        rel_tol: 1e-10,
        threads: 0,
    }
}

#[test]
fn without_occluders_every_pixel_is_the_analytic_airlight() {
    let cam = camera(Vec3::new(0.0, 1.5, 8.0), Vec3::new(0.0, 1.0, 0.0));
    let light = Vec3::new(1.5, 3.0, -1.0);
    let beta = 0.15;
    // Nothing at all, then a ground square below camera and light: it ends rays but shadows
    // no point above it.
    for (name, tris) in [("empty", Vec::new()), ("ground", ground(20.0))] {
        let sc = scene(cam, light, beta, tris);
        let (w, h) = (48, 32);
        let img = render_inscatter(&sc, w, h, &tight()).unwrap();
        let mut worst = 0.0f64;
        let mut ground_hits = 0;
        for j in 0..h {
            for i in 0..w {
                let (o, d, t_far) = cam.ray(i, j, w, h);
                let (o64, d64) = (o.as_dvec3(), d.as_dvec3().normalize());
                // Where the ray ends, computed here: the plane y = 0 inside the square.
                let mut t_end = f64::from(t_far);
                if name == "ground" && d64.y < 0.0 {
                    let t = -o64.y / d64.y;
                    let p = o64 + t * d64;
                    if t < t_end && p.x.abs() < 19.99 && p.z.abs() < 19.99 {
                        t_end = t;
                        ground_hits += 1;
                    } else if t < t_end && (p.x.abs() < 20.01 && p.z.abs() < 20.01) {
                        continue; // too close to the square's border to say
                    }
                }
                let k = (j * w + i) as usize;
                let len = f64::from(img.ray_length[k]);
                assert!(
                    rel_err(len, t_end) < 1e-6,
                    "{name} ({i}, {j}): ray length {len} vs {t_end}"
                );
                let unit = airlight_to(f64::from(beta), o64, d64, light.as_dvec3(), t_end);
                let got = img.inscatter[k].as_dvec3();
                let want = sc.light.intensity.as_dvec3() * unit;
                for c in 0..3 {
                    worst = worst.max(rel_err(got[c], want[c]));
                }
            }
        }
        println!("no occluders ({name}): worst relative error {worst:.2e}");
        assert!(worst < 1e-6, "{name}: worst relative error {worst:e}");
        if name == "ground" {
            assert!(ground_hits > 200, "only {ground_hits} rays hit the ground");
        }
    }
}

#[test]
fn shadowed_intervals_agree_with_point_tests() {
    let c = Vec3::new(0.2, 0.1, -0.3);
    let meshes: Vec<(&str, Vec<[Vec3; 3]>)> = vec![
        ("sphere", world(&Mesh::uv_sphere(c, 1.0, 16, 8))),
        (
            "box",
            world(&Mesh::cuboid(
                Vec3::new(-1.0, -0.5, -0.7),
                Vec3::new(0.8, 1.0, 0.6),
            )),
        ),
        ("crown", world(&Mesh::crown(c, 1.3, 1.1, 7))),
        (
            "triangle",
            vec![[
                Vec3::new(-1.0, 0.0, -1.0),
                Vec3::new(1.2, 0.3, -0.8),
                Vec3::new(0.1, 0.2, 1.3),
            ]],
        ),
    ];
    let mut rng = Rng::new(7);
    let t_end = 12.0f64;
    let samples = 1200;
    let delta = 2e-4;
    for (name, tris) in &meshes {
        let bvh = Bvh::new(tris);
        let lights = [
            Vec3::new(2.5, 3.5, 1.5),
            Vec3::new(-3.0, 0.4, -2.0),
            // Inside the sphere and the crown's ring.
            c + Vec3::new(0.1, 0.3, 0.05),
        ];
        let (mut shadowed, mut total, mut rays_with_shadow) = (0usize, 0usize, 0usize);
        for light in lights {
            for r in 0..100 {
                let origin = rng.in_box(4.0);
                let dir = if r % 2 == 0 {
                    rng.unit()
                } else {
                    // Aim behind the mesh as seen from the light, where the shadow is.
                    let t = tris[(rng.next_u64() % tris.len() as u64) as usize];
                    let p = (t[0] + t[1] + t[2]) / 3.0 + 0.3 * rng.in_box(1.0);
                    let behind = light + rng.range(1.2, 2.5) * (p - light);
                    (behind - origin).normalize()
                };
                let iv = shadowed_intervals(light, tris, origin, dir, t_end);
                for w in iv.windows(2) {
                    assert!(w[0].1 < w[1].0, "{name}: intervals not disjoint: {iv:?}");
                }
                for &(a, b) in &iv {
                    assert!(
                        0.0 <= a && a < b && b <= t_end,
                        "{name}: bad interval {a} {b}"
                    );
                }
                let fast = bvh.shadowed_intervals(light, origin, dir, t_end);
                assert_eq!(fast.len(), iv.len(), "{name}: BVH {fast:?} vs {iv:?}");
                for (p, q) in fast.iter().zip(&iv) {
                    assert!((p.0 - q.0).abs() < 1e-12 && (p.1 - q.1).abs() < 1e-12);
                }
                rays_with_shadow += usize::from(!iv.is_empty());
                for k in 0..samples {
                    let t = (k as f64 + 0.5) / samples as f64 * t_end;
                    if iv
                        .iter()
                        .any(|&(a, b)| (t - a).abs() < delta || (t - b).abs() < delta)
                    {
                        continue;
                    }
                    let inside = iv.iter().any(|&(a, b)| a < t && t < b);
                    let q = origin + dir * t as f32;
                    let brute = point_in_shadow(q, light, tris);
                    assert_eq!(
                        inside, brute,
                        "{name}: light {light}, ray {origin} + t·{dir}, t = {t}: intervals \
                         {iv:?} say {inside}, the point test says {brute}"
                    );
                    shadowed += usize::from(brute);
                    total += 1;
                }
            }
        }
        println!(
            "{name}: {total} points checked, {shadowed} shadowed, {rays_with_shadow}/300 rays \
             meet a shadow"
        );
        assert!(shadowed * 20 > total, "{name}: too few shadowed samples");
    }
}

#[test]
fn a_square_occluder_shadows_what_was_computed_by_hand() {
    // The square y = 2, |x|, |z| ≤ 3 under the light (0, 4, 0). A point (x, 1, z) sees the light
    // through the plane y = 2 at a third of the way: at (2x/3, 2, 2z/3). It is shadowed iff
    // |x| ≤ 4.5 and |z| ≤ 4.5.
    let s = |x: f32, z: f32| Vec3::new(3.0 * x, 2.0, 3.0 * z);
    let tris = vec![
        [s(-1.0, -1.0), s(1.0, -1.0), s(1.0, 1.0)],
        [s(-1.0, -1.0), s(1.0, 1.0), s(-1.0, 1.0)],
    ];
    let light = Vec3::new(0.0, 4.0, 0.0);
    let beta = 0.2;
    let sc = scene(camera(Vec3::ZERO, Vec3::X), light, beta, tris.clone());
    let bvh = Bvh::new(&tris);
    let k = 1.25f64.sqrt();
    let cases = [
        // Along x at z = 3: x = −10 + t, shadowed for t ∈ [5.5, 14.5].
        (Vec3::new(-10.0, 1.0, 3.0), Vec3::X, (5.5, 14.5)),
        // Along (1, 0, ½) from z = −9: x = −10 + u, z = −9 + u/2 with t = u·√1.25; |z| ≤ 4.5
        // for u ∈ [9, 27] and |x| ≤ 4.5 for u ∈ [5.5, 14.5].
        (
            Vec3::new(-10.0, 1.0, -9.0),
            Vec3::new(1.0, 0.0, 0.5).normalize(),
            (9.0 * k, 14.5 * k),
        ),
    ];
    for (origin, dir, (a, b)) in cases {
        let t_end = 20.0;
        let iv = shadowed_intervals(light, &tris, origin, dir, t_end);
        assert_eq!(iv.len(), 1, "{iv:?}");
        assert!(
            (iv[0].0 - a).abs() < 1e-5 && (iv[0].1 - b).abs() < 1e-5,
            "{iv:?} vs [{a}, {b}]"
        );
        let (got, end) = inscatter_along_ray(&sc, &bvh, origin, dir, t_end as f32, 1e-10);
        assert_eq!(end, 20.0);
        let (o, d, l) = (
            origin.as_dvec3(),
            dir.as_dvec3().normalize(),
            light.as_dvec3(),
        );
        let air = |t: f64| airlight_to(f64::from(beta), o, d, l, t);
        let lit = air(a) + (air(t_end) - air(b));
        let unshadowed = air(t_end);
        for c in 0..3 {
            let want = f64::from(sc.light.intensity[c]) * lit;
            let e = rel_err(f64::from(got[c]), want);
            assert!(e < 1e-6, "channel {c}: {} vs {want} ({e:e})", got[c]);
        }
        println!(
            "square occluder: shadow [{a:.4}, {b:.4}], lit fraction {:.4} of the airlight",
            lit / unshadowed
        );
        assert!(
            lit < 0.9 * unshadowed,
            "the shadow must matter for this test"
        );
    }
}

/// The nearest hit over all triangles by a different algorithm: the plane hit, then an
/// inside test by the signs of the edge functions.
fn brute_first_hit(tris: &[[Vec3; 3]], o: Vec3, d: Vec3, t_max: f64) -> Option<f64> {
    let (o, d) = (o.as_dvec3(), d.as_dvec3().normalize());
    let mut best: Option<f64> = None;
    for t in tris {
        let [a, b, c] = t.map(|v| v.as_dvec3());
        let n = (b - a).cross(c - a);
        let den = n.dot(d);
        if den == 0.0 {
            continue;
        }
        let t = n.dot(a - o) / den;
        if !(t > 0.0 && t <= t_max) {
            continue;
        }
        let p = o + t * d;
        let e = [
            (b - a).cross(p - a).dot(n),
            (c - b).cross(p - b).dot(n),
            (a - c).cross(p - c).dot(n),
        ];
        if e.iter().all(|&x| x >= 0.0) && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    }
    best
}

#[test]
fn bvh_first_hit_equals_brute_force() {
    let mut tris = world(&Mesh::uv_sphere(Vec3::new(1.0, 1.0, 0.0), 1.0, 24, 12));
    tris.extend(world(&Mesh::cuboid(
        Vec3::new(-3.0, 0.0, -1.0),
        Vec3::new(-1.5, 2.0, 1.0),
    )));
    tris.extend(world(&Mesh::crown(Vec3::new(0.0, 0.0, 3.0), 1.2, 1.5, 9)));
    tris.extend(ground(8.0));
    let bvh = Bvh::new(&tris);
    assert_eq!(bvh.len(), tris.len());
    let mut rng = Rng::new(11);
    let (mut hits, n) = (0, 3000);
    for r in 0..n {
        let o = rng.in_box(5.0) + Vec3::Y * 2.0;
        let d = rng.unit();
        let t_max = if r % 3 == 0 {
            rng.range(0.5, 6.0)
        } else {
            40.0
        };
        let fast = bvh.first_hit(o, d, t_max);
        let brute = brute_first_hit(&tris, o, d, f64::from(t_max));
        match (fast, brute) {
            (None, None) => {}
            (Some(a), Some(b)) => {
                assert!(
                    (f64::from(a) - b).abs() <= 1e-5 * b.max(1.0),
                    "ray {o} {d}: BVH {a} vs brute force {b}"
                );
                hits += 1;
            }
            _ => panic!("ray {o} {d} (t_max {t_max}): BVH {fast:?} vs brute force {brute:?}"),
        }
    }
    println!("first_hit: {hits}/{n} rays hit");
    assert!(hits * 4 > n, "too few hits ({hits}) for a meaningful test");
    assert_eq!(Bvh::new(&[]).first_hit(Vec3::ZERO, Vec3::X, 1.0), None);
}

#[test]
fn any_thread_count_gives_the_same_bits() {
    let sc = sphere_over_ground(16, 8);
    let (w, h) = (48, 32);
    let one = render_inscatter(
        &sc,
        w,
        h,
        &ReferenceOptions {
            rel_tol: 1e-6,
            threads: 1,
        },
    )
    .unwrap();
    let two = render_inscatter(
        &sc,
        w,
        h,
        &ReferenceOptions {
            rel_tol: 1e-6,
            threads: 2,
        },
    )
    .unwrap();
    let bits = |img: &crepuscular::reference::InscatterImage| -> Vec<u32> {
        img.inscatter
            .iter()
            .flat_map(|v| v.to_array())
            .chain(img.ray_length.iter().copied())
            .map(f32::to_bits)
            .collect()
    };
    assert_eq!(bits(&one), bits(&two));
    // The image must show a shadow: some pixels well below their unshadowed airlight.
    let mut darkened = 0;
    for j in 0..h {
        for i in 0..w {
            let (o, d, _) = sc.camera.ray(i, j, w, h);
            let k = (j * w + i) as usize;
            let t = f64::from(one.ray_length[k]);
            let full = f64::from(sc.light.intensity.x)
                * airlight_to(
                    f64::from(sc.medium.beta),
                    o.as_dvec3(),
                    d.as_dvec3(),
                    sc.light.position.as_dvec3(),
                    t,
                );
            let got = f64::from(one.inscatter[k].x);
            assert!(
                got <= full * (1.0 + 1e-5),
                "({i}, {j}): {got} > unshadowed {full}"
            );
            darkened += usize::from(got < 0.9 * full);
        }
    }
    println!(
        "thread invariance: {darkened}/{} pixels in partial shadow",
        w * h
    );
    assert!(darkened > 20, "no visible shadow ({darkened} pixels)");
}

#[test]
fn shadowed_pixels_are_the_airlight_over_their_lit_parts() {
    // The whole pipeline (BVH hits, BVH shadow query, quadrature) against the brute-force ray
    // caster, the brute-force shadowed_intervals and differences of the analytic airlight.
    let sc = sphere_over_ground(16, 8);
    let (w, h) = (48, 32);
    let img = render_inscatter(&sc, w, h, &tight()).unwrap();
    let beta = f64::from(sc.medium.beta);
    let l = sc.light.position.as_dvec3();
    let (mut worst, mut partial) = (0.0f64, 0);
    for j in 0..h {
        for i in 0..w {
            let (o, d, t_far) = sc.camera.ray(i, j, w, h);
            let t_end =
                brute_first_hit(&sc.triangles, o, d, f64::from(t_far)).unwrap_or(f64::from(t_far));
            let k = (j * w + i) as usize;
            assert!(rel_err(f64::from(img.ray_length[k]), t_end) < 1e-6);
            let (o64, d64) = (o.as_dvec3(), d.as_dvec3().normalize());
            let air = |t: f64| airlight_to(beta, o64, d64, l, t);
            let iv = shadowed_intervals(sc.light.position, &sc.triangles, o, d, t_end);
            let (mut lit, mut x) = (0.0, 0.0);
            for &(a, b) in &iv {
                lit += air(a) - air(x);
                x = b;
            }
            lit += air(t_end) - air(x);
            let full = air(t_end);
            partial += usize::from(!iv.is_empty() && lit > 0.01 * full);
            let got = f64::from(img.inscatter[k].x) / f64::from(sc.light.intensity.x);
            // Relative to the pixel, plus the cancellation of the airlight differences.
            let e = (got - lit).abs() / (lit + 1e-9 * full);
            worst = worst.max(e);
            assert!(
                e < 1e-6,
                "({i}, {j}): {got} vs {lit} (unshadowed {full}), {iv:?}"
            );
        }
    }
    println!("shadowed pixels: {partial} partly lit, worst relative error {worst:.2e}");
    assert!(partial > 50, "too few partly shadowed pixels ({partial})");
}

#[test]
fn invalid_input_is_an_error() {
    let good = sphere_over_ground(8, 4);
    let opts = ReferenceOptions::default();
    assert_eq!(opts.rel_tol, 1e-6);
    assert_eq!(opts.threads, 0);
    assert!(render_inscatter(&good, 4, 3, &opts).is_ok());
    for (w, h) in [(0, 3), (4, 0), (16385, 1), (1, 16385)] {
        assert!(
            matches!(
                render_inscatter(&good, w, h, &opts),
                Err(crepuscular::Error::InvalidSize(_))
            ),
            "{w}×{h}"
        );
    }
    let mut bad: Vec<VolumetricScene> = Vec::new();
    let mut s = good.clone();
    s.medium.beta = f32::NAN;
    bad.push(s);
    let mut s = good.clone();
    s.medium.beta = -0.1;
    bad.push(s);
    let mut s = good.clone();
    s.medium.beta = f32::INFINITY;
    bad.push(s);
    let mut s = good.clone();
    s.light.intensity = Vec3::new(1.0, -1.0, 1.0);
    bad.push(s);
    let mut s = good.clone();
    s.light.intensity = Vec3::new(1.0, f32::INFINITY, 1.0);
    bad.push(s);
    let mut s = good.clone();
    s.light.position = Vec3::new(0.0, f32::NAN, 0.0);
    bad.push(s);
    let mut s = good.clone();
    s.triangles[3][1].z = f32::INFINITY;
    bad.push(s);
    let mut s = good.clone();
    s.camera.far = s.camera.near;
    bad.push(s);
    for (k, s) in bad.iter().enumerate() {
        assert!(s.validate().is_err(), "case {k}");
        assert!(
            matches!(
                render_inscatter(s, 4, 3, &opts),
                Err(crepuscular::Error::InvalidArgument { .. })
            ),
            "case {k}"
        );
    }
    for rel_tol in [0.0, -1e-6, f64::NAN, 1.0, 1e-20] {
        let o = ReferenceOptions {
            rel_tol,
            threads: 1,
        };
        assert!(
            render_inscatter(&good, 4, 3, &o).is_err(),
            "rel_tol {rel_tol}"
        );
    }
    // The free functions return empty or zero results for degenerate rays instead of NaN.
    let bvh = Bvh::new(&good.triangles);
    assert!(
        shadowed_intervals(
            good.light.position,
            &good.triangles,
            Vec3::ZERO,
            Vec3::ZERO,
            5.0
        )
        .is_empty()
    );
    assert!(bvh.first_hit(Vec3::ZERO, Vec3::ZERO, 5.0).is_none());
    let (c, t) = inscatter_along_ray(&good, &bvh, Vec3::NAN, Vec3::X, 5.0, 1e-6);
    assert_eq!((c, t), (Vec3::ZERO, 0.0));
}

#[test]
fn extreme_parameters_give_finite_values() {
    let sphere = |c: Vec3, r: f32| world(&Mesh::uv_sphere(c, r, 16, 8));
    let with_ground = |mut t: Vec<[Vec3; 3]>| {
        t.extend(ground(10.0));
        t
    };
    let cam = camera(Vec3::new(0.0, 2.0, 7.0), Vec3::new(0.0, 0.8, 0.0));
    let centre = Vec3::new(0.0, 1.0, 0.0);
    let inside_box = camera(Vec3::new(0.3, 0.2, 1.0), Vec3::new(0.0, 0.0, -1.0));
    let cube = world(&Mesh::cuboid(Vec3::splat(-3.0), Vec3::splat(3.0)));
    let cases: Vec<(&str, VolumetricScene)> = vec![
        (
            "beta 0",
            scene(
                cam,
                Vec3::new(2.0, 4.0, 1.0),
                0.0,
                with_ground(sphere(centre, 1.0)),
            ),
        ),
        (
            "beta 50",
            scene(
                cam,
                Vec3::new(0.2, 2.1, 6.8),
                50.0,
                with_ground(sphere(centre, 1.0)),
            ),
        ),
        (
            "light in sphere",
            scene(cam, centre + 0.2, 0.3, with_ground(sphere(centre, 1.0))),
        ),
        (
            "light on ground plane",
            scene(
                cam,
                Vec3::new(3.0, 0.0, -2.0),
                0.3,
                with_ground(sphere(centre, 1.0)),
            ),
        ),
        (
            "camera in box, light outside",
            scene(inside_box, Vec3::new(0.0, 10.0, 0.0), 0.3, cube.clone()),
        ),
        (
            "camera and light in box",
            scene(inside_box, Vec3::new(-1.0, 2.0, 0.5), 0.3, cube.clone()),
        ),
    ];
    let (w, h) = (24, 16);
    for (name, sc) in &cases {
        let img = render_inscatter(sc, w, h, &ReferenceOptions::default()).unwrap();
        for (k, (c, t)) in img.inscatter.iter().zip(&img.ray_length).enumerate() {
            assert!(
                c.is_finite() && c.min_element() >= 0.0 && t.is_finite() && *t > 0.0,
                "{name}, pixel {k}: inscatter {c}, ray length {t}"
            );
        }
        let max = img.inscatter.iter().map(|c| c.x).fold(0.0f32, f32::max);
        println!("{name}: max inscatter {max:e}");
        match *name {
            "beta 0" => assert_eq!(max, 0.0, "{name}"),
            // Every point the rays reach is shadowed (up to rounding at shared edges).
            "light in sphere" | "camera in box, light outside" => assert!(max < 1e-9, "{name}"),
            "camera and light in box" => {
                // Nothing shadows inside the box: the analytic airlight up to each ray's end.
                for j in 0..h {
                    for i in 0..w {
                        let (o, d, _) = sc.camera.ray(i, j, w, h);
                        let k = (j * w + i) as usize;
                        let t = f64::from(img.ray_length[k]);
                        let want = f64::from(sc.light.intensity.x)
                            * airlight_to(
                                0.3,
                                o.as_dvec3(),
                                d.as_dvec3(),
                                sc.light.position.as_dvec3(),
                                t,
                            );
                        let e = rel_err(f64::from(img.inscatter[k].x), want);
                        assert!(e < 1e-5, "{name} ({i}, {j}): {e:e}");
                    }
                }
            }
            _ => assert!(max > 0.0, "{name}: all black"),
        }
    }
}

/// The timing the error reports rely on: 128×128 of a 32×16 UV sphere over a ground quad.
#[test]
fn timing_of_a_small_render() {
    let sc = sphere_over_ground(32, 16);
    let options = ReferenceOptions::default();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let start = Instant::now();
    let img = render_inscatter(&sc, 128, 128, &options).unwrap();
    let secs = start.elapsed().as_secs_f64();
    assert!(img.inscatter.iter().all(|c| c.is_finite()));
    println!(
        "render_inscatter: 128×128, {} triangles, rel_tol {:e}, {threads} threads: {secs:.3} s \
         (≈ {:.1} s for 512×512)",
        sc.triangles.len(),
        options.rel_tol,
        16.0 * secs
    );
}

/// The size of the error reports: 512×512 of a 64×32 UV sphere (3968 triangles) and a crown
/// over a ground quad. Slow: `cargo test --release --test reference_volumetric -- --ignored
/// --nocapture`.
#[test]
#[ignore]
fn timing_of_a_report_sized_render() {
    let mut sc = sphere_over_ground(64, 32);
    sc.triangles
        .extend(world(&Mesh::crown(Vec3::new(-2.0, 0.0, 1.0), 1.0, 0.8, 24)));
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let start = Instant::now();
    let img = render_inscatter(&sc, 512, 512, &ReferenceOptions::default()).unwrap();
    let secs = start.elapsed().as_secs_f64();
    assert!(img.inscatter.iter().all(|c| c.is_finite()));
    println!(
        "render_inscatter: 512×512, {} triangles, {threads} threads: {secs:.2} s",
        sc.triangles.len()
    );
}
