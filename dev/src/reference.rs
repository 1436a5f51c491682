//! The ground truths of both passes (`crepuscular::reference`), cached on disk: the exact
//! in-scattering of a fog scene, and the converged radiance of an environment-light scene.
//!
//! The reference takes seconds to minutes at 512², so [`cached_inscatter`] stores it as a raw
//! f32 file in the output folder, named after the scene and size and keyed by a hash of
//! everything it depends on (camera, light, β, every triangle, size, tolerance; for a spotlight
//! also its frustum and every texel of its texture): a changed scene never reads a stale file.
//!
//! It renders each pixel with `reference::inscatter_along_ray` (point lights) or
//! `reference::spot_inscatter_along_ray` (spotlights) over [`Camera::ray`] and one shared `Bvh`,
//! which is exactly what `reference::render_inscatter` and `reference::render_spot_inscatter`
//! do row by row, so that it can print its progress; [`check_matches_render_inscatter`]
//! confirms on a small image that the two agree bit for bit.
//!
//! [`cached_env_reference`] keeps the environment ground truth in `DIR/cache/` as a raw f32
//! file (RGB and the hit flag per pixel), named after the scene, size and sample count and
//! keyed by a hash of everything it depends on (camera, map texels, rotation, every triangle
//! and material, size, samples, seed); [`env_reference`] is the same ground truth uncached, as
//! the tests render it.
//!
//! [`Camera::ray`]: crepuscular::scene::Camera::ray

use crate::env::to_world;
use crate::image_io::{read_f32_file, write_f32_file};
use crate::scenes::SceneDesc;
use crate::scenes::env::EnvSceneDesc;
use crepuscular::envmap::EnvironmentMap;
use crepuscular::reference::{
    Bvh, EnvReferenceOptions, EnvScene, ReferenceOptions, SpotScene, VolumetricScene,
    inscatter_along_ray, render_env_radiance, render_env_radiance_with_progress, render_inscatter,
    render_spot_inscatter, spot_inscatter_along_ray,
};
use crepuscular::scene::{Camera, Material};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The reference scene of a [`SceneDesc`].
pub fn volumetric_scene(scene: &SceneDesc) -> VolumetricScene {
    VolumetricScene {
        camera: scene.camera,
        light: scene.light,
        medium: scene.medium,
        triangles: scene.world_triangles(),
    }
}

/// The spotlight reference scene of a [`SceneDesc`] with a spotlight, or `None` for a point
/// light.
pub fn spot_scene(scene: &SceneDesc) -> Option<SpotScene> {
    Some(SpotScene {
        camera: scene.camera,
        light: scene.spot_light()?,
        texture: scene.spot_texture().map(|(t, _)| t.clone()),
        medium: scene.medium,
        triangles: scene.world_triangles(),
    })
}

/// FNV-1a, 64 bits: a stable hash for cache keys (not for security).
fn fnv1a(bytes: &[u8], mut h: u64) -> u64 {
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// The cache key of a reference image.
pub fn cache_key(scene: &VolumetricScene, width: u32, height: u32, rel_tol: f64) -> u64 {
    let mut floats: Vec<f32> = Vec::new();
    let c = &scene.camera;
    floats.extend(c.eye.to_array());
    floats.extend(c.target.to_array());
    floats.extend(c.up.to_array());
    floats.extend([c.fov_y_deg, c.near, c.far]);
    floats.extend(scene.light.position.to_array());
    floats.extend(scene.light.intensity.to_array());
    floats.push(scene.medium.beta);
    for t in &scene.triangles {
        for v in t {
            floats.extend(v.to_array());
        }
    }
    let mut h = fnv1a(b"crepuscular inscatter reference v1", 0xcbf2_9ce4_8422_2325);
    h = fnv1a(&width.to_le_bytes(), h);
    h = fnv1a(&height.to_le_bytes(), h);
    h = fnv1a(&rel_tol.to_le_bytes(), h);
    fnv1a(bytemuck::cast_slice(&floats), h)
}

/// The cache key of a spotlight reference image.
pub fn spot_cache_key(scene: &SpotScene, width: u32, height: u32, rel_tol: f64) -> u64 {
    let mut floats: Vec<f32> = Vec::new();
    let c = &scene.camera;
    floats.extend(c.eye.to_array());
    floats.extend(c.target.to_array());
    floats.extend(c.up.to_array());
    floats.extend([c.fov_y_deg, c.near, c.far]);
    let l = &scene.light;
    floats.extend(l.position.to_array());
    floats.extend(l.direction.to_array());
    floats.extend(l.up.to_array());
    floats.push(l.fov_deg);
    floats.extend(l.intensity.to_array());
    floats.push(scene.medium.beta);
    let mut h = fnv1a(
        b"crepuscular spot inscatter reference v1",
        0xcbf2_9ce4_8422_2325,
    );
    if let Some(t) = &scene.texture {
        h = fnv1a(&t.width().to_le_bytes(), h);
        h = fnv1a(&t.height().to_le_bytes(), h);
        for v in t.texels() {
            floats.extend(v.to_array());
        }
    }
    for t in &scene.triangles {
        for v in t {
            floats.extend(v.to_array());
        }
    }
    h = fnv1a(&width.to_le_bytes(), h);
    h = fnv1a(&height.to_le_bytes(), h);
    h = fnv1a(&rel_tol.to_le_bytes(), h);
    fnv1a(bytemuck::cast_slice(&floats), h)
}

/// Where [`cached_inscatter`] keeps a reference.
pub fn cache_path(
    dir: &Path,
    name: &str,
    scene: &VolumetricScene,
    w: u32,
    h: u32,
    rel_tol: f64,
) -> PathBuf {
    let key = cache_key(scene, w, h, rel_tol);
    dir.join(format!("reference_{name}_{w}x{h}_{key:016x}.f32"))
}

/// The exact in-scattered radiance of every pixel of a `width × height` image of `scene`, RGB,
/// row 0 at the top: read from `dir` when cached, else rendered on every core (printing
/// progress) and stored. Point lights use `reference::inscatter_along_ray`, spotlights
/// `reference::spot_inscatter_along_ray`. Returns the image and whether it came from the cache.
pub fn cached_inscatter(
    dir: &Path,
    scene: &SceneDesc,
    width: u32,
    height: u32,
    rel_tol: f64,
) -> Result<(Vec<f32>, bool), String> {
    let vs = volumetric_scene(scene);
    let spot = spot_scene(scene);
    let path = match &spot {
        None => cache_path(dir, &scene.name, &vs, width, height, rel_tol),
        Some(ss) => {
            let key = spot_cache_key(ss, width, height, rel_tol);
            dir.join(format!(
                "reference_{}_{width}x{height}_{key:016x}.f32",
                scene.name
            ))
        }
    };
    let n = (width * height * 3) as usize;
    if let Some(values) = read_f32_file(&path, n) {
        println!("  reference: cached in {}", path.display());
        return Ok((values, true));
    }
    let start = Instant::now();
    println!(
        "  reference: rendering {width}×{height}, {} triangles, rel_tol {rel_tol:e}{} (cache: {})",
        vs.triangles.len(),
        if spot.is_some() { ", spotlight" } else { "" },
        path.display()
    );
    let bar = crate::progress::bar(u64::from(height), "reference rows");
    let progress = |done: u32| bar.set_position(u64::from(done));
    let values = match &spot {
        None => render_with_progress(&vs, width, height, rel_tol, progress),
        Some(ss) => render_spot_with_progress(ss, width, height, rel_tol, progress),
    };
    bar.finish_and_clear();
    println!(
        "  reference: done in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    write_f32_file(&path, &values)?;
    Ok((values, false))
}

/// Renders the reference row by row on every core, calling `progress(rows_done)` after every
/// row (from whichever thread finishes it).
pub fn render_with_progress(
    scene: &VolumetricScene,
    width: u32,
    height: u32,
    rel_tol: f64,
    progress: impl Fn(u32) + Sync,
) -> Vec<f32> {
    let bvh = Bvh::new(&scene.triangles);
    render_rows(&scene.camera, width, height, progress, |o, d, t_far| {
        inscatter_along_ray(scene, &bvh, o, d, t_far, rel_tol).0
    })
}

/// [`render_with_progress`] for a spotlight.
pub fn render_spot_with_progress(
    scene: &SpotScene,
    width: u32,
    height: u32,
    rel_tol: f64,
    progress: impl Fn(u32) + Sync,
) -> Vec<f32> {
    let bvh = Bvh::new(&scene.triangles);
    render_rows(&scene.camera, width, height, progress, |o, d, t_far| {
        spot_inscatter_along_ray(scene, &bvh, o, d, t_far, rel_tol).0
    })
}

/// `per_ray(origin, dir, t_far)` for every pixel ray of `camera`, row by row on every core,
/// calling `progress(rows_done)` after every row. RGB, row 0 at the top.
fn render_rows(
    camera: &Camera,
    width: u32,
    height: u32,
    progress: impl Fn(u32) + Sync,
    per_ray: impl Fn(Vec3, Vec3, f32) -> Vec3 + Sync,
) -> Vec<f32> {
    let rows = crepuscular::reference::parallel_rows(
        height,
        0,
        |j| {
            (0..width)
                .map(|i| {
                    let (o, d, t_far) = camera.ray(i, j, width, height);
                    per_ray(o, d, t_far)
                })
                .collect::<Vec<Vec3>>()
        },
        &progress,
    );
    rows.into_iter()
        .flatten()
        .flat_map(|v| v.to_array())
        .collect()
}

/// Renders a small `width × height` image both with [`render_with_progress`] (or
/// [`render_spot_with_progress`]) and with `reference::render_inscatter` (or
/// `reference::render_spot_inscatter`), and returns an error unless they are bit-identical.
pub fn check_matches_render_inscatter(
    scene: &SceneDesc,
    width: u32,
    height: u32,
    rel_tol: f64,
) -> Result<(), String> {
    let options = ReferenceOptions {
        rel_tol,
        threads: 0,
    };
    let (ours, theirs) = match spot_scene(scene) {
        None => {
            let vs = volumetric_scene(scene);
            let ours = render_with_progress(&vs, width, height, rel_tol, |_| {});
            let theirs =
                render_inscatter(&vs, width, height, &options).map_err(|e| e.to_string())?;
            (ours, theirs)
        }
        Some(ss) => {
            let ours = render_spot_with_progress(&ss, width, height, rel_tol, |_| {});
            let theirs =
                render_spot_inscatter(&ss, width, height, &options).map_err(|e| e.to_string())?;
            (ours, theirs)
        }
    };
    let theirs: Vec<f32> = theirs.inscatter.iter().flat_map(|v| v.to_array()).collect();
    if ours
        .iter()
        .map(|v| v.to_bits())
        .eq(theirs.iter().map(|v| v.to_bits()))
    {
        Ok(())
    } else {
        Err(format!(
            "{}: the progress-printing reference differs from render_inscatter at {width}×{height}",
            scene.name
        ))
    }
}

fn material_floats(m: &Material) -> Vec<f32> {
    match *m {
        Material::Lambert { albedo } => vec![0.0, albedo.x, albedo.y, albedo.z],
        Material::Phong {
            albedo,
            specular,
            exponent,
        } => [1.0]
            .into_iter()
            .chain(albedo.to_array())
            .chain(specular.to_array())
            .chain([exponent])
            .collect(),
        Material::Ggx {
            albedo,
            f0,
            roughness,
        } => [2.0]
            .into_iter()
            .chain(albedo.to_array())
            .chain(f0.to_array())
            .chain([roughness])
            .collect(),
    }
}

/// The cache key of a reference image.
pub fn env_cache_key(
    scene: &EnvScene,
    width: u32,
    height: u32,
    options: &EnvReferenceOptions,
) -> u64 {
    let mut floats: Vec<f32> = Vec::new();
    let c = &scene.camera;
    floats.extend(c.eye.to_array());
    floats.extend(c.target.to_array());
    floats.extend(c.up.to_array());
    floats.extend([c.fov_y_deg, c.near, c.far]);
    floats.extend(scene.to_world.to_cols_array());
    floats.extend([
        scene.environment.width() as f32,
        scene.environment.height() as f32,
    ]);
    floats.extend(scene.environment.rgb_floats());
    for o in &scene.objects {
        floats.extend(material_floats(&o.material));
        floats.push(o.triangles.len() as f32);
        for t in &o.triangles {
            for v in t {
                floats.extend(v.to_array());
            }
        }
        floats.push(o.normals.len() as f32);
        for t in &o.normals {
            for v in t {
                floats.extend(v.to_array());
            }
        }
    }
    let mut h = fnv1a(b"crepuscular env reference v2", 0xcbf2_9ce4_8422_2325);
    for v in [width, height, options.samples] {
        h = fnv1a(&v.to_le_bytes(), h);
    }
    h = fnv1a(&options.seed.to_le_bytes(), h);
    h = fnv1a(format!("{:?}", options.strategy).as_bytes(), h);
    fnv1a(bytemuck::cast_slice(&floats), h)
}

/// The ground truth of `setup` at `size` with `samples` samples per pixel: RGB (three values
/// per pixel) and the hit mask, read from `dir/cache/` when cached, else rendered on every
/// core and stored. Prints what it does, with an estimate of the total from a 32×32 pilot
/// render, and shows a progress bar over the rows while rendering (on a terminal). Returns the
/// image, the mask and whether it came from the cache.
pub fn cached_env_reference(
    dir: &Path,
    setup: &crate::env::EnvSetup,
    size: (u32, u32),
    samples: u32,
) -> Result<(Vec<f32>, Vec<bool>, bool), String> {
    let (w, h) = size;
    let scene = setup.reference_scene();
    let options = EnvReferenceOptions {
        samples,
        ..Default::default()
    };
    let key = env_cache_key(&scene, w, h, &options);
    let cache = dir.join("cache");
    std::fs::create_dir_all(&cache).map_err(|e| format!("{}: {e}", cache.display()))?;
    let path = cache.join(format!(
        "env_reference_{}_{w}x{h}_{samples}spp_{key:016x}.f32",
        setup.name
    ));
    let n = (w * h) as usize;
    if let Some(values) = read_f32_file(&path, 4 * n) {
        println!("  reference: cached in {}", path.display());
        let rgb = values
            .chunks_exact(4)
            .flat_map(|c| [c[0], c[1], c[2]])
            .collect();
        let hit = values.chunks_exact(4).map(|c| c[3] > 0.5).collect();
        return Ok((rgb, hit, true));
    }
    // A pilot at 32×32 (1/256 of 512²) for the estimate.
    let pilot_start = Instant::now();
    render_env_radiance(&scene, 32, 32, &options).map_err(|e| e.to_string())?;
    let estimate = pilot_start.elapsed().as_secs_f64() * f64::from(w * h) / 1024.0;
    println!(
        "  reference: rendering {w}×{h} at {samples} samples, {} triangles, about {estimate:.0} s (cache: {})",
        scene.all_triangles().len(),
        path.display()
    );
    let start = Instant::now();
    let bar = crate::progress::bar(u64::from(h), "reference rows");
    let image = render_env_radiance_with_progress(&scene, w, h, &options, &|done| {
        bar.set_position(u64::from(done))
    })
    .map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    println!(
        "  reference: done in {:.1} s",
        start.elapsed().as_secs_f64()
    );
    let mut values = Vec::with_capacity(4 * n);
    for (l, hit) in image.radiance.iter().zip(&image.hit) {
        values.extend([l.x, l.y, l.z, if *hit { 1.0 } else { 0.0 }]);
    }
    write_f32_file(&path, &values)?;
    let rgb = image.radiance.iter().flat_map(|v| v.to_array()).collect();
    Ok((rgb, image.hit, false))
}

/// The ground truth of `scene` under `env` (map +z at world +y) at `size` with `samples`
/// samples per pixel, uncached: the radiance (one RGB per pixel) and the hit mask.
pub fn env_reference(
    scene: &EnvSceneDesc,
    env: &EnvironmentMap,
    size: (u32, u32),
    samples: u32,
) -> (Vec<Vec3>, Vec<bool>) {
    let s = scene.reference_scene(env, to_world());
    let img = render_env_radiance(
        &s,
        size.0,
        size.1,
        &EnvReferenceOptions {
            samples,
            ..Default::default()
        },
    )
    .expect("reference");
    (img.radiance, img.hit)
}

/// The exact in-scattering (red channel) of a point-light fog scene at `size`
/// (`crepuscular::reference::render_inscatter`, relative tolerance 1e-6), and what it would be
/// without shadows (the same rays, unoccluded: the analytic airlight), so a test can tell how
/// much of the image the shadows are.
pub fn point_light_inscatter(
    camera: crepuscular::scene::Camera,
    light: crepuscular::scene::PointLight,
    beta: f32,
    meshes: &[(crepuscular::scene::Mesh, glam::Mat4)],
    size: (u32, u32),
) -> (Vec<f32>, Vec<f32>) {
    use crepuscular::reference::{ReferenceOptions, VolumetricScene, render_inscatter};
    let triangles = meshes
        .iter()
        .flat_map(|(m, t)| m.world_triangles(t))
        .collect();
    let s = VolumetricScene {
        camera,
        light,
        medium: crepuscular::scene::Medium { beta },
        triangles,
    };
    let options = ReferenceOptions {
        rel_tol: 1e-6,
        threads: 0,
    };
    let img = render_inscatter(&s, size.0, size.1, &options).expect("a valid scene");
    let mut unshadowed = Vec::new();
    for j in 0..size.1 {
        for i in 0..size.0 {
            let (o, d, _) = camera.ray(i, j, size.0, size.1);
            let to_light = light.position - o;
            let l_dir = to_light.normalize();
            let gamma = f64::from(d.cross(l_dir).length()).atan2(f64::from(d.dot(l_dir)));
            let t = f64::from(img.ray_length[(j * size.0 + i) as usize]);
            let l = crepuscular::airlight::airlight(
                f64::from(beta),
                f64::from(to_light.length()),
                t,
                gamma,
            );
            unshadowed.push((f64::from(light.intensity.x) * l) as f32);
        }
    }
    (img.inscatter.iter().map(|v| v.x).collect(), unshadowed)
}
