//! The constrained weight fit (issue 6): a clinician's limits hold inside the adaptation loop.

use std::f64::consts::TAU;

use rehabtune::gait::config::JointLimits;
use rehabtune::gait::config::{FitMethod, GaitConfig};
use rehabtune::gait::constrained::{ConstrainedFit, SteadyStateMap};
use rehabtune::gait::fitting::fit_least_squares;
use rehabtune::gait::oscillator::{free_run, target_forcing, Kernels};
use rehabtune::gait::{simulate, Condition, GaitModel};

/// Phase samples of the target forcing of the desired knee trajectory.
fn knee_target(cfg: &GaitConfig) -> (Kernels, Vec<f64>, Vec<f64>) {
    let model = GaitModel::new(cfg).unwrap();
    let phi: Vec<f64> = (0..2000).map(|i| i as f64 * TAU / 2000.0).collect();
    let f = phi
        .iter()
        .map(|&p| {
            let [y, yp, ypp] = model.desired[1].eval(p);
            target_forcing(&cfg.oscillator, y, yp, ypp)
        })
        .collect();
    (model.kernels.clone(), phi, f)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn steady_state_map_matches_the_integrated_oscillator() {
    let cfg = GaitConfig::default();
    let (k, phi, f) = knee_target(&cfg);
    let w = fit_least_squares(&k, &phi, &f).unwrap();
    let map = SteadyStateMap::new(&k, &cfg.oscillator, 200);
    let (y, _) = map.steady_state(&w);
    let run = free_run(
        &cfg.oscillator,
        &k,
        &w,
        TAU / 2.0,
        (y[0], 0.0),
        1e-3,
        12_000,
    );
    // compare the 6th cycle with the map at its grid points
    let mut err = 0.0f64;
    for (kk, &p) in map.phi.iter().enumerate() {
        let target = 5.0 * TAU + p;
        let i = run.partition_point(|s| s.0 < target);
        let (a, b) = (run[i - 1], run[i]);
        let yi = a.1 + (b.1 - a.1) * (target - a.0) / (b.0 - a.0);
        err = err.max((yi - y[kk]).abs());
    }
    assert!(err < 1e-5, "map vs integration: {err} rad");
}

#[test]
fn with_no_active_constraint_the_fit_is_least_squares() {
    let cfg = GaitConfig::default();
    let (k, phi, f) = knee_target(&cfg);
    let map = SteadyStateMap::new(&k, &cfg.oscillator, 200);
    let ls = fit_least_squares(&k, &phi, &f).unwrap();
    let loose = JointLimits {
        y_min: -3.0,
        y_max: 3.0,
        v_max: 100.0,
        trust_region: 1e3,
    };
    // the full QP (every row, solved by clarabel) and constraint generation, smoothness off
    let fit = ConstrainedFit {
        kernels: &k,
        map: &map,
        limits: &loose,
        omega: TAU / 2.0,
        w_prev: Some(&ls),
        smoothness: 0.0,
    };
    let (full, gen) = (
        fit.solve_full(&phi, &f).unwrap(),
        fit.solve(&phi, &f).unwrap(),
    );
    assert!(
        max_diff(&full, &ls) < 1e-6,
        "full QP vs LS: {}",
        max_diff(&full, &ls)
    );
    assert!(
        max_diff(&gen, &ls) < 1e-6,
        "generated vs LS: {}",
        max_diff(&gen, &ls)
    );
}

#[test]
fn constraint_generation_finds_the_full_qp_optimum() {
    let cfg = GaitConfig::default();
    let (k, phi, f) = knee_target(&cfg);
    let map = SteadyStateMap::new(&k, &cfg.oscillator, 200);
    let lim = JointLimits {
        y_min: 0.1,
        y_max: 0.9,
        v_max: 4.0,
        trust_region: f64::INFINITY,
    };
    let fit = ConstrainedFit {
        kernels: &k,
        map: &map,
        limits: &lim,
        omega: TAU / 2.0,
        w_prev: None,
        smoothness: 1e-6,
    };
    let (full, gen) = (
        fit.solve_full(&phi, &f).unwrap(),
        fit.solve(&phi, &f).unwrap(),
    );
    assert!(max_diff(&full, &gen) < 1e-5, "{}", max_diff(&full, &gen));
    let (y, yp) = map.steady_state(&gen);
    assert!(y.iter().all(|&v| (0.1 - 1e-6..=0.9 + 1e-6).contains(&v)));
    assert!(yp.iter().all(|&v| (TAU / 2.0 * v).abs() <= 4.0 + 1e-6));
    // and the limit is active: the desired knee peaks above 0.9 rad
    assert!(y.iter().any(|&v| v > 0.9 - 1e-4));
}

fn constrained(cond: Condition) -> GaitConfig {
    let mut cfg = cond.config();
    cfg.fit.method = FitMethod::Constrained;
    cfg
}

#[test]
fn range_of_motion_holds_over_a_condition_1_run() {
    let y_max = 0.9; // rad; the desired knee peaks at ≈ 1.05 rad
    let mut cfg = constrained(Condition::One);
    cfg.constraints.limits.knee.y_max = y_max;
    let run = simulate(&cfg, true).unwrap();
    assert!(run.metrics.ok() && run.metrics.fit_failures.is_empty());
    let ts = run.timeseries.unwrap();
    let knee = &ts.joints[1];
    let peak = knee.y_d.iter().fold(f64::MIN, |a, &b| a.max(b));
    assert!(
        peak > y_max + 0.1,
        "the limit must cut the desired peak ({peak})"
    );
    let top = knee.y_r.iter().fold(f64::MIN, |a, &b| a.max(b));
    assert!(
        top <= y_max + 1e-3,
        "reference reached {top} rad > y_max + 1e-3"
    );
    // RRMSE over the part of the cycle the limit leaves free (y_d ≤ y_max − 0.1) still converges
    let per_window = (2.0 / cfg.dt).round() as usize;
    let free_rrmse = |w: usize| {
        let r = w * per_window..(w + 1) * per_window;
        let (mut se, mut n) = (0.0, 0);
        for i in r {
            if knee.y_d[i] <= y_max - 0.1 {
                se += (knee.y_r[i] - knee.y_d[i]).powi(2);
                n += 1;
            }
        }
        (se / n as f64).sqrt()
    };
    let e: Vec<f64> = (0..15).map(free_rrmse).collect();
    // it falls to well under half its start, and what drift remains is settling (shrinking steps)
    assert!(e[14] < 0.5 * e[0], "free-part RMS error {e:?}");
    assert!(
        (e[14] - e[13]).abs() < (e[11] - e[10]).abs(),
        "not settling: {e:?}"
    );
}

#[test]
fn the_trust_region_holds_cycle_by_cycle() {
    let delta = 0.5;
    let mut cfg = constrained(Condition::One);
    cfg.constraints.limits.hip.trust_region = delta;
    cfg.constraints.limits.knee.trust_region = delta;
    let run = simulate(&cfg, false).unwrap();
    let unlimited = simulate(&constrained(Condition::One), false).unwrap();
    let steps = |h: &[[Vec<f64>; 2]]| -> f64 {
        h.windows(2)
            .flat_map(|p| (0..2).map(move |j| max_diff(&p[0][j], &p[1][j])))
            .fold(0.0, f64::max)
    };
    assert!(
        steps(&run.weight_history) <= delta + 1e-6,
        "{}",
        steps(&run.weight_history)
    );
    assert!(
        steps(&unlimited.weight_history) > delta,
        "the limit must bind for the test to mean anything"
    );
}

#[test]
fn velocity_limit_holds() {
    let v_max = 2.5; // rad/s; the unconstrained knee reference reaches ≈ 3.3 rad/s
    let mut cfg = constrained(Condition::One);
    cfg.constraints.limits.knee.v_max = v_max;
    let run = simulate(&cfg, true).unwrap();
    let ts = run.timeseries.unwrap();
    let free = simulate(&constrained(Condition::One), true)
        .unwrap()
        .timeseries
        .unwrap();
    // reference speed from the recorded reference (central differences)
    let speed = |y: &[f64]| {
        y.windows(3)
            .map(|w| ((w[2] - w[0]) / (2.0 * cfg.dt)).abs())
            .skip(2000)
            .fold(0.0, f64::max)
    };
    assert!(speed(&free.joints[1].y_r) > v_max + 0.5);
    assert!(
        speed(&ts.joints[1].y_r) <= v_max + 0.05,
        "{}",
        speed(&ts.joints[1].y_r)
    );
}

#[test]
fn spasm_follows_without_limits_and_not_with_them() {
    let y_max = 1.15; // rad, above the normal desired knee peak (≈ 1.05 rad)
    let mut free = constrained(Condition::One);
    free.spasm.enabled = true;
    let mut limited = free.clone();
    limited.constraints.limits.knee.y_max = y_max;
    let (a, b) = (
        simulate(&free, true).unwrap(),
        simulate(&limited, true).unwrap(),
    );
    let top = |r: &rehabtune::gait::GaitRun| {
        r.timeseries.as_ref().unwrap().joints[1]
            .y_r
            .iter()
            .fold(f64::MIN, |x, &y| x.max(y))
    };
    assert!(
        top(&a) > y_max + 0.05,
        "without limits the reference follows the spasm: {}",
        top(&a)
    );
    assert!(
        top(&b) <= y_max + 1e-3,
        "with the limit it stays within: {}",
        top(&b)
    );
    // and returns to the normal gait: the last window is back near the pre-spasm level
    let m = &b.metrics;
    assert!(
        m.rrmse_knee[14] < m.rrmse_knee[4] + 0.01,
        "{:?}",
        m.rrmse_knee
    );
}

#[test]
fn infeasible_limits_keep_the_previous_weights_and_report_the_cycle() {
    // A speed limit met at the slow initial period, a rhythm that speeds up (T 2.5 s → 2 s),
    // and a trust region too tight to reshape the reference: the limits cannot all be met.
    let mut cfg = constrained(Condition::Two);
    cfg.initial_period = 2.5;
    cfg.constraints.limits.knee.v_max = 2.0;
    cfg.constraints.limits.knee.trust_region = 1e-3;
    let run = simulate(&cfg, false).unwrap();
    let m = &run.metrics;
    assert!(!m.fit_failures.is_empty(), "expected infeasible-fit events");
    assert!(
        m.fit_failures
            .iter()
            .all(|(_, why)| why.contains("infeasible")),
        "{:?}",
        m.fit_failures
    );
    // the cycle whose fit failed kept the knee weights of the one before
    let (cycle, _) = &m.fit_failures[0];
    let h = &run.weight_history;
    if *cycle >= 2 {
        assert_eq!(h[cycle - 1][1], h[cycle - 2][1]);
    }
}

#[test]
fn limits_no_reference_can_meet_are_a_configuration_error() {
    // Range of motion and speed limits alone are always met by some periodic reference (a
    // constant one), and the initial fit has no trust region; what can be detected before the
    // run is an empty range: y_min ≥ y_max is refused by validation.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_rehabtune"))
        .args([
            "simulate",
            "gait",
            "--condition",
            "1",
            "--set",
            "gait.constraints.limits.knee.y_min=1",
            "--set",
            "gait.constraints.limits.knee.y_max=0.5",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("gait.constraints.limits.knee.y_max"));
}
