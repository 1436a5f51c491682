//! The stability sweep: stiff and extreme cases of both passes, each rendered by the GPU pass
//! and by its CPU ground truth at the same small size, with the error and the count of NaN and
//! Inf pixels. One definition, used by `examples/stability.rs` (the full sweep, which writes
//! `docs/report/stability.md`) and by `tests/stability.rs` (the reduced sweep in CI):
//!
//! ```ignore
//! #[path = "support/stability.rs"] mod stability;          // from tests/
//! #[path = "../tests/support/stability.rs"] mod stability; // from examples/
//! ```
//!
//! # Metrics
//! - Volumetric: the in-scattering the pass computes (its Rgba32Float scattering texture, at
//!   [`Scale::Full`], mean of r, g, b) against `reference::render_inscatter` /
//!   `render_spot_inscatter`. **rel RMSE** = RMSE over pixels / mean of the reference;
//!   **max rel** = max over pixels of |gpu − ref| / ref, over pixels whose reference is above
//!   1% of the reference mean. Where the light is enclosed the reference is 0: the metric is
//!   the **leak**, mean(gpu) / mean(unoccluded airlight of the same rays).
//! - Environment: the shaded radiance (Rgba32Float target unless the case says f16) against
//!   `reference::render_env_radiance`, on luminance over pixels where the reference hits an
//!   object. **rel RMSE** = √(Σ(gpu − ref)² / Σ ref²) (the metric of `tests/env_gpu.rs`);
//!   **max rel** as above, over hit pixels above 1% of the mean hit luminance. Where the
//!   reference is 0 (a black map) the metric is the **max abs** over all pixels.
//! - NaN / Inf: counted over every pixel of every image the pass writes (volumetric: the f32
//!   scattering texture and the composited colour target, read back as f32 — f16 Inf stays
//!   Inf; environment: the colour target). A pixel counts once if any channel is NaN (Inf).
//!
//! Each case carries its bound (measured on lavapipe at both sweep sizes, with headroom); a
//! case passes when NaN = Inf = 0 and the metric is within the bound.
#![allow(dead_code)]

#[allow(dead_code)]
#[path = "env_render.rs"]
mod env_render;
#[path = "fog_scene.rs"]
mod fog_scene;

use std::time::Instant;

use crepuscular::airlight::airlight;
use crepuscular::env::scenes::{self, EnvSceneDesc};
use crepuscular::env::{EnvMesh, EnvMethod, EnvShadowConfig, EnvTargets};
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular::reference::{
    EnvReferenceOptions, EnvScene, ReferenceOptions, SpotScene, VolumetricScene,
    render_env_radiance, render_inscatter, render_spot_inscatter,
};
use crepuscular::scene::{Camera, Material, Medium, Mesh, PointLight, SpotLight};
use crepuscular::volumetric::{
    Light, Method, Occluder, Scale, StepPlacement, Upsample, VolumetricFrame,
    VolumetricShadowConfig, VolumetricShadowPass, VolumetricTargets,
};
use glam::{Mat4, Vec3};

/// Which pass a case exercises.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PassKind {
    /// `volumetric::VolumetricShadowPass`.
    Volumetric,
    /// `env::EnvShadowPass`.
    Env,
}

/// What a case is held to (besides NaN = Inf = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    /// Relative RMSE at most this.
    RelRmse(f64),
    /// The reference is 0 (light enclosed): mean(gpu)/mean(unoccluded) at most this.
    Leak(f64),
    /// The reference is 0 (black map): max |gpu − ref| at most this.
    MaxAbs(f64),
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Bound::RelRmse(t) => write!(f, "rel RMSE ≤ {t}"),
            Bound::Leak(t) => write!(f, "leak ≤ {t}"),
            Bound::MaxAbs(t) => write!(f, "max abs ≤ {t}"),
        }
    }
}

#[derive(Clone, Copy, Debug)]
enum VolLight {
    Point(PointLight),
    Spot(SpotLight),
}

#[derive(Clone, Debug)]
struct VolCase {
    camera: Camera,
    light: VolLight,
    beta: f32,
    meshes: Vec<(Mesh, Mat4)>,
    config: VolumetricShadowConfig,
    method: Method,
}

#[derive(Clone, Debug)]
struct EnvCase {
    scene: EnvSceneDesc,
    env: EnvironmentMap,
    config: EnvShadowConfig,
    method: EnvMethod,
    samples: u32,
}

#[derive(Clone, Debug)]
enum Kind {
    Vol(Box<VolCase>),
    Env(Box<EnvCase>),
}

/// One case of the sweep.
#[derive(Clone, Debug)]
pub struct Case {
    /// Short name.
    pub name: &'static str,
    /// What is extreme about it.
    pub extreme: &'static str,
    /// What it is held to.
    pub bound: Bound,
    /// Image size.
    pub size: (u32, u32),
    /// Why the error is large, where it is (the report marks the case); the bound is then the
    /// measured error with headroom, so that CI still catches NaN, Inf and any further drift.
    pub caveat: Option<Caveat>,
    kind: Kind,
}

/// Why a case's error is large.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Caveat {
    /// A bug in the crate: the name of its `#[ignore]`d reproducer in `tests/stability.rs`.
    Bug(&'static str),
    /// A documented limit of the pass (what it is).
    Limit(&'static str),
}

impl Case {
    /// The pass it exercises.
    pub fn pass(&self) -> PassKind {
        match self.kind {
            Kind::Vol(_) => PassKind::Volumetric,
            Kind::Env(_) => PassKind::Env,
        }
    }
}

/// What one case measured.
#[derive(Clone, Debug)]
pub struct CaseResult {
    pub name: &'static str,
    pub extreme: &'static str,
    pub pass: PassKind,
    pub bound: Bound,
    pub size: (u32, u32),
    pub caveat: Option<Caveat>,
    /// Relative RMSE (see the module docs for each pass's normalisation); 0 where the
    /// reference is 0.
    pub rel_rmse: f64,
    /// Max per-pixel relative error over pixels above 1% of the reference mean.
    pub max_rel: f64,
    /// Max per-pixel |gpu − ref|.
    pub max_abs: f64,
    /// The reference's mean (volumetric: over all pixels; env: luminance over hit pixels).
    pub reference_mean: f64,
    /// Volumetric point lights: mean(gpu) / mean(unoccluded airlight).
    pub leak: Option<f64>,
    pub nan_count: usize,
    pub inf_count: usize,
    /// Pixels checked for NaN / Inf (all images of the case).
    pub pixels: usize,
    pub gpu_seconds: f64,
    pub reference_seconds: f64,
}

impl CaseResult {
    /// The value the bound is about.
    pub fn metric(&self) -> f64 {
        match self.bound {
            Bound::RelRmse(_) => self.rel_rmse,
            Bound::Leak(_) => self.leak.unwrap_or(f64::NAN),
            Bound::MaxAbs(_) => self.max_abs,
        }
    }

    /// NaN = Inf = 0 and the metric within the bound.
    pub fn passed(&self) -> bool {
        let m = self.metric();
        let within = match self.bound {
            Bound::RelRmse(t) | Bound::Leak(t) | Bound::MaxAbs(t) => m <= t,
        };
        self.nan_count == 0 && self.inf_count == 0 && within
    }

    /// The metric and the bound in words, for reports and assertion messages.
    pub fn summary(&self) -> String {
        match self.bound {
            Bound::RelRmse(t) => format!(
                "rel RMSE {:.2e} (≤ {t}), max rel {:.2e}",
                self.rel_rmse, self.max_rel
            ),
            Bound::Leak(t) => format!(
                "leak {:.2e} (≤ {t}), max abs {:.2e}",
                self.metric(),
                self.max_abs
            ),
            Bound::MaxAbs(t) => format!("max abs {:.2e} (≤ {t})", self.max_abs),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Volumetric cases.

fn sphere_base(size_full: bool) -> VolCase {
    let (camera, meshes) = fog_scene::sphere_scene();
    VolCase {
        camera,
        light: VolLight::Point(PointLight {
            position: Vec3::new(2.0, 5.0, 1.0),
            intensity: Vec3::splat(40.0),
        }),
        beta: 0.05,
        meshes,
        config: VolumetricShadowConfig {
            shadow_map_size: if size_full { 1024 } else { 512 },
            f_prime_size: (512, 1024),
            ..Default::default()
        },
        method: Method::Hybrid { steps: 64 },
    }
}

fn point(c: &mut VolCase) -> &mut PointLight {
    match &mut c.light {
        VolLight::Point(p) => p,
        VolLight::Spot(_) => unreachable!(),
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
    };
    let case = |name, extreme, bound, kind| Case {
        name,
        extreme,
        bound,
        size,
        caveat: None,
        kind,
    };
    vec![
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
            Bound::RelRmse(0.02),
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
            with(&|c| {
                c.light = VolLight::Spot(SpotLight {
                    position: c.camera.eye + Vec3::new(1e-3, 0.0, 0.0),
                    direction: c.camera.target - c.camera.eye,
                    up: Vec3::Y,
                    fov_deg: 30.0,
                    intensity: Vec3::splat(60.0),
                });
            }),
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
    ]
}

// ---------------------------------------------------------------------------------------------
// Environment cases.

/// The reproducer of the SH diffuse lighting table's error on maps of a few texels.
fn sky() -> EnvironmentMap {
    EnvironmentMap::sky(128, 64, Vec3::new(0.4, 0.3, 0.85), 4.0, 400.0)
}

fn sphere_on_plane(material: Material) -> EnvSceneDesc {
    let mut s = scenes::boxes(24);
    s.objects.truncate(1);
    let c = Vec3::new(0.0, 0.7, 0.0);
    s.objects.push(scenes::SceneObject {
        shape: scenes::Shape::Sphere {
            center: c,
            radius: 0.7,
        },
        mesh: EnvMesh::sphere(c, 0.7, 48, 24),
        transform: Mat4::IDENTITY,
        material,
        albedo_texture: None,
        gloss_texture: None,
    });
    s
}

/// The environment sweep: `full` at 64×64, 256 reference samples; else 16×16, 128 samples.
pub fn env_cases(full: bool) -> Vec<Case> {
    let n = if full { 64 } else { 16 };
    let size = (n, n);
    let samples = if full { 256 } else { 128 };
    let base = EnvCase {
        scene: scenes::boxes(if full { 32 } else { 16 }),
        env: sky(),
        config: env_render::config(),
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
    vec![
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
    ]
}

// ---------------------------------------------------------------------------------------------
// Running a case.

/// Counts the pixels (groups of `channels` values) with a NaN, and those with an Inf.
fn count_bad(values: &[f32], channels: usize) -> (usize, usize, usize) {
    let mut nan = 0;
    let mut inf = 0;
    for c in values.chunks_exact(channels) {
        if c.iter().any(|v| v.is_nan()) {
            nan += 1;
        }
        if c.iter().any(|v| v.is_infinite()) {
            inf += 1;
        }
    }
    (nan, inf, values.len() / channels)
}

/// (rel RMSE = RMSE/mean, max rel over pixels above 1% of the mean, max abs, mean).
fn mean_normalised(got: &[f64], want: &[f64]) -> (f64, f64, f64, f64) {
    let n = want.len().max(1) as f64;
    let mean = want.iter().sum::<f64>() / n;
    let mut se = 0.0;
    let mut max_rel = 0.0f64;
    let mut max_abs = 0.0f64;
    for (g, w) in got.iter().zip(want) {
        let e = (g - w).abs();
        let e = if e.is_nan() { f64::INFINITY } else { e };
        se += e * e;
        max_abs = max_abs.max(e);
        if *w > 0.01 * mean && mean > 0.0 {
            max_rel = max_rel.max(e / w);
        }
    }
    let rmse = (se / n).sqrt();
    let rel = if mean > 0.0 { rmse / mean } else { 0.0 };
    (rel, max_rel, max_abs, mean)
}

/// Runs one case: the GPU pass, the ground truth, the error and the NaN / Inf counts.
pub fn run_case(ctx: &GpuContext, case: &Case) -> CaseResult {
    match &case.kind {
        Kind::Vol(v) => run_volumetric(ctx, case, v),
        Kind::Env(e) => run_env(ctx, case, e),
    }
}

fn run_volumetric(ctx: &GpuContext, case: &Case, v: &VolCase) -> CaseResult {
    let size = case.size;
    let t0 = Instant::now();
    let mut pass = VolumetricShadowPass::new(&ctx.device, &v.config).expect("pass");
    let mut occluders = Vec::new();
    let mut triangles = Vec::new();
    for (m, t) in &v.meshes {
        occluders.push(Occluder {
            mesh: pass.insert_mesh(&ctx.device, m),
            transform: *t,
        });
        triangles.extend(m.world_triangles(t));
    }
    let depth = fog_scene::render_depth(ctx, &v.camera, &triangles, size);
    let light = match v.light {
        VolLight::Point(p) => Light::Point(p),
        VolLight::Spot(s) => Light::Spot {
            light: s,
            texture: None,
            lit_steps: 64,
            placement: StepPlacement::default(),
        },
    };
    let frame = VolumetricFrame {
        camera: v.camera,
        light,
        medium: Medium { beta: v.beta },
        occluders: &occluders,
        method: v.method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size,
    };
    pass.prepare(&ctx.device, &ctx.queue, &frame)
        .expect("prepare");
    let color = fog_scene::color_target(ctx, size, [0.0, 0.0, 0.0, 1.0]);
    let (dv, cv) = (
        depth.create_view(&Default::default()),
        color.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    pass.record(
        &mut encoder,
        &VolumetricTargets {
            depth: &dv,
            color: &cv,
        },
    )
    .expect("record");
    ctx.queue.submit([encoder.finish()]);
    let pixels = (size.0 * size.1) as usize;
    let scattering = match pass.scattering_texture() {
        Some(t) => fog_scene::read_texels(ctx, t),
        None => vec![0.0; 4 * pixels],
    };
    let composite = fog_scene::read_texels(ctx, &color);
    let gpu_seconds = t0.elapsed().as_secs_f64();
    let (n1, i1, p1) = count_bad(&scattering, 4);
    let rgb: Vec<f32> = composite
        .chunks_exact(4)
        .flat_map(|c| [c[0], c[1], c[2]])
        .collect();
    let (n2, i2, p2) = count_bad(&rgb, 3);
    let gpu: Vec<f64> = scattering
        .chunks_exact(4)
        .map(|c| (f64::from(c[0]) + f64::from(c[1]) + f64::from(c[2])) / 3.0)
        .collect();

    let t1 = Instant::now();
    let medium = Medium { beta: v.beta };
    let (truth, leak) = match v.light {
        VolLight::Point(light) => {
            let scene = VolumetricScene {
                camera: v.camera,
                light,
                medium,
                triangles,
            };
            let img = render_inscatter(
                &scene,
                size.0,
                size.1,
                &ReferenceOptions {
                    rel_tol: 1e-6,
                    threads: 0,
                },
            )
            .expect("reference");
            // The same rays unoccluded (the analytic airlight), for the leak of enclosed lights.
            let mut unoccluded = 0.0;
            for j in 0..size.1 {
                for i in 0..size.0 {
                    let (o, d, _) = v.camera.ray(i, j, size.0, size.1);
                    let to_light = light.position - o;
                    let l = to_light.normalize();
                    let gamma = f64::from(d.cross(l).length()).atan2(f64::from(d.dot(l)));
                    let t = f64::from(img.ray_length[(j * size.0 + i) as usize]);
                    unoccluded += f64::from(light.intensity.x)
                        * airlight(f64::from(v.beta), f64::from(to_light.length()), t, gamma);
                }
            }
            let truth: Vec<f64> = img
                .inscatter
                .iter()
                .map(|c| (f64::from(c.x) + f64::from(c.y) + f64::from(c.z)) / 3.0)
                .collect();
            let leak = (unoccluded > 0.0).then(|| gpu.iter().sum::<f64>() / unoccluded);
            (truth, leak)
        }
        VolLight::Spot(light) => {
            let scene = SpotScene {
                camera: v.camera,
                light,
                texture: None,
                medium,
                triangles,
            };
            let img = render_spot_inscatter(
                &scene,
                size.0,
                size.1,
                &ReferenceOptions {
                    rel_tol: 1e-5,
                    threads: 0,
                },
            )
            .expect("reference");
            let truth = img
                .inscatter
                .iter()
                .map(|c| (f64::from(c.x) + f64::from(c.y) + f64::from(c.z)) / 3.0)
                .collect();
            (truth, None)
        }
    };
    let reference_seconds = t1.elapsed().as_secs_f64();
    let (rel_rmse, max_rel, max_abs, reference_mean) = mean_normalised(&gpu, &truth);
    CaseResult {
        name: case.name,
        extreme: case.extreme,
        pass: PassKind::Volumetric,
        bound: case.bound,
        size,
        caveat: case.caveat,
        rel_rmse,
        max_rel,
        max_abs,
        reference_mean,
        leak,
        nan_count: n1 + n2,
        inf_count: i1 + i2,
        pixels: p1 + p2,
        gpu_seconds,
        reference_seconds,
    }
}

fn run_env(ctx: &GpuContext, case: &Case, e: &EnvCase) -> CaseResult {
    let size = case.size;
    let t0 = Instant::now();
    let mut loaded = env_render::load(ctx, &e.config, &e.scene);
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &e.env, env_render::y_up())
        .expect("set_environment");
    let frame = crepuscular::env::EnvFrame {
        camera: e.scene.camera,
        instances: &loaded.instances,
        method: e.method,
        size,
    };
    loaded
        .pass
        .prepare(&ctx.device, &ctx.queue, &frame)
        .expect("prepare");
    let make = |format, label| {
        ctx.device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size.0,
                height: size.1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        })
    };
    let color = make(e.config.color_format, "stability colour");
    let depth = make(wgpu::TextureFormat::Depth32Float, "stability depth");
    let (cv, dv) = (
        color.create_view(&Default::default()),
        depth.create_view(&Default::default()),
    );
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    loaded
        .pass
        .record(
            &mut encoder,
            &EnvTargets {
                color: &cv,
                depth: &dv,
                clear: Some(wgpu::Color::BLACK),
            },
        )
        .expect("record");
    ctx.queue.submit([encoder.finish()]);
    let data = fog_scene::read_texels(ctx, &color);
    let gpu_seconds = t0.elapsed().as_secs_f64();
    let rgb: Vec<f32> = data
        .chunks_exact(4)
        .flat_map(|c| [c[0], c[1], c[2]])
        .collect();
    let (nan_count, inf_count, pixels) = count_bad(&rgb, 3);

    let t1 = Instant::now();
    let scene = EnvScene {
        camera: e.scene.camera,
        environment: e.env.clone(),
        to_world: env_render::y_up(),
        objects: scenes::reference_objects(&e.scene.objects),
    };
    let img = render_env_radiance(
        &scene,
        size.0,
        size.1,
        &EnvReferenceOptions {
            samples: e.samples,
            ..Default::default()
        },
    )
    .expect("reference");
    let reference_seconds = t1.elapsed().as_secs_f64();
    let lum = |r: f32, g: f32, b: f32| {
        0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b)
    };
    let gpu: Vec<f64> = rgb.chunks_exact(3).map(|c| lum(c[0], c[1], c[2])).collect();
    let truth: Vec<f64> = img.radiance.iter().map(|c| lum(c.x, c.y, c.z)).collect();
    let max_abs = gpu
        .iter()
        .zip(&truth)
        .map(|(g, t)| {
            let e = (g - t).abs();
            if e.is_nan() { f64::INFINITY } else { e }
        })
        .fold(0.0, f64::max);
    let hits: Vec<usize> = (0..truth.len()).filter(|&k| img.hit[k]).collect();
    let (mut num, mut den) = (0.0, 0.0);
    for &k in &hits {
        num += (gpu[k] - truth[k]).powi(2);
        den += truth[k].powi(2);
    }
    let rel_rmse = if den > 0.0 { (num / den).sqrt() } else { 0.0 };
    let reference_mean = hits.iter().map(|&k| truth[k]).sum::<f64>() / hits.len().max(1) as f64;
    let max_rel = hits
        .iter()
        .filter(|&&k| truth[k] > 0.01 * reference_mean && reference_mean > 0.0)
        .map(|&k| (gpu[k] - truth[k]).abs() / truth[k])
        .fold(0.0, f64::max);
    CaseResult {
        name: case.name,
        extreme: case.extreme,
        pass: PassKind::Env,
        bound: case.bound,
        size,
        caveat: case.caveat,
        rel_rmse,
        max_rel,
        max_abs,
        reference_mean,
        leak: None,
        nan_count,
        inf_count,
        pixels,
        gpu_seconds,
        reference_seconds,
    }
}

/// The per-pass Markdown table of `results`.
pub fn markdown_table(results: &[CaseResult]) -> String {
    let mut s = String::from(
        "| case | what is extreme | size | max error vs reference | bound | NaN | Inf | pixels | time (GPU + ref) | verdict |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let error = match r.bound {
            Bound::RelRmse(_) => format!("rel RMSE {:.2e}, max rel {:.2e}", r.rel_rmse, r.max_rel),
            Bound::Leak(_) => format!(
                "ref ≡ 0: leak {:.2e}, max abs {:.2e}",
                r.metric(),
                r.max_abs
            ),
            Bound::MaxAbs(_) => format!("ref ≡ 0: max abs {:.2e}", r.max_abs),
        };
        let bound = match r.bound {
            Bound::RelRmse(t) => format!("rel RMSE ≤ {t}"),
            Bound::Leak(t) => format!("leak ≤ {t}"),
            Bound::MaxAbs(t) => format!("max abs ≤ {t}"),
        };
        s += &format!(
            "| {} | {} | {}×{} | {error} | {bound} | {} | {} | {} | {:.2} + {:.2} s | {} |\n",
            r.name,
            r.extreme,
            r.size.0,
            r.size.1,
            r.nan_count,
            r.inf_count,
            r.pixels,
            r.gpu_seconds,
            r.reference_seconds,
            match (r.passed(), r.caveat) {
                (true, None) => "pass".to_string(),
                (true, Some(Caveat::Bug(bug))) => {
                    format!("finite, but **wrong: bug in src** (reproducer `{bug}`)")
                }
                (true, Some(Caveat::Limit(why))) =>
                    format!("finite; error is a known limit: {why}"),
                (false, _) => "**FAIL**".to_string(),
            }
        );
    }
    s
}
