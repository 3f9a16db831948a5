//! The library's layers (docs/ARCHITECTURE.md): each module imports only from the layers below
//! it, and inside `render/` no file and no stage (a folder or file right under it) imports one
//! that imports it back — no import circles. Read from the sources: every `crate::MODULE`,
//! `super::…` and (in a folder's mod.rs) child path a file names.

use std::path::Path;

/// Lower layers first; a module may use only modules of a lower rank (and itself).
const LAYERS: [(&str, u32); 11] = [
    ("gpu", 0),
    ("color", 0),
    ("metrics", 0),
    ("output", 1),
    ("profiler", 1),
    ("scene", 2),
    ("render", 3),
    ("reference", 4),
    ("viewer", 4),
    ("experiments", 5),
    ("cli", 6),
];

fn rank(module: &str) -> Option<u32> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|(_, r)| *r)
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn modules_import_only_from_the_layers_below() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut wrong = Vec::new();
    let mut checked = 0;
    for file in &files {
        let relative = file.strip_prefix(&src).unwrap();
        let first = relative
            .components()
            .next()
            .unwrap()
            .as_os_str()
            .to_string_lossy()
            .into_owned();
        let module = first.trim_end_matches(".rs");
        if module == "main" || module == "lib" {
            continue;
        }
        let own = rank(module)
            .unwrap_or_else(|| panic!("src/{module} is in no layer: add it to LAYERS and to docs/ARCHITECTURE.md"));
        let text = std::fs::read_to_string(file).unwrap();
        assert!(
            !text.contains("use crate::{"),
            "{}: name each crate module on its own",
            relative.display()
        );
        for (i, _) in text.match_indices("crate::") {
            let used: String = text[i + 7..]
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let Some(r) = rank(&used) else { continue };
            checked += 1;
            if used != module && r >= own {
                wrong.push(format!("src/{} uses crate::{used}", relative.display()));
            }
        }
    }
    assert!(checked > 50, "the check read the imports ({checked})");
    assert!(wrong.is_empty(), "imports against the layers:\n{}", wrong.join("\n"));
}

/// The module path of a file under src/ (`render/frame/mod.rs` → render::frame).
fn module_of(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let last = parts.pop().unwrap();
    if last != "mod.rs" {
        parts.push(last.trim_end_matches(".rs").to_string());
    }
    parts
}

/// Where each `super::…`, `crate::…` or child-module path of `text` leads, as module paths
/// (before resolution to a file: the longest prefix that is one).
fn paths_named(text: &str, module: &[String], is_folder: bool) -> Vec<Vec<String>> {
    // A unit module's own tests (`mod tests { use super::*; }`) are not the file's imports.
    let text = text.split("#[cfg(test)]\nmod tests").next().unwrap();
    // Comments (doc links included) name things; they import nothing.
    let text: String = text
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n");
    let text = text.as_str();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    // `super` of a file is its folder; of a folder's mod.rs, the folder's parent: both are
    // the module path less its last part.
    let parent: Vec<String> = module[..module.len() - 1].to_vec();
    let mut found = Vec::new();
    let mut push = |base: &[String], rest: &str| {
        // `a::b::{c, d::e}` → a::b::c, a::b::d; `a::b` → a::b
        let mut path = base.to_vec();
        let mut rest = rest;
        loop {
            if let Some(group) = rest.strip_prefix('{') {
                let inner = &group[..group.find('}').unwrap_or(group.len())];
                for item in inner.split(',') {
                    let name = ident(item.trim());
                    if !name.is_empty() && name != "self" {
                        found.push([&path[..], &[name]].concat());
                    }
                }
                found.push(path);
                return;
            }
            let name = ident(rest);
            if name.is_empty() {
                found.push(path);
                return;
            }
            path.push(name.clone());
            rest = &rest[name.len()..];
            match rest.strip_prefix("::") {
                Some(r) => rest = r,
                None => {
                    found.push(path);
                    return;
                }
            }
        }
    };
    for (i, _) in text.match_indices("super::") {
        let before = text[..i].chars().next_back().unwrap_or(' ');
        if before.is_ascii_alphanumeric() || before == '_' || before == ':' {
            continue;
        }
        push(&parent, &text[i + 7..]);
    }
    for (i, _) in text.match_indices("crate::") {
        push(&[], &text[i + 7..]);
    }
    if is_folder {
        // A folder's mod.rs names its own files by their bare names (`use stats::Pass`).
        for (i, _) in text.match_indices("::") {
            let start = text[..i]
                .rfind(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .map_or(0, |s| s + 1);
            let name = &text[start..i];
            let before = text[..start].chars().next_back().unwrap_or(' ');
            if !name.is_empty() && before != ':' {
                push(module, &text[start..]);
            }
        }
    }
    found
}

#[test]
fn the_renderer_has_no_import_circles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    rust_files(&src.join("render"), &mut files);
    let modules: Vec<(Vec<String>, std::path::PathBuf)> = files
        .iter()
        .map(|f| (module_of(f.strip_prefix(&src).unwrap()), f.clone()))
        .collect();
    let key = |m: &[String]| m.join("::");
    let known: std::collections::BTreeSet<String> = modules.iter().map(|(m, _)| key(m)).collect();
    // Each file → the files it names (the longest named prefix that is a file of render/).
    let mut edges: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> = Default::default();
    for (module, file) in &modules {
        let me = key(module);
        // render/mod.rs only declares and re-exports the stages; wgsl_twins is a test.
        if me == "render" || me == "render::wgsl_twins" {
            continue;
        }
        let is_folder = file.file_name().unwrap() == "mod.rs";
        let text = std::fs::read_to_string(file).unwrap();
        let named = paths_named(&text, module, is_folder);
        for path in named {
            let target = (1..=path.len())
                .rev()
                .map(|n| path[..n].join("::"))
                .find(|p| known.contains(p));
            if let Some(t) = target
                && t != me
                && t != "render"
            {
                edges.entry(me.clone()).or_default().insert(t);
            }
        }
    }
    assert!(
        edges.values().map(|e| e.len()).sum::<usize>() > 40,
        "the check read the imports: {edges:?}"
    );
    // Folder level: a stage (a folder or file right under render/) names the stages it uses.
    let stage = |m: &str| m.split("::").nth(1).unwrap_or("").to_string();
    let mut stages: std::collections::BTreeMap<String, std::collections::BTreeSet<String>> = Default::default();
    for (from, to) in &edges {
        for t in to {
            if stage(from) != stage(t) {
                stages.entry(stage(from)).or_default().insert(stage(t));
            }
        }
    }
    for (name, graph) in [("files", &edges), ("stages", &stages)] {
        let circles = circles(graph);
        assert!(circles.is_empty(), "import circles among render/'s {name}: {circles:?}");
    }
}

/// The circles of a directed graph, one path each (a → … → a), found by depth-first search.
fn circles(graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>) -> Vec<String> {
    fn visit(
        node: &str,
        graph: &std::collections::BTreeMap<String, std::collections::BTreeSet<String>>,
        stack: &mut Vec<String>,
        done: &mut std::collections::BTreeSet<String>,
        found: &mut Vec<String>,
    ) {
        if let Some(at) = stack.iter().position(|n| n == node) {
            found.push([&stack[at..], &[node.to_string()]].concat().join(" → "));
            return;
        }
        if !done.insert(node.to_string()) {
            return;
        }
        stack.push(node.to_string());
        for next in graph.get(node).into_iter().flatten() {
            visit(next, graph, stack, done, found);
        }
        stack.pop();
    }
    let (mut done, mut found) = (Default::default(), Vec::new());
    for node in graph.keys() {
        visit(node, graph, &mut Vec::new(), &mut done, &mut found);
    }
    found
}
