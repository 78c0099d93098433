//! The lower bounds capping rests on: for random configurations of the BWS, gait and synthetic
//! systems, every metric the schema declares a bound for bounds its final value at every check
//! point of the run (a rising metric's partial value ≤ the final, a falling one's ≥, a prefix
//! array's entries are the final's first entries), and the shipped studies' objective bounds
//! are ≤ the final objectives, a constraint violated for sure is violated at the end.

use std::path::Path;
use std::sync::Mutex;

use rehabtune::core::cap::CapCheck;
use rehabtune::tune::bound::{objective_lower, violated_for_sure};
use rehabtune::tune::objective::lookup;
use rehabtune::tune::schema::{Partial, Schema};
use rehabtune::tune::{system_by_name, Study};
use rehabtune::Config;
use serde_json::Value;

/// A small deterministic generator (SplitMix64): uniform in [0, 1).
fn uniform(s: &mut u64) -> f64 {
    *s = s.wrapping_add(0x9e3779b97f4a7c15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// Run `configs` of `system` with a cap rule that never stops but keeps every partial metrics
/// object; returns (partials, final) per configuration.
fn partials(system: &str, configs: &[Config]) -> Vec<(Vec<Value>, Value)> {
    let sys = system_by_name(system).unwrap();
    let seen: Vec<Mutex<Vec<Value>>> = configs.iter().map(|_| Mutex::new(Vec::new())).collect();
    let rules: Vec<_> = seen
        .iter()
        .map(|s| {
            move |m: &Value| {
                s.lock().unwrap().push(m.clone());
                false
            }
        })
        .collect();
    let caps: Vec<Option<&CapCheck>> = rules.iter().map(|r| Some(r as &CapCheck)).collect();
    let refs: Vec<&Config> = configs.iter().collect();
    let finals = sys.run_batch_capped(&refs, 4, &caps);
    seen.into_iter()
        .zip(finals)
        .map(|(s, f)| (s.into_inner().unwrap(), f.unwrap()))
        .collect()
}

/// Every declared bound of `schema` holds between each partial and the final metrics; returns
/// the number of comparisons made.
fn check_declared(schema: &Schema, runs: &[(Vec<Value>, Value)]) -> usize {
    let mut n = 0;
    for (parts, fin) in runs {
        assert_ne!(fin["status"], "capped");
        for (name, kind) in &schema.partial {
            let Some(f) = lookup(fin, name) else { continue };
            for p in parts {
                let Some(v) = lookup(p, name) else { continue };
                match kind {
                    Partial::Rising | Partial::Falling => {
                        let (Some(v), Some(f)) = (v.as_f64(), f.as_f64()) else {
                            continue;
                        };
                        let ok = if *kind == Partial::Rising {
                            v <= f
                        } else {
                            v >= f
                        };
                        assert!(ok, "{name}: partial {v}, final {f} ({kind:?})");
                    }
                    Partial::Prefix { .. } => {
                        let (a, b) = (v.as_array().unwrap(), f.as_array().unwrap());
                        assert!(a.len() <= b.len(), "{name}: {} > {}", a.len(), b.len());
                        assert_eq!(a[..], b[..a.len()], "{name}: not a prefix");
                    }
                }
                n += 1;
            }
        }
    }
    n
}

/// The study's first objective's bound ≤ its final value, and a constraint violated for sure is
/// violated at the end, at every check point; returns the comparisons made.
fn check_study(study: &Study, runs: &[(Vec<Value>, Value)]) -> usize {
    let schema = study.system.schema();
    let mut n = 0;
    for (parts, fin) in runs {
        let value = study.objectives[0].eval(fin);
        for p in parts {
            if let (Some(lo), Ok(v)) = (objective_lower(&schema, &study.objectives[0], p), &value) {
                assert!(lo <= *v, "{}: bound {lo} > final {v}", study.path.display());
                n += 1;
            }
            for c in &study.constraints {
                if violated_for_sure(&schema, c, p) {
                    assert!(
                        !matches!(c.violated(fin), Ok(None)),
                        "{}: violated for sure, not at the end",
                        c.label()
                    );
                    n += 1;
                }
            }
        }
    }
    n
}

#[test]
fn bws_bounds_hold_at_every_check_point() {
    let load = |f: &str| Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(f)).unwrap();
    let study = load("studies/bws_force.toml");
    let position = load("studies/bws_position.toml");
    let mut s = 7;
    let mut configs = Vec::new();
    for i in 0..12 {
        let mut c = Config::default();
        let b = &mut c.bws;
        b.scenario.kind = if i % 2 == 0 {
            rehabtune::bws::ScenarioKind::Walk
        } else {
            rehabtune::bws::ScenarioKind::Squat
        };
        b.scenario.pretension = 0.5;
        b.scenario.walk.duration = 1.5;
        b.scenario.squat.down = 0.4;
        b.scenario.squat.hold = 0.2;
        b.scenario.squat.up = 0.4;
        b.scenario.squat.hold_end = 0.2;
        b.position_control.enabled = i % 3 != 0;
        let mut u = || uniform(&mut s);
        let log = |u: f64, lo: f64, hi: f64| (lo.ln() + u * (hi.ln() - lo.ln())).exp();
        b.rope_force.lambda = log(u(), 5.0, 150.0);
        b.rope_force.k_r = log(u(), 0.2, 60.0);
        b.rope_force.phi = log(u(), 0.01, 0.5);
        b.rope_force.k_p = log(u(), 0.005, 1.0);
        b.rope_force.k_i = log(u(), 0.5, 100.0);
        b.rope_force.k_d = log(u(), 0.002, 0.04);
        configs.push(c);
    }
    let runs = partials("bws", &configs);
    assert!(
        runs.iter().all(|(p, _)| p.len() >= 10),
        "checked every 0.1 s"
    );
    let n = check_declared(&rehabtune::tune::schema::bws(), &runs);
    assert!(n > 1000, "{n} comparisons");
    assert!(check_study(&study, &runs) > 50);
    check_study(&position, &runs);
    // Some of these trip an e-stop: the constraint is decided before the end.
    let estops = runs
        .iter()
        .filter(|(p, _)| {
            p.iter()
                .any(|m| m["estops"].as_array().is_some_and(|a| !a.is_empty()))
        })
        .count();
    assert!(estops > 0, "no e-stop among the random configurations");
}

#[test]
fn synthetic_bounds_hold_at_every_cycle() {
    let mut s = 3;
    let configs: Vec<Config> = (0..8)
        .map(|_| {
            let mut c = Config::default();
            c.gait.waveform.gains.hip.k_s = 0.05 + 0.9 * uniform(&mut s);
            c.gait.waveform.gains.knee.k_s = 0.05 + 0.9 * uniform(&mut s);
            c
        })
        .collect();
    let runs = partials("synthetic", &configs);
    assert!(runs.iter().all(|(p, _)| p.len() == 4));
    assert!(check_declared(&rehabtune::tune::schema::synthetic(), &runs) >= 32);
}

#[test]
fn gait_bounds_hold_at_every_cycle_end() {
    let load = |f: &str| Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(f)).unwrap();
    let period = load("studies/gait_period.toml");
    let mut s = 11;
    let configs: Vec<Config> = (0..8)
        .map(|i| {
            let mut c = period.base_config.clone();
            let g = &mut c.gait;
            g.duration = 14.0;
            let mut u = || uniform(&mut s);
            g.period.k_p = 0.25 * (80.0f64).powf(u());
            g.period.k_i = 0.1 * (50.0f64).powf(u());
            g.period.n_win = [1, 2, 4, 8][i % 4];
            g.waveform.gains.hip.k_s = 0.05 + 0.95 * u();
            g.waveform.gains.knee.k_s = 0.05 + 0.95 * u();
            c
        })
        .collect();
    let runs = partials("gait", &configs);
    assert!(runs.iter().all(|(p, _)| p.len() >= 4), "a check per cycle");
    assert!(check_declared(&rehabtune::tune::schema::gait(), &runs) > 100);
    assert!(check_study(&period, &runs) > 20);
}

/// The full system's rule reads the finished gait and coupling (listed as final) and the BWS
/// so far: every declared bound of the BWS holds at every check, the gait's metrics are their
/// final values, and the joint study's bound (exact gait terms plus the force error's running
/// maximum) is at most its final objective.
#[test]
fn full_bounds_hold_while_the_bws_runs() {
    let load = |f: &str| Study::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(f)).unwrap();
    let joint = load("studies/full_joint.toml");
    let mut s = 5;
    let configs: Vec<Config> = (0..6)
        .map(|_| {
            let mut c = joint.base_config.clone();
            c.gait.duration = 4.0;
            c.bws.scenario.pretension = 0.5;
            let mut u = || uniform(&mut s);
            c.gait.waveform.gains.hip.k_s = 0.05 + 0.95 * u();
            c.gait.waveform.gains.knee.k_s = 0.05 + 0.95 * u();
            c.bws.rope_force.k_i = 20.0 * (25.0f64).powf(u());
            c.bws.rope_force.k_d = 0.006 + 0.034 * u();
            c
        })
        .collect();
    let runs = partials("full", &configs);
    assert!(
        runs.iter().all(|(p, _)| p.len() >= 10),
        "checked every 0.1 s"
    );
    for (parts, fin) in &runs {
        for p in parts {
            assert_eq!(
                p["gait"], fin["gait"],
                "the gait is final while the BWS runs"
            );
            assert_eq!(p["final"], serde_json::json!(["gait", "coupling"]));
        }
    }
    assert!(check_declared(&rehabtune::tune::schema::full(), &runs) > 500);
    assert!(check_study(&joint, &runs) > 50);
}

/// A capped lane takes the next run at once: 12 short BWS runs through 4 lanes, every third
/// stopped by its rule at its third check (0.3 s): each capped run stops where it stops alone,
/// and every other run, including those that start in a lane a capped run left, is bit for bit
/// its uncapped run alone.
#[test]
fn a_capped_lane_is_refilled_and_the_other_runs_are_unchanged() {
    let sys = system_by_name("bws").unwrap();
    let configs: Vec<Config> = (0..12)
        .map(|i| {
            let mut c = Config::default();
            let b = &mut c.bws;
            b.scenario.kind = if i % 2 == 0 {
                rehabtune::bws::ScenarioKind::Walk
            } else {
                rehabtune::bws::ScenarioKind::Squat
            };
            b.scenario.pretension = 0.5;
            b.scenario.walk.duration = 1.0 + 0.1 * i as f64;
            b.scenario.squat.hold_end = 0.1 * i as f64;
            b.rope_force.k_p *= 1.0 + 0.01 * i as f64;
            c
        })
        .collect();
    let checks: Vec<Mutex<usize>> = configs.iter().map(|_| Mutex::new(0)).collect();
    let rules: Vec<_> = checks
        .iter()
        .enumerate()
        .map(|(i, n)| {
            move |_: &Value| {
                let mut n = n.lock().unwrap();
                *n += 1;
                i % 3 == 0 && *n == 3
            }
        })
        .collect();
    let caps: Vec<Option<&CapCheck>> = rules.iter().map(|r| Some(r as &CapCheck)).collect();
    let refs: Vec<&Config> = configs.iter().collect();
    let batch = sys.run_batch_capped(&refs, 4, &caps);
    for (i, (c, got)) in configs.iter().zip(&batch).enumerate() {
        let got = got.as_ref().unwrap();
        if i % 3 == 0 {
            // Alone, with the same rule (its own counter).
            let n = Mutex::new(0);
            let rule = |_: &Value| {
                let mut n = n.lock().unwrap();
                *n += 1;
                *n == 3
            };
            let alone = sys.run_batch_capped(&[c], 1, &[Some(&rule as &CapCheck)]);
            let alone = alone[0].as_ref().unwrap();
            assert_eq!(got["status"], "capped", "run {i}: {got}");
            assert_eq!(got, alone, "run {i}: capped in lanes and alone");
            let at = got["capped_at"].as_f64().unwrap();
            assert!((at - 0.3).abs() < 0.05, "run {i}: capped at {at}");
        } else {
            let alone = sys.run(c).unwrap();
            assert_eq!(
                got, &alone,
                "run {i}: in lanes beside capped runs and alone"
            );
        }
    }
}
