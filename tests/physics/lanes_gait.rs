//! The gait batch (`gait::simulate_batch`) at every lane width equals the scalar run
//! (`gait::simulate`) bit for bit: 64 seeded random configurations over the waveform and period
//! gains, the impedances and the leg/patient, with lanes that diverge (a runaway, a non-finite
//! state), lanes whose constrained refit fails mid-run, and one that cannot be built, mixed
//! with lanes that complete, on several time grids (so groups, padding and lanes that end
//! early all occur).

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use rehabtune::core::LANE_WIDTHS;
use rehabtune::gait::config::{
    AccelerationSource, DesiredSource, FitMethod, PhaseSource, WaveformGains,
};
use rehabtune::gait::{self, Condition, GaitConfig, GaitRun};

/// What a configuration is made to do, besides varying its gains and patient.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    Plain,
    /// The robot's stiffness is far beyond RK4's stability at dt: the angles run away.
    Runaway,
    /// A patient of (almost) no mass: the leg's inertia is singular, the state non-finite.
    NonFinite,
    /// The constrained fit's speed limit and trust region cannot be met once the rhythm speeds up.
    FitFails,
    /// A constrained fit with a range-of-motion limit that holds.
    Constrained,
    /// A desired trajectory CSV that does not exist: the model cannot be built.
    BadInput,
}

fn config(rng: &mut Xoshiro256PlusPlus, kind: Kind) -> GaitConfig {
    let condition = [Condition::One, Condition::Two, Condition::Three][rng.random_range(0..3)];
    let mut c = condition.config();
    // Three time grids: two durations at 1 ms and one at 2 ms.
    let (duration, dt) = [(8.0, 1e-3), (10.0, 1e-3), (9.0, 2e-3)][rng.random_range(0..3)];
    c.duration = duration;
    c.dt = dt;
    c.initial_period = rng.random_range(1.5..2.5);
    let gains = |rng: &mut Xoshiro256PlusPlus| WaveformGains {
        k_s: rng.random_range(0.05..1.0),
        k_v: rng.random_range(0.05..1.0),
        k_a: rng.random_range(0.05..1.0),
    };
    c.waveform.gains.hip = gains(rng);
    c.waveform.gains.knee = gains(rng);
    c.waveform.error_threshold = if rng.random_bool(0.3) {
        rng.random_range(0.0..0.02)
    } else {
        0.0
    };
    if rng.random_bool(0.3) {
        c.waveform.acceleration = AccelerationSource::Differentiated;
    }
    c.period.k_p = rng.random_range(0.0..6.0);
    c.period.k_i = rng.random_range(0.0..3.0);
    c.period.n_win = [1, 2, 4][rng.random_range(0..3)];
    c.period.source =
        [PhaseSource::Hip, PhaseSource::Knee, PhaseSource::Both][rng.random_range(0..3)];
    c.leg.body_mass = rng.random_range(50.0..100.0);
    c.leg.body_height = rng.random_range(1.5..1.95);
    c.leg.friction.hip = rng.random_range(0.0..2.0);
    c.leg.friction.knee = rng.random_range(0.0..2.0);
    c.leg.inertia_feedforward = rng.random_bool(0.3);
    let scale = |rng: &mut Xoshiro256PlusPlus| rng.random_range(0.5..1.5);
    c.robot.hip.stiffness *= scale(rng);
    c.robot.hip.damping *= scale(rng);
    c.robot.knee.stiffness *= scale(rng);
    c.robot.knee.damping *= scale(rng);
    c.human.hip.stiffness *= scale(rng);
    c.human.hip.damping *= scale(rng);
    c.human.knee.stiffness *= scale(rng);
    c.human.knee.damping *= scale(rng);
    if rng.random_bool(0.15) {
        c.spasm.enabled = true;
        c.spasm.cycles = vec![2, 3];
        c.spasm.knee_flexion_deg = rng.random_range(10.0..30.0);
    }
    c.fit.method = if rng.random_bool(0.2) {
        FitMethod::LeastSquares
    } else {
        FitMethod::Eq8
    };
    if rng.random_bool(0.05) {
        c.oscillator.exact_forcing = true;
    }
    match kind {
        Kind::Plain => {}
        Kind::Runaway => c.robot.knee.stiffness = rng.random_range(1e7..1e8),
        Kind::NonFinite => {
            c.leg.body_mass = 1e-300;
            c.leg.exo_thigh_mass = 0.0;
            c.leg.exo_shank_mass = 0.0;
        }
        Kind::FitFails => {
            c.fit.method = FitMethod::Constrained;
            c.period.enabled = true;
            c.period.k_p = 2.5;
            c.period.k_i = 1.1;
            c.initial_period = 2.5;
            c.constraints.limits.knee.v_max = 2.0;
            c.constraints.limits.knee.trust_region = 1e-3;
        }
        Kind::Constrained => {
            c.fit.method = FitMethod::Constrained;
            c.constraints.limits.knee.y_max = 1.0;
        }
        Kind::BadInput => {
            c.desired.source = DesiredSource::Csv;
            c.desired.csv = "/nonexistent/lanes_gait/desired.csv".into();
        }
    }
    c
}

fn configs() -> Vec<(Kind, GaitConfig)> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x1a9e_0011);
    (0..64)
        .map(|i| {
            let kind = match i % 16 {
                3 | 11 => Kind::Runaway,
                6 => Kind::NonFinite,
                9 | 14 => Kind::FitFails,
                12 => Kind::Constrained,
                15 if i == 15 => Kind::BadInput,
                _ => Kind::Plain,
            };
            let mut c = config(&mut rng, kind);
            // Lanes whose forcing is not on the batch's common table grid.
            if i % 16 == 1 {
                c.oscillator.exact_forcing = true;
            }
            if i % 8 == 5 {
                c.oscillator.kernels = 80;
            }
            (kind, c)
        })
        .collect()
}

/// Everything a run reports, exactly: the metrics JSON (per-window and per-cycle tables, the
/// fit-failure events, the status), the final weights and the weights after every cycle.
fn fingerprint(r: &anyhow::Result<GaitRun>) -> String {
    match r {
        Ok(run) => {
            let bits = |w: &[f64]| w.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            let history: Vec<_> = run
                .weight_history
                .iter()
                .map(|[h, k]| (bits(h), bits(k)))
                .collect();
            format!(
                "{}\n{:?}\n{:?}\n{:?}",
                serde_json::to_string(&run.metrics).unwrap(),
                bits(&run.weights[0]),
                bits(&run.weights[1]),
                history
            )
        }
        Err(e) => format!("error: {e:#}"),
    }
}

#[test]
fn batches_at_every_width_equal_the_scalar_runs() {
    let cases = configs();
    let scalar: Vec<_> = cases
        .iter()
        .map(|(_, c)| gait::simulate(c, false))
        .collect();
    // The set exercises what it claims to: lanes that complete, diverge both ways, have failed
    // refits mid-run, and a configuration that cannot be built.
    let kinds_where = |f: &dyn Fn(&anyhow::Result<GaitRun>) -> bool| -> Vec<Kind> {
        cases
            .iter()
            .zip(&scalar)
            .filter(|(_, r)| f(r))
            .map(|((k, _), _)| *k)
            .collect()
    };
    let ok = kinds_where(&|r| r.as_ref().is_ok_and(|r| r.metrics.ok()));
    let diverged = kinds_where(&|r| r.as_ref().is_ok_and(|r| !r.metrics.ok()));
    let fit_failed = kinds_where(&|r| {
        r.as_ref()
            .is_ok_and(|r| r.metrics.ok() && !r.metrics.fit_failures.is_empty())
    });
    assert!(ok.len() >= 40, "{} complete runs", ok.len());
    assert!(diverged.contains(&Kind::Runaway), "{diverged:?}");
    assert!(diverged.contains(&Kind::NonFinite), "{diverged:?}");
    assert!(fit_failed.contains(&Kind::FitFails), "{fit_failed:?}");
    assert!(ok.contains(&Kind::Constrained), "{ok:?}");
    assert_eq!(kinds_where(&|r| r.is_err()), vec![Kind::BadInput]);
    // The failed refits happen mid-run, after cycles whose refit succeeded.
    let mid_run = scalar.iter().filter_map(|r| r.as_ref().ok()).any(|r| {
        r.metrics
            .fit_failures
            .first()
            .is_some_and(|(cycle, _)| *cycle >= 2)
    });
    assert!(mid_run, "no refit failed after a successful one");
    // The two kinds of divergence: a runaway stop (finite) and a non-finite state.
    let diverged_at: Vec<f64> = scalar
        .iter()
        .filter_map(|r| r.as_ref().ok()?.metrics.diverged_at)
        .collect();
    assert!(diverged_at.iter().any(|&t| t <= 2e-3), "{diverged_at:?}");

    let want: Vec<String> = scalar.iter().map(fingerprint).collect();
    let refs: Vec<&GaitConfig> = cases.iter().map(|(_, c)| c).collect();
    for width in LANE_WIDTHS {
        let got = gait::simulate_batch(&refs, width);
        assert_eq!(got.len(), refs.len());
        for (i, (g, w)) in got.iter().map(fingerprint).zip(&want).enumerate() {
            assert_eq!(
                &g, w,
                "configuration {i} ({:?}) at width {width}",
                cases[i].0
            );
        }
    }
}

/// A batch whose lanes all fail to build, and an empty batch.
#[test]
fn degenerate_batches() {
    let mut bad = Condition::One.config();
    bad.desired.source = DesiredSource::Csv;
    bad.desired.csv = "/nonexistent/lanes_gait/desired.csv".into();
    for width in LANE_WIDTHS {
        let r = gait::simulate_batch(&[&bad, &bad], width);
        assert!(r.len() == 2 && r.iter().all(|r| r.is_err()));
        assert!(gait::simulate_batch(&[], width).is_empty());
    }
}

/// The tuning engine's `gait` system runs a batch through the lanes: its metrics equal
/// `System::run` of each configuration, at every width.
#[test]
fn the_gait_system_runs_batches_in_lanes() {
    let system = rehabtune::tune::system_by_name("gait").unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
    let configs: Vec<rehabtune::Config> = [
        Kind::Plain,
        Kind::Runaway,
        Kind::Plain,
        Kind::BadInput,
        Kind::Plain,
    ]
    .iter()
    .map(|&k| rehabtune::Config {
        gait: config(&mut rng, k),
        ..Default::default()
    })
    .collect();
    let refs: Vec<&rehabtune::Config> = configs.iter().collect();
    let one: Vec<String> = refs
        .iter()
        .map(|c| match system.run(c) {
            Ok(m) => m.to_string(),
            Err(e) => format!("error: {e:#}"),
        })
        .collect();
    for width in LANE_WIDTHS {
        let got: Vec<String> = system
            .run_batch(&refs, width)
            .into_iter()
            .map(|r| match r {
                Ok(m) => m.to_string(),
                Err(e) => format!("error: {e:#}"),
            })
            .collect();
        assert_eq!(got, one, "width {width}");
    }
    assert!(one[1].contains("diverged") && one[3].starts_with("error"));
}

/// Lanes that share the desired signal and a spasm (evaluated once for the batch), with
/// different gains and patients, equal their scalar runs.
#[test]
fn lanes_sharing_the_desired_signal_and_a_spasm() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
    let cases: Vec<GaitConfig> = (0..5)
        .map(|_| {
            let mut c = config(&mut rng, Kind::Plain);
            (c.duration, c.dt) = (10.0, 1e-3);
            c.spasm.enabled = true;
            c.spasm.cycles = vec![2, 3];
            c.spasm.knee_flexion_deg = 20.0;
            c
        })
        .collect();
    let refs: Vec<&GaitConfig> = cases.iter().collect();
    let want: Vec<String> = cases
        .iter()
        .map(|c| fingerprint(&gait::simulate(c, false)))
        .collect();
    for width in LANE_WIDTHS {
        let got: Vec<String> = gait::simulate_batch(&refs, width)
            .iter()
            .map(fingerprint)
            .collect();
        assert_eq!(got, want, "width {width}");
    }
}

/// Streaming lanes: 64 seeded configurations on one time grid (one lockstep queue) of mixed
/// durations (2–12 s), spasms, fits and early ends (runaways, non-finite states, failed refits,
/// a model that cannot be built) run through lockstep of 2, 4 and 8 lanes in which every lane is
/// refilled many times (each time a run ends, the next one of the queue starts in it with its
/// own time): each result equals its one-lane run bit for bit, and the lanes did work for most
/// of their steps (they would idle for much of them if a lane waited for the longest of its
/// batch).
#[test]
fn refilled_lanes_of_mixed_durations_and_early_ends_equal_the_scalar_runs() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0x5eed_2024);
    let cases: Vec<(Kind, GaitConfig)> = (0..64)
        .map(|i| {
            let kind = match i % 11 {
                2 | 7 => Kind::Runaway,
                4 => Kind::NonFinite,
                5 => Kind::FitFails,
                9 => Kind::Constrained,
                10 if i == 10 => Kind::BadInput,
                _ => Kind::Plain,
            };
            let mut c = config(&mut rng, kind);
            c.dt = 1e-3;
            c.duration = rng.random_range(2.0..12.0_f64).round();
            (kind, c)
        })
        .collect();
    let scalar: Vec<_> = cases
        .iter()
        .map(|(_, c)| gait::simulate(c, false))
        .collect();
    let ends: std::collections::BTreeSet<u64> = scalar
        .iter()
        .filter_map(|r| {
            Some(
                r.as_ref()
                    .ok()?
                    .metrics
                    .diverged_at
                    .unwrap_or(0.0)
                    .to_bits(),
            )
        })
        .collect();
    assert!(
        ends.len() > 3,
        "early ends at {} distinct times",
        ends.len()
    );
    assert!(scalar.iter().any(|r| r.is_err()));
    let want: Vec<String> = scalar.iter().map(fingerprint).collect();
    let refs: Vec<&GaitConfig> = cases.iter().map(|(_, c)| c).collect();
    for width in [2, 4, 8] {
        let before = rehabtune::core::stream::utilisation();
        let got = gait::simulate_batch(&refs, width);
        let after = rehabtune::core::stream::utilisation();
        for (i, (g, w)) in got.iter().map(fingerprint).zip(&want).enumerate() {
            assert_eq!(
                &g, w,
                "configuration {i} ({:?}) at width {width}",
                cases[i].0
            );
        }
        let (run, busy) = (after.0 - before.0, after.1 - before.1);
        assert!(run > 0, "the lanes ran");
        assert!(
            busy as f64 >= 0.9 * run as f64,
            "lane utilisation {busy}/{run} at width {width}"
        );
    }
}
