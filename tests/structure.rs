//! The shape of the house, checked: the library declares no CLI module and
//! nothing outside the binary imports it; the modules import each other one
//! way only (no cycle); no source file under src/ over 1,000 lines; no function over
//! 120 lines outside tests, in Rust and in WGSL; the library builds without
//! clap and indicatif. Each checker is first shown to catch what it looks
//! for on a made-up input, so that a green run means something.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

const MAX_FILE_LINES: usize = 1000;
const MAX_FN_LINES: usize = 120;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` whose name ends in `ext`, sorted.
fn files(dir: &Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == ext) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The text with comments, string and char literals blanked (same line
/// count), so that braces and `crate::` inside them do not count.
fn code_only(src: &str) -> String {
    let b = src.as_bytes();
    let mut out = String::with_capacity(src.len());
    let mut i = 0;
    while i < b.len() {
        let rest = &src[i..];
        if rest.starts_with("//") {
            let end = rest.find('\n').map_or(b.len(), |n| i + n);
            i = end;
        } else if rest.starts_with("/*") {
            let end = rest.find("*/").map_or(b.len(), |n| i + n + 2);
            out.extend(src[i..end].chars().filter(|&c| c == '\n'));
            i = end;
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            out.extend(src[i..j.min(b.len())].chars().filter(|&c| c == '\n'));
            out.push_str("\"\"");
            i = j + 1;
        } else if b[i] == b'\'' && rest.len() >= 3 {
            // A char literal ('x', '\n', '\''); a lifetime has no closing quote.
            let close = if b[i + 1] == b'\\' {
                rest[2..].find('\'').map(|n| n + 2)
            } else {
                rest[1..].chars().next().and_then(|c| {
                    let at = 1 + c.len_utf8();
                    (rest.as_bytes().get(at) == Some(&b'\'')).then_some(at)
                })
            };
            match close {
                Some(c) => {
                    out.push_str("' '");
                    i += c + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            let c = rest.chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// (name, first line, length in lines) of every `fn` with a body, in Rust
/// or WGSL text. Rust test modules (`#[cfg(test)]` to the end of the file)
/// are left out.
fn functions(src: &str) -> Vec<(String, usize, usize)> {
    let code = code_only(src);
    let lines: Vec<&str> = code.lines().collect();
    let end = lines
        .iter()
        .position(|l| l.trim_start().starts_with("#[cfg(test)]"))
        .unwrap_or(lines.len());
    let mut out = Vec::new();
    for (i, line) in lines[..end].iter().enumerate() {
        let Some(at) = find_fn(line) else { continue };
        let name: String = line[at + 3..]
            .trim_start()
            .chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect();
        let (mut depth, mut opened) = (0i64, false);
        'scan: for (j, l) in lines.iter().enumerate().skip(i) {
            let from = if j == i { at } else { 0 };
            for c in l[from..].chars() {
                match c {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    ';' if !opened => break 'scan,
                    _ => {}
                }
                if opened && depth == 0 {
                    out.push((name.clone(), i + 1, j - i + 1));
                    break 'scan;
                }
            }
        }
    }
    out
}

/// Where a line declares a function: `fn` after nothing but qualifiers
/// (`pub(crate)`, `const`, `async`, `unsafe`, WGSL attributes).
fn find_fn(line: &str) -> Option<usize> {
    let mut at = 0;
    for w in line.split(' ') {
        if w == "fn" {
            return Some(at);
        }
        let qualifier = w.is_empty()
            || w.starts_with("pub")
            || w.starts_with('@')
            || matches!(w, "const" | "async" | "unsafe" | "extern" | "\"\"");
        if !qualifier {
            return None;
        }
        at += w.len() + 1;
    }
    None
}

/// The top-level module a source file belongs to (`src/gpu/runner.rs` ->
/// `gpu`, `src/engine.rs` -> `engine`).
fn module_of(src_dir: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src_dir).unwrap();
    let first = rel.components().next().unwrap().as_os_str();
    Path::new(first)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .into_owned()
}

/// module -> the modules it names as `crate::m` in code (not comments).
fn import_graph(sources: &[(String, String)]) -> BTreeMap<String, BTreeSet<String>> {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (module, text) in sources {
        let code = code_only(text);
        let edges = g.entry(module.clone()).or_default();
        for (at, _) in code.match_indices("crate::") {
            let name: String = code[at + 7..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !name.is_empty() && name != *module {
                edges.insert(name);
            }
        }
    }
    g
}

/// A cycle in the graph as a path `a -> b -> a`, if there is one.
fn find_cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        path: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        match state.get(n) {
            Some(2) => return None,
            Some(1) => {
                let from = path.iter().position(|p| p == n).unwrap();
                let mut c = path[from..].to_vec();
                c.push(n.to_string());
                return Some(c);
            }
            _ => {}
        }
        state.insert(n.to_string(), 1);
        path.push(n.to_string());
        for m in g.get(n).into_iter().flatten() {
            if let Some(c) = visit(m, g, state, path) {
                return Some(c);
            }
        }
        path.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    g.keys()
        .find_map(|n| visit(n, g, &mut state, &mut Vec::new()))
}

fn library_sources() -> Vec<(String, String)> {
    let src = root().join("src");
    files(&src, "rs")
        .into_iter()
        .filter(|f| !f.starts_with(src.join("cli")) && !f.ends_with("main.rs"))
        .map(|f| (module_of(&src, &f), fs::read_to_string(&f).unwrap()))
        .collect()
}

#[test]
fn the_checkers_catch_what_they_look_for() {
    let long = format!("fn big() {{\n{}}}\n", "    let a = '{';\n".repeat(130));
    assert_eq!(functions(&long), vec![("big".to_string(), 1, 132)]);
    let wgsl = "fn f(a: f32) -> f32 {\n  if a > 0.0 {\n    return a;\n  }\n  return -a;\n}\n";
    assert_eq!(functions(wgsl), vec![("f".to_string(), 1, 6)]);
    let decl = "pub(crate) const fn g<'a>(x: &'a str) -> usize;\nfn h() { \"}\" }\n";
    assert_eq!(functions(decl), vec![("h".to_string(), 2, 1)]);
    let tests = "fn a() {}\n#[cfg(test)]\nmod tests { fn b() {} }\n";
    assert_eq!(functions(tests).len(), 1);
    let g = import_graph(&[
        ("a".into(), "use crate::b::X; // crate::c\n".into()),
        ("b".into(), "fn f() { crate::a::g() }".into()),
        ("c".into(), "/// crate::a\nfn f() {}".into()),
    ]);
    assert_eq!(
        find_cycle(&g),
        Some(vec!["a".into(), "b".into(), "a".into()])
    );
    let mut g = g;
    g.get_mut("b").unwrap().clear();
    assert_eq!(find_cycle(&g), None);
}

#[test]
fn the_library_declares_no_cli_module_and_nothing_imports_it() {
    let lib = fs::read_to_string(root().join("src/lib.rs")).unwrap();
    let lib = code_only(&lib);
    assert!(
        !lib.lines().any(|l| l.contains("mod cli")),
        "src/lib.rs declares a CLI module"
    );
    for (module, text) in library_sources() {
        let code = code_only(&text);
        assert!(
            !code.contains("crate::cli") && !code.contains("sdsweep::cli"),
            "library module {module} imports the binary's cli"
        );
    }
}

#[test]
fn library_modules_import_each_other_one_way() {
    let g = import_graph(&library_sources());
    assert!(g.len() >= 10, "found only {} modules", g.len());
    if let Some(c) = find_cycle(&g) {
        panic!("import cycle between modules: {}", c.join(" -> "));
    }
}

#[test]
fn no_source_file_over_1000_lines() {
    let mut long = Vec::new();
    for f in files(&root().join("src"), "rs") {
        let n = fs::read_to_string(&f).unwrap().lines().count();
        if n > MAX_FILE_LINES {
            long.push(format!("{} ({n} lines)", f.display()));
        }
    }
    assert!(
        long.is_empty(),
        "files over {MAX_FILE_LINES} lines: {long:?}"
    );
}

#[test]
fn no_function_over_120_lines_outside_tests() {
    let mut long = Vec::new();
    let mut seen = 0;
    for dir in ["src", "examples", "benches"] {
        for f in files(&root().join(dir), "rs") {
            for (name, line, n) in functions(&fs::read_to_string(&f).unwrap()) {
                seen += 1;
                if n > MAX_FN_LINES {
                    long.push(format!("{}:{line} {name} ({n} lines)", f.display()));
                }
            }
        }
    }
    for f in files(&root().join("shaders"), "wgsl") {
        for (name, line, n) in functions(&fs::read_to_string(&f).unwrap()) {
            seen += 1;
            if n > MAX_FN_LINES {
                long.push(format!("{}:{line} {name} ({n} lines)", f.display()));
            }
        }
    }
    assert!(seen > 300, "found only {seen} functions");
    assert!(
        long.is_empty(),
        "functions over {MAX_FN_LINES} lines: {long:#?}"
    );
}

#[test]
fn the_library_builds_without_clap_and_indicatif() {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "--no-default-features",
            "-e",
            "normal",
            "--prefix",
            "none",
        ])
        .current_dir(root())
        .output()
        .expect("runs cargo tree");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.contains("wgpu"), "cargo tree lists no wgpu: {tree}");
    for dep in ["clap ", "indicatif "] {
        assert!(
            !tree.lines().any(|l| l.starts_with(dep)),
            "the library without default features depends on {dep}"
        );
    }
}
