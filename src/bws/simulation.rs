//! The closed-loop body-weight-support simulation of [B]: the plant of `docs/model.md` §2 integrated
//! by RK4 at its own step through [`crate::core::run_lanes`], the three controllers of
//! §3 sampled at their own rate with zero-order hold, the safety monitor (B11–B14) and the
//! metrics, for one scenario. One configuration ([`simulate`]) is the one-lane instance of the
//! batch ([`simulate_batch`]): the plants of a batch are integrated in lockstep, each lane with
//! its own parameters, and the discrete side (controllers, safety, metrics) runs lane by lane at
//! each control tick.

use serde::Serialize;

use super::config::BwsConfig;
use super::controllers::{
    PlatePositionController, PlatePositionMeasurement, RopeAngleController, RopeAngleMeasurement,
    RopeForceController, RopeForceMeasurement,
};
use super::metrics::{Accumulator, BwsMetrics, Status};
use super::plant::{ix, Outputs, Plant, PlantState, Torques, N};
use super::safety::{clamp_desired_force, SafetyMonitor};
use super::scenario::{CsvError, PatientSample, Scenario};
use crate::core::{dispatch, run_lanes, LaneKernel, LaneSystem, Mask, Outcome, Real};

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

/// The discrete side of one configuration's closed loop: its three controllers (sampled at
/// their own rate, zero-order hold), the safety monitor and the metrics. A batch has one per lane;
/// a control tick runs them lane by lane on the lane's state.
#[derive(Clone)]
struct Control {
    plant: Plant,
    tau: Torques,
    rope_angle: RopeAngleController,
    rope_force: RopeForceController,
    plate_position: PlatePositionController,
    tc: f64,
    f_d: f64,
    safety: SafetyMonitor,
    halt: bool,
    metrics: Accumulator,
    series: Option<BwsSeries>,
    runaway_force: f64,
    runaway_tan: f64,
    runaway_torque: f64,
    runaway_at: Option<f64>,
    halted_at: Option<f64>,
}

impl Control {
    /// One control tick at time `t` on the measured state `s` with the patient at `p`: safety,
    /// the three laws, hold.
    fn tick(&mut self, t: f64, p: &PatientSample, s: &PlantState, out: &Outputs) -> bool {
        let force_error = out.f_r * out.cos - self.f_d;
        let event = self.safety.check(t, out.tan, force_error, s[ix::XR]);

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
            0.0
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
        let lim = self.plant.limits;
        // A non-finite or absurd command means the discrete loop has gone unstable (e.g. the
        // reference filter at ω·T_c ≥ 0.83, or the sliding gains at too slow a rate): diverged.
        let runaway = |v: f64, l: f64| !v.is_finite() || v.abs() > self.runaway_torque * l;
        if runaway(tau1, lim.cylinder) || runaway(tau2, lim.winch) || runaway(tau3, lim.gantry) {
            self.runaway_at = Some(t);
            return false;
        }
        let sat = |v: f64, l: f64| (v.clamp(-l, l), v.abs() >= l);
        let (c1, s1) = sat(tau1, lim.cylinder);
        let (c2, s2) = sat(tau2, lim.winch);
        let (c3, s3) = sat(tau3, lim.gantry);
        self.tau = Torques {
            cylinder: c1,
            winch: c2,
            gantry: c3,
        };
        self.metrics.tick([s1, s2 && !self.plant.winch_braked, s3]);

        if let Some(r) = &mut self.series {
            r.t.push(t);
            r.x_p.push(p.x);
            r.z_p.push(p.z);
            r.x.push(s[ix::X]);
            r.theta.push(out.theta());
            r.f_r.push(out.f_r);
            r.f_d.push(self.f_d);
            r.f_s.push(out.f_s);
            r.x_l.push(s[ix::XL]);
            r.x_r.push(s[ix::XR]);
            r.theta2.push(s[ix::TH2]);
            r.tau1.push(self.tau.cylinder);
            r.tau2.push(self.tau.winch);
            r.tau3.push(self.tau.gantry);
        }
        event
    }

    /// The step that ends on a control tick at `t1` in state `x1`, the patient at (x_p, z_p)
    /// and `p`: sensors, metrics (sampled at the control rate), safety, the laws. True: the
    /// run stops here (runaway or a halting safety event).
    fn control_tick(
        &mut self,
        t1: f64,
        x1: &PlantState,
        (x_p, z_p): (f64, f64),
        p: &PatientSample,
    ) -> bool {
        let out = self.plant.outputs(x1, x_p, z_p);
        self.metrics
            .observe(t1, self.tc, out.f_r, out.cos, out.tan, x1[ix::XR], out.ds2);
        // Runaway: forces or rope angle far beyond anything physical → diverged.
        if out.f_r > self.runaway_force
            || out.f_s > self.runaway_force
            || out.tan.abs() > self.runaway_tan
        {
            self.runaway_at = Some(t1);
            return true;
        }
        let event = self.tick(t1, p, x1, &out);
        if self.runaway_at.is_some() {
            return true;
        }
        if event && self.halt {
            self.halted_at = Some(t1);
            return true;
        }
        false
    }
}

/// The closed loop of a batch of configurations in lockstep as a [`LaneSystem`]: the plant of
/// each lane integrated together, the discrete side ([`Control`]) lane by lane between steps.
/// The lanes share the scenario (the patient's motion is computed once and splatted), the plant
/// step, the control rate and the winch brake.
struct Loop<'a, F: Real> {
    plant: Plant<F>,
    scenario: &'a Scenario,
    tau: Torques<F>,
    steps_per_tick: usize,
    /// Plant steps left until the next control tick.
    until_tick: usize,
    lanes: Vec<Control>,
}

impl<F: Real> LaneSystem<F, N> for Loop<'_, F> {
    /// The patient's position (x_p, z_p), the plant's only exogenous input, per lane.
    type Input = (F, F);

    #[inline(always)]
    fn input(&self, t: f64) -> (F, F) {
        let (x_p, z_p) = self.scenario.position(t);
        (F::splat(x_p), F::splat(z_p))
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
        // Inlined into the driver's loop: only a control tick is a call.
        self.until_tick -= 1;
        if self.until_tick != 0 {
            return F::Mask::splat(false);
        }
        self.until_tick = self.steps_per_tick;
        self.control_tick(t1, x1, u1, active)
    }
}

impl<F: Real> Loop<'_, F> {
    /// A control tick of the lanes in `active`; returns the lanes that stop.
    #[inline(never)]
    fn control_tick(&mut self, t1: f64, x1: &[F; N], u1: &(F, F), active: F::Mask) -> F::Mask {
        let p = self.scenario.sample(t1);
        let mut stop = F::Mask::splat(false);
        for (i, lane) in self.lanes.iter_mut().enumerate() {
            if !active.lane(i) {
                continue;
            }
            let s = PlantState::from_fn(|k, _| x1[k].lane(i));
            if lane.control_tick(t1, &s, (u1.0.lane(i), u1.1.lane(i)), &p) {
                stop.set_lane(i, true);
            }
            self.tau.set_lane(i, &lane.tau);
        }
        stop
    }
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
    let mut runs = simulate_lanes::<f64>(&[(cfg, name)], scenario, record);
    runs.pop().expect("one run")
}

/// The plant step's bits, the steps per control tick, position control on.
type LockstepKey = (u64, usize, bool);

/// What a batch must share to run in lockstep, besides the scenario (its motion, pretension,
/// start height and duration, compared whole): the plant step, the plant steps per control
/// tick and the winch brake (position control off).
fn lockstep_key(cfg: &BwsConfig) -> LockstepKey {
    (
        cfg.control.plant_step.to_bits(),
        cfg.control.steps_per_tick().unwrap_or(1),
        cfg.position_control.enabled,
    )
}

/// Simulate a batch of configurations, up to `width` (1, 2 or 4, [`crate::core::lanes`]) in
/// lockstep: result `i` is bit for bit [`simulate`]`(cfgs[i], false)`. Configurations are
/// grouped by what the lockstep shares — the scenario (motion incl. a CSV's samples,
/// pretension, start height, duration), `control.plant_step`, the control rate's steps per tick
/// and `position_control.enabled` — and each group runs in batches of `width`, the last one
/// padded with inactive lanes. No time series is recorded.
pub fn simulate_batch(cfgs: &[&BwsConfig], width: usize) -> Vec<Result<BwsRun, CsvError>> {
    let mut out: Vec<Option<Result<BwsRun, CsvError>>> = (0..cfgs.len()).map(|_| None).collect();
    let mut groups: Vec<(Scenario, LockstepKey, Vec<usize>)> = Vec::new();
    for (i, cfg) in cfgs.iter().enumerate() {
        match Scenario::new(cfg) {
            Err(e) => out[i] = Some(Err(e)),
            Ok(sc) => {
                let key = lockstep_key(cfg);
                match groups.iter_mut().find(|g| g.1 == key && g.0 == sc) {
                    Some(g) => g.2.push(i),
                    None => groups.push((sc, key, vec![i])),
                }
            }
        }
    }
    for (scenario, _, members) in &groups {
        let runs = dispatch(
            width,
            Batch {
                scenario,
                cfgs: members
                    .iter()
                    .map(|&i| (cfgs[i], cfgs[i].scenario.kind.name()))
                    .collect(),
            },
        );
        for (&i, r) in members.iter().zip(runs) {
            out[i] = Some(Ok(r));
        }
    }
    out.into_iter()
        .map(|r| r.expect("every configuration run"))
        .collect()
}

/// A group of configurations sharing a scenario, as a [`LaneKernel`]: batches of the lane width.
struct Batch<'a> {
    scenario: &'a Scenario,
    cfgs: Vec<(&'a BwsConfig, &'a str)>,
}

impl LaneKernel for Batch<'_> {
    type Output = Vec<BwsRun>;
    #[inline(always)]
    fn run<F: Real>(self) -> Vec<BwsRun> {
        let mut out = Vec::with_capacity(self.cfgs.len());
        for chunk in self.cfgs.chunks(F::LANES) {
            out.extend(simulate_lanes::<F>(chunk, self.scenario, false));
        }
        out
    }
}

/// Run up to `F::LANES` configurations (with their scenario names) on one scenario in lockstep;
/// the missing lanes are padding (a copy of the first, never active).
#[inline(always)]
fn simulate_lanes<F: Real>(
    cfgs: &[(&BwsConfig, &str)],
    scenario: &Scenario,
    record: bool,
) -> Vec<BwsRun> {
    let cfg0 = cfgs[0].0;
    let dt = cfg0.control.plant_step;
    let steps_per_tick = cfg0.control.steps_per_tick().unwrap_or(1);
    let n_steps = (scenario.duration / dt).round() as usize;

    // Each lane's discrete side and initial state; the first tick acts on the initial state.
    let p0 = scenario.sample(0.0);
    let mut lanes = Vec::with_capacity(F::LANES);
    let mut x0s = Vec::with_capacity(F::LANES);
    let mut active = F::Mask::splat(false);
    for (i, &(cfg, _)) in cfgs.iter().enumerate() {
        let (mut lane, x0) = setup(cfg, scenario, &p0, n_steps, steps_per_tick, record);
        let out0 = lane.plant.outputs(&x0, p0.x, p0.z);
        let halted = lane.tick(0.0, &p0, &x0, &out0) && lane.halt;
        if lane.runaway_at.is_none() {
            if halted {
                lane.halted_at = Some(0.0);
            } else {
                active.set_lane(i, true);
            }
        }
        lanes.push(lane);
        x0s.push(x0);
    }
    while lanes.len() < F::LANES {
        lanes.push(lanes[0].clone());
        x0s.push(x0s[0]);
    }
    let mut tau = Torques::<F>::zero();
    for (i, lane) in lanes.iter().enumerate() {
        tau.set_lane(i, &lane.tau);
    }
    let x0: [F; N] = std::array::from_fn(|k| F::from_fn(|i| x0s[i][k]));
    let mut sys = Loop {
        plant: Plant::gather(|i| lanes[i].plant),
        scenario,
        tau,
        steps_per_tick,
        until_tick: steps_per_tick,
        lanes,
    };
    let run = run_lanes(&mut sys, x0, 0.0, dt, n_steps, active);

    cfgs.iter()
        .enumerate()
        .zip(sys.lanes)
        .map(|((i, &(cfg, name)), lane)| {
            let outcome = if active.lane(i) {
                run.outcomes[i]
            } else {
                Outcome::Stopped { t: 0.0 }
            };
            let (status, end, diverged_at, stopped_at) = match outcome {
                Outcome::Completed { t } => (Status::Ok, t, None, None),
                Outcome::Diverged { t } => (Status::Diverged, t, Some(t), None),
                Outcome::Stopped { t } => {
                    if let Some(tr) = lane.runaway_at {
                        (Status::Diverged, tr, Some(tr), None)
                    } else {
                        (Status::Stopped, t, None, lane.halted_at.or(Some(t)))
                    }
                }
            };
            let metrics = lane.metrics.finish(
                status,
                end,
                diverged_at,
                stopped_at,
                name,
                cfg.position_control.enabled,
                lane.safety.events.clone(),
            );
            BwsRun {
                metrics,
                series: lane.series,
                final_state: PlantState::from_fn(|k, _| run.state[k].lane(i)),
                final_torques: lane.tau,
            }
        })
        .collect()
}

/// The discrete side of `cfg` on `scenario` at rest, and the initial plant state (just-taut
/// rope at t = 0, the patient at `p0`).
fn setup(
    cfg: &BwsConfig,
    scenario: &Scenario,
    p0: &PatientSample,
    n_steps: usize,
    steps_per_tick: usize,
    record: bool,
) -> (Control, PlantState) {
    let tc = cfg.control.plant_step * steps_per_tick as f64;
    let hang0 = (cfg.gantry.height - p0.z).abs();
    let plant = Plant::new(cfg, hang0);
    let x0 = plant.initial_state(p0.x, cfg.elastic.plate1_initial);

    let (f_d, ratio_out) = clamp_desired_force(cfg);
    let rope_angle = RopeAngleController::new(&cfg.rope_angle, &cfg.control, &plant);
    let rope_force = RopeForceController::new(&cfg.rope_force, &cfg.control, &plant);
    let plate_position = PlatePositionController::new(&cfg.position_control, &cfg.control, &plant);
    let mut metrics = Accumulator::new(
        scenario.pretension,
        scenario.duration,
        f_d,
        cfg.metrics.settle_band,
        cfg.metrics.steady_window,
    );
    metrics.set_plate_reference(x0[ix::XR]);
    let control = Control {
        plant,
        tau: Torques::default(),
        rope_angle,
        rope_force,
        plate_position,
        tc,
        f_d,
        safety: SafetyMonitor::new(cfg, f_d, ratio_out, scenario.pretension),
        halt: cfg.safety.halt,
        metrics,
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
        runaway_force: cfg.control.runaway_force,
        runaway_tan: cfg.control.runaway_angle.tan(),
        runaway_torque: cfg.control.runaway_torque,
        runaway_at: None,
        halted_at: None,
    };
    (control, x0)
}
