//! The cases of the stability sweep: the volumetric pass's (optically thin and thick media,
//! the light at the eye, behind the camera, on and by a view ray and inside geometry, grazing
//! views and lights, far planes, tiny and huge scenes, huge radiance, spotlights, a grazing sun
//! in a thick medium) and the
//! environment pass's (black, single-texel and tiny maps, 1×1 targets, sharp and rough lobes,
//! radiance beyond f16), each with its bound; and for both, extreme engine cameras
//! ([`engine_cameras`]: infinite reverse-Z, near 1e-4 with far 1e5 in both conventions, a
//! strong jitter, an off-axis frustum; and a camera inside an occluder, and in the spotlight's
//! frustum at its apex), whose references cast the engine camera's own rays.

use super::{Bound, Case, Caveat, EnvCase, Kind, VolCase, VolLight};
use crate::env::default_config;
use crate::scenes::env::{boxes, sphere_on_plane};
use crate::scenes::test_sphere_scene;
use crepuscular::env::EnvMethod;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::scene::{
    Camera, CameraMatrices, ConeFalloff, DepthConvention, DirectionalLight, Material, PointLight,
    SpotLight,
};
use crepuscular::volumetric::{HybridEdges, Method, VolumetricShadowConfig};
use glam::camera::rh::proj::directx as proj;
use glam::{Mat4, Vec2, Vec3};

/// The extreme engine cameras of both sweeps, built from a look-at `c` for square targets of
/// side `n`: (name, what is extreme, the camera). Each sees what `c` sees (same eye, view and
/// field of view) through another projection; the references cast the same rays.
fn engine_cameras(c: &Camera, n: u32) -> Vec<(&'static str, &'static str, CameraMatrices)> {
    let fov = c.fov_y_deg.to_radians();
    let standard = CameraMatrices::from_look_at(c, 1.0).expect("a valid camera");
    let new = |p: Mat4, depth, far| CameraMatrices::new(c.view(), p, depth, far).expect("valid");
    vec![
        (
            "reverse-Z, infinite far",
            "engine camera: infinite reverse-Z projection, rays ending at the look-at far",
            new(
                proj::perspective_infinite_reverse(fov, 1.0, c.near),
                DepthConvention::Reverse,
                Some(c.far),
            ),
        ),
        (
            "near 1e-4, far 1e5",
            "engine camera: standard depth, near 1e-4, far 1e5 (the view's depths within 1e-5 of 1 in f32)",
            new(
                proj::perspective(fov, 1.0, 1e-4, 1e5),
                DepthConvention::Standard,
                // A far 1e9 times the near: `CameraMatrices` takes the plane as at infinity.
                Some(1e5),
            ),
        ),
        (
            "near 1e-4, far 1e5, reverse-Z",
            "engine camera: reverse-Z, near 1e-4, far 1e5",
            new(
                proj::perspective(fov, 1.0, 1e5, 1e-4),
                DepthConvention::Reverse,
                Some(1e5),
            ),
        ),
        (
            "strong jitter",
            "engine camera: a TAA jitter of (3.5, −2.25) pixels, reverse-Z",
            new(
                proj::perspective(fov, 1.0, c.far, c.near),
                DepthConvention::Reverse,
                None,
            )
            .jittered(Vec2::new(3.5, -2.25), (n, n)),
        ),
        (
            "off-axis",
            "engine camera: an off-axis frustum (its centre at NDC (0.6, 0.4) of the look-at view)",
            standard.jittered(Vec2::new(-0.3 * n as f32, 0.2 * n as f32), (n, n)),
        ),
    ]
}

/// An engine camera at `eye` looking at `target`: infinite reverse-Z, near `near`, rays ending
/// at view depth `far`, 60° field of view, square targets.
fn engine_at(eye: Vec3, target: Vec3, near: f32, far: f32) -> CameraMatrices {
    let up = if (target - eye).normalize().y.abs() > 0.9 {
        Vec3::Z
    } else {
        Vec3::Y
    };
    CameraMatrices::new(
        glam::camera::rh::view::look_at_mat4(eye, target, up),
        proj::perspective_infinite_reverse(60f32.to_radians(), 1.0, near),
        DepthConvention::Reverse,
        Some(far),
    )
    .expect("a valid camera")
}

fn sphere_base(size_full: bool) -> VolCase {
    let (camera, meshes) = test_sphere_scene();
    VolCase {
        camera,
        light: VolLight::Point(PointLight {
            position: Vec3::new(2.0, 5.0, 1.0),
            intensity: Vec3::splat(40.0),
        }),
        beta: 0.05,
        meshes,
        receivers: Vec::new(),
        engine: None,
        config: VolumetricShadowConfig {
            shadow_map_size: if size_full { 1024 } else { 512 },
            f_prime_size: (512, 1024),
            ..Default::default()
        },
        method: Method::Hybrid { steps: 64 },
        cookie: None,
    }
}

/// An untextured spotlight whose apex is 10⁻³ from the eye, pointing along the view.
fn apex_spot(c: &VolCase) -> SpotLight {
    SpotLight {
        position: c.camera.eye + Vec3::new(1e-3, 0.0, 0.0),
        direction: c.camera.target - c.camera.eye,
        up: Vec3::Y,
        fov_deg: 30.0,
        intensity: Vec3::splat(60.0),
        falloff: None,
    }
}

fn point(c: &mut VolCase) -> &mut PointLight {
    match &mut c.light {
        VolLight::Point(p) => p,
        VolLight::Spot(_) | VolLight::Sun(_) => unreachable!(),
    }
}

/// The volumetric sweep: `full` at 64×64, else 20×20.
pub fn volumetric_cases(full: bool) -> Vec<Case> {
    let n = if full { 64 } else { 20 };
    let size = (n, n);
    let base = sphere_base(full);
    let with = |f: &dyn Fn(&mut VolCase)| {
        let mut c = base.clone();
        f(&mut c);
        Kind::Vol(Box::new(c))
    };
    let scaled = |k: f32| {
        with(&|c: &mut VolCase| {
            let m = Mat4::from_scale(Vec3::splat(k));
            c.camera.eye *= k;
            c.camera.target *= k;
            c.camera.near *= k;
            c.camera.far *= k;
            point(c).position *= k;
            c.beta /= k;
            for (_, t) in &mut c.meshes {
                *t = m * *t;
            }
        })
    };
    let cam = base.camera;
    // The centre pixel's ray (exactly, as the pass and the reference cast it).
    let (o, d, _) = cam.ray(n / 2, n / 2, n, n);
    let spot = SpotLight {
        position: Vec3::new(2.5, 5.0, 1.5),
        direction: Vec3::new(-2.5, -5.0, -1.5),
        up: Vec3::Z,
        fov_deg: 50.0,
        intensity: Vec3::splat(60.0),
        falloff: None,
    };
    let case = |name, extreme, bound, kind| Case {
        name,
        extreme,
        bound,
        size,
        caveat: None,
        kind,
    };
    let cases = vec![
        case(
            "baseline",
            "none: the sphere scene, β = 0.05 (for scale)",
            Bound::RelRmse(0.01),
            with(&|_| {}),
        ),
        case(
            "optically thin",
            "β = 1e-6 (optical depth ~1e-5)",
            Bound::RelRmse(0.01),
            with(&|c| c.beta = 1e-6),
        ),
        case(
            "thick",
            "β = 1 (optical depth ~8)",
            Bound::RelRmse(0.01),
            with(&|c| c.beta = 1.0),
        ),
        case(
            "optically thick",
            "β = 10 (optical depth ~80, in-scattering ~e⁻⁵⁰)",
            Bound::RelRmse(0.01),
            with(&|c| c.beta = 10.0),
        ),
        case(
            "light at the eye",
            "light 1e-3 from the eye (d → 0 at the ray origin)",
            Bound::RelRmse(0.01),
            with(&|c| point(c).position = c.camera.eye + Vec3::new(1e-3, 0.0, 0.0)),
        ),
        case(
            "γ → π: light behind the camera",
            "light on the view axis 4 behind the eye: the centre ray points away from it",
            Bound::RelRmse(0.01),
            with(&|c| {
                point(c).position =
                    c.camera.eye + 4.0 * (c.camera.eye - c.camera.target).normalize()
            }),
        ),
        case(
            "γ = 0: light straight ahead",
            "light on the centre pixel's ray 3 ahead, far plane 2: that ray points exactly at it",
            Bound::RelRmse(0.01),
            with(&|c| {
                point(c).position = o + 3.0 * d;
                c.camera.far = 2.0;
            }),
        ),
        case(
            "γ → 0 then π: ray by the light",
            "light 1e-2 off the centre pixel's ray, 3 ahead (γ ≈ 0 before it, ≈ π past it)",
            Bound::RelRmse(0.01),
            with(&|c| point(c).position = o + 3.0 * d + 1e-2 * c.camera.up),
        ),
        case(
            "γ → 0 then π: ray 1e-4 by the light",
            "light 1e-4 off the centre pixel's ray (in-scattering ∝ 1/distance: near-singular)",
            // One pixel is most of the mean here, so the rel RMSE is √pixels × its relative
            // error (2.9e-2 at 64², from a relative error of 6.8e-4): bound every pixel instead.
            Bound::MaxRel(0.01),
            with(&|c| point(c).position = o + 3.0 * d + 1e-4 * c.camera.up),
        ),
        case(
            "light inside the sphere",
            "light enclosed by geometry: the exact answer is 0",
            Bound::Leak(0.01),
            with(&|c| point(c).position = Vec3::new(0.0, 1.0, 0.0)),
        ),
        case(
            "grazing view",
            "eye 0.02 above the ground, looking along it",
            Bound::RelRmse(0.01),
            with(&|c| {
                c.camera.eye = Vec3::new(0.0, 0.02, 8.0);
                c.camera.target = Vec3::new(0.0, 0.02, 0.0);
                c.camera.near = 0.005;
            }),
        ),
        case(
            "grazing light",
            "light 0.01 above the ground plane, 4 from the sphere",
            Bound::RelRmse(0.01),
            with(&|c| point(c).position = Vec3::new(-4.0, 0.01, 0.0)),
        ),
        case(
            "far plane 1e5",
            "far = 1e5, near = 0.1 (depth precision)",
            Bound::RelRmse(0.01),
            with(&|c| c.camera.far = 1e5),
        ),
        case(
            "far plane 0.5",
            "far = 0.5: every ray ends at the far plane",
            Bound::RelRmse(0.01),
            with(&|c| c.camera.far = 0.5),
        ),
        case(
            "tiny scene (×1e-3)",
            "scene ×1e-3, β ×1e3",
            Bound::RelRmse(0.01),
            scaled(1e-3),
        ),
        case(
            "huge scene (×1e3)",
            "scene ×1e3, β ×1e-3",
            Bound::RelRmse(0.01),
            scaled(1e3),
        ),
        case(
            "huge radiance",
            "I = 1e9: in-scattering ~1e7, beyond f16 (the Rgba16Float composite clamps)",
            Bound::RelRmse(0.01),
            with(&|c| point(c).intensity = Vec3::splat(1e9)),
        ),
        case(
            "smallest tables",
            "16² shadow cube, 2×2 F′ table, 1 step",
            Bound::RelRmse(0.35),
            with(&|c| {
                c.config.shadow_map_size = 16;
                c.config.f_prime_size = (2, 2);
                c.method = Method::Hybrid { steps: 1 };
            }),
        ),
        Case {
            size: (1, 1),
            ..case(
                "1×1 target",
                "a 1×1 image (one ray, through the sphere's edge region)",
                Bound::RelRmse(0.01),
                with(&|_| {}),
            )
        },
        case(
            "spotlight, eye at the apex",
            "untextured spot whose apex is 1e-3 from the eye, pointing along the view",
            Bound::RelRmse(0.01),
            with(&|c| c.light = VolLight::Spot(apex_spot(c))),
        ),
        case(
            "spotlight, thick medium",
            "untextured spot from above, β = 2",
            Bound::RelRmse(0.01),
            with(&|c| {
                c.light = VolLight::Spot(spot);
                c.beta = 2.0;
            }),
        ),
        case(
            "spotlight, textured",
            "the spot from above projecting a 64² cookie (hard colour edges), marched with 64 lit steps",
            // Measured at 64²: 4.2e-4 (hybrid; 2.0e-3 before its lit stretches were cut at the
            // texel lines), 6.5e-4 (light volume).
            Bound::RelRmse(0.01),
            with(&|c| {
                c.light = VolLight::Spot(spot);
                c.cookie = Some(64);
            }),
        ),
        case(
            "spotlight, textured, eye at the apex",
            "the 64² cookie projected from an apex 1e-3 from the eye, pointing along the view: every ray starts at the frustum's tip",
            // Measured at 64²: 3.9e-3 (hybrid and light volume). The hybrid's equal lit steps
            // gave 0.744: the airlight is concentrated in the first 10⁻² of each ray, where the
            // direction from the apex sweeps the texture, and one step's midpoint stood for it;
            // the lit stretches are now cut at the texture's texel lines.
            Bound::RelRmse(0.01),
            with(&|c| {
                c.light = VolLight::Spot(apex_spot(c));
                c.cookie = Some(64);
            }),
        ),
        case(
            "spotlight, 2×2 texture",
            "the spot from above projecting the cookie at 2×2 texels (two texel-centre lines per axis, the rest edge-clamped)",
            Bound::RelRmse(0.01),
            with(&|c| {
                c.light = VolLight::Spot(spot);
                c.cookie = Some(2);
            }),
        ),
        case(
            "spotlight, near-step cone falloff",
            "cone falloff from 19.9° to 20° of the axis (a smoothstep 0.1° wide) inside a 50° frustum, marched with 64 lit steps",
            // The near-step edge aliased in the march as a hard cookie edge does (rel RMSE
            // 1.9e-2 at 64²) until the lit stretches were cut at the two cones: now 6.2e-4
            // (hybrid), 6.5e-4 (light volume).
            Bound::RelRmse(0.01),
            with(&|c| {
                c.light = VolLight::Spot(SpotLight {
                    falloff: Some(ConeFalloff {
                        inner_deg: 19.9,
                        outer_deg: 20.0,
                    }),
                    ..spot
                });
            }),
        ),
        case(
            "sun, grazing, thick medium",
            "directional light 3° above the horizon, β = 1, brute force 128 steps (the ground a receiver, not an occluder)",
            Bound::RelRmse(0.02),
            with(&|c| {
                c.light = VolLight::Sun(DirectionalLight {
                    direction: Vec3::new(1.0, -0.0524, 0.3),
                    irradiance: Vec3::splat(40.0),
                });
                c.beta = 1.0;
                c.method = Method::BruteForce { steps: 128 };
                c.receivers = c.meshes.split_off(1);
            }),
        ),
    ];
    let mut cases = cases;
    for (name, extreme, m) in engine_cameras(&cam, n) {
        if name == "near 1e-4, far 1e5" {
            // Measured rel RMSE 1.6e-2 (20² and 64²); the same planes in reverse-Z: 5e-4.
            cases.push(Case {
                caveat: Some(Caveat::Limit(
                    "standard depth with near 1e-4 resolves view depth z to about z²·6e-8/near in f32 (4 cm at z = 8): the ray lengths the pass reads are that coarse (reverse-Z, the next case, is not)",
                )),
                ..case(
                    name,
                    extreme,
                    Bound::RelRmse(0.03),
                    with(&|c| c.engine = Some(m)),
                )
            });
            continue;
        }
        cases.push(case(
            name,
            extreme,
            Bound::RelRmse(0.01),
            with(&|c| c.engine = Some(m)),
        ));
    }
    cases.push(case(
        "engine camera inside the sphere",
        "engine camera (infinite reverse-Z, near 1e-4) 0.5 inside the occluder, looking out: every ray ends in its shadow, the exact answer is 0",
        Bound::Leak(0.01),
        with(&|c| {
            c.engine = Some(engine_at(
                Vec3::new(0.0, 1.0, 0.5),
                Vec3::new(0.0, 1.0, 5.0),
                1e-4,
                100.0,
            ))
        }),
    ));
    cases.push(case(
        "engine camera at the spotlight's apex",
        "engine camera (infinite reverse-Z, near 1e-4) inside the spot's frustum, 1e-3 from its apex along its axis, looking along it",
        Bound::RelRmse(0.01),
        with(&|c| {
            let axis = spot.direction.normalize();
            c.light = VolLight::Spot(spot);
            c.engine = Some(engine_at(
                spot.position + 1e-3 * axis,
                spot.position + 2.0 * axis,
                1e-4,
                100.0,
            ));
        }),
    ));
    with_aprons(with_light_volume(cases))
}

/// `cases`, then each that runs the hybrid under a point light or a spotlight again with
/// `HybridEdges::Aprons` (named "aprons: …", held to the same bound).
fn with_aprons(cases: Vec<Case>) -> Vec<Case> {
    again(
        cases,
        "aprons",
        |v| matches!(v.method, Method::Hybrid { .. }) && !matches!(v.light, VolLight::Sun(_)),
        |v| v.config.hybrid_edges = HybridEdges::Aprons,
    )
}

/// `cases`, then each again with `Method::LightVolume` (named "light volume: …", held to the
/// same bound): the light volume must be as stable as the hybrid on every extreme case it
/// applies to (not a directional light, an error under it; textured and cone-falloff
/// spotlights included, through its per-ray table).
fn with_light_volume(cases: Vec<Case>) -> Vec<Case> {
    again(
        cases,
        "light volume",
        // Method::LightVolume is an error for a directional light (the light volume is built
        // for a light at a point).
        |v| !matches!(v.light, VolLight::Sun(_)),
        |v| v.method = Method::LightVolume,
    )
}

/// `cases`, then each volumetric case that `applies` to again, changed by `change` and named
/// "`prefix`: …".
fn again(
    cases: Vec<Case>,
    prefix: &str,
    applies: impl Fn(&VolCase) -> bool,
    change: impl Fn(&mut VolCase),
) -> Vec<Case> {
    let copies: Vec<Case> = cases
        .iter()
        .filter(|c| matches!(&c.kind, Kind::Vol(v) if applies(v)))
        .map(|c| {
            let mut copy = c.clone();
            copy.name = Box::leak(format!("{prefix}: {}", c.name).into_boxed_str());
            if let Kind::Vol(v) = &mut copy.kind {
                change(v);
            }
            copy
        })
        .collect();
    cases.into_iter().chain(copies).collect()
}

/// The reproducer of the SH diffuse lighting table's error on maps of a few texels.
fn sky() -> EnvironmentMap {
    EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0)
}

/// The environment sweep: `full` at 64×64, 256 reference samples; else 16×16, 128 samples.
pub fn env_cases(full: bool) -> Vec<Case> {
    let n = if full { 64 } else { 16 };
    let size = (n, n);
    let samples = if full { 256 } else { 128 };
    let base = EnvCase {
        scene: boxes(if full { 32 } else { 16 }),
        engine: None,
        env: sky(),
        config: default_config(),
        method: EnvMethod::ShVisibility,
        samples,
    };
    let with = |f: &dyn Fn(&mut EnvCase)| {
        let mut c = base.clone();
        f(&mut c);
        Kind::Env(Box::new(c))
    };
    let scaled = |k: f32| {
        with(&|c: &mut EnvCase| {
            let m = Mat4::from_scale(Vec3::splat(k));
            c.scene.camera.eye *= k;
            c.scene.camera.target *= k;
            c.scene.camera.near *= k;
            c.scene.camera.far *= k;
            for o in &mut c.scene.objects {
                o.transform = m * o.transform;
            }
        })
    };
    let single_texel = |value: f32| {
        let (w, h) = (64u32, 32u32);
        let mut texels = vec![Vec3::ZERO; (w * h) as usize];
        texels[(6 * w + 10) as usize] = Vec3::splat(value);
        EnvironmentMap::new(w, h, texels).unwrap()
    };
    let phong = |exponent| Material::Phong {
        albedo: Vec3::splat(0.1),
        specular: Vec3::splat(0.8),
        exponent,
    };
    let ggx = |roughness| Material::Ggx {
        albedo: Vec3::splat(0.1),
        f0: Vec3::splat(0.9),
        roughness,
    };
    let case = |name, extreme, bound, kind| Case {
        name,
        extreme,
        bound,
        size,
        caveat: None,
        kind,
    };
    let cam = base.scene.camera;
    let mut cases = vec![
        case(
            "baseline",
            "none: boxes under a sky, 64 directions, 4 bands (for scale)",
            Bound::RelRmse(0.16),
            with(&|_| {}),
        ),
        case(
            "black environment",
            "L ≡ 0: the exact answer is 0",
            Bound::MaxAbs(0.0),
            with(&|c| c.env = EnvironmentMap::constant(16, 8, Vec3::ZERO)),
        ),
        case(
            "constant environment",
            "constant 32×16 map of 2 (the 1×1 and 4×2 maps below are the same light)",
            Bound::RelRmse(0.16),
            with(&|c| c.env = EnvironmentMap::constant(32, 16, Vec3::splat(2.0))),
        ),
        case(
            "1×1 environment",
            "a 1×1 map (constant 2): one texel, one mip level",
            Bound::RelRmse(0.16),
            with(&|c| c.env = EnvironmentMap::constant(1, 1, Vec3::splat(2.0))),
        ),
        case(
            "4×2 environment",
            "a 4×2 map (constant 2)",
            Bound::RelRmse(0.16),
            with(&|c| c.env = EnvironmentMap::constant(4, 2, Vec3::splat(2.0))),
        ),
        case(
            "single bright texel",
            "one texel of 5000 in a black 64×32 map (a sun)",
            Bound::RelRmse(0.4),
            with(&|c| c.env = single_texel(5000.0)),
        ),
        case(
            "single texel, brute force",
            "the same map, the N-directional-lights baseline",
            Bound::RelRmse(0.05),
            with(&|c| {
                c.env = single_texel(5000.0);
                c.method = EnvMethod::BruteForce;
            }),
        ),
        case(
            "single texel, sun + SH",
            "the same map, the default method: every direction is in the sun cluster (8 of its maps per pixel)",
            Bound::RelRmse(0.1),
            with(&|c| {
                c.env = single_texel(5000.0);
                c.method = EnvMethod::SunAndSky;
            }),
        ),
        case(
            "sky, sun + SH",
            "the base sky (4° sun of 400), the default method",
            Bound::RelRmse(0.1),
            with(&|c| c.method = EnvMethod::SunAndSky),
        ),
        case(
            "huge sun, sun + SH",
            "a 4° sun of 1e6 (beyond f16) in the sky, the default method, Rgba32Float target",
            Bound::RelRmse(0.1),
            with(&|c| {
                c.env = EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 1e6);
                c.method = EnvMethod::SunAndSky;
            }),
        ),
        case(
            "huge radiance, diffuse",
            "constant map of 1e6 (beyond f16), Lambert, Rgba32Float target",
            Bound::RelRmse(0.16),
            with(&|c| c.env = EnvironmentMap::constant(32, 16, Vec3::splat(1e6))),
        ),
        Case {
            caveat: Some(Caveat::Limit(
                "an Rgba16Float target holds at most 65504 (the pass clamps there, never Inf)",
            )),
            ..case(
                "huge radiance into f16",
                "a texel of 1e30 near the pole, Rgba16Float target",
                Bound::RelRmse(1.05),
                with(&|c| {
                    let mut texels = vec![Vec3::ZERO; 64 * 32];
                    texels[3] = Vec3::splat(1e30);
                    c.env = EnvironmentMap::new(64, 32, texels).unwrap();
                    c.config.color_format = wgpu::TextureFormat::Rgba16Float;
                }),
            )
        },
        Case {
            caveat: Some(Caveat::Limit(
                "the mip-mapped map the glossy lobe reads is f16, saturating at 65504 (`env::cpu::ENV_TEXTURE_MAX`)",
            )),
            ..case(
                "huge radiance, glossy",
                "constant 1e6, GGX r = 0.3 ground",
                Bound::RelRmse(1.05),
                with(&|c| {
                    c.env = EnvironmentMap::constant(32, 16, Vec3::splat(1e6));
                    c.scene.objects[0].material = ggx(0.3);
                }),
            )
        },
        case(
            "very sharp Phong",
            "Phong exponent 1e4 on the ground, studio map",
            Bound::RelRmse(0.3),
            with(&|c| {
                c.env = EnvironmentMap::studio(128, 64, 20.0);
                c.scene.objects[0].material = phong(1e4);
            }),
        ),
        case(
            "very sharp GGX",
            "GGX roughness 0.01 on the ground, studio map",
            Bound::RelRmse(0.4),
            with(&|c| {
                c.env = EnvironmentMap::studio(128, 64, 20.0);
                c.scene.objects[0].material = ggx(0.01);
            }),
        ),
        case(
            "very rough Phong",
            "Phong exponent 1 on a sphere, studio map",
            Bound::RelRmse(0.25),
            with(&|c| {
                c.env = EnvironmentMap::studio(128, 64, 20.0);
                c.scene = sphere_on_plane(phong(1.0));
            }),
        ),
        case(
            "very rough GGX",
            "GGX roughness 1 on a sphere, studio map",
            Bound::RelRmse(0.23),
            with(&|c| {
                c.env = EnvironmentMap::studio(128, 64, 20.0);
                c.scene = sphere_on_plane(ggx(1.0));
            }),
        ),
        case(
            "grazing view",
            "eye 0.02 above the ground, looking along it at the boxes",
            Bound::RelRmse(0.05),
            with(&|c| {
                c.scene.camera.eye = Vec3::new(2.9, 0.02, 2.9);
                c.scene.camera.target = Vec3::new(0.0, 0.3, 0.0);
                c.scene.camera.near = 0.005;
            }),
        ),
        case(
            "grazing sun",
            "a single texel 2° above the horizon: shadows ~30× longer than the boxes",
            Bound::RelRmse(0.55),
            with(&|c| {
                c.env = EnvironmentMap::from_fn(128, 64, |d| {
                    // The map's +z is the world's +y (y_up): a sun at elevation 2°.
                    let sun = Vec3::new(0.999, 0.0, 0.035).normalize();
                    if d.dot(sun) > 0.9995 {
                        Vec3::splat(2000.0)
                    } else {
                        Vec3::splat(0.05)
                    }
                });
            }),
        ),
        case(
            "far plane 1e5",
            "far = 1e5, near = 0.1 (depth precision of shading and shadow fits)",
            Bound::RelRmse(0.16),
            with(&|c| c.scene.camera.far = 1e5),
        ),
        case(
            "tiny scene (×1e-3)",
            "scene and camera ×1e-3",
            Bound::RelRmse(0.16),
            scaled(1e-3),
        ),
        case(
            "huge scene (×1e3)",
            "scene and camera ×1e3",
            Bound::RelRmse(0.16),
            scaled(1e3),
        ),
        case(
            "smallest configuration",
            "1 direction, 16² shadow map, 2 bands, 1 lobe sample",
            Bound::RelRmse(0.25),
            with(&|c| {
                c.config.directions = 1;
                c.config.shadow_map_size = 16;
                c.config.bands = 2;
                c.config.glossy_samples = 1;
            }),
        ),
        Case {
            caveat: Some(Caveat::Limit(
                "a 1×1 table tabulates one normal: every normal gets its irradiance",
            )),
            ..case(
                "1×1 lighting table",
                "lighting_table_size = (1, 1)",
                Bound::RelRmse(1.0),
                with(&|c| c.config.lighting_table_size = (1, 1)),
            )
        },
        Case {
            size: (1, 1),
            ..case(
                "1×1 target",
                "a 1×1 image (one pixel, on the ground)",
                Bound::RelRmse(0.35),
                with(&|_| {}),
            )
        },
    ];
    for (name, extreme, m) in engine_cameras(&cam, n) {
        cases.push(case(
            name,
            extreme,
            Bound::RelRmse(0.16),
            with(&|c| c.engine = Some(m)),
        ));
    }
    // Measured max abs 0.38 (16²) and 0.39 (64²), where the exact answer is 0.
    cases.push(Case {
        caveat: Some(Caveat::Limit(
            "the inside of a closed receiver is not dark: the pass shades the walls seen from inside the box as lit (by the visibility of their vertices, computed for the outside), where no light reaches",
        )),
        ..case(
            "engine camera inside a box",
            "engine camera (infinite reverse-Z, near 1e-4) inside the red box, looking out through its face: the exact answer is 0",
            Bound::MaxAbs(0.6),
            with(&|c| {
                c.engine = Some(engine_at(
                    Vec3::new(-0.7, 0.5, -0.3),
                    Vec3::new(3.0, 0.5, 3.0),
                    1e-4,
                    50.0,
                ))
            }),
        )
    });
    cases
}
