//! [`VolumetricShadowPass`]: `new` builds layouts and buffers, `prepare` is validate → decide →
//! pack → each stage's prepare, and `record` replays what `prepare` left, stage by stage, into
//! the caller's encoder. Nothing flows back from `record` to the next `prepare`.

use super::plan::{
    FramePlan, PlanCache, ScatteringKind, ShadowCaster, Stage, VolumetricPlan, decide,
};
use super::stages::composite::{CompositeBindings, CompositeKey, CompositeStage};
use super::stages::depth_sample::DepthSampleStage;
use super::stages::f_prime::FPrimeStage;
use super::stages::light_volume::{LightVolumeBindings, LightVolumeStage};
use super::stages::march::{MarchBindings, MarchEntry, MarchKey, MarchStage};
use super::stages::shadow_map::{ShadowDraws, ShadowMapStage};
use super::stages::volumes::VolumesStage;
use super::uniforms::{FilterKind, ShadowFaces, Specialisation, VolumetricUniforms};
use super::validate::{validate_config, validate_frame};
use super::volumes::VolumeGeometry;
use super::{Decision, Light, VolumetricFrame, VolumetricShadowConfig, VolumetricTargets};
use crate::Error;
use crate::gpu::GpuTimer;
use crate::gpu::slots::Slots;
use crate::gpu::targets::{check_target, check_target_samples};
use crate::gpu::timing::StageScopes;

mod meshes;

/// What `record` replays: the plan of the last `prepare` and each stage's share of it.
struct Prepared {
    plan: VolumetricPlan,
    /// The size of the caller's targets.
    full: (u32, u32),
    shadow: ShadowDraws,
    volume_vertices: u32,
    /// The scattering pipeline, when scattering runs.
    march: Option<MarchKey>,
    /// The composite pipeline, when the composite runs.
    composite: Option<CompositeKey>,
    light_texture: Option<wgpu::TextureView>,
}

/// Volumetric shadows from a point light in fog (see the [module docs](super)).
///
/// `new` creates layouts and small buffers; `prepare` validates the frame, decides the
/// [`VolumetricPlan`], builds shadow volumes, uploads uniforms and builds whatever textures and
/// pipelines that plan needs; `record` encodes into the caller's encoder and never submits.
pub struct VolumetricShadowPass {
    /// Kept to make the record-time bind groups that hold the caller's views.
    device: wgpu::Device,
    config: VolumetricShadowConfig,
    /// The CPU side of each inserted mesh, indexed by its [`MeshId`]'s slot (a removed mesh's
    /// slot holds a one-triangle placeholder until it is reused).
    casters: Vec<ShadowCaster>,
    /// Which slots are live, and their generations.
    slots: Slots,
    /// The [`VolumetricUniforms`] every stage reads.
    uniforms: wgpu::Buffer,
    depth_sample: DepthSampleStage,
    shadow_map: ShadowMapStage,
    volumes: VolumesStage,
    f_prime: FPrimeStage,
    light_volume: LightVolumeStage,
    march: MarchStage,
    composite: CompositeStage,
    /// What the shadow map and the F′ table hold, as of the last prepared frame.
    cache: PlanCache,
    prepared: Option<Prepared>,
    last_uniforms: VolumetricUniforms,
    /// How many frames have rendered the shadow map (the light volume is built again when this
    /// moved since its last build).
    shadow_generation: u64,
    last_volume: VolumeGeometry,
}

impl VolumetricShadowPass {
    /// Creates the pass: bind-group layouts and uniform buffers. No pipeline is built until a
    /// frame needs it.
    ///
    /// Errors: an unsupported colour or depth format, or sizes out of range.
    pub fn new(device: &wgpu::Device, config: &VolumetricShadowConfig) -> Result<Self, Error> {
        validate_config(device, config)?;
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric uniforms"),
            size: size_of::<VolumetricUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        Ok(VolumetricShadowPass {
            device: device.clone(),
            config: *config,
            casters: Vec::new(),
            slots: Slots::default(),
            depth_sample: DepthSampleStage::new(device),
            shadow_map: ShadowMapStage::new(device, config.shadow_map_size, &uniforms),
            volumes: VolumesStage::new(device),
            f_prime: FPrimeStage::new(device, config.f_prime_size),
            light_volume: LightVolumeStage::new(device),
            march: MarchStage::new(device),
            composite: CompositeStage::new(device),
            uniforms,
            cache: PlanCache::default(),
            prepared: None,
            last_uniforms: VolumetricUniforms::default(),
            shadow_generation: 0,
            last_volume: VolumeGeometry::default(),
        })
    }

    /// The configuration the pass was created with.
    pub fn config(&self) -> &VolumetricShadowConfig {
        &self.config
    }

    /// Validates the frame, decides and returns the [`VolumetricPlan`], and uploads and builds
    /// what the plan needs. Nothing is recorded or submitted.
    ///
    /// A prepared frame is assumed to be recorded: the shadow map and the F′ table it plans to
    /// build are what the next frame's plan compares against (and reuses when nothing they
    /// depend on changed). Record each prepared frame, or prepare again before recording.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &VolumetricFrame<'_>,
    ) -> Result<VolumetricPlan, Error> {
        self.prepared = None;
        validate_frame(device, frame, &self.slots)?;
        let blendable = device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE);
        let decided = decide(frame, &self.config, &self.casters, &self.cache, blendable);
        if decided.plan.records_nothing() {
            let plan = decided.plan;
            self.prepared = Some(Prepared {
                plan: plan.clone(),
                full: frame.size,
                shadow: ShadowDraws::default(),
                volume_vertices: 0,
                march: None,
                composite: None,
                light_texture: None,
            });
            return Ok(plan);
        }
        let spec = Specialisation {
            light: decided.light,
            filter: FilterKind::of(self.config.shadow_filter),
        };
        let uniforms = VolumetricUniforms::pack(frame, &self.config, &decided.geometry, spec);
        self.last_uniforms = uniforms;
        queue.write_buffer(&self.uniforms, 0, bytemuck::bytes_of(&uniforms));
        let prepared = self.prepare_stages(device, queue, frame, &decided, spec)?;
        if let Some(volume) = decided.volume {
            self.last_volume = volume;
        }
        self.cache = decided.cache;
        let plan = prepared.plan.clone();
        self.prepared = Some(prepared);
        Ok(plan)
    }

    /// Each stage's prepare, for the stages the plan runs (or reuses).
    fn prepare_stages(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &VolumetricFrame<'_>,
        decided: &FramePlan,
        spec: Specialisation,
    ) -> Result<Prepared, Error> {
        let (plan, g) = (&decided.plan, &decided.geometry);
        if self.config.depth_samples > 1 && !plan.records_nothing() {
            self.depth_sample.prepare(device, frame.size)?;
        }
        let composite = decided.composite.map(|mode| CompositeKey {
            mode,
            format: self.config.color_format,
        });
        if let Some(key) = composite {
            // The composite reads the scattering texture even when nothing is marched.
            self.march
                .prepare_target(device, frame.size, g.scale, g.coarse);
            self.composite.prepare(device, key)?;
        }
        let march = MarchEntry::for_scattering(plan.scattering)
            .filter(|_| plan.runs(Stage::Scattering))
            .map(|entry| MarchKey { entry, spec });
        if let Some(key) = march {
            self.march.prepare(
                device,
                queue,
                key,
                &self.shadow_map.read_layout,
                &self.volumes.read_layout,
            )?;
        }
        if plan.decision(Stage::FPrimeTable) != Decision::Skip {
            self.f_prime
                .prepare(device, queue, frame.medium.beta, g.d_light)?;
        }
        let shadow = if plan.decision(Stage::ShadowMap) != Decision::Skip {
            let moments = plan.decision(Stage::Moments) != Decision::Skip;
            self.shadow_map
                .prepare(device, queue, frame, moments, g.shadow_near())?
        } else {
            ShadowDraws::default()
        };
        if plan.decision(Stage::ShadowMap) == Decision::Run {
            self.shadow_generation += 1;
        }
        if plan.runs(Stage::LightVolume) {
            self.light_volume.prepare(
                device,
                queue,
                frame,
                decided,
                self.config.shadow_map_size,
                (&self.shadow_map.read_layout, self.shadow_generation),
            )?;
        }
        let volume_vertices = if plan.runs(Stage::ShadowVolumes) {
            self.volumes.prepare(
                device,
                queue,
                &frame.camera,
                (frame.size, g.scale, g.coarse),
                decided.volume.as_ref(),
            )?
        } else {
            0
        };
        Ok(Prepared {
            plan: plan.clone(),
            full: frame.size,
            shadow,
            volume_vertices,
            march,
            composite,
            light_texture: match frame.light {
                Light::Spot {
                    texture: Some(t), ..
                } => Some(t.clone()),
                _ => None,
            },
        })
    }

    /// Forgets every output kept for reuse (shadow map, moments, F′ table, shadow volumes and the
    /// light-volume mesh built from the shadow map), so that the next `prepare` plans them to run
    /// again. Call it when a prepared frame was not recorded and submitted (its plan told the
    /// next frame to reuse what was never written).
    pub fn invalidate(&mut self) {
        self.cache = PlanCache::default();
    }

    /// Records the prepared frame into `encoder`. It never submits.
    ///
    /// Errors: `prepare` was not called (or failed), or the targets' formats, usages or sizes do
    /// not match the configuration and the prepared frame.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &VolumetricTargets<'_>,
    ) -> Result<(), Error> {
        self.record_inner(encoder, targets, None, &mut ())
    }

    /// [`record`](Self::record), with each pass's GPU time measured into `timer` (scopes named
    /// after the stages: `shadow_map`, `volume_near`, `volume_far`, `f_prime`,
    /// `light_volume_build`, `light_volume`, `scattering`, `composite`). The same signature as
    /// [`EnvShadowPass::record_timed`](crate::env::EnvShadowPass::record_timed).
    pub fn record_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &VolumetricTargets<'_>,
        timer: &mut GpuTimer,
    ) -> Result<(), Error> {
        self.record_inner(encoder, targets, Some(timer), &mut ())
    }

    /// [`record`](Self::record), with one `wgpu-profiler` scope per stage that runs, named as
    /// the stages of the plan (`ShadowMap`, `Moments`, `ShadowVolumes`, `FPrimeTable`,
    /// `LightVolume`, `Scattering`, `Composite`), opened on the encoder (timed where the device
    /// has `TIMESTAMP_QUERY_INSIDE_ENCODERS`, as wgpu-profiler decides). The engine resolves and
    /// reads its profiler as usual. The same signature as
    /// [`EnvShadowPass::record_profiled`](crate::env::EnvShadowPass::record_profiled).
    #[cfg(feature = "wgpu-profiler")]
    pub fn record_profiled(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &VolumetricTargets<'_>,
        profiler: &wgpu_profiler::GpuProfiler,
    ) -> Result<(), Error> {
        let mut scopes = crate::gpu::profiler::ProfilerScopes::new(profiler);
        let r = self.record_inner(encoder, targets, None, &mut scopes);
        scopes.close(encoder);
        r
    }

    fn record_inner(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &VolumetricTargets<'_>,
        mut timer: Option<&mut GpuTimer>,
        scopes: &mut dyn StageScopes,
    ) -> Result<(), Error> {
        let prepared = self
            .prepared
            .as_ref()
            .ok_or_else(|| Error::InvalidArgument {
                name: "record",
                reason: "call prepare (successfully) before record".into(),
            })?;
        let plan = &prepared.plan;
        if plan.records_nothing() {
            return Ok(());
        }
        self.check_targets(targets, prepared.full)?;
        let missing = super::stages::missing;
        // A multisampled depth is read at sample 0, through a single-sample copy.
        let depth = if self.config.depth_samples > 1 {
            scopes.begin(encoder, "DepthSample");
            let copy = self.depth_sample.encode(
                &self.device,
                encoder,
                targets.depth,
                timer.as_deref_mut(),
            )?;
            scopes.end(encoder);
            copy
        } else {
            targets.depth
        };
        if plan.runs(Stage::ShadowMap) {
            scopes.begin(encoder, "ShadowMap");
            self.shadow_map
                .encode(encoder, &prepared.shadow, timer.as_deref_mut())?;
            scopes.end(encoder);
        }
        if plan.runs(Stage::Moments) {
            scopes.begin(encoder, "Moments");
            self.shadow_map
                .encode_moments(encoder, prepared.shadow.faces, timer.as_deref_mut())?;
            scopes.end(encoder);
        }
        if plan.runs(Stage::ShadowVolumes) {
            scopes.begin(encoder, "ShadowVolumes");
            self.volumes.encode(
                &self.device,
                encoder,
                (&self.uniforms, depth),
                prepared.volume_vertices,
                timer.as_deref_mut(),
            )?;
            scopes.end(encoder);
        }
        if plan.runs(Stage::FPrimeTable) {
            scopes.begin(encoder, "FPrimeTable");
            self.f_prime.encode(encoder, timer.as_deref_mut())?;
            scopes.end(encoder);
        }
        if plan.runs(Stage::LightVolume) || plan.scattering == ScatteringKind::LightVolume {
            let inputs = LightVolumeBindings {
                uniforms: &self.uniforms,
                depth,
                f_prime: self.f_prime.view().ok_or_else(missing)?,
                shadow_map: self.shadow_map.read_group().ok_or_else(missing)?,
                scattering: self.march.view().ok_or_else(missing)?,
            };
            if plan.runs(Stage::LightVolume) {
                scopes.begin(encoder, "LightVolume");
                self.light_volume
                    .encode(&self.device, encoder, &inputs, timer.as_deref_mut())?;
                scopes.end(encoder);
            }
            if plan.runs(Stage::Scattering) {
                scopes.begin(encoder, "Scattering");
                self.light_volume.encode_resolve(
                    &self.device,
                    encoder,
                    &inputs,
                    timer.as_deref_mut(),
                )?;
                scopes.end(encoder);
            }
        }
        if let Some(key) = prepared.march {
            let inputs = MarchBindings {
                uniforms: &self.uniforms,
                depth,
                f_prime: self.f_prime.view().ok_or_else(missing)?,
                shadow_map: self.shadow_map.read_group(),
                volumes: self.volumes.read_group(),
                light_texture: prepared.light_texture.as_ref(),
            };
            scopes.begin(encoder, "Scattering");
            self.march
                .encode(&self.device, encoder, key, &inputs, timer.as_deref_mut())?;
            scopes.end(encoder);
        }
        if let Some(key) = prepared.composite {
            let inputs = CompositeBindings {
                uniforms: &self.uniforms,
                depth,
                scattering: self.march.view().ok_or_else(missing)?,
                color: targets.color,
            };
            scopes.begin(encoder, "Composite");
            self.composite
                .encode(&self.device, encoder, key, &inputs, timer)?;
            scopes.end(encoder);
        }
        Ok(())
    }

    fn check_targets(
        &self,
        targets: &VolumetricTargets<'_>,
        full: (u32, u32),
    ) -> Result<(), Error> {
        check_target_samples(
            "targets.depth",
            targets.depth.texture(),
            self.config.depth_format,
            wgpu::TextureUsages::TEXTURE_BINDING,
            full,
            self.config.depth_samples,
        )?;
        check_target(
            "targets.color",
            targets.color.texture(),
            self.config.color_format,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
            full,
        )
    }

    /// Names of the pipelines built so far (entry points), sorted: what the frames so far
    /// have needed, and nothing else.
    /// Light-specialised scattering pipelines are named `entry[spot]` and
    /// `entry[textured spot]`, and those of a variance-shadow-map pass end in `[vsm]`.
    pub fn built_pipelines(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .shadow_map
            .pipeline_names()
            .chain(self.volumes.pipeline_names())
            .chain(self.f_prime.pipeline_names())
            .chain(self.light_volume.pipeline_names())
            .chain(self.march.pipeline_names())
            .chain(self.composite.pipeline_names())
            .collect();
        names.sort_unstable();
        names
    }

    /// The uniforms of the last `prepare` (for the CPU twins).
    pub fn uniforms(&self) -> VolumetricUniforms {
        self.last_uniforms
    }

    /// The near plane of the cube-face projections of the last `prepare` with a shadow map.
    pub fn shadow_near(&self) -> f32 {
        self.shadow_map.last_near()
    }

    /// The shadow-volume polygons of the last hybrid `prepare` (world space).
    pub fn volume_geometry(&self) -> &VolumeGeometry {
        &self.last_volume
    }

    /// The nearest and farthest shadow-volume depth textures (Depth32Float, reverse-Z,
    /// `COPY_SRC`), at the scattering resolution, once a frame has run the shadow volumes.
    pub fn volume_depth_textures(&self) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.volumes.textures()
    }

    /// The cube-face matrices of the last `prepare` that used a shadow map (for the CPU twins).
    pub fn shadow_faces(&self) -> Option<ShadowFaces> {
        self.shadow_map.last_faces()
    }

    /// The single-sample copy of a multisampled depth's sample 0 (`Depth32Float`, with
    /// `COPY_SRC`), once a frame with `config.depth_samples` > 1 was prepared.
    pub fn depth_sample_texture(&self) -> Option<&wgpu::Texture> {
        self.depth_sample.texture()
    }

    /// The coarse scattering texture (Rgba32Float: rgb in-scattering, a ray length), with
    /// `COPY_SRC`, for inspection and tests.
    pub fn scattering_texture(&self) -> Option<&wgpu::Texture> {
        self.march.texture()
    }

    /// The F′ table texture (R32Float, γ along x, distance along y), with `COPY_SRC`.
    pub fn f_prime_texture(&self) -> Option<&wgpu::Texture> {
        self.f_prime.texture()
    }

    /// The variance-shadow-map moments (Rg32Float, six layers; filled with `ShadowFilter::Vsm`
    /// only), `COPY_SRC`.
    pub fn moments_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow_map.moments_texture()
    }

    /// The light volume's buffers after a frame with [`Method::LightVolume`](super::Method::LightVolume)
    /// (for its CPU twins, all `COPY_SRC`): the vertices (xyz, and the distance from the light
    /// in w), the tile flags, the tile draws (five words each) and the index buffer; and the
    /// view's world → clip the tiles were culled against (column-major).
    pub fn light_volume_buffers(&self) -> Option<([&wgpu::Buffer; 4], [f32; 16])> {
        self.light_volume.buffers()
    }

    /// The cube shadow map (R32Float, six layers, distance to the nearest occluder), `COPY_SRC`.
    pub fn shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow_map.texture()
    }
}
