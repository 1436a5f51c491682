//! Stage 3a, the UV atlases (`shaders/env/atlas.wgsl`, texel visibility only): each receiver
//! inserted with an atlas is rasterised at its texture coordinates into two `Rgba32Float`
//! targets, world position (w = 1 where covered) and world normal, that `visibility_texel`
//! reads (CPU twin: [`crate::env::cpu::rasterize_atlas`]). Owns the targets per instance, their
//! bind groups, and the pipeline.

use super::{
    FrameBuffers, GpuMesh, PipelineCache, PipelineKey, VERTEX_ATTRIBUTES, entry, layout, missing,
    storage, texture, vertex_layout,
};
use crate::Error;
use crate::gpu::{bind_group, create_shader_module};
use std::collections::HashMap;

/// The atlas raster pipeline (`vs_atlas` / `fs_atlas`; listed as "atlas").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct AtlasKey;

impl PipelineKey for AtlasKey {
    fn name(&self) -> &'static str {
        "atlas"
    }
}

/// The format of both atlas targets.
const ATLAS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// One receiver's atlas.
struct Atlas {
    size: u32,
    position: wgpu::TextureView,
    normal: wgpu::TextureView,
    /// Both targets as `visibility_texel` binds them (group 2).
    group: wgpu::BindGroup,
}

pub(crate) struct AtlasStage {
    draw_layout: wgpu::BindGroupLayout,
    texel_layout: wgpu::BindGroupLayout,
    atlases: HashMap<usize, Atlas>,
    draw_group: Option<wgpu::BindGroup>,
    pipelines: PipelineCache<AtlasKey, wgpu::RenderPipeline>,
}

impl AtlasStage {
    pub fn new(device: &wgpu::Device) -> AtlasStage {
        use wgpu::ShaderStages as S;
        let unfiltered = wgpu::TextureSampleType::Float { filterable: false };
        let d2 = wgpu::TextureViewDimension::D2;
        AtlasStage {
            draw_layout: layout(
                device,
                "env atlas draw",
                &[entry(0, S::VERTEX, storage(true))],
            ),
            texel_layout: layout(
                device,
                "env atlas",
                &[
                    entry(0, S::COMPUTE, texture(unfiltered, d2)),
                    entry(1, S::COMPUTE, texture(unfiltered, d2)),
                ],
            ),
            atlases: HashMap::new(),
            draw_group: None,
            pipelines: PipelineCache::new(),
        }
    }

    /// The layout `visibility_texel` binds an atlas with (group 2).
    pub fn texel_layout(&self) -> &wgpu::BindGroupLayout {
        &self.texel_layout
    }

    /// Makes the `size`² targets of receiving instance `instance` unless it has them.
    pub fn ensure_targets(&mut self, device: &wgpu::Device, instance: usize, size: u32) {
        if self.atlases.get(&instance).is_some_and(|a| a.size == size) {
            return;
        }
        let target = |label| {
            device
                .create_texture(&wgpu::TextureDescriptor {
                    label: Some(label),
                    size: wgpu::Extent3d {
                        width: size,
                        height: size,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format: ATLAS_FORMAT,
                    usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                        | wgpu::TextureUsages::TEXTURE_BINDING
                        | wgpu::TextureUsages::COPY_SRC,
                    view_formats: &[],
                })
                .create_view(&Default::default())
        };
        let (position, normal) = (target("env atlas position"), target("env atlas normal"));
        let group = bind_group(
            device,
            "env atlas",
            &self.texel_layout,
            &[
                wgpu::BindingResource::TextureView(&position),
                wgpu::BindingResource::TextureView(&normal),
            ],
        );
        self.atlases.insert(
            instance,
            Atlas {
                size,
                position,
                normal,
                group,
            },
        );
    }

    /// Rebuilds the draw bind group (after the frame buffers replaced a buffer).
    pub fn bind(&mut self, device: &wgpu::Device, frame: &FrameBuffers) {
        self.draw_group = Some(bind_group(
            device,
            "env atlas draw",
            &self.draw_layout,
            &[frame.models.buffer.as_entire_binding()],
        ));
    }

    /// Builds the pipeline unless it is built.
    pub fn ensure_pipeline(&mut self, device: &wgpu::Device) -> Result<(), Error> {
        let layout = &self.draw_layout;
        self.pipelines.ensure(AtlasKey, |_| build(device, layout))
    }

    /// The names of the pipelines built.
    pub fn pipeline_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.pipelines.keys().map(|k| k.name())
    }

    /// The targets (position, normal) of receiving instance `instance`, once made.
    pub fn textures(&self, instance: usize) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.atlases
            .get(&instance)
            .map(|a| (a.position.texture(), a.normal.texture()))
    }

    /// The bind group `visibility_texel` reads instance `instance`'s atlas through.
    pub fn texel_group(&self, instance: usize) -> Option<&wgpu::BindGroup> {
        self.atlases.get(&instance).map(|a| &a.group)
    }

    /// Rasterises instance `instance` of `mesh` into its atlas (cleared first).
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        mesh: &GpuMesh,
        instance: usize,
    ) -> Result<(), Error> {
        let (Some(a), Some(group)) = (self.atlases.get(&instance), self.draw_group.as_ref()) else {
            return Err(missing("atlas targets"));
        };
        let pipeline = self
            .pipelines
            .get(&AtlasKey)
            .ok_or_else(|| missing("atlas pipeline"))?;
        let attachment = |view| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("env atlas"),
            color_attachments: &[attachment(&a.position), attachment(&a.normal)],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        mesh.draw(&mut pass, instance as u32);
        Ok(())
    }
}

fn build(
    device: &wgpu::Device,
    bind_layout: &wgpu::BindGroupLayout,
) -> Result<wgpu::RenderPipeline, Error> {
    let module = create_shader_module(device, "env/atlas.wgsl")?;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("atlas"),
        bind_group_layouts: &[Some(bind_layout)],
        immediate_size: 0,
    });
    let target = Some(wgpu::ColorTargetState {
        format: ATLAS_FORMAT,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    });
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("env atlas"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_atlas"),
                compilation_options: Default::default(),
                buffers: &[Some(vertex_layout(&VERTEX_ATTRIBUTES))],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_atlas"),
                compilation_options: Default::default(),
                targets: &[target.clone(), target],
            }),
            multiview_mask: None,
            cache: None,
        }),
    )
}
