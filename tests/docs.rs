//! The code the docs quote is the code in the tree: every ```rust block
//! in `docs/*.md` and the README must occur, line for line (indentation
//! aside), in one source file of the workspace. A doc that shows an API
//! which has since changed fails here instead of misleading its reader.

use std::path::{Path, PathBuf};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Every `.rs` file under `dir` (not `target/`).
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().is_some_and(|n| n != "target") {
                sources(&p, out);
            }
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The ```rust blocks of a markdown file: (line of the fence, lines).
fn rust_blocks(md: &str) -> Vec<(usize, Vec<String>)> {
    let mut blocks = Vec::new();
    let mut open: Option<(usize, Vec<String>)> = None;
    for (i, line) in md.lines().enumerate() {
        let t = line.trim();
        match &mut open {
            None if t == "```rust" => open = Some((i + 1, Vec::new())),
            Some(_) if t == "```" => blocks.push(open.take().unwrap()),
            Some((_, lines)) => lines.push(t.to_string()),
            None => {}
        }
    }
    assert!(open.is_none(), "an unclosed ```rust block");
    blocks
}

/// Whether `block` occurs as consecutive lines of `file` (both trimmed).
fn occurs_in(block: &[String], file: &[String]) -> bool {
    file.windows(block.len()).any(|w| w == block)
}

#[test]
fn quoted_code_is_the_code_in_the_tree() {
    let mut files = Vec::new();
    for d in ["crates", "plugins", "src"] {
        sources(&root().join(d), &mut files);
    }
    let files: Vec<Vec<String>> = files
        .iter()
        .map(|p| std::fs::read_to_string(p).unwrap().lines().map(|l| l.trim().to_string()).collect())
        .collect();
    let mut docs: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    docs.push(root().join("README.md"));
    let mut checked = 0;
    let mut stale = Vec::new();
    for doc in &docs {
        for (line, block) in rust_blocks(&std::fs::read_to_string(doc).unwrap()) {
            checked += 1;
            if block.is_empty() || !files.iter().any(|f| occurs_in(&block, f)) {
                stale.push(format!("{}:{line}", doc.strip_prefix(root()).unwrap().display()));
            }
        }
    }
    assert!(stale.is_empty(), "code quoted in the docs is not in the tree (update the quote): {stale:?}");
    // extending.md and plugins.md quote conductor and oren_nayar.
    assert!(checked >= 8, "only {checked} quoted blocks found");
}

#[test]
fn a_changed_quote_is_caught() {
    let file: Vec<String> = ["fn a() {", "let x = 1;", "}"].map(String::from).to_vec();
    assert!(occurs_in(&["let x = 1;".into(), "}".into()], &file));
    assert!(!occurs_in(&["let x = 2;".into()], &file));
    let md = "text\n   ```rust\n   let x = 1;\n   ```\n```toml\na = 1\n```\n";
    assert_eq!(rust_blocks(md), vec![(2, vec!["let x = 1;".to_string()])]);
}
