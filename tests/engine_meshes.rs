//! Issue 13, meshes the engine updates: 10,000 inserts and removes leave the device's
//! allocations and the passes' buffers flat; a mesh deformed every frame through `update_mesh`
//! casts the shadows a fresh pass given the deformed mesh casts (fog and env); removed ids and
//! NaN transforms are errors.

use crepuscular::Error;
use crepuscular::env::{EnvMesh, EnvMethod, EnvVertex};
use crepuscular::gpu::GpuContext;
use crepuscular::scene::Mesh;
use crepuscular::volumetric::{
    Method, Occluder, Scale, Upsample, VolumetricFrame, VolumetricShadowConfig,
    VolumetricShadowPass,
};
use crepuscular_dev::env::{EnvSetup, boxes_setup, env_config, load_env, render_frame};
use crepuscular_dev::fog::pass_frame;
use crepuscular_dev::render::render_depth;
use crepuscular_dev::scenes::{SceneDesc, sphere_scene};
use crepuscular_dev::targets::{read_texels, wait_idle};
use glam::{Mat3, Mat4, Vec3};

const SIZE: (u32, u32) = (64, 48);
const CHURN: usize = 10_000;

/// Bytes the device's allocator holds, where the backend reports it (Vulkan does), once the
/// uploads queued so far are submitted and done (as an engine's next frame would submit them:
/// `create_buffer_init` and `write_buffer` stage through the queue, and the staging memory is
/// freed only after a submission completes).
fn allocated(ctx: &GpuContext) -> Option<u64> {
    ctx.queue.submit([]);
    wait_idle(ctx);
    ctx.device
        .generate_allocator_report()
        .map(|r| r.total_allocated_bytes)
}

#[test]
fn mesh_churn_leaves_allocations_flat() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut fog = VolumetricShadowPass::new(device, &VolumetricShadowConfig::default()).unwrap();
    let mut env = crepuscular::EnvShadowPass::new(device, &env_config(16, 2)).unwrap();
    let fog_mesh = Mesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let env_mesh = EnvMesh::cuboid(Vec3::ZERO, Vec3::ONE, 2);
    // One mesh that stays, and one insert/remove to make the placeholder and warm the pools.
    let keep = (
        fog.insert_mesh(device, &fog_mesh),
        env.insert_mesh(device, &env_mesh),
    );
    let warm = env.insert_mesh(device, &env_mesh);
    env.remove_mesh(device, warm).unwrap();
    let before = (
        allocated(&ctx),
        fog.mesh_buffer_count(),
        env.mesh_buffer_count(),
    );
    for k in 0..CHURN {
        let f = fog.insert_mesh(device, &fog_mesh);
        let e = env.insert_mesh(device, &env_mesh);
        if k % 3 == 0 {
            // An update in place between insert and remove, as an animated mesh has.
            fog.update_mesh(device, queue, f, &fog_mesh).unwrap();
            env.update_mesh(device, queue, e, &env_mesh).unwrap();
        }
        fog.remove_mesh(f).unwrap();
        env.remove_mesh(device, e).unwrap();
        if k % 100 == 99 {
            // A frame boundary: the engine submits.
            queue.submit([]);
        }
    }
    let after = (
        allocated(&ctx),
        fog.mesh_buffer_count(),
        env.mesh_buffer_count(),
    );
    println!(
        "after {CHURN} inserts and removes: allocator {:?} → {:?} bytes; fog buffers {} → {}; \
         env buffers {} → {}",
        before.0, after.0, before.1, after.1, before.2, after.2
    );
    assert_eq!(
        (before.1, before.2),
        (after.1, after.2),
        "the passes' mesh buffers grew"
    );
    assert_eq!((fog.mesh_count(), env.mesh_count()), (1, 1));
    match (before.0, after.0) {
        (Some(b), Some(a)) => assert!(
            a <= b + (64 << 10),
            "the device's allocations grew from {b} to {a} bytes"
        ),
        _ => println!("this backend gives no allocator report: the buffer counts stand alone"),
    }
    // The kept meshes still work, and the last removed id is stale.
    fog.update_mesh(device, queue, keep.0, &fog_mesh).unwrap();
    env.update_mesh(device, queue, keep.1, &env_mesh).unwrap();
}

#[test]
fn removed_ids_are_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let (device, queue) = (&ctx.device, &ctx.queue);
    let mut fog = VolumetricShadowPass::new(device, &VolumetricShadowConfig::default()).unwrap();
    let mesh = Mesh::cuboid(Vec3::ZERO, Vec3::ONE);
    let old = fog.insert_mesh(device, &mesh);
    fog.remove_mesh(old).unwrap();
    // The slot is reused, under a new id; the old one stays stale.
    let new = fog.insert_mesh(device, &mesh);
    assert_ne!(old, new);
    let stale = |r: Result<(), Error>| matches!(r, Err(Error::InvalidArgument { .. }));
    assert!(stale(fog.remove_mesh(old)));
    assert!(stale(fog.update_mesh(device, queue, old, &mesh)));
    let scene = sphere_scene();
    let occ = [Occluder {
        mesh: old,
        transform: Mat4::IDENTITY,
    }];
    let mut f = VolumetricFrame {
        camera: scene.camera.into(),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders: &occ,
        method: Method::default(),
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    assert!(stale(fog.prepare(device, queue, &f).map(|_| ())));
    // NaN in a transform.
    let nan = [Occluder {
        mesh: new,
        transform: Mat4::from_translation(Vec3::new(f32::NAN, 0.0, 0.0)),
    }];
    f.occluders = &nan;
    assert!(stale(fog.prepare(device, queue, &f).map(|_| ())));

    let setup = boxes_setup(None);
    let mut loaded = load_env(&ctx, &env_config(16, 2), &setup).unwrap();
    let id = loaded.instances[1].mesh;
    loaded.pass.remove_mesh(device, id).unwrap();
    assert!(stale(loaded.pass.remove_mesh(device, id)));
    let env_mesh = EnvMesh::cuboid(Vec3::ZERO, Vec3::ONE, 2);
    assert!(stale(loaded.pass.update_mesh(device, queue, id, &env_mesh)));
    let env_frame = |instances| crepuscular::EnvFrame {
        camera: setup.scene.camera.into(),
        instances,
        method: EnvMethod::default(),
        size: SIZE,
    };
    let instances = loaded.instances.clone();
    let r = loaded.pass.prepare(device, queue, &env_frame(&instances));
    assert!(stale(r.map(|_| ())), "a removed mesh in a frame");
    let mut instances: Vec<_> = loaded.instances.clone();
    instances.remove(1);
    instances[0].transform.w_axis.x = f32::NAN;
    let r = loaded.pass.prepare(device, queue, &env_frame(&instances));
    assert!(stale(r.map(|_| ())), "NaN in an env transform");
    // A removed shadow mesh in a frame.
    let mut instances: Vec<_> = loaded.instances.clone();
    instances.remove(1);
    let proxy = instances[0].shadow_mesh.expect("the ground casts a proxy");
    loaded.pass.remove_mesh(device, proxy).unwrap();
    let r = loaded.pass.prepare(device, queue, &env_frame(&instances));
    assert!(stale(r.map(|_| ())), "a removed shadow mesh in a frame");
}

/// `mesh` with its positions moved by `deform` (normals by its inverse transpose): a skinned
/// pose computed on the CPU.
fn deform_env(mesh: &EnvMesh, deform: Mat4) -> EnvMesh {
    let normal = Mat3::from_mat4(deform).inverse().transpose();
    let vertices = mesh
        .vertices()
        .iter()
        .map(|v| EnvVertex {
            position: deform.transform_point3(v.position.into()).into(),
            normal: (normal * Vec3::from(v.normal)).normalize().into(),
            uv: v.uv,
        })
        .collect();
    EnvMesh::new(vertices, mesh.indices().to_vec()).unwrap()
}

fn deform_fog(mesh: &Mesh, deform: Mat4) -> Mesh {
    let positions = mesh
        .positions()
        .iter()
        .map(|p| deform.transform_point3(*p))
        .collect();
    Mesh::new(positions, mesh.indices().to_vec()).unwrap()
}

/// The poses of the deforming mesh: a shear and a squash that differ per frame.
fn pose(frame: usize) -> Mat4 {
    let t = frame as f32;
    Mat4::from_cols(
        glam::Vec4::new(1.0 + 0.1 * t, 0.0, 0.0, 0.0),
        glam::Vec4::new(0.25 * t, 1.0 - 0.15 * t, 0.0, 0.0),
        glam::Vec4::new(0.0, 0.0, 1.0, 0.0),
        glam::Vec4::new(0.0, 0.0, 0.0, 1.0),
    )
}

/// Frame `k` of the sphere scene with occluder 0 in pose `k`: the in-scattering (RGBA).
fn fog_frame(
    ctx: &GpuContext,
    pass: &mut VolumetricShadowPass,
    occluders: &[Occluder],
    scene: &SceneDesc,
) -> Vec<f32> {
    let depth = render_depth(ctx, &scene.camera, &scene.world_triangles(), SIZE);
    let frame = VolumetricFrame {
        camera: scene.camera.into(),
        lights: scene.light.into(),
        medium: scene.medium,
        occluders,
        method: Method::Hybrid { steps: 40 },
        scale: Scale::Full,
        upsample: Upsample::default(),
        size: SIZE,
    };
    let (_, color) = pass_frame(ctx, pass, &frame, &depth, [0.0; 4]);
    read_texels(ctx, &color)
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn a_deforming_mesh_casts_the_fog_shadows_of_its_pose() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let base = sphere_scene();
    let config = VolumetricShadowConfig::default();
    let mut pass = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
    let insert = |pass: &mut VolumetricShadowPass, scene: &SceneDesc| -> Vec<Occluder> {
        scene
            .occluders
            .iter()
            .map(|o| Occluder {
                mesh: pass.insert_mesh(&ctx.device, &o.mesh),
                transform: o.transform,
            })
            .collect()
    };
    let occluders = insert(&mut pass, &base);
    let mut previous = fog_frame(&ctx, &mut pass, &occluders, &base);
    for k in 1..3 {
        let mut posed = base.clone();
        posed.occluders[0].mesh = deform_fog(&base.occluders[0].mesh, pose(k));
        pass.update_mesh(
            &ctx.device,
            &ctx.queue,
            occluders[0].mesh,
            &posed.occluders[0].mesh,
        )
        .unwrap();
        let updated = fog_frame(&ctx, &mut pass, &occluders, &posed);
        let mut fresh_pass = VolumetricShadowPass::new(&ctx.device, &config).unwrap();
        let fresh_occluders = insert(&mut fresh_pass, &posed);
        let fresh = fog_frame(&ctx, &mut fresh_pass, &fresh_occluders, &posed);
        let peak = fresh.iter().fold(0.0f32, |m, v| m.max(*v));
        let (d, moved) = (max_diff(&updated, &fresh), max_diff(&updated, &previous));
        println!("fog pose {k}: |updated − fresh| ≤ {d:e}, moved by {moved:e} (peak {peak})");
        assert!(
            d <= 1e-5 * peak,
            "pose {k}: the updated pass differs from a fresh one"
        );
        assert!(moved > 1e-3 * peak, "pose {k}: the shadows did not move");
        previous = updated;
    }
}

#[test]
fn a_deforming_mesh_casts_the_env_shadows_of_its_pose() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let base: EnvSetup = boxes_setup(None);
    let config = env_config(32, 3);
    let mut loaded = load_env(&ctx, &config, &base).unwrap();
    let moving = 1;
    // A deforming mesh casts itself: a proxy of its rest shape would not follow the pose.
    loaded.instances[moving].shadow_mesh = None;
    let render = |loaded: &mut crepuscular_dev::env::LoadedEnv, setup: &EnvSetup| {
        render_frame(&ctx, loaded, &setup.scene, EnvMethod::default(), SIZE).1
    };
    let flat = |v: Vec<Vec3>| v.iter().flat_map(|c| c.to_array()).collect::<Vec<f32>>();
    let mut previous = flat(render(&mut loaded, &base));
    for k in 1..3 {
        let mut posed = base.clone();
        posed.scene.objects[moving].mesh = deform_env(&base.scene.objects[moving].mesh, pose(k));
        let id = loaded.instances[moving].mesh;
        loaded
            .pass
            .update_mesh(
                &ctx.device,
                &ctx.queue,
                id,
                &posed.scene.objects[moving].mesh,
            )
            .unwrap();
        let updated = flat(render(&mut loaded, &posed));
        let mut fresh_loaded = load_env(&ctx, &config, &posed).unwrap();
        fresh_loaded.instances[moving].shadow_mesh = None;
        let fresh = flat(render(&mut fresh_loaded, &posed));
        let peak = fresh.iter().fold(0.0f32, |m, v| m.max(*v));
        let (d, moved) = (max_diff(&updated, &fresh), max_diff(&updated, &previous));
        println!("env pose {k}: |updated − fresh| ≤ {d:e}, moved by {moved:e} (peak {peak})");
        assert!(
            d <= 1e-5 * peak,
            "pose {k}: the updated pass differs from a fresh one"
        );
        assert!(moved > 1e-3 * peak, "pose {k}: nothing moved");
        previous = updated;
    }
}
