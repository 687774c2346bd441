//! The crate's folders are layers (docs/architecture.md): a file of `src/` imports only from its
//! own layer or the ones below it, no two files of different folders import each other (directly
//! or round a circle), and the bindings and the export import no training module. Read from the
//! sources themselves: every `crate::…` path outside comments and test modules is an import.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The top-level modules of the library, lowest layer first; modules of one layer may use each
/// other.
const LAYERS: &[&[&str]] = &[
    &["error", "io"],
    &["sim"],
    &["env"],
    &["policy"],
    &["config"],
    &["checkpoint"],
    &["control", "plan"],
    &["eval"],
    &["train"],
    &["parity"],
    &["plot", "view", "export"],
];

fn layer(module: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&module))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The code of a file without its comments and its `#[cfg(test)] mod tests`.
fn code(text: &str) -> String {
    let body = text.split("#[cfg(test)]\nmod tests").next().unwrap();
    body.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths `root::a::b…` in `code`, with `use root::x::{y, z::w}` groups expanded.
fn paths(code: &str, root: &str) -> Vec<String> {
    let mut out = Vec::new();
    let needle = format!("{root}::");
    let mut rest = code;
    while let Some(i) = rest.find(&needle) {
        let before = rest[..i].chars().last();
        rest = &rest[i + needle.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .unwrap_or(rest.len());
        let base = rest[..end].trim_end_matches(':').to_string();
        if rest[end..].starts_with('{') && rest[..end].ends_with("::") {
            let close = rest[end..].find('}').unwrap();
            for item in rest[end + 1..end + close].split(',') {
                let item = item.split_whitespace().next().unwrap_or("");
                if !item.is_empty() {
                    out.push(format!("{base}::{item}"));
                }
            }
        } else {
            out.push(base);
        }
    }
    out
}

/// The library's modules by path (`env::vec::waypoint`) with their files; the binary's `cli/`
/// and the crate roots are left out.
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let mut out = BTreeMap::new();
    for f in files {
        let rel = f.strip_prefix(src).unwrap().with_extension("");
        let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
        if ["cli", "main", "lib"].contains(&parts[0].as_str()) {
            continue;
        }
        if parts.last().is_some_and(|p| p == "mod") {
            parts.pop();
        }
        out.insert(parts.join("::"), f);
    }
    out
}

/// The module a path names: its longest prefix that is a module.
fn resolve<'a>(path: &str, modules: &'a BTreeMap<String, PathBuf>) -> Option<&'a str> {
    let parts: Vec<&str> = path.split("::").collect();
    (1..=parts.len())
        .rev()
        .map(|k| parts[..k].join("::"))
        .find_map(|m| modules.get_key_value(&m).map(|(k, _)| k.as_str()))
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn every_import_goes_down_the_layers() {
    let modules = modules(&src());
    let mut upward = Vec::new();
    for (m, f) in &modules {
        let top = m.split("::").next().unwrap();
        let own = layer(top).unwrap_or_else(|| panic!("{} is in no layer of LAYERS", f.display()));
        for p in paths(&code(&std::fs::read_to_string(f).unwrap()), "crate") {
            let to = p.split("::").next().unwrap();
            if layer(to).is_some_and(|l| l > own) {
                upward.push(format!("{} uses crate::{p}", f.display()));
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
}

#[test]
fn no_circle_runs_through_two_folders() {
    let modules = modules(&src());
    let mut edges: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for (m, f) in &modules {
        for p in paths(&code(&std::fs::read_to_string(f).unwrap()), "crate") {
            if let Some(to) = resolve(&p, &modules).filter(|to| to != m) {
                edges.entry(m).or_default().insert(to);
            }
        }
    }
    let folder = |m: &str| modules[m].parent().unwrap().to_path_buf();
    // A module on a circle reaches itself; report the circles that leave its folder.
    let mut found = Vec::new();
    for start in modules.keys().map(String::as_str) {
        let mut stack = vec![(start, vec![start])];
        let mut seen = BTreeSet::new();
        while let Some((at, path)) = stack.pop() {
            for &next in edges.get(at).into_iter().flatten() {
                if next == start && path.iter().any(|p| folder(p) != folder(start)) {
                    found.push(path.join(" -> ") + " -> " + start);
                } else if seen.insert(next) {
                    let mut p = path.clone();
                    p.push(next);
                    stack.push((next, p));
                }
            }
        }
    }
    found.sort();
    found.dedup();
    assert!(
        found.is_empty(),
        "circles through two folders:\n{}",
        found.join("\n")
    );
}

#[test]
fn bindings_and_export_import_no_training_module() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for d in ["python/src", "capi/src", "src/export"] {
        rust_files(&root.join(d), &mut files);
    }
    let mut found = Vec::new();
    for f in files {
        // The Python `train` binding is the training front end.
        if f.ends_with("python/src/train.rs") {
            continue;
        }
        let code = code(&std::fs::read_to_string(&f).unwrap());
        // `crate::` is the library itself only in `src/export`; the bindings are crates of their own.
        let roots: &[&str] = if f.starts_with(root.join("src")) {
            &["crate"]
        } else {
            &["flyonic"]
        };
        for root in roots {
            for p in paths(&code, root) {
                if p == "train" || p.starts_with("train::") {
                    found.push(format!("{} uses {root}::{p}", f.display()));
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}
