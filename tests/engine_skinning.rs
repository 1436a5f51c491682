//! Issue 13, a caller-owned positions buffer: a mesh whose vertices the engine poses on the GPU
//! (here a compute shader standing in for the engine's skinning) casts and receives the env
//! shadows of each pose, as a fresh pass given that pose as an ordinary mesh does; the bad
//! inputs of `insert_buffer_mesh` and `vertices_changed` are errors.

use crepuscular::Error;
use crepuscular::env::{EnvBufferMesh, EnvMethod};
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{EnvSetup, LoadedEnv, boxes_setup, env_config, load_env, render_frame};
use crepuscular_dev::skinning::{Skinning, assert_moved, blank_buffer, pose, posed_on_cpu};
use glam::Vec3;

const SIZE: (u32, u32) = (64, 48);

fn invalid<T>(r: Result<T, Error>) -> bool {
    matches!(r, Err(Error::InvalidArgument { .. }))
}

fn max_diff(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

fn render(ctx: &GpuContext, loaded: &mut LoadedEnv, setup: &EnvSetup) -> Vec<f32> {
    let (_, pixels) = render_frame(ctx, loaded, &setup.scene, EnvMethod::default(), SIZE);
    pixels.iter().flat_map(|c| c.to_array()).collect()
}

#[test]
fn a_mesh_skinned_in_the_engines_buffer_casts_the_env_shadows_of_its_pose() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let base: EnvSetup = boxes_setup(None);
    let config = env_config(32, 3);
    let moving = 1;
    let rest = base.scene.objects[moving].mesh.clone();
    let skinning = Skinning::new(&ctx, &rest);
    let mut loaded = load_env(&ctx, &config, &base).unwrap();
    let id = loaded
        .pass
        .insert_buffer_mesh(
            &ctx.device,
            &EnvBufferMesh {
                vertices: &skinning.posed,
                vertex_count: skinning.count,
                indices: rest.indices(),
                bounds: rest.bounds(),
                convex: rest.is_convex(),
            },
        )
        .unwrap();
    loaded.instances[moving].mesh = id;
    // The skinned mesh casts itself (a proxy of its rest shape would not follow the pose).
    loaded.instances[moving].shadow_mesh = None;
    let mut previous: Option<Vec<f32>> = None;
    for k in 0..3 {
        let mut posed = base.clone();
        posed.scene.objects[moving].mesh = posed_on_cpu(&rest, pose(k, 1.0));
        // The engine poses the mesh in its buffer and says so, with this pose's bounds (the
        // shadow maps are fitted to them, as they are to a fresh pass's mesh).
        skinning.skin(&ctx, pose(k, 1.0));
        loaded
            .pass
            .vertices_changed(id, Some(posed.scene.objects[moving].mesh.bounds()))
            .unwrap();
        let skinned = render(&ctx, &mut loaded, &posed);
        let mut fresh_loaded = load_env(&ctx, &config, &posed).unwrap();
        fresh_loaded.instances[moving].shadow_mesh = None;
        let fresh = render(&ctx, &mut fresh_loaded, &posed);
        let peak = fresh.iter().fold(0.0f32, |m, v| m.max(*v));
        let d = max_diff(&skinned, &fresh);
        let mean = skinned
            .iter()
            .zip(&fresh)
            .map(|(a, b)| f64::from((a - b).abs()))
            .sum::<f64>()
            / fresh.len() as f64;
        println!(
            "pose {k}: |skinned − fresh| ≤ {d:e} (mean {mean:e}, peak {peak}, {} values)",
            fresh.len()
        );
        assert!(skinned.iter().all(|v| v.is_finite()));
        // The GPU's and the CPU's posed positions may differ in the last bit (fused
        // multiply-adds): measured 3e-8 at most, on one pose.
        assert!(
            d <= 1e-5 * peak,
            "pose {k}: the skinned mesh differs from a fresh pass"
        );
        if let Some(prev) = &previous {
            assert_moved(k, &skinned, prev, peak);
        }
        previous = Some(skinned);
    }
}

#[test]
fn bad_buffer_meshes_are_errors() {
    let Some(ctx) = GpuContext::for_tests() else {
        return;
    };
    let base = boxes_setup(None);
    let mesh = base.scene.objects[1].mesh.clone();
    let mut loaded = load_env(&ctx, &env_config(16, 2), &base).unwrap();
    let device = &ctx.device;
    let bytes = std::mem::size_of_val(mesh.vertices()) as u64;
    let buffer = |usage, size| blank_buffer(device, usage, size);
    let both = wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE;
    let good = buffer(both, bytes);
    let count = mesh.vertices().len() as u32;
    let desc = |vertices, vertex_count, indices, bounds| EnvBufferMesh {
        vertices,
        vertex_count,
        indices,
        bounds,
        convex: false,
    };
    let pass = &mut loaded.pass;
    let vertex_only = buffer(wgpu::BufferUsages::VERTEX, bytes);
    let b = mesh.bounds();
    let idx = mesh.indices();
    assert!(invalid(
        pass.insert_buffer_mesh(device, &desc(&vertex_only, count, idx, b))
    ));
    let small = buffer(both, bytes - 32);
    assert!(invalid(
        pass.insert_buffer_mesh(device, &desc(&small, count, idx, b))
    ));
    assert!(invalid(
        pass.insert_buffer_mesh(device, &desc(&good, 0, idx, b))
    ));
    assert!(invalid(pass.insert_buffer_mesh(
        device,
        &desc(&good, count, &idx[..idx.len() - 1], b)
    )));
    let mut out_of_range = idx.to_vec();
    out_of_range[4] = count;
    assert!(invalid(pass.insert_buffer_mesh(
        device,
        &desc(&good, count, &out_of_range, b)
    )));
    let nan = (Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ONE);
    assert!(invalid(
        pass.insert_buffer_mesh(device, &desc(&good, count, idx, nan))
    ));
    let inverted = (Vec3::ONE, Vec3::ZERO);
    assert!(invalid(
        pass.insert_buffer_mesh(device, &desc(&good, count, idx, inverted))
    ));

    // A good one: vertices_changed works on it, update_mesh does not; the reverse for an
    // ordinary mesh; and a removed id is stale for both.
    let id = pass
        .insert_buffer_mesh(device, &desc(&good, count, idx, b))
        .unwrap();
    assert!(pass.vertices_changed(id, None).is_ok());
    assert!(invalid(pass.vertices_changed(id, Some(nan))));
    assert!(invalid(pass.update_mesh(device, &ctx.queue, id, &mesh)));
    let owned = pass.insert_mesh(device, &mesh);
    assert!(invalid(pass.vertices_changed(owned, None)));
    pass.remove_mesh(device, id).unwrap();
    assert!(pass.vertices_changed(id, None).is_err());
    // The slot, reused by an ordinary mesh, is an ordinary mesh.
    let reused = pass.insert_mesh(device, &mesh);
    assert!(invalid(pass.vertices_changed(reused, None)));
    assert!(pass.update_mesh(device, &ctx.queue, reused, &mesh).is_ok());
}
