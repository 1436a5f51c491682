//! The environment-light pass's GPU stages, one file each (shadow maps, UV atlas, visibility,
//! shading), and what they share: the uploaded meshes, the per-frame buffers every stage binds,
//! growable buffers, bind-group-layout shorthands and the typed pipeline cache.

pub(crate) mod atlas;
pub(crate) mod shade;
pub(crate) mod shadow_maps;
pub(crate) mod visibility;

use super::uniforms::{DirectionUniform, ModelUniform};
pub(crate) use crate::gpu::cache::{PipelineCache, layout};
use std::hash::Hash;

/// An uploaded mesh: what every stage draws or dispatches over.
pub(crate) struct GpuMesh {
    /// Interleaved [`super::EnvVertex`] data (vertex and storage).
    pub vertices: wgpu::Buffer,
    /// u32 triangle indices.
    pub indices: wgpu::Buffer,
    /// The number of indices.
    pub index_count: u32,
    /// `vertices` as the per-vertex visibility dispatch reads them
    /// ([`visibility::VisibilityStage::mesh_group`]).
    pub group: wgpu::BindGroup,
}

impl GpuMesh {
    /// Binds its buffers and draws instance `instance` of it.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, instance: u32) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        pass.draw_indexed(0..self.index_count, 0, instance..instance + 1);
    }
}

/// The per-frame buffers several stages bind: the instances' transforms and the directions.
pub(crate) struct FrameBuffers {
    /// [`ModelUniform`] per instance.
    pub models: Grow,
    /// [`DirectionUniform`] per direction.
    pub directions: Grow,
    /// The comparison sampler of the shadow maps (2×2 PCF), for visibility and brute force.
    pub shadow_sampler: wgpu::Sampler,
}

impl FrameBuffers {
    pub fn new(device: &wgpu::Device) -> FrameBuffers {
        let st = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        FrameBuffers {
            models: Grow::new(device, "env models", st, 4096),
            // Bound whole as the shaders' uniform `array<Direction, 256>` (at most 256
            // directions, so it never grows).
            directions: Grow::new(
                device,
                "env directions",
                st | wgpu::BufferUsages::UNIFORM,
                crate::env::DIRECTIONS_UNIFORM_BYTES,
            ),
            shadow_sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("env shadow"),
                address_mode_u: wgpu::AddressMode::ClampToEdge,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: wgpu::MipmapFilterMode::Nearest,
                compare: Some(wgpu::CompareFunction::LessEqual),
                ..Default::default()
            }),
        }
    }

    /// Uploads the frame's models and directions; true if a buffer was replaced (the bind
    /// groups that hold it must be rebuilt).
    pub fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        models: &[ModelUniform],
        directions: &[DirectionUniform],
    ) -> bool {
        let mut replaced = self.models.ensure(
            device,
            (models.len().max(1) * std::mem::size_of::<ModelUniform>()) as u64,
        );
        if !models.is_empty() {
            queue.write_buffer(&self.models.buffer, 0, bytemuck::cast_slice(models));
        }
        replaced |= self.directions.ensure(
            device,
            (directions.len().max(1) * std::mem::size_of::<DirectionUniform>()) as u64,
        );
        if !directions.is_empty() {
            queue.write_buffer(&self.directions.buffer, 0, bytemuck::cast_slice(directions));
        }
        replaced
    }
}

/// A growable GPU buffer, bound whole.
pub(crate) struct Grow {
    pub buffer: wgpu::Buffer,
    size: u64,
}

impl Grow {
    pub fn new(device: &wgpu::Device, label: &str, usage: wgpu::BufferUsages, size: u64) -> Grow {
        let size = size.max(256);
        Grow {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            }),
            size,
        }
    }

    /// Makes room for `bytes`; true if the buffer was replaced (bind groups must be rebuilt).
    pub fn ensure(&mut self, device: &wgpu::Device, bytes: u64) -> bool {
        if bytes <= self.size {
            return false;
        }
        // Room to grow, but never past what one storage binding may hold (the buffers are bound
        // whole).
        let limits = device.limits();
        let cap = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let size = bytes.next_power_of_two().max(256).min(cap).max(bytes);
        self.buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("crepuscular env buffer"),
            size,
            usage: self.buffer.usage(),
            mapped_at_creation: false,
        });
        self.size = size;
        true
    }
}

/// A pipeline cache key: what a pipeline depends on, and the name it is listed by.
pub(crate) trait PipelineKey: Copy + Eq + Hash {
    /// The name [`super::EnvShadowPass::built_pipelines`] lists it by: its fragment or compute
    /// entry point, or the stage's name for the shadow maps (vertex only) and the atlas.
    fn name(&self) -> &'static str;
}

/// The error of a stage whose resources `prepare` should have made.
pub(crate) fn missing(what: &str) -> crate::Error {
    crate::Error::InvalidArgument {
        name: "record",
        reason: format!("{what} missing (prepare did not build it)"),
    }
}

/// A bind-group-layout entry.
pub(crate) fn entry(
    binding: u32,
    stages: wgpu::ShaderStages,
    ty: wgpu::BindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: stages,
        ty,
        count: None,
    }
}

/// A uniform buffer binding (with a dynamic offset or not).
pub(crate) fn uniform(dynamic: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Uniform,
        has_dynamic_offset: dynamic,
        min_binding_size: None,
    }
}

/// A storage buffer binding.
pub(crate) fn storage(read_only: bool) -> wgpu::BindingType {
    wgpu::BindingType::Buffer {
        ty: wgpu::BufferBindingType::Storage { read_only },
        has_dynamic_offset: false,
        min_binding_size: None,
    }
}

/// A single-sampled texture binding.
pub(crate) fn texture(
    sample_type: wgpu::TextureSampleType,
    dim: wgpu::TextureViewDimension,
) -> wgpu::BindingType {
    wgpu::BindingType::Texture {
        sample_type,
        view_dimension: dim,
        multisampled: false,
    }
}

/// A uniform slice of one `T` at a dynamic offset.
pub(crate) fn dynamic_binding<T>(buffer: &wgpu::Buffer) -> wgpu::BindingResource<'_> {
    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
        buffer,
        offset: 0,
        size: wgpu::BufferSize::new(std::mem::size_of::<T>() as u64),
    })
}

/// The vertex layout of [`super::EnvVertex`]: position, normal, uv (the first `attributes`).
pub(crate) fn vertex_layout(attributes: &[wgpu::VertexAttribute]) -> wgpu::VertexBufferLayout<'_> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<super::EnvVertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    }
}

/// [`super::EnvVertex`]'s attributes: position, normal, uv at locations 0, 1, 2.
pub(crate) const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 3] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x2];
