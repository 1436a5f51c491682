//! Issue 13, a caller-owned positions buffer: a mesh whose vertices the engine poses on the GPU
//! (here a compute shader standing in for the engine's skinning) casts and receives the env
//! shadows of each pose, as a fresh pass given that pose as an ordinary mesh does; the bad
//! inputs of `insert_buffer_mesh` and `vertices_changed` are errors.

use crepuscular::Error;
use crepuscular::env::{EnvBufferMesh, EnvMesh, EnvMethod, EnvVertex};
use crepuscular::gpu::GpuContext;
use crepuscular_dev::env::{EnvSetup, LoadedEnv, boxes_setup, env_config, load_env, render_frame};
use glam::{Mat3, Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

const SIZE: (u32, u32) = (64, 48);

/// The engine's skinning, reduced to one matrix per pose: each vertex's position by `pose`,
/// its normal by `normal` (the inverse transpose), renormalised; UVs copied. `EnvVertex` is
/// eight packed f32s, read and written as a flat array (no vec3 padding).
const SKIN_WGSL: &str = r#"
struct Pose { pose: mat4x4<f32>, normal: mat4x4<f32>, count: vec4<u32> }
@group(0) @binding(0) var<uniform> p: Pose;
@group(0) @binding(1) var<storage, read> rest: array<f32>;
@group(0) @binding(2) var<storage, read_write> posed: array<f32>;

@compute @workgroup_size(64)
fn skin(@builtin(global_invocation_id) id: vec3<u32>) {
    let i = id.x;
    if i >= p.count.x { return; }
    let b = 8u * i;
    let x = p.pose * vec4<f32>(rest[b], rest[b + 1u], rest[b + 2u], 1.0);
    let n = normalize((p.normal * vec4<f32>(rest[b + 3u], rest[b + 4u], rest[b + 5u], 0.0)).xyz);
    posed[b] = x.x; posed[b + 1u] = x.y; posed[b + 2u] = x.z;
    posed[b + 3u] = n.x; posed[b + 4u] = n.y; posed[b + 5u] = n.z;
    posed[b + 6u] = rest[b + 6u]; posed[b + 7u] = rest[b + 7u];
}
"#;

/// The poses: a shear and a squash that differ per frame (as `tests/engine_meshes.rs`).
fn pose(frame: usize) -> Mat4 {
    let t = frame as f32;
    Mat4::from_cols(
        Vec4::new(1.0 + 0.1 * t, 0.0, 0.0, 0.0),
        Vec4::new(0.25 * t, 1.0 - 0.15 * t, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0, 0.0),
        Vec4::new(0.0, 0.0, 0.0, 1.0),
    )
}

/// `mesh` posed on the CPU, the way the compute shader poses it.
fn posed_on_cpu(mesh: &EnvMesh, pose: Mat4) -> EnvMesh {
    let normal = Mat3::from_mat4(pose).inverse().transpose();
    let vertices = mesh
        .vertices()
        .iter()
        .map(|v| EnvVertex {
            position: pose.transform_point3(v.position.into()).into(),
            normal: (normal * Vec3::from(v.normal)).normalize().into(),
            uv: v.uv,
        })
        .collect();
    EnvMesh::new(vertices, mesh.indices().to_vec()).unwrap()
}

/// The engine's side: the rest pose, the buffer it owns and writes, and its skinning pipeline.
struct Skinning {
    pipeline: wgpu::ComputePipeline,
    rest: wgpu::Buffer,
    posed: wgpu::Buffer,
    uniform: wgpu::Buffer,
    count: u32,
}

impl Skinning {
    fn new(ctx: &GpuContext, mesh: &EnvMesh) -> Skinning {
        let device = &ctx.device;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("engine skinning"),
            source: wgpu::ShaderSource::Wgsl(SKIN_WGSL.into()),
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("engine skinning"),
            layout: None,
            module: &module,
            entry_point: Some("skin"),
            compilation_options: Default::default(),
            cache: None,
        });
        let rest = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("rest pose"),
            contents: bytemuck::cast_slice(mesh.vertices()),
            usage: wgpu::BufferUsages::STORAGE,
        });
        // The buffer the engine owns: its skinning writes it, the pass draws and reads it.
        let posed = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("posed vertices (engine-owned)"),
            size: std::mem::size_of_val(mesh.vertices()) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("pose"),
            size: 144,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Skinning {
            pipeline,
            rest,
            posed,
            uniform,
            count: mesh.vertices().len() as u32,
        }
    }

    /// Poses the mesh on the GPU, submitted before the pass's frame (the engine's own work).
    fn skin(&self, ctx: &GpuContext, pose: Mat4) {
        let normal = Mat4::from_mat3(Mat3::from_mat4(pose).inverse().transpose());
        let mut bytes = Vec::with_capacity(144);
        bytes.extend_from_slice(bytemuck::cast_slice(&pose.to_cols_array()));
        bytes.extend_from_slice(bytemuck::cast_slice(&normal.to_cols_array()));
        bytes.extend_from_slice(bytemuck::cast_slice(&[self.count, 0, 0, 0]));
        ctx.queue.write_buffer(&self.uniform, 0, &bytes);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("engine skinning"),
            layout: &self.pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: self.uniform.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: self.rest.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: self.posed.as_entire_binding(),
                },
            ],
        });
        let mut encoder = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor::default());
        {
            let mut c = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor::default());
            c.set_pipeline(&self.pipeline);
            c.set_bind_group(0, &group, &[]);
            c.dispatch_workgroups(self.count.div_ceil(64), 1, 1);
        }
        ctx.queue.submit([encoder.finish()]);
    }
}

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
    let mut previous: Option<Vec<f32>> = None;
    for k in 0..3 {
        let mut posed = base.clone();
        posed.scene.objects[moving].mesh = posed_on_cpu(&rest, pose(k));
        // The engine poses the mesh in its buffer and says so, with this pose's bounds (the
        // shadow maps are fitted to them, as they are to a fresh pass's mesh).
        skinning.skin(&ctx, pose(k));
        loaded
            .pass
            .vertices_changed(id, Some(posed.scene.objects[moving].mesh.bounds()))
            .unwrap();
        let skinned = render(&ctx, &mut loaded, &posed);
        let mut fresh_loaded = load_env(&ctx, &config, &posed).unwrap();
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
            let moved = max_diff(&skinned, prev);
            println!("pose {k}: moved by {moved:e} from the pose before");
            assert!(
                moved > 1e-2 * peak,
                "pose {k}: the shadows did not move ({moved})"
            );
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
    let buffer = |usage, size| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: None,
            size,
            usage,
            mapped_at_creation: false,
        })
    };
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
