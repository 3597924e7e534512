//! The layering of `src/` (README, "Design"; `src/lib.rs`): a module may use only modules of
//! lower layers, never one of its own layer or above, so there is no cycle and no upward
//! import. Every `crate::<module>` path in code (not in comments) is checked.

use std::path::Path;

/// The layers, lowest first. A module of layer k may use the modules of layers 0..k.
const LAYERS: &[&[&str]] = &[
    &["simd", "rng", "stats"],
    &["arm"],
    &["cmac", "render"],
    &["gpu"],
    &["tasks"],
    &["learner"],
    &["experiment"],
    &["engine"],
    &["measures"],
    &["summary"],
    &["rundir"],
    &["train", "sweep", "simulate", "replay", "env"],
    &["agent"],
    &["report"],
    &["error"],
];

/// `multiversion!` is exported at the crate root but defined in `simd`.
fn module_of_path(name: &str) -> &str {
    match name {
        "multiversion" => "simd",
        other => other,
    }
}

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The top-level module names that `code` reaches through `crate::`, with the byte offset of
/// each: `crate::a::X` gives `a`, a grouped `crate::{a::X, b, c::{D, E}}` gives `a`, `b` and
/// `c` (over several lines too).
fn crate_paths(code: &str) -> Vec<(String, usize)> {
    let ident = |s: &str| -> String { s.trim_start().chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect() };
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = code[from..].find("crate::") {
        let at = from + i;
        let after = &code[at + "crate::".len()..];
        if let Some(group) = after.strip_prefix('{') {
            // The items of the group at its top level, up to its closing brace; each at the
            // offset where its name begins.
            let base = at + "crate::{".len();
            let item = |a: usize, b: usize| -> (String, usize) {
                let text = &group[a..b];
                (ident(text), base + a + (text.len() - text.trim_start().len()))
            };
            let (mut depth, mut item_start) = (0usize, 0usize);
            for (k, c) in group.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        out.push(item(item_start, k));
                        break;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        out.push(item(item_start, k));
                        item_start = k + 1;
                    }
                    _ => {}
                }
            }
        } else {
            out.push((ident(after), at));
        }
        from = at + "crate::".len();
    }
    out.retain(|(name, _)| !name.is_empty());
    out
}

/// Every use of a module of the same or a higher layer in `files` (path under `src/`, text),
/// and how many `crate::` paths were checked.
fn violations(files: &[(String, String)]) -> (usize, Vec<String>) {
    let mut found = Vec::new();
    let mut checked = 0;
    for (rel, text) in files {
        let first = rel.split('/').next().unwrap().trim_end_matches(".rs").to_string();
        if first == "lib" || first == "main" {
            continue;
        }
        let own = layer(&first).unwrap_or_else(|| panic!("src/{rel} belongs to module {first}, which is in no layer: add it to LAYERS and docs/design.md"));
        // Comments out, lines kept, so that offsets still give line numbers.
        let code: String =
            text.lines().map(|l| if l.trim_start().starts_with("//") { "" } else { l.split("//").next().unwrap_or("") }).collect::<Vec<_>>().join("\n");
        for (used, at) in crate_paths(&code) {
            let used = module_of_path(&used).to_string();
            if used == first {
                continue;
            }
            checked += 1;
            let line = code[..at].matches('\n').count() + 1;
            match layer(&used) {
                Some(l) if l < own => {}
                Some(l) => found.push(format!("src/{rel}:{line}: {first} (layer {own}) uses {used} (layer {l})")),
                None => found.push(format!("src/{rel}:{line}: uses crate::{used}, which is in no layer")),
            }
        }
    }
    (checked, found)
}

#[test]
fn modules_import_only_from_lower_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    let files: Vec<(String, String)> =
        paths.iter().map(|p| (p.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/"), std::fs::read_to_string(p).unwrap())).collect();
    let (checked, found) = violations(&files);
    assert!(checked > 50, "only {checked} crate:: paths found: the scan is broken");
    assert!(found.is_empty(), "imports against the layer order:\n{}", found.join("\n"));
}

#[test]
fn the_scan_refuses_an_upward_import_plain_or_grouped() {
    assert_eq!(crate_paths("use crate::engine::Engine; let x = crate::rundir::write_atomic;"), vec![("engine".into(), 4), ("rundir".into(), 35)]);
    let grouped: Vec<String> = crate_paths("use crate::{\n    arm::World,\n    cmac::{Encoder, QTable},\n    rng,\n};").into_iter().map(|(n, _)| n).collect();
    assert_eq!(grouped, ["arm", "cmac", "rng"]);
    // A file of `arm` (layer 1) that reaches `engine` (layer 7) through a grouped import on
    // its third line, and `simd` (layer 0) legitimately; a comment naming `report` is not code.
    let files =
        vec![("arm/mod.rs".to_string(), "//! uses crate::report in a comment only\nuse crate::{\n    engine::Engine,\n    simd::F32s,\n};\n".to_string())];
    let (checked, found) = violations(&files);
    assert_eq!(checked, 2);
    assert_eq!(found, ["src/arm/mod.rs:3: arm (layer 1) uses engine (layer 7)"]);
}
