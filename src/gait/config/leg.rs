//! Configuration of the two-link human–robot leg (G16) and of the impedances of the robot's
//! controller and of the human (G17–G19). Each section checks its own ranges beside its fields.

use serde::{Deserialize, Serialize};

use super::JointPair;
use crate::config::{Checker, Range, Validate};

/// How link masses and inertias are derived.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentModel {
    /// Winter's segment fractions plus exoskeleton rods † (rehabtune's departure).
    Winter,
    /// \[G\]'s uniform rods: same m and L, lc = L/2, I = mL²/12.
    UniformRods,
}

/// The two-link human–robot leg (G16).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LegConfig {
    /// Body mass, kg.
    pub body_mass: f64,
    /// Body height, m.
    pub body_height: f64,
    /// Exoskeleton thigh mass (uniform rod), kg.
    pub exo_thigh_mass: f64,
    /// Exoskeleton shank mass (uniform rod), kg.
    pub exo_shank_mass: f64,
    /// `winter` or `uniform_rods`.
    pub segments: SegmentModel,
    /// Viscous joint friction b, N·m·s/rad.
    pub friction: JointPair<f64>,
    /// Gravitational acceleration, m/s².
    pub gravity: f64,
    /// Add the inertia feed-forward M(q)ÿ_r to the robot torque (not in \[G\]).
    pub inertia_feedforward: bool,
}

impl Default for LegConfig {
    fn default() -> Self {
        LegConfig {
            body_mass: 70.0,
            body_height: 1.75,
            exo_thigh_mass: 4.0,
            exo_shank_mass: 3.0,
            segments: SegmentModel::Winter,
            friction: JointPair {
                hip: 1.0,
                knee: 0.5,
            },
            gravity: 9.81,
            inertia_feedforward: false,
        }
    }
}

impl Validate for LegConfig {
    fn validate(&self, c: &mut Checker) {
        // An adult or adolescent patient (the segment tables are for adults), and an
        // exoskeleton segment a person can carry.
        c.range("body_mass", self.body_mass, Range::Closed(20.0, 250.0));
        c.range("body_height", self.body_height, Range::Closed(1.0, 2.5));
        c.range(
            "exo_thigh_mass",
            self.exo_thigh_mass,
            Range::Closed(0.0, 50.0),
        );
        c.range(
            "exo_shank_mass",
            self.exo_shank_mass,
            Range::Closed(0.0, 50.0),
        );
        c.scope("friction", |c| {
            c.range("hip", self.friction.hip, Range::NON_NEGATIVE);
            c.range("knee", self.friction.knee, Range::NON_NEGATIVE);
        });
        c.range("gravity", self.gravity, Range::NON_NEGATIVE);
    }
}

/// Stiffness and damping of one joint.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImpedanceGains {
    /// N·m/rad.
    pub stiffness: f64,
    /// N·m·s/rad.
    pub damping: f64,
}

impl Validate for ImpedanceGains {
    fn validate(&self, c: &mut Checker) {
        c.range("stiffness", self.stiffness, Range::NON_NEGATIVE);
        c.range("damping", self.damping, Range::NON_NEGATIVE);
    }
}
