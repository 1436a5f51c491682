//! The scene files (`docs/scene_files.md`): written by the examples' writers, read back by
//! `crepuscular_dev::scene_file`, they describe the geometry actually drawn (write → read →
//! render gives the same image); an analytic sphere read without a tessellation stays within
//! 0.3 % of the sphere; bad files are clear errors; and `render_scene`'s function renders a
//! small scene file with the reference and its error. GPU tests run on lavapipe in CI
//! (`GpuContext::for_tests` fails there without an adapter).

use crepuscular::gpu::GpuContext;
use crepuscular::scene::Mesh;
use crepuscular::volumetric::{Method as FogMethod, Scale, ShadowFilter, Upsample};
use crepuscular_dev::fog::FogSettings;
use crepuscular_dev::scene_file::command::{RenderSceneArgs, render_scene};
use crepuscular_dev::scene_file::{
    Method, RenderOptions, SPHERE_RINGS, SPHERE_SEGMENTS, SceneFile, paper_scene, render,
};
use glam::Vec3;
use std::path::{Path, PathBuf};

/// Small enough for lavapipe on two cores.
const SIZE: (u32, u32) = (64, 48);

fn tmp(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("scene_files")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("tmp folder");
    dir
}

/// Writes `scene` into a fresh folder and reads it back.
fn round_trip(scene: &SceneFile, name: &str) -> SceneFile {
    let dir = tmp(name);
    let path = scene.write(&dir, name, SIZE).expect("write");
    SceneFile::read(&path).unwrap_or_else(|e| panic!("read back {}: {e}", path.display()))
}

fn largest_difference(a: &[f32], b: &[f32]) -> (f32, f32) {
    assert_eq!(a.len(), b.len());
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    let scale = b.iter().fold(0.0f32, |m, v| m.max(v.abs()));
    (diff, scale)
}

#[test]
fn fog_files_describe_the_meshes_drawn() {
    for name in ["sphere", "sculpture", "spotlights"] {
        let scene = paper_scene(name, SIZE).unwrap();
        let back = round_trip(&scene, name);
        let (SceneFile::Fog { lights: a, .. }, SceneFile::Fog { lights: b, .. }) = (&scene, &back)
        else {
            panic!("{name}: a fog scene read back as an environment one");
        };
        assert_eq!(a.len(), b.len(), "{name}: lights");
        for (la, lb) in a.iter().zip(b) {
            assert_eq!(la.light, lb.light, "{name}: light");
            assert_eq!(la.camera, lb.camera, "{name}: camera");
            assert_eq!(la.medium, lb.medium, "{name}: medium");
            assert_eq!(la.exposure, lb.exposure, "{name}: exposure");
            assert_eq!(la.spot.is_some(), lb.spot.is_some(), "{name}: spot");
            if let (Some(sa), Some(sb)) = (&la.spot, &lb.spot) {
                assert_eq!(sa.texture, sb.texture, "{name}: the spotlight's texture");
                assert_eq!(
                    (sa.direction, sa.up, sa.fov_deg),
                    (sb.direction, sb.up, sb.fov_deg)
                );
            }
            assert_eq!(la.occluders.len(), lb.occluders.len(), "{name}: occluders");
            for (k, (oa, ob)) in la.occluders.iter().zip(&lb.occluders).enumerate() {
                assert_eq!(oa.shape, ob.shape, "{name}: occluder {k}'s shape");
                assert_eq!(oa.albedo, ob.albedo, "{name}: occluder {k}'s albedo");
                assert_eq!(
                    oa.mesh.world_triangles(&oa.transform),
                    ob.mesh.world_triangles(&ob.transform),
                    "{name}: occluder {k}'s triangles (the tessellation drawn)"
                );
            }
        }
    }
}

#[test]
fn an_untextured_spotlight_is_written_without_a_texture_and_read_back_as_one() {
    let mut scene = paper_scene("spotlights", SIZE).unwrap();
    let SceneFile::Fog { lights, .. } = &mut scene else {
        panic!("the spotlights are a fog scene");
    };
    for l in lights.iter_mut() {
        l.spot.as_mut().expect("a spotlight").texture = None;
    }
    let dir = tmp("spotlights_plain");
    let path = scene.write(&dir, "spotlights_plain", SIZE).expect("write");
    let text = std::fs::read_to_string(&path).expect("the scene file");
    assert!(!text.contains("\"texture\""), "no texture named:\n{text}");
    let back = SceneFile::read(&path).expect("read back");
    let SceneFile::Fog { lights, .. } = &back else {
        panic!("read back as an environment scene");
    };
    assert!(
        lights
            .iter()
            .all(|l| l.spot.as_ref().is_some_and(|s| s.texture.is_none())),
        "every spotlight untextured"
    );
}

#[test]
fn env_files_describe_the_meshes_drawn() {
    for name in ["boxes", "robot"] {
        let scene = paper_scene(name, SIZE).unwrap();
        let back = round_trip(&scene, name);
        let (SceneFile::Env { setup: a, .. }, SceneFile::Env { setup: b, .. }) = (&scene, &back)
        else {
            panic!("{name}: an environment scene read back as a fog one");
        };
        assert_eq!(a.scene.camera, b.scene.camera);
        assert_eq!(a.exposure, b.exposure);
        assert_eq!(a.scene.objects.len(), b.scene.objects.len());
        for (k, (oa, ob)) in a.scene.objects.iter().zip(&b.scene.objects).enumerate() {
            assert_eq!(oa.shape, ob.shape, "{name}: object {k}'s shape");
            assert_eq!(oa.material, ob.material, "{name}: object {k}'s material");
            assert_eq!(
                oa.albedo_texture, ob.albedo_texture,
                "{name}: object {k}'s texture"
            );
            assert_eq!(
                oa.gloss_texture, ob.gloss_texture,
                "{name}: object {k}'s gloss"
            );
            assert_eq!(
                oa.mesh.world_triangles(&oa.transform),
                ob.mesh.world_triangles(&ob.transform),
                "{name}: object {k}'s triangles"
            );
            let uv = |m: &crepuscular::env::EnvMesh| -> Vec<[f32; 2]> {
                m.indices()
                    .iter()
                    .map(|&i| m.vertices()[i as usize].uv)
                    .collect()
            };
            assert_eq!(uv(&oa.mesh), uv(&ob.mesh), "{name}: object {k}'s UVs");
        }
    }
}

#[test]
fn write_read_render_gives_the_same_image() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let options = RenderOptions {
        size: Some(SIZE),
        ..Default::default()
    };
    for name in ["sphere", "spotlights", "boxes"] {
        let scene = paper_scene(name, SIZE).unwrap();
        let back = round_trip(&scene, &format!("render_{name}"));
        let a = render(&ctx, &scene, &options).expect("render");
        let b = render(&ctx, &back, &options).expect("render the file");
        let (diff, scale) = largest_difference(&b.color, &a.color);
        println!("{name}: largest |read − written| {diff:e} (image max {scale:e})");
        assert!(scale > 0.0, "{name}: a black image tests nothing");
        assert!(
            diff <= 1e-5 * scale,
            "{name}: the scene read back renders differently: {diff:e} of {scale:e}"
        );
        // The plans, less the CPU milliseconds some reasons quote.
        let plan = |p: &str| -> Vec<String> {
            p.lines()
                .filter(|l| !l.contains(" ms"))
                .map(String::from)
                .collect()
        };
        assert_eq!(plan(&a.plans), plan(&b.plans), "{name}: plans");
    }
}

/// A fog file's `"render"` block keeps what the image was rendered with, through a write and a
/// read, for every method, scale, filter and upsampling; a file without one reads as `None`
/// (`render_scene` then uses its defaults); the paper scenes carry their examples' defaults.
#[test]
fn fog_files_keep_what_they_were_rendered_with() {
    let base = FogSettings::default();
    let cases = [
        base,
        FogSettings::paper("sculpture"),
        FogSettings::paper("spotlights"),
        FogSettings {
            method: FogMethod::LightVolume,
            scale: Scale::Quarter,
            ..base
        },
        FogSettings {
            method: FogMethod::BruteForce { steps: 300 },
            shadow_filter: ShadowFilter::Vsm {
                bleed_reduction: 0.25,
            },
            upsample: Upsample::Bilateral {
                spatial_sigma: 1.5,
                depth_sigma: 0.125,
            },
            lit_steps: 17,
            shadow_map_size: 256,
            ..base
        },
        FogSettings {
            method: FogMethod::Auto { steps: 64 },
            upsample: Upsample::DepthThreshold { relative: 0.3 },
            ..base
        },
    ];
    for (k, settings) in cases.into_iter().enumerate() {
        let SceneFile::Fog { lights, size, .. } = paper_scene("sphere", SIZE).unwrap() else {
            panic!("a fog scene")
        };
        let scene = SceneFile::Fog {
            lights,
            size,
            render: Some(settings),
        };
        let SceneFile::Fog { render, .. } = round_trip(&scene, &format!("render_block_{k}")) else {
            panic!("a fog scene")
        };
        assert_eq!(render, Some(settings), "case {k}: {}", settings.to_json());
    }
    let SceneFile::Fog { lights, size, .. } = paper_scene("sphere", SIZE).unwrap() else {
        panic!("a fog scene")
    };
    let bare = SceneFile::Fog {
        lights,
        size,
        render: None,
    };
    let SceneFile::Fog { render, .. } = round_trip(&bare, "render_block_none") else {
        panic!("a fog scene")
    };
    assert_eq!(render, None);
    for name in ["sphere", "sculpture", "spotlights"] {
        let SceneFile::Fog { render, .. } = paper_scene(name, SIZE).unwrap() else {
            panic!("a fog scene")
        };
        assert_eq!(render, Some(FogSettings::paper(name)), "{name}");
    }
    assert_ne!(FogSettings::paper("sculpture"), base);
}

/// The largest and smallest distance from `center`, in radii, over a grid of points on every
/// triangle of `mesh`.
fn radial_range(mesh: &Mesh, center: Vec3, radius: f32) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    for t in mesh.world_triangles(&glam::Mat4::IDENTITY) {
        for i in 0..=8 {
            for j in 0..=8 - i {
                let (u, v) = (i as f32 / 8.0, j as f32 / 8.0);
                let p = t[0] + u * (t[1] - t[0]) + v * (t[2] - t[0]);
                let r = p.distance(center) / radius;
                lo = lo.min(r);
                hi = hi.max(r);
            }
        }
    }
    (lo, hi)
}

/// The fog scene of `text`'s sphere (read without a tessellation), lit as the issue's.
const ANALYTIC: &str = r#"{ "width": 96, "height": 64,
  "camera": { "eye": [0, 2, 8], "target": [0, 1, 0], "up": [0, 1, 0], "fov_y_deg": 45, "near": 0.1, "far": 100 },
  "medium": { "beta": 0.05 },
  "lights": [ { "kind": "point", "position": [2, 5, 1], "intensity": [40, 40, 40] } ],
  "occluders": [ { "sphere": { "center": [0, 1, 0], "radius": 1 SEGMENTS } } ] }"#;

fn analytic(segments: &str) -> crepuscular_dev::scenes::SceneDesc {
    let dir = tmp("analytic");
    match SceneFile::parse(&ANALYTIC.replace("SEGMENTS", segments), &dir, "analytic").unwrap() {
        SceneFile::Fog { mut lights, .. } => lights.remove(0),
        SceneFile::Env { .. } => panic!("a fog scene"),
    }
}

#[test]
fn an_analytic_sphere_is_tessellated_within_0_3_percent() {
    use crepuscular_dev::metrics::relative_rmse_mae;
    use crepuscular_dev::reference::{render_with_progress, volumetric_scene};
    let center = Vec3::new(0.0, 1.0, 0.0);
    let default = analytic("");
    let (lo, hi) = radial_range(&default.occluders[0].mesh, center, 1.0);
    println!(
        "{SPHERE_SEGMENTS}×{SPHERE_RINGS}: the surface lies between {lo:.5} and {hi:.5} radii"
    );
    assert!(hi <= 1.0 + 1e-5 && lo >= 0.999, "{lo} .. {hi}");
    // The exact in-scattering of the sphere as read, and of coarser ones, against a
    // sphere 16 times closer still (512×256: within 0.004 % of the radius), at 96×64.
    let image = |scene: &crepuscular_dev::scenes::SceneDesc| {
        render_with_progress(&volumetric_scene(scene), 96, 64, 1e-5, |_| {})
    };
    let fine = image(&analytic(", \"segments\": 512, \"rings\": 256"));
    let read = relative_rmse_mae(&image(&default), &fine).0;
    let examples = relative_rmse_mae(
        &image(&analytic(", \"segments\": 64, \"rings\": 32")),
        &fine,
    )
    .0;
    let coarse = relative_rmse_mae(&image(&analytic(", \"segments\": 12, \"rings\": 6")), &fine).0;
    println!(
        "relative RMSE against 512×256: as read {read:.5}, 64×32 {examples:.5}, 12×6 {coarse:.5}"
    );
    assert!(
        read <= 0.003,
        "the sphere as read is {read} from the analytic one"
    );
    // A coarse tessellation does not meet the bound: the test can tell.
    assert!(coarse > 0.003, "12×6 was expected to miss 0.3 %: {coarse}");
}

#[test]
fn bad_files_are_clear_errors() {
    let dir = tmp("bad");
    let good = r#"{ "width": 32, "height": 24,
      "camera": { "eye": [0, 2, 8], "target": [0, 1, 0], "up": [0, 1, 0], "fov_y_deg": 45, "near": 0.1, "far": 100 },
      "medium": { "beta": 0.05 },
      "lights": [ { "kind": "point", "position": [2, 5, 1], "intensity": [40, 40, 40] } ],
      "occluders": [ { "sphere": { "center": [0, 1, 0], "radius": 1 } } ] }"#;
    assert!(SceneFile::parse(good, &dir, "good").is_ok());
    for (bad, wanted) in [
        ("{", "not JSON"),
        (
            &good.replace("\"width\": 32", "\"width\": 0") as &str,
            "width",
        ),
        (&good.replace("\"radius\": 1", "\"radius\": -1"), "radius"),
        (&good.replace("\"sphere\"", "\"torus\""), "torus"),
        (
            &good.replace("\"kind\": \"point\"", "\"kind\": \"laser\""),
            "laser",
        ),
        (
            &good.replace("\"target\": [0, 1, 0]", "\"target\": [0, 2, 8]"),
            "camera",
        ),
        (
            &good.replace("\"fov_y_deg\": 45", "\"fov_y_deg\": 1e40"),
            "fov_y_deg",
        ),
        (&good.replace("[2, 5, 1]", "[2, 5]"), "position"),
        (
            &good.replace(
                "{ \"sphere\": { \"center\": [0, 1, 0], \"radius\": 1 } }",
                "{ \"mesh\": { \"obj\": \"missing.obj\" } }",
            ),
            "missing.obj",
        ),
        (
            &good.replace(
                "\"medium\": { \"beta\": 0.05 }",
                "\"medium\": { \"beta\": -1 }",
            ),
            "beta",
        ),
        (
            &good.replace(
                "\"medium\"",
                "\"render\": { \"method\": \"magic\" }, \"medium\"",
            ),
            "render.method",
        ),
        (
            &good.replace(
                "\"medium\"",
                "\"render\": { \"scale\": \"tiny\" }, \"medium\"",
            ),
            "render.scale",
        ),
        (
            &good.replace(
                "\"medium\"",
                "\"render\": { \"upsample\": \"bilateral\" }, \"medium\"",
            ),
            "spatial_sigma",
        ),
    ] {
        match SceneFile::parse(bad, &dir, "bad") {
            Ok(_) => panic!("accepted a bad file (wanted an error naming {wanted:?}):\n{bad}"),
            Err(e) => {
                println!("{wanted}: {e}");
                assert!(
                    e.contains(wanted),
                    "the error {e:?} does not name {wanted:?}"
                );
            }
        }
    }
}

#[test]
fn render_scene_renders_a_file_against_the_reference() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let dir = tmp("render_scene");
    let scene = paper_scene("sphere", (48, 32)).unwrap();
    let file = scene.write(&dir, "small", (48, 32)).unwrap();
    let argv: Vec<String> = [
        "render_scene",
        file.to_str().unwrap(),
        "--method",
        "brute-force",
        "--steps",
        "150",
        "--scale",
        "full",
        "--reference",
        "--out",
        dir.join("out").to_str().unwrap(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let args = RenderSceneArgs::parse(&argv).unwrap().expect("not --help");
    assert_eq!(
        args.options.fog.method,
        FogMethod::BruteForce { steps: 150 },
        "--method brute-force --steps 150"
    );
    let report = render_scene(&ctx, &args, &|_| {}).expect("render_scene");
    for p in &report.written {
        assert!(p.is_file(), "{} not written", p.display());
    }
    let names: Vec<String> = report
        .written
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    for wanted in [
        "sphere.png",
        "sphere.exr",
        "sphere_scene.json",
        "sphere_reference.exr",
        "sphere_error.exr",
        "sphere_error.png",
    ] {
        assert!(
            names.iter().any(|n| n == wanted),
            "{wanted} missing from {names:?}"
        );
    }
    let e = report.rel_rmse.expect("--reference gives the error");
    println!(
        "{}brute force 150 at 48×32: relative RMSE {e:.4}",
        report.plans
    );
    assert!(e.is_finite() && e < 0.1, "relative RMSE {e}");
    // The file it wrote reads back, with what this run rendered in its "render" block: the
    // command line's method and scale over the file's own (the sphere's example defaults).
    let back = SceneFile::read(&dir.join("out/sphere_scene.json")).expect("reads back");
    let SceneFile::Fog { render, .. } = back else {
        panic!("a fog scene")
    };
    assert_eq!(
        render,
        Some(FogSettings {
            method: FogMethod::BruteForce { steps: 150 },
            scale: Scale::Full,
            ..FogSettings::paper("sphere")
        })
    );
    // A method of the other pass is a clear error, not a silent default.
    let wrong = RenderSceneArgs {
        method: Some(Method::parse("sun-and-sky", 1).unwrap()),
        ..args.clone()
    };
    let e = render_scene(&ctx, &wrong, &|_| {}).expect_err("an environment method on fog");
    println!("{e}");
    assert!(e.contains("fog scene"), "{e}");
    // A missing file too.
    let missing = RenderSceneArgs {
        file: dir.join("nothing_scene.json"),
        ..args.clone()
    };
    assert!(render_scene(&ctx, &missing, &|_| {}).is_err());
}
