//! [`VolumetricShadowPass`]: `new` builds layouts and buffers, `prepare` is validate → decide →
//! pack → each stage's prepare, and `record` replays what `prepare` left, stage by stage, into
//! the caller's encoder. Nothing flows back from `record` to the next `prepare`.

use super::plan::{
    FramePlan, PlanCache, QualityChange, ScatteringKind, ShadowCaster, Stage, VolumetricPlan,
    combine, decide,
};
use super::stages::composite::{CompositeBindings, CompositeKey, CompositeStage};
use super::stages::depth_sample::DepthSampleStage;
use super::stages::f_prime::FPrimeStage;
use super::stages::light_volume::{LightVolumeBindings, LightVolumeStage};
use super::stages::march::{MarchBindings, MarchEntry, MarchKey, MarchStage};
use super::stages::shadow_map::{MeshStore, ShadowDraws, ShadowMapStage};
use super::stages::volumes::VolumesStage;
use super::uniforms::{FilterKind, ShadowFaces, Specialisation, VolumetricUniforms};
use super::validate::{Checks, validate_config, validate_frame};
use super::volumes::VolumeGeometry;
use super::{
    Decision, Light, LightFrame, MAX_LIGHTS, VolumetricFrame, VolumetricQuality,
    VolumetricShadowConfig, VolumetricTargets,
};
use crate::Error;
use crate::gpu::GpuTimer;
use crate::gpu::slots::Slots;
use crate::gpu::targets::{check_target, check_target_samples};
use crate::gpu::timing::StageScopes;
use crate::scene::PointLight;

mod meshes;

/// What `record` replays for one light: its slot and each stage's share of its plan.
struct PreparedLight {
    /// The light's slot (its index in the frame's lights).
    slot: usize,
    /// The light's own plan (the stages it runs).
    plan: VolumetricPlan,
    shadow: ShadowDraws,
    volume_vertices: u32,
    /// The scattering pipeline, when scattering runs.
    march: Option<MarchKey>,
    /// The composite pipeline, when this light's composite runs.
    composite: Option<CompositeKey>,
    light_texture: Option<wgpu::TextureView>,
}

/// What `record` replays: the plan of the last `prepare` and each light's share of it.
struct Prepared {
    plan: VolumetricPlan,
    /// The size of the caller's targets.
    full: (u32, u32),
    /// The lights that record something, in order (the attenuating composite among them).
    lights: Vec<PreparedLight>,
}

/// What the pass keeps per light slot: the light's uniforms, its shadow map and moments,
/// shadow volumes, F′ table, light volume and scattering target, and what of them a later
/// frame may reuse. Slot k serves light k of each frame.
struct LightSlot {
    /// The [`VolumetricUniforms`] every stage of this light reads.
    uniforms: wgpu::Buffer,
    shadow_map: ShadowMapStage,
    volumes: VolumesStage,
    f_prime: FPrimeStage,
    light_volume: LightVolumeStage,
    march: MarchStage,
    /// What the shadow map and the F′ table hold, as of the last prepared frame.
    cache: PlanCache,
    last_uniforms: VolumetricUniforms,
    /// How many frames have rendered the shadow map (the light volume is built again when this
    /// moved since its last build).
    shadow_generation: u64,
    last_volume: VolumeGeometry,
}

impl LightSlot {
    fn new(device: &wgpu::Device, config: &VolumetricShadowConfig) -> LightSlot {
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric uniforms"),
            size: size_of::<VolumetricUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        LightSlot {
            shadow_map: ShadowMapStage::new(device, config.shadow_map_size, &uniforms),
            volumes: VolumesStage::new(device),
            f_prime: FPrimeStage::new(device, config.f_prime_size),
            light_volume: LightVolumeStage::new(device),
            march: MarchStage::new(device),
            uniforms,
            cache: PlanCache::default(),
            last_uniforms: VolumetricUniforms::default(),
            shadow_generation: 0,
            last_volume: VolumeGeometry::default(),
        }
    }

    /// A slot for another light: resources of its own, the layouts and pipelines of this one
    /// (a pipeline any light builds serves them all).
    fn sibling(&self, device: &wgpu::Device) -> LightSlot {
        let uniforms = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("volumetric uniforms"),
            size: size_of::<VolumetricUniforms>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        LightSlot {
            shadow_map: self.shadow_map.sibling(device, &uniforms),
            volumes: self.volumes.sibling(device),
            f_prime: self.f_prime.sibling(device),
            light_volume: self.light_volume.sibling(device),
            march: self.march.sibling(),
            uniforms,
            cache: PlanCache::default(),
            last_uniforms: VolumetricUniforms::default(),
            shadow_generation: 0,
            last_volume: VolumeGeometry::default(),
        }
    }
}

/// Volumetric shadows from point lights and spotlights in fog (see the [module docs](super)).
///
/// `new` creates layouts and small buffers; `prepare` validates the frame, decides the
/// [`VolumetricPlan`], builds shadow volumes, uploads uniforms and builds whatever textures and
/// pipelines that plan needs; `record` encodes into the caller's encoder and never submits.
///
/// A frame may carry up to [`MAX_LIGHTS`](super::MAX_LIGHTS) lights. Each light index has a
/// slot of its own (uniforms, shadow map, volumes, F′ table, light volume, scattering target
/// and their reuse cache), made the first time a frame has that many lights; the occluder
/// meshes and the composite are shared. One composite per frame attenuates the colour, every
/// further light's composite only adds.
pub struct VolumetricShadowPass {
    /// Kept to make the record-time bind groups that hold the caller's views.
    device: wgpu::Device,
    config: VolumetricShadowConfig,
    /// The CPU side of each inserted mesh, indexed by its [`MeshId`]'s slot (a removed mesh's
    /// slot holds a one-triangle placeholder until it is reused).
    casters: Vec<ShadowCaster>,
    /// Which slots are live, and their generations.
    slots: Slots,
    /// The occluder meshes on the GPU (every light's shadow map draws them).
    meshes: MeshStore,
    depth_sample: DepthSampleStage,
    composite: CompositeStage,
    /// One slot per light index seen so far.
    lights: Vec<LightSlot>,
    prepared: Option<Prepared>,
}

impl VolumetricShadowPass {
    /// Creates the pass: bind-group layouts and uniform buffers. No pipeline is built until a
    /// frame needs it.
    ///
    /// Errors: an unsupported colour or depth format, or sizes out of range.
    pub fn new(device: &wgpu::Device, config: &VolumetricShadowConfig) -> Result<Self, Error> {
        validate_config(device, config)?;
        Ok(VolumetricShadowPass {
            device: device.clone(),
            config: *config,
            casters: Vec::new(),
            slots: Slots::default(),
            meshes: MeshStore::default(),
            depth_sample: DepthSampleStage::new(device),
            composite: CompositeStage::new(device),
            lights: vec![LightSlot::new(device, config)],
            prepared: None,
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
    ///
    /// Errors: any invalid value (with several lights, the reason names the light), more than
    /// [`MAX_LIGHTS`](super::MAX_LIGHTS) lights.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &VolumetricFrame<'_>,
    ) -> Result<VolumetricPlan, Error> {
        self.prepared = None;
        let given = frame.lights.as_slice();
        if given.len() > MAX_LIGHTS {
            return Err(Error::InvalidArgument {
                name: "lights",
                reason: format!("at most {MAX_LIGHTS} lights per frame, got {}", given.len()),
            });
        }
        // A frame with no light attenuates only: one dark placeholder light, whose plan
        // `combine` rewrites to say so.
        let placeholder = [Light::Point(PointLight {
            position: frame.camera.eye() + frame.camera.basis().2,
            intensity: glam::Vec3::ZERO,
        })];
        let lights = if given.is_empty() {
            &placeholder[..]
        } else {
            given
        };
        for (k, light) in lights.iter().enumerate() {
            let checks = if k == 0 {
                Checks::All
            } else {
                Checks::LightOnly
            };
            validate_frame(device, &frame.with_light(*light), &self.slots, checks).map_err(
                |e| {
                    match e {
                        // What is the light's own (not the camera's, the medium's, the occluders'
                        // or the upsampling's) names the light.
                        Error::InvalidArgument { name, reason }
                            if lights.len() > 1
                                && (name.contains("light")
                                    || name == "method"
                                    || name == "frame") =>
                        {
                            Error::InvalidArgument {
                                name,
                                reason: format!("light {k}: {reason}"),
                            }
                        }
                        e => e,
                    }
                },
            )?;
        }
        while self.lights.len() < lights.len() {
            let slot = self.lights[0].sibling(device);
            self.lights.push(slot);
        }
        let blendable = device
            .features()
            .contains(wgpu::Features::FLOAT32_BLENDABLE);
        let mut decided: Vec<FramePlan> = lights
            .iter()
            .zip(&self.lights)
            .map(|(light, slot)| {
                decide(
                    &frame.with_light(*light),
                    &self.config,
                    &self.casters,
                    &slot.cache,
                    blendable,
                )
            })
            .collect();
        let mut plan = combine(&mut decided, given.is_empty());
        plan.set_depth_sample(self.config.depth_samples);
        let mut prepared = Prepared {
            plan: plan.clone(),
            full: frame.size,
            lights: Vec::new(),
        };
        if plan.records_nothing() {
            self.prepared = Some(prepared);
            return Ok(plan);
        }
        if plan.runs(Stage::DepthSample) {
            self.depth_sample.prepare(device, frame.size)?;
        }
        for (k, (light, d)) in lights.iter().zip(&decided).enumerate() {
            if d.plan.records_nothing() && d.composite.is_none() {
                continue;
            }
            let one = frame.with_light(*light);
            let spec = Specialisation {
                light: d.light,
                filter: FilterKind::of(self.config.shadow_filter),
            };
            let uniforms = VolumetricUniforms::pack(&one, &self.config, &d.geometry, spec);
            let slot = &mut self.lights[k];
            slot.last_uniforms = uniforms;
            queue.write_buffer(&slot.uniforms, 0, bytemuck::bytes_of(&uniforms));
            let mut p = prepare_stages(
                slot,
                (&mut self.composite, &self.config, &self.meshes),
                device,
                queue,
                &one,
                d,
                spec,
            )?;
            p.slot = k;
            if let Some(volume) = &d.volume {
                slot.last_volume = volume.clone();
            }
            prepared.lights.push(p);
        }
        // Only once every stage prepared: a failed prepare leaves the caches as they were.
        for (slot, d) in self.lights.iter_mut().zip(decided) {
            slot.cache = d.cache;
        }
        self.prepared = Some(prepared);
        Ok(plan)
    }

    /// Forgets every output kept for reuse (shadow map, moments, F′ table, shadow volumes and the
    /// light-volume mesh built from the shadow map), so that the next `prepare` plans them to run
    /// again. Call it when a prepared frame was not recorded and submitted (its plan told the
    /// next frame to reuse what was never written).
    pub fn invalidate(&mut self) {
        for slot in &mut self.lights {
            slot.cache = PlanCache {
                quality: slot.cache.quality.take(),
                ..PlanCache::default()
            };
        }
    }

    /// Changes the quality (shadow-map size, F′ table size, shadow filter, hybrid edges) without
    /// rebuilding the pass: the meshes, the layouts and the pipelines already built are kept, and in every
    /// light slot only what the change affects is made again:
    ///
    /// | changed | at the next [`prepare`](Self::prepare) of each light slot |
    /// |---|---|
    /// | `shadow_map_size` | the shadow map, its depth buffer and moments reallocated at the new size and rendered (the moments with `Vsm`); the light volume's mesh made for the new grid ([`Method::LightVolume`](super::Method::LightVolume)); the F′ table kept |
    /// | `f_prime_size` | the F′ table reallocated at the new size and built; the shadow map kept |
    /// | `shadow_filter` | nothing reallocated: the shadow map and F′ table kept, the march's pipeline for the new filter built (once, as any pipeline); with `Vsm`, the moments of the kept shadow map computed where they are not up to date |
    /// | `hybrid_edges` | nothing reallocated: the hybrid's shadow volumes made again (with or without aprons) |
    ///
    /// Nothing is reallocated by `set_quality` itself, so a change undone before the next
    /// `prepare` costs nothing (the old textures are freed when their replacements are made).
    ///
    /// The next plan's reasons say `set_quality: …` where a stage runs because of it (per
    /// light slot: a slot that a frame leaves unused says so when it is next used). A frame
    /// prepared before and not yet recorded must be prepared again (`record` says so).
    ///
    /// `queue` is unused today; it is there for the same signature as
    /// [`EnvShadowPass::set_quality`](crate::env::EnvShadowPass::set_quality).
    ///
    /// Errors: a quality outside [`VolumetricShadowConfig`]'s ranges or the device's limits
    /// (as [`new`](Self::new)); the pass is then unchanged.
    pub fn set_quality(
        &mut self,
        device: &wgpu::Device,
        _queue: &wgpu::Queue,
        quality: VolumetricQuality,
    ) -> Result<(), Error> {
        let new = self.config.with_quality(quality);
        validate_config(device, &new)?;
        if new == self.config {
            return Ok(());
        }
        let old = self.config.quality();
        for slot in &mut self.lights {
            slot.shadow_map.resize(quality.shadow_map_size);
            slot.f_prime.resize(quality.f_prime_size);
            let from = slot.cache.quality.take().map_or(old, |q| q.from);
            slot.cache.quality = (from != quality).then_some(QualityChange { from, to: quality });
        }
        self.config = new;
        self.prepared = None;
        Ok(())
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
    /// after the stages: `shadow_map`, `volume_near`, `volume_far` (or, with
    /// `FLOAT32_BLENDABLE`, `volume_limit` and `volume_both`), `f_prime`,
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
        let depth = if plan.runs(Stage::DepthSample) {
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
        for p in &prepared.lights {
            let slot = &self.lights[p.slot];
            let plan = &p.plan;
            if plan.runs(Stage::ShadowMap) {
                scopes.begin(encoder, "ShadowMap");
                slot.shadow_map
                    .encode(encoder, &p.shadow, &self.meshes, timer.as_deref_mut())?;
                scopes.end(encoder);
            }
            if plan.runs(Stage::Moments) {
                scopes.begin(encoder, "Moments");
                slot.shadow_map
                    .encode_moments(encoder, p.shadow.faces, timer.as_deref_mut())?;
                scopes.end(encoder);
            }
            if plan.runs(Stage::ShadowVolumes) {
                scopes.begin(encoder, "ShadowVolumes");
                slot.volumes.encode(
                    &self.device,
                    encoder,
                    (&slot.uniforms, depth),
                    p.volume_vertices,
                    timer.as_deref_mut(),
                )?;
                scopes.end(encoder);
            }
            if plan.runs(Stage::FPrimeTable) {
                scopes.begin(encoder, "FPrimeTable");
                slot.f_prime.encode(encoder, timer.as_deref_mut())?;
                scopes.end(encoder);
            }
            if plan.runs(Stage::LightVolume) || plan.scattering == ScatteringKind::LightVolume {
                let inputs = LightVolumeBindings {
                    uniforms: &slot.uniforms,
                    depth,
                    f_prime: slot.f_prime.view().ok_or_else(missing)?,
                    shadow_map: slot.shadow_map.read_group().ok_or_else(missing)?,
                    scattering: slot.march.view().ok_or_else(missing)?,
                    light_texture: p.light_texture.as_ref(),
                };
                if plan.runs(Stage::LightVolume) {
                    scopes.begin(encoder, "LightVolume");
                    slot.light_volume.encode(
                        &self.device,
                        encoder,
                        &inputs,
                        timer.as_deref_mut(),
                    )?;
                    scopes.end(encoder);
                }
                if plan.runs(Stage::Scattering) {
                    scopes.begin(encoder, "Scattering");
                    slot.light_volume.encode_resolve(
                        &self.device,
                        encoder,
                        &inputs,
                        timer.as_deref_mut(),
                    )?;
                    scopes.end(encoder);
                }
            }
            if let Some(key) = p.march {
                let inputs = MarchBindings {
                    uniforms: &slot.uniforms,
                    depth,
                    f_prime: slot.f_prime.view().ok_or_else(missing)?,
                    shadow_map: slot.shadow_map.read_group(),
                    volumes: slot.volumes.read_group(),
                    light_texture: p.light_texture.as_ref(),
                };
                scopes.begin(encoder, "Scattering");
                slot.march
                    .encode(&self.device, encoder, key, &inputs, timer.as_deref_mut())?;
                scopes.end(encoder);
            }
            if let Some(key) = p.composite {
                let inputs = CompositeBindings {
                    uniforms: &slot.uniforms,
                    depth,
                    scattering: slot.march.view().ok_or_else(missing)?,
                    color: targets.color,
                };
                scopes.begin(encoder, "Composite");
                self.composite
                    .encode(&self.device, encoder, key, &inputs, timer.as_deref_mut())?;
                scopes.end(encoder);
            }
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
    /// Additive composites (the lights after the first of a frame) end in `[add]`. A pipeline
    /// built for several light slots is listed once.
    pub fn built_pipelines(&self) -> Vec<String> {
        let mut names: Vec<String> = self
            .lights
            .iter()
            .flat_map(|slot| {
                slot.shadow_map
                    .pipeline_names()
                    .chain(slot.volumes.pipeline_names())
                    .chain(slot.f_prime.pipeline_names())
                    .chain(slot.light_volume.pipeline_names())
                    .chain(slot.march.pipeline_names())
                    .collect::<Vec<_>>()
            })
            .chain(self.composite.pipeline_names())
            .collect();
        names.sort_unstable();
        names.dedup();
        names
    }

    /// How many light slots the pass holds: the most lights a frame has had since the pass was
    /// made or [`release_light_slots`](Self::release_light_slots) (at least 1).
    pub fn light_slots(&self) -> usize {
        self.lights.len()
    }

    /// Frees the slots of the lights after the first `keep` (one slot always stays): their
    /// shadow maps, volumes, F′ tables, light volumes and scattering targets. A later frame
    /// with more lights makes them again, and builds what they hold anew. A prepared frame
    /// that used a freed slot must be prepared again before `record`.
    pub fn release_light_slots(&mut self, keep: usize) {
        self.lights.truncate(keep.max(1));
        let kept = self.lights.len();
        if self
            .prepared
            .as_ref()
            .is_some_and(|p| p.lights.iter().any(|l| l.slot >= kept))
        {
            self.prepared = None;
        }
    }

    /// The uniforms of light `light`'s last `prepare` (for the CPU twins), if it has a slot.
    pub fn light_uniforms(&self, light: usize) -> Option<VolumetricUniforms> {
        self.lights.get(light).map(|s| s.last_uniforms)
    }

    /// Light `light`'s coarse scattering texture (as [`scattering_texture`](Self::scattering_texture)),
    /// if it has one.
    pub fn light_scattering_texture(&self, light: usize) -> Option<&wgpu::Texture> {
        self.lights.get(light).and_then(|s| s.march.texture())
    }

    fn first(&self) -> &LightSlot {
        &self.lights[0]
    }

    /// The uniforms of the last `prepare` (for the CPU twins). Here and in the accessors below,
    /// with several lights: those of light 0.
    pub fn uniforms(&self) -> VolumetricUniforms {
        self.first().last_uniforms
    }

    /// The near plane of the cube-face projections of the last `prepare` with a shadow map.
    pub fn shadow_near(&self) -> f32 {
        self.first().shadow_map.last_near()
    }

    /// The shadow-volume polygons of the last hybrid `prepare` (world space).
    pub fn volume_geometry(&self) -> &VolumeGeometry {
        &self.first().last_volume
    }

    /// The nearest and farthest shadow-volume depth textures (reverse-Z, `COPY_SRC`; R32Float
    /// on a device with `FLOAT32_BLENDABLE`, where the volumes are drawn in one blended pass,
    /// Depth32Float otherwise), at the scattering resolution, once a frame has run the shadow
    /// volumes.
    pub fn volume_depth_textures(&self) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.first().volumes.textures()
    }

    /// The cube-face matrices of the last `prepare` that used a shadow map (for the CPU twins).
    pub fn shadow_faces(&self) -> Option<ShadowFaces> {
        self.first().shadow_map.last_faces()
    }

    /// The single-sample copy of a multisampled depth's sample 0 (`Depth32Float`, with
    /// `COPY_SRC`), once a frame with `config.depth_samples` > 1 was prepared.
    pub fn depth_sample_texture(&self) -> Option<&wgpu::Texture> {
        self.depth_sample.texture()
    }

    /// The coarse scattering texture (Rgba32Float: rgb in-scattering, a ray length), with
    /// `COPY_SRC`, for inspection and tests.
    pub fn scattering_texture(&self) -> Option<&wgpu::Texture> {
        self.first().march.texture()
    }

    /// The F′ table texture (R32Float, γ along x, distance along y), with `COPY_SRC`.
    pub fn f_prime_texture(&self) -> Option<&wgpu::Texture> {
        self.first().f_prime.texture()
    }

    /// The variance-shadow-map moments (Rg32Float, six layers; filled with `ShadowFilter::Vsm`
    /// only), `COPY_SRC`.
    pub fn moments_texture(&self) -> Option<&wgpu::Texture> {
        self.first().shadow_map.moments_texture()
    }

    /// The light volume's buffers after a frame with [`Method::LightVolume`](super::Method::LightVolume)
    /// (for its CPU twins, all `COPY_SRC`): the vertices (xyz, and the distance from the light
    /// in w), the tile flags, the tile draws (five words each) and the index buffer; and the
    /// view's world → clip the tiles were culled against (column-major).
    pub fn light_volume_buffers(&self) -> Option<([&wgpu::Buffer; 4], [f32; 16])> {
        self.first().light_volume.buffers()
    }

    /// The cube shadow map (R32Float, six layers, distance to the nearest occluder), `COPY_SRC`.
    pub fn shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.first().shadow_map.texture()
    }
}

/// Each stage's prepare, for the stages light `slot`'s plan `decided` runs (or reuses).
fn prepare_stages(
    slot: &mut LightSlot,
    (composite_stage, config, meshes): (&mut CompositeStage, &VolumetricShadowConfig, &MeshStore),
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    frame: &LightFrame<'_>,
    decided: &FramePlan,
    spec: Specialisation,
) -> Result<PreparedLight, Error> {
    let (plan, g) = (&decided.plan, &decided.geometry);
    let composite = decided.composite.map(|mode| CompositeKey {
        mode,
        format: config.color_format,
        attenuates: decided.attenuates,
    });
    if let Some(key) = composite {
        // The composite reads the scattering texture even when nothing is marched.
        slot.march
            .prepare_target(device, frame.size, g.scale, g.coarse);
        composite_stage.prepare(device, key)?;
    }
    let march = MarchEntry::for_scattering(plan.scattering)
        .filter(|_| plan.runs(Stage::Scattering))
        .map(|entry| MarchKey { entry, spec });
    if let Some(key) = march {
        slot.march.prepare(
            device,
            queue,
            key,
            &slot.shadow_map.read_layout,
            &slot.volumes.read_layout,
        )?;
    }
    if plan.decision(Stage::FPrimeTable) != Decision::Skip {
        slot.f_prime
            .prepare(device, queue, frame.medium.beta, g.d_light)?;
    } else if march.is_some() {
        // A directional light: the march binds the table, and never reads it.
        slot.f_prime.ensure_target(device);
    }
    let shadow = if plan.decision(Stage::ShadowMap) != Decision::Skip {
        let moments = plan.decision(Stage::Moments) != Decision::Skip;
        slot.shadow_map.prepare(
            device,
            queue,
            (frame, meshes),
            moments,
            g.shadow_near(),
            g.sun.as_ref(),
        )?
    } else {
        ShadowDraws::default()
    };
    if plan.decision(Stage::ShadowMap) == Decision::Run {
        slot.shadow_generation += 1;
    }
    if plan.runs(Stage::LightVolume) {
        slot.light_volume.prepare(
            device,
            queue,
            frame,
            decided,
            config.shadow_map_size,
            (&slot.shadow_map.read_layout, slot.shadow_generation),
        )?;
    }
    let volume_vertices = if plan.runs(Stage::ShadowVolumes) {
        slot.volumes.prepare(
            device,
            queue,
            &frame.camera,
            (frame.size, g.scale, g.coarse),
            decided.volume.as_ref(),
        )?
    } else {
        0
    };
    Ok(PreparedLight {
        slot: 0,
        plan: plan.clone(),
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
