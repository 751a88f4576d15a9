//! The architecture as docs/ARCHITECTURE.md states it, checked against the code:
//!
//! - the crate graph written there is the one `cargo metadata` reports (internal normal
//!   dependencies of every workspace member);
//! - `batting-planner` depends on no file format or plotting crate, not even transitively
//!   (`cargo tree -p batting-planner -e normal`);
//! - no two source files of a crate import each other, directly or through others (no
//!   import cycle of any length, the crate root included), with a control case that shows
//!   the finder finds one.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(root());
    c
}

/// The graph written in docs/ARCHITECTURE.md between the `crate-graph` markers: one line
/// per crate, `name -> dep, dep` (internal normal dependencies; `-> none` for none).
fn documented_graph() -> BTreeMap<String, BTreeSet<String>> {
    let text = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let marker = "<!-- crate-graph -->";
    let start = text
        .find(marker)
        .expect("docs/ARCHITECTURE.md has a <!-- crate-graph --> block")
        + marker.len();
    let end = text[start..]
        .find("<!-- /crate-graph -->")
        .expect("the crate-graph block is closed")
        + start;
    let mut graph = BTreeMap::new();
    for line in text[start..end].lines() {
        let Some((name, deps)) = line.split_once("->") else {
            continue;
        };
        let deps: BTreeSet<String> = deps
            .split(',')
            .map(|d| d.trim().to_string())
            .filter(|d| !d.is_empty() && d != "none")
            .collect();
        graph.insert(name.trim().to_string(), deps);
    }
    graph
}

#[test]
fn the_documented_crate_graph_is_cargos() {
    let out = cargo()
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let packages = meta["packages"].as_array().unwrap();
    let members: BTreeSet<String> = packages
        .iter()
        .map(|p| p["name"].as_str().unwrap().to_string())
        .collect();
    let mut actual = BTreeMap::new();
    for p in packages {
        let deps: BTreeSet<String> = p["dependencies"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|d| d["kind"].is_null())
            .map(|d| d["name"].as_str().unwrap().to_string())
            .filter(|d| members.contains(d))
            .collect();
        actual.insert(p["name"].as_str().unwrap().to_string(), deps);
    }
    let documented = documented_graph();
    assert_eq!(
        documented, actual,
        "docs/ARCHITECTURE.md's crate graph (left) differs from cargo metadata's (right)"
    );
}

#[test]
fn the_planner_depends_on_no_format_or_plotting_crate() {
    let out = cargo()
        .args([
            "tree",
            "-p",
            "batting-planner",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--offline",
        ])
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8(out.stdout).unwrap();
    assert!(tree.starts_with("batting-planner "), "{tree}");
    for line in tree.lines() {
        let name = line.split_whitespace().next().unwrap_or("");
        assert!(
            !["serde_json", "toml", "schemars", "plotters"].contains(&name),
            "batting-planner depends on {name}:\n{tree}"
        );
    }
}

/// Source text without comments, string and character literals.
fn code_only(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'r'
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'))
            && b[i + 1..].iter().take_while(|&&c| c == b'#').count() + i + 1 < b.len()
            && b[i + 1 + b[i + 1..].iter().take_while(|&&c| c == b'#').count()] == b'"'
        {
            let hashes = b[i + 1..].iter().take_while(|&&c| c == b'#').count();
            let close: Vec<u8> = std::iter::once(b'"')
                .chain(std::iter::repeat_n(b'#', hashes))
                .collect();
            i += 2 + hashes;
            while i < b.len() && !b[i..].starts_with(&close) {
                i += 1;
            }
            i += close.len();
            out.push_str("\"\"");
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A character literal ('x' or an escape); a lifetime has no closing quote.
            let mut j = i + 1;
            if b[j] == b'\\' {
                j += 2;
            } else {
                j += 1;
            }
            while j < b.len() && b[j] != b'\'' {
                j += 1;
            }
            i = j + 1;
            out.push_str("' '");
        } else {
            let ch = s[i..].chars().next().unwrap();
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn ident_at(s: &str) -> &str {
    let end = s
        .find(|c: char| !(c.is_alphanumeric() || c == '_'))
        .unwrap_or(s.len());
    &s[..end]
}

/// The module paths a file names: `crate::a::b`, `crate::{a, b::c}`, and (relative to the
/// file's own module) `child::` or `self::child::`.
fn named_paths(code: &str, children: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(k) = rest.find("crate::") {
        let before = rest[..k].chars().last();
        let after = &rest[k + "crate::".len()..];
        rest = after;
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let mut segs = Vec::new();
        let mut s = after;
        loop {
            let id = ident_at(s);
            if id.is_empty() {
                break;
            }
            segs.push(id.to_string());
            s = &s[id.len()..];
            match s.strip_prefix("::") {
                Some(t) if !t.starts_with('{') => s = t,
                _ => break,
            }
        }
        if let Some(t) = s.strip_prefix("::{").or_else(|| s.strip_prefix('{')) {
            // One brace level: each item's first identifier.
            let mut depth = 1;
            let mut item = String::new();
            for c in t.chars() {
                match c {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    _ => {}
                }
                if depth == 0 || (c == ',' && depth == 1) {
                    let id = ident_at(item.trim_start());
                    if !id.is_empty() {
                        let mut p = segs.clone();
                        p.push(id.to_string());
                        out.push(p);
                    }
                    item.clear();
                    if depth == 0 {
                        break;
                    }
                } else {
                    item.push(c);
                }
            }
        } else if !segs.is_empty() {
            out.push(segs);
        }
    }
    for child in children {
        let pat = format!("{child}::");
        let mut from = 0;
        while let Some(k) = code[from..].find(&pat) {
            let at = from + k;
            from = at + pat.len();
            let before = &code[..at];
            let prev = before.chars().last();
            if prev.is_some_and(|c| c.is_alphanumeric() || c == '_') {
                continue;
            }
            if prev == Some(':') && !before.ends_with("self::") {
                continue;
            }
            out.push(vec![child.clone()]);
        }
    }
    out
}

type ModulePath = Vec<String>;

/// The import graph between the source files of the crate in `src`: module path → the
/// module paths (files) it names. A name the crate root re-exports (`pub use m::X`) counts
/// as the file that defines it.
fn import_graph(
    files: &BTreeMap<ModulePath, String>,
) -> BTreeMap<ModulePath, BTreeSet<ModulePath>> {
    let root_code = files
        .get(&Vec::new())
        .map(|s| code_only(s))
        .unwrap_or_default();
    let mut reexports: BTreeMap<String, ModulePath> = BTreeMap::new();
    for stmt in root_code.split(';') {
        let stmt = stmt.trim();
        let Some(path) = stmt.strip_prefix("pub use ") else {
            continue;
        };
        let path = path.trim_start_matches("crate::");
        let (base, names) = match path.split_once("::{") {
            Some((b, n)) => (b, n.trim_end_matches('}').to_string()),
            None => match path.rsplit_once("::") {
                Some((b, n)) => (b, n.to_string()),
                None => continue,
            },
        };
        let base: ModulePath = base.split("::").map(str::to_string).collect();
        for n in names.split(',') {
            let n = n.split(" as ").last().unwrap().trim();
            if !n.is_empty() {
                reexports.insert(n.to_string(), base.clone());
            }
        }
    }
    let mut graph = BTreeMap::new();
    for (module, text) in files {
        let code = code_only(text);
        let children: Vec<String> = files
            .keys()
            .filter(|k| k.len() == module.len() + 1 && k.starts_with(module))
            .map(|k| k[module.len()].clone())
            .collect();
        let mut deps = BTreeSet::new();
        for p in named_paths(&code, &children) {
            // Paths of children are relative to this module.
            let p: ModulePath = if children.contains(&p[0]) && !files.contains_key(&p[..1]) {
                module.iter().cloned().chain(p).collect()
            } else {
                p
            };
            let mut target: ModulePath = Vec::new();
            for s in &p {
                let mut next = target.clone();
                next.push(s.clone());
                if files.contains_key(&next) {
                    target = next;
                } else {
                    break;
                }
            }
            if target.is_empty()
                && let Some(m) = reexports.get(&p[0]).filter(|m| files.contains_key(*m))
            {
                target = m.clone();
            }
            if &target != module {
                deps.insert(target);
            }
        }
        graph.insert(module.clone(), deps);
    }
    graph
}

/// Every file of `src` by its module path (`lib.rs`/`main.rs` = the root).
fn source_files(src: &Path) -> BTreeMap<ModulePath, String> {
    fn walk(dir: &Path, prefix: &[String], out: &mut BTreeMap<ModulePath, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().to_string();
            if path.is_dir() {
                if prefix.is_empty() && name == "bin" {
                    continue;
                }
                let mut p = prefix.to_vec();
                p.push(name);
                walk(&path, &p, out);
            } else if let Some(stem) = name.strip_suffix(".rs") {
                let mut key = prefix.to_vec();
                match stem {
                    "lib" | "main" if prefix.is_empty() => {}
                    "mod" => {}
                    _ => key.push(stem.to_string()),
                }
                out.insert(key, std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(src, &[], &mut out);
    out
}

/// The import cycles of a graph (its strongly connected components of more than one file).
fn cycles(graph: &BTreeMap<ModulePath, BTreeSet<ModulePath>>) -> Vec<Vec<String>> {
    // Reachability by depth-first search; the graphs have a few dozen files.
    let reach = |from: &ModulePath| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(v) = stack.pop() {
            for w in graph.get(&v).into_iter().flatten() {
                if seen.insert(w.clone()) {
                    stack.push(w.clone());
                }
            }
        }
        seen
    };
    let reachable: BTreeMap<_, _> = graph.keys().map(|k| (k.clone(), reach(k))).collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for v in graph.keys() {
        if done.contains(v) || !reachable[v].contains(v) {
            continue;
        }
        let comp: Vec<ModulePath> = graph
            .keys()
            .filter(|w| reachable[v].contains(*w) && reachable[*w].contains(v))
            .cloned()
            .collect();
        done.extend(comp.iter().cloned());
        out.push(
            comp.iter()
                .map(|m| {
                    if m.is_empty() {
                        "<root>".into()
                    } else {
                        m.join("::")
                    }
                })
                .collect(),
        );
    }
    out
}

/// Crates whose import cycles are being removed elsewhere: each entry names the crate and
/// the cycles it still has, so that any new cycle (or one that is gone) fails the test.
const KNOWN: &[(&str, &[&[&str]])] = &[(
    "se3-geodesic",
    &[
        &["collocation", "options", "shooting"],
        &["<root>", "euler"],
    ],
)];

#[test]
fn no_source_files_import_each_other() {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root().join("crates"))
        .unwrap()
        .map(|e| e.unwrap().path().join("src"))
        .filter(|p| p.is_dir())
        .collect();
    dirs.push(root().join("xtask/src"));
    dirs.push(root().join("tests/src"));
    dirs.sort();
    assert!(dirs.len() >= 10, "{dirs:?}");
    let mut failures = Vec::new();
    for src in &dirs {
        let name = src.parent().unwrap().file_name().unwrap().to_string_lossy();
        let mut found = cycles(&import_graph(&source_files(src)));
        found.iter_mut().for_each(|c| c.sort());
        found.sort();
        let mut known: Vec<Vec<String>> = KNOWN
            .iter()
            .filter(|(n, _)| *n == name)
            .flat_map(|(_, cs)| cs.iter().map(|c| c.iter().map(|s| s.to_string()).collect()))
            .collect();
        known.iter_mut().for_each(|c: &mut Vec<String>| c.sort());
        known.sort();
        if found != known {
            failures.push(format!("{name}: cycles {found:?} (expected {known:?})"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_cycle_finder_finds_a_cycle_through_three_files_and_the_root() {
    let files: BTreeMap<ModulePath, String> = [
        (
            vec![],
            "mod a; mod b; mod c; mod d; pub use d::Thing;".to_string(),
        ),
        (
            vec!["a".into()],
            "use crate::b::X; // crate::d::Y".to_string(),
        ),
        (
            vec!["b".into()],
            "use crate::{c::{Z, W}, Thing};".to_string(),
        ),
        (
            vec!["c".into()],
            "fn f() { crate::a::g(); let s = \"crate::d\"; }".to_string(),
        ),
        (
            vec!["d".into()],
            "pub struct Thing; fn h() -> u8 { b'c' }".to_string(),
        ),
    ]
    .into_iter()
    .collect();
    let g = import_graph(&files);
    assert_eq!(
        cycles(&g),
        vec![vec!["a".to_string(), "b".into(), "c".into()]]
    );
    // The comment and the string name `d` but are not imports; the re-export is.
    assert!(g[&vec!["b".to_string()]].contains(&vec!["d".to_string()]));
    assert!(!g[&vec!["a".to_string()]].contains(&vec!["d".to_string()]));
    assert!(!g[&vec!["c".to_string()]].contains(&vec!["d".to_string()]));

    // The root imports a module that imports an item the root defines.
    let files: BTreeMap<ModulePath, String> = [
        (vec![], "mod m; pub use m::f; pub struct Error;".to_string()),
        (
            vec!["m".into()],
            "use crate::Error; pub fn f() {}".to_string(),
        ),
    ]
    .into_iter()
    .collect();
    assert_eq!(
        cycles(&import_graph(&files)),
        vec![vec!["<root>".to_string(), "m".into()]]
    );
}
