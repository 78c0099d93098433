//! The closed loop of [G]: oscillator → impedance-controlled human–robot leg → once-per-cycle
//! waveform adaptation (G9–G11) and once-per-window period adaptation (G12–G15), integrated by
//! the fixed-step RK4 core with both adaptations as events between steps.
//!
//! State x = [φ, y_hip, z_hip, y_knee, z_knee, q1, q2, q̇1, q̇2].
//!
//! The loop is written once over the lane type ([`crate::core::lanes`]) and run by
//! [`core::run_lanes`]: [`simulate`] is the one-lane instance; [`simulate_batch`] runs
//! configurations with one time step in lockstep, each for its own duration: the continuous dynamics and every step's
//! bookkeeping (the open RRMSE and period windows' sums, the test for a cycle's or window's
//! end, a runaway) in lane arithmetic, each lane's discrete events (the cycle-end refit, the
//! period update, the closing of a window) lane by lane, only at the steps where they occur.
//!
//! The loop is here; the model and its fit are in `model`, the desired signal in `desired`,
//! the spasm in `spasm`, and the samples the waveform adaptation reads in
//! [`super::cycle_samples`].

mod desired;
mod model;
mod spasm;

use std::f64::consts::TAU;

use crate::core::cap::{CapCheck, CappedAt};
use crate::core::{self, LaneState, LaneSystem, Mask, Outcome, Real};

use super::adaptation::{
    phase_deviation_lanes, PeriodAdaptation, PeriodWindows, WaveformAdaptation,
};
use super::cap::LaneCaps;
use super::config::{GaitConfig, PhaseSource};
use super::cycle_samples::{CycleSamples, SampleRow, PHI};
use super::fitting::Phases;
use super::leg::{LegDynamics, Trig};
use super::metrics::{GaitMetrics, OpenWindows, WindowAccumulator};
use super::oscillator::{ForcingTable, OscillatorConstants};
use desired::DesiredSignal;
pub use model::GaitModel;

const N: usize = 9;

/// Everything of one step that is not state: the signals the adaptation and the output need
/// (per lane in a batch).
#[derive(Debug, Clone, Copy)]
pub struct Signals<F: Real = f64> {
    /// Desired y_d, rad, per joint.
    pub y_d: [F; 2],
    /// Desired ẏ_d, rad/s.
    pub yd_d: [F; 2],
    /// Reference velocity ẏ_r = Ω z, rad/s.
    pub yd_r: [F; 2],
    /// Reference acceleration ÿ_r = Ω ż, rad/s².
    pub ydd_r: [F; 2],
    /// Joint acceleration q̈, rad/s².
    pub qdd: [F; 2],
    /// Robot torque τ_r, N·m.
    pub tau_r: [F; 2],
    /// Human torque τ_h, N·m.
    pub tau_h: [F; 2],
}

impl<F: Real> Default for Signals<F> {
    #[inline(always)]
    fn default() -> Self {
        let z = [F::splat(0.0); 2];
        Signals {
            y_d: z,
            yd_d: z,
            yd_r: z,
            ydd_r: z,
            qdd: z,
            tau_r: z,
            tau_h: z,
        }
    }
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

impl TimeSeries {
    /// Empty columns with room for `rows` rows (a run's steps + 1: no reallocation while
    /// recording).
    pub fn with_capacity(rows: usize) -> Self {
        let v = || Vec::with_capacity(rows);
        let joint = || JointSeries {
            y_d: v(),
            y_r: v(),
            q: v(),
            qd: v(),
            tau_r: v(),
            tau_h: v(),
        };
        TimeSeries {
            t: v(),
            phi: v(),
            omega: v(),
            delta_s: v(),
            joints: [joint(), joint()],
        }
    }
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
    /// Where the run was capped ([`crate::core::cap`]), if it was.
    pub capped: Option<CappedAt>,
}

impl GaitRun {
    /// The metrics as the `metrics.json` object.
    pub fn metrics_json(&self) -> serde_json::Value {
        let mut m = self.metrics.to_json();
        if let Some(c) = self.capped {
            crate::core::cap::mark_capped(&mut m, c);
        }
        m
    }
}

/// One lane's discrete state: its model, weights and forcing table, the adaptations' memory,
/// the cycle's samples, the metrics' closed windows and the events. Only the lane's own
/// events change it, and only while the lane runs; what every step adds (the open RRMSE and
/// period windows, the samples) is kept for all lanes in lane arithmetic by [`GaitSim`].
#[derive(Debug, Clone)]
struct Lane<'m> {
    model: &'m GaitModel,
    table: ForcingTable,
    weights: [Vec<f64>; 2],
    waveform: WaveformAdaptation,
    period: PeriodAdaptation,
    samples: CycleSamples,
    /// Reference cycles completed.
    cycles_done: usize,
    ref_cycle_start: Vec<f64>,
    windows: WindowAccumulator,
    series: Option<TimeSeries>,
    /// Stopped by a runaway (angles or Ω beyond bounds).
    diverged: bool,
    fit_failures: Vec<(usize, String)>,
    desired: DesiredSignal,
    weight_history: Vec<[Vec<f64>; 2]>,
    /// The initial state: oscillator at (y_r(0), y_r′(0)), leg at (y_r(0), ẏ_r(0)).
    x0: [f64; N],
}

impl<'m> Lane<'m> {
    /// The lane of `model` at t = 0, with the initial references fitted.
    fn new(model: &'m GaitModel, record: bool) -> anyhow::Result<Self> {
        let cfg = &model.cfg;
        let omega0 = TAU / cfg.initial_period;
        let weights = initial_weights(model, omega0)?;
        let mut table = ForcingTable::new(model.kernels.clone());
        table.set_weights([&weights[0], &weights[1]]);
        let mut x0 = [0.0; N];
        for j in 0..2 {
            let [y, yp, _] = model.initial[j].eval(0.0);
            x0[1 + 2 * j] = y;
            x0[2 + 2 * j] = yp;
            x0[5 + j] = y;
            x0[7 + j] = yp * omega0;
        }
        Ok(Lane {
            model,
            table,
            weights,
            waveform: WaveformAdaptation::new(&cfg.waveform, &cfg.oscillator),
            period: PeriodAdaptation::new(cfg.period.k_p, cfg.period.k_i),
            samples: CycleSamples::default(),
            cycles_done: 0,
            ref_cycle_start: vec![0.0],
            windows: WindowAccumulator::new(cfg.dt, cfg.desired_period),
            series: record.then(|| TimeSeries::with_capacity(steps(cfg) + 1)),
            diverged: false,
            fit_failures: Vec::new(),
            desired: DesiredSignal::new(&model.desired, cfg.desired_period, cfg.dt),
            weight_history: Vec::new(),
            x0,
        })
    }

    /// f(φ) of [hip, knee]: the table, or the exact kernel sum. [G] eq. (3).
    #[inline(always)]
    fn forcing(&self, phi: f64) -> [f64; 2] {
        if self.model.cfg.oscillator.exact_forcing {
            let k = &self.model.kernels;
            [
                k.forcing_exact(&self.weights[0], phi),
                k.forcing_exact(&self.weights[1], phi),
            ]
        } else {
            self.table.eval(phi)
        }
    }

    /// (y_d, ẏ_d) at t, the desired signal with the spasm's bulge of the knee, and the scale of
    /// the human knee's stiffness while the spasm acts.
    #[inline(always)]
    fn desired_at(&self, t: f64) -> ([f64; 2], [f64; 2], Option<f64>) {
        let (mut y_d, mut yd_d) = self.desired.eval(t);
        let mut stiffer = None;
        if let Some(sp) = &self.model.spasm {
            if let Some((dy, dyd)) = sp.offset(t) {
                y_d[1] += dy;
                yd_d[1] += dyd;
                stiffer = Some(sp.stiffness_scale);
            }
        }
        (y_d, yd_d, stiffer)
    }

    /// Does the lane see the same desired signal and spasm as `other`?
    fn same_desired(&self, other: &Lane) -> bool {
        let (a, b) = (&self.model.cfg, &other.model.cfg);
        self.model.desired == other.model.desired
            && a.desired_period.to_bits() == b.desired_period.to_bits()
            && a.spasm == b.spasm
    }

    /// The waveform adaptation at the end of a reference cycle, at Ω = `omega`: the adapted
    /// samples refitted per joint (eq. (8), least squares or the constrained QP); a failed fit
    /// keeps the joint's previous weights and is reported with the cycle.
    fn end_cycle(&mut self, dt: f64, omega: f64) {
        let mut new = [Vec::new(), Vec::new()];
        let phi = self.samples.column(PHI);
        let phases = Phases::new(&phi);
        for (j, slot) in new.iter_mut().enumerate() {
            let adapted = self.waveform.adapt(j, &self.samples, dt);
            let w = self.model.fit(
                j,
                &phases,
                &adapted[0],
                &adapted[1],
                &adapted[2],
                omega,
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

    /// The lane's discrete events of the step from φ0 to φ1 ending at t1, called only when φ
    /// crossed a multiple of 2π or of the period window's 2π/n_win: the reference cycle's end
    /// (waveform adaptation on the cycle's samples, which end at the step before) and the period
    /// window's end (lane `l` of `window`). Returns Ω after the step.
    fn events<F: Real>(
        &mut self,
        l: usize,
        dt: f64,
        t1: f64,
        (phi0, phi1): (f64, f64),
        omega: f64,
        window: &mut PeriodWindows<F>,
    ) -> f64 {
        let cfg = &self.model.cfg;
        let mut omega = omega;
        // Reference cycle end: φ crossed 2π k.
        if let Some(k) = core::multiple_crossed(phi0, phi1, TAU) {
            let tc = core::crossing_time(t1 - dt, t1, phi0, phi1, k as f64 * TAU);
            self.ref_cycle_start.push(tc);
            self.cycles_done = k as usize;
            if self.model.cfg.waveform.enabled {
                self.end_cycle(dt, omega);
            }
            self.samples.rows.clear();
        }
        // Period window end: φ crossed a multiple of 2π/n_win. [G] eqs. (13)–(15)
        if cfg.period.enabled {
            let spacing = TAU / cfg.period.n_win as f64;
            if core::multiple_crossed(phi0, phi1, spacing).is_some() {
                let o = self.period.update(window.take(l), omega);
                omega = o.max(cfg.oscillator.omega_min);
            }
        }
        omega
    }

    /// Record lane `l` of the step's row, if the lane records.
    fn record<F: Real>(
        &mut self,
        l: usize,
        t: f64,
        x: &LaneState<F, N>,
        omega: f64,
        s: &Signals<F>,
        delta_s: f64,
    ) {
        let Some(ts) = self.series.as_mut() else {
            return;
        };
        ts.t.push(t);
        ts.phi.push(x[0].lane(l));
        ts.omega.push(omega);
        ts.delta_s.push(delta_s);
        for j in 0..2 {
            let c = &mut ts.joints[j];
            c.y_d.push(s.y_d[j].lane(l));
            c.y_r.push(x[1 + 2 * j].lane(l));
            c.q.push(x[5 + j].lane(l));
            c.qd.push(x[7 + j].lane(l));
            c.tau_r.push(s.tau_r[j].lane(l));
            c.tau_h.push(s.tau_h[j].lane(l));
        }
    }
}

/// (t, x, ẋ) of one evaluation.
type Evaluated<F> = (f64, LaneState<F, N>, LaneState<F, N>);

/// The running simulation of a batch of lanes (one lane: the scalar run): the per-lane
/// parameters of the continuous dynamics as lanes, Ω per lane, and each lane's discrete state.
struct GaitSim<'m, F: Real> {
    lanes: Vec<Lane<'m>>,
    osc: OscillatorConstants<F>,
    leg: LegDynamics<F>,
    /// Robot stiffness, damping per joint.
    k_r: [F; 2],
    b_r: [F; 2],
    /// Human stiffness (the knee's scaled during a spasm), damping per joint.
    k_h: [F; 2],
    b_h: [F; 2],
    /// Every lane sees the same desired signal and spasm: evaluated once for all.
    shared_desired: bool,
    /// Every lane's forcing is its table, on one grid: interpolated in lanes.
    shared_grid: bool,
    /// Lanes with the inertia feed-forward M ÿ_r.
    feedforward: F::Mask,
    /// Lanes whose period adaptation reads the hip's Δs, the knee's, or their sum.
    source_hip: F::Mask,
    source_both: F::Mask,
    /// Lanes with the period adaptation, and their window 2π/n_win.
    period_on: F::Mask,
    window_spacing: F,
    /// The open period windows' areas.
    period_windows: PeriodWindows<F>,
    /// The open RRMSE windows.
    open_windows: OpenWindows<F>,
    /// Does any lane record its time series?
    record: bool,
    omega: F,
    omega_max: f64,
    step: usize,
    dt: f64,
    /// (t, x, ẋ) of the last evaluation in `after_step`.
    cache: Option<Evaluated<F>>,
    /// The lanes' cap rules, checked at each reference cycle's end.
    caps: LaneCaps<'m>,
}

impl<F: Real> GaitSim<'_, F> {
    /// Right-hand side and ż at (t, x), per lane, and the step's signals into `s` (every field
    /// written; filled in place, as a returned struct of many lanes is copied through memory).
    #[inline(always)]
    fn eval(&self, t: f64, x: &LaneState<F, N>, s: &mut Signals<F>) -> (LaneState<F, N>, [F; 2]) {
        let omega = self.omega;
        let zero = F::splat(0.0);
        let mut f = [zero; 2];
        let mut k_h = self.k_h;
        // The per-lane look-ups: forcing table (or kernel sum), desired signal, spasm.
        if self.shared_grid {
            f = ForcingTable::eval_lanes(|l| &self.lanes[l].table, x[0]);
        } else {
            for (l, lane) in self.lanes.iter().enumerate() {
                let fl = lane.forcing(x[0].lane(l));
                f[0].set_lane(l, fl[0]);
                f[1].set_lane(l, fl[1]);
            }
        }
        if self.shared_desired {
            let (y_d, yd_d, stiffer) = self.lanes[0].desired_at(t);
            s.y_d = y_d.map(F::splat);
            s.yd_d = yd_d.map(F::splat);
            if let Some(scale) = stiffer {
                k_h[1] *= F::splat(scale);
            }
        } else {
            for (l, lane) in self.lanes.iter().enumerate() {
                let (y_d, yd_d, stiffer) = lane.desired_at(t);
                for j in 0..2 {
                    s.y_d[j].set_lane(l, y_d[j]);
                    s.yd_d[j].set_lane(l, yd_d[j]);
                }
                if let Some(scale) = stiffer {
                    k_h[1].set_lane(l, k_h[1].lane(l) * scale);
                }
            }
        }
        let mut dx = [zero; N];
        dx[0] = omega;
        let mut zdot = [zero; 2];
        let q = [x[5], x[6]];
        let qd = [x[7], x[8]];
        let mut y_r = [zero; 2];
        for j in 0..2 {
            let (y, z) = (x[1 + 2 * j], x[2 + 2 * j]);
            let (ydot, zd) = self.osc.rhs(omega, y, z, f[j]);
            dx[1 + 2 * j] = ydot;
            dx[2 + 2 * j] = zd;
            zdot[j] = zd;
            y_r[j] = y;
            s.yd_r[j] = ydot;
            s.ydd_r[j] = omega * zd;
        }
        let trig = Trig::new(q);
        let h = self.leg.bias_trig(trig, qd);
        let cq2 = trig.c2;
        let ff = if self.feedforward.any() {
            let m = self.leg.mass_times(cq2, s.ydd_r);
            [
                F::select(self.feedforward, m[0], zero),
                F::select(self.feedforward, m[1], zero),
            ]
        } else {
            [zero; 2]
        };
        let mut rhs = [zero; 2];
        for j in 0..2 {
            // [G] eqs. (18)–(19): impedance + Coriolis/gravity compensation (+ optional M ÿ_r)
            s.tau_r[j] =
                self.k_r[j] * (y_r[j] - q[j]) + self.b_r[j] * (s.yd_r[j] - qd[j]) + h[j] + ff[j];
            // [G] eq. (17): the human as a spring–damper toward y_d
            s.tau_h[j] = k_h[j] * (s.y_d[j] - q[j]) + self.b_h[j] * (s.yd_d[j] - qd[j]);
            rhs[j] = s.tau_r[j] + s.tau_h[j] - h[j] - self.leg.friction[j] * qd[j];
        }
        // [G] eq. (16)
        s.qdd = self.leg.solve(cq2, rhs);
        dx[5] = qd[0];
        dx[6] = qd[1];
        dx[7] = s.qdd[0];
        dx[8] = s.qdd[1];
        (dx, zdot)
    }

    /// Δs of each lane's period-adaptation source. [G] eq. (12)
    #[inline(always)]
    fn delta_s(&self, x: &LaneState<F, N>, s: &Signals<F>) -> F {
        let ds = |j: usize| phase_deviation_lanes(x[1 + 2 * j], s.yd_r[j], x[5 + j], x[7 + j]);
        let (hip, knee) = (ds(0), ds(1));
        F::select(
            self.source_both,
            hip + knee,
            F::select(self.source_hip, hip, knee),
        )
    }

    /// The step's bookkeeping of the lanes in `active`, in lane arithmetic: the period window's
    /// area, the RRMSE window's sums (a lane entering a new window closes its open one).
    #[inline(always)]
    fn accumulate(&mut self, x: &LaneState<F, N>, s: &Signals<F>, delta_s: F, active: F::Mask) {
        self.period_windows.accumulate(delta_s, self.dt, active);
        let lanes = &mut self.lanes;
        self.open_windows.add(
            self.step,
            self.dt,
            [x[1], x[3]],
            s.y_d,
            active,
            |l, k, w| lanes[l].windows.close(k, w),
        );
    }

    /// Append the step's sample to the cycle's samples of the lanes in `active`: φ, Ω, and per
    /// joint the reference (y, y′ = z, y″ = ż/Ω) and the actual (q, q̇, q̈).
    #[inline(always)]
    fn push_sample(&mut self, x: &LaneState<F, N>, s: &Signals<F>, zdot: [F; 2], active: F::Mask) {
        let omega = self.omega;
        let row: SampleRow<F> = [
            x[0],
            omega,
            x[1],
            x[2],
            zdot[0] / omega,
            x[5],
            x[7],
            s.qdd[0],
            x[3],
            x[4],
            zdot[1] / omega,
            x[6],
            x[8],
            s.qdd[1],
        ];
        for l in (0..F::LANES).filter(|&l| active.lane(l)) {
            self.lanes[l].samples.rows.push(row.map(|v| v.lane(l)));
        }
    }

    /// Record the step's row of the lanes in `active` that record.
    #[inline(always)]
    fn record(&mut self, t: f64, x: &LaneState<F, N>, s: &Signals<F>, delta_s: F, active: F::Mask) {
        if !self.record {
            return;
        }
        for l in (0..F::LANES).filter(|&l| active.lane(l)) {
            let omega = self.omega.lane(l);
            self.lanes[l].record(l, t, x, omega, s, delta_s.lane(l));
        }
    }
}

impl<F: Real> LaneSystem<F, N> for GaitSim<'_, F> {
    /// The gait loop is autonomous between steps.
    type Input = ();

    #[inline(always)]
    fn input(&self, _t: f64) {}

    #[inline(always)]
    fn derivative(&self, t: f64, x: &LaneState<F, N>, _u: &()) -> LaneState<F, N> {
        // The first RK4 stage of a step is evaluated at the point `after_step` just evaluated.
        if let Some((tc, xc, dx)) = &self.cache {
            if *tc == t && xc.iter().zip(x).all(|(a, b)| a.eq_lanes(*b).all()) {
                return *dx;
            }
        }
        self.eval(t, x, &mut Signals::default()).0
    }

    #[inline(always)]
    fn after_step(
        &mut self,
        _t0: f64,
        x0: &LaneState<F, N>,
        t1: f64,
        x1: &mut LaneState<F, N>,
        _u1: &(),
        active: F::Mask,
    ) -> F::Mask {
        self.step += 1;
        let mut s = Signals::default();
        let (mut dx, mut zdot) = self.eval(t1, x1, &mut s);
        let delta_s = self.delta_s(x1, &s);
        self.accumulate(x1, &s, delta_s, active);
        // The lanes whose φ crossed a multiple of 2π (a cycle's end) or of 2π/n_win (a period
        // window's end): the same test as `core::multiple_crossed`, in lanes.
        let (phi0, phi1) = (x0[0], x1[0]);
        let crossed = |spacing: F| (phi1 / spacing).floor().gt((phi0 / spacing).floor());
        let cycle_end = crossed(F::splat(TAU));
        let window_end = self.period_on.and(crossed(self.window_spacing));
        let events = active.and(cycle_end.or(window_end));
        let mut capped = F::Mask::splat(false);
        if events.any() {
            for l in (0..F::LANES).filter(|&l| events.lane(l)) {
                let o = self.lanes[l].events(
                    l,
                    self.dt,
                    t1,
                    (phi0.lane(l), phi1.lane(l)),
                    self.omega.lane(l),
                    &mut self.period_windows,
                );
                self.omega.set_lane(l, o);
            }
            // The lanes that changed nothing evaluate to the same values again.
            (dx, zdot) = self.eval(t1, x1, &mut s);
            if self.caps.any() {
                let (lanes, omega) = (&self.lanes, self.omega);
                let partial = |l: usize| {
                    let lane = &lanes[l];
                    let failures = lane.fit_failures.clone();
                    let (cfg, w, c) = (&lane.model.cfg, &lane.windows, &lane.ref_cycle_start);
                    GaitMetrics::new(cfg, w, c, None, failures, omega.lane(l)).to_json()
                };
                capped = self.caps.check::<F>(t1, active.and(cycle_end), partial);
            }
        }
        self.cache = Some((t1, *x1, dx));
        self.push_sample(x1, &s, zdot, active);
        self.record(t1, x1, &s, delta_s, active);
        // A runaway is a divergence: angles beyond a full turn, or Ω beyond the step's resolution.
        let bound = F::splat(4.0 * TAU);
        let mut runaway = self.omega.gt(F::splat(self.omega_max));
        for v in &x1[1..N - 2] {
            runaway = runaway.or(v.abs().gt(bound));
        }
        let stop = active.and(runaway);
        if stop.any() {
            for (l, lane) in self.lanes.iter_mut().enumerate() {
                if stop.lane(l) {
                    lane.diverged = true;
                }
            }
        }
        stop.or(capped)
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

/// Simulate with a prebuilt model: the one-lane instance of the batch loop.
pub fn simulate_model(model: &GaitModel, record: bool) -> anyhow::Result<GaitRun> {
    // the one-lane instance of the batch kernel, compiled with FMA where the CPU has it (the
    // fused multiply-adds of sin_cos inline, not libm calls; the same bits either way)
    core::dispatch(
        1,
        Batch {
            models: &[(model, None)],
            record,
        },
    )
    .pop()
    .expect("one run per model")
}

/// What the lanes of a lockstep batch share: the time step `dt` (its bits). Everything else —
/// the duration, gains, leg and patient, oscillator, fit method and limits, desired and initial
/// trajectories, spasm, period source and window count — may differ lane by lane.
fn lockstep_key(cfg: &GaitConfig) -> u64 {
    cfg.dt.to_bits()
}

/// The steps of a run: round(duration / dt).
fn steps(cfg: &GaitConfig) -> usize {
    (cfg.duration / cfg.dt).round() as usize
}

/// Simulate a batch of configurations without recording, up to `width` (1, 2 or 4, see
/// [`crate::core::LANE_WIDTHS`]) in lockstep at a time. Configurations with the same time step
/// ([`lockstep_key`]) are grouped, those of one duration together and the longest first
/// ([`core::lockstep_order`]), each group is run in batches of `width` lanes (the last one
/// padded with inactive lanes), and result `i` is bit for bit `simulate(cfgs[i], false)`: a
/// lane that diverges, whose refit fails or whose run is shorter is handled on its own while
/// the others go on.
pub fn simulate_batch(cfgs: &[&GaitConfig], width: usize) -> Vec<anyhow::Result<GaitRun>> {
    simulate_batch_capped(cfgs, width, &[])
}

/// [`simulate_batch`] with a cap rule per configuration (`caps[i]` for `cfgs[i]`; missing:
/// none): a lane whose rule fires at a reference cycle's end stops there
/// ([`crate::core::cap`]), its run marked [`GaitRun::capped`]; every other lane is bit for bit
/// its uncapped run.
pub fn simulate_batch_capped(
    cfgs: &[&GaitConfig],
    width: usize,
    caps: &[Option<&CapCheck<'_>>],
) -> Vec<anyhow::Result<GaitRun>> {
    let models: Vec<anyhow::Result<GaitModel>> = cfgs.iter().map(|c| GaitModel::new(c)).collect();
    let (built, rules): (Vec<&GaitModel>, Vec<Option<&CapCheck>>) = models
        .iter()
        .enumerate()
        .filter_map(|(i, m)| Some((m.as_ref().ok()?, caps.get(i).copied().flatten())))
        .unzip();
    let mut runs = simulate_models_capped(&built, &rules, false, width).into_iter();
    models
        .into_iter()
        .map(|m| match m {
            Ok(_) => runs.next().expect("a run per model"),
            Err(e) => Err(e),
        })
        .collect()
}

/// [`simulate_batch`] of prebuilt models, recording each lane's time series with `record`:
/// result `i` is bit for bit [`simulate_model`]`(models[i], record)`. Models with one time step
/// ([`lockstep_key`]) run in batches of `width`, each lane for its own duration.
pub fn simulate_models_batch(
    models: &[&GaitModel],
    record: bool,
    width: usize,
) -> Vec<anyhow::Result<GaitRun>> {
    simulate_models_capped(models, &[], record, width)
}

/// [`simulate_models_batch`] with a cap rule per model (missing: none).
fn simulate_models_capped(
    models: &[&GaitModel],
    caps: &[Option<&CapCheck<'_>>],
    record: bool,
    width: usize,
) -> Vec<anyhow::Result<GaitRun>> {
    let mut out: Vec<Option<anyhow::Result<GaitRun>>> = (0..models.len()).map(|_| None).collect();
    let keyed = models
        .iter()
        .enumerate()
        .map(|(i, model)| (i, lockstep_key(&model.cfg), (), steps(&model.cfg)));
    for (_, idx) in core::lockstep_order(keyed) {
        let group: Vec<(&GaitModel, Option<&CapCheck>)> = idx
            .iter()
            .map(|&i| (models[i], caps.get(i).copied().flatten()))
            .collect();
        let runs = core::dispatch_chunks(&group, width, |part| Batch {
            models: part,
            record,
        });
        for (&i, r) in idx.iter().zip(runs) {
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("every model ran"))
        .collect()
}

/// A group of models with one time step, run `F::LANES` at a time.
struct Batch<'a, 'm> {
    models: &'a [(&'m GaitModel, Option<&'m CapCheck<'m>>)],
    record: bool,
}

impl core::LaneKernel for Batch<'_, '_> {
    type Output = Vec<anyhow::Result<GaitRun>>;
    #[inline(always)]
    fn run<F: Real>(self) -> Self::Output {
        let mut out = Vec::with_capacity(self.models.len());
        for chunk in self.models.chunks(F::LANES) {
            out.extend(run_lockstep::<F>(chunk, self.record));
        }
        out
    }
}

/// Run up to `F::LANES` models with one time step in lockstep, each for its own duration;
/// result `i` is model `i`'s run.
/// A model whose initial fit fails is an error and an inactive lane, like the padding lanes
/// (copies of a lane that runs, never stepped).
#[inline(always)]
fn run_lockstep<F: Real>(
    models: &[(&GaitModel, Option<&CapCheck>)],
    record: bool,
) -> Vec<anyhow::Result<GaitRun>> {
    assert!(!models.is_empty() && models.len() <= F::LANES);
    let mut setup: Vec<Option<anyhow::Result<Lane>>> = models
        .iter()
        .map(|m| Some(Lane::new(m.0, record)))
        .collect();
    let Some(first) = setup.iter().position(|r| matches!(r, Some(Ok(_)))) else {
        return setup
            .into_iter()
            .flatten()
            .map(|r| r.map(|_| unreachable!()))
            .collect();
    };
    let Some(Ok(template)) = &setup[first] else {
        unreachable!()
    };
    let template = template.clone();
    let mut active = F::Mask::splat(false);
    let mut errors: Vec<Option<anyhow::Error>> = (0..models.len()).map(|_| None).collect();
    let lanes: Vec<Lane> = (0..F::LANES)
        .map(|l| match setup.get_mut(l).and_then(Option::take) {
            Some(Ok(lane)) => {
                active.set_lane(l, true);
                lane
            }
            Some(Err(e)) => {
                errors[l] = Some(e);
                template.clone()
            }
            None => template.clone(),
        })
        .collect();
    let cfg0 = &lanes[0].model.cfg;
    let dt = cfg0.dt;
    // Each lane's steps; an inactive lane (padding, a failed initial fit) makes none.
    let n_steps: Vec<usize> = (0..F::LANES)
        .map(|l| {
            if active.lane(l) {
                steps(&lanes[l].model.cfg)
            } else {
                0
            }
        })
        .collect();
    let lane_f = |f: &dyn Fn(&Lane) -> f64| F::from_fn(|l| f(&lanes[l]));
    let lane_mask = |f: &dyn Fn(&GaitConfig) -> bool| F::Mask::from_fn(|l| f(&lanes[l].model.cfg));
    let feedforward = lane_mask(&|c| c.leg.inertia_feedforward);
    let source_hip = lane_mask(&|c| c.period.source == PhaseSource::Hip);
    let source_both = lane_mask(&|c| c.period.source == PhaseSource::Both);
    let period_on = lane_mask(&|c| c.period.enabled);
    let x0: LaneState<F, N> = std::array::from_fn(|i| lane_f(&|lane| lane.x0[i]));
    let mut sim = GaitSim {
        osc: OscillatorConstants::from_lanes(|l| &lanes[l].model.cfg.oscillator),
        leg: LegDynamics::from_lanes(|l| lanes[l].model.leg),
        k_r: [0, 1].map(|j| lane_f(&|lane| lane.model.k_r[j])),
        b_r: [0, 1].map(|j| lane_f(&|lane| lane.model.b_r[j])),
        k_h: [0, 1].map(|j| lane_f(&|lane| lane.model.k_h[j])),
        b_h: [0, 1].map(|j| lane_f(&|lane| lane.model.b_h[j])),
        shared_desired: lanes.iter().all(|lane| lane.same_desired(&lanes[0])),
        shared_grid: lanes.iter().all(|lane| {
            !lane.model.cfg.oscillator.exact_forcing && lane.table.same_grid(&lanes[0].table)
        }),
        feedforward,
        source_hip,
        source_both,
        period_on,
        window_spacing: lane_f(&|lane| TAU / lane.model.cfg.period.n_win as f64),
        period_windows: PeriodWindows::new(),
        open_windows: OpenWindows::new(lane_f(&|lane| lane.model.cfg.desired_period)),
        record,
        omega: lane_f(&|lane| TAU / lane.model.cfg.initial_period),
        omega_max: TAU / (10.0 * dt),
        step: 0,
        dt,
        cache: None,
        caps: LaneCaps::new(models.iter().map(|m| (m.1, m.0.cfg.duration)).collect()),
        lanes,
    };
    let mut s = Signals::default();
    let (_, zdot) = sim.eval(0.0, &x0, &mut s);
    let ds0 = sim.delta_s(&x0, &s);
    // Step 0's samples (the period window starts after it).
    let lanes = &mut sim.lanes;
    sim.open_windows
        .add(0, dt, [x0[1], x0[3]], s.y_d, active, |l, k, w| {
            lanes[l].windows.close(k, w)
        });
    sim.push_sample(&x0, &s, zdot, active);
    sim.record(0.0, &x0, &s, ds0, active);
    let run = core::run_lanes(&mut sim, x0, 0.0, dt, &n_steps, active);
    let omega = sim.omega;
    let open_windows = sim.open_windows;
    sim.lanes
        .into_iter()
        .zip(errors)
        .enumerate()
        .take(models.len())
        .map(|(l, (mut lane, error))| {
            if let Some(e) = error {
                return Err(e);
            }
            let diverged_at = match run.outcomes[l] {
                Outcome::Diverged { t } => Some(t),
                Outcome::Stopped { t } if lane.diverged => Some(t),
                _ => None,
            };
            open_windows.finish(l, &mut lane.windows);
            let metrics = GaitMetrics::new(
                &lane.model.cfg,
                &lane.windows,
                &lane.ref_cycle_start,
                diverged_at,
                lane.fit_failures,
                omega.lane(l),
            );
            Ok(GaitRun {
                metrics,
                timeseries: lane.series,
                weights: lane.weights,
                weight_history: lane.weight_history,
                capped: sim.caps.at[l],
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gait::config::Condition;

    /// Everything a run reports and records, exactly: the metrics JSON, the weights after every
    /// cycle, and the time series' t, φ, Ω and the hip's q.
    fn fingerprint(r: &GaitRun) -> String {
        let bits = |w: &[f64]| w.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        let ts = r.timeseries.as_ref().expect("recorded");
        format!(
            "{}\n{:?}\n{:?}",
            serde_json::to_string(&r.metrics).unwrap(),
            r.weight_history
                .iter()
                .map(|[h, k]| (bits(h), bits(k)))
                .collect::<Vec<_>>(),
            [&ts.t, &ts.phi, &ts.omega, &ts.joints[0].q].map(|v| bits(v)),
        )
    }

    /// One lockstep of four lanes of four durations (and gains), recording: each lane equals
    /// its one-lane run bit for bit, its series, cycles and metrics ending at its own end while
    /// the longer lanes go on.
    #[test]
    fn one_lockstep_of_different_durations_equals_the_one_lane_runs() {
        let models: Vec<GaitModel> = [(3.0, 0.2), (6.0, 0.5), (4.5, 0.8), (5.2, 0.35)]
            .iter()
            .map(|&(duration, k_s)| {
                let mut c = Condition::Three.config();
                c.duration = duration;
                c.waveform.gains.hip.k_s = k_s;
                GaitModel::new(&c).unwrap()
            })
            .collect();
        let refs: Vec<&GaitModel> = models.iter().collect();
        let one: Vec<String> = refs
            .iter()
            .map(|m| fingerprint(&simulate_model(m, true).unwrap()))
            .collect();
        let refs: Vec<(&GaitModel, Option<&CapCheck>)> =
            refs.into_iter().map(|m| (m, None)).collect();
        for (width, lanes) in [(4, 0..4), (2, 0..2), (2, 2..4)] {
            let got = core::dispatch(
                width,
                Batch {
                    models: &refs[lanes.clone()],
                    record: true,
                },
            );
            for (r, i) in got.iter().zip(lanes.clone()) {
                let r = r.as_ref().unwrap();
                let ts = r.timeseries.as_ref().unwrap();
                assert_eq!(ts.t.len(), steps(&models[i].cfg) + 1, "run {i}");
                assert_eq!(fingerprint(r), one[i], "run {i} at width {width}");
            }
        }
    }
}
