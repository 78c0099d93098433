//! Configuration of the reconstructed BWS plant, `docs/model.md` §2: the patient (a prescribed motion
//! input), the gantry with its servo, the series-elastic unit, the winch and rope, and the
//! friction of each body. Each section checks its own ranges beside its fields.

use serde::{Deserialize, Serialize};

use super::BwsConfig;
use crate::config::{Checker, Range, Validate, ValidateIn};

/// Friction of one body, \[B\] (B15): d(v) = z sgn(v) + k v, with the stiction clamp
/// d_a = d + (sat(T, F_st) − d) exp(−(v/l)²).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FrictionConfig {
    /// Coulomb level z, N.
    pub coulomb: f64,
    /// Viscous coefficient k, N·s/m.
    pub viscous: f64,
    /// Stribeck velocity l, m/s.
    pub stribeck_velocity: f64,
    /// Stiction level F_st, N.
    pub stiction: f64,
}

impl Validate for FrictionConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("coulomb", self.coulomb, Range::NON_NEGATIVE);
        c.range("viscous", self.viscous, Range::NON_NEGATIVE);
        c.range("stribeck_velocity", self.stribeck_velocity, Range::POSITIVE);
        c.range("stiction", self.stiction, Range::NON_NEGATIVE);
    }
}

/// The patient, a prescribed motion input.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PatientConfig {
    /// Body mass m, kg (70 kg).
    pub mass: f64,
    /// Initial height of the rope attachment z_p0, m (1.0 m †).
    pub z0: f64,
    /// Gravity, m/s².
    pub gravity: f64,
}

impl Default for PatientConfig {
    fn default() -> Self {
        PatientConfig {
            mass: 70.0,
            z0: 1.0,
            gravity: 9.81,
        }
    }
}

impl ValidateIn<BwsConfig> for PatientConfig {
    /// The rope attachment starts below the gantry pulley: 0 < z_p0 < H.
    fn validate_in(&self, bws: &BwsConfig, c: &mut Checker) {
        c.range("mass", self.mass, Range::Closed(20.0, 250.0));
        c.range("gravity", self.gravity, Range::POSITIVE);
        let h = bws.gantry.height;
        c.joint(
            &[("z0", self.z0), ("/bws.gantry.height", h)],
            Range::Open(0.0, h).contains(self.z0),
            &format!("(0, gantry.height) = (0, {h})"),
        );
    }
}

/// Gantry (trolley) with its servo: §2 (1)–(4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GantryConfig {
    /// Height H of the gantry pulley above the floor, m (2.0 m †).
    pub height: f64,
    /// Gantry mass M, kg (20 kg).
    pub mass: f64,
    /// Motor inertia J_m3, kg·m² (1.5e-4 †).
    pub inertia: f64,
    /// Motor viscous damping c_m3, N·m·s/rad (1e-3 †).
    pub damping: f64,
    /// Drive-wheel radius R, m (0.02 †).
    pub radius: f64,
    /// Torque limit τ3, N·m (8 †).
    pub torque_limit: f64,
    /// Friction f_h (15 N, 10 N·s/m, 1e-3 m/s, 20 N †).
    pub friction: FrictionConfig,
}

impl Default for GantryConfig {
    fn default() -> Self {
        GantryConfig {
            height: 2.0,
            mass: 20.0,
            inertia: 1.5e-4,
            damping: 1e-3,
            radius: 0.02,
            torque_limit: 8.0,
            friction: FrictionConfig {
                coulomb: 15.0,
                viscous: 10.0,
                stribeck_velocity: 1e-3,
                stiction: 20.0,
            },
        }
    }
}

impl Validate for GantryConfig {
    fn validate(&self, c: &mut Checker) {
        // A gantry over a person: its pulley 0.5-5 m above the floor, a trolley of 1-1000 kg.
        c.range("height", self.height, Range::Closed(0.5, 5.0));
        c.range("mass", self.mass, Range::Closed(1.0, 1000.0));
        c.range("inertia", self.inertia, Range::NON_NEGATIVE);
        c.range("damping", self.damping, Range::NON_NEGATIVE);
        c.range("radius", self.radius, Range::OpenClosed(0.0, 0.5));
        c.range("torque_limit", self.torque_limit, Range::POSITIVE);
        c.scope("friction", |c| self.friction.validate(c));
    }
}

/// Series-elastic unit: electric cylinder driving plate 1, two parallel compression springs,
/// plate 2 on the 2:1 rope. §2 (5), (7)–(9).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ElasticConfig {
    /// Stiffness K_s1 of each of the two springs, N/m (10 000).
    pub spring_stiffness: f64,
    /// Rope stiffness K_s2, N/m (5 000).
    pub rope_stiffness: f64,
    /// Free length s0 of the springs (= x_r0 − x_l0), m (0.20 †).
    pub spring_free_length: f64,
    /// Initial plate-1 position x_l0, m (0 †).
    pub plate1_initial: f64,
    /// Plate-1 (cylinder slider) mass m_l, kg (1).
    pub plate1_mass: f64,
    /// Plate-2 mass m_r, kg (1).
    pub plate2_mass: f64,
    /// Cylinder motor inertia J_m1, kg·m² (4e-5 †).
    pub motor_inertia: f64,
    /// Cylinder motor damping c_m1, N·m·s/rad (1e-3 †).
    pub motor_damping: f64,
    /// Ball-screw lead, m (10 mm †).
    pub lead: f64,
    /// Screw efficiency η1 (0.9 †).
    pub efficiency: f64,
    /// Torque limit τ1, N·m (7 †).
    pub torque_limit: f64,
    /// Plate-1 friction f_l (10 N, 20 N·s/m, 1e-3 m/s, 12 N †).
    pub plate1_friction: FrictionConfig,
    /// Plate-2 friction f_r (2.5 N, 5 N·s/m, 1e-3 m/s, 3 N †).
    pub plate2_friction: FrictionConfig,
}

impl Default for ElasticConfig {
    fn default() -> Self {
        ElasticConfig {
            spring_stiffness: 10_000.0,
            rope_stiffness: 5_000.0,
            spring_free_length: 0.20,
            plate1_initial: 0.0,
            plate1_mass: 1.0,
            plate2_mass: 1.0,
            motor_inertia: 4e-5,
            motor_damping: 1e-3,
            lead: 0.010,
            efficiency: 0.9,
            torque_limit: 7.0,
            plate1_friction: FrictionConfig {
                coulomb: 10.0,
                viscous: 20.0,
                stribeck_velocity: 1e-3,
                stiction: 12.0,
            },
            plate2_friction: FrictionConfig {
                coulomb: 2.5,
                viscous: 5.0,
                stribeck_velocity: 1e-3,
                stiction: 3.0,
            },
        }
    }
}

impl Validate for ElasticConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("spring_stiffness", self.spring_stiffness, Range::POSITIVE);
        c.range("rope_stiffness", self.rope_stiffness, Range::POSITIVE);
        c.range(
            "spring_free_length",
            self.spring_free_length,
            Range::OpenClosed(0.0, 2.0),
        );
        c.range(
            "plate1_initial",
            self.plate1_initial,
            Range::Closed(-10.0, 10.0),
        );
        c.range("plate1_mass", self.plate1_mass, Range::Closed(0.0, 100.0));
        c.range(
            "plate2_mass",
            self.plate2_mass,
            Range::OpenClosed(0.0, 100.0),
        );
        c.range("motor_inertia", self.motor_inertia, Range::NON_NEGATIVE);
        c.range("motor_damping", self.motor_damping, Range::NON_NEGATIVE);
        c.range("lead", self.lead, Range::OpenClosed(0.0, 0.1));
        c.range("efficiency", self.efficiency, Range::OpenClosed(0.0, 1.0));
        c.range("torque_limit", self.torque_limit, Range::POSITIVE);
        c.scope("plate1_friction", |c| self.plate1_friction.validate(c));
        c.scope("plate2_friction", |c| self.plate2_friction.validate(c));
        // (7) σ = α m_l + J_m1 β must be positive.
        c.require(
            "plate1_mass",
            self.plate1_mass > 0.0 || self.motor_inertia > 0.0,
            self.plate1_mass,
            "> 0 unless elastic.motor_inertia > 0 (σ must be positive)",
        );
    }
}

/// Winch and rope: §2 (6), (10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WinchConfig {
    /// Motor inertia J_m2, kg·m² (1.2e-4 †).
    pub inertia: f64,
    /// Motor damping c_m2, N·m·s/rad (1e-3 †).
    pub damping: f64,
    /// Drum radius r, m (0.03 †).
    pub drum_radius: f64,
    /// Gear ratio j2 (10 †).
    pub gear_ratio: f64,
    /// Gear efficiency η2 (0.9 †).
    pub efficiency: f64,
    /// Torque limit τ2, N·m (7 †).
    pub torque_limit: f64,
    /// Rope friction f_v, in rope units at rope speed (5 N, 5 N·s/m, 1e-3 m/s, 6 N †).
    pub friction: FrictionConfig,
}

impl Default for WinchConfig {
    fn default() -> Self {
        WinchConfig {
            inertia: 1.2e-4,
            damping: 1e-3,
            drum_radius: 0.03,
            gear_ratio: 10.0,
            efficiency: 0.9,
            torque_limit: 7.0,
            friction: FrictionConfig {
                coulomb: 5.0,
                viscous: 5.0,
                stribeck_velocity: 1e-3,
                stiction: 6.0,
            },
        }
    }
}

impl Validate for WinchConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("inertia", self.inertia, Range::POSITIVE);
        c.range("damping", self.damping, Range::NON_NEGATIVE);
        c.range("drum_radius", self.drum_radius, Range::OpenClosed(0.0, 0.5));
        c.range("gear_ratio", self.gear_ratio, Range::POSITIVE);
        c.range("efficiency", self.efficiency, Range::OpenClosed(0.0, 1.0));
        c.range("torque_limit", self.torque_limit, Range::POSITIVE);
        c.scope("friction", |c| self.friction.validate(c));
    }
}
