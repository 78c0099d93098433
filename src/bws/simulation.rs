//! The closed-loop body-weight-support simulation of [B]: the plant of `docs/model.md` §2 integrated
//! by RK4 at its own step through [`crate::core::run_lanes`], the three controllers of
//! §3 sampled at their own rate with zero-order hold, the safety monitor (B11–B14) and the
//! metrics, for one scenario. One configuration ([`simulate`]) is the one-lane instance of the
//! batch ([`simulate_batch`]): the plants of a batch are integrated in lockstep, each lane with
//! its own parameters (and in [`simulate_scenarios_batch`] its own scenario), and the control
//! tick — controllers, safety, metrics — runs in lockstep too, masked per lane.

use std::sync::Arc;

use serde::Serialize;

use super::cap::{LaneCap, LaneCaps};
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
use crate::core::cap::{CapCheck, CappedAt};
use crate::core::{
    dispatch, dispatch_chunks, lockstep_order, run_lanes, LaneKernel, LaneSystem, Mask, Outcome,
    Real,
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
    /// Where the run was capped ([`crate::core::cap`]), if it was.
    pub capped: Option<CappedAt>,
}

impl BwsRun {
    /// The `metrics.json` object.
    pub fn to_json(&self) -> serde_json::Value {
        let mut m = self.metrics.to_json();
        if let Some(c) = self.capped {
            crate::core::cap::mark_capped(&mut m, c);
        }
        m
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

/// The closed loop of a batch of configurations in lockstep as a [`LaneSystem`]: the plant and
/// the three controllers, the safety monitor and the metrics of each lane computed together. The
/// lanes share the plant step, the control rate (and the number of plant steps), the switching
/// function, the bounds and the winch brake; each lane has its scenario (the patient's motion
/// computed once and splatted when they are all one, [`LaneScenarios`]).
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
    cap: LaneCaps<'a>,
}

impl<F: Real> LaneSystem<F, N> for Loop<'_, F> {
    /// The patient's position (x_p, z_p), the plant's only exogenous input, per lane.
    type Input = (F, F);

    #[inline(always)]
    fn input(&self, t: f64) -> (F, F) {
        match &self.scenario {
            LaneScenarios::Shared(m) => {
                let (x_p, z_p) = m.position(t);
                (F::splat(x_p), F::splat(z_p))
            }
            LaneScenarios::Sampled {
                pretension,
                motions,
            } => Sampled::position_lanes(motions, t - pretension),
            LaneScenarios::PerLane(ms) => {
                let (mut x_p, mut z_p) = (F::splat(0.0), F::splat(0.0));
                for (i, m) in ms.iter().enumerate() {
                    let (x, z) = if m.runs_at(t) {
                        m.position(t)
                    } else {
                        m.end_position
                    };
                    x_p.set_lane(i, x);
                    z_p.set_lane(i, z);
                }
                (x_p, z_p)
            }
        }
    }

    #[inline(always)]
    fn derivative(&self, _t: f64, x: &[F; N], &(x_p, z_p): &(F, F)) -> [F; N] {
        self.plant.derivative(x, &self.tau, x_p, z_p)
    }

    #[inline(always)]
    fn after_step(
        &mut self,
        _t0: f64,
        _x0: &[F; N],
        t1: f64,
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

impl<F: Real> Loop<'_, F> {
    /// The step that ends on a control tick at `t1` in state `x1`, the patient at `u1`: sensors,
    /// metrics (sampled at the control rate), then [`Loop::tick`]. Returns the lanes that stop
    /// (runaway or a halting safety event).
    #[inline(always)]
    fn control_tick(&mut self, t1: f64, x1: &[F; N], u1: (F, F), active: F::Mask) -> F::Mask {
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
        c.runaway_at = F::select(stop, F::splat(t1), c.runaway_at);
        let live = active.and(stop.not());
        if live.any() {
            let p = self.patient_sample(t1);
            stop = stop.or(self.tick(t1, &p, x1, &out, live));
        }
        if self.cap.due() {
            let c = &self.control;
            let partial = |i, name: &str, pc| {
                let estops = c.safety.events(i).to_vec();
                let mut m = c.metrics.clone();
                m.finish(i, Status::Ok, t1, None, None, name, pc, estops)
                    .to_json()
            };
            stop = stop.or(self.cap.check::<F>(t1, active.and(stop.not()), partial));
        }
        stop
    }

    /// Each lane's patient position, velocity and acceleration at time `t`.
    #[inline(always)]
    fn patient_sample(&self, t: f64) -> PatientLanes<F> {
        match &self.scenario {
            LaneScenarios::Shared(m) => PatientLanes::splat(&m.sample(t)),
            LaneScenarios::Sampled {
                pretension,
                motions,
            } => Sampled::sample_lanes(motions, t - pretension),
            LaneScenarios::PerLane(ms) => {
                let mut p = PatientLanes::splat(&PatientSample::default());
                for (i, m) in ms.iter().enumerate() {
                    let sample = if m.runs_at(t) {
                        m.sample(t)
                    } else {
                        m.end_sample
                    };
                    p.set_lane(i, &sample);
                }
                p
            }
        }
    }

    /// One control tick at time `t` of the lanes in `live` on the measured state `s` with the
    /// patient at `p`: safety, the three laws, hold. Returns the lanes that stop.
    #[inline(always)]
    fn tick(
        &mut self,
        t: f64,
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
        c.runaway_at = F::select(runaway, F::splat(t), c.runaway_at);
        c.metrics.tick(ok, [s1, s2.and(braked.not()), s3]);
        if c.series.iter().any(Option::is_some) {
            for (i, r) in c.series.iter_mut().enumerate() {
                if let Some(r) = r.as_mut().filter(|_| ok.lane(i)) {
                    record(r, t, p, s, out, self.f_d, &self.tau, i);
                }
            }
        }
        let halted = ok.and(event).and(c.halt);
        c.halted_at = F::select(halted, F::splat(t), c.halted_at);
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
    let batch = Batch {
        runs: vec![(cfg, scenario, name, None)],
        record,
    };
    dispatch(1, batch).pop().expect("one run")
}

/// One run of a batch: its configuration, scenario, scenario name and cap rule.
type Run<'a> = (
    &'a BwsConfig,
    &'a Scenario,
    &'a str,
    Option<&'a CapCheck<'a>>,
);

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
/// lockstep: result `i` is bit for bit [`simulate`]`(cfgs[i], false)`. Configurations are
/// grouped by what the lockstep shares ([`lockstep_key`]: `control.plant_step`, the control
/// rate's steps per tick, `control.switching`, `control.bounds` and
/// `position_control.enabled`); the scenarios, durations too, may differ lane by lane. Within
/// a group the runs of one scenario are kept together (their lanes share the patient's motion),
/// the longest scenarios first ([`lockstep_order`]), and the group runs in batches of `width`,
/// a shorter last one at the narrowest width that holds it ([`width_for`]; padded with
/// inactive lanes). No time series is recorded.
///
/// [`width_for`]: crate::core::width_for
pub fn simulate_batch(cfgs: &[&BwsConfig], width: usize) -> Vec<Result<BwsRun, CsvError>> {
    simulate_batch_capped(cfgs, width, &[])
}

/// [`simulate_batch`] with a cap rule per configuration (`caps[i]` for `cfgs[i]`; missing:
/// none): a lane whose rule fires stops there ([`crate::core::cap`]), its run marked
/// [`BwsRun::capped`]; every other lane is bit for bit its uncapped run.
pub fn simulate_batch_capped(
    cfgs: &[&BwsConfig],
    width: usize,
    caps: &[Option<&CapCheck<'_>>],
) -> Vec<Result<BwsRun, CsvError>> {
    let mut out: Vec<Option<Result<BwsRun, CsvError>>> = (0..cfgs.len()).map(|_| None).collect();
    let scenarios: Vec<Result<Scenario, CsvError>> =
        cfgs.iter().map(|c| Scenario::new(c)).collect();
    let keyed = scenarios.iter().enumerate().filter_map(|(i, sc)| {
        let sc = sc.as_ref().ok()?;
        Some((i, lockstep_key(cfgs[i]), sc, plant_steps(cfgs[i], sc)))
    });
    for (_, members) in lockstep_order(keyed) {
        let runs: Vec<Run> = members
            .iter()
            .filter_map(|&i| {
                let sc = scenarios[i].as_ref().ok()?;
                let cap = caps.get(i).copied().flatten();
                Some((cfgs[i], sc, cfgs[i].scenario.kind.name(), cap))
            })
            .collect();
        for (&i, r) in members.iter().zip(run_group(&runs, width)) {
            out[i] = Some(Ok(r));
        }
    }
    for (i, sc) in scenarios.into_iter().enumerate() {
        if let Err(e) = sc {
            out[i] = Some(Err(e));
        }
    }
    out.into_iter()
        .map(|r| r.expect("every configuration run"))
        .collect()
}

/// The plant steps of a run of `cfg` on `scenario`: round(duration / plant step).
fn plant_steps(cfg: &BwsConfig, scenario: &Scenario) -> usize {
    (scenario.duration / cfg.control.plant_step).round() as usize
}

/// Simulate configurations each on its own scenario (the coupled gaits of [`crate::full`]),
/// up to `width` (1, 2 or 4) in lockstep, each `(cfg, scenario, name)` as in
/// [`simulate_scenario`]: result `i` is bit for bit
/// [`simulate_scenario`]`(cfg, scenario, name, false)`. The lanes of a batch may run different
/// scenarios (their pretension, start height, motion and duration are per lane: the safety
/// monitor and the metrics hold them per lane); they share the [`lockstep_key`]. Within such a
/// group the runs of one length (plant steps round(duration / plant step)) are kept together,
/// the longest first ([`lockstep_order`]; a gait that diverges shortens its coupled motion),
/// and the group runs in batches of `width`, a shorter last one at the narrowest width that
/// holds it ([`width_for`]). No time series is recorded.
///
/// [`width_for`]: crate::core::width_for
pub fn simulate_scenarios_batch(
    runs: &[(&BwsConfig, &Scenario, &str)],
    width: usize,
) -> Vec<BwsRun> {
    let mut out: Vec<Option<BwsRun>> = (0..runs.len()).map(|_| None).collect();
    let keyed = runs
        .iter()
        .enumerate()
        .map(|(i, &(cfg, scenario, _))| (i, lockstep_key(cfg), (), plant_steps(cfg, scenario)));
    for (_, members) in &lockstep_order(keyed) {
        let group: Vec<Run> = members
            .iter()
            .map(|&i| (runs[i].0, runs[i].1, runs[i].2, None))
            .collect();
        for (&i, r) in members.iter().zip(run_group(&group, width)) {
            out[i] = Some(r);
        }
    }
    out.into_iter()
        .map(|r| r.expect("every configuration run"))
        .collect()
}

/// Run a group that can share a lockstep in batches of `width`; a short one at the narrowest
/// width that holds it.
fn run_group(runs: &[Run], width: usize) -> Vec<BwsRun> {
    dispatch_chunks(runs, width, |part| Batch {
        runs: part.to_vec(),
        record: false,
    })
}

/// A group of configurations that can share a lockstep, each with its scenario and scenario
/// name, as a [`LaneKernel`]: batches of the lane width.
struct Batch<'a> {
    runs: Vec<Run<'a>>,
    /// Record the time series (a one-configuration run).
    record: bool,
}

impl LaneKernel for Batch<'_> {
    type Output = Vec<BwsRun>;
    #[inline(always)]
    fn run<F: Real>(self) -> Vec<BwsRun> {
        let mut out = Vec::with_capacity(self.runs.len());
        for chunk in self.runs.chunks(F::LANES) {
            out.extend(simulate_lanes::<F>(chunk, self.record));
        }
        out
    }
}

/// One lane's patient motion: its scenario, read from the process's table of it where there is
/// one (walking, [`MotionTable`]), else computed.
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
    /// The motion of `scenario` for a run of `n_steps` plant steps of `dt`, read from its table
    /// (built if need be: [`MotionTable::shared`]) if `build`, else from the one the process
    /// keeps, if any ([`MotionTable::kept`]).
    fn new(scenario: &'a Scenario, dt: f64, n_steps: usize, build: bool) -> Self {
        let table = if build {
            MotionTable::shared(scenario, dt, n_steps)
        } else {
            MotionTable::kept(scenario, dt, n_steps)
        };
        LaneMotion {
            scenario,
            table,
            end: (n_steps as f64 + 0.5) * dt,
            end_position: scenario.position(n_steps as f64 * dt),
            end_sample: scenario.sample(n_steps as f64 * dt),
        }
    }

    /// Does the lane's run read the motion at `t`? (Not once a shorter lane has ended: the
    /// driver still evaluates the batch's input for it, which the frozen lane never uses; it
    /// is given its final input instead, and the motion is not computed.)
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

/// The scenarios of a batch's lanes.
enum LaneScenarios<'a> {
    /// One scenario for every lane: the patient's motion is computed (or looked up) once and
    /// splatted.
    Shared(LaneMotion<'a>),
    /// Sampled motions (the coupled gaits) on one grid after one pretension, one per lane (a
    /// padding lane repeats the first): the segment located once, the Hermite in lanes.
    Sampled {
        /// t_pre, s.
        pretension: f64,
        motions: Vec<&'a Sampled>,
    },
    /// One per lane (a padding lane repeats the first), computed (or looked up) lane by lane;
    /// the scenarios may differ in everything, their durations too.
    PerLane(Vec<LaneMotion<'a>>),
}

impl<'a> LaneScenarios<'a> {
    /// The lanes' scenarios `scenarios` (at most `lanes`; padded with the first), each for a run
    /// of its own plant steps of `dt` ([`plant_steps`]).
    fn new(scenarios: &[(&'a Scenario, usize)], lanes: usize, dt: f64) -> Self {
        let (s0, n0) = scenarios[0];
        if scenarios
            .iter()
            .all(|(s, _)| std::ptr::eq(*s, s0) || **s == *s0)
        {
            return LaneScenarios::Shared(LaneMotion::new(s0, dt, n0, true));
        }
        let padded = (0..lanes).map(|i| scenarios.get(i).copied().unwrap_or((s0, n0)));
        if let Motion::Sampled(m0) = &s0.motion {
            let on_grid: Option<Vec<&Sampled>> = padded
                .clone()
                .map(|(s, _)| match &s.motion {
                    Motion::Sampled(m)
                        if m.same_grid(m0) && s.pretension.to_bits() == s0.pretension.to_bits() =>
                    {
                        Some(m)
                    }
                    _ => None,
                })
                .collect();
            if let Some(motions) = on_grid {
                return LaneScenarios::Sampled {
                    pretension: s0.pretension,
                    motions,
                };
            }
        }
        LaneScenarios::PerLane(
            padded
                .map(|(s, n)| LaneMotion::new(s, dt, n, false))
                .collect(),
        )
    }
}

/// Run up to `F::LANES` configurations (each with its scenario and scenario name, one
/// [`lockstep_key`]) in lockstep, each lane for its own scenario's duration ([`plant_steps`]):
/// a lane that ends first is masked while the others go on. The missing lanes are padding (a
/// copy of the first, never active).
#[inline(always)]
fn simulate_lanes<F: Real>(runs: &[Run], record: bool) -> Vec<BwsRun> {
    let cfg0 = runs[0].0;
    let dt = cfg0.control.plant_step;
    let steps_per_tick = cfg0.control.steps_per_tick().unwrap_or(1);
    let steps: Vec<usize> = runs.iter().map(|r| plant_steps(r.0, r.1)).collect();
    debug_assert!(runs.iter().all(|r| lockstep_key(r.0) == lockstep_key(cfg0)));

    // Each lane's setup and initial state (just-taut rope at t = 0, the patient at p0).
    let mut setups: Vec<Setup> = runs
        .iter()
        .zip(&steps)
        .map(|(&(cfg, scenario, _, _), &n_steps)| {
            let p0 = scenario.sample(0.0);
            Setup::new(cfg, scenario, &p0, n_steps, steps_per_tick, record)
        })
        .collect();
    let real = setups.len();
    while setups.len() < F::LANES {
        setups.push(setups[0].clone());
    }
    let scenarios: Vec<(&Scenario, usize)> =
        runs.iter().zip(&steps).map(|(r, &n)| (r.1, n)).collect();
    let scenario = LaneScenarios::new(&scenarios, F::LANES, dt);
    let g = |f: &dyn Fn(&Setup) -> f64| F::from_fn(|i| f(&setups[i]));
    let x0: [F; N] = std::array::from_fn(|k| g(&|s| s.x0[k]));
    let mut sys = Loop {
        plant: Plant::gather(|i| setups[i].plant),
        scenario,
        tau: Torques::zero(),
        rope_angle: RopeAngleController::gather(|i| setups[i].rope_angle),
        rope_force: RopeForceController::gather(|i| setups[i].rope_force),
        plate_position: PlatePositionController::gather(|i| setups[i].plate_position),
        f_d: g(&|s| s.f_d),
        runaway_force: g(&|s| s.runaway_force),
        runaway_tan: g(&|s| s.runaway_tan),
        runaway_torque: g(&|s| s.runaway_torque),
        tc: dt * steps_per_tick as f64,
        steps_per_tick,
        until_tick: steps_per_tick,
        cap: LaneCaps::new(
            runs.iter()
                .map(|r| -> LaneCap { (r.3, r.2, r.0.position_control.enabled, r.1.duration) })
                .collect(),
            dt * steps_per_tick as f64,
        ),
        control: Control {
            safety: SafetyMonitor::gather(|i| setups[i].limits),
            halt: F::Mask::from_fn(|i| setups[i].halt),
            metrics: Accumulator::gather(|i| setups[i].metrics),
            series: setups.iter_mut().map(|s| s.series.take()).collect(),
            runaway_at: F::splat(f64::NAN),
            halted_at: F::splat(f64::NAN),
        },
    };
    drop(setups);

    // The first tick acts on the initial state; then the loop runs.
    let lanes0 = F::Mask::from_fn(|i| i < real);
    let p0 = sys.patient_sample(0.0);
    let out0 = sys.plant.outputs(&x0, p0.x, p0.z);
    let stopped0 = sys.tick(0.0, &p0, &x0, &out0, lanes0);
    let active = lanes0.and(stopped0.not());
    let run = run_lanes(&mut sys, x0, 0.0, dt, &steps, active);

    let tau = sys.tau;
    let mut c = sys.control;
    let some = |v: f64| (!v.is_nan()).then_some(v);
    runs.iter()
        .enumerate()
        .map(|(i, &(cfg, _, name, _))| {
            let outcome = if active.lane(i) {
                run.outcomes[i]
            } else {
                Outcome::Stopped { t: 0.0 }
            };
            let (status, end, diverged_at, stopped_at) = match outcome {
                Outcome::Completed { t } => (Status::Ok, t, None, None),
                Outcome::Diverged { t } => (Status::Diverged, t, Some(t), None),
                Outcome::Stopped { t } => {
                    if let Some(tr) = some(c.runaway_at.lane(i)) {
                        (Status::Diverged, tr, Some(tr), None)
                    } else {
                        let halted_at = some(c.halted_at.lane(i));
                        (Status::Stopped, t, None, halted_at.or(Some(t)))
                    }
                }
            };
            let estops = c.safety.take_events(i);
            let metrics = c.metrics.finish(
                i,
                status,
                end,
                diverged_at,
                stopped_at,
                name,
                cfg.position_control.enabled,
                estops,
            );
            BwsRun {
                metrics,
                series: c.series[i].take(),
                final_state: PlantState::from_fn(|k, _| run.state[k].lane(i)),
                final_torques: Torques {
                    cylinder: tau.cylinder.lane(i),
                    winch: tau.winch.lane(i),
                    gantry: tau.gantry.lane(i),
                },
                capped: sys.cap.at[i],
            }
        })
        .collect()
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
