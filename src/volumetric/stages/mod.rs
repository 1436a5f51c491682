//! The GPU stages of the volumetric pass, one file each, in recording order: the light's shadow
//! map and its VSM moments ([`shadow_map`]), the shadow-volume crossing depths ([`volumes`]),
//! the F′ table ([`f_prime`]), the scattering march ([`march`]) and the composite
//! ([`composite`]). Each owns its targets, its pipelines and its `encode`; this file holds what
//! they share: texture and layout helpers (the pipeline cache and the bind-group-layout helper
//! are `crate::gpu::cache`'s, shared with the environment pass).

pub(crate) mod composite;
pub(crate) mod depth_sample;
pub(crate) mod f_prime;
pub(crate) mod light_volume;
pub(crate) mod march;
pub(crate) mod shadow_map;
pub(crate) mod volumes;

pub(crate) use crate::gpu::cache::{PipelineCache, SharedPipeline, SharedPipelines, layout};

/// A single-mip, single-sample 2D texture with `layers` array layers.
pub(crate) fn texture_2d(
    device: &wgpu::Device,
    label: &str,
    (width, height): (u32, u32),
    layers: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        size: wgpu::Extent3d {
            width,
            height,
            depth_or_array_layers: layers,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage,
        view_formats: &[],
    })
}

/// The 1×1 white `Rgba8Unorm` texture that stands in for a spotlight without a texture.
pub(crate) fn white_texel(device: &wgpu::Device, queue: &wgpu::Queue) -> wgpu::TextureView {
    let white = texture_2d(
        device,
        "volumetric white texel",
        (1, 1),
        1,
        wgpu::TextureFormat::Rgba8Unorm,
        wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
    );
    queue.write_texture(
        white.as_image_copy(),
        &[255; 4],
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(4),
            rows_per_image: Some(1),
        },
        wgpu::Extent3d {
            width: 1,
            height: 1,
            depth_or_array_layers: 1,
        },
    );
    white.create_view(&Default::default())
}

/// A pipeline layout of `groups` (`None`: a group the entry point does not use).
pub(crate) fn pipeline_layout(
    device: &wgpu::Device,
    label: &str,
    groups: &[Option<&wgpu::BindGroupLayout>],
) -> wgpu::PipelineLayout {
    device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(label),
        bind_group_layouts: groups,
        immediate_size: 0,
    })
}

/// The compute pipeline of entry point `name` of `module` (also its label), laid out as
/// `groups`, with no override constants.
pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    name: &str,
    groups: &[Option<&wgpu::BindGroupLayout>],
) -> wgpu::ComputePipeline {
    let layout = pipeline_layout(device, name, groups);
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(name),
        layout: Some(&layout),
        module,
        entry_point: Some(name),
        compilation_options: Default::default(),
        cache: None,
    })
}

/// A sampled texture, visible to compute and fragment stages.
pub(crate) fn tex_entry(
    binding: u32,
    sample: wgpu::TextureSampleType,
    dim: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE | wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: sample,
            view_dimension: dim,
            multisampled: false,
        },
        count: None,
    }
}

/// A uniform buffer.
pub(crate) fn uniform_entry(
    binding: u32,
    stages: wgpu::ShaderStages,
    dynamic: bool,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: stages,
        ty: wgpu::BindingType::Buffer {
            ty: wgpu::BufferBindingType::Uniform,
            has_dynamic_offset: dynamic,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A write-only storage texture of `format` and `dim`, for compute.
pub(crate) fn storage_tex_entry(
    binding: u32,
    format: wgpu::TextureFormat,
    dim: wgpu::TextureViewDimension,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format,
            view_dimension: dim,
        },
        count: None,
    }
}

/// An unfilterable float texture (read with `textureLoad`).
pub(crate) const UNFILTERED: wgpu::TextureSampleType =
    wgpu::TextureSampleType::Float { filterable: false };
/// A 2D view.
pub(crate) const D2: wgpu::TextureViewDimension = wgpu::TextureViewDimension::D2;
/// A 3D view.
pub(crate) const D3: wgpu::TextureViewDimension = wgpu::TextureViewDimension::D3;
/// A 2D array view.
pub(crate) const D2_ARRAY: wgpu::TextureViewDimension = wgpu::TextureViewDimension::D2Array;

/// The vertex layout of the shadow-casting meshes: one `vec3<f32>` position at location 0
/// (the shadow-volume polygons, which reach infinity, are homogeneous: see `volumes.rs`).
pub(crate) const POSITION_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 12,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x3,
        offset: 0,
        shader_location: 0,
    }],
};

/// One `vec4<f32>` position at location 0: the shadow-volume polygons (homogeneous, w = 0 for
/// the vertices at infinity) and the light volume's vertices (w: the vertex's distance, which
/// the tile pass reads).
pub(crate) const VEC4_LAYOUT: wgpu::VertexBufferLayout<'static> = wgpu::VertexBufferLayout {
    array_stride: 16,
    step_mode: wgpu::VertexStepMode::Vertex,
    attributes: &[wgpu::VertexAttribute {
        format: wgpu::VertexFormat::Float32x4,
        offset: 0,
        shader_location: 0,
    }],
};

/// A `Depth32Float` test that writes, with `compare`.
pub(crate) fn depth_state(compare: wgpu::CompareFunction) -> wgpu::DepthStencilState {
    wgpu::DepthStencilState {
        format: wgpu::TextureFormat::Depth32Float,
        depth_write_enabled: Some(true),
        depth_compare: Some(compare),
        stencil: Default::default(),
        bias: Default::default(),
    }
}

/// The error of `record` when a stage's resources are missing (prepare did not make them).
pub(crate) fn missing() -> crate::Error {
    crate::Error::InvalidArgument {
        name: "record",
        reason: "internal resources missing: prepare again".into(),
    }
}

/// A uniform or storage buffer entry of a bind-group layout.
pub(crate) fn buffer_entry(
    binding: u32,
    visibility: wgpu::ShaderStages,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// Bind-group entries from (binding, resource) pairs.
pub(crate) fn entries<'a>(
    resources: &[(u32, wgpu::BindingResource<'a>)],
) -> Vec<wgpu::BindGroupEntry<'a>> {
    resources
        .iter()
        .map(|(binding, resource)| wgpu::BindGroupEntry {
            binding: *binding,
            resource: resource.clone(),
        })
        .collect()
}
