//! Configuration of the safety limits of \[B\] (B11–B14), checked from the end of pretension.

use serde::{Deserialize, Serialize};

use crate::config::{Checker, Range, Validate};

/// Safety limits (B11–B14), checked from the end of pretension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SafetyConfig {
    /// Lower clamp of the unloading ratio c = F_d/(m g) (0.1 †).
    pub c_min: f64,
    /// Upper clamp of c; F_d = min(scheduled F_d, c_max m g) (0.9 †).
    pub c_max: f64,
    /// Maximum lateral force F_latm, N; θ_max = atan(F_latm/F_d) (30 N †).
    pub lateral_force_max: f64,
    /// Force band |F_r cos θ − F_d|, N (50 †).
    pub force_band: f64,
    /// Plate-2 range |x_r − s0|, m (0.10 †).
    pub plate_range: f64,
    /// Halt the run at the first event.
    pub halt: bool,
}

impl Default for SafetyConfig {
    fn default() -> Self {
        SafetyConfig {
            c_min: 0.1,
            c_max: 0.9,
            lateral_force_max: 30.0,
            force_band: 50.0,
            plate_range: 0.10,
            halt: false,
        }
    }
}

impl Validate for SafetyConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("c_min", self.c_min, Range::Closed(0.0, 1.0));
        c.range("c_max", self.c_max, Range::OpenClosed(0.0, 1.0));
        c.require(
            "c_max",
            self.c_max >= self.c_min,
            self.c_max,
            "c_max >= safety.c_min",
        );
        c.range("lateral_force_max", self.lateral_force_max, Range::POSITIVE);
        c.range("force_band", self.force_band, Range::POSITIVE);
        c.range("plate_range", self.plate_range, Range::POSITIVE);
    }
}
