//! `rehabtune eval` for outside optimisers (Optuna, nevergrad): `--space` describes the study's
//! search space, every scored result exits 0 (failed, diverged and infeasible with the penalty),
//! bad input exits 2 with nothing on stdout, integers are rounded as the solvers round them, and
//! one thread is the default.

use crate::tune_common;

use std::path::{Path, PathBuf};

use rehabtune::tune::space::{Kind, Scale};
use rehabtune::tune::Study;
use serde_json::{json, Value};
use tune_common::*;

/// x on a log scale with a start, y with grid values, n an integer up to the panicking region
/// (n ≥ 100), a constraint f ≤ 0.5 and a penalty of 777.
const STUDY: &str = r#"system = "synthetic"
seed = 3
penalty = 777.0
[[parameter]]
key = "gait.waveform.gains.hip.k_s"
lower = 0.1
upper = 1.0
scale = "log"
start = 0.8
[[parameter]]
key = "gait.waveform.gains.knee.k_s"
lower = 0.1
upper = 1.0
values = [0.95, 0.6, 0.3]
[[parameter]]
key = "gait.period.n_win"
lower = 0.5
upper = 150.0
kind = "integer"
[[objective]]
name = "f"
[[objective.term]]
metric = "f"
[[constraint]]
metric = "f"
max = 0.5
[solver]
name = "nelder-mead"
"#;

fn study(dir: &Path) -> PathBuf {
    write(dir, "s.toml", STUDY)
}

/// `eval --study FILE ARGS…` with exit 0: the JSON on stdout.
fn eval(file: &Path, args: &[&str]) -> Value {
    let mut a = vec!["eval", "--study", file.to_str().unwrap()];
    a.extend_from_slice(args);
    let o = run_expect(&a, 0);
    serde_json::from_slice(&o.stdout).expect("stdout is one JSON document")
}

#[test]
fn space_describes_the_study_and_nothing_else() {
    let dir = tmp("eval-space");
    let file = study(&dir);
    let o = run_expect(&["eval", "--space", "--study", file.to_str().unwrap()], 0);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    let top: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
    assert_eq!(top, ["objectives", "parameters", "penalty"]);
    assert_eq!(
        v["parameters"],
        json!([
            {"key": "gait.waveform.gains.hip.k_s", "lower": 0.1, "upper": 1.0, "scale": "log",
             "kind": "real", "start": 0.8},
            {"key": "gait.waveform.gains.knee.k_s", "lower": 0.1, "upper": 1.0, "scale": "linear",
             "kind": "real", "values": [0.3, 0.6, 0.95]},
            // An integer parameter's bounds are its first and last integer.
            {"key": "gait.period.n_win", "lower": 1, "upper": 150, "scale": "linear",
             "kind": "integer"},
        ])
    );
    assert_eq!(
        v["objectives"],
        json!([{"name": "f", "direction": "minimize"}])
    );
    assert_eq!(v["penalty"], 777.0);
    // The same as the study the library reads.
    let s = Study::load(&file).unwrap();
    for (p, j) in s
        .space
        .params
        .iter()
        .zip(v["parameters"].as_array().unwrap())
    {
        assert_eq!(j["key"], p.key.as_str());
        let (lower, upper) = match p.kind {
            Kind::Integer => (p.lower.ceil(), p.upper.floor()),
            Kind::Real => (p.lower, p.upper),
        };
        assert_eq!(j["lower"].as_f64(), Some(lower));
        assert_eq!(j["upper"].as_f64(), Some(upper));
        assert_eq!(j["scale"] == "log", p.scale == Scale::Log);
        assert_eq!(j.get("start").and_then(Value::as_f64), p.start);
    }
    // The printed text is deterministic.
    let o2 = run_expect(&["eval", "--space", "--study", file.to_str().unwrap()], 0);
    assert_eq!(o.stdout, o2.stdout);
    // --space needs --study and runs nothing else.
    run_expect(&["eval", "--space", "--system", "synthetic"], 2);
    let o = run_expect(
        &[
            "eval",
            "--space",
            "--study",
            file.to_str().unwrap(),
            "--set",
            "gait.period.n_win=3",
        ],
        2,
    );
    assert!(o.stdout.is_empty());
}

#[test]
fn failed_diverged_and_infeasible_results_exit_0_with_the_penalty() {
    let dir = tmp("eval-status");
    let file = study(&dir);
    let x = "gait.waveform.gains.hip.k_s";
    let y = "gait.waveform.gains.knee.k_s";
    let cases: [(Vec<String>, &str, &str); 4] = [
        (
            vec![
                format!("{x}=0.3"),
                format!("{y}=0.6"),
                "gait.period.n_win=5".into(),
            ],
            "ok",
            "",
        ),
        // x, y > 0.9: the synthetic system's RK4 diverges.
        (
            vec![format!("{x}=0.95"), format!("{y}=0.95")],
            "diverged",
            "diverged at t =",
        ),
        // f > 0.5 violates the constraint.
        (
            vec![format!("{x}=0.1"), format!("{y}=0.1")],
            "infeasible",
            "constraint f",
        ),
        // n ≥ 100: the model panics.
        (vec!["gait.period.n_win=120".into()], "failed", "panicked"),
    ];
    for (sets, status, message) in cases {
        let mut args = Vec::new();
        for s in &sets {
            args.extend(["--set", s.as_str()]);
        }
        let v = eval(&file, &args);
        assert_eq!(v["status"], status, "{v}");
        if status == "ok" {
            assert!(v["message"].is_null());
            assert!(
                (v["objective"].as_f64().unwrap() - 0.01).abs() < 1e-12,
                "{v}"
            );
        } else {
            assert_eq!(v["objective"], 777.0, "{v}");
            assert_eq!(v["objectives"]["f"], 777.0, "{v}");
            assert!(
                v["message"].as_str().unwrap().contains(message),
                "{status}: {v}"
            );
        }
    }
}

#[test]
fn a_diverged_run_without_a_study_has_no_objective_and_exits_0() {
    let o = run_expect(
        &[
            "eval",
            "--system",
            "synthetic",
            "--set",
            "gait.waveform.gains.hip.k_s=0.95",
            "--set",
            "gait.waveform.gains.knee.k_s=0.95",
            "--objective",
            "f",
        ],
        0,
    );
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["status"], "diverged", "{v}");
    assert!(v["objective"].is_null(), "{v}");
    assert!(v["metrics"]["diverged_at"].as_f64().is_some(), "{v}");
}

#[test]
fn an_integer_is_rounded_as_the_solvers_round_it() {
    let dir = tmp("eval-round");
    let given: [f64; 5] = [0.6, 2.5, 3.49, 3.5, 7.7];
    // A grid study over the given values of n: the grid solver rounds them (Parameter::finish).
    let grid = format!(
        "system = \"synthetic\"\n\
         [[parameter]]\nkey = \"gait.waveform.gains.hip.k_s\"\nlower = 0.1\nupper = 1.0\nvalues = [0.8]\n\
         [[parameter]]\nkey = \"gait.waveform.gains.knee.k_s\"\nlower = 0.1\nupper = 1.0\nvalues = [0.55]\n\
         [[parameter]]\nkey = \"gait.period.n_win\"\nlower = 0.5\nupper = 150.0\nkind = \"integer\"\n\
         values = {given:?}\n{F}[solver]\nname = \"grid\"\n"
    );
    let gfile = write(&dir, "grid.toml", &grid);
    let out = dir.join("out");
    run_expect(
        &[
            "study",
            gfile.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--no-plots",
            "--no-sensitivity",
        ],
        0,
    );
    let ran = parquet(&out.join("evaluations.parquet"));
    let mut solver_n: Vec<f64> = ran
        .column("gait.period.n_win")
        .unwrap()
        .f64()
        .unwrap()
        .into_no_null_iter()
        .collect();
    solver_n.sort_by(f64::total_cmp);
    // 0.6 → 1, 2.5 → 3 (halves away from zero), 3.49 → 3 (merged with 2.5's), 3.5 → 4, 7.7 → 8.
    assert_eq!(solver_n, [1.0, 3.0, 4.0, 8.0]);
    let file = study(&dir);
    for g in given {
        let set = format!("gait.period.n_win={g}");
        let v = eval(&file, &["--set", &set]);
        let n = v["parameters"]["gait.period.n_win"]
            .as_i64()
            .expect("an integer");
        assert!(solver_n.contains(&(n as f64)), "{g} ran as {n}");
        assert_eq!(n as f64, g.round(), "{g}");
        assert_eq!(v["given"]["gait.period.n_win"], g);
        // The objective is the one at the rounded value: 0.01 (n − 4)² with x = 0.8, y = 0.55.
        let f = (0.8f64 - 0.3).powi(2)
            + 2.0 * (0.55f64 - 0.6).powi(2)
            + 0.01 * (n as f64 - 4.0).powi(2);
        assert!((v["objective"].as_f64().unwrap() - f).abs() < 1e-12, "{v}");
    }
}

#[test]
fn bad_input_exits_2_with_nothing_on_stdout() {
    let dir = tmp("eval-bad");
    let file = study(&dir);
    let f = file.to_str().unwrap();
    let missing = dir.join("missing.toml");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--study", f, "--set", "gait.waveform.gains.hip.k_s=1.5"],
            "allowed: [0.1, 1]",
        ),
        (
            vec!["--study", f, "--set", "gait.period.n_win=151"],
            "gait.period.n_win",
        ),
        (
            vec!["--study", f, "--set", "gait.waveform.gains.hip.k_s=abc"],
            "not a number",
        ),
        (
            vec!["--study", f, "--set", "bws.rope_force.k_r=30"],
            "not read by the synthetic system",
        ),
        (
            vec!["--study", f, "--set", "gait.no_such_key=1"],
            "gait.no_such_key",
        ),
        (vec!["--study", missing.to_str().unwrap()], "missing.toml"),
        (vec!["--study", f, "--threads", "0"], "--threads 0"),
    ];
    for (args, says) in cases {
        let mut a = vec!["eval"];
        a.extend(args.iter().copied());
        let o = run_expect(&a, 2);
        assert!(o.stdout.is_empty(), "{args:?}: stdout {:?}", o.stdout);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(says), "{args:?}: {err}");
    }
}

#[test]
fn one_thread_unless_told_otherwise() {
    let dir = tmp("eval-threads");
    let file = study(&dir);
    assert_eq!(eval(&file, &[])["threads"], 1);
    assert_eq!(eval(&file, &["--threads", "2"])["threads"], 2);
    let o = run_expect(&["eval", "--system", "synthetic"], 0);
    let v: Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["threads"], 1);
    assert_eq!(v["status"], "ok");
}
