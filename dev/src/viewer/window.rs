//! The viewer's window: winit 0.30 and an egui panel drawn with egui-wgpu onto the window's
//! surface, on the same device as the passes. The view is rendered offscreen by
//! [`super::frame::render_view`] whenever the state changes and shown 1:1 as an egui image; the
//! panel's sliders, the keys and the mouse become [`Control`]s.
//!
//! Keys: W A S D (forward, left, back, right), Q E (down, up), P writes PNG, EXR and the scene
//! file of the current view into the output folder, Esc quits. Mouse over the view: the left
//! button turns the camera, the right button drags the light.

use super::frame::{StageTimes, ViewFrame, plan_text, render_view};
use super::panel::settings_ui;
use super::surface::{context_for, record_readback, save_readback};
use super::{Control, ViewerState};
use crate::image_io::tone_map_srgb8;
use crate::scene_file::{ErrorImage, reference_error, write_outputs};
use crepuscular::gpu::{GpuContext, GpuTimer};
use glam::Vec3;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::WindowEvent;
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::window::{Window, WindowId};

/// The panel's width, pixels.
const PANEL_WIDTH: u32 = 330;

/// What the window shows and does.
pub struct WindowOptions {
    /// The scene and settings to start from.
    pub state: ViewerState,
    /// Quit after this many frames (showing an up-to-date view).
    pub frames: Option<u32>,
    /// Write the window's view, as shown on screen, to this PNG when quitting after `frames`.
    pub screenshot: Option<PathBuf>,
    /// Start with "compare with reference" on (with `frames`, the frames count once the
    /// comparison is shown).
    pub compare: bool,
    /// Write the whole window to this PNG when quitting after `frames`.
    pub window_screenshot: Option<PathBuf>,
    /// Where P writes its files.
    pub out: PathBuf,
}

/// Opens the window and runs until it is closed (or `frames` have been shown). Errors: no
/// display (neither `DISPLAY` nor `WAYLAND_DISPLAY` set, or the display cannot be opened), no
/// adapter that can present to the window, a failed render or screenshot.
pub fn run(options: WindowOptions) -> Result<(), String> {
    let no_display = |why: String| {
        format!(
            "no display: {why}. The viewer needs a window: set DISPLAY (X11) or WAYLAND_DISPLAY, or run it under `xvfb-run`; `render_scene` renders without one"
        )
    };
    let unset = |k: &str| std::env::var_os(k).is_none_or(|v| v.is_empty());
    if unset("DISPLAY") && unset("WAYLAND_DISPLAY") {
        return Err(no_display(
            "neither DISPLAY nor WAYLAND_DISPLAY is set".into(),
        ));
    }
    let mut builder = EventLoop::builder();
    // The tests run the viewer on a test thread; winit allows that on X11 and Wayland.
    #[cfg(all(unix, not(target_os = "macos")))]
    {
        winit::platform::x11::EventLoopBuilderExtX11::with_any_thread(&mut builder, true);
        winit::platform::wayland::EventLoopBuilderExtWayland::with_any_thread(&mut builder, true);
    }
    let event_loop = builder.build().map_err(|e| no_display(e.to_string()))?;
    let compare = options.compare;
    let mut app = App {
        options,
        gfx: None,
        error: None,
        frame: None,
        texture: None,
        error_texture: None,
        times: StageTimes::default(),
        shown: 0,
        compare,
        live: false,
        failed: None,
        job: None,
        compared: None,
        message: String::new(),
    };
    event_loop.run_app(&mut app).map_err(|e| e.to_string())?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// The window, its surface, the device and egui.
struct Gfx {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    ctx: GpuContext,
    timer: GpuTimer,
    egui: egui::Context,
    egui_state: egui_winit::State,
    renderer: egui_wgpu::Renderer,
}

/// A reference being computed on another thread.
struct Job {
    revision: u64,
    progress: Arc<AtomicU32>,
    result: Arc<Mutex<Option<Result<ErrorImage, String>>>>,
}

struct App {
    options: WindowOptions,
    gfx: Option<Gfx>,
    error: Option<String>,
    frame: Option<ViewFrame>,
    texture: Option<egui::TextureHandle>,
    error_texture: Option<(u64, f64, egui::TextureHandle)>,
    times: StageTimes,
    shown: u32,
    compare: bool,
    /// Render every frame (for the rolling medians), not only after a change.
    live: bool,
    /// The state revision whose render failed (not retried until the state changes).
    failed: Option<u64>,
    job: Option<Job>,
    compared: Option<(u64, ErrorImage)>,
    message: String,
}

impl App {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: String) {
        self.error = Some(e);
        event_loop.exit();
    }

    /// Renders the view if the state changed since the last one.
    fn refresh_view(&mut self) -> Result<(), String> {
        let gfx = self.gfx.as_mut().ok_or("no window")?;
        let state = &self.options.state;
        if self
            .frame
            .as_ref()
            .is_some_and(|f| f.revision == state.revision)
        {
            return Ok(());
        }
        if self.failed == Some(state.revision) {
            return Ok(());
        }
        // A setting the pass refuses (LightVolume without FLOAT32_BLENDABLE, say) is shown in
        // the panel and the last good view kept; only a scripted run (`--frames`) stops.
        let frame = match render_view(&gfx.ctx, state, Some(&mut gfx.timer)) {
            Ok(f) => f,
            Err(e) if self.options.frames.is_none() => {
                self.message = format!("cannot render this: {e}");
                self.failed = Some(state.revision);
                return Ok(());
            }
            Err(e) => return Err(e),
        };
        self.failed = None;
        self.times.push(&frame.scopes);
        let (w, h) = frame.rendered.size;
        let image = egui::ColorImage::from_rgb([w as usize, h as usize], &frame.srgb);
        self.texture = Some(
            gfx.egui
                .load_texture("view", image, egui::TextureOptions::NEAREST),
        );
        self.frame = Some(frame);
        Ok(())
    }

    /// Starts, collects or shows the reference comparison.
    fn update_compare(&mut self) {
        let Some(frame) = &self.frame else { return };
        if let Some(job) = &self.job {
            let done = job.result.lock().ok().and_then(|mut r| r.take());
            if let Some(result) = done {
                let revision = job.revision;
                self.job = None;
                match result {
                    Ok(e) => self.compared = Some((revision, e)),
                    Err(e) => self.message = format!("reference failed: {e}"),
                }
            }
        }
        let current = self
            .compared
            .as_ref()
            .is_some_and(|(r, _)| *r == frame.revision);
        if self.compare && !current && self.job.is_none() {
            let progress = Arc::new(AtomicU32::new(0));
            let result = Arc::new(Mutex::new(None));
            let (scene, rendered) = (self.options.state.frame_scene(), frame.rendered.clone());
            let options = self.options.state.render_options();
            let (p, r) = (progress.clone(), result.clone());
            std::thread::spawn(move || {
                let tick = |f: f32| p.store((f * 1e6) as u32, Ordering::Relaxed);
                let e = reference_error(&scene, &rendered, &options, &tick);
                if let Ok(mut slot) = r.lock() {
                    *slot = Some(e);
                }
            });
            self.job = Some(Job {
                revision: frame.revision,
                progress,
                result,
            });
        }
        if let (Some((revision, e)), Some(gfx)) = (&self.compared, &self.gfx) {
            let stale = self
                .error_texture
                .as_ref()
                .is_none_or(|(r, _, _)| r != revision);
            if stale {
                let (w, h) = frame.rendered.size;
                let srgb = tone_map_srgb8(&e.error, frame.rendered.exposure * 4.0);
                let image = egui::ColorImage::from_rgb([w as usize, h as usize], &srgb);
                let t = gfx
                    .egui
                    .load_texture("error", image, egui::TextureOptions::NEAREST);
                self.error_texture = Some((*revision, e.rel_rmse, t));
            }
        }
    }

    /// Writes PNG, EXR and the scene file of the current view.
    fn save(&mut self) {
        let Some(frame) = &self.frame else { return };
        let scene = self.options.state.frame_scene();
        let stem = format!("viewer_{}", scene.name());
        self.message = match write_outputs(&self.options.out, &stem, &scene, &frame.rendered) {
            Ok(paths) => format!(
                "wrote {}",
                paths
                    .iter()
                    .map(|p| p.display().to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            Err(e) => format!("save failed: {e}"),
        };
    }

    /// The panel and the view; returns the controls they produced and the view's rectangle
    /// (points).
    fn ui(&mut self, ui: &mut egui::Ui) -> (Vec<Control>, Option<egui::Rect>, bool) {
        let mut controls = Vec::new();
        let mut save = false;
        let state = &self.options.state;
        egui::Panel::left("settings")
            .exact_size(PANEL_WIDTH as f32)
            .resizable(false)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| {
                    settings_ui(ui, state, &mut controls);
                    ui.separator();
                    ui.checkbox(&mut self.compare, "compare with reference");
                    if let Some(job) = &self.job {
                        let f = job.progress.load(Ordering::Relaxed) as f32 / 1e6;
                        ui.add(egui::ProgressBar::new(f).text("reference…"));
                    }
                    if let Some((_, rel, _)) = &self.error_texture {
                        ui.label(format!("relative RMSE against the reference: {rel:.4}"));
                    }
                    if ui.button("write PNG, EXR and scene file (P)").clicked() {
                        save = true;
                    }
                    if !self.message.is_empty() {
                        ui.label(&self.message);
                    }
                    ui.separator();
                    ui.checkbox(&mut self.live, "render every frame (live times)");
                    ui.label("GPU time per stage (median of the last frames)");
                    for (name, ms, n) in self.times.medians() {
                        ui.monospace(format!("{name:<20} {ms:8.2} ms  ({n})"));
                    }
                    ui.separator();
                    if let Some(frame) = &self.frame {
                        ui.monospace(plan_text(frame));
                    }
                });
            });
        let mut rect = None;
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| {
                if let Some(t) = &self.texture {
                    let size = t.resolution_vec2() / ui.ctx().pixels_per_point();
                    let r = ui.add(egui::Image::new((t.id(), size)).sense(egui::Sense::drag()));
                    rect = Some(r.rect);
                    let d = r.drag_delta();
                    if r.dragged_by(egui::PointerButton::Primary) && d != egui::Vec2::ZERO {
                        controls.push(Control::Look(d.x * 0.005, -d.y * 0.005));
                    }
                    if r.dragged_by(egui::PointerButton::Secondary) && d != egui::Vec2::ZERO {
                        controls.push(Control::DragLight(d.x * 0.02, -d.y * 0.02));
                    }
                }
                if self.compare
                    && let Some((_, _, t)) = &self.error_texture
                {
                    ui.label("|render − reference| (×4 exposure)");
                    ui.add(egui::Image::new((
                        t.id(),
                        t.resolution_vec2() / ui.ctx().pixels_per_point(),
                    )));
                }
            });
        let keys = ui.input(|i| {
            let k = |key| if i.key_down(key) { 1.0 } else { 0.0 };
            (
                Vec3::new(
                    k(egui::Key::D) - k(egui::Key::A),
                    k(egui::Key::E) - k(egui::Key::Q),
                    k(egui::Key::W) - k(egui::Key::S),
                ),
                i.key_pressed(egui::Key::P),
            )
        });
        if !ui.ctx().egui_wants_keyboard_input() && keys.0 != Vec3::ZERO {
            controls.push(Control::Fly(keys.0 * 0.2));
        }
        (controls, rect, save || keys.1)
    }

    fn redraw(&mut self, event_loop: &ActiveEventLoop) -> Result<(), String> {
        self.refresh_view()?;
        self.update_compare();
        if self.options.frames.is_some() && self.message.starts_with("reference failed") {
            return Err(self.message.clone());
        }
        let gfx = self.gfx.as_mut().ok_or("no window")?;
        let raw = gfx.egui_state.take_egui_input(&gfx.window);
        let egui_ctx = gfx.egui.clone();
        let mut out = (Vec::new(), None, false);
        let full = egui_ctx.run_ui(raw, |ui| out = self.ui(ui));
        let (controls, rect, save) = out;
        let gfx = self.gfx.as_mut().ok_or("no window")?;
        gfx.egui_state
            .handle_platform_output(&gfx.window, full.platform_output);
        let jobs = gfx.egui.tessellate(full.shapes, full.pixels_per_point);
        let device = &gfx.ctx.device;
        let queue = &gfx.ctx.queue;
        for (id, deltas) in &full.textures_delta.set {
            for delta in deltas {
                gfx.renderer.update_texture(device, queue, *id, delta);
            }
        }
        let surface_texture = match gfx.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            other => {
                gfx.surface.configure(device, &gfx.config);
                gfx.window.request_redraw();
                let _ = other;
                return Ok(());
            }
        };
        let view = surface_texture.texture.create_view(&Default::default());
        let screen = egui_wgpu::ScreenDescriptor {
            size_in_pixels: [gfx.config.width, gfx.config.height],
            pixels_per_point: full.pixels_per_point,
        };
        let mut encoder = device.create_command_encoder(&Default::default());
        let extra = gfx
            .renderer
            .update_buffers(device, queue, &mut encoder, &jobs, &screen);
        {
            let mut pass = encoder
                .begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("egui"),
                    color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                        view: &view,
                        depth_slice: None,
                        resolve_target: None,
                        ops: wgpu::Operations {
                            load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                            store: wgpu::StoreOp::Store,
                        },
                    })],
                    depth_stencil_attachment: None,
                    timestamp_writes: None,
                    occlusion_query_set: None,
                    multiview_mask: None,
                })
                .forget_lifetime();
            gfx.renderer.render(&mut pass, &jobs, &screen);
        }
        // Up to date: the view is the state's, and with the comparison on, so is the error.
        let up_to_date = self.frame.as_ref().is_some_and(|f| {
            f.revision == self.options.state.revision
                && (!self.compare
                    || self
                        .error_texture
                        .as_ref()
                        .is_some_and(|(r, _, _)| *r == f.revision))
        });
        if up_to_date {
            self.shown += 1;
        }
        let last = self.options.frames.is_some_and(|n| self.shown >= n);
        // The screenshots: the view as shown (cropped to its rectangle) and the whole window.
        let mut shots: Vec<(PathBuf, [u32; 4])> = Vec::new();
        if last {
            let (cw, ch) = (gfx.config.width, gfx.config.height);
            if let (Some(path), Some(rect)) = (&self.options.screenshot, rect) {
                let ppp = full.pixels_per_point;
                let (x, y) = (
                    (rect.min.x * ppp).round() as u32,
                    (rect.min.y * ppp).round() as u32,
                );
                let (w, h) = self.frame.as_ref().map_or((1, 1), |f| f.rendered.size);
                let (x, y) = (x.min(cw - 1), y.min(ch - 1));
                shots.push((path.clone(), [x, y, w.min(cw - x), h.min(ch - y)]));
            }
            if let Some(path) = &self.options.window_screenshot {
                shots.push((path.clone(), [0, 0, cw, ch]));
            }
        }
        let readbacks: Vec<_> = shots
            .iter()
            .map(|(_, r)| record_readback(device, &mut encoder, &surface_texture.texture, *r))
            .collect();
        queue.submit(extra.into_iter().chain([encoder.finish()]));
        for ((path, r), buffer) in shots.iter().zip(readbacks) {
            let bytes: Vec<u8> = gfx.ctx.read_buffer(&buffer).map_err(|e| e.to_string())?;
            save_readback(path, &bytes, (r[2], r[3]), gfx.config.format)?;
        }
        gfx.window.pre_present_notify();
        gfx.ctx.queue.present(surface_texture);
        for id in &full.textures_delta.free {
            gfx.renderer.free_texture(id);
        }
        if last {
            event_loop.exit();
            return Ok(());
        }
        let mut changed = false;
        for c in controls {
            changed |= self.options.state.apply(c);
        }
        if save {
            self.save();
        }
        let gfx = self.gfx.as_ref().ok_or("no window")?;
        if changed || self.live || self.options.frames.is_some() || self.job.is_some() {
            gfx.window.request_redraw();
        }
        Ok(())
    }
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.gfx.is_some() {
            return;
        }
        match Gfx::new(event_loop, self.options.state.size) {
            Ok(gfx) => {
                gfx.window.request_redraw();
                self.gfx = Some(gfx);
            }
            Err(e) => self.fail(event_loop, e),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(gfx) = self.gfx.as_mut() else { return };
        let response = gfx.egui_state.on_window_event(&gfx.window, &event);
        match event {
            WindowEvent::CloseRequested => event_loop.exit(),
            WindowEvent::KeyboardInput { event: key, .. }
                if key.physical_key
                    == winit::keyboard::PhysicalKey::Code(winit::keyboard::KeyCode::Escape) =>
            {
                event_loop.exit()
            }
            WindowEvent::Resized(size) => {
                gfx.config.width = size.width.max(1);
                gfx.config.height = size.height.max(1);
                gfx.surface.configure(&gfx.ctx.device, &gfx.config);
                gfx.window.request_redraw();
            }
            WindowEvent::RedrawRequested => {
                if let Err(e) = self.redraw(event_loop) {
                    self.fail(event_loop, e);
                }
            }
            _ => {
                if response.repaint {
                    gfx.window.request_redraw();
                }
            }
        }
    }
}

impl Gfx {
    fn new(event_loop: &ActiveEventLoop, view: (u32, u32)) -> Result<Gfx, String> {
        let size = PhysicalSize::new(view.0 + PANEL_WIDTH, view.1.max(560));
        let window = Arc::new(
            event_loop
                .create_window(
                    Window::default_attributes()
                        .with_title("crepuscular viewer")
                        .with_inner_size(size)
                        .with_resizable(true),
                )
                .map_err(|e| format!("cannot open a window: {e}"))?,
        );
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle_from_env(
                Box::new(event_loop.owned_display_handle()),
            ));
        let surface = instance
            .create_surface(window.clone())
            .map_err(|e| format!("cannot create a surface: {e}"))?;
        let ctx = pollster::block_on(context_for(&instance, &surface))?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&ctx.adapter, size.width.max(1), size.height.max(1))
            .ok_or("the adapter cannot present to this window")?;
        let caps = surface.get_capabilities(&ctx.adapter);
        if caps.usages.contains(wgpu::TextureUsages::COPY_SRC) {
            config.usage |= wgpu::TextureUsages::COPY_SRC;
        }
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&ctx.device, &config);
        let timer = GpuTimer::new(&ctx.device, &ctx.queue, 512);
        let egui = egui::Context::default();
        let max_side = ctx.device.limits().max_texture_dimension_2d as usize;
        let egui_state = egui_winit::State::new(
            egui.clone(),
            egui::ViewportId::ROOT,
            &window,
            Some(window.scale_factor() as f32),
            None,
            Some(max_side),
        );
        // No dithering: the view is shown exactly as rendered (the tests compare it).
        let options = egui_wgpu::RendererOptions {
            dithering: false,
            ..Default::default()
        };
        let renderer = egui_wgpu::Renderer::new(&ctx.device, config.format, options);
        Ok(Gfx {
            window,
            surface,
            config,
            ctx,
            timer,
            egui,
            egui_state,
            renderer,
        })
    }
}
