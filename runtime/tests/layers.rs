//! The library's layers hold: no production module imports from a layer above its own. The
//! layers, lowest first: error and validate, model, maps, plan, sim, app. Each module's layer is
//! the first component of its path under src/; what `lib.rs` re-exports at the root counts as
//! the layer it comes from. Test code (`#[cfg(test)]` modules, inline or mounted) may reach up.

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

/// The production text of a file: everything before its `#[cfg(test)]` module.
fn production(text: &str) -> &str {
    match text.find("#[cfg(test)]\nmod ") {
        Some(i) => &text[..i],
        None => text,
    }
}

/// Files a parent mounts only under `#[cfg(test)]` (`#[cfg(test)] mod lagrange_check;`).
fn test_only_modules(dir: &Path, text: &str) -> Vec<PathBuf> {
    let lines: Vec<&str> = text.lines().map(str::trim).collect();
    lines
        .windows(2)
        .filter(|w| w[0] == "#[cfg(test)]")
        .filter_map(|w| w[1].strip_prefix("mod ").and_then(|m| m.strip_suffix(';')))
        .map(|m| dir.join(format!("{m}.rs")))
        .collect()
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
    let mut skip = Vec::new();
    for f in &files {
        skip.extend(test_only_modules(
            f.parent().unwrap(),
            &std::fs::read_to_string(f).unwrap(),
        ));
    }
    let mut found = Vec::new();
    for f in &files {
        let rel = f.strip_prefix(src).unwrap();
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy();
        let Some(own) = layer_of(top.trim_end_matches(".rs")) else {
            continue; // lib.rs and main.rs sit above every layer
        };
        if skip.contains(f) {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (name, layer) in reached(production(&text), &roots) {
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
fn no_production_module_imports_from_a_higher_layer() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found = violations(&src);
    assert!(found.is_empty(), "layer violations:\n{}", found.join("\n"));
}

/// The checker sees imports, grouped imports, inline paths and root re-exports, and leaves
/// comments and test modules alone.
#[test]
fn the_checker_catches_what_it_should() {
    let roots = root_names(
        "pub use maps::Generic;\npub use model::{PassiveLink, Robot};\npub use sim::{\n    track,\n    TrackConfig,\n};\n",
    );
    assert_eq!(roots.get("Robot"), Some(&1));
    assert_eq!(roots.get("Generic"), Some(&2));
    assert_eq!(roots.get("TrackConfig"), Some(&4));
    let code = "use crate::sim::simulate::Method;\nuse crate::{app::run, model::base};\n// crate::app in a comment\nlet g = crate::Generic::new(r);\nlet m = crate::plan::limits::X;\n#[cfg(test)]\nmod tests {\n    use crate::app::scenario::Scenario;\n}\n";
    let got: Vec<(String, usize)> = reached(production(code), &roots);
    let names: Vec<&str> = got.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["sim", "app", "model", "Generic", "plan"]);
    let lines = "#[cfg(test)]\nmod lagrange_check;\npub mod plant;\n";
    assert_eq!(
        test_only_modules(Path::new("m"), lines),
        [Path::new("m").join("lagrange_check.rs")]
    );
}
