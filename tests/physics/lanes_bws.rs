//! The batch simulator of the body-weight support equals the scalar one bit for bit: 64 seeded
//! random configurations (tuned gains, patient and plant parameters, the laws' switches, three
//! scenarios, position control on and off, two control rates, both switching functions and
//! bounds — so that `simulate_batch` has to group them) run
//! through `bws::simulate_batch` at every lane width and through `bws::simulate` one by one.
//! The metrics JSON, the safety and slack events, the final state and torques must be equal.
//! The set contains runs that diverge and runs halted by an emergency stop mid-run, next to runs
//! that complete (asserted, so that the test could fail).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rehabtune::bws::config::{Bounds, Switching};
use rehabtune::bws::{simulate, simulate_batch, BwsConfig, BwsRun, ScenarioKind, Status};
use rehabtune::core::LANE_WIDTHS;

/// A short scenario of one of three kinds (step, squat, walk).
fn scenario(c: &mut BwsConfig, which: u32) {
    c.scenario.pretension = 0.3;
    match which {
        0 => c.apply_scenario(ScenarioKind::Step),
        1 => {
            c.apply_scenario(ScenarioKind::Squat);
            c.scenario.squat.down = 0.2;
            c.scenario.squat.hold = 0.05;
            c.scenario.squat.up = 0.2;
            c.scenario.squat.hold_end = 0.05;
            c.scenario.squat.depth = 0.2;
        }
        _ => {
            c.apply_scenario(ScenarioKind::Walk);
            c.scenario.walk.onset = 0.05;
            c.scenario.walk.duration = 0.5;
        }
    }
}

fn configs() -> Vec<BwsConfig> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x1157_b005);
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    (0..64)
        .map(|i| {
            let mut c = BwsConfig::default();
            scenario(&mut c, i % 3);
            c.desired_force = u(300.0, 700.0);
            c.patient.mass = u(60.0, 100.0);
            c.elastic.spring_stiffness = u(7_000.0, 13_000.0);
            c.elastic.plate2_mass = u(0.5, 2.0);
            c.gantry.mass = u(20.0, 60.0);
            c.rope_force.k_p = u(0.0, 1.0);
            c.rope_force.k_i = u(0.0, 80.0);
            c.rope_force.k_d = u(0.0, 0.02);
            c.rope_force.lambda = u(20.0, 100.0);
            c.rope_force.k_r = u(5.0, 50.0);
            c.rope_angle.lambda = u(5.0, 40.0);
            c.rope_angle.k_r = u(10.0, 80.0);
            c.position_control.k_i = u(0.0, 30.0);
            c.position_control.enabled = i % 5 != 4;
            // The per-lane switches of the laws, and the shared ones (a lockstep group each).
            c.position_control.deadband = if i % 4 == 1 { u(0.0005, 0.003) } else { 0.0 };
            c.rope_angle.feedforward = i % 11 != 6;
            if i % 13 == 0 {
                c.rope_force.k_i = 0.0;
            }
            if i % 9 == 2 {
                c.control.switching = Switching::Sign;
            }
            if i % 10 == 7 {
                c.control.bounds = Bounds::Literal;
            }
            if i % 7 == 3 {
                // 2.5 kHz: two plant steps per control tick.
                c.control.rate = 2500.0;
            }
            if i % 8 == 5 {
                // ω·T_c ≥ 0.83: the force reference filter is unstable, the run diverges.
                c.rope_force.filter_omega = u(4_500.0, 6_000.0);
            }
            if i % 6 == 1 {
                // A tight force band with the halt on: an emergency stop after pretension.
                c.safety.halt = true;
                c.safety.force_band = u(0.5, 5.0);
            }
            c
        })
        .collect()
}

/// Everything a run reports, exactly: the metrics JSON (with its events) and the bits of the
/// final state and torques.
fn fingerprint(r: &BwsRun) -> (String, Vec<u64>) {
    let mut bits: Vec<u64> = r.final_state.iter().map(|v| v.to_bits()).collect();
    let t = &r.final_torques;
    bits.extend([t.cylinder, t.winch, t.gantry].map(f64::to_bits));
    (serde_json::to_string(&r.metrics).unwrap(), bits)
}

#[test]
fn batch_runs_equal_the_scalar_runs_bit_for_bit_at_every_width() {
    let cfgs = configs();
    let scalar: Vec<BwsRun> = cfgs.iter().map(|c| simulate(c, false).unwrap()).collect();
    let count = |s: Status| scalar.iter().filter(|r| r.metrics.status == s).count();
    assert!(count(Status::Ok) > 0, "no run completed");
    assert!(count(Status::Diverged) > 0, "no run diverged");
    let halted: Vec<&BwsRun> = scalar
        .iter()
        .filter(|r| r.metrics.status == Status::Stopped)
        .collect();
    assert!(!halted.is_empty(), "no run was halted by an emergency stop");
    assert!(
        halted
            .iter()
            .all(|r| !r.metrics.estops.is_empty() && r.metrics.stopped_at.unwrap() > 0.0),
        "halted runs stop at an e-stop after t = 0"
    );
    // Lanes end at different times: some runs end before others of their scenario.
    let ends: std::collections::BTreeSet<u64> = scalar
        .iter()
        .map(|r| r.metrics.end_time.to_bits())
        .collect();
    assert!(
        ends.len() > 3,
        "the runs end at {} distinct times",
        ends.len()
    );

    let refs: Vec<&BwsConfig> = cfgs.iter().collect();
    for w in LANE_WIDTHS {
        let batch = simulate_batch(&refs, w);
        assert_eq!(batch.len(), cfgs.len());
        for (i, (b, s)) in batch.iter().zip(&scalar).enumerate() {
            let b = b.as_ref().unwrap();
            assert_eq!(
                fingerprint(b),
                fingerprint(s),
                "configuration {i} at width {w}"
            );
            assert!(b.series.is_none());
        }
    }
}

/// A configuration whose CSV motion cannot be read is an error in its own slot; the others run.
#[test]
fn an_unreadable_csv_is_an_error_of_its_configuration_only() {
    let mut cfgs = configs();
    cfgs.truncate(5);
    cfgs[2].apply_scenario(ScenarioKind::Csv);
    cfgs[2].scenario.csv.path = "/nonexistent/motion.csv".into();
    let refs: Vec<&BwsConfig> = cfgs.iter().collect();
    for w in LANE_WIDTHS {
        let batch = simulate_batch(&refs, w);
        for (i, r) in batch.iter().enumerate() {
            assert_eq!(r.is_err(), i == 2, "configuration {i} at width {w}");
            if let Ok(r) = r {
                assert_eq!(
                    fingerprint(r),
                    fingerprint(&simulate(&cfgs[i], false).unwrap())
                );
            }
        }
    }
}

/// Four configurations that share what a lockstep needs, with four scenarios of four durations
/// — the step alone, a squat, a walk halted by an e-stop, a longer walk — run as one 4-lane
/// batch (and as two 2-lane ones): each equals its one-by-one run bit for bit, its metrics
/// finished at its own end.
#[test]
fn one_lockstep_of_different_scenarios_and_durations_equals_the_scalar_runs() {
    let short = |which: u32| {
        let mut c = BwsConfig::default();
        scenario(&mut c, which);
        c
    };
    let mut halted = short(2);
    halted.safety.halt = true;
    halted.safety.force_band = 1.0;
    let mut longer = short(2);
    longer.scenario.walk.duration = 0.8;
    let cfgs = [short(0), short(1), halted, longer];
    let one: Vec<BwsRun> = cfgs.iter().map(|c| simulate(c, false).unwrap()).collect();
    let ends: Vec<f64> = one.iter().map(|r| r.metrics.end_time).collect();
    assert!(
        ends.windows(2).all(|w| w[0] != w[1]),
        "four different end times: {ends:?}"
    );
    assert_eq!(one[2].metrics.status, Status::Stopped, "the e-stop halts");
    assert_eq!(one[3].metrics.status, Status::Ok);
    let refs: Vec<&BwsConfig> = cfgs.iter().collect();
    for width in [4, 2] {
        let got = simulate_batch(&refs, width);
        for (i, (r, s)) in got.iter().zip(&one).enumerate() {
            let r = r.as_ref().unwrap();
            assert_eq!(fingerprint(r), fingerprint(s), "run {i} at width {width}");
        }
    }
}

/// Streaming lanes: 64 seeded configurations that share one lockstep (plant step, control rate,
/// laws' shape) over steps, squats and walks of mixed durations, with emergency stops and
/// divergences, run through lockstep of 2, 4 and 8 lanes in which every lane is refilled many
/// times (the next run starts in a lane on the control tick after its run ended, with its own
/// time and scenario): each equals its one-lane run bit for bit, and the lanes did work for
/// most of their steps.
#[test]
fn refilled_lanes_of_mixed_scenarios_and_early_ends_equal_the_scalar_runs() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed_b005);
    let mut u = |lo: f64, hi: f64| lo + (hi - lo) * rng.random::<f64>();
    let cfgs: Vec<BwsConfig> = (0..64)
        .map(|i| {
            let mut c = BwsConfig::default();
            scenario(&mut c, i % 3);
            c.scenario.pretension = u(0.1, 0.4);
            c.scenario.walk.duration = u(0.2, 0.9);
            c.scenario.squat.down = u(0.1, 0.3);
            c.desired_force = u(300.0, 700.0);
            c.patient.mass = u(60.0, 100.0);
            c.rope_force.k_i = u(0.0, 80.0);
            c.rope_angle.k_r = u(10.0, 80.0);
            if i % 8 == 5 {
                c.rope_force.filter_omega = u(4_500.0, 6_000.0);
            }
            if i % 6 == 1 {
                c.safety.halt = true;
                c.safety.force_band = u(0.5, 5.0);
            }
            c
        })
        .collect();
    let scalar: Vec<BwsRun> = cfgs.iter().map(|c| simulate(c, false).unwrap()).collect();
    let count = |s: Status| scalar.iter().filter(|r| r.metrics.status == s).count();
    assert!(count(Status::Ok) > 0 && count(Status::Diverged) > 0 && count(Status::Stopped) > 0);
    let ends: std::collections::BTreeSet<u64> = scalar
        .iter()
        .map(|r| r.metrics.end_time.to_bits())
        .collect();
    assert!(
        ends.len() > 20,
        "the runs end at {} distinct times",
        ends.len()
    );
    let refs: Vec<&BwsConfig> = cfgs.iter().collect();
    for w in [2, 4, 8] {
        let before = rehabtune::core::stream::utilisation();
        let batch = simulate_batch(&refs, w);
        let after = rehabtune::core::stream::utilisation();
        for (i, (b, s)) in batch.iter().zip(&scalar).enumerate() {
            let b = b.as_ref().unwrap();
            assert_eq!(
                fingerprint(b),
                fingerprint(s),
                "configuration {i} at width {w}"
            );
        }
        let (run, busy) = (after.0 - before.0, after.1 - before.1);
        assert!(run > 0, "the lanes ran");
        assert!(
            busy as f64 >= 0.85 * run as f64,
            "lane utilisation {busy}/{run} at width {w}"
        );
    }
}
