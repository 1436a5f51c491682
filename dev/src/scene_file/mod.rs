//! Reads the scene files that the examples, the benches and the viewer write
//! (`NAME_scene.json`, schema in `docs/scene_files.md`) back into the scenes they describe: a
//! fog scene (one [`SceneDesc`] per light) or an environment-light scene ([`EnvSetup`]), with
//! the geometry that was actually drawn.
//!
//! The writers are [`SceneDesc::write_json_with_lights`] (with [`SceneDesc::write_assets`])
//! and [`crate::env::write_env_json`] (with [`crate::env::write_env_assets`]);
//! [`SceneFile::write`] calls whichever fits. A sphere is read from the OBJ of its
//! tessellation when the file names one (the writers always do), else tessellated here by
//! [`SPHERE_SEGMENTS`] × [`SPHERE_RINGS`], which stays within 0.3 % of the analytic sphere
//! (`tests/scene_files.rs` measures it).

pub mod command;
mod env;
mod fog;
mod json;
mod render;

pub use render::{
    ErrorImage, Method, RenderOptions, Rendered, reference_error, render, render_timed,
    write_outputs,
};

use crate::env::EnvSetup;
use crate::scenes::SceneDesc;
use crepuscular::scene::Camera;
use std::path::{Path, PathBuf};

/// Segments (around) of an analytic sphere read without a tessellation: the UV sphere's
/// faces then lie within 0.15 % of the radius (0.6 % at the examples' 64 × 32).
pub const SPHERE_SEGMENTS: u32 = 128;
/// Rings (pole to pole) of an analytic sphere read without a tessellation.
pub const SPHERE_RINGS: u32 = 64;

/// A scene read from a scene file.
#[derive(Clone, Debug)]
pub enum SceneFile {
    /// A fog scene: one [`SceneDesc`] per light, all with the same camera, medium and
    /// occluders (what `fog::render_fog` takes).
    Fog {
        /// One scene per light.
        lights: Vec<SceneDesc>,
        /// The image size the file was written for.
        size: (u32, u32),
        /// What the image was rendered with (the file's `"render"` block), if the file says:
        /// `render_scene`'s defaults.
        render: Option<crate::fog::FogSettings>,
    },
    /// An environment-light scene.
    Env {
        /// The scene, its map and its exposure.
        setup: Box<EnvSetup>,
        /// The image size the file was written for.
        size: (u32, u32),
    },
}

impl SceneFile {
    /// Reads `path` and the files it names (relative to its folder).
    pub fn read(path: &Path) -> Result<SceneFile, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("scene")
            .trim_end_matches("_scene");
        Self::parse(&text, dir, stem).map_err(|e| format!("{}: {e}", path.display()))
    }

    /// Parses a scene file's text; the files it names are read from `dir`; `stem` names the
    /// scene when the file has no `"name"`.
    pub fn parse(text: &str, dir: &Path, stem: &str) -> Result<SceneFile, String> {
        let root: serde_json::Value =
            serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
        let root = json::Obj::root(&root)?;
        let size = (root.u32("width")?, root.u32("height")?);
        if size.0 == 0 || size.1 == 0 || size.0 > 16384 || size.1 > 16384 {
            return Err(format!(
                "width and height must be 1..=16384, got {}×{}",
                size.0, size.1
            ));
        }
        let camera = json::camera(&root.obj("camera")?)?;
        let name = match root.opt("name") {
            Some(v) => v.as_str().ok_or("\"name\" must be a string")?.to_string(),
            None => stem.to_string(),
        };
        if root.opt("environment").is_some() {
            let setup = env::read(&root, dir, name, camera)?;
            Ok(SceneFile::Env {
                setup: Box::new(setup),
                size,
            })
        } else {
            let lights = fog::read(&root, dir, name, camera)?;
            let render = fog::render_settings(&root)?;
            Ok(SceneFile::Fog {
                lights,
                size,
                render,
            })
        }
    }

    /// Writes `dir/STEM_scene.json` at `size` and every file it names. Returns the scene
    /// file's path.
    pub fn write(&self, dir: &Path, stem: &str, size: (u32, u32)) -> Result<PathBuf, String> {
        std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
        match self {
            SceneFile::Fog { lights, render, .. } => {
                for light in lights {
                    light.write_assets(dir)?;
                }
                crate::fog::write_fog_scene_file(dir, stem, size, lights, render.as_ref())
            }
            SceneFile::Env { setup, .. } => {
                crate::env::write_env_assets(dir, setup)?;
                crate::env::write_env_json(dir, stem, setup, size.0, size.1)
            }
        }
    }

    /// The scene's name (the prefix of the files it names).
    pub fn name(&self) -> &str {
        match self {
            SceneFile::Fog { lights, .. } => &lights[0].name,
            SceneFile::Env { setup, .. } => &setup.name,
        }
    }

    /// The image size the file was written for.
    pub fn size(&self) -> (u32, u32) {
        match self {
            SceneFile::Fog { size, .. } | SceneFile::Env { size, .. } => *size,
        }
    }

    /// The camera.
    pub fn camera(&self) -> Camera {
        match self {
            SceneFile::Fog { lights, .. } => lights[0].camera,
            SceneFile::Env { setup, .. } => setup.scene.camera,
        }
    }

    /// Sets the camera (of every light's scene).
    pub fn set_camera(&mut self, camera: Camera) {
        match self {
            SceneFile::Fog { lights, .. } => lights.iter_mut().for_each(|l| l.camera = camera),
            SceneFile::Env { setup, .. } => setup.scene.camera = camera,
        }
    }

    /// The exposure of the tone-mapped images.
    pub fn exposure(&self) -> f32 {
        match self {
            SceneFile::Fog { lights, .. } => lights[0].exposure,
            SceneFile::Env { setup, .. } => setup.exposure,
        }
    }

    /// Whether this is a fog scene.
    pub fn is_fog(&self) -> bool {
        matches!(self, SceneFile::Fog { .. })
    }
}

/// The paper's five scenes by name: `sphere`, `sculpture`, `spotlights` (fog), `boxes`,
/// `robot` (environment light), at `size`.
pub fn paper_scene(name: &str, size: (u32, u32)) -> Result<SceneFile, String> {
    use crate::scenes::{sculpture_scene, sphere_scene, spotlights_scene};
    let fog = |lights| {
        Ok(SceneFile::Fog {
            lights,
            size,
            render: Some(crate::fog::FogSettings::paper(name)),
        })
    };
    let env = |setup| {
        Ok(SceneFile::Env {
            setup: Box::new(setup),
            size,
        })
    };
    match name {
        "sphere" => fog(vec![sphere_scene()]),
        "sculpture" => fog(vec![sculpture_scene()]),
        "spotlights" => fog(spotlights_scene("spotlights")),
        "boxes" => env(crate::env::boxes_setup(None)),
        "robot" => env(crate::env::robot_setup(None)),
        _ => Err(format!(
            "unknown scene {name:?}: one of {}",
            PAPER_SCENES.join(", ")
        )),
    }
}

/// The names [`paper_scene`] knows.
pub const PAPER_SCENES: [&str; 5] = ["sphere", "sculpture", "spotlights", "boxes", "robot"];
