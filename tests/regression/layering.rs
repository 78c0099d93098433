//! The layers depend one way only: core ← config ← models (gait, bws; full on both) ← tune ← cli,
//! output and plot apart from the models. Each file of a lower layer may name (outside comments)
//! only the crate modules its layer allows, so an import circle cannot come back unnoticed.

use std::path::Path;

/// Every top-level module of the crate that a lower layer could wrongly reach.
const MODULES: &[&str] = &[
    "core",
    "config",
    "gait",
    "bws",
    "full",
    "tune",
    "cli",
    "output",
    "plot",
    "report",
    "reproduce",
];

/// (layer, the modules it may name besides itself).
const LAYERS: &[(&str, &[&str])] = &[
    ("core", &[]),
    ("config", &["core"]),
    ("gait", &["core", "config"]),
    ("bws", &["core", "config"]),
    ("full", &["core", "config", "gait", "bws"]),
];

/// The code of a file without its comments (line comments and doc comments).
fn code(text: &str) -> String {
    text.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The crate modules a piece of code names: `crate::m` and `crate::{…, m::…}`.
fn named_modules(code: &str) -> Vec<&'static str> {
    let mut found = Vec::new();
    for (i, _) in code.match_indices("crate::") {
        let rest = &code[i + "crate::".len()..];
        let names: Vec<&str> = match rest.strip_prefix('{') {
            Some(group) => group
                .split('}')
                .next()
                .unwrap_or("")
                .split(',')
                .map(|item| item.trim().split("::").next().unwrap_or(""))
                .collect(),
            None => vec![rest
                .split(|c: char| !(c.is_alphanumeric() || c == '_'))
                .next()
                .unwrap_or("")],
        };
        for n in names {
            if let Some(m) = MODULES.iter().find(|m| **m == n) {
                found.push(*m);
            }
        }
    }
    found
}

fn files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

#[test]
fn the_scanner_sees_plain_and_grouped_paths_but_not_comments() {
    let c =
        code("use crate::gait::X; // crate::tune\nuse crate::{bws::Y, core};\n/// [`crate::plot`]");
    assert_eq!(named_modules(&c), vec!["gait", "bws", "core"]);
}

#[test]
fn lower_layers_name_only_the_layers_below() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut wrong = Vec::new();
    for (layer, allowed) in LAYERS {
        let dir = src.join(layer);
        let mut fs = Vec::new();
        files(&dir, &mut fs);
        assert!(!fs.is_empty(), "no files under {}", dir.display());
        for f in fs {
            let text = std::fs::read_to_string(&f).unwrap();
            for m in named_modules(&code(&text)) {
                if m != *layer && !allowed.contains(&m) {
                    wrong.push(format!("{} names crate::{m}", f.display()));
                }
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}

/// A file's module path inside the crate: `src/core/lanes.rs` → `core::lanes`,
/// `src/gait/simulation/mod.rs` → `gait::simulation`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The paths a piece of code names through `crate::`, `super::` or `self::`, each resolved to
/// an absolute module path (the items' names included; grouped imports expanded one level).
/// `pub use` lines are re-exports, not dependencies, and are skipped; so are test modules.
fn named_paths(code: &str, module: &[String], is_mod_rs: bool) -> Vec<Vec<String>> {
    let code = code.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = Vec::new();
    for line_or_stmt in code.split(';') {
        let stmt = line_or_stmt.trim_start();
        if stmt.starts_with("pub use") || stmt.starts_with("pub(crate) use") {
            continue;
        }
        // a child module named bare (`use lane::Lane;` in the parent): as `self::lane::…`
        let children: Vec<String> = code
            .lines()
            .filter_map(|l| {
                let l = l.trim();
                let l = l.strip_prefix("pub ").unwrap_or(l);
                l.strip_prefix("mod ")?
                    .strip_suffix(';')
                    .map(str::to_string)
            })
            .collect();
        let bare: Vec<String> = children.iter().map(|c| format!("{c}::")).collect();
        let starts = ["crate::", "super::", "self::"]
            .into_iter()
            .map(str::to_string)
            .chain(bare);
        for start in starts {
            let start = start.as_str();
            for (i, _) in stmt.match_indices(start) {
                // not the tail of a longer identifier or path (`super::super::` counts once)
                if i > 0 {
                    let prev = stmt[..i].chars().last().unwrap();
                    if prev.is_alphanumeric() || prev == '_' || prev == ':' {
                        continue;
                    }
                }
                let rest = &stmt[i..];
                let path: String = rest
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':' || *c == '{')
                    .collect();
                let (prefix, group) = match path.find('{') {
                    Some(k) => (&path[..k], {
                        let inner = &rest[k + 1..];
                        inner.split('}').next().unwrap_or("").to_string()
                    }),
                    None => (path.as_str(), String::new()),
                };
                let mut base: Vec<String> = Vec::new();
                let mut segs = prefix.split("::").filter(|s| !s.is_empty()).peekable();
                match segs.peek().copied() {
                    Some("crate") => {
                        segs.next();
                    }
                    _ => {
                        // the module a relative path starts from: a file `foo.rs` is module
                        // `parent::foo`, so its `super` is `parent`
                        base = module.to_vec();
                        let _ = is_mod_rs;
                        while segs.peek() == Some(&"self") {
                            segs.next();
                        }
                        while segs.peek() == Some(&"super") {
                            segs.next();
                            base.pop();
                        }
                    }
                }
                base.extend(segs.map(str::to_string));
                if group.is_empty() {
                    out.push(base);
                } else {
                    for item in group.split(',') {
                        let mut p = base.clone();
                        p.extend(
                            item.trim()
                                .split("::")
                                .filter(|s| !s.is_empty() && *s != "self")
                                .map(|s| s.trim().to_string()),
                        );
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// The cycles of `use`/path references between the files of each layer: (layer, the files of
/// each strongly connected component of more than one file, sorted).
fn import_cycles(layer: &str) -> Vec<Vec<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut fs = Vec::new();
    files(&src.join(layer), &mut fs);
    let modules: Vec<Vec<String>> = fs.iter().map(|f| module_of(&src, f)).collect();
    let index = |m: &[String]| modules.iter().position(|x| x.as_slice() == m);
    // a mod.rs's re-exports: name → the module it comes from
    let mut reexports: Vec<(Vec<String>, String, Vec<String>)> = Vec::new();
    for (f, m) in fs.iter().zip(&modules) {
        let text = code(&std::fs::read_to_string(f).unwrap());
        for stmt in text.split(';') {
            let stmt = stmt.trim_start();
            let Some(rest) = stmt
                .strip_prefix("pub use ")
                .or_else(|| stmt.strip_prefix("pub(crate) use "))
            else {
                continue;
            };
            let (head, names) = match rest.find('{') {
                Some(k) => (&rest[..k], rest[k + 1..].split('}').next().unwrap_or("")),
                None => match rest.rfind("::") {
                    Some(k) => (&rest[..k + 2], &rest[k + 2..]),
                    None => continue,
                },
            };
            let mut from = m.clone();
            for seg in head.split("::").filter(|s| !s.trim().is_empty()) {
                match seg.trim() {
                    "self" => {}
                    "super" => {
                        from.pop();
                    }
                    "crate" => from.clear(),
                    s => from.push(s.to_string()),
                }
            }
            for name in names.split(',') {
                let name = name.trim().split(" as ").last().unwrap_or("").trim();
                if !name.is_empty() {
                    reexports.push((m.clone(), name.to_string(), from.clone()));
                }
            }
        }
    }
    let resolve = |p: &[String]| -> Option<usize> {
        // the deepest module file the path names; through a re-export where the path names
        // an item of a mod.rs that re-exports it
        for k in (1..=p.len()).rev() {
            if let Some(i) = index(&p[..k]) {
                if let Some(name) = p.get(k) {
                    if let Some((_, _, from)) = reexports
                        .iter()
                        .find(|(m, n, _)| m.as_slice() == &p[..k] && n == name)
                    {
                        return index(from).or(Some(i));
                    }
                }
                return Some(i);
            }
        }
        None
    };
    let n = fs.len();
    let mut edges = vec![Vec::new(); n];
    for (a, f) in fs.iter().enumerate() {
        let text = code(&std::fs::read_to_string(f).unwrap());
        let is_mod = f.file_name().is_some_and(|x| x == "mod.rs");
        for p in named_paths(&text, &modules[a], is_mod) {
            if p.first().map(String::as_str) != Some(layer) {
                continue;
            }
            if let Some(b) = resolve(&p) {
                if b != a && !edges[a].contains(&b) {
                    edges[a].push(b);
                }
            }
        }
    }
    // strongly connected components (Tarjan)
    struct T {
        index: Vec<Option<usize>>,
        low: Vec<usize>,
        on: Vec<bool>,
        stack: Vec<usize>,
        next: usize,
        out: Vec<Vec<usize>>,
    }
    fn visit(v: usize, edges: &[Vec<usize>], t: &mut T) {
        t.index[v] = Some(t.next);
        t.low[v] = t.next;
        t.next += 1;
        t.stack.push(v);
        t.on[v] = true;
        for &w in &edges[v] {
            match t.index[w] {
                None => {
                    visit(w, edges, t);
                    t.low[v] = t.low[v].min(t.low[w]);
                }
                Some(iw) if t.on[w] => t.low[v] = t.low[v].min(iw),
                _ => {}
            }
        }
        if Some(t.low[v]) == t.index[v] {
            let mut c = Vec::new();
            loop {
                let w = t.stack.pop().unwrap();
                t.on[w] = false;
                c.push(w);
                if w == v {
                    break;
                }
            }
            t.out.push(c);
        }
    }
    let mut t = T {
        index: vec![None; n],
        low: vec![0; n],
        on: vec![false; n],
        stack: Vec::new(),
        next: 0,
        out: Vec::new(),
    };
    for v in 0..n {
        if t.index[v].is_none() {
            visit(v, &edges, &mut t);
        }
    }
    let mut cycles: Vec<Vec<String>> = t
        .out
        .into_iter()
        .filter(|c| c.len() > 1)
        .map(|c| {
            let mut names: Vec<String> = c.iter().map(|&i| modules[i].join("::")).collect();
            names.sort();
            names
        })
        .collect();
    cycles.sort();
    cycles
}

/// Known import cycles, each the sorted files (modules) of one strongly connected component.
/// This list must only shrink: a new cycle fails the test, and so does an entry that no longer
/// exists (remove it). It is empty: issue #24 removed the last ones, the model files' (their
/// shared run types are in `simulation/run.rs`, which imports none of the files that use it).
const KNOWN_CYCLES: &[&[&str]] = &[];

#[test]
fn no_import_cycle_within_a_layer_but_the_known_ones() {
    let mut found = Vec::new();
    for layer in ["core", "config", "gait", "bws", "full", "tune"] {
        found.extend(import_cycles(layer));
    }
    let known: Vec<Vec<String>> = KNOWN_CYCLES
        .iter()
        .map(|c| c.iter().map(|s| s.to_string()).collect())
        .collect();
    let new: Vec<String> = found
        .iter()
        .filter(|c| !known.contains(c))
        .map(|c| format!("{c:?}"))
        .collect();
    let gone: Vec<String> = known
        .iter()
        .filter(|c| !found.contains(c))
        .map(|c| format!("{c:?}"))
        .collect();
    assert!(
        new.is_empty() && gone.is_empty(),
        "import cycles not in KNOWN_CYCLES:\n{}\nKNOWN_CYCLES entries that no longer exist \
         (remove them):\n{}",
        new.join("\n"),
        gone.join("\n")
    );
}

#[test]
fn the_cycle_scanner_resolves_relative_paths_and_groups() {
    let m: Vec<String> = ["core", "lanes"].iter().map(|s| s.to_string()).collect();
    let c = code(
        "use super::{exp::exp, sincos};\nlet x = super::super::gait::y(); // crate::tune\npub use run::X;",
    );
    let got = named_paths(&c, &m, false);
    let s: Vec<String> = got.iter().map(|p| p.join("::")).collect();
    assert_eq!(s, vec!["core::exp::exp", "core::sincos", "gait::y"]);
}
