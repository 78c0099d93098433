//! `rehabtune race` on the synthetic system: the tables equal what the run folders' logs say,
//! they do not depend on the thread count, an interrupted race resumed equals an uninterrupted
//! one, each run is exactly `rehabtune study` of its `study.toml`, and bad input is exit 2 with
//! nothing created.

use crate::tune_common;

use std::path::{Path, PathBuf};

use polars::prelude::*;
use tune_common::*;

/// Two parameters and the integer n, so a solver can reach f = 0 (x = 0.3, y = 0.6, n = 4) and
/// the corner x, y > 0.9 diverges (penalised evaluations).
fn study(dir: &Path) -> PathBuf {
    write(
        dir,
        "race_synthetic.toml",
        &synthetic(
            &format!("{XY}{N}"),
            "[solver]\nname = \"lhs\"\nsamples = 500\nbatch = 8\n[budget]\nmax_evaluations = 500\nwall_clock = 3600\n",
        ),
    )
}

const SOLVERS: &str = "lhs,nelder-mead,random,cmaes";
const BUDGET: &str = "40";

fn race(study: &Path, out: &Path, seeds: &str, threads: &str) {
    run_expect(
        &[
            "race",
            study.to_str().unwrap(),
            "--solvers",
            SOLVERS,
            "--budget",
            BUDGET,
            "--seeds",
            seeds,
            "--out",
            out.to_str().unwrap(),
            "--threads",
            threads,
            "--quiet",
        ],
        0,
    );
}

fn str_col(df: &DataFrame, name: &str) -> Vec<String> {
    let c = df.column(name).unwrap().str().unwrap();
    (0..c.len())
        .map(|i| c.get(i).unwrap().to_string())
        .collect()
}

fn f64_col(df: &DataFrame, name: &str) -> Vec<Option<f64>> {
    let c = df.column(name).unwrap().cast(&DataType::Float64).unwrap();
    let c = c.f64().unwrap();
    (0..c.len()).map(|i| c.get(i)).collect()
}

/// A run's records from its log: (status, first objective), in id order.
fn log_records(dir: &Path) -> Vec<(String, f64)> {
    let text = std::fs::read_to_string(dir.join("evaluations.jsonl")).unwrap();
    let mut rows: Vec<(u64, String, f64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (
                v["id"].as_u64().unwrap(),
                v["status"].as_str().unwrap().to_string(),
                v["objectives"][0].as_f64().unwrap(),
            )
        })
        .collect();
    rows.sort_by_key(|r| r.0);
    rows.into_iter().map(|r| (r.1, r.2)).collect()
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// The tables without their wall-time columns.
fn tables(out: &Path) -> Vec<DataFrame> {
    vec![
        parquet(&out.join("race.parquet"))
            .drop("wall_time_median")
            .unwrap(),
        parquet_no_wall(&out.join("race_runs.parquet")),
        parquet(&out.join("race_history.parquet")),
    ]
}

fn assert_same_tables(a: &Path, b: &Path) {
    for (x, y) in tables(a).iter().zip(tables(b).iter()) {
        assert_frames_equal(x, y);
    }
}

#[test]
fn the_tables_are_what_the_run_logs_say() {
    let dir = tmp("race-logs");
    let file = study(&dir);
    let out = dir.join("race");
    race(&file, &out, "3", "2");
    let runs = parquet(&out.join("race_runs.parquet"));
    let solvers = str_col(&runs, "solver");
    let seeds = f64_col(&runs, "seed");
    assert_eq!(runs.height(), 4 * 3);

    // Recompute every run from its log: the best (lowest ok objective), the evaluations and,
    // against the race's best, the evaluations to 1 %.
    let mut logs = Vec::new();
    for (s, k) in solvers.iter().zip(&seeds) {
        let run = out.join(s).join(format!("seed-{}", k.unwrap()));
        let recs = log_records(&run);
        assert_eq!(recs.len(), 40, "{s} seed {k:?}: the whole budget");
        // The summary agrees: the run is an ordinary study folder.
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["solver"].as_str(), Some(s.as_str()));
        assert_eq!(summary["seed"].as_f64(), *k);
        let best = recs
            .iter()
            .filter(|r| r.0 == "ok")
            .map(|r| r.1)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(
            summary["best"]["objectives"]["f"]
                .as_f64()
                .map(f64::to_bits),
            Some(best.to_bits())
        );
        logs.push(recs);
    }
    assert!(
        logs.iter().flatten().any(|r| r.0 != "ok"),
        "some evaluations diverge and carry the penalty"
    );
    let best_of = |recs: &[(String, f64)]| {
        recs.iter()
            .filter(|r| r.0 == "ok")
            .map(|r| r.1)
            .fold(f64::INFINITY, f64::min)
    };
    let race_best = logs
        .iter()
        .map(|r| best_of(r))
        .fold(f64::INFINITY, f64::min);
    let threshold = race_best + 0.01 * race_best.abs();
    let to_within = |recs: &[(String, f64)]| {
        let mut cur = f64::INFINITY;
        recs.iter().position(|r| {
            if r.0 == "ok" {
                cur = cur.min(r.1);
            }
            cur <= threshold
        })
    };
    let best_col = f64_col(&runs, "best");
    let to_col = f64_col(&runs, "evaluations_to_1pct");
    let n_col = f64_col(&runs, "evaluations");
    for (i, recs) in logs.iter().enumerate() {
        assert_eq!(best_col[i].unwrap().to_bits(), best_of(recs).to_bits());
        assert_eq!(
            to_col[i],
            to_within(recs).map(|p| p as f64 + 1.0),
            "run {i}"
        );
        assert_eq!(n_col[i], Some(40.0));
    }
    assert!(to_col.iter().any(Option::is_some) && to_col.iter().any(Option::is_none));

    // The solver table: medians, min, max over each solver's seeds, sorted by median best.
    let table = parquet(&out.join("race.parquet"));
    let names = str_col(&table, "solver");
    assert_eq!(names.len(), 4);
    let med = f64_col(&table, "best_median");
    assert!(med.windows(2).all(|w| w[0] <= w[1]), "{med:?}");
    for (j, name) in names.iter().enumerate() {
        let rows: Vec<usize> = (0..solvers.len())
            .filter(|&i| &solvers[i] == name)
            .collect();
        let bests: Vec<f64> = rows.iter().map(|&i| best_of(&logs[i])).collect();
        assert_eq!(f64_col(&table, "seeds")[j], Some(3.0));
        assert_eq!(med[j], Some(median(bests.clone())));
        assert_eq!(
            f64_col(&table, "best_min")[j],
            Some(bests.iter().copied().fold(f64::INFINITY, f64::min))
        );
        assert_eq!(
            f64_col(&table, "best_max")[j],
            Some(bests.iter().copied().fold(f64::NEG_INFINITY, f64::max))
        );
        let to: Option<Vec<f64>> = rows
            .iter()
            .map(|&i| to_within(&logs[i]).map(|p| p as f64 + 1.0))
            .collect();
        assert_eq!(
            f64_col(&table, "evaluations_to_1pct_median")[j],
            to.map(median),
            "{name}"
        );
    }
    let md = std::fs::read_to_string(out.join("race.md")).unwrap();
    assert!(md.contains("| solver | seeds | median best |"), "{md}");
    assert!(md.contains(&format!("| {} | 3 | {} |", names[0], med[0].unwrap())));
    assert!(out.join("figures/race.png").is_file() && out.join("figures/race.svg").is_file());

    // Each run is exactly `rehabtune study` of its study.toml: the same log, record for record.
    let run = out.join("cmaes/seed-2");
    let again = dir.join("again");
    run_expect(
        &[
            "study",
            run.join("study.toml").to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
            "--quiet",
            "--no-plots",
            "--no-sensitivity",
        ],
        0,
    );
    assert_frames_equal(
        &parquet_no_wall(&run.join("evaluations.parquet")),
        &parquet_no_wall(&again.join("evaluations.parquet")),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_tables_do_not_depend_on_threads_and_survive_interruption() {
    let dir = tmp("race-resume");
    let file = study(&dir);
    let one = dir.join("one");
    let two = dir.join("two");
    race(&file, &one, "2", "1");
    race(&file, &two, "1", "2");
    // Interrupted: fewer seeds first, then a run's log cut after a torn line.
    race(&file, &two, "2", "2");
    let log = two.join("nelder-mead/seed-2/evaluations.jsonl");
    let text = std::fs::read_to_string(&log).unwrap();
    let keep: Vec<&str> = text.lines().take(15).collect();
    std::fs::write(&log, format!("{}\n{{\"id\": 14, \"par", keep.join("\n"))).unwrap();
    let before = std::fs::read_to_string(two.join("lhs/seed-1/evaluations.jsonl")).unwrap();
    let out = run_expect(
        &[
            "race",
            file.to_str().unwrap(),
            "--solvers",
            SOLVERS,
            "--budget",
            BUDGET,
            "--seeds",
            "2",
            "--out",
            two.to_str().unwrap(),
            "--quiet",
        ],
        0,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("nelder-mead seed 2 (resumed)"), "{stdout}");
    assert!(
        stdout.contains("lhs seed 1 (finished: re-used)"),
        "{stdout}"
    );
    assert_eq!(
        std::fs::read_to_string(two.join("lhs/seed-1/evaluations.jsonl")).unwrap(),
        before,
        "a finished run is left as it is"
    );
    assert_same_tables(&one, &two);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_input_is_exit_2_with_nothing_created() {
    let dir = tmp("race-bad");
    let file = study(&dir);
    let f = file.to_str().unwrap();
    let broken = write(
        &dir,
        "broken.toml",
        "system = \"synthetic\"\n[[parameter]]\n",
    );
    let cases: Vec<(Vec<&str>, &[&str])> = vec![
        (
            vec![f, "--solvers", "lhs,simplex"],
            &["--solvers", "`simplex`", "nelder-mead"],
        ),
        (vec![f, "--solvers", "lhs,lhs"], &["--solvers", "twice"]),
        (vec![f, "--budget", "0"], &["--budget 0", "[1, 1000000]"]),
        (
            vec![f, "--budget", "1000001"],
            &["--budget 1000001", "[1, 1000000]"],
        ),
        (
            vec![f, "--wall-clock", "0"],
            &["--wall-clock 0", "(0, 1e9]"],
        ),
        (
            vec![f, "--wall-clock", "1e10"],
            &["--wall-clock", "(0, 1e9]"],
        ),
        // A hypercube's size is planned before it runs: at equal time it needs --budget.
        (
            vec![f, "--solvers", "lhs", "--wall-clock", "2"],
            &["--wall-clock without --budget", "`lhs`"],
        ),
        (vec![f, "--seeds", "0"], &["--seeds 0", "[1, 1000]"]),
        (vec![f, "--seeds", "1,x"], &["--seeds 1,x"]),
        (vec![f, "--threads", "0"], &["--threads 0", "[1, 256]"]),
        // A budget smaller than one simplex of the 3 parameters.
        (
            vec![f, "--solvers", "nelder-mead", "--budget", "3"],
            &["--solvers nelder-mead --budget 3", "at least 4"],
        ),
        (vec!["missing.toml"], &["missing.toml", "cannot read"]),
        (vec![broken.to_str().unwrap()], &["broken.toml"]),
    ];
    for (i, (args, expect)) in cases.into_iter().enumerate() {
        let out = dir.join(format!("out-{i}"));
        let mut full = vec!["race"];
        full.extend(args.iter().copied());
        for (flag, default) in [("--solvers", "lhs"), ("--budget", "10"), ("--seeds", "2")] {
            let timed = flag == "--budget" && args.contains(&"--wall-clock");
            if !args.contains(&flag) && !timed {
                full.extend([flag, default]);
            }
        }
        full.extend(["--out", out.to_str().unwrap()]);
        let o = bin().args(&full).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{full:?}: {err}");
        for e in expect {
            assert!(err.contains(e), "{full:?}: `{e}` missing from {err}");
        }
        assert!(!out.exists(), "{full:?} created {}", out.display());
    }

    // A race folder whose run holds another study's log is refused, and left as it was.
    let out = dir.join("taken");
    let args = |budget: &'static str| {
        vec![
            "race".to_string(),
            f.to_string(),
            "--solvers".into(),
            "lhs".into(),
            "--budget".into(),
            budget.into(),
            "--seeds".into(),
            "1".into(),
            "--out".into(),
            out.display().to_string(),
            "--quiet".into(),
        ]
    };
    let mut first = args("10");
    first.push("--no-plots".into());
    let ok = bin().args(&first).output().unwrap();
    assert_eq!(ok.status.code(), Some(0));
    // `plot` redraws the race's figure from its tables.
    let figure = out.join("figures/race.png");
    assert!(!figure.exists());
    run_expect(&["plot", out.to_str().unwrap()], 0);
    assert!(figure.is_file() && out.join("figures/race.svg").is_file());
    let log = out.join("lhs/seed-1/evaluations.jsonl");
    let before = std::fs::read(&log).unwrap();
    let o = bin().args(args("12")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("seed-1") && err.contains("another study"),
        "{err}"
    );
    assert_eq!(std::fs::read(&log).unwrap(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each record's phase from a run's log, in id order.
fn log_phases(dir: &Path) -> Vec<(u64, u64)> {
    let text = std::fs::read_to_string(dir.join("evaluations.jsonl")).unwrap();
    let mut rows: Vec<(u64, u64)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: serde_json::Value = serde_json::from_str(l).unwrap();
            (v["id"].as_u64().unwrap(), v["phase"].as_u64().unwrap_or(0))
        })
        .collect();
    rows.sort();
    rows
}

/// `--wall-clock`: each run stops on its clock (a chain's first phase on its share, and the
/// local phase runs after it); the tables count what the logs hold and say the clock; a chain
/// resumed after its first phase ended on its clock is held to that phase's logged evaluations.
#[test]
fn a_wall_clock_race_runs_each_phase_on_its_share_of_the_time() {
    let dir = tmp("race-clock");
    let file = study(&dir);
    let out = dir.join("race");
    let args = [
        "race",
        file.to_str().unwrap(),
        "--solvers",
        "pso+nelder-mead,nelder-mead",
        "--wall-clock",
        "0.4",
        "--seeds",
        "1",
        "--threads",
        "1",
        "--quiet",
        "--no-plots",
        "--out",
        out.to_str().unwrap(),
    ];
    run_expect(&args, 0);
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("race.json")).unwrap()).unwrap();
    assert_eq!(meta["wall_clock"].as_f64(), Some(0.4));
    assert!(meta["budget"].is_null());
    let md = std::fs::read_to_string(out.join("race.md")).unwrap();
    assert!(md.contains("0.4 s of wall time per run"), "{md}");

    let chain = out.join("pso+nelder-mead").join("seed-1");
    let text = std::fs::read_to_string(chain.join("study.toml")).unwrap();
    let derived: toml::Table = text.parse().unwrap();
    let clocks: Vec<f64> = derived["phase"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["wall_clock"].as_float().unwrap())
        .collect();
    assert_eq!(clocks, [0.30000000000000004, 0.1]);
    let phases = log_phases(&chain);
    let first: Vec<u64> = phases.iter().filter(|p| p.1 == 0).map(|p| p.0).collect();
    assert!(
        !first.is_empty() && (first.len() as u64) < 500_000,
        "the swarm stops on its clock, not its budget: {}",
        first.len()
    );
    assert!(phases.iter().any(|p| p.1 == 1), "the polish ran after it");
    let runs = parquet(&out.join("race_runs.parquet"));
    let evals = f64_col(&runs, "evaluations");
    assert_eq!(evals[0], Some(phases.len() as f64));

    // Resume the chain (its summary gone): its first phase keeps exactly what it logged.
    std::fs::remove_file(chain.join("summary.json")).unwrap();
    run_expect(&args, 0);
    let again = log_phases(&chain);
    let first_again: Vec<u64> = again.iter().filter(|p| p.1 == 0).map(|p| p.0).collect();
    assert_eq!(first_again, first);
    assert!(again.len() >= phases.len());
    assert!(again.iter().zip(&phases).all(|(a, b)| a == b));
}
