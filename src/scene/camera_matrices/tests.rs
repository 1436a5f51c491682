//! Unit tests of `CameraMatrices`: every accepted projection reconstructs the same world
//! points through the ray basis as through the inverse view-projection, and each bad matrix is
//! an error.

use super::*;
use glam::camera::rh::proj::directx as proj;

fn look_at() -> Camera {
    Camera {
        eye: Vec3::new(1.0, 2.0, 8.0),
        target: Vec3::new(0.0, 1.0, 0.0),
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.1,
        far: 60.0,
    }
}

/// An off-axis right-handed frustum with standard depth: the near plane's rectangle
/// [l, r] × [b, t] at view depth n.
fn frustum(l: f32, r: f32, b: f32, t: f32, n: f32, f: f32) -> Mat4 {
    Mat4::from_cols(
        Vec4::new(2.0 * n / (r - l), 0.0, 0.0, 0.0),
        Vec4::new(0.0, 2.0 * n / (t - b), 0.0, 0.0),
        Vec4::new((r + l) / (r - l), (t + b) / (t - b), f / (n - f), -1.0),
        Vec4::new(0.0, 0.0, n * f / (n - f), 0.0),
    )
}

/// Standard, reverse-Z, infinite reverse-Z, off-axis and jittered cameras of one view.
fn cameras() -> Vec<CameraMatrices> {
    let c = look_at();
    let (fov, aspect, n, f) = (c.fov_y_deg.to_radians(), 1.5, c.near, c.far);
    let view = c.view();
    let std = CameraMatrices::new(
        view,
        proj::perspective(fov, aspect, n, f),
        DepthConvention::Standard,
        None,
    )
    .unwrap();
    let rev = CameraMatrices::new(
        view,
        proj::perspective(fov, aspect, f, n),
        DepthConvention::Reverse,
        None,
    )
    .unwrap();
    let inf = CameraMatrices::new(
        view,
        proj::perspective_infinite_reverse(fov, aspect, n),
        DepthConvention::Reverse,
        Some(f),
    )
    .unwrap();
    let off_axis = CameraMatrices::new(
        view,
        frustum(-0.02, 0.09, -0.03, 0.05, n, f),
        DepthConvention::Standard,
        None,
    )
    .unwrap();
    let jittered = rev.jittered(Vec2::new(0.37, -0.21), (96, 64));
    vec![std, rev, inf, off_axis, jittered]
}

#[test]
fn rays_and_inverse_view_projection_agree() {
    for (k, m) in cameras().iter().enumerate() {
        for ndc in [Vec2::new(-0.9, 0.7), Vec2::ZERO, Vec2::new(0.4, -0.95)] {
            for depth in [0.02, 0.5, 0.97] {
                let s = m.view_depth(depth);
                let p = m.eye() + s * m.ray_direction(ndc);
                let q = m.world_position(ndc, depth);
                if s < m.far() {
                    assert!(
                        (p - q).length() < 1e-3 * (1.0 + s),
                        "camera {k} ndc {ndc} depth {depth}: {p} vs {q}"
                    );
                }
                // The view depth is the distance along the view axis.
                let along = (q - m.eye()).dot(m.basis().2);
                assert!(
                    (along.min(m.far()) - s).abs() < 1e-3 * (1.0 + s),
                    "camera {k}"
                );
            }
        }
        assert!(m.near() > 0.0 && m.far() > m.near(), "camera {k}");
    }
}

#[test]
fn standard_and_reverse_z_see_the_same_depths() {
    let ms = cameras();
    let (std, rev, inf) = (&ms[0], &ms[1], &ms[2]);
    assert_eq!(rev.depth_convention(), DepthConvention::Reverse);
    for s in [0.1f32, 0.5, 3.0, 20.0, 59.0] {
        // Each projection's depth value of view depth s, read back.
        let d_std = (std.projection() * Vec4::new(0.0, 0.0, -s, 1.0)).z / s;
        let d_rev = (rev.projection() * Vec4::new(0.0, 0.0, -s, 1.0)).z / s;
        let d_inf = (inf.projection() * Vec4::new(0.0, 0.0, -s, 1.0)).z / s;
        for (m, d) in [(std, d_std), (rev, d_rev), (inf, d_inf)] {
            assert!(
                (m.view_depth(d) - s).abs() < 2e-3 * s,
                "{:?} s {s}",
                m.depth_convention()
            );
        }
    }
    // Sky: the far value ends rays at far.
    assert_eq!(std.view_depth(1.0), std.far());
    assert_eq!(inf.view_depth(0.0), 60.0);
}

#[test]
fn look_at_matches_the_reference_rays() {
    let c = look_at();
    let m = CameraMatrices::from_look_at(&c, 1.5).unwrap();
    let (o, d, t_far) = c.ray(5, 3, 24, 16);
    let ndc = Vec2::new(2.0 * 5.5 / 24.0 - 1.0, 1.0 - 2.0 * 3.5 / 16.0);
    let r = m.ray_direction(ndc);
    assert!((o - m.eye()).length() < 1e-5);
    assert!((r.normalize() - d).length() < 1e-5);
    assert!((r.length() * m.far() - t_far).abs() < 1e-3);
    assert_eq!(FrameCamera::from(c).resolved(1.5).far(), c.far);
}

#[test]
fn bad_matrices_are_errors() {
    let c = look_at();
    let view = c.view();
    let p = proj::perspective(0.8, 1.5, 0.1, 60.0);
    let rev = proj::perspective(0.8, 1.5, 60.0, 0.1);
    let std = DepthConvention::Standard;
    let cases: Vec<(&str, Result<CameraMatrices, Error>)> = vec![
        ("NaN view", CameraMatrices::new(Mat4::NAN, p, std, None)),
        (
            "singular view",
            CameraMatrices::new(Mat4::ZERO, p, std, None),
        ),
        (
            "scaled view",
            CameraMatrices::new(Mat4::from_scale(Vec3::splat(2.0)) * view, p, std, None),
        ),
        (
            "singular projection",
            CameraMatrices::new(view, Mat4::ZERO, std, None),
        ),
        (
            "orthographic",
            CameraMatrices::new(
                view,
                proj::orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 9.0),
                std,
                None,
            ),
        ),
        (
            "reverse-Z stated standard",
            CameraMatrices::new(view, rev, std, None),
        ),
        (
            "standard stated reverse",
            CameraMatrices::new(view, p, DepthConvention::Reverse, None),
        ),
        (
            "infinite without far",
            CameraMatrices::new(view, proj::perspective_infinite(0.8, 1.5, 0.1), std, None),
        ),
        ("NaN far", CameraMatrices::new(view, p, std, Some(f32::NAN))),
        (
            "left-handed",
            CameraMatrices::new(
                view,
                glam::camera::lh::proj::directx::perspective(0.8, 1.5, 0.1, 9.0),
                std,
                None,
            ),
        ),
    ];
    for (name, r) in cases {
        assert!(
            matches!(r, Err(Error::InvalidArgument { name: "camera", .. })),
            "{name}: {r:?}"
        );
    }
    assert!(CameraMatrices::from_look_at(&c, f32::NAN).is_err());
}
