//! Claims B-1 … B-6 of `docs/model.md` §4, with the default configuration. Every tolerance is the
//! one of the claims table.

use rehabtune::bws::{simulate, BwsConfig, BwsMetrics, EventKind, ScenarioKind, Status};

fn run(kind: ScenarioKind, position_control: bool) -> BwsMetrics {
    let mut c = BwsConfig::default();
    c.apply_scenario(kind);
    c.position_control.enabled = position_control;
    let m = simulate(&c, false).expect("no CSV").metrics;
    assert_eq!(
        m.status,
        Status::Ok,
        "{kind:?} pc={position_control}: {m:?}"
    );
    m
}

/// B-1: the pretension step reaches 600 N fast with a very small steady-state error — with and
/// without position control: settle time (last |e| > 2.5 N) < 0.3 s, error over the last second
/// < 1 N.
#[test]
fn b1_step_settles_fast_with_small_steady_state_error() {
    for pc in [true, false] {
        let m = run(ScenarioKind::Step, pc);
        let settle = m.settle_time.expect("settle time");
        let sse = m.steady_state_error.expect("steady-state error");
        assert!(settle < 0.3, "pc={pc}: settle time {settle} s ≥ 0.3 s");
        assert!(sse < 1.0, "pc={pc}: steady-state error {sse} N ≥ 1 N");
        // The step's force-error figures are the steady-state error (docs/model.md §3 "Metrics").
        assert_eq!(m.force_error_max, Some(sse));
        let rise = m.rise_time.expect("rise time");
        assert!(
            rise > 0.0 && rise < settle,
            "rise {rise} s, settle {settle} s"
        );
    }
}

/// B-2: squat without plate-position control: plate 2 moves ≈ −0.25 m (−Δz/2), past its safe
/// range: excursion minimum −0.25 ± 0.02 m and the plate-range e-stop raised.
#[test]
fn b2_squat_without_position_control_leaves_the_plate_range() {
    let m = run(ScenarioKind::Squat, false);
    assert!(
        (m.plate2_min + 0.25).abs() <= 0.02,
        "plate-2 excursion min {} m, expected −0.25 ± 0.02 m",
        m.plate2_min
    );
    assert!(
        m.estops.iter().any(|e| e.kind == EventKind::PlateRange),
        "no plate-range e-stop: {:?}",
        m.estops
    );
}

/// B-3: squat with position control: plate 2 stays within 0.07 m.
#[test]
fn b3_squat_with_position_control_keeps_plate_2_within_7_cm() {
    let m = run(ScenarioKind::Squat, true);
    let exc = m.plate2_min.abs().max(m.plate2_max.abs());
    assert!(exc <= 0.07, "max |plate-2 excursion| {exc} m > 0.07 m");
    assert!(!m.estops.iter().any(|e| e.kind == EventKind::PlateRange));
}

/// B-4: walking: the rope angle stays very small, max |θ| ≤ 0.1°.
#[test]
fn b4_walking_keeps_the_rope_angle_below_a_tenth_of_a_degree() {
    for pc in [true, false] {
        let m = run(ScenarioKind::Walk, pc);
        assert!(
            m.rope_angle_max_deg <= 0.1,
            "pc={pc}: max θ {}° > 0.1°",
            m.rope_angle_max_deg
        );
    }
}

/// B-5: walking with position control: vertical force within ±2.5 N at the default plate-2
/// friction (2.5 N); at plate-2 friction (5, 10, 1e-3, 6) it grows to ≈ 3.5 N (docs/model.md §4: no
/// loop sees friction between the measured spring and the rope) — asserted as 3.5 ± 0.5 N.
#[test]
fn b5_walking_force_error_within_2_5_newton() {
    let m = run(ScenarioKind::Walk, true);
    let e = m.force_error_max.expect("force error");
    assert!(e <= 2.5, "max force error {e} N > 2.5 N");

    let mut c = BwsConfig::default();
    c.apply_scenario(ScenarioKind::Walk);
    let f = &mut c.elastic.plate2_friction;
    f.coulomb = 5.0;
    f.viscous = 10.0;
    f.stiction = 6.0;
    let m = simulate(&c, false).unwrap().metrics;
    let e5 = m.force_error_max.expect("force error");
    assert!(
        (e5 - 3.5).abs() <= 0.5,
        "max force error at 5 N plate-2 friction {e5} N, expected ≈ 3.5 ± 0.5 N"
    );
}

/// B-6: position control improves the walking force accuracy slightly: max error with ≤ without.
#[test]
fn b6_position_control_improves_force_accuracy() {
    let with = run(ScenarioKind::Walk, true).force_error_max.unwrap();
    let without = run(ScenarioKind::Walk, false).force_error_max.unwrap();
    assert!(with <= without, "with {with} N > without {without} N");
}
