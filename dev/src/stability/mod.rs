//! The stability sweep: stiff and extreme cases of both passes, each rendered by the GPU pass
//! and by its CPU ground truth at the same small size, with the error and the count of NaN and
//! Inf pixels. One definition ([`volumetric_cases`] and [`env_cases`] in `cases.rs`, the runs
//! here), used by `examples/stability.rs` (the full sweep, which writes
//! `docs/report/stability.md`) and by `tests/stability.rs` (the reduced sweep in CI).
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

mod cases;

pub use cases::{env_cases, volumetric_cases};

use crate::env::{env_targets, load_scene, read_env_radiance, render_env_frame, to_world};
use crate::fog::pass_frame;
use crate::render::{insert_meshes, render_depth, render_depth_as};
use crate::scenes::env::{EnvSceneDesc, reference_objects};
use crate::targets::read_texels;
use crepuscular::airlight::airlight;
use crepuscular::env::{EnvMethod, EnvShadowConfig};
use crepuscular::envmap::EnvironmentMap;
use crepuscular::gpu::GpuContext;
use crepuscular::reference::{
    Bvh, EnvReferenceOptions, EnvScene, InscatterImage, ReferenceOptions, SpotScene, SunScene,
    VolumetricScene, inscatter_along_ray, parallel_rows, render_env_radiance,
    render_env_radiance_for_rays, render_inscatter, render_spot_inscatter, render_sun_inscatter,
    spot_inscatter_along_ray,
};
use crepuscular::scene::{
    Camera, CameraMatrices, DirectionalLight, FrameCamera, LightTexture, Medium, Mesh, PointLight,
    SpotLight,
};
use crepuscular::volumetric::{
    Light, Method, Scale, StepPlacement, Upsample, VolumetricFrame, VolumetricShadowConfig,
    VolumetricShadowPass,
};
use glam::{Mat4, Vec2, Vec3};
use std::time::Instant;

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
    /// Max per-pixel relative error, over the pixels above 1% of the reference's **median**,
    /// at most this: for a near-singular case, where one pixel is so bright that it is most of
    /// the mean, the relative RMSE grows as √pixels × that pixel's relative error and measures
    /// the resolution, not the pass.
    MaxRel(f64),
    /// The reference is 0 (light enclosed): mean(gpu)/mean(unoccluded) at most this.
    Leak(f64),
    /// The reference is 0 (black map): max |gpu − ref| at most this.
    MaxAbs(f64),
}

impl std::fmt::Display for Bound {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Bound::RelRmse(t) => write!(f, "rel RMSE ≤ {t}"),
            Bound::MaxRel(t) => write!(f, "max rel (pixels > 1% of the median) ≤ {t}"),
            Bound::Leak(t) => write!(f, "leak ≤ {t}"),
            Bound::MaxAbs(t) => write!(f, "max abs ≤ {t}"),
        }
    }
}

#[derive(Clone, Copy, Debug)]
pub(crate) enum VolLight {
    Point(PointLight),
    Spot(SpotLight),
    Sun(DirectionalLight),
}

#[derive(Clone, Debug)]
pub(crate) struct VolCase {
    /// The look-at camera (the frame's camera unless `engine` is set).
    pub(crate) camera: Camera,
    /// An engine's camera, when the case has one: the frame's camera, the depth rendered with
    /// it (its convention), and the reference cast through its rays ([`matrix_ray`]).
    pub(crate) engine: Option<CameraMatrices>,
    pub(crate) light: VolLight,
    pub(crate) beta: f32,
    pub(crate) meshes: Vec<(Mesh, Mat4)>,
    /// Surfaces that end view rays (in the depth buffer and the reference) but are not given
    /// to the pass as occluders: a ground under a sun, which shadows no air above it and would
    /// widen the sun's orthographic map.
    pub(crate) receivers: Vec<(Mesh, Mat4)>,
    pub(crate) config: VolumetricShadowConfig,
    pub(crate) method: Method,
    /// A spotlight's projected texture: `LightTexture::cookie` of this size (`None`: none;
    /// other lights ignore it).
    pub(crate) cookie: Option<u32>,
}

#[derive(Clone, Debug)]
pub(crate) struct EnvCase {
    pub(crate) scene: EnvSceneDesc,
    /// An engine's camera, when the case has one: the frame's camera in place of
    /// `scene.camera`, and the reference cast through its rays ([`matrix_ray`]).
    pub(crate) engine: Option<CameraMatrices>,
    pub(crate) env: EnvironmentMap,
    pub(crate) config: EnvShadowConfig,
    pub(crate) method: EnvMethod,
    pub(crate) samples: u32,
}

#[derive(Clone, Debug)]
pub(crate) enum Kind {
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
    pub(crate) kind: Kind,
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
    /// The case's name ([`Case::name`]).
    pub name: &'static str,
    /// What is extreme about it.
    pub extreme: &'static str,
    /// The pass it exercises.
    pub pass: PassKind,
    /// What it is held to.
    pub bound: Bound,
    /// Image size.
    pub size: (u32, u32),
    /// Why its error is large, where it is.
    pub caveat: Option<Caveat>,
    /// Relative RMSE (see the module docs for each pass's normalisation); 0 where the
    /// reference is 0.
    pub rel_rmse: f64,
    /// Max per-pixel relative error over pixels above 1% of the reference mean.
    pub max_rel: f64,
    /// Max per-pixel relative error over pixels above 1% of the reference median.
    pub max_rel_median: f64,
    /// Max per-pixel |gpu − ref|.
    pub max_abs: f64,
    /// The reference's mean (volumetric: over all pixels; env: luminance over hit pixels).
    pub reference_mean: f64,
    /// Volumetric point lights: mean(gpu) / mean(unoccluded airlight).
    pub leak: Option<f64>,
    /// Pixels with a NaN in any channel.
    pub nan_count: usize,
    /// Pixels with an Inf in any channel.
    pub inf_count: usize,
    /// Pixels checked for NaN / Inf (all images of the case).
    pub pixels: usize,
    /// Seconds for the GPU pass (set-up, frame and read-back).
    pub gpu_seconds: f64,
    /// Seconds for the CPU ground truth.
    pub reference_seconds: f64,
}

impl CaseResult {
    /// The value the bound is about.
    pub fn metric(&self) -> f64 {
        match self.bound {
            Bound::RelRmse(_) => self.rel_rmse,
            Bound::MaxRel(_) => self.max_rel_median,
            Bound::Leak(_) => self.leak.unwrap_or(f64::NAN),
            Bound::MaxAbs(_) => self.max_abs,
        }
    }

    /// NaN = Inf = 0 and the metric within the bound.
    pub fn passed(&self) -> bool {
        let m = self.metric();
        let within = match self.bound {
            Bound::RelRmse(t) | Bound::MaxRel(t) | Bound::Leak(t) | Bound::MaxAbs(t) => m <= t,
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
            Bound::MaxRel(t) => format!(
                "max rel over pixels > 1% of the median {:.2e} (≤ {t}), rel RMSE {:.2e}",
                self.max_rel_median, self.rel_rmse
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

/// Max |got − want|/want over the pixels whose `want` is above 1% of its median.
fn max_rel_over_median(got: &[f64], want: &[f64]) -> f64 {
    let mut sorted: Vec<f64> = want.to_vec();
    sorted.sort_by(f64::total_cmp);
    let median = sorted.get(sorted.len() / 2).copied().unwrap_or(0.0);
    got.iter()
        .zip(want)
        .filter(|(_, w)| **w > 0.01 * median && median > 0.0)
        .map(|(g, w)| {
            let e = (g - w).abs() / w;
            if e.is_nan() { f64::INFINITY } else { e }
        })
        .fold(0.0, f64::max)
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

/// The ray through the centre of pixel (i, j) of a `width × height` target seen by `camera`
/// (j = 0 at the top), as the passes cast it: (origin, unit direction, the distance at which it
/// reaches view depth `camera.far()`). For a look-at camera's matrices, [`Camera::ray`].
pub fn matrix_ray(
    camera: &CameraMatrices,
    i: u32,
    j: u32,
    width: u32,
    height: u32,
) -> (Vec3, Vec3, f32) {
    let ndc = Vec2::new(
        2.0 * (i as f32 + 0.5) / width as f32 - 1.0,
        1.0 - 2.0 * (j as f32 + 0.5) / height as f32,
    );
    let d = camera.ray_direction(ndc);
    let len = d.length();
    (camera.eye(), d / len, camera.far() * len)
}

/// An [`InscatterImage`] of `size` cast through `ray(i, j)` with `per_ray(origin, dir, t_far)`
/// (the references' per-ray functions), rows in parallel.
fn inscatter_for_rays(
    size: (u32, u32),
    ray: &(dyn Fn(u32, u32) -> (Vec3, Vec3, f32) + Sync),
    per_ray: &(dyn Fn(Vec3, Vec3, f32) -> (Vec3, f32) + Sync),
) -> InscatterImage {
    let rows = parallel_rows(
        size.1,
        0,
        |j| {
            (0..size.0)
                .map(|i| {
                    let (o, d, t) = ray(i, j);
                    per_ray(o, d, t)
                })
                .collect::<Vec<_>>()
        },
        &|_| {},
    );
    let (inscatter, ray_length) = rows.into_iter().flatten().unzip();
    InscatterImage {
        width: size.0,
        height: size.1,
        inscatter,
        ray_length,
    }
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
    let (occluders, mut triangles) = insert_meshes(&mut pass, &ctx.device, &v.meshes);
    for (m, t) in &v.receivers {
        triangles.extend(m.world_triangles(t));
    }
    let depth = match &v.engine {
        Some(m) => render_depth_as(ctx, m, &triangles, size, 1),
        None => render_depth(ctx, &v.camera, &triangles, size),
    };
    let frame_camera: FrameCamera = v.engine.map_or(v.camera.into(), Into::into);
    let ray = |i: u32, j: u32| match &v.engine {
        Some(m) => matrix_ray(m, i, j, size.0, size.1),
        None => v.camera.ray(i, j, size.0, size.1),
    };
    let cookie = v.cookie.map(LightTexture::cookie);
    let cookie_view = cookie.as_ref().map(|c| {
        crepuscular::gpu::create_light_texture(&ctx.device, &ctx.queue, c)
            .create_view(&Default::default())
    });
    let light = match v.light {
        VolLight::Point(p) => Light::Point(p),
        VolLight::Sun(s) => Light::Directional(s),
        VolLight::Spot(s) => Light::Spot {
            light: s,
            texture: cookie_view.as_ref(),
            lit_steps: 64,
            placement: StepPlacement::default(),
        },
    };
    let frame = VolumetricFrame {
        camera: frame_camera,
        lights: light.into(),
        medium: Medium { beta: v.beta },
        occluders: &occluders,
        method: v.method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size,
    };
    let (_, color) = pass_frame(ctx, &mut pass, &frame, &depth, [0.0, 0.0, 0.0, 1.0]);
    let pixels = (size.0 * size.1) as usize;
    let scattering = match pass.scattering_texture() {
        Some(t) => read_texels(ctx, t),
        None => vec![0.0; 4 * pixels],
    };
    let composite = read_texels(ctx, &color);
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
            let img = if v.engine.is_some() {
                let bvh = Bvh::new(&scene.triangles);
                inscatter_for_rays(size, &ray, &|o, d, t| {
                    inscatter_along_ray(&scene, &bvh, o, d, t, 1e-6)
                })
            } else {
                render_inscatter(
                    &scene,
                    size.0,
                    size.1,
                    &ReferenceOptions {
                        rel_tol: 1e-6,
                        threads: 0,
                    },
                )
                .expect("reference")
            };
            // The same rays unoccluded (the analytic airlight), for the leak of enclosed lights.
            let mut unoccluded = 0.0;
            for j in 0..size.1 {
                for i in 0..size.0 {
                    let (o, d, _) = ray(i, j);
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
                texture: cookie,
                medium,
                triangles,
            };
            let img = if v.engine.is_some() {
                let bvh = Bvh::new(&scene.triangles);
                inscatter_for_rays(size, &ray, &|o, d, t| {
                    spot_inscatter_along_ray(&scene, &bvh, o, d, t, 1e-5)
                })
            } else {
                render_spot_inscatter(
                    &scene,
                    size.0,
                    size.1,
                    &ReferenceOptions {
                        rel_tol: 1e-5,
                        threads: 0,
                    },
                )
                .expect("reference")
            };
            let truth = img
                .inscatter
                .iter()
                .map(|c| (f64::from(c.x) + f64::from(c.y) + f64::from(c.z)) / 3.0)
                .collect();
            (truth, None)
        }
        VolLight::Sun(light) => {
            let scene = SunScene {
                camera: v.camera,
                light,
                medium,
                triangles,
            };
            let img = render_sun_inscatter(&scene, size.0, size.1, &ReferenceOptions::default())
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
    let max_rel_median = max_rel_over_median(&gpu, &truth);
    CaseResult {
        name: case.name,
        extreme: case.extreme,
        pass: PassKind::Volumetric,
        bound: case.bound,
        size,
        caveat: case.caveat,
        rel_rmse,
        max_rel,
        max_rel_median,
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
    let mut loaded = load_scene(ctx, &e.config, &e.scene).expect("load");
    loaded
        .pass
        .set_environment(&ctx.device, &ctx.queue, &e.env, to_world())
        .expect("set_environment");
    let targets = env_targets(ctx, size, e.config.color_format);
    let frame_camera: FrameCamera = e.engine.map_or(e.scene.camera.into(), Into::into);
    render_env_frame(ctx, &mut loaded, frame_camera, e.method, &targets, None).expect("frame");
    let rgb = read_env_radiance(ctx, &targets);
    let gpu_seconds = t0.elapsed().as_secs_f64();
    let (nan_count, inf_count, pixels) = count_bad(&rgb, 3);

    let t1 = Instant::now();
    let scene = EnvScene {
        camera: e.scene.camera,
        environment: e.env.clone(),
        to_world: to_world(),
        objects: reference_objects(&e.scene.objects),
    };
    let options = EnvReferenceOptions {
        samples: e.samples,
        ..Default::default()
    };
    let img = match &e.engine {
        Some(m) => render_env_radiance_for_rays(&scene, size.0, size.1, &options, &|i, j| {
            matrix_ray(m, i, j, size.0, size.1)
        }),
        None => render_env_radiance(&scene, size.0, size.1, &options),
    }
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
        max_rel_median: {
            let (g, t): (Vec<f64>, Vec<f64>) = hits.iter().map(|&k| (gpu[k], truth[k])).unzip();
            max_rel_over_median(&g, &t)
        },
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
            Bound::MaxRel(_) => format!(
                "max rel {:.2e} (pixels > 1% of the median), rel RMSE {:.2e}",
                r.max_rel_median, r.rel_rmse
            ),
            Bound::Leak(_) => format!(
                "ref ≡ 0: leak {:.2e}, max abs {:.2e}",
                r.metric(),
                r.max_abs
            ),
            Bound::MaxAbs(_) => format!("ref ≡ 0: max abs {:.2e}", r.max_abs),
        };
        let bound = match r.bound {
            Bound::RelRmse(t) => format!("rel RMSE ≤ {t}"),
            Bound::MaxRel(t) => format!("max rel ≤ {t}"),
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
