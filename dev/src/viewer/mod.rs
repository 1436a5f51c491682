//! The viewer's state, testable without a window: the scene being viewed, the fly camera, the
//! light, the settings that the panel's sliders change ([`Control`]), and the scene and
//! options a frame is rendered from. [`frame`] renders a view and times its stages;
//! [`window`] is the winit + egui window that `examples/viewer.rs` opens ([`cli`]: its command
//! line).

pub mod cli;
pub mod frame;
mod panel;
mod surface;
pub mod window;

use crate::fog::FogSettings;
use crate::scene_file::{RenderOptions, SceneFile};
use crate::scenes::{grid_texture, stripes_texture};
use crepuscular::env::{EnvMethod, ShWindow};
use crepuscular::scene::{Camera, LightTexture};
use crepuscular::volumetric::{Method, Scale, ShadowFilter, Upsample};
use glam::{Quat, Vec3};

/// The fog pass's methods, as the panel lists them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FogMethod {
    /// `Method::Hybrid`.
    Hybrid,
    /// `Method::BruteForce`.
    BruteForce,
    /// `Method::LightVolume`.
    LightVolume,
    /// `Method::Auto`.
    Auto,
}

impl FogMethod {
    /// Every method, in the panel's order.
    pub const ALL: [FogMethod; 4] = [
        FogMethod::Hybrid,
        FogMethod::BruteForce,
        FogMethod::LightVolume,
        FogMethod::Auto,
    ];

    /// The pass's method with `steps`.
    pub fn method(self, steps: u32) -> Method {
        match self {
            FogMethod::Hybrid => Method::Hybrid { steps },
            FogMethod::BruteForce => Method::BruteForce { steps },
            FogMethod::LightVolume => Method::LightVolume,
            FogMethod::Auto => Method::Auto { steps },
        }
    }
}

/// The upsampling filter (from the scattering resolution to the target's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    /// `Upsample::DepthThreshold` (the default).
    DepthThreshold,
    /// `Upsample::Bilateral`.
    Bilateral,
}

impl Filter {
    /// The pass's filter.
    pub fn upsample(self) -> Upsample {
        match self {
            Filter::DepthThreshold => Upsample::default(),
            Filter::Bilateral => Upsample::Bilateral {
                spatial_sigma: 1.0,
                depth_sigma: 0.1,
            },
        }
    }
}

/// What a textured spotlight projects (every spotlight of the scene gets it).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightTextureChoice {
    /// Each light's texture as the scene has it.
    Scene,
    /// `LightTexture::cookie(64)`.
    Cookie,
    /// `scenes::stripes_texture(64)`.
    Stripes,
    /// `scenes::grid_texture(64)`.
    Grid,
}

impl LightTextureChoice {
    /// Every choice, in the panel's order.
    pub const ALL: [LightTextureChoice; 4] = [
        LightTextureChoice::Scene,
        LightTextureChoice::Cookie,
        LightTextureChoice::Stripes,
        LightTextureChoice::Grid,
    ];

    fn texture(self) -> Option<LightTexture> {
        match self {
            LightTextureChoice::Scene => None,
            LightTextureChoice::Cookie => Some(LightTexture::cookie(64)),
            LightTextureChoice::Stripes => Some(stripes_texture(64)),
            LightTextureChoice::Grid => Some(grid_texture(64)),
        }
    }
}

/// One change the panel, the keys or the mouse make.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Control {
    /// The fog method.
    FogMethod(FogMethod),
    /// The march's steps (hybrid, brute force, auto's hybrid), 1..=4096.
    Steps(u32),
    /// The scattering resolution.
    Scale(Scale),
    /// The medium's β.
    Beta(f32),
    /// The upsampling filter.
    Filter(Filter),
    /// The shadow-map filter (PCF or variance shadow maps).
    ShadowFilter(ShadowFilter),
    /// The spotlights' texture.
    LightTexture(LightTextureChoice),
    /// The environment method.
    EnvMethod(EnvMethod),
    /// The environment pass's directions N.
    Directions(u32),
    /// SH bands.
    Bands(u32),
    /// The SH window.
    Window(ShWindow),
    /// Glossy samples.
    GlossySamples(u32),
    /// Moves the camera by (right, up, forward) in its own frame, world units.
    Fly(Vec3),
    /// Turns the camera by (yaw, pitch), radians (yaw about world up, pitch about its right).
    Look(f32, f32),
    /// Moves the first light by (right, up) in the camera's frame, world units; a spotlight
    /// keeps pointing at the same point.
    DragLight(f32, f32),
    /// Opens the paper's scene `scene_file::PAPER_SCENES[k]` with each pass's defaults.
    PaperScene(usize),
}

/// The viewer's state: the scene, the camera and light as moved, and the settings.
#[derive(Clone, Debug)]
pub struct ViewerState {
    /// The scene as read (its lights as moved by [`Control::DragLight`]).
    pub scene: SceneFile,
    /// The render size.
    pub size: (u32, u32),
    /// The camera as flown.
    pub camera: Camera,
    /// Fog: the method.
    pub fog_method: FogMethod,
    /// Fog: the steps.
    pub steps: u32,
    /// Fog: the scattering resolution.
    pub scale: Scale,
    /// Fog: β.
    pub beta: f32,
    /// Fog: the upsampling filter.
    pub filter: Filter,
    /// Fog: the spotlights' texture.
    pub light_texture: LightTextureChoice,
    /// Environment: the method, directions N, bands, window and glossy samples.
    pub options: RenderOptions,
    /// Bumped by every [`ViewerState::apply`] that changed something: a frame rendered at an
    /// older revision is stale.
    pub revision: u64,
}

impl ViewerState {
    /// The state of a freshly opened `scene` at `size`, with each pass's defaults.
    pub fn new(scene: SceneFile, size: (u32, u32)) -> ViewerState {
        let fog = FogSettings::default();
        let (fog_method, steps) = match fog.method {
            Method::Hybrid { steps } => (FogMethod::Hybrid, steps),
            Method::BruteForce { steps } => (FogMethod::BruteForce, steps),
            Method::LightVolume => (FogMethod::LightVolume, 50),
            Method::Auto { steps } => (FogMethod::Auto, steps),
        };
        let beta = match &scene {
            SceneFile::Fog { lights, .. } => lights[0].medium.beta,
            SceneFile::Env { .. } => 0.0,
        };
        ViewerState {
            camera: scene.camera(),
            scene,
            size,
            fog_method,
            steps,
            scale: fog.scale,
            beta,
            filter: Filter::DepthThreshold,
            light_texture: LightTextureChoice::Scene,
            options: RenderOptions {
                fog,
                size: Some(size),
                ..Default::default()
            },
            revision: 0,
        }
    }

    /// Applies one change; returns whether anything changed.
    pub fn apply(&mut self, control: Control) -> bool {
        if let Control::PaperScene(k) = control {
            let Some(name) = crate::scene_file::PAPER_SCENES.get(k) else {
                return false;
            };
            let scene = crate::scene_file::paper_scene(name, self.size)
                .expect("PAPER_SCENES are paper_scene's names");
            *self = ViewerState {
                revision: self.revision + 1,
                ..ViewerState::new(scene, self.size)
            };
            return true;
        }
        let before = format!(
            "{:?}",
            (self.snapshot(), self.camera, self.light_positions())
        );
        match control {
            Control::FogMethod(m) => self.fog_method = m,
            Control::Steps(n) => self.steps = n.clamp(1, 4096),
            Control::Scale(s) => self.scale = s,
            Control::Beta(b) => self.beta = b.max(0.0),
            Control::Filter(f) => self.filter = f,
            Control::ShadowFilter(f) => self.options.fog.shadow_filter = f,
            Control::LightTexture(t) => self.light_texture = t,
            Control::EnvMethod(m) => self.options.env_method = m,
            Control::Directions(n) => self.options.env_config.directions = n,
            Control::Bands(n) => self.options.env_config.bands = n,
            Control::Window(w) => self.options.env_config.window = w,
            Control::GlossySamples(n) => self.options.env_config.glossy_samples = n,
            Control::Fly(d) => {
                let (right, up, forward) = self.camera_frame();
                let step = right * d.x + up * d.y + forward * d.z;
                self.camera.eye += step;
                self.camera.target += step;
            }
            Control::Look(yaw, pitch) => {
                let (right, _, forward) = self.camera_frame();
                let turned = Quat::from_axis_angle(self.camera.up.normalize(), -yaw)
                    * Quat::from_axis_angle(right, -pitch)
                    * forward;
                // Never look straight up or down (the look-at camera needs a view direction
                // that is not parallel to up).
                if turned.cross(self.camera.up.normalize()).length() > 0.05 {
                    let distance = (self.camera.target - self.camera.eye).length();
                    self.camera.target = self.camera.eye + turned * distance;
                }
            }
            Control::PaperScene(_) => {}
            Control::DragLight(dx, dy) => {
                let (right, up, _) = self.camera_frame();
                let step = right * dx + up * dy;
                if let SceneFile::Fog { lights, .. } = &mut self.scene {
                    let light = &mut lights[0];
                    light.light.position += step;
                    if let Some(spot) = &mut light.spot {
                        spot.direction -= step;
                    }
                }
            }
        }
        let after = format!(
            "{:?}",
            (self.snapshot(), self.camera, self.light_positions())
        );
        let changed = before != after;
        if changed {
            self.revision += 1;
        }
        changed
    }

    fn snapshot(&self) -> String {
        format!(
            "{:?}",
            (
                self.fog_method,
                self.steps,
                self.scale,
                self.beta.to_bits(),
                self.filter,
                self.options.fog.shadow_filter,
                self.light_texture,
                self.options.env_method,
                &self.options.env_config
            )
        )
    }

    fn light_positions(&self) -> Vec<Vec3> {
        match &self.scene {
            SceneFile::Fog { lights, .. } => lights.iter().map(|l| l.light.position).collect(),
            SceneFile::Env { .. } => Vec::new(),
        }
    }

    /// The camera's right, up and forward unit vectors.
    pub fn camera_frame(&self) -> (Vec3, Vec3, Vec3) {
        let forward = (self.camera.target - self.camera.eye).normalize();
        let right = forward.cross(self.camera.up).normalize();
        (right, right.cross(forward), forward)
    }

    /// The scene a frame renders: the file's, with the camera, β and light texture applied.
    pub fn frame_scene(&self) -> SceneFile {
        let mut scene = self.scene.clone();
        scene.set_camera(self.camera);
        if let SceneFile::Fog { lights, size, .. } = &mut scene {
            *size = self.size;
            for l in lights.iter_mut() {
                l.medium.beta = self.beta;
                if let (Some(spot), Some(t)) = (&mut l.spot, self.light_texture.texture()) {
                    spot.texture = Some(t);
                }
            }
        }
        if let SceneFile::Env { size, .. } = &mut scene {
            *size = self.size;
        }
        scene
    }

    /// The options a frame renders with.
    pub fn render_options(&self) -> RenderOptions {
        let mut options = self.options.clone();
        options.size = Some(self.size);
        options.fog.method = self.fog_method.method(self.steps);
        options.fog.scale = self.scale;
        options.fog.upsample = self.filter.upsample();
        options
    }

    /// Whether the first light is a textured spotlight (the light texture applies).
    pub fn has_spotlight(&self) -> bool {
        matches!(&self.scene, SceneFile::Fog { lights, .. } if lights.iter().any(|l| l.spot.is_some()))
    }
}
