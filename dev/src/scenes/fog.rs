//! The fog scenes: the issue's sphere over a ground plane, the self-shadowing sculpture, the
//! sphere under a textured spotlight, three textured spotlights on one stage, a user's OBJ as
//! the sculpture, the two scenes that broke the old hybrid (issue 11: the canopy and the eye
//! under the louvre), and the coarser sphere scene of the volumetric tests.

use super::{SceneDesc, SceneOccluder, Shape, SpotDesc};
use crepuscular::scene::{Camera, LightTexture, Medium, Mesh, PointLight};
use glam::{Mat4, Vec3};

/// Concatenates meshes into one.
pub fn merge_meshes(meshes: &[Mesh]) -> Mesh {
    let mut positions = Vec::new();
    let mut indices = Vec::new();
    for m in meshes {
        let base = positions.len() as u32;
        positions.extend_from_slice(m.positions());
        indices.extend(m.indices().iter().map(|i| i + base));
    }
    Mesh::new(positions, indices).expect("a union of valid meshes is valid")
}

/// The issue's camera: eye (0, 2, 8) looking at (0, 1, 0), y up, 45°, near 0.1, far 100.
pub fn issue_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 2.0, 8.0),
        target: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Y,
        fov_y_deg: 45.0,
        near: 0.1,
        far: 100.0,
    }
}

/// The ground plane y = 0 as a quad of half size 200.
pub fn ground() -> SceneOccluder {
    SceneOccluder {
        shape: Shape::Plane {
            point: Vec3::ZERO,
            normal: Vec3::Y,
        },
        mesh: Mesh::quad(Vec3::ZERO, Vec3::Y, 200.0),
        transform: Mat4::IDENTITY,
        albedo: Vec3::splat(0.5),
    }
}

/// The issue's scene: a unit sphere at (0, 1, 0) (`uv_sphere` 64×32) over the plane y = 0, a
/// point light at (2, 5, 1) of intensity 40, β = 0.05, seen by [`issue_camera`].
pub fn sphere_scene() -> SceneDesc {
    let center = Vec3::new(0.0, 1.0, 0.0);
    SceneDesc {
        name: "sphere".into(),
        camera: issue_camera(),
        light: PointLight {
            position: Vec3::new(2.0, 5.0, 1.0),
            intensity: Vec3::splat(40.0),
        },
        spot: None,
        medium: Medium { beta: 0.05 },
        occluders: vec![
            SceneOccluder {
                shape: Shape::Sphere {
                    center,
                    radius: 1.0,
                },
                mesh: Mesh::uv_sphere(center, 1.0, 64, 32),
                transform: Mat4::IDENTITY,
                albedo: Vec3::new(0.7, 0.45, 0.3),
            },
            ground(),
        ],
        exposure: 2.0,
    }
}

/// A self-shadowing sculpture over the same plane, with the same camera and medium: five
/// stacked [`Mesh::crown`] rings of shrinking radius (240 pleats each, 4,800 triangles), turned
/// 20° about y, under a louvre of 24 thin slats (boxes) turned 10°. The light sits above the
/// louvre, so the slats cut the light into sheets that fall through the fog onto the crowns:
/// 5,088 triangles in two OBJ meshes, plus the ground.
pub fn sculpture_scene() -> SceneDesc {
    let crowns: Vec<Mesh> = (0..5)
        .map(|k| {
            let k = k as f32;
            Mesh::crown(
                Vec3::new(0.0, 0.05 + 0.55 * k, 0.0),
                1.5 - 0.2 * k,
                0.4,
                240,
            )
        })
        .collect();
    let (slats, pitch, half_width, half_thickness, y) = (24, 0.22f32, 0.06f32, 0.02f32, 3.3f32);
    let louvre: Vec<Mesh> = (0..slats)
        .map(|a| {
            let x = (a as f32 - 0.5 * (slats - 1) as f32) * pitch;
            Mesh::cuboid(
                Vec3::new(x - half_width, y - half_thickness, -2.6),
                Vec3::new(x + half_width, y + half_thickness, 2.6),
            )
        })
        .collect();
    SceneDesc {
        name: "sculpture".into(),
        camera: issue_camera(),
        light: PointLight {
            position: Vec3::new(0.4, 5.5, -0.6),
            intensity: Vec3::splat(80.0),
        },
        spot: None,
        medium: Medium { beta: 0.05 },
        occluders: vec![
            SceneOccluder {
                shape: Shape::Mesh {
                    obj: "sculpture_crowns.obj".into(),
                },
                mesh: merge_meshes(&crowns),
                transform: Mat4::from_rotation_y(20f32.to_radians()),
                albedo: Vec3::new(0.75, 0.6, 0.35),
            },
            SceneOccluder {
                shape: Shape::Mesh {
                    obj: "sculpture_louvre.obj".into(),
                },
                mesh: merge_meshes(&louvre),
                transform: Mat4::from_rotation_y(10f32.to_radians()),
                albedo: Vec3::new(0.35, 0.4, 0.5),
            },
            ground(),
        ],
        exposure: 2.0,
    }
}

/// Issue 11's canopy: a 20×20 quad 1 unit below a point light at (0, 5, 0) (intensity 40,
/// β = 0.05) and no ground, seen from underneath: the eye at (0, 1.5, 9), inside the canopy's
/// shadow, looking up past the canopy's far edge at (0, 3.5, 0) (60°, near 0.1, far 100). The
/// shadow widens without end below the quad; the only light is the air beyond its far edge, so
/// the image is dark (mean in-scattering 3.7·10⁻⁵ at 256², the sphere scene's 0.046).
/// A planar far cap, which passes about 13 units below the light however far its corners are
/// pushed, cut this shadow and counted the air beyond it as lit.
pub fn canopy_scene() -> SceneDesc {
    SceneDesc {
        name: "canopy".into(),
        camera: Camera {
            eye: Vec3::new(0.0, 1.5, 9.0),
            target: Vec3::new(0.0, 3.5, 0.0),
            up: Vec3::Y,
            fov_y_deg: 60.0,
            near: 0.1,
            far: 100.0,
        },
        light: PointLight {
            position: Vec3::new(0.0, 5.0, 0.0),
            intensity: Vec3::splat(40.0),
        },
        spot: None,
        medium: Medium { beta: 0.05 },
        occluders: vec![SceneOccluder {
            shape: Shape::Mesh {
                obj: "canopy.obj".into(),
            },
            mesh: Mesh::quad(Vec3::new(0.0, 4.0, 0.0), Vec3::Y, 10.0),
            transform: Mat4::IDENTITY,
            albedo: Vec3::splat(0.6),
        }],
        // The in-scattering is about 1/1000 of the sphere scene's (the light is hidden behind
        // the canopy, and the lit air is 20 units away): exposed to match.
        exposure: 2000.0,
    }
}

/// The sculpture scene seen from under its louvre: the eye at (0.34, 2.4, 2.2), in the shadow of
/// the thirteenth slat (the segment to the light is blocked), looking at (0, 0.9, −1.5) past the
/// crowns (60°, near 0.1, far 100). The sheets of light between the slats pass around the eye;
/// the old hybrid marched every ray from the eye here.
pub fn louvre_eye_scene() -> SceneDesc {
    let mut scene = sculpture_scene();
    scene.name = "louvre_eye".into();
    scene.camera = Camera {
        eye: Vec3::new(0.34, 2.4, 2.2),
        target: Vec3::new(0.0, 0.9, -1.5),
        up: Vec3::Y,
        fov_y_deg: 60.0,
        near: 0.1,
        far: 100.0,
    };
    scene
}

/// Where the spotlight of [`spotlight_scene`] sits: above and to the side of the sphere, as in
/// the crate's spotlight accuracy test.
pub const SPOT_POSITION: Vec3 = Vec3::new(2.5, 5.0, 1.5);
/// What it is aimed at: the sphere's centre, which is also the camera's target.
pub const SPOT_TARGET: Vec3 = Vec3::new(0.0, 1.0, 0.0);

/// The issue's sphere over the plane, seen by [`issue_camera`], under a textured spotlight
/// instead of the point light: the square frustum of full angle `fov_deg` from
/// [`SPOT_POSITION`] aimed at [`SPOT_TARGET`], projecting [`LightTexture::cookie`]`(64)` (four
/// coloured sectors split by a dark cross, dark outside a disc) with intensity 60, β = 0.05. The
/// sphere's shadow runs down the middle of four coloured shafts. At 35° the frustum reaches
/// about a third of the view; at 90° nearly all of it.
pub fn spotlight_scene(name: &str, fov_deg: f32) -> SceneDesc {
    let center = Vec3::new(0.0, 1.0, 0.0);
    SceneDesc {
        name: name.into(),
        camera: issue_camera(),
        light: PointLight {
            position: SPOT_POSITION,
            intensity: Vec3::splat(60.0),
        },
        spot: Some(SpotDesc {
            direction: SPOT_TARGET - SPOT_POSITION,
            up: Vec3::Y,
            fov_deg,
            texture: Some(LightTexture::cookie(64)),
            texture_file: "spotlights_cookie.exr".into(),
        }),
        medium: Medium { beta: 0.05 },
        occluders: vec![
            SceneOccluder {
                shape: Shape::Sphere {
                    center,
                    radius: 1.0,
                },
                mesh: Mesh::uv_sphere(center, 1.0, 64, 32),
                transform: Mat4::IDENTITY,
                albedo: Vec3::new(0.7, 0.45, 0.3),
            },
            ground(),
        ],
        exposure: 2.0,
    }
}

/// The sculpture scene's camera, light and medium with a user's mesh instead of the crowns and
/// the louvre: the mesh scaled uniformly so that its largest extent is 3, centred on the y axis
/// and standing on the ground (written to the scene file as `obj`).
pub fn mesh_sculpture_scene(name: &str, mesh: Mesh, obj: &str) -> SceneDesc {
    let (lo, hi) = mesh.positions().iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let scale = 3.0 / (hi - lo).max_element().max(1e-12);
    let base = Vec3::new(0.5 * (lo.x + hi.x), lo.y, 0.5 * (lo.z + hi.z));
    let transform = Mat4::from_scale(Vec3::splat(scale)) * Mat4::from_translation(-base);
    let mut scene = sculpture_scene();
    scene.name = name.into();
    scene.occluders = vec![
        SceneOccluder {
            shape: Shape::Mesh { obj: obj.into() },
            mesh,
            transform,
            albedo: Vec3::new(0.75, 0.6, 0.35),
        },
        ground(),
    ];
    scene
}

/// A `size`² texture of vertical colour bands (magenta, cyan, white, orange) with dark gaps
/// between them: a "venetian blind" slide.
pub fn stripes_texture(size: u32) -> LightTexture {
    let colours = [
        Vec3::new(1.0, 0.15, 0.8),
        Vec3::new(0.1, 0.9, 1.0),
        Vec3::new(1.0, 1.0, 1.0),
        Vec3::new(1.0, 0.5, 0.05),
    ];
    let texels = (0..size * size)
        .map(|k| {
            let band = 8.0 * ((k % size) as f32 + 0.5) / size as f32;
            if band.fract() < 0.3 {
                Vec3::ZERO
            } else {
                colours[band as usize % 4]
            }
        })
        .collect();
    LightTexture::new(size, size, texels).expect("a valid texture")
}

/// A `size`² texture: a blue-to-amber vertical gradient behind a dark 6 × 6 grid (a gobo).
pub fn grid_texture(size: u32) -> LightTexture {
    let texels = (0..size * size)
        .map(|k| {
            let (x, y) = (
                ((k % size) as f32 + 0.5) / size as f32,
                ((k / size) as f32 + 0.5) / size as f32,
            );
            let line = |t: f32| (6.0 * t).fract() < 0.18;
            if line(x) || line(y) {
                Vec3::ZERO
            } else {
                Vec3::new(0.2, 0.35, 1.0).lerp(Vec3::new(1.0, 0.6, 0.1), y)
            }
        })
        .collect();
    LightTexture::new(size, size, texels).expect("a valid texture")
}

/// Several textured spotlights on one stage: the sphere of [`sphere_scene`] and two square
/// pillars over the ground, seen by [`issue_camera`] through β = 0.05, lit by three spotlights
/// (a four-colour cookie from the front left, colour stripes from the right, a gradient grid
/// from behind). One [`SceneDesc`] per light, all with the same camera, medium and occluders:
/// the volumetric pass renders one light at a time (see `fog::render_fog`).
pub fn spotlights_scene(name: &str) -> Vec<SceneDesc> {
    let center = Vec3::new(0.0, 1.0, 0.0);
    let pillar = |x: f32, z: f32| SceneOccluder {
        shape: Shape::Mesh {
            obj: format!(
                "{name}_pillar_{}.obj",
                if x < 0.0 { "left" } else { "right" }
            ),
        },
        mesh: Mesh::cuboid(Vec3::new(-0.2, 0.0, -0.2), Vec3::new(0.2, 2.6, 0.2)),
        transform: Mat4::from_translation(Vec3::new(x, 0.0, z)),
        albedo: Vec3::splat(0.6),
    };
    let occluders = vec![
        SceneOccluder {
            shape: Shape::Sphere {
                center,
                radius: 1.0,
            },
            mesh: Mesh::uv_sphere(center, 1.0, 64, 32),
            transform: Mat4::IDENTITY,
            albedo: Vec3::new(0.7, 0.7, 0.7),
        },
        pillar(-2.0, -1.0),
        pillar(1.9, -1.4),
        ground(),
    ];
    let spot = |position: Vec3, target: Vec3, fov_deg: f32, intensity: f32, texture, file: &str| {
        SceneDesc {
            name: name.into(),
            camera: issue_camera(),
            light: PointLight {
                position,
                intensity: Vec3::splat(intensity),
            },
            spot: Some(SpotDesc {
                direction: target - position,
                up: Vec3::Y,
                fov_deg,
                texture: Some(texture),
                texture_file: format!("{name}_{file}.exr"),
            }),
            medium: Medium { beta: 0.05 },
            occluders: occluders.clone(),
            exposure: 2.0,
        }
    };
    vec![
        spot(
            Vec3::new(-2.5, 5.0, 2.0),
            Vec3::new(0.0, 0.5, 0.0),
            40.0,
            50.0,
            LightTexture::cookie(64),
            "cookie",
        ),
        spot(
            Vec3::new(3.5, 4.5, 0.0),
            Vec3::new(0.0, 0.8, -0.5),
            35.0,
            50.0,
            stripes_texture(64),
            "stripes",
        ),
        spot(
            Vec3::new(0.5, 6.0, -4.5),
            Vec3::new(0.0, 0.3, 0.5),
            38.0,
            70.0,
            grid_texture(64),
            "grid",
        ),
    ]
}

/// The volumetric tests' version of the issue's scene: [`issue_camera`], a coarser unit sphere
/// at (0, 1, 0) (`uv_sphere` 48×24) and the ground quad of [`ground`], as (mesh, model →
/// world) pairs; the tests choose the light and the medium.
pub fn test_sphere_scene() -> (Camera, Vec<(Mesh, Mat4)>) {
    let meshes = vec![
        (
            Mesh::uv_sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 48, 24),
            Mat4::IDENTITY,
        ),
        (ground().mesh, Mat4::IDENTITY),
    ];
    (issue_camera(), meshes)
}
