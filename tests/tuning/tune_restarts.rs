//! Restarts: `--shard K/N` on a solver study runs restart K of N (its own seed and start, the
//! study's budget); `merge` keeps every evaluation with its restart and the best over all. And
//! `merge` never hides a gap: missing, unfinished or differently-sliced shards exit 1 unless
//! `--allow-incomplete`; mixes and an occupied `--out` are refused (exit 2).

use crate::tune_common;

use std::path::{Path, PathBuf};

use polars::prelude::*;
use tune_common::*;

const CMAES: &str = "[solver]\nname = \"cmaes\"\n[budget]\nmax_evaluations = 60\n";

/// Run `study FILE --shard K/N --out DIR` (and `extra`); returns DIR.
fn restart(dir: &Path, file: &Path, name: &str, k: u32, n: u32, extra: &[&str]) -> PathBuf {
    let out = dir.join(name);
    let shard = format!("{k}/{n}");
    let mut args = vec![
        "study",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--shard",
        &shard,
        "--no-plots",
        "-q",
    ];
    args.extend(extra);
    run_expect(&args, 0);
    out
}

/// `merge DIRS --out OUT (extra)` expecting `code`.
fn merge(dirs: &[&Path], out: &Path, extra: &[&str], code: i32) -> std::process::Output {
    let mut args: Vec<&str> = vec!["merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--out", out.to_str().unwrap()]);
    args.extend(extra);
    run_expect(&args, code)
}

fn summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

fn objective_column(df: &DataFrame) -> Vec<f64> {
    let f = df.column("f").unwrap().f64().unwrap();
    (0..f.len()).map(|i| f.get(i).unwrap()).collect()
}

#[test]
fn restart_one_is_the_study_and_the_others_are_their_own_deterministic_runs() {
    let dir = tmp("restarts-determinism");
    for (name, tail, budget) in [
        (
            "nm",
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 40\n",
            40,
        ),
        (
            "pso",
            "[solver]\nname = \"pso\"\n[budget]\nmax_evaluations = 56\n",
            56,
        ),
        (
            "sa",
            "[solver]\nname = \"annealing\"\n[budget]\nmax_evaluations = 40\n",
            40,
        ),
        ("cmaes", CMAES, 60),
    ] {
        let file = write(&dir, &format!("{name}.toml"), &synthetic(XY, tail));
        let whole = dir.join(format!("{name}-whole"));
        run_expect(
            &[
                "study",
                file.to_str().unwrap(),
                "--out",
                whole.to_str().unwrap(),
                "--no-plots",
                "--no-sensitivity",
                "-q",
            ],
            0,
        );
        let r1 = restart(&dir, &file, &format!("{name}-r1"), 1, 3, &[]);
        let r2 = restart(
            &dir,
            &file,
            &format!("{name}-r2"),
            2,
            3,
            &["--threads", "1"],
        );
        let r2b = restart(
            &dir,
            &file,
            &format!("{name}-r2b"),
            2,
            3,
            &["--threads", "2"],
        );
        // Restart 2 of 5 is the same run as restart 2 of 3.
        let r2c = restart(&dir, &file, &format!("{name}-r2c"), 2, 5, &[]);
        let ev = |d: &Path| parquet_no_wall(&d.join("evaluations.parquet"));
        assert_frames_equal(&ev(&whole), &ev(&r1));
        assert_frames_equal(&ev(&r2), &ev(&r2b));
        assert_frames_equal(&ev(&r2), &ev(&r2c));
        // Its own seed and start: a different search (its first point differs from the study's).
        let (a, b) = (ev(&r1), ev(&r2));
        assert_ne!(objective_column(&a), objective_column(&b), "{name}");
        let first = |df: &DataFrame| -> f64 {
            df.column("gait.waveform.gains.hip.k_s")
                .unwrap()
                .f64()
                .unwrap()
                .get(0)
                .unwrap()
        };
        if name == "nm" || name == "sa" {
            // They evaluate their start first: the study's (hip.k_s = 0.8) for restart 1 only.
            assert_eq!(first(&a), 0.8, "{name}");
            assert_ne!(first(&b), 0.8, "{name}");
        }
        // The study's budget per restart.
        assert!(
            b.height() <= budget && b.height() > 2,
            "{name}: {}",
            b.height()
        );
    }
}

#[test]
fn merged_restarts_keep_every_evaluation_and_the_best_of_all() {
    let dir = tmp("restarts-merge");
    let file = write(&dir, "c.toml", &synthetic(XY, CMAES));
    let rs: Vec<PathBuf> = (1..=3)
        .map(|k| restart(&dir, &file, &format!("r{k}"), k, 3, &[]))
        .collect();
    let merged = dir.join("merged");
    let refs: Vec<&Path> = rs.iter().map(PathBuf::as_path).collect();
    merge(&refs, &merged, &["--threads", "1"], 0);
    let m = parquet(&merged.join("evaluations.parquet"));
    assert_eq!(m.get_column_names()[0].as_str(), "restart");
    let mut best = (f64::INFINITY, 0u32, 0i64);
    let mut total = 0;
    for (k, r) in rs.iter().enumerate() {
        let k = k as u32 + 1;
        let df = parquet(&r.join("evaluations.parquet"));
        total += df.height();
        let mask = m.column("restart").unwrap().i64().unwrap().equal(k as i64);
        let mine = m.filter(&mask).unwrap();
        // Every evaluation of the restart, ids and values as it logged them.
        assert_frames_equal(
            &mine.drop("restart").unwrap().drop("wall_time").unwrap(),
            &df.drop("wall_time").unwrap(),
        );
        for (i, f) in objective_column(&df).into_iter().enumerate() {
            if f < best.0 {
                best = (f, k, i as i64);
            }
        }
    }
    assert_eq!(m.height(), total);
    let b: toml::Table = std::fs::read_to_string(merged.join("best.toml"))
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(b["objectives"]["f"].as_float(), Some(best.0));
    assert_eq!(b["restart"].as_integer(), Some(best.1 as i64));
    assert_eq!(b["id"].as_integer(), Some(best.2));
    let s = summary(&merged);
    assert_eq!(s["stop_reason"], "completed");
    assert_eq!(s["run"]["restarts"], 3);
    assert_eq!(s["best"]["restart"], best.1);
    // It checks like any other best.toml, has the merged best's sensitivity and the history.
    run_expect(&["check", merged.join("best.toml").to_str().unwrap()], 0);
    let sens = parquet(&merged.join("sensitivity.parquet"));
    assert!(sens.height() > 1);
    assert!(merged.join("figures/study_history.png").is_file());
    // The merged folder merges again to the same result.
    let again = dir.join("again");
    merge(&[&merged], &again, &["--no-plots", "--no-sensitivity"], 0);
    assert_frames_equal(
        &parquet_no_wall(&merged.join("evaluations.parquet")),
        &parquet_no_wall(&again.join("evaluations.parquet")),
    );
    assert_eq!(
        std::fs::read(merged.join("best.toml")).unwrap(),
        std::fs::read(again.join("best.toml")).unwrap()
    );
}

#[test]
fn a_resumed_restart_equals_an_uninterrupted_one() {
    let dir = tmp("restarts-resume");
    let file = write(&dir, "c.toml", &synthetic(XY, CMAES));
    let full = restart(&dir, &file, "full", 2, 3, &[]);
    let part = restart(&dir, &file, "part", 2, 3, &[]);
    // What a kill leaves: the header and 17 records, no tables.
    let log = part.join("evaluations.jsonl");
    let text = std::fs::read_to_string(&log).unwrap();
    let kept: String = text.split_inclusive('\n').take(18).collect();
    std::fs::write(&log, kept).unwrap();
    for t in ["evaluations.parquet", "best.toml", "summary.json"] {
        std::fs::remove_file(part.join(t)).unwrap();
    }
    // Unfinished: merge names it and refuses.
    let f1 = restart(&dir, &file, "r1", 1, 3, &[]);
    let f3 = restart(&dir, &file, "r3", 3, 3, &[]);
    let o = merge(&[&f1, &part, &f3], &dir.join("gap"), &[], 1);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("restart 2/3: did not finish (17 evaluations logged; up to 43"),
        "{err}"
    );
    assert!(!dir.join("gap").exists());
    // Resumed, as a requeued Slurm task would be.
    restart(&dir, &file, "part", 2, 3, &["--resume"]);
    assert_frames_equal(
        &parquet_no_wall(&full.join("evaluations.parquet")),
        &parquet_no_wall(&part.join("evaluations.parquet")),
    );
    let a = dir.join("with-full");
    let b = dir.join("with-resumed");
    merge(
        &[&f1, &full, &f3],
        &a,
        &["--no-plots", "--no-sensitivity"],
        0,
    );
    merge(
        &[&f1, &part, &f3],
        &b,
        &["--no-plots", "--no-sensitivity"],
        0,
    );
    assert_eq!(
        std::fs::read(a.join("best.toml")).unwrap(),
        std::fs::read(b.join("best.toml")).unwrap()
    );
}

#[test]
fn merge_never_hides_a_gap() {
    let dir = tmp("merge-gaps");
    let file = write(&dir, "c.toml", &synthetic(XY, CMAES));
    let r1 = restart(&dir, &file, "r1", 1, 3, &[]);
    let r2 = restart(&dir, &file, "r2", 2, 3, &[]);
    let r4 = restart(&dir, &file, "r4", 2, 4, &[]);
    // A restart missing from the list.
    let o = merge(&[&r1, &r2], &dir.join("m1"), &[], 1);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("restart 3/3: not in the list; up to 60 evaluations missing"),
        "{err}"
    );
    assert!(!dir.join("m1").exists());
    // A different N.
    let o = merge(&[&r1, &r4], &dir.join("m2"), &[], 1);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is restart 2 of 4, not of 3"));
    // --allow-incomplete writes what there is, marked.
    let m = dir.join("m3");
    merge(&[&r1, &r2], &m, &["--allow-incomplete", "--no-plots"], 0);
    let s = summary(&m);
    assert_eq!(s["stop_reason"], "incomplete");
    assert!(s["run"]["missing"][0]
        .as_str()
        .unwrap()
        .contains("restart 3/3"));
    // ... and a merge of it is incomplete in turn.
    let o = merge(&[&m], &dir.join("m4"), &[], 1);
    assert!(String::from_utf8_lossy(&o.stderr).contains("incomplete merge"));

    // Sampling shards: a shard with part of its slice logged.
    let g = write(
        &dir,
        "g.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\nbatch = 10\n"),
    );
    let s1 = restart(&dir, &g, "g1", 1, 3, &[]);
    let s2 = restart(&dir, &g, "g2", 2, 3, &[]);
    let s3 = restart(&dir, &g, "g3", 3, 3, &[]);
    let log = s2.join("evaluations.jsonl");
    let text = std::fs::read_to_string(&log).unwrap();
    let kept: String = text.split_inclusive('\n').take(11).collect();
    std::fs::write(&log, kept).unwrap();
    let o = merge(&[&s1, &s2, &s3], &dir.join("g-m"), &[], 1);
    let err = String::from_utf8_lossy(&o.stderr);
    // 100 grid points: shard 2 holds ids 1, 4, …, 97 (33 points), 10 of them logged.
    assert!(
        err.contains("shard 2/3: 23 of 33 evaluations missing"),
        "{err}"
    );
    let o = merge(&[&s1, &s3], &dir.join("g-m"), &[], 1);
    assert!(String::from_utf8_lossy(&o.stderr).contains("shard 2/3: 33 of 33 evaluations missing"));
    let gm = dir.join("g-m");
    merge(
        &[&s1, &s2, &s3],
        &gm,
        &["--allow-incomplete", "--no-plots"],
        0,
    );
    assert_eq!(summary(&gm)["stop_reason"], "incomplete");
    assert_eq!(parquet(&gm.join("evaluations.parquet")).height(), 77);
}

#[test]
fn merge_refuses_mixes_and_an_occupied_out() {
    let dir = tmp("merge-refused");
    let c = write(&dir, "c.toml", &synthetic(XY, CMAES));
    let c2 = write(
        &dir,
        "c2.toml",
        &synthetic(XY, CMAES).replace("seed = 11", "seed = 12"),
    );
    let g = write(
        &dir,
        "g.toml",
        &synthetic(XY, "[solver]\nname = \"grid\"\n"),
    );
    let r1 = restart(&dir, &c, "r1", 1, 2, &[]);
    let other = restart(&dir, &c2, "other", 2, 2, &[]);
    let s1 = restart(&dir, &g, "s1", 1, 2, &[]);
    let o = merge(&[&r1, &s1], &dir.join("m"), &[], 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to mix them"));
    let o = merge(&[&s1, &r1], &dir.join("m"), &[], 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to mix them"));
    let o = merge(&[&r1, &other], &dir.join("m"), &[], 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("a different study"));
    assert!(!dir.join("m").exists());
    // An unsharded solver run is no restart.
    let whole = dir.join("whole");
    run_expect(
        &[
            "study",
            c.to_str().unwrap(),
            "--out",
            whole.to_str().unwrap(),
            "--no-plots",
            "-q",
        ],
        0,
    );
    merge(&[&r1, &whole], &dir.join("m"), &[], 2);
    // --out onto another study's folder: refused, nothing touched.
    let before = std::fs::read(whole.join("evaluations.parquet")).unwrap();
    let o = merge(&[&s1], &whole, &["--allow-incomplete"], 2);
    assert!(String::from_utf8_lossy(&o.stderr).contains("refusing to overwrite"));
    assert_eq!(
        before,
        std::fs::read(whole.join("evaluations.parquet")).unwrap()
    );
}
