//! The study file as written ([`StudyFile`], read by serde, each table by its own type).

use serde::Deserialize;

use crate::tune::budget::BudgetSpec;
use crate::tune::objective::{Constraint, Objective};
use crate::tune::population::PopulationSpec;
use crate::tune::space::Parameter;

/// The `[check]` table.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CheckSpec {
    pub(super) tolerance: Option<f64>,
}

/// The study file as written, before validation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct StudyFile {
    pub(super) system: String,
    #[allow(dead_code)]
    pub(super) description: Option<String>,
    pub(super) preset: Option<toml::Value>,
    pub(super) seed: Option<u64>,
    pub(super) penalty: Option<f64>,
    pub(super) config: Option<toml::Table>,
    #[serde(default)]
    pub(super) parameter: Vec<Parameter>,
    #[serde(default)]
    pub(super) objective: Vec<Objective>,
    #[serde(default)]
    pub(super) constraint: Vec<Constraint>,
    pub(super) population: Option<PopulationSpec>,
    /// Read by [`crate::tune::spec::SolverSpec::from_table`], which names the refused key.
    pub(super) solver: Option<toml::Table>,
    /// A chain of phases instead of `[solver]` ([`super::phase`]).
    #[serde(default)]
    pub(super) phase: Vec<toml::Table>,
    #[serde(default)]
    pub(super) budget: BudgetSpec,
    pub(super) check: Option<CheckSpec>,
}
