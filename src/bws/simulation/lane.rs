//! One lane of a BWS lockstep: a run's setup at rest on its scenario, its start in a lane
//! (its first control tick on the initial state, spliced into the running lockstep) and its
//! result when it ends.

use super::super::cap::LaneCaps;
use super::super::config::BwsConfig;
use super::super::controllers::{
    PlatePositionController, RopeAngleController, RopeForceController,
};
use super::super::metrics::{Accumulator, AccumulatorSetup, Status};
use super::super::plant::{ix, Plant, PlantState, Torques, N};
use super::super::safety::{clamp_desired_force, SafetyLimits, SafetyMonitor};
use super::super::scenario::{PatientSample, Scenario};
use super::inputs::LaneScenarios;
use super::run::{BwsJob, BwsRun, BwsSeries};
use super::step::{Control, Loop};
use crate::core::{Gather, LaneModel, LaneSplice, Mask, Outcome, Real, Start};

impl<'a, F: Real> LaneModel<F, N> for Loop<'a, F> {
    type Job = BwsJob<'a>;
    type Result = BwsRun;

    fn start(&mut self, l: usize, job: BwsJob<'a>) -> Result<Start<N>, BwsRun> {
        // The job's loop in every lane, its first tick on the initial state, spliced into
        // lane `l`.
        let mut fresh = Loop::<F>::fresh(&job, self.record);
        let x0 = fresh.setup_x0;
        let stopped0 = fresh.sys.first_tick(&x0.map(F::splat));
        let mut fresh = fresh.sys;
        self.splice(l, &fresh);
        self.scenario.splice(l, &mut fresh.scenario);
        // The run's own cap: its rule, its check schedule from its t = 0, no capped-at record.
        self.cap.start(l, job.cap.is_some());
        if stopped0 {
            return Err(self.finish(l, Outcome::Stopped { t: 0.0 }, &x0));
        }
        Ok(Start {
            t0: 0.0,
            x0,
            steps: job.steps,
        })
    }

    fn finish(&mut self, l: usize, outcome: Outcome, x: &[f64; N]) -> BwsRun {
        let c = &mut self.control;
        let some = |v: f64| (!v.is_nan()).then_some(v);
        let (status, end, diverged_at, stopped_at) = match outcome {
            Outcome::Completed { t } => (Status::Ok, t, None, None),
            Outcome::Diverged { t } => (Status::Diverged, t, Some(t), None),
            Outcome::Stopped { t } => {
                if let Some(tr) = some(c.runaway_at.lane(l)) {
                    (Status::Diverged, tr, Some(tr), None)
                } else {
                    let halted_at = some(c.halted_at.lane(l));
                    (Status::Stopped, t, None, halted_at.or(Some(t)))
                }
            }
        };
        let estops = c.safety.take_events(l);
        let job = &self.jobs[l];
        let metrics = c.metrics.finish(
            l,
            status,
            end,
            diverged_at,
            stopped_at,
            job.name,
            job.cfg.position_control.enabled,
            estops,
        );
        BwsRun {
            metrics,
            series: c.series[l].take(),
            final_state: PlantState::from_fn(|k, _| x[k]),
            final_torques: Torques {
                cylinder: self.tau.cylinder.lane(l),
                winch: self.tau.winch.lane(l),
                gantry: self.tau.gantry.lane(l),
            },
            capped: self.cap.take(l),
        }
    }

    /// A lane starts on a control-tick boundary: its ticks then fall on the steps of every
    /// lane's, each lane's `steps_per_tick`-th step of its own run.
    #[inline(always)]
    fn steps_to_start(&self) -> usize {
        if self.until_tick == self.steps_per_tick {
            0
        } else {
            self.until_tick
        }
    }

    fn idle(&mut self) {
        self.until_tick = self.steps_per_tick;
    }
}

/// A loop built for one job in every lane, and the job's initial state.
pub(super) struct Fresh<'a, F: Real> {
    pub(super) sys: Loop<'a, F>,
    pub(super) setup_x0: [f64; N],
}

impl<'a, F: Real> Loop<'a, F> {
    /// `job` in every lane at t = 0, before its first tick (just-taut rope, the patient at p0).
    pub(super) fn fresh(job: &BwsJob<'a>, record: bool) -> Fresh<'a, F> {
        let (cfg, scenario) = (job.cfg, job.scenario);
        let dt = cfg.control.plant_step;
        let steps_per_tick = cfg.control.steps_per_tick().unwrap_or(1);
        let p0 = scenario.sample(0.0);
        let s = Setup::new(cfg, scenario, &p0, job.steps, steps_per_tick, record);
        let g = |v: f64| F::splat(v);
        let sys = Loop {
            plant: Plant::gather(|_| s.plant),
            scenario: LaneScenarios::new(job, F::LANES, dt),
            tau: Torques::zero(),
            rope_angle: RopeAngleController::gather(|_| s.rope_angle),
            rope_force: RopeForceController::gather(|_| s.rope_force),
            plate_position: PlatePositionController::gather(|_| s.plate_position),
            f_d: g(s.f_d),
            runaway_force: g(s.runaway_force),
            runaway_tan: g(s.runaway_tan),
            runaway_torque: g(s.runaway_torque),
            tc: dt * steps_per_tick as f64,
            steps_per_tick,
            until_tick: steps_per_tick,
            cap: LaneCaps::new(F::LANES, dt * steps_per_tick as f64),
            control: Control {
                safety: SafetyMonitor::gather(|_| s.limits),
                halt: F::Mask::splat(s.halt),
                metrics: Accumulator::gather(|_| s.metrics),
                series: vec![s.series.clone(); F::LANES],
                runaway_at: F::splat(f64::NAN),
                halted_at: F::splat(f64::NAN),
            },
            jobs: vec![job.clone(); F::LANES],
            record,
        };
        Fresh {
            sys,
            setup_x0: s.x0,
        }
    }

    /// The first tick, on the initial state `x0` at t = 0 of every lane (they run one job):
    /// does it stop the run?
    pub(super) fn first_tick(&mut self, x0: &[F; N]) -> bool {
        let t = F::splat(0.0);
        let p0 = self.patient_sample(t);
        let out0 = self.plant.outputs(x0, p0.x, p0.z);
        let all = F::Mask::splat(true);
        self.tick(t, &p0, x0, &out0, all).lane(0)
    }
}

/// One configuration's plant, controllers and discrete state at rest on a scenario, before the
/// lanes of a batch are gathered.
#[derive(Clone)]
pub(super) struct Setup {
    pub(super) plant: Plant,
    pub(super) x0: [f64; N],
    pub(super) rope_angle: RopeAngleController,
    pub(super) rope_force: RopeForceController,
    pub(super) plate_position: PlatePositionController,
    pub(super) f_d: f64,
    pub(super) runaway_force: f64,
    pub(super) runaway_tan: f64,
    pub(super) runaway_torque: f64,
    pub(super) limits: SafetyLimits,
    pub(super) halt: bool,
    pub(super) metrics: AccumulatorSetup,
    pub(super) series: Option<BwsSeries>,
}

impl Setup {
    /// `cfg` on `scenario`, the patient at `p0` at t = 0 (just-taut rope).
    pub(super) fn new(
        cfg: &BwsConfig,
        scenario: &Scenario,
        p0: &PatientSample,
        n_steps: usize,
        steps_per_tick: usize,
        record: bool,
    ) -> Self {
        let hang0 = (cfg.gantry.height - p0.z).abs();
        let plant = Plant::new(cfg, hang0);
        let x0 = plant.initial_state(p0.x, cfg.elastic.plate1_initial);
        let (f_d, ratio_out) = clamp_desired_force(cfg);
        Setup {
            plant,
            x0: std::array::from_fn(|k| x0[k]),
            rope_angle: RopeAngleController::new(&cfg.rope_angle, &cfg.control, &plant),
            rope_force: RopeForceController::new(&cfg.rope_force, &cfg.control, &plant),
            plate_position: PlatePositionController::new(
                &cfg.position_control,
                &cfg.control,
                &plant,
            ),
            f_d,
            runaway_force: cfg.control.runaway_force,
            runaway_tan: cfg.control.runaway_angle.tan(),
            runaway_torque: cfg.control.runaway_torque,
            limits: SafetyLimits::new(cfg, f_d, ratio_out, scenario.pretension),
            halt: cfg.safety.halt,
            metrics: AccumulatorSetup {
                pretension: scenario.pretension,
                duration: scenario.duration,
                f_d,
                settle_band: cfg.metrics.settle_band,
                steady: cfg.metrics.steady_window,
                plate0: x0[ix::XR],
            },
            series: record.then(|| {
                let n = n_steps / steps_per_tick + 1;
                let v = || Vec::with_capacity(n);
                BwsSeries {
                    t: v(),
                    x_p: v(),
                    z_p: v(),
                    x: v(),
                    theta: v(),
                    f_r: v(),
                    f_d: v(),
                    f_s: v(),
                    x_l: v(),
                    x_r: v(),
                    theta2: v(),
                    tau1: v(),
                    tau2: v(),
                    tau3: v(),
                }
            }),
        }
    }
}
