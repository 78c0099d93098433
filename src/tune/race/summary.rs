//! The race's results: each run read back from its log, the solvers' medians and spreads, and
//! the tables and `race.md` that compare them ([`super`] derives and plans the runs).

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::json;

use super::super::eval::Evaluator;
use super::super::log::{self, EvalStatus, LOG_FILE};
use super::super::Study;
use super::{RaceRun, RunBudget, WITHIN};
use crate::output::{write_json, write_text, Column, Table};

/// What a finished run contributes to the race, from its folder.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The solver.
    pub solver: String,
    /// The seed.
    pub seed: u64,
    /// The lowest first objective of its `ok` evaluations (the penalty if none).
    pub best: f64,
    /// Evaluations in its log.
    pub evaluations: u64,
    /// The best so far after each evaluation in id order (`None` before the first `ok` one).
    pub trace: Vec<Option<f64>>,
    /// Evaluations until its best so far is within 1 % of the race's best (`None`: never).
    pub to_within: Option<u64>,
    /// The wall time of the session that finished the run, s (`summary.json`).
    pub wall_time: Option<f64>,
    /// The simulated seconds its evaluations took (a capped one's part run, every other's full
    /// runs, over its patients): what capping saves, and what a night buys.
    pub simulated: f64,
}

/// Read a run's log (and its summary's wall time); `to_within` is filled by [`summarise`].
pub fn read_run(run: &RaceRun) -> Result<RunResult> {
    let (_, mut records, _) = log::read(&run.dir.join(LOG_FILE))?;
    records.sort_by_key(|r| (r.restart, r.id));
    let mut cur: Option<f64> = None;
    let trace: Vec<Option<f64>> = records
        .iter()
        .map(|r| {
            if r.status == EvalStatus::Ok {
                let v = r.objectives[0];
                cur = Some(cur.map_or(v, |c: f64| c.min(v)));
            }
            cur
        })
        .collect();
    let ev = Evaluator::unlogged(&run.study);
    // A fold from +0 (an empty `sum` of f64 is −0).
    let simulated = records
        .iter()
        .map(|r| ev.simulated_seconds(r))
        .fold(0.0, |a, b| a + b);
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(run.dir.join("summary.json"))
            .with_context(|| format!("{}: no summary.json", run.dir.display()))?,
    )?;
    Ok(RunResult {
        solver: run.solver.clone(),
        seed: run.seed,
        best: cur.unwrap_or(run.study.penalty),
        evaluations: records.len() as u64,
        trace,
        to_within: None,
        wall_time: summary["run"]["wall_time"].as_f64(),
        simulated,
    })
}

/// The median of `v` (the mean of the middle two for an even count); `None` if empty.
pub fn median(v: &[f64]) -> Option<f64> {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(s[n / 2]),
        _ => Some(0.5 * (s[n / 2 - 1] + s[n / 2])),
    }
}

/// One solver's row of the race table.
#[derive(Debug, Clone, PartialEq)]
pub struct SolverRow {
    /// The solver.
    pub solver: String,
    /// Its runs (seeds).
    pub seeds: u64,
    /// Median, min and max of its runs' best.
    pub best: [f64; 3],
    /// Median over seeds of the evaluations to 1 % (`None` if a seed never gets there).
    pub to_within: Option<f64>,
    /// Median wall time of its runs, s.
    pub wall_time: Option<f64>,
    /// Median evaluations of its runs (at equal wall time, what its runs reached).
    pub evaluations: f64,
    /// Median simulated seconds of its runs.
    pub simulated: f64,
    /// Best so far over seeds (median, min, max) after each evaluation count, where every seed
    /// has a feasible evaluation (a run that ended holds its last value).
    pub history: Vec<(u64, [f64; 3])>,
}

/// A race's results.
#[derive(Debug, Clone, PartialEq)]
pub struct Race {
    /// The first objective's name.
    pub objective: String,
    /// What each run got.
    pub budget: RunBudget,
    /// The best objective any run found (`None`: no run found a feasible point).
    pub best: Option<f64>,
    /// The level counted as reaching it: b* + 0.01·|b*|.
    pub threshold: Option<f64>,
    /// One row per solver, by median best (ties in the order given).
    pub solvers: Vec<SolverRow>,
    /// Every run, in the order of `solvers`, then seed.
    pub runs: Vec<RunResult>,
}

/// The race's tables from its runs' results (in the order the solvers were given).
pub fn summarise(study: &Study, budget: RunBudget, mut runs: Vec<RunResult>) -> Race {
    let feasible = |r: &RunResult| r.trace.last().copied().flatten();
    let best = runs
        .iter()
        .filter_map(feasible)
        .min_by(|a, b| a.total_cmp(b));
    let threshold = best.map(|b| b + WITHIN * b.abs());
    for r in &mut runs {
        r.to_within = threshold.and_then(|t| {
            r.trace
                .iter()
                .position(|v| v.is_some_and(|v| v <= t))
                .map(|i| i as u64 + 1)
        });
    }
    let mut names: Vec<String> = Vec::new();
    for r in &runs {
        if !names.contains(&r.solver) {
            names.push(r.solver.clone());
        }
    }
    let mut solvers: Vec<SolverRow> = names
        .into_iter()
        .map(|name| {
            let of: Vec<&RunResult> = runs.iter().filter(|r| r.solver == name).collect();
            let bests: Vec<f64> = of.iter().map(|r| r.best).collect();
            let to: Option<Vec<f64>> = of.iter().map(|r| r.to_within.map(|n| n as f64)).collect();
            let walls: Option<Vec<f64>> = of.iter().map(|r| r.wall_time).collect();
            let evals: Vec<f64> = of.iter().map(|r| r.evaluations as f64).collect();
            let sims: Vec<f64> = of.iter().map(|r| r.simulated).collect();
            let longest = of.iter().map(|r| r.trace.len()).max().unwrap_or(0);
            let history = (1..=longest)
                .filter_map(|k| {
                    let at: Option<Vec<f64>> = of
                        .iter()
                        .map(|r| r.trace.get(k.min(r.trace.len()).checked_sub(1)?).copied()?)
                        .collect();
                    let at = at?;
                    let lo = at.iter().copied().fold(f64::INFINITY, f64::min);
                    let hi = at.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    Some((k as u64, [median(&at)?, lo, hi]))
                })
                .collect();
            SolverRow {
                solver: name,
                seeds: of.len() as u64,
                best: [
                    median(&bests).unwrap_or(f64::NAN),
                    bests.iter().copied().fold(f64::INFINITY, f64::min),
                    bests.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                ],
                to_within: to.and_then(|v| median(&v)),
                wall_time: walls.and_then(|v| median(&v)),
                evaluations: median(&evals).unwrap_or(0.0),
                simulated: median(&sims).unwrap_or(0.0),
                history,
            }
        })
        .collect();
    // A stable sort: equal medians keep the order the solvers were given in.
    solvers.sort_by(|a, b| a.best[0].total_cmp(&b.best[0]));
    Race {
        objective: study.objectives[0].name.clone(),
        budget,
        best,
        threshold,
        solvers,
        runs,
    }
}

/// The per-solver table (`race.parquet`).
pub fn solver_table(race: &Race) -> Table {
    let s = &race.solvers;
    Table::new()
        .with(
            "solver",
            Column::Str(s.iter().map(|r| r.solver.clone()).collect()),
        )
        .with(
            "seeds",
            Column::I64(s.iter().map(|r| r.seeds as i64).collect()),
        )
        .f64("best_median", s.iter().map(|r| r.best[0]).collect())
        .f64("best_min", s.iter().map(|r| r.best[1]).collect())
        .f64("best_max", s.iter().map(|r| r.best[2]).collect())
        .with(
            "evaluations_to_1pct_median",
            Column::OptF64(s.iter().map(|r| r.to_within).collect()),
        )
        .with(
            "wall_time_median",
            Column::OptF64(s.iter().map(|r| r.wall_time).collect()),
        )
        .f64(
            "evaluations_median",
            s.iter().map(|r| r.evaluations).collect(),
        )
        .f64(
            "simulated_s_median",
            s.iter().map(|r| r.simulated).collect(),
        )
}

/// The per-run table (`race_runs.parquet`).
pub fn run_table(race: &Race) -> Table {
    let r = &race.runs;
    Table::new()
        .with(
            "solver",
            Column::Str(r.iter().map(|r| r.solver.clone()).collect()),
        )
        .with(
            "seed",
            Column::I64(r.iter().map(|r| r.seed as i64).collect()),
        )
        .f64("best", r.iter().map(|r| r.best).collect())
        .with(
            "evaluations_to_1pct",
            Column::OptF64(r.iter().map(|r| r.to_within.map(|n| n as f64)).collect()),
        )
        .with(
            "evaluations",
            Column::I64(r.iter().map(|r| r.evaluations as i64).collect()),
        )
        .with(
            "wall_time",
            Column::OptF64(r.iter().map(|r| r.wall_time).collect()),
        )
        .f64("simulated_s", r.iter().map(|r| r.simulated).collect())
}

/// The best-so-far band of every solver (`race_history.parquet`, the figure's data).
pub fn history_table(race: &Race) -> Table {
    let rows: Vec<(&str, u64, [f64; 3])> = race
        .solvers
        .iter()
        .flat_map(|s| s.history.iter().map(|(k, v)| (s.solver.as_str(), *k, *v)))
        .collect();
    Table::new()
        .with(
            "solver",
            Column::Str(rows.iter().map(|r| r.0.to_string()).collect()),
        )
        .with(
            "evaluations",
            Column::I64(rows.iter().map(|r| r.1 as i64).collect()),
        )
        .f64("best_median", rows.iter().map(|r| r.2[0]).collect())
        .f64("best_min", rows.iter().map(|r| r.2[1]).collect())
        .f64("best_max", rows.iter().map(|r| r.2[2]).collect())
}

fn cell(v: Option<f64>) -> String {
    v.filter(|v| v.is_finite())
        .map_or("—".to_string(), |v| format!("{v}"))
}

fn seconds(v: Option<f64>) -> String {
    v.filter(|v| v.is_finite())
        .map_or("—".to_string(), |v| format!("{v:.2}"))
}

/// `race.md`: the study, the budget and the race's best, the solver table and the run table.
pub fn markdown(study: &Study, race: &Race) -> String {
    let mut md = format!(
        "# Solver race: {}\n\nStudy `{}` (hash {}), objective `{}`, {} per run. ",
        study
            .path
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy()),
        study.path.display(),
        study.hash,
        race.objective,
        race.budget.describe()
    );
    match (race.best, race.threshold) {
        (Some(b), Some(t)) => md.push_str(&format!(
            "Best found by any run: {b}; \"to 1 %\" counts the evaluations until a run's best so \
             far is at most {t} (— : never).\n\n"
        )),
        _ => md.push_str("No run found a feasible point.\n\n"),
    }
    md.push_str(
        "| solver | seeds | median best | min best | max best | evaluations to 1 % (median) | \
         evaluations (median) | simulated s (median) | median wall time (s) |\n\
         |---|---|---|---|---|---|---|---|---|\n",
    );
    for s in &race.solvers {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {:.0} | {} |\n",
            s.solver,
            s.seeds,
            cell(Some(s.best[0])),
            cell(Some(s.best[1])),
            cell(Some(s.best[2])),
            cell(s.to_within),
            s.evaluations,
            s.simulated,
            seconds(s.wall_time)
        ));
    }
    md.push_str(
        "\n## Runs\n\n| solver | seed | best | evaluations to 1 % | evaluations | simulated s | \
         wall time (s) |\n|---|---|---|---|---|---|---|\n",
    );
    for r in &race.runs {
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.0} | {} |\n",
            r.solver,
            r.seed,
            cell(Some(r.best)),
            r.to_within.map_or("—".to_string(), |n| n.to_string()),
            r.evaluations,
            r.simulated,
            seconds(r.wall_time)
        ));
    }
    md.push_str(
        "\nEach run is a study folder `<solver>/seed-<k>/` with its `study.toml`; wall time is \
         that of the session that finished the run; simulated seconds count a capped \
         evaluation's part run and every other's full runs, over its patients.\n",
    );
    md
}

/// Write the race's tables into `out`: `race.parquet`, `race_runs.parquet`,
/// `race_history.parquet`, `race.md` and `race.json` (the race's settings and best).
pub fn write(study: &Study, race: &Race, seeds: &[u64], out: &Path) -> Result<()> {
    solver_table(race).write_parquet(&out.join("race.parquet"))?;
    run_table(race).write_parquet(&out.join("race_runs.parquet"))?;
    history_table(race).write_parquet(&out.join("race_history.parquet"))?;
    write_text(&out.join("race.md"), &markdown(study, race))?;
    write_json(
        &out.join("race.json"),
        &json!({
            "study_file": study.path.display().to_string(),
            "study_hash": study.hash,
            "system": study.system.name(),
            "objective": race.objective,
            "budget": race.budget.evaluations,
            "wall_clock": race.budget.wall_clock,
            "seeds": seeds,
            "solvers": race.solvers.iter().map(|s| s.solver.clone()).collect::<Vec<_>>(),
            "best": race.best,
            "threshold": race.threshold,
        }),
    )
}
