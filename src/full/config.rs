//! The whole configuration tree ([`Config`]: `gait.*`, `bws.*`, `full.*`, re-exported as
//! `rehabtune::Config`) and the settings of the gait → body-weight-support coupling (`full.*`):
//! how the simulated gait becomes the patient motion x_p, z_p of the BWS (issue 7).
//!
//! The tree lives here, with the full system, because the full system is the one that reads all
//! of it; a gait-only or BWS-only run reads its own section. The layering and checking machinery
//! is [`crate::config`], which knows nothing of the tree.

use serde::{Deserialize, Serialize};

use crate::bws::config::BwsConfig;
use crate::config::{Checker, Range, Validate};
use crate::gait::config::GaitConfig;

/// The whole configuration: the gait system under `gait.*`, the body-weight support under
/// `bws.*`, their coupling in the full system under `full.*`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Gait-trajectory adaptation \[G\].
    pub gait: GaitConfig,
    /// Active body-weight support \[B\].
    pub bws: BwsConfig,
    /// The gait → BWS coupling of the full system (issue 7).
    #[serde(default)]
    pub full: FullConfig,
}

impl Validate for Config {
    fn validate(&self, c: &mut Checker) {
        c.scope("gait", |c| self.gait.validate(c));
        c.scope("bws", |c| self.bws.validate(c));
        c.scope("full", |c| self.full.validate(c));
    }
}

impl Config {
    /// The configuration as a TOML document.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("configuration serialises")
    }
}

/// The coupling's settings. Every value is a † default of rehabtune (neither paper couples the
/// two systems).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FullConfig {
    /// Stride length (two steps), m. Unset: derived from the leg geometry and the desired gait,
    /// 2·(ankle forward of the hip at heel strike − that of the other leg half a cycle later).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stride_length: Option<f64>,
    /// Smooth onset s(u) = 3u² − 2u³, u = τ/onset, applied to the forward position and to the
    /// pelvis-height deviation as in the BWS walking scenario, s (0.5; 0 = raw onset).
    pub onset: f64,
    /// Double-support blend ε of the pelvis height, m (0.02): h_p = (h_A + h_B)/2 +
    /// √(((h_A − h_B)/2)² + ε²), a smooth maximum of the two legs' hip heights. ε = 0 is the
    /// literal max, whose kink at every change of stance leg is a jump of ż_p by ≈ 0.6 m/s: no
    /// series-elastic force loop can follow that (≈ 30 N force error at every stable gain set
    /// tried). 0.02 m
    /// spreads the transfer over ≈ 0.25 s, about the double support of a 2 s gait cycle.
    pub stance_blend: f64,
    /// Sway amplitude A, m (0 = off): x_p gains s·A sin φ, once per stride. The BWS plant is
    /// planar (x–z), so a lateral sway can only enter along x, as the walking scenario's does.
    pub sway_amplitude: f64,
}

impl Default for FullConfig {
    fn default() -> Self {
        FullConfig {
            stride_length: None,
            onset: 0.5,
            stance_blend: 0.02,
            sway_amplitude: 0.0,
        }
    }
}

impl Validate for FullConfig {
    fn validate(&self, c: &mut Checker) {
        if let Some(l) = self.stride_length {
            c.range("stride_length", l, Range::Open(0.0, 3.0));
        }
        c.range("onset", self.onset, Range::Closed(0.0, 10.0));
        c.range("stance_blend", self.stance_blend, Range::Closed(0.0, 0.2));
        c.range(
            "sway_amplitude",
            self.sway_amplitude,
            Range::Closed(0.0, 0.5),
        );
    }
}
