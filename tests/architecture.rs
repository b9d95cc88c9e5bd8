//! The crate's module boundaries (issue 14): no import cycle between the top-level modules of
//! `src/`, shared vocabulary below its users, and the solver independent of the scene schema.
//!
//! A module's imports are the `crate::<module>` paths in its files, `use crate::{a, b::c}`
//! groups included, outside `#[cfg(test)] mod tests` blocks (tests may use anything) and
//! comments. The graph's strongly connected components (Tarjan) must all be single modules.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The text without line comments and without the `#[cfg(test)] mod tests { ... }` block.
fn code_of(text: &str) -> String {
    let text: String = text.lines().map(|l| l.split("//").next().unwrap_or("")).collect::<Vec<_>>().join("\n");
    match text.find("#[cfg(test)]") {
        Some(i) if text[i..].trim_start_matches("#[cfg(test)]").trim_start().starts_with("mod tests") => {
            text[..i].to_string()
        }
        _ => text,
    }
}

/// Top-level module names mentioned as `crate::name` (also inside `crate::{...}` groups).
fn imports(code: &str, modules: &BTreeSet<String>) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut rest = code;
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + 7..];
        if let Some(group) = rest.strip_prefix('{') {
            // the top-level names of the group: split at commas of depth 0
            let (mut depth, mut name, mut at_start) = (0i32, String::new(), true);
            for c in group.chars() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        name.clear();
                        at_start = true;
                        continue;
                    }
                    _ => {}
                }
                if depth == 0 && at_start {
                    if c.is_alphanumeric() || c == '_' {
                        name.push(c);
                    } else if !name.is_empty() {
                        if modules.contains(&name) {
                            out.insert(name.clone());
                        }
                        at_start = false;
                    }
                }
            }
        } else {
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            if modules.contains(&name) {
                out.insert(name);
            }
        }
    }
    out
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut modules = BTreeSet::new();
    for e in std::fs::read_dir(&src).unwrap().flatten() {
        let p = e.path();
        let name = p.file_stem().unwrap().to_string_lossy().into_owned();
        if (p.is_dir() || p.extension().is_some_and(|x| x == "rs")) && name != "lib" && name != "main" {
            modules.insert(name);
        }
    }
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut g: BTreeMap<String, BTreeSet<String>> = modules.iter().map(|m| (m.clone(), BTreeSet::new())).collect();
    for f in files {
        let rel = f.strip_prefix(&src).unwrap();
        let module = rel.components().next().unwrap().as_os_str().to_string_lossy().trim_end_matches(".rs").to_string();
        if !modules.contains(&module) {
            continue;
        }
        let code = code_of(&std::fs::read_to_string(&f).unwrap());
        let mut deps = imports(&code, &modules);
        deps.remove(&module);
        g.get_mut(&module).unwrap().extend(deps);
    }
    g
}

/// Strongly connected components of more than one module (Tarjan).
fn cycles(g: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct T<'a> {
        g: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a str) {
        let i = t.index.len();
        t.index.insert(v, i);
        t.low.insert(v, i);
        t.stack.push(v);
        t.on.insert(v);
        for w in &t.g[v] {
            let w = w.as_str();
            if !t.index.contains_key(w) {
                visit(t, w);
                let lw = t.low[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if t.on.contains(w) {
                let iw = t.index[w];
                let lv = t.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if t.low[v] == t.index[v] {
            let mut c = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                c.push(w.to_string());
                if w == v {
                    break;
                }
            }
            if c.len() > 1 {
                c.sort();
                t.out.push(c);
            }
        }
    }
    let mut t =
        T { g, index: BTreeMap::new(), low: BTreeMap::new(), stack: Vec::new(), on: BTreeSet::new(), out: vec![] };
    for v in g.keys() {
        if !t.index.contains_key(v.as_str()) {
            visit(&mut t, v);
        }
    }
    t.out
}

#[test]
fn the_top_level_modules_import_each_other_without_a_cycle() {
    let g = graph();
    assert!(g.len() > 15, "found only {:?}", g.keys());
    let c = cycles(&g);
    let edges: Vec<String> =
        g.iter().map(|(m, d)| format!("{m} -> {}", d.iter().cloned().collect::<Vec<_>>().join(", "))).collect();
    assert!(c.is_empty(), "import cycles {c:?}; the graph:\n{}", edges.join("\n"));
}

#[test]
fn shared_vocabulary_sits_below_its_users_and_the_solver_takes_its_own_parameters() {
    let g = graph();
    for leaf in ["problem", "io", "units", "geom", "progress", "numerics"] {
        let d = &g[leaf];
        assert!(d.is_empty() || (leaf == "geom" && d.iter().all(|m| m == "offset")), "{leaf} imports {d:?}");
    }
    for (m, forbidden) in
        [("fem", "scene"), ("mesh", "scene"), ("material", "scene"), ("pattern", "scene"), ("cam", "layout")]
    {
        assert!(!g[m].contains(forbidden), "{m} imports {forbidden}: {:?}", g[m]);
    }
    // the CLI is the top: nothing imports it
    for (m, d) in &g {
        assert!(!d.contains("cli"), "{m} imports cli");
    }
}

#[test]
fn the_cycle_finder_finds_a_cycle() {
    let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let s = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<BTreeSet<_>>();
    g.insert("a".into(), s(&["b"]));
    g.insert("b".into(), s(&["c"]));
    g.insert("c".into(), s(&["a"]));
    g.insert("d".into(), s(&["a"]));
    assert_eq!(cycles(&g), vec![vec!["a".to_string(), "b".into(), "c".into()]]);
    let mods = s(&["scene", "fem", "geom"]);
    assert_eq!(imports("use crate::{fem::Model, geom::{RectMm, Ring}};\nlet x = crate::scene::parse;", &mods), mods);
}
