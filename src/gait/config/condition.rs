//! The three conditions of \[G\] §3.2 (`docs/model.md` §1.8) as presets of the gait configuration.

use super::{GaitConfig, InitialWaveform};

/// The three conditions of \[G\] §3.2 (`docs/model.md` §1.8).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Condition {
    /// Different waveform, T_r = T_d = 2 s, period adaptation off, 30 s.
    One,
    /// Desired waveform, T_r0 = 1.5 s, both adaptations, 30 s.
    Two,
    /// Different waveform, T_r0 = 1.5 s, both adaptations, 40 s.
    Three,
}

impl Condition {
    /// From the paper's number 1, 2 or 3.
    pub fn from_number(n: u8) -> Option<Self> {
        match n {
            1 => Some(Condition::One),
            2 => Some(Condition::Two),
            3 => Some(Condition::Three),
            _ => None,
        }
    }

    /// The paper's number.
    pub fn number(self) -> u8 {
        match self {
            Condition::One => 1,
            Condition::Two => 2,
            Condition::Three => 3,
        }
    }

    /// Apply the preset to a configuration (\[G\] §3.2, `docs/model.md` §1.8): the initial waveform,
    /// the initial reference period, whether the period adapts (the waveform always does) and
    /// the duration; T_d = 2 s in all three.
    pub fn apply(self, c: &mut GaitConfig) {
        use InitialWaveform::{Desired, Different};
        let (waveform, initial_period, period, duration) = match self {
            Condition::One => (Different, 2.0, false, 30.0),
            Condition::Two => (Desired, 1.5, true, 30.0),
            Condition::Three => (Different, 1.5, true, 40.0),
        };
        c.desired_period = 2.0;
        c.initial.waveform = waveform;
        c.initial_period = initial_period;
        c.waveform.enabled = true;
        c.period.enabled = period;
        c.duration = duration;
    }

    /// The default configuration with this condition applied.
    pub fn config(self) -> GaitConfig {
        let mut c = GaitConfig::default();
        self.apply(&mut c);
        c
    }
}
