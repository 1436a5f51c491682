//! The `//!include` expansion and the naga validation of WGSL, written once for both of their
//! users: `build.rs`, which expands and validates every file under `shaders/` at build time,
//! and [`crate::gpu::shaders`], which does the same at run time (for the embedded files and for
//! a caller's own WGSL). It depends on `std` and naga only, so that the build script can
//! compile this very file (`#[path = "src/gpu/shaders/wgsl.rs"]`); the rules it implements
//! are documented in [`crate::gpu::shaders`].

use std::collections::HashSet;

/// The directive that starts an include line.
pub(crate) const INCLUDE_DIRECTIVE: &str = "//!include";

/// Why a WGSL file could not be expanded or validated: the file's name and the message
/// (naga's rendered diagnostic, or `line N: …` for an include).
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct WgslError {
    /// The name of the file (relative to `shaders/`) or of the caller's source.
    pub(crate) name: String,
    /// What went wrong.
    pub(crate) message: String,
    /// For a naga error, the 1-based line of the validated (expanded) text it points at.
    pub(crate) line: Option<u32>,
}

/// Where each line of an expanded text comes from: entry k is (file name, 1-based line in
/// that file) of line k + 1. A line that marks an include comes from the directive's line.
pub(crate) type Origins = Vec<(String, usize)>;

/// Expands the includes of `source` (named `name` in messages), looking each included file
/// up by its name relative to `shaders/` in `lookup`. Each file is included at most once per
/// expansion (`name` itself counts as included), so cycles terminate.
pub(crate) fn expand<'a>(
    name: &str,
    source: &str,
    lookup: impl Fn(&str) -> Option<&'a str> + Copy,
) -> Result<String, WgslError> {
    expand_traced(name, source, lookup).map(|(text, _)| text)
}

/// [`expand`], and where each line of the result comes from (for messages that name the file
/// and line a naga error is in).
pub(crate) fn expand_traced<'a>(
    name: &str,
    source: &str,
    lookup: impl Fn(&str) -> Option<&'a str> + Copy,
) -> Result<(String, Origins), WgslError> {
    let mut seen = HashSet::from([name.to_owned()]);
    let mut out = String::with_capacity(source.len());
    let mut origins = Origins::new();
    expand_into(name, source, lookup, &mut seen, &mut out, &mut origins)?;
    Ok((out, origins))
}

fn expand_into<'a>(
    name: &str,
    source: &str,
    lookup: impl Fn(&str) -> Option<&'a str> + Copy,
    seen: &mut HashSet<String>,
    out: &mut String,
    origins: &mut Origins,
) -> Result<(), WgslError> {
    for (index, line) in source.lines().enumerate() {
        let mut emit = |text: &str| {
            out.push_str(text);
            out.push('\n');
            origins.push((name.to_owned(), index + 1));
        };
        let Some(rest) = line.trim().strip_prefix(INCLUDE_DIRECTIVE) else {
            emit(line);
            continue;
        };
        let error = |message: String| WgslError {
            name: name.to_owned(),
            message: format!("line {}: {message}", index + 1),
            line: None,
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
            emit(&format!("// (\"{target}\" already included)"));
            continue;
        }
        let text = lookup(target).ok_or_else(|| {
            error(format!(
                "include of unknown file \"{target}\" (there is no such .wgsl file under shaders/)"
            ))
        })?;
        emit(&format!("// begin include \"{target}\""));
        expand_into(target, text, lookup, seen, out, origins)?;
        out.push_str(&format!("// end include \"{target}\"\n"));
        origins.push((name.to_owned(), index + 1));
    }
    Ok(())
}

/// Parses `source` (already expanded) with naga's WGSL front end and validates it with every
/// validation flag and every capability enabled; the error is naga's rendered diagnostic,
/// with a source excerpt, under the path `name`.
pub(crate) fn validate(name: &str, source: &str) -> Result<naga::Module, WgslError> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| WgslError {
        name: name.to_owned(),
        message: e.emit_to_string_with_path(source, name),
        line: first_line(e.labels().map(|(span, _)| span), source),
    })?;
    naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| WgslError {
        name: name.to_owned(),
        message: e.emit_to_string_with_path(source, name),
        line: first_line(e.spans().map(|(span, _)| *span), source),
    })?;
    Ok(module)
}

/// The 1-based line of `source` at which the first defined span starts (naga puts undefined,
/// default spans among the ones it reports, and leaves them out of its rendering too).
fn first_line(spans: impl Iterator<Item = naga::Span>, source: &str) -> Option<u32> {
    spans
        .filter(|span| span.is_defined())
        .map(|span| span.location(source).line_number)
        .next()
}

#[cfg(test)]
mod tests {
    use super::*;

    const INCLUDED: &str = "const A: f32 = 1.0;\nconst B: f32 = A;\n";

    fn lookup(name: &str) -> Option<&'static str> {
        (name == "inc.wgsl").then_some(INCLUDED)
    }

    #[test]
    fn origins_give_the_file_and_line_of_every_expanded_line() {
        let main =
            "// top\n//!include \"inc.wgsl\"\n//!include \"inc.wgsl\"\nconst C: f32 = B + ;\n";
        let (text, origins) = expand_traced("main.wgsl", main, lookup).unwrap();
        assert_eq!(text.lines().count(), origins.len());
        for (line, (file, n)) in text.lines().zip(&origins) {
            let from = if file == "main.wgsl" { main } else { INCLUDED };
            let original = from.lines().nth(n - 1).unwrap();
            if line.starts_with("// ") && original.starts_with(INCLUDE_DIRECTIVE) {
                // An include's markers stand for the directive's line.
                assert!(line.contains("\"inc.wgsl\""), "{line}");
            } else {
                assert_eq!(line, original);
            }
        }
        // naga's error points at line 4 of main.wgsl, whatever the includes put before it.
        let error = validate("main.wgsl", &text).unwrap_err();
        let line = error.line.expect("a parse error has a location");
        assert_eq!(origins[line as usize - 1], ("main.wgsl".to_owned(), 4));
    }
}
