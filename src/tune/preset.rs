//! The presets of the systems, one type per system, shared by the study files (`preset = …`,
//! through [`System::base`](super::System::base)) and the command line (`--condition`,
//! `--scenario`, `eval --preset`):
//!
//! - [`GaitPreset`]: a condition of \[G\] §3.2 (1, 2 or 3), for the gait and the full system;
//! - [`BwsPreset`]: a scenario of \[B\] §4.1 (`step`, `squat`, `walk`).

use crate::bws::ScenarioKind;
use crate::gait::Condition;
use crate::Config;

/// A preset of the gait system (and of the full system, whose gait it sets): one of the three
/// conditions of \[G\] §3.2, given by its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct GaitPreset(pub Condition);

impl GaitPreset {
    /// Every gait preset, in the paper's order.
    pub const ALL: [GaitPreset; 3] = [
        GaitPreset(Condition::One),
        GaitPreset(Condition::Two),
        GaitPreset(Condition::Three),
    ];

    /// The condition's number, as written in study files and on the command line.
    pub fn number(self) -> u8 {
        self.0.number()
    }

    /// What the condition is.
    pub fn help(self) -> &'static str {
        match self.0 {
            Condition::One => "different waveform, period adaptation off (30 s)",
            Condition::Two => "desired waveform, T_r0 = 1.5 s, both adaptations (30 s)",
            Condition::Three => "different waveform, T_r0 = 1.5 s, both adaptations (40 s)",
        }
    }

    /// From a study file's `preset` (an integer 1, 2 or 3).
    pub fn from_toml(v: &toml::Value) -> Result<Self, String> {
        v.as_integer()
            .and_then(|n| u8::try_from(n).ok())
            .and_then(Condition::from_number)
            .map(GaitPreset)
            .ok_or_else(|| format!("gait preset {v}: expected a condition 1, 2 or 3"))
    }

    /// Apply the condition to the gait of `c`.
    pub fn apply(self, c: &mut Config) {
        self.0.apply(&mut c.gait);
    }
}

/// A preset of the body-weight support: one of the scenarios of \[B\] §4.1 (the CSV scenario is
/// no preset: it needs a file, `bws.scenario.csv.*`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BwsPreset {
    /// Pretension step 0 → F_d (5 s).
    Step,
    /// Squat by ramps (12 s).
    Squat,
    /// Walking (25 s).
    Walk,
}

impl BwsPreset {
    /// Every BWS preset.
    pub const ALL: [BwsPreset; 3] = [BwsPreset::Step, BwsPreset::Squat, BwsPreset::Walk];

    /// The scenario it selects.
    pub fn kind(self) -> ScenarioKind {
        match self {
            BwsPreset::Step => ScenarioKind::Step,
            BwsPreset::Squat => ScenarioKind::Squat,
            BwsPreset::Walk => ScenarioKind::Walk,
        }
    }

    /// The name, as written in study files and on the command line.
    pub fn name(self) -> &'static str {
        self.kind().name()
    }

    /// What the scenario is.
    pub fn help(self) -> &'static str {
        match self {
            BwsPreset::Step => "pretension step 0 → F_d (5 s)",
            BwsPreset::Squat => "squat by ramps (12 s)",
            BwsPreset::Walk => "walking (25 s)",
        }
    }

    /// From a study file's `preset` (a string `"step"`, `"squat"` or `"walk"`).
    pub fn from_toml(v: &toml::Value) -> Result<Self, String> {
        BwsPreset::ALL
            .into_iter()
            .find(|p| v.as_str() == Some(p.name()))
            .ok_or_else(|| {
                format!("bws preset {v}: expected a scenario \"step\", \"squat\" or \"walk\"")
            })
    }

    /// Apply the scenario to the BWS of `c`.
    pub fn apply(self, c: &mut Config) {
        c.bws.apply_scenario(self.kind());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_from_study_values() {
        let int = toml::Value::Integer;
        assert_eq!(
            GaitPreset::from_toml(&int(2)),
            Ok(GaitPreset(Condition::Two))
        );
        assert!(GaitPreset::from_toml(&int(4)).is_err());
        assert!(GaitPreset::from_toml(&"1".into()).is_err());
        for p in BwsPreset::ALL {
            assert_eq!(BwsPreset::from_toml(&p.name().into()), Ok(p));
        }
        assert!(BwsPreset::from_toml(&"csv".into())
            .unwrap_err()
            .contains("\"walk\""));
        for p in GaitPreset::ALL {
            assert_eq!(Condition::from_number(p.number()), Some(p.0));
        }
    }
}
