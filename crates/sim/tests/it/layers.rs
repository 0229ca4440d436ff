//! The crate's modules form the order its `lib.rs` documents: each uses only those before it,
//! so there are no cycles. Read from the sources, so that the order cannot drift.

use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The module names listed after `marker` in the crate documentation of `lib.rs`, up to the
/// end of that sentence.
fn documented_order(lib: &str) -> Vec<String> {
    let docs: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("//!"))
        .map(str::trim)
        .collect();
    let docs = docs.join(" ");
    let marker = "Modules, each using only those before it:";
    let at = docs
        .find(marker)
        .expect("lib.rs documents the module order")
        + marker.len();
    let sentence = &docs[at..docs[at..].find(". ").map_or(docs.len(), |e| at + e)];
    sentence
        .split('`')
        .skip(1)
        .step_by(2)
        .map(str::to_string)
        .collect()
}

/// Every file of module `name`: `src/name.rs`, or everything under `src/name/`.
fn files(name: &str) -> Vec<PathBuf> {
    let file = src().join(format!("{name}.rs"));
    if file.is_file() {
        return vec![file];
    }
    let mut found = Vec::new();
    let mut dirs = vec![src().join(name)];
    while let Some(dir) = dirs.pop() {
        let entries = std::fs::read_dir(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        for entry in entries {
            let path = entry.expect("a directory entry").path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                found.push(path);
            }
        }
    }
    assert!(!found.is_empty(), "module {name} has no source files");
    found
}

/// The first path segment after each `crate::` in the code (not the comments) of `text`:
/// `crate::scene::Noise` gives `scene`, `crate::{data::X, error::Y}` gives both.
fn crate_paths(text: &str) -> Vec<String> {
    let mut names = Vec::new();
    for line in text.lines() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            if let Some(group) = rest.strip_prefix('{') {
                let end = group.find('}').unwrap_or(group.len());
                for item in group[..end].split(',') {
                    let head = item.trim().split("::").next().unwrap_or_default();
                    if !head.is_empty() {
                        names.push(head.to_string());
                    }
                }
            } else {
                let head: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                    .collect();
                names.push(head);
            }
        }
    }
    names
}

#[test]
fn every_module_uses_only_the_modules_before_it() {
    let lib = read(&src().join("lib.rs"));
    let order = documented_order(&lib);
    assert!(order.len() >= 9, "{order:?}");
    for module in &order {
        assert!(
            lib.contains(&format!("mod {module};")),
            "lib.rs documents `{module}` but declares no such module"
        );
    }
    for (position, module) in order.iter().enumerate() {
        for file in files(module) {
            for used in crate_paths(&read(&file)) {
                let Some(at) = order.iter().position(|m| *m == used) else {
                    panic!(
                        "{}: `crate::{used}` is not a module of the documented order \
                         (name the module, not a re-export)",
                        file.display()
                    );
                };
                assert!(
                    at <= position,
                    "{}: `{module}` uses `{used}`, which comes after it in lib.rs's order",
                    file.display()
                );
            }
        }
    }
}

#[test]
fn the_reader_of_paths_finds_groups_and_skips_comments() {
    let text = "use crate::scene::Noise;\n// crate::online is only mentioned\n\
                use crate::{data::X, error::Y};\nlet x = crate::simulate::roll(e);";
    assert_eq!(crate_paths(text), ["scene", "data", "error", "simulate"]);
    let lib = "//! * Modules, each using only those before it: `a`,\n//!   `b`. (A test.)\n";
    assert_eq!(documented_order(lib), ["a", "b"]);
}
