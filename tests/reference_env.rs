//! The image-based-lighting ground truth (`reference::render_env_radiance`, `env_radiance_at`,
//! `EnvIntegrator`) against answers that do not come from it: furnaces whose value is known in
//! closed form, an independent brute-force (uniform hemisphere) estimate of ambient occlusion,
//! hand-computed irradiance from one bright texel with and without a box's hard shadow
//! (projected solid angles by Lambert's polygon formula), the agreement of its three
//! estimators (MIS, environment only, BRDF only) within their measured noise, determinism,
//! errors and degenerate maps.

use crepuscular::envmap::EnvironmentMap;
use crepuscular::reference::{
    Bvh, EnvImage, EnvIntegrator, EnvObject, EnvReferenceOptions, EnvScene, EnvStrategy,
    env_radiance_at, render_env_radiance,
};
use crepuscular::scene::{Camera, Material, Mesh};
use glam::{DVec3, Mat3, Mat4, Vec3};
use std::f64::consts::PI;
use std::time::Instant;

/// The map's +z at the world's +y (a y-up world).
fn y_up() -> Mat3 {
    Mat3::from_rotation_x(-std::f32::consts::FRAC_PI_2)
}

fn camera(eye: Vec3, target: Vec3) -> Camera {
    Camera {
        eye,
        target,
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.1,
        far: 200.0,
    }
}

fn floor(half: f32) -> Vec<[Vec3; 3]> {
    Mesh::quad(Vec3::ZERO, Vec3::Y, half).world_triangles(&Mat4::IDENTITY)
}

fn cuboid(min: Vec3, max: Vec3) -> Vec<[Vec3; 3]> {
    Mesh::cuboid(min, max).world_triangles(&Mat4::IDENTITY)
}

fn lambert(albedo: f32) -> Material {
    Material::Lambert {
        albedo: Vec3::splat(albedo),
    }
}

fn object(triangles: Vec<[Vec3; 3]>, material: Material) -> EnvObject {
    EnvObject {
        triangles,
        normals: Vec::new(),
        material,
    }
}

fn scene(environment: EnvironmentMap, objects: Vec<EnvObject>) -> EnvScene {
    EnvScene {
        camera: camera(Vec3::new(0.0, 3.0, 4.0), Vec3::ZERO),
        environment,
        to_world: y_up(),
        objects,
    }
}

fn options(samples: u32) -> EnvReferenceOptions {
    EnvReferenceOptions {
        samples,
        ..Default::default()
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-30)
}

fn lum(c: Vec3) -> f64 {
    f64::from(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z)
}

/// ∫ max(0, n·ω) dω over the directions from `p` through the convex polygon `poly` (wholly
/// above p's tangent plane): Lambert's formula, ½·Σ_edges θ_k·n·ĝ_k, with θ_k the angle an edge
/// subtends and ĝ_k the unit normal of the plane through p and the edge.
fn projected_solid_angle(p: DVec3, n: DVec3, poly: &[DVec3]) -> f64 {
    let mut sum = 0.0;
    for k in 0..poly.len() {
        let a = (poly[k] - p).normalize();
        let b = (poly[(k + 1) % poly.len()] - p).normalize();
        let g = a.cross(b);
        if g.length() > 0.0 {
            sum += a.dot(b).clamp(-1.0, 1.0).acos() * n.dot(g.normalize());
        }
    }
    0.5 * sum.abs()
}

/// The projected solid angle of an axis-aligned box seen from `p`: the sum over the faces that
/// face p (their projections tile the box's silhouette).
fn box_projected_solid_angle(p: DVec3, n: DVec3, min: Vec3, max: Vec3) -> f64 {
    let (lo, hi) = (min.as_dvec3(), max.as_dvec3());
    let corner = |x: bool, y: bool, z: bool| {
        DVec3::new(
            if x { hi.x } else { lo.x },
            if y { hi.y } else { lo.y },
            if z { hi.z } else { lo.z },
        )
    };
    let mut total = 0.0;
    for axis in 0..3 {
        for high in [false, true] {
            let face: Vec<DVec3> = [(false, false), (true, false), (true, true), (false, true)]
                .iter()
                .map(|&(s, t)| {
                    let mut c = [false; 3];
                    c[axis] = high;
                    c[(axis + 1) % 3] = s;
                    c[(axis + 2) % 3] = t;
                    corner(c[0], c[1], c[2])
                })
                .collect();
            let mut normal = DVec3::ZERO;
            normal[axis] = if high { 1.0 } else { -1.0 };
            if normal.dot(face[0] - p) < 0.0 {
                total += projected_solid_angle(p, n, &face);
            }
        }
    }
    total
}

/// Mean and standard error of `k` independent estimates.
fn mean_and_error(values: &[Vec3]) -> (f64, f64) {
    let k = values.len() as f64;
    let lums: Vec<f64> = values.iter().map(|&v| lum(v)).collect();
    let mean = lums.iter().sum::<f64>() / k;
    let var = lums.iter().map(|l| (l - mean).powi(2)).sum::<f64>() / (k - 1.0);
    (mean, (var / k).sqrt())
}

#[test]
fn furnaces_reflect_what_the_brdf_promises() {
    // (1) An open Lambert plane under a constant map: the upper hemisphere sees L everywhere,
    // so L_o = albedo·L at every pixel.
    let l_env = Vec3::new(1.0, 2.0, 0.5);
    let albedo = Vec3::new(0.8, 0.5, 0.2);
    let s = scene(
        EnvironmentMap::constant(16, 8, l_env),
        vec![object(floor(60.0), Material::Lambert { albedo })],
    );
    let image = render_env_radiance(&s, 32, 24, &options(1024)).unwrap();
    assert!(image.hit.iter().all(|&h| h), "every pixel sees the plane");
    let want = albedo * l_env;
    let mut worst = 0.0f64;
    for &got in &image.radiance {
        for c in 0..3 {
            worst = worst.max(rel(f64::from(got[c]), f64::from(want[c])));
        }
    }
    println!("Lambert furnace: worst relative error {worst:.2e} over 32×24 pixels");
    assert!(worst < 0.01, "{worst}");

    // Energy-normalised Phong seen along the normal reflects exactly `specular`:
    // ∫ (e + 2)/(2π)·cos^e θ·cos θ dω = 1. A mirror-like GGX with F ≡ 1 reflects almost all.
    let bvh = Bvh::new(&s.all_triangles());
    let (p, n) = (Vec3::new(0.3, 0.0, -0.2), Vec3::Y);
    for (material, want, tol) in [
        (
            Material::Phong {
                albedo: Vec3::ZERO,
                specular: Vec3::splat(0.7),
                exponent: 50.0,
            },
            0.7,
            0.01,
        ),
        (
            Material::Phong {
                albedo: Vec3::splat(0.2),
                specular: Vec3::splat(0.6),
                exponent: 2000.0,
            },
            0.8,
            0.01,
        ),
        (
            Material::Ggx {
                albedo: Vec3::ZERO,
                f0: Vec3::ONE,
                roughness: 0.02,
            },
            1.0,
            0.01,
        ),
    ] {
        let got = env_radiance_at(&s, &bvh, p, n, n, &material, 1024, 7);
        let err = rel(f64::from(got.y), want * f64::from(l_env.y));
        println!("{material:?}: {got} (relative error {err:.1e})");
        assert!(err < tol, "{material:?}: {got}");
    }
}

#[test]
fn ambient_occlusion_at_the_foot_of_a_wall_matches_brute_force() {
    // (2) A tall wall (front face at z = 0.2) on a floor, a constant map of radiance 1: a floor
    // point at distance d from the wall sees the sky except the wall's front rectangle.
    let (wall_min, wall_max) = (Vec3::new(-3.0, 0.0, -0.2), Vec3::new(3.0, 4.0, 0.2));
    let albedo = 0.6;
    let s = scene(
        EnvironmentMap::constant(32, 16, Vec3::ONE),
        vec![
            object(floor(20.0), lambert(albedo)),
            object(cuboid(wall_min, wall_max), lambert(albedo)),
        ],
    );
    let bvh = Bvh::new(&s.all_triangles());
    let eps = s.shadow_epsilon() as f32;
    let mut rng = 0x1234_5678u64;
    let mut uniform = || {
        rng = rng
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((rng >> 40) as f64 + 0.5) / (1u64 << 24) as f64
    };
    for d in [0.05f32, 0.4, 1.5] {
        let p = Vec3::new(0.4, 0.0, wall_max.z + d);
        let n = Vec3::Y;
        let wo = Vec3::new(0.0, 1.0, 1.0).normalize();
        let mis = f64::from(env_radiance_at(&s, &bvh, p, n, wo, &lambert(albedo), 4096, 99).x);
        // Brute force: uniform hemisphere directions, L_o ≈ mean of 2π·(ρ/π)·cos θ·V.
        let count = 400_000;
        let mut sum = 0.0;
        for _ in 0..count {
            let z = uniform();
            let phi = 2.0 * PI * uniform();
            let r = (1.0 - z * z).max(0.0).sqrt();
            let w = Vec3::new((r * phi.cos()) as f32, z as f32, (r * phi.sin()) as f32);
            if bvh.first_hit(p + eps * n, w, f32::INFINITY).is_none() {
                sum += 2.0 * albedo as f64 * z;
            }
        }
        let brute = sum / count as f64;
        // Exact: the wall's front face is the only part of the box p sees.
        let front = [
            DVec3::new(-3.0, 0.0, 0.2),
            DVec3::new(3.0, 0.0, 0.2),
            DVec3::new(3.0, 4.0, 0.2),
            DVec3::new(-3.0, 4.0, 0.2),
        ];
        let exact =
            albedo as f64 * (1.0 - projected_solid_angle(p.as_dvec3(), DVec3::Y, &front) / PI);
        println!("d = {d}: MIS {mis:.5}, brute force {brute:.5}, Lambert's formula {exact:.5}");
        assert!(rel(mis, brute) < 0.02, "d = {d}: {mis} vs {brute}");
        assert!(rel(mis, exact) < 0.01, "d = {d}: {mis} vs {exact}");
    }
}

#[test]
fn one_bright_texel_casts_a_hard_shadow_of_the_hand_computed_depth() {
    // (3) A 64×32 map of radiance c with one texel of radiance L_s, a box on a floor. With n the
    // map's z, the texel (row y, θ ∈ [θ0, θ1]) gives irradiance
    // E = L_s·(2π/w)·∫ cos θ sin θ dθ = L_s·(2π/w)·(sin²θ1 − sin²θ0)/2.
    let (w, h) = (64u32, 32u32);
    let (sx, sy) = (10u32, 8u32);
    let (c, l_sun) = (0.05f32, 2000.0f32);
    let mut texels = vec![Vec3::splat(c); (w * h) as usize];
    texels[(sy * w + sx) as usize] = Vec3::splat(l_sun);
    let map = EnvironmentMap::new(w, h, texels).unwrap();
    let (box_min, box_max) = (Vec3::new(-0.5, 0.0, -0.5), Vec3::new(0.5, 2.0, 0.5));
    let albedo = 0.7;
    let s = scene(
        map,
        vec![
            object(floor(30.0), lambert(albedo)),
            object(cuboid(box_min, box_max), lambert(albedo)),
        ],
    );
    let bvh = Bvh::new(&s.all_triangles());
    let (theta0, theta1) = (
        PI * f64::from(sy) / f64::from(h),
        PI * f64::from(sy + 1) / f64::from(h),
    );
    let texel_cos_solid_angle =
        2.0 * PI / f64::from(w) * 0.5 * (theta1.sin().powi(2) - theta0.sin().powi(2));
    // Directions across the sun texel (edges included), in the world.
    let texel_dir = |fx: f64, fy: f64| {
        let phi = 2.0 * PI * (f64::from(sx) + fx) / f64::from(w);
        let theta = theta0 + fy * (theta1 - theta0);
        let m = Vec3::new(
            (theta.sin() * phi.cos()) as f32,
            (theta.sin() * phi.sin()) as f32,
            theta.cos() as f32,
        );
        y_up() * m
    };
    let sun = texel_dir(0.5, 0.5);
    let away = -Vec3::new(sun.x, 0.0, sun.z).normalize();
    let n = Vec3::Y;
    let wo = Vec3::new(0.2, 1.0, 0.5).normalize();
    let blocked_fraction = |p: Vec3| {
        let mut blocked = 0;
        for a in 0..=8 {
            for b in 0..=8 {
                let d = texel_dir(a as f64 / 8.0, b as f64 / 8.0);
                blocked += bvh.first_hit(p + 1e-4 * n, d, f32::INFINITY).is_some() as u32;
            }
        }
        f64::from(blocked) / 81.0
    };
    let mut lit_values = Vec::new();
    let mut shadow_values = Vec::new();
    for (p, in_shadow) in [
        (0.9 * away, true),
        (1.5 * away, true),
        (-2.5 * away, false),
        (Vec3::new(3.0, 0.0, 3.5), false),
        (Vec3::new(-4.0, 0.0, 1.0), false),
    ] {
        // The set-up itself: the whole texel is hidden (or seen) from p.
        assert_eq!(
            blocked_fraction(p),
            if in_shadow { 1.0 } else { 0.0 },
            "{p}"
        );
        let p64 = p.as_dvec3();
        let box_part = box_projected_solid_angle(p64, DVec3::Y, box_min, box_max);
        let exact = if in_shadow {
            // The sun texel lies inside the box's silhouette: only the rest of the sky is seen.
            albedo as f64 / PI * f64::from(c) * (PI - box_part)
        } else {
            albedo as f64 / PI
                * (f64::from(l_sun) * texel_cos_solid_angle
                    + f64::from(c) * (PI - texel_cos_solid_angle - box_part))
        };
        let got = f64::from(env_radiance_at(&s, &bvh, p, n, wo, &lambert(albedo), 4096, 3).x);
        println!(
            "{} at {p}: {got:.5}, hand-computed {exact:.5}",
            if in_shadow { "shadow" } else { "lit" }
        );
        assert!(rel(got, exact) < 0.01, "{p}: {got} vs {exact}");
        if in_shadow {
            shadow_values.push(got);
        } else {
            lit_values.push(got);
        }
    }
    let darkest_lit = lit_values.iter().copied().fold(f64::INFINITY, f64::min);
    for v in shadow_values {
        assert!(v < 0.02 * darkest_lit, "{v} vs {darkest_lit}");
    }
}

#[test]
fn mis_and_each_strategy_alone_agree_within_their_noise() {
    // (4) A floor point whose mirror direction r (45° up, towards +x) grazes the top edge of a
    // box (edge at 44.4°): a small sun centred on r is partly hidden, so visibility matters.
    let (box_min, box_max) = (Vec3::new(1.0, 0.0, -1.0), Vec3::new(2.0, 0.98, 1.0));
    let p = Vec3::ZERO;
    let n = Vec3::Y;
    let wo = Vec3::new(-1.0, 1.0, 0.0).normalize();
    let r = Vec3::new(1.0, 1.0, 0.0).normalize();
    let r_map = y_up().transpose() * r;
    let cos_sun = 2f32.to_radians().cos();
    let sun_map = EnvironmentMap::from_fn(512, 256, move |d| {
        if d.dot(r_map) >= cos_sun {
            Vec3::new(200.0, 180.0, 150.0)
        } else {
            Vec3::splat(0.2) + Vec3::new(0.1, 0.2, 0.4) * d.z.max(0.0)
        }
    });
    let sky = EnvironmentMap::sky(256, 128, Vec3::new(0.3, -0.6, 0.75), 6.0, 40.0);
    let cases = [
        (
            "Phong e = 2000, small sun",
            Material::Phong {
                albedo: Vec3::splat(0.2),
                specular: Vec3::splat(0.6),
                exponent: 2000.0,
            },
            &sun_map,
        ),
        (
            "Phong e = 1, sky",
            Material::Phong {
                albedo: Vec3::splat(0.5),
                specular: Vec3::splat(0.4),
                exponent: 1.0,
            },
            &sky,
        ),
        (
            "GGX roughness 0.02, small sun",
            Material::Ggx {
                albedo: Vec3::splat(0.1),
                f0: Vec3::splat(0.9),
                roughness: 0.02,
            },
            &sun_map,
        ),
        (
            "GGX roughness 1, sky",
            Material::Ggx {
                albedo: Vec3::splat(0.5),
                f0: Vec3::splat(0.04),
                roughness: 1.0,
            },
            &sky,
        ),
    ];
    let batches = 24;
    for (name, material, map) in cases {
        let s = scene(
            map.clone(),
            vec![
                object(floor(30.0), lambert(0.5)),
                object(cuboid(box_min, box_max), lambert(0.5)),
            ],
        );
        let bvh = Bvh::new(&s.all_triangles());
        let mut results = Vec::new();
        for (strategy, samples) in [
            (EnvStrategy::Mis, 4096),
            (EnvStrategy::Brdf, 16384),
            (EnvStrategy::Environment, 65536),
        ] {
            let integrator = EnvIntegrator::new(&s, &bvh, strategy).unwrap();
            let values: Vec<Vec3> = (0..batches)
                .map(|k| integrator.radiance_at(p, n, wo, &material, samples, 1000 + k))
                .collect();
            results.push((strategy, mean_and_error(&values)));
        }
        let (_, (mis, mis_err)) = results[0];
        println!("{name}: {results:?}");
        assert!(
            mis_err < 0.01 * mis,
            "{name}: the MIS reference is too noisy"
        );
        for &(strategy, (mean, err)) in &results[1..] {
            let sigma = (err * err + mis_err * mis_err).sqrt();
            // Meaningful only if the noise is small next to the value.
            assert!(
                sigma < 0.1 * mis,
                "{name} {strategy:?}: noise {sigma} vs {mis}"
            );
            assert!(
                (mean - mis).abs() <= 4.0 * sigma + 1e-3 * mis,
                "{name} {strategy:?}: {mean} ± {err} vs MIS {mis} ± {mis_err}"
            );
        }
    }
}

fn boxes_on_a_plane(environment: EnvironmentMap) -> EnvScene {
    EnvScene {
        camera: camera(Vec3::new(0.5, 3.5, 6.0), Vec3::new(0.0, 0.6, 0.0)),
        environment,
        to_world: y_up(),
        objects: vec![
            object(floor(6.0), lambert(0.6)),
            object(
                cuboid(Vec3::new(-1.6, 0.0, -0.8), Vec3::new(-0.4, 1.2, 0.4)),
                Material::Phong {
                    albedo: Vec3::new(0.5, 0.2, 0.1),
                    specular: Vec3::splat(0.3),
                    exponent: 80.0,
                },
            ),
            object(
                cuboid(Vec3::new(0.3, 0.0, -0.3), Vec3::new(1.1, 2.0, 0.5)),
                Material::Ggx {
                    albedo: Vec3::new(0.1, 0.3, 0.6),
                    f0: Vec3::splat(0.04),
                    roughness: 0.3,
                },
            ),
            object(
                cuboid(Vec3::new(-0.2, 0.0, 1.0), Vec3::new(0.6, 0.5, 1.8)),
                Material::Ggx {
                    albedo: Vec3::ZERO,
                    f0: Vec3::new(0.95, 0.64, 0.54),
                    roughness: 0.05,
                },
            ),
        ],
    }
}

#[test]
fn images_are_deterministic_for_every_thread_count() {
    // (5) Bit-identical for 1, 2 and 3 threads; another seed gives another image.
    let s = boxes_on_a_plane(EnvironmentMap::sky(
        64,
        32,
        Vec3::new(0.4, -0.3, 0.8),
        5.0,
        30.0,
    ));
    let render = |threads, seed| {
        render_env_radiance(
            &s,
            32,
            24,
            &EnvReferenceOptions {
                samples: 32,
                threads,
                seed,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let one: EnvImage = render(1, 5);
    assert_eq!(one, render(2, 5));
    assert_eq!(one, render(3, 5));
    assert_ne!(one.radiance, render(2, 6).radiance);
    // Progress is reported once per row, up to the height, and changes nothing.
    let seen = std::sync::Mutex::new(Vec::new());
    let with_progress = crepuscular::reference::render_env_radiance_with_progress(
        &s,
        32,
        24,
        &EnvReferenceOptions {
            samples: 32,
            threads: 2,
            seed: 5,
            ..Default::default()
        },
        &|done| seen.lock().unwrap().push(done),
    )
    .unwrap();
    assert_eq!(with_progress, one);
    let mut seen = seen.into_inner().unwrap();
    seen.sort();
    assert_eq!(seen, (1..=24).collect::<Vec<u32>>());
    // The plane ends: the top rows see nothing, and are black.
    assert!(one.hit.iter().any(|&h| h) && one.hit.iter().any(|&h| !h));
    for (l, &hit) in one.radiance.iter().zip(&one.hit) {
        assert!(l.is_finite() && l.min_element() >= 0.0);
        if !hit {
            assert_eq!(*l, Vec3::ZERO);
        }
    }
}

#[test]
fn bad_scenes_and_options_are_errors() {
    let good = boxes_on_a_plane(EnvironmentMap::constant(8, 4, Vec3::ONE));
    assert!(good.validate().is_ok());
    let opts = options(4);
    let fails = |s: &EnvScene| render_env_radiance(s, 8, 6, &opts).is_err();
    let with = |f: &dyn Fn(&mut EnvScene)| {
        let mut s = good.clone();
        f(&mut s);
        s
    };
    assert!(fails(&with(
        &|s| s.to_world = Mat3::from_diagonal(Vec3::splat(2.0))
    )));
    assert!(fails(&with(
        &|s| s.to_world = Mat3::from_diagonal(Vec3::new(1.0, 1.0, -1.0))
    )));
    assert!(fails(&with(&|s| s.to_world.x_axis.x = f32::NAN)));
    assert!(fails(&with(&|s| s.camera.fov_y_deg = 0.0)));
    assert!(fails(&with(
        &|s| s.objects[0].triangles[0][1].x = f32::INFINITY
    )));
    assert!(fails(&with(&|s| {
        s.environment = EnvironmentMap::constant(4, 2, Vec3::splat(f32::INFINITY))
    })));
    // Shading normals: one triple per triangle (or none), finite.
    let flat_up = |s: &mut EnvScene| {
        let count = s.objects[0].triangles.len();
        s.objects[0].normals = vec![[Vec3::Y; 3]; count];
    };
    assert!(with(&flat_up).validate().is_ok());
    assert!(fails(&with(&|s| {
        flat_up(s);
        s.objects[0].normals.pop();
    })));
    assert!(fails(&with(&|s| {
        flat_up(s);
        s.objects[0].normals[0][2].y = f32::NAN;
    })));
    for material in [
        Material::Lambert {
            albedo: Vec3::splat(1.5),
        },
        Material::Lambert {
            albedo: Vec3::new(0.5, f32::NAN, 0.5),
        },
        Material::Phong {
            albedo: Vec3::ZERO,
            specular: Vec3::splat(0.5),
            exponent: -1.0,
        },
        Material::Phong {
            albedo: Vec3::ZERO,
            specular: Vec3::splat(-0.1),
            exponent: 10.0,
        },
        Material::Ggx {
            albedo: Vec3::ZERO,
            f0: Vec3::splat(0.04),
            roughness: 0.001,
        },
        Material::Ggx {
            albedo: Vec3::ZERO,
            f0: Vec3::splat(0.04),
            roughness: f32::NAN,
        },
    ] {
        assert!(material.validate().is_err(), "{material:?}");
        assert!(fails(&with(&|s| s.objects[1].material = material)));
    }
    // A rotation within 1e-3 is accepted.
    assert!(!fails(&with(&|s| s.to_world = y_up() * 1.0004)));
    assert!(render_env_radiance(&good, 0, 6, &opts).is_err());
    assert!(render_env_radiance(&good, 8, 20000, &opts).is_err());
    assert!(render_env_radiance(&good, 8, 6, &options(0)).is_err());
}

#[test]
fn degenerate_maps_and_grazing_views_give_finite_radiance() {
    let mut one_texel = vec![Vec3::ZERO; 64 * 32];
    one_texel[64 * 5 + 17] = Vec3::new(1e4, 5e3, 1e3);
    for (name, map, expect_zero) in [
        ("black", EnvironmentMap::constant(16, 8, Vec3::ZERO), true),
        (
            "one texel",
            EnvironmentMap::new(64, 32, one_texel).unwrap(),
            false,
        ),
        ("1×1", EnvironmentMap::constant(1, 1, Vec3::ONE), false),
    ] {
        let s = boxes_on_a_plane(map);
        for strategy in [
            EnvStrategy::Mis,
            EnvStrategy::Environment,
            EnvStrategy::Brdf,
        ] {
            let image = render_env_radiance(
                &s,
                16,
                12,
                &EnvReferenceOptions {
                    samples: 64,
                    strategy,
                    ..Default::default()
                },
            )
            .unwrap();
            assert!(
                image
                    .radiance
                    .iter()
                    .all(|l| l.is_finite() && l.min_element() >= 0.0),
                "{name} {strategy:?}"
            );
            if expect_zero {
                assert!(image.radiance.iter().all(|&l| l == Vec3::ZERO), "{name}");
            }
        }
    }
    // A 1×1 map is a constant one: an unshadowed floor point reflects albedo·L.
    let s = boxes_on_a_plane(EnvironmentMap::constant(1, 1, Vec3::ONE));
    let bvh = Bvh::new(&s.all_triangles());
    let far = Vec3::new(5.5, 0.0, -5.5);
    let got = env_radiance_at(&s, &bvh, far, Vec3::Y, Vec3::Y, &lambert(0.6), 1024, 1);
    assert!(rel(f64::from(got.x), 0.6) < 0.01, "{got}");

    // Grazing and back-facing views of sharp lobes: finite, and zero once n·ωo ≤ 0.
    let s = boxes_on_a_plane(EnvironmentMap::sky(
        64,
        32,
        Vec3::new(0.4, -0.3, 0.8),
        3.0,
        1e4,
    ));
    let bvh = Bvh::new(&s.all_triangles());
    for material in [
        Material::Ggx {
            albedo: Vec3::splat(0.3),
            f0: Vec3::ONE,
            roughness: 0.01,
        },
        Material::Phong {
            albedo: Vec3::ZERO,
            specular: Vec3::ONE,
            exponent: 1e6,
        },
    ] {
        for cos_o in [1e-7f32, 1e-30, 0.0, -0.1] {
            let wo = Vec3::new((1.0 - cos_o * cos_o).sqrt(), cos_o, 0.0);
            let got = env_radiance_at(&s, &bvh, far, Vec3::Y, wo, &material, 256, 2);
            assert!(
                got.is_finite() && got.min_element() >= 0.0,
                "{material:?} {cos_o}: {got}"
            );
            if cos_o <= 0.0 {
                assert_eq!(got, Vec3::ZERO);
            }
            let f = material.brdf(Vec3::Y, Vec3::new(-wo.x, wo.y, 0.0), wo);
            assert!(f.is_finite(), "{material:?} {cos_o}: {f}");
        }
    }
}

#[test]
fn brdfs_are_reciprocal_and_zero_below_the_surface() {
    let n = Vec3::Y;
    let materials = [
        Material::Lambert {
            albedo: Vec3::splat(0.5),
        },
        Material::Phong {
            albedo: Vec3::splat(0.3),
            specular: Vec3::splat(0.5),
            exponent: 20.0,
        },
        Material::Ggx {
            albedo: Vec3::splat(0.3),
            f0: Vec3::new(0.9, 0.5, 0.1),
            roughness: 0.4,
        },
    ];
    let dirs = [
        Vec3::new(0.3, 0.9, 0.1),
        Vec3::new(-0.6, 0.5, 0.4),
        Vec3::new(0.1, 0.2, -0.9),
    ]
    .map(Vec3::normalize);
    for m in materials {
        for a in dirs {
            for b in dirs {
                let (f, g) = (m.brdf(n, a, b), m.brdf(n, b, a));
                assert!((f - g).length() <= 1e-5 * f.length().max(1.0), "{m:?}");
                assert!(f.min_element() >= 0.0);
            }
            assert_eq!(m.brdf(n, Vec3::new(a.x, -a.y, a.z), a), Vec3::ZERO);
            assert_eq!(m.brdf(n, a, Vec3::new(a.x, -a.y, a.z)), Vec3::ZERO);
        }
    }
    // The GGX specular lobe peaks at the mirror direction with D = 1/(πα²) there.
    let m = Material::Ggx {
        albedo: Vec3::ZERO,
        f0: Vec3::ONE,
        roughness: 0.1,
    };
    let w = Vec3::Y;
    // α = 0.1² and, at normal incidence, V = ½/(1·1 + 1·1) = ¼ and F = 1.
    let expect = 1.0 / (PI * 1e-4) * 0.25;
    assert!(rel(f64::from(m.brdf(n, w, w).x), expect) < 1e-5);
}

/// The cost the brief asks about: 128×128 at 256 samples of boxes on a plane under a sky.
/// `cargo test --release --test reference_env -- --ignored --nocapture`
#[test]
#[ignore]
fn time_a_128_square_render() {
    let s = boxes_on_a_plane(EnvironmentMap::sky(
        512,
        256,
        Vec3::new(0.4, -0.3, 0.8),
        2.0,
        2000.0,
    ));
    let start = Instant::now();
    let image = render_env_radiance(&s, 128, 128, &options(256)).unwrap();
    let seconds = start.elapsed().as_secs_f64();
    let hits = image.hit.iter().filter(|&&h| h).count();
    println!(
        "128×128, 256 samples (MIS), {} threads, {hits} pixels hit: {seconds:.2} s; 512² ≈ {:.0} s",
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        16.0 * seconds
    );
}
