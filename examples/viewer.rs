//! The interactive viewer: a window with the scene and an egui panel (method, steps, scale,
//! β, filter, light texture; N, bands, window, glossy samples), live GPU times per stage and
//! the plan. Fly with W A S D Q E and the left mouse button, drag the light with the right
//! one, P writes PNG, EXR and the scene file of the view. Everything but the window lives in
//! `crepuscular_dev::viewer` (testable without one).
//!
//! ```text
//! cargo run --release --example viewer -- [--paper sphere|sculpture|spotlights|boxes|robot] [--scene FILE]
//!     [--width 480 --height 360] [--frames N --screenshot FILE] [--out out/viewer]
//! ```
//!
//! Without a display (neither `DISPLAY` nor `WAYLAND_DISPLAY`) it says so and exits with 1.

fn main() {
    let argv: Vec<String> = std::env::args().collect();
    if let Err(e) = crepuscular_dev::viewer::cli::viewer_main(&argv) {
        eprintln!("viewer: {e}");
        std::process::exit(1);
    }
}
