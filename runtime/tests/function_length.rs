//! No function in runtime/src is longer than 120 lines (from its `fn` line to its closing brace),
//! so that each one can be read at once. The exceptions are named in `EXCEPTIONS`, each with its
//! reason, and listed in docs/architecture.md.

use std::path::{Path, PathBuf};

/// The most lines a function may span.
const MAX_LINES: usize = 120;

/// (file under runtime/src, function name): functions allowed to be longer, with the reason
/// docs/architecture.md gives.
const EXCEPTIONS: &[(&str, &str)] = &[
    ("sim/dop853.rs", "step"),
    ("app/run.rs", "run_rows"),
    ("app/report/robust.rs", "draw_criterion"),
    ("app/report/figures.rs", "draw_time_figure"),
];

/// Every .rs file under `dir`, sorted.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            out.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    out.sort();
    out
}

/// The text with comments, string and character literals blanked (newlines kept), so that the
/// braces left are the code's own.
fn code_only(text: &str) -> Vec<u8> {
    let b = text.as_bytes();
    let mut out = b.to_vec();
    let mut i = 0;
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for c in &mut out[from..to] {
            if *c != b'\n' {
                *c = b' ';
            }
        }
    };
    while i < b.len() {
        match b[i] {
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let end = text[i..].find('\n').map_or(b.len(), |k| i + k);
                blank(&mut out, i, end);
                i = end;
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let end = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
                blank(&mut out, i, end);
                i = end;
            }
            b'r' if (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#'))
                && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')) =>
            {
                // a raw string r"…" or r#"…"#
                let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
                if b.get(i + 1 + hashes) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let close = format!("\"{}", "#".repeat(hashes));
                let start = i + 2 + hashes;
                let end = text[start..].find(&close).map_or(b.len(), |k| start + k + close.len());
                blank(&mut out, i, end);
                i = end;
            }
            b'"' => {
                let mut j = i + 1;
                while j < b.len() && b[j] != b'"' {
                    j += if b[j] == b'\\' { 2 } else { 1 };
                }
                blank(&mut out, i, j + 1);
                i = j + 1;
            }
            b'\'' => {
                // a character literal ('x', '\n', '\u{…}'), else a lifetime
                let end = if b.get(i + 1) == Some(&b'\\') {
                    text[i + 2..].find('\'').map(|k| i + 2 + k + 1)
                } else {
                    let c = text[i + 1..].chars().next().map_or(1, char::len_utf8);
                    (b.get(i + 1 + c) == Some(&b'\'')).then_some(i + 2 + c)
                };
                match end {
                    Some(e) => {
                        blank(&mut out, i, e);
                        i = e;
                    }
                    None => i += 1,
                }
            }
            _ => i += 1,
        }
    }
    out
}

/// (name, first line, lines spanned) of every function with a body in `text`.
fn functions(text: &str) -> Vec<(String, usize, usize)> {
    let code = code_only(text);
    let line_of = |pos: usize| code[..pos].iter().filter(|&&c| c == b'\n').count() + 1;
    let s = String::from_utf8_lossy(&code).into_owned();
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(k) = s[from..].find("fn ") {
        let at = from + k;
        from = at + 3;
        if at > 0 && (s.as_bytes()[at - 1].is_ascii_alphanumeric() || s.as_bytes()[at - 1] == b'_') {
            continue;
        }
        let name: String = s[at + 3..]
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        if name.is_empty() {
            continue;
        }
        // the body: the first `{` before any `;` (a declaration without a body ends at `;`)
        let rest = &s[at..];
        let (Some(open), semi) = (rest.find('{'), rest.find(';')) else {
            continue;
        };
        if semi.is_some_and(|c| c < open) {
            continue;
        }
        let mut depth = 0usize;
        let mut close = None;
        for (j, c) in rest[open..].bytes().enumerate() {
            match c {
                b'{' => depth += 1,
                b'}' => {
                    depth -= 1;
                    if depth == 0 {
                        close = Some(at + open + j);
                        break;
                    }
                }
                _ => {}
            }
        }
        let close = close.unwrap_or_else(|| panic!("unbalanced braces after fn {name}"));
        out.push((name, line_of(at), line_of(close) - line_of(at) + 1));
    }
    out
}

#[test]
fn the_scanner_measures_a_function_from_its_fn_line_to_its_brace() {
    let text = "fn a() {\n    let s = \"}}{\";\n    let c = '}';\n    // }\n}\nfn b<'x>(v: &'x str) -> &'x str {\n    r#\"{\"#;\n    v\n}\ntrait T { fn c(&self); }\n";
    let f = functions(text);
    assert_eq!(f, [("a".to_string(), 1, 5), ("b".to_string(), 6, 4)]);
}

#[test]
fn no_function_in_runtime_src_is_over_120_lines() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut long = Vec::new();
    let mut seen = 0;
    for path in sources(&root) {
        let rel = path.strip_prefix(&root).unwrap().to_string_lossy().replace('\\', "/");
        let text = std::fs::read_to_string(&path).unwrap();
        for (name, line, lines) in functions(&text) {
            seen += 1;
            let excepted = EXCEPTIONS.iter().any(|&(f, n)| f == rel && n == name);
            if lines > MAX_LINES && !excepted {
                long.push(format!("{rel}:{line} fn {name}: {lines} lines"));
            }
        }
    }
    assert!(seen > 500, "the scanner found {seen} functions");
    assert!(long.is_empty(), "over {MAX_LINES} lines:\n{}", long.join("\n"));
}
