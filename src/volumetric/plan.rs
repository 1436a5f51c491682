//! What a frame will record, and why: the plan types that `VolumetricShadowPass::prepare`
//! returns, and [`decide`], the pure function (no GPU) that makes every run, reuse and skip
//! decision, with its reason, from the frame, the pass's configuration and meshes, and what the
//! pass remembers of the frames it prepared before ([`PlanCache`]).

use super::geometry::{FrameGeometry, LIGHT_VOLUME_COOKIE_NODES, SunMap, spot_misses_view};
use super::uniforms::LightKind;
use super::volumes::{EdgeAdjacency, VolumeGeometry, segment_blocked};
use super::{
    HybridEdges, Light, LightFrame, MeshId, Method, ShadowFilter, Upsample, VolumetricQuality,
    VolumetricShadowConfig,
};
pub use crate::plan::Decision;
use crate::scene::{Mesh, box_corners};
use glam::Vec3;
use std::fmt;

/// A stage of the volumetric pass, in recording order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// Once per frame, not per light: with `config.depth_samples` > 1, sample 0 of the engine's
    /// multisampled depth copied into a single-sample texture that the later stages read. Each
    /// light's plan ([`LightPlan`]) skips it; the frame's plan says whether it runs.
    DepthSample,
    /// The light's shadow map (a cube for point lights, one face for spotlights, one
    /// orthographic face for directional lights), rendered from the occluders.
    ShadowMap,
    /// The variance-shadow-map moments, from the shadow map.
    Moments,
    /// Shadow-volume polygons (CPU) rasterised into nearest and farthest crossing depths.
    ShadowVolumes,
    /// The per-frame F′(γ, x) table (never for a directional light, whose airlight is closed
    /// form).
    FPrimeTable,
    /// [`Method::LightVolume`]: the light volume displaced from the shadow map and rasterised
    /// into signed F′ sums (the scattering stage then only resolves them).
    LightVolume,
    /// Scattering at the reduced resolution: analytic, hybrid march or brute-force march.
    Scattering,
    /// The depth-aware upsampling filter (part of the composite draw).
    Upsample,
    /// The full-resolution draw that adds in-scattering and applies e^(−β·t) to the colour.
    Composite,
}

impl Stage {
    /// Every stage, in recording order.
    pub const ALL: [Stage; 9] = [
        Stage::DepthSample,
        Stage::ShadowMap,
        Stage::Moments,
        Stage::ShadowVolumes,
        Stage::FPrimeTable,
        Stage::LightVolume,
        Stage::Scattering,
        Stage::Upsample,
        Stage::Composite,
    ];
}

/// How the scattering stage integrates each ray.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScatteringKind {
    /// No in-scattering is computed.
    None,
    /// Every ray is lit end to end: F′(t_end) − F′(0) (a directional light's closed form
    /// E/(4π)·(1 − e^(−β·t_end))).
    Analytic,
    /// Analytic outside the shadow-volume crossings, marched with `steps` steps between them.
    Hybrid {
        /// Steps between the nearest and farthest crossing.
        steps: u32,
    },
    /// The whole ray marched with `steps` steps (the baseline).
    BruteForce {
        /// Steps over the whole ray.
        steps: u32,
    },
    /// Exact: the light volume's signed F′ sums ([`Method::LightVolume`]), no march.
    LightVolume,
}

/// One stage's decision and the reason for it.
#[derive(Clone, Debug, PartialEq)]
pub struct StagePlan {
    /// The stage.
    pub stage: Stage,
    /// Run, reuse or skip.
    pub decision: Decision,
    /// Why, in words a user can act on.
    pub reason: String,
}

/// What `prepare` decided for a frame: which stages run and why the others do not.
///
/// Plain data: print it (`Display`), or assert it in tests.
#[derive(Clone, Debug, PartialEq)]
pub struct VolumetricPlan {
    /// One entry per [`Stage`], in recording order.
    pub stages: Vec<StagePlan>,
    /// How each ray is integrated.
    pub scattering: ScatteringKind,
    /// The resolution scattering is computed at.
    pub scattering_size: (u32, u32),
    /// Whether the eye is in the shadow of an occluder (hybrid only). Informational: each ray
    /// reads the light's visibility of the stretch before its first crossing once, at the
    /// stretch's midpoint, so the eye in shadow costs what any other view costs.
    pub eye_in_shadow: bool,
    /// Shadow-volume triangles rasterised (hybrid only; with several lights, their sum).
    pub volume_triangles: usize,
    /// One entry per light of the frame, in the order of [`VolumetricFrame::lights`]
    /// (empty when the frame has no light). With one light, the fields above are exactly its
    /// plan; with several, they summarise the frame: a stage runs when any light runs it
    /// ([`VolumetricPlan::stages`] says which), [`scattering`](Self::scattering) is that of
    /// the first light that scatters, the eye is in shadow when it is in any light's shadow.
    ///
    /// [`VolumetricFrame::lights`]: super::VolumetricFrame::lights
    pub lights: Vec<LightPlan>,
}

/// One light's share of a [`VolumetricPlan`]: its stages, what it scatters, and whether it was
/// left out.
#[derive(Clone, Debug, PartialEq)]
pub struct LightPlan {
    /// The light's index in the frame's lights (and its slot in the pass).
    pub light: usize,
    /// Why the light is left out of the frame, when it is: its intensity is 0, a spotlight's
    /// frustum misses the view, or its largest possible contribution to any visible pixel is
    /// at or below `config.min_radiance`. A light left out records nothing of its own (its
    /// composite too is skipped, unless it is the frame's only attenuation).
    pub left_out: Option<String>,
    /// Whether this light's composite applies the attenuation e^(−β·t): exactly one composite
    /// of a frame does (the first light that scatters, or the first light when none does); the
    /// others only add their in-scattering.
    pub attenuates: bool,
    /// One entry per [`Stage`], in recording order.
    pub stages: Vec<StagePlan>,
    /// How this light's rays are integrated.
    pub scattering: ScatteringKind,
    /// Whether the eye is in the shadow of an occluder from this light (hybrid only).
    pub eye_in_shadow: bool,
    /// This light's shadow-volume triangles (hybrid only).
    pub volume_triangles: usize,
}

impl LightPlan {
    /// The decision for `stage`.
    pub fn decision(&self, stage: Stage) -> Decision {
        self.stages
            .iter()
            .find(|s| s.stage == stage)
            .map_or(Decision::Skip, |s| s.decision)
    }

    /// Whether `stage` records GPU work for this light this frame.
    pub fn runs(&self, stage: Stage) -> bool {
        self.decision(stage) == Decision::Run
    }

    /// The reason given for `stage`.
    pub fn reason(&self, stage: Stage) -> &str {
        self.stages
            .iter()
            .find(|s| s.stage == stage)
            .map_or("", |s| s.reason.as_str())
    }
}

/// What a light's plan says of [`Stage::DepthSample`].
const PER_FRAME: &str = "once per frame, not per light: the frame's plan says whether it runs";

impl VolumetricPlan {
    /// Says in the frame's plan whether [`Stage::DepthSample`] runs: only when something else
    /// records and the depth is multisampled (`samples` > 1).
    pub(crate) fn set_depth_sample(&mut self, samples: u32) {
        let (decision, reason) = if self.records_nothing() {
            (Decision::Skip, "the frame records nothing".to_string())
        } else if samples > 1 {
            (
                Decision::Run,
                format!(
                    "the depth target has {samples} samples: sample 0 copied into a single-sample texture the stages read"
                ),
            )
        } else {
            (
                Decision::Skip,
                "single-sample depth: the stages read the engine's depth in place".to_string(),
            )
        };
        self.set(Stage::DepthSample, decision, reason);
    }

    /// The reason given for `stage`.
    pub fn reason(&self, stage: Stage) -> &str {
        self.stages
            .iter()
            .find(|s| s.stage == stage)
            .map_or("", |s| s.reason.as_str())
    }

    /// The decision for `stage`.
    pub fn decision(&self, stage: Stage) -> Decision {
        self.stages
            .iter()
            .find(|s| s.stage == stage)
            .map_or(Decision::Skip, |s| s.decision)
    }

    /// Whether `stage` records GPU work this frame.
    pub fn runs(&self, stage: Stage) -> bool {
        self.decision(stage) == Decision::Run
    }

    /// Whether the frame records nothing at all.
    pub fn records_nothing(&self) -> bool {
        self.stages.iter().all(|s| s.decision != Decision::Run)
    }

    pub(crate) fn set(&mut self, stage: Stage, decision: Decision, reason: impl Into<String>) {
        if let Some(s) = self.stages.iter_mut().find(|s| s.stage == stage) {
            s.decision = decision;
            s.reason = reason.into();
        }
    }

    pub(crate) fn all_skipped(reason: &str, scattering_size: (u32, u32)) -> VolumetricPlan {
        VolumetricPlan {
            stages: Stage::ALL
                .iter()
                .map(|&stage| StagePlan {
                    stage,
                    decision: Decision::Skip,
                    reason: if stage == Stage::DepthSample {
                        PER_FRAME.to_string()
                    } else {
                        reason.to_string()
                    },
                })
                .collect(),
            scattering: ScatteringKind::None,
            scattering_size,
            eye_in_shadow: false,
            volume_triangles: 0,
            lights: Vec::new(),
        }
    }
}

impl fmt::Display for VolumetricPlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "volumetric plan: {:?} at {}×{}{}",
            self.scattering,
            self.scattering_size.0,
            self.scattering_size.1,
            if self.eye_in_shadow {
                ", the eye in shadow"
            } else {
                ""
            }
        )?;
        for s in &self.stages {
            writeln!(
                f,
                "  {:<14} {:<6} {}",
                format!("{:?}", s.stage),
                format!("{:?}", s.decision),
                s.reason
            )?;
        }
        if self.lights.len() > 1 {
            for l in &self.lights {
                let runs: Vec<String> = l
                    .stages
                    .iter()
                    .filter(|s| s.decision != Decision::Skip)
                    .map(|s| format!("{:?}:{:?}", s.stage, s.decision))
                    .collect();
                writeln!(
                    f,
                    "  light {:<3} {:?}{}{} {}",
                    l.light,
                    l.scattering,
                    if l.attenuates { ", attenuates" } else { "" },
                    l.left_out
                        .as_ref()
                        .map_or(String::new(), |r| format!(", left out: {r}")),
                    runs.join(" ")
                )?;
            }
        }
        Ok(())
    }
}

/// The composite's entry points (`shaders/volumetric/composite.wgsl`): what the plan draws, the
/// key of its pipeline, and which entry point the CPU twin ([`super::cpu::composite`]) mirrors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CompositeMode {
    /// `fs_direct`.
    Direct,
    /// `fs_tent`.
    Tent,
    /// `fs_bilateral`.
    Bilateral,
    /// `fs_attenuate`.
    Attenuate,
}

impl CompositeMode {
    /// The WGSL entry point.
    pub(crate) fn entry_point(self) -> &'static str {
        match self {
            CompositeMode::Direct => "fs_direct",
            CompositeMode::Tent => "fs_tent",
            CompositeMode::Bilateral => "fs_bilateral",
            CompositeMode::Attenuate => "fs_attenuate",
        }
    }
}

/// The CPU side of a mesh inserted into the pass: what [`decide`] needs to build the shadow
/// volumes, to test whether the eye is in shadow and to fit a directional light's map.
pub(crate) enum ShadowCaster {
    /// A mesh the pass holds ([`VolumetricShadowPass::insert_mesh`](super::VolumetricShadowPass::insert_mesh)).
    Owned {
        /// The mesh's edges and the triangles adjacent to each.
        adjacency: EdgeAdjacency,
        /// The mesh.
        mesh: Mesh,
    },
    /// A mesh whose vertices are in the engine's buffer
    /// ([`VolumetricShadowPass::insert_buffer_mesh`](super::VolumetricShadowPass::insert_buffer_mesh)):
    /// the CPU knows only a model-space box that holds every pose.
    Buffer {
        /// Model-space (min, max).
        bounds: (Vec3, Vec3),
    },
}

impl ShadowCaster {
    /// The caster of a mesh the pass holds.
    pub fn owned(mesh: &Mesh) -> ShadowCaster {
        ShadowCaster::Owned {
            adjacency: EdgeAdjacency::new(mesh),
            mesh: mesh.clone(),
        }
    }

    /// Model-space points whose hull holds the mesh: its vertices, or its box's corners
    /// (borrowed, not copied: a directional light's map is fitted to them every frame).
    fn hull_points(&self) -> impl Iterator<Item = Vec3> + '_ {
        let (vertices, corners) = match self {
            ShadowCaster::Owned { mesh, .. } => (mesh.positions(), None),
            ShadowCaster::Buffer { bounds } => (&[][..], Some(box_corners(*bounds))),
        };
        vertices
            .iter()
            .copied()
            .chain(corners.into_iter().flatten())
    }
}

/// What a shadow map was rendered from, bit for bit: the same key, the same shadow map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct ShadowMapKey {
    size: u32,
    light: LightKind,
    position: [u32; 3],
    /// A spotlight's direction, up vector and field of view (a directional light's
    /// direction).
    spot: Option<([u32; 3], [u32; 3], u32)>,
    /// Each occluder's mesh and model matrix.
    occluders: Vec<(MeshId, [u32; 16])>,
}

impl ShadowMapKey {
    /// The key of `frame`'s shadow map at face size `size`.
    fn of(frame: &LightFrame<'_>, size: u32) -> ShadowMapKey {
        let bits3 = |v: glam::Vec3| v.to_array().map(f32::to_bits);
        ShadowMapKey {
            size,
            light: LightKind::of(&frame.light),
            position: bits3(frame.light.position()),
            spot: match frame.light {
                Light::Spot { light, .. } => Some((
                    bits3(light.direction),
                    bits3(light.up),
                    light.fov_deg.to_bits(),
                )),
                Light::Directional(sun) => Some((bits3(sun.direction), [0; 3], 0)),
                Light::Point(_) => None,
            },
            occluders: frame
                .occluders
                .iter()
                .map(|o| (o.mesh, o.transform.to_cols_array().map(f32::to_bits)))
                .collect(),
        }
    }
}

/// What an F′ table was built from, bit for bit: β, the light's distance and the table size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct FPrimeKey {
    beta: u32,
    light_distance: u32,
    size: (u32, u32),
}

/// What the pass remembers of the frames it prepared: what its shadow map and its F′ table
/// hold. Every prepared frame is assumed recorded, so a stage planned to run leaves its key
/// here for the next frame to compare against.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct PlanCache {
    /// The shadow map (and its moments), once a frame has rendered it.
    pub shadow_map: Option<ShadowMapKey>,
    /// The F′ table, once a frame has built it.
    pub f_prime: Option<FPrimeKey>,
    /// The shadow-volume polygons the volume stage holds, once a hybrid frame has uploaded
    /// them: the light and occluders they were built for (a [`ShadowMapKey`] at size 0), and
    /// their counts for the plan.
    pub volumes: Option<(ShadowMapKey, VolumeCounts)>,
    /// Whether the moments hold those of the shadow map in `shadow_map` (a frame ran or reused
    /// the moments stage since that shadow map was rendered).
    pub moments: bool,
    /// What `set_quality` changed since this slot's last prepared frame (for the reasons).
    pub quality: Option<QualityChange>,
}

/// What [`VolumetricShadowPass::set_quality`](super::VolumetricShadowPass::set_quality) changed
/// since a light slot's last prepared frame: the quality then and now.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct QualityChange {
    /// The quality of the slot's last prepared frame.
    pub from: VolumetricQuality,
    /// The quality now.
    pub to: VolumetricQuality,
}

impl QualityChange {
    /// "set_quality: " and those of `fields` that changed (`None` if none did).
    fn note(&self, fields: &[&str]) -> Option<String> {
        let (a, b) = (&self.from, &self.to);
        let changes: Vec<String> = fields
            .iter()
            .filter_map(|&f| match f {
                "shadow_map_size" if a.shadow_map_size != b.shadow_map_size => Some(format!(
                    "shadow map {}² → {}²",
                    a.shadow_map_size, b.shadow_map_size
                )),
                "f_prime_size" if a.f_prime_size != b.f_prime_size => Some(format!(
                    "F′ table {}×{} → {}×{}",
                    a.f_prime_size.0, a.f_prime_size.1, b.f_prime_size.0, b.f_prime_size.1
                )),
                "shadow_filter" if a.shadow_filter != b.shadow_filter => Some(format!(
                    "shadow filter {:?} → {:?}",
                    a.shadow_filter, b.shadow_filter
                )),
                "hybrid_edges" if a.hybrid_edges != b.hybrid_edges => Some(format!(
                    "hybrid edges {:?} → {:?}",
                    a.hybrid_edges, b.hybrid_edges
                )),
                _ => None,
            })
            .collect();
        (!changes.is_empty()).then(|| format!("set_quality: {}", changes.join(", ")))
    }
}

/// The triangle counts of a set of shadow-volume polygons.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct VolumeCounts {
    /// All triangles.
    pub triangles: usize,
    /// Near caps.
    pub caps: usize,
    /// Edge quads.
    pub edge_quads: usize,
    /// Aprons beside them ([`HybridEdges::Aprons`]).
    pub aprons: usize,
}

/// Everything [`decide`] decided for a frame: the public plan, and what the stages need of it.
pub(crate) struct FramePlan {
    /// The plan `prepare` returns.
    pub plan: VolumetricPlan,
    /// The frame's lengths.
    pub geometry: FrameGeometry,
    /// The light's kind.
    pub light: LightKind,
    /// The composite's entry point, when the composite runs.
    pub composite: Option<CompositeMode>,
    /// The hybrid's shadow-volume polygons when they must be built and uploaded; `None` when
    /// the volume stage already holds those of this light and these occluders (or the frame
    /// is not a hybrid frame).
    pub volume: Option<VolumeGeometry>,
    /// What the pass remembers once this frame is prepared.
    pub cache: PlanCache,
    /// Why the light records no scattering, when it does not.
    pub left_out: Option<&'static str>,
    /// Whether the composite applies e^(−β·t) (false: it only adds the in-scattering).
    pub attenuates: bool,
}

/// Decides what `frame` records: each stage's [`Decision`] and reason, the scattering kind,
/// whether the eye is in shadow, and the shadow-volume polygons, given the pass's
/// `config`, its inserted meshes (`casters`, indexed by [`MeshId`]), what it remembers of
/// earlier frames (`cache`) and whether the device has `FLOAT32_BLENDABLE` (`blendable`, which
/// [`Method::Auto`] needs for the light volume). Pure: no GPU, nothing changed. `frame` must be
/// valid.
pub(crate) fn decide(
    frame: &LightFrame<'_>,
    config: &VolumetricShadowConfig,
    casters: &[ShadowCaster],
    cache: &PlanCache,
    blendable: bool,
) -> FramePlan {
    let mut geometry = FrameGeometry::of(frame);
    if let Light::Directional(sun) = frame.light {
        geometry.sun = SunMap::fit(
            sun.direction,
            frame.occluders.iter().flat_map(|o| {
                casters[o.mesh.0 as usize]
                    .hull_points()
                    .map(move |p| o.transform.transform_point3(p))
            }),
        );
    }
    let mut out = FramePlan {
        plan: VolumetricPlan::all_skipped("", geometry.coarse),
        geometry,
        light: LightKind::of(&frame.light),
        composite: None,
        volume: None,
        cache: cache.clone(),
        left_out: None,
        attenuates: true,
    };
    if frame.medium.beta == 0.0 {
        out.plan = VolumetricPlan::all_skipped(
            "β = 0: the medium neither scatters nor attenuates",
            geometry.coarse,
        );
        return out;
    }
    let plan = &mut out.plan;
    if let Some(reason) = nothing_to_scatter(frame, config, &geometry) {
        for stage in [
            Stage::ShadowMap,
            Stage::Moments,
            Stage::ShadowVolumes,
            Stage::FPrimeTable,
            Stage::LightVolume,
            Stage::Scattering,
            Stage::Upsample,
        ] {
            plan.set(stage, Decision::Skip, reason);
        }
        plan.set(
            Stage::Composite,
            Decision::Run,
            format!("{reason}: attenuation e^(−β·t) only"),
        );
        out.composite = Some(CompositeMode::Attenuate);
        out.left_out = Some(reason);
        return out;
    }

    let triangles = frame
        .occluders
        .iter()
        .all(|o| matches!(casters[o.mesh.0 as usize], ShadowCaster::Owned { .. }));
    let (method, why) = frame.method.chosen(&frame.light, blendable, triangles);
    let auto = |text: String| {
        if why.is_empty() {
            text
        } else {
            format!("{text} ({why})")
        }
    };
    let steps = method.steps();
    plan.set(
        Stage::LightVolume,
        Decision::Skip,
        auto(format!("{method:?} does not use the light volume")),
    );
    if frame.occluders.is_empty() {
        plan.scattering = ScatteringKind::Analytic;
        plan.set(Stage::LightVolume, Decision::Skip, "no occluders");
        plan.set(Stage::ShadowMap, Decision::Skip, "no occluders");
        plan.set(Stage::Moments, Decision::Skip, "no occluders");
        plan.set(Stage::ShadowVolumes, Decision::Skip, "no occluders");
        plan.set(
            Stage::Scattering,
            Decision::Run,
            "analytic: no occluders, every ray is lit end to end",
        );
    } else {
        let key = ShadowMapKey::of(frame, config.shadow_map_size);
        // Only the size differs: set_quality's doing.
        let resized = cache.shadow_map.as_ref().is_some_and(|k| {
            k.size != key.size
                && ShadowMapKey {
                    size: key.size,
                    ..k.clone()
                } == key
        });
        let shadow = if cache.shadow_map.as_ref() == Some(&key) {
            plan.set(
                Stage::ShadowMap,
                Decision::Reuse,
                "the light and the occluders did not change",
            );
            Decision::Reuse
        } else {
            let why = cache
                .quality
                .filter(|_| resized)
                .and_then(|q| q.note(&["shadow_map_size"]));
            plan.set(
                Stage::ShadowMap,
                Decision::Run,
                why.map_or("occluders present".to_string(), |w| {
                    format!("{w}: the shadow map reallocated and rendered")
                }),
            );
            Decision::Run
        };
        out.cache.shadow_map = Some(key);
        out.cache.moments = false;
        if method == Method::LightVolume {
            plan.set(
                Stage::Moments,
                Decision::Skip,
                "the light volume reads the shadow map's distances, not moments",
            );
        } else if matches!(config.shadow_filter, ShadowFilter::Vsm { .. }) {
            let (decision, why) = if shadow == Decision::Run {
                (
                    Decision::Run,
                    "variance shadow map: moments of the new shadow map".to_string(),
                )
            } else if cache.moments {
                (
                    Decision::Reuse,
                    "the shadow map, and so its moments, did not change".to_string(),
                )
            } else {
                let why = cache
                    .quality
                    .and_then(|q| q.note(&["shadow_filter"]))
                    .unwrap_or_else(|| "variance shadow map".to_string());
                (
                    Decision::Run,
                    format!("{why}: moments of the kept shadow map, which had none"),
                )
            };
            plan.set(Stage::Moments, decision, why);
            out.cache.moments = true;
        } else {
            plan.set(
                Stage::Moments,
                Decision::Skip,
                "PCF shadow queries need no moments",
            );
        }
        match method {
            Method::LightVolume | Method::Auto { .. } => {
                let n = config.shadow_map_size;
                let faces = if out.light == LightKind::Point {
                    "six cube faces"
                } else {
                    "one face and the frustum's sides"
                };
                plan.scattering = ScatteringKind::LightVolume;
                plan.set(
                    Stage::ShadowVolumes,
                    Decision::Skip,
                    "the light volume replaces the shadow volumes",
                );
                let table = match frame.light {
                    Light::Spot { lit_steps, .. } if out.light == LightKind::TexturedSpot => {
                        let (w, h) = geometry.coarse;
                        let nodes = LIGHT_VOLUME_COOKIE_NODES;
                        let bytes = u64::from(w) * u64::from(h) * u64::from(nodes + 1) * 16;
                        Some(format!(
                            "; first each ray's table of the emission-weighted airlight C along its path through the frustum ({nodes} nodes, {} steps and a cut at every texel-centre line of the texture it crosses; {w}×{h}×{} Rgba32Float, {:.1} MiB), and ±C instead of ±F′",
                            lit_steps.div_ceil(nodes) * nodes,
                            nodes + 1,
                            bytes as f64 / (1024.0 * 1024.0)
                        ))
                    }
                    _ => None,
                };
                plan.set(
                    Stage::LightVolume,
                    Decision::Run,
                    auto(format!(
                        "{faces} of {q}² quads (a vertex per texel centre) displaced to the shadow map's distances (built again when the shadow map or the ray extent changed), tiles outside the view culled and far or planar 16² tiles drawn as fans, ±F′ at every crossing{}", table.as_deref().unwrap_or(""), q = n + 1
                    )),
                );
                plan.set(
                    Stage::Scattering,
                    Decision::Run,
                    if table.is_some() {
                        "light volume: the signed sums of C resolved, exact up to the shadow map's resolution and the table's steps"
                    } else {
                        "light volume: the signed F′ sums resolved, exact up to the shadow map's resolution"
                    },
                );
            }
            Method::BruteForce { .. } => {
                plan.scattering = ScatteringKind::BruteForce { steps };
                plan.set(
                    Stage::ShadowVolumes,
                    Decision::Skip,
                    "brute force marches the whole ray",
                );
                plan.set(
                    Stage::Scattering,
                    Decision::Run,
                    auto(format!("brute force, {steps} steps over the whole ray")),
                );
            }
            Method::Hybrid { .. } => {
                // The polygons depend on the light and the occluders only (they reach
                // infinity), so a frame that changed neither reuses those already uploaded.
                // (Their aprons follow the shadow map's texel: the key's size is the apron's
                // angle, bit for bit.)
                let apron = apron_angle(frame, config);
                let key = ShadowMapKey::of(frame, apron.to_bits());
                let (counts, reused) = match &cache.volumes {
                    Some((k, counts)) if *k == key => (*counts, true),
                    _ => {
                        let volume = shadow_volumes(frame, casters, apron);
                        let counts = VolumeCounts {
                            triangles: volume.triangle_count(),
                            caps: volume.caps,
                            edge_quads: volume.edge_quads,
                            aprons: volume.aprons,
                        };
                        out.volume = Some(volume);
                        (counts, false)
                    }
                };
                out.cache.volumes = Some((key, counts));
                let eye_in_shadow = eye_in_shadow(frame, casters);
                plan.scattering = ScatteringKind::Hybrid { steps };
                if !why.is_empty() {
                    plan.set(Stage::LightVolume, Decision::Skip, why);
                }
                plan.eye_in_shadow = eye_in_shadow;
                plan.volume_triangles = counts.triangles;
                plan.set(
                    Stage::ShadowVolumes,
                    Decision::Run,
                    format!(
                        "{} triangles ({} near caps, {} edge quads to infinity{}){}",
                        counts.triangles,
                        counts.caps,
                        counts.edge_quads,
                        if counts.aprons > 0 {
                            format!(
                                ", {} aprons of {:.2} mrad beside them",
                                counts.aprons,
                                1e3 * apron
                            )
                        } else {
                            String::new()
                        },
                        if reused {
                            ", reused: the light and the occluders did not change".to_string()
                        } else {
                            cache
                                .quality
                                .and_then(|q| q.note(&["hybrid_edges"]))
                                .map_or(String::new(), |n| format!(", {n}"))
                        }
                    ),
                );
                plan.set(
                    Stage::Scattering,
                    Decision::Run,
                    format!(
                        "hybrid, {steps} steps between the shadow-volume crossings in front of \
                         the surface; one visibility lookup before and one after them{}",
                        if eye_in_shadow {
                            " (the eye is in shadow)"
                        } else {
                            ""
                        }
                    ),
                );
            }
        }
    }

    let key = FPrimeKey {
        beta: frame.medium.beta.to_bits(),
        light_distance: geometry.d_light.to_bits(),
        size: config.f_prime_size,
    };
    if out.light == LightKind::Directional {
        // The table, if this slot holds one, is left as it is (and its key with it).
        plan.set(
            Stage::FPrimeTable,
            Decision::Skip,
            "a directional light's airlight is closed form: E/(4π)·(e^(−β·a) − e^(−β·b)) per lit stretch [a, b]",
        );
    } else if cache.f_prime == Some(key) {
        plan.set(
            Stage::FPrimeTable,
            Decision::Reuse,
            "the light distance and β did not change",
        );
    } else {
        // Only the size differs: set_quality's doing.
        let resized = cache.f_prime.is_some_and(|k| {
            k.size != key.size
                && FPrimeKey {
                    size: key.size,
                    ..k
                } == key
        });
        let why = cache
            .quality
            .filter(|_| resized)
            .and_then(|q| q.note(&["f_prime_size"]));
        plan.set(
            Stage::FPrimeTable,
            Decision::Run,
            why.map_or("the light distance or β changed".to_string(), |w| {
                format!("{w}: the table reallocated and built")
            }),
        );
        out.cache.f_prime = Some(key);
    }
    if let Some(why) = cache.quality.and_then(|q| q.note(&["shadow_filter"]))
        && !frame.occluders.is_empty()
        && plan.scattering != ScatteringKind::LightVolume
    {
        let reason = format!(
            "{} ({why}: the march built for the new filter)",
            plan.reason(Stage::Scattering)
        );
        plan.set(Stage::Scattering, Decision::Run, reason);
    }
    out.cache.quality = None;

    let s = geometry.scale;
    out.composite = Some(if s == 1 {
        plan.set(
            Stage::Upsample,
            Decision::Skip,
            "scale 1: scattering is at full resolution",
        );
        CompositeMode::Direct
    } else {
        let (name, mode) = match frame.upsample {
            Upsample::DepthThreshold { .. } => ("depth-threshold tent filter", CompositeMode::Tent),
            Upsample::Bilateral { .. } => ("3×3 bilateral filter", CompositeMode::Bilateral),
        };
        plan.set(Stage::Upsample, Decision::Run, format!("{name}, ×{s}"));
        mode
    });
    plan.set(
        Stage::Composite,
        Decision::Run,
        "in-scattering and attenuation into the colour target",
    );
    out
}

/// Combines the plans of a frame's lights (`plans[k]`: light k's, from [`decide`]) into the
/// frame's: exactly one composite attenuates (the first light that scatters, else light 0's
/// attenuation-only draw), the other scattering lights' composites only add, and the other
/// lights left out record nothing. `no_lights`: `plans` holds one dark placeholder for a frame
/// with no light, whose plan then says so and lists no light.
pub(crate) fn combine(plans: &mut [FramePlan], no_lights: bool) -> VolumetricPlan {
    let scatters = |p: &FramePlan| {
        p.composite
            .is_some_and(|mode| mode != CompositeMode::Attenuate)
    };
    let attenuator = plans
        .iter()
        .position(scatters)
        .or(if plans[0].composite.is_some() {
            Some(0)
        } else {
            None
        });
    for (k, p) in plans.iter_mut().enumerate() {
        p.attenuates = Some(k) == attenuator;
        if p.attenuates || p.composite.is_none() {
            continue;
        }
        let a = attenuator.unwrap_or(0);
        if scatters(p) {
            p.plan.set(
                Stage::Composite,
                Decision::Run,
                format!(
                    "in-scattering added to the colour target (light {a}'s composite attenuates)"
                ),
            );
        } else {
            let reason = p.left_out.unwrap_or("nothing to scatter");
            p.plan.set(
                Stage::Composite,
                Decision::Skip,
                format!("{reason}: left out (light {a}'s composite attenuates)"),
            );
            p.composite = None;
        }
    }
    let lights: Vec<LightPlan> = plans
        .iter()
        .enumerate()
        .map(|(k, p)| LightPlan {
            light: k,
            left_out: p.left_out.map(str::to_string),
            attenuates: p.attenuates,
            stages: p.plan.stages.clone(),
            scattering: p.plan.scattering,
            eye_in_shadow: p.plan.eye_in_shadow,
            volume_triangles: p.plan.volume_triangles,
        })
        .collect();
    let mut plan = if plans.len() == 1 {
        plans[0].plan.clone()
    } else {
        let merged = |stage: Stage| {
            let of = |d: Decision| -> Vec<String> {
                lights
                    .iter()
                    .filter(|l| l.decision(stage) == d)
                    .map(|l| l.light.to_string())
                    .collect()
            };
            let (run, reuse) = (of(Decision::Run), of(Decision::Reuse));
            let first = lights[0].reason(stage);
            if !run.is_empty() {
                let mut reason = format!("light {} run it", run.join(", "));
                if !reuse.is_empty() {
                    reason += &format!("; light {} reuse it", reuse.join(", "));
                }
                (Decision::Run, reason)
            } else if !reuse.is_empty() {
                (
                    Decision::Reuse,
                    format!("light {} reuse it", reuse.join(", ")),
                )
            } else if lights.iter().all(|l| l.reason(stage) == first) {
                (Decision::Skip, first.to_string())
            } else {
                (Decision::Skip, "no light runs it".to_string())
            }
        };
        VolumetricPlan {
            stages: Stage::ALL
                .iter()
                .map(|&stage| {
                    let (decision, reason) = merged(stage);
                    StagePlan {
                        stage,
                        decision,
                        reason,
                    }
                })
                .collect(),
            scattering: lights
                .iter()
                .map(|l| l.scattering)
                .find(|s| *s != ScatteringKind::None)
                .unwrap_or(ScatteringKind::None),
            scattering_size: plans[0].plan.scattering_size,
            eye_in_shadow: lights.iter().any(|l| l.eye_in_shadow),
            volume_triangles: lights.iter().map(|l| l.volume_triangles).sum(),
            lights: Vec::new(),
        }
    };
    if no_lights {
        for s in &mut plan.stages {
            s.reason = if s.stage == Stage::Composite && s.decision == Decision::Run {
                "no lights: attenuation e^(−β·t) only".to_string()
            } else if s.decision == Decision::Skip && plans[0].plan.runs(Stage::Composite) {
                "no lights".to_string()
            } else {
                s.reason.clone()
            };
        }
    } else {
        plan.lights = lights;
    }
    plan
}

/// Why the frame needs no in-scattering at all, if it does not: a dark light, a spotlight
/// that misses the view, or a light whose largest possible contribution to any pixel (the
/// unshadowed airlight of an infinitely long ray that passes as close to the light as any
/// visible ray) is at or below `min_radiance`.
fn nothing_to_scatter(
    frame: &LightFrame<'_>,
    config: &VolumetricShadowConfig,
    geometry: &FrameGeometry,
) -> Option<&'static str> {
    let cam = &frame.camera;
    let intensity = frame.light.intensity();
    if let Light::Directional(_) = frame.light {
        // Parallel light: at most E/(4π)·(1 − e^(−β·∞)) = E/(4π) on any ray.
        let bound = intensity.max_element() / (4.0 * std::f32::consts::PI);
        return if intensity.max_element() == 0.0 {
            Some("the light's intensity is 0")
        } else if bound <= config.min_radiance {
            Some(
                "the light's largest possible contribution to any visible pixel is at or below min_radiance",
            )
        } else {
            None
        };
    }
    let (_, _, forward) = cam.basis();
    let half_diag = (geometry.stretch.recip()).acos();
    let to_light = (frame.light.position() - cam.eye()).normalize_or_zero();
    let gamma_min = (forward.dot(to_light).clamp(-1.0, 1.0).acos() - half_diag).max(0.0);
    let bound = f64::from(intensity.max_element())
        * crate::airlight::airlight(
            f64::from(frame.medium.beta),
            f64::from(geometry.d_light),
            f64::INFINITY,
            f64::from(gamma_min),
        );
    let misses = match frame.light {
        Light::Spot { light, .. } => {
            spot_misses_view(&light, cam, geometry.aspect, geometry.ray_extent())
        }
        Light::Point(_) | Light::Directional(_) => false,
    };
    if intensity.max_element() == 0.0 {
        Some("the light's intensity is 0")
    } else if misses {
        Some("the spotlight's frustum misses the view")
    } else if bound <= f64::from(config.min_radiance) {
        Some(
            "the light's largest possible contribution to any visible pixel is at or below min_radiance",
        )
    } else {
        None
    }
}

/// Texels of the shadow map by which its shadow can reach beyond the exact one, at most: half
/// a texel from rasterising the occluder's edge at texel centres, and the filter's reach (PCF's
/// bilinear ramp: half a texel; the variance moments' 3 × 3 box: one and a half), with half a
/// texel to spare.
fn apron_texels(filter: ShadowFilter) -> f32 {
    match filter {
        ShadowFilter::Pcf => 1.5,
        ShadowFilter::Vsm { .. } => 2.5,
    }
}

/// The angle of the hybrid's aprons ([`VolumeGeometry::add_instance_with_apron`]):
/// [`apron_texels`] times the largest angle a shadow-map texel spans (at a face's centre: 2/N
/// for a cube face, 2·tan(φ/2)/N for a spotlight's).
fn apron_angle(frame: &LightFrame<'_>, config: &VolumetricShadowConfig) -> f32 {
    if config.hybrid_edges == HybridEdges::Clipped {
        return 0.0;
    }
    let half_extent = match frame.light {
        Light::Spot { light, .. } => (0.5 * light.fov_deg.to_radians()).tan(),
        Light::Point(_) | Light::Directional(_) => 1.0,
    };
    apron_texels(config.shadow_filter) * 2.0 * half_extent / config.shadow_map_size as f32
}

/// The shadow-volume polygons of every occluder, extruded to infinity, with aprons of `apron`
/// radians.
fn shadow_volumes(frame: &LightFrame<'_>, casters: &[ShadowCaster], apron: f32) -> VolumeGeometry {
    let mut volume = VolumeGeometry::default();
    for o in frame.occluders {
        // `decide` runs the hybrid only when every occluder is owned.
        if let ShadowCaster::Owned { adjacency, .. } = &casters[o.mesh.0 as usize] {
            volume.add_instance_with_apron(adjacency, &o.transform, frame.light.position(), apron);
        }
    }
    volume
}

/// Whether an occluder blocks the segment from the eye to the light.
fn eye_in_shadow(frame: &LightFrame<'_>, casters: &[ShadowCaster]) -> bool {
    let triangles = frame
        .occluders
        .iter()
        .filter_map(|o| match &casters[o.mesh.0 as usize] {
            ShadowCaster::Owned { mesh, .. } => Some(mesh.world_triangles(&o.transform)),
            ShadowCaster::Buffer { .. } => None,
        })
        .flatten();
    segment_blocked(frame.camera.eye(), frame.light.position(), triangles)
}

#[cfg(test)]
mod tests;
