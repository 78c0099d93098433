//! Bad BWS configuration is refused before anything runs: unknown keys, wrong types and
//! out-of-range values name the key, the value and the allowed range; the command line exits
//! with status 2 and nothing panics. The defaults are the docs/model.md values.

use std::process::Command;

use rehabtune::bws::config::{Bounds, Switching};
use rehabtune::bws::{BwsConfig, ScenarioKind};
use rehabtune::config::{ConfigError, Layers, Origin, Validate};
use rehabtune::Config;

fn build(sets: &[&str]) -> Result<Config, ConfigError> {
    let mut l = Layers::new(&Config::default(), Origin::Default);
    for s in sets {
        l.set(s)?;
    }
    l.build()
}

fn out_of_range(sets: &[&str], key: &str) {
    match build(sets) {
        Err(ConfigError::OutOfRange(v)) => {
            assert!(v.iter().any(|(_, v)| v.key == key), "{sets:?}: {v:?}");
            let msg = ConfigError::OutOfRange(v).to_string();
            assert!(msg.contains(key) && msg.contains("allowed"), "{msg}");
        }
        other => panic!("{sets:?}: expected out of range at {key}, got {other:?}"),
    }
}

#[test]
fn defaults_are_valid_and_are_the_model_values() {
    let c = BwsConfig::default();
    assert!(c.violations().is_empty(), "{:?}", c.violations());
    assert_eq!(c.desired_force, 600.0);
    assert_eq!(c.elastic.spring_stiffness, 10_000.0);
    assert_eq!(c.elastic.rope_stiffness, 5_000.0);
    assert_eq!(c.gantry.mass, 20.0);
    // One RK4 plant step per 5 kHz control tick (docs/model.md §2.5).
    assert_eq!(c.control.plant_step, 2e-4);
    assert_eq!(c.control.rate, 5000.0);
    assert_eq!(c.control.steps_per_tick(), Some(1));
    assert_eq!(c.control.switching, Switching::BoundaryLayer);
    assert_eq!(c.control.bounds, Bounds::Compensated);
    assert_eq!(c.rope_force.k_d, 0.008);
    assert_eq!(c.position_control.k_i, 15.0);
    assert_eq!(c.safety.lateral_force_max, 30.0);
    assert_eq!(c.elastic.plate2_friction.coulomb, 2.5);
    // Every scenario preset is reachable by a dotted key, and durations follow docs/model.md §3.
    let walk = build(&["bws.scenario.kind=\"walk\""]).unwrap().bws;
    assert_eq!(walk.scenario.kind, ScenarioKind::Walk);
    assert!((walk.duration() - 25.0).abs() < 1e-12);
    let squat = build(&["bws.scenario.kind=squat"]).unwrap().bws;
    assert!((squat.duration() - 12.0).abs() < 1e-12);
    assert!((BwsConfig::default().duration() - 5.0).abs() < 1e-12);
}

/// Two plant steps per control tick (1e-4 s, the default before the model made it one) and
/// finer steps stay valid settings.
#[test]
fn finer_plant_steps_stay_valid() {
    for (h, n) in [(1e-4, 2), (5e-5, 4), (2e-5, 10)] {
        let set = format!("bws.control.plant_step={h}");
        let c = build(&[&set]).unwrap().bws;
        assert_eq!(c.control.plant_step, h);
        assert_eq!(c.control.steps_per_tick(), Some(n), "{set}");
    }
}

#[test]
fn unknown_keys_and_wrong_types_are_refused_with_the_key() {
    for (set, key) in [
        ("bws.rope_force.kp=1", "bws.rope_force"),
        ("bws.no_such_section.x=1", "no_such_section"),
        ("bws.control.rate=\"fast\"", "bws.control.rate"),
        ("bws.scenario.kind=jump", "bws.scenario.kind"),
        ("bws.control.switching=tanh", "bws.control.switching"),
        (
            "bws.position_control.enabled=3",
            "bws.position_control.enabled",
        ),
    ] {
        match build(&[set]) {
            Err(e @ ConfigError::Invalid { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains(key), "{set}: {msg}");
                // (The origin of an unknown *section* is misattributed to the defaults by
                // config::layers — a skeleton issue outside the BWS area; not asserted here.)
                if !set.contains("no_such_section") {
                    assert!(msg.contains("--set"), "{set}: the origin is named: {msg}");
                }
            }
            other => panic!("{set}: expected invalid, got {other:?}"),
        }
    }
}

#[test]
fn out_of_range_values_are_refused_with_key_value_and_range() {
    out_of_range(&["bws.desired_force=0"], "bws.desired_force");
    out_of_range(&["bws.patient.mass=-70"], "bws.patient.mass");
    out_of_range(
        &["bws.elastic.spring_stiffness=0"],
        "bws.elastic.spring_stiffness",
    );
    out_of_range(&["bws.elastic.efficiency=1.5"], "bws.elastic.efficiency");
    out_of_range(&["bws.winch.gear_ratio=0"], "bws.winch.gear_ratio");
    out_of_range(&["bws.gantry.torque_limit=0"], "bws.gantry.torque_limit");
    out_of_range(
        &["bws.gantry.friction.stribeck_velocity=0"],
        "bws.gantry.friction.stribeck_velocity",
    );
    out_of_range(&["bws.control.plant_step=0"], "bws.control.plant_step");
    out_of_range(&["bws.control.plant_step=0.01"], "bws.control.plant_step");
    // 1/3000 s is not a whole number of 2e-4 s steps (nor of 1e-4 s steps).
    out_of_range(&["bws.control.rate=3000"], "bws.control.rate");
    out_of_range(
        &["bws.control.plant_step=1e-4", "bws.control.rate=3000"],
        "bws.control.rate",
    );
    out_of_range(&["bws.rope_force.phi=0"], "bws.rope_force.phi");
    out_of_range(&["bws.rope_force.k_p=-0.3"], "bws.rope_force.k_p");
    out_of_range(
        &["bws.position_control.deadband=-0.002"],
        "bws.position_control.deadband",
    );
    out_of_range(&["bws.safety.c_max=1.5"], "bws.safety.c_max");
    out_of_range(&["bws.safety.c_min=0.95"], "bws.safety.c_max");
    out_of_range(&["bws.patient.z0=2.5"], "bws.patient.z0");
    out_of_range(&["bws.scenario.squat.down=0"], "bws.scenario.squat.down");
    out_of_range(&["bws.scenario.walk.onset=0"], "bws.scenario.walk.onset");
    out_of_range(&["bws.scenario.kind=csv"], "bws.scenario.csv.path");
    out_of_range(&["bws.rope_force.k_i=nan"], "bws.rope_force.k_i");
    let msg = build(&["bws.elastic.efficiency=1.5"])
        .unwrap_err()
        .to_string();
    assert!(msg.contains("1.5") && msg.contains("(0, 1]"), "{msg}");
}

fn cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .args(args)
        .output()
        .expect("runs")
}

#[test]
fn the_command_line_exits_2_on_bad_input_without_panicking() {
    let dir = std::env::temp_dir().join(format!("rehabtune-bws-cfg-{}", std::process::id()));
    let out = dir.to_string_lossy().into_owned();
    let bad_csv = dir.join("bad.csv");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(&bad_csv, "t,x_p,z_p\n0,0,1\n0,0,1\n").unwrap();
    let bad_toml = dir.join("bad.toml");
    std::fs::write(&bad_toml, "[bws.rope_force]\nk_p = -1\n").unwrap();
    let bad_csv_set = format!("bws.scenario.csv.path={:?}", bad_csv.to_string_lossy());
    for args in [
        vec!["simulate", "bws", "--set", "bws.control.rate=3000"],
        vec!["simulate", "bws", "--set", "bws.rope_force.kp=1"],
        vec!["simulate", "bws", "--set", "bws.nonsense"],
        vec!["simulate", "bws", "--config", bad_toml.to_str().unwrap()],
        vec!["simulate", "bws", "--config", "/nonexistent/rehabtune.toml"],
        vec![
            "simulate",
            "bws",
            "--set",
            "bws.scenario.kind=csv",
            "--set",
            "bws.scenario.csv.path=/nonexistent.csv",
        ],
        vec![
            "simulate",
            "bws",
            "--set",
            "bws.scenario.kind=csv",
            "--set",
            &bad_csv_set,
        ],
        vec!["simulate", "bws", "--scenario", "jump"],
    ] {
        let o = cli(&[&args[..], &["--out", &out]].concat());
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(String::from_utf8_lossy(
        &cli(&["simulate", "bws", "--config", bad_toml.to_str().unwrap()]).stderr
    )
    .contains("bws.rope_force.k_p"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn config_bws_prints_the_full_default_configuration() {
    let o = cli(&["config", "bws"]);
    assert_eq!(o.status.code(), Some(0));
    let text = String::from_utf8(o.stdout).unwrap();
    let parsed: Config = toml::from_str(&text).expect("the printed defaults parse back");
    assert_eq!(parsed.bws, BwsConfig::default());
    assert!(text.contains("[bws.position_control]") && !text.contains("[gait"));
}

#[test]
fn simulate_writes_the_time_series_and_the_metrics() {
    let dir = std::env::temp_dir().join(format!("rehabtune-bws-sim-{}", std::process::id()));
    let out = dir.to_string_lossy().into_owned();
    let o = cli(&[
        "simulate",
        "bws",
        "--scenario",
        "step",
        "--no-position-control",
        "--out",
        &out,
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert_eq!(m["status"], "ok");
    assert_eq!(m["position_control"], false);
    for key in [
        "diverged_at",
        "force_error_max",
        "force_error_rms",
        "rope_angle_max_deg",
        "plate2_min",
        "plate2_max",
        "rise_time",
        "settle_time",
        "estops",
        "slack_events",
        "saturation",
    ] {
        assert!(m.get(key).is_some(), "metrics.json lacks {key}");
    }
    for drive in ["cylinder", "winch", "gantry"] {
        assert!(m["saturation"][drive].is_number());
    }
    // A parquet file (magic bytes "PAR1" at both ends).
    let pq = std::fs::read(dir.join("timeseries.parquet")).unwrap();
    assert!(pq.starts_with(b"PAR1") && pq.ends_with(b"PAR1"));
    std::fs::remove_dir_all(&dir).ok();
}
