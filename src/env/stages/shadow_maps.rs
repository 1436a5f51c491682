//! Stage 2, the shadow maps (`shaders/env/shadow.wgsl`): one orthographic depth map per
//! direction, fitted to the casters' bounding box ([`crate::env::cpu::fit_shadow_map`]), each a
//! layer of one `Depth32Float` array that visibility and brute force sample. The casters that
//! did not move are kept in a second, static array; a frame with moving casters copies it into
//! the maps and draws only the moving ones over it (the plan's `ShadowWork`). Owns both arrays,
//! the per-layer uniforms, the bind group and the pipeline.

use super::{
    FrameBuffers, GpuMesh, Grow, PipelineCache, PipelineKey, VERTEX_ATTRIBUTES, dynamic_binding,
    entry, layout, missing, storage, uniform, vertex_layout,
};
use crate::Error;
use crate::env::cpu::ShadowFit;
use crate::env::uniforms::{LayerUniform, STRIDE};
use crate::gpu::{GpuTimer, bind_group, create_shader_module};

/// The depth-only pipeline of the maps (`vs_shadow`; listed as "shadow").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct ShadowMapKey {
    /// SH bands (the `BANDS` override every env shader declares).
    pub bands: u32,
}

impl PipelineKey for ShadowMapKey {
    fn name(&self) -> &'static str {
        "shadow"
    }
}

/// The map array.
struct Maps {
    layers: u32,
    size: u32,
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    array_view: wgpu::TextureView,
}

/// What one frame's shadow maps draw: (mesh, instance) per caster.
#[derive(Clone, Debug, Default)]
pub(crate) struct ShadowDraws {
    /// The maps to render (0: the stage does not run).
    pub layers: u32,
    /// Drawn into the static array first (cleared; scopes "shadow static k").
    pub bake: Vec<(usize, u32)>,
    /// Whether the static array is then copied into the maps.
    pub copy_static: bool,
    /// Drawn into the maps (over the copy, else into cleared maps; scopes "shadow k").
    pub casters: Vec<(usize, u32)>,
}

pub(crate) struct ShadowMapsStage {
    layout: wgpu::BindGroupLayout,
    layers: Grow,
    maps: Option<Maps>,
    /// The static casters' maps (made when a frame first needs them).
    static_maps: Option<Maps>,
    group: Option<wgpu::BindGroup>,
    pipelines: PipelineCache<ShadowMapKey, wgpu::RenderPipeline>,
}

impl ShadowMapsStage {
    pub fn new(device: &wgpu::Device) -> ShadowMapsStage {
        use wgpu::ShaderStages as S;
        ShadowMapsStage {
            layout: layout(
                device,
                "env shadow",
                &[
                    entry(0, S::VERTEX, uniform(true)),
                    entry(1, S::VERTEX, storage(true)),
                ],
            ),
            layers: Grow::new(
                device,
                "env layers",
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                STRIDE * 64,
            ),
            maps: None,
            static_maps: None,
            group: None,
            pipelines: PipelineCache::new(),
        }
    }

    /// Makes an array of `layers` maps of `size`² (and the static array of the same shape when
    /// `with_static`) and uploads one [`LayerUniform`] per fit; true if the array or the
    /// uniform buffer was replaced (bind groups must be rebuilt).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        layers: u32,
        size: u32,
        fits: &[ShadowFit],
        with_static: bool,
    ) -> bool {
        let mut replaced = false;
        let fits_shape = |m: &Option<Maps>| {
            m.as_ref()
                .is_some_and(|m| m.layers == layers && m.size == size)
        };
        if !fits_shape(&self.maps) {
            self.maps = Some(Maps::new(device, "env shadow maps", layers, size));
            replaced = true;
        }
        if with_static && !fits_shape(&self.static_maps) {
            self.static_maps = Some(Maps::new(device, "env static shadow maps", layers, size));
        }
        replaced |= self.layers.ensure(device, u64::from(layers) * STRIDE);
        for (k, f) in fits.iter().enumerate() {
            queue.write_buffer(
                &self.layers.buffer,
                k as u64 * STRIDE,
                bytemuck::bytes_of(&LayerUniform::new(f)),
            );
        }
        replaced
    }

    /// Rebuilds the bind group (after [`prepare`](Self::prepare) or the frame buffers replaced
    /// a buffer).
    pub fn bind(&mut self, device: &wgpu::Device, frame: &FrameBuffers) {
        self.group = Some(bind_group(
            device,
            "env shadow",
            &self.layout,
            &[
                dynamic_binding::<LayerUniform>(&self.layers.buffer),
                frame.models.buffer.as_entire_binding(),
            ],
        ));
    }

    /// Builds the pipeline unless it is built.
    pub fn ensure_pipeline(
        &mut self,
        device: &wgpu::Device,
        key: ShadowMapKey,
    ) -> Result<(), Error> {
        let layout = &self.layout;
        self.pipelines.ensure(key, |key| build(device, layout, key))
    }

    /// The map array, once made.
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.maps.as_ref().map(|m| &m.texture)
    }

    /// The array as visibility and shading bind it, once made.
    pub fn array_view(&self) -> Option<&wgpu::TextureView> {
        self.maps.as_ref().map(|m| &m.array_view)
    }

    /// The names of the pipelines built.
    pub fn pipeline_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.pipelines.keys().map(|k| k.name())
    }

    /// Records the static maps' passes (timer scopes "shadow static k"), the copy, then one
    /// depth pass per map (timer scopes "shadow k").
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timer: &mut Option<&mut GpuTimer>,
        key: ShadowMapKey,
        draws: &ShadowDraws,
        meshes: &[GpuMesh],
    ) -> Result<(), Error> {
        if draws.layers == 0 {
            return Ok(());
        }
        let (Some(maps), Some(group)) = (self.maps.as_ref(), self.group.as_ref()) else {
            return Err(missing("shadow maps"));
        };
        let pipeline = self
            .pipelines
            .get(&key)
            .ok_or_else(|| missing("shadow pipeline"))?;
        let layer_passes = |encoder: &mut wgpu::CommandEncoder,
                            timer: &mut Option<&mut GpuTimer>,
                            target: &Maps,
                            scope: &str,
                            load: wgpu::LoadOp<f32>,
                            casters: &[(usize, u32)]| {
            for k in 0..draws.layers {
                let name = format!("{scope} {k}");
                let ts = timer.as_mut().and_then(|t| t.render_pass(&name));
                let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                    label: Some("env shadow map"),
                    color_attachments: &[],
                    depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                        view: &target.layer_views[k as usize],
                        depth_ops: Some(wgpu::Operations {
                            load,
                            store: wgpu::StoreOp::Store,
                        }),
                        stencil_ops: None,
                    }),
                    timestamp_writes: ts,
                    occlusion_query_set: None,
                    multiview_mask: None,
                });
                pass.set_pipeline(pipeline);
                pass.set_bind_group(0, group, &[(u64::from(k) * STRIDE) as u32]);
                for &(mesh, instance) in casters {
                    meshes[mesh].draw(&mut pass, instance);
                }
            }
        };
        if draws.copy_static {
            let static_maps = self
                .static_maps
                .as_ref()
                .ok_or_else(|| missing("static shadow maps"))?;
            if !draws.bake.is_empty() {
                let clear = wgpu::LoadOp::Clear(1.0);
                layer_passes(
                    encoder,
                    timer,
                    static_maps,
                    "shadow static",
                    clear,
                    &draws.bake,
                );
            }
            encoder.copy_texture_to_texture(
                static_maps.texture.as_image_copy(),
                maps.texture.as_image_copy(),
                maps.texture.size(),
            );
        }
        if !draws.casters.is_empty() {
            let load = if draws.copy_static {
                wgpu::LoadOp::Load
            } else {
                wgpu::LoadOp::Clear(1.0)
            };
            layer_passes(encoder, timer, maps, "shadow", load, &draws.casters);
        }
        Ok(())
    }
}

impl Maps {
    fn new(device: &wgpu::Device, label: &str, layers: u32, size: u32) -> Maps {
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some(label),
            size: wgpu::Extent3d {
                width: size,
                height: size,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        let layer_views = (0..layers)
            .map(|k| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("env shadow layer"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: k,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("env shadow array"),
            dimension: Some(wgpu::TextureViewDimension::D2Array),
            ..Default::default()
        });
        Maps {
            layers,
            size,
            texture,
            layer_views,
            array_view,
        }
    }
}

fn build(
    device: &wgpu::Device,
    bind_layout: &wgpu::BindGroupLayout,
    key: ShadowMapKey,
) -> Result<wgpu::RenderPipeline, Error> {
    let module = create_shader_module(device, "env/shadow.wgsl")?;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some("shadow"),
        bind_group_layouts: &[Some(bind_layout)],
        immediate_size: 0,
    });
    let constants = [("BANDS", f64::from(key.bands))];
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("env shadow"),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs_shadow"),
                compilation_options: wgpu::PipelineCompilationOptions {
                    constants: &constants,
                    ..Default::default()
                },
                buffers: &[Some(vertex_layout(&VERTEX_ATTRIBUTES[..1]))],
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: None,
            multiview_mask: None,
            cache: None,
        }),
    )
}
