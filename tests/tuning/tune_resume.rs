//! Resume: a study killed part-way (its log cut where a `kill -9` leaves it, a half-written line
//! included; and a real `kill -9` of a running study) and resumed yields exactly the rows of an
//! uninterrupted run. A changed study file is refused.

use crate::tune_common;

use std::path::Path;
use std::time::Duration;

use tune_common::*;

/// Keep the header and the first `keep` records of `log`, plus half of the next line.
fn cut_log(log: &Path, keep: usize) {
    let text = std::fs::read_to_string(log).unwrap();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    assert!(lines.len() > keep + 2);
    let mut cut: String = lines[..=keep].concat();
    let next = lines[keep + 1];
    // Half of it, cut at a character boundary (a capped record's message holds "≥").
    let mut half = next.len() / 2;
    while !next.is_char_boundary(half) {
        half -= 1;
    }
    cut.push_str(&next[..half]);
    std::fs::write(log, cut).unwrap();
}

fn outputs_of_interrupted_run(dir: &Path, name: &str, text: &str, keep: usize) {
    let file = write(dir, &format!("{name}.toml"), text);
    let f = file.to_str().unwrap();
    let full = dir.join(format!("{name}-full"));
    let part = dir.join(format!("{name}-part"));
    run_expect(
        &[
            "study",
            f,
            "--out",
            full.to_str().unwrap(),
            "--threads",
            "2",
        ],
        0,
    );
    run_expect(
        &[
            "study",
            f,
            "--out",
            part.to_str().unwrap(),
            "--threads",
            "2",
        ],
        0,
    );
    // What a kill leaves: part of the log, no tables.
    cut_log(&part.join("evaluations.jsonl"), keep);
    for t in ["evaluations.parquet", "best.toml", "summary.json"] {
        std::fs::remove_file(part.join(t)).unwrap();
    }
    // Without --resume the folder is refused; with it the study continues.
    run_expect(&["study", f, "--out", part.to_str().unwrap()], 2);
    let out = run_expect(
        &[
            "study",
            f,
            "--out",
            part.to_str().unwrap(),
            "--resume",
            "--threads",
            "1",
        ],
        0,
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("evaluations"));
    assert_frames_equal(
        &parquet_no_wall(&full.join("evaluations.parquet")),
        &parquet_no_wall(&part.join("evaluations.parquet")),
    );
    assert_eq!(
        std::fs::read(full.join("best.toml")).unwrap(),
        std::fs::read(part.join("best.toml")).unwrap()
    );
    // Every id exactly once in the log.
    let log = std::fs::read_to_string(part.join("evaluations.jsonl")).unwrap();
    let n = log.lines().count() - 1;
    assert_eq!(n, parquet(&full.join("evaluations.parquet")).height());
}

#[test]
fn resumed_grid_equals_uninterrupted() {
    let dir = tmp("resume-grid");
    outputs_of_interrupted_run(
        &dir,
        "grid",
        &synthetic(
            &format!("{XY}{N}"),
            "[solver]\nname = \"grid\"\nbatch = 32\n",
        ),
        123,
    );
}

#[test]
fn resumed_solvers_replay_their_random_state() {
    let dir = tmp("resume-solvers");
    for (name, tail) in [
        (
            "nm",
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 120\n",
        ),
        (
            "pso",
            "[solver]\nname = \"pso\"\n[budget]\nmax_evaluations = 150\n",
        ),
        (
            "sa",
            "[solver]\nname = \"annealing\"\ntemperature = 0.05\n[budget]\nmax_evaluations = 100\n",
        ),
        (
            "cmaes",
            "[solver]\nname = \"cmaes\"\n[budget]\nmax_evaluations = 120\n",
        ),
        // A phase chain, cut in its second phase.
        (
            "chain",
            "[[phase]]\nname = \"lhs\"\nsamples = 20\n[[phase]]\nname = \"nelder-mead\"\n\
             max_evaluations = 40\n[[phase]]\nname = \"cmaes\"\nmax_evaluations = 30\n",
        ),
    ] {
        outputs_of_interrupted_run(&dir, name, &synthetic(XY, tail), 37);
    }
}

#[test]
fn resume_refuses_a_changed_study_file() {
    let dir = tmp("resume-changed");
    let text = synthetic(XY, "[solver]\nname = \"grid\"\n");
    let file = write(&dir, "s.toml", &text);
    let out = dir.join("out");
    run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        0,
    );
    write(&dir, "s.toml", &text.replace("seed = 11", "seed = 12"));
    let o = run_expect(
        &[
            "study",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--resume",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("different version of the study file"));
}

#[test]
fn real_kill_then_resume_equals_uninterrupted() {
    // A 12 800-point grid in batches of 4, killed (SIGKILL) as soon as its log has grown.
    let dir = tmp("resume-kill");
    let params = XY.replace("points = 10", "points = 40");
    let text = synthetic(
        &format!("{params}{N}"),
        "[solver]\nname = \"grid\"\nbatch = 4\n",
    );
    let file = write(&dir, "k.toml", &text);
    let f = file.to_str().unwrap();
    let full = dir.join("full");
    let part = dir.join("part");
    run_expect(
        &[
            "study",
            f,
            "--out",
            full.to_str().unwrap(),
            "--threads",
            "2",
            "-q",
        ],
        0,
    );
    let mut child = bin()
        .args([
            "study",
            f,
            "--out",
            part.to_str().unwrap(),
            "--threads",
            "2",
            "-q",
        ])
        .spawn()
        .unwrap();
    let log = part.join("evaluations.jsonl");
    let t0 = std::time::Instant::now();
    while std::fs::metadata(&log).map_or(0, |m| m.len()) < 20_000
        && t0.elapsed() < Duration::from_secs(20)
    {
        std::thread::sleep(Duration::from_millis(1));
    }
    let _ = child.kill(); // SIGKILL
    let status = child.wait().unwrap();
    let logged = std::fs::read_to_string(&log).unwrap().lines().count() - 1;
    assert!(logged < 12_800, "the study finished before the kill");
    let _ = std::fs::remove_file(part.join("evaluations.parquet"));
    let _ = std::fs::remove_file(part.join("best.toml"));
    run_expect(
        &[
            "study",
            f,
            "--out",
            part.to_str().unwrap(),
            "--resume",
            "-q",
        ],
        0,
    );
    assert_frames_equal(
        &parquet_no_wall(&full.join("evaluations.parquet")),
        &parquet_no_wall(&part.join("evaluations.parquet")),
    );
    assert_eq!(
        std::fs::read(full.join("best.toml")).unwrap(),
        std::fs::read(part.join("best.toml")).unwrap()
    );
    eprintln!("killed child exited with {status:?}");
}

#[test]
fn a_bws_study_cut_mid_batch_resumes_at_another_lane_width() {
    // Run in batches of 16 points × 2 patients at 4 lanes; the log cut inside the first batch
    // (7 records and half a line kept), resumed at 1 lane: the rows of the uninterrupted run.
    let dir = tmp("resume-lanes");
    let file = write(&dir, "force.toml", &short_bws_force(40));
    let f = file.to_str().unwrap();
    let full = dir.join("full");
    let part = dir.join("part");
    for out in [&full, &part] {
        run_expect(
            &[
                "study",
                f,
                "--out",
                out.to_str().unwrap(),
                "--lanes",
                "4",
                "--threads",
                "2",
                "-q",
                "--no-plots",
                "--no-sensitivity",
            ],
            0,
        );
    }
    cut_log(&part.join("evaluations.jsonl"), 7);
    for t in ["evaluations.parquet", "best.toml", "summary.json"] {
        std::fs::remove_file(part.join(t)).unwrap();
    }
    run_expect(
        &[
            "study",
            f,
            "--out",
            part.to_str().unwrap(),
            "--resume",
            "--lanes",
            "1",
            "--threads",
            "1",
            "-q",
            "--no-plots",
            "--no-sensitivity",
        ],
        0,
    );
    let a = parquet_no_wall(&full.join("evaluations.parquet"));
    assert_eq!(a.height(), 40);
    assert_frames_equal(&a, &parquet_no_wall(&part.join("evaluations.parquet")));
    assert_eq!(
        std::fs::read(full.join("best.toml")).unwrap(),
        std::fs::read(part.join("best.toml")).unwrap()
    );
}
