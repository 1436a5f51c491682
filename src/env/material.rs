//! The material module: the environment shadows for an engine's own material shaders.
//!
//! [`material_wgsl`] returns WGSL (`shaders/env/material.wgsl` with its includes) that an
//! engine puts before its own shader source. Its bindings are in **one** bind group, at the
//! index the engine chooses; the engine binds
//! [`EnvShadowPass::material_bind_group`](crate::EnvShadowPass::material_bind_group) there
//! (layout: [`EnvShadowPass::material_bind_group_layout`](crate::EnvShadowPass::material_bind_group_layout)).
//! The pass's own shading (`shaders/env/shade.wgsl`) is one user of the module: its Lambert
//! is `albedo / π · crepuscular_env_irradiance(…)`, and its Phong and GGX lobes take their
//! visibility and environment lookups from the module too.
//!
//! # The functions
//!
//! `instance` is the index of the receiver in the frame's
//! [`EnvFrame::instances`](crate::EnvFrame::instances); `vertex` the vertex index in the mesh
//! as inserted ([`EnvShadowPass::insert_mesh`](crate::EnvShadowPass::insert_mesh)): the
//! engine draws the same vertices in the same order, with any vertex layout of its own.
//!
//! | function | stage | returns |
//! |---|---|---|
//! | `crepuscular_env_vertex_irradiance(instance: u32, vertex: u32) -> vec4<f32>` | vertex | what the visibility stage stored for the vertex; pass it to the fragment stage, interpolated |
//! | `crepuscular_env_irradiance(instance: u32, stored: vec4<f32>, uv: vec2<f32>, position: vec3<f32>, normal: vec3<f32>) -> vec3<f32>` | any | the shadowed environment irradiance E at a world point with a unit world normal, the sun's per-pixel shadow included (`stored`: the interpolated value above; `uv`: the mesh UV, read for receivers with a UV atlas) |
//! | `crepuscular_env_vertex_coefficients(instance: u32, vertex: u32) -> array<f32, 36>` | vertex | the vertex's SH visibility (L² coefficients, then zeros; V ≡ 1 where the receiver has none) |
//! | `crepuscular_env_coefficients(instance: u32, interpolated: array<f32, 36>, uv: vec2<f32>) -> array<f32, 36>` | any | the visibility at a pixel: `interpolated` (from the vertices), or the UV atlas's |
//! | `crepuscular_env_visibility(v: ptr<function, array<f32, 36>>, direction: vec3<f32>) -> f32` | any | clamp(Σ v_i·y_i(ω), 0, 1), the visibility towards a world direction |
//! | `crepuscular_env_lobe_visibility(v: ptr<function, array<f32, 36>>, axis: vec3<f32>, exponent: f32) -> f32` | any | the visibility averaged over a normalised cos^exponent lobe about `axis`, in [0, 1] |
//! | `crepuscular_env_vertex_visibility(instance: u32, vertex: u32, direction: vec3<f32>) -> f32` | vertex | the two above at a vertex |
//! | `crepuscular_env_radiance(direction: vec3<f32>, pdf: f32) -> vec3<f32>` | any | the environment's radiance towards a world direction, pre-filtered for one sample of density `pdf` among [`EnvShadowConfig::glossy_samples`](crate::EnvShadowConfig::glossy_samples) (filtered importance sampling) |
//!
//! A Lambert material is then `albedo / π · crepuscular_env_irradiance(…)`, within 10⁻³ of
//! the built-in one (`tests/env_material.rs`); `docs/engine.md` has a whole material shader.
//!
//! # Names and bindings
//!
//! Every module-scope name of the module starts with `crepuscular_` (the helpers and structs
//! it shares with the pass's own shaders are renamed so), so it cannot collide with the
//! engine's names; the override `crepuscular_BANDS` defaults to the pass's band count. The
//! group holds ten bindings (0–9), each visible to the vertex and fragment stages: two
//! uniform buffers (the frame's, and the directions' 24 KiB block), four read-only storage
//! buffers, two textures and two samplers. An engine
//! whose own groups use storage buffers in the same stage needs room for them within
//! `max_storage_buffers_per_shader_stage` (8 by default).
//!
//! An instance of the frame that does not receive, and every instance under
//! [`EnvMethod::BruteForce`](crate::env::EnvMethod::BruteForce) (which computes no
//! visibility), reads V ≡ 1: the unshadowed irradiance. Under
//! [`EnvMethod::ShVisibility`](crate::env::EnvMethod::ShVisibility) there is no sun term.
//! Under the default [`EnvMethod::SunAndSky`](crate::env::EnvMethod::SunAndSky) a receiver
//! whose material is Lambert gets no SH coefficients (its `crepuscular_env_vertex_coefficients`
//! are V ≡ 1; its irradiance is shadowed): nothing of the pass reads them, and projecting them
//! was most of the visibility stage. Give the instance a Phong or GGX material where the
//! engine's own shader reads them.
//!
//! The group is valid for the frame last prepared; it must be bound after the pass's
//! `record` (which computes the visibility it reads) in the same or a later submission, and
//! fetched again after each `prepare`.

use crate::Error;
use std::collections::HashSet;

/// The shader file of the module (relative to `shaders/`).
const MATERIAL_FILE: &str = "env/material.wgsl";

/// The prefix of every module-scope name of the exported module.
const PREFIX: &str = "crepuscular_";

/// The material module's WGSL for a pass of `bands` SH bands, its bindings in group `group`
/// (see the [module docs](self) for its functions and bindings). Put it before the engine's
/// own shader source; [`EnvShadowPass::material_wgsl`](crate::EnvShadowPass::material_wgsl)
/// takes the bands from the pass.
///
/// Errors: `group` above 7 (no device has more than 8 bind groups), or `bands` outside 2..=6.
pub fn material_wgsl(group: u32, bands: u32) -> Result<String, Error> {
    if group > 7 {
        return Err(Error::InvalidArgument {
            name: "group",
            reason: format!("must be in 0..=7, got {group}"),
        });
    }
    if !(2..=6).contains(&bands) {
        return Err(Error::InvalidArgument {
            name: "bands",
            reason: format!("must be in 2..=6, got {bands}"),
        });
    }
    let source = crate::gpu::shader_source(MATERIAL_FILE)?;
    let names = module_names(&source)?;
    let internal = |message: String| Error::Shader {
        name: MATERIAL_FILE.to_owned(),
        message,
    };
    let default_bands = "override BANDS: u32 = 4u;";
    if source.matches(default_bands).count() != 1 {
        return Err(internal(format!("expected one `{default_bands}`")));
    }
    let source = source.replace(default_bands, &format!("override BANDS: u32 = {bands}u;"));
    let source = source.replace("@group(0) @binding(", &format!("@group({group}) @binding("));
    Ok(prefix_names(&source, &names))
}

/// The module-scope names of `source` (types, constants, overrides, globals, functions) not
/// already starting with [`PREFIX`].
fn module_names(source: &str) -> Result<HashSet<String>, Error> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| Error::Shader {
        name: MATERIAL_FILE.to_owned(),
        message: e.emit_to_string(source),
    })?;
    let names = module
        .types
        .iter()
        .filter_map(|(_, t)| t.name.clone())
        .chain(module.constants.iter().filter_map(|(_, c)| c.name.clone()))
        .chain(module.overrides.iter().filter_map(|(_, o)| o.name.clone()))
        .chain(
            module
                .global_variables
                .iter()
                .filter_map(|(_, g)| g.name.clone()),
        )
        .chain(module.functions.iter().filter_map(|(_, f)| f.name.clone()))
        .filter(|n| !n.starts_with(PREFIX))
        .collect();
    Ok(names)
}

/// `source` with every identifier in `names` prefixed by [`PREFIX`], except in comments and
/// after a `.` (a member or swizzle).
fn prefix_names(source: &str, names: &HashSet<String>) -> String {
    let mut out = String::with_capacity(source.len() + source.len() / 8);
    let mut chars = source.char_indices().peekable();
    let mut last_significant = ' ';
    while let Some((start, c)) = chars.next() {
        if c == '/' && chars.peek().is_some_and(|&(_, n)| n == '/') {
            // A line comment, verbatim.
            let end = source[start..]
                .find('\n')
                .map_or(source.len(), |e| start + e);
            out.push_str(&source[start..end]);
            while chars.peek().is_some_and(|&(i, _)| i < end) {
                chars.next();
            }
            continue;
        }
        if c.is_ascii_alphanumeric() || c == '_' {
            let mut end = start + c.len_utf8();
            while let Some(&(i, n)) = chars.peek() {
                if n.is_ascii_alphanumeric() || n == '_' || (c.is_ascii_digit() && n == '.') {
                    end = i + n.len_utf8();
                    chars.next();
                } else {
                    break;
                }
            }
            let word = &source[start..end];
            if !c.is_ascii_digit() && last_significant != '.' && names.contains(word) {
                out.push_str(PREFIX);
            }
            out.push_str(word);
            last_significant = 'a';
            continue;
        }
        if !c.is_whitespace() {
            last_significant = c;
        }
        out.push(c);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_module_scope_name_is_prefixed_and_the_module_validates() {
        for group in [0, 1, 3, 7] {
            for bands in 2..=6 {
                let text = material_wgsl(group, bands).expect("module");
                let module = crate::gpu::validate_wgsl("material", &text).expect("validates");
                let left = module_names(&text).expect("parses");
                assert!(left.is_empty(), "unprefixed names: {left:?}");
                assert_eq!(text.matches(&format!("@group({group})")).count(), 10);
                let o = module
                    .overrides
                    .iter()
                    .find(|(_, o)| o.name.as_deref() == Some("crepuscular_BANDS"))
                    .expect("the bands override");
                assert!(o.1.init.is_some());
                assert!(text.contains(&format!("override crepuscular_BANDS: u32 = {bands}u;")));
            }
        }
    }

    /// An engine material that calls every function of the module, in the stages the module
    /// docs allow: its entry points validate (naga checks what each stage may call).
    const EVERY_FUNCTION: &str = r#"
struct Object { view_proj: mat4x4<f32>, instance: u32 }
@group(0) @binding(0) var<uniform> object: Object;
struct Out {
    @builtin(position) clip: vec4<f32>,
    @location(0) env: vec4<f32>,
    @location(1) v0: vec4<f32>,
    @location(2) world: vec3<f32>,
    @location(3) normal: vec3<f32>,
    @location(4) vertex_visibility: f32,
}
@vertex
fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @builtin(vertex_index) i: u32) -> Out {
    var v = crepuscular_env_vertex_coefficients(object.instance, i);
    var out: Out;
    out.clip = object.view_proj * vec4<f32>(p, 1.0);
    out.env = crepuscular_env_vertex_irradiance(object.instance, i);
    out.v0 = vec4<f32>(v[0], v[1], v[2], v[3]);
    out.world = p;
    out.normal = n;
    out.vertex_visibility = crepuscular_env_vertex_visibility(object.instance, i, n)
        * crepuscular_env_visibility(&v, n)
        * crepuscular_env_lobe_visibility(&v, n, 10.0)
        + crepuscular_env_irradiance(object.instance, out.env, vec2<f32>(0.0), p, n).x
        + crepuscular_env_radiance(n, 1.0).x;
    return out;
}
@fragment
fn fs(in: Out) -> @location(0) vec4<f32> {
    var interpolated: array<f32, 36>;
    interpolated[0] = in.v0.x;
    interpolated[1] = in.v0.y;
    interpolated[2] = in.v0.z;
    interpolated[3] = in.v0.w;
    var v = crepuscular_env_coefficients(object.instance, interpolated, vec2<f32>(0.5));
    let n = normalize(in.normal);
    let e = crepuscular_env_irradiance(object.instance, in.env, vec2<f32>(0.5), in.world, n);
    let glossy = crepuscular_env_radiance(reflect(-n, n), 0.1)
        * crepuscular_env_lobe_visibility(&v, n, 20.0)
        * crepuscular_env_visibility(&v, n);
    return vec4<f32>(e + glossy * in.vertex_visibility, 1.0);
}
"#;

    #[test]
    fn an_engine_material_calling_every_function_validates_in_both_stages() {
        for group in [1, 2] {
            let own = EVERY_FUNCTION.replace("@group(0)", &format!("@group({})", group - 1));
            let text = material_wgsl(group, 3).expect("module") + &own;
            let module = crate::gpu::validate_wgsl("engine material", &text).expect("validates");
            let stages: Vec<naga::ShaderStage> =
                module.entry_points.iter().map(|e| e.stage).collect();
            assert_eq!(
                stages,
                [naga::ShaderStage::Vertex, naga::ShaderStage::Fragment]
            );
        }
    }

    #[test]
    fn comments_and_members_keep_their_names() {
        let names: HashSet<String> = ["table", "dir"].iter().map(|s| s.to_string()).collect();
        let out = prefix_names(
            "let a = table[1].dir; // table\nlet b = 1.5e2 + dir;",
            &names,
        );
        assert_eq!(
            out,
            "let a = crepuscular_table[1].dir; // table\nlet b = 1.5e2 + crepuscular_dir;"
        );
    }

    #[test]
    fn bad_group_or_bands_is_an_error() {
        assert!(material_wgsl(8, 4).is_err());
        assert!(material_wgsl(1, 1).is_err());
        assert!(material_wgsl(1, 7).is_err());
    }
}
