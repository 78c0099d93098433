//! The full system's batch (`full::simulate_batch`) at every lane width equals the scalar run
//! (`full::simulate`, recording off) bit for bit: 64 seeded random configurations over the
//! gait's gains, condition and patient, the coupling, the BWS's force-loop gains, patient and
//! control rate, on gaits of three lengths after two pretensions (so the BWS lanes of a batch
//! run different motions, and some of them different pretensions for the same step count).
//! The set holds lanes whose gait diverges (a runaway, a non-finite state), whose refit fails
//! mid-run, whose BWS diverges or is halted by an emergency stop, and one that cannot be built,
//! next to lanes that complete (asserted, so that the test could fail); they stream through
//! the lanes, each lane refilled many times. Compared: the joint
//! metrics JSON, the gait's final weights and weight history, the coupled motion, the BWS's
//! final state and torques.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rehabtune::bws::Status;
use rehabtune::core::LANE_WIDTHS;
use rehabtune::full::{self, FullRun};
use rehabtune::gait::config::{DesiredSource, FitMethod};
use rehabtune::gait::Condition;
use rehabtune::Config;

/// What a configuration is made to do, besides varying its gains and patient.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Plain,
    /// The gait's robot knee is far too stiff for RK4 at dt: the angles run away.
    GaitRunaway,
    /// A patient of (almost) no mass: the leg's inertia is singular, the gait's state non-finite.
    GaitNonFinite,
    /// The constrained refit cannot meet its speed limit and trust region once the rhythm
    /// speeds up.
    FitFails,
    /// ω·T_c ≥ 0.83: the BWS's force reference filter is unstable, the BWS diverges.
    BwsDiverges,
    /// A tight force band with the halt on: the BWS is stopped by an emergency stop.
    EStop,
    /// A desired-trajectory CSV that does not exist: the gait cannot be built.
    BadInput,
}

fn config(rng: &mut Xoshiro256PlusPlus, kind: Kind) -> Config {
    let mut c = Config::default();
    [Condition::One, Condition::Two, Condition::Three][rng.random_range(0..3)].apply(&mut c.gait);
    // Gaits of 3.0, 3.2 and 4.0 s after a pretension of 0.3 or 0.5 s: 0.3 + 3.2 = 0.5 + 3.0, so
    // some BWS lanes share the step count with different pretensions.
    c.gait.duration = [3.0, 3.2, 4.0][rng.random_range(0..3)];
    c.bws.scenario.pretension = [0.3, 0.5][rng.random_range(0..2)];
    c.gait.initial_period = rng.random_range(1.0..1.6);
    c.gait.waveform.gains.hip.k_s = rng.random_range(0.05..1.0);
    c.gait.waveform.gains.knee.k_s = rng.random_range(0.05..1.0);
    c.gait.period.k_p = rng.random_range(0.5..6.0);
    c.gait.period.k_i = rng.random_range(0.2..10.0);
    c.gait.leg.body_mass = rng.random_range(55.0..95.0);
    if rng.random_bool(0.2) {
        c.gait.fit.method = FitMethod::LeastSquares;
    }
    c.full.stance_blend = rng.random_range(0.0..0.04);
    if rng.random_bool(0.3) {
        c.full.stride_length = Some(rng.random_range(0.6..1.2));
    }
    c.full.onset = rng.random_range(0.2..1.0);
    c.bws.rope_force.k_i = rng.random_range(20.0..500.0);
    c.bws.rope_force.k_d = rng.random_range(0.006..0.04);
    c.bws.desired_force = rng.random_range(300.0..600.0);
    c.bws.patient.mass = rng.random_range(60.0..100.0);
    c.bws.position_control.enabled = rng.random_bool(0.8);
    if rng.random_bool(0.15) {
        // 2.5 kHz: two plant steps per control tick (a lockstep group of its own).
        c.bws.control.rate = 2500.0;
    }
    match kind {
        Kind::Plain => {}
        Kind::GaitRunaway => c.gait.robot.knee.stiffness = rng.random_range(1e7..1e8),
        Kind::GaitNonFinite => {
            c.gait.leg.body_mass = 1e-300;
            c.gait.leg.exo_thigh_mass = 0.0;
            c.gait.leg.exo_shank_mass = 0.0;
        }
        Kind::FitFails => {
            c.gait.fit.method = FitMethod::Constrained;
            c.gait.period.enabled = true;
            c.gait.period.k_p = 2.5;
            c.gait.period.k_i = 1.1;
            c.gait.initial_period = 2.5;
            c.gait.duration = 4.0;
            c.gait.constraints.limits.knee.v_max = 2.0;
            c.gait.constraints.limits.knee.trust_region = 1e-3;
        }
        Kind::BwsDiverges => c.bws.rope_force.filter_omega = rng.random_range(4_500.0..6_000.0),
        Kind::EStop => {
            c.bws.safety.halt = true;
            c.bws.safety.force_band = rng.random_range(0.5..5.0);
        }
        Kind::BadInput => {
            c.gait.desired.source = DesiredSource::Csv;
            c.gait.desired.csv = "/nonexistent/lanes_full/desired.csv".into();
        }
    }
    c
}

fn configs() -> Vec<(Kind, Config)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0xf011_0011);
    (0..64)
        .map(|i| {
            let kind = match i % 16 {
                3 => Kind::GaitRunaway,
                6 if i < 32 => Kind::GaitNonFinite,
                9 => Kind::FitFails,
                5 | 13 => Kind::BwsDiverges,
                1 | 10 => Kind::EStop,
                15 if i == 15 => Kind::BadInput,
                _ => Kind::Plain,
            };
            (kind, config(&mut rng, kind))
        })
        .collect()
}

/// Everything a run reports, exactly: the joint metrics JSON (the gait's tables and fit
/// failures, the BWS's metrics and events, the coupling's figures), the gait's final weights
/// and weight history, the coupled motion, and the BWS's final state and torques.
fn fingerprint(r: &anyhow::Result<FullRun>) -> String {
    let run = match r {
        Ok(run) => run,
        Err(e) => return format!("error: {e:#}"),
    };
    let bits = |w: &[f64]| w.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    let history: Vec<_> = run
        .gait
        .weight_history
        .iter()
        .map(|[h, k]| (bits(h), bits(k)))
        .collect();
    let m = &run.coupling.motion;
    let mut state = bits(run.bws.final_state.as_slice());
    let t = &run.bws.final_torques;
    state.extend(bits(&[t.cylinder, t.winch, t.gantry]));
    format!(
        "{}\n{:?} {:?}\n{history:?}\n{:?}\n{:?}",
        serde_json::to_string(&run.metrics_json()).unwrap(),
        bits(&run.gait.weights[0]),
        bits(&run.gait.weights[1]),
        [&m.x, &m.xd, &m.xdd, &m.z, &m.zd].map(|v| bits(v)),
        state
    )
}

#[test]
fn batches_at_every_width_equal_the_scalar_runs() {
    let cases = configs();
    let scalar: Vec<anyhow::Result<FullRun>> = cases
        .iter()
        .map(|(_, c)| full::simulate(c, false))
        .collect();
    // The set exercises what it claims to.
    let kinds_where = |f: &dyn Fn(&FullRun) -> bool| -> Vec<Kind> {
        cases
            .iter()
            .zip(&scalar)
            .filter(|(_, r)| r.as_ref().is_ok_and(f))
            .map(|((k, _), _)| *k)
            .collect()
    };
    let ok = kinds_where(&|r| r.status() == "ok");
    assert!(ok.len() >= 30, "{} complete runs", ok.len());
    let gait_diverged = kinds_where(&|r| !r.gait.metrics.ok());
    assert!(
        gait_diverged.contains(&Kind::GaitRunaway),
        "{gait_diverged:?}"
    );
    assert!(
        gait_diverged.contains(&Kind::GaitNonFinite),
        "{gait_diverged:?}"
    );
    let fit_failed =
        kinds_where(&|r| r.gait.metrics.ok() && !r.gait.metrics.fit_failures.is_empty());
    assert!(fit_failed.contains(&Kind::FitFails), "{fit_failed:?}");
    let bws_diverged =
        kinds_where(&|r| r.gait.metrics.ok() && r.bws.metrics.status == Status::Diverged);
    assert!(
        bws_diverged.contains(&Kind::BwsDiverges),
        "{bws_diverged:?}"
    );
    let halted = kinds_where(&|r| {
        r.bws.metrics.status == Status::Stopped
            && !r.bws.metrics.estops.is_empty()
            && r.bws.metrics.stopped_at.is_some_and(|t| t > 0.0)
    });
    assert!(halted.contains(&Kind::EStop), "{halted:?}");
    let errors: Vec<Kind> = cases
        .iter()
        .zip(&scalar)
        .filter(|(_, r)| r.is_err())
        .map(|((k, _), _)| *k)
        .collect();
    assert_eq!(errors, vec![Kind::BadInput]);
    // BWS lanes that share a step count on different pretensions (and so different motions).
    let runs: Vec<(&Config, &FullRun)> = cases
        .iter()
        .zip(&scalar)
        .filter_map(|((_, c), r)| Some((c, r.as_ref().ok()?)))
        .collect();
    let steps = |c: &Config, r: &FullRun| {
        let d = c.bws.scenario.pretension + r.coupling.motion.end();
        (
            (d / c.bws.control.plant_step).round() as usize,
            c.bws.control.rate.to_bits(),
        )
    };
    assert!(
        runs.iter().any(|(a, ra)| runs.iter().any(|(b, rb)| {
            steps(a, ra) == steps(b, rb) && a.bws.scenario.pretension != b.bws.scenario.pretension
        })),
        "no two runs share a step count on different pretensions"
    );

    let want: Vec<String> = scalar.iter().map(fingerprint).collect();
    let refs: Vec<&Config> = cases.iter().map(|(_, c)| c).collect();
    for width in LANE_WIDTHS {
        let before = rehabtune::core::stream::utilisation();
        let got = full::simulate_batch(&refs, width);
        let after = rehabtune::core::stream::utilisation();
        // Streaming lanes: every lane of the gait's and the BWS's lockstep is refilled many
        // times (runs of mixed lengths, early ends), and the lanes did work for most of their
        // steps.
        let (run, busy) = (after.0 - before.0, after.1 - before.1);
        assert!(run > 0, "the lanes ran");
        assert!(
            busy as f64 >= 0.85 * run as f64,
            "lane utilisation {busy}/{run} at width {width}"
        );
        assert_eq!(got.len(), refs.len());
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert_eq!(
                &fingerprint(g),
                w,
                "configuration {i} ({:?}) at width {width}",
                cases[i].0
            );
            if let Ok(g) = g {
                assert!(
                    g.gait.timeseries.is_none() && g.series.is_none() && g.bws.series.is_none()
                );
            }
        }
    }
}

/// A batch of one configuration repeated runs its BWS lanes on equal motions (the shared path
/// of the lockstep, the motion computed once); each lane is the scalar run.
#[test]
fn copies_of_one_configuration_equal_the_scalar_run() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let c = config(&mut rng, Kind::Plain);
    let want = fingerprint(&full::simulate(&c, false));
    for width in LANE_WIDTHS {
        let got = full::simulate_batch(&[&c; 3], width);
        assert_eq!(got.len(), 3);
        for g in &got {
            assert_eq!(fingerprint(g), want, "width {width}");
        }
        assert!(full::simulate_batch(&[], width).is_empty());
    }
}

/// Two lanes on the same plant step count after different pretensions (0.3 s + a 3.2 s gait,
/// 0.5 s + 3.0 s): one lockstep whose motions are sampled lane by lane; each lane is its
/// scalar run.
#[test]
fn lanes_after_different_pretensions_equal_the_scalar_runs() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let mut a = config(&mut rng, Kind::Plain);
    let mut b = a.clone();
    (a.gait.duration, a.bws.scenario.pretension) = (3.2, 0.3);
    (b.gait.duration, b.bws.scenario.pretension) = (3.0, 0.5);
    b.gait.waveform.gains.hip.k_s *= 0.5;
    let want = [&a, &b].map(|c| fingerprint(&full::simulate(c, false)));
    for width in LANE_WIDTHS {
        let got = full::simulate_batch(&[&a, &b, &a], width);
        assert_eq!(got.len(), 3);
        assert_eq!(fingerprint(&got[0]), want[0], "width {width}");
        assert_eq!(fingerprint(&got[1]), want[1], "width {width}");
        assert_eq!(fingerprint(&got[2]), want[0], "width {width}");
    }
}

/// The tuning engine's `full` system runs a batch through the lanes: its metrics equal
/// `System::run` of each configuration, at every width.
#[test]
fn the_full_system_runs_batches_in_lanes() {
    let system = rehabtune::tune::system_by_name("full").unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let configs: Vec<Config> = [
        Kind::Plain,
        Kind::EStop,
        Kind::Plain,
        Kind::BadInput,
        Kind::GaitRunaway,
    ]
    .iter()
    .map(|&k| config(&mut rng, k))
    .collect();
    let refs: Vec<&Config> = configs.iter().collect();
    let text = |r: anyhow::Result<serde_json::Value>| match r {
        Ok(m) => m.to_string(),
        Err(e) => format!("error: {e:#}"),
    };
    let one: Vec<String> = refs.iter().map(|c| text(system.run(c))).collect();
    assert!(one[3].starts_with("error"));
    for width in LANE_WIDTHS {
        let batch: Vec<String> = system
            .run_batch(&refs, width)
            .into_iter()
            .map(text)
            .collect();
        assert_eq!(batch, one, "width {width}");
    }
}
