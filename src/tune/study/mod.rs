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

mod error;
mod file;
mod phase;

use std::path::{Path, PathBuf};

use super::budget::{BudgetSpec, MAX_EVALUATIONS};
use super::objective::{Constraint, Objective};
use super::population::{Patient, PopulationSpec};
use super::schema::check_study;
use super::solver::{PhaseSpec, SamplingSettings, SolverSpec};
use super::space::Space;
use super::system::{reads_key, system_by_name, system_names, System};
use crate::config::{Layers, Origin};
use crate::Config;
pub use error::{find_line, StudyError};
use file::StudyFile;
pub use file::StudyOutline;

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

/// The terms (of objectives and constraints) with a `from`, and the longest array each metric
/// can have in any evaluation, where the system bounds it ([`System::series_bound`]).
struct SeriesBounds {
    /// (table, occurrence, key, metric, from).
    terms: Vec<(&'static str, usize, String, String, i64)>,
    /// Metric → (bound, what it follows from), the largest seen.
    bounds: std::collections::BTreeMap<String, (usize, String)>,
}

impl SeriesBounds {
    fn new(objectives: &[Objective], constraints: &[Constraint]) -> Self {
        let mut terms = Vec::new();
        let mut occurrence = 0;
        for (i, o) in objectives.iter().enumerate() {
            for (j, t) in o.terms.iter().enumerate() {
                if let Some(f) = t.from {
                    let key = format!("objective[{i}].term[{j}].from");
                    terms.push(("objective.term", occurrence, key, t.metric.clone(), f));
                }
                occurrence += 1;
            }
        }
        for (i, c) in constraints.iter().enumerate() {
            if let Some(f) = c.from {
                let key = format!("constraint[{i}].from");
                terms.push(("constraint", i, key, c.metric.clone(), f));
            }
        }
        SeriesBounds {
            terms,
            bounds: Default::default(),
        }
    }

    /// Take the bounds of one configuration an evaluation may run.
    fn see(&mut self, system: &dyn System, config: &Config) {
        for (_, _, _, metric, _) in &self.terms {
            if let Some((n, why)) = system.series_bound(config, metric) {
                let e = self
                    .bounds
                    .entry(metric.clone())
                    .or_insert((0, String::new()));
                if n > e.0 || e.1.is_empty() {
                    *e = (n, why);
                }
            }
        }
    }

    /// The first term whose range is empty in every evaluation: (table, occurrence, field,
    /// key, message).
    fn empty_range(&self) -> Option<(&'static str, usize, &'static str, String, String)> {
        self.terms.iter().find_map(|(table, n, key, metric, from)| {
            let (bound, why) = self.bounds.get(metric)?;
            (*from > *bound as i64).then(|| {
                (
                    *table,
                    *n,
                    "from",
                    key.clone(),
                    format!(
                        "from = {from}, but `{metric}` has at most {bound} entries in any \
                         evaluation of this study ({why}); allowed: from <= {bound}"
                    ),
                )
            })
        })
    }
}

/// The line (1-based) of the `n`-th `[[table]]` header (`population.case`), or of `[table]`.
fn find_case_line(text: &str, table: &str, n: usize) -> Option<usize> {
    let header = format!("[[{table}]]");
    text.lines()
        .enumerate()
        .filter(|(_, l)| l.trim() == header)
        .nth(n)
        .or_else(|| {
            let single = format!("[{table}]");
            text.lines().enumerate().find(|(_, l)| l.trim() == single)
        })
        .map(|(i, _)| i + 1)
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
        let err =
            |table: &str, n: usize, key: &str, full_key: String, message: String| StudyError {
                file: path.to_path_buf(),
                line: find_line(text, table, n, key),
                key: Some(full_key),
                message,
            };
        let file: StudyFile = toml::from_str(text).map_err(|e| {
            let line = e.span().map(|s| text[..s.start].matches('\n').count() + 1);
            StudyError {
                file: path.to_path_buf(),
                line,
                key: None,
                message: e.message().trim_end().to_string(),
            }
        })?;
        let system = system_by_name(&file.system).ok_or_else(|| {
            err(
                "",
                0,
                "system",
                "system".into(),
                format!(
                    "unknown system `{}`; expected one of: {}",
                    file.system,
                    system_names().join(", ")
                ),
            )
        })?;
        let (solver, chain) = phase::read(&file, file.parameter.len()).map_err(|e| StudyError {
            file: path.to_path_buf(),
            line: find_line(text, e.table, e.n, &e.field)
                .or_else(|| (e.table == "phase").then(|| find_case_line(text, "phase", e.n))?),
            key: Some(e.key),
            message: e.message,
        })?;
        let phases: Vec<PhaseSpec> = if chain.is_empty() {
            vec![PhaseSpec {
                solver: solver.clone(),
                max_evaluations: file.budget.max_evaluations.map(|m| m.max(0) as u64),
                best: 1,
                wall_clock: None,
            }]
        } else {
            chain.clone()
        };
        let base_config = system
            .base(file.preset.as_ref())
            .map_err(|m| err("", 0, "preset", "preset".into(), m))?;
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
                return Err(StudyError {
                    file: path.to_path_buf(),
                    line: text
                        .lines()
                        .position(|l| l.trim_start().starts_with(k.as_str()))
                        .map(|n| n + 1),
                    key: Some(format!("config.{k}")),
                    message: format!(
                        "the {} system reads no `{k}.*` keys (its keys: {})",
                        system.name(),
                        system.keys().join(", ")
                    ),
                });
            }
            base.table(cfg, Origin::File(path.to_path_buf()));
        }
        let base_built = base
            .build()
            .map_err(|e| e.to_string())
            .and_then(|c| system.preflight(&c).map(|()| c))
            .map_err(|message| StudyError {
                file: path.to_path_buf(),
                line: None,
                key: Some("config".into()),
                message,
            })?;

        // The longest per-cycle arrays any evaluation can produce, over the base, every
        // parameter value checked below and every patient.
        let mut windows = SeriesBounds::new(&file.objective, &file.constraint);
        windows.see(&*system, &base_built);

        // Parameters.
        if file.parameter.is_empty() {
            return Err(err(
                "",
                0,
                "",
                "parameter".into(),
                "no [[parameter]] given".into(),
            ));
        }
        for (i, p) in file.parameter.iter().enumerate() {
            if let Some((field, msg)) = p.check().into_iter().next() {
                return Err(err(
                    "parameter",
                    i,
                    field,
                    format!("parameter[{i}].{field} ({})", p.key),
                    msg,
                ));
            }
            if file.parameter[..i].iter().any(|q| q.key == p.key) {
                return Err(err(
                    "parameter",
                    i,
                    "key",
                    format!("parameter[{i}].key"),
                    format!("`{}` is given twice", p.key),
                ));
            }
            if !reads_key(system.keys(), &p.key) {
                return Err(err(
                    "parameter",
                    i,
                    "key",
                    format!("parameter[{i}].key"),
                    format!(
                        "`{}` is not read by the {} system (its keys: {})",
                        p.key,
                        system.name(),
                        system.keys().join(", ")
                    ),
                ));
            }
            // The bounds, the start and the grid values; a long grid's values all lie within
            // the bounds, which are checked.
            let mut values = vec![p.lower, p.upper, p.start_value()];
            let grid = p.grid().unwrap_or_default();
            if grid.len() <= 1000 {
                values.extend(grid);
            }
            for v in values {
                let v = p.value(p.unit(v));
                let mut l = base.clone();
                l.set_value(
                    &p.key,
                    p.toml(v),
                    Origin::Preset(format!("study parameter {} = {v}", p.key)),
                )
                .and_then(|l| l.build())
                .map_err(|e| e.to_string())
                .and_then(|c| system.preflight(&c).map(|()| c))
                .map(|c| windows.see(&*system, &c))
                .map_err(|e| {
                    err(
                        "parameter",
                        i,
                        "key",
                        p.key.clone(),
                        format!("value {v} is refused by the configuration: {e}"),
                    )
                })?;
            }
        }
        let space = Space {
            params: file.parameter.clone(),
        };
        if phases
            .iter()
            .any(|p| matches!(p.solver, SolverSpec::Grid(_)))
        {
            if let Some(i) = space.params.iter().position(|p| p.grid().is_none()) {
                return Err(err(
                    "parameter",
                    i,
                    "key",
                    format!("parameter[{i}]"),
                    "a grid study needs `points` or `values` for every parameter".into(),
                ));
            }
        }
        // The plan must fit before anything is allocated.
        let mut total = 0u64;
        for (i, ph) in phases.iter().enumerate() {
            let planned = match &ph.solver {
                SolverSpec::Grid(_) => space.grid_size(),
                SolverSpec::Random(s) | SolverSpec::Lhs(s) => s.samples,
                _ => None,
            };
            if let Some(n) = planned.filter(|n| *n > MAX_EVALUATIONS) {
                let (table, key, full) = match (&ph.solver, chain.is_empty()) {
                    (SolverSpec::Grid(_), _) => ("", "", "parameter".to_string()),
                    (_, true) => ("solver", "samples", "solver.samples".to_string()),
                    (_, false) => ("phase", "samples", format!("phase[{i}].samples")),
                };
                return Err(err(
                    table,
                    i,
                    key,
                    full,
                    format!(
                        "the plan has {n} points; the limit is {MAX_EVALUATIONS} evaluations per \
                         study (split the search into several studies)"
                    ),
                ));
            }
            let n = match (ph.max_evaluations, planned) {
                (Some(m), Some(n)) => m.min(n),
                (Some(m), None) | (None, Some(m)) => m,
                (None, None) => MAX_EVALUATIONS,
            };
            total = total.saturating_add(n);
            if !chain.is_empty() && total > MAX_EVALUATIONS {
                return Err(err(
                    "phase",
                    i,
                    "max_evaluations",
                    format!("phase[{i}].max_evaluations"),
                    format!(
                        "the phases up to this one plan {total} evaluations; the limit is \
                         {MAX_EVALUATIONS} per study"
                    ),
                ));
            }
        }
        let mut budget_spec = file.budget.clone();
        if !chain.is_empty() {
            if let Some(m) = file.budget.max_evaluations {
                return Err(err(
                    "budget",
                    0,
                    "max_evaluations",
                    "budget.max_evaluations".into(),
                    format!(
                        "max_evaluations = {m} beside [[phase]] tables: give each phase its own \
                         max_evaluations (the study's is their sum; [budget] keeps target and \
                         wall_clock)"
                    ),
                ));
            }
            budget_spec.max_evaluations = Some(total as i64);
        }

        // Objectives and constraints.
        if file.objective.is_empty() || file.objective.len() > 2 {
            return Err(err(
                "",
                0,
                "",
                "objective".into(),
                format!(
                    "need one or two [[objective]], got {}",
                    file.objective.len()
                ),
            ));
        }
        for (i, o) in file.objective.iter().enumerate() {
            if o.terms.is_empty() {
                return Err(err(
                    "objective",
                    i,
                    "name",
                    format!("objective[{i}].term"),
                    "an objective needs at least one [[objective.term]]".into(),
                ));
            }
            if o.name.trim().is_empty() {
                return Err(err(
                    "objective",
                    i,
                    "name",
                    format!("objective[{i}].name"),
                    "an objective needs a name (its column in the tables)".into(),
                ));
            }
            if file.objective[..i].iter().any(|q| q.name == o.name)
                || o.name == "status"
                || o.name == "id"
            {
                return Err(err(
                    "objective",
                    i,
                    "name",
                    format!("objective[{i}].name"),
                    format!("name `{}` is taken", o.name),
                ));
            }
        }
        let local = chain.is_empty() && !solver.is_sampling();
        if let Some(i) = phases.iter().position(|p| !p.solver.is_sampling()) {
            if file.objective.len() == 2 {
                let (table, full) = if chain.is_empty() {
                    ("solver", "solver.name".to_string())
                } else {
                    ("phase", format!("phase[{i}].name"))
                };
                return Err(err(table, i, "name", full, format!("two objectives (a Pareto front) need a sampling solver (grid, random, lhs), not `{}`", phases[i].solver.name())));
            }
        }
        check_study(
            system.name(),
            &system.schema(),
            &file.objective,
            &file.constraint,
        )
        .map_err(|e| err(e.table, e.occurrence, e.field, e.key, e.message))?;
        for (i, c) in file.constraint.iter().enumerate() {
            if c.max.is_none() && c.min.is_none() {
                return Err(err(
                    "constraint",
                    i,
                    "metric",
                    format!("constraint[{i}]"),
                    "give `max` or `min`".into(),
                ));
            }
        }

        // Solver settings that depend on the rest of the study.
        if let (true, SolverSpec::Random(SamplingSettings { samples: None, .. }))
        | (true, SolverSpec::Lhs(SamplingSettings { samples: None, .. })) =
            (chain.is_empty(), &solver)
        {
            if file.budget.max_evaluations.is_none() {
                return Err(err(
                    "solver",
                    0,
                    "name",
                    "solver.samples".into(),
                    "random and lhs need `samples` or budget.max_evaluations".into(),
                ));
            }
        }
        if let (true, Some(m)) = (local, file.budget.max_evaluations) {
            let need = file.parameter.len() as i64 + 1;
            if m < need {
                return Err(err(
                    "budget",
                    0,
                    "max_evaluations",
                    "budget.max_evaluations".into(),
                    format!("max_evaluations = {m}; `{}` needs at least {need} (one simplex or generation)", solver.name()),
                ));
            }
        }
        if let Some((k, m)) = file.budget.check().into_iter().next() {
            return Err(err("budget", 0, k, format!("budget.{k}"), m));
        }
        let penalty = file.penalty.unwrap_or(1e6);
        if !penalty.is_finite() {
            return Err(err(
                "",
                0,
                "penalty",
                "penalty".into(),
                "penalty must be finite".into(),
            ));
        }
        let tolerance = file
            .check
            .as_ref()
            .and_then(|c| c.tolerance)
            .unwrap_or(super::tolerance::REGRESSION);
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(err(
                "check",
                0,
                "tolerance",
                "check.tolerance".into(),
                format!("tolerance = {tolerance}; allowed: a finite number >= 0"),
            ));
        }

        // Population.
        let seed = file.seed.unwrap_or(0);
        let mut patients = Vec::new();
        if let Some(pop) = &file.population {
            if let Some((k, m)) = pop.check().into_iter().next() {
                // `vary[i]`: the line of the i-th [[population.vary]]'s range or scale.
                let vary = k
                    .strip_prefix("vary[")
                    .and_then(|r| r.strip_suffix(']'))
                    .and_then(|i| i.parse::<usize>().ok());
                let line = match vary {
                    Some(i) => find_line(text, "population.vary", i, "range")
                        .or_else(|| find_line(text, "population.vary", i, "scale"))
                        .or_else(|| find_case_line(text, "population.vary", i)),
                    None => find_line(text, "population", 0, &k),
                };
                return Err(StudyError {
                    file: path.to_path_buf(),
                    line,
                    key: Some(format!("population.{k}")),
                    message: m,
                });
            }
            // Every key a patient sets must be read by the system and must not be a study
            // parameter (the parameter's value would replace the patient's: nothing varies).
            let keys = pop
                .vary
                .iter()
                .enumerate()
                .map(|(k, v)| ("population.vary", k, "key", v.key.clone()))
                .chain(
                    pop.case_keys()
                        .into_iter()
                        .map(|(k, key)| ("population.case", k, "", key)),
                );
            for (table, k, field, key) in keys {
                let at = if field.is_empty() {
                    format!("{table}[{k}].{key}")
                } else {
                    format!("{table}[{k}].{field}")
                };
                let line_key = if field.is_empty() {
                    key.as_str()
                } else {
                    field
                };
                let refuse = |message: String| err(table, k, line_key, at.clone(), message);
                if !reads_key(system.keys(), &key) {
                    return Err(refuse(format!(
                        "`{key}` is not read by the {} system (its keys: {})",
                        system.name(),
                        system.keys().join(", ")
                    )));
                }
                if space.params.iter().any(|p| p.key == key) {
                    return Err(refuse(format!(
                        "`{key}` is a study parameter: its value in each evaluation replaces \
                         the patient's, so this varies nothing"
                    )));
                }
            }
            if pop.trajectory && !reads_key(system.keys(), "gait.desired.fourier.hip.a0") {
                return Err(err(
                    "population",
                    0,
                    "trajectory",
                    "population.trajectory".into(),
                    format!(
                        "the {} system has no desired gait trajectory to perturb",
                        system.name()
                    ),
                ));
            }
            let n = (pop.size.max(1) as u64).saturating_mul(pop.case.len().max(1) as u64);
            if n > super::population::MAX_PATIENTS {
                return Err(err(
                    "population",
                    0,
                    "size",
                    "population.size".into(),
                    format!(
                        "{} patients x {} cases = {n} runs per evaluation; the limit is {}",
                        pop.size,
                        pop.case.len(),
                        super::population::MAX_PATIENTS
                    ),
                ));
            }
            patients = pop
                .sample(&base_built, seed)
                .map_err(|m| err("population", 0, "", "population".into(), m))?;
            // Each patient's configuration is refused as the base one would be, files it names
            // (a CSV motion, a desired-trajectory CSV) included, before the first evaluation.
            let cases = pop.case.len().max(1);
            for (i, p) in patients.iter().enumerate() {
                let (who, table, k) = if pop.case.is_empty() {
                    (format!("patient {i}"), "population", 0)
                } else {
                    let c = i % cases;
                    (
                        format!("patient {} in population.case[{c}]", i / cases),
                        "population.case",
                        c,
                    )
                };
                let refuse = |e: String| {
                    let key = if pop.case.is_empty() {
                        "population".to_string()
                    } else {
                        format!("population.case[{k}]")
                    };
                    StudyError {
                        file: path.to_path_buf(),
                        line: find_case_line(text, table, k),
                        key: Some(key),
                        message: format!("{who} is refused by the configuration: {e}"),
                    }
                };
                let mut l = base.clone();
                for (key, v) in p {
                    l.set_value(key, v.clone(), Origin::Preset(who.clone()))
                        .map_err(|e| refuse(e.to_string()))?;
                }
                l.build()
                    .map_err(|e| e.to_string())
                    .and_then(|c| system.preflight(&c).map(|()| c))
                    .map(|c| windows.see(&*system, &c))
                    .map_err(refuse)?;
            }
        }
        if let Some((table, n, field, key, message)) = windows.empty_range() {
            return Err(err(table, n, field, key, message));
        }

        Ok(Study {
            path: path.to_path_buf(),
            text: text.to_string(),
            hash: format!("{:016x}", super::fnv1a(text.as_bytes())),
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
            budget: budget_spec,
            seed,
            penalty,
            tolerance,
        })
    }
}
