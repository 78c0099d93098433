//! Phase chains and the local polish: a `[[phase]]` chain logs each evaluation's phase, a later
//! phase starts from the best of the earlier ones, and a chain is deterministic at any thread
//! count, resumable (killed in its second phase) and sharded as restarts; the sensitivity
//! analysis says when the best is not a local optimum, and `--polish` runs a local phase from
//! the better point, appended to the study's folder and resumable.

use crate::tune_common;

use std::path::Path;

use polars::prelude::*;
use tune_common::*;

/// A Latin hypercube, then Nelder–Mead from its best, then a swarm from the best three.
const CHAIN: &str = "[[phase]]\nname = \"lhs\"\nsamples = 20\nbatch = 8\n\
                     [[phase]]\nname = \"nelder-mead\"\ninitial_step = 0.05\nmax_evaluations = 30\n\
                     [[phase]]\nname = \"pso\"\nparticles = 6\nbest = 3\nmax_evaluations = 24\n";

/// A coarse grid whose best (0.4, 0.7) is not a local optimum of the synthetic objective
/// (minimum at (0.3, 0.6)): moving x by −5 % of its range already improves it.
const COARSE: &str = "[[parameter]]\nkey = \"gait.waveform.gains.hip.k_s\"\nlower = 0.1\nupper = 1.0\npoints = 4\n\
                      [[parameter]]\nkey = \"gait.waveform.gains.knee.k_s\"\nlower = 0.1\nupper = 1.0\npoints = 4\n";

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn study(file: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "-q",
        "--no-plots",
    ];
    args.extend(extra);
    run_expect(&args, 0)
}

fn column_i64(df: &DataFrame, name: &str) -> Vec<i64> {
    let c = df.column(name).unwrap().i64().unwrap();
    (0..c.len()).map(|i| c.get(i).unwrap()).collect()
}

fn column_f64(df: &DataFrame, name: &str) -> Vec<f64> {
    let c = df.column(name).unwrap().f64().unwrap();
    (0..c.len()).map(|i| c.get(i).unwrap()).collect()
}

/// Keep the header and the first `keep` records of `log`, plus half of the next line.
fn cut_log(log: &Path, keep: usize) {
    let text = std::fs::read_to_string(log).unwrap();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    assert!(lines.len() > keep + 2);
    let mut cut: String = lines[..=keep].concat();
    let next = lines[keep + 1];
    cut.push_str(&next[..next.len() / 2]);
    std::fs::write(log, cut).unwrap();
}

#[test]
fn a_chain_logs_its_phases_and_each_phase_starts_from_the_best() {
    let dir = tmp("phases-chain");
    let file = write(&dir, "chain.toml", &synthetic(XY, CHAIN));
    let one = dir.join("one");
    let two = dir.join("two");
    let out = study(&file, &one, &["--threads", "1"]);
    study(&file, &two, &["--threads", "2"]);
    // Bit-identical at any thread count.
    let a = parquet_no_wall(&one.join("evaluations.parquet"));
    assert_frames_equal(&a, &parquet_no_wall(&two.join("evaluations.parquet")));
    assert_eq!(
        std::fs::read(one.join("best.toml")).unwrap(),
        std::fs::read(two.join("best.toml")).unwrap()
    );
    // The phase column: 20, 30 and 24 evaluations, ids running on.
    let phase = column_i64(&a, "phase");
    let count = |k| phase.iter().filter(|p| **p == k).count();
    assert_eq!((count(0), count(1), count(2)), (20, 30, 24));
    assert_eq!(column_i64(&a, "id"), (0..74).collect::<Vec<i64>>());
    // Nelder–Mead's first vertex is the Latin hypercube's best point.
    let f = column_f64(&a, "f");
    let x = column_f64(&a, "gait.waveform.gains.hip.k_s");
    let lhs_best = (0..20).min_by(|&i, &j| f[i].total_cmp(&f[j])).unwrap();
    assert_eq!(x[20].to_bits(), x[lhs_best].to_bits());
    // The swarm's first three particles are the three best points of the earlier phases.
    let mut ranked: Vec<usize> = (0..50).collect();
    ranked.sort_by(|&i, &j| f[i].total_cmp(&f[j]).then(i.cmp(&j)));
    for (k, &i) in ranked[..3].iter().enumerate() {
        assert_eq!(x[50 + k].to_bits(), x[i].to_bits(), "particle {k}");
    }
    // The local phase improves on the sample.
    let best_of = |k: i64| {
        (0..f.len())
            .filter(|&i| phase[i] == k)
            .map(|i| f[i])
            .fold(f64::INFINITY, f64::min)
    };
    assert!(best_of(1) < best_of(0), "{} !< {}", best_of(1), best_of(0));
    // The log records the phase (absent for phase 0), the summary says per phase.
    let log = std::fs::read_to_string(one.join("evaluations.jsonl")).unwrap();
    assert!(!log.lines().nth(1).unwrap().contains("\"phase\""));
    assert!(log.lines().nth(21).unwrap().contains("\"phase\":1"));
    let s = summary(&one);
    let phases = s["phases"].as_array().unwrap();
    let solvers: Vec<&str> = phases
        .iter()
        .map(|p| p["solver"].as_str().unwrap())
        .collect();
    assert_eq!(solvers, ["lhs", "nelder-mead", "pso"]);
    assert_eq!(phases[1]["evaluations"], 30);
    assert_eq!(phases[1]["best"]["f"].as_f64().unwrap(), best_of(1));
    assert_eq!(s["evaluations"], 74);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("phase 1 (nelder-mead): 30 evaluations"),
        "{stdout}"
    );
}

#[test]
fn a_phase_with_best_0_starts_afresh() {
    // Nelder–Mead twice, the second with `best = 0`: it starts at the study's start point, not
    // at the first's best, so (deterministic) it makes the first's moves again; then a swarm
    // afresh: one particle at the start point, the others its own seeded points.
    let dir = tmp("phases-fresh");
    let chain = "[[phase]]\nname = \"nelder-mead\"\nmax_evaluations = 20\n\
                 [[phase]]\nname = \"nelder-mead\"\nmax_evaluations = 20\nbest = 0\n\
                 [[phase]]\nname = \"pso\"\nparticles = 6\nmax_evaluations = 12\nbest = 0\n";
    let file = write(&dir, "fresh.toml", &synthetic(XY, chain));
    let out = dir.join("out");
    study(&file, &out, &["--threads", "2"]);
    let a = parquet_no_wall(&out.join("evaluations.parquet"));
    let x = column_f64(&a, "gait.waveform.gains.hip.k_s");
    let y = column_f64(&a, "gait.waveform.gains.knee.k_s");
    let f = column_f64(&a, "f");
    assert_eq!(x.len(), 52);
    for i in 0..20 {
        assert_eq!(
            (x[20 + i].to_bits(), y[20 + i].to_bits()),
            (x[i].to_bits(), y[i].to_bits()),
            "evaluation {i} of the second Nelder–Mead"
        );
    }
    // The first phase moved off its start: the second did not start at the first's best.
    let best = (0..20).min_by(|&i, &j| f[i].total_cmp(&f[j])).unwrap();
    assert_ne!(best, 0);
    assert_eq!((x[40], y[40]), (x[0], y[0]), "the swarm's first particle");
    let own = (41..46).filter(|&i| (0..40).all(|j| (x[i], y[i]) != (x[j], y[j])));
    assert_eq!(own.count(), 5, "the swarm's other particles are its own");
}

#[test]
fn a_chain_killed_in_its_second_phase_resumes_exactly() {
    let dir = tmp("phases-resume");
    let file = write(&dir, "chain.toml", &synthetic(XY, CHAIN));
    let full = dir.join("full");
    let part = dir.join("part");
    study(&file, &full, &["--threads", "2"]);
    study(&file, &part, &["--threads", "2"]);
    // Killed in the Nelder–Mead phase (records 21..50).
    cut_log(&part.join("evaluations.jsonl"), 33);
    for t in ["evaluations.parquet", "best.toml", "summary.json"] {
        std::fs::remove_file(part.join(t)).unwrap();
    }
    study(&file, &part, &["--resume", "--threads", "1"]);
    assert_frames_equal(
        &parquet_no_wall(&full.join("evaluations.parquet")),
        &parquet_no_wall(&part.join("evaluations.parquet")),
    );
    assert_eq!(
        std::fs::read(full.join("best.toml")).unwrap(),
        std::fs::read(part.join("best.toml")).unwrap()
    );
    // The resumed log holds the uninterrupted one's records, wall times aside (a parallel
    // batch logs in the order its evaluations finish: compared in id order).
    let records = |d: &Path| -> Vec<serde_json::Value> {
        let mut v: Vec<serde_json::Value> = std::fs::read_to_string(d.join("evaluations.jsonl"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("wall_time");
                v
            })
            .collect();
        v.sort_by_key(|r| r["id"].as_u64());
        v
    };
    assert_eq!(records(&full), records(&part));
}

#[test]
fn restarts_of_a_chain_are_deterministic_and_merge() {
    let dir = tmp("phases-restarts");
    let file = write(&dir, "chain.toml", &synthetic(XY, CHAIN));
    let whole = dir.join("whole");
    study(&file, &whole, &[]);
    let r1 = dir.join("r1");
    let r2 = dir.join("r2");
    let r2b = dir.join("r2b");
    study(&file, &r1, &["--shard", "1/2"]);
    study(&file, &r2, &["--shard", "2/2", "--threads", "1"]);
    study(&file, &r2b, &["--shard", "2/2", "--threads", "2"]);
    // Restart 1 is the study; restart 2 its own deterministic run of the whole chain.
    let e = |d: &Path| parquet_no_wall(&d.join("evaluations.parquet"));
    assert_frames_equal(&e(&whole), &e(&r1));
    assert_frames_equal(&e(&r2), &e(&r2b));
    assert_ne!(
        column_f64(&e(&r1), "f")[..20],
        column_f64(&e(&r2), "f")[..20],
        "restart 2 samples its own hypercube"
    );
    assert_eq!(
        column_i64(&e(&r2), "phase")
            .iter()
            .filter(|p| **p == 2)
            .count(),
        24
    );
    let merged = dir.join("merged");
    run_expect(
        &[
            "merge",
            r1.to_str().unwrap(),
            r2.to_str().unwrap(),
            "--out",
            merged.to_str().unwrap(),
            "--no-plots",
        ],
        0,
    );
    let m = e(&merged);
    assert_eq!(m.height(), 2 * 74);
    let best = |d: &Path| summary(d)["best"]["objectives"]["f"].as_f64().unwrap();
    assert_eq!(best(&merged), best(&r1).min(best(&r2)));
}

#[test]
fn the_sensitivity_analysis_says_the_best_is_not_a_local_optimum() {
    let dir = tmp("phases-not-local");
    let file = write(
        &dir,
        "coarse.toml",
        &synthetic(COARSE, "[solver]\nname = \"grid\"\n"),
    );
    let out = dir.join("out");
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
        ],
        0,
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("the best is not a local optimum"),
        "{stdout}"
    );
    assert!(stdout.contains("--polish"), "{stdout}");
    let s = summary(&out);
    let better = &s["sensitivity_better"];
    let best = s["best"]["objectives"]["f"].as_f64().unwrap();
    let value = better["value"].as_f64().unwrap();
    assert!(value < best, "{value} !< {best}");
    // The point stated is the sensitivity table's best feasible row.
    let t = parquet(&out.join("sensitivity.parquet"));
    let f = column_f64(&t, "f");
    let min = f.iter().copied().fold(f64::INFINITY, f64::min);
    assert_eq!(value, min);
    let x = better["parameters"]["gait.waveform.gains.hip.k_s"]
        .as_f64()
        .unwrap();
    let y = better["parameters"]["gait.waveform.gains.knee.k_s"]
        .as_f64()
        .unwrap();
    assert!((value - rehabtune::tune::system::Synthetic::f(x, y, 2.0)).abs() < 1e-12);
    // The figure's title and the report say so.
    let svg = std::fs::read_to_string(out.join("figures/study_sensitivity.svg")).unwrap();
    assert!(
        svg.contains("not a local optimum"),
        "the figure does not say so"
    );
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("The best is not a local optimum"));

    // A fine grid's best is a local optimum at ±5 %: nothing is said.
    let fine = write(
        &dir,
        "fine.toml",
        &synthetic(
            &COARSE.replace("points = 4", "points = 19"),
            "[solver]\nname = \"grid\"\n",
        ),
    );
    let out = dir.join("fine");
    let o = study(&fine, &out, &[]);
    assert!(!String::from_utf8_lossy(&o.stdout).contains("not a local optimum"));
    assert!(summary(&out).get("sensitivity_better").is_none());
}

#[test]
fn polish_runs_a_local_phase_from_the_better_point_and_resumes() {
    let dir = tmp("phases-polish");
    let file = write(
        &dir,
        "coarse.toml",
        &synthetic(COARSE, "[solver]\nname = \"grid\"\n"),
    );
    let out = dir.join("out");
    study(&file, &out, &[]);
    let before = summary(&out);
    let better = before["sensitivity_better"].clone();
    let best0 = before["best"]["objectives"]["f"].as_f64().unwrap();
    // Appended to the same folder: the grid's 16 records, then 30 polish evaluations.
    study(&file, &out, &["--polish", "30"]);
    let after = summary(&out);
    let best1 = after["best"]["objectives"]["f"].as_f64().unwrap();
    assert!(best1 < better["value"].as_f64().unwrap() && best1 < best0);
    assert_eq!(after["evaluations"], 46);
    assert_eq!(after["best"]["phase"], 1);
    assert_eq!(after["run"]["polish"]["from"], "sensitivity");
    let start: Vec<f64> = serde_json::from_value(after["run"]["polish"]["start"].clone()).unwrap();
    let e = parquet_no_wall(&out.join("evaluations.parquet"));
    let phase = column_i64(&e, "phase");
    assert_eq!(phase.iter().filter(|p| **p == 1).count(), 30);
    // The polish's first evaluation is the better point.
    let x = column_f64(&e, "gait.waveform.gains.hip.k_s");
    assert_eq!(x[16].to_bits(), start[0].to_bits());
    let best_toml = std::fs::read_to_string(out.join("best.toml")).unwrap();
    assert!(best_toml.contains("phase = 1"), "{best_toml}");
    run_expect(&["check", out.join("best.toml").to_str().unwrap()], 0);
    // Killed in the polish and resumed (the header remembers the polish): the same result as
    // a fresh polished run.
    let fresh = dir.join("fresh");
    study(&file, &fresh, &["--polish", "30"]);
    assert_frames_equal(&e, &parquet_no_wall(&fresh.join("evaluations.parquet")));
    cut_log(&fresh.join("evaluations.jsonl"), 25);
    study(&file, &fresh, &["--resume"]);
    assert_frames_equal(&e, &parquet_no_wall(&fresh.join("evaluations.parquet")));
    assert_eq!(
        std::fs::read(out.join("best.toml")).unwrap(),
        std::fs::read(fresh.join("best.toml")).unwrap()
    );
    // Another polish budget on a polished folder is refused.
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "-q",
            "--polish",
            "40",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("polished with --polish 30"));
    // Without a better point, the polish starts at the best and keeps or improves it.
    let fine = write(
        &dir,
        "fine.toml",
        &synthetic(
            &COARSE.replace("points = 4", "points = 19"),
            "[solver]\nname = \"grid\"\n",
        ),
    );
    let out = dir.join("fine");
    study(&fine, &out, &["--polish", "20"]);
    let s = summary(&out);
    assert_eq!(s["run"]["polish"]["from"], "best");
    assert!(
        s["phases"][1]["best"]["f"].as_f64().unwrap()
            <= s["phases"][0]["best"]["f"].as_f64().unwrap()
    );
}
