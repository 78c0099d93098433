//! `rehabtune eval`: one evaluation, printed as JSON on stdout — the hook for external
//! optimisers (Optuna, nevergrad) that drive rehabtune from outside.
//!
//! Without `--study`: the system's preset, `--config`, `--set` → its metrics, and, with
//! `--objective METRIC[:REDUCE[:FROM[:TO]]]` (repeatable, summed), an objective. With
//! `--study FILE`: the study's base configuration, objectives, constraints and population;
//! `--set` on a study parameter sets that parameter, on any other key the base.
//! `--space --study FILE` prints the study's search space instead and runs nothing.
//!
//! Exit status: 0 whenever a scored result is printed — `ok`, and also `infeasible`,
//! `diverged` and `failed`, which carry the study's penalty as their objectives; 2 for bad input
//! (nothing on stdout). The evaluation runs on `--threads` threads (default 1).

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::study::UsageError;
use super::ConfigArgs;
use crate::config::Origin;
use crate::tune::budget::BudgetSpec;
use crate::tune::eval::Evaluator;
use crate::tune::objective::{Reduce, Term};
use crate::tune::point::Refused;
use crate::tune::progress::Progress;
use crate::tune::space::{Kind, Parameter, Scale};
use crate::tune::{system_by_name, Study};

/// Arguments of `rehabtune eval`.
#[derive(Debug, Args)]
#[command(
    after_help = "With --study, --set on a study parameter must lie within its bounds \
(exit 2 otherwise); an integer parameter is rounded as the study's solvers round it (to the \
nearest integer, halves away from zero): the JSON's `parameters` hold the values that ran and \
`given` the study parameters' values as given. --set of a configuration key that is not a study \
parameter (any key the system reads; with or without --study) is run and echoed: `given` holds \
it as given and `configuration` as it ran (e.g. `gait.dt = 1e-3` as 0.001); so every value \
that differs from the study or preset is in the JSON. Every scored result exits 0, the failed, \
diverged and infeasible ones with `status`, `message` and the penalty as `objective`. \
--space prints {parameters: [{key, lower, upper, scale, kind, start?, values?}], objectives: \
[{name, direction}], penalty}. --objective is checked against the system's metrics before the \
run (exit 2 for an unknown metric or a reduction that does not fit)."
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
    /// Print the study's search space as JSON (parameters with bounds, scale, kind and start;
    /// objectives and their direction; the penalty) and run nothing.
    #[arg(long, requires = "study", conflicts_with_all = ["set", "config", "threads"])]
    pub space: bool,
    /// Worker threads for the evaluation, its patient population included (default 1, so
    /// that parallel outside workers do not oversubscribe the machine).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// With --study: stop the run once its first objective is known to be >= VALUE (or the run
    /// infeasible for sure) and print `status = "capped"` with the lower bound as `objective`
    /// and `bound` (exit 0): a pruned trial for an outside optimiser.
    #[arg(long, value_name = "VALUE", requires = "study")]
    pub cap: Option<f64>,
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

/// The study's search space as JSON (`--space`): the parameters in study-file order, the
/// objectives (all minimised) and the penalty.
pub fn space_json(study: &Study) -> serde_json::Value {
    let params: Vec<serde_json::Value> = study
        .space
        .params
        .iter()
        .map(|p| {
            let integer = p.kind == Kind::Integer;
            // An integer parameter's bounds are its first and last integer.
            let (lower, upper) = if integer {
                (json!(p.lower.ceil() as i64), json!(p.upper.floor() as i64))
            } else {
                (json!(p.lower), json!(p.upper))
            };
            let mut j = json!({
                "key": p.key,
                "lower": lower,
                "upper": upper,
                "scale": match p.scale { Scale::Linear => "linear", Scale::Log => "log" },
                "kind": if integer { "integer" } else { "real" },
            });
            if p.start.is_some() {
                j["start"] = value_json(p, p.start_value());
            }
            if p.values.is_some() {
                let grid = p.grid().unwrap_or_default();
                j["values"] = grid.iter().map(|v| value_json(p, *v)).collect();
            }
            j
        })
        .collect();
    json!({
        "parameters": params,
        "objectives": study.objectives.iter().map(|o| json!({"name": o.name, "direction": "minimize"})).collect::<Vec<_>>(),
        "penalty": study.penalty,
    })
}

/// A parameter's value as JSON: an integer parameter's as an integer.
fn value_json(p: &Parameter, v: f64) -> serde_json::Value {
    match p.kind {
        Kind::Integer => json!(v as i64),
        Kind::Real => json!(v),
    }
}

/// Run `rehabtune eval`.
pub fn run(a: EvalArgs) -> Result<i32> {
    let pool = super::study::pool(Some(a.threads))?;
    if a.space {
        let path = a
            .study
            .as_deref()
            .ok_or_else(|| UsageError("--space needs --study FILE".into()))?;
        let study = Study::load(path)?;
        crate::outln!("{}", serde_json::to_string_pretty(&space_json(&study))?);
        return Ok(0);
    }
    let out = pool.install(|| match &a.study {
        Some(path) => eval_study(&a, path),
        None => eval_system(&a),
    })?;
    crate::outln!("{}", serde_json::to_string_pretty(&out)?);
    Ok(0)
}

/// One evaluation scored by a study, as JSON. Every scored result — ok, infeasible, diverged or
/// failed (the last three with the study's penalty as objectives) — is a value; bad input an
/// error (exit 2, before anything is printed).
fn eval_study(a: &EvalArgs, path: &Path) -> Result<serde_json::Value> {
    let mut study = Study::load(path)?;
    let point = crate::tune::point::assign(&study, a.config.config.as_deref(), &a.config.set)
        .map_err(|e| match e {
            Refused::Usage(m) => anyhow::Error::from(UsageError(m)),
            Refused::Config(c) => c.into(),
        })?;
    let given = point.given_json();
    // The `--set` keys that are not study parameters, echoed as they ran under `configuration`.
    let configured = point.configured_keys();
    let values = point.values;
    let base = point.base.unwrap_or_else(|| study.base.clone());
    let built = base.build()?;
    study.base = base;
    // A population's patients run on the `--threads` workers at once.
    super::study::check_concurrent_memory(&study, rayon::current_num_threads(), 1)?;
    let budget = BudgetSpec::default().start(1);
    if let Some(c) = a.cap.filter(|c| c.is_nan()) {
        return Err(UsageError(format!("--cap {c}: allowed: a number")).into());
    }
    let ev = Evaluator::new(&study, None, Vec::new(), budget, Progress::new(false, 0))
        .with_capping(a.cap.is_some());
    let r = ev.evaluate_capped(0, &values, a.cap);
    let out = json!({
        "status": r.status,
        "message": r.message,
        "objective": r.objectives[0],
        "objectives": study.objectives.iter().zip(&r.objectives).map(|(o, v)| (o.name.clone(), json!(v))).collect::<serde_json::Map<_, _>>(),
        "parameters": study.space.params.iter().zip(&r.params).map(|(p, v)| (p.key.clone(), value_json(p, *v))).collect::<serde_json::Map<_, _>>(),
        "given": given,
        "configuration": crate::tune::point::ran(&built, &configured),
        "metrics": r.metrics,
        "threads": rayon::current_num_threads(),
        "wall_time": r.wall_time,
    });
    let mut out = out;
    if let Some(c) = &r.cap {
        out["bound"] = json!(c.bound);
        out["stopped_at"] = json!(c.at);
        out["full_time"] = json!(c.of);
    }
    Ok(out)
}

/// A `--set` value as given: the TOML value it parses as, as JSON (a string if it is none).
fn given_json(raw: &str) -> serde_json::Value {
    let v = crate::config::parse_value(raw.trim());
    serde_json::to_value(&v).unwrap_or_else(|_| json!(raw.trim()))
}

/// One run of a system as JSON: its metrics and, with `--objective`, the summed objective.
fn eval_system(a: &EvalArgs) -> Result<serde_json::Value> {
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
    let mut given = serde_json::Map::new();
    let mut configured = Vec::new();
    for s in &a.config.set {
        if let Some((k, v)) = s.split_once('=') {
            given.insert(k.trim().to_string(), given_json(v));
            configured.push(k.trim().to_string());
        }
    }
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
    let status = metrics["status"].as_str().unwrap_or("ok").to_string();
    let mut out = json!({"system": system.name(), "status": status, "given": given,
                         "configuration": crate::tune::point::ran(&config, &configured), "metrics": metrics,
                         "threads": rayon::current_num_threads(), "wall_time": t0.elapsed().as_secs_f64()});
    if !terms.is_empty() && status != "ok" {
        // A diverged or stopped run has no objective outside a study (no penalty): null.
        out["objective"] = serde_json::Value::Null;
    } else if !terms.is_empty() {
        let mut total = 0.0;
        for t in &terms {
            total += t
                .eval(&metrics)
                .map_err(|e| anyhow::anyhow!("objective: {e}"))?;
        }
        out["objective"] = json!(total);
    }
    Ok(out)
}
