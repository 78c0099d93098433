//! The checks of a study file that need more than one table: the parameters against the
//! system and its configuration, the plan against the evaluation limit, the objectives and
//! constraints against the schema, the solver against the budget, the penalty and tolerance.
//! Each returns the first refusal as a [`StudyError`] naming the key and its line.

use super::super::budget::{BudgetSpec, MAX_EVALUATIONS};
use super::super::schema::check_study;
use super::super::space::Space;
use super::super::system::{reads_key, System};
use super::error::{At, StudyError};
use super::file::StudyFile;
use super::series::SeriesBounds;
use crate::config::{Layers, Origin};
use crate::tune::spec::{PhaseSpec, SamplingSettings, SolverSpec};
use crate::Config;

/// The parameters: each well formed, given once, read by the system, and every value that can
/// run (the bounds, the start, a grid's values) accepted by the configuration; a grid needs
/// `points` or `values` for each.
pub(super) fn parameters(
    at: At,
    file: &StudyFile,
    system: &dyn System,
    base: &Layers<Config>,
    phases: &[PhaseSpec],
    windows: &mut SeriesBounds,
) -> Result<Space, StudyError> {
    if file.parameter.is_empty() {
        return Err(at.err("", 0, "", "parameter", "no [[parameter]] given"));
    }
    for (i, p) in file.parameter.iter().enumerate() {
        let full = |field: &str| format!("parameter[{i}].{field}");
        if let Some((field, msg)) = p.check().into_iter().next() {
            let key = format!("parameter[{i}].{field} ({})", p.key);
            return Err(at.err("parameter", i, field, key, msg));
        }
        if file.parameter[..i].iter().any(|q| q.key == p.key) {
            let msg = format!("`{}` is given twice", p.key);
            return Err(at.err("parameter", i, "key", full("key"), msg));
        }
        if !reads_key(system.keys(), &p.key) {
            let msg = format!(
                "`{}` is not read by the {} system (its keys: {})",
                p.key,
                system.name(),
                system.keys().join(", ")
            );
            return Err(at.err("parameter", i, "key", full("key"), msg));
        }
        // The bounds, the start and the grid values; a long grid's values all lie within the
        // bounds, which are checked.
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
            .map(|c| windows.see(system, &c))
            .map_err(|e| {
                let msg = format!("value {v} is refused by the configuration: {e}");
                at.err("parameter", i, "key", p.key.clone(), msg)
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
            let msg = "a grid study needs `points` or `values` for every parameter";
            return Err(at.err("parameter", i, "key", format!("parameter[{i}]"), msg));
        }
    }
    Ok(space)
}

/// The plan fits the evaluation limit before anything is allocated: each phase's planned
/// points, and a chain's running total. The study's budget: `[budget]`, with a chain's
/// `max_evaluations` the sum of its phases'.
pub(super) fn plan(
    at: At,
    file: &StudyFile,
    phases: &[PhaseSpec],
    chained: bool,
    space: &Space,
) -> Result<BudgetSpec, StudyError> {
    let mut total = 0u64;
    for (i, ph) in phases.iter().enumerate() {
        let planned = match &ph.solver {
            SolverSpec::Grid(_) => space.grid_size(),
            SolverSpec::Random(s) | SolverSpec::Lhs(s) => s.samples,
            _ => None,
        };
        if let Some(n) = planned.filter(|n| *n > MAX_EVALUATIONS) {
            let (table, key, full) = match (&ph.solver, chained) {
                (SolverSpec::Grid(_), _) => ("", "", "parameter".to_string()),
                (_, false) => ("solver", "samples", "solver.samples".to_string()),
                (_, true) => ("phase", "samples", format!("phase[{i}].samples")),
            };
            let msg = format!(
                "the plan has {n} points; the limit is {MAX_EVALUATIONS} evaluations per study \
                 (split the search into several studies)"
            );
            return Err(at.err(table, i, key, full, msg));
        }
        let n = match (ph.max_evaluations, planned) {
            (Some(m), Some(n)) => m.min(n),
            (Some(m), None) | (None, Some(m)) => m,
            (None, None) => MAX_EVALUATIONS,
        };
        total = total.saturating_add(n);
        if chained && total > MAX_EVALUATIONS {
            let msg = format!(
                "the phases up to this one plan {total} evaluations; the limit is \
                 {MAX_EVALUATIONS} per study"
            );
            let key = format!("phase[{i}].max_evaluations");
            return Err(at.err("phase", i, "max_evaluations", key, msg));
        }
    }
    let mut budget = file.budget.clone();
    if chained {
        if let Some(m) = file.budget.max_evaluations {
            let msg = format!(
                "max_evaluations = {m} beside [[phase]] tables: give each phase its own \
                 max_evaluations (the study's is their sum; [budget] keeps target and wall_clock)"
            );
            let key = "budget.max_evaluations";
            return Err(at.err("budget", 0, "max_evaluations", key, msg));
        }
        budget.max_evaluations = Some(total as i64);
    }
    Ok(budget)
}

/// One or two named objectives, each with terms; two (a Pareto front) only for sampling
/// phases; the terms and constraints against the system's schema; each constraint bounded.
pub(super) fn objectives(
    at: At,
    file: &StudyFile,
    system: &dyn System,
    phases: &[PhaseSpec],
    chained: bool,
) -> Result<(), StudyError> {
    if file.objective.is_empty() || file.objective.len() > 2 {
        let msg = format!(
            "need one or two [[objective]], got {}",
            file.objective.len()
        );
        return Err(at.err("", 0, "", "objective", msg));
    }
    for (i, o) in file.objective.iter().enumerate() {
        let full = |field: &str| format!("objective[{i}].{field}");
        if o.terms.is_empty() {
            let msg = "an objective needs at least one [[objective.term]]";
            return Err(at.err("objective", i, "name", full("term"), msg));
        }
        if o.name.trim().is_empty() {
            let msg = "an objective needs a name (its column in the tables)";
            return Err(at.err("objective", i, "name", full("name"), msg));
        }
        if file.objective[..i].iter().any(|q| q.name == o.name)
            || o.name == "status"
            || o.name == "id"
        {
            let msg = format!("name `{}` is taken", o.name);
            return Err(at.err("objective", i, "name", full("name"), msg));
        }
    }
    if let Some(i) = phases.iter().position(|p| !p.solver.is_sampling()) {
        if file.objective.len() == 2 {
            let (table, full) = if chained {
                ("phase", format!("phase[{i}].name"))
            } else {
                ("solver", "solver.name".to_string())
            };
            let msg = format!(
                "two objectives (a Pareto front) need a sampling solver (grid, random, lhs), \
                 not `{}`",
                phases[i].solver.name()
            );
            return Err(at.err(table, i, "name", full, msg));
        }
    }
    check_study(
        system.name(),
        &system.schema(),
        &file.objective,
        &file.constraint,
    )
    .map_err(|e| at.err(e.table, e.occurrence, e.field, e.key, e.message))?;
    for (i, c) in file.constraint.iter().enumerate() {
        if c.max.is_none() && c.min.is_none() {
            let key = format!("constraint[{i}]");
            return Err(at.err("constraint", i, "metric", key, "give `max` or `min`"));
        }
    }
    Ok(())
}

/// A single solver's settings that depend on the budget: random and lhs need a sample count,
/// a local solver at least one simplex or generation; then the budget's own checks.
pub(super) fn solver_budget(
    at: At,
    file: &StudyFile,
    solver: &SolverSpec,
    chained: bool,
) -> Result<(), StudyError> {
    if let (false, SolverSpec::Random(SamplingSettings { samples: None, .. }))
    | (false, SolverSpec::Lhs(SamplingSettings { samples: None, .. })) = (chained, solver)
    {
        if file.budget.max_evaluations.is_none() {
            let msg = "random and lhs need `samples` or budget.max_evaluations";
            return Err(at.err("solver", 0, "name", "solver.samples", msg));
        }
    }
    let local = !chained && !solver.is_sampling();
    if let (true, Some(m)) = (local, file.budget.max_evaluations) {
        let need = file.parameter.len() as i64 + 1;
        if m < need {
            let msg = format!(
                "max_evaluations = {m}; `{}` needs at least {need} (one simplex or generation)",
                solver.name()
            );
            let key = "budget.max_evaluations";
            return Err(at.err("budget", 0, "max_evaluations", key, msg));
        }
    }
    if let Some((k, m)) = file.budget.check().into_iter().next() {
        return Err(at.err("budget", 0, k, format!("budget.{k}"), m));
    }
    Ok(())
}

/// The penalty (default 10⁶, finite) and the `check` tolerance (finite, ≥ 0).
pub(super) fn penalty_tolerance(at: At, file: &StudyFile) -> Result<(f64, f64), StudyError> {
    let penalty = file.penalty.unwrap_or(1e6);
    if !penalty.is_finite() {
        return Err(at.err("", 0, "penalty", "penalty", "penalty must be finite"));
    }
    let tolerance = file
        .check
        .as_ref()
        .and_then(|c| c.tolerance)
        .unwrap_or(super::super::tolerance::REGRESSION);
    if !(tolerance.is_finite() && tolerance >= 0.0) {
        let msg = format!("tolerance = {tolerance}; allowed: a finite number >= 0");
        return Err(at.err("check", 0, "tolerance", "check.tolerance", msg));
    }
    Ok((penalty, tolerance))
}
