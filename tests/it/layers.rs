//! The layering of `src/` (README, "Design"; `src/lib.rs`): a module may use only modules of
//! lower layers, never one of its own layer or above, so there is no cycle and no upward
//! import. Every `crate::<module>` path in code (not in comments) is checked.

use std::path::Path;

/// The layers, lowest first. A module of layer k may use the modules of layers 0..k.
const LAYERS: &[&[&str]] = &[
    &["simd", "rng", "stats", "memory", "threads"],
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
        let own = layer(&first)
            .unwrap_or_else(|| panic!("src/{rel} belongs to module {first}, which is in no layer: add it to LAYERS and docs/design.md"));
        // Comments out, lines kept, so that offsets still give line numbers.
        let code: String = text
            .lines()
            .map(|l| if l.trim_start().starts_with("//") { "" } else { l.split("//").next().unwrap_or("") })
            .collect::<Vec<_>>()
            .join("\n");
        for (used, at) in crate_paths(&code) {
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

/// Every `.rs` file under `src/`: (its path under `src/`, its text).
fn src_files() -> Vec<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut paths = Vec::new();
    rust_files(&src, &mut paths);
    paths
        .iter()
        .map(|p| (p.strip_prefix(&src).unwrap().to_string_lossy().replace('\\', "/"), std::fs::read_to_string(p).unwrap()))
        .collect()
}

#[test]
fn modules_import_only_from_lower_layers() {
    let files = src_files();
    let (checked, found) = violations(&files);
    assert!(checked > 50, "only {checked} crate:: paths found: the scan is broken");
    assert!(found.is_empty(), "imports against the layer order:\n{}", found.join("\n"));
}

#[test]
fn the_scan_refuses_an_upward_import_plain_or_grouped() {
    assert_eq!(
        crate_paths("use crate::engine::Engine; let x = crate::rundir::write_atomic;"),
        vec![("engine".into(), 4), ("rundir".into(), 35)]
    );
    let grouped: Vec<String> =
        crate_paths("use crate::{\n    arm::World,\n    cmac::{Encoder, QTable},\n    rng,\n};").into_iter().map(|(n, _)| n).collect();
    assert_eq!(grouped, ["arm", "cmac", "rng"]);
    // A file of `arm` (layer 1) that reaches `engine` (layer 7) through a grouped import on
    // its third line, and `simd` (layer 0) legitimately; a comment naming `report` is not code.
    let files = vec![(
        "arm/mod.rs".to_string(),
        "//! uses crate::report in a comment only\nuse crate::{\n    engine::Engine,\n    simd::F32s,\n};\n".to_string(),
    )];
    let (checked, found) = violations(&files);
    assert_eq!(checked, 2);
    assert_eq!(found, ["src/arm/mod.rs:3: arm (layer 1) uses engine (layer 7)"]);
}

/// The submodule of top-level module `top` that file `rel` (a path under `src/`) belongs to,
/// and whether `super::` in it names `top` (a file directly under `top/`, or a submodule's
/// own `mod.rs`).
fn submodule_of(rel: &str) -> Option<(String, String, bool)> {
    let parts: Vec<&str> = rel.split('/').collect();
    match parts.as_slice() {
        [top, file] if *file != "mod.rs" => Some((top.to_string(), file.trim_end_matches(".rs").to_string(), true)),
        [top, sub, rest @ ..] if !rest.is_empty() => Some((top.to_string(), sub.to_string(), rest == ["mod.rs"])),
        _ => None,
    }
}

/// The edges between the submodules of each top-level module: (top, from, to) for every
/// `super::<to>` (where super is `top`) and `crate::<top>::<to>` path in code.
fn submodule_edges(files: &[(String, String)]) -> Vec<(String, String, String)> {
    let siblings: std::collections::BTreeSet<(String, String)> =
        files.iter().filter_map(|(rel, _)| submodule_of(rel)).map(|(t, s, _)| (t, s)).collect();
    let ident = |s: &str| -> String { s.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect() };
    let mut edges = Vec::new();
    for (rel, text) in files {
        let Some((top, sub, super_is_top)) = submodule_of(rel) else { continue };
        let code: String = text
            .lines()
            .map(|l| if l.trim_start().starts_with("//") { "" } else { l.split("//").next().unwrap_or("") })
            .collect::<Vec<_>>()
            .join("\n");
        let mut targets = Vec::new();
        if super_is_top {
            targets.extend(code.match_indices("super::").map(|(i, _)| ident(&code[i + "super::".len()..])));
            // `use super::{a::X, b}`: each item of the group.
            for (i, _) in code.match_indices("super::{") {
                let group = &code[i + "super::{".len()..];
                let end = group.find('}').unwrap_or(group.len());
                targets.extend(group[..end].split(',').map(|item| ident(item.trim_start())));
            }
        }
        let prefix = format!("crate::{top}::");
        targets.extend(code.match_indices(&prefix).map(|(i, _)| ident(&code[i + prefix.len()..])));
        for to in targets {
            if to != sub && siblings.contains(&(top.clone(), to.clone())) {
                edges.push((top.clone(), sub.clone(), to));
            }
        }
    }
    edges.sort();
    edges.dedup();
    edges
}

/// A cycle among the edges, if there is one, as the modules on it.
fn a_cycle(edges: &[(String, String, String)]) -> Option<Vec<String>> {
    let mut next: std::collections::BTreeMap<String, Vec<String>> = Default::default();
    for (top, from, to) in edges {
        next.entry(format!("{top}::{from}")).or_default().push(format!("{top}::{to}"));
    }
    fn visit(
        n: &str,
        next: &std::collections::BTreeMap<String, Vec<String>>,
        path: &mut Vec<String>,
        done: &mut std::collections::BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(k) = path.iter().position(|p| p == n) {
            return Some(path[k..].iter().cloned().chain([n.to_string()]).collect());
        }
        if done.contains(n) {
            return None;
        }
        path.push(n.to_string());
        for m in next.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, next, path, done) {
                return Some(c);
            }
        }
        path.pop();
        done.insert(n.to_string());
        None
    }
    let mut done = Default::default();
    next.keys().find_map(|n| visit(n, &next, &mut Vec::new(), &mut done))
}

/// Property: within each module, its submodules use one another without a circle (a circle
/// would make neither the lower one).
#[test]
fn submodules_use_one_another_without_a_circle() {
    let files = src_files();
    let edges = submodule_edges(&files);
    assert!(edges.len() > 30, "only {} edges between submodules found: the scan is broken", edges.len());
    assert_eq!(a_cycle(&edges), None, "submodules in a circle");
}

#[test]
fn the_submodule_scan_finds_a_circle() {
    let files = vec![
        ("report/figures.rs".to_string(), "use super::load::RunData;\n".to_string()),
        ("report/load.rs".to_string(), "// super::figures in a comment\nlet x = super::figures::PLOTTABLE;\n".to_string()),
        ("report/claims.rs".to_string(), "use super::{load::RunData, figures};\n".to_string()),
        ("arm/lanes/mod.rs".to_string(), "use super::choice::chosen;\n".to_string()),
        ("arm/choice.rs".to_string(), "use crate::arm::lanes::LaneKernel;\n".to_string()),
    ];
    let edges = submodule_edges(&files);
    assert!(edges.contains(&("report".into(), "claims".into(), "figures".into())), "{edges:?}");
    assert!(edges.contains(&("arm".into(), "lanes".into(), "choice".into())), "{edges:?}");
    let cycle = a_cycle(&edges).expect("a circle");
    assert_eq!(cycle, ["arm::choice", "arm::lanes", "arm::choice"]);
    let without: Vec<_> = edges.into_iter().filter(|e| e.1 != "load" && e.1 != "lanes").collect();
    assert_eq!(a_cycle(&without), None);
}
