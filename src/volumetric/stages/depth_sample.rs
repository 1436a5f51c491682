//! Stage 0, only for a multisampled depth buffer (`config.depth_samples` > 1): sample 0 of
//! each pixel of the caller's depth copied into a single-sample `Depth32Float` target
//! (`shaders/volumetric/depth_sample.wgsl`, a separate pipeline whose binding is
//! `texture_depth_multisampled_2d`), which the later stages read in place of the caller's
//! buffer. Owns that target and its pipeline.

use super::{pipeline_layout, texture_2d};
use crate::Error;
use crate::gpu::{GpuTimer, bind_group, create_shader_module};

/// The sample-0 copy of the caller's depth.
pub(crate) struct DepthSampleStage {
    layout: wgpu::BindGroupLayout,
    pipeline: Option<wgpu::RenderPipeline>,
    /// The single-sample copy and its view, at the size they were made for.
    target: Option<((u32, u32), wgpu::Texture, wgpu::TextureView)>,
}

impl DepthSampleStage {
    /// The stage's layout; no pipeline or target yet.
    pub fn new(device: &wgpu::Device) -> DepthSampleStage {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("volumetric depth sample"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Depth,
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: true,
                },
                count: None,
            }],
        });
        DepthSampleStage {
            layout,
            pipeline: None,
            target: None,
        }
    }

    /// Builds the pipeline and a target of `size` (once per size).
    pub fn prepare(&mut self, device: &wgpu::Device, size: (u32, u32)) -> Result<(), Error> {
        if self.pipeline.is_none() {
            self.pipeline = Some(build_pipeline(device, &self.layout)?);
        }
        if self.target.as_ref().is_none_or(|t| t.0 != size) {
            let texture = texture_2d(
                device,
                "volumetric depth sample 0",
                size,
                1,
                wgpu::TextureFormat::Depth32Float,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            );
            let view = texture.create_view(&Default::default());
            self.target = Some((size, texture, view));
        }
        Ok(())
    }

    /// Copies sample 0 of `msaa_depth` into the target (timer scope `depth_sample`) and returns
    /// the target's view for the later stages.
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        msaa_depth: &wgpu::TextureView,
        timer: Option<&mut GpuTimer>,
    ) -> Result<&wgpu::TextureView, Error> {
        let (pipeline, (_, _, view)) = match (&self.pipeline, &self.target) {
            (Some(p), Some(t)) => (p, t),
            _ => return Err(super::missing()),
        };
        let group = bind_group(
            device,
            "volumetric depth sample",
            &self.layout,
            &[wgpu::BindingResource::TextureView(msaa_depth)],
        );
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("depth sample 0"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(0.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: timer.and_then(|t| t.render_pass("depth_sample")),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
        Ok(view)
    }

    /// The single-sample copy, once made.
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.target.as_ref().map(|t| &t.1)
    }
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
) -> Result<wgpu::RenderPipeline, Error> {
    let module = create_shader_module(device, "volumetric/depth_sample.wgsl")?;
    let layout = pipeline_layout(device, "volumetric depth sample", &[Some(layout)]);
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("fs_sample_zero"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Always),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs_sample_zero"),
                compilation_options: Default::default(),
                targets: &[],
            }),
            multiview_mask: None,
            cache: None,
        }),
    )
}
