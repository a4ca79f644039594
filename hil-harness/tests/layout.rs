//! The harness's layering, checked on its sources (docs/ARCHITECTURE.md): each module imports
//! only from its own group or the groups below it, no two modules import each other through any
//! chain, and no source file grows past the length at which it starts to mix concerns.
//!
//! An import is any `crate::…` path in code (comments and doc comments are not imports; unit-test
//! modules, from the first `#[cfg(test)]` on, are left out, since tests may use a fixture from
//! anywhere).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The groups from the bottom up; a group may import from the ones before it.
const LAYERS: [&str; 6] = ["link", "engine", "results", "dp", "studies", "cli"];

/// Longest harness source file, in lines of non-test code.
const MAX_LINES: usize = 800;

struct Module {
    file: PathBuf,
    code: String,
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The modules of `src`, by path (`engine::lockstep`), with their non-test code.
fn modules() -> BTreeMap<String, Module> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut mods = BTreeMap::new();
    for file in files {
        let rel = file.strip_prefix(&src).unwrap().with_extension("");
        let mut parts: Vec<String> =
            rel.components().map(|c| c.as_os_str().to_string_lossy().into_owned()).collect();
        if parts.last().is_some_and(|p| p == "mod") {
            parts.pop();
        }
        if parts == ["lib"] || parts == ["main"] {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        let code: Vec<&str> = text
            .lines()
            .take_while(|l| l.trim() != "#[cfg(test)]")
            .map(|l| l.split("//").next().unwrap_or(""))
            .collect();
        mods.insert(parts.join("::"), Module { file, code: code.join("\n") });
    }
    mods
}

/// The modules `m` imports: the longest module prefix of each `crate::` path.
fn imports(m: &Module, mods: &BTreeMap<String, Module>, me: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (i, _) in m.code.match_indices("crate::") {
        let rest = &m.code[i + "crate::".len()..];
        let path: String = rest
            .chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_' || *c == ':')
            .collect();
        let parts: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
        if let Some(k) =
            (1..=parts.len()).rev().find(|&k| mods.contains_key(&parts[..k].join("::")))
        {
            let target = parts[..k].join("::");
            if target != me {
                out.insert(target);
            }
        }
    }
    out
}

fn layer(module: &str) -> usize {
    let group = module.split("::").next().unwrap();
    LAYERS.iter().position(|l| *l == group).unwrap_or_else(|| {
        panic!("module {module} is in no group of {LAYERS:?}: add it to one (docs/ARCHITECTURE.md)")
    })
}

#[test]
fn imports_only_go_down() {
    let mods = modules();
    let mut upward = Vec::new();
    for (name, m) in &mods {
        for target in imports(m, &mods, name) {
            if layer(&target) > layer(name) {
                upward.push(format!("{name} imports {target} ({})", m.file.display()));
            }
        }
    }
    assert!(upward.is_empty(), "imports against the layering:\n{}", upward.join("\n"));
}

#[test]
fn no_import_cycles() {
    let mods = modules();
    let graph: BTreeMap<&str, BTreeSet<String>> =
        mods.iter().map(|(n, m)| (n.as_str(), imports(m, &mods, n))).collect();
    let reaches = |from: &str, to: &str| {
        let mut seen = BTreeSet::new();
        let mut stack = vec![from.to_string()];
        while let Some(x) = stack.pop() {
            if x == to {
                return true;
            }
            if seen.insert(x.clone()) {
                stack.extend(graph.get(x.as_str()).into_iter().flatten().cloned());
            }
        }
        false
    };
    let mut cycles = BTreeSet::new();
    for (a, targets) in &graph {
        for b in targets {
            if reaches(b, a) {
                cycles.insert(if *a < b.as_str() {
                    (a.to_string(), b.clone())
                } else {
                    (b.clone(), a.to_string())
                });
            }
        }
    }
    let list: Vec<String> = cycles.iter().map(|(a, b)| format!("{a} <-> {b}")).collect();
    assert!(
        list.is_empty(),
        "modules that import each other (directly or through others):\n{}",
        list.join("\n")
    );
}

#[test]
fn no_source_file_is_too_long() {
    let long: Vec<String> = modules()
        .values()
        .filter_map(|m| {
            let n = m.code.lines().count();
            (n > MAX_LINES)
                .then(|| format!("{}: {n} lines of code before its tests", m.file.display()))
        })
        .collect();
    assert!(
        long.is_empty(),
        "files over {MAX_LINES} lines; split them by concern:\n{}",
        long.join("\n")
    );
}

/// The checks above must see the imports they judge: a known downward import is found.
#[test]
fn the_import_scan_finds_imports() {
    let mods = modules();
    let lockstep = &mods["engine::lockstep"];
    assert!(imports(lockstep, &mods, "engine::lockstep").contains("engine::tick"));
}
