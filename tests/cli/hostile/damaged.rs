//! Classes 6 and 7: damaged folders. `report` never states facts the folder does not hold: a
//! corrupt or stale `summary.json` is rebuilt from the evaluation log (and the page says so),
//! or, without a log, the report fails naming the file. `race` checks each run folder as
//! `--resume` does: a finished run missing its `study.toml` or summary is resumed, which writes
//! them again.

use super::*;

#[test]
fn report_rebuilds_a_damaged_summary_from_the_log_or_names_it() {
    let dir = tmp("hostile-report");
    let ran = ran_study(&dir, "ran");
    let page = || std::fs::read_to_string(ran.join("report.html")).unwrap();
    expect(&["report", s(&ran)], 0, &[]);
    let good = page();
    assert!(!good.contains("No feasible evaluation"));
    for (name, damage) in [
        ("corrupt", "{\"evaluations\": 4, garbage"),
        ("stale", "{\"evaluations\": 1}"),
    ] {
        std::fs::write(ran.join("summary.json"), damage).unwrap();
        expect(&["report", s(&ran)], 0, &[]);
        let p = page();
        assert!(
            !p.contains("No feasible evaluation"),
            "{name}: a wrong fact"
        );
        assert!(
            p.contains("damaged or stale") && p.contains("rebuilt from"),
            "{name}"
        );
        assert!(
            p.contains("Best: evaluation <b>#"),
            "{name}: the best is the log's"
        );
    }
    // No log to rebuild from: exit 1, naming the file; the previous page stays.
    std::fs::remove_file(ran.join("evaluations.jsonl")).unwrap();
    let before = page();
    expect(&["report", s(&ran)], 1, &["summary.json", "damaged"]);
    assert_eq!(page(), before);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn race_resumes_a_damaged_run_folder() {
    let dir = tmp("hostile-race");
    let study = small_study(&dir);
    let out = dir.join("race");
    let args = [
        "race",
        s(&study),
        "--solvers",
        "random",
        "--budget",
        "4",
        "--seeds",
        "1",
        "--out",
        s(&out),
        "-q",
        "--no-plots",
    ];
    expect(&args, 0, &[]);
    let run = out.join("random/seed-1");
    let text = std::fs::read_to_string(run.join("study.toml")).unwrap();
    let summary = std::fs::read_to_string(run.join("summary.json")).unwrap();
    std::fs::remove_file(run.join("study.toml")).unwrap();
    let o = expect(&args, 0, &[]);
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("resumed"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert_eq!(
        std::fs::read_to_string(run.join("study.toml")).unwrap(),
        text
    );
    // A deleted table, likewise; the evaluations are not run again.
    std::fs::remove_file(run.join("evaluations.parquet")).unwrap();
    expect(&args, 0, &[]);
    assert!(run.join("evaluations.parquet").is_file());
    let again: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    let first: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(again["evaluations"], first["evaluations"]);
    assert_eq!(again["best"], first["best"]);
    // A whole folder is re-used as it is.
    let o = expect(&args, 0, &[]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("finished: re-used"));
    let _ = std::fs::remove_dir_all(&dir);
}
