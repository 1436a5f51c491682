//! The pure geometry of a volumetric frame, shared by the plan, the GPU stages and the CPU twins:
//! how far an eye ray reaches, the light's shadow-map projections (six cube faces, or a
//! spotlight's frustum), the camera's projection at the scattering resolution, and whether a
//! spotlight's frustum misses the view. No wgpu.

use super::{Light, LightFrame};
use crate::scene::{CameraMatrices, FrameCamera, SpotLight};
use glam::{Mat4, Vec3, Vec4};

/// The shadow map's "nothing here" distance: what a texel holds when no occluder covers it.
pub(crate) const SHADOW_CLEAR: f32 = 3.0e38;

/// Face directions and up vectors of the cube shadow map, in the WGSL's face order
/// (+x, −x, +y, −y, +z, −z).
const CUBE_FACES: [(Vec3, Vec3); 6] = [
    (Vec3::X, Vec3::NEG_Y),
    (Vec3::NEG_X, Vec3::NEG_Y),
    (Vec3::Y, Vec3::Z),
    (Vec3::NEG_Y, Vec3::NEG_Z),
    (Vec3::Z, Vec3::NEG_Y),
    (Vec3::NEG_Z, Vec3::NEG_Y),
];

/// The lengths of a frame that every stage derives from its camera, light and size.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FrameGeometry {
    /// Width / height of the caller's targets.
    pub aspect: f32,
    /// The frame's camera at that aspect (already checked by `validate_frame`).
    pub camera: CameraMatrices,
    /// [`max_ray_stretch`]: ray length per unit view depth at the view's corners.
    pub stretch: f32,
    /// The longest eye ray: far × stretch.
    pub x_max: f32,
    /// Distance from the eye to the light.
    pub d_light: f32,
    /// The scattering scale s (1, 2 or 4).
    pub scale: u32,
    /// The scattering resolution: the targets' size divided by s, rounded up.
    pub coarse: (u32, u32),
    /// A directional light's orthographic shadow map, fitted to the occluders (set by the
    /// plan, which knows the meshes; `None` for other lights and without occluders).
    pub sun: Option<SunMap>,
}

impl FrameGeometry {
    /// The geometry of `frame` (whose size must be non-zero).
    pub fn of(frame: &LightFrame<'_>) -> FrameGeometry {
        let (w, h) = frame.size;
        let scale = frame.scale.factor();
        let aspect = w as f32 / h as f32;
        let cam = frame.camera.resolved(aspect);
        let stretch = cam.max_ray_stretch();
        FrameGeometry {
            aspect,
            camera: cam,
            stretch,
            x_max: cam.far() * stretch,
            // A directional light is at infinity: no distance (and no F′ table).
            d_light: match frame.light {
                Light::Directional(_) => 0.0,
                _ => (frame.light.position() - cam.eye()).length(),
            },
            scale,
            coarse: (w.div_ceil(scale), h.div_ceil(scale)),
            sun: None,
        }
    }

    /// How far from the light anything the frame looks at can be, with a margin:
    /// `d_light + 1.01·x_max + 1`. The shadow volumes are extruded this far, a spotlight's
    /// frustum is truncated here for the visibility test, and variance shadow maps normalise
    /// distances by it.
    pub fn ray_extent(&self) -> f32 {
        self.d_light + self.x_max * 1.01 + 1.0
    }

    /// The near plane of the light's shadow-map projections: 10⁻⁵ of the scene's extent.
    pub fn shadow_near(&self) -> f32 {
        1e-5 * (self.d_light + self.x_max)
    }
}

/// A directional light's orthographic shadow map (one face): a square footprint of side
/// 2·`half_extent` across the light, around the occluders' cross-section, and depths
/// measured along the light's direction from the plane through `origin`, 0 to `depth`. Each
/// texel stores the depth of the nearest occluder along its ray (`shadow_cube.wgsl`); air
/// outside the footprint, or in front of the plane, is lit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SunMap {
    /// The centre of the map's near plane, where depths are 0.
    pub origin: Vec3,
    /// The unit direction the light travels (the map's depth axis).
    pub direction: Vec3,
    /// The map's right and up axes (unit, perpendicular to `direction`).
    pub right: Vec3,
    /// See `right`.
    pub up: Vec3,
    /// Half the side of the square footprint.
    pub half_extent: f32,
    /// The depth of the far plane.
    pub depth: f32,
}

impl SunMap {
    /// The map of a light travelling along `direction` (non-zero) over `points` (the
    /// occluders' world-space vertices): their bounding box in the light's frame (right, up,
    /// direction), the footprint the square around its cross-section, 1% larger, so no
    /// occluder reaches the map's edge texels. `None` without points.
    pub fn fit(direction: Vec3, points: impl Iterator<Item = Vec3>) -> Option<SunMap> {
        let d = direction.normalize();
        let helper = if d.y.abs() < 0.99 { Vec3::Y } else { Vec3::X };
        let right = d.cross(helper).normalize();
        let up = right.cross(d);
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let mut any = false;
        for p in points {
            let q = Vec3::new(p.dot(right), p.dot(up), p.dot(d));
            lo = lo.min(q);
            hi = hi.max(q);
            any = true;
        }
        if !any {
            return None;
        }
        let mid = 0.5 * (lo + hi);
        let half = 0.5 * (hi - lo);
        // A margin against rounding, relative to the scene's coordinates.
        let margin = 1e-4 * mid.length().max(half.length()).max(1e-3);
        let half_extent = 1.01 * half.x.max(half.y) + margin;
        let depth = 2.02 * half.z + 2.0 * margin;
        let origin = mid.x * right + mid.y * up + (mid.z - 0.5 * depth) * d;
        Some(SunMap {
            origin,
            direction: d,
            right,
            up,
            half_extent,
            depth,
        })
    }

    /// World → clip of the map: x and y across the footprint (NDC ±1 at its edges, y up), z
    /// reverse-Z (1 at the near plane through `origin`, 0 at `depth`), w = 1.
    pub fn view_proj(&self) -> Mat4 {
        let (r, u, d, o) = (self.right, self.up, self.direction, self.origin);
        let (e, z) = (self.half_extent, self.depth);
        Mat4::from_cols(
            Vec4::new(r.x / e, u.x / e, -d.x / z, 0.0),
            Vec4::new(r.y / e, u.y / e, -d.y / z, 0.0),
            Vec4::new(r.z / e, u.z / e, -d.z / z, 0.0),
            Vec4::new(-r.dot(o) / e, -u.dot(o) / e, 1.0 + d.dot(o) / z, 1.0),
        )
    }
}

/// World → clip of cube face `k` around `light`: 90° reverse-Z infinite perspective.
pub(crate) fn cube_face_view_proj(light: Vec3, k: usize, near: f32) -> Mat4 {
    let (dir, up) = CUBE_FACES[k];
    let view = glam::camera::rh::view::look_to_mat4(light, dir, up);
    let proj = glam::camera::rh::proj::directx::perspective_infinite_reverse(
        std::f32::consts::FRAC_PI_2,
        1.0,
        near,
    );
    proj * view
}

/// World → clip of a spotlight's frustum (its one shadow-map face): the same basis as
/// [`SpotLight::texture_uv`], reverse-Z infinite perspective.
pub(crate) fn spot_view_proj(light: &SpotLight, near: f32) -> Mat4 {
    let (_, up, f) = light.basis();
    let view = glam::camera::rh::view::look_to_mat4(light.position, f, up);
    let proj = glam::camera::rh::proj::directx::perspective_infinite_reverse(
        light.fov_deg.to_radians(),
        1.0,
        near,
    );
    proj * view
}

/// The near plane the light volume is rasterised with, for a camera of near plane `near` at
/// `eye` and a light at `light`: a thousandth of their distance, at most `near` (at least a
/// millionth of it). The light volume draws with no depth test, so nothing ties it to the
/// caller's near plane; and its crossings nearer than the camera's near plane are not small
/// when the light is that near too: F′ there holds most of the airlight of a ray that passes
/// close by the light (a spotlight's frustum sides that meet within the near plane of the eye,
/// or a point light's shadow boundary there). What is left out, [0, near′], carries at most
/// about near′/distance of the ray's airlight: 0.1%.
pub(crate) fn light_volume_near(near: f32, eye: Vec3, light: Vec3) -> f32 {
    (1e-3 * eye.distance(light)).min(near).max(1e-6 * near)
}

/// The camera's world → clip at the scattering resolution, for the shadow-volume passes: the
/// camera's own x and y rows (so off-axis and jittered projections hold) with infinite
/// reverse-Z depth (depth = near / view depth), shifted so that coarse texel (i, j) samples
/// exactly the full-resolution pixel centre (i·s + s/2 + ½, j·s + s/2 + ½).
pub(crate) fn volume_view_proj(
    camera: &FrameCamera,
    full: (u32, u32),
    coarse: (u32, u32),
    s: u32,
) -> Mat4 {
    let near = camera.resolved(full.0 as f32 / full.1 as f32).near();
    volume_view_proj_near(camera, full, coarse, s, near)
}

/// [`volume_view_proj`] clipped at `near` instead of the camera's near plane (the light
/// volume's: [`light_volume_near`]).
pub(crate) fn volume_view_proj_near(
    camera: &FrameCamera,
    full: (u32, u32),
    coarse: (u32, u32),
    s: u32,
    near: f32,
) -> Mat4 {
    let (w, h) = (full.0 as f32, full.1 as f32);
    let (wc, hc) = (coarse.0 as f32, coarse.1 as f32);
    let s_f = s as f32;
    let o = (s / 2) as f32 + 0.5 - 0.5 * s_f;
    let ax = w / (wc * s_f);
    let bx = ax - 2.0 * o / (wc * s_f) - 1.0;
    let ay = h / (hc * s_f);
    let by = 1.0 - ay + 2.0 * o / (hc * s_f);
    let shift = Mat4::from_cols(
        Vec4::new(ax, 0.0, 0.0, 0.0),
        Vec4::new(0.0, ay, 0.0, 0.0),
        Vec4::Z,
        Vec4::new(bx, by, 0.0, 1.0),
    );
    let cam = camera.resolved(w / h);
    let p = cam.projection();
    // Rows: x and y as the camera's; z = near (depth = near / view depth); w = view depth.
    let (r0, r1) = (p.row(0), p.row(1));
    let proj = Mat4::from_cols(
        Vec4::new(r0.x, r1.x, 0.0, 0.0),
        Vec4::new(r0.y, r1.y, 0.0, 0.0),
        Vec4::new(r0.z, r1.z, 0.0, -1.0),
        Vec4::new(r0.w, r1.w, near, 0.0),
    );
    shift * proj * cam.view()
}

/// Whether a spotlight's frustum (truncated at `range`) certainly misses the camera's view
/// frustum: some face plane of one polytope has every corner of the other outside it
/// (conservative: "false" may still miss).
pub(crate) fn spot_misses_view(
    light: &SpotLight,
    cam: &FrameCamera,
    aspect: f32,
    range: f32,
) -> bool {
    let (r, u, f) = light.basis();
    let t = light.tan_half_fov();
    let mut spot_pts = vec![light.position];
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        spot_pts.push(light.position + range * (f + t * sx * r + t * sy * u));
    }
    let cam = cam.resolved(aspect);
    let (eye, cf) = (cam.eye(), cam.basis().2);
    let corners = cam.corner_directions();
    let mut cam_pts = Vec::new();
    for d in [cam.near(), cam.far()] {
        cam_pts.extend(corners.iter().map(|c| eye + d * *c));
    }
    // Inward planes through an apex: n·(p − apex) ≥ 0 inside.
    let separated = |apex: Vec3, normals: &[Vec3], pts: &[Vec3]| {
        normals
            .iter()
            .any(|n| pts.iter().all(|p| n.dot(*p - apex) < 0.0))
    };
    let spot_normals = [t * f - r, t * f + r, t * f - u, t * f + u];
    // The view's side planes through the eye and two adjacent corner rays, each normal turned
    // towards the frustum's centre ray (an off-axis frustum need not contain `cf`), and its
    // near plane.
    let centre: Vec3 = corners.iter().copied().sum();
    let mut cam_normals: Vec<Vec3> = (0..4)
        .map(|k| corners[(k + 1) % 4].cross(corners[k]))
        .map(|n| if n.dot(centre) < 0.0 { -n } else { n })
        .collect();
    cam_normals.push(cf);
    let beyond_far = spot_pts.iter().all(|p| cf.dot(*p - eye) > cam.far());
    separated(light.position, &spot_normals, &cam_pts)
        || separated(eye, &cam_normals, &spot_pts)
        || beyond_far
}

/// Quads per side of a light-volume tile ([`LightVolumeTiles`]).
pub(crate) const LIGHT_VOLUME_TILE: u32 = 16;

/// How far a coarse tile's vertices may lie off the plane through three of its corners, as a
/// fraction of their distance from the light, for the tile to be drawn as one fan
/// (`light_volume_tiles.wgsl`): far below the shadow map's own resolution, and above the f32
/// rounding of the distances a planar occluder leaves in it.
pub const LIGHT_VOLUME_PLANAR_TOL: f32 = 1e-4;

/// How far apart, relative to the nearer, two neighbouring texels' distances must be for the
/// light volume to treat them as different surfaces (a silhouette seen from the light) and
/// move the vertices either side onto the midpoint contour between them (`light_volume.wgsl`'s
/// `moved_vertex`): below the jump from an occluder to what lies just behind it (a sphere
/// resting on the ground: 25% missed it there), and above the change over one texel of most
/// smooth surfaces' distance. A false step on a smooth surface costs little, since each vertex
/// continues its own surface (a plane's vertices stay on it); at 0.5% the sphere's own
/// curvature counted as steps and its error rose.
pub const LIGHT_VOLUME_STEP: f32 = 0.05;

/// The nodes of a textured spotlight's per-ray table in the light volume (`light_volume.wgsl`'s
/// `COOKIE_NODES`): each ray's part inside the frustum is cut into this many equal nodes, and
/// its cumulative emission-weighted airlight is kept at their ends (this many + 1 layers of a
/// 3D Rgba32Float texture at the scattering resolution: 528 bytes per scattering texel).
pub const LIGHT_VOLUME_COOKIE_NODES: u32 = 32;

/// How the light volume's face grids are cut into tiles (`light_volume_params.wgsl`'s
/// `tile_start`): along each side of a face of N + 1 quads, a one-quad strip at each edge (the
/// half-texel ring), and between them tiles of [`LIGHT_VOLUME_TILE`] quads, the last one
/// shorter. A tile whose vertices are all far (nothing in the way) or all on one plane is drawn
/// as a fan from an interior vertex through its boundary vertices; an edge between two such
/// tiles keeps only its two corners. The strips are never coarse, so no coarse tile touches a
/// face's edge and the seams between faces stay those of the full grid.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LightVolumeTiles {
    /// The shadow map's face size N.
    pub grid: u32,
    /// Tiles per face side.
    pub tiles: u32,
}

impl LightVolumeTiles {
    /// The tiling of faces of a shadow map of `grid`² texels.
    pub fn new(grid: u32) -> LightVolumeTiles {
        LightVolumeTiles {
            grid,
            tiles: (grid.saturating_sub(1)).div_ceil(LIGHT_VOLUME_TILE) + 2,
        }
    }

    /// The first quad (= vertex) index of tile `k` along a side; `k = tiles` gives N + 1.
    pub fn start(&self, k: u32) -> u32 {
        if k == 0 {
            0
        } else if k >= self.tiles {
            self.grid + 1
        } else {
            (1 + (k - 1) * LIGHT_VOLUME_TILE).min(self.grid)
        }
    }

    /// Whether tile (x, y) may be drawn coarse: not a strip, and at least two quads each way.
    pub fn may_be_coarse(&self, x: u32, y: u32) -> bool {
        let inner = |k: u32| k > 0 && k + 1 < self.tiles && self.start(k + 1) - self.start(k) >= 2;
        inner(x) && inner(y)
    }

    /// Indices per tile slot of the fine region (6 per quad of a full tile).
    pub const fn fine_slot() -> u32 {
        6 * LIGHT_VOLUME_TILE * LIGHT_VOLUME_TILE
    }

    /// Indices per tile slot of the fan region (3 per boundary vertex of a full tile).
    pub const fn fan_slot() -> u32 {
        12 * LIGHT_VOLUME_TILE
    }

    /// Where the fan region starts in the index buffer: after one fine slot per tile of a face.
    pub fn fan_base(&self) -> u32 {
        self.tiles * self.tiles * Self::fine_slot()
    }

    /// Where a spotlight's frustum sides start: after the fans of `faces` faces.
    pub fn sides_base(&self, faces: u32) -> u32 {
        self.fan_base() + faces * self.tiles * self.tiles * Self::fan_slot()
    }

    /// How far the far vertices (directions where nothing is in the way) are pushed, for a
    /// face spanning `tan_half` (1 for a cube face) and displacement `radius`: so far that the
    /// flat triangles of a coarse far tile stay beyond `radius`. A tile's vertices lie within
    /// √2·T·2/N·max(1, tan_half) radians of each other, so its triangles lie beyond
    /// r·cos of that; `None`: the tiles are too wide for that bound (no tile is coarse).
    pub fn far_radius(&self, radius: f32, tan_half: f32) -> Option<f32> {
        let spread = std::f32::consts::SQRT_2 * 2.0 * LIGHT_VOLUME_TILE as f32
            / self.grid.max(1) as f32
            * tan_half.max(1.0);
        (spread <= 1.0).then(|| radius / spread.cos())
    }
}

/// The light volume's index buffer for faces of `grid`² texels ([`LightVolumeTiles`]): each
/// tile's fine triangles in a slot of [`LightVolumeTiles::fine_slot`] indices (face-relative:
/// a face's draws add `face·(N + 2)²` as base vertex), zeros for the fan region the tile pass
/// writes (`faces` faces), then a spotlight's frustum sides as [`light_volume_indices`] gives
/// them. Quads are wound as there.
pub(crate) fn light_volume_tile_indices(grid: u32, faces: u32) -> Vec<u32> {
    let tiles = LightVolumeTiles::new(grid);
    let side = grid + 2;
    let mut out = vec![0u32; tiles.sides_base(faces) as usize];
    for ty in 0..tiles.tiles {
        for tx in 0..tiles.tiles {
            let mut at = ((ty * tiles.tiles + tx) * LightVolumeTiles::fine_slot()) as usize;
            for j in tiles.start(ty)..tiles.start(ty + 1) {
                for i in tiles.start(tx)..tiles.start(tx + 1) {
                    let c = |i: u32, j: u32| j * side + i;
                    let q = [
                        c(i, j),
                        c(i + 1, j),
                        c(i, j + 1),
                        c(i + 1, j),
                        c(i + 1, j + 1),
                        c(i, j + 1),
                    ];
                    out[at..at + 6].copy_from_slice(&q);
                    at += 6;
                }
            }
        }
    }
    let (all, face) = light_volume_indices(grid + 1);
    out.extend_from_slice(&all[face as usize..]);
    out
}

/// The light volume's fixed index list for faces of `grid`² quads (`grid` = N + 1 for a shadow
/// map of N² texels: a vertex at each texel centre and a ring on the face's edges) ([`Method::LightVolume`]
/// (super::Method::LightVolume), `light_volume.wgsl`), and how many of its indices are one
/// face's grid. Vertex (i, j) of a face, i along its right axis and j down its up axis, is
/// `j·(grid + 1) + i`; a cube face's draw adds `face·(grid + 1)²` as base vertex. Each quad is
/// two triangles wound counter-clockwise seen from outside (away from the light). After the
/// grid come a spotlight's four frustum sides: each border edge fanned to the apex, vertex
/// `(grid + 1)²`, wound the same way.
pub(crate) fn light_volume_indices(grid: u32) -> (Vec<u32>, u32) {
    let side = grid + 1;
    let c = |i: u32, j: u32| j * side + i;
    let mut out = Vec::with_capacity((6 * grid * grid + 12 * grid) as usize);
    for j in 0..grid {
        for i in 0..grid {
            let (c00, c10, c01, c11) = (c(i, j), c(i + 1, j), c(i, j + 1), c(i + 1, j + 1));
            out.extend_from_slice(&[c00, c10, c01, c10, c11, c01]);
        }
    }
    let face = out.len() as u32;
    let apex = side * side;
    for k in 0..grid {
        // Each border edge, reversed from its orientation in the grid's triangles.
        out.extend_from_slice(&[c(k + 1, 0), c(k, 0), apex]);
        out.extend_from_slice(&[c(k, grid), c(k + 1, grid), apex]);
        out.extend_from_slice(&[c(0, k), c(0, k + 1), apex]);
        out.extend_from_slice(&[c(grid, k + 1), c(grid, k), apex]);
    }
    (out, face)
}
