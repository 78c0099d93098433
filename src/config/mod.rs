//! Configuration machinery: layering, deserialisation and range checks, generic over the
//! configuration tree (the models' tree is [`crate::Config`]; this module knows nothing of it).
//!
//! A run's configuration is built in layers, each overriding the last:
//! the built-in defaults, a preset (a \[G\] condition or a \[B\] scenario),
//! `--config FILE` (TOML) and repeated `--set dotted.key=value`. The layers are merged as TOML
//! trees and deserialised once, so unknown keys and wrong types are refused with the key's full
//! dotted path; then every value is checked against its allowed range ([`Validate`]). Every error
//! names where the offending value came from (file, `--set` or preset), the key, the value and the
//! allowed range.

mod check;
mod layers;

pub use check::{Checker, Range, Validate, ValidateIn, Violation};
pub use layers::{parse_value, ConfigError, Layers, Origin};
