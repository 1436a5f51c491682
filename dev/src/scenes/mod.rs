//! The fog scenes of the examples, the benches and the image tests, and their description
//! files ([`fog`]: the scenes; [`files`]: their files); [`env`]: the environment-light scenes.
//!
//! A [`SceneDesc`] is what the pass, the reference and the scene render all need: a camera,
//! one light (a point light, or a textured spotlight: [`SceneDesc::spot`]), a medium and a list
//! of occluders, each a triangle mesh with a model → world transform, a Lambert albedo and the
//! analytic shape it stands for. The ground plane y = 0 is a [`Mesh::quad`] of half size 200,
//! which covers everything a ray can reach within the far plane (100), so it behaves as the
//! infinite plane the scene file names.
//!
//! [`SceneDesc::write_json`] writes `STEM_scene.json` in the format other renderers read
//! (right-handed, y up, pixel row j = 0 at the top):
//!
//! ```json
//! { "width": 512, "height": 512,
//!   "camera": { "eye": [0, 2, 8], "target": [0, 1, 0], "up": [0, 1, 0], "fov_y_deg": 45, "near": 0.1, "far": 100 },
//!   "name": "sphere", "exposure": 2,
//!   "medium": { "beta": 0.05 },
//!   "lights": [ { "kind": "point", "position": [2, 5, 1], "intensity": [40, 40, 40] } ],
//!   "occluders": [ { "sphere": { "center": [0, 1, 0], "radius": 1, "albedo": [0.7, 0.45, 0.3], "obj": "sphere_sphere_0.obj" } },
//!                  { "plane":  { "point": [0, 0, 0], "normal": [0, 1, 0], "half_size": 200, "albedo": [0.5, 0.5, 0.5] } },
//!                  { "mesh":   { "obj": "sculpture_crowns.obj", "transform": [16 floats, column-major], "albedo": [0.75, 0.6, 0.35] } } ] }
//! ```
//!
//! and [`SceneDesc::write_assets`] one OBJ (`v` and `f` lines only) per mesh occluder (model
//! space) and per sphere (the tessellation actually drawn, world space), next to it, and a
//! spotlight's texture. `crate::scene_file` reads these files back (`docs/scene_files.md`).
//!
//! A spotlight (the `spotlights` scenes) is written as
//!
//! ```json
//!   "lights": [ { "kind": "spot", "position": [2.5, 5, 1.5], "direction": [-2.5, -4, -1.5], "up": [0, 1, 0],
//!                 "fov_deg": 35, "frustum": "square", "intensity": [60, 60, 60], "texture": "spotlights_cookie.exr" } ],
//! ```
//!
//! with `crepuscular::scene::SpotLight`'s conventions: a square frustum (a pyramid with its
//! apex at `position`) of full angle `fov_deg` about `direction`, no light outside it; in the
//! light's frame (right r = f × u, up u, forward f) a point p has texture coordinate
//! uv = (½ + p_r/(2·tan(φ/2)·p_f), ½ − p_u/(2·tan(φ/2)·p_f)), texel row 0 at the top, bilinear
//! between texel centres and clamped to the edge; the radiant intensity towards p is
//! `intensity` × texture(uv). The texture file is linear RGB, 32-bit float OpenEXR.

pub mod env;
mod files;
mod fog;

pub(crate) use files::{json_start, vec3};
pub use files::{read_obj, write_obj};
pub use fog::{
    SPOT_POSITION, SPOT_TARGET, canopy_scene, grid_texture, ground, issue_camera, louvre_eye_scene,
    merge_meshes, mesh_sculpture_scene, sculpture_scene, sphere_scene, spotlight_scene,
    spotlights_scene, stripes_texture, test_sphere_scene,
};

use crepuscular::scene::{Camera, LightTexture, Medium, Mesh, PointLight, SpotLight};
use glam::{Mat4, Vec3};

/// What an occluder is, in the scene file.
#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// An analytic sphere (tessellated by [`Mesh::uv_sphere`] in world space).
    Sphere {
        /// Centre, world space.
        center: Vec3,
        /// Radius.
        radius: f32,
    },
    /// An infinite plane (tessellated by a large [`Mesh::quad`] in world space).
    Plane {
        /// A point on the plane.
        point: Vec3,
        /// The unit normal.
        normal: Vec3,
    },
    /// A triangle mesh written to the OBJ file `obj` (a name relative to the scene file).
    Mesh {
        /// The OBJ's file name.
        obj: String,
    },
}

/// One occluder: its shape, the triangles that render it, and how it is shaded.
#[derive(Clone, Debug)]
pub struct SceneOccluder {
    /// What the scene file calls it.
    pub shape: Shape,
    /// The triangles (model space; world space for spheres and planes, whose transform is the
    /// identity).
    pub mesh: Mesh,
    /// Model → world.
    pub transform: Mat4,
    /// Lambert albedo (linear RGB) for the scene render.
    pub albedo: Vec3,
}

/// What makes a scene's light a textured spotlight: its frustum and its projected texture. The
/// apex and the intensity are the scene's [`SceneDesc::light`].
#[derive(Clone, Debug)]
pub struct SpotDesc {
    /// The direction the frustum points in.
    pub direction: Vec3,
    /// The texture's up direction.
    pub up: Vec3,
    /// Full field of view of the square frustum, degrees.
    pub fov_deg: f32,
    /// The projected texture (linear RGB); `None`: an untextured spotlight (its intensity over
    /// the whole frustum), which the light volume can render.
    pub texture: Option<LightTexture>,
    /// The texture's file name, relative to the scene file (written by
    /// [`SceneDesc::write_assets`]; not used without a texture).
    pub texture_file: String,
}

/// A complete scene for the volumetric pass, the reference and the scene render.
#[derive(Clone, Debug)]
pub struct SceneDesc {
    /// A short name used in file names ("sphere", "sculpture", "spotlights").
    pub name: String,
    /// The camera.
    pub camera: Camera,
    /// The light: a point light, or, with [`SceneDesc::spot`], the spotlight's apex and
    /// intensity.
    pub light: PointLight,
    /// `Some` for a textured spotlight at `light.position` (see [`SceneDesc::spot_light`]).
    pub spot: Option<SpotDesc>,
    /// The medium.
    pub medium: Medium,
    /// Everything that casts shadows and ends view rays.
    pub occluders: Vec<SceneOccluder>,
    /// Exposure for tone-mapped images of this scene.
    pub exposure: f32,
}

impl SceneDesc {
    /// Every triangle in world space (what the reference and the scene render consume).
    pub fn world_triangles(&self) -> Vec<[Vec3; 3]> {
        self.occluders
            .iter()
            .flat_map(|o| o.mesh.world_triangles(&o.transform))
            .collect()
    }

    /// The number of triangles over all occluders.
    pub fn triangle_count(&self) -> usize {
        self.occluders.iter().map(|o| o.mesh.triangle_count()).sum()
    }

    /// The spotlight (apex and intensity from [`SceneDesc::light`]), or `None` for a point light.
    pub fn spot_light(&self) -> Option<SpotLight> {
        self.spot.as_ref().map(|s| SpotLight {
            position: self.light.position,
            direction: s.direction,
            up: s.up,
            fov_deg: s.fov_deg,
            intensity: self.light.intensity,
            falloff: None,
        })
    }

    /// The spotlight's texture and its file name, or `None` for a point light or an
    /// untextured spotlight.
    pub fn spot_texture(&self) -> Option<(&LightTexture, &str)> {
        self.spot
            .as_ref()
            .and_then(|s| s.texture.as_ref().map(|t| (t, s.texture_file.as_str())))
    }
}
