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
