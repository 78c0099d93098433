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

/// Check one file; Ok(true) if within tolerance.
fn check_one(path: &Path) -> Result<bool> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| UsageError(format!("{}: cannot read: {e}", path.display())))?;
    let doc: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        UsageError(format!("{}: {}", path.display(), e.to_string().trim_end()))
    })?;
    let study_text = get(&doc, "study_text", path)?
        .as_str()
        .ok_or_else(|| UsageError(format!("{}: `study_text` is not a string", path.display())))?;
    let study_file = get(&doc, "study_file", path)?
        .as_str()
        .unwrap_or("study.toml");
    let tolerance = get(&doc, "tolerance", path)?
        .as_float()
        .ok_or_else(|| UsageError(format!("{}: `tolerance` is not a number", path.display())))?;
    let study = Study::from_text(Path::new(study_file), study_text)?;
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
    let mut values = Vec::new();
    for p in &study.space.params {
        let v = params
            .get(&p.key)
            .and_then(|v| v.as_float().or(v.as_integer().map(|i| i as f64)));
        values.push(v.ok_or_else(|| {
            UsageError(format!(
                "{}: parameters: missing number `{}`",
                path.display(),
                p.key
            ))
        })?);
    }
    let objectives = get(&doc, "objectives", path)?
        .as_table()
        .ok_or_else(|| UsageError(format!("{}: `objectives` is not a table", path.display())))?;
    let ev = Evaluator::new(
        &study,
        None,
        Vec::new(),
        BudgetSpec::default().start(1),
        Progress::new(false, 0),
    );
    let r = ev.evaluate(0, &values);
    let mut ok = r.status == EvalStatus::Ok;
    if !ok {
        println!(
            "{}: FAIL: status {} ({})",
            path.display(),
            r.status,
            r.message.clone().unwrap_or_default()
        );
    }
    for (o, now) in study.objectives.iter().zip(&r.objectives) {
        let stored = objectives
            .get(&o.name)
            .and_then(|v| v.as_float())
            .ok_or_else(|| {
                UsageError(format!(
                    "{}: objectives: missing `{}`",
                    path.display(),
                    o.name
                ))
            })?;
        let diff = (now - stored).abs();
        let pass = diff <= tolerance;
        ok &= pass;
        println!(
            "{}: {} {} = {now} (stored {stored}, |diff| {diff:.3e}, tolerance {tolerance:e})",
            path.display(),
            if pass { "ok" } else { "FAIL" },
            o.name
        );
    }
    Ok(ok)
}

/// Run `rehabtune check`.
pub fn run(a: CheckArgs) -> Result<i32> {
    let mut all = true;
    for f in &a.files {
        all &= check_one(f)?;
    }
    Ok(if all { 0 } else { 1 })
}
