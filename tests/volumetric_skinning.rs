//! Issue 13, a caller-owned positions buffer for the fog: a mesh whose vertices the engine poses
//! on the GPU (`crepuscular_dev::skinning`, a compute shader standing in for the engine's
//! skinning, writing `EnvVertex`es, the layout `EnvShadowPass::insert_buffer_mesh` reads, so one
//! buffer could feed both passes) casts
//! the fog shadows of each pose: the same in-scattering as a fresh pass given the pose as an
//! ordinary mesh, and the exact reference's (`reference::render_inscatter` of the posed
//! triangles). The plan of such a frame swaps the hybrid (shadow volumes built on the CPU) for
//! the light volume, or brute force without `FLOAT32_BLENDABLE`. A packed-position buffer at
//! another stride and offset draws the same shadow map; the bad inputs of `insert_buffer_mesh`
//! and `vertices_changed` are errors.

use crepuscular::Error;
use crepuscular::env::{EnvMesh, EnvVertex};
use crepuscular::gpu::GpuContext;
use crepuscular::scene::{Camera, Medium, Mesh, PointLight};
use crepuscular::volumetric::{
    Light, MeshId, Method, Occluder, Scale, ScatteringKind, Stage, Upsample, VolumetricBufferMesh,
    VolumetricFrame, VolumetricPlan, VolumetricShadowConfig, VolumetricShadowPass,
};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::metrics::relative_rmse_mae;
use crepuscular_dev::reference::point_light_inscatter;
use crepuscular_dev::render::render_depth;
use crepuscular_dev::skinning::{Skinning, assert_moved, blank_buffer, pose, posed_on_cpu};
use crepuscular_dev::targets::{context_with_float32_blending, read_texels};
use glam::{Mat4, Vec3};
use wgpu::util::DeviceExt;

const SIZE: (u32, u32) = (64, 48);

/// `mesh` posed on the CPU, as an ordinary fog mesh.
fn posed_mesh(mesh: &EnvMesh, pose: Mat4) -> Mesh {
    let posed = posed_on_cpu(mesh, pose);
    let positions = posed.vertices().iter().map(|v| v.position.into()).collect();
    Mesh::new(positions, posed.indices().to_vec()).unwrap()
}

/// Looking along the sphere's shadow, with the light out of view on the left.
fn camera() -> Camera {
    Camera {
        eye: Vec3::new(2.5, 1.8, 7.0),
        target: Vec3::new(2.5, 1.0, 0.0),
        up: Vec3::Y,
        fov_y_deg: 50.0,
        near: 0.1,
        far: 100.0,
    }
}

/// Low, beside the sphere: its shadow is a wide cone across the view.
const LIGHT: PointLight = PointLight {
    position: Vec3::new(-2.5, 1.3, 0.3),
    intensity: Vec3::splat(40.0),
};
const BETA: f32 = 0.1;

fn config() -> VolumetricShadowConfig {
    VolumetricShadowConfig {
        shadow_map_size: 512,
        f_prime_size: (512, 1024),
        ..Default::default()
    }
}

fn ground() -> Mesh {
    Mesh::quad(Vec3::ZERO, Vec3::Y, 200.0)
}

/// One frame of `method` over `occluders` (the posed scene's triangles give the depth): the
/// plan and the in-scattering (red channel of the scattering texture).
fn frame(
    ctx: &GpuContext,
    pass: &mut VolumetricShadowPass,
    occluders: &[Occluder],
    triangles: &[[Vec3; 3]],
    method: Method,
) -> (VolumetricPlan, Vec<f32>) {
    let depth = render_depth(ctx, &camera(), triangles, SIZE);
    let frame = VolumetricFrame {
        camera: camera().into(),
        lights: Light::Point(LIGHT).into(),
        medium: Medium { beta: BETA },
        occluders,
        method,
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let (plan, _) = pass_frame(ctx, pass, &frame, &depth, [0.0; 4]);
    let s = read_texels(ctx, pass.scattering_texture().unwrap());
    (plan, s.chunks_exact(4).map(|c| c[0]).collect())
}

/// A pass holding the ground (its own mesh) and `mesh` (the engine's buffer), and the frame's
/// two occluders, in that order.
fn ground_and(
    ctx: &GpuContext,
    mesh: &VolumetricBufferMesh<'_>,
) -> (VolumetricShadowPass, [Occluder; 2]) {
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config()).unwrap();
    let ground_id = pass.insert_mesh(&ctx.device, &ground());
    let id = pass.insert_buffer_mesh(&ctx.device, mesh).unwrap();
    let occluders = [ground_id, id].map(|mesh| Occluder {
        mesh,
        transform: Mat4::IDENTITY,
    });
    (pass, occluders)
}

/// The same frame from a fresh pass given the posed mesh as an ordinary mesh.
fn fresh(ctx: &GpuContext, posed: &Mesh, method: Method) -> (VolumetricPlan, Vec<f32>) {
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config()).unwrap();
    let occluders = [ground(), posed.clone()].map(|m| Occluder {
        mesh: pass.insert_mesh(&ctx.device, &m),
        transform: Mat4::IDENTITY,
    });
    let triangles = scene_triangles(posed);
    frame(ctx, &mut pass, &occluders, &triangles, method)
}

fn scene_triangles(posed: &Mesh) -> Vec<[Vec3; 3]> {
    let mut t = ground().world_triangles(&Mat4::IDENTITY);
    t.extend(posed.world_triangles(&Mat4::IDENTITY));
    t
}

/// `mesh`'s model-space box.
fn bounds(mesh: &Mesh) -> (Vec3, Vec3) {
    let p = mesh.positions();
    let lo = p.iter().fold(Vec3::INFINITY, |m, v| m.min(*v));
    let hi = p.iter().fold(Vec3::NEG_INFINITY, |m, v| m.max(*v));
    (lo, hi)
}

/// Writes the skinned frame beside the exact reference (one grey PNG, 4× enlarged, `white`
/// mapped to white) into the test's temporary folder, for looking at; a failure to write is
/// not a test failure.
fn write_pair(name: &str, got: &[f32], truth: &[f32], white: f32) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("volumetric_skinning");
    let _ = std::fs::create_dir_all(&dir);
    let (k, w, h) = (4, SIZE.0 as usize, SIZE.1 as usize);
    let mut rgb = Vec::with_capacity(2 * w * h * k * k * 3);
    for y in 0..h * k {
        for x in 0..2 * w * k {
            let (img, xx) = if x < w * k {
                (got, x)
            } else {
                (truth, x - w * k)
            };
            let v = img[(y / k) * w + xx / k] / white;
            rgb.extend_from_slice(&[v, v, v]);
        }
    }
    let _ = crepuscular_dev::image_io::write_png_tonemapped(
        &dir.join(format!("{name}_skinned_vs_reference.png")),
        (2 * w * k) as u32,
        (h * k) as u32,
        &rgb,
        1.0,
    );
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

fn invalid<T>(r: Result<T, Error>) -> bool {
    matches!(r, Err(Error::InvalidArgument { .. }))
}

#[test]
fn a_mesh_skinned_in_the_engines_buffer_casts_the_fog_shadows_of_its_pose() {
    let Some(_) = GpuContext::for_tests() else {
        return;
    };
    let ctx = context_with_float32_blending().expect("a device");
    let blendable = ctx
        .device
        .features()
        .contains(wgpu::Features::FLOAT32_BLENDABLE);
    let rest = EnvMesh::sphere(Vec3::new(0.0, 1.0, 0.0), 1.0, 24, 12);
    let skinning = Skinning::new(&ctx, &rest);
    let (mut pass, occluders) = ground_and(
        &ctx,
        &VolumetricBufferMesh {
            vertices: &skinning.posed,
            stride: std::mem::size_of::<EnvVertex>() as u32,
            position_offset: 0,
            vertex_count: skinning.count,
            indices: rest.indices(),
            bounds: rest.bounds(),
        },
    );
    let id = occluders[1].mesh;
    let mut previous: Option<Vec<f32>> = None;
    for k in 0..3 {
        let posed = posed_mesh(&rest, pose(k, 1.4));
        skinning.skin(&ctx, pose(k, 1.4));
        pass.vertices_changed(id, Some(bounds(&posed))).unwrap();
        let triangles = scene_triangles(&posed);
        // The default method is the hybrid: it cannot build this mesh's shadow volumes.
        let (plan, got) = frame(&ctx, &mut pass, &occluders, &triangles, Method::default());
        let expected = if blendable {
            ScatteringKind::LightVolume
        } else {
            ScatteringKind::BruteForce { steps: 50 }
        };
        assert_eq!(plan.scattering, expected, "pose {k}");
        assert!(!plan.runs(Stage::ShadowVolumes));
        assert!(plan.runs(Stage::ShadowMap), "pose {k}: vertices_changed");
        assert!(
            plan.reason(Stage::Scattering).contains("engine's buffer")
                || plan.reason(Stage::LightVolume).contains("engine's buffer"),
            "pose {k}: the plan does not say why the hybrid was not used: {plan}"
        );
        let method = if blendable {
            Method::LightVolume
        } else {
            Method::BruteForce { steps: 50 }
        };
        let (_, same) = fresh(&ctx, &posed, method);
        let (truth, unshadowed) = point_light_inscatter(
            camera(),
            LIGHT,
            BETA,
            &[(ground(), Mat4::IDENTITY), (posed.clone(), Mat4::IDENTITY)],
            SIZE,
        );
        let peak = truth.iter().fold(0.0f32, |m, v| m.max(*v));
        let d = max_diff(&got, &same);
        let (rmse, mae) = relative_rmse_mae(&got, &truth);
        let (signal, _) = relative_rmse_mae(&unshadowed, &truth);
        println!(
            "pose {k}: |skinned − fresh| ≤ {d:e} (peak {peak}); against the exact reference rel RMSE {rmse:.4} MAE {mae:.4} (the shadows themselves: {signal:.3})"
        );
        write_pair(&format!("pose{k}"), &got, &truth, peak);
        assert!(got.iter().all(|v| v.is_finite() && *v >= 0.0));
        // GPU and CPU posing may differ in the last bit (fused multiply-adds), which can move
        // a shadow-map texel's nearest triangle.
        assert!(
            d <= 1e-3 * peak,
            "pose {k}: the skinned mesh differs from a fresh pass"
        );
        let (max_rmse, max_mae) = if blendable {
            (0.02, 0.01)
        } else {
            (0.05, 0.03)
        };
        assert!(
            rmse <= max_rmse && mae <= max_mae && signal > 5.0 * rmse,
            "pose {k}: rel RMSE {rmse} MAE {mae} against the exact reference (shadows {signal})"
        );
        if let Some(prev) = &previous {
            assert_moved(k, &got, prev, peak);
        }
        previous = Some(got);
    }

    // Without FLOAT32_BLENDABLE the hybrid gives way to brute force.
    let plain = GpuContext::for_tests().expect("a device");
    if !plain
        .device
        .features()
        .contains(wgpu::Features::FLOAT32_BLENDABLE)
    {
        let skinning = Skinning::new(&plain, &rest);
        skinning.skin(&plain, pose(1, 1.4));
        let (mut pass, occluders) = ground_and(
            &plain,
            &VolumetricBufferMesh {
                vertices: &skinning.posed,
                stride: 32,
                position_offset: 0,
                vertex_count: skinning.count,
                indices: rest.indices(),
                bounds: rest.bounds(),
            },
        );
        let posed = posed_mesh(&rest, pose(1, 1.4));
        let (plan, got) = frame(
            &plain,
            &mut pass,
            &occluders,
            &scene_triangles(&posed),
            Method::Hybrid { steps: 64 },
        );
        assert_eq!(plan.scattering, ScatteringKind::BruteForce { steps: 64 });
        assert!(plan.reason(Stage::Scattering).contains("engine's buffer"));
        let (_, same) = fresh(&plain, &posed, Method::BruteForce { steps: 64 });
        let d = max_diff(&got, &same);
        println!("no FLOAT32_BLENDABLE: brute force 64, |skinned − fresh| ≤ {d:e}");
        assert!(d <= 1e-3 * same.iter().fold(0.0f32, |m, v| m.max(*v)));
    }
}

/// Packed positions at a 16-byte stride (a padded `vec3`), from byte 48 of a buffer that holds
/// something else first, draw the same fog as the pass's own copy of the mesh.
#[test]
fn a_buffer_mesh_at_any_stride_and_offset_draws_the_same_shadow() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let mesh = Mesh::cuboid(Vec3::new(-0.6, 0.0, -0.4), Vec3::new(0.6, 1.5, 0.4));
    let mut bytes = vec![0u8; 48];
    for p in mesh.positions() {
        bytes.extend_from_slice(bytemuck::cast_slice(&[p.x, p.y, p.z, 7.0]));
    }
    let buffer = ctx
        .device
        .create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("engine positions"),
            contents: &bytes,
            usage: wgpu::BufferUsages::VERTEX,
        });
    let (mut pass, occluders) = ground_and(
        &ctx,
        &VolumetricBufferMesh {
            vertices: &buffer,
            stride: 16,
            position_offset: 48,
            vertex_count: mesh.positions().len() as u32,
            indices: mesh.indices(),
            bounds: bounds(&mesh),
        },
    );
    let method = Method::BruteForce { steps: 64 };
    let (plan, got) = frame(&ctx, &mut pass, &occluders, &scene_triangles(&mesh), method);
    assert!(plan.runs(Stage::ShadowMap));
    assert!(
        pass.built_pipelines()
            .iter()
            .any(|p| p == "vs_shadow (stride 16)"),
        "{:?}",
        pass.built_pipelines()
    );
    let (_, same) = fresh(&ctx, &mesh, method);
    let peak = same.iter().fold(0.0f32, |m, v| m.max(*v));
    let d = max_diff(&got, &same);
    println!("|buffer mesh − owned mesh| ≤ {d:e} (peak {peak})");
    assert!(peak > 0.0 && d <= 1e-6 * peak);
    // The shadow is there: the box's own shadow darkens the fog against no box at all.
    let mut bare = VolumetricShadowPass::new(&ctx.device, &config()).unwrap();
    let only_ground = [Occluder {
        mesh: bare.insert_mesh(&ctx.device, &ground()),
        transform: Mat4::IDENTITY,
    }];
    let (_, open) = frame(
        &ctx,
        &mut bare,
        &only_ground,
        &scene_triangles(&mesh),
        method,
    );
    assert!(max_diff(&got, &open) > 1e-2 * peak);
}

#[test]
fn bad_volumetric_buffer_meshes_are_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let device = &ctx.device;
    let mesh = Mesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let count = mesh.positions().len() as u32;
    let bytes = u64::from(count) * 12;
    let buffer = |usage, size| blank_buffer(device, usage, size);
    let good = buffer(wgpu::BufferUsages::VERTEX, bytes);
    let b = bounds(&mesh);
    let idx = mesh.indices();
    let desc =
        |vertices, stride, position_offset, vertex_count, indices, bounds| VolumetricBufferMesh {
            vertices,
            stride,
            position_offset,
            vertex_count,
            indices,
            bounds,
        };
    let mut pass = VolumetricShadowPass::new(device, &config()).unwrap();
    let storage_only = buffer(wgpu::BufferUsages::STORAGE, bytes);
    let small = buffer(wgpu::BufferUsages::VERTEX, bytes - 4);
    let mut out_of_range = idx.to_vec();
    out_of_range[4] = count;
    let nan = (Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE);
    let inverted = (Vec3::ONE, Vec3::ZERO);
    let cases: Vec<(&str, VolumetricBufferMesh<'_>)> = vec![
        ("no VERTEX usage", desc(&storage_only, 12, 0, count, idx, b)),
        ("too small", desc(&small, 12, 0, count, idx, b)),
        ("offset past the end", desc(&good, 12, 4, count, idx, b)),
        ("stride 8", desc(&good, 8, 0, count / 2, idx, b)),
        ("stride 14", desc(&good, 14, 0, 2, &[0, 1, 1], b)),
        (
            "stride over the limit",
            desc(&good, 1 << 20, 0, 1, &[0, 0, 0], b),
        ),
        ("offset 2", desc(&good, 12, 2, 2, &[0, 1, 1], b)),
        ("no vertices", desc(&good, 12, 0, 0, idx, b)),
        (
            "indices not in threes",
            desc(&good, 12, 0, count, &idx[..idx.len() - 1], b),
        ),
        ("no indices", desc(&good, 12, 0, count, &[], b)),
        (
            "index out of range",
            desc(&good, 12, 0, count, &out_of_range, b),
        ),
        ("NaN bounds", desc(&good, 12, 0, count, idx, nan)),
        ("inverted bounds", desc(&good, 12, 0, count, idx, inverted)),
    ];
    for (what, case) in &cases {
        assert!(invalid(pass.insert_buffer_mesh(device, case)), "{what}");
    }
    assert_eq!(pass.mesh_count(), 0, "a refused mesh takes no slot");

    // A good one: vertices_changed works on it, update_mesh does not; the reverse for an
    // ordinary mesh; and a removed id is stale for both.
    let id: MeshId = pass
        .insert_buffer_mesh(device, &desc(&good, 12, 0, count, idx, b))
        .unwrap();
    assert!(pass.vertices_changed(id, None).is_ok());
    assert!(invalid(pass.vertices_changed(id, Some(nan))));
    assert!(invalid(pass.update_mesh(device, &ctx.queue, id, &mesh)));
    let owned = pass.insert_mesh(device, &mesh);
    assert!(invalid(pass.vertices_changed(owned, None)));
    pass.remove_mesh(id).unwrap();
    assert!(pass.vertices_changed(id, None).is_err());
    let reused = pass.insert_mesh(device, &mesh);
    assert!(invalid(pass.vertices_changed(reused, None)));
    assert!(pass.update_mesh(device, &ctx.queue, reused, &mesh).is_ok());
}
