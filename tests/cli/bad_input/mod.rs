//! Bad input never runs, never crashes, never leaves a mess (issue 12): one table per interface
//! (study file, configuration and `--set`, CSV motion, command line, damaged study folder,
//! `eval`, `check`) of inputs and the expected exit status and message fragments. A new
//! interface joins as a new table here. Every refused case must also leave no output folder
//! and print no panic.
//!
//! And the schema test: every system runs once, and the metrics it produces are exactly its
//! declared schema, so the validation of objectives cannot drift from the models.
//!
//! One file per interface: `study_files` and `solvers`, `configurations` (and `--set`, CSV
//! motions), `command_lines` (and damaged study folders), `eval_check` and `schema`.

mod command_lines;
mod configurations;
mod eval_check;
mod schema;
mod solvers;
mod study_files;

use std::path::{Path, PathBuf};

use crate::tune_common;
use rehabtune::tune::schema::{Schema, Shape};
use tune_common::*;

/// One row of a table: a name, the input, the expected exit status and message fragments.
struct Case {
    name: &'static str,
    input: String,
    code: i32,
    expect: &'static [&'static str],
}

fn case(name: &'static str, input: impl Into<String>, expect: &'static [&'static str]) -> Case {
    Case {
        name,
        input: input.into(),
        code: 2,
        expect,
    }
}

/// Run the binary with `args`; check the status, the fragments (in stderr), no panic and that
/// `out` (if any) was not created.
fn expect(c: &Case, args: &[String], out: Option<&Path>) {
    let o = bin().args(args).output().expect("binary runs");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(
        o.status.code(),
        Some(c.code),
        "{}: rehabtune {args:?}\nstdout: {}\nstderr: {err}",
        c.name,
        String::from_utf8_lossy(&o.stdout)
    );
    for e in c.expect {
        assert!(err.contains(e), "{}: `{e}` missing from: {err}", c.name);
    }
    assert!(!err.contains("panicked"), "{}: {err}", c.name);
    if let Some(out) = out {
        assert!(
            !out.exists(),
            "{}: a refused run left {}",
            c.name,
            out.display()
        );
    }
}

/// A first `[[phase]]`: a small Latin hypercube.
const LHS_PHASE: &str = "[[phase]]\nname = \"lhs\"\nsamples = 5\n";

/// A synthetic chain: the Latin hypercube, then a `[[phase]]` with `second` in it.
fn phases(second: &str) -> String {
    synthetic(XY, &format!("{LHS_PHASE}[[phase]]\n{second}"))
}

fn s(x: &str) -> String {
    x.to_string()
}

/// A synthetic grid study.
fn grid() -> String {
    synthetic(XY, "[solver]\nname = \"grid\"\n")
}

/// A synthetic grid study with `term` as its objective's term.
fn with_term(term: &str) -> String {
    format!(
        "system = \"synthetic\"\n{XY}[[objective]]\nname = \"f\"\n[[objective.term]]\n{term}\n[solver]\nname = \"grid\"\n"
    )
}

/// Six gait gains with 100 grid points each.
fn grid_100_pow_6() -> String {
    let mut t = String::from("system = \"gait\"\npreset = 1\n");
    for j in ["hip", "knee"] {
        for g in ["k_s", "k_v", "k_a"] {
            t += &format!(
                "[[parameter]]\nkey = \"gait.waveform.gains.{j}.{g}\"\nlower = 0.1\nupper = 1.0\npoints = 100\n"
            );
        }
    }
    t + "[[objective]]\nname = \"r\"\n[[objective.term]]\nmetric = \"rrmse_hip\"\nreduce = \"last\"\n[solver]\nname = \"grid\"\n"
}

fn small_study(dir: &Path) -> PathBuf {
    write(
        dir,
        "small.toml",
        &synthetic(
            &XY.replace("points = 10", "points = 2"),
            "[solver]\nname = \"grid\"\n",
        ),
    )
}

/// Run `study FILE --out DIR` for each case: refused as [`expect`] checks, and the message names
/// the file.
fn refuse_study_files(dir_name: &str, cases: &[Case]) {
    let dir = tmp(dir_name);
    for c in cases {
        let file = write(&dir, &format!("{}.toml", c.name), &c.input);
        let out = dir.join(format!("{}-out", c.name));
        let args = [
            s("study"),
            file.display().to_string(),
            s("--out"),
            out.display().to_string(),
            s("--quiet"),
        ];
        expect(c, &args, Some(&out));
        // Every message names the file.
        let o = bin().args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains(&format!("{}.toml", c.name)),
            "{}: {err}",
            c.name
        );
    }
}
