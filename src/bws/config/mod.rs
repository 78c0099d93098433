//! Configuration of the active body-weight support \[B\] (Yu et al., 2016), `docs/model.md` §2–§3.
//!
//! Every parameter of the reconstructed plant, the three controllers, the safety limits and the
//! scenarios lives here once, under `bws.*`, one file per concern: [`plant`] (patient, gantry,
//! series-elastic unit, winch, friction), [`control`] (numerics and the three loops), [`safety`]
//! and [`scenario`]. Each section checks its ranges beside its fields ([`Validate`], or
//! [`ValidateIn`] where a bound is another section's value); [`BwsConfig`] walks them in order.
//! Defaults are the `docs/model.md` values; † marks rehabtune's own choices where \[B\] gives none.
//! Units are in the doc comments; angles in rad.

pub mod control;
pub mod plant;
pub mod safety;
pub mod scenario;

use serde::{Deserialize, Serialize};

pub use control::{
    Bounds, ControlConfig, PositionControlConfig, RopeAngleConfig, RopeForceConfig, Switching,
};
pub use plant::{ElasticConfig, FrictionConfig, GantryConfig, PatientConfig, WinchConfig};
pub use safety::SafetyConfig;
pub use scenario::{CsvConfig, ScenarioConfig, ScenarioKind, SquatConfig, WalkConfig};

use crate::config::{Checker, Range, Validate, ValidateIn};

/// The whole body-weight support system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BwsConfig {
    /// Desired vertical support force F_d, N (\[B\] Table 1: 600 N).
    pub desired_force: f64,
    /// The patient (a prescribed motion input).
    pub patient: PatientConfig,
    /// Gantry, its servo and the rope geometry, `docs/model.md` §2 (1)–(4).
    pub gantry: GantryConfig,
    /// Series-elastic unit: electric cylinder, plate 1, two springs, plate 2, §2 (5), (7)–(9).
    pub elastic: ElasticConfig,
    /// Winch and rope, §2 (6), (10).
    pub winch: WinchConfig,
    /// Numerics and controller sampling shared by the three loops.
    pub control: ControlConfig,
    /// Rope-angle sliding mode (A1–A8).
    pub rope_angle: RopeAngleConfig,
    /// Rope-force PID + sliding mode on spring deformation (§3.2, A14–A21).
    pub rope_force: RopeForceConfig,
    /// Plate-2 position PID + winch sliding mode (§3.3, A22–A28).
    pub position_control: PositionControlConfig,
    /// Safety limits (B11–B14).
    pub safety: SafetyConfig,
    /// The scenario: pretension followed by a patient motion (§3 "Scenarios").
    pub scenario: ScenarioConfig,
    /// Metrics (§3 "Metrics").
    pub metrics: MetricsConfig,
}

impl Default for BwsConfig {
    fn default() -> Self {
        BwsConfig {
            desired_force: 600.0,
            patient: PatientConfig::default(),
            gantry: GantryConfig::default(),
            elastic: ElasticConfig::default(),
            winch: WinchConfig::default(),
            control: ControlConfig::default(),
            rope_angle: RopeAngleConfig::default(),
            rope_force: RopeForceConfig::default(),
            position_control: PositionControlConfig::default(),
            safety: SafetyConfig::default(),
            scenario: ScenarioConfig::default(),
            metrics: MetricsConfig::default(),
        }
    }
}

/// Metrics (§3 "Metrics").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// Settling band of the step's force error, N (2.5).
    pub settle_band: f64,
    /// Window of the step's steady-state error (its last seconds), s (1).
    pub steady_window: f64,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            settle_band: 2.5,
            steady_window: 1.0,
        }
    }
}

impl Validate for MetricsConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("settle_band", self.settle_band, Range::POSITIVE);
        c.range("steady_window", self.steady_window, Range::POSITIVE);
    }
}

impl BwsConfig {
    /// Simulated duration of the scenario, s (the CSV's is known only once it is read).
    pub fn duration(&self) -> f64 {
        self.scenario.duration()
    }

    /// Apply the preset of a scenario: set its kind (its profile keeps its settings).
    pub fn apply_scenario(&mut self, kind: ScenarioKind) {
        self.scenario.kind = kind;
    }
}

impl Validate for BwsConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("desired_force", self.desired_force, Range::POSITIVE);
        c.scope("patient", |c| self.patient.validate_in(self, c));
        c.scope("gantry", |c| self.gantry.validate(c));
        c.scope("elastic", |c| self.elastic.validate(c));
        c.scope("winch", |c| self.winch.validate(c));
        c.scope("control", |c| self.control.validate_in(self, c));
        c.scope("rope_angle", |c| self.rope_angle.validate(c));
        c.scope("rope_force", |c| self.rope_force.validate(c));
        c.scope("position_control", |c| self.position_control.validate(c));
        c.scope("safety", |c| self.safety.validate(c));
        c.scope("scenario", |c| self.scenario.validate_in(self, c));
        c.scope("metrics", |c| self.metrics.validate(c));
    }
}
