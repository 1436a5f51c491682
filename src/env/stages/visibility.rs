//! Stage 3, SH visibility (`shaders/env/visibility.wgsl`, compute): for each receiver that
//! needs it, at each vertex (`visibility`) or atlas texel (`visibility_texel`), the N maps
//! are tested and the occlusion projected onto the SH bands (CPU twins:
//! [`crate::env::cpu::vertex_visibility`], [`crate::env::cpu::texel_visibility`]). Owns the
//! coefficient buffer, the per-dispatch parameters, the bind groups and both pipelines.

use super::{
    FrameBuffers, GpuMesh, Grow, PipelineCache, PipelineKey, dynamic_binding, entry, layout,
    missing, storage, texture, uniform,
};
use crate::Error;
use crate::env::uniforms::{STRIDE, VisParams};
use crate::gpu::{GpuTimer, bind_group, create_shader_module};

/// Where the coefficients are computed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum VisibilityEntry {
    /// At each vertex (`visibility`).
    PerVertex,
    /// At each texel of the receiver's UV atlas (`visibility_texel`).
    PerTexel,
}

/// A visibility pipeline: its entry point and the band count it is specialised for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct VisibilityKey {
    /// The entry point.
    pub entry: VisibilityEntry,
    /// SH bands (the `BANDS` override).
    pub bands: u32,
}

impl PipelineKey for VisibilityKey {
    fn name(&self) -> &'static str {
        match self.entry {
            VisibilityEntry::PerVertex => "visibility",
            VisibilityEntry::PerTexel => "visibility_texel",
        }
    }
}

/// One receiver's dispatch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct VisibilityDispatch {
    /// Its mesh id.
    pub mesh: usize,
    /// Its [`VisParams`]' dynamic offset.
    pub params_offset: u32,
    /// Vertices or atlas texels: one invocation each.
    pub invocations: u32,
    /// `Some(instance)` when computed per texel of that instance's atlas.
    pub atlas_instance: Option<usize>,
}

pub(crate) struct VisibilityStage {
    layout: wgpu::BindGroupLayout,
    mesh_layout: wgpu::BindGroupLayout,
    params: Grow,
    coefficients: Grow,
    /// Per vertex or texel: Σ v_i·T_i(n) and V_SH(ω̄) (vec4).
    irradiance: Grow,
    group: Option<wgpu::BindGroup>,
    pipelines: PipelineCache<VisibilityKey, wgpu::ComputePipeline>,
}

impl VisibilityStage {
    pub fn new(device: &wgpu::Device) -> VisibilityStage {
        use wgpu::ShaderStages as S;
        VisibilityStage {
            layout: layout(
                device,
                "env visibility",
                &[
                    entry(0, S::COMPUTE, uniform(true)),
                    entry(1, S::COMPUTE, storage(true)),
                    entry(2, S::COMPUTE, uniform(false)),
                    entry(
                        3,
                        S::COMPUTE,
                        texture(
                            wgpu::TextureSampleType::Depth,
                            wgpu::TextureViewDimension::D2Array,
                        ),
                    ),
                    entry(
                        4,
                        S::COMPUTE,
                        wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    ),
                    entry(5, S::COMPUTE, storage(false)),
                    entry(6, S::COMPUTE, storage(true)),
                    entry(7, S::COMPUTE, storage(false)),
                ],
            ),
            mesh_layout: layout(device, "env mesh", &[entry(0, S::COMPUTE, storage(true))]),
            params: Grow::new(
                device,
                "env visibility params",
                wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                STRIDE * 16,
            ),
            coefficients: Grow::new(
                device,
                "env coefficients",
                wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                1 << 16,
            ),
            irradiance: Grow::new(
                device,
                "env stored irradiance",
                wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_DST
                    | wgpu::BufferUsages::COPY_SRC,
                1 << 14,
            ),
            group: None,
            pipelines: PipelineCache::new(),
        }
    }

    /// The bind group through which the per-vertex entry reads a mesh's `vertices` (group 1).
    pub fn mesh_group(&self, device: &wgpu::Device, vertices: &wgpu::Buffer) -> wgpu::BindGroup {
        bind_group(
            device,
            "env mesh",
            &self.mesh_layout,
            &[vertices.as_entire_binding()],
        )
    }

    /// The coefficient buffer (f32).
    pub fn coefficients(&self) -> &wgpu::Buffer {
        &self.coefficients.buffer
    }

    /// The stored irradiance buffer (`vec4<f32>` per vertex or texel).
    pub fn irradiance(&self) -> &wgpu::Buffer {
        &self.irradiance.buffer
    }

    /// Makes room for `floats` coefficients and uploads one [`VisParams`] per dispatch, at
    /// [`STRIDE`]; true if a buffer was replaced (bind groups must be rebuilt).
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        floats: u64,
        bands: u32,
        params: &[VisParams],
    ) -> bool {
        let mut replaced = self.coefficients.ensure(device, floats.max(1) * 4);
        let points = floats.div_ceil(u64::from(bands * bands).max(1));
        replaced |= self.irradiance.ensure(device, points.max(1) * 16);
        replaced |= self
            .params
            .ensure(device, (params.len().max(1) as u64) * STRIDE);
        for (k, p) in params.iter().enumerate() {
            queue.write_buffer(
                &self.params.buffer,
                k as u64 * STRIDE,
                bytemuck::bytes_of(p),
            );
        }
        replaced
    }

    /// Rebuilds the bind group over the frame buffers and the shadow-map array.
    pub fn bind(
        &mut self,
        device: &wgpu::Device,
        frame: &FrameBuffers,
        shadow_maps: &wgpu::TextureView,
        table: &wgpu::Buffer,
    ) {
        self.group = Some(bind_group(
            device,
            "env visibility",
            &self.layout,
            &[
                dynamic_binding::<VisParams>(&self.params.buffer),
                frame.models.buffer.as_entire_binding(),
                frame.directions.buffer.as_entire_binding(),
                wgpu::BindingResource::TextureView(shadow_maps),
                wgpu::BindingResource::Sampler(&frame.shadow_sampler),
                self.coefficients.buffer.as_entire_binding(),
                table.as_entire_binding(),
                self.irradiance.buffer.as_entire_binding(),
            ],
        ));
    }

    /// Builds the pipeline of `key` unless it is built (`atlas_layout`: the atlas stage's
    /// group 2 layout, for the texel entry).
    pub fn ensure_pipeline(
        &mut self,
        device: &wgpu::Device,
        key: VisibilityKey,
        atlas_layout: &wgpu::BindGroupLayout,
    ) -> Result<(), Error> {
        let (layout, mesh_layout) = (&self.layout, &self.mesh_layout);
        self.pipelines.ensure(key, |key| {
            let layouts: Vec<Option<&wgpu::BindGroupLayout>> = match key.entry {
                VisibilityEntry::PerTexel => vec![Some(layout), None, Some(atlas_layout)],
                VisibilityEntry::PerVertex => vec![Some(layout), Some(mesh_layout)],
            };
            build(device, &layouts, key)
        })
    }

    /// The names of the pipelines built.
    pub fn pipeline_names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.pipelines.keys().map(|k| k.name())
    }

    /// Records every dispatch in one compute pass (timer scope "visibility");
    /// `atlas_group(instance)` is that instance's atlas bind group.
    pub fn encode<'a>(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timer: &mut Option<&mut GpuTimer>,
        bands: u32,
        dispatches: &[VisibilityDispatch],
        meshes: &[GpuMesh],
        atlas_group: impl Fn(usize) -> Option<&'a wgpu::BindGroup>,
    ) -> Result<(), Error> {
        if dispatches.is_empty() {
            return Ok(());
        }
        let group = self
            .group
            .as_ref()
            .ok_or_else(|| missing("visibility group"))?;
        let pipeline = |entry| {
            self.pipelines
                .get(&VisibilityKey { entry, bands })
                .ok_or_else(|| missing("visibility pipeline"))
        };
        let ts = timer.as_mut().and_then(|t| t.compute_pass("visibility"));
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("env visibility"),
            timestamp_writes: ts,
        });
        for d in dispatches {
            match d.atlas_instance.and_then(&atlas_group) {
                Some(atlas) => {
                    pass.set_pipeline(pipeline(VisibilityEntry::PerTexel)?);
                    pass.set_bind_group(0, group, &[d.params_offset]);
                    pass.set_bind_group(2, atlas, &[]);
                }
                None => {
                    pass.set_pipeline(pipeline(VisibilityEntry::PerVertex)?);
                    pass.set_bind_group(0, group, &[d.params_offset]);
                    pass.set_bind_group(1, &meshes[d.mesh].group, &[]);
                }
            }
            pass.dispatch_workgroups(d.invocations.div_ceil(64), 1, 1);
        }
        Ok(())
    }
}

fn build(
    device: &wgpu::Device,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    key: VisibilityKey,
) -> Result<wgpu::ComputePipeline, Error> {
    let name = key.name();
    let module = create_shader_module(device, "env/visibility.wgsl")?;
    let layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(name),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    let constants = [("BANDS", f64::from(key.bands))];
    Ok(
        device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(name),
            layout: Some(&layout),
            module: &module,
            entry_point: Some(name),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            cache: None,
        }),
    )
}
