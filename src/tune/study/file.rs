//! The study file as written ([`StudyFile`], read by serde, each table by its own type), and
//! the part of it that readers of a study's results need ([`StudyOutline`]).

use serde::Deserialize;

use crate::tune::budget::BudgetSpec;
use crate::tune::objective::{Constraint, Objective};
use crate::tune::population::PopulationSpec;
use crate::tune::solver::{PhaseSpec, SolverSpec};
use crate::tune::space::{Parameter, Space};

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
    /// Read by [`SolverSpec::from_table`], which names the refused key.
    pub(super) solver: Option<toml::Table>,
    /// A chain of phases instead of `[solver]` ([`super::phase`]).
    #[serde(default)]
    pub(super) phase: Vec<toml::Table>,
    #[serde(default)]
    pub(super) budget: BudgetSpec,
    pub(super) check: Option<CheckSpec>,
}

/// What a reader of a study's results needs from its stored text (`best.toml`'s
/// `study_text`, the log's header): the parameters, the objectives and the solver, read with the
/// study file's own types but not validated against a configuration again (the study was when
/// it ran).
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOutline {
    /// The parameters.
    pub space: Space,
    /// The objectives.
    pub objectives: Vec<Objective>,
    /// The solver and its settings (the first phase's of a chain).
    pub solver: SolverSpec,
    /// The phases of a `[[phase]]` chain; empty for a single `[solver]`.
    pub chain: Vec<PhaseSpec>,
}

impl StudyOutline {
    /// Read a study's text.
    pub fn parse(text: &str) -> Result<StudyOutline, String> {
        let file: StudyFile =
            toml::from_str(text).map_err(|e| e.message().trim_end().to_string())?;
        let dim = file.parameter.len();
        let (solver, chain) =
            super::phase::read(&file, dim).map_err(|e| format!("{}: {}", e.key, e.message))?;
        Ok(StudyOutline {
            space: Space {
                params: file.parameter,
            },
            objectives: file.objective,
            solver,
            chain,
        })
    }
}
