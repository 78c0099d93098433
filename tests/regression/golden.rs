//! Regression test on optimal gains: `rehabtune check results/golden/*.toml` re-evaluates the
//! committed best gains of every shipped study. Each file's tolerance (1e-9 absolute,
//! `rehabtune::tune::tolerance::REGRESSION`, the policy `tests/regression/reproduce.rs` uses too) is a
//! numerical one: the studies are deterministic (same file and seed → the same bits at any thread
//! count), so the run-to-run spread of every objective is zero.

use std::process::Command;

#[test]
fn golden_gains_reproduce_their_objectives() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/golden");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let names: Vec<String> = files
        .iter()
        .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    for s in [
        "gait_waveform",
        "gait_period",
        "gait_robust",
        "bws_force",
        "bws_position",
        "full_joint",
    ] {
        assert!(
            names.iter().any(|n| n == s),
            "results/golden/{s}.toml missing"
        );
    }
    let o = Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .arg("check")
        .args(&files)
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        out.lines().filter(|l| l.contains(": ok ")).count(),
        files.len(),
        "{out}"
    );
}

#[test]
fn check_fails_when_a_golden_objective_moves() {
    // the same file with its stored objective nudged beyond the tolerance must fail (exit 1)
    let src =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("results/golden/gait_period.toml");
    let text = std::fs::read_to_string(&src).unwrap();
    let doc: toml::Table = text.parse().unwrap();
    let stored = doc["objectives"]["period_settling"].as_float().unwrap();
    let moved = text.replace(
        &format!("period_settling = {stored}"),
        &format!("period_settling = {}", stored + 1e-6),
    );
    assert_ne!(moved, text);
    let tmp = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("golden-moved.toml");
    std::fs::write(&tmp, moved).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .arg("check")
        .arg(&tmp)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}
