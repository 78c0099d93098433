//! The closed loop of [G]: oscillator → impedance-controlled human–robot leg → once-per-cycle
//! waveform adaptation (G9–G11) and once-per-window period adaptation (G12–G15), integrated by
//! the fixed-step RK4 core with both adaptations as events between steps.
//!
//! State x = [φ, y_hip, z_hip, y_knee, z_knee, q1, q2, q̇1, q̇2].
//!
//! The loop is here; the model and its fit are in `model`, the desired signal in `desired`,
//! the spasm in `spasm`, and the samples the waveform adaptation reads in
//! [`super::cycle_samples`].

mod desired;
mod model;
mod spasm;

use std::cell::Cell;
use std::f64::consts::TAU;

use crate::core::{self, HybridSystem, Outcome, State, StepControl};

use super::adaptation::{phase_deviation, PeriodAdaptation, WaveformAdaptation};
use super::config::{GaitConfig, PhaseSource};
use super::cycle_samples::CycleSamples;
use super::leg::Trig;
use super::metrics::{GaitMetrics, WindowAccumulator};
use super::oscillator::{oscillator_rhs, ForcingTable};
use desired::DesiredSignal;
pub use model::GaitModel;

const N: usize = 9;

/// Everything of one step that is not state: the signals the adaptation and the output need.
#[derive(Debug, Clone, Copy, Default)]
pub struct Signals {
    /// Desired y_d, rad, per joint.
    pub y_d: [f64; 2],
    /// Desired ẏ_d, rad/s.
    pub yd_d: [f64; 2],
    /// Reference velocity ẏ_r = Ω z, rad/s.
    pub yd_r: [f64; 2],
    /// Reference acceleration ÿ_r = Ω ż, rad/s².
    pub ydd_r: [f64; 2],
    /// Joint acceleration q̈, rad/s².
    pub qdd: [f64; 2],
    /// Robot torque τ_r, N·m.
    pub tau_r: [f64; 2],
    /// Human torque τ_h, N·m.
    pub tau_h: [f64; 2],
}

/// A recorded time series, one row per step (t = 0 included).
#[derive(Debug, Clone, Default)]
pub struct TimeSeries {
    /// s.
    pub t: Vec<f64>,
    /// Oscillator phase φ, rad (unwrapped).
    pub phi: Vec<f64>,
    /// Ω, rad/s.
    pub omega: Vec<f64>,
    /// Phase deviation Δs of the period adaptation's source, rad.
    pub delta_s: Vec<f64>,
    /// Per joint [hip, knee]: desired, reference, angle, velocity, robot and human torque.
    pub joints: [JointSeries; 2],
}

/// One joint's columns.
#[derive(Debug, Clone, Default)]
pub struct JointSeries {
    /// y_d, rad.
    pub y_d: Vec<f64>,
    /// y_r, rad.
    pub y_r: Vec<f64>,
    /// q, rad.
    pub q: Vec<f64>,
    /// q̇, rad/s.
    pub qd: Vec<f64>,
    /// τ_r, N·m.
    pub tau_r: Vec<f64>,
    /// τ_h, N·m.
    pub tau_h: Vec<f64>,
}

/// The result of one gait run.
#[derive(Debug, Clone)]
pub struct GaitRun {
    /// Per-window and per-cycle metrics.
    pub metrics: GaitMetrics,
    /// Time series, when recorded.
    pub timeseries: Option<TimeSeries>,
    /// Final weights [hip, knee].
    pub weights: [Vec<f64>; 2],
    /// The weights after every waveform adaptation, in cycle order.
    pub weight_history: Vec<[Vec<f64>; 2]>,
}

impl GaitRun {
    /// The metrics as the `metrics.json` object.
    pub fn metrics_json(&self) -> serde_json::Value {
        self.metrics.to_json()
    }
}

/// Append the sample of state `x` to the cycle's samples: per joint the reference (y, y′ = z,
/// y″ = ż/Ω) and the actual (q, q̇, q̈).
fn push_sample(samples: &mut CycleSamples, x: &State<N>, omega: f64, s: &Signals, zdot: [f64; 2]) {
    let joint = |j: usize| {
        (
            [x[1 + 2 * j], x[2 + 2 * j], zdot[j] / omega],
            [x[5 + j], x[7 + j], s.qdd[j]],
        )
    };
    let (hip, knee) = (joint(0), joint(1));
    samples.push(x[0], omega, [hip.0, knee.0], [hip.1, knee.1]);
}

/// The running simulation: model plus discrete state.
struct GaitSim<'m> {
    model: &'m GaitModel,
    table: ForcingTable,
    weights: [Vec<f64>; 2],
    omega: f64,
    omega_max: f64,
    waveform: WaveformAdaptation,
    period: PeriodAdaptation,
    samples: CycleSamples,
    /// Reference cycles completed.
    cycles_done: usize,
    ref_cycle_start: Vec<f64>,
    windows: WindowAccumulator,
    step: usize,
    dt: f64,
    series: Option<TimeSeries>,
    diverged: bool,
    fit_failures: Vec<(usize, String)>,
    desired: DesiredSignal,
    weight_history: Vec<[Vec<f64>; 2]>,
    /// (t, x, ẋ) of the last evaluation in `after_step`.
    cache: Cell<Option<(f64, State<N>, State<N>)>>,
}

impl GaitSim<'_> {
    /// Right-hand side and the step's signals at (t, x).
    #[inline]
    fn eval(&self, t: f64, x: &State<N>) -> (State<N>, Signals, [f64; 2]) {
        let m = self.model;
        let omega = self.omega;
        let osc = &m.cfg.oscillator;
        let f = if osc.exact_forcing {
            [
                m.kernels.forcing_exact(&self.weights[0], x[0]),
                m.kernels.forcing_exact(&self.weights[1], x[0]),
            ]
        } else {
            self.table.eval(x[0])
        };
        let mut s = Signals::default();
        let mut dx = State::<N>::zeros();
        dx[0] = omega;
        let mut zdot = [0.0; 2];
        let q = [x[5], x[6]];
        let qd = [x[7], x[8]];
        let mut y_r = [0.0; 2];
        for j in 0..2 {
            let (y, z) = (x[1 + 2 * j], x[2 + 2 * j]);
            let (ydot, zd) = oscillator_rhs(osc, omega, y, z, f[j]);
            dx[1 + 2 * j] = ydot;
            dx[2 + 2 * j] = zd;
            zdot[j] = zd;
            y_r[j] = y;
            s.yd_r[j] = ydot;
            s.ydd_r[j] = omega * zd;
        }
        (s.y_d, s.yd_d) = self.desired.eval(t);
        let mut k_h = m.k_h;
        if let Some(sp) = &m.spasm {
            if let Some((dy, dyd)) = sp.offset(t) {
                s.y_d[1] += dy;
                s.yd_d[1] += dyd;
                k_h[1] *= sp.stiffness_scale;
            }
        }
        let trig = Trig::new(q);
        let h = m.leg.bias_trig(trig, qd);
        let cq2 = trig.c2;
        let ff = if m.cfg.leg.inertia_feedforward {
            m.leg.mass_times(cq2, s.ydd_r)
        } else {
            [0.0; 2]
        };
        let mut rhs = [0.0; 2];
        for j in 0..2 {
            // [G] eqs. (18)–(19): impedance + Coriolis/gravity compensation (+ optional M ÿ_r)
            s.tau_r[j] = m.k_r[j] * (y_r[j] - q[j]) + m.b_r[j] * (s.yd_r[j] - qd[j]) + h[j] + ff[j];
            // [G] eq. (17): the human as a spring–damper toward y_d
            s.tau_h[j] = k_h[j] * (s.y_d[j] - q[j]) + m.b_h[j] * (s.yd_d[j] - qd[j]);
            rhs[j] = s.tau_r[j] + s.tau_h[j] - h[j] - m.leg.friction[j] * qd[j];
        }
        // [G] eq. (16)
        s.qdd = m.leg.solve(cq2, rhs);
        dx[5] = qd[0];
        dx[6] = qd[1];
        dx[7] = s.qdd[0];
        dx[8] = s.qdd[1];
        (dx, s, zdot)
    }

    fn record(&mut self, t: f64, x: &State<N>, s: &Signals, delta_s: f64) {
        let Some(ts) = self.series.as_mut() else {
            return;
        };
        ts.t.push(t);
        ts.phi.push(x[0]);
        ts.omega.push(self.omega);
        ts.delta_s.push(delta_s);
        for j in 0..2 {
            let c = &mut ts.joints[j];
            c.y_d.push(s.y_d[j]);
            c.y_r.push(x[1 + 2 * j]);
            c.q.push(x[5 + j]);
            c.qd.push(x[7 + j]);
            c.tau_r.push(s.tau_r[j]);
            c.tau_h.push(s.tau_h[j]);
        }
    }

    fn delta_s(&self, x: &State<N>, s: &Signals) -> f64 {
        let ds = |j: usize| phase_deviation(x[1 + 2 * j], s.yd_r[j], x[5 + j], x[7 + j]);
        match self.model.cfg.period.source {
            PhaseSource::Hip => ds(0),
            PhaseSource::Knee => ds(1),
            PhaseSource::Both => ds(0) + ds(1),
        }
    }

    /// The waveform adaptation at the end of a reference cycle.
    fn end_cycle(&mut self) {
        if !self.model.cfg.waveform.enabled {
            return;
        }
        let mut new = [Vec::new(), Vec::new()];
        for (j, slot) in new.iter_mut().enumerate() {
            let adapted = self.waveform.adapt(j, &self.samples, self.dt);
            let w = self.model.fit(
                j,
                &self.samples.phi,
                &adapted[0],
                &adapted[1],
                &adapted[2],
                self.omega,
                Some(&self.weights[j]),
            );
            match w {
                Ok(w) => *slot = w,
                Err(e) => {
                    self.fit_failures.push((self.cycles_done, e.to_string()));
                    *slot = self.weights[j].clone();
                }
            }
        }
        self.weights = new;
        self.table.set_weights([&self.weights[0], &self.weights[1]]);
        self.weight_history.push(self.weights.clone());
    }
}

impl HybridSystem<N> for GaitSim<'_> {
    /// The gait loop is autonomous between steps.
    type Input = ();

    #[inline]
    fn input(&self, _t: f64) {}

    #[inline]
    fn derivative(&self, t: f64, x: &State<N>, _u: &()) -> State<N> {
        // The first RK4 stage of a step is evaluated at the point `after_step` just evaluated.
        if let Some((tc, xc, dx)) = self.cache.get() {
            if tc == t && xc == *x {
                return dx;
            }
        }
        self.eval(t, x).0
    }

    fn after_step(
        &mut self,
        _t0: f64,
        x0: &State<N>,
        t1: f64,
        x1: &mut State<N>,
        _u1: &(),
    ) -> StepControl {
        self.step += 1;
        let (mut dx, mut s, mut zdot) = self.eval(t1, x1);
        let delta_s = self.delta_s(x1, &s);
        self.period.accumulate(delta_s, self.dt);
        self.windows.add(self.step, [x1[1], x1[3]], s.y_d);
        let mut changed = false;
        // Reference cycle end: φ crossed 2π k.
        if let Some(k) = core::multiple_crossed(x0[0], x1[0], TAU) {
            let tc = core::crossing_time(t1 - self.dt, t1, x0[0], x1[0], k as f64 * TAU);
            self.ref_cycle_start.push(tc);
            self.cycles_done = k as usize;
            self.end_cycle();
            self.samples.clear();
            changed = true;
        }
        // Period window end: φ crossed a multiple of 2π/n_win. [G] eqs. (13)–(15)
        if self.model.cfg.period.enabled {
            let spacing = TAU / self.model.cfg.period.n_win as f64;
            if core::multiple_crossed(x0[0], x1[0], spacing).is_some() {
                let o = self.period.update(self.omega);
                self.omega = o.max(self.model.cfg.oscillator.omega_min);
                changed = true;
            }
        }
        if changed {
            (dx, s, zdot) = self.eval(t1, x1);
        }
        self.cache.set(Some((t1, *x1, dx)));
        push_sample(&mut self.samples, x1, self.omega, &s, zdot);
        self.record(t1, x1, &s, delta_s);
        // A runaway is a divergence: angles beyond a full turn, or Ω beyond the step's resolution.
        let runaway = (1..N - 2).any(|i| x1[i].abs() > 4.0 * TAU) || self.omega > self.omega_max;
        if runaway {
            self.diverged = true;
            return StepControl::Stop;
        }
        StepControl::Continue
    }
}

/// Simulate one run of the gait system. Fails on input that cannot be simulated: a desired
/// trajectory CSV that cannot be read, or limits that no reference can meet (a [`ConfigError`]).
///
/// [`ConfigError`]: crate::config::ConfigError
pub fn simulate(cfg: &GaitConfig, record: bool) -> anyhow::Result<GaitRun> {
    let model = GaitModel::new(cfg)?;
    simulate_model(&model, record)
}

/// The weights of the initial references. An infeasible constrained fit here is a configuration
/// error: no reference meets the limits.
pub fn initial_weights(model: &GaitModel, omega: f64) -> anyhow::Result<[Vec<f64>; 2]> {
    let mut out = [Vec::new(), Vec::new()];
    for (j, slot) in out.iter_mut().enumerate() {
        *slot = model
            .fit_fourier(j, &model.initial[j], omega)
            .map_err(|e| crate::config::ConfigError::Invalid {
                origin: crate::config::Origin::Default,
                key: format!("gait.constraints.limits.{}", super::config::JOINTS[j]),
                message: format!("the initial reference cannot be fitted: {e}"),
            })?;
    }
    Ok(out)
}

/// Simulate with a prebuilt model.
pub fn simulate_model(model: &GaitModel, record: bool) -> anyhow::Result<GaitRun> {
    let cfg = &model.cfg;
    let omega0 = TAU / cfg.initial_period;
    let fit_failures = Vec::new();
    let weights = initial_weights(model, omega0)?;
    let mut table = ForcingTable::new(model.kernels.clone());
    table.set_weights([&weights[0], &weights[1]]);
    let n_steps = (cfg.duration / cfg.dt).round() as usize;
    let mut sim = GaitSim {
        model,
        table,
        weights,
        omega: omega0,
        omega_max: TAU / (10.0 * cfg.dt),
        waveform: WaveformAdaptation::new(&cfg.waveform, &cfg.oscillator),
        period: PeriodAdaptation::new(cfg.period.k_p, cfg.period.k_i),
        samples: CycleSamples::default(),
        cycles_done: 0,
        ref_cycle_start: vec![0.0],
        windows: WindowAccumulator::new(cfg.dt, cfg.desired_period),
        step: 0,
        dt: cfg.dt,
        series: record.then(TimeSeries::default),
        diverged: false,
        fit_failures,
        desired: DesiredSignal::new(&model.desired, cfg.desired_period, cfg.dt),
        cache: Cell::new(None),
        weight_history: Vec::new(),
    };
    // Start on the trajectory: oscillator at (y_r(0), y_r′(0)), leg at (y_r(0), ẏ_r(0)).
    let mut x0 = State::<N>::zeros();
    for j in 0..2 {
        let [y, yp, _] = model.initial[j].eval(0.0);
        x0[1 + 2 * j] = y;
        x0[2 + 2 * j] = yp;
        x0[5 + j] = y;
        x0[7 + j] = yp * omega0;
    }
    let (_, s, zdot) = sim.eval(0.0, &x0);
    let ds0 = sim.delta_s(&x0, &s);
    sim.windows.add(0, [x0[1], x0[3]], s.y_d);
    push_sample(&mut sim.samples, &x0, omega0, &s, zdot);
    sim.record(0.0, &x0, &s, ds0);
    let (outcome, _) = core::run(&mut sim, x0, 0.0, cfg.dt, n_steps);
    let diverged_at = match outcome {
        Outcome::Diverged { t } => Some(t),
        Outcome::Stopped { t } if sim.diverged => Some(t),
        _ => None,
    };
    let metrics = GaitMetrics::new(
        cfg,
        &sim.windows,
        &sim.ref_cycle_start,
        diverged_at,
        sim.fit_failures.clone(),
        sim.omega,
    );
    Ok(GaitRun {
        metrics,
        timeseries: sim.series,
        weights: sim.weights,
        weight_history: sim.weight_history,
    })
}
