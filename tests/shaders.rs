//! Every WGSL file on disk is registered in `gpu::shaders::SHADERS`, every registered file is
//! on disk with the same text, and every one of them validates with naga after include
//! expansion. Needs no GPU.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use crepuscular::Error;
use crepuscular::gpu::{SHADERS, shader_source, validate_wgsl};

fn shaders_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders")
}

/// Names (relative to `shaders/`, `/`-separated) of every `.wgsl` file below `dir`.
fn wgsl_files_on_disk(root: &Path, dir: &Path, out: &mut BTreeSet<String>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            wgsl_files_on_disk(root, &path, out);
        } else if path.extension().is_some_and(|ext| ext == "wgsl") {
            let relative = path.strip_prefix(root).unwrap();
            let name: Vec<String> = relative
                .components()
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            out.insert(name.join("/"));
        }
    }
}

fn on_disk() -> BTreeSet<String> {
    let root = shaders_dir();
    let mut names = BTreeSet::new();
    wgsl_files_on_disk(&root, &root, &mut names);
    names
}

#[test]
fn embedded_table_matches_the_shaders_directory() {
    let disk = on_disk();
    let table: BTreeSet<String> = SHADERS.iter().map(|(n, _)| n.to_string()).collect();
    assert_eq!(
        table.len(),
        SHADERS.len(),
        "a name appears twice in SHADERS"
    );
    let unregistered: Vec<_> = disk.difference(&table).collect();
    let missing: Vec<_> = table.difference(&disk).collect();
    assert!(
        unregistered.is_empty() && missing.is_empty(),
        "shaders on disk but not in src/gpu/shaders.rs SHADERS: {unregistered:?}; \
         in SHADERS but not under shaders/: {missing:?}"
    );
    // Each entry embeds its own file (not a copy-pasted neighbour's path).
    for (name, text) in SHADERS {
        let disk_text = std::fs::read_to_string(shaders_dir().join(name)).unwrap();
        assert_eq!(
            *text, disk_text,
            "SHADERS entry {name:?} embeds another file's text"
        );
    }
}

#[test]
fn every_shader_on_disk_validates_after_include_expansion() {
    let disk = on_disk();
    assert!(
        !disk.is_empty(),
        "no .wgsl files found under {}",
        shaders_dir().display()
    );
    let mut failures = Vec::new();
    for name in &disk {
        match shader_source(name).and_then(|source| validate_wgsl(name, &source)) {
            Ok(_) => eprintln!("ok: {name}"),
            Err(e) => failures.push(e.to_string()),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn broken_wgsl_is_rejected() {
    // A parse error, and a program that parses but fails validation (wrong return type).
    for (what, source) in [
        ("parse", "fn main( { return 1.0 }"),
        ("validation", "fn f() -> f32 { return 1u; }"),
    ] {
        match validate_wgsl("broken.wgsl", source) {
            Err(Error::Shader { name, message }) => {
                assert_eq!(name, "broken.wgsl");
                assert!(!message.trim().is_empty(), "{what}: empty diagnostic");
                eprintln!("{what} error, as expected:\n{message}");
            }
            Err(other) => panic!("{what}: expected Error::Shader, got {other}"),
            Ok(_) => panic!("{what}: a broken shader was accepted"),
        }
    }
}
