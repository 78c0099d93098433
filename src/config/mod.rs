//! Configuration: one tree of serde structs holding every model parameter once.
//!
//! A run's configuration is built in layers, each overriding the last:
//! the built-in defaults (the values of `MODEL.md`), a preset (a [G] condition or a [B] scenario),
//! `--config FILE` (TOML) and repeated `--set dotted.key=value`. The layers are merged as TOML
//! trees and deserialised once, so unknown keys and wrong types are refused with the key's full
//! dotted path; then every value is checked against its allowed range ([`Validate`]). Every error
//! names where the offending value came from (file, `--set` or preset), the key, the value and the
//! allowed range.

mod check;
mod layers;

pub use check::{Checker, Range, Validate, Violation};
pub use layers::{ConfigError, Layers, Origin};

use serde::{Deserialize, Serialize};

use crate::bws::BwsConfig;
use crate::full::FullConfig;
use crate::gait::GaitConfig;

/// The whole configuration: the gait system under `gait.*`, the body-weight support under
/// `bws.*`, their coupling in the full system under `full.*`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Gait-trajectory adaptation [G].
    pub gait: GaitConfig,
    /// Active body-weight support [B].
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
