//! Configuration of the three sliding-mode loops of \[B\], `docs/model.md` §3: the numerics and the
//! settings they share (sample rate, switching function, robustness bounds, runaway limits), then
//! the rope-angle, rope-force and plate-2 position loops. Each section checks its own ranges
//! beside its fields.

use serde::{Deserialize, Serialize};

use super::{BwsConfig, ScenarioKind};
use crate::config::{Checker, Range, Validate, ValidateIn};

/// The switching function sw(r) of the sliding-mode laws (`docs/model.md` §3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Switching {
    /// sgn(r), the paper's (chatters at the sample rate).
    Sign,
    /// sat(r/Φ), a boundary layer of width Φ (default).
    BoundaryLayer,
}

/// Which robustness bounds ρ1, ρ2 the force and winch loops use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Bounds {
    /// Feed-forward bracket included, small ρ (default).
    Compensated,
    /// The paper's bounds (A21, A26/A28) without the bracket; runs saturated.
    Literal,
}

/// Numerics and the shared controller settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlConfig {
    /// Plant RK4 step h, s (2e-4: one step per 5 kHz control tick, `docs/model.md` §2.5).
    pub plant_step: f64,
    /// Controller sample rate, Hz (5 kHz); its period must be a whole number of plant steps.
    pub rate: f64,
    /// Switching function of all three sliding-mode laws.
    pub switching: Switching,
    /// Robustness bounds of the force and winch loops.
    pub bounds: Bounds,
    /// Rope-force uncertainty bound ΔF_rmax of ρ3 (A8) and ρ2 (A28), N (20).
    pub delta_f_rmax: f64,
    /// A run whose spring or rope force exceeds this is a runaway and reported as diverged, N †.
    pub runaway_force: f64,
    /// A run whose rope angle exceeds this is a runaway and reported as diverged, rad †.
    pub runaway_angle: f64,
    /// A commanded torque beyond this multiple of its drive's limit (or non-finite) means the
    /// discrete loop went unstable: the run is reported as diverged †.
    pub runaway_torque: f64,
}

impl Default for ControlConfig {
    fn default() -> Self {
        ControlConfig {
            plant_step: 2e-4,
            rate: 5000.0,
            switching: Switching::BoundaryLayer,
            bounds: Bounds::Compensated,
            delta_f_rmax: 20.0,
            runaway_force: 10_000.0,
            runaway_angle: 0.5,
            runaway_torque: 1e6,
        }
    }
}

impl ControlConfig {
    /// Plant steps per controller tick, if the controller period is a whole number of steps.
    pub fn steps_per_tick(&self) -> Option<usize> {
        let n = 1.0 / (self.rate * self.plant_step);
        let k = n.round();
        (k >= 1.0 && (n - k).abs() <= 1e-6 * k).then_some(k as usize)
    }
}

impl ValidateIn<BwsConfig> for ControlConfig {
    /// The plant step is bounded by the scenario's duration (at most 1e8 steps).
    fn validate_in(&self, bws: &BwsConfig, c: &mut Checker) {
        c.range("plant_step", self.plant_step, Range::OpenClosed(0.0, 1e-3));
        c.range("rate", self.rate, Range::Closed(10.0, 1e6));
        if self.plant_step > 0.0 && self.rate > 0.0 {
            c.require(
                "rate",
                self.steps_per_tick().is_some(),
                self.rate,
                "a rate whose period 1/rate is a whole number (>= 1) of control.plant_step",
            );
            // The step limit is decided jointly by the step and the scenario's durations: the
            // error blames whichever of them a layer set last.
            let s = &bws.scenario;
            let mut fields = vec![
                ("plant_step", self.plant_step),
                ("/bws.scenario.pretension", s.pretension),
            ];
            match s.kind {
                ScenarioKind::Walk => fields.push(("/bws.scenario.walk.duration", s.walk.duration)),
                ScenarioKind::Squat => fields.extend([
                    ("/bws.scenario.squat.down", s.squat.down),
                    ("/bws.scenario.squat.hold", s.squat.hold),
                    ("/bws.scenario.squat.up", s.squat.up),
                    ("/bws.scenario.squat.hold_end", s.squat.hold_end),
                ]),
                ScenarioKind::Step | ScenarioKind::Csv => {}
            }
            c.joint(
                &fields,
                bws.duration() / self.plant_step <= 1e8,
                &format!(
                    "at most 1e8 steps: duration {} s / plant_step <= 1e8",
                    bws.duration()
                ),
            );
        }
        c.range("delta_f_rmax", self.delta_f_rmax, Range::NON_NEGATIVE);
        c.range("runaway_force", self.runaway_force, Range::POSITIVE);
        c.range("runaway_torque", self.runaway_torque, Range::Above(1.0));
        c.range(
            "runaway_angle",
            self.runaway_angle,
            Range::OpenClosed(0.0, std::f64::consts::FRAC_PI_2),
        );
    }
}

/// Rope-angle sliding mode (A1–A8).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeAngleConfig {
    /// λ3, 1/s (20).
    pub lambda: f64,
    /// k_r3, N·m·s/m (40).
    pub k_r: f64,
    /// Bound on the gantry friction f_hmax, N (30).
    pub f_hmax: f64,
    /// Boundary-layer width Φ3, m/s (0.01).
    pub phi: f64,
    /// ẍ_p feed-forward ε ẍ_p (off: θ grows about ten times).
    pub feedforward: bool,
}

impl Default for RopeAngleConfig {
    fn default() -> Self {
        RopeAngleConfig {
            lambda: 20.0,
            k_r: 40.0,
            f_hmax: 30.0,
            phi: 0.01,
            feedforward: true,
        }
    }
}

impl Validate for RopeAngleConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("lambda", self.lambda, Range::NON_NEGATIVE);
        c.range("k_r", self.k_r, Range::NON_NEGATIVE);
        c.range("f_hmax", self.f_hmax, Range::NON_NEGATIVE);
        c.range("phi", self.phi, Range::POSITIVE);
    }
}

/// Rope-force PID + sliding mode on the spring deformation (§3.2, A14–A21).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RopeForceConfig {
    /// K_pF (0.3).
    pub k_p: f64,
    /// K_iF, 1/s (40).
    pub k_i: f64,
    /// K_dF, s (0.008).
    pub k_d: f64,
    /// Clamp of the integral term K_iF ∫e_F, N (±100 †).
    pub integral_limit: f64,
    /// Low-pass of the backward-difference derivative, rad/s: a = min(1, this·T_c) (300 †).
    pub derivative_cutoff: f64,
    /// Reference filter of Δs_d, rad/s (critically damped, 1000 †).
    pub filter_omega: f64,
    /// λ1, 1/s (60).
    pub lambda: f64,
    /// k_r1, N·m·s/m (25).
    pub k_r: f64,
    /// Boundary-layer width Φ1, m/s (0.05).
    pub phi: f64,
    /// Spring-force bound F_smax of the literal ρ1, N (800).
    pub f_smax: f64,
    /// Plate-2 friction bound f_rmax, N (10).
    pub f_rmax: f64,
    /// Plate-1 friction bound f_lmax, N (20).
    pub f_lmax: f64,
    /// Relative spring uncertainty of the compensated ρ1 (0.05 †).
    pub spring_uncertainty: f64,
}

impl Default for RopeForceConfig {
    fn default() -> Self {
        RopeForceConfig {
            k_p: 0.3,
            k_i: 40.0,
            k_d: 0.008,
            integral_limit: 100.0,
            derivative_cutoff: 300.0,
            filter_omega: 1000.0,
            lambda: 60.0,
            k_r: 25.0,
            phi: 0.05,
            f_smax: 800.0,
            f_rmax: 10.0,
            f_lmax: 20.0,
            spring_uncertainty: 0.05,
        }
    }
}

impl Validate for RopeForceConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("k_p", self.k_p, Range::NON_NEGATIVE);
        c.range("k_i", self.k_i, Range::NON_NEGATIVE);
        c.range("k_d", self.k_d, Range::NON_NEGATIVE);
        c.range("integral_limit", self.integral_limit, Range::NON_NEGATIVE);
        c.range(
            "derivative_cutoff",
            self.derivative_cutoff,
            Range::OpenClosed(0.0, 1e6),
        );
        c.range(
            "filter_omega",
            self.filter_omega,
            Range::OpenClosed(0.0, 1e6),
        );
        c.range("lambda", self.lambda, Range::NON_NEGATIVE);
        c.range("k_r", self.k_r, Range::NON_NEGATIVE);
        c.range("phi", self.phi, Range::POSITIVE);
        c.range("f_smax", self.f_smax, Range::NON_NEGATIVE);
        c.range("f_rmax", self.f_rmax, Range::NON_NEGATIVE);
        c.range("f_lmax", self.f_lmax, Range::NON_NEGATIVE);
        c.range(
            "spring_uncertainty",
            self.spring_uncertainty,
            Range::Closed(0.0, 1.0),
        );
    }
}

/// Plate-2 position PID + winch sliding mode (§3.3, A22–A28).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PositionControlConfig {
    /// Position control on; off = the winch is braked (θ2 held).
    pub enabled: bool,
    /// K_pX (0).
    pub k_p: f64,
    /// K_iX, 1/s (15).
    pub k_i: f64,
    /// K_dX, s (0; derivative on the measurement).
    pub k_d: f64,
    /// Deadband d on e_r, m (0 = off; 2 mm works).
    pub deadband: f64,
    /// Reference filter of θ_d2, rad/s (critically damped, 80 †).
    pub filter_omega: f64,
    /// λ2, 1/s (30).
    pub lambda: f64,
    /// k_r2, N·m·s/rad (0.03).
    pub k_r: f64,
    /// Boundary-layer width Φ2, rad/s (2).
    pub phi: f64,
    /// Rope-force bound F_rmax of the literal ρ2, N (800).
    pub f_rmax: f64,
    /// Rope friction bound f_vmax, N (10).
    pub f_vmax: f64,
}

impl Default for PositionControlConfig {
    fn default() -> Self {
        PositionControlConfig {
            enabled: true,
            k_p: 0.0,
            k_i: 15.0,
            k_d: 0.0,
            deadband: 0.0,
            filter_omega: 80.0,
            lambda: 30.0,
            k_r: 0.03,
            phi: 2.0,
            f_rmax: 800.0,
            f_vmax: 10.0,
        }
    }
}

impl Validate for PositionControlConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("k_p", self.k_p, Range::NON_NEGATIVE);
        c.range("k_i", self.k_i, Range::NON_NEGATIVE);
        c.range("k_d", self.k_d, Range::NON_NEGATIVE);
        c.range("deadband", self.deadband, Range::Closed(0.0, 0.1));
        c.range(
            "filter_omega",
            self.filter_omega,
            Range::OpenClosed(0.0, 1e6),
        );
        c.range("lambda", self.lambda, Range::NON_NEGATIVE);
        c.range("k_r", self.k_r, Range::NON_NEGATIVE);
        c.range("phi", self.phi, Range::POSITIVE);
        c.range("f_rmax", self.f_rmax, Range::NON_NEGATIVE);
        c.range("f_vmax", self.f_vmax, Range::NON_NEGATIVE);
    }
}
