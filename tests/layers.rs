//! The library's layers (docs/ARCHITECTURE.md): each module imports only from the layers below
//! it — no import circles. Read from the sources: every `crate::MODULE` a file names.

use std::path::Path;

/// Lower layers first; a module may use only modules of a lower rank (and itself).
const LAYERS: [(&str, u32); 10] = [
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
