//! [`EnvShadowPass`]: the environment-light pass's public surface. `new` builds layouts;
//! `set_environment` uploads a map; `prepare` is validate → [`decide`](super::plan::decide) →
//! pack ([`super::uniforms`]) → each stage's uploads; `record` only encodes the stages
//! ([`super::stages`]) from the plain-data [`Recording`] that `prepare` left, and writes
//! nothing back.

use super::cpu::{self, SampledDirection, ShadowFit};
use super::environment::EnvironmentStore;
use super::plan::{self, EnvShadowPlan, FrameInput, MeshFacts, PlanCache, QualityChange};
use super::recording::Recording;
use super::stages::atlas::AtlasStage;
use super::stages::shade::{FrameBindings, MaterialTextures, ShadeKey, ShadeStage};
use super::stages::shadow_maps::{ShadowMapKey, ShadowMapsStage};
use super::stages::visibility::{VisibilityEntry, VisibilityKey, VisibilityStage};
use super::stages::{FrameBuffers, GpuMesh};
use super::uniforms;
use super::{EnvFrame, EnvQuality, EnvShadowConfig, EnvTargets, EnvTextureId};
use crate::Error;
use crate::gpu::GpuTimer;
use crate::gpu::slots::Slots;
use crate::gpu::targets::check_target_samples;
use crate::gpu::timing::StageScopes;

mod meshes;
use crate::scene::EnvironmentMap;
use crate::scene::LightTexture;
use glam::Mat3;

/// Dynamic shadows for image-based lighting (see the [module docs](super)).
///
/// `new` creates layouts and samplers; `set_environment` draws the directions and uploads the
/// map; `prepare` validates a frame, decides the [`EnvShadowPlan`], fits the shadow maps and
/// uploads what changed; `record` encodes into the caller's encoder and never submits.
pub struct EnvShadowPass {
    config: EnvShadowConfig,
    meshes: Vec<GpuMesh>,
    /// Which mesh slots are live, and their generations.
    slots: Slots,
    /// The buffers removed mesh slots share (made at the first removal).
    removed_mesh: Option<GpuMesh>,
    /// What the plan knows of each mesh, by id.
    mesh_facts: Vec<MeshFacts>,
    /// The slots whose vertices are in an engine's buffer ([`Self::insert_buffer_mesh`]).
    buffer_meshes: std::collections::BTreeSet<usize>,
    textures: Vec<wgpu::TextureView>,
    environment: EnvironmentStore,
    frame: FrameBuffers,
    shadow_maps: ShadowMapsStage,
    atlas: AtlasStage,
    visibility: VisibilityStage,
    shade: ShadeStage,
    /// What the last prepared frame leaves for the next one to reuse.
    cache: PlanCache,
    last_fits: Vec<ShadowFit>,
    prepared: Option<Recording>,
    /// What `set_quality` changed since the last prepared frame (for the plan's reasons).
    quality_change: Option<QualityChange>,
}

fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidArgument {
        name,
        reason: reason.into(),
    }
}

impl EnvShadowPass {
    /// Creates the pass: layouts, samplers and small buffers. No pipeline is built until a
    /// frame needs it.
    ///
    /// Errors: unsupported formats, or sizes out of the documented ranges or the device's
    /// limits.
    pub fn new(device: &wgpu::Device, config: &EnvShadowConfig) -> Result<Self, Error> {
        config.check(&device.limits())?;
        Ok(EnvShadowPass {
            config: config.clone(),
            meshes: Vec::new(),
            slots: Slots::default(),
            removed_mesh: None,
            mesh_facts: Vec::new(),
            buffer_meshes: Default::default(),
            textures: Vec::new(),
            environment: EnvironmentStore::new(device, config),
            frame: FrameBuffers::new(device),
            shadow_maps: ShadowMapsStage::new(device),
            atlas: AtlasStage::new(device),
            visibility: VisibilityStage::new(device),
            shade: ShadeStage::new(device),
            cache: PlanCache::default(),
            last_fits: Vec::new(),
            prepared: None,
            quality_change: None,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &EnvShadowConfig {
        &self.config
    }

    /// Uploads a material texture (linear RGB, as `Rgba16Float`; see [`super::EnvMaterial`]).
    pub fn insert_texture(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        image: &LightTexture,
    ) -> EnvTextureId {
        let texture = crate::gpu::create_light_texture(device, queue, image);
        self.textures.push(texture.create_view(&Default::default()));
        EnvTextureId(self.textures.len() as u32 - 1)
    }

    /// Sets the environment: draws the N directions (folded Hammersley, ∝ luminance), uploads
    /// the mip-mapped map (f16, saturating at 65504) and the level the lighting table integrates.
    /// The next frame rebuilds the lighting table, the shadow maps and the visibility.
    ///
    /// `to_world` takes the map's z-up directions to the world (for a y-up world with the map's
    /// +z at +y: `Mat3::from_rotation_x(-FRAC_PI_2)`); it must be a rotation within 10⁻³.
    ///
    /// Errors: a map wider or taller than the device allows, or a `to_world` that is not a
    /// rotation. An all-black map is valid: everything it lights is black.
    pub fn set_environment(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        env: &EnvironmentMap,
        to_world: Mat3,
    ) -> Result<(), Error> {
        let max = device.limits().max_texture_dimension_2d;
        if env.width() > max || env.height() > max {
            return Err(invalid(
                "environment",
                format!(
                    "{}×{} exceeds the device's {max} texels",
                    env.width(),
                    env.height()
                ),
            ));
        }
        let off = (to_world.transpose() * to_world - Mat3::IDENTITY).to_cols_array();
        if !(to_world.is_finite()
            && off.iter().all(|e| e.abs() <= 1e-3)
            && to_world.determinant() > 0.0)
        {
            return Err(invalid(
                "to_world",
                format!("must be a rotation, got {to_world}"),
            ));
        }
        self.environment
            .set(device, queue, env, to_world, &self.config)?;
        // The frame bind group holds the old map.
        self.shade.drop_frame_group();
        Ok(())
    }

    /// The directions of the current environment (empty before `set_environment` or for a
    /// black map).
    pub fn directions(&self) -> &[SampledDirection] {
        self.environment
            .current
            .as_ref()
            .map_or(&[], |e| &e.directions)
    }

    /// The pipelines built so far, by entry point.
    pub fn built_pipelines(&self) -> Vec<String> {
        let mut v: Vec<String> = self
            .shadow_maps
            .pipeline_names()
            .chain(self.atlas.pipeline_names())
            .chain(self.visibility.pipeline_names())
            .chain(self.shade.pipeline_names())
            .map(str::to_string)
            .collect();
        v.sort();
        v
    }

    /// The shadow-map array (`Depth32Float`, one layer per direction), once built.
    pub fn shadow_map_texture(&self) -> Option<&wgpu::Texture> {
        self.shadow_maps.texture()
    }

    /// The world → clip matrices of the last prepared frame's shadow maps.
    pub fn shadow_fits(&self) -> &[cpu::ShadowFit] {
        &self.last_fits
    }

    fn validate(&self, device: &wgpu::Device, frame: &EnvFrame<'_>) -> Result<(), Error> {
        let max = device.limits().max_texture_dimension_2d;
        let (w, h) = frame.size;
        if w == 0 || h == 0 || w > max || h > max {
            return Err(Error::InvalidSize(format!(
                "target {w}×{h}: each side must be in 1..={max}"
            )));
        }
        frame.camera.matrices(w as f32 / h as f32)?;
        for (i, inst) in frame.instances.iter().enumerate() {
            self.slots.check("instances", inst.mesh.0, inst.mesh.1)?;
            if let Some(proxy) = inst.shadow_mesh {
                self.slots.check("instances", proxy.0, proxy.1)?;
            }
            let det = Mat3::from_mat4(inst.transform).determinant();
            if !(inst.transform.is_finite() && det.is_finite() && det.abs() > 1e-12) {
                return Err(invalid(
                    "instances",
                    format!(
                        "instance {i}: the transform must be finite and invertible, got {}",
                        inst.transform
                    ),
                ));
            }
            inst.material.brdf.validate()?;
            for t in [inst.material.albedo_texture, inst.material.gloss_texture]
                .into_iter()
                .flatten()
            {
                if t.0 as usize >= self.textures.len() {
                    return Err(invalid(
                        "instances",
                        format!("instance {i}: unknown texture {t:?}"),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Validates the frame, decides the [`EnvShadowPlan`], fits the shadow maps and uploads
    /// what changed. Nothing is recorded here.
    ///
    /// **A prepared frame is assumed recorded** (and submitted) before the next `prepare`:
    /// what the next frame may reuse (the shadow maps, the visibility) is decided here, on the
    /// assumption that this frame's work runs, and `record` writes nothing back. A frame that
    /// is prepared but never recorded leaves the outputs the plan of the next frame reuses
    /// unwritten.
    ///
    /// Errors: no environment yet, an invalid camera, size, transform, material or id, or
    /// receivers whose coefficients exceed the device's storage binding.
    pub fn prepare(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        frame: &EnvFrame<'_>,
    ) -> Result<EnvShadowPlan, Error> {
        let Some(env) = self.environment.current.as_ref() else {
            return Err(invalid(
                "environment",
                "call set_environment before prepare",
            ));
        };
        self.validate(device, frame)?;

        // Decide.
        let decided = plan::decide(
            &FrameInput {
                frame,
                meshes: &self.mesh_facts,
                directions: &env.directions,
                generation: env.generation,
                lighting_ms: env.lighting_ms,
                config: &self.config,
                quality: self.quality_change.as_ref(),
            },
            &self.cache,
        );
        let limits = device.limits();
        let max_binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        if decided.coefficient_floats * 4 > max_binding {
            return Err(invalid(
                "instances",
                format!(
                    "the receivers' visibility needs {} MiB of coefficients, more than the device's {} MiB storage binding (fewer vertices, smaller atlases or fewer bands)",
                    (decided.coefficient_floats * 4) >> 20,
                    max_binding >> 20
                ),
            ));
        }

        // Pack.
        let n = env.directions.len() as u32;
        let map_size = self.config.shadow_map_size;
        let packed = uniforms::pack(
            frame,
            &decided,
            &env.directions,
            &env.map_info(),
            &self.mesh_facts,
            &self.config,
        );
        let materials: Vec<MaterialTextures> = decided
            .draws
            .iter()
            .map(|d| {
                let m = &frame.instances[d.instance].material;
                (m.albedo_texture, m.gloss_texture)
            })
            .collect();

        // The stages' uploads, targets and pipelines.
        let mut rebind = self.shade.needs_frame_group();
        rebind |= self
            .frame
            .write(device, queue, &packed.models, &packed.directions);
        rebind |= self.shadow_maps.prepare(
            device,
            queue,
            n.max(1),
            map_size,
            &packed.fits,
            !decided.shadow_work.bake_static.is_empty(),
        );
        rebind |= self.visibility.prepare(
            device,
            queue,
            decided.coefficient_floats,
            self.config.bands,
            &packed.visibility,
        );
        for job in &decided.visibility {
            let atlas = self.mesh_facts[job.mesh].atlas;
            if atlas > 0 {
                self.atlas.ensure_targets(device, job.instance, atlas);
            }
        }
        rebind |= self.shade.prepare(
            device,
            queue,
            &packed.frame,
            &packed.receivers,
            &packed.draws,
            &materials,
            &self.textures,
        );
        let bands = self.config.bands;
        if decided.run_visibility {
            let atlas_layout = self.atlas.texel_layout();
            self.visibility.ensure_pipeline(
                device,
                VisibilityKey {
                    entry: VisibilityEntry::PerVertex,
                    bands,
                },
                atlas_layout,
            )?;
            if decided
                .visibility
                .iter()
                .any(|job| self.mesh_facts[job.mesh].atlas > 0)
            {
                self.visibility.ensure_pipeline(
                    device,
                    VisibilityKey {
                        entry: VisibilityEntry::PerTexel,
                        bands,
                    },
                    atlas_layout,
                )?;
                self.atlas.ensure_pipeline(device)?;
            }
        }
        let shadow_key = ShadowMapKey { bands };
        if decided.run_shadow_maps {
            self.shadow_maps.ensure_pipeline(device, shadow_key)?;
        }
        for d in &decided.draws {
            self.shade.ensure_pipeline(
                device,
                ShadeKey::new(d.shader, &self.config, frame.camera.depth_convention()),
            )?;
        }
        if rebind {
            self.rebind(device);
        }

        // What `record` encodes.
        let recording = Recording::new(
            &decided,
            frame,
            &self.mesh_facts,
            &self.config,
            &materials,
            shadow_key,
        );
        self.cache = decided.next;
        self.last_fits = packed.fits;
        self.prepared = Some(recording);
        self.quality_change = None;
        Ok(decided.plan)
    }

    /// Changes the quality (N, bands, shadow-map size, glossy samples, window) without
    /// rebuilding the pass: meshes, textures, the environment and the pipelines already built
    /// are kept, and only what the change affects is made again:
    ///
    /// | changed | now | at the next [`prepare`](Self::prepare) |
    /// |---|---|---|
    /// | `directions` | the N directions drawn again from the map | the shadow-map array reallocated and rendered; every visibility computed |
    /// | `bands` | a new lighting table buffer, the table computed again (CPU) | the shadow maps kept; every visibility computed (the coefficient buffer grows only if it must) |
    /// | `shadow_map_size` | — | the shadow-map arrays reallocated and rendered; every visibility computed |
    /// | `window` | — | the shadow maps kept; every visibility computed |
    /// | `glossy_samples` | — | nothing: the draws read it |
    ///
    /// The next plan's reasons say `set_quality: …` where a stage runs because of it. An
    /// engine that uses the [material module](super::material) must rebuild its pipelines for
    /// new bands ([`material_wgsl`](Self::material_wgsl)); the bind group layout is unchanged.
    ///
    /// Errors: a quality outside [`EnvShadowConfig`]'s ranges or the device's limits; the pass
    /// is then unchanged.
    pub fn set_quality(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        quality: EnvQuality,
    ) -> Result<(), Error> {
        let new = self.config.with_quality(quality);
        new.check(&device.limits())?;
        if new == self.config {
            return Ok(());
        }
        if self
            .environment
            .set_quality(device, queue, &self.config, &new)?
        {
            // The bind groups hold the old table.
            self.shade.drop_frame_group();
        }
        if new.bands != self.config.bands || new.window != self.config.window {
            // Every coefficient is stale (their count or their window).
            self.cache.visibility_key = None;
        }
        let from = self
            .quality_change
            .take()
            .map_or(self.config.quality(), |q| q.from);
        self.quality_change = (from != quality).then_some(QualityChange { from, to: quality });
        self.config = new;
        Ok(())
    }

    /// Forgets what earlier frames left for reuse: the next [`prepare`](Self::prepare) renders
    /// every shadow map and computes every receiver's visibility again, as on a first frame
    /// (the environment's directions and lighting table are kept). Call it after a prepared
    /// frame was not recorded or submitted, or to time a frame that runs every stage.
    pub fn invalidate(&mut self) {
        self.cache = PlanCache {
            generation: self.cache.generation,
            ..PlanCache::default()
        };
    }

    /// Rebuilds every stage's bind groups over the current buffers and targets.
    fn rebind(&mut self, device: &wgpu::Device) {
        let Some(env) = self.environment.current.as_ref() else {
            return;
        };
        self.atlas.bind(device, &self.frame);
        self.shadow_maps.bind(device, &self.frame);
        let Some(shadow_maps) = self.shadow_maps.array_view() else {
            return;
        };
        self.visibility
            .bind(device, &self.frame, shadow_maps, &self.environment.table);
        self.shade.bind(
            device,
            &FrameBindings {
                models: &self.frame.models.buffer,
                coefficients: self.visibility.coefficients(),
                irradiance: self.visibility.irradiance(),
                table: &self.environment.table,
                environment: &env.view,
                environment_sampler: &self.environment.sampler,
                directions: &self.frame.directions.buffer,
                shadow_maps,
                shadow_sampler: &self.frame.shadow_sampler,
            },
        );
    }

    fn check_targets(&self, targets: &EnvTargets<'_>, size: (u32, u32)) -> Result<(), Error> {
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
        check_target_samples(
            "color",
            targets.color.texture(),
            self.config.color_format,
            usage,
            size,
            self.config.samples,
        )?;
        check_target_samples(
            "depth",
            targets.depth.texture(),
            self.config.depth_format,
            usage,
            size,
            self.config.samples,
        )
    }

    /// Records the prepared frame into `encoder` (never submits). Writes nothing back: what
    /// the next frame reuses was decided by [`prepare`](Self::prepare).
    ///
    /// Errors: no `prepare` before, or targets whose format, size or usage do not match.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &EnvTargets<'_>,
    ) -> Result<(), Error> {
        self.record_inner(encoder, Some(targets), None, &mut ())
    }

    /// Records the prepared frame's shadow maps and visibility, and draws nothing: for an
    /// engine that draws the receivers with its own material shaders through the
    /// [material module](super::material) ([`material_bind_group`](Self::material_bind_group)),
    /// after this in the same encoder or a later submission. The plan's `Diffuse`, `Glossy`
    /// and `BruteForce` entries then say what [`record`](Self::record) would have drawn.
    ///
    /// Errors: no `prepare` before.
    pub fn record_visibility(&self, encoder: &mut wgpu::CommandEncoder) -> Result<(), Error> {
        self.record_inner(encoder, None, None, &mut ())
    }

    /// [`record`](Self::record) with timestamp queries around each pass: scopes
    /// "shadow k" (one per map), "visibility" and "shade". The same signature as
    /// [`VolumetricShadowPass::record_timed`](crate::VolumetricShadowPass::record_timed).
    pub fn record_timed(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &EnvTargets<'_>,
        timer: &mut GpuTimer,
    ) -> Result<(), Error> {
        self.record_inner(encoder, Some(targets), Some(timer), &mut ())
    }

    /// [`record`](Self::record), with one `wgpu-profiler` scope per stage (`ShadowMaps`,
    /// `Atlas`, `Visibility`, `Shade`) opened on the encoder; the same signature as
    /// [`VolumetricShadowPass::record_profiled`](crate::VolumetricShadowPass::record_profiled).
    #[cfg(feature = "wgpu-profiler")]
    pub fn record_profiled(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: &EnvTargets<'_>,
        profiler: &wgpu_profiler::GpuProfiler,
    ) -> Result<(), Error> {
        let mut scopes = crate::gpu::profiler::ProfilerScopes::new(profiler);
        let r = self.record_inner(encoder, Some(targets), None, &mut scopes);
        scopes.close(encoder);
        r
    }

    /// Records the prepared frame; `targets: None` records no shading.
    fn record_inner(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        targets: Option<&EnvTargets<'_>>,
        mut timer: Option<&mut GpuTimer>,
        scopes: &mut dyn StageScopes,
    ) -> Result<(), Error> {
        let r = self
            .prepared
            .as_ref()
            .ok_or_else(|| invalid("record", "call prepare first"))?;
        if let Some(targets) = targets {
            self.check_targets(targets, r.size)?;
        }
        scopes.begin(encoder, "ShadowMaps");
        self.shadow_maps
            .encode(encoder, &mut timer, r.shadow_key, &r.shadow, &self.meshes)?;
        scopes.end(encoder);
        scopes.begin(encoder, "Atlas");
        for d in &r.visibility {
            if let Some(instance) = d.atlas_instance {
                self.atlas.encode(encoder, &self.meshes[d.mesh], instance)?;
            }
        }
        scopes.end(encoder);
        scopes.begin(encoder, "Visibility");
        self.visibility.encode(
            encoder,
            &mut timer,
            self.config.bands,
            &r.visibility,
            &self.meshes,
            |i| self.atlas.texel_group(i),
        )?;
        scopes.end(encoder);
        let Some(targets) = targets else {
            return Ok(());
        };
        scopes.begin(encoder, "Shade");
        let shaded = self.shade.encode(
            encoder,
            &mut timer,
            targets,
            &r.draws,
            &self.meshes,
            r.depth,
        );
        scopes.end(encoder);
        shaded
    }

    /// The UV-atlas targets (world position with w = 1 where covered, world normal;
    /// `Rgba32Float`) of receiving instance `instance`, once its texel visibility has run.
    pub fn atlas_textures(&self, instance: usize) -> Option<(&wgpu::Texture, &wgpu::Texture)> {
        self.atlas.textures(instance)
    }

    /// The plan of the last `prepare`.
    pub fn plan(&self) -> Option<&EnvShadowPlan> {
        self.prepared.as_ref().map(|r| &r.plan)
    }

    /// The visibility coefficients buffer (f32, `bands²` per vertex of each receiver that ran
    /// visibility, in instance order), for tests and tools.
    pub fn coefficients_buffer(&self) -> &wgpu::Buffer {
        self.visibility.coefficients()
    }

    /// The stored irradiance (`vec4<f32>` per vertex or texel at coefficient offset / L²:
    /// Σ v_i·T_i(n) and V_SH(ω̄); see [`cpu::stored_irradiance`]).
    pub fn irradiance_buffer(&self) -> &wgpu::Buffer {
        self.visibility.irradiance()
    }

    /// The bind group layout of the material module ([`super::material_wgsl`]): what an
    /// engine puts at the group index it chose in its own pipeline layout. The layout is made
    /// once by [`new`](Self::new) and never changes.
    pub fn material_bind_group_layout(&self) -> &wgpu::BindGroupLayout {
        self.shade.material_layout()
    }

    /// The material module's bind group for the last prepared frame: the frame's camera and
    /// sun, the receivers' visibility and stored irradiance, the lighting table, the
    /// environment and the shadow maps. `None` before the first [`prepare`](Self::prepare).
    ///
    /// **Fetch it after every `prepare`**: a frame that grows a buffer (more receivers, more
    /// instances) or a new environment replaces the group. An engine's draws read it after
    /// this pass's [`record`](Self::record) in the same submission (the visibility they read
    /// is computed there), with the frame's instance indices.
    pub fn material_bind_group(&self) -> Option<&wgpu::BindGroup> {
        self.shade.material_group()
    }

    /// The material module ([`super::material_wgsl`]) for this pass's band count, its
    /// bindings in group `group`: WGSL to put before an engine's own material shader.
    ///
    /// Errors: `group` beyond the device's bind groups (more than 7).
    pub fn material_wgsl(&self, group: u32) -> Result<String, Error> {
        super::material_wgsl(group, self.config.bands)
    }

    /// The lighting table buffer (`vec4<f32>` per coefficient; see [`cpu::lighting_table`]).
    pub fn lighting_table_buffer(&self) -> &wgpu::Buffer {
        &self.environment.table
    }
}
