//! The viewer as a person uses it: in a real window under Xvfb on lavapipe (`--frames N
//! --screenshot FILE`), the view on screen matches the offscreen render of the same view
//! (FLIP); without a display it says so and exits with an error; a slider change (through the
//! state the panel drives) changes the plan and the image; the fly camera and the light drag
//! move what they should.
//!
//! The window runs in a child process (this test binary, running the ignored `viewer_process`
//! with the arguments in `CREPUSCULAR_VIEWER_ARGS`), so that it gets its own `DISPLAY` and its
//! exit status is the viewer's. With `CI` set, a missing `Xvfb` fails the test (install it with
//! `.ci/install-deps.sh`); elsewhere the window test is skipped with a message.

use crepuscular::gpu::GpuContext;
use crepuscular::volumetric::ShadowFilter;
use crepuscular_dev::metrics::relative_rmse_mae;
use crepuscular_dev::scene_file::paper_scene;
use crepuscular_dev::viewer::frame::{flip_mean_p99, plan_text, render_view};
use crepuscular_dev::viewer::{Control, FogMethod, ViewerState};
use glam::Vec3;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// The view's size: small, so that the window test takes seconds on lavapipe.
const SIZE: (u32, u32) = (96, 64);

/// Separates the arguments in `CREPUSCULAR_VIEWER_ARGS`.
const SEPARATOR: char = '\u{1f}';

#[test]
#[ignore = "the viewer itself, run in a child process by the tests below with DISPLAY set"]
fn viewer_process() {
    let args = std::env::var("CREPUSCULAR_VIEWER_ARGS").expect("CREPUSCULAR_VIEWER_ARGS");
    let argv: Vec<String> = std::iter::once("viewer".to_string())
        .chain(args.split(SEPARATOR).map(String::from))
        .collect();
    if let Err(e) = crepuscular_dev::viewer::cli::viewer_main(&argv) {
        eprintln!("viewer: {e}");
        std::process::exit(1);
    }
}

/// Runs the viewer with `args` on `display` (none: no `DISPLAY`, no `WAYLAND_DISPLAY`), killed
/// after `limit`.
fn run_viewer(display: Option<&str>, args: &[&str], limit: Duration) -> Output {
    let mut c = Command::new(std::env::current_exe().expect("this test binary"));
    c.args(["viewer_process", "--exact", "--ignored", "--nocapture"])
        .env("CREPUSCULAR_VIEWER_ARGS", args.join(&SEPARATOR.to_string()))
        .env_remove("WAYLAND_DISPLAY")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    match display {
        Some(d) => c.env("DISPLAY", d),
        None => c.env_remove("DISPLAY"),
    };
    let mut child = c.spawn().expect("spawn the viewer");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > limit {
            let _ = child.kill();
            let out = child.wait_with_output().expect("output");
            panic!(
                "the viewer ran past {limit:?}; stderr:\n{}",
                String::from_utf8_lossy(&out.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    child.wait_with_output().expect("output")
}

/// An X server of our own, killed when dropped.
struct Xvfb {
    child: Child,
    display: String,
}

impl Drop for Xvfb {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Starts `Xvfb` on a free display, or `None` (with a message) where it is missing and `CI`
/// is not set; with `CI` set a missing `Xvfb` panics.
fn xvfb() -> Option<Xvfb> {
    let ci = std::env::var_os("CI").is_some_and(|v| !v.is_empty());
    let n = (100 + std::process::id() % 400..600)
        .find(|n| !Path::new(&format!("/tmp/.X{n}-lock")).exists())
        .expect("a free X display number");
    let spawned = Command::new("Xvfb")
        .args([
            &format!(":{n}"),
            "-screen",
            "0",
            "1024x768x24",
            "-nolisten",
            "tcp",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn();
    let child = match spawned {
        Ok(c) => c,
        Err(e) if ci => panic!("CI: cannot start Xvfb ({e}); install it with .ci/install-deps.sh"),
        Err(e) => {
            eprintln!("skipping the window test: cannot start Xvfb ({e}); apt-get install xvfb");
            return None;
        }
    };
    let server = Xvfb {
        child,
        display: format!(":{n}"),
    };
    let socket = PathBuf::from(format!("/tmp/.X11-unix/X{n}"));
    let start = Instant::now();
    while !socket.exists() {
        assert!(
            start.elapsed() < Duration::from_secs(20),
            "Xvfb :{n} did not open {} in 20 s",
            socket.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    Some(server)
}

fn sphere_state() -> ViewerState {
    ViewerState::new(paper_scene("sphere", SIZE).unwrap(), SIZE)
}

#[test]
fn the_window_shows_the_offscreen_render_of_the_same_view() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let Some(x) = xvfb() else { return };
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer");
    std::fs::create_dir_all(&dir).unwrap();
    let shot = dir.join("screenshot.png");
    let _ = std::fs::remove_file(&shot);
    let (w, h) = (SIZE.0.to_string(), SIZE.1.to_string());
    let start = Instant::now();
    let out = run_viewer(
        Some(&x.display),
        &[
            "--paper",
            "sphere",
            "--width",
            &w,
            "--height",
            &h,
            "--frames",
            "3",
            "--screenshot",
            shot.to_str().unwrap(),
        ],
        Duration::from_secs(120),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!(
        "viewer on {}: {:?} in {:.1} s\n{stderr}",
        x.display,
        out.status,
        start.elapsed().as_secs_f64()
    );
    assert!(out.status.success(), "the viewer failed: {stderr}");
    assert!(
        stderr.contains("llvmpipe") || std::env::var_os("CI").is_none(),
        "not on lavapipe"
    );
    let screen = image::open(&shot).expect("the screenshot").to_rgb8();
    assert_eq!(screen.dimensions(), SIZE, "the screenshot is the view");
    let offscreen = render_view(&ctx, &sphere_state(), None).expect("offscreen view");
    let (mean, p99) = flip_mean_p99(&offscreen.srgb, screen.as_raw(), SIZE);
    println!("window against offscreen: FLIP mean {mean:.5}, p99 {p99:.5}");
    assert!(
        mean <= 0.01 && p99 <= 0.05,
        "the window shows something else: FLIP mean {mean}, p99 {p99} (screenshot {})",
        shot.display()
    );
    // Not a blank or uniform screen: the sphere is there.
    let lum: Vec<u32> = screen
        .pixels()
        .map(|p| u32::from(p[0]) + u32::from(p[1]))
        .collect();
    let (lo, hi) = (lum.iter().min().unwrap(), lum.iter().max().unwrap());
    assert!(hi - lo > 60, "a flat screenshot: {lo}..{hi}");
}

#[test]
fn without_a_display_it_says_so_and_fails() {
    let out = run_viewer(None, &["--paper", "sphere"], Duration::from_secs(60));
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!("{:?}: {stderr}", out.status);
    assert!(
        !out.status.success(),
        "exited with success without a display"
    );
    assert!(stderr.contains("no display"), "no clear message: {stderr}");
}

#[test]
fn a_slider_changes_the_plan_and_the_image() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mut state = sphere_state();
    assert!(state.apply(Control::FogMethod(FogMethod::BruteForce)));
    let before = render_view(&ctx, &state, None).expect("first view");
    // The steps slider, dragged from 50 to 4.
    assert!(
        state.apply(Control::Steps(4)),
        "the steps slider changed nothing"
    );
    assert!(
        !state.apply(Control::Steps(4)),
        "the same value again is no change"
    );
    let after = render_view(&ctx, &state, None).expect("second view");
    assert_eq!(after.revision, before.revision + 1);
    let (p0, p1) = (plan_text(&before), plan_text(&after));
    println!("{p0}\n{p1}");
    assert_ne!(p0, p1, "the plan did not change");
    assert!(p0.contains("BruteForce { steps: 50 }"), "{p0}");
    assert!(p1.contains("BruteForce { steps: 4 }"), "{p1}");
    // The in-scattering (linear) the view shows, before against after.
    let (rel, _) = relative_rmse_mae(&after.rendered.measured, &before.rendered.measured);
    let changed = before
        .srgb
        .iter()
        .zip(&after.srgb)
        .filter(|(a, b)| a != b)
        .count();
    println!("in-scattering changed by {rel:.4} (relative RMSE); {changed} sRGB values changed");
    assert!(
        rel > 1e-3 && changed > 0,
        "the image hardly changed: {rel}, {changed}"
    );
}

#[test]
fn the_shadow_filter_choice_adds_the_moments_stage() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mut state = sphere_state();
    let before = render_view(&ctx, &state, None).expect("PCF view");
    assert!(state.apply(Control::ShadowFilter(ShadowFilter::Vsm {
        bleed_reduction: 0.2
    })));
    let after = render_view(&ctx, &state, None).expect("VSM view");
    let (p0, p1) = (plan_text(&before), plan_text(&after));
    let moments = |p: &str| {
        p.lines()
            .find(|l| l.trim_start().starts_with("Moments"))
            .map(|l| l.split_whitespace().nth(1).unwrap_or("").to_string())
    };
    assert_eq!(moments(&p0).as_deref(), Some("Skip"), "{p0}");
    assert_eq!(moments(&p1).as_deref(), Some("Run"), "{p1}");
}

#[test]
fn the_fly_camera_and_the_light_drag_move_what_they_should() {
    let mut state = sphere_state();
    let c0 = state.camera;
    let (_, _, forward) = state.camera_frame();
    state.apply(Control::Fly(Vec3::new(0.0, 0.0, 1.0)));
    assert!(
        (state.camera.eye - (c0.eye + forward)).length() < 1e-5,
        "W moves forward"
    );
    assert!((state.camera.target - (c0.target + forward)).length() < 1e-5);
    let distance = (state.camera.target - state.camera.eye).length();
    state.apply(Control::Look(0.3, 0.1));
    let (_, _, turned) = state.camera_frame();
    assert!(turned.dot(forward) < 0.99, "the mouse turned nothing");
    assert!(((state.camera.target - state.camera.eye).length() - distance).abs() < 1e-4);
    // The light moves in the camera's plane; a spotlight keeps its aim point.
    let mut spot = ViewerState::new(paper_scene("spotlights", SIZE).unwrap(), SIZE);
    let (right_s, _, _) = spot.camera_frame();
    let light = |s: &ViewerState| match &s.scene {
        crepuscular_dev::scene_file::SceneFile::Fog { lights, .. } => lights[0].clone(),
        _ => unreachable!(),
    };
    let l0 = light(&spot);
    assert!(spot.apply(Control::DragLight(0.5, 0.0)));
    let l1 = light(&spot);
    assert!((l1.light.position - (l0.light.position + 0.5 * right_s)).length() < 1e-5);
    let aim = |l: &crepuscular_dev::scenes::SceneDesc| {
        l.light.position + l.spot.as_ref().unwrap().direction
    };
    assert!(
        (aim(&l1) - aim(&l0)).length() < 1e-5,
        "the spotlight lost its aim"
    );
    // The scene choice opens another paper scene with its own camera.
    let revision = spot.revision;
    assert!(spot.apply(Control::PaperScene(3)));
    assert_eq!(spot.scene.name(), "boxes");
    assert_eq!(spot.camera, spot.scene.camera());
    assert_eq!(
        spot.revision,
        revision + 1,
        "a stale view must be re-rendered"
    );
    assert!(!spot.apply(Control::PaperScene(99)), "no such scene");
}

#[test]
fn a_setting_the_pass_refuses_is_an_error_not_a_panic() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    // The light volume blends into float targets, and this context has no FLOAT32_BLENDABLE.
    assert!(
        !ctx.device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE)
    );
    let mut state = ViewerState::new(paper_scene("spotlights", (32, 24)).unwrap(), (32, 24));
    assert!(state.apply(Control::FogMethod(FogMethod::LightVolume)));
    match render_view(&ctx, &state, None) {
        Ok(_) => panic!("LightVolume without FLOAT32_BLENDABLE rendered"),
        Err(e) => {
            println!("{e}");
            assert!(e.contains("FLOAT32_BLENDABLE"), "{e}");
        }
    }
    // The same view with the pass's own choice renders.
    assert!(state.apply(Control::FogMethod(FogMethod::Auto)));
    render_view(&ctx, &state, None).expect("Auto renders the spotlights");
}
