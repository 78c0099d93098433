//! Properties of the gait model's parts: the oscillator and its fits, the leg's integration.

use std::f64::consts::TAU;

use rehabtune::core::{rk4_step, State};
use rehabtune::gait::config::{FitMethod, GaitConfig, LegConfig};
use rehabtune::gait::leg::Leg;
use rehabtune::gait::oscillator::free_run;
use rehabtune::gait::{simulate, Condition, GaitModel};

/// RRMSE of the oscillator's periodic output against the desired trajectory over cycle 5.
fn fit_rrmse(method: FitMethod) -> [f64; 2] {
    let mut cfg = GaitConfig::default();
    cfg.fit.method = method;
    let model = GaitModel::new(&cfg).unwrap();
    let omega = TAU / 2.0;
    let dt = 1e-3;
    [0, 1].map(|j| {
        let d = &model.desired[j];
        let w = model.fit_fourier(j, d, omega).unwrap();
        let [y0, yp0, _] = d.eval(0.0);
        let run = free_run(
            &cfg.oscillator,
            &model.kernels,
            &w,
            omega,
            (y0, yp0),
            dt,
            10_000,
        );
        let cycle = &run[8000..10_000]; // the 5th cycle
        let (mut se, mut lo, mut hi) = (0.0, f64::MAX, f64::MIN);
        for &(phi, y) in cycle {
            let yd = d.eval(phi)[0];
            se += (y - yd).powi(2);
            lo = lo.min(yd);
            hi = hi.max(yd);
        }
        (se / cycle.len() as f64).sqrt() / (hi - lo)
    })
}

#[test]
fn eq8_reproduces_the_desired_trajectory_within_0_003() {
    let r = fit_rrmse(FitMethod::Eq8);
    assert!(r[0] <= 0.003 && r[1] <= 0.003, "eq8 RRMSE {r:?}");
}

#[test]
fn least_squares_reproduces_the_desired_trajectory_within_1e_3() {
    let r = fit_rrmse(FitMethod::LeastSquares);
    assert!(r[0] <= 1e-3 && r[1] <= 1e-3, "least-squares RRMSE {r:?}");
}

/// y as a function of φ over the 6th cycle, sampled at `m` phases by linear interpolation.
fn shape(run: &[(f64, f64)], m: usize) -> Vec<f64> {
    (0..m)
        .map(|k| {
            let phi = 5.0 * TAU + k as f64 * TAU / m as f64;
            let i = run.partition_point(|p| p.0 < phi);
            let (a, b) = (run[i - 1], run[i]);
            a.1 + (b.1 - a.1) * (phi - a.0) / (b.0 - a.0)
        })
        .collect()
}

#[test]
fn steady_state_shape_is_independent_of_omega() {
    let cfg = GaitConfig::default();
    let model = GaitModel::new(&cfg).unwrap();
    let w = model.fit_fourier(0, &model.desired[0], 1.0).unwrap();
    let s = |period: f64| {
        let dt = 5e-4;
        let steps = (6.5 * period / dt) as usize;
        let run = free_run(
            &cfg.oscillator,
            &model.kernels,
            &w,
            TAU / period,
            (0.0, 0.0),
            dt,
            steps,
        );
        shape(&run, 500)
    };
    let (fast, slow) = (s(1.2), s(3.0));
    let diff = fast
        .iter()
        .zip(&slow)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    // Both are the same phase-domain orbit; what differs is RK4 and interpolation error.
    assert!(diff < 1e-5, "max shape difference {diff} rad");
}

#[test]
fn started_on_the_trajectory_there_is_no_transient() {
    let cfg = GaitConfig::default();
    let model = GaitModel::new(&cfg).unwrap();
    let d = &model.desired[1];
    let w = model.fit_fourier(1, d, 1.0).unwrap();
    let [y0, yp0, _] = d.eval(0.0);
    let dt = 1e-3;
    let on = free_run(
        &cfg.oscillator,
        &model.kernels,
        &w,
        TAU / 2.0,
        (y0, yp0),
        dt,
        12_000,
    );
    let off = free_run(
        &cfg.oscillator,
        &model.kernels,
        &w,
        TAU / 2.0,
        (0.0, 0.0),
        dt,
        12_000,
    );
    let first_vs_fifth = |r: &[(f64, f64)]| {
        (0..2000)
            .map(|i| (r[i].1 - r[i + 8000].1).abs())
            .fold(0.0, f64::max)
    };
    let range = 1.0; // knee range of motion ≈ 1 rad
    assert!(
        first_vs_fifth(&on) < 0.005 * range,
        "on-trajectory transient {}",
        first_vs_fifth(&on)
    );
    assert!(
        first_vs_fifth(&off) > 0.05 * range,
        "a start from zero should cost a bad cycle"
    );
}

#[test]
fn fast_forcing_gives_the_exact_trajectories_within_1e_6_rad() {
    let fast = Condition::Three.config();
    let mut exact = fast.clone();
    exact.oscillator.exact_forcing = true;
    let (a, b) = (
        simulate(&fast, true).unwrap(),
        simulate(&exact, true).unwrap(),
    );
    let (ta, tb) = (a.timeseries.unwrap(), b.timeseries.unwrap());
    assert_eq!(ta.t.len(), tb.t.len());
    let mut diff = 0.0f64;
    for j in 0..2 {
        for (x, y) in ta.joints[j].y_r.iter().zip(&tb.joints[j].y_r) {
            diff = diff.max((x - y).abs());
        }
    }
    assert!(diff <= 1e-6, "max |y_r fast − y_r exact| = {diff} rad");
}

/// The leg alone: unactuated, optionally with friction.
fn leg_run(leg: &Leg, dt: f64, t_end: f64) -> State<4> {
    let f = |_t: f64, x: &State<4>| {
        let qdd = leg.acceleration([x[0], x[1]], [x[2], x[3]], [0.0, 0.0]);
        State::<4>::new(x[2], x[3], qdd[0], qdd[1])
    };
    let mut x = State::<4>::new(0.6, 0.9, 0.0, -1.0);
    let n = (t_end / dt).round() as usize;
    for i in 0..n {
        x = rk4_step(f, i as f64 * dt, &x, dt);
    }
    x
}

#[test]
fn rk4_on_the_leg_converges_at_fourth_order() {
    let leg = Leg::new(&LegConfig::default());
    let (a, b, c) = (
        leg_run(&leg, 4e-3, 1.0),
        leg_run(&leg, 2e-3, 1.0),
        leg_run(&leg, 1e-3, 1.0),
    );
    // Richardson: (x_h − x_{h/2}) / (x_{h/2} − x_{h/4}) → 2⁴
    let ratio = (a - b).norm() / (b - c).norm();
    assert!(
        (13.0..19.0).contains(&ratio),
        "error ratio {ratio}, expected ≈ 16"
    );
}

#[test]
fn frictionless_unactuated_leg_conserves_energy() {
    let mut cfg = LegConfig::default();
    cfg.friction.hip = 0.0;
    cfg.friction.knee = 0.0;
    let leg = Leg::new(&cfg);
    let e0 = leg.energy([0.6, 0.9], [0.0, -1.0]);
    let x = leg_run(&leg, 1e-3, 5.0);
    let e1 = leg.energy([x[0], x[1]], [x[2], x[3]]);
    assert!(
        ((e1 - e0) / e0).abs() < 1e-8,
        "relative energy drift {}",
        (e1 - e0) / e0
    );
    // and friction dissipates
    let leg_b = Leg::new(&LegConfig::default());
    let xb = leg_run(&leg_b, 1e-3, 5.0);
    assert!(leg_b.energy([xb[0], xb[1]], [xb[2], xb[3]]) < 0.9 * e0);
}

#[test]
fn uniform_rods_follow_the_rod_formulas() {
    let cfg = LegConfig {
        segments: rehabtune::gait::config::SegmentModel::UniformRods,
        ..Default::default()
    };
    let leg = Leg::new(&cfg);
    for l in [leg.thigh, leg.shank] {
        assert!((l.lc - l.l / 2.0).abs() < 1e-12);
        assert!((l.i - l.m * l.l * l.l / 12.0).abs() < 1e-12);
    }
}

#[test]
fn desired_trajectory_from_the_normative_csv() {
    let mut cfg = Condition::One.config();
    cfg.desired.source = rehabtune::gait::config::DesiredSource::Csv;
    cfg.desired.csv = concat!(env!("CARGO_MANIFEST_DIR"), "/data/gait_normative.csv").into();
    let model = GaitModel::new(&cfg).unwrap();
    // docs/model.md §1.6: a 4th-order fit to the CSV has hip a0 ≈ 20°.
    let a0 = model.desired[0].a0.to_degrees();
    assert!((a0 - 20.0).abs() < 2.0, "hip a0 {a0}°");
    let run = simulate(&cfg, false).unwrap();
    assert!(run.metrics.ok());
    // the adaptation still converges toward the new desired trajectory
    let r = &run.metrics.rrmse_hip;
    assert!(r[r.len() - 1] < 0.5 * r[0], "hip RRMSE {r:?}");
}
