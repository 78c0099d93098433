//! Configuration of the two adaptations of \[G\]: the waveform, once per gait cycle (G9–G11), and
//! the period, per phase window (G12–G15). Each section checks its own ranges beside its fields.

use serde::{Deserialize, Serialize};

use super::JointPair;
use crate::config::{Checker, Range, Validate};

/// Where the actual joint acceleration of the waveform adaptation comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AccelerationSource {
    /// The model's q̈.
    Model,
    /// Central differences of the measured velocity (one-sided at the cycle's first and last
    /// samples).
    Differentiated,
}

/// Waveform adaptation gains of one joint (G9–G11), each in (0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaveformGains {
    /// k_s, on the position.
    pub k_s: f64,
    /// k_v, on the phase velocity.
    pub k_v: f64,
    /// k_a, on the phase acceleration.
    pub k_a: f64,
}

impl Validate for WaveformGains {
    fn validate(&self, c: &mut Checker) {
        c.range("k_s", self.k_s, Range::OpenClosed(0.0, 1.0));
        c.range("k_v", self.k_v, Range::OpenClosed(0.0, 1.0));
        c.range("k_a", self.k_a, Range::OpenClosed(0.0, 1.0));
    }
}

/// Waveform adaptation (G9–G11), once per gait cycle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WaveformConfig {
    /// Adapt the waveform at all.
    pub enabled: bool,
    /// Per-joint gains (\[G\]: 0.65 hip, 0.5 knee).
    pub gains: JointPair<WaveformGains>,
    /// Adapt only samples whose |Y − Y_r| exceeds this, rad (0 = adapt every sample).
    pub error_threshold: f64,
    /// Source of the actual acceleration.
    pub acceleration: AccelerationSource,
}

impl Default for WaveformConfig {
    fn default() -> Self {
        let k = |v| WaveformGains {
            k_s: v,
            k_v: v,
            k_a: v,
        };
        WaveformConfig {
            enabled: true,
            gains: JointPair {
                hip: k(0.65),
                knee: k(0.5),
            },
            error_threshold: 0.0,
            acceleration: AccelerationSource::Model,
        }
    }
}

impl Validate for WaveformConfig {
    fn validate(&self, c: &mut Checker) {
        c.scope("gains", |c| self.gains.validate(c));
        c.range("error_threshold", self.error_threshold, Range::NON_NEGATIVE);
    }
}

/// Which joint's phase deviation drives the period adaptation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseSource {
    /// Hip only †.
    Hip,
    /// Knee only.
    Knee,
    /// Sum of hip and knee Δs.
    Both,
}

/// Period adaptation (G12–G15).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PeriodConfig {
    /// Adapt the period at all.
    pub enabled: bool,
    /// K_p, s⁻¹ (Ω in rad/s, S in rad).
    pub k_p: f64,
    /// K_i, s⁻¹.
    pub k_i: f64,
    /// Integration windows per cycle: ΔT_int = T/n_win (\[G\]: 32; default 2 †).
    pub n_win: usize,
    /// Joint(s) whose Δs is integrated.
    pub source: PhaseSource,
}

impl Default for PeriodConfig {
    fn default() -> Self {
        PeriodConfig {
            enabled: true,
            k_p: 2.5,
            k_i: 1.1,
            n_win: 2,
            source: PhaseSource::Hip,
        }
    }
}

impl Validate for PeriodConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("k_p", self.k_p, Range::NON_NEGATIVE);
        c.range("k_i", self.k_i, Range::NON_NEGATIVE);
        c.int("n_win", self.n_win as i64, 1, Some(1000));
    }
}
