//! `rehabtune simulate full` from the command line: both systems' tables, the coupled table and
//! the joint metrics are written; bad input exits 2 naming the key.

use std::process::Command;

fn rehabtune(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn simulate_full_writes_both_systems_and_the_joint_metrics() {
    let dir = std::env::temp_dir().join(format!("rehabtune-full-cli-{}", std::process::id()));
    let out = dir.to_string_lossy().into_owned();
    let o = rehabtune(&[
        "simulate",
        "full",
        "--condition",
        "1",
        "--set",
        "gait.duration=6",
        "--out",
        &out,
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in [
        "metrics.json",
        "full_timeseries.parquet",
        "gait/timeseries.parquet",
        "gait/cycles.parquet",
        "gait/cycles.csv",
        "gait/metrics.json",
        "bws/timeseries.parquet",
        "bws/metrics.json",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "ok");
    assert_eq!(m["bws"]["scenario"], "full");
    assert!(m["coupling"]["stride_length"].as_f64().unwrap() > 1.0);
    // 5 s pretension + 6 s gait
    assert!((m["bws"]["end_time"].as_f64().unwrap() - 11.0).abs() < 1e-6);
    std::fs::remove_dir_all(&dir).ok();

    let o = rehabtune(&[
        "simulate",
        "full",
        "--condition",
        "3",
        "--set",
        "full.stance_blend=1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("full.stance_blend"));
}
