//! The closed-loop body-weight-support simulation of [B]: the plant of `docs/model.md` §2 integrated
//! by RK4 at its own step through [`crate::core::run`], the three controllers of §3 sampled at
//! their own rate with zero-order hold, the safety monitor (B11–B14) and the metrics, for one
//! scenario.

use serde::Serialize;

use super::config::BwsConfig;
use super::controllers::{
    PlatePositionController, PlatePositionMeasurement, RopeAngleController, RopeAngleMeasurement,
    RopeForceController, RopeForceMeasurement,
};
use super::metrics::{Accumulator, BwsMetrics, Status};
use super::plant::{ix, Outputs, Plant, PlantState, Torques, N};
use super::safety::{clamp_desired_force, SafetyMonitor};
use super::scenario::{CsvError, Scenario};
use crate::core::{run, HybridSystem, Outcome, State, StepControl};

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

/// The closed loop as a hybrid system: continuous plant, discrete controllers between steps.
struct Loop<'a> {
    plant: Plant,
    scenario: &'a Scenario,
    tau: Torques,
    rope_angle: RopeAngleController,
    rope_force: RopeForceController,
    plate_position: PlatePositionController,
    steps_per_tick: usize,
    /// Plant steps left until the next control tick.
    until_tick: usize,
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

impl Loop<'_> {
    /// One control tick at time `t` on the measured state `s`: safety, the three laws, hold.
    fn tick(&mut self, t: f64, s: &PlantState, out: &Outputs) -> bool {
        let p = self.scenario.sample(t);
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
}

impl HybridSystem<N> for Loop<'_> {
    /// The patient's position (x_p, z_p), the plant's only exogenous input.
    type Input = (f64, f64);

    #[inline(always)]
    fn input(&self, t: f64) -> (f64, f64) {
        self.scenario.position(t)
    }

    #[inline(always)]
    fn derivative(&self, _t: f64, x: &State<N>, &(x_p, z_p): &(f64, f64)) -> State<N> {
        self.plant.derivative(x, &self.tau, x_p, z_p)
    }

    #[inline(always)]
    fn after_step(
        &mut self,
        _t0: f64,
        _x0: &State<N>,
        t1: f64,
        x1: &mut State<N>,
        u1: &(f64, f64),
    ) -> StepControl {
        // Inlined into the driver's loop: only a control tick is a call.
        self.until_tick -= 1;
        if self.until_tick != 0 {
            return StepControl::Continue;
        }
        self.until_tick = self.steps_per_tick;
        self.control_tick(t1, x1, u1)
    }
}

impl Loop<'_> {
    /// The step that ends on a control tick.
    #[inline(never)]
    fn control_tick(&mut self, t1: f64, x1: &State<N>, &(x_p, z_p): &(f64, f64)) -> StepControl {
        // A control tick: sensors, metrics (sampled at the control rate), safety, the laws.
        let out = self.plant.outputs(x1, x_p, z_p);
        self.metrics
            .observe(t1, self.tc, out.f_r, out.cos, out.tan, x1[ix::XR], out.ds2);
        // Runaway: forces or rope angle far beyond anything physical → diverged.
        if out.f_r > self.runaway_force
            || out.f_s > self.runaway_force
            || out.tan.abs() > self.runaway_tan
        {
            self.runaway_at = Some(t1);
            return StepControl::Stop;
        }
        let event = self.tick(t1, x1, &out);
        if self.runaway_at.is_some() {
            return StepControl::Stop;
        }
        if event && self.halt {
            self.halted_at = Some(t1);
            return StepControl::Stop;
        }
        StepControl::Continue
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
    let dt = cfg.control.plant_step;
    let steps_per_tick = cfg.control.steps_per_tick().unwrap_or(1);
    let tc = dt * steps_per_tick as f64;

    // Just-taut rope at t = 0.
    let p0 = scenario.sample(0.0);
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
    let n_steps = (scenario.duration / dt).round() as usize;
    let mut sys = Loop {
        plant,
        scenario,
        tau: Torques::default(),
        rope_angle,
        rope_force,
        plate_position,
        steps_per_tick,
        until_tick: steps_per_tick,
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

    // The first tick acts on the initial state; then the loop runs.
    let out0 = sys.plant.outputs(&x0, p0.x, p0.z);
    let halted = sys.tick(0.0, &x0, &out0) && sys.halt;
    let (outcome, x_end) = if sys.runaway_at.is_some() {
        (Outcome::Stopped { t: 0.0 }, x0)
    } else if halted {
        sys.halted_at = Some(0.0);
        (Outcome::Stopped { t: 0.0 }, x0)
    } else {
        run(&mut sys, x0, 0.0, dt, n_steps)
    };
    let (status, end, diverged_at, stopped_at) = match outcome {
        Outcome::Completed { t } => (Status::Ok, t, None, None),
        Outcome::Diverged { t } => (Status::Diverged, t, Some(t), None),
        Outcome::Stopped { t } => {
            if let Some(tr) = sys.runaway_at {
                (Status::Diverged, tr, Some(tr), None)
            } else {
                (Status::Stopped, t, None, sys.halted_at.or(Some(t)))
            }
        }
    };
    let metrics = sys.metrics.finish(
        status,
        end,
        diverged_at,
        stopped_at,
        name,
        cfg.position_control.enabled,
        sys.safety.events.clone(),
    );
    BwsRun {
        metrics,
        series: sys.series,
        final_state: x_end,
        final_torques: sys.tau,
    }
}
