//! `rehabtune check FILE…`: re-evaluate the best gains stored in `best.toml` files and compare
//! each objective with its stored value: exit 0 if every one is within the stored tolerance,
//! 1 otherwise, 2 for bad input — the base of regression tests on optimal gains.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;

use super::study::UsageError;
use crate::tune::budget::BudgetSpec;
use crate::tune::eval::Evaluator;
use crate::tune::log::EvalStatus;
use crate::tune::progress::Progress;
use crate::tune::Study;

/// Arguments of `rehabtune check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// `best.toml` files written by `rehabtune study`.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
}

fn get<'a>(doc: &'a toml::Table, key: &str, path: &Path) -> Result<&'a toml::Value, UsageError> {
    doc.get(key)
        .ok_or_else(|| UsageError(format!("{}: missing `{key}`", path.display())))
}

/// The top-level keys of a `best.toml` (as [`crate::tune::report::best_toml`] writes them).
/// `at_bound` (the parameters at a bound of their range) is information for the reader: it is
/// accepted and not checked.
const BEST_KEYS: &[&str] = &[
    "study_file",
    "study_hash",
    "system",
    "id",
    "restart",
    "phase",
    "tolerance",
    "study_text",
    "parameters",
    "objectives",
    "at_bound",
];

/// A `best.toml` read and validated, ready to re-evaluate.
struct Stored {
    path: PathBuf,
    study: Study,
    values: Vec<f64>,
    objectives: Vec<f64>,
    tolerance: f64,
}

/// Read and validate one file (bad input is a [`UsageError`] or a study error: exit 2).
fn load(path: &Path) -> Result<Stored> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        UsageError(format!("{}: {}", path.display(), e.to_string().trim_end()))
    })?;
    // Every key is one `study` writes: a misspelt or stray one would be silently ignored.
    if let Some(k) = doc.keys().find(|k| !BEST_KEYS.contains(&k.as_str())) {
        return Err(UsageError(format!(
            "{}: unknown key `{k}`; a best.toml has: {}",
            path.display(),
            BEST_KEYS.join(", ")
        ))
        .into());
    }
    let study_text = get(&doc, "study_text", path)?
        .as_str()
        .ok_or_else(|| UsageError(format!("{}: `study_text` is not a string", path.display())))?;
    let study_file = get(&doc, "study_file", path)?
        .as_str()
        .unwrap_or("study.toml");
    let tolerance = get(&doc, "tolerance", path)?
        .as_float()
        .or_else(|| doc["tolerance"].as_integer().map(|i| i as f64))
        .ok_or_else(|| UsageError(format!("{}: `tolerance` is not a number", path.display())))?;
    if !(tolerance >= 0.0 && tolerance.is_finite()) {
        return Err(UsageError(format!(
            "{}: key `tolerance` = {tolerance}; allowed: a finite number >= 0",
            path.display()
        ))
        .into());
    }
    let study = Study::from_text(Path::new(study_file), study_text)
        .map_err(|e| UsageError(format!("{}: study_text: {e}", path.display())))?;
    let stored_hash = get(&doc, "study_hash", path)?.as_str().unwrap_or("");
    if stored_hash != study.hash {
        return Err(UsageError(format!(
            "{}: study_hash does not match study_text",
            path.display()
        ))
        .into());
    }
    let params = get(&doc, "parameters", path)?
        .as_table()
        .ok_or_else(|| UsageError(format!("{}: `parameters` is not a table", path.display())))?;
    if let Some(k) = params
        .keys()
        .find(|k| !study.space.params.iter().any(|p| &p.key == *k))
    {
        return Err(UsageError(format!(
            "{}: key `parameters.{k}`: not a parameter of the study (its parameters: {})",
            path.display(),
            study
                .space
                .params
                .iter()
                .map(|p| p.key.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ))
        .into());
    }
    let mut values = Vec::new();
    for p in &study.space.params {
        let v = params
            .get(&p.key)
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        let v = v.ok_or_else(|| {
            UsageError(format!(
                "{}: parameters: missing number `{}`",
                path.display(),
                p.key
            ))
        })?;
        if !(v >= p.lower && v <= p.upper) {
            return Err(UsageError(format!(
                "{}: key `parameters.{}` = {v} is outside the study's bounds; allowed: [{}, {}]",
                path.display(),
                p.key,
                p.lower,
                p.upper
            ))
            .into());
        }
        values.push(v);
    }
    let objectives = get(&doc, "objectives", path)?
        .as_table()
        .ok_or_else(|| UsageError(format!("{}: `objectives` is not a table", path.display())))?;
    // Every stored objective is read before anything runs.
    let stored = study
        .objectives
        .iter()
        .map(|o| {
            objectives
                .get(&o.name)
                .and_then(|v| v.as_float())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    UsageError(format!(
                        "{}: objectives: missing finite number `{}`",
                        path.display(),
                        o.name
                    ))
                })
        })
        .collect::<Result<Vec<f64>, _>>()?;
    Ok(Stored {
        path: path.to_path_buf(),
        study,
        values,
        objectives: stored,
        tolerance,
    })
}

/// Re-evaluate one stored file; true if within tolerance.
fn check_one(s: &Stored) -> Result<bool> {
    let (path, study, tolerance) = (&s.path, &s.study, s.tolerance);
    let ev = Evaluator::new(
        study,
        None,
        Vec::new(),
        BudgetSpec::default().start(1),
        Progress::new(false, 0),
    );
    let r = ev.evaluate(0, &s.values);
    let mut ok = r.status == EvalStatus::Ok;
    if !ok {
        crate::outln!(
            "{}: FAIL: status {} ({})",
            path.display(),
            r.status,
            r.message.clone().unwrap_or_default()
        );
    }
    for ((o, now), stored) in study
        .objectives
        .iter()
        .zip(&r.objectives)
        .zip(&s.objectives)
    {
        let diff = (now - stored).abs();
        let pass = diff <= tolerance;
        ok &= pass;
        // A non-finite figure (a damaged or hand-edited best.toml) prints as `-` and fails.
        let shown = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                "-".into()
            }
        };
        crate::outln!(
            "{}: {} {} = {} (stored {}, |diff| {}, tolerance {tolerance:e})",
            path.display(),
            if pass { "ok" } else { "FAIL" },
            o.name,
            shown(*now),
            shown(*stored),
            if diff.is_finite() {
                format!("{diff:.3e}")
            } else {
                "-".into()
            },
        );
    }
    Ok(ok)
}

/// Run `rehabtune check`: every file is validated before the first is re-evaluated.
pub fn run(a: CheckArgs) -> Result<i32> {
    let stored = a
        .files
        .iter()
        .map(|f| load(f))
        .collect::<Result<Vec<_>>>()?;
    let mut all = true;
    for s in &stored {
        all &= check_one(s)?;
    }
    Ok(if all { 0 } else { 1 })
}
