//! Stage 4: the F′(γ, x) table (`shaders/volumetric/f_prime.wgsl`), sin γ times the airlight of
//! a unit light over [0, x] for every ray angle γ and distance x, built for the frame's β and
//! light distance. Owns the table texture, its parameters and its pipeline.

use super::{D2, SharedPipeline, layout, missing, storage_tex_entry, texture_2d, uniform_entry};
use crate::Error;
use crate::gpu::{GpuTimer, bind_group, create_shader_module};
use crate::volumetric::uniforms::FPrimeParams;

/// The table at one size.
struct Target {
    texture: wgpu::Texture,
    view: wgpu::TextureView,
    group: wgpu::BindGroup,
}

/// The F′ stage (see the module docs).
pub(crate) struct FPrimeStage {
    /// The table's size (`config.f_prime_size`).
    size: (u32, u32),
    layout: wgpu::BindGroupLayout,
    params: wgpu::Buffer,
    target: Option<Target>,
    /// Shared by every light slot's stage ([`FPrimeStage::sibling`]).
    pipeline: SharedPipeline<wgpu::ComputePipeline>,
}

impl FPrimeStage {
    /// The layout and the parameter buffer for a table of `size`; no texture or pipeline yet.
    pub fn new(device: &wgpu::Device, size: (u32, u32)) -> FPrimeStage {
        FPrimeStage {
            size,
            layout: layout(
                device,
                "volumetric f_prime",
                &[
                    uniform_entry(0, wgpu::ShaderStages::COMPUTE, false),
                    storage_tex_entry(1, wgpu::TextureFormat::R32Float, D2),
                ],
            ),
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric f_prime params"),
                size: size_of::<FPrimeParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            target: None,
            pipeline: SharedPipeline::new(),
        }
    }

    /// A stage for another light: the same layout and pipeline, its own parameters and table.
    pub fn sibling(&self, device: &wgpu::Device) -> FPrimeStage {
        FPrimeStage {
            size: self.size,
            layout: self.layout.clone(),
            params: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("volumetric f_prime params"),
                size: size_of::<FPrimeParams>() as u64,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            target: None,
            pipeline: self.pipeline.clone(),
        }
    }

    /// Sets the table's size to `size`: the next `prepare` makes the table again if its size
    /// differs.
    pub fn resize(&mut self, size: (u32, u32)) {
        self.size = size;
    }

    /// Makes the table and its pipeline, and uploads the parameters of β = `beta` and light
    /// distance `light_distance`.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        beta: f32,
        light_distance: f32,
    ) -> Result<(), Error> {
        self.ensure_target(device);
        self.prepare_pipeline(device, queue, beta, light_distance)
    }

    /// Makes the table's texture if there is none or its size is not the configured one (a
    /// directional light's march binds it and never reads it: its airlight is closed form).
    pub fn ensure_target(&mut self, device: &wgpu::Device) {
        if self
            .target
            .as_ref()
            .is_none_or(|t| (t.texture.width(), t.texture.height()) != self.size)
        {
            let texture = texture_2d(
                device,
                "volumetric F′ table",
                self.size,
                1,
                wgpu::TextureFormat::R32Float,
                wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
            );
            let view = texture.create_view(&Default::default());
            let group = bind_group(
                device,
                "volumetric f_prime",
                &self.layout,
                &[
                    self.params.as_entire_binding(),
                    wgpu::BindingResource::TextureView(&view),
                ],
            );
            self.target = Some(Target {
                texture,
                view,
                group,
            });
        }
    }

    fn prepare_pipeline(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        beta: f32,
        light_distance: f32,
    ) -> Result<(), Error> {
        self.pipeline.ensure(|| {
            let module = create_shader_module(device, "volumetric/f_prime.wgsl")?;
            Ok(super::compute_pipeline(
                device,
                &module,
                "build_f_prime",
                &[Some(&self.layout)],
            ))
        })?;
        let params = FPrimeParams {
            beta,
            light_distance,
            size: [self.size.0, self.size.1],
        };
        queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        Ok(())
    }

    /// Builds the table (timer scope `f_prime`).
    pub fn encode(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let target = self.target.as_ref().ok_or_else(missing)?;
        let pipeline = self.pipeline.get().ok_or_else(missing)?;
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("f_prime"),
            timestamp_writes: timer.and_then(|t| t.compute_pass("f_prime")),
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &target.group, &[]);
        pass.dispatch_workgroups(self.size.0.div_ceil(8), self.size.1.div_ceil(8), 1);
        Ok(())
    }

    /// The table's view, once it exists.
    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.target.as_ref().map(|t| &t.view)
    }

    /// The table (R32Float, γ along x, distance along y).
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.target.as_ref().map(|t| &t.texture)
    }

    /// The names of the pipelines built so far.
    pub fn pipeline_names(&self) -> impl Iterator<Item = String> {
        self.pipeline
            .is_built()
            .then(|| "build_f_prime".to_string())
            .into_iter()
    }
}
