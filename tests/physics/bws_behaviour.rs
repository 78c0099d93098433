//! Behaviours docs/model.md §2–§3 states besides the claims table, so that a change is noticed:
//! the force PID needs its D term, the plate-2 loop hunts at rest and the deadband removes it,
//! the ẍ_p feed-forward keeps θ small, the raw walking onset, and the friction sensitivity.
//! Tolerances are stated with each assertion.

use rehabtune::bws::{simulate, BwsConfig, BwsMetrics, ScenarioKind, Status};

fn run(kind: ScenarioKind, edit: impl FnOnce(&mut BwsConfig)) -> BwsMetrics {
    let mut c = BwsConfig::default();
    c.apply_scenario(kind);
    edit(&mut c);
    let m = simulate(&c, false).unwrap().metrics;
    assert_eq!(m.status, Status::Ok);
    m
}

/// "K_dF = 0 limit-cycles at ±137 N" (§3.2): with Δs held, plate 2 on the rope spring is an
/// almost undamped 22 Hz mode. Asserted: the step's last-second error is 137 N ± 20 %, against
/// < 1 N with the default K_dF.
#[test]
fn force_pid_without_d_term_limit_cycles() {
    let m = run(ScenarioKind::Step, |c| c.rope_force.k_d = 0.0);
    let e = m.steady_state_error.unwrap();
    assert!((e - 137.0).abs() <= 0.2 * 137.0, "K_dF = 0: {e} N");
}

/// "With stiction it hunts at rest (≈ ±0.8 N at the default friction); a deadband of 2 mm
/// removes most of it" (§3.3). Asserted: 0.8 N ± 25 % without, and under half of it with the
/// deadband; without position control (winch braked) there is no hunting (< 0.5 N).
#[test]
fn plate_position_loop_hunts_at_rest_and_the_deadband_removes_it() {
    let hunt = run(ScenarioKind::Step, |_| {}).steady_state_error.unwrap();
    assert!((hunt - 0.8).abs() <= 0.2, "hunting {hunt} N");
    let db = run(ScenarioKind::Step, |c| c.position_control.deadband = 0.002)
        .steady_state_error
        .unwrap();
    assert!(db < 0.5 * hunt, "deadband {db} N vs {hunt} N");
    let braked = run(ScenarioKind::Step, |c| c.position_control.enabled = false)
        .steady_state_error
        .unwrap();
    assert!(braked < 0.5, "braked {braked} N");
}

/// "ẍ_p feed-forward on (off: θ grows ≈ 10×)" (§3): asserted as a factor 10 ± 3.
#[test]
fn acceleration_feed_forward_keeps_the_rope_angle_small() {
    let on = run(ScenarioKind::Walk, |_| {}).rope_angle_max_deg;
    let off = run(ScenarioKind::Walk, |c| c.rope_angle.feedforward = false).rope_angle_max_deg;
    let ratio = off / on;
    assert!(
        (ratio - 10.0).abs() <= 3.0,
        "θ_max {off}° / {on}° = {ratio}"
    );
}

/// "A raw onset jumps to 1.3 m/s and drives θ to 2.5°, next to the e-stop" (§3): asserted as
/// 2.5° ± 0.2° and below θ_max = atan(30/600) = 2.86° (no rope-angle e-stop at the default).
#[test]
fn raw_walking_onset_drives_the_rope_angle_near_the_limit() {
    let m = run(ScenarioKind::Walk, |c| c.scenario.walk.smooth_onset = false);
    assert!(
        (m.rope_angle_max_deg - 2.5).abs() <= 0.2,
        "{}°",
        m.rope_angle_max_deg
    );
    assert!(m.rope_angle_max_deg < 30f64.atan2(600.0).to_degrees());
    assert!(m.estops.is_empty(), "{:?}", m.estops);
}

/// The sign switching function (the paper's) also runs the walking scenario within the B-5
/// tolerance (2.5 N); the boundary-layer widths Φ are then unused.
#[test]
fn sign_switching_meets_the_walking_force_bound() {
    let m = run(ScenarioKind::Walk, |c| {
        c.control.switching = rehabtune::bws::config::Switching::Sign
    });
    assert!(m.force_error_max.unwrap() <= 2.5, "{:?}", m.force_error_max);
}
