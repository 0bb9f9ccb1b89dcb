//! Contract: data flows one way. No import cycles between the files of any crate, crates
//! depend on each other only downward (the table in ARCHITECTURE.md, one row per crate),
//! and the lower crates' dependency trees hold none of rapier, rerun, parquet, clap or
//! indicatif (`cargo tree`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The workspace's library and binary crates: source folder, package name, and the workspace
/// crates it may depend on (its layer and the layers below). Each library's Cargo.toml sits
/// in its folder; the binary's is the root one (`manifest`).
const CRATES: &[(&str, &str, &[&str])] = &[
    ("radar-model", "radar-model", &[]),
    ("planner", "planner", &[]),
    ("sim/core", "sim-core", &["planner", "radar-model"]),
    ("sim/hw", "sim-hw", &["sim-core", "planner", "radar-model"]),
    (
        "sim/physics",
        "sim-physics",
        &["sim-core", "sim-hw", "planner", "radar-model"],
    ),
    (
        "sim/viz",
        "sim-viz",
        &["sim-core", "planner", "radar-model"],
    ),
    (
        "sim/mc",
        "sim-mc",
        &[
            "sim-core",
            "sim-hw",
            "sim-physics",
            "sim-viz",
            "planner",
            "radar-model",
        ],
    ),
    (
        "sim/cognitive",
        "sim-cognitive",
        &["sim-core", "planner", "radar-model"],
    ),
    (
        "sim/cli",
        "twin",
        &[
            "sim-core",
            "sim-hw",
            "sim-physics",
            "sim-viz",
            "sim-mc",
            "sim-cognitive",
            "planner",
            "radar-model",
        ],
    ),
];

/// Crates (as `cargo tree` names them) that only the named workspace crates may pull in.
const HEAVY: &[(&str, &[&str])] = &[
    ("rapier3d-f64", &["sim-physics", "sim-mc", "twin"]),
    ("rerun", &["sim-viz", "sim-mc", "twin"]),
    ("parquet", &["sim-mc", "twin"]),
    ("clap", &["twin"]),
    // The Rerun SDK brings these two along itself; our own direct use is checked apart
    // (`only_the_binary_names_the_command_line_crates`).
    ("indicatif", &["sim-viz", "sim-mc", "twin"]),
    ("anyhow", &["sim-viz", "sim-mc", "twin"]),
];

/// The Cargo.toml of the crate whose sources are in `dir`; for the binary only the part that
/// describes the package (not the `[workspace.*]` tables around it).
fn manifest(dir: &str) -> String {
    let root = common::repo();
    if dir == BINARY_DIR {
        let text = std::fs::read_to_string(root.join("Cargo.toml")).unwrap();
        let start = text.find("[package]").unwrap();
        let end = text.find("[workspace.package]").unwrap();
        assert!(
            start < end,
            "Cargo.toml: [package] before [workspace.package]"
        );
        text[start..end].to_string()
    } else {
        std::fs::read_to_string(root.join(dir).join("Cargo.toml")).unwrap()
    }
}

/// The binary's sources, whose manifest is the root one.
const BINARY_DIR: &str = "sim/cli";

#[test]
fn only_the_binary_names_the_command_line_crates() {
    for (dir, name, _) in CRATES {
        let manifest = manifest(dir);
        for cli in ["clap", "anyhow", "indicatif"] {
            let direct = manifest.lines().any(|l| {
                l.trim_start().starts_with(&format!("{cli}.workspace"))
                    || l.trim_start().starts_with(&format!("{cli} ="))
            });
            assert_eq!(direct, *name == "twin", "{dir}/Cargo.toml and {cli}");
        }
    }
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

/// The module path of a source file relative to `src` ("" for lib.rs/main.rs).
fn module_of(src: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .filter(|c| c != "mod")
        .collect();
    match parts.as_slice() {
        [one] if one == "lib" || one == "main" => String::new(),
        _ => parts.join("::"),
    }
}

/// Code without comments and without the trailing `#[cfg(test)]` module.
fn code(text: &str) -> String {
    let body = text.split("#[cfg(test)]").next().unwrap_or("");
    body.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The first path segments named after `crate::` (a group `crate::{a, b::c}` gives a, b).
fn crate_refs(code: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            let (mut depth, mut end) = (1, 0);
            for (k, ch) in group.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    _ => {}
                }
                if depth == 0 {
                    end = k;
                    break;
                }
            }
            let inner = &group[..end];
            let mut depth = 0;
            let mut item = String::new();
            for ch in inner.chars().chain([',']) {
                match ch {
                    '{' => depth += 1,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        let head: String = item
                            .trim()
                            .chars()
                            .take_while(|c| c.is_alphanumeric() || *c == '_')
                            .collect();
                        if !head.is_empty() {
                            out.push(head);
                        }
                        item.clear();
                        continue;
                    }
                    _ => {}
                }
                item.push(ch);
            }
        } else {
            let head: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            if !head.is_empty() {
                out.push(head);
            }
        }
    }
    out
}

/// Items the crate root re-exports (`pub use module::{A, B}`) and the module each comes from.
fn reexports(root: &str) -> BTreeMap<String, String> {
    let mut map = BTreeMap::new();
    for stmt in root.split(';') {
        let s = stmt.trim();
        let Some(path) = s.strip_prefix("pub use ") else {
            continue;
        };
        let path = path.trim();
        let (module, items) = match path.split_once("::") {
            Some((m, rest)) => (m.trim().to_string(), rest.trim()),
            None => continue,
        };
        let items = items.trim_start_matches('{').trim_end_matches('}');
        for it in items.split(',') {
            let it = it.trim();
            let name = it.rsplit(" as ").next().unwrap_or(it).trim();
            let name = name.rsplit("::").next().unwrap_or(name).trim();
            if !name.is_empty() {
                map.insert(name.to_string(), module.clone());
            }
        }
    }
    map
}

fn find_cycle(edges: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        n: &str,
        edges: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for m in edges.get(n).into_iter().flatten() {
            match state.get(m.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|s| s == m).unwrap();
                    let mut cyc = stack[at..].to_vec();
                    cyc.push(m.clone());
                    return Some(cyc);
                }
                0 => {
                    if let Some(c) = visit(m, edges, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in edges.keys() {
        if state.get(n.as_str()).copied().unwrap_or(0) == 0 {
            let mut stack = Vec::new();
            if let Some(c) = visit(n, edges, &mut state, &mut stack) {
                return Some(c);
            }
        }
    }
    None
}

/// The file graph of one crate: module → modules it names (through `crate::`, `super::`,
/// or re-exports of the root), the root itself left out.
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(src, &mut files);
    let modules: BTreeMap<String, PathBuf> = files
        .iter()
        .map(|f| (module_of(src, f), f.clone()))
        .collect();
    let root = modules
        .get("")
        .map(|f| code(&std::fs::read_to_string(f).unwrap()))
        .unwrap_or_default();
    let items = reexports(&root);
    let top: BTreeSet<String> = modules
        .keys()
        .filter(|m| !m.is_empty())
        .map(|m| m.split("::").next().unwrap().to_string())
        .collect();
    let mut edges: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (m, f) in &modules {
        if m.is_empty() {
            continue;
        }
        let text = code(&std::fs::read_to_string(f).unwrap());
        let me = edges.entry(m.clone()).or_default();
        for r in crate_refs(&text) {
            let target = if top.contains(&r) {
                Some(r)
            } else {
                items.get(&r).cloned()
            };
            if let Some(t) = target {
                // A submodule naming its own top module is a reference to its parent.
                let t = if m.starts_with(&format!("{t}::")) {
                    m.rsplit_once("::").map(|(p, _)| p.to_string()).unwrap_or(t)
                } else {
                    t
                };
                if &t != m {
                    me.insert(t);
                }
            }
        }
        if text.contains("super::")
            && let Some((parent, _)) = m.rsplit_once("::")
        {
            me.insert(parent.to_string());
        }
    }
    // A parent module uses its children (it declares them and names their items).
    for (m, f) in &modules {
        if m.is_empty() {
            continue;
        }
        let text = code(&std::fs::read_to_string(f).unwrap());
        for child in modules.keys() {
            if let Some(name) = child.strip_prefix(&format!("{m}::"))
                && !name.contains("::")
                && text.contains(&format!("{name}::"))
            {
                edges.entry(m.clone()).or_default().insert(child.clone());
            }
        }
    }
    edges
}

#[test]
fn no_file_imports_form_a_cycle() {
    let root = common::repo();
    for (dir, _, _) in CRATES {
        let src = root.join(dir).join("src");
        let g = module_graph(&src);
        assert!(
            g.len() >= 2 || *dir == BINARY_DIR,
            "{dir}: too few modules found"
        );
        if let Some(c) = find_cycle(&g) {
            panic!("{dir}: import cycle {}", c.join(" -> "));
        }
    }
}

#[test]
fn the_cycle_finder_finds_cycles() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    g.entry("a".into()).or_default().insert("b".into());
    g.entry("b".into()).or_default().insert("c".into());
    assert_eq!(find_cycle(&g), None);
    g.entry("c".into()).or_default().insert("a".into());
    assert_eq!(
        find_cycle(&g),
        Some(vec!["a".into(), "b".into(), "c".into(), "a".into()])
    );
    assert_eq!(
        crate_refs("use crate::{a::X, b, c::{D, E}};\nlet x = crate::d::f();"),
        vec!["a", "b", "c", "d"]
    );
}

/// The workspace crates a crate's Cargo.toml depends on (normal dependencies).
fn workspace_deps(manifest: &str) -> BTreeSet<String> {
    let names: BTreeSet<&str> = CRATES.iter().map(|c| c.1).collect();
    let mut in_deps = false;
    let mut out = BTreeSet::new();
    for line in manifest.lines() {
        let l = line.trim();
        if l.starts_with('[') {
            in_deps = l == "[dependencies]";
            continue;
        }
        if in_deps
            && let Some(name) = l.split(['.', '=', ' ']).next()
            && names.contains(name)
        {
            out.insert(name.to_string());
        }
    }
    out
}

#[test]
fn crates_depend_only_downward_and_architecture_lists_each() {
    let root = common::repo();
    let arch = std::fs::read_to_string(root.join("ARCHITECTURE.md")).unwrap();
    let rows: Vec<&str> = arch.lines().filter(|l| l.starts_with("| `")).collect();
    for (dir, name, allowed) in CRATES {
        let manifest = manifest(dir);
        assert!(
            manifest.contains(&format!("name = \"{name}\"")),
            "the Cargo.toml of {dir} is not package {name}"
        );
        for d in workspace_deps(&manifest) {
            assert!(
                allowed.contains(&d.as_str()),
                "{name} depends on {d}, which is not below it"
            );
        }
        let n = rows
            .iter()
            .filter(|r| r.starts_with(&format!("| `{dir}/`")))
            .count();
        assert_eq!(
            n, 1,
            "ARCHITECTURE.md: want one table row for `{dir}/`, found {n}"
        );
    }
}

/// `cargo tree -p PKG -e normal --prefix none` (package names, one a line).
fn tree(pkg: &str) -> BTreeSet<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .current_dir(common::repo())
        .args([
            "tree",
            "--offline",
            "-e",
            "normal",
            "--prefix",
            "none",
            "-p",
            pkg,
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "cargo tree -p {pkg}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .collect()
}

#[test]
fn heavy_crates_stay_in_their_layers() {
    for (_, name, _) in CRATES {
        let deps = tree(name);
        assert!(
            deps.contains(*name),
            "cargo tree -p {name} does not list {name}"
        );
        for (heavy, may) in HEAVY {
            if !may.contains(name) {
                assert!(
                    !deps.contains(*heavy),
                    "{name}'s dependency tree holds {heavy} (allowed only in {may:?})"
                );
            }
        }
    }
    // The check is not vacuous: the binary does pull each of them in.
    let cli = tree("twin");
    for (heavy, _) in HEAVY {
        assert!(
            cli.contains(*heavy),
            "twin's tree lacks {heavy}: is the name right?"
        );
    }
}
