//! The library's layers hold: no module imports from a layer above its own. The layers, lowest
//! first: error and validate, model, maps, plan, sim, app. Each module's layer is the first
//! component of its path under src/; what `lib.rs` re-exports at the root counts as the layer it
//! comes from. Unit tests (`#[cfg(test)]` modules, inline or mounted) are held to their file's
//! layer too: a test that needs a higher layer (an integrator to check the plant, a scenario
//! file to build a run) belongs in the test crate, which sits above them all.
//!
//! Within a layer, no two files import each other, directly or round a longer loop: each file's
//! imports (`crate::`, `super::`, `self::` and a `mod.rs`'s re-exports of its children, inline
//! test modules included) are resolved to the file that defines the module they name, and the
//! graph of those edges must have no cycle. A module folder's `mod.rs` that re-exports its
//! children is one node like any other, so a child importing through the re-export closes a loop.

use std::collections::{BTreeMap, BTreeSet, HashMap};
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

/// A file's text with comments, string literals and the brace characters `'{'` and `'}'`
/// blanked, so that braces and paths are those of the code.
fn code_only(text: &str) -> String {
    let b: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            while i < b.len() && b[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            i += 2;
            while i + 1 < b.len() && !(b[i] == '*' && b[i + 1] == '/') {
                i += 1;
            }
            i += 2;
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && !b[..i].last().is_some_and(|p| p.is_alphanumeric() || *p == '_')
        {
            // a raw string r"…" or r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&'"') {
                out.push(c);
                i += 1;
                continue;
            }
            j += 1;
            while j < b.len() && !(b[j] == '"' && (0..hashes).all(|h| b.get(j + 1 + h) == Some(&'#'))) {
                j += 1;
            }
            i = j + 1 + hashes;
            out.push_str("\"\"");
        } else if c == '"' {
            i += 1;
            while i < b.len() && b[i] != '"' {
                i += if b[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == '\'' && matches!(next, Some('{' | '}' | '"')) && b.get(i + 2) == Some(&'\'') {
            i += 3;
            out.push_str("' '");
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// The paths of a use tree starting at `s` (after its first `::`-separated prefix has been
/// read), expanded: `a::{b, c::{d, e}}` gives `a::b`, `a::c::d`, `a::c::e`.
fn expand(s: &str) -> Vec<Vec<String>> {
    fn tree(s: &[char], i: &mut usize) -> Vec<Vec<String>> {
        let mut prefix = Vec::new();
        loop {
            while *i < s.len() && s[*i].is_whitespace() {
                *i += 1;
            }
            if s.get(*i) == Some(&'{') {
                *i += 1;
                let mut all = Vec::new();
                loop {
                    for mut p in tree(s, i) {
                        let mut full = prefix.clone();
                        full.append(&mut p);
                        all.push(full);
                    }
                    while *i < s.len() && s[*i].is_whitespace() {
                        *i += 1;
                    }
                    match s.get(*i) {
                        Some(',') => *i += 1,
                        Some('}') => {
                            *i += 1;
                            return all;
                        }
                        _ => return all,
                    }
                    while *i < s.len() && s[*i].is_whitespace() {
                        *i += 1;
                    }
                    if s.get(*i) == Some(&'}') {
                        *i += 1;
                        return all;
                    }
                }
            }
            let start = *i;
            while *i < s.len() && (s[*i].is_alphanumeric() || s[*i] == '_' || s[*i] == '*') {
                *i += 1;
            }
            if *i == start {
                return vec![prefix];
            }
            prefix.push(s[start..*i].iter().collect());
            if s.get(*i) == Some(&':') && s.get(*i + 1) == Some(&':') {
                *i += 2;
            } else {
                return vec![prefix];
            }
        }
    }
    let chars: Vec<char> = s.chars().collect();
    tree(&chars, &mut 0)
}

/// The module path of a file under src/ (`app/bench/mod.rs` is `app::bench`); `None` for the
/// crate root's files.
fn module_of(rel: &Path) -> Option<Vec<String>> {
    let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
    let last = parts.pop()?;
    let stem = last.strip_suffix(".rs")?.to_string();
    if parts.is_empty() && (stem == "lib" || stem == "main") {
        return None;
    }
    if stem != "mod" {
        parts.push(stem);
    }
    Some(parts)
}

/// Every module a file's code names, as absolute module paths: each `crate::`, `super::` and
/// `self::` path (read in the inline module it sits in) and each `use` of a child module by its
/// bare name.
fn named_paths(module: &[String], text: &str, children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let code = code_only(text);
    let chars: Vec<char> = code.chars().collect();
    let mut found = Vec::new();
    // the inline modules open at each point: (brace depth inside them, name)
    let mut inline: Vec<(usize, String)> = Vec::new();
    let mut depth = 0usize;
    let mut i = 0;
    // the byte offset of each char
    let mut offs = Vec::with_capacity(chars.len() + 1);
    let mut o = 0;
    for c in &chars {
        offs.push(o);
        o += c.len_utf8();
    }
    offs.push(o);
    let word_at = |i: usize, w: &str| {
        code[offs[i]..].starts_with(w)
            && (i == 0 || !(chars[i - 1].is_alphanumeric() || chars[i - 1] == '_' || chars[i - 1] == '$'))
            && chars
                .get(i + w.chars().count())
                .is_some_and(|c| !(c.is_alphanumeric() || *c == '_'))
    };
    while i < chars.len() {
        let c = chars[i];
        if c == '{' {
            depth += 1;
        } else if c == '}' {
            if inline.last().is_some_and(|(d, _)| *d == depth) {
                inline.pop();
            }
            depth = depth.saturating_sub(1);
        } else if word_at(i, "mod") {
            // `mod name {` opens an inline module; `mod name;` mounts a file (no edge)
            let rest = &code[offs[i + 3]..];
            let name: String = rest
                .trim_start()
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let after = rest.trim_start()[name.len()..].trim_start();
            if !name.is_empty() && after.starts_with('{') {
                inline.push((depth + 1, name));
            }
        } else if word_at(i, "crate") || word_at(i, "super") || word_at(i, "self") || word_at(i, "use") {
            let mut here: Vec<String> = module.to_vec();
            here.extend(inline.iter().map(|(_, n)| n.clone()));
            let start = offs[i];
            let is_use = word_at(i, "use");
            let tail = if is_use {
                code[start + 3..].trim_start()
            } else {
                &code[start..]
            };
            for path in expand(tail) {
                let Some(abs) = resolve(&here, &path, is_use, children) else {
                    continue;
                };
                found.push(abs);
            }
            // past the word and its path's first segments (a `crate` after `use` is read again,
            // which only repeats an edge)
            i += if is_use { 3 } else { 1 };
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_' || chars[i] == ':') {
                i += 1;
            }
            continue;
        }
        i += 1;
    }
    found
}

/// An absolute module path for `path` read in module `here`; `None` for a path that leaves the
/// crate (std, a dependency) or names nothing.
fn resolve(here: &[String], path: &[String], is_use: bool, children: &BTreeSet<String>) -> Option<Vec<String>> {
    let first = path.first()?;
    let mut abs: Vec<String>;
    let rest: &[String];
    match first.as_str() {
        "crate" => {
            abs = Vec::new();
            rest = &path[1..];
        }
        "self" => {
            abs = here.to_vec();
            rest = &path[1..];
        }
        "super" => {
            abs = here.to_vec();
            let mut k = 0;
            while path.get(k).is_some_and(|p| p == "super") {
                abs.pop()?;
                k += 1;
            }
            rest = &path[k..];
        }
        child if is_use => {
            // `use name::…` in a module file: a child module of it, if one exists
            let mut m = here.to_vec();
            m.push(child.to_string());
            if !children.contains(&m.join("::")) {
                return None;
            }
            abs = here.to_vec();
            rest = path;
        }
        _ => return None,
    }
    if path.len() < 2 && first != "self" {
        return None;
    }
    abs.extend(rest.iter().cloned());
    Some(abs)
}

/// The import graph between the files of one layer: file → the files of the same layer whose
/// modules it names (a path names the file of its longest prefix that is a file's module).
fn file_graph(files: &BTreeMap<String, String>) -> BTreeMap<String, BTreeSet<String>> {
    let modules: BTreeMap<String, String> = files
        .keys()
        .filter_map(|f| module_of(Path::new(f)).map(|m| (m.join("::"), f.clone())))
        .collect();
    let known: BTreeSet<String> = modules.keys().cloned().collect();
    let mut graph = BTreeMap::new();
    for (file, text) in files {
        let Some(module) = module_of(Path::new(file)) else {
            continue;
        };
        let Some(own) = module.first().and_then(|m| layer_of(m)) else {
            continue;
        };
        let mut to = BTreeSet::new();
        for path in named_paths(&module, text, &known) {
            let target = (1..=path.len()).rev().find_map(|k| modules.get(&path[..k].join("::")));
            let Some(target) = target else { continue };
            let target_module = module_of(Path::new(target)).unwrap_or_default();
            let same_layer = target_module.first().and_then(|m| layer_of(m)) == Some(own);
            if target != file && same_layer {
                to.insert(target.clone());
            }
        }
        graph.insert(file.clone(), to);
    }
    graph
}

/// One cycle of `graph` for each strongly connected group of files that has one, each as the
/// files round the loop (the first repeated at the end).
fn cycles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // depth-first search from each file in order; a back edge to a file on the stack is a loop
    fn visit(
        f: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut HashMap<String, u8>,
        stack: &mut Vec<String>,
        out: &mut Vec<Vec<String>>,
    ) {
        state.insert(f.to_string(), 1);
        stack.push(f.to_string());
        for t in graph.get(f).into_iter().flatten() {
            match state.get(t.as_str()).copied().unwrap_or(0) {
                0 => visit(t, graph, state, stack, out),
                1 => {
                    let from = stack.iter().position(|s| s == t).unwrap_or(0);
                    let mut loop_ = stack[from..].to_vec();
                    loop_.push(t.clone());
                    out.push(loop_);
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(f.to_string(), 2);
    }
    let mut state = HashMap::new();
    let mut out = Vec::new();
    for f in graph.keys() {
        if state.get(f.as_str()).copied().unwrap_or(0) == 0 {
            visit(f, graph, &mut state, &mut Vec::new(), &mut out);
        }
    }
    out
}

/// Every file under src/ by its path relative to src/ ('/'-separated), with its text.
fn sources(src: &Path) -> BTreeMap<String, String> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    files
        .iter()
        .map(|f| {
            let rel = f.strip_prefix(src).unwrap();
            let rel: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            (rel.join("/"), std::fs::read_to_string(f).unwrap())
        })
        .collect()
}

/// The loops left, each named with its reason; the test fails when one goes away and its entry
/// stays, so the list cannot go stale.
/// - The closed loop's `Loop` (sim/simulate.rs) keeps its perturbed-signal methods in an
///   `impl Loop` block of its child perturb.rs, which imports the type from its parent;
///   splitting `Loop` into a file of its own that both import removes it.
const KNOWN_LOOPS: [&str; 1] = ["sim/simulate.rs -> sim/simulate/perturb.rs -> sim/simulate.rs"];

#[test]
fn no_two_files_of_a_layer_import_each_other() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let found: Vec<String> = cycles(&file_graph(&sources(&src)))
        .iter()
        .map(|c| c.join(" -> "))
        .collect();
    let new: Vec<&str> = found
        .iter()
        .map(String::as_str)
        .filter(|c| !KNOWN_LOOPS.contains(c))
        .collect();
    assert!(
        new.is_empty(),
        "import cycles between files of one layer:\n{}",
        new.join("\n")
    );
    for known in KNOWN_LOOPS {
        assert!(
            found.iter().any(|c| c == known),
            "{known} is gone: delete it from KNOWN_LOOPS"
        );
    }
}

/// On a synthetic tree: a direct pair, a loop through a folder's re-export, a loop through a
/// test module's `super::`, and grouped and nested imports are all found; imports across layers,
/// `mod` declarations, comments and strings are not edges.
#[test]
fn the_cycle_checker_finds_loops_and_only_loops() {
    let tree = |files: &[(&str, &str)]| -> BTreeMap<String, String> {
        files.iter().map(|(f, t)| (f.to_string(), t.to_string())).collect()
    };
    // a clean tree: a leaf, users of it, a mod.rs re-exporting its children, a comment and a
    // string naming the user
    let clean = tree(&[
        ("app/mod.rs", "pub mod bench;\npub mod run;\n"),
        (
            "app/bench/mod.rs",
            "pub mod inputs;\npub mod table;\npub use table::{pairs, Row};\n",
        ),
        (
            "app/bench/inputs.rs",
            "use crate::maps::FlatMaps;\n// crate::app::bench::table\nlet s = \"crate::app::bench::table::X\";\n",
        ),
        (
            "app/bench/table.rs",
            "use crate::app::bench::inputs::Inputs;\nuse crate::app::{paper::x, bench::inputs::inputs};\n",
        ),
        ("app/run.rs", "use crate::app::bench::pairs;\n"),
        ("maps/mod.rs", "use crate::app::run;\n"),
    ]);
    let g = file_graph(&clean);
    assert_eq!(
        g["app/bench/table.rs"].iter().map(String::as_str).collect::<Vec<_>>(),
        ["app/bench/inputs.rs", "app/mod.rs"],
        "a path is the file of its longest prefix that has one"
    );
    assert!(g["app/bench/inputs.rs"].is_empty(), "{g:?}");
    assert_eq!(
        g["app/bench/mod.rs"].iter().map(String::as_str).collect::<Vec<_>>(),
        ["app/bench/table.rs"]
    );
    assert!(g["maps/mod.rs"].is_empty(), "another layer is no edge: {g:?}");
    assert!(cycles(&g).is_empty(), "{:?}", cycles(&g));

    // a direct pair
    let mut pair = clean.clone();
    pair.insert(
        "app/bench/inputs.rs".into(),
        "use crate::app::bench::table::Row;\n".into(),
    );
    let c = cycles(&file_graph(&pair));
    assert_eq!(
        c,
        [["app/bench/inputs.rs", "app/bench/table.rs", "app/bench/inputs.rs"]]
    );

    // through the folder's re-export: table imports the re-export in mod.rs, which imports table
    let mut reexport = clean.clone();
    reexport.insert(
        "app/bench/table.rs".into(),
        "use crate::app::bench::{Row, inputs::Inputs};\n".into(),
    );
    let c = cycles(&file_graph(&reexport));
    assert_eq!(c, [["app/bench/mod.rs", "app/bench/table.rs", "app/bench/mod.rs"]]);

    // a longer loop closed by a test module: inputs' tests use run, run uses the table
    let mut tests = clean.clone();
    tests.insert(
        "app/bench/inputs.rs".into(),
        "fn f() {}\n#[cfg(test)]\nmod tests {\n    use super::f;\n    use crate::app::run::{\n        self,\n        y,\n    };\n}\n".into(),
    );
    let c = cycles(&file_graph(&tests));
    assert_eq!(c.len(), 1, "{c:?}");
    assert_eq!(
        c[0],
        [
            "app/bench/inputs.rs",
            "app/run.rs",
            "app/bench/mod.rs",
            "app/bench/table.rs",
            "app/bench/inputs.rs"
        ]
    );
}
