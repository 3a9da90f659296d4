//! The crate map of `docs/ARCHITECTURE.md` against the workspace: every
//! member has its row, its granhop dependencies are the ones the row names,
//! each of them in a lower layer; and no module of any crate imports one that
//! imports it back.

mod common;

use common::root;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// One row of the map: layer, folder, the granhop crates it may depend on,
/// and those only its tests use.
#[derive(Debug)]
struct Row {
    layer: u32,
    folder: String,
    may_depend_on: BTreeSet<String>,
    tests_only: BTreeSet<String>,
}

/// The crate names of a comma-separated list (`—`: none).
fn names(list: &str) -> BTreeSet<String> {
    list.split(',')
        .map(str::trim)
        .filter(|d| !d.is_empty() && *d != "—")
        .map(str::to_owned)
        .collect()
}

/// The crate map's rows by crate name (`granhop-dem`, …, `granhop`).
fn crate_map() -> BTreeMap<String, Row> {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).expect("ARCHITECTURE");
    let table = doc
        .split("## Crate map")
        .nth(1)
        .expect("a `## Crate map` section");
    let mut rows = BTreeMap::new();
    for line in table
        .lines()
        .skip_while(|l| !l.starts_with("| layer"))
        .skip(2)
    {
        if !line.starts_with('|') {
            break;
        }
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let (layer, name_cell, deps) = (cells[1], cells[2], cells[4]);
        let ticked: Vec<&str> = name_cell.split('`').collect();
        let (name, folder) = (ticked[1], ticked[3].trim_end_matches('/'));
        // `normal; tests: only-for-tests`, before any parenthesised external crates.
        let granhop = deps.split('(').next().unwrap_or_default();
        let (normal, tests) = granhop.split_once(';').unwrap_or((granhop, ""));
        let tests = tests.trim().strip_prefix("tests:").unwrap_or(tests);
        let row = Row {
            layer: layer.parse().expect("layer number"),
            folder: folder.to_owned(),
            may_depend_on: names(normal),
            tests_only: names(tests),
        };
        rows.insert(name.to_owned(), row);
    }
    rows
}

fn manifest(folder: &Path) -> toml::Table {
    let text = std::fs::read_to_string(folder.join("Cargo.toml")).expect("Cargo.toml");
    text.parse().expect("Cargo.toml parses")
}

/// The granhop crates of a manifest's `section`, short names (`granhop-bus`
/// → `bus`).
fn granhop_dependencies(manifest: &toml::Table, section: &str) -> BTreeSet<String> {
    manifest
        .get(section)
        .and_then(|t| t.as_table())
        .into_iter()
        .flat_map(|t| t.keys())
        .filter_map(|k| k.strip_prefix("granhop-"))
        .map(str::to_owned)
        .collect()
}

fn short(name: &str) -> &str {
    name.strip_prefix("granhop-").unwrap_or(name)
}

#[test]
fn the_crate_map_matches_every_manifest_and_no_crate_depends_on_its_layer_or_above() {
    let map = crate_map();
    let workspace = manifest(&root());
    let members: BTreeSet<String> = workspace["workspace"]["members"]
        .as_array()
        .expect("members")
        .iter()
        .map(|m| m.as_str().expect("member").to_owned())
        .collect();
    let folders: BTreeSet<String> = map.values().map(|r| r.folder.clone()).collect();
    assert_eq!(
        folders, members,
        "the map's folders are the workspace's members"
    );
    let layer_of: BTreeMap<&str, u32> = map.iter().map(|(n, r)| (short(n), r.layer)).collect();
    for (name, row) in &map {
        let manifest = manifest(&root().join(&row.folder));
        assert_eq!(manifest["package"]["name"].as_str(), Some(name.as_str()));
        let deps = granhop_dependencies(&manifest, "dependencies");
        assert_eq!(deps, row.may_depend_on, "{name}: the map's dependencies");
        let dev = granhop_dependencies(&manifest, "dev-dependencies");
        let dev_only: BTreeSet<String> = dev.difference(&deps).cloned().collect();
        assert_eq!(
            dev_only, row.tests_only,
            "{name}: the map's test-only dependencies"
        );
        let layer = |dep: &String| *layer_of.get(dep.as_str()).expect("a crate of the map");
        for dep in &deps {
            assert!(
                layer(dep) < row.layer,
                "{name} (layer {}) depends on {dep} (layer {})",
                row.layer,
                layer(dep)
            );
        }
        for dep in &dev_only {
            assert!(
                layer(dep) <= row.layer,
                "{name}'s tests (layer {}) use {dep} (layer {})",
                row.layer,
                layer(dep)
            );
        }
    }
}

/// A crate's modules by path (`world::forces`), with their files.
fn modules(src: &Path) -> BTreeMap<String, PathBuf> {
    let mut found = BTreeMap::new();
    let mut folders = vec![src.to_owned()];
    while let Some(folder) = folders.pop() {
        for entry in std::fs::read_dir(&folder).expect("source folder") {
            let path = entry.expect("entry").path();
            if path.is_dir() {
                folders.push(path);
                continue;
            }
            let relative = path
                .strip_prefix(src)
                .expect("inside src")
                .with_extension("");
            let mut parts: Vec<String> = relative
                .iter()
                .map(|p| p.to_string_lossy().into_owned())
                .collect();
            if parts.iter().any(|p| p == "tests") || path.extension() != Some("rs".as_ref()) {
                continue;
            }
            if matches!(
                parts.last().map(String::as_str),
                Some("lib" | "main" | "mod")
            ) {
                parts.pop();
            }
            found.insert(parts.join("::"), path);
        }
    }
    found
}

/// The modules of the same crate that `module` (in `file`) imports: every
/// `crate::a::b` and `super::a` path outside comments and test modules,
/// resolved to the longest module it names; its own ancestors and
/// descendants are not counted (a parent declares and re-exports its
/// children).
fn imports(module: &str, file: &Path, all: &BTreeMap<String, PathBuf>) -> BTreeSet<String> {
    let text = std::fs::read_to_string(file).expect("source");
    let code = text.split("#[cfg(test)]").next().unwrap_or_default();
    let here: Vec<&str> = module.split("::").filter(|p| !p.is_empty()).collect();
    let mut found = BTreeSet::new();
    for line in code.lines() {
        let line = line.split("//").next().unwrap_or_default();
        for (prefix, base) in [
            ("crate::", &[][..]),
            ("super::", &here[..here.len().saturating_sub(1)]),
        ] {
            for (at, _) in line.match_indices(prefix) {
                let before = line[..at].chars().next_back();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                    continue;
                }
                let rest = &line[at + prefix.len()..];
                let path: Vec<&str> = rest
                    .split(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                    .next()
                    .unwrap_or_default()
                    .split("::")
                    .collect();
                let target: Vec<&str> = base.iter().copied().chain(path).collect();
                let named = (1..=target.len())
                    .rev()
                    .map(|k| target[..k].join("::"))
                    .find(|t| all.contains_key(t));
                if let Some(t) = named {
                    let related = t == module
                        || module.starts_with(&format!("{t}::"))
                        || t.starts_with(&format!("{module}::"))
                        || (t.is_empty() || module.is_empty());
                    if !related {
                        found.insert(t);
                    }
                }
            }
        }
    }
    found
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let mut circles = Vec::new();
    for row in crate_map().values() {
        let src = root().join(&row.folder).join("src");
        if !src.is_dir() {
            continue;
        }
        let all = modules(&src);
        let graph: BTreeMap<&String, BTreeSet<String>> =
            all.iter().map(|(m, f)| (m, imports(m, f, &all))).collect();
        // A circle exists when some module reaches itself.
        for start in graph.keys() {
            let mut seen = BTreeSet::new();
            let mut frontier: Vec<&String> = graph[start].iter().collect();
            while let Some(m) = frontier.pop() {
                if m == *start {
                    circles.push(format!("{}: {start}", row.folder));
                    break;
                }
                if seen.insert(m.clone()) {
                    frontier.extend(graph.get(m).into_iter().flatten());
                }
            }
        }
    }
    assert!(
        circles.is_empty(),
        "modules in an import circle: {circles:#?}"
    );
}
