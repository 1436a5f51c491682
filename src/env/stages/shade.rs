//! Stages 4–5, shading (`shaders/env/shade.wgsl`): every receiver drawn into the caller's HDR
//! colour and depth, with SH diffuse (`fs_lambert`), SH diffuse plus the filtered-importance-
//! sampled lobe (`fs_phong`, `fs_ggx`), or the brute-force baseline (`fs_brute`) (CPU twins:
//! [`crate::env::cpu::shade()`], [`crate::env::cpu::shade_brute_force`]). Owns the frame and
//! per-draw uniforms, the material bind groups, the white stand-in texture, and the pipelines.
//!
//! Group 0 of the shading pipelines is the **material module's** group
//! (`shaders/env/material.wgsl`, [`crate::env::material_wgsl`]): the same layout and bind
//! group an engine binds for its own material shaders
//! ([`crate::EnvShadowPass::material_bind_group`]). Group 1 is the draw's uniform and textures,
//! group 2 the instances' transforms.

use super::{
    GpuMesh, Grow, PipelineCache, PipelineKey, VERTEX_ATTRIBUTES, dynamic_binding, entry, layout,
    missing, storage, texture, uniform, vertex_layout,
};
use crate::Error;
use crate::env::plan::ShadeShader;
use crate::env::uniforms::{DrawUniform, FrameUniform, ReceiverUniform, STRIDE};
use crate::env::{EnvShadowConfig, EnvTargets, EnvTextureId};
use crate::gpu::targets::depth_compare;
use crate::gpu::{GpuTimer, bind_group, create_shader_module, f32_to_f16};
use crate::scene::DepthConvention;
use std::collections::HashMap;

/// A shading pipeline: its fragment entry point and what it is specialised for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct ShadeKey {
    /// The fragment shader.
    pub shader: ShadeShader,
    /// SH bands (the `BANDS` override).
    pub bands: u32,
    /// The caller's colour format (also sets `OUTPUT_MAX`).
    pub color_format: wgpu::TextureFormat,
    /// The caller's depth format.
    pub depth_format: wgpu::TextureFormat,
    /// The caller's depth convention: the depth compare (`Less` or `Greater`).
    pub depth: DepthConvention,
    /// Samples per pixel of the caller's targets.
    pub samples: u32,
}

impl ShadeKey {
    /// The pipeline of `shader` for the pass configured by `config`.
    pub fn new(shader: ShadeShader, config: &EnvShadowConfig, depth: DepthConvention) -> ShadeKey {
        ShadeKey {
            shader,
            bands: config.bands,
            color_format: config.color_format,
            depth_format: config.depth_format,
            depth,
            samples: config.samples,
        }
    }
}

impl PipelineKey for ShadeKey {
    fn name(&self) -> &'static str {
        self.shader.entry_point()
    }
}

/// A material's textures (albedo, gloss); `None` binds white.
pub(crate) type MaterialTextures = (Option<EnvTextureId>, Option<EnvTextureId>);

/// One receiver's draw, as recorded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct ShadeDraw {
    /// Its mesh id.
    pub mesh: usize,
    /// Its instance index.
    pub instance: u32,
    /// Its [`DrawUniform`]'s dynamic offset.
    pub offset: u32,
    /// Its pipeline.
    pub key: ShadeKey,
    /// Its material bind group.
    pub textures: MaterialTextures,
}

/// What the material bind group (group 0) and the models group (group 2) hold besides the
/// stage's own buffers.
pub(crate) struct FrameBindings<'a> {
    /// The instances' [`crate::env::uniforms::ModelUniform`]s.
    pub models: &'a wgpu::Buffer,
    /// The visibility coefficients.
    pub coefficients: &'a wgpu::Buffer,
    /// The stored irradiance (per vertex or texel).
    pub irradiance: &'a wgpu::Buffer,
    /// The lighting table.
    pub table: &'a wgpu::Buffer,
    /// The mip-mapped environment.
    pub environment: &'a wgpu::TextureView,
    /// Its sampler.
    pub environment_sampler: &'a wgpu::Sampler,
    /// The [`crate::env::uniforms::DirectionUniform`]s.
    pub directions: &'a wgpu::Buffer,
    /// The shadow-map array.
    pub shadow_maps: &'a wgpu::TextureView,
    /// Its comparison sampler.
    pub shadow_sampler: &'a wgpu::Sampler,
}

pub(crate) struct ShadeStage {
    /// The material module's group (group 0 here; the engine's choice in its own shaders).
    material_layout: wgpu::BindGroupLayout,
    draw_layout: wgpu::BindGroupLayout,
    models_layout: wgpu::BindGroupLayout,
    frame_uniform: wgpu::Buffer,
    /// One [`ReceiverUniform`] per frame instance.
    receivers: Grow,
    draw_uniforms: Grow,
    material_group: Option<wgpu::BindGroup>,
    models_group: Option<wgpu::BindGroup>,
    draw_groups: HashMap<MaterialTextures, wgpu::BindGroup>,
    /// 1×1 white, bound where a material has no texture (filled by the first `prepare`).
    white_texture: wgpu::Texture,
    white: wgpu::TextureView,
    white_ready: bool,
    material_sampler: wgpu::Sampler,
    pipelines: PipelineCache<ShadeKey, wgpu::RenderPipeline>,
}

impl ShadeStage {
    pub fn new(device: &wgpu::Device) -> ShadeStage {
        use wgpu::ShaderStages as S;
        let vf = S::VERTEX | S::FRAGMENT;
        let float = wgpu::TextureSampleType::Float { filterable: true };
        let d2 = wgpu::TextureViewDimension::D2;
        let filtering = wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering);
        let white_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("env white"),
            size: wgpu::Extent3d {
                width: 1,
                height: 1,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba16Float,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        ShadeStage {
            material_layout: material_layout(device),
            models_layout: layout(device, "env models", &[entry(0, vf, storage(true))]),
            draw_layout: layout(
                device,
                "env draw",
                &[
                    entry(0, vf, uniform(true)),
                    entry(1, S::FRAGMENT, texture(float, d2)),
                    entry(2, S::FRAGMENT, texture(float, d2)),
                    entry(3, S::FRAGMENT, filtering),
                ],
            ),
            frame_uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("env frame"),
                size: std::mem::size_of::<FrameUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            receivers: Grow::new(
                device,
                "env receivers",
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                16 * 64,
            ),
            draw_uniforms: Grow::new(
                device,
                "env draws",
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                STRIDE * 16,
            ),
            material_group: None,
            models_group: None,
            draw_groups: HashMap::new(),
            white: white_texture.create_view(&Default::default()),
            white_texture,
            white_ready: false,
            material_sampler: device.create_sampler(&wgpu::SamplerDescriptor {
                label: Some("env material"),
                address_mode_u: wgpu::AddressMode::Repeat,
                address_mode_v: wgpu::AddressMode::ClampToEdge,
                mag_filter: wgpu::FilterMode::Linear,
                min_filter: wgpu::FilterMode::Linear,
                mipmap_filter: wgpu::MipmapFilterMode::Nearest,
                ..Default::default()
            }),
            pipelines: PipelineCache::new(),
        }
    }

    /// Whether the material and models bind groups must be (re)built.
    pub fn needs_frame_group(&self) -> bool {
        self.material_group.is_none() || self.models_group.is_none()
    }

    /// Forgets the material and models bind groups (a resource they hold is being replaced).
    pub fn drop_frame_group(&mut self) {
        self.material_group = None;
        self.models_group = None;
    }

    /// The material module's bind group layout.
    pub fn material_layout(&self) -> &wgpu::BindGroupLayout {
        &self.material_layout
    }

    /// The material module's bind group, once built.
    pub fn material_group(&self) -> Option<&wgpu::BindGroup> {
        self.material_group.as_ref()
    }

    /// Uploads the frame uniform, the receivers and one [`DrawUniform`] per draw (at
    /// [`STRIDE`]), and makes the bind groups of the draws' `materials` (`textures`: the pass's
    /// textures by id). True if the receivers buffer was replaced (the material group must be
    /// rebuilt).
    #[allow(clippy::too_many_arguments)]
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &FrameUniform,
        receivers: &[ReceiverUniform],
        draws: &[DrawUniform],
        materials: &[MaterialTextures],
        textures: &[wgpu::TextureView],
    ) -> bool {
        if !self.white_ready {
            let one = f32_to_f16(1.0);
            queue.write_texture(
                self.white_texture.as_image_copy(),
                bytemuck::cast_slice(&[one; 4]),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(8),
                    rows_per_image: Some(1),
                },
                wgpu::Extent3d {
                    width: 1,
                    height: 1,
                    depth_or_array_layers: 1,
                },
            );
            self.white_ready = true;
        }
        if self
            .draw_uniforms
            .ensure(device, (draws.len().max(1) as u64) * STRIDE)
        {
            self.draw_groups.clear();
        }
        for (k, u) in draws.iter().enumerate() {
            queue.write_buffer(
                &self.draw_uniforms.buffer,
                k as u64 * STRIDE,
                bytemuck::bytes_of(u),
            );
        }
        queue.write_buffer(&self.frame_uniform, 0, bytemuck::bytes_of(frame));
        let replaced = self.receivers.ensure(
            device,
            (receivers.len().max(1) * std::mem::size_of::<ReceiverUniform>()) as u64,
        );
        if !receivers.is_empty() {
            queue.write_buffer(&self.receivers.buffer, 0, bytemuck::cast_slice(receivers));
        }
        for pair in materials {
            if self.draw_groups.contains_key(pair) {
                continue;
            }
            let view = |t: Option<EnvTextureId>| t.map_or(&self.white, |t| &textures[t.0 as usize]);
            let group = bind_group(
                device,
                "env draw",
                &self.draw_layout,
                &[
                    dynamic_binding::<DrawUniform>(&self.draw_uniforms.buffer),
                    wgpu::BindingResource::TextureView(view(pair.0)),
                    wgpu::BindingResource::TextureView(view(pair.1)),
                    wgpu::BindingResource::Sampler(&self.material_sampler),
                ],
            );
            self.draw_groups.insert(*pair, group);
        }
        replaced
    }

    /// Rebuilds the material and models bind groups.
    pub fn bind(&mut self, device: &wgpu::Device, b: &FrameBindings<'_>) {
        self.material_group = Some(bind_group(
            device,
            "env material",
            &self.material_layout,
            &[
                self.frame_uniform.as_entire_binding(),
                self.receivers.buffer.as_entire_binding(),
                b.coefficients.as_entire_binding(),
                b.table.as_entire_binding(),
                wgpu::BindingResource::TextureView(b.environment),
                wgpu::BindingResource::Sampler(b.environment_sampler),
                b.directions.as_entire_binding(),
                wgpu::BindingResource::TextureView(b.shadow_maps),
                wgpu::BindingResource::Sampler(b.shadow_sampler),
                b.irradiance.as_entire_binding(),
            ],
        ));
        self.models_group = Some(bind_group(
            device,
            "env models",
            &self.models_layout,
            &[b.models.as_entire_binding()],
        ));
    }

    /// Builds the pipeline of `key` unless it is built.
    pub fn ensure_pipeline(&mut self, device: &wgpu::Device, key: ShadeKey) -> Result<(), Error> {
        let layouts = [
            Some(&self.material_layout),
            Some(&self.draw_layout),
            Some(&self.models_layout),
        ];
        self.pipelines
            .ensure(key, |key| build(device, &layouts, key))
    }

    /// The names of the pipelines built.
    pub fn pipeline_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.pipelines.keys().map(|k| k.name())
    }

    /// Records the one render pass into the caller's targets (timer scope "shade").
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timer: &mut Option<&mut GpuTimer>,
        targets: &EnvTargets<'_>,
        draws: &[ShadeDraw],
        meshes: &[GpuMesh],
        depth: DepthConvention,
    ) -> Result<(), Error> {
        let material_group = self
            .material_group
            .as_ref()
            .ok_or_else(|| missing("material group"))?;
        let models_group = self
            .models_group
            .as_ref()
            .ok_or_else(|| missing("models group"))?;
        let ts = timer.as_mut().and_then(|t| t.render_pass("shade"));
        let (color_load, depth_load) = match targets.clear {
            Some(c) => (
                wgpu::LoadOp::Clear(c),
                wgpu::LoadOp::Clear(depth.far_value()),
            ),
            None => (wgpu::LoadOp::Load, wgpu::LoadOp::Load),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("env shade"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: targets.color,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: color_load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: depth_load,
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: ts,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, material_group, &[]);
        pass.set_bind_group(2, models_group, &[]);
        for d in draws {
            let pipeline = self
                .pipelines
                .get(&d.key)
                .ok_or_else(|| missing("shading pipeline"))?;
            let group = self
                .draw_groups
                .get(&d.textures)
                .ok_or_else(|| missing("material group"))?;
            pass.set_pipeline(pipeline);
            pass.set_bind_group(1, group, &[d.offset]);
            meshes[d.mesh].draw(&mut pass, d.instance);
        }
        Ok(())
    }
}

/// The material module's bind group layout: bindings 0–9 of `shaders/env/material.wgsl`, each
/// visible to the vertex and the fragment stage.
pub(crate) fn material_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    use wgpu::ShaderStages as S;
    let vf = S::VERTEX | S::FRAGMENT;
    let float = wgpu::TextureSampleType::Float { filterable: true };
    layout(
        device,
        "crepuscular env material",
        &[
            entry(0, vf, uniform(false)),
            entry(1, vf, storage(true)),
            entry(2, vf, storage(true)),
            entry(3, vf, storage(true)),
            entry(4, vf, texture(float, wgpu::TextureViewDimension::D2)),
            entry(
                5,
                vf,
                wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
            ),
            entry(6, vf, uniform(false)),
            entry(
                7,
                vf,
                texture(
                    wgpu::TextureSampleType::Depth,
                    wgpu::TextureViewDimension::D2Array,
                ),
            ),
            entry(
                8,
                vf,
                wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
            ),
            entry(9, vf, storage(true)),
        ],
    )
}

fn build(
    device: &wgpu::Device,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    key: ShadeKey,
) -> Result<wgpu::RenderPipeline, Error> {
    let name = key.name();
    let module = create_shader_module(device, "env/shade.wgsl")?;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(name),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    // The largest value written: the colour target's finite range.
    let output_max = if key.color_format == wgpu::TextureFormat::Rgba16Float {
        65504.0
    } else {
        f64::from(f32::MAX)
    };
    let vs_constants = [("BANDS", f64::from(key.bands))];
    let fs_constants = [("BANDS", f64::from(key.bands)), ("OUTPUT_MAX", output_max)];
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(name),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_shade"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &vs_constants,
                    ..Default::default()
                },
                buffers: &[Some(vertex_layout(&VERTEX_ATTRIBUTES))],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: key.depth_format,
                depth_write_enabled: Some(true),
                depth_compare: Some(depth_compare(key.depth)),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: wgpu::MultisampleState {
                count: key.samples,
                ..Default::default()
            },
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(name),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &fs_constants,
                    ..Default::default()
                },
                targets: &[Some(wgpu::ColorTargetState {
                    format: key.color_format,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            multiview_mask: None,
            cache: None,
        }),
    )
}
