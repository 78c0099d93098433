//! A study folder's `summary.json`, checked against the evaluation log before a page states its
//! facts: a summary that is missing, unreadable, or counts other evaluations than the log holds
//! (a damaged or stale file) is rebuilt from `evaluations.jsonl` — its best, status counts,
//! phases and wall time, with how the study ended "not recorded" — and the page says so. A
//! damaged summary without a log to rebuild it from is an error naming the file (exit 1): a
//! page never states facts the folder does not hold.

use std::path::Path;

use serde_json::{json, Value};

use crate::plot::data::read_json;
use crate::tune::log::{self, LOG_FILE};
use crate::tune::report::{best, phase_summary};
use crate::tune::Study;

/// The folder's summary, and a note for the page when it was rebuilt from the log.
pub fn checked(dir: &Path, study: &Study) -> anyhow::Result<(Value, Option<String>)> {
    let path = dir.join("summary.json");
    let stored = read_json(&path);
    let log_path = dir.join(LOG_FILE);
    if !log_path.is_file() {
        // No log (a committed or copied result): the summary must at least count the rows of
        // the evaluation table and name its study.
        let rows = crate::plot::data::Frame::read(&dir.join("evaluations.parquet"))
            .map(|f| f.height() as u64);
        let why = match (&stored, rows) {
            (Err(e), _) => format!("{e:#}"),
            (Ok(_), Err(e)) => format!("evaluations.parquet: {e:#}"),
            (Ok(s), Ok(n))
                if s["evaluations"].as_u64() != Some(n) || !s["study_hash"].is_string() =>
            {
                format!(
                    "it counts {} evaluations, evaluations.parquet holds {n}",
                    s["evaluations"]
                )
            }
            (Ok(s), Ok(_)) => return Ok((s.clone(), None)),
        };
        anyhow::bail!(
            "{}: damaged ({why}), and no {LOG_FILE} to rebuild it from",
            path.display()
        );
    }
    let (header, records, _) = log::read(&log_path)?;
    let why = match &stored {
        Err(e) => format!("{e:#}"),
        Ok(s) if s["evaluations"].as_u64() != Some(records.len() as u64) => format!(
            "it counts {} evaluations, the log holds {}",
            s["evaluations"],
            records.len()
        ),
        Ok(s) if s["study_hash"].as_str() != Some(header.study_hash.as_str()) => {
            "it is the summary of another study file than the log's".to_string()
        }
        Ok(s) => return Ok((s.clone(), None)),
    };
    let counts = crate::tune::report::status_counts(&records);
    let best = best(&records).map(|b| crate::tune::report::best_json(study, b));
    let mut summary = json!({
        "study_file": header.study_file,
        "study_hash": header.study_hash,
        "evaluations": records.len(),
        "status_counts": counts,
        "best": best,
        "wall_time_total": records.iter().map(|r| r.wall_time).sum::<f64>(),
        "run": {"shard": header.shard},
    });
    if let Some(c) = crate::tune::report::capping_summary(&records) {
        summary["capping"] = c;
    }
    if !study.chain.is_empty() || records.iter().any(|r| r.phase != 0) {
        summary["phases"] = phase_summary(study, &records);
    }
    let note = format!(
        "{} is damaged or stale ({why}): the facts on this page are rebuilt from {LOG_FILE} \
         ({} evaluations); how the study ended is not recorded (`rehabtune study … --resume` \
         on this folder writes the summary again).",
        path.display(),
        records.len()
    );
    Ok((summary, Some(note)))
}
