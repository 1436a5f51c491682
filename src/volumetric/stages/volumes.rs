//! Stage 3 of the hybrid: the shadow-volume polygons (built on the CPU by
//! [`crate::volumetric::volumes`], extruded to infinity) rasterised at the scattering
//! resolution (`shaders/volumetric/shadow_volume.wgsl`) into the nearest and the farthest
//! crossing of each eye ray in front of the caller's surface: on a device that blends R32Float
//! (`FLOAT32_BLENDABLE`) in one pass, depth-tested against each texel's limit (written first
//! by a full-screen pass), into two R32Float targets blended with Max and Min; otherwise in two
//! depth-only passes whose fragments discard behind the limit. Owns the polygon vertex buffer
//! (uploaded only when the polygons change), the projection uniform, the targets, the
//! pipelines, and the bind group through which the march reads the crossings.

use super::{
    D2, SharedPipelines, UNFILTERED, depth_state, layout, missing, pipeline_layout, tex_entry,
    texture_2d, uniform_entry,
};
use crate::Error;
use crate::gpu::{GpuTimer, bind_group, create_shader_module};
use crate::scene::FrameCamera;
use crate::volumetric::geometry::volume_view_proj;
use crate::volumetric::uniforms::VolumeUniform;
use crate::volumetric::volumes::VolumeGeometry;

/// Which crossing a depth pass keeps: the key of its pipeline.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum Crossing {
    /// The nearest (depth compare Greater, cleared to 0: reverse-Z).
    Nearest,
    /// The farthest (depth compare Less, cleared to 1).
    Farthest,
    /// The limit pass of the blended path (`fs_limit`).
    Limit,
    /// Both crossings in one blended pass (`fs_volume_both`).
    Both,
}

impl Crossing {
    const DEPTH_ONLY: [Crossing; 2] = [Crossing::Nearest, Crossing::Farthest];

    /// The pipeline's and the timer scope's name.
    fn name(self) -> &'static str {
        match self {
            Crossing::Nearest => "volume_near",
            Crossing::Farthest => "volume_far",
            Crossing::Limit => "volume_limit",
            Crossing::Both => "volume_both",
        }
    }

    fn compare(self) -> wgpu::CompareFunction {
        match self {
            Crossing::Nearest | Crossing::Both => wgpu::CompareFunction::Greater,
            Crossing::Farthest => wgpu::CompareFunction::Less,
            Crossing::Limit => wgpu::CompareFunction::Always,
        }
    }

    /// The value its target is cleared to: the nearest crossing (and the blended path's
    /// limit) to 0, the farthest to 1. The blended pass (`Both`) loads the limit and clears
    /// its two colour targets as `Nearest` and `Farthest`.
    fn clear(self) -> f32 {
        match self {
            Crossing::Nearest | Crossing::Limit | Crossing::Both => 0.0,
            Crossing::Farthest => 1.0,
        }
    }
}

/// The passes of each path, in order.
const BLENDED: [Crossing; 2] = [Crossing::Limit, Crossing::Both];

/// The crossing targets at one scattering resolution.
struct Targets {
    full: (u32, u32),
    scale: u32,
    /// Nearest and farthest: R32Float (blended path) or Depth32Float.
    textures: (wgpu::Texture, wgpu::Texture),
    views: (wgpu::TextureView, wgpu::TextureView),
    /// The blended path's limit depth (Depth32Float).
    limit: Option<wgpu::TextureView>,
    /// Group 2 of `march.wgsl`.
    read_group: wgpu::BindGroup,
}

/// The shadow-volume stage (see the module docs).
pub(crate) struct VolumesStage {
    layout: wgpu::BindGroupLayout,
    /// How the march reads the crossing depths (group 2 of `march.wgsl`).
    pub read_layout: wgpu::BindGroupLayout,
    uniform: wgpu::Buffer,
    /// The polygon vertices and their capacity.
    vertices: Option<(wgpu::Buffer, usize)>,
    /// How many vertices the buffer holds (those of the last uploaded polygons).
    vertex_count: u32,
    targets: Option<Targets>,
    /// Shared by every light slot's stage ([`VolumesStage::sibling`]).
    pipelines: SharedPipelines<Crossing, wgpu::RenderPipeline>,
    /// Whether the device blends R32Float: one depth-tested pass instead of two.
    blended: bool,
}

impl VolumesStage {
    /// Layouts and the projection uniform; no target or pipeline yet.
    pub fn new(device: &wgpu::Device) -> VolumesStage {
        let layout_ = layout(
            device,
            "volumetric volume",
            &[
                uniform_entry(0, wgpu::ShaderStages::VERTEX, false),
                uniform_entry(1, wgpu::ShaderStages::FRAGMENT, false),
                tex_entry(2, wgpu::TextureSampleType::Depth, D2),
            ],
        );
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric volume uniform"),
            size: size_of::<VolumeUniform>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        VolumesStage {
            read_layout: layout(
                device,
                "volumetric march 2 (volume depths)",
                &[tex_entry(0, UNFILTERED, D2), tex_entry(1, UNFILTERED, D2)],
            ),
            layout: layout_,
            uniform,
            vertices: None,
            vertex_count: 0,
            targets: None,
            pipelines: SharedPipelines::new(),
            blended: device
                .features()
                .contains(wgpu::Features::FLOAT32_BLENDABLE),
        }
    }

    /// A stage for another light: the same layouts and pipelines, its own uniform, polygons
    /// and targets.
    pub fn sibling(&self, device: &wgpu::Device) -> VolumesStage {
        VolumesStage {
            layout: self.layout.clone(),
            read_layout: self.read_layout.clone(),
            uniform: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric volume uniform"),
                size: size_of::<VolumeUniform>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            vertices: None,
            vertex_count: 0,
            targets: None,
            pipelines: self.pipelines.clone(),
            blended: self.blended,
        }
    }

    /// Makes the targets (at the scattering resolution `coarse` of `full` / `scale`) and the
    /// pipelines, and uploads `camera`'s projection and, when the plan built new ones, the
    /// polygons of `geometry` (`None`: those already uploaded still hold). Returns the vertex
    /// count `encode` draws.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        camera: &FrameCamera,
        (full, scale, coarse): ((u32, u32), u32, (u32, u32)),
        geometry: Option<&VolumeGeometry>,
    ) -> Result<u32, Error> {
        for crossing in self.passes() {
            self.pipelines
                .ensure(crossing, |c| build_pipeline(device, &self.layout, c))?;
        }
        self.ensure_targets(device, full, scale, coarse);
        let vp = volume_view_proj(camera, full, coarse, scale);
        let uniform = VolumeUniform {
            view_proj: vp.to_cols_array(),
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&uniform));
        if let Some(geometry) = geometry {
            let verts: Vec<[f32; 4]> = geometry.vertices.iter().map(|v| v.to_array()).collect();
            self.ensure_vertices(device, verts.len().max(3));
            if let Some((buf, _)) = &self.vertices {
                queue.write_buffer(buf, 0, bytemuck::cast_slice(&verts));
            }
            self.vertex_count = verts.len() as u32;
        }
        Ok(self.vertex_count)
    }

    fn ensure_targets(
        &mut self,
        device: &wgpu::Device,
        full: (u32, u32),
        scale: u32,
        coarse: (u32, u32),
    ) {
        if self
            .targets
            .as_ref()
            .is_some_and(|t| t.full == full && t.scale == scale)
        {
            return;
        }
        let target = |label: &str, format| {
            texture_2d(
                device,
                label,
                coarse,
                1,
                format,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            )
        };
        let format = if self.blended {
            wgpu::TextureFormat::R32Float
        } else {
            wgpu::TextureFormat::Depth32Float
        };
        let near = target("volumetric volume nearest", format);
        let far = target("volumetric volume farthest", format);
        let limit = self.blended.then(|| {
            target("volumetric volume limit", wgpu::TextureFormat::Depth32Float)
                .create_view(&Default::default())
        });
        let views = (
            near.create_view(&Default::default()),
            far.create_view(&Default::default()),
        );
        let read_group = bind_group(
            device,
            "volumetric march 2",
            &self.read_layout,
            &[
                wgpu::BindingResource::TextureView(&views.0),
                wgpu::BindingResource::TextureView(&views.1),
            ],
        );
        self.targets = Some(Targets {
            full,
            scale,
            textures: (near, far),
            views,
            limit,
            read_group,
        });
    }

    fn ensure_vertices(&mut self, device: &wgpu::Device, count: usize) {
        if self.vertices.as_ref().is_some_and(|v| v.1 >= count) {
            return;
        }
        let capacity = count.next_power_of_two();
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric shadow-volume vertices"),
            size: (capacity * 16) as u64,
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.vertices = Some((buffer, capacity));
    }

    /// Rasterises the `vertex_count` prepared vertices into both targets, keeping only the
    /// fragments in front of the caller's surface in `depth` (timer scopes `volume_near` and
    /// `volume_far`). `uniforms` is the pass's [`VolumetricUniforms`] buffer.
    ///
    /// [`VolumetricUniforms`]: crate::volumetric::VolumetricUniforms
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        (uniforms, depth): (&wgpu::Buffer, &wgpu::TextureView),
        vertex_count: u32,
        mut timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let (buffer, _) = self.vertices.as_ref().ok_or_else(missing)?;
        let targets = self.targets.as_ref().ok_or_else(missing)?;
        let group = bind_group(
            device,
            "volumetric volume",
            &self.layout,
            &[
                self.uniform.as_entire_binding(),
                uniforms.as_entire_binding(),
                wgpu::BindingResource::TextureView(depth),
            ],
        );
        if self.blended {
            return self.encode_blended(encoder, (&group, buffer), vertex_count, timer);
        }
        for (crossing, view) in Crossing::DEPTH_ONLY
            .into_iter()
            .zip([&targets.views.0, &targets.views.1])
        {
            let name = crossing.name();
            let pipeline = self.pipelines.get(&crossing).ok_or_else(missing)?;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(name),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(crossing.clear()),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.as_deref_mut().and_then(|t| t.render_pass(name)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &group, &[]);
            pass.set_vertex_buffer(0, buffer.slice(..));
            pass.draw(0..vertex_count, 0..1);
        }
        Ok(())
    }

    /// The passes this device draws, in order.
    fn passes(&self) -> [Crossing; 2] {
        if self.blended {
            BLENDED
        } else {
            Crossing::DEPTH_ONLY
        }
    }

    /// The blended path: the limit pass, then both crossings in one depth-tested pass (timer
    /// scopes `volume_limit` and `volume_both`).
    fn encode_blended(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        (group, buffer): (&wgpu::BindGroup, &wgpu::Buffer),
        vertex_count: u32,
        mut timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let targets = self.targets.as_ref().ok_or_else(missing)?;
        let limit = targets.limit.as_ref().ok_or_else(missing)?;
        let depth = |load| {
            Some(wgpu::RenderPassDepthStencilAttachment {
                view: limit,
                depth_ops: Some(wgpu::Operations {
                    load,
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            })
        };
        {
            let name = Crossing::Limit.name();
            let pipeline = self.pipelines.get(&Crossing::Limit).ok_or_else(missing)?;
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(name),
                color_attachments: &[],
                depth_stencil_attachment: depth(wgpu::LoadOp::Clear(Crossing::Limit.clear())),
                timestamp_writes: timer.as_deref_mut().and_then(|t| t.render_pass(name)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.draw(0..3, 0..1);
        }
        let name = Crossing::Both.name();
        let pipeline = self.pipelines.get(&Crossing::Both).ok_or_else(missing)?;
        let color = |view, crossing: Crossing| {
            Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: f64::from(crossing.clear()),
                        g: 0.0,
                        b: 0.0,
                        a: 0.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some(name),
            color_attachments: &[
                color(&targets.views.0, Crossing::Nearest),
                color(&targets.views.1, Crossing::Farthest),
            ],
            depth_stencil_attachment: depth(wgpu::LoadOp::Load),
            timestamp_writes: timer.and_then(|t| t.render_pass(name)),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.set_vertex_buffer(0, buffer.slice(..));
        pass.draw(0..vertex_count, 0..1);
        Ok(())
    }

    /// Group 2 of the march, once the targets exist.
    pub fn read_group(&self) -> Option<&wgpu::BindGroup> {
        self.targets.as_ref().map(|t| &t.read_group)
    }

    /// The names of the pipelines built so far.
    pub fn pipeline_names(&self) -> impl Iterator<Item = String> {
        self.pipelines
            .keys()
            .into_iter()
            .map(|c| c.name().to_string())
    }

    /// The nearest and farthest crossing depths (reverse-Z; R32Float on the blended path,
    /// Depth32Float otherwise).
    pub fn textures(&self) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.targets
            .as_ref()
            .map(|t| (&t.textures.0, &t.textures.1))
    }
}

fn build_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    crossing: Crossing,
) -> Result<wgpu::RenderPipeline, Error> {
    let module = create_shader_module(device, "volumetric/shadow_volume.wgsl")?;
    let name = crossing.name();
    let layout = pipeline_layout(device, name, &[Some(layout)]);
    let blend = |operation| {
        Some(wgpu::ColorTargetState {
            format: wgpu::TextureFormat::R32Float,
            blend: Some(wgpu::BlendState {
                color: wgpu::BlendComponent {
                    src_factor: wgpu::BlendFactor::One,
                    dst_factor: wgpu::BlendFactor::One,
                    operation,
                },
                alpha: wgpu::BlendComponent::REPLACE,
            }),
            write_mask: wgpu::ColorWrites::RED,
        })
    };
    let (vs, fs, buffers, targets, depth): (_, _, &[_], &[_], _) = match crossing {
        Crossing::Nearest | Crossing::Farthest => (
            "vs_volume",
            "fs_volume",
            &[Some(super::VEC4_LAYOUT)],
            &[],
            depth_state(crossing.compare()),
        ),
        Crossing::Limit => (
            "vs_limit",
            "fs_limit",
            &[],
            &[],
            depth_state(crossing.compare()),
        ),
        Crossing::Both => (
            "vs_volume",
            "fs_volume_both",
            &[Some(super::VEC4_LAYOUT)],
            &[
                blend(wgpu::BlendOperation::Max),
                blend(wgpu::BlendOperation::Min),
            ],
            wgpu::DepthStencilState {
                depth_write_enabled: Some(false),
                ..depth_state(crossing.compare())
            },
        ),
    };
    Ok(
        device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some(name),
            layout: Some(&layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some(vs),
                compilation_options: Default::default(),
                buffers,
            },
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: Some(depth),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some(fs),
                compilation_options: Default::default(),
                targets,
            }),
            multiview_mask: None,
            cache: None,
        }),
    )
}
