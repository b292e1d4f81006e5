//! No import circles between the core's modules (ARCHITECTURE.md, "Invariants"), and the core
//! knows nothing of wgpu, winit or clap. The module graph is read from the source: every
//! `crate::…`, `super::…` and child-module path in every file (unit tests left out), resolved to
//! the module file it names.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

type Module = Vec<String>;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every module of the crate, by path (`["load", "gltf", "scene"]`), with its source.
fn modules() -> BTreeMap<Module, String> {
    fn walk(dir: &Path, root: &Path, out: &mut BTreeMap<Module, String>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(&path, root, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                let rel = path.strip_prefix(root).unwrap().with_extension("");
                let mut parts: Module = rel
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
                    parts.pop();
                }
                out.insert(parts, std::fs::read_to_string(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(&src(), &src(), &mut out);
    out
}

/// The source without comments and without its unit tests (last in a file, and their
/// `super` is the file itself).
fn code(source: &str) -> String {
    let without_tests = source.split("#[cfg(test)]").next().unwrap();
    without_tests
        .lines()
        .map(|l| l.split("//").next().unwrap())
        .collect::<Vec<_>>()
        .join("\n")
}

/// Expand a `use` tree (`a::{b, c::{d, e as f}}`) into its paths.
fn expand(tree: &str) -> Vec<Vec<String>> {
    fn rec(prefix: &[String], s: &str, out: &mut Vec<Vec<String>>) {
        let (mut depth, mut start) = (0, 0);
        let mut items = Vec::new();
        for (i, c) in s.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    items.push(&s[start..i]);
                    start = i + 1;
                }
                _ => {}
            }
        }
        items.push(&s[start..]);
        for item in items.into_iter().filter(|i| !i.is_empty()) {
            match item.split_once('{') {
                Some((head, rest)) => {
                    let mut p = prefix.to_vec();
                    p.extend(head.split("::").filter(|x| !x.is_empty()).map(String::from));
                    rec(&p, &rest[..rest.len() - 1], out);
                }
                None => {
                    let mut p = prefix.to_vec();
                    p.extend(item.split("::").filter(|x| !x.is_empty()).map(String::from));
                    out.push(p);
                }
            }
        }
    }
    let mut tree = tree.to_string();
    while let Some(i) = tree.find(" as ") {
        let end = tree[i + 4..]
            .find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .map_or(tree.len(), |e| i + 4 + e);
        tree.replace_range(i..end, "");
    }
    let tree: String = tree.chars().filter(|c| !c.is_whitespace()).collect();
    let mut out = Vec::new();
    rec(&[], &tree, &mut out);
    out
}

/// Every path in `code` that starts at `start` (`crate::`, `super::` or a child's name).
fn paths_from(code: &str, start: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let is_ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut at = 0;
    while let Some(i) = code[at..].find(start) {
        let i = at + i;
        at = i + start.len();
        let before = code[..i].chars().next_back();
        if before.is_some_and(|c| is_ident(c) || c == ':') {
            continue;
        }
        let rest = &code[i..];
        // A use tree (`use crate::{a, b::c};`): up to the semicolon.
        let in_use = code[..i].trim_end().ends_with("use");
        if in_use {
            let end = rest.find(';').unwrap_or(rest.len());
            out.extend(expand(&rest[..end]));
        } else {
            let end = rest
                .find(|c: char| !(is_ident(c) || c == ':'))
                .unwrap_or(rest.len());
            out.push(
                rest[..end]
                    .split("::")
                    .filter(|x| !x.is_empty())
                    .map(String::from)
                    .collect(),
            );
        }
    }
    out
}

/// The module graph: an edge from each module to every other module it names.
fn graph() -> BTreeMap<Module, BTreeSet<Module>> {
    let modules = modules();
    let resolve = |path: &[String]| -> Module {
        (0..=path.len())
            .rev()
            .map(|n| path[..n].to_vec())
            .find(|p| modules.contains_key(p))
            .unwrap_or_default()
    };
    let mut edges = BTreeMap::new();
    for (module, source) in &modules {
        let code = code(source);
        let mut targets = BTreeSet::new();
        let mut add = |absolute: Vec<String>| {
            let t = resolve(&absolute);
            if &t != module && !t.is_empty() {
                targets.insert(t);
            }
        };
        for p in paths_from(&code, "crate::") {
            add(p[1..].to_vec());
        }
        for p in paths_from(&code, "super::") {
            let mut base = module.clone();
            let mut rest = &p[..];
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest = &rest[1..];
            }
            base.extend(rest.iter().cloned());
            add(base);
        }
        // The file's own child modules, named bare (`mod shells;` … `shells::fill`).
        for line in code.lines() {
            let line = line
                .trim()
                .trim_start_matches("pub ")
                .trim_start_matches("pub(crate) ");
            if let Some(child) = line.strip_prefix("mod ").and_then(|l| l.strip_suffix(';')) {
                let child = format!("{child}::");
                for p in paths_from(&code, &child) {
                    let mut absolute = module.clone();
                    absolute.extend(p);
                    add(absolute);
                }
            }
        }
        edges.insert(module.clone(), targets);
    }
    edges
}

/// The strongly connected components with more than one module (Tarjan).
fn cycles(edges: &BTreeMap<Module, BTreeSet<Module>>) -> Vec<BTreeSet<Module>> {
    struct State<'a> {
        edges: &'a BTreeMap<Module, BTreeSet<Module>>,
        index: BTreeMap<&'a Module, usize>,
        low: BTreeMap<&'a Module, usize>,
        stack: Vec<&'a Module>,
        found: Vec<BTreeSet<Module>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a Module) {
        let i = s.index.len();
        s.index.insert(v, i);
        s.low.insert(v, i);
        s.stack.push(v);
        for w in s.edges.get(v).into_iter().flatten() {
            let w = s.edges.get_key_value(w).map_or(w, |(k, _)| k);
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.stack.contains(&w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = BTreeSet::new();
            while let Some(w) = s.stack.pop() {
                component.insert(w.clone());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                s.found.push(component);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        found: Vec::new(),
    };
    for v in edges.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.found
}

fn name(m: &Module) -> String {
    m.join("::")
}

fn module(path: &str) -> Module {
    path.split("::").map(String::from).collect()
}

#[test]
fn top_level_modules_have_no_import_circle() {
    let mut top: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (from, targets) in graph() {
        let from = from.into_iter().take(1).collect::<Module>();
        let entry = top.entry(from.clone()).or_default();
        entry.extend(
            targets
                .into_iter()
                .map(|t| t.into_iter().take(1).collect::<Module>())
                .filter(|t| *t != from),
        );
    }
    assert!(top.len() > 10, "the walk found only {} modules", top.len());
    assert!(top[&module("bake")].contains(&module("format")));
    let found = cycles(&top);
    assert!(found.is_empty(), "import circles: {found:?}");
    // format is the bottom: it imports nothing from the crate.
    assert!(
        top[&module("format")].is_empty(),
        "{:?}",
        top[&module("format")]
    );
}

#[test]
fn files_have_no_import_circle_but_the_known_one() {
    let edges = graph();
    assert!(edges[&module("load::gltf")].contains(&module("load::gltf::scene")));
    assert!(edges[&module("load::rig")].contains(&module("load::document")));
    let found: Vec<Vec<String>> = cycles(&edges)
        .into_iter()
        .map(|c| c.iter().map(name).collect())
        .collect();
    // `Quantization` lives in bake/quantize.rs and `BakedAsset` carries it; it is to move to
    // format.rs (ARCHITECTURE.md).
    let known = vec![vec!["bake".to_string(), "bake::quantize".to_string()]];
    assert_eq!(found, known, "import circles between files");
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut edges = BTreeMap::new();
    edges.insert(module("a"), BTreeSet::from([module("b")]));
    edges.insert(module("b"), BTreeSet::from([module("a")]));
    edges.insert(module("c"), BTreeSet::from([module("a")]));
    assert_eq!(
        cycles(&edges),
        vec![BTreeSet::from([module("a"), module("b")])]
    );
    assert_eq!(
        expand("{a::{b, c as d}, e}"),
        vec![vec!["a", "b"], vec!["a", "c"], vec!["e"]]
    );
}

#[test]
fn the_core_knows_nothing_of_wgpu_winit_or_clap() {
    let manifest =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).unwrap();
    for dep in ["wgpu", "winit", "clap", "furbake-viewer", "furbake-study"] {
        assert!(
            !manifest.lines().any(|l| l.trim_start().starts_with(dep)),
            "furbake-core depends on {dep}"
        );
    }
}
