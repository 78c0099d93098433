//! Active body-weight support [B] (Yu et al., 2016) — placeholder until the BWS system lands.

use serde::{Deserialize, Serialize};

use crate::config::{Checker, Validate};

/// Configuration of the body-weight support (filled in by the BWS system).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BwsConfig {}

impl Validate for BwsConfig {
    fn validate(&self, _c: &mut Checker) {}
}
