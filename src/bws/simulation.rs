//! The closed-loop body-weight-support simulation of [B]: the plant of `docs/model.md` §2 integrated
//! by RK4 at its own step through [`crate::core::stream_lanes`], the three controllers of
//! §3 sampled at their own rate with zero-order hold, the safety monitor (B11–B14) and the
//! metrics, for one scenario. One configuration ([`simulate`]) is the one-lane instance of the
//! batch ([`simulate_batch`]): the plants of a batch are integrated in lockstep, each lane with
//! its own parameters, scenario and time, and the control tick — controllers, safety, metrics —
//! runs in lockstep too, masked per lane; a lane whose run ends takes the next run of the
//! batch on the next tick ([`crate::core::stream`]).

use std::marker::PhantomData;
use std::sync::Arc;

use serde::Serialize;

use super::config::{Bounds, BwsConfig, Switching};
use super::controllers::{
    PlatePositionController, PlatePositionMeasurement, RopeAngleController, RopeAngleMeasurement,
    RopeForceController, RopeForceMeasurement,
};
use super::metrics::{Accumulator, AccumulatorSetup, BwsMetrics, Status};
use super::motion_table::MotionTable;
use super::plant::{ix, Outputs, Plant, PlantState, Torques, N};
use super::safety::{clamp_desired_force, SafetyLimits, SafetyMonitor};
use super::scenario::{CsvError, Motion, PatientLanes, PatientSample, Sampled, Scenario};
use crate::core::{
    run_batch, BatchModel, LaneModel, LaneSplice, LaneSystem, Mask, Outcome, Real, Start,
};

/// The recorded time series, one row per control tick (the metrics are sampled there too).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BwsSeries {
    /// t, s.
    pub t: Vec<f64>,
    /// x_p, m.
    pub x_p: Vec<f64>,
    /// z_p, m.
    pub z_p: Vec<f64>,
    /// Gantry x, m.
    pub x: Vec<f64>,
    /// Rope angle θ_x, rad.
    pub theta: Vec<f64>,
    /// Rope force F_r, N.
    pub f_r: Vec<f64>,
    /// Desired vertical force F_d, N.
    pub f_d: Vec<f64>,
    /// Spring force F_s (each spring), N.
    pub f_s: Vec<f64>,
    /// Plate 1 x_l, m.
    pub x_l: Vec<f64>,
    /// Plate 2 x_r, m.
    pub x_r: Vec<f64>,
    /// Winch θ2, rad.
    pub theta2: Vec<f64>,
    /// Cylinder torque τ_m1 (applied), N·m.
    pub tau1: Vec<f64>,
    /// Winch torque τ_m2 (applied), N·m.
    pub tau2: Vec<f64>,
    /// Gantry torque τ_m3 (applied), N·m.
    pub tau3: Vec<f64>,
}

impl BwsSeries {
    /// (column name, values) in output order.
    pub fn columns(&self) -> Vec<(&'static str, &Vec<f64>)> {
        vec![
            ("t", &self.t),
            ("x_p", &self.x_p),
            ("z_p", &self.z_p),
            ("x", &self.x),
            ("theta", &self.theta),
            ("F_r", &self.f_r),
            ("F_d", &self.f_d),
            ("F_s", &self.f_s),
            ("x_l", &self.x_l),
            ("x_r", &self.x_r),
            ("theta2", &self.theta2),
            ("tau1", &self.tau1),
            ("tau2", &self.tau2),
            ("tau3", &self.tau3),
        ]
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct BwsRun {
    /// The metrics (the `metrics.json` object).
    pub metrics: BwsMetrics,
    /// The time series, when recorded.
    pub series: Option<BwsSeries>,
    /// The final plant state.
    pub final_state: PlantState,
    /// The final applied torques.
    pub final_torques: Torques,
}

impl BwsRun {
    /// The `metrics.json` object.
    pub fn to_json(&self) -> serde_json::Value {
        self.metrics.to_json()
    }
}

/// The discrete state of the lanes' closed loops that is not the controllers': the safety
/// monitor and its events, the metrics, the recorded series and how each run ended. Written
/// over the lane type like the plant: a control tick updates every lane at once, masked.
struct Control<F: Real> {
    safety: SafetyMonitor<F>,
    /// `bws.safety.halt`, per lane.
    halt: F::Mask,
    metrics: Accumulator<F>,
    /// Per lane; recorded only by a one-configuration run.
    series: Vec<Option<BwsSeries>>,
    /// Time of a runaway, per lane; NaN if none.
    runaway_at: F,
    /// Time of a halting safety stop, per lane; NaN if none.
    halted_at: F,
}

crate::lane_splice!(Control {
    safety,
    halt,
    metrics,
    series,
    runaway_at,
    halted_at
});

/// The closed loop of a batch of configurations in lockstep as a [`LaneSystem`]: the plant and
/// the three controllers, the safety monitor and the metrics of each lane computed together. The
/// lanes share the plant step, the control rate (and the number of plant steps), the switching
/// function, the bounds and the winch brake; each lane has its scenario and its own time (the
/// patient's motion computed once and splatted where the lanes run one scenario at one time,
/// [`LaneScenarios`]).
struct Loop<'a, F: Real> {
    plant: Plant<F>,
    scenario: LaneScenarios<'a>,
    tau: Torques<F>,
    rope_angle: RopeAngleController<F>,
    rope_force: RopeForceController<F>,
    plate_position: PlatePositionController<F>,
    /// Desired vertical force after the safety clamp F_d, N.
    f_d: F,
    runaway_force: F,
    runaway_tan: F,
    runaway_torque: F,
    /// Control period T_c, s.
    tc: f64,
    steps_per_tick: usize,
    /// Plant steps left until the next control tick.
    until_tick: usize,
    control: Control<F>,
    /// Each lane's configuration and scenario name (for its metrics).
    jobs: Vec<BwsJob<'a>>,
    /// Record the time series (a one-configuration run).
    record: bool,
}

crate::lane_splice!(Loop<'_> {
    plant,
    tau,
    rope_angle,
    rope_force,
    plate_position,
    f_d,
    runaway_force,
    runaway_tan,
    runaway_torque,
    control,
    jobs
});

impl<F: Real> LaneSystem<F, N> for Loop<'_, F> {
    /// The patient's position (x_p, z_p), the plant's only exogenous input, per lane.
    type Input = (F, F);

    #[inline(always)]
    fn input(&self, t: F) -> (F, F) {
        self.scenario.position(t)
    }

    #[inline(always)]
    fn derivative(&self, _t: F, x: &[F; N], &(x_p, z_p): &(F, F)) -> [F; N] {
        self.plant.derivative(x, &self.tau, x_p, z_p)
    }

    #[inline(always)]
    fn after_step(
        &mut self,
        _t0: F,
        _x0: &[F; N],
        t1: F,
        x1: &mut [F; N],
        u1: &(F, F),
        active: F::Mask,
    ) -> F::Mask {
        // Inlined into the driver's loop, the control tick too (so that the 4-lane instance runs
        // it in AVX2 registers).
        self.until_tick -= 1;
        if self.until_tick != 0 {
            return F::Mask::splat(false);
        }
        self.until_tick = self.steps_per_tick;
        self.control_tick(t1, x1, *u1, active)
    }
}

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
struct Fresh<'a, F: Real> {
    sys: Loop<'a, F>,
    setup_x0: [f64; N],
}

impl<'a, F: Real> Loop<'a, F> {
    /// `job` in every lane at t = 0, before its first tick (just-taut rope, the patient at p0).
    fn fresh(job: &BwsJob<'a>, record: bool) -> Fresh<'a, F> {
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
    fn first_tick(&mut self, x0: &[F; N]) -> bool {
        let t = F::splat(0.0);
        let p0 = self.patient_sample(t);
        let out0 = self.plant.outputs(x0, p0.x, p0.z);
        let all = F::Mask::splat(true);
        self.tick(t, &p0, x0, &out0, all).lane(0)
    }
}

impl<F: Real> Loop<'_, F> {
    /// The step that ends on a control tick at `t1` in state `x1`, the patient at `u1`: sensors,
    /// metrics (sampled at the control rate), then [`Loop::tick`]. Returns the lanes that stop
    /// (runaway or a halting safety event).
    #[inline(always)]
    fn control_tick(&mut self, t1: F, x1: &[F; N], u1: (F, F), active: F::Mask) -> F::Mask {
        let out = self.plant.outputs(x1, u1.0, u1.1);
        // Runaway: forces or rope angle far beyond anything physical → diverged.
        let runaway = out
            .f_r
            .gt(self.runaway_force)
            .or(out.f_s.gt(self.runaway_force))
            .or(out.tan.abs().gt(self.runaway_tan));
        let c = &mut self.control;
        c.metrics.observe(
            active,
            t1,
            self.tc,
            out.f_r,
            out.cos,
            out.tan,
            x1[ix::XR],
            out.ds2,
        );
        let mut stop = active.and(runaway);
        c.runaway_at = F::select(stop, t1, c.runaway_at);
        let live = active.and(stop.not());
        if live.any() {
            let p = self.patient_sample(t1);
            stop = stop.or(self.tick(t1, &p, x1, &out, live));
        }
        stop
    }

    /// Each lane's patient position, velocity and acceleration at its time `t`.
    #[inline(always)]
    fn patient_sample(&self, t: F) -> PatientLanes<F> {
        self.scenario.sample(t)
    }

    /// One control tick at time `t` of the lanes in `live` on the measured state `s` with the
    /// patient at `p`: safety, the three laws, hold. Returns the lanes that stop.
    #[inline(always)]
    fn tick(
        &mut self,
        t: F,
        p: &PatientLanes<F>,
        s: &[F; N],
        out: &Outputs<F>,
        live: F::Mask,
    ) -> F::Mask {
        let force_error = out.f_r * out.cos - self.f_d;
        let event = self
            .control
            .safety
            .check(live, t, out.tan, force_error, s[ix::XR]);

        let (rope_force, plate_position) = (self.rope_force, self.plate_position);
        let tau3 = self.rope_angle.update(
            self.tc,
            &RopeAngleMeasurement {
                x_p: p.x,
                xd_p: p.xd,
                xdd_p: p.xdd,
                x: s[ix::X],
                xd: s[ix::XD],
                f_r: out.f_r,
                sin_theta: out.sin,
            },
        );
        let tau1 = self.rope_force.update(
            self.tc,
            &RopeForceMeasurement {
                f_d: self.f_d,
                cos_theta: out.cos,
                f_r: out.f_r,
                ds: out.ds,
                xd_l: s[ix::XLD],
                xd_r: s[ix::XRD],
            },
        );
        let tau2 = if self.plant.winch_braked {
            F::splat(0.0)
        } else {
            self.plate_position.update(
                self.tc,
                &PlatePositionMeasurement {
                    x_r: s[ix::XR],
                    xd_r: s[ix::XRD],
                    theta2: s[ix::TH2],
                    theta2_d: s[ix::TH2D],
                    f_r: out.f_r,
                },
            )
        };
        if !live.all() {
            // The lanes that ended keep their controllers' state.
            self.rope_force.keep(live, &rope_force);
            self.plate_position.keep(live, &plate_position);
        }
        let lim = self.plant.limits;
        // A non-finite or absurd command means the discrete loop has gone unstable (e.g. the
        // reference filter at ω·T_c ≥ 0.83, or the sliding gains at too slow a rate): diverged.
        let runaway = |v: F, l: F| v.is_finite().not().or(v.abs().gt(self.runaway_torque * l));
        let runaway = runaway(tau1, lim.cylinder)
            .or(runaway(tau2, lim.winch))
            .or(runaway(tau3, lim.gantry));
        let ok = live.and(runaway.not());
        let sat = |v: F, l: F| (v.clamp(-l, l), v.abs().ge(l));
        let (c1, s1) = sat(tau1, lim.cylinder);
        let (c2, s2) = sat(tau2, lim.winch);
        let (c3, s3) = sat(tau3, lim.gantry);
        self.tau = Torques {
            cylinder: F::select(ok, c1, self.tau.cylinder),
            winch: F::select(ok, c2, self.tau.winch),
            gantry: F::select(ok, c3, self.tau.gantry),
        };
        let braked = F::Mask::splat(self.plant.winch_braked);
        let c = &mut self.control;
        let runaway = live.and(runaway);
        c.runaway_at = F::select(runaway, t, c.runaway_at);
        c.metrics.tick(ok, [s1, s2.and(braked.not()), s3]);
        if c.series.iter().any(Option::is_some) {
            for (i, r) in c.series.iter_mut().enumerate() {
                if let Some(r) = r.as_mut().filter(|_| ok.lane(i)) {
                    record(r, t.lane(i), p, s, out, self.f_d, &self.tau, i);
                }
            }
        }
        let halted = ok.and(event).and(c.halt);
        c.halted_at = F::select(halted, t, c.halted_at);
        runaway.or(halted)
    }
}

/// Append lane `i` of a control tick at `t` to its recorded series.
#[allow(clippy::too_many_arguments)]
fn record<F: Real>(
    r: &mut BwsSeries,
    t: f64,
    p: &PatientLanes<F>,
    s: &[F; N],
    out: &Outputs<F>,
    f_d: F,
    tau: &Torques<F>,
    i: usize,
) {
    let o = Outputs {
        sin: out.sin.lane(i),
        cos: out.cos.lane(i),
        ..Outputs::default()
    };
    r.t.push(t);
    r.x_p.push(p.x.lane(i));
    r.z_p.push(p.z.lane(i));
    r.x.push(s[ix::X].lane(i));
    r.theta.push(o.theta());
    r.f_r.push(out.f_r.lane(i));
    r.f_d.push(f_d.lane(i));
    r.f_s.push(out.f_s.lane(i));
    r.x_l.push(s[ix::XL].lane(i));
    r.x_r.push(s[ix::XR].lane(i));
    r.theta2.push(s[ix::TH2].lane(i));
    r.tau1.push(tau.cylinder.lane(i));
    r.tau2.push(tau.winch.lane(i));
    r.tau3.push(tau.gantry.lane(i));
}

/// Simulate the configured scenario; with `record` the time series is kept (one row per control
/// tick). Divergence is reported in the metrics, never as a panic or NaN figures; the only error
/// is an unreadable CSV patient motion.
pub fn simulate(cfg: &BwsConfig, record: bool) -> Result<BwsRun, CsvError> {
    let scenario = Scenario::new(cfg)?;
    Ok(simulate_scenario(
        cfg,
        &scenario,
        cfg.scenario.kind.name(),
        record,
    ))
}

/// Simulate a scenario built elsewhere (e.g. the coupled gait of [`crate::full`]) with the
/// plant, controllers and safety of `cfg`; `name` is the scenario's name in the metrics.
/// `cfg.scenario` is not read.
pub fn simulate_scenario(cfg: &BwsConfig, scenario: &Scenario, name: &str, record: bool) -> BwsRun {
    // The one-lane instance of the batch kernel (compiled with FMA where the CPU has it).
    run_jobs(&[(cfg, scenario, name)], 1, record)
        .pop()
        .expect("one run")
}

/// The plant step's bits, the steps per control tick, position control on, the switching
/// function and the bounds.
type LockstepKey = (u64, usize, bool, Switching, Bounds);

/// What a batch must share to run in lockstep: the plant step, the plant steps per control
/// tick, the winch brake (position control off), the switching function and the bounds of the
/// sliding-mode laws. The scenario (motion, pretension, start height, duration) is per lane.
fn lockstep_key(cfg: &BwsConfig) -> LockstepKey {
    (
        cfg.control.plant_step.to_bits(),
        cfg.control.steps_per_tick().unwrap_or(1),
        cfg.position_control.enabled,
        cfg.control.switching,
        cfg.control.bounds,
    )
}

/// Simulate a batch of configurations, up to `width` (1, 2 or 4, [`crate::core::lanes`]) in
/// lockstep: result `i` is bit for bit [`simulate`]`(cfgs[i], false)`. The runs stream through
/// the lanes ([`crate::core::stream`]): grouped by what the lockstep shares
/// ([`lockstep_key`]), the runs of one scenario together and the longest first, a lane taking
/// the next run the moment its run ends. No time series is recorded.
pub fn simulate_batch(cfgs: &[&BwsConfig], width: usize) -> Vec<Result<BwsRun, CsvError>> {
    let scenarios: Vec<Result<Scenario, CsvError>> =
        cfgs.iter().map(|c| Scenario::new(c)).collect();
    let runs: Vec<(&BwsConfig, &Scenario, &str)> = cfgs
        .iter()
        .zip(&scenarios)
        .filter_map(|(c, sc)| Some((*c, sc.as_ref().ok()?, c.scenario.kind.name())))
        .collect();
    let mut done = run_jobs(&runs, width, false).into_iter();
    scenarios
        .into_iter()
        .map(|sc| match sc {
            Ok(_) => Ok(done.next().expect("a run per scenario")),
            Err(e) => Err(e),
        })
        .collect()
}

/// The plant steps of a run of `cfg` on `scenario`: round(duration / plant step).
fn plant_steps(cfg: &BwsConfig, scenario: &Scenario) -> usize {
    (scenario.duration / cfg.control.plant_step).round() as usize
}

/// Simulate configurations each on its own scenario (the coupled gaits of [`crate::full`]),
/// up to `width` (1, 2 or 4) in lockstep, each `(cfg, scenario, name)` as in
/// [`simulate_scenario`]: result `i` is bit for bit
/// [`simulate_scenario`]`(cfg, scenario, name, false)`. The lanes of a lockstep may run
/// different scenarios; they share the [`lockstep_key`]. No time series is recorded.
pub fn simulate_scenarios_batch(
    runs: &[(&BwsConfig, &Scenario, &str)],
    width: usize,
) -> Vec<BwsRun> {
    run_jobs(runs, width, false)
}

/// One run queued for a lane: its configuration, scenario (and the scenario's number in the
/// batch: equal numbers, equal scenarios), scenario name, plant steps and motion table.
#[derive(Clone)]
struct BwsJob<'a> {
    cfg: &'a BwsConfig,
    scenario: &'a Scenario,
    name: &'a str,
    id: usize,
    steps: usize,
    table: Option<Arc<MotionTable>>,
}

/// The BWS as a [`BatchModel`].
struct BwsBatch<'a> {
    record: bool,
    _jobs: PhantomData<&'a ()>,
}

impl<'a> BatchModel<N> for BwsBatch<'a> {
    type Job = BwsJob<'a>;
    type Result = BwsRun;
    type Lanes<F: Real> = Loop<'a, F>;
    fn lanes<F: Real>(&self, first: &BwsJob<'a>) -> Loop<'a, F> {
        Loop::fresh(first, self.record).sys
    }
    fn dt(&self, first: &BwsJob<'a>) -> f64 {
        first.cfg.control.plant_step
    }
}

/// Stream `runs` through lanes of up to `width`; a walking scenario that two or more runs
/// share reads its motion from a table ([`MotionTable::shared`]), another one the table the
/// process keeps, if any ([`MotionTable::kept`]).
fn run_jobs(runs: &[(&BwsConfig, &Scenario, &str)], width: usize, record: bool) -> Vec<BwsRun> {
    // Each run's scenario number: the first run's index with an equal scenario.
    let ids: Vec<usize> = (0..runs.len())
        .map(|i| {
            let s = runs[i].1;
            (0..i)
                .find(|&j| std::ptr::eq(runs[j].1, s) || *runs[j].1 == *s)
                .unwrap_or(i)
        })
        .collect();
    let mut tables: Vec<Option<Option<Arc<MotionTable>>>> = vec![None; runs.len()];
    let jobs = runs
        .iter()
        .enumerate()
        .map(|(i, &(cfg, scenario, name))| {
            let steps = plant_steps(cfg, scenario);
            let id = ids[i];
            let dt = cfg.control.plant_step;
            let table = tables[id]
                .get_or_insert_with(|| {
                    if ids.iter().filter(|&&j| j == id).count() >= 2 || runs.len() == 1 {
                        MotionTable::shared(scenario, dt, steps)
                    } else {
                        MotionTable::kept(scenario, dt, steps)
                    }
                })
                .clone();
            let job = BwsJob {
                cfg,
                scenario,
                name,
                id,
                steps,
                table,
            };
            (lockstep_key(cfg), id, steps, job)
        })
        .collect();
    let model = BwsBatch {
        record,
        _jobs: PhantomData,
    };
    run_batch(&model, jobs, width)
}

/// One lane's patient motion: its scenario, read from the process's table of it where there is
/// one (walking, [`MotionTable`]), else computed.
#[derive(Clone)]
struct LaneMotion<'a> {
    scenario: &'a Scenario,
    table: Option<Arc<MotionTable>>,
    /// Half a step past the run's last time n·dt: the lane reads no later time.
    end: f64,
    /// The position and the sample at n·dt, which an ended lane is given (a frozen lane's
    /// right-hand side is still evaluated in the lockstep: at its own final input it stays
    /// the tame value it was, where a made-up input could send it to a slow path).
    end_position: (f64, f64),
    end_sample: PatientSample,
}

impl<'a> LaneMotion<'a> {
    /// The motion of `job` for its run of plant steps of `dt`.
    fn new(job: &BwsJob<'a>, dt: f64) -> Self {
        let (scenario, n_steps) = (job.scenario, job.steps);
        LaneMotion {
            scenario,
            table: job.table.clone(),
            end: (n_steps as f64 + 0.5) * dt,
            end_position: scenario.position(n_steps as f64 * dt),
            end_sample: scenario.sample(n_steps as f64 * dt),
        }
    }

    /// Does the lane's run read the motion at `t`? (Not once it has ended: the driver still
    /// evaluates the input for it, which the frozen lane never uses; it is given its final
    /// input instead, and the motion is not computed.)
    #[inline(always)]
    fn runs_at(&self, t: f64) -> bool {
        t <= self.end
    }

    /// [`Scenario::position`].
    #[inline(always)]
    fn position(&self, t: f64) -> (f64, f64) {
        match &self.table {
            Some(m) => m.position(t),
            None => self.scenario.position(t),
        }
    }

    /// [`Scenario::sample`].
    #[inline(always)]
    fn sample(&self, t: f64) -> PatientSample {
        match &self.table {
            Some(m) => m.sample(t),
            None => self.scenario.sample(t),
        }
    }
}

/// The scenarios of a lockstep's lanes, one per lane, each lane at its own time.
struct LaneScenarios<'a> {
    motions: Vec<LaneMotion<'a>>,
    /// Each lane's scenario number ([`BwsJob::id`]).
    ids: Vec<usize>,
    /// Every lane runs one scenario: at one time, the patient's motion is computed (or looked
    /// up) once and splatted.
    shared: bool,
    /// Every lane's motion is sampled (the coupled gaits) on one grid after one pretension:
    /// at one time, the segment is located once, the Hermite computed in lanes.
    sampled: Option<(f64, Vec<&'a Sampled>)>,
}

impl<'a> LaneScenarios<'a> {
    /// `job`'s scenario in each of `lanes` lanes, for its run of plant steps of `dt`.
    fn new(job: &BwsJob<'a>, lanes: usize, dt: f64) -> Self {
        let mut s = LaneScenarios {
            motions: vec![LaneMotion::new(job, dt); lanes],
            ids: vec![job.id; lanes],
            shared: true,
            sampled: None,
        };
        s.share();
        s
    }

    /// Lane `l` of `from` into `self`.
    fn splice(&mut self, l: usize, from: &mut Self) {
        std::mem::swap(&mut self.motions[l], &mut from.motions[l]);
        self.ids[l] = from.ids[l];
        self.share();
    }

    /// What the lanes' motions share.
    fn share(&mut self) {
        self.shared = self.ids.iter().all(|&i| i == self.ids[0]);
        let s0 = self.motions[0].scenario;
        self.sampled = match &s0.motion {
            Motion::Sampled(m0) => self
                .motions
                .iter()
                .map(|lm| match &lm.scenario.motion {
                    Motion::Sampled(m)
                        if m.same_grid(m0)
                            && lm.scenario.pretension.to_bits() == s0.pretension.to_bits() =>
                    {
                        Some(m)
                    }
                    _ => None,
                })
                .collect::<Option<Vec<&Sampled>>>()
                .map(|ms| (s0.pretension, ms)),
            _ => None,
        };
    }

    /// The lanes' common time, if they are at one.
    #[inline(always)]
    fn one_time<F: Real>(t: F) -> Option<f64> {
        let t0 = t.lane(0);
        (F::LANES == 1 || t.eq_lanes(F::splat(t0)).all()).then_some(t0)
    }

    /// Each lane's patient position at its time `t`.
    #[inline(always)]
    fn position<F: Real>(&self, t: F) -> (F, F) {
        if let Some(t0) = Self::one_time(t) {
            if self.shared {
                let (x_p, z_p) = self.motions[0].position(t0);
                return (F::splat(x_p), F::splat(z_p));
            }
            if let Some((pretension, motions)) = &self.sampled {
                return Sampled::position_lanes(motions, t0 - pretension);
            }
        }
        let (mut x_p, mut z_p) = (F::splat(0.0), F::splat(0.0));
        for (i, m) in self.motions.iter().enumerate() {
            let ti = t.lane(i);
            let (x, z) = if m.runs_at(ti) {
                m.position(ti)
            } else {
                m.end_position
            };
            x_p.set_lane(i, x);
            z_p.set_lane(i, z);
        }
        (x_p, z_p)
    }

    /// Each lane's patient position, velocity and acceleration at its time `t`.
    #[inline(always)]
    fn sample<F: Real>(&self, t: F) -> PatientLanes<F> {
        if let Some(t0) = Self::one_time(t) {
            if self.shared {
                return PatientLanes::splat(&self.motions[0].sample(t0));
            }
            if let Some((pretension, motions)) = &self.sampled {
                return Sampled::sample_lanes(motions, t0 - pretension);
            }
        }
        let mut p = PatientLanes::splat(&PatientSample::default());
        for (i, m) in self.motions.iter().enumerate() {
            let ti = t.lane(i);
            let sample = if m.runs_at(ti) {
                m.sample(ti)
            } else {
                m.end_sample
            };
            p.set_lane(i, &sample);
        }
        p
    }
}

/// One configuration's plant, controllers and discrete state at rest on a scenario, before the
/// lanes of a batch are gathered.
#[derive(Clone)]
struct Setup {
    plant: Plant,
    x0: [f64; N],
    rope_angle: RopeAngleController,
    rope_force: RopeForceController,
    plate_position: PlatePositionController,
    f_d: f64,
    runaway_force: f64,
    runaway_tan: f64,
    runaway_torque: f64,
    limits: SafetyLimits,
    halt: bool,
    metrics: AccumulatorSetup,
    series: Option<BwsSeries>,
}

impl Setup {
    /// `cfg` on `scenario`, the patient at `p0` at t = 0 (just-taut rope).
    fn new(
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
