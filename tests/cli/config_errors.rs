//! Configuration layering around bad values: `--set` overrides a bad file value and every
//! violation is listed; a good configuration runs and writes its tables; `config` prints a
//! complete reloadable default. The refused values themselves (ranges, unknown keys, types,
//! bad files) are rows of the configuration table in `tests/cli/bad_input/`.

use std::path::PathBuf;
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `simulate gait --condition 1` with extra arguments; return (status, stderr, out dir).
fn simulate(name: &str, extra: &[&str]) -> (i32, String, PathBuf) {
    let dir = scratch(name);
    let out = dir.join("out");
    let o = Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .args(["simulate", "gait", "--condition", "1", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

#[test]
fn set_overrides_the_file_and_every_violation_is_listed() {
    let dir = scratch("order-file");
    let f = dir.join("c.toml");
    std::fs::write(&f, "[gait]\ndt = 0.5\n").unwrap();
    // the file's bad dt is overridden by --set; the two bad gains are both reported
    let (code, err, _) = simulate(
        "order",
        &[
            "--config",
            f.to_str().unwrap(),
            "--set",
            "gait.dt=0.001",
            "--set",
            "gait.waveform.gains.hip.k_s=2",
            "--set",
            "gait.waveform.gains.knee.k_v=-1",
        ],
    );
    assert_eq!(code, 2);
    assert!(!err.contains("gait.dt"), "{err}");
    assert!(err.contains("hip.k_s") && err.contains("knee.k_v"), "{err}");
}

#[test]
fn a_good_configuration_runs_and_writes_its_tables() {
    let (code, err, out) = simulate("good", &["--set", "gait.duration=4"]);
    assert_eq!(code, 0, "{err}");
    for f in [
        "timeseries.parquet",
        "cycles.parquet",
        "cycles.csv",
        "metrics.json",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "ok");
    assert_eq!(m["rrmse_hip"].as_array().unwrap().len(), 2);
    let csv = std::fs::read_to_string(out.join("cycles.csv")).unwrap();
    assert!(csv.starts_with("cycle,window_start,rrmse_hip,rrmse_knee,ref_cycle_start,period"));
}

#[test]
fn config_prints_a_complete_reloadable_default() {
    let o = Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .args(["config", "gait"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let dir = scratch("roundtrip");
    let f = dir.join("defaults.toml");
    std::fs::write(&f, &text).unwrap();
    let layers = {
        let mut l = rehabtune::config::Layers::new(
            &rehabtune::Config::default(),
            rehabtune::config::Origin::Default,
        );
        l.file(&f).unwrap();
        l
    };
    assert_eq!(layers.build().unwrap(), rehabtune::Config::default());
    for key in [
        "k_s",
        "n_win",
        "body_mass",
        "kernels",
        "inertia_feedforward",
    ] {
        assert!(text.contains(key), "{key} missing from `config gait`");
    }
}
