//! The solver race: one study run with several solvers and seeds at the same evaluation budget,
//! and the tables that compare them.
//!
//! Each (solver, seed) run is an ordinary study of its own: the study's text rewritten
//! ([`derive_text`]) with `[solver]` set to that solver, `seed` to that seed and
//! `budget.max_evaluations` to the race's budget, written as `study.toml` into the run's folder
//! `<out>/<solver>/seed-<k>/` and run there exactly as `rehabtune study` runs that file (so
//! `rehabtune study <run>/study.toml --out <run> --resume` reproduces or continues it). The
//! rewriting:
//!
//! - the study's own solver keeps its settings; another solver takes its defaults, and the
//!   study's `batch` if both are sampling solvers; `random` and `lhs` take `samples` = the budget
//!   (a 600-point hypercube, not the first 600 points of a larger one);
//! - a chain candidate `a+b` (e.g. `lhs+nelder-mead`) becomes `[[phase]]` tables: the last phase
//!   gets ⌊budget/4⌋ evaluations, the earlier ones the rest ([`chain_budgets`]); a study that is
//!   itself a chain, raced with a single solver, loses its phases;
//! - the run's budget is the race's ([`RunBudget`]): `--budget B` evaluations, `--wall-clock S`
//!   seconds, or both (whichever ends first). The study's own `budget.wall_clock` is dropped
//!   unless the race gives one; `budget.target` is kept. At equal evaluations the tables are a
//!   function of the study and the seeds; at equal wall time (`--wall-clock`, which a user's
//!   night is measured in) a run's evaluations depend on the machine, and the table says how
//!   many each run reached and how many simulated seconds they took;
//! - at equal wall time a chain's phases get shares of the time as their own `wall_clock`
//!   (the last ¼, the earlier ones equal shares of the rest, [`chain_shares`]) and, without
//!   `--budget`, equal shares of [`MAX_EVALUATIONS`]; a Latin hypercube or random plan needs its size
//!   before it runs, so `lhs` and `random` at equal wall time need `--budget` for `samples`;
//! - a `[population]` without its own `seed` gets the study's seed, so every run of the race
//!   minimises the same objective over the same patients (the race's seed seeds the solver).
//!
//! The tables are computed from the runs' logs only ([`read_run`], [`summarise`]): a run's best
//! is the lowest first objective of its `ok` evaluations (as in its `best.toml`; a run without a
//! feasible evaluation scores the study's penalty), and its evaluations to 1 % the number of
//! evaluations, in id order, after which its best so far is within 1 % of the best any run of
//! the race found (b ≤ b* + 0.01·|b*|). Everything but the wall-time columns is a pure function
//! of the logs, which depend on the study file and the seed only: the tables do not depend on
//! the thread count or on how often a run was interrupted and resumed.

use std::path::{Path, PathBuf};

use anyhow::Result;

use super::budget::{MAX_EVALUATIONS, MAX_WALL_CLOCK};
use super::log::{self, EvalStatus, LOG_FILE};
use super::spec::{SAMPLING_SOLVERS, SOLVERS};
use super::Study;

/// The study file of a run, in its folder.
pub const RUN_STUDY: &str = "study.toml";

/// The most seeds per solver in one race.
pub const MAX_SEEDS: u64 = 1000;

/// The fraction of the best objective within which a run counts as having reached it.
pub const WITHIN: f64 = 0.01;

/// Parse `--solvers`: comma-separated candidates, each once: a solver name, or a phase chain of
/// names joined by `+` (`lhs+nelder-mead`: a Latin hypercube, then Nelder–Mead from its best);
/// `cmaes@ipop` is CMA-ES with IPOP restarts (`ipop = true`, its default tolerances).
pub fn parse_solvers(list: &str) -> Result<Vec<String>, String> {
    let mut names: Vec<String> = Vec::new();
    for name in list.split(',').map(str::trim) {
        for part in name.split('+') {
            if let Some((solver, variant)) = part.split_once('@') {
                if (solver, variant) != ("cmaes", "ipop") {
                    return Err(format!(
                        "--solvers {list}: unknown variant `{part}`; allowed: cmaes@ipop \
                         (CMA-ES with IPOP restarts)"
                    ));
                }
                continue;
            }
            if !SOLVERS.contains(&part) {
                return Err(format!(
                    "--solvers {list}: unknown solver `{part}`; allowed: a comma-separated list \
                     of {} or chains of them joined by `+` (e.g. lhs+nelder-mead)",
                    SOLVERS.join(", ")
                ));
            }
        }
        if names.iter().any(|n| n == name) {
            return Err(format!("--solvers {list}: `{name}` is given twice"));
        }
        names.push(name.to_string());
    }
    Ok(names)
}

/// The budgets of a chain's phases out of `budget` evaluations: the last (local) phase
/// ⌊budget/4⌋, the earlier ones equal shares of the rest (the first takes the remainder).
pub fn chain_budgets(phases: usize, budget: u64) -> Vec<u64> {
    if phases <= 1 {
        return vec![budget];
    }
    let last = budget / 4;
    let rest = budget - last;
    let each = rest / (phases as u64 - 1);
    let mut v = vec![each; phases - 1];
    v[0] += rest - each * (phases as u64 - 1);
    v.push(last);
    v
}

/// The time shares of a chain's phases out of `seconds`: the last (local) phase ¼, the earlier
/// ones equal shares of the rest.
pub fn chain_shares(phases: usize, seconds: f64) -> Vec<f64> {
    if phases <= 1 {
        return vec![seconds];
    }
    let last = seconds / 4.0;
    let each = (seconds - last) / (phases - 1) as f64;
    let mut v = vec![each; phases - 1];
    v.push(last);
    v
}

/// What each run of a race gets: evaluations, wall-clock seconds, or both (whichever ends
/// first); at least one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunBudget {
    /// Evaluations per run (`--budget`).
    pub evaluations: Option<u64>,
    /// Wall-clock seconds per run (`--wall-clock`).
    pub wall_clock: Option<f64>,
}

impl RunBudget {
    /// Check `--budget` and `--wall-clock`: at least one; evaluations in [1,
    /// [`MAX_EVALUATIONS`]], seconds in (0, [`MAX_WALL_CLOCK`]].
    pub fn new(evaluations: Option<u64>, wall_clock: Option<f64>) -> Result<Self, String> {
        if let Some(b) = evaluations {
            check_budget(b)?;
        }
        if let Some(w) = wall_clock {
            if !(w > 0.0 && w <= MAX_WALL_CLOCK) {
                return Err(format!(
                    "--wall-clock {w}: allowed: seconds in (0, {MAX_WALL_CLOCK:e}] per run"
                ));
            }
        }
        if evaluations.is_none() && wall_clock.is_none() {
            return Err("give --budget B (evaluations per run), --wall-clock SECONDS (per run,                         on one thread so runs compare), or both"
                .into());
        }
        Ok(RunBudget {
            evaluations,
            wall_clock,
        })
    }

    /// The flags that gave it: `--budget 1000`, `--wall-clock 15`, or both.
    pub fn flags(&self) -> String {
        let b = self.evaluations.map(|b| format!("--budget {b}"));
        let w = self.wall_clock.map(|w| format!("--wall-clock {w}"));
        [b, w].into_iter().flatten().collect::<Vec<_>>().join(" ")
    }

    /// "1000 evaluations", "15 s of wall time", "15 s of wall time or 1000 evaluations".
    pub fn describe(&self) -> String {
        match (self.evaluations, self.wall_clock) {
            (Some(b), None) => format!("{b} evaluations"),
            (None, Some(w)) => format!("{w} s of wall time"),
            (Some(b), Some(w)) => format!("{w} s of wall time or {b} evaluations"),
            (None, None) => "no budget".into(),
        }
    }
}

/// Check `--budget`: an integer in [1, [`MAX_EVALUATIONS`]].
pub fn check_budget(budget: u64) -> Result<(), String> {
    if (1..=MAX_EVALUATIONS).contains(&budget) {
        Ok(())
    } else {
        Err(format!(
            "--budget {budget}: allowed: an integer in [1, {MAX_EVALUATIONS}] (evaluations per run)"
        ))
    }
}

/// Parse `--seeds`: `S` for the seeds 1..=S (S in [1, [`MAX_SEEDS`]]), or a comma-separated
/// list of distinct seeds (`1,2,5`; a single seed `5,`), each in [0, 2^63 − 1].
pub fn parse_seeds(s: &str) -> Result<Vec<u64>, String> {
    let allowed = format!(
        "allowed: S in [1, {MAX_SEEDS}] for the seeds 1..=S, or a comma-separated list of \
         distinct seeds in [0, {}] such as 1,2,5",
        i64::MAX
    );
    let bad = || format!("--seeds {s}: {allowed}");
    if !s.contains(',') {
        let n: u64 = s.trim().parse().map_err(|_| bad())?;
        if !(1..=MAX_SEEDS).contains(&n) {
            return Err(bad());
        }
        return Ok((1..=n).collect());
    }
    let mut seeds: Vec<u64> = Vec::new();
    for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let k: u64 = part.parse().map_err(|_| bad())?;
        if k > i64::MAX as u64 || seeds.contains(&k) {
            return Err(bad());
        }
        seeds.push(k);
    }
    if seeds.is_empty() || seeds.len() as u64 > MAX_SEEDS {
        return Err(bad());
    }
    Ok(seeds)
}

/// The text of the run of `study` with `solver`, `seed` and `budget` (the rules in the module's
/// doc).
pub fn derive_text(
    study: &Study,
    solver: &str,
    seed: u64,
    budget: RunBudget,
) -> Result<String, String> {
    use toml::Value;
    let mut doc: toml::Table = study
        .text
        .parse()
        .map_err(|e| format!("{}: {e}", study.path.display()))?;
    // The study's own phase tables: its `[solver]`, or its `[[phase]]` chain.
    let own: Vec<toml::Table> = match (doc.remove("solver"), doc.remove("phase")) {
        (Some(Value::Table(t)), _) => vec![t],
        (_, Some(Value::Array(a))) => a
            .into_iter()
            .filter_map(|v| v.as_table().cloned())
            .collect(),
        _ => Vec::new(),
    };
    let own_names: Vec<&str> = own
        .iter()
        .map(|t| t.get("name").and_then(Value::as_str).unwrap_or(""))
        .collect();
    let parts: Vec<&str> = solver.split('+').collect();
    let names: Vec<&str> = parts
        .iter()
        .map(|p| p.split_once('@').map_or(*p, |(n, _)| n))
        .collect();
    let own_batch = own.iter().find_map(|t| t.get("batch")).cloned();
    let budgets = budget
        .evaluations
        .map(|b| {
            chain_budgets(names.len(), b)
                .into_iter()
                .map(Some)
                .collect()
        })
        .unwrap_or_else(|| vec![None; names.len()]);
    let shares = budget.wall_clock.map(|w| chain_shares(names.len(), w));
    let mut tables = Vec::new();
    for (i, name) in names.iter().enumerate() {
        // The study's own candidate keeps its settings; another takes its solvers' defaults.
        let mut t = if own_names == parts {
            own[i].clone()
        } else {
            let mut t = toml::Table::new();
            t.insert("name".into(), (*name).into());
            if let (true, true, Some(b)) = (
                SAMPLING_SOLVERS.contains(name),
                study.phases().iter().any(|p| p.solver.is_sampling()),
                &own_batch,
            ) {
                t.insert("batch".into(), b.clone());
            }
            t
        };
        if parts[i].ends_with("@ipop") {
            t.insert("ipop".into(), Value::Boolean(true));
        }
        // The phase's budget: a sampling plan's size, or a chain phase's evaluations (and, at
        // equal wall time, its share of the time).
        let n = budgets[i].unwrap_or(MAX_EVALUATIONS / names.len() as u64);
        if matches!(*name, "random" | "lhs") {
            if budgets[i].is_none() {
                return Err(format!(
                    "--solvers {solver} --wall-clock without --budget: `{name}` plans its \
                     samples before it runs; give --budget for their number"
                ));
            }
            t.insert("samples".into(), Value::Integer(n as i64));
        } else if names.len() > 1 {
            t.remove("best");
            if *name != "grid" || budgets[i].is_some() {
                t.insert("max_evaluations".into(), Value::Integer(n as i64));
            }
        }
        if let (Some(shares), true) = (&shares, names.len() > 1) {
            t.insert("wall_clock".into(), Value::Float(shares[i]));
        }
        tables.push(t);
    }
    if tables.len() == 1 {
        doc.insert("solver".into(), Value::Table(tables.remove(0)));
    } else {
        doc.insert(
            "phase".into(),
            Value::Array(tables.into_iter().map(Value::Table).collect()),
        );
    }
    doc.insert("seed".into(), Value::Integer(seed as i64));
    if let Some(Value::Table(pop)) = doc.get_mut("population") {
        pop.entry("seed")
            .or_insert(Value::Integer(study.seed as i64));
    }
    let b = doc
        .entry("budget")
        .or_insert_with(|| Value::Table(toml::Table::new()));
    if let Value::Table(b) = b {
        // A chain's budget is the sum of its phases' (its time, theirs).
        b.remove("max_evaluations");
        b.remove("wall_clock");
        if !solver.contains('+') {
            if let Some(n) = budget.evaluations {
                b.insert("max_evaluations".into(), Value::Integer(n as i64));
            }
            if let Some(w) = budget.wall_clock {
                b.insert("wall_clock".into(), Value::Float(w));
            }
        }
    }
    if doc
        .get("budget")
        .and_then(Value::as_table)
        .is_some_and(toml::Table::is_empty)
    {
        doc.remove("budget");
    }
    let body = toml::to_string(&doc).map_err(|e| e.to_string())?;
    let reproduces = if budget.wall_clock.is_some() {
        "# `rehabtune study` of this file runs it again (at equal wall time, not the same \
         evaluations: a clock depends on the machine); `--resume` in this folder continues it.\n"
    } else {
        "# `rehabtune study` of this file reproduces it (`--resume` in this folder continues it).\n"
    };
    Ok(format!(
        "# A run of `rehabtune race`: solver {solver}, seed {seed}, {}.\n{reproduces}{body}",
        budget.describe()
    ))
}

/// One (solver, seed) run of a race.
#[derive(Debug)]
pub struct RaceRun {
    /// The solver's name.
    pub solver: String,
    /// The study seed of the run.
    pub seed: u64,
    /// The run's study folder.
    pub dir: PathBuf,
    /// The run's study text (written as `dir/study.toml`).
    pub text: String,
    /// The run's study, validated.
    pub study: Study,
}

/// What a run's folder holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// No log: the run starts.
    New,
    /// A log that the run's last session did not finish: `--resume`.
    Partial,
    /// A finished run (its summary counts every record of its log): re-used as it is.
    Finished,
}

/// The folder of the run of `solver` with `seed` below `out`.
pub fn run_dir(out: &Path, solver: &str, seed: u64) -> PathBuf {
    out.join(solver).join(format!("seed-{seed}"))
}

/// Every run of the race, solver by solver, seed by seed; each derived study is validated, so
/// a combination the study cannot run (a budget smaller than a simplex, a grid without points)
/// is refused before anything runs, naming the flags.
pub fn plan(
    study: &Study,
    solvers: &[String],
    seeds: &[u64],
    budget: RunBudget,
    out: &Path,
) -> Result<Vec<RaceRun>, String> {
    let mut runs = Vec::new();
    for solver in solvers {
        for &seed in seeds {
            let dir = run_dir(out, solver, seed);
            let text = derive_text(study, solver, seed, budget)?;
            let run_study = Study::from_text(&dir.join(RUN_STUDY), &text).map_err(|e| {
                format!(
                    "--solvers {solver} {} (seed {seed}): the derived study is refused: {}",
                    budget.flags(),
                    e.message
                )
            })?;
            runs.push(RaceRun {
                solver: solver.clone(),
                seed,
                dir,
                text,
                study: run_study,
            });
        }
    }
    Ok(runs)
}

impl RaceRun {
    /// The state of the run's folder; a folder holding another study (another version of the
    /// study file, or of the race's flags) is refused, never mixed or overwritten.
    pub fn state(&self) -> Result<RunState, String> {
        let other = |what: &str| {
            format!(
                "{}: {what} of another study than this race's run (the study file changed?); \
                 refusing to mix them: use another --out or remove the folder",
                self.dir.display()
            )
        };
        let file = self.dir.join(RUN_STUDY);
        if file.exists() && std::fs::read_to_string(&file).ok().as_deref() != Some(&self.text) {
            return Err(other(&format!("{RUN_STUDY} is the file")));
        }
        let log_path = self.dir.join(LOG_FILE);
        if !log_path.exists() {
            return Ok(RunState::New);
        }
        let (header, records, _) = log::read(&log_path).map_err(|e| format!("{e:#}"))?;
        if header.study_text != self.text || header.shard.is_some() {
            return Err(other(&format!("{LOG_FILE} is the log")));
        }
        let summary = std::fs::read_to_string(self.dir.join("summary.json"))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok());
        // Finished only if the folder is whole, as a finished study leaves it: its study file,
        // a summary of every logged record, its table (and best point, if one is feasible). A
        // damaged one (a file deleted or corrupt) is resumed, which writes them again from the
        // log without evaluating anything twice.
        let whole = file.is_file()
            && self.dir.join("evaluations.parquet").is_file()
            && (self.dir.join("best.toml").is_file()
                || !records.iter().any(|r| r.status == EvalStatus::Ok));
        let finished = whole
            && summary.is_some_and(|s| {
                s["study_hash"].as_str() == Some(self.study.hash.as_str())
                    && s["evaluations"].as_u64() == Some(records.len() as u64)
            });
        Ok(if finished {
            RunState::Finished
        } else {
            RunState::Partial
        })
    }
}

mod summary;
pub use summary::*;

#[cfg(test)]
mod tests;
