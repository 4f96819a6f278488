//! House rule: no import cycles between modules. Cargo keeps the crates
//! acyclic (core <- plugin, scene <- bench <- the binary); this test keeps
//! each crate's modules acyclic too.
//!
//! The rule, per crate: a file depends on a module when it names a path
//! into it (`use crate::light::Light`, `super::xml::parse`, a path in
//! code). An edge between two files counts between the two *sibling*
//! modules that contain them under their lowest common ancestor, so
//! `bxdf/phong.rs -> light/mod.rs` is the edge `bxdf -> light`. A module
//! and its own submodules are one unit (a parent declares and re-exports
//! its children, children use their parent's items), so edges between a
//! file and its ancestors are not counted. Siblings must form no cycle, at
//! every level. Test modules (`#[cfg(test)]` to the end of a file, and
//! files `tests.rs`) are left out.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module path from the crate root: `["bxdf", "phong"]`.
type ModPath = Vec<String>;

struct Crate {
    name: &'static str,
    /// Module path -> its file.
    modules: BTreeMap<ModPath, PathBuf>,
}

fn crate_of(name: &'static str, src: &Path) -> Crate {
    let mut modules = BTreeMap::new();
    fn walk(dir: &Path, prefix: &ModPath, out: &mut BTreeMap<ModPath, PathBuf>) {
        let mut entries: Vec<PathBuf> = std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()).collect();
        entries.sort();
        for p in entries {
            let stem = p.file_stem().unwrap().to_string_lossy().into_owned();
            if p.is_dir() {
                let mut m = prefix.clone();
                m.push(stem);
                walk(&p, &m, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let m = match stem.as_str() {
                    "lib" | "main" if prefix.is_empty() => prefix.clone(),
                    "mod" => prefix.clone(),
                    _ => {
                        let mut m = prefix.clone();
                        m.push(stem);
                        m
                    }
                };
                out.insert(m, p);
            }
        }
    }
    walk(src, &Vec::new(), &mut modules);
    Crate { name, modules }
}

/// The source without comments, string literals and test modules.
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i + 1 < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || (b[i + 1] == b'\\' && i + 3 < b.len())) {
            // A char literal ('x' or '\n'); lifetimes ('a) are left alone.
            let end = text[i + 1..].find('\'').map_or(i + 1, |j| i + 1 + j);
            i = end + 1;
            out.push_str("' '");
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

/// Every path a file names that starts with `crate`, `super` or `self`,
/// as segments (the leading keyword kept), including each leaf of a `use`
/// tree (`use crate::{a::X, b}` gives `crate::a::X` and `crate::b`).
fn paths(code: &str) -> Vec<Vec<String>> {
    let tokens = tokenize(code);
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        if tokens[i] == "use" {
            let end = (i..tokens.len()).find(|&j| tokens[j] == ";").unwrap_or(tokens.len());
            use_tree(&tokens[i + 1..end], &[], &mut out);
            i = end;
            continue;
        }
        let starts = matches!(tokens[i].as_str(), "crate" | "super" | "self")
            && tokens.get(i + 1).is_some_and(|t| t == "::")
            && (i == 0 || tokens[i - 1] != "::");
        if starts {
            let mut p = vec![tokens[i].clone()];
            let mut j = i + 1;
            while tokens.get(j).is_some_and(|t| t == "::") && tokens.get(j + 1).is_some_and(|t| is_ident(t)) {
                p.push(tokens[j + 1].clone());
                j += 2;
            }
            out.push(p);
            i = j;
            continue;
        }
        i += 1;
    }
    out
}

fn is_ident(t: &str) -> bool {
    t.chars().next().is_some_and(|c| c.is_alphabetic() || c == '_')
}

fn tokenize(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut chars = code.chars().peekable();
    while let Some(&c) = chars.peek() {
        if c.is_alphanumeric() || c == '_' {
            let mut s = String::new();
            while let Some(&c) = chars.peek() {
                if c.is_alphanumeric() || c == '_' {
                    s.push(c);
                    chars.next();
                } else {
                    break;
                }
            }
            out.push(s);
        } else if c == ':' {
            chars.next();
            if chars.peek() == Some(&':') {
                chars.next();
                out.push("::".into());
            } else {
                out.push(":".into());
            }
        } else if c.is_whitespace() {
            chars.next();
        } else {
            out.push(c.to_string());
            chars.next();
        }
    }
    out
}

/// The leaves of a `use` tree (tokens after `use`, before `;`).
fn use_tree(t: &[String], prefix: &[String], out: &mut Vec<Vec<String>>) {
    let mut i = 0;
    let mut path = prefix.to_vec();
    while i < t.len() {
        match t[i].as_str() {
            "{" => {
                // Split the group at top-level commas.
                let mut depth = 0;
                let mut start = i + 1;
                for j in i + 1..t.len() {
                    match t[j].as_str() {
                        "{" => depth += 1,
                        "}" if depth == 0 => {
                            use_tree(&t[start..j], &path, out);
                            return;
                        }
                        "}" => depth -= 1,
                        "," if depth == 0 => {
                            use_tree(&t[start..j], &path, out);
                            start = j + 1;
                        }
                        _ => {}
                    }
                }
                return;
            }
            "::" => {}
            "as" | "*" => break,
            s if is_ident(s) => path.push(s.to_string()),
            _ => {}
        }
        i += 1;
    }
    if path.first().is_some_and(|s| matches!(s.as_str(), "crate" | "super" | "self")) {
        out.push(path);
    }
}

/// The deepest module `path` (as written in module `from`) reaches.
fn resolve(c: &Crate, from: &ModPath, path: &[String]) -> Option<ModPath> {
    let mut m: ModPath = match path.first()?.as_str() {
        "crate" => Vec::new(),
        "self" => from.clone(),
        "super" => from.clone(),
        _ => return None,
    };
    let mut rest = &path[1..];
    if path[0] == "super" {
        m.pop()?;
        while rest.first().is_some_and(|s| s == "super") {
            m.pop()?;
            rest = &rest[1..];
        }
    }
    for seg in rest {
        let mut next = m.clone();
        next.push(seg.clone());
        if c.modules.contains_key(&next) {
            m = next;
        } else {
            break;
        }
    }
    Some(m)
}

/// The edge `a -> b` between the sibling modules that contain them, or
/// None when one contains the other.
fn sibling_edge(a: &ModPath, b: &ModPath) -> Option<(ModPath, ModPath)> {
    let common = a.iter().zip(b).take_while(|(x, y)| x == y).count();
    if common == a.len() || common == b.len() {
        return None;
    }
    Some((a[..=common].to_vec(), b[..=common].to_vec()))
}

/// Cycles among the sibling-level edges (one per strongly connected set).
fn cycles(edges: &BTreeMap<(ModPath, ModPath), BTreeSet<String>>) -> Vec<String> {
    let nodes: BTreeSet<&ModPath> = edges.keys().flat_map(|(a, b)| [a, b]).collect();
    let reach = |from: &ModPath| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.clone()];
        while let Some(n) = stack.pop() {
            for (a, b) in edges.keys() {
                if *a == n && seen.insert(b.clone()) {
                    stack.push(b.clone());
                }
            }
        }
        seen
    };
    let mut reported = BTreeSet::new();
    let mut out = Vec::new();
    for &n in &nodes {
        if reported.contains(n) || !reach(n).contains(n) {
            continue;
        }
        let cycle: Vec<&ModPath> =
            nodes.iter().copied().filter(|m| reach(n).contains(*m) && reach(m).contains(n)).collect();
        let names: Vec<String> = cycle.iter().map(|m| m.join("::")).collect();
        let why: Vec<String> = edges
            .iter()
            .filter(|((a, b), _)| cycle.contains(&a) && cycle.contains(&b))
            .map(|((a, b), files)| {
                format!(
                    "    {} -> {} (in {})",
                    a.join("::"),
                    b.join("::"),
                    files.iter().cloned().collect::<Vec<_>>().join(", ")
                )
            })
            .collect();
        reported.extend(cycle.iter().map(|m| (*m).clone()));
        out.push(format!("  {}:\n{}", names.join(" <-> "), why.join("\n")));
    }
    out
}

fn check(c: &Crate) -> Vec<String> {
    let mut edges: BTreeMap<(ModPath, ModPath), BTreeSet<String>> = BTreeMap::new();
    for (m, file) in &c.modules {
        if m.last().is_some_and(|s| s == "tests") {
            continue;
        }
        let text = code(&std::fs::read_to_string(file).unwrap());
        for p in paths(&text) {
            let Some(target) = resolve(c, m, &p) else { continue };
            if let Some(edge) = sibling_edge(m, &target) {
                let shown = file.file_name().unwrap().to_string_lossy().into_owned();
                edges.entry(edge).or_default().insert(format!("{}:{}", m.join("::"), shown));
            }
        }
    }
    cycles(&edges).into_iter().map(|s| format!("crate {}:\n{s}", c.name)).collect()
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn no_crate_has_an_import_cycle_between_modules() {
    let crates = [
        crate_of("caustic-core", &root().join("crates/core/src")),
        crate_of("caustic-plugin", &root().join("crates/plugin/src")),
        crate_of("caustic-scene", &root().join("crates/scene/src")),
        crate_of("caustic-bench", &root().join("crates/bench/src")),
        crate_of("caustic", &root().join("src")),
    ];
    assert!(crates[0].modules.len() > 30, "the core's modules were not found");
    let failures: Vec<String> = crates.iter().flat_map(check).collect();
    assert!(failures.is_empty(), "import cycles:\n{}", failures.join("\n"));
}

#[test]
fn the_checker_sees_a_cycle_and_ignores_parents() {
    let dir = std::env::temp_dir().join(format!("caustic-layers-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("a")).unwrap();
    std::fs::write(dir.join("lib.rs"), "mod a; mod b; mod c;").unwrap();
    // a/mod.rs and its child use each other: one unit, not a cycle.
    std::fs::write(dir.join("a/mod.rs"), "mod x; pub use x::X; pub struct A;").unwrap();
    std::fs::write(dir.join("a/x.rs"), "use super::A; pub struct X(A);").unwrap();
    // b -> c -> b through a grouped use and a path in code: a cycle.
    std::fs::write(dir.join("b.rs"), "use crate::{c::C, a::X};\npub struct B;").unwrap();
    std::fs::write(dir.join("c.rs"), "pub struct C;\nfn f() -> crate::b::B { crate::b::B } // crate::a::nope").unwrap();
    let c = crate_of("fixture", &dir);
    let failures = check(&c);
    assert_eq!(failures.len(), 1, "{failures:?}");
    assert!(failures[0].contains("b <-> c"), "{}", failures[0]);
    std::fs::write(dir.join("c.rs"), "pub struct C;\n/* crate::b::B */ const S: &str = \"crate::b::B\";").unwrap();
    assert!(check(&crate_of("fixture", &dir)).is_empty());
}
