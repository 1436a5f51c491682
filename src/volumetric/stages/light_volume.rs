//! Stage 4′ of [`Method::LightVolume`](crate::volumetric::Method::LightVolume)
//! (`shaders/volumetric/light_volume.wgsl`, `light_volume_tiles.wgsl`): the light volume
//! displaced from the shadow map by a compute pass into a vertex buffer, its tiles classified
//! (coarse where far or planar, culled outside the view) into one indexed-indirect draw each,
//! rasterised with no culling into an additive R32Float target of signed F′ sums at the
//! scattering resolution, and resolved into the scattering texture the composite reads. A
//! spotlight whose intensity varies inside its frustum (a texture, a cone falloff) first
//! tabulates each ray's cumulative emission-weighted airlight (`cookie_prefix`, a 3D
//! Rgba32Float texture of [`LIGHT_VOLUME_COOKIE_NODES`] + 1 layers), and its fragments sum that
//! in rgb into an Rgba32Float target. Owns the mesh (vertex, index, tile-flag and draw buffers),
//! the sum target, the table, the pipelines and their layouts.

use super::{
    D2, D3, UNFILTERED, buffer_entry, compute_pipeline, entries, missing, pipeline_layout,
    tex_entry, texture_2d,
};
use crate::Error;
use crate::gpu::{GpuTimer, create_shader_module};
use crate::volumetric::LightFrame;
use crate::volumetric::geometry::{
    LIGHT_VOLUME_COOKIE_NODES, LightVolumeTiles, light_volume_indices, light_volume_near,
    light_volume_tile_indices, volume_view_proj_near,
};
use crate::volumetric::plan::FramePlan;
use crate::volumetric::uniforms::{LightKind, LightVolumeParams};

/// The mesh buffers for one grid size and face count.
struct MeshBuffers {
    grid: u32,
    faces: u32,
    vertices: wgpu::Buffer,
    /// Each tile's fine slot, the fan region the tile pass writes, a spotlight's sides.
    indices: wgpu::Buffer,
    /// One word per tile: coarse (bit 0), visible (bit 1).
    flags: wgpu::Buffer,
    /// One indexed-indirect draw per tile.
    draws: wgpu::Buffer,
    /// Each tile's bounding box (two vec4 each).
    bounds: wgpu::Buffer,
    tiles: LightVolumeTiles,
    /// The spotlight's frustum sides: first index and count.
    sides: (u32, u32),
}

/// The signed-sum target at one scattering resolution: R32Float, or Rgba32Float for a textured
/// spotlight.
struct Accum {
    full: (u32, u32),
    scale: u32,
    coarse: (u32, u32),
    format: wgpu::TextureFormat,
    view: wgpu::TextureView,
}

/// A textured spotlight's per-ray table (`cookie_prefix`) at one scattering resolution.
struct CookieTable {
    coarse: (u32, u32),
    view: wgpu::TextureView,
}

/// What the light-volume stage reads from the other stages and the caller.
pub(crate) struct LightVolumeBindings<'a> {
    /// The pass's uniforms.
    pub uniforms: &'a wgpu::Buffer,
    /// The caller's depth buffer.
    pub depth: &'a wgpu::TextureView,
    /// The F′ table.
    pub f_prime: &'a wgpu::TextureView,
    /// The shadow map's read group (group 1 of `march.wgsl`).
    pub shadow_map: &'a wgpu::BindGroup,
    /// The scattering texture the resolve writes.
    pub scattering: &'a wgpu::TextureView,
    /// The spotlight's texture (`None`: the white texel), read for a textured spotlight.
    pub light_texture: Option<&'a wgpu::TextureView>,
}

/// The light-volume stage (see the module docs).
pub(crate) struct LightVolumeStage {
    build_layout: wgpu::BindGroupLayout,
    tiles_layout: wgpu::BindGroupLayout,
    raster_layout: wgpu::BindGroupLayout,
    resolve_layout: wgpu::BindGroupLayout,
    cookie_layout: wgpu::BindGroupLayout,
    raster_cookie_layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    /// The view's world → clip of the last `prepare` (for the twin of the tile pass).
    last_view_proj: [f32; 16],
    /// The shadow-map generation, radius and far radius the mesh was last built for.
    built_for: Option<(u64, f32, f32)>,
    /// Whether the next `encode` rebuilds the mesh (decided by `prepare`).
    rebuild: bool,
    mesh: Option<MeshBuffers>,
    accum: Option<Accum>,
    /// Whether the last `prepare` was for a textured spotlight.
    textured: bool,
    cookie: Option<CookieTable>,
    white: Option<wgpu::TextureView>,
    /// Shared by every light slot's stage ([`LightVolumeStage::sibling`]).
    pipelines: super::SharedPipeline<Pipelines>,
    /// A textured spotlight's three, built only for one.
    cookie_pipelines: super::SharedPipeline<CookiePipelines>,
}

/// The table, the rgb raster and the rgb resolve of a textured spotlight.
#[derive(Clone)]
struct CookiePipelines {
    prefix: wgpu::ComputePipeline,
    raster: wgpu::RenderPipeline,
    resolve: wgpu::ComputePipeline,
}

/// The stage's five pipelines, built together.
#[derive(Clone)]
struct Pipelines {
    /// `light_volume.wgsl`, which the textured spotlight's pipelines are built from too.
    module: wgpu::ShaderModule,
    build: wgpu::ComputePipeline,
    classify: wgpu::ComputePipeline,
    emit: wgpu::ComputePipeline,
    raster: wgpu::RenderPipeline,
    resolve: wgpu::ComputePipeline,
}

impl LightVolumeStage {
    /// Layouts and the parameter buffer; no mesh, target or pipeline yet.
    pub fn new(device: &wgpu::Device) -> LightVolumeStage {
        use wgpu::BufferBindingType::{Storage, Uniform};
        let cs = wgpu::ShaderStages::COMPUTE;
        let vf = wgpu::ShaderStages::VERTEX | wgpu::ShaderStages::FRAGMENT;
        let layout =
            |label: &str, e: &[wgpu::BindGroupLayoutEntry]| super::layout(device, label, e);
        LightVolumeStage {
            build_layout: layout(
                "volumetric light volume build",
                &[
                    buffer_entry(0, cs, Uniform),
                    buffer_entry(3, cs, Uniform),
                    buffer_entry(6, cs, Storage { read_only: false }),
                ],
            ),
            tiles_layout: layout(
                "volumetric light volume tiles",
                &[
                    buffer_entry(0, cs, Uniform),
                    buffer_entry(1, cs, Storage { read_only: true }),
                    buffer_entry(2, cs, Storage { read_only: false }),
                    buffer_entry(3, cs, Storage { read_only: false }),
                    buffer_entry(4, cs, Storage { read_only: false }),
                    buffer_entry(5, cs, Storage { read_only: false }),
                ],
            ),
            raster_layout: layout(
                "volumetric light volume raster",
                &[
                    buffer_entry(0, vf, Uniform),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                    buffer_entry(3, vf, Uniform),
                ],
            ),
            resolve_layout: layout(
                "volumetric light volume resolve",
                &[
                    buffer_entry(0, cs, Uniform),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                    super::storage_tex_entry(4, wgpu::TextureFormat::Rgba32Float, D2),
                    tex_entry(5, UNFILTERED, D2),
                ],
            ),
            cookie_layout: layout(
                "volumetric light volume cookie prefix",
                &[
                    buffer_entry(0, cs, Uniform),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                    tex_entry(7, UNFILTERED, D2),
                    super::storage_tex_entry(8, wgpu::TextureFormat::Rgba32Float, D3),
                ],
            ),
            raster_cookie_layout: layout(
                "volumetric light volume cookie raster",
                &[
                    buffer_entry(0, vf, Uniform),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                    buffer_entry(3, vf, Uniform),
                    tex_entry(9, UNFILTERED, D3),
                ],
            ),
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric light volume params"),
                size: size_of::<LightVolumeParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            last_view_proj: [0.0; 16],
            built_for: None,
            rebuild: true,
            mesh: None,
            accum: None,
            textured: false,
            cookie: None,
            white: None,
            pipelines: super::SharedPipeline::new(),
            cookie_pipelines: super::SharedPipeline::new(),
        }
    }

    /// A stage for another light: the same layouts and pipelines, its own parameters, mesh
    /// and sums.
    pub fn sibling(&self, device: &wgpu::Device) -> LightVolumeStage {
        LightVolumeStage {
            build_layout: self.build_layout.clone(),
            tiles_layout: self.tiles_layout.clone(),
            raster_layout: self.raster_layout.clone(),
            resolve_layout: self.resolve_layout.clone(),
            cookie_layout: self.cookie_layout.clone(),
            raster_cookie_layout: self.raster_cookie_layout.clone(),
            pipelines: self.pipelines.clone(),
            cookie_pipelines: self.cookie_pipelines.clone(),
            ..LightVolumeStage::new(device)
        }
    }

    /// Builds the pipelines (the build's group 1 laid out as `shadow_map`), the mesh buffers
    /// for `grid`-sized faces and the sum target, and uploads the parameters of `frame` (as
    /// `decided`). The mesh is built again only where the shadow map was rendered again since
    /// (its `shadow_generation` moved), the buffers are new, or the radius moved (the camera or the light did); otherwise the last one is
    /// reused, and only its tiles are culled again. Like the shadow map's reuse, this assumes
    /// the frame prepared last was also recorded.
    /// Errors: the device needs `FLOAT32_BLENDABLE`, or the mesh exceeds its buffer limits.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &LightFrame<'_>,
        decided: &FramePlan,
        grid: u32,
        (shadow_map, shadow_generation): (&wgpu::BindGroupLayout, u64),
    ) -> Result<(), Error> {
        if !device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE)
        {
            return Err(Error::InvalidArgument {
                name: "frame.method",
                reason: "Method::LightVolume sums into an R32Float target (Rgba32Float under a textured or cone-falloff spotlight) with additive blending: the device needs FLOAT32_BLENDABLE (use Method::Auto to fall back to the hybrid)".into(),
            });
        }
        let g = &decided.geometry;
        let faces = if decided.light == LightKind::Point {
            6
        } else {
            1
        };
        self.ensure_pipelines(device, shadow_map)?;
        let new_mesh = !self
            .mesh
            .as_ref()
            .is_some_and(|m| m.grid == grid && m.faces == faces);
        self.ensure_mesh(device, queue, grid, faces)?;
        self.textured = decided.light == LightKind::TexturedSpot;
        let format = if self.textured {
            wgpu::TextureFormat::Rgba32Float
        } else {
            wgpu::TextureFormat::R32Float
        };
        self.ensure_accum(device, frame.size, g.scale, g.coarse, format);
        if self.textured {
            self.ensure_cookie(device, queue, g.coarse)?;
        } else {
            // 528 bytes per scattering texel that an untextured light does not read.
            self.cookie = None;
        }
        let tan_half = match frame.light {
            crate::volumetric::Light::Spot { light, .. } => light.tan_half_fov(),
            // Never a directional light: `validate_frame` refuses the light volume for one.
            crate::volumetric::Light::Point(_) | crate::volumetric::Light::Directional(_) => 1.0,
        };
        let aspect = frame.size.0 as f32 / frame.size.1 as f32;
        let near = light_volume_near(
            frame.camera.resolved(aspect).near(),
            frame.camera.eye(),
            frame.light.position(),
        );
        let params = LightVolumeParams::new(
            volume_view_proj_near(&frame.camera, frame.size, g.coarse, g.scale, near)
                .to_cols_array(),
            g.ray_extent(),
            grid,
            faces,
            tan_half,
        );
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        self.last_view_proj = params.view_proj;
        let built = (shadow_generation, params.radius, params.far_radius);
        self.rebuild = new_mesh || self.built_for != Some(built);
        self.built_for = Some(built);
        Ok(())
    }

    fn ensure_pipelines(
        &mut self,
        device: &wgpu::Device,
        shadow_map: &wgpu::BindGroupLayout,
    ) -> Result<(), Error> {
        self.pipelines
            .ensure(|| self.build_pipelines(device, shadow_map))
    }

    /// The textured spotlight's table at `coarse`, its pipelines and the white texel.
    fn ensure_cookie(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        coarse: (u32, u32),
    ) -> Result<(), Error> {
        self.cookie_pipelines
            .ensure(|| self.build_cookie_pipelines(device))?;
        if self.white.is_none() {
            self.white = Some(super::white_texel(device, queue));
        }
        if self.cookie.as_ref().is_some_and(|c| c.coarse == coarse) {
            return Ok(());
        }
        let limit = device.limits().max_texture_dimension_3d;
        let layers = LIGHT_VOLUME_COOKIE_NODES + 1;
        if coarse.0 > limit || coarse.1 > limit || layers > limit {
            return Err(Error::InvalidArgument {
                name: "frame.size",
                reason: format!(
                    "a textured spotlight's light volume keeps a {}×{}×{layers} table per scattering texel, over the device's 3D texture limit of {limit}: use a larger upsample scale or Method::Hybrid",
                    coarse.0, coarse.1
                ),
            });
        }
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("volumetric light volume cookie table"),
            size: wgpu::Extent3d {
                width: coarse.0,
                height: coarse.1,
                depth_or_array_layers: layers,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D3,
            format: wgpu::TextureFormat::Rgba32Float,
            usage: wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        self.cookie = Some(CookieTable {
            coarse,
            view: texture.create_view(&Default::default()),
        });
        Ok(())
    }

    fn build_cookie_pipelines(&self, device: &wgpu::Device) -> Result<CookiePipelines, Error> {
        // The module the untextured pipelines were built from (`ensure_pipelines` runs first).
        let pipelines = self.pipelines.get().ok_or_else(missing)?;
        let module = &pipelines.module;
        let compute = |name: &str, group: &wgpu::BindGroupLayout| {
            compute_pipeline(device, module, name, &[Some(group)])
        };
        Ok(CookiePipelines {
            prefix: compute("cookie_prefix", &self.cookie_layout),
            raster: raster_pipeline(
                device,
                module,
                &self.raster_cookie_layout,
                "fs_light_volume_cookie",
                wgpu::TextureFormat::Rgba32Float,
            ),
            resolve: compute("resolve_light_volume_cookie", &self.resolve_layout),
        })
    }

    fn build_pipelines(
        &self,
        device: &wgpu::Device,
        shadow_map: &wgpu::BindGroupLayout,
    ) -> Result<Pipelines, Error> {
        let module = create_shader_module(device, "volumetric/light_volume.wgsl")?;
        let compute = |name: &str, groups: &[Option<&wgpu::BindGroupLayout>]| {
            compute_pipeline(device, &module, name, groups)
        };
        let build = compute(
            "build_light_volume",
            &[Some(&self.build_layout), Some(shadow_map)],
        );
        let resolve = compute("resolve_light_volume", &[Some(&self.resolve_layout)]);
        let tiles = create_shader_module(device, "volumetric/light_volume_tiles.wgsl")?;
        let tile_pipeline =
            |name: &str| compute_pipeline(device, &tiles, name, &[Some(&self.tiles_layout)]);
        let classify = tile_pipeline("classify_tiles");
        let emit = tile_pipeline("emit_tiles");
        let raster = raster_pipeline(
            device,
            &module,
            &self.raster_layout,
            "fs_light_volume",
            wgpu::TextureFormat::R32Float,
        );
        Ok(Pipelines {
            module,
            build,
            classify,
            emit,
            raster,
            resolve,
        })
    }

    fn ensure_mesh(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        grid: u32,
        faces: u32,
    ) -> Result<(), Error> {
        if self
            .mesh
            .as_ref()
            .is_some_and(|m| m.grid == grid && m.faces == faces)
        {
            return Ok(());
        }
        let side = u64::from(grid) + 2;
        let vertex_bytes = (u64::from(faces) * side * side + 1) * 16;
        let indices = light_volume_tile_indices(grid, faces);
        let index_bytes = indices.len() as u64 * 4;
        let limits = device.limits();
        let largest = vertex_bytes.max(index_bytes);
        if largest > limits.max_storage_buffer_binding_size || largest > limits.max_buffer_size {
            return Err(Error::InvalidArgument {
                name: "config.shadow_map_size",
                reason: format!(
                    "the light volume of {faces} face(s) of {grid}² quads needs a {largest}-byte vertex or index buffer, over the device's limits: use a smaller shadow_map_size"
                ),
            });
        }
        let tiles = LightVolumeTiles::new(grid);
        let sides_base = tiles.sides_base(faces);
        let (_, face_len) = light_volume_indices(grid + 1);
        let index_buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric light volume indices"),
            size: index_bytes,
            usage: wgpu::BufferUsages::INDEX
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        queue.write_buffer(&index_buffer, 0, bytemuck::cast_slice(&indices));
        let tile_count = u64::from(faces * tiles.tiles * tiles.tiles);
        self.mesh = Some(MeshBuffers {
            grid,
            faces,
            vertices: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric light volume vertices"),
                size: vertex_bytes,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            indices: index_buffer,
            flags: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric light volume tile flags"),
                size: tile_count * 4,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            draws: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric light volume tile draws"),
                size: tile_count * 20,
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::INDIRECT
                    | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            bounds: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric light volume tile bounds"),
                size: tile_count * 32,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            }),
            tiles,
            sides: (sides_base, indices.len() as u32 - sides_base),
        });
        debug_assert_eq!(
            indices.len() as u32 - sides_base,
            light_volume_indices(grid + 1).0.len() as u32 - face_len
        );
        Ok(())
    }

    fn ensure_accum(
        &mut self,
        device: &wgpu::Device,
        full: (u32, u32),
        scale: u32,
        coarse: (u32, u32),
        format: wgpu::TextureFormat,
    ) {
        if self
            .accum
            .as_ref()
            .is_some_and(|a| a.full == full && a.scale == scale && a.format == format)
        {
            return;
        }
        let texture = texture_2d(
            device,
            "volumetric light volume sums",
            coarse,
            1,
            format,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        self.accum = Some(Accum {
            full,
            scale,
            coarse,
            format,
            view: texture.create_view(&Default::default()),
        });
    }

    /// Builds the mesh from the shadow map where `prepare` said so, culls and tiles it, and
    /// rasterises the signed sums (timer scopes `light_volume_build`, `light_volume_tiles`
    /// and `light_volume`).
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &LightVolumeBindings<'_>,
        mut timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let mesh = self.mesh.as_ref().ok_or_else(missing)?;
        let accum = self.accum.as_ref().ok_or_else(missing)?;
        let pipelines = self.pipelines.get().ok_or_else(missing)?;
        let (build, raster) = (&pipelines.build, &pipelines.raster);
        let build_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("volumetric light volume build"),
            layout: &self.build_layout,
            entries: &entries(&[
                (0, inputs.uniforms.as_entire_binding()),
                (3, self.params.as_entire_binding()),
                (6, mesh.vertices.as_entire_binding()),
            ]),
        });
        if self.rebuild {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("light_volume_build"),
                timestamp_writes: timer
                    .as_deref_mut()
                    .and_then(|t| t.compute_pass("light_volume_build")),
            });
            pass.set_pipeline(build);
            pass.set_bind_group(0, &build_group, &[]);
            pass.set_bind_group(1, inputs.shadow_map, &[]);
            let n = (mesh.grid + 2).div_ceil(8);
            pass.dispatch_workgroups(n, n, mesh.faces);
        }
        let (classify, emit) = (&pipelines.classify, &pipelines.emit);
        let tiles_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("volumetric light volume tiles"),
            layout: &self.tiles_layout,
            entries: &entries(&[
                (0, self.params.as_entire_binding()),
                (1, mesh.vertices.as_entire_binding()),
                (2, mesh.flags.as_entire_binding()),
                (3, mesh.indices.as_entire_binding()),
                (4, mesh.draws.as_entire_binding()),
                (5, mesh.bounds.as_entire_binding()),
            ]),
        });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("light_volume_tiles"),
                timestamp_writes: timer
                    .as_deref_mut()
                    .and_then(|t| t.compute_pass("light_volume_tiles")),
            });
            pass.set_bind_group(0, &tiles_group, &[]);
            let n = mesh.tiles.tiles.div_ceil(8);
            if self.rebuild {
                pass.set_pipeline(classify);
                pass.dispatch_workgroups(n, n, mesh.faces);
            }
            pass.set_pipeline(emit);
            pass.dispatch_workgroups(n, n, mesh.faces);
        }
        let cookie_pipelines = if self.textured {
            Some(self.cookie_pipelines.get().ok_or_else(missing)?)
        } else {
            None
        };
        // The raster's bindings; a textured spotlight's table (binding 9) besides.
        let mut raster_entries = vec![
            (0, inputs.uniforms.as_entire_binding()),
            (1, wgpu::BindingResource::TextureView(inputs.depth)),
            (2, wgpu::BindingResource::TextureView(inputs.f_prime)),
            (3, self.params.as_entire_binding()),
        ];
        let (raster, raster_layout) = if let Some(cookie_pipelines) = &cookie_pipelines {
            let cookie = self.cookie.as_ref().ok_or_else(missing)?;
            let white = self.white.as_ref().ok_or_else(missing)?;
            let prefix_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("volumetric light volume cookie prefix"),
                layout: &self.cookie_layout,
                entries: &entries(&[
                    raster_entries[0].clone(),
                    raster_entries[1].clone(),
                    raster_entries[2].clone(),
                    (
                        7,
                        wgpu::BindingResource::TextureView(inputs.light_texture.unwrap_or(white)),
                    ),
                    (8, wgpu::BindingResource::TextureView(&cookie.view)),
                ]),
            });
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("light_volume_cookie"),
                timestamp_writes: timer
                    .as_deref_mut()
                    .and_then(|t| t.compute_pass("light_volume_cookie")),
            });
            pass.set_pipeline(&cookie_pipelines.prefix);
            pass.set_bind_group(0, &prefix_group, &[]);
            pass.dispatch_workgroups(cookie.coarse.0.div_ceil(8), cookie.coarse.1.div_ceil(8), 1);
            drop(pass);
            raster_entries.push((9, wgpu::BindingResource::TextureView(&cookie.view)));
            (&cookie_pipelines.raster, &self.raster_cookie_layout)
        } else {
            (raster, &self.raster_layout)
        };
        let raster_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("volumetric light volume raster"),
            layout: raster_layout,
            entries: &entries(&raster_entries),
        });
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("light_volume"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &accum.view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: timer.and_then(|t| t.render_pass("light_volume")),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(raster);
        pass.set_bind_group(0, &raster_group, &[]);
        pass.set_vertex_buffer(0, mesh.vertices.slice(..));
        pass.set_index_buffer(mesh.indices.slice(..), wgpu::IndexFormat::Uint32);
        let draws = mesh.faces * mesh.tiles.tiles * mesh.tiles.tiles;
        pass.multi_draw_indexed_indirect(&mesh.draws, 0, draws);
        if mesh.faces == 1 {
            let (first, count) = mesh.sides;
            pass.draw_indexed(first..first + count, 0, 0..1);
        }
        Ok(())
    }

    /// Turns the signed sums into the scattering texture (timer scope `scattering`).
    pub fn encode_resolve(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        inputs: &LightVolumeBindings<'_>,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let accum = self.accum.as_ref().ok_or_else(missing)?;
        let pipelines = self.pipelines.get().ok_or_else(missing)?;
        let cookie_pipelines = self.cookie_pipelines.get();
        let resolve = match (self.textured, cookie_pipelines.as_ref()) {
            (false, _) => &pipelines.resolve,
            (true, Some(c)) => &c.resolve,
            (true, None) => return Err(missing()),
        };
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("volumetric light volume resolve"),
            layout: &self.resolve_layout,
            entries: &entries(&[
                (0, inputs.uniforms.as_entire_binding()),
                (1, wgpu::BindingResource::TextureView(inputs.depth)),
                (2, wgpu::BindingResource::TextureView(inputs.f_prime)),
                (4, wgpu::BindingResource::TextureView(inputs.scattering)),
                (5, wgpu::BindingResource::TextureView(&accum.view)),
            ]),
        });
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("scattering"),
            timestamp_writes: timer.and_then(|t| t.compute_pass("scattering")),
        });
        pass.set_pipeline(resolve);
        pass.set_bind_group(0, &group, &[]);
        pass.dispatch_workgroups(accum.coarse.0.div_ceil(8), accum.coarse.1.div_ceil(8), 1);
        Ok(())
    }

    /// The mesh's vertex, tile-flag, tile-draw and index buffers, and the view's world → clip of
    /// the last `prepare`, once built.
    pub fn buffers(&self) -> Option<([&wgpu::Buffer; 4], [f32; 16])> {
        self.mesh.as_ref().map(|m| {
            (
                [&m.vertices, &m.flags, &m.draws, &m.indices],
                self.last_view_proj,
            )
        })
    }

    /// The names of the pipelines built so far.
    pub fn pipeline_names(&self) -> impl Iterator<Item = String> {
        let built = self.pipelines.is_built();
        let cookie = self.cookie_pipelines.is_built();
        [
            "build_light_volume",
            "classify_tiles",
            "emit_tiles",
            "light_volume",
            "resolve_light_volume",
        ]
        .into_iter()
        .filter(move |_| built)
        .chain(
            [
                "cookie_prefix",
                "fs_light_volume_cookie",
                "resolve_light_volume_cookie",
            ]
            .into_iter()
            .filter(move |_| cookie),
        )
        .map(str::to_string)
    }
}

/// The light volume's raster pipeline: the mesh's positions, no culling (front faces subtract,
/// back faces add), no depth test, additive blending into `format` with `fragment`.
fn raster_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    group: &wgpu::BindGroupLayout,
    fragment: &str,
    format: wgpu::TextureFormat,
) -> wgpu::RenderPipeline {
    let layout = pipeline_layout(device, fragment, &[Some(group)]);
    let additive = wgpu::BlendComponent {
        src_factor: wgpu::BlendFactor::One,
        dst_factor: wgpu::BlendFactor::One,
        operation: wgpu::BlendOperation::Add,
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(fragment),
        layout: Some(&layout),
        vertex: wgpu::VertexState {
            module,
            entry_point: Some("vs_light_volume"),
            compilation_options: Default::default(),
            buffers: &[Some(super::VEC4_LAYOUT)],
        },
        primitive: wgpu::PrimitiveState {
            front_face: wgpu::FrontFace::Ccw,
            cull_mode: None,
            ..Default::default()
        },
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module,
            entry_point: Some(fragment),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::ColorTargetState {
                format,
                blend: Some(wgpu::BlendState {
                    color: additive,
                    alpha: additive,
                }),
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}
