//! The part of a study file that readers of a study's results need ([`StudyOutline`]), read
//! from a stored study text without validating it against a configuration again.

use super::file::StudyFile;
use crate::tune::objective::Objective;
use crate::tune::space::Space;
use crate::tune::spec::{PhaseSpec, SolverSpec};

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
