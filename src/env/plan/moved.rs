//! Paying for what moved: which casters' depth is kept in the static maps and which are drawn
//! over a copy of them, and which receivers' visibility a changed caster can reach (the others
//! keep their coefficients). Pure, like the rest of [`super::decide`].
//!
//! The shadow maps are fitted to the world bounding box of all casters ([`MapsKey`]), so a
//! caster moving inside that box changes no fit. A caster is *static* while it is what the
//! static maps were rendered with; when a static caster moves (or leaves, or the fit changes),
//! the static maps are rendered again from the casters that did not change since the last
//! frame, and every other caster is drawn each frame over a copy of them. Depth is combined by
//! the depth test (the nearer wins), so the maps hold, texel for texel, what one pass over every
//! caster would write.

use super::{CasterPlan, Decision, EnvShadowPlan, EnvStage, PlanCache};
use crate::env::EnvInstance;
use crate::env::cpu::{self, SampledDirection};
use glam::{Mat4, Vec3};

/// One caster as the maps hold it: its instance, mesh and transform (bit for bit).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct CasterKey {
    /// Index into the frame's instances.
    pub instance: u32,
    /// The mesh drawn into the maps ([`EnvInstance::caster_mesh`]).
    pub mesh: u32,
    /// Its transform's sixteen floats, bit for bit.
    pub transform: [u32; 16],
}

impl CasterKey {
    /// The key of instance `index`.
    pub fn of(index: usize, instance: &EnvInstance) -> CasterKey {
        CasterKey {
            instance: index as u32,
            mesh: instance.caster_mesh().0,
            transform: transform_bits(&instance.transform),
        }
    }
}

/// A caster and its world bounding sphere (what a receiver's reuse test reads of it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct CasterState {
    /// The caster.
    pub key: CasterKey,
    /// Its bounding sphere's centre.
    pub center: Vec3,
    /// Its bounding sphere's radius.
    pub radius: f32,
}

/// What every map's fit depends on: the environment, the map size, N and the casters' world
/// bounding box (its six floats' bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct MapsKey {
    /// The environment's generation.
    pub generation: u64,
    /// The map side.
    pub size: u32,
    /// N.
    pub directions: u32,
    /// The bounding box (min, max) the maps are fitted to.
    pub bound: [u32; 6],
}

/// What a map array holds: its fits and its casters.
pub(crate) type MapsContent = (MapsKey, Vec<CasterKey>);

/// What the static maps hold.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct StaticMaps {
    /// The fits they were rendered with.
    pub maps: MapsKey,
    /// Their casters.
    pub casters: Vec<CasterKey>,
    /// True: they are in the static array; false: they were drawn straight into the maps (no
    /// caster was dynamic then), so the maps hold them only until a caster changes.
    pub separate: bool,
}

/// What a receiver's coefficients hold: computed where and under which casters.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct ReceiverState {
    /// Index into the frame's instances.
    pub instance: usize,
    /// Its mesh id.
    pub mesh: u32,
    /// Its transform's bits.
    pub transform: [u32; 16],
    /// Where its coefficients start (floats).
    pub offset: u32,
    /// The fits of the maps it was computed from.
    pub maps: MapsKey,
    /// The casters those maps held.
    pub casters: Vec<CasterState>,
    /// Whether its stored irradiance is the radiance-weighted one
    /// ([`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky)) or the paper's Σ v_i·T_i(n).
    pub radiance_weighted: bool,
    /// Whether its SH coefficients were projected ([`VisibilityJob::sh`](super::VisibilityJob::sh)).
    pub sh: bool,
}

/// What the shadow-map stage draws this frame (instance indices).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct ShadowWork {
    /// Drawn into the static array (cleared first); empty: the static array is kept.
    pub bake_static: Vec<usize>,
    /// Whether the static array is copied into the maps before `draw`.
    pub copy_static: bool,
    /// Drawn into the maps: over the copy, or into cleared maps.
    pub draw: Vec<usize>,
}

impl ShadowWork {
    /// Whether the stage records anything.
    pub fn runs(&self) -> bool {
        !self.bake_static.is_empty() || self.copy_static || !self.draw.is_empty()
    }
}

/// The shadow-map decisions of a frame with casters `casters` (frame order) under fits `maps`,
/// written into `plan` (the stage, `static_maps` and one [`CasterPlan`] per caster).
/// Returns the work and what the maps and the static maps hold once it has run.
pub(crate) fn decide_shadows(
    plan: &mut EnvShadowPlan,
    casters: &[CasterKey],
    maps: MapsKey,
    cache: &PlanCache,
) -> (ShadowWork, Option<MapsContent>, Option<StaticMaps>) {
    use Decision::{Reuse, Run, Skip};
    let n = maps.directions;
    let size = maps.size;
    let full = (maps, casters.to_vec());
    let entry = |k: &CasterKey, depth: Decision, reason: &str| CasterPlan {
        instance: k.instance as usize,
        depth,
        reason: reason.to_string(),
    };
    if cache.shadow_key.as_ref() == Some(&full) {
        plan.set(EnvStage::ShadowMaps, Reuse, "casters and map unchanged");
        plan.casters = casters
            .iter()
            .map(|k| entry(k, Reuse, "unchanged: its depth is kept"))
            .collect();
        return (
            ShadowWork::default(),
            cache.shadow_key.clone(),
            cache.static_maps.clone(),
        );
    }
    let kept = cache
        .static_maps
        .as_ref()
        .filter(|s| s.separate && s.maps == maps && s.casters.iter().all(|c| casters.contains(c)));
    let index = |k: &CasterKey| k.instance as usize;
    if let Some(s) = kept {
        // The static maps are valid: copy them and draw the rest over them.
        let dynamic: Vec<CasterKey> = casters
            .iter()
            .filter(|c| !s.casters.contains(c))
            .copied()
            .collect();
        let copy = !s.casters.is_empty();
        plan.static_maps = if copy { Reuse } else { Skip };
        plan.set(
            EnvStage::ShadowMaps,
            Run,
            format!(
                "{n} maps of {size}²: {} static casters kept{}, {} moving drawn over them",
                s.casters.len(),
                if copy { " (copied)" } else { "" },
                dynamic.len()
            ),
        );
        plan.casters = casters
            .iter()
            .map(|k| {
                if s.casters.contains(k) {
                    entry(k, Reuse, "static: kept in the static maps")
                } else {
                    entry(k, Run, "moving: drawn over the static maps")
                }
            })
            .collect();
        let work = ShadowWork {
            bake_static: Vec::new(),
            copy_static: copy,
            draw: dynamic.iter().map(index).collect(),
        };
        return (work, Some(full), cache.static_maps.clone());
    }
    // Render the static maps again, from the casters unchanged since the last frame (all of
    // them on a first frame).
    let why = match &cache.static_maps {
        None => "first maps",
        Some(s) if s.maps != maps => "the fit changed (map, size, N or the casters' bound)",
        Some(_) => "a static caster moved or left",
    };
    let (still, moving): (Vec<CasterKey>, Vec<CasterKey>) = match &cache.last_casters {
        Some(last) => casters.iter().partition(|c| last.contains(c)),
        None => (casters.to_vec(), Vec::new()),
    };
    let (still, moving) = if still.is_empty() {
        (moving, still)
    } else {
        (still, moving)
    };
    if moving.is_empty() {
        // Nothing is moving: draw every caster straight into the maps.
        plan.set(
            EnvStage::ShadowMaps,
            Run,
            format!("{n} maps of {size}² from {} casters ({why})", still.len()),
        );
        plan.casters = still
            .iter()
            .map(|k| entry(k, Run, "drawn (nothing moved since the last frame)"))
            .collect();
        plan.casters.sort_by_key(|c| c.instance);
        let work = ShadowWork {
            bake_static: Vec::new(),
            copy_static: false,
            draw: still.iter().map(index).collect(),
        };
        let s = StaticMaps {
            maps,
            casters: still,
            separate: false,
        };
        return (work, Some(full), Some(s));
    }
    plan.static_maps = Run;
    plan.set(
        EnvStage::ShadowMaps,
        Run,
        format!(
            "{n} maps of {size}²: static maps of {} casters rendered again ({why}), copied, {} moving drawn over them",
            still.len(),
            moving.len()
        ),
    );
    plan.casters = casters
        .iter()
        .map(|k| {
            if still.contains(k) {
                entry(k, Run, "static: drawn into the static maps")
            } else {
                entry(k, Run, "moving: drawn over the static maps")
            }
        })
        .collect();
    let work = ShadowWork {
        bake_static: still.iter().map(index).collect(),
        copy_static: true,
        draw: moving.iter().map(index).collect(),
    };
    let s = StaticMaps {
        maps,
        casters: still,
        separate: true,
    };
    (work, Some(full), Some(s))
}

/// What a receiver's visibility does this frame.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Recompute {
    /// Every point, and why.
    All(String),
    /// Only the points these changed casters' spheres (centre, radius) can shadow
    /// ([`cpu::point_reached`]); the others keep their coefficients. And why.
    Where(Vec<(Vec3, f32)>, String),
}

/// Whether receiver `now` (bounding sphere `sphere`) keeps the coefficients `held`:
/// `Ok((held, reason))` to keep them, `Err(what)` to compute them again. They are kept when
/// they were computed at the same place and offset, from maps of the same fit, and no caster
/// that changed since (one gone, moved or new, in its old and its new place) can shadow it in a
/// sampled direction ([`cpu::caster_reaches`]); when some can, only the points they can reach
/// are computed ([`Recompute::Where`], at most `uniforms::MAX_CHANGED` spheres).
pub(crate) fn keeps_visibility<'a>(
    held: Option<&'a ReceiverState>,
    now: &ReceiverState,
    sphere: (Vec3, f32),
    directions: &[SampledDirection],
    buffer_grows: bool,
) -> Result<(&'a ReceiverState, &'static str), Recompute> {
    let all = |why: &str| Err(Recompute::All(why.to_string()));
    let Some(held) = held else {
        return all("first computed");
    };
    if buffer_grows {
        return all("the coefficient buffer grows");
    }
    if (held.mesh, held.transform, held.offset) != (now.mesh, now.transform, now.offset) {
        return all("it moved (or its coefficients moved)");
    }
    if held.maps != now.maps {
        return all("the maps' fit changed");
    }
    if held.radiance_weighted != now.radiance_weighted {
        return all("the method stores another irradiance");
    }
    if now.sh && !held.sh {
        return all("its material now needs its SH coefficients");
    }
    let changed = held
        .casters
        .iter()
        .filter(|c| !now.casters.iter().any(|d| d.key == c.key))
        .chain(
            now.casters
                .iter()
                .filter(|c| !held.casters.iter().any(|d| d.key == c.key)),
        );
    let mut reaching = Vec::new();
    let mut spheres = Vec::new();
    for c in changed {
        let reaches = directions
            .iter()
            .any(|d| cpu::caster_reaches(sphere, (c.center, c.radius), d.dir));
        if reaches {
            spheres.push((c.center, c.radius));
            if !reaching.contains(&c.key.instance) {
                reaching.push(c.key.instance);
            }
        }
    }
    if reaching.is_empty() {
        Ok((held, "no changed caster can reach it: kept"))
    } else if spheres.len() > crate::env::uniforms::MAX_CHANGED {
        all("more changed casters reach it than a dispatch tests per point")
    } else {
        Err(Recompute::Where(
            spheres,
            format!("changed caster(s) {reaching:?} can shadow it, at the points they reach"),
        ))
    }
}

/// The world bounding box (min, max) of `corners`, as the maps are fitted to it: its eight
/// corners, and its bits for [`MapsKey`].
pub(crate) fn fit_bound(corners: &[Vec3]) -> ([Vec3; 8], [u32; 6]) {
    let mut lo = Vec3::splat(f32::INFINITY);
    let mut hi = Vec3::splat(f32::NEG_INFINITY);
    for c in corners {
        lo = lo.min(*c);
        hi = hi.max(*c);
    }
    if corners.is_empty() {
        (lo, hi) = (Vec3::ZERO, Vec3::ZERO);
    }
    let bits = [lo.x, lo.y, lo.z, hi.x, hi.y, hi.z].map(f32::to_bits);
    (crate::scene::box_corners((lo, hi)), bits)
}

/// A transform's sixteen floats, bit for bit (a key: any change, however small, is a change).
pub(crate) fn transform_bits(t: &Mat4) -> [u32; 16] {
    t.to_cols_array().map(f32::to_bits)
}
