//! One lane of a gait lockstep: its discrete state (model, weights and forcing table, the
//! adaptations' memory, the cycle's samples, the closed windows, the events), built at t = 0,
//! and what the lane does at its own events.

use std::f64::consts::TAU;

use crate::core::{self, LaneState, Real};

use super::super::adaptation::{PeriodAdaptation, PeriodWindows, WaveformAdaptation};
use super::super::cap::RunCap;
use super::super::cycle_samples::{CycleSamples, PHI};
use super::super::fitting::Phases;
use super::super::metrics::WindowAccumulator;
use super::super::oscillator::ForcingTable;
use super::desired::DesiredSignal;
use super::model::GaitModel;
use super::run::{initial_weights, steps, Signals, TimeSeries, N};

/// One lane's discrete state: its model, weights and forcing table, the adaptations' memory,
/// the cycle's samples, the metrics' closed windows and the events. Only the lane's own
/// events change it, and only while the lane runs; what every step adds (the open RRMSE and
/// period windows, the samples) is kept for all lanes in lane arithmetic by
/// [`GaitSim`](super::step::GaitSim).
#[derive(Debug, Clone)]
pub(super) struct Lane<'m> {
    pub(super) model: &'m GaitModel,
    pub(super) table: ForcingTable,
    pub(super) weights: [Vec<f64>; 2],
    pub(super) waveform: WaveformAdaptation,
    pub(super) period: PeriodAdaptation,
    pub(super) samples: CycleSamples,
    /// Reference cycles completed.
    pub(super) cycles_done: usize,
    pub(super) ref_cycle_start: Vec<f64>,
    pub(super) windows: WindowAccumulator,
    pub(super) series: Option<TimeSeries>,
    /// Stopped by a runaway (angles or Ω beyond bounds).
    pub(super) diverged: bool,
    pub(super) fit_failures: Vec<(usize, String)>,
    pub(super) desired: DesiredSignal,
    pub(super) weight_history: Vec<[Vec<f64>; 2]>,
    /// The initial state: oscillator at (y_r(0), y_r′(0)), leg at (y_r(0), ẏ_r(0)).
    pub(super) x0: [f64; N],
    /// The run's cap rule and where it was capped (per run: a refilled lane starts afresh).
    pub(super) cap: RunCap<'m>,
}

impl<'m> Lane<'m> {
    /// The lane of `model` at t = 0, with the initial references fitted.
    pub(super) fn new(model: &'m GaitModel, record: bool) -> anyhow::Result<Self> {
        let weights = initial_weights(model, TAU / model.cfg.initial_period)?;
        Ok(Self::with_weights(model, record, weights))
    }

    /// A lane of `model` with zero weights: a padding lane's, when no model of the batch fits.
    pub(super) fn blank(model: &'m GaitModel, record: bool) -> Self {
        let zero = vec![0.0; model.kernels.n];
        Self::with_weights(model, record, [zero.clone(), zero])
    }

    /// The lane of `model` at t = 0 with the initial references' `weights`.
    pub(super) fn with_weights(model: &'m GaitModel, record: bool, weights: [Vec<f64>; 2]) -> Self {
        let cfg = &model.cfg;
        let omega0 = TAU / cfg.initial_period;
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
        Lane {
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
            cap: RunCap::new(None, cfg.duration),
        }
    }

    /// f(φ) of [hip, knee]: the table, or the exact kernel sum. \[G\] eq. (3).
    #[inline(always)]
    pub(super) fn forcing(&self, phi: f64) -> [f64; 2] {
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
    pub(super) fn desired_at(&self, t: f64) -> ([f64; 2], [f64; 2], Option<f64>) {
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
    pub(super) fn same_desired(&self, other: &Lane) -> bool {
        let (a, b) = (&self.model.cfg, &other.model.cfg);
        self.model.desired == other.model.desired
            && a.desired_period.to_bits() == b.desired_period.to_bits()
            && a.spasm == b.spasm
    }

    /// The waveform adaptation at the end of a reference cycle, at Ω = `omega`: the adapted
    /// samples refitted per joint (eq. (8), least squares or the constrained QP); a failed fit
    /// keeps the joint's previous weights and is reported with the cycle.
    pub(super) fn end_cycle(&mut self, dt: f64, omega: f64) {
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
    pub(super) fn events<F: Real>(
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
    pub(super) fn record<F: Real>(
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
