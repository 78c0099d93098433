//! Configuration of the constrained fit (`fit.method = "constrained"`, `docs/model.md` §1.2): a
//! clinician's limits per joint, the smoothness weight and the phase grid. Each section checks its
//! own ranges beside its fields.

use serde::{Deserialize, Serialize};

use super::JointPair;
use crate::config::{Checker, Range, Validate};

/// A clinician's limits on one joint for the constrained fit; `inf` (or `-inf`) = no limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointLimits {
    /// Lowest reference angle y_min, rad.
    pub y_min: f64,
    /// Highest reference angle y_max, rad.
    pub y_max: f64,
    /// Highest reference speed |Ω y′|, rad/s.
    pub v_max: f64,
    /// Per-cycle trust region δ: largest change of any weight between cycles.
    pub trust_region: f64,
}

impl Default for JointLimits {
    fn default() -> Self {
        JointLimits {
            y_min: f64::NEG_INFINITY,
            y_max: f64::INFINITY,
            v_max: f64::INFINITY,
            trust_region: f64::INFINITY,
        }
    }
}

impl Validate for JointLimits {
    fn validate(&self, c: &mut Checker) {
        c.require(
            "y_min",
            !self.y_min.is_nan(),
            self.y_min,
            "a number or -inf",
        );
        c.require(
            "y_max",
            !self.y_max.is_nan() && self.y_max > self.y_min,
            self.y_max,
            &format!("a number above y_min = {}", self.y_min),
        );
        c.range("v_max", self.v_max, Range::Above(0.0).or_infinite());
        c.range(
            "trust_region",
            self.trust_region,
            Range::Above(0.0).or_infinite(),
        );
    }
}

/// The constrained fit (`docs/model.md` §1.2): least squares + λ‖D w‖² subject to per-joint limits
/// on the periodic steady state at K phase points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ConstraintsConfig {
    /// Smoothness weight λ on the periodic second difference of the weights †.
    pub smoothness: f64,
    /// Phase grid points K on which the limits are imposed †.
    pub grid: usize,
    /// Limits per joint.
    pub limits: JointPair<JointLimits>,
}

impl Default for ConstraintsConfig {
    fn default() -> Self {
        ConstraintsConfig {
            smoothness: 1e-6,
            grid: 200,
            limits: JointPair {
                hip: JointLimits::default(),
                knee: JointLimits::default(),
            },
        }
    }
}

impl Validate for ConstraintsConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("smoothness", self.smoothness, Range::NON_NEGATIVE);
        c.int("grid", self.grid as i64, 8, Some(100_000));
        c.scope("limits", |c| self.limits.validate(c));
    }
}
