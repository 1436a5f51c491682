//! Reads a fog scene file: its medium, lights and occluders, one [`SceneDesc`] per light, and
//! the settings it was rendered with (its optional `"render"` block).

use super::Method;
use super::json::Obj;
use super::{SPHERE_RINGS, SPHERE_SEGMENTS};
use crate::fog::{FogSettings, parse_scale};
use crate::scenes::{SceneDesc, SceneOccluder, Shape, SpotDesc, read_obj};
use crepuscular::scene::{Camera, LightTexture, Medium, Mesh, PointLight};
use crepuscular::volumetric::{ShadowFilter, Upsample};
use glam::{Mat4, Vec3};
use std::path::Path;

/// Half size of a plane's quad when the file gives none: beyond any far plane up to 100.
const DEFAULT_PLANE_HALF_SIZE: f32 = 200.0;

/// The scenes of a fog file, one per light.
pub(super) fn read(
    root: &Obj<'_>,
    dir: &Path,
    name: String,
    camera: Camera,
) -> Result<Vec<SceneDesc>, String> {
    let beta = root.obj("medium")?.f32("beta")?;
    if beta < 0.0 {
        return Err(format!("medium.beta must be ≥ 0, got {beta}"));
    }
    let exposure = root.f32_or("exposure", 2.0)?;
    let occluders = root
        .array("occluders")?
        .iter()
        .enumerate()
        .map(|(k, v)| occluder(v, k, dir))
        .collect::<Result<Vec<_>, _>>()?;
    let lights = root.array("lights")?;
    if lights.is_empty() {
        return Err("lights must name at least one light".into());
    }
    lights
        .iter()
        .enumerate()
        .map(|(k, v)| {
            let l = Obj::of(v, &format!("lights[{k}]"))?;
            let (light, spot) = light(&l, dir)?;
            Ok(SceneDesc {
                name: name.clone(),
                camera,
                light,
                spot,
                medium: Medium { beta },
                occluders: occluders.clone(),
                exposure,
            })
        })
        .collect()
}

fn light(l: &Obj<'_>, dir: &Path) -> Result<(PointLight, Option<SpotDesc>), String> {
    let light = PointLight {
        position: l.vec3("position")?,
        intensity: l.vec3("intensity")?,
    };
    match l.str("kind")? {
        "point" => Ok((light, None)),
        "spot" => {
            let frustum = l
                .opt("frustum")
                .and_then(|f| f.as_str())
                .unwrap_or("square");
            if frustum != "square" {
                return Err(format!(
                    "spotlight frustum {frustum:?}: only \"square\" exists"
                ));
            }
            // No "texture": an untextured spotlight.
            let (texture, texture_file) = match l.opt("texture") {
                Some(_) => {
                    let file = l.str("texture")?.to_string();
                    (Some(read_light_texture(&dir.join(&file))?), file)
                }
                None => (None, String::new()),
            };
            Ok((
                light,
                Some(SpotDesc {
                    direction: l.vec3("direction")?,
                    up: l.vec3_or("up", Vec3::Y)?,
                    fov_deg: l.f32("fov_deg")?,
                    texture,
                    texture_file,
                }),
            ))
        }
        other => Err(format!(
            "light kind {other:?}: \"point\" or \"spot\" expected"
        )),
    }
}

/// A linear RGB image file (EXR, HDR) as a light texture.
pub(super) fn read_light_texture(path: &Path) -> Result<LightTexture, String> {
    let img = image::open(path)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_rgb32f();
    let texels = img.pixels().map(|p| Vec3::new(p[0], p[1], p[2])).collect();
    LightTexture::new(img.width(), img.height(), texels)
        .map_err(|e| format!("{}: {e}", path.display()))
}

fn occluder(v: &serde_json::Value, k: usize, dir: &Path) -> Result<SceneOccluder, String> {
    let (kind, o) = Obj::tagged(v, &format!("occluders[{k}]"))?;
    let albedo = o.vec3_or("albedo", Vec3::splat(0.5))?;
    let obj = |o: &Obj<'_>| -> Result<Option<(String, Mesh)>, String> {
        match o.opt("obj") {
            None => Ok(None),
            Some(_) => {
                let file = o.str("obj")?.to_string();
                let mesh = read_obj(&dir.join(&file))?;
                Ok(Some((file, mesh)))
            }
        }
    };
    let (shape, mesh, transform) = match kind {
        "sphere" => {
            let (center, radius) = (o.vec3("center")?, o.f32("radius")?);
            if radius <= 0.0 {
                return Err(format!("occluders[{k}]: radius must be > 0"));
            }
            let mesh = match obj(&o)? {
                Some((_, mesh)) => mesh,
                None => Mesh::uv_sphere(
                    center,
                    radius,
                    o.u32_or("segments", SPHERE_SEGMENTS)?.clamp(3, 4096),
                    o.u32_or("rings", SPHERE_RINGS)?.clamp(2, 4096),
                ),
            };
            (Shape::Sphere { center, radius }, mesh, Mat4::IDENTITY)
        }
        "plane" => {
            let (point, normal) = (o.vec3("point")?, o.vec3("normal")?);
            let normal = normal
                .try_normalize()
                .ok_or_else(|| format!("occluders[{k}]: the plane's normal is zero"))?;
            let half = o.f32_or("half_size", DEFAULT_PLANE_HALF_SIZE)?;
            if half <= 0.0 {
                return Err(format!("occluders[{k}]: half_size must be > 0"));
            }
            let mesh = Mesh::quad(point, normal, half);
            (Shape::Plane { point, normal }, mesh, Mat4::IDENTITY)
        }
        "mesh" => {
            let (file, mesh) =
                obj(&o)?.ok_or_else(|| format!("occluders[{k}]: a mesh needs \"obj\""))?;
            let transform = o.mat4_or_identity("transform")?;
            (Shape::Mesh { obj: file }, mesh, transform)
        }
        other => {
            return Err(format!(
                "occluders[{k}]: kind {other:?}: \"sphere\", \"plane\" or \"mesh\" expected"
            ));
        }
    };
    Ok(SceneOccluder {
        shape,
        mesh,
        transform,
        albedo,
    })
}

/// The file's `"render"` block (what the image was rendered with), if it has one; absent
/// fields keep [`FogSettings::default`]'s values.
pub(super) fn render_settings(root: &Obj<'_>) -> Result<Option<FogSettings>, String> {
    if root.opt("render").is_none() {
        return Ok(None);
    }
    let r = root.obj("render")?;
    let base = FogSettings::default();
    let steps = r.u32_or("steps", 50)?;
    let method = match r.str_opt("method")? {
        None => base.method,
        Some(name) => match Method::parse(name, steps) {
            Ok(Method::Fog(m)) => m,
            Ok(Method::Env(m)) => {
                return Err(format!(
                    "render.method: {m:?} is an environment-light method"
                ));
            }
            Err(e) => return Err(format!("render.method: {e}")),
        },
    };
    let scale = match r.str_opt("scale")? {
        None => base.scale,
        Some(x) => parse_scale(x)
            .ok_or_else(|| format!("render.scale: full, half or quarter, got {x:?}"))?,
    };
    let shadow_filter = match r.str_opt("shadow_filter")? {
        None => base.shadow_filter,
        Some("pcf") => ShadowFilter::Pcf,
        Some("vsm") => ShadowFilter::Vsm {
            bleed_reduction: r.f32_or("bleed_reduction", 0.0)?,
        },
        Some(x) => return Err(format!("render.shadow_filter: pcf or vsm, got {x:?}")),
    };
    let upsample = match r.str_opt("upsample")? {
        None => base.upsample,
        Some("depth-threshold") => Upsample::DepthThreshold {
            relative: r.f32("relative")?,
        },
        Some("bilateral") => Upsample::Bilateral {
            spatial_sigma: r.f32("spatial_sigma")?,
            depth_sigma: r.f32("depth_sigma")?,
        },
        Some(x) => {
            return Err(format!(
                "render.upsample: depth-threshold or bilateral, got {x:?}"
            ));
        }
    };
    Ok(Some(FogSettings {
        method,
        scale,
        upsample,
        lit_steps: r.u32_or("lit_steps", base.lit_steps)?,
        shadow_filter,
        shadow_map_size: r.u32_or("shadow_map_size", base.shadow_map_size)?,
    }))
}
