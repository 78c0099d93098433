//! Configuration of the BWS scenarios (`docs/model.md` §3.4): a pretension followed by a
//! patient motion (none, a squat, walking, or one read from a CSV). Each section checks its own
//! ranges beside its fields.

use serde::{Deserialize, Serialize};

use super::BwsConfig;
use crate::config::{Checker, Range, Validate, ValidateIn};

/// Which patient motion follows the pretension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScenarioKind {
    /// The pretension step alone.
    Step,
    /// Squat: linear ramps down, hold, up, hold.
    Squat,
    /// Walking with sway and bob.
    Walk,
    /// Patient motion from a CSV of t, x_p, z_p.
    Csv,
}

impl ScenarioKind {
    /// The name used in settings and folder names.
    pub fn name(self) -> &'static str {
        match self {
            ScenarioKind::Step => "step",
            ScenarioKind::Squat => "squat",
            ScenarioKind::Walk => "walk",
            ScenarioKind::Csv => "csv",
        }
    }
}

/// The scenario (§3 "Scenarios").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScenarioConfig {
    /// `step`, `squat`, `walk` or `csv`.
    pub kind: ScenarioKind,
    /// Pretension: 0 → F_d step from a just-taut rope, s (5).
    pub pretension: f64,
    /// Squat profile †.
    pub squat: SquatConfig,
    /// Walking profile †.
    pub walk: WalkConfig,
    /// CSV patient motion.
    pub csv: CsvConfig,
}

impl Default for ScenarioConfig {
    fn default() -> Self {
        ScenarioConfig {
            kind: ScenarioKind::Step,
            pretension: 5.0,
            squat: SquatConfig::default(),
            walk: WalkConfig::default(),
            csv: CsvConfig::default(),
        }
    }
}

impl ScenarioConfig {
    /// Simulated duration, s: the pretension and the chosen profile (the CSV's is known only
    /// once it is read).
    pub fn duration(&self) -> f64 {
        self.pretension
            + match self.kind {
                ScenarioKind::Step | ScenarioKind::Csv => 0.0,
                ScenarioKind::Squat => {
                    let q = &self.squat;
                    q.down + q.hold + q.up + q.hold_end
                }
                ScenarioKind::Walk => self.walk.duration,
            }
    }
}

impl ValidateIn<BwsConfig> for ScenarioConfig {
    /// The squat's depth is bounded by the patient's start height and the gantry's.
    fn validate_in(&self, bws: &BwsConfig, c: &mut Checker) {
        c.range("pretension", self.pretension, Range::Closed(0.0, 1e4));
        c.scope("squat", |c| self.squat.validate_in(bws, c));
        c.scope("walk", |c| self.walk.validate(c));
        c.scope("csv", |c| {
            c.require(
                "path",
                self.kind != ScenarioKind::Csv || !self.csv.path.trim().is_empty(),
                format!("{:?}", self.csv.path),
                "a file path when scenario.kind = \"csv\"",
            );
        });
        c.require(
            "kind",
            self.duration() > 0.0 || self.kind == ScenarioKind::Csv,
            self.kind.name(),
            "a scenario with a positive duration",
        );
    }
}

/// Squat: linear ramps (the paper's ramp signal) †.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SquatConfig {
    /// Depth Δz of the squat, m (0.5).
    pub depth: f64,
    /// Duration of the way down, s (1.5).
    pub down: f64,
    /// Hold at the bottom, s (2).
    pub hold: f64,
    /// Duration of the way up, s (1.5).
    pub up: f64,
    /// Hold at the top after rising, s (2).
    pub hold_end: f64,
}

impl Default for SquatConfig {
    fn default() -> Self {
        SquatConfig {
            depth: 0.5,
            down: 1.5,
            hold: 2.0,
            up: 1.5,
            hold_end: 2.0,
        }
    }
}

impl ValidateIn<BwsConfig> for SquatConfig {
    /// The patient stays above the floor and below the gantry: −H < Δz < z_p0.
    fn validate_in(&self, bws: &BwsConfig, c: &mut Checker) {
        let (h, z0) = (bws.gantry.height, bws.patient.z0);
        c.joint(
            &[
                ("depth", self.depth),
                ("/bws.patient.z0", z0),
                ("/bws.gantry.height", h),
            ],
            Range::Open(-h, z0).contains(self.depth),
            &format!("(-gantry.height, patient.z0) = ({}, {z0})", -h),
        );
        c.range("down", self.down, Range::POSITIVE);
        c.range("hold", self.hold, Range::NON_NEGATIVE);
        c.range("up", self.up, Range::POSITIVE);
        c.range("hold_end", self.hold_end, Range::NON_NEGATIVE);
    }
}

/// Walking: x_p = s·(v τ + A sin 2πfτ), z_p = z_p0 + s·B sin 2πfτ †.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WalkConfig {
    /// Walking speed v, m/s (0.7).
    pub speed: f64,
    /// Sway amplitude A along x, m (0.08).
    pub sway_amplitude: f64,
    /// Bob amplitude B along z, m (0.04).
    pub bob_amplitude: f64,
    /// Step frequency f of sway and bob, Hz (1.2).
    pub frequency: f64,
    /// Duration of the smooth onset s(u) = 3u² − 2u³, u = τ/onset, s (0.5).
    pub onset: f64,
    /// Smooth onset on; off = the raw onset (speed jumps to v + 2πfA).
    pub smooth_onset: bool,
    /// Walking time after pretension, s (20).
    pub duration: f64,
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            speed: 0.7,
            sway_amplitude: 0.08,
            bob_amplitude: 0.04,
            frequency: 1.2,
            onset: 0.5,
            smooth_onset: true,
            duration: 20.0,
        }
    }
}

impl Validate for WalkConfig {
    fn validate(&self, c: &mut Checker) {
        c.range("speed", self.speed, Range::Closed(-10.0, 10.0));
        c.range(
            "sway_amplitude",
            self.sway_amplitude,
            Range::Closed(0.0, 1.0),
        );
        c.range("bob_amplitude", self.bob_amplitude, Range::Closed(0.0, 0.5));
        // A step frequency of walking, 0 (no sway or bob) to 5 Hz.
        c.range("frequency", self.frequency, Range::Closed(0.0, 5.0));
        c.range("onset", self.onset, Range::POSITIVE);
        c.range("duration", self.duration, Range::Closed(0.0, 1e4));
    }
}

/// Patient motion from a CSV file: columns t (s, from the end of pretension), x_p, z_p (m);
/// an optional header line. Velocities and accelerations by finite differences. Its path is
/// checked by [`ScenarioConfig`], which knows whether the CSV is the chosen motion.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CsvConfig {
    /// Path of the CSV file (required when `kind = "csv"`).
    pub path: String,
}
