//! The study file: a TOML document naming the system, its base configuration and overrides, the
//! parameters, objective(s) and constraints, the population, the solver and its settings, the
//! budget and the seed. Everything is validated before the first evaluation; every error names
//! the file and the line or key ([`StudyError`], exit status 2).
//!
//! ```toml
//! system = "gait"          # gait | bws | synthetic
//! preset = 1               # gait: condition 1..3; bws: scenario "step" | "squat" | "walk"
//! seed = 42
//! penalty = 1e3            # objective of a failed/diverged/infeasible evaluation
//! [config]                 # overrides over the preset, as in `--config FILE`
//! gait.duration = 20.0
//! [[parameter]]
//! key = "gait.waveform.gains.hip.k_s"
//! lower = 0.1
//! upper = 1.0
//! points = 5               # grid; or values = [...]; scale = "log"; kind = "integer"; start = 0.65
//! [[objective]]
//! name = "rrmse"
//! [[objective.term]]
//! metric = "rrmse_hip"
//! reduce = "mean"
//! from = 8
//! [[constraint]]
//! metric = "estops"
//! reduce = "count"
//! max = 0
//! [solver]                 # one solver and its own settings (tune::solver::SolverSpec)
//! name = "nelder-mead"     # grid | random | lhs | nelder-mead | pso | annealing | cmaes
//! initial_step = 0.15      # each solver's settings and defaults: its settings struct
//! [budget]
//! max_evaluations = 200
//! [check]
//! tolerance = 1e-9         # stored in best.toml for `rehabtune check`
//! ```
//!
//! Instead of `[solver]` (never beside it), a chain of phases (`phase.rs`): each a solver with
//! its settings and its own `max_evaluations`, a later one starting from the best point (or the
//! best `best = k` points) of the earlier ones; `[budget]` then keeps `target` and
//! `wall_clock`. A Latin hypercube, then Nelder–Mead from its best:
//!
//! ```toml
//! [[phase]]
//! name = "lhs"
//! samples = 512            # or max_evaluations
//! [[phase]]
//! name = "nelder-mead"
//! initial_step = 0.05
//! max_evaluations = 200    # this phase's budget
//! ```

mod checks;
mod error;
mod file;
mod outline;
mod patients;
mod phase;
mod series;

use std::path::{Path, PathBuf};

use super::budget::BudgetSpec;
use super::objective::{Constraint, Objective};
use super::population::{Patient, PopulationSpec};
use super::schema::Schema;
use super::space::Space;
use super::spec::{PhaseSpec, SolverSpec};
use super::system::{system_by_name, system_names, System};
use crate::config::{Layers, Origin};
use crate::Config;
use error::{find_case_line, At};
pub use error::{find_line, StudyError};
use file::StudyFile;
pub use outline::StudyOutline;
use series::SeriesBounds;

/// A validated study.
pub struct Study {
    /// The file as given.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Hex FNV-1a of the text.
    pub hash: String,
    /// The system.
    pub system: Box<dyn System>,
    /// The system's metric schema, built once (scoring reads it at every evaluation).
    pub schema: Schema,
    /// The base configuration as layers (preset + `[config]`).
    pub base: Layers<Config>,
    /// The base configuration, built.
    pub base_config: Config,
    /// The parameters.
    pub space: Space,
    /// Objectives (one, or two for a Pareto front).
    pub objectives: Vec<Objective>,
    /// Constraints.
    pub constraints: Vec<Constraint>,
    /// The population and its patients (empty: no population).
    pub population: Option<PopulationSpec>,
    /// The patients drawn from the population.
    pub patients: Vec<Patient>,
    /// The solver (of a chain: its first phase's).
    pub solver: SolverSpec,
    /// The `[[phase]]` chain; empty for a single `[solver]` ([`Study::phases`]).
    pub chain: Vec<PhaseSpec>,
    /// The budget (of a chain: `max_evaluations` is the sum of its phases').
    pub budget: BudgetSpec,
    /// The seed.
    pub seed: u64,
    /// Objective of a failed evaluation.
    pub penalty: f64,
    /// Tolerance for `rehabtune check`.
    pub tolerance: f64,
}

impl std::fmt::Debug for Study {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Study")
            .field("path", &self.path)
            .field("system", &self.system.name())
            .field("solver", &self.solver.name())
            .finish_non_exhaustive()
    }
}

impl Study {
    /// The phases the study runs, in order: its `[[phase]]` chain, or the one phase of its
    /// `[solver]` with the study's `max_evaluations`.
    pub fn phases(&self) -> Vec<PhaseSpec> {
        if self.chain.is_empty() {
            vec![PhaseSpec {
                solver: self.solver.clone(),
                max_evaluations: self.budget.max_evaluations.map(|m| m.max(0) as u64),
                best: 1,
                wall_clock: None,
            }]
        } else {
            self.chain.clone()
        }
    }

    /// A single sampling solver (grid, random, lhs), whose shards slice its plan? A chain of
    /// phases is sharded as restarts, like a solver study.
    pub fn is_sampling(&self) -> bool {
        self.chain.is_empty() && self.solver.is_sampling()
    }

    /// Read and validate a study file.
    pub fn load(path: &Path) -> Result<Study, StudyError> {
        let text = std::fs::read_to_string(path).map_err(|e| StudyError {
            file: path.to_path_buf(),
            line: None,
            key: None,
            message: format!("cannot read: {e}"),
        })?;
        Study::from_text(path, &text)
    }

    /// Validate a study given its text (`path` for messages and relative files).
    pub fn from_text(path: &Path, text: &str) -> Result<Study, StudyError> {
        let at = At { path, text };
        let file: StudyFile = toml::from_str(text).map_err(|e| StudyError {
            file: path.to_path_buf(),
            line: e.span().map(|s| text[..s.start].matches('\n').count() + 1),
            key: None,
            message: e.message().trim_end().to_string(),
        })?;
        let system = system_by_name(&file.system).ok_or_else(|| {
            let msg = format!(
                "unknown system `{}`; expected one of: {}",
                file.system,
                system_names().join(", ")
            );
            at.err("", 0, "system", "system", msg)
        })?;
        let (solver, chain) = phase::read(&file, file.parameter.len()).map_err(|e| {
            let line = find_line(text, e.table, e.n, &e.field)
                .or_else(|| (e.table == "phase").then(|| find_case_line(text, "phase", e.n))?);
            at.line(line, e.key, e.message)
        })?;
        let chained = !chain.is_empty();
        let phases: Vec<PhaseSpec> = if chained {
            chain.clone()
        } else {
            vec![PhaseSpec {
                solver: solver.clone(),
                max_evaluations: file.budget.max_evaluations.map(|m| m.max(0) as u64),
                best: 1,
                wall_clock: None,
            }]
        };
        let (base, base_built) = base_configuration(at, &file, &*system)?;

        // The longest per-cycle arrays any evaluation can produce, over the base, every
        // parameter value checked below and every patient.
        let mut windows = SeriesBounds::new(&file.objective, &file.constraint);
        windows.see(&*system, &base_built);
        let space = checks::parameters(at, &file, &*system, &base, &phases, &mut windows)?;
        let budget = checks::plan(at, &file, &phases, chained, &space)?;
        checks::objectives(at, &file, &*system, &phases, chained)?;
        checks::solver_budget(at, &file, &solver, chained)?;
        let (penalty, tolerance) = checks::penalty_tolerance(at, &file)?;
        let seed = file.seed.unwrap_or(0);
        let patients = match &file.population {
            Some(pop) => patients::patients(
                at,
                pop,
                &*system,
                &space,
                &base,
                &base_built,
                seed,
                &mut windows,
            )?,
            None => Vec::new(),
        };
        if let Some((table, n, field, key, message)) = windows.empty_range() {
            return Err(at.err(table, n, field, key, message));
        }

        Ok(Study {
            path: path.to_path_buf(),
            text: text.to_string(),
            hash: format!("{:016x}", super::fnv1a(text.as_bytes())),
            schema: system.schema(),
            system,
            base,
            base_config: base_built,
            space,
            objectives: file.objective,
            constraints: file.constraint,
            population: file.population,
            patients,
            solver,
            chain,
            budget,
            seed,
            penalty,
            tolerance,
        })
    }
}

/// The base configuration: the system's preset with the file's `[config]` over it, as layers
/// and built; a `[config]` section the system does not read, and a configuration the system's
/// preflight refuses, are errors.
fn base_configuration(
    at: At,
    file: &StudyFile,
    system: &dyn System,
) -> Result<(Layers<Config>, Config), StudyError> {
    let base_config = system
        .base(file.preset.as_ref())
        .map_err(|m| at.err("", 0, "preset", "preset", m))?;
    let preset_name = file.preset.as_ref().map_or_else(
        || "defaults".to_string(),
        |p| format!("{} {p}", system.name()),
    );
    let mut base = Layers::new(&base_config, Origin::Preset(preset_name));
    if let Some(cfg) = &file.config {
        let sections: Vec<&str> = system
            .keys()
            .iter()
            .filter_map(|k| k.split('.').next())
            .collect();
        if let Some(k) = cfg.keys().find(|k| !sections.contains(&k.as_str())) {
            let line = at
                .text
                .lines()
                .position(|l| l.trim_start().starts_with(k.as_str()))
                .map(|n| n + 1);
            let msg = format!(
                "the {} system reads no `{k}.*` keys (its keys: {})",
                system.name(),
                system.keys().join(", ")
            );
            return Err(at.line(line, format!("config.{k}"), msg));
        }
        base.table(cfg, Origin::File(at.path.to_path_buf()));
    }
    let built = base
        .build()
        .map_err(|e| e.to_string())
        .and_then(|c| system.preflight(&c).map(|()| c))
        .map_err(|message| at.line(None, "config", message))?;
    Ok((base, built))
}
