//! `rehabtune eval`: one evaluation, printed as JSON on stdout — the hook for external
//! optimisers (Optuna, nevergrad) that drive rehabtune from outside.
//!
//! Without `--study`: the system's preset, `--config`, `--set` → its metrics, and, with
//! `--objective METRIC[:REDUCE[:FROM[:TO]]]` (repeatable, summed), an objective. With
//! `--study FILE`: the study's base configuration, objectives, constraints and population;
//! `--set` on a study parameter sets that parameter, on any other key the base.

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::study::UsageError;
use super::ConfigArgs;
use crate::config::Origin;
use crate::tune::budget::BudgetSpec;
use crate::tune::eval::Evaluator;
use crate::tune::log::EvalStatus;
use crate::tune::objective::{Reduce, Term};
use crate::tune::progress::Progress;
use crate::tune::{system_by_name, Study};

/// Arguments of `rehabtune eval`.
#[derive(Debug, Args)]
#[command(
    after_help = "With --study, --set on a study parameter must lie within its bounds \
(exit 2 otherwise); an integer parameter is rounded to the nearest integer, as the study's \
solvers round it, and the JSON's `parameters` report the value that ran. --objective is checked \
against the system's metrics before the run (exit 2 for an unknown metric or a reduction that \
does not fit)."
)]
pub struct EvalArgs {
    /// `gait`, `bws`, `full` or `synthetic` (not with `--study`: the study names its system).
    #[arg(long)]
    pub system: Option<String>,
    /// Preset: a gait condition (1, 2, 3) or a BWS scenario (step, squat, walk).
    #[arg(long)]
    pub preset: Option<String>,
    /// Score with this study's objectives, constraints and population (its system and preset;
    /// `--system`, `--preset` and `--objective` are refused with it).
    #[arg(long, conflicts_with_all = ["system", "preset", "objective"])]
    pub study: Option<PathBuf>,
    /// Objective term `METRIC[:REDUCE[:FROM[:TO]]]`, e.g. `rrmse_hip:mean:8:15` (summed).
    #[arg(long)]
    pub objective: Vec<String>,
    #[command(flatten)]
    pub config: ConfigArgs,
}

fn parse_term(s: &str) -> Result<Term, UsageError> {
    let bad = |m: String| UsageError(format!("--objective {s}: {m}"));
    let parts: Vec<&str> = s.split(':').collect();
    if parts.len() > 4 {
        return Err(bad(format!(
            "{} parts; expected METRIC[:REDUCE[:FROM[:TO]]]",
            parts.len()
        )));
    }
    let reduce = match parts.get(1) {
        None => Reduce::Value,
        Some(r) => serde_json::from_value::<Reduce>(json!(r)).map_err(|e| bad(e.to_string()))?,
    };
    let int = |i: usize| -> Result<Option<i64>, UsageError> {
        parts
            .get(i)
            .map(|x| x.parse::<i64>().map_err(|e| bad(e.to_string())))
            .transpose()
    };
    Ok(Term {
        from: int(2)?,
        to: int(3)?,
        ..Term::new(parts[0], reduce)
    })
}

/// A preset from the command line as a TOML value (a number if it parses as one).
fn preset_value(p: &str) -> toml::Value {
    p.parse::<i64>()
        .map_or_else(|_| toml::Value::String(p.into()), toml::Value::Integer)
}

/// Run `rehabtune eval`.
pub fn run(a: EvalArgs) -> Result<i32> {
    if let Some(path) = &a.study {
        let mut study = Study::load(path)?;
        let mut values: Vec<f64> = study.space.params.iter().map(|p| p.start_value()).collect();
        let mut base = study.base.clone();
        if let Some(f) = &a.config.config {
            base.file(f)?;
        }
        for s in &a.config.set {
            let (k, v) = s
                .split_once('=')
                .ok_or_else(|| UsageError(format!("--set {s}: expected dotted.key=value")))?;
            match study.space.params.iter().position(|p| p.key == k.trim()) {
                Some(i) => {
                    let p = &study.space.params[i];
                    let x = v
                        .trim()
                        .parse::<f64>()
                        .map_err(|_| UsageError(format!("--set {s}: not a number")))?;
                    if !(x >= p.lower && x <= p.upper) {
                        return Err(UsageError(format!(
                            "--set {s}: key `{}` = {x} is outside the study's bounds; \
                             allowed: [{}, {}]",
                            p.key, p.lower, p.upper
                        ))
                        .into());
                    }
                    // As the solvers round it; the value that ran is reported.
                    values[i] = p.finish(x);
                }
                None => {
                    base.set(s)?;
                }
            }
        }
        let built = base.build()?;
        study.system.preflight(&built).map_err(UsageError)?;
        study.base = base;
        let budget = BudgetSpec::default().start(1);
        let ev = Evaluator::new(&study, None, Vec::new(), budget, Progress::new(false, 0));
        let r = ev.evaluate(0, &values);
        let out = json!({
            "status": r.status,
            "message": r.message,
            "objective": r.objectives[0],
            "objectives": study.objectives.iter().zip(&r.objectives).map(|(o, v)| (o.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
            "parameters": study.space.params.iter().zip(&r.params).map(|(p, v)| (p.key.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
            "metrics": r.metrics,
            "wall_time": r.wall_time,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(if r.status == EvalStatus::Failed { 1 } else { 0 });
    }
    let name = a
        .system
        .as_deref()
        .ok_or_else(|| UsageError("eval needs --system or --study".into()))?;
    let system = system_by_name(name).ok_or_else(|| {
        UsageError(format!(
            "unknown system `{name}`; expected one of: {}",
            crate::tune::system::system_names().join(", ")
        ))
    })?;
    let terms = a
        .objective
        .iter()
        .map(|s| parse_term(s))
        .collect::<Result<Vec<_>, _>>()?;
    let schema = system.schema();
    for (s, t) in a.objective.iter().zip(&terms) {
        schema
            .check_term(system.name(), t)
            .map_err(|e| UsageError(format!("--objective {s}: {}", e.message)))?;
    }
    // A key the system does not read would change nothing: refused as a study's would be.
    for s in &a.config.set {
        let Some((key, _)) = s.split_once('=') else {
            continue; // refused below, as a malformed assignment
        };
        let key = key.trim();
        if !crate::tune::system::reads_key(system.keys(), key) {
            return Err(UsageError(format!(
                "--set {s}: `{key}` is not read by the {} system (its keys: {})",
                system.name(),
                system.keys().join(", ")
            ))
            .into());
        }
    }
    let preset = a.preset.as_deref().map(preset_value);
    let base = system.base(preset.as_ref()).map_err(UsageError)?;
    let origin = Origin::Preset(a.preset.clone().unwrap_or_else(|| "defaults".into()));
    let config = a.config.build(&base, origin)?;
    system.preflight(&config).map_err(UsageError)?;
    for (s, t) in a.objective.iter().zip(&terms) {
        if let (Some(from), Some((bound, why))) = (t.from, system.series_bound(&config, &t.metric))
        {
            if from > bound as i64 {
                return Err(UsageError(format!(
                    "--objective {s}: from = {from}, but `{}` has at most {bound} entries \
                     ({why}); allowed: from <= {bound}",
                    t.metric
                ))
                .into());
            }
        }
    }
    let t0 = std::time::Instant::now();
    let metrics = system.run(&config)?;
    let mut out = json!({"system": system.name(), "metrics": metrics, "wall_time": t0.elapsed().as_secs_f64()});
    if !terms.is_empty() {
        let mut total = 0.0;
        for t in &terms {
            total += t
                .eval(&metrics)
                .map_err(|e| anyhow::anyhow!("objective: {e}"))?;
        }
        out["objective"] = json!(total);
    }
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(0)
}
