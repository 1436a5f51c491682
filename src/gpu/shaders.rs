//! The crate's WGSL sources: embedded, expanded, validated.
//!
//! Every file under `shaders/` is compiled into the crate through one table, [`SHADERS`], and
//! named by its path relative to `shaders/` with `/` separators (`"airlight.wgsl"`,
//! `"common/constants.wgsl"`). `tests/shaders.rs` checks that the table and the directory list
//! the same files, and validates each of them with naga.
//!
//! # Includes
//!
//! A line whose only content is
//!
//! ```wgsl
//! //!include "common/constants.wgsl"
//! ```
//!
//! is replaced by the text of that file (again a path relative to `shaders/`), itself expanded.
//! Each file is included **at most once** per expansion; later includes of the same file, and
//! include cycles, expand to nothing. So a uniform struct defined in one include can be pulled in
//! by every stage and by other includes without being defined twice. Because the directive is a
//! WGSL comment, an unexpanded file still parses.
//!
//! Includes must be self-contained (include what they use), since every file is validated on
//! its own. A line that starts with `//!include` but is not of the form above is an error, as is
//! an include of a file that is not in the table.
//!
//! # Adding a shader
//!
//! Put the file under `shaders/` and add one line to [`SHADERS`]; the test fails until you do.

use std::collections::HashSet;

use crate::Error;

/// Every WGSL file of the crate: (name relative to `shaders/`, text). Keep it sorted by name,
/// one entry per line (`rustfmt::skip` keeps it that way).
#[rustfmt::skip]
pub const SHADERS: &[(&str, &str)] = &[
    ("airlight.wgsl", include_str!("../../shaders/airlight.wgsl")),
    ("airlight_eval.wgsl", include_str!("../../shaders/airlight_eval.wgsl")),
    ("common/constants.wgsl", include_str!("../../shaders/common/constants.wgsl")),
    ("env/atlas.wgsl", include_str!("../../shaders/env/atlas.wgsl")),
    ("env/common.wgsl", include_str!("../../shaders/env/common.wgsl")),
    ("env/shade.wgsl", include_str!("../../shaders/env/shade.wgsl")),
    ("env/shadow.wgsl", include_str!("../../shaders/env/shadow.wgsl")),
    ("env/uniforms.wgsl", include_str!("../../shaders/env/uniforms.wgsl")),
    ("env/visibility.wgsl", include_str!("../../shaders/env/visibility.wgsl")),
    ("volumetric/common.wgsl", include_str!("../../shaders/volumetric/common.wgsl")),
    ("volumetric/composite.wgsl", include_str!("../../shaders/volumetric/composite.wgsl")),
    ("volumetric/f_prime.wgsl", include_str!("../../shaders/volumetric/f_prime.wgsl")),
    ("volumetric/march.wgsl", include_str!("../../shaders/volumetric/march.wgsl")),
    ("volumetric/shadow_cube.wgsl", include_str!("../../shaders/volumetric/shadow_cube.wgsl")),
    ("volumetric/shadow_volume.wgsl", include_str!("../../shaders/volumetric/shadow_volume.wgsl")),
    ("volumetric/vsm.wgsl", include_str!("../../shaders/volumetric/vsm.wgsl")),
];

/// The directive that starts an include line.
const INCLUDE_DIRECTIVE: &str = "//!include";

/// The raw (unexpanded) text of the embedded shader `name`, if it is in [`SHADERS`].
pub fn raw_shader_source(name: &str) -> Option<&'static str> {
    SHADERS
        .iter()
        .find(|(entry, _)| *entry == name)
        .map(|(_, text)| *text)
}

/// The text of the embedded shader `name` with its includes expanded (see the
/// [module docs](self)).
///
/// # Errors
///
/// [`Error::Shader`] when `name` is not in [`SHADERS`] or an include cannot be expanded.
pub fn shader_source(name: &str) -> Result<String, Error> {
    let text = raw_shader_source(name).ok_or_else(|| Error::Shader {
        name: name.to_owned(),
        message: format!(
            "no such embedded shader; known: {}",
            SHADERS
                .iter()
                .map(|(n, _)| *n)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    })?;
    expand_includes(name, text)
}

/// Expands the includes of `source` (named `name` in messages) against [`SHADERS`], e.g. for a
/// test's inline WGSL that includes `common/` files.
///
/// # Errors
///
/// [`Error::Shader`] for a malformed include line or an include of an unknown file.
pub fn expand_includes(name: &str, source: &str) -> Result<String, Error> {
    expand_with(name, source, raw_shader_source)
}

/// Parses `source` with naga's WGSL front end and validates it with every validation flag and
/// every capability enabled.
///
/// `source` should already be expanded ([`shader_source`], [`expand_includes`]); `name` is
/// used in the error.
///
/// # Errors
///
/// [`Error::Shader`] with naga's rendered diagnostic (source excerpt included).
pub fn validate_wgsl(name: &str, source: &str) -> Result<naga::Module, Error> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| Error::Shader {
        name: name.to_owned(),
        message: e.emit_to_string_with_path(source, name),
    })?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| Error::Shader {
        name: name.to_owned(),
        message: e.emit_to_string_with_path(source, name),
    })?;
    Ok(module)
}

/// Expands and validates the embedded shader `name`, then creates its `wgpu::ShaderModule`
/// (labelled `name`).
///
/// Validating first turns a broken shader into an [`Error::Shader`] with naga's diagnostic
/// instead of a wgpu validation panic.
///
/// # Errors
///
/// As [`shader_source`] and [`validate_wgsl`].
pub fn create_shader_module(
    device: &wgpu::Device,
    name: &str,
) -> Result<wgpu::ShaderModule, Error> {
    let source = shader_source(name)?;
    validate_wgsl(name, &source)?;
    Ok(device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(name),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    }))
}

/// [`expand_includes`] against any lookup table (the unit tests use their own).
fn expand_with<'a>(
    name: &str,
    source: &str,
    lookup: impl Fn(&str) -> Option<&'a str> + Copy,
) -> Result<String, Error> {
    let mut seen = HashSet::from([name.to_owned()]);
    let mut out = String::with_capacity(source.len());
    expand_into(name, source, lookup, &mut seen, &mut out)?;
    Ok(out)
}

fn expand_into<'a>(
    name: &str,
    source: &str,
    lookup: impl Fn(&str) -> Option<&'a str> + Copy,
    seen: &mut HashSet<String>,
    out: &mut String,
) -> Result<(), Error> {
    for (index, line) in source.lines().enumerate() {
        let Some(rest) = line.trim().strip_prefix(INCLUDE_DIRECTIVE) else {
            out.push_str(line);
            out.push('\n');
            continue;
        };
        let error = |message: String| Error::Shader {
            name: name.to_owned(),
            message: format!("line {}: {message}", index + 1),
        };
        let target = rest
            .trim()
            .strip_prefix('"')
            .and_then(|r| r.strip_suffix('"'))
            .filter(|t| !t.is_empty() && !t.contains('"'))
            .ok_or_else(|| {
                error(format!(
                    "malformed include `{}`; expected {INCLUDE_DIRECTIVE} \"path/relative/to/shaders.wgsl\"",
                    line.trim()
                ))
            })?;
        if !seen.insert(target.to_owned()) {
            out.push_str(&format!("// (\"{target}\" already included)\n"));
            continue;
        }
        let text = lookup(target).ok_or_else(|| {
            error(format!(
                "include of unknown file \"{target}\" (is it registered in gpu::shaders::SHADERS?)"
            ))
        })?;
        out.push_str(&format!("// begin include \"{target}\"\n"));
        expand_into(target, text, lookup, seen, out)?;
        out.push_str(&format!("// end include \"{target}\"\n"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE: &[(&str, &str)] = &[
        (
            "a.wgsl",
            "//!include \"common/b.wgsl\"\nconst A: f32 = B;\n",
        ),
        ("common/b.wgsl", "const B: f32 = 2.0;\n"),
        (
            "loop1.wgsl",
            "//!include \"loop2.wgsl\"\nconst L1: u32 = 1u;\n",
        ),
        (
            "loop2.wgsl",
            "//!include \"loop1.wgsl\"\nconst L2: u32 = 2u;\n",
        ),
    ];

    fn lookup(name: &str) -> Option<&'static str> {
        TABLE.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
    }

    #[test]
    fn include_is_expanded_once() {
        let source =
            "//!include \"a.wgsl\"\n  //!include \"common/b.wgsl\"  \nconst C: f32 = A + B;\n";
        let expanded = expand_with("main.wgsl", source, lookup).unwrap();
        assert_eq!(
            expanded.matches("const B: f32 = 2.0;").count(),
            1,
            "{expanded}"
        );
        assert_eq!(
            expanded.matches("const A: f32 = B;").count(),
            1,
            "{expanded}"
        );
        // b precedes a, which uses it.
        assert!(expanded.find("const B").unwrap() < expanded.find("const A").unwrap());
        validate_wgsl("main.wgsl", &expanded).unwrap();
    }

    #[test]
    fn include_cycles_terminate() {
        let expanded = expand_with("loop1.wgsl", lookup("loop1.wgsl").unwrap(), lookup).unwrap();
        assert_eq!(expanded.matches("const L1").count(), 1, "{expanded}");
        assert_eq!(expanded.matches("const L2").count(), 1, "{expanded}");
    }

    #[test]
    fn unknown_and_malformed_includes_are_errors() {
        for bad in [
            "//!include \"nope.wgsl\"\n",
            "//!include common/b.wgsl\n",
            "//!include \"\"\n",
            "//!include\n",
        ] {
            let err = expand_with("x.wgsl", bad, lookup).unwrap_err();
            assert!(
                matches!(&err, Error::Shader { name, message } if name == "x.wgsl" && message.starts_with("line 1:")),
                "{bad:?} gave {err}"
            );
        }
    }

    #[test]
    fn unknown_shader_name_is_an_error() {
        assert!(matches!(
            shader_source("does/not/exist.wgsl"),
            Err(Error::Shader { .. })
        ));
    }
}
