//! The engine's GPU skinning, as the skinning tests stand in for it: a compute shader that poses
//! a mesh's [`EnvVertex`]es (the rest pose in a buffer of its own) into a vertex buffer the
//! "engine" owns, with one matrix per pose: each position by the pose, each normal by its
//! inverse transpose, renormalised; UVs copied. The posed buffer has `VERTEX | STORAGE` usage,
//! so it feeds both `EnvShadowPass::insert_buffer_mesh` and
//! `VolumetricShadowPass::insert_buffer_mesh` (stride 32, offset 0).

use crepuscular::env::{EnvMesh, EnvVertex};
use crepuscular::gpu::GpuContext;
use glam::{Mat3, Mat4, Vec3, Vec4};
use wgpu::util::DeviceExt;

/// `EnvVertex` is eight packed f32s, read and written as a flat array (no vec3 padding).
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

/// The skinning tests' poses: a shear and a squash about the origin's floor (y = 0) that differ
/// per frame, `strength` scaling both (frame 0 is the rest pose).
pub fn pose(frame: usize, strength: f32) -> Mat4 {
    let t = frame as f32 * strength;
    Mat4::from_cols(
        Vec4::new(1.0 + 0.1 * t, 0.0, 0.0, 0.0),
        Vec4::new(0.25 * t, 1.0 - 0.15 * t, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0, 0.0),
        Vec4::new(0.0, 0.0, 0.0, 1.0),
    )
}

/// `mesh` posed on the CPU, the way [`Skinning::skin`] poses it on the GPU.
pub fn posed_on_cpu(mesh: &EnvMesh, pose: Mat4) -> EnvMesh {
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
    EnvMesh::new(vertices, mesh.indices().to_vec()).expect("a posed mesh is a mesh")
}

/// The engine's side: the rest pose, the buffer it owns and writes, and its skinning pipeline.
pub struct Skinning {
    pipeline: wgpu::ComputePipeline,
    rest: wgpu::Buffer,
    /// The posed vertices (`EnvVertex`, `VERTEX | STORAGE`): the engine-owned buffer the passes
    /// are given.
    pub posed: wgpu::Buffer,
    uniform: wgpu::Buffer,
    /// How many vertices the mesh has.
    pub count: u32,
}

impl Skinning {
    /// The pipeline and buffers for `mesh` (its rest pose); nothing is posed yet.
    pub fn new(ctx: &GpuContext, mesh: &EnvMesh) -> Skinning {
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

    /// Poses the mesh by `pose` on the GPU, submitted at once (the engine's own work, before
    /// the passes' frame).
    pub fn skin(&self, ctx: &GpuContext, pose: Mat4) {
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

/// Panics unless pose `k`'s frame `now` moved from the pose before's (`before`) by more than 1%
/// of `peak` somewhere: the skinning tests' check that a new pose changed the shadows (a pass
/// that kept the old shadow maps would not).
pub fn assert_moved(k: usize, now: &[f32], before: &[f32], peak: f32) {
    let moved = now
        .iter()
        .zip(before)
        .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
    println!("pose {k}: moved by {moved:e} from the pose before");
    assert!(
        moved > 1e-2 * peak,
        "pose {k}: the shadows did not move ({moved})"
    );
}

/// An unlabelled buffer of `size` bytes with `usage`, never written: what the skinning tests'
/// bad-input cases hand to `insert_buffer_mesh`.
pub fn blank_buffer(device: &wgpu::Device, usage: wgpu::BufferUsages, size: u64) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size,
        usage,
        mapped_at_creation: false,
    })
}
