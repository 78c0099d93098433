//! Configuration of the gait-trajectory adaptation system, \[G\] and `docs/model.md` §1, under `gait.*`,
//! one file per concern: [`oscillator`] (oscillator and weight fitting), [`adaptation`]
//! (waveform and period), [`leg`] (leg and impedances), [`trajectory`] (desired, initial, spasm),
//! [`constraints`] (the constrained fit's limits) and [`condition`] (the presets of \[G\] §3.2).
//! Each section checks its ranges beside its fields ([`Validate`]); [`GaitConfig`] walks them in
//! order. Every default is the `docs/model.md` value; † marks rehabtune's own choices where \[G\] gives
//! none.

pub mod adaptation;
pub mod condition;
pub mod constraints;
pub mod leg;
pub mod oscillator;
pub mod trajectory;

use serde::{Deserialize, Serialize};

pub use adaptation::{
    AccelerationSource, PeriodConfig, PhaseSource, WaveformConfig, WaveformGains,
};
pub use condition::Condition;
pub use constraints::{ConstraintsConfig, JointLimits};
pub use leg::{ImpedanceGains, LegConfig, SegmentModel};
pub use oscillator::{FitConfig, FitMethod, OscillatorConfig};
pub use trajectory::{
    DesiredConfig, DesiredSource, FourierDeg, InitialConfig, InitialWaveform, SpasmConfig,
};

use crate::config::{Checker, Range, Validate};

/// The whole gait system.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GaitConfig {
    /// Simulated duration, s.
    pub duration: f64,
    /// Integration step, s (0 < dt ≤ 5 ms: the kernels are ~20 ms wide at T = 2 s).
    pub dt: f64,
    /// Desired gait period T_d, s.
    pub desired_period: f64,
    /// Initial reference period T_r0, s.
    pub initial_period: f64,
    /// Nonlinear oscillator (G1–G4).
    pub oscillator: OscillatorConfig,
    /// Weight fitting (G5–G8).
    pub fit: FitConfig,
    /// Waveform adaptation (G9–G11).
    pub waveform: WaveformConfig,
    /// Period adaptation (G12–G15).
    pub period: PeriodConfig,
    /// Human–robot leg (G16–G19).
    pub leg: LegConfig,
    /// Robot impedance controller (G18–G19).
    pub robot: JointPair<ImpedanceGains>,
    /// Human: spring–damper toward the desired trajectory (G17).
    pub human: JointPair<ImpedanceGains>,
    /// Desired trajectory y_d.
    pub desired: DesiredConfig,
    /// Initial reference trajectory.
    pub initial: InitialConfig,
    /// Metrics (G20).
    pub metrics: MetricsConfig,
    /// Limits of the constrained fit (`fit.method = "constrained"`).
    pub constraints: ConstraintsConfig,
    /// A spasm of the human during chosen cycles.
    pub spasm: SpasmConfig,
}

impl Default for GaitConfig {
    fn default() -> Self {
        GaitConfig {
            duration: 30.0,
            dt: 1e-3,
            desired_period: 2.0,
            initial_period: 2.0,
            oscillator: OscillatorConfig::default(),
            fit: FitConfig::default(),
            waveform: WaveformConfig::default(),
            period: PeriodConfig::default(),
            leg: LegConfig::default(),
            robot: JointPair {
                hip: ImpedanceGains {
                    stiffness: 300.0,
                    damping: 30.0,
                },
                knee: ImpedanceGains {
                    stiffness: 200.0,
                    damping: 15.0,
                },
            },
            human: JointPair {
                hip: ImpedanceGains {
                    stiffness: 300.0,
                    damping: 30.0,
                },
                knee: ImpedanceGains {
                    stiffness: 200.0,
                    damping: 15.0,
                },
            },
            desired: DesiredConfig::default(),
            initial: InitialConfig::default(),
            metrics: MetricsConfig::default(),
            constraints: ConstraintsConfig::default(),
            spasm: SpasmConfig::default(),
        }
    }
}

/// A value per joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointPair<T> {
    /// Hip flexion (q1).
    pub hip: T,
    /// Knee flexion (q2).
    pub knee: T,
}

/// Each joint's checks under its name: `hip.*`, then `knee.*`.
impl<T: Validate> Validate for JointPair<T> {
    fn validate(&self, c: &mut Checker) {
        c.scope("hip", |c| self.hip.validate(c));
        c.scope("knee", |c| self.knee.validate(c));
    }
}

/// The two joints, by index 0 = hip, 1 = knee.
pub const JOINTS: [&str; 2] = ["hip", "knee"];

/// Metrics (G20).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsConfig {
    /// RRMSE below which a joint counts as settled, per joint (0.075 hip, 0.03 knee).
    pub settle_threshold: JointPair<f64>,
}

impl Default for MetricsConfig {
    fn default() -> Self {
        MetricsConfig {
            settle_threshold: JointPair {
                hip: 0.075,
                knee: 0.03,
            },
        }
    }
}

impl Validate for MetricsConfig {
    fn validate(&self, c: &mut Checker) {
        c.scope("settle_threshold", |c| {
            c.range("hip", self.settle_threshold.hip, Range::POSITIVE);
            c.range("knee", self.settle_threshold.knee, Range::POSITIVE);
        });
    }
}

impl Validate for GaitConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("duration", self.duration, Range::POSITIVE);
        c.range("dt", self.dt, Range::OpenClosed(0.0, 0.005));
        if self.dt > 0.0 && self.duration > 0.0 {
            c.joint(
                &[("duration", self.duration), ("dt", self.dt)],
                self.duration / self.dt <= 1e8,
                "at most 1e8 steps: duration / dt <= 1e8",
            );
        }
        // A gait cycle of a person on a treadmill or in a gait trainer: 0.5 s (a run) to 10 s
        // (a very slow assisted step).
        c.range(
            "desired_period",
            self.desired_period,
            Range::Closed(0.5, 10.0),
        );
        c.range(
            "initial_period",
            self.initial_period,
            Range::Closed(0.5, 10.0),
        );
        c.scope("oscillator", |c| self.oscillator.validate(c));
        c.scope("fit", |c| self.fit.validate(c));
        c.scope("waveform", |c| self.waveform.validate(c));
        c.scope("period", |c| self.period.validate(c));
        c.scope("leg", |c| self.leg.validate(c));
        c.scope("robot", |c| self.robot.validate(c));
        c.scope("human", |c| self.human.validate(c));
        c.scope("desired", |c| self.desired.validate(c));
        c.scope("initial", |c| self.initial.validate(c));
        c.scope("constraints", |c| self.constraints.validate(c));
        c.scope("spasm", |c| self.spasm.validate(c));
        c.scope("metrics", |c| self.metrics.validate(c));
    }
}
