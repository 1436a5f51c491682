//! What an environment-light frame records, and why: the plan types `EnvShadowPass::prepare`
//! returns, and [`decide`], the pure function (no GPU) that makes every run / reuse / skip
//! decision of a frame, per stage and per object, from the frame and what the pass remembers of
//! the last prepared one ([`PlanCache`]).

use super::cpu::{self, SampledDirection};
use super::{Decision, EnvFrame, EnvMethod, EnvQuality, EnvShadowConfig};
use crate::scene::Material;
use glam::Vec3;

mod moved;
mod types;

pub(crate) use moved::ShadowWork;
use moved::{CasterKey, CasterState, MapsContent, MapsKey, ReceiverState, StaticMaps};
pub use types::{CasterPlan, EnvShadowPlan, EnvStage, ObjectPlan, StagePlan};

/// What [`decide`] knows of one uploaded mesh.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeshFacts {
    /// Model-space bounding box (min, max).
    pub bounds: (Vec3, Vec3),
    /// Whether the mesh is convex (then it cannot shadow itself).
    pub convex: bool,
    /// Its vertex count.
    pub vertex_count: u32,
    /// 0: visibility per vertex; else the side of its UV atlas (visibility per texel).
    pub atlas: u32,
}

impl MeshFacts {
    /// The points its visibility is computed at: vertices, or atlas texels.
    pub fn visibility_points(&self) -> u32 {
        if self.atlas > 0 {
            self.atlas * self.atlas
        } else {
            self.vertex_count
        }
    }
}

/// Everything [`decide`] reads of a frame: the caller's frame (validated) and what the pass
/// holds (meshes, the environment's directions).
#[derive(Clone, Copy, Debug)]
pub(crate) struct FrameInput<'a> {
    /// The caller's frame; every mesh id indexes `meshes`.
    pub frame: &'a EnvFrame<'a>,
    /// The uploaded meshes, by id.
    pub meshes: &'a [MeshFacts],
    /// The environment's directions (empty for a black map).
    pub directions: &'a [SampledDirection],
    /// The environment's generation (bumped by every `set_environment`).
    pub generation: u64,
    /// How long `set_environment`'s CPU lighting table took (for the plan's reason).
    pub lighting_ms: f64,
    /// The pass's configuration.
    pub config: &'a EnvShadowConfig,
    /// What `set_quality` changed since the last prepared frame, if anything.
    pub quality: Option<&'a QualityChange>,
}

/// What [`EnvShadowPass::set_quality`](super::EnvShadowPass::set_quality) changed since the
/// last prepared frame: the quality then and now (for the plan's reasons).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct QualityChange {
    /// The quality of the last prepared frame.
    pub from: EnvQuality,
    /// The quality now.
    pub to: EnvQuality,
}

impl QualityChange {
    /// "set_quality: " and the fields in `fields` that changed (`None` if none did).
    fn note(&self, fields: &[&str]) -> Option<String> {
        let (a, b) = (&self.from, &self.to);
        let changes: Vec<String> = fields
            .iter()
            .filter_map(|&f| match f {
                "directions" if a.directions != b.directions => {
                    Some(format!("N {} → {}", a.directions, b.directions))
                }
                "bands" if a.bands != b.bands => Some(format!("bands {} → {}", a.bands, b.bands)),
                "shadow_map_size" if a.shadow_map_size != b.shadow_map_size => Some(format!(
                    "shadow maps {}² → {}²",
                    a.shadow_map_size, b.shadow_map_size
                )),
                "glossy_samples" if a.glossy_samples != b.glossy_samples => Some(format!(
                    "glossy samples {} → {}",
                    a.glossy_samples, b.glossy_samples
                )),
                "window" if a.window != b.window => {
                    Some(format!("window {:?} → {:?}", a.window, b.window))
                }
                _ => None,
            })
            .collect();
        (!changes.is_empty()).then(|| format!("set_quality: {}", changes.join(", ")))
    }
}

/// What the pass remembers of the last prepared frame. A prepared frame is assumed recorded
/// (and submitted), so these describe what its outputs hold once it has run.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct PlanCache {
    /// The environment generation the last frame saw (0: none yet).
    pub generation: u64,
    /// What the shadow maps hold: their fits and the casters (mesh and transform bits), or
    /// `None` before they first ran.
    pub shadow_key: Option<MapsContent>,
    /// What the static maps hold (see [`moved`]), or `None` before they first ran.
    pub static_maps: Option<StaticMaps>,
    /// The last prepared frame's casters (`None` before the first): a caster unchanged since
    /// then joins the static maps when they are rendered again.
    pub last_casters: Option<Vec<CasterKey>>,
    /// What the visibility coefficients hold, per receiver, or `None` before visibility
    /// first ran.
    pub visibility_key: Option<Vec<ReceiverState>>,
    /// The most coefficient floats any frame needed (the buffer never shrinks, so a frame
    /// needing no more keeps every block).
    pub coefficient_capacity: u64,
}

/// The fragment shader (and pipeline) that draws one receiver.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum ShadeShader {
    /// SH diffuse only (`fs_lambert`).
    Lambert,
    /// SH diffuse and the filtered-importance-sampled Phong lobe (`fs_phong`).
    Phong,
    /// SH diffuse and the filtered-importance-sampled GGX lobe (`fs_ggx`).
    Ggx,
    /// N shadow-mapped directional lights per pixel (`fs_brute`).
    BruteForce,
}

impl ShadeShader {
    /// The shader for a receiver of `material` under `method`.
    pub fn for_material(method: EnvMethod, material: &Material) -> ShadeShader {
        match (method, material) {
            (EnvMethod::BruteForce, _) => ShadeShader::BruteForce,
            (_, Material::Lambert { .. }) => ShadeShader::Lambert,
            (_, Material::Phong { .. }) => ShadeShader::Phong,
            (_, Material::Ggx { .. }) => ShadeShader::Ggx,
        }
    }

    /// Its entry point in `shaders/env/shade.wgsl`.
    pub fn entry_point(self) -> &'static str {
        match self {
            ShadeShader::Lambert => "fs_lambert",
            ShadeShader::Phong => "fs_phong",
            ShadeShader::Ggx => "fs_ggx",
            ShadeShader::BruteForce => "fs_brute",
        }
    }
}

/// One receiver whose SH visibility this frame uses (computed now or kept from before).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct VisibilityJob {
    /// Index into the frame's instances.
    pub instance: usize,
    /// Its mesh id.
    pub mesh: usize,
    /// Where its coefficients start in the coefficient buffer (floats).
    pub offset: u32,
    /// Whether its SH coefficients are projected: always, except for a Lambert receiver
    /// under [`EnvMethod::SunAndSky`], which reads only the radiance-weighted irradiance
    /// (its coefficients stay at V ≡ 1).
    pub sh: bool,
}

/// One receiver's draw.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct DrawJob {
    /// Index into the frame's instances.
    pub instance: usize,
    /// Its mesh id.
    pub mesh: usize,
    /// The shader that draws it.
    pub shader: ShadeShader,
    /// Where its visibility coefficients start (floats); `None`: V ≡ 1.
    pub vis_offset: Option<u32>,
}

/// Everything [`decide`] decided for a frame: the public plan and what the stages act on.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct FramePlan {
    /// The plan `prepare` returns.
    pub plan: EnvShadowPlan,
    /// The casting instances, in frame order.
    pub casters: Vec<usize>,
    /// The corners of the casters' world bounding box (what the shadow maps are fitted to).
    pub caster_corners: Vec<Vec3>,
    /// Whether the shadow maps are rendered this frame.
    pub run_shadow_maps: bool,
    /// What they draw: the static maps, the copy, the casters drawn into the maps.
    pub shadow_work: ShadowWork,
    /// Whether the shadow maps hold casters at all (else V ≡ 1 everywhere).
    pub has_shadows: bool,
    /// The receivers that need visibility, in frame order.
    pub visibility: Vec<VisibilityJob>,
    /// Per entry of `visibility`: whether it is computed this frame (else it is kept).
    pub rerun: Vec<bool>,
    /// Per entry of `visibility`: when it is computed only where changed casters reach, their
    /// bounding spheres (centre, radius); empty: every point (or it is kept).
    pub rerun_where: Vec<Vec<(Vec3, f32)>>,
    /// Whether any visibility is computed this frame.
    pub run_visibility: bool,
    /// The floats of coefficients the receivers in `visibility` need.
    pub coefficient_floats: u64,
    /// Every receiver's draw, in frame order.
    pub draws: Vec<DrawJob>,
    /// [`EnvMethod::SunAndSky`]: the map's sun, shadowed per pixel by its representatives'
    /// maps (`None` under the other methods, or when the map has no compact bright cluster).
    pub sun: Option<cpu::SunCluster>,
    /// What the pass remembers once this frame has been recorded.
    pub next: PlanCache,
}

/// Decides a frame: per stage and per receiving object, run, reuse or skip, and why.
///
/// - **Directions** and the **lighting table** are computed by `set_environment`: they "run"
///   on the first frame of a new environment and are reused after (the table is skipped by
///   brute force, the directions by a black map).
/// - The **shadow maps** run when the environment, the map size or any caster (its mesh or
///   transform) changed since they last ran (`cache.shadow_key`); they are skipped when the
///   map is black or nothing casts.
/// - A receiver needs **visibility** when another caster's shadow can reach it in a sampled
///   direction ([`cpu::caster_reaches`] on bounding spheres) or it casts and is not convex.
///   Visibility runs when the shadow maps run or the receivers that need it changed since it
///   last ran (`cache.visibility_key`), and is reused otherwise.
/// - The **draws** pick their shader from the method and the material. Under
///   [`EnvMethod::SunAndSky`] the map's **sun** ([`cpu::find_sun`]: the compact cluster of
///   the densest sampled directions, if the map has one) is shadowed per pixel by at most
///   [`cpu::sun::SUN_LIGHTS`] of its directions' maps, and the stored irradiance (by
///   radiance, [`cpu::radiance_weighted_irradiance`]) holds the rest.
///
/// Pure: no GPU, and `cache` is only read; the cache after this frame is
/// [`FramePlan::next`]. (Resources a stage reallocates cannot hold stale outputs the plan
/// would reuse: the shadow-map array is reallocated only for a new direction count, which is a
/// new key, and the coefficient buffer only grows for receivers that are not the cached ones.)
pub(crate) fn decide(input: &FrameInput<'_>, cache: &PlanCache) -> FramePlan {
    use Decision::{Reuse, Run, Skip};
    use EnvStage as Stage;
    let frame = input.frame;
    let quality = input.quality;
    let directions = input.directions;
    let generation = input.generation;
    let n = directions.len() as u32;
    let bands = input.config.bands;
    let b2 = bands * bands;
    let size = input.config.shadow_map_size;
    let brute = frame.method == EnvMethod::BruteForce;
    let mesh = |i: usize| &input.meshes[frame.instances[i].mesh.0 as usize];

    let spheres: Vec<(Vec3, f32, [Vec3; 8])> = (0..frame.instances.len())
        .map(|i| cpu::bounding_sphere(mesh(i).bounds, &frame.instances[i].transform))
        .collect();
    let casters: Vec<usize> = (0..frame.instances.len())
        .filter(|&i| frame.instances[i].casts)
        .collect();
    // A caster's shadow is its caster mesh's (a proxy's bounds may differ from its mesh's).
    let cast_spheres: Vec<(Vec3, f32, [Vec3; 8])> = (0..frame.instances.len())
        .map(|i| {
            let inst = &frame.instances[i];
            match inst.shadow_mesh {
                Some(proxy) => {
                    cpu::bounding_sphere(input.meshes[proxy.0 as usize].bounds, &inst.transform)
                }
                None => spheres[i],
            }
        })
        .collect();
    let caster_corners: Vec<Vec3> = casters.iter().flat_map(|&i| cast_spheres[i].2).collect();

    let mut plan = EnvShadowPlan::new(n, bands);
    let new_map = generation != cache.generation;
    if n == 0 {
        plan.set(
            Stage::Directions,
            Skip,
            "the map is black: no directions, every receiver is black",
        );
    } else if new_map {
        plan.set(
            Stage::Directions,
            Run,
            format!("{n} directions drawn by set_environment for the new map"),
        );
    } else if let Some(why) = quality.and_then(|q| q.note(&["directions"])) {
        plan.set(
            Stage::Directions,
            Run,
            format!("{n} directions drawn again from the map ({why})"),
        );
    } else {
        plan.set(Stage::Directions, Reuse, "the map has not changed");
    }
    if brute {
        plan.set(
            Stage::LightingTable,
            Skip,
            "brute force lights every pixel from the N directions",
        );
    } else if let (false, Some(why)) = (new_map, quality.and_then(|q| q.note(&["bands"]))) {
        plan.set(
            Stage::LightingTable,
            Run,
            format!(
                "{why} (computed on the CPU by set_quality in {:.1} ms)",
                input.lighting_ms
            ),
        );
    } else if !new_map {
        plan.set(Stage::LightingTable, Reuse, "the map has not changed");
    } else {
        plan.set(
            Stage::LightingTable,
            Run,
            format!(
                "new map (computed on the CPU by set_environment in {:.1} ms)",
                input.lighting_ms
            ),
        );
    }

    // The shadow maps, fitted to the casters' world bounding box.
    let (bound_corners, bound) = moved::fit_bound(&caster_corners);
    let maps = MapsKey {
        generation,
        size,
        directions: n,
        bound,
    };
    let caster_keys: Vec<CasterKey> = casters
        .iter()
        .map(|&i| CasterKey::of(i, &frame.instances[i]))
        .collect();
    let caster_states: Vec<CasterState> = casters
        .iter()
        .zip(&caster_keys)
        .map(|(&i, &key)| CasterState {
            key,
            center: cast_spheres[i].0,
            radius: cast_spheres[i].1,
        })
        .collect();
    let has_shadows = n > 0 && !casters.is_empty();
    let (shadow_work, shadow_key, static_maps) = if n == 0 {
        plan.set(Stage::ShadowMaps, Skip, "the map is black");
        let keep = (cache.shadow_key.clone(), cache.static_maps.clone());
        (ShadowWork::default(), keep.0, keep.1)
    } else if casters.is_empty() {
        plan.set(Stage::ShadowMaps, Skip, "no instance casts: V ≡ 1");
        let keep = (cache.shadow_key.clone(), cache.static_maps.clone());
        (ShadowWork::default(), keep.0, keep.1)
    } else {
        moved::decide_shadows(&mut plan, &caster_keys, maps, cache)
    };
    let run_shadow_maps = shadow_work.runs();
    if let (true, Some(why)) = (
        run_shadow_maps,
        quality.and_then(|q| q.note(&["directions", "shadow_map_size"])),
    ) && let Some(s) = plan
        .stages
        .iter_mut()
        .find(|s| s.stage == Stage::ShadowMaps)
    {
        s.reason = format!("{} — {why}", s.reason);
    }
    // A quality change that makes every coefficient stale (their count or their window).
    let stale = quality.and_then(|q| q.note(&["bands", "window"]));

    // Which receivers need visibility.
    let mut needs = Vec::new();
    for (i, inst) in frame.instances.iter().enumerate() {
        if !inst.receives {
            continue;
        }
        let (decision, reason) = if brute {
            (Skip, "brute force tests the maps per pixel".to_string())
        } else if !has_shadows {
            (Skip, "no shadow maps: V ≡ 1".to_string())
        } else {
            let m = mesh(i);
            // Its own shadow is its caster mesh's: convex only if both are.
            let convex = m.convex
                && inst
                    .shadow_mesh
                    .is_none_or(|p| input.meshes[p.0 as usize].convex);
            let own = inst.casts && !convex;
            let other = casters.iter().any(|&c| {
                c != i
                    && directions.iter().any(|d| {
                        cpu::caster_reaches(
                            (spheres[i].0, spheres[i].1),
                            (cast_spheres[c].0, cast_spheres[c].1),
                            d.dir,
                        )
                    })
            });
            if own || other {
                needs.push(i);
                let per = match m.atlas {
                    0 => "per vertex".to_string(),
                    a => format!("per texel of a {a}² atlas"),
                };
                let why = if other {
                    "other casters reach it"
                } else {
                    "it can shadow itself (not convex)"
                };
                (Run, format!("{why}, {per}"))
            } else {
                (
                    Skip,
                    if inst.casts && convex {
                        "convex, and no other caster reaches it in any sampled direction: V ≡ 1"
                    } else {
                        "no caster reaches it in any sampled direction: V ≡ 1"
                    }
                    .to_string(),
                )
            }
        };
        plan.objects.push(ObjectPlan {
            instance: i,
            visibility: decision,
            reason,
        });
    }

    // Their coefficients, one block after the other; a block is kept when no changed caster
    // can reach its receiver.
    let mut visibility = Vec::new();
    let mut total = 0u64;
    for &i in &needs {
        let inst = &frame.instances[i];
        visibility.push(VisibilityJob {
            instance: i,
            mesh: inst.mesh.0 as usize,
            offset: total as u32,
            sh: frame.method != EnvMethod::SunAndSky
                || !matches!(inst.material.brdf, crate::scene::Material::Lambert { .. }),
        });
        total += u64::from(mesh(i).visibility_points()) * u64::from(b2);
    }
    for job in visibility.iter().filter(|j| !j.sh) {
        if let Some(o) = plan.objects.iter_mut().find(|o| o.instance == job.instance) {
            o.reason
                .push_str("; radiance only (a Lambert receiver reads no SH coefficients)");
        }
    }
    let grows = total > cache.coefficient_capacity;
    let mut rerun = Vec::new();
    let mut rerun_where = Vec::new();
    let mut receivers = Vec::new();
    for job in &visibility {
        let i = job.instance;
        let now = ReceiverState {
            instance: i,
            mesh: frame.instances[i].mesh.0,
            transform: moved::transform_bits(&frame.instances[i].transform),
            offset: job.offset,
            maps,
            casters: caster_states.clone(),
            radiance_weighted: frame.method == EnvMethod::SunAndSky,
            sh: job.sh,
        };
        let held = cache
            .visibility_key
            .as_ref()
            .filter(|_| stale.is_none())
            .and_then(|held| held.iter().find(|r| r.instance == i));
        let kept =
            moved::keeps_visibility(held, &now, (spheres[i].0, spheres[i].1), directions, grows);
        let o = plan
            .objects
            .iter_mut()
            .find(|o| o.instance == i)
            .expect("every receiver has an object plan");
        match kept {
            Ok((held, why)) => {
                o.visibility = Reuse;
                o.reason = format!("{why} ({})", o.reason);
                receivers.push(held.clone());
                rerun.push(false);
                rerun_where.push(Vec::new());
            }
            Err(what) => {
                let (spheres, why) = match what {
                    moved::Recompute::All(why) => (Vec::new(), stale.clone().unwrap_or(why)),
                    moved::Recompute::Where(spheres, why) => (spheres, why),
                };
                o.reason = format!("{}; computed: {why}", o.reason);
                receivers.push(now);
                rerun.push(true);
                rerun_where.push(spheres);
                continue;
            }
        }
    }
    let run_visibility = rerun.contains(&true);
    let partly = rerun_where.iter().filter(|w| !w.is_empty()).count();
    let points = |run: bool| -> u64 {
        visibility
            .iter()
            .zip(&rerun)
            .filter(|(_, r)| **r == run)
            .map(|(j, _)| u64::from(input.meshes[j.mesh].visibility_points()))
            .sum()
    };
    if needs.is_empty() {
        plan.set(
            Stage::Visibility,
            Skip,
            if brute {
                "brute force"
            } else {
                "no receiver needs visibility"
            },
        );
    } else if !run_visibility {
        plan.set(
            Stage::Visibility,
            Reuse,
            "shadow maps and receivers unchanged (or out of reach of what changed)",
        );
    } else {
        let ran = rerun.iter().filter(|r| **r).count();
        plan.set(
            Stage::Visibility,
            Run,
            format!(
                "{ran} of {} receivers ({partly} of them only at the points a changed caster reaches), at most {} of {} points{}",
                needs.len(),
                points(true),
                points(true) + points(false),
                quality
                    .and_then(|q| q.note(&["directions", "bands", "shadow_map_size", "window"]))
                    .map_or(String::new(), |why| format!(" — {why}"))
            ),
        );
    }

    // The draws.
    let sun = if frame.method == EnvMethod::SunAndSky {
        cpu::find_sun(directions)
    } else {
        None
    };
    let mut draws = Vec::new();
    let (mut lambert, mut glossy) = (0, 0);
    for (i, inst) in frame.instances.iter().enumerate() {
        if !inst.receives {
            continue;
        }
        let shader = ShadeShader::for_material(frame.method, &inst.material.brdf);
        match shader {
            ShadeShader::Lambert => lambert += 1,
            ShadeShader::Phong | ShadeShader::Ggx => glossy += 1,
            ShadeShader::BruteForce => {}
        }
        let vis_offset = if brute {
            None
        } else {
            visibility
                .iter()
                .find(|j| j.instance == i)
                .map(|j| j.offset)
        };
        draws.push(DrawJob {
            instance: i,
            mesh: inst.mesh.0 as usize,
            shader,
            vis_offset,
        });
    }
    if brute {
        plan.set(
            Stage::BruteForce,
            if draws.is_empty() { Skip } else { Run },
            format!("{} receivers × {n} maps per pixel", draws.len()),
        );
        plan.set(Stage::Diffuse, Skip, "brute force");
        plan.set(Stage::Glossy, Skip, "brute force");
    } else {
        plan.set(Stage::BruteForce, Skip, "SH visibility");
        let with_sun = match (&sun, frame.method) {
            (Some(s), _) => format!(
                "; the sun: {} of its {} directions' maps per pixel",
                s.lights.len(),
                s.members.len()
            ),
            (None, EnvMethod::SunAndSky) => "; the map has no compact sun".to_string(),
            _ => String::new(),
        };
        if lambert > 0 {
            plan.set(
                Stage::Diffuse,
                Run,
                format!("{lambert} Lambert receivers{with_sun}"),
            );
        } else {
            plan.set(Stage::Diffuse, Skip, "no Lambert receivers");
        }
        if glossy > 0 {
            plan.set(
                Stage::Glossy,
                Run,
                format!(
                    "{glossy} Phong/GGX receivers, {} samples each{with_sun}{}",
                    input.config.glossy_samples,
                    quality
                        .and_then(|q| q.note(&["glossy_samples"]))
                        .map_or(String::new(), |why| format!(" — {why}"))
                ),
            );
        } else {
            plan.set(
                Stage::Glossy,
                Skip,
                "diffuse-only scene: no glossy pipeline",
            );
        }
    }

    let next = PlanCache {
        generation,
        shadow_key,
        static_maps,
        last_casters: if n > 0 {
            Some(caster_keys)
        } else {
            cache.last_casters.clone()
        },
        visibility_key: if needs.is_empty() {
            cache.visibility_key.clone()
        } else {
            Some(receivers)
        },
        coefficient_capacity: cache.coefficient_capacity.max(total),
    };
    FramePlan {
        plan,
        casters,
        caster_corners: bound_corners.to_vec(),
        run_shadow_maps,
        shadow_work,
        has_shadows,
        visibility,
        rerun,
        rerun_where,
        run_visibility,
        coefficient_floats: total,
        draws,
        sun,
        next,
    }
}

#[cfg(test)]
mod tests;
