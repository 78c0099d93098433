//! Class 1: a closed stdout ends the command quietly with status 141 (as a shell reports a Unix
//! tool stopped by its closed pipe), never a panic; what the command wrote before it printed is
//! whole.

use std::process::Stdio;

use super::*;

/// Run with a stdout whose reading end is already closed; return (status, stderr).
fn closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let (reader, writer) = std::io::pipe().expect("a pipe");
    drop(reader);
    let o = bin()
        .args(args)
        .stdout(Stdio::from(writer))
        .stderr(Stdio::piped())
        .output()
        .expect("binary runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_closed_stdout_ends_every_printing_command_quietly() {
    let dir = tmp("hostile-pipes");
    let study = small_study(&dir);
    let ran = ran_study(&dir, "ran");
    let out = |n: &str| dir.join(n).display().to_string();
    let cases: Vec<(&str, Vec<String>)> = vec![
        ("config", vec!["config".into(), "all".into()]),
        (
            "eval",
            vec!["eval".into(), "--study".into(), study.display().to_string()],
        ),
        (
            "study",
            vec![
                "study".into(),
                study.display().to_string(),
                "--out".into(),
                out("study"),
                "--no-plots".into(),
                "-q".into(),
            ],
        ),
        (
            "race",
            vec![
                "race".into(),
                study.display().to_string(),
                "--solvers".into(),
                "random".into(),
                "--budget".into(),
                "4".into(),
                "--seeds".into(),
                "1".into(),
                "--out".into(),
                out("race"),
                "--no-plots".into(),
                "-q".into(),
            ],
        ),
        ("report", vec!["report".into(), ran.display().to_string()]),
    ];
    for (name, args) in &cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, err) = closed_stdout(&args);
        assert_eq!(code, Some(141), "{name}: {err}");
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe") && !err.contains("error"),
            "{name}: not quiet: {err}"
        );
    }
    // The study wrote its results whole before it printed its closing lines.
    let summary = std::fs::read_to_string(dir.join("study/summary.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&summary).unwrap();
    assert_eq!(v["evaluations"], 4);
    let _ = std::fs::remove_dir_all(&dir);
}
