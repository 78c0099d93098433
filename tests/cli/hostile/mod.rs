//! Hostile inputs, closed pipes, loops and overnight logs (issue 26): one module per failure
//! class, each a table or a row that failed before its fix. Every case also checks that no
//! panic is printed. Shared here: running the binary with a closed stdout or a hang guard, and
//! a small synthetic study.

use crate::tune_common;

mod damaged;
mod data;
mod eval_echo;
mod loops;
mod out_kinds;
mod overnight;
mod phases;
mod pipes;
mod slurm;

use std::path::{Path, PathBuf};
use std::process::Output;

use tune_common::*;

/// A synthetic grid study of 2 × 2 points in `dir`.
pub fn small_study(dir: &Path) -> PathBuf {
    write(
        dir,
        "small.toml",
        &synthetic(
            &XY.replace("points = 10", "points = 2"),
            "[solver]\nname = \"grid\"\n",
        ),
    )
}

/// Run `small_study` into `dir/name` and return the folder.
pub fn ran_study(dir: &Path, name: &str) -> PathBuf {
    let study = small_study(dir);
    let out = dir.join(name);
    run_expect(
        &[
            "study",
            study.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
            "--no-plots",
        ],
        0,
    );
    out
}

/// `p` as a `&str` argument.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Run the binary; assert the exit `code`, each of `expect` in stderr, and no panic.
pub fn expect(args: &[&str], code: i32, expect: &[&str]) -> Output {
    let o = bin().args(args).output().expect("binary runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(code),
        "rehabtune {args:?}\nstdout: {}\nstderr: {err}",
        String::from_utf8_lossy(&o.stdout)
    );
    for e in expect {
        assert!(
            err.contains(e),
            "rehabtune {args:?}: `{e}` missing from: {err}"
        );
    }
    assert!(!err.contains("panicked"), "rehabtune {args:?}: {err}");
    o
}

/// Every file below `dir` with its bytes, sorted by path (to show a refused run changed
/// nothing).
pub fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                v.extend(snapshot(&p));
            } else {
                v.push((p.clone(), std::fs::read(&p).unwrap_or_default()));
            }
        }
    }
    v.sort();
    v
}
