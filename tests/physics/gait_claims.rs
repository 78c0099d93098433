//! The claims G-1 … G-4 of `docs/model.md` §4 with the default configuration, and the ringing of the
//! paper-literal n_win = 32. Tolerances are those of `docs/model.md` §4.

use rehabtune::gait::{simulate, Condition, GaitConfig, GaitMetrics};

fn run(cfg: &GaitConfig) -> GaitMetrics {
    let m = simulate(cfg, false).unwrap().metrics;
    assert!(m.ok(), "run diverged at {:?}", m.diverged_at);
    m
}

/// End time of every completed reference cycle, with its period.
fn cycle_ends(m: &GaitMetrics) -> Vec<(f64, f64)> {
    m.ref_cycle_start[1..]
        .iter()
        .zip(&m.period)
        .map(|(&end, &p)| (end, p))
        .collect()
}

#[test]
fn g1_g2_condition_1_waveform_adaptation() {
    let m = run(&Condition::One.config());
    assert_eq!(m.rrmse_hip.len(), 15, "15 windows in 30 s");
    // G-1: cycle-1 hip 0.22 ± 0.02; hip ≤ 0.065 at cycles 5–6
    assert!(
        (m.rrmse_hip[0] - 0.22).abs() <= 0.02,
        "hip cycle 1: {}",
        m.rrmse_hip[0]
    );
    assert!(
        m.rrmse_hip[4] <= 0.065 && m.rrmse_hip[5] <= 0.065,
        "hip 5–6: {:?}",
        &m.rrmse_hip[4..6]
    );
    // G-2: cycle-1 knee 0.17 ± 0.02; knee ≤ 0.025 by cycle 9 (and after)
    assert!(
        (m.rrmse_knee[0] - 0.17).abs() <= 0.02,
        "knee cycle 1: {}",
        m.rrmse_knee[0]
    );
    assert!(
        m.rrmse_knee[8..].iter().all(|&r| r <= 0.025),
        "knee 9–15: {:?}",
        &m.rrmse_knee[8..]
    );
    // the period is fixed in condition 1
    assert!(m.period.iter().all(|p| (p - 2.0).abs() < 1e-3));
}

#[test]
fn g3_condition_2_period_adaptation_n_win_2() {
    let m = run(&Condition::Two.config());
    let ends = cycle_ends(&m);
    // every reference cycle from the 5th within ±0.05 s of 2 s
    for (k, &(_, p)) in ends.iter().enumerate().skip(4) {
        assert!((p - 2.0).abs() <= 0.05, "cycle {}: period {p}", k + 1);
    }
    // at least one above 2 s (overshoot)
    assert!(
        m.period.iter().any(|&p| p > 2.0),
        "no overshoot: {:?}",
        m.period
    );
    // every cycle ending after 15 s within ±0.01 s
    for &(end, p) in ends.iter().filter(|(end, _)| *end > 15.0) {
        assert!((p - 2.0).abs() <= 0.01, "cycle ending at {end}: period {p}");
    }
}

#[test]
fn g3_paper_literal_n_win_32_rings() {
    let mut cfg = Condition::Two.config();
    cfg.period.n_win = 32;
    let m = run(&cfg);
    let late: Vec<f64> = cycle_ends(&m)
        .into_iter()
        .filter(|(end, _)| (15.0..=30.0).contains(end))
        .map(|(_, p)| p)
        .collect();
    assert!(late.len() >= 6, "{late:?}");
    for w in late.windows(2) {
        assert!(
            (w[0] - w[1]).abs() > 0.1,
            "consecutive periods {w:?} do not ring"
        );
    }
}

#[test]
fn g4_condition_3_both_adaptations() {
    let m = run(&Condition::Three.config());
    assert_eq!(m.rrmse_hip.len(), 20, "20 windows in 40 s");
    // peak RRMSE over cycles 1–5 in 0.35–0.50
    let peak = m.rrmse_hip[..5]
        .iter()
        .chain(&m.rrmse_knee[..5])
        .fold(0.0f64, |a, &b| a.max(b));
    assert!((0.35..=0.50).contains(&peak), "peak RRMSE {peak}");
    // hip ≤ 0.075 over cycles 11–20, knee ≤ 0.03 from cycle 12
    assert!(
        m.rrmse_hip[10..].iter().all(|&r| r <= 0.075),
        "hip 11–20: {:?}",
        &m.rrmse_hip[10..]
    );
    assert!(
        m.rrmse_knee[11..].iter().all(|&r| r <= 0.03),
        "knee 12–20: {:?}",
        &m.rrmse_knee[11..]
    );
    // reference period within ±0.02 s from cycle 10
    for (k, p) in m.period.iter().enumerate().skip(9) {
        assert!((p - 2.0).abs() <= 0.02, "cycle {}: period {p}", k + 1);
    }
    assert_eq!(m.settle_cycle_hip.map(|c| c <= 11), Some(true));
}

#[test]
fn inertia_feedforward_removes_the_residual_bias() {
    // docs/model.md §1.5: with M ÿ_r the waveform loop converges to actual = reference; the remaining
    // RRMSE against y_d at the end of condition 1 is then smaller than without it.
    let base = run(&Condition::One.config());
    let mut cfg = Condition::One.config();
    cfg.leg.inertia_feedforward = true;
    let ff = run(&cfg);
    assert!(
        ff.rrmse_hip[14] < base.rrmse_hip[14],
        "{} vs {}",
        ff.rrmse_hip[14],
        base.rrmse_hip[14]
    );
}

#[test]
fn adaptation_off_keeps_the_initial_error() {
    let mut cfg = Condition::One.config();
    cfg.waveform.enabled = false;
    let m = run(&cfg);
    let spread = m
        .rrmse_hip
        .iter()
        .fold(0.0f64, |a, &r| a.max((r - m.rrmse_hip[0]).abs()));
    assert!(
        spread < 0.01,
        "without adaptation the RRMSE stays at its start: {:?}",
        m.rrmse_hip
    );
}

#[test]
fn results_are_deterministic() {
    let cfg = Condition::Three.config();
    assert_eq!(run(&cfg), run(&cfg));
}
