//! Stage 1: the light's shadow map (`shaders/volumetric/shadow_cube.wgsl`), six cube faces for a
//! point light or the one face of a spotlight's frustum, each texel the distance from the light
//! to the nearest occluder; and, with `ShadowFilter::Vsm`, the variance-shadow-map moments after
//! it (`shaders/volumetric/vsm.wgsl`). Holds the occluder meshes' vertex and index buffers
//! ([`MeshStore`], shared by every light); each light's stage owns the face and model-matrix
//! uniforms, the shadow-map and moments textures and their pipelines, and the bind group
//! through which the march reads them.

use super::{
    D2_ARRAY, POSITION_LAYOUT, SharedPipeline, SharedPipelines, UNFILTERED, depth_state, layout,
    missing, pipeline_layout, storage_tex_entry, tex_entry, texture_2d, uniform_entry,
};
use crate::Error;
use crate::gpu::{GpuTimer, bind_group, create_shader_module};
use crate::scene::Mesh;
use crate::volumetric::geometry::{SHADOW_CLEAR, SunMap};
use crate::volumetric::uniforms::{FACE_STRIDE, FaceUniform, LightKind, ShadowFaces};
use crate::volumetric::{LightFrame, MeshId, VolumetricBufferMesh};
use wgpu::util::DeviceExt;

/// An occluder mesh on the GPU.
struct MeshBuffers {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    index_count: u32,
    /// Bytes from one vertex to the next (12: the pass's packed positions).
    stride: u32,
    /// Where the first position starts in `vertices`.
    offset: u64,
}

/// The stride of the pass's own vertex buffers: packed `[f32; 3]` positions.
const PACKED_STRIDE: u32 = 12;

/// The occluder meshes' vertex and index buffers, indexed by the [`MeshId`]'s slot (`None` once
/// removed): uploaded once, and drawn into the shadow map of every light.
#[derive(Default)]
pub(crate) struct MeshStore {
    meshes: Vec<Option<MeshBuffers>>,
}

impl MeshStore {
    /// Rewrites slot `slot`'s buffers with `mesh` in place when their sizes match (a deformed
    /// mesh of fixed topology allocates nothing). Returns whether it did. The slot holds a mesh
    /// the pass owns: `update_mesh` refuses one in the engine's buffer before it gets here.
    pub fn rewrite_mesh(&mut self, queue: &wgpu::Queue, slot: usize, mesh: &Mesh) -> bool {
        let positions: Vec<[f32; 3]> = mesh.positions().iter().map(|p| p.to_array()).collect();
        let (vertex_bytes, index_bytes): (&[u8], &[u8]) = (
            bytemuck::cast_slice(&positions),
            bytemuck::cast_slice(mesh.indices()),
        );
        let Some(Some(m)) = self.meshes.get(slot) else {
            return false;
        };
        if m.vertices.size() != vertex_bytes.len() as u64
            || m.indices.size() != index_bytes.len() as u64
        {
            return false;
        }
        queue.write_buffer(&m.vertices, 0, vertex_bytes);
        queue.write_buffer(&m.indices, 0, index_bytes);
        true
    }

    /// Uploads `mesh` into new buffers at slot `slot` (the slot of its [`MeshId`]; one past
    /// the last slot appends), dropping the slot's old ones.
    pub fn put_mesh(&mut self, device: &wgpu::Device, slot: usize, mesh: &Mesh) {
        let positions: Vec<[f32; 3]> = mesh.positions().iter().map(|p| p.to_array()).collect();
        let (vertex_bytes, index_bytes): (&[u8], &[u8]) = (
            bytemuck::cast_slice(&positions),
            bytemuck::cast_slice(mesh.indices()),
        );
        let usage = wgpu::BufferUsages::COPY_DST;
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("volumetric mesh vertices"),
            contents: vertex_bytes,
            usage: wgpu::BufferUsages::VERTEX | usage,
        });
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("volumetric mesh indices"),
            contents: index_bytes,
            usage: wgpu::BufferUsages::INDEX | usage,
        });
        self.put(
            slot,
            MeshBuffers {
                vertices,
                indices,
                index_count: mesh.indices().len() as u32,
                stride: PACKED_STRIDE,
                offset: 0,
            },
        );
    }

    /// Puts the engine's vertex buffer of `mesh` (checked by the caller) and a copy of its
    /// indices at slot `slot`, as [`put_mesh`](Self::put_mesh) does.
    pub fn put_buffer_mesh(
        &mut self,
        device: &wgpu::Device,
        slot: usize,
        mesh: &VolumetricBufferMesh<'_>,
    ) {
        let indices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("volumetric buffer-mesh indices"),
            contents: bytemuck::cast_slice(mesh.indices),
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::COPY_DST,
        });
        self.put(
            slot,
            MeshBuffers {
                vertices: mesh.vertices.clone(),
                indices,
                index_count: mesh.indices.len() as u32,
                stride: mesh.stride,
                offset: u64::from(mesh.position_offset),
            },
        );
    }

    /// The vertex stride of mesh `id` (one shadow-map pipeline per stride), if it is alive.
    fn stride(&self, id: MeshId) -> Option<u32> {
        self.meshes
            .get(id.0 as usize)
            .and_then(Option::as_ref)
            .map(|m| m.stride)
    }

    fn put(&mut self, slot: usize, buffers: MeshBuffers) {
        let buffers = Some(buffers);
        if slot == self.meshes.len() {
            self.meshes.push(buffers);
        } else {
            self.meshes[slot] = buffers;
        }
    }

    /// Drops the buffers of slot `slot` (its mesh was removed).
    pub fn free_mesh(&mut self, slot: usize) {
        if let Some(m) = self.meshes.get_mut(slot) {
            *m = None;
        }
    }

    /// The number of meshes whose buffers are alive (two buffers each).
    pub fn mesh_buffer_count(&self) -> usize {
        self.meshes.iter().flatten().count()
    }
}

/// The shadow map, its depth buffer and the VSM moments, at one face size.
struct Targets {
    size: u32,
    texture: wgpu::Texture,
    layer_views: Vec<wgpu::TextureView>,
    depth_view: wgpu::TextureView,
    /// Rg32Float, six layers; filled only with `ShadowFilter::Vsm`.
    moments: wgpu::Texture,
    moments_group: wgpu::BindGroup,
    /// Group 1 of `march.wgsl`: the faces, the distances, the moments.
    read_group: wgpu::BindGroup,
}

/// What `encode` draws for a prepared frame.
#[derive(Clone, Debug, Default)]
pub(crate) struct ShadowDraws {
    /// Faces to render: 6 for a point light, 1 for a spotlight.
    pub faces: u32,
    /// One draw per occluder: its mesh and its instance (model matrix) index.
    pub draws: Vec<(MeshId, u32)>,
}

/// The shadow-map stage (see the module docs).
pub(crate) struct ShadowMapStage {
    /// The face size (`config.shadow_map_size`).
    size: u32,
    /// The pass's uniforms (the moments pass reads them).
    uniforms: wgpu::Buffer,
    draw_layout: wgpu::BindGroupLayout,
    moments_layout: wgpu::BindGroupLayout,
    /// How the march reads the shadow map (group 1 of `march.wgsl`).
    pub read_layout: wgpu::BindGroupLayout,
    faces: wgpu::Buffer,
    face_uniforms: wgpu::Buffer,
    /// The model matrices, their capacity, and the draw group that binds them.
    models: Option<(wgpu::Buffer, usize, wgpu::BindGroup)>,
    targets: Option<Targets>,
    /// Shared by every light slot's stage ([`ShadowMapStage::sibling`]), as is the next.
    /// One per vertex stride among the meshes drawn.
    draw_pipelines: SharedPipelines<u32, wgpu::RenderPipeline>,
    moments_pipeline: SharedPipeline<wgpu::ComputePipeline>,
    /// The faces and near plane of the last prepared shadow map (for the CPU twins).
    last_faces: Option<ShadowFaces>,
    last_near: f32,
}

impl ShadowMapStage {
    /// Layouts and uniform buffers for faces of `size`² texels; no texture or pipeline yet.
    /// `uniforms` is the pass's uniform buffer.
    pub fn new(device: &wgpu::Device, size: u32, uniforms: &wgpu::Buffer) -> ShadowMapStage {
        let cs = wgpu::ShaderStages::COMPUTE;
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let buffer = |label: &str, size: u64| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        ShadowMapStage {
            size,
            uniforms: uniforms.clone(),
            draw_layout: layout(
                device,
                "volumetric shadow cube",
                &[
                    uniform_entry(0, vf, true),
                    wgpu::BindGroupLayoutEntry {
                        binding: 1,
                        visibility: wgpu::ShaderStages::VERTEX,
                        ty: wgpu::BindingType::Buffer {
                            ty: wgpu::BufferBindingType::Storage { read_only: true },
                            has_dynamic_offset: false,
                            min_binding_size: None,
                        },
                        count: None,
                    },
                ],
            ),
            moments_layout: layout(
                device,
                "volumetric moments",
                &[
                    uniform_entry(0, cs, false),
                    tex_entry(1, UNFILTERED, D2_ARRAY),
                    storage_tex_entry(2, wgpu::TextureFormat::Rg32Float, D2_ARRAY),
                ],
            ),
            read_layout: layout(
                device,
                "volumetric march 1 (shadow map)",
                &[
                    uniform_entry(0, cs, false),
                    tex_entry(1, UNFILTERED, D2_ARRAY),
                    tex_entry(2, UNFILTERED, D2_ARRAY),
                ],
            ),
            faces: buffer("volumetric shadow faces", size_of::<ShadowFaces>() as u64),
            face_uniforms: buffer("volumetric face uniforms", 6 * FACE_STRIDE),
            models: None,
            targets: None,
            draw_pipelines: SharedPipelines::new(),
            moments_pipeline: SharedPipeline::new(),
            last_faces: None,
            last_near: 0.0,
        }
    }

    /// A stage for another light, whose uniforms are `uniforms`: the same layouts and
    /// pipelines, its own faces, model matrices and shadow map.
    pub fn sibling(&self, device: &wgpu::Device, uniforms: &wgpu::Buffer) -> ShadowMapStage {
        let fresh = ShadowMapStage::new(device, self.size, uniforms);
        ShadowMapStage {
            draw_layout: self.draw_layout.clone(),
            moments_layout: self.moments_layout.clone(),
            read_layout: self.read_layout.clone(),
            draw_pipelines: self.draw_pipelines.clone(),
            moments_pipeline: self.moments_pipeline.clone(),
            ..fresh
        }
    }

    /// Sets the face size to `size`: the next `prepare` makes the shadow map, its depth buffer
    /// and moments again if theirs differs.
    pub fn resize(&mut self, size: u32) {
        self.size = size;
    }

    /// Makes the targets and pipelines a frame with a shadow map needs (`moments`: the VSM
    /// pass too), and uploads the faces of `frame`'s light with near plane `near` and the
    /// occluders' model matrices (`sun`: a directional light's orthographic map). Returns what
    /// `encode` draws.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        (frame, meshes): (&LightFrame<'_>, &MeshStore),
        moments: bool,
        near: f32,
        sun: Option<&SunMap>,
    ) -> Result<ShadowDraws, Error> {
        let (light, occluders) = (&frame.light, frame.occluders);
        self.ensure_targets(device);
        for o in occluders {
            let stride = meshes.stride(o.mesh).ok_or_else(missing)?;
            self.draw_pipelines
                .ensure(stride, |stride| self.build_draw_pipeline(device, stride))?;
        }
        if moments {
            self.moments_pipeline.ensure(|| {
                let module = create_shader_module(device, "volumetric/vsm.wgsl")?;
                Ok(super::compute_pipeline(
                    device,
                    &module,
                    "build_moments",
                    &[Some(&self.moments_layout)],
                ))
            })?;
        }
        let sun = sun.filter(|_| matches!(light, crate::volumetric::Light::Directional(_)));
        let faces = ShadowFaces::of(light, near, sun);
        self.last_faces = Some(faces);
        self.last_near = near;
        queue.write_buffer(&self.faces, 0, bytemuck::bytes_of(&faces));
        queue.write_buffer(
            &self.face_uniforms,
            0,
            &match sun {
                Some(map) => FaceUniform::pack_all(&faces, map.origin, Some(map.direction)),
                None => FaceUniform::pack_all(&faces, light.position(), None),
            },
        );
        let models: Vec<[f32; 16]> = occluders
            .iter()
            .map(|o| o.transform.to_cols_array())
            .collect();
        self.ensure_models(device, models.len());
        if let Some((buf, _, _)) = &self.models {
            queue.write_buffer(buf, 0, bytemuck::cast_slice(&models));
        }
        Ok(ShadowDraws {
            faces: LightKind::of(light).shadow_faces(),
            draws: (0..).zip(occluders).map(|(k, o)| (o.mesh, k)).collect(),
        })
    }

    /// The shadow-map pipeline for vertices `stride` bytes apart.
    fn build_draw_pipeline(
        &self,
        device: &wgpu::Device,
        stride: u32,
    ) -> Result<wgpu::RenderPipeline, Error> {
        let vertices = wgpu::VertexBufferLayout {
            array_stride: u64::from(stride),
            ..POSITION_LAYOUT
        };
        let module = create_shader_module(device, "volumetric/shadow_cube.wgsl")?;
        let layout = pipeline_layout(device, "vs_shadow", &[Some(&self.draw_layout)]);
        Ok(
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("volumetric shadow cube"),
                layout: Some(&layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_shadow"),
                    compilation_options: Default::default(),
                    buffers: &[Some(vertices)],
                },
                primitive: wgpu::PrimitiveState::default(),
                depth_stencil: Some(depth_state(wgpu::CompareFunction::Greater)),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_shadow"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: wgpu::TextureFormat::R32Float,
                        blend: None,
                        write_mask: wgpu::ColorWrites::RED,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            }),
        )
    }

    fn ensure_targets(&mut self, device: &wgpu::Device) {
        if self.targets.as_ref().is_some_and(|t| t.size == self.size) {
            return;
        }
        let size = self.size;
        let texture = texture_2d(
            device,
            "volumetric cube shadow map",
            (size, size),
            6,
            wgpu::TextureFormat::R32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let layer_views = (0..6)
            .map(|k| {
                texture.create_view(&wgpu::TextureViewDescriptor {
                    label: Some("volumetric shadow face"),
                    dimension: Some(wgpu::TextureViewDimension::D2),
                    base_array_layer: k,
                    array_layer_count: Some(1),
                    ..Default::default()
                })
            })
            .collect();
        let array_view = texture.create_view(&wgpu::TextureViewDescriptor {
            label: Some("volumetric shadow array"),
            dimension: Some(D2_ARRAY),
            ..Default::default()
        });
        let depth = texture_2d(
            device,
            "volumetric shadow depth",
            (size, size),
            1,
            wgpu::TextureFormat::Depth32Float,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        );
        let moments = texture_2d(
            device,
            "volumetric VSM moments",
            (size, size),
            6,
            wgpu::TextureFormat::Rg32Float,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        let moments_view = moments.create_view(&wgpu::TextureViewDescriptor {
            dimension: Some(D2_ARRAY),
            ..Default::default()
        });
        let moments_group = bind_group(
            device,
            "volumetric moments",
            &self.moments_layout,
            &[
                self.uniforms.as_entire_binding(),
                wgpu::BindingResource::TextureView(&array_view),
                wgpu::BindingResource::TextureView(&moments_view),
            ],
        );
        let read_group = bind_group(
            device,
            "volumetric march 1",
            &self.read_layout,
            &[
                self.faces.as_entire_binding(),
                wgpu::BindingResource::TextureView(&array_view),
                wgpu::BindingResource::TextureView(&moments_view),
            ],
        );
        self.targets = Some(Targets {
            size,
            texture,
            layer_views,
            depth_view: depth.create_view(&Default::default()),
            moments,
            moments_group,
            read_group,
        });
    }

    fn ensure_models(&mut self, device: &wgpu::Device, count: usize) {
        if self.models.as_ref().is_some_and(|m| m.1 >= count) {
            return;
        }
        let capacity = count.next_power_of_two().max(4);
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric model matrices"),
            size: (capacity * 64) as u64,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = bind_group(
            device,
            "volumetric shadow cube",
            &self.draw_layout,
            &[
                wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &self.face_uniforms,
                    offset: 0,
                    size: wgpu::BufferSize::new(size_of::<FaceUniform>() as u64),
                }),
                buffer.as_entire_binding(),
            ],
        );
        self.models = Some((buffer, capacity, group));
    }

    /// Renders the faces of `draws` (timer scopes `shadow_map +x` … `shadow_map -z`).
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        draws: &ShadowDraws,
        meshes: &MeshStore,
        mut timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        const NAMES: [&str; 6] = [
            "shadow_map +x",
            "shadow_map -x",
            "shadow_map +y",
            "shadow_map -y",
            "shadow_map +z",
            "shadow_map -z",
        ];
        let targets = self.targets.as_ref().ok_or_else(missing)?;
        let (_, _, group) = self.models.as_ref().ok_or_else(missing)?;
        // Each draw's mesh and the pipeline of its stride, found before any pass begins.
        let mut bound = Vec::with_capacity(draws.draws.len());
        for &(mesh, instance) in &draws.draws {
            let m = meshes
                .meshes
                .get(mesh.0 as usize)
                .and_then(Option::as_ref)
                .ok_or_else(missing)?;
            let pipeline = self.draw_pipelines.get(&m.stride).ok_or_else(missing)?;
            bound.push((m, pipeline, instance));
        }
        for k in 0..draws.faces {
            let name = NAMES[k as usize];
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some(name),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &targets.layer_views[k as usize],
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: f64::from(SHADOW_CLEAR),
                            g: 0.0,
                            b: 0.0,
                            a: 0.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &targets.depth_view,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: timer.as_deref_mut().and_then(|t| t.render_pass(name)),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_bind_group(0, group, &[k * FACE_STRIDE as u32]);
            let mut stride = None;
            for (m, pipeline, instance) in &bound {
                let instance = *instance;
                if stride != Some(m.stride) {
                    pass.set_pipeline(pipeline);
                    stride = Some(m.stride);
                }
                pass.set_vertex_buffer(0, m.vertices.slice(m.offset..));
                pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
                pass.draw_indexed(0..m.index_count, 0, instance..instance + 1);
            }
        }
        Ok(())
    }

    /// Builds the VSM moments of the `faces` rendered faces (timer scope `moments`).
    pub fn encode_moments(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        faces: u32,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let targets = self.targets.as_ref().ok_or_else(missing)?;
        let pipeline = self.moments_pipeline.get().ok_or_else(missing)?;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("moments"),
            timestamp_writes: timer.and_then(|t| t.compute_pass("moments")),
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &targets.moments_group, &[]);
        let n = targets.size.div_ceil(8);
        pass.dispatch_workgroups(n, n, faces);
        Ok(())
    }

    /// Group 1 of the march, once a shadow map exists.
    pub fn read_group(&self) -> Option<&wgpu::BindGroup> {
        self.targets.as_ref().map(|t| &t.read_group)
    }

    /// The names of the pipelines built so far.
    pub fn pipeline_names(&self) -> impl Iterator<Item = String> {
        let mut strides = self.draw_pipelines.keys();
        strides.sort_unstable();
        let draw = strides.into_iter().map(|stride| {
            if stride == PACKED_STRIDE {
                "vs_shadow".to_string()
            } else {
                format!("vs_shadow (stride {stride})")
            }
        });
        let moments = self
            .moments_pipeline
            .is_built()
            .then(|| "build_moments".to_string());
        draw.chain(moments)
    }

    /// The shadow map (R32Float, six layers).
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.targets.as_ref().map(|t| &t.texture)
    }

    /// The VSM moments (Rg32Float, six layers).
    pub fn moments_texture(&self) -> Option<&wgpu::Texture> {
        self.targets.as_ref().map(|t| &t.moments)
    }

    /// The faces of the last prepared shadow map.
    pub fn last_faces(&self) -> Option<ShadowFaces> {
        self.last_faces
    }

    /// The near plane of the last prepared shadow map.
    pub fn last_near(&self) -> f32 {
        self.last_near
    }
}
