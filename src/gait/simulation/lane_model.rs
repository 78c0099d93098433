//! The gait lockstep as the core's [`LaneModel`]: its start with one lane in every lane (step
//! 0's bookkeeping done), what its lanes share, a run's start in a lane of the running lockstep
//! and its result when it ends.

use std::f64::consts::TAU;

use crate::core::{LaneModel, LaneSplice, LaneState, Mask, Outcome, Real, Start};

use super::super::adaptation::PeriodWindows;
use super::super::cap::RunCap;
use super::super::config::{GaitConfig, PhaseSource};
use super::super::leg::LegDynamics;
use super::super::metrics::{GaitMetrics, OpenWindows};
use super::super::oscillator::OscillatorConstants;
use super::lane::Lane;
use super::run::{steps, GaitJob, GaitRun, Signals, N};
use super::step::GaitSim;

impl<'m, F: Real> GaitSim<'m, F> {
    /// `lane` in every lane at t = 0, with step 0's bookkeeping done.
    pub(super) fn new(lane: Lane<'m>, record: bool) -> Self {
        let lanes = vec![lane; F::LANES];
        let cfg = &lanes[0].model.cfg;
        let dt = cfg.dt;
        let lane_f = |f: &dyn Fn(&Lane) -> f64| F::from_fn(|l| f(&lanes[l]));
        let lane_mask =
            |f: &dyn Fn(&GaitConfig) -> bool| F::Mask::from_fn(|l| f(&lanes[l].model.cfg));
        let x0: LaneState<F, N> = std::array::from_fn(|i| lane_f(&|lane| lane.x0[i]));
        let mut sim = GaitSim {
            osc: OscillatorConstants::from_lanes(|l| &lanes[l].model.cfg.oscillator),
            leg: LegDynamics::from_lanes(|l| lanes[l].model.leg),
            k_r: [0, 1].map(|j| lane_f(&|lane| lane.model.k_r[j])),
            b_r: [0, 1].map(|j| lane_f(&|lane| lane.model.b_r[j])),
            k_h: [0, 1].map(|j| lane_f(&|lane| lane.model.k_h[j])),
            b_h: [0, 1].map(|j| lane_f(&|lane| lane.model.b_h[j])),
            shared_desired: true,
            shared_grid: !cfg.oscillator.exact_forcing,
            feedforward: lane_mask(&|c| c.leg.inertia_feedforward),
            source_hip: lane_mask(&|c| c.period.source == PhaseSource::Hip),
            source_both: lane_mask(&|c| c.period.source == PhaseSource::Both),
            period_on: lane_mask(&|c| c.period.enabled),
            window_spacing: lane_f(&|lane| TAU / lane.model.cfg.period.n_win as f64),
            period_windows: PeriodWindows::new(),
            open_windows: OpenWindows::new(lane_f(&|lane| lane.model.cfg.desired_period)),
            record,
            omega: lane_f(&|lane| TAU / lane.model.cfg.initial_period),
            omega_max: TAU / (10.0 * dt),
            step: F::splat(0.0),
            dt,
            cache: None,
            lanes,
        };
        let mut s = Signals::default();
        let t0 = F::splat(0.0);
        let (_, zdot) = sim.eval(t0, &x0, &mut s);
        let ds0 = sim.delta_s(&x0, &s);
        // Step 0's samples (the period window starts after it).
        let all = F::Mask::splat(true);
        let lanes = &mut sim.lanes;
        sim.open_windows
            .add(t0, dt, [x0[1], x0[3]], s.y_d, all, |l, k, w| {
                lanes[l].windows.close(k, w)
            });
        sim.push_sample(&x0, &s, zdot, all);
        sim.record(t0, &x0, &s, ds0, all);
        sim
    }

    /// What the lanes share: one desired signal and spasm, one forcing grid.
    pub(super) fn share(&mut self) {
        let l0 = &self.lanes[0];
        self.shared_desired = self.lanes.iter().all(|lane| lane.same_desired(l0));
        self.shared_grid = self.lanes.iter().all(|lane| {
            !lane.model.cfg.oscillator.exact_forcing && lane.table.same_grid(&l0.table)
        });
    }
}

impl<'m, F: Real> LaneModel<F, N> for GaitSim<'m, F> {
    type Job = GaitJob<'m>;
    type Result = anyhow::Result<GaitRun>;

    fn start(&mut self, l: usize, (model, rule): GaitJob<'m>) -> Result<Start<N>, Self::Result> {
        let mut lane = Lane::new(model, self.record).map_err(Err)?;
        lane.cap = RunCap::new(rule, model.cfg.duration);
        let x0 = lane.x0;
        let mut fresh = GaitSim::<F>::new(lane, self.record);
        self.splice(l, &fresh);
        std::mem::swap(&mut self.lanes[l], &mut fresh.lanes[l]);
        self.cache = None;
        self.share();
        Ok(Start {
            t0: 0.0,
            x0,
            steps: steps(&model.cfg),
        })
    }

    fn finish(&mut self, l: usize, outcome: Outcome, _x: &[f64; N]) -> Self::Result {
        let lane = &mut self.lanes[l];
        let diverged_at = match outcome {
            Outcome::Diverged { t } => Some(t),
            Outcome::Stopped { t } if lane.diverged => Some(t),
            _ => None,
        };
        self.open_windows.finish(l, &mut lane.windows);
        let metrics = GaitMetrics::new(
            &lane.model.cfg,
            &lane.windows,
            &lane.ref_cycle_start,
            diverged_at,
            std::mem::take(&mut lane.fit_failures),
            self.omega.lane(l),
        );
        Ok(GaitRun {
            metrics,
            timeseries: lane.series.take(),
            weights: std::mem::take(&mut lane.weights),
            weight_history: std::mem::take(&mut lane.weight_history),
            capped: lane.cap.at.take(),
        })
    }
}
