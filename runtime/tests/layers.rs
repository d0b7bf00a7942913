//! The library's layers hold: no module imports from a layer above its own. The layers, lowest
//! first: error and validate, model, maps, plan, sim, app. Each module's layer is the first
//! component of its path under src/; what `lib.rs` re-exports at the root counts as the layer it
//! comes from. Unit tests (`#[cfg(test)]` modules, inline or mounted) are held to their file's
//! layer too: a test that needs a higher layer (an integrator to check the plant, a scenario
//! file to build a run) belongs in the test crate, which sits above them all.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

const LAYERS: [&[&str]; 6] = [
    &["error", "validate"],
    &["model"],
    &["maps"],
    &["plan"],
    &["sim"],
    &["app"],
];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

/// The layer of each name `lib.rs` re-exports at the crate root (`pub use maps::Generic;`,
/// `pub use model::{PassiveLink, Robot};`, a group that rustfmt wrapped over several lines too).
fn root_names(lib: &str) -> HashMap<String, usize> {
    let mut names = HashMap::new();
    let code: String = lib
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("//"))
        .collect::<Vec<_>>()
        .join(" ");
    for statement in code.split(';').map(str::trim) {
        let Some(path) = statement.strip_prefix("pub use ") else {
            continue;
        };
        let path: String = path.split_whitespace().collect();
        let module = path.split("::").next().unwrap_or_default();
        let Some(layer) = layer_of(module) else { continue };
        let last = path.rsplit("::").next().unwrap_or_default();
        for name in last.trim_matches(['{', '}']).split(',').filter(|s| !s.is_empty()) {
            names.insert(name.to_string(), layer);
        }
    }
    names
}

/// Every `crate::NAME` a line of code reaches, as (NAME, layer); comments are skipped.
fn reached(code: &str, roots: &HashMap<String, usize>) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    for line in code.lines() {
        let line = line.trim_start();
        if line.starts_with("//") {
            continue;
        }
        for (i, _) in line.match_indices("crate::") {
            let before = line[..i].chars().next_back();
            if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '$') {
                continue;
            }
            let rest = &line[i + "crate::".len()..];
            if let Some(grouped) = rest.strip_prefix('{') {
                // a grouped import: each of its first components
                let group = grouped.split('}').next().unwrap_or_default();
                for part in group.split(',') {
                    let name = part.trim().split("::").next().unwrap_or_default().to_string();
                    if let Some(l) = layer_of(&name).or_else(|| roots.get(&name).copied()) {
                        out.push((name, l));
                    }
                }
                continue;
            }
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if let Some(l) = layer_of(&name).or_else(|| roots.get(&name).copied()) {
                out.push((name, l));
            }
        }
    }
    out
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every violation in the tree under `src`: (file, what it reaches, its layer, the reached layer).
fn violations(src: &Path) -> Vec<String> {
    let roots = root_names(&std::fs::read_to_string(src.join("lib.rs")).unwrap());
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files.sort();
    let mut found = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(src).unwrap();
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy();
        let Some(own) = layer_of(top.trim_end_matches(".rs")) else {
            continue; // lib.rs and main.rs sit above every layer
        };
        let text = std::fs::read_to_string(f).unwrap();
        for (name, layer) in reached(&text, &roots) {
            if layer > own {
                found.push(format!(
                    "{} (layer {}) reaches crate::{name} (layer {})",
                    rel.display(),
                    LAYERS[own][0],
                    LAYERS[layer][0]
                ));
            }
        }
    }
    found
}

#[test]
fn no_module_imports_from_a_higher_layer_not_even_its_tests() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found = violations(&src);
    assert!(found.is_empty(), "layer violations:\n{}", found.join("\n"));
}

/// The checker sees imports, grouped imports, inline paths, root re-exports and test modules,
/// and leaves comments alone.
#[test]
fn the_checker_catches_what_it_should() {
    let roots = root_names(
        "pub use maps::Generic;\npub use model::{PassiveLink, Robot};\npub use sim::{\n    track,\n    TrackConfig,\n};\n",
    );
    assert_eq!(roots.get("Robot"), Some(&1));
    assert_eq!(roots.get("Generic"), Some(&2));
    assert_eq!(roots.get("TrackConfig"), Some(&4));
    let code = "use crate::sim::simulate::Method;\nuse crate::{app::run, model::base};\n// crate::app in a comment\nlet g = crate::Generic::new(r);\nlet m = crate::plan::limits::X;\n#[cfg(test)]\nmod tests {\n    use crate::app::scenario::Scenario;\n}\n";
    let got: Vec<(String, usize)> = reached(code, &roots);
    let names: Vec<&str> = got.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["sim", "app", "model", "Generic", "plan", "app"]);
}
