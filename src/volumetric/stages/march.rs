//! Stage 5: scattering at the reduced resolution (`shaders/volumetric/march.wgsl`): per coarse
//! texel, the in-scattered radiance of its eye ray, analytic where the light's visibility is
//! known and marched through the shadow map elsewhere. Owns the scattering texture (which the
//! composite reads), the 1×1 white texture that stands in for a missing spotlight texture, and
//! the pipelines, keyed by [`MarchKey`].

use super::{
    D2, SharedPipelines, UNFILTERED, layout, missing, pipeline_layout, storage_tex_entry,
    tex_entry, texture_2d, uniform_entry,
};
use crate::Error;
use crate::gpu::{GpuTimer, bind_group, create_shader_module};
use crate::volumetric::ScatteringKind;
use crate::volumetric::uniforms::{FilterKind, LightKind, Specialisation};

/// The entry points of `march.wgsl`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) enum MarchEntry {
    /// `march_analytic`: every ray lit end to end.
    Analytic,
    /// `march_brute`: the whole ray marched.
    BruteForce,
    /// `march_hybrid`: marched between the shadow-volume crossings.
    Hybrid,
}

impl MarchEntry {
    /// The entry point that integrates `kind`, if any does.
    pub fn for_scattering(kind: ScatteringKind) -> Option<MarchEntry> {
        match kind {
            ScatteringKind::None => None,
            ScatteringKind::Analytic => Some(MarchEntry::Analytic),
            ScatteringKind::BruteForce { .. } => Some(MarchEntry::BruteForce),
            ScatteringKind::Hybrid { .. } => Some(MarchEntry::Hybrid),
            ScatteringKind::LightVolume => None,
        }
    }

    fn name(self) -> &'static str {
        match self {
            MarchEntry::Analytic => "march_analytic",
            MarchEntry::BruteForce => "march_brute",
            MarchEntry::Hybrid => "march_hybrid",
        }
    }

    /// Whether the entry point reads the shadow map (group 1).
    fn reads_shadow_map(self) -> bool {
        self != MarchEntry::Analytic
    }

    /// Whether the entry point reads the shadow-volume depths (group 2).
    fn reads_volumes(self) -> bool {
        self == MarchEntry::Hybrid
    }
}

/// What a scattering pipeline is built for: its entry point and its override constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub(crate) struct MarchKey {
    /// The entry point.
    pub entry: MarchEntry,
    /// `LIGHT_KIND` and `SHADOW_FILTER`.
    pub spec: Specialisation,
}

impl MarchKey {
    /// The pipeline's name: the entry point, then `[spot]`, `[textured spot]` or
    /// `[directional]`, then `[vsm]`.
    fn name(self) -> String {
        let light = match self.spec.light {
            LightKind::Point => "",
            LightKind::Spot => "[spot]",
            LightKind::TexturedSpot => "[textured spot]",
            LightKind::Directional => "[directional]",
        };
        let filter = match self.spec.filter {
            FilterKind::Pcf => "",
            FilterKind::Vsm => "[vsm]",
        };
        format!("{}{light}{filter}", self.entry.name())
    }
}

/// The scattering texture at one resolution.
struct Target {
    full: (u32, u32),
    scale: u32,
    coarse: (u32, u32),
    texture: wgpu::Texture,
    view: wgpu::TextureView,
}

/// The bind groups of a recorded march that the other stages own.
pub(crate) struct MarchBindings<'a> {
    /// The pass's uniforms.
    pub uniforms: &'a wgpu::Buffer,
    /// The caller's depth buffer.
    pub depth: &'a wgpu::TextureView,
    /// The F′ table.
    pub f_prime: &'a wgpu::TextureView,
    /// Group 1 (the shadow map), for entry points that read it.
    pub shadow_map: Option<&'a wgpu::BindGroup>,
    /// Group 2 (the crossing depths), for the hybrid.
    pub volumes: Option<&'a wgpu::BindGroup>,
    /// The spotlight's texture (`None`: the white texel).
    pub light_texture: Option<&'a wgpu::TextureView>,
}

/// The march stage (see the module docs).
pub(crate) struct MarchStage {
    /// Group 0: uniforms, scene depth, F′, output.
    layout: wgpu::BindGroupLayout,
    /// Group 3: the spotlight's texture.
    texture_layout: wgpu::BindGroupLayout,
    /// Shared by every light slot's stage ([`MarchStage::sibling`]).
    pipelines: SharedPipelines<MarchKey, wgpu::ComputePipeline>,
    target: Option<Target>,
    white_view: Option<wgpu::TextureView>,
}

impl MarchStage {
    /// The stage's own layouts; no texture or pipeline yet.
    pub fn new(device: &wgpu::Device) -> MarchStage {
        let cs = wgpu::ShaderStages::COMPUTE;
        MarchStage {
            layout: layout(
                device,
                "volumetric march 0",
                &[
                    uniform_entry(0, cs, false),
                    tex_entry(1, wgpu::TextureSampleType::Depth, D2),
                    tex_entry(2, UNFILTERED, D2),
                    storage_tex_entry(3, wgpu::TextureFormat::Rgba32Float, D2),
                ],
            ),
            texture_layout: layout(
                device,
                "volumetric march 3 (light texture)",
                &[tex_entry(0, UNFILTERED, D2)],
            ),
            pipelines: SharedPipelines::new(),
            target: None,
            white_view: None,
        }
    }

    /// A stage for another light: the same layouts and pipelines (built once for all), a
    /// scattering texture of its own.
    pub fn sibling(&self) -> MarchStage {
        MarchStage {
            layout: self.layout.clone(),
            texture_layout: self.texture_layout.clone(),
            pipelines: self.pipelines.clone(),
            target: None,
            white_view: self.white_view.clone(),
        }
    }

    /// Makes the scattering texture for `full`-sized targets at scale `scale` (`coarse`
    /// texels); the composite reads it even when nothing is marched.
    pub fn prepare_target(
        &mut self,
        device: &wgpu::Device,
        full: (u32, u32),
        scale: u32,
        coarse: (u32, u32),
    ) {
        if self
            .target
            .as_ref()
            .is_some_and(|t| t.full == full && t.scale == scale)
        {
            return;
        }
        let texture = texture_2d(
            device,
            "volumetric scattering",
            coarse,
            1,
            wgpu::TextureFormat::Rgba32Float,
            wgpu::TextureUsages::STORAGE_BINDING
                | wgpu::TextureUsages::TEXTURE_BINDING
                | wgpu::TextureUsages::COPY_SRC,
        );
        self.target = Some(Target {
            full,
            scale,
            coarse,
            view: texture.create_view(&Default::default()),
            texture,
        });
    }

    /// Builds the pipeline of `key` (its groups 1 and 2 laid out as `shadow_map` and `volumes`
    /// say) and the white texel.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        key: MarchKey,
        shadow_map: &wgpu::BindGroupLayout,
        volumes: &wgpu::BindGroupLayout,
    ) -> Result<(), Error> {
        let (own, texture) = (&self.layout, &self.texture_layout);
        self.pipelines.ensure(key, |key| {
            let groups = [
                Some(own),
                key.entry.reads_shadow_map().then_some(shadow_map),
                key.entry.reads_volumes().then_some(volumes),
                Some(texture),
            ];
            let name = key.entry.name();
            let module = create_shader_module(device, "volumetric/march.wgsl")?;
            let layout = pipeline_layout(device, name, &groups);
            Ok(
                device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(name),
                    layout: Some(&layout),
                    module: &module,
                    entry_point: Some(name),
                    compilation_options: wgpu::PipelineCompilationOptions {
                        constants: &key.spec.constants(),
                        ..Default::default()
                    },
                    cache: None,
                }),
            )
        })?;
        if self.white_view.is_none() {
            self.white_view = Some(super::white_texel(device, queue));
        }
        Ok(())
    }

    /// Dispatches the march of `key` over the scattering texture (timer scope `scattering`).
    pub fn encode(
        &self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        key: MarchKey,
        inputs: &MarchBindings<'_>,
        timer: Option<&mut GpuTimer>,
    ) -> Result<(), Error> {
        let target = self.target.as_ref().ok_or_else(missing)?;
        let pipeline = self.pipelines.get(&key).ok_or_else(missing)?;
        let white = self.white_view.as_ref().ok_or_else(missing)?;
        let group0 = bind_group(
            device,
            "volumetric march 0",
            &self.layout,
            &[
                inputs.uniforms.as_entire_binding(),
                wgpu::BindingResource::TextureView(inputs.depth),
                wgpu::BindingResource::TextureView(inputs.f_prime),
                wgpu::BindingResource::TextureView(&target.view),
            ],
        );
        let group3 = bind_group(
            device,
            "volumetric march 3",
            &self.texture_layout,
            &[wgpu::BindingResource::TextureView(
                inputs.light_texture.unwrap_or(white),
            )],
        );
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("scattering"),
            timestamp_writes: timer.and_then(|t| t.compute_pass("scattering")),
        });
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &group0, &[]);
        pass.set_bind_group(3, &group3, &[]);
        if key.entry.reads_shadow_map() {
            pass.set_bind_group(1, inputs.shadow_map.ok_or_else(missing)?, &[]);
        }
        if key.entry.reads_volumes() {
            pass.set_bind_group(2, inputs.volumes.ok_or_else(missing)?, &[]);
        }
        pass.dispatch_workgroups(target.coarse.0.div_ceil(8), target.coarse.1.div_ceil(8), 1);
        Ok(())
    }

    /// The scattering texture's view, once it exists.
    pub fn view(&self) -> Option<&wgpu::TextureView> {
        self.target.as_ref().map(|t| &t.view)
    }

    /// The scattering texture (Rgba32Float: rgb in-scattering, a ray length).
    pub fn texture(&self) -> Option<&wgpu::Texture> {
        self.target.as_ref().map(|t| &t.texture)
    }

    /// The names of the pipelines built so far.
    pub fn pipeline_names(&self) -> impl Iterator<Item = String> {
        self.pipelines.keys().into_iter().map(|k| k.name())
    }
}
