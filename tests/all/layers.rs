//! The library's modules import only downward (docs/ARCHITECTURE.md): each top-level
//! module of `src/` may name, through `crate::`, only modules of its own layer or of the
//! layers below it.

use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

/// The layers, bottom to top.
const LAYERS: &[&[&str]] = &[
    &["simd", "lanewise"],
    &["ray", "voxel"],
    &["frame"],
    &["grid"],
    &["families"],
    &["walk"],
    &["packet"],
    &["batch"],
    &["project"],
    &["seed"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|layer| layer.contains(&module))
}

/// The top-level modules that `text` names through `crate::` (comments left out),
/// including those of grouped imports (`use crate::{a::B, c::D}`).
fn named_modules(text: &str) -> Vec<String> {
    let code: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n");
    let mut out = Vec::new();
    let mut rest = code.as_str();
    while let Some(at) = rest.find("crate::") {
        rest = &rest[at + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            for part in group[..end].split(',') {
                let name: String = part
                    .trim()
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                out.push(name);
            }
        } else {
            let name: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            out.push(name);
        }
    }
    out.retain(|n| !n.is_empty());
    out
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn modules_import_only_downward() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut upward = BTreeMap::new();
    let mut seen = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let top = rel
            .iter()
            .next()
            .unwrap()
            .to_string_lossy()
            .replace(".rs", "");
        if top == "lib" {
            continue; // the root re-exports every layer
        }
        let own = layer_of(&top).unwrap_or_else(|| panic!("{top} is in no layer"));
        let text = fs::read_to_string(file).unwrap();
        for module in named_modules(&text) {
            // Names at the crate root other than modules (re-exports) sit at the top.
            let layer = layer_of(&module).unwrap_or(LAYERS.len());
            seen += 1;
            if layer > own {
                upward
                    .entry(rel.display().to_string())
                    .or_insert_with(Vec::new)
                    .push(module);
            }
        }
    }
    assert!(
        seen > 50,
        "only {seen} imports found: is the parser broken?"
    );
    assert!(upward.is_empty(), "upward imports: {upward:?}");
}

#[test]
fn the_parser_finds_plain_and_grouped_imports() {
    let text = "use crate::grid::X;\n// crate::batch in a comment\nuse crate::{walk::Y, packet::{Z}};\nfn f() { crate::seed::g() }";
    assert_eq!(named_modules(text), ["grid", "walk", "packet", "seed"]);
}
