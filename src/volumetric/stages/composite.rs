//! Stage 6: the full-resolution draw (`shaders/volumetric/composite.wgsl`) that brings the
//! coarse scattering back to full resolution through the plan's upsampling filter and blends it
//! into the caller's colour: colour·e^(−β·t) + in-scattering for the frame's first light, and
//! colour + in-scattering for every further light (the same entry points; only the blend's
//! destination factor differs: the source alpha e^(−β·t), or one). Owns its layout and its
//! pipelines, keyed by [`CompositeKey`].

use super::{D2, PipelineCache, UNFILTERED, layout, pipeline_layout, tex_entry, uniform_entry};
use crate::Error;
use crate::gpu::{GpuTimer, bind_group, create_shader_module};
use crate::volumetric::plan::CompositeMode;

/// What a composite pipeline is built for: its entry point, the colour target's format and
/// whether it attenuates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct CompositeKey {
    /// The entry point.
    pub mode: CompositeMode,
    /// The caller's colour format (`config.color_format`).
    pub format: wgpu::TextureFormat,
    /// true: colour·e^(−β·t) + in-scattering (the frame's one attenuating composite); false:
    /// colour + in-scattering (every further light of the frame).
    pub attenuates: bool,
}

/// The caller's views and the pass's resources a composite draw reads and writes.
pub(crate) struct CompositeBindings<'a> {
    /// The pass's uniforms.
    pub uniforms: &'a wgpu::Buffer,
    /// The caller's depth buffer.
    pub depth: &'a wgpu::TextureView,
    /// The coarse scattering.
    pub scattering: &'a wgpu::TextureView,
    /// The caller's colour target, blended into.
    pub color: &'a wgpu::TextureView,
}

/// The composite stage (see the module docs).
pub(crate) struct CompositeStage {
    layout: wgpu::BindGroupLayout,
    pipelines: PipelineCache<CompositeKey, wgpu::RenderPipeline>,
}

impl CompositeStage {
    /// The stage's layout; no pipeline yet.
    pub fn new(device: &wgpu::Device) -> CompositeStage {
        CompositeStage {
            layout: layout(
                device,
                "volumetric composite",
                &[
                    uniform_entry(0, wgpu::ShaderStages::FRAGMENT, false),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                ],
            ),
            pipelines: PipelineCache::new(),
        }
    }

    /// Builds the pipeline of `key`.
    pub fn prepare(&mut self, device: &wgpu::Device, key: CompositeKey) -> Result<(), Error> {
        let own = &self.layout;
        self.pipelines
            .ensure(key, |key| build_pipeline(device, own, key))
    }

    /// Draws the composite of `key` (timer scope `composite`).
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        key: CompositeKey,
        inputs: &CompositeBindings<'_>,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let pipeline = self.pipelines.get(&key).ok_or_else(super::missing)?;
        let group = bind_group(
            device,
            "volumetric composite",
            &self.layout,
            &[
                inputs.uniforms.as_entire_binding(),
                wgpu::BindingResource::TextureView(inputs.depth),
                wgpu::BindingResource::TextureView(inputs.scattering),
            ],
        );
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("composite"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: inputs.color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timer.and_then(|t| t.render_pass("composite")),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, &group, &[]);
        pass.draw(0..3, 0..1);
        Ok(())
    }

    /// The names of the pipelines built so far (their entry points).
    pub fn pipeline_names(&self) -> impl Iterator<Item = String> {
        self.pipelines.keys().map(|k| {
            let add = if k.attenuates { "" } else { "[add]" };
            format!("{}{add}", k.mode.entry_point())
        })
    }
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    key: CompositeKey,
) -> Result<wgpu::RenderPipeline, Error> {
    let entry = key.mode.entry_point();
    let module = create_shader_module(device, "volumetric/composite.wgsl")?;
    let layout = pipeline_layout(device, entry, &[Some(layout)]);
    // The in-scattering is clamped to what the target can hold (never +Inf).
    let output_max = match key.format {
        wgpu::TextureFormat::Rgba16Float => 65504.0,
        _ => f64::from(f32::MAX),
    };
    // colour·T + inscatter, with T in the source alpha (colour + inscatter for a light after
    // the first); the target's alpha is kept.
    let blend = wgpu::BlendState {
        color: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::One,
            dst_factor: if key.attenuates {
                wgpu::BlendFactor::SrcAlpha
            } else {
                wgpu::BlendFactor::One
            },
            operation: wgpu::BlendOperation::Add,
        },
        alpha: wgpu::BlendComponent {
            src_factor: wgpu::BlendFactor::Zero,
            dst_factor: wgpu::BlendFactor::One,
            operation: wgpu::BlendOperation::Add,
        },
    };
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(entry),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_fullscreen"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(entry),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &[("OUTPUT_MAX", output_max)],
                    ..Default::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format: key.format,
                    blend: Some(blend),
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        }),
    )
}
