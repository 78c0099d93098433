//! Determinism: the same study at 1 and 2 threads gives bit-identical `evaluations.parquet`
//! (all but wall time) and a byte-identical `best.toml`, for a sampling and for parallel and
//! sequential argmin solvers.

use crate::tune_common;

use tune_common::*;

#[test]
fn one_and_two_threads_give_identical_results() {
    let dir = tmp("determinism");
    for (name, tail) in [
        (
            "lhs",
            "[solver]\nname = \"lhs\"\nsamples = 300\nbatch = 16\n",
        ),
        (
            "pso",
            "[solver]\nname = \"pso\"\nparticles = 12\n[budget]\nmax_evaluations = 240\n",
        ),
        (
            "nm",
            "[solver]\nname = \"nelder-mead\"\n[budget]\nmax_evaluations = 150\n",
        ),
        (
            "cmaes",
            "[solver]\nname = \"cmaes\"\n[budget]\nmax_evaluations = 200\n",
        ),
    ] {
        let file = write(
            &dir,
            &format!("{name}.toml"),
            &synthetic(&format!("{XY}{N}"), tail),
        );
        let f = file.to_str().unwrap();
        let o1 = dir.join(format!("{name}-1"));
        let o2 = dir.join(format!("{name}-2"));
        run_expect(
            &["study", f, "--out", o1.to_str().unwrap(), "--threads", "1"],
            0,
        );
        run_expect(
            &["study", f, "--out", o2.to_str().unwrap(), "--threads", "2"],
            0,
        );
        let a = parquet_no_wall(&o1.join("evaluations.parquet"));
        let b = parquet_no_wall(&o2.join("evaluations.parquet"));
        assert!(a.height() > 100, "{name}: {}", a.height());
        assert_frames_equal(&a, &b);
        let ba = std::fs::read(o1.join("best.toml")).unwrap();
        let bb = std::fs::read(o2.join("best.toml")).unwrap();
        assert_eq!(ba, bb, "{name}: best.toml differs");
        // The wall-time column exists and is positive.
        let w = parquet(&o1.join("evaluations.parquet"));
        let wall = w.column("wall_time").unwrap().f64().unwrap().clone();
        assert!((0..wall.len()).all(|i| wall.get(i).unwrap() > 0.0));
    }
}

#[test]
fn a_robust_gait_study_is_identical_at_one_and_two_threads() {
    // The shipped population study (8 patients, CMA-ES then Nelder-Mead), each phase cut to 16
    // evaluations of 12 s runs.
    let dir = tmp("determinism-robust");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/studies/gait_robust.toml"
    ))
    .unwrap()
    .lines()
    .map(|l| {
        if l.starts_with("max_evaluations") {
            "max_evaluations = 16"
        } else {
            l
        }
    })
    .collect::<Vec<_>>()
    .join("\n")
    .replacen(
        "\n[[parameter]]",
        "\n[config]\ngait.duration = 12.0\n\n[[parameter]]",
        1,
    )
    .replace("from = 6", "from = 2");
    let file = write(&dir, "robust.toml", &text);
    let f = file.to_str().unwrap();
    let o1 = dir.join("1");
    let o2 = dir.join("2");
    run_expect(
        &[
            "study",
            f,
            "--out",
            o1.to_str().unwrap(),
            "--threads",
            "1",
            "-q",
        ],
        0,
    );
    run_expect(
        &[
            "study",
            f,
            "--out",
            o2.to_str().unwrap(),
            "--threads",
            "2",
            "-q",
        ],
        0,
    );
    let a = parquet_no_wall(&o1.join("evaluations.parquet"));
    assert_eq!(a.height(), 32);
    assert_frames_equal(&a, &parquet_no_wall(&o2.join("evaluations.parquet")));
    assert_eq!(
        std::fs::read(o1.join("best.toml")).unwrap(),
        std::fs::read(o2.join("best.toml")).unwrap()
    );
}

/// The (`--lanes`, `--threads`) runs the identity tests compare with the first: every lane width
/// at one and two threads.
const LANES_AND_THREADS: [(&str, &str); 6] = [
    ("1", "1"),
    ("2", "2"),
    ("4", "1"),
    ("4", "2"),
    ("8", "1"),
    ("8", "2"),
];

#[test]
fn a_full_study_is_identical_at_every_lane_width_and_thread_count() {
    // The shipped joint study of the full system, 20 samples of short runs: gait gains differ
    // per point, so the BWS lanes of a batch run different coupled motions.
    let dir = tmp("determinism-lanes-full");
    let file = write(&dir, "joint.toml", &short_full_joint(20));
    let f = file.to_str().unwrap();
    let runs = LANES_AND_THREADS;
    for (lanes, threads) in runs {
        let o = dir.join(format!("l{lanes}-t{threads}"));
        run_expect(
            &[
                "study",
                f,
                "--out",
                o.to_str().unwrap(),
                "--lanes",
                lanes,
                "--threads",
                threads,
                "-q",
                "--no-plots",
                "--no-sensitivity",
            ],
            0,
        );
    }
    let first = dir.join("l1-t1");
    let a = parquet_no_wall(&first.join("evaluations.parquet"));
    assert_eq!(a.height(), 20);
    for (lanes, threads) in &runs[1..] {
        let o = dir.join(format!("l{lanes}-t{threads}"));
        assert_frames_equal(&a, &parquet_no_wall(&o.join("evaluations.parquet")));
        assert_eq!(
            std::fs::read(first.join("best.toml")).unwrap(),
            std::fs::read(o.join("best.toml")).unwrap(),
            "--lanes {lanes} --threads {threads}"
        );
    }
}

#[test]
fn a_bws_study_is_identical_at_every_lane_width_and_thread_count() {
    // The shipped rope-force study (two scenarios), 24 samples of short runs.
    let dir = tmp("determinism-lanes");
    let text = short_bws_force(24);
    let file = write(&dir, "force.toml", &text);
    let f = file.to_str().unwrap();
    let runs = LANES_AND_THREADS;
    for (lanes, threads) in runs {
        let o = dir.join(format!("l{lanes}-t{threads}"));
        run_expect(
            &[
                "study",
                f,
                "--out",
                o.to_str().unwrap(),
                "--lanes",
                lanes,
                "--threads",
                threads,
                "-q",
                "--no-plots",
                "--no-sensitivity",
            ],
            0,
        );
    }
    let first = dir.join("l1-t1");
    let a = parquet_no_wall(&first.join("evaluations.parquet"));
    assert_eq!(a.height(), 24);
    for (lanes, threads) in &runs[1..] {
        let o = dir.join(format!("l{lanes}-t{threads}"));
        assert_frames_equal(&a, &parquet_no_wall(&o.join("evaluations.parquet")));
        assert_eq!(
            std::fs::read(first.join("best.toml")).unwrap(),
            std::fs::read(o.join("best.toml")).unwrap(),
            "--lanes {lanes} --threads {threads}"
        );
    }
}
