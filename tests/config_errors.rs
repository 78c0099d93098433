//! Bad configurations are refused before anything runs: exit status 2, a message naming the
//! source, the key, the value and the allowed range, and no output written.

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

fn refused(name: &str, set: &str, must_contain: &[&str]) {
    let (code, err, out) = simulate(name, &["--set", set]);
    assert_eq!(code, 2, "--set {set}: exit {code}, stderr: {err}");
    for s in must_contain {
        assert!(err.contains(s), "--set {set}: message lacks `{s}`: {err}");
    }
    assert!(
        !out.exists(),
        "nothing may be written for a refused configuration"
    );
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn gains_outside_zero_one() {
    refused(
        "ks_hi",
        "gait.waveform.gains.hip.k_s=1.5",
        &["gait.waveform.gains.hip.k_s", "1.5", "(0, 1]"],
    );
    refused(
        "ka_zero",
        "gait.waveform.gains.knee.k_a=0",
        &["gait.waveform.gains.knee.k_a", "(0, 1]"],
    );
}

#[test]
fn too_few_kernels() {
    refused(
        "n1",
        "gait.oscillator.kernels=1",
        &["gait.oscillator.kernels", "1", "[2, 10000]"],
    );
}

#[test]
fn time_step_out_of_range() {
    refused("dt0", "gait.dt=0", &["gait.dt", "(0, 0.005]"]);
    refused("dtneg", "gait.dt=-0.001", &["gait.dt", "-0.001"]);
    refused(
        "dtbig",
        "gait.dt=0.006",
        &["gait.dt", "0.006", "(0, 0.005]"],
    );
}

#[test]
fn non_positive_mass_and_period() {
    refused(
        "mass",
        "gait.leg.body_mass=-70",
        &["gait.leg.body_mass", "-70", "> 0"],
    );
    refused(
        "period",
        "gait.desired_period=0",
        &["gait.desired_period", "> 0"],
    );
    refused(
        "t0",
        "gait.initial_period=-1.5",
        &["gait.initial_period", "-1.5"],
    );
}

#[test]
fn unknown_key_and_wrong_type() {
    refused(
        "unknown",
        "gait.oscillator.kernel=100",
        &["gait.oscillator.kernel", "unknown field"],
    );
    refused("type", "gait.dt=fast", &["gait.dt", "invalid type", "fast"]);
    refused(
        "enum",
        "gait.period.source=ankle",
        &["gait.period.source", "ankle"],
    );
    refused("noeq", "gait.dt", &["gait.dt", "dotted.key=value"]);
}

#[test]
fn bad_files_name_the_file() {
    let dir = scratch("files");
    let syntax = dir.join("syntax.toml");
    std::fs::write(&syntax, "[gait]\ndt = 0.001\nduration = = 3\n").unwrap();
    let (code, err, _) = simulate("syntax", &["--config", syntax.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("syntax.toml") && err.contains("line 3"),
        "{err}"
    );

    let unknown = dir.join("unknown.toml");
    std::fs::write(&unknown, "[gait.leg]\nbody_mas = 70\n").unwrap();
    let (code, err, _) = simulate("unk", &["--config", unknown.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("unknown.toml") && err.contains("gait.leg.body_mas"),
        "{err}"
    );

    let range = dir.join("range.toml");
    std::fs::write(&range, "[gait.period]\nn_win = 0\n").unwrap();
    let (code, err, _) = simulate("range", &["--config", range.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("range.toml") && err.contains("gait.period.n_win"),
        "{err}"
    );

    let (code, err, _) = simulate("missing", &["--config", "/nonexistent/cfg.toml"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent/cfg.toml"), "{err}");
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
