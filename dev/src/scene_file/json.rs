//! Typed access to a scene file's JSON values, with errors that name the field.

use crepuscular::scene::Camera;
use glam::{Mat4, Vec3};
use serde_json::{Map, Value};

/// A JSON object and where it sits in the file (for messages).
pub(super) struct Obj<'a> {
    map: &'a Map<String, Value>,
    at: String,
}

impl<'a> Obj<'a> {
    /// The file's top-level object.
    pub(super) fn root(v: &'a Value) -> Result<Obj<'a>, String> {
        Self::of(v, "the file")
    }

    /// `v` as an object, or an error naming `at`.
    pub(super) fn of(v: &'a Value, at: &str) -> Result<Obj<'a>, String> {
        v.as_object()
            .map(|map| Obj {
                map,
                at: at.to_string(),
            })
            .ok_or_else(|| format!("{at} must be a JSON object"))
    }

    fn name(&self, key: &str) -> String {
        format!("{}.{key}", self.at)
    }

    /// The field `key`, if present.
    pub(super) fn opt(&self, key: &str) -> Option<&'a Value> {
        self.map.get(key)
    }

    /// The field `key`, or an error.
    pub(super) fn get(&self, key: &str) -> Result<&'a Value, String> {
        self.opt(key)
            .ok_or_else(|| format!("{} is missing", self.name(key)))
    }

    /// The object `key`.
    pub(super) fn obj(&self, key: &str) -> Result<Obj<'a>, String> {
        Obj::of(self.get(key)?, &self.name(key))
    }

    /// The array `key`.
    pub(super) fn array(&self, key: &str) -> Result<&'a [Value], String> {
        self.get(key)?
            .as_array()
            .map(Vec::as_slice)
            .ok_or_else(|| format!("{} must be an array", self.name(key)))
    }

    /// The string `key`.
    pub(super) fn str(&self, key: &str) -> Result<&'a str, String> {
        self.get(key)?
            .as_str()
            .ok_or_else(|| format!("{} must be a string", self.name(key)))
    }

    /// The string `key`, or `None` when absent.
    pub(super) fn str_opt(&self, key: &str) -> Result<Option<&'a str>, String> {
        self.opt(key).map(|_| self.str(key)).transpose()
    }

    /// The finite number `key`.
    pub(super) fn f32(&self, key: &str) -> Result<f32, String> {
        number(self.get(key)?, &self.name(key))
    }

    /// The number `key`, or `default` when absent.
    pub(super) fn f32_or(&self, key: &str, default: f32) -> Result<f32, String> {
        match self.opt(key) {
            Some(_) => self.f32(key),
            None => Ok(default),
        }
    }

    /// The non-negative integer `key`.
    pub(super) fn u32(&self, key: &str) -> Result<u32, String> {
        self.get(key)?
            .as_u64()
            .and_then(|v| u32::try_from(v).ok())
            .ok_or_else(|| format!("{} must be a non-negative integer", self.name(key)))
    }

    /// The integer `key`, or `default` when absent.
    pub(super) fn u32_or(&self, key: &str, default: u32) -> Result<u32, String> {
        match self.opt(key) {
            Some(_) => self.u32(key),
            None => Ok(default),
        }
    }

    /// The `[x, y, z]` of `key`.
    pub(super) fn vec3(&self, key: &str) -> Result<Vec3, String> {
        let v = floats(self.get(key)?, &self.name(key), 3)?;
        Ok(Vec3::new(v[0], v[1], v[2]))
    }

    /// The `[x, y, z]` of `key`, or `default` when absent.
    pub(super) fn vec3_or(&self, key: &str, default: Vec3) -> Result<Vec3, String> {
        match self.opt(key) {
            Some(_) => self.vec3(key),
            None => Ok(default),
        }
    }

    /// The 16 column-major floats of `key`, or the identity when absent.
    pub(super) fn mat4_or_identity(&self, key: &str) -> Result<Mat4, String> {
        match self.opt(key) {
            Some(v) => Ok(Mat4::from_cols_slice(&floats(v, &self.name(key), 16)?)),
            None => Ok(Mat4::IDENTITY),
        }
    }

    /// The only key of a one-key object such as `{ "sphere": { ... } }`, and its object.
    pub(super) fn tagged(v: &'a Value, at: &str) -> Result<(&'a str, Obj<'a>), String> {
        let outer = Obj::of(v, at)?;
        let mut keys = outer.map.iter();
        match (keys.next(), keys.next()) {
            (Some((k, inner)), None) => Ok((k.as_str(), Obj::of(inner, &format!("{at}.{k}"))?)),
            _ => Err(format!(
                "{at} must have exactly one key (the kind, e.g. \"sphere\")"
            )),
        }
    }
}

fn number(v: &Value, at: &str) -> Result<f32, String> {
    v.as_f64()
        .map(|x| x as f32)
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("{at} must be a finite number"))
}

fn floats(v: &Value, at: &str, n: usize) -> Result<Vec<f32>, String> {
    let a = v
        .as_array()
        .filter(|a| a.len() == n)
        .ok_or_else(|| format!("{at} must be an array of {n} numbers"))?;
    a.iter()
        .enumerate()
        .map(|(k, x)| number(x, &format!("{at}[{k}]")))
        .collect()
}

/// The `"camera"` block (look-at: eye, target, up, vertical field of view, near, far).
pub(super) fn camera(c: &Obj<'_>) -> Result<Camera, String> {
    let camera = Camera {
        eye: c.vec3("eye")?,
        target: c.vec3("target")?,
        up: c.vec3_or("up", Vec3::Y)?,
        fov_y_deg: c.f32("fov_y_deg")?,
        near: c.f32("near")?,
        far: c.f32("far")?,
    };
    let forward = camera.target - camera.eye;
    if forward.length() < 1e-6 || forward.cross(camera.up).length() < 1e-6 * forward.length() {
        return Err("camera: target must differ from eye, and up must not be parallel to the view direction".into());
    }
    if !(camera.fov_y_deg > 0.0 && camera.fov_y_deg < 180.0) {
        return Err(format!(
            "camera.fov_y_deg must be in (0, 180), got {}",
            camera.fov_y_deg
        ));
    }
    if !(camera.near > 0.0 && camera.far > camera.near) {
        return Err(format!(
            "camera: need 0 < near < far, got near {} far {}",
            camera.near, camera.far
        ));
    }
    Ok(camera)
}
