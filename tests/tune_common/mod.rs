//! Shared helpers of the `tune_*` tests: study files of the synthetic system, running the binary,
//! reading Parquet back.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use polars::prelude::*;

/// The binary under test.
pub fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_rehabtune"))
}

/// Run the binary; panics with its output unless it exits with `code`.
pub fn run_expect(args: &[&str], code: i32) -> Output {
    let out = bin().args(args).output().expect("binary runs");
    assert_eq!(
        out.status.code(),
        Some(code),
        "rehabtune {args:?}\nstdout:\n{}\nstderr:\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A fresh temporary folder for one test.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rehabtune-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Write `text` to `dir/name` and return the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The synthetic system's x, y (and optionally n) parameters with grid points.
pub const XY: &str = r#"
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
points = 10
start = 0.8
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
points = 10
start = 0.2
"#;

/// The integer n parameter.
pub const N: &str = r#"
[[parameter]]
key = "gait.period.n_win"
lower = 1
upper = 8
kind = "integer"
points = 8
"#;

/// The objective f.
pub const F: &str = r#"
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
"#;

/// A synthetic study: parameters, objective, then `tail` (solver, budget).
pub fn synthetic(params: &str, tail: &str) -> String {
    format!("system = \"synthetic\"\nseed = 11\n{params}{F}{tail}")
}

/// Read a Parquet file.
pub fn parquet(path: &Path) -> DataFrame {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    ParquetReader::new(f).finish().unwrap()
}

/// Read a Parquet file without its wall-time column.
pub fn parquet_no_wall(path: &Path) -> DataFrame {
    parquet(path).drop("wall_time").unwrap()
}

/// Assert two frames are equal, value for value (floats bit for bit).
pub fn assert_frames_equal(a: &DataFrame, b: &DataFrame) {
    assert_eq!(a.get_column_names(), b.get_column_names());
    assert_eq!(a.height(), b.height());
    for (ca, cb) in a.columns().iter().zip(b.columns()) {
        match ca.dtype() {
            DataType::Float64 => {
                let bits = |c: &Column| -> Vec<Option<u64>> {
                    let f = c.f64().unwrap();
                    (0..f.len()).map(|i| f.get(i).map(f64::to_bits)).collect()
                };
                let (va, vb) = (bits(ca), bits(cb));
                assert_eq!(va, vb, "column {}", ca.name());
            }
            _ => assert!(ca.equals_missing(cb), "column {}", ca.name()),
        }
    }
}

/// The shipped rope-force study of the BWS (walk and squat patients, so that a batch mixes two
/// scenarios), its solver replaced by `samples` Latin-hypercube samples (batches of 16) of short
/// runs.
pub fn short_bws_force(samples: usize) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/bws_force.toml"
    ))
    .unwrap();
    // The shipped solver (a `[solver]` table or a `[[phase]]` chain) runs up to `[check]`.
    let from = text
        .find("\n[[phase]]")
        .or_else(|| text.find("\n[solver]"))
        .expect("a solver");
    let to = text.find("\n[check]").expect("[check]");
    format!(
        "{}\n[solver]\nname = \"lhs\"\nsamples = {samples}\nbatch = 16\n{}",
        &text[..from],
        &text[to..]
    )
    .replacen(
        "\n[[parameter]]",
        "\n[config]\nbws.scenario.pretension = 0.5\nbws.scenario.walk.duration = 0.8\n\
         bws.scenario.walk.onset = 0.1\nbws.scenario.squat.down = 0.3\n\
         bws.scenario.squat.hold = 0.1\nbws.scenario.squat.up = 0.3\n\
         bws.scenario.squat.hold_end = 0.1\nbws.scenario.squat.depth = 0.2\n\n[[parameter]]",
        1,
    )
}

/// `studies/full_joint.toml` with a Latin hypercube of `samples` instead of its solver, on a
/// 4 s gait (condition 3) after a 0.5 s pretension.
pub fn short_full_joint(samples: usize) -> String {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/full_joint.toml"
    ))
    .unwrap();
    let from = text
        .find("\n[[phase]]")
        .or_else(|| text.find("\n[solver]"))
        .expect("a solver");
    let to = text.find("\n[check]").expect("[check]");
    format!(
        "{}\n[solver]\nname = \"lhs\"\nsamples = {samples}\nbatch = 16\n{}",
        &text[..from],
        &text[to..]
    )
    .replacen(
        "\n[[parameter]]",
        "\n[config]\ngait.duration = 4.0\nbws.scenario.pretension = 0.5\n\n[[parameter]]",
        1,
    )
}
