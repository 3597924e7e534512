//! The layering of `src/` (README, "Design"; `src/lib.rs`): a module may use only modules of
//! lower layers, never one of its own layer or above, so there is no cycle and no upward
//! import. Every `crate::<module>` path in code (not in comments) is checked.

use std::path::Path;

/// The layers, lowest first. A module of layer k may use the modules of layers 0..k.
const LAYERS: &[&[&str]] = &[
    &["simd", "rng", "stats"],
    &["arm"],
    &["cmac"],
    &["gpu"],
    &["tasks"],
    &["learner"],
    &["experiment"],
    &["engine"],
    &["measures"],
    &["summary"],
    &["rundir"],
    &["train", "sweep", "simulate"],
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

/// The top-level module names that follow `crate::` in `code`.
fn crate_paths(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        let after = &rest[i + "crate::".len()..];
        let name: String = after.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
        if !name.is_empty() {
            out.push(name);
        }
        rest = after;
    }
    out
}

#[test]
fn modules_import_only_from_lower_layers() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut violations = Vec::new();
    let mut checked = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).unwrap();
        let first = rel.components().next().unwrap().as_os_str().to_string_lossy().trim_end_matches(".rs").to_string();
        if first == "lib" || first == "main" {
            continue;
        }
        let own =
            layer(&first).unwrap_or_else(|| panic!("src/{} belongs to module {first}, which is in no layer: add it to LAYERS and the README", rel.display()));
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.trim_start();
            if code.starts_with("//") {
                continue;
            }
            let code = code.split("//").next().unwrap_or("");
            for used in crate_paths(code) {
                let used = module_of_path(&used).to_string();
                if used == first {
                    continue;
                }
                checked += 1;
                match layer(&used) {
                    Some(l) if l < own => {}
                    Some(l) => violations.push(format!("src/{}:{}: {first} (layer {own}) uses {used} (layer {l})", rel.display(), n + 1)),
                    None => violations.push(format!("src/{}:{}: uses crate::{used}, which is in no layer", rel.display(), n + 1)),
                }
            }
        }
    }
    assert!(checked > 50, "only {checked} crate:: paths found: the scan is broken");
    assert!(violations.is_empty(), "imports against the layer order:\n{}", violations.join("\n"));
}

#[test]
fn the_scan_finds_an_upward_import() {
    // The checker itself: a line of the kind it must refuse is found.
    assert_eq!(crate_paths("use crate::engine::Engine; let x = crate::rundir::write_atomic;"), vec!["engine", "rundir"]);
    assert!(layer("arm").unwrap() < layer("engine").unwrap());
}
