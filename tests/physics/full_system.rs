//! The full system (issue 7): the adapted gait drives the body-weight support.
//!
//! Measured figures (release build, defaults unless stated; printed with `--nocapture`):
//! - condition 1, default BWS gains: no e-stop, max vertical force error 3.54 N (> 2.5 N);
//! - condition 1, `bws.rope_force.k_i = 160`, `k_d = 0.015` (the "walking gains", below):
//!   no e-stop, max 2.05 N;
//! - condition 3: no e-stop, max 3.54 N (defaults), 2.05 N (walking gains).
//!
//! Why the defaults miss ±2.5 N: the coupled pelvis reverses its vertical velocity (≈ −0.38 →
//! +0.21 m/s) within the double support (≈ 0.25 s at the default blend ε = 0.02 m) twice per
//! cycle, a sharper input than the BWS walking scenario's 4 cm sinusoid; the force error peaks
//! at every transfer of support (t ≈ k·T/2 + 0.16 s) and grows as the waveform adapts towards
//! the larger desired gait. A faster force integrator with more derivative action (K_iF 40 → 160
//! /s, K_dF 0.008 → 0.015 s) holds it; the same gains give 1.27 N on the BWS's own walking
//! scenario (1.95 N with the defaults). With the literal max (ε = 0) no gains can: the kink is a
//! velocity step of 0.6 m/s into the 5 kN/m rope spring: 29.8 N at the default gains, 30.4 N at
//! the walking gains, 30.3 N with λ1 = 120, k_r1 = 50 as well; stronger integrators (K_iF = 240)
//! limit-cycle.

use rehabtune::full::{self, FullRun};
use rehabtune::gait::{self, Condition};
use rehabtune::Config;

/// The rope-force gains that hold ±2.5 N on the coupled gait (see the module doc).
fn walking_gains(cfg: &mut Config) {
    cfg.bws.rope_force.k_i = 160.0;
    cfg.bws.rope_force.k_d = 0.015;
}

fn config(condition: u8, tuned: bool) -> Config {
    let mut cfg = Config::default();
    Condition::from_number(condition)
        .unwrap()
        .apply(&mut cfg.gait);
    if tuned {
        walking_gains(&mut cfg);
    }
    cfg
}

fn run(condition: u8, tuned: bool) -> FullRun {
    let r = full::simulate(&config(condition, tuned), true).unwrap();
    let b = &r.bws.metrics;
    println!(
        "condition {condition} ({} gains): status {}, max force error {:.3} N (rms {:.3}), \
         e-stops {}, slack {}, max θ {:.4}°, plate 2 [{:.4}, {:.4}] m, pelvis p-p last cycle {:.4} m",
        if tuned { "walking" } else { "default" },
        r.status(),
        b.force_error_max.unwrap(),
        b.force_error_rms.unwrap(),
        b.estops.len(),
        b.slack_events.len(),
        b.rope_angle_max_deg,
        b.plate2_min,
        b.plate2_max,
        r.coupling_metrics.pelvis_peak_to_peak_last_cycle.unwrap(),
    );
    r
}

/// Condition 1: no e-stop with the default gains (asserted) while the gait adapts; the force
/// error stays within ±2.5 N on the walking gains (asserted; defaults give 3.54 N, reported).
#[test]
fn condition_1_force_error_and_no_estop() {
    let d = run(1, false);
    assert_eq!(d.status(), "ok");
    assert!(
        d.bws.metrics.estops.is_empty(),
        "{:?}",
        d.bws.metrics.estops
    );
    assert!(d.gait.metrics.ok());
    let t = run(1, true);
    assert_eq!(t.status(), "ok");
    assert!(t.bws.metrics.estops.is_empty());
    let e = t.bws.metrics.force_error_max.unwrap();
    assert!(e <= 2.5, "max force error {e} N on the walking gains");
    // the whole gait is covered: 5 s pretension + 30 s
    assert!((t.bws.metrics.end_time - 35.0).abs() < 1e-6);
}

/// The intervals between changes of stance leg after gait time `from`, until `to`.
fn stance_intervals(r: &FullRun, from: f64, to: f64) -> Vec<f64> {
    let s = r.series.as_ref().unwrap();
    let mut at = Vec::new();
    for k in 1..s.t.len() {
        if s.stance[k] != s.stance[k - 1] && s.t_gait[k] >= from && s.t_gait[k] < to {
            at.push(s.t_gait[k]);
        }
    }
    at.windows(2).map(|w| w[1] - w[0]).collect()
}

/// Condition 3: the period adapts from 1.5 s to 2 s and the BWS follows without an e-stop
/// (default and walking gains). The first three reference cycles last < 5.4 s (6 s at T_d) with at
/// least 4 transfers of support (fewer than 2 per cycle: the initial waveform of smaller
/// amplitude); over the last 10 s the pelvis transfers support every 1.00 ± 0.02 s (T_d/2). The
/// forward speed L Ω/2π starts at L/1.5 s (±1 %) and its minimum is L over the longest
/// reference period (±2 %; the period overshoots 2 s); the rope stays within 0.1°; on the
/// walking gains the force error stays within ±2.5 N.
#[test]
fn condition_3_bws_follows_the_period_change() {
    for tuned in [false, true] {
        let r = run(3, tuned);
        assert_eq!(r.status(), "ok");
        assert!(
            r.bws.metrics.estops.is_empty(),
            "{:?}",
            r.bws.metrics.estops
        );
        assert!(r.bws.metrics.slack_events.is_empty());
        assert!(r.bws.metrics.rope_angle_max_deg <= 0.1);
        // the first three reference cycles are short (T_r from 1.5 s), each with two transfers
        let p = &r.gait.metrics.period;
        let end3 = p[0] + p[1] + p[2];
        let early = stance_intervals(&r, 0.0, end3);
        let late = stance_intervals(&r, 30.0, 40.0);
        println!(
            "reference periods {:?}; stance intervals: first 3 cycles ({end3:.3} s) {early:?}, \
             last 10 s {late:?}",
            &p[..6]
        );
        assert!(end3 < 5.4, "first three cycles last {end3} s");
        assert!(early.len() >= 3, "{early:?}");
        assert!(late.len() >= 8 && late.iter().all(|d| (d - 1.0).abs() < 0.02));
        let c = &r.coupling_metrics;
        let l = c.stride_length;
        println!(
            "speed {:.3}–{:.3} m/s (L/1.5 = {:.3}, L/2 = {:.3})",
            c.speed_min,
            c.speed_max,
            l / 1.5,
            l / 2.0
        );
        let t_max = p.iter().cloned().fold(0.0, f64::max);
        assert!((c.speed_max / (l / 1.5) - 1.0).abs() < 0.01);
        assert!(
            (c.speed_min / (l / t_max) - 1.0).abs() < 0.02,
            "T_max {t_max} s"
        );
        if tuned {
            let e = r.bws.metrics.force_error_max.unwrap();
            assert!(e <= 2.5, "max force error {e} N");
        }
    }
}

/// One-way coupling by design: the coupled run's gait results equal a gait-only run, metrics
/// and every recorded sample bit for bit (condition 3, both adaptations active).
#[test]
fn coupled_gait_equals_gait_only() {
    let cfg = config(3, false);
    let alone = gait::simulate(&cfg.gait, true).unwrap();
    let coupled = full::simulate(&cfg, true).unwrap();
    assert_eq!(alone.metrics_json(), coupled.gait.metrics_json());
    assert_eq!(alone.weights, coupled.gait.weights);
    let (a, b) = (
        alone.timeseries.as_ref().unwrap(),
        coupled.gait.timeseries.as_ref().unwrap(),
    );
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
    // and recording does not change the coupled results
    let quiet = full::simulate(&cfg, false).unwrap();
    assert_eq!(quiet.metrics_json(), coupled.metrics_json());
}

/// (C6): after the onset the patient advances exactly one stride per oscillator cycle (1e-9 m),
/// and the motion is continuous at the BWS's control rate (no step larger than
/// max |ż_p|·T_c·1.01 between ticks).
#[test]
fn one_stride_per_cycle_and_smooth_motion() {
    let r = full::simulate(&config(3, false), true).unwrap();
    let s = r.series.as_ref().unwrap();
    let l = r.coupling_metrics.stride_length;
    let x_at = |phi: f64| {
        let k = s.phi.partition_point(|&p| p < phi);
        let u = (phi - s.phi[k - 1]) / (s.phi[k] - s.phi[k - 1]);
        s.x_p[k - 1] + u * (s.x_p[k] - s.x_p[k - 1])
    };
    let tau = std::f64::consts::TAU;
    for k in 1..15 {
        let d = x_at((k + 1) as f64 * tau) - x_at(k as f64 * tau);
        assert!((d - l).abs() < 1e-9, "cycle {k}: {d} m vs stride {l} m");
    }
    let b = r.bws.series.as_ref().unwrap();
    let tc = b.t[1] - b.t[0];
    let zd_max = r
        .coupling
        .motion
        .zd
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let step = b
        .z_p
        .windows(2)
        .fold(0.0f64, |m, w| m.max((w[1] - w[0]).abs()));
    assert!(step <= zd_max * tc * 1.01, "step {step} m");
}

/// The joint metrics object has the three sections and the coupling's figures.
#[test]
fn joint_metrics_json() {
    let r = full::simulate(&config(1, false), false).unwrap();
    let m = r.metrics_json();
    for k in ["status", "gait", "bws", "coupling"] {
        assert!(m.get(k).is_some(), "{k}");
    }
    assert!(m["gait"]["rrmse_hip"].is_array());
    assert!(m["bws"]["force_error_max"].is_number());
    let pp = m["coupling"]["pelvis_peak_to_peak_last_cycle"]
        .as_f64()
        .unwrap();
    assert!((0.03..=0.08).contains(&pp));
    assert_eq!(m["coupling"]["pelvis_bumps_last_cycle"], 2);
}

/// Why the coupling blends the transfer of support: with the literal max (C4, ε = 0) the force
/// error exceeds 10 N at the default and at the walking gains (measured ≈ 30 N, see the module
/// doc), without reaching the 50 N force band (no e-stop).
#[test]
fn literal_stance_kink_defeats_the_force_loop() {
    for tuned in [false, true] {
        let mut cfg = config(1, tuned);
        cfg.full.stance_blend = 0.0;
        let r = full::simulate(&cfg, false).unwrap();
        let e = r.bws.metrics.force_error_max.unwrap();
        println!("ε = 0, walking gains {tuned}: max force error {e:.2} N");
        assert!(e > 10.0, "{e} N");
        assert!(r.bws.metrics.estops.is_empty());
    }
}
