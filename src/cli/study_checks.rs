//! Checks of `rehabtune study` that need the study and the command line together, and what
//! `--dry-run` reports: a dry run checks everything a run would (the study, `--shard`,
//! `--polish`, `--out` and what it holds, the log to `--resume`) and creates nothing.

use std::path::Path;

use anyhow::Result;

use super::study::UsageError;
use crate::tune::log::{self, Header};
use crate::tune::Study;

/// The full system records every run's gait series (the coupling reads it), and a study keeps
/// `threads` × `lanes` runs alive at once (each worker a lockstep batch of `lanes`): the study's
/// preflight bounds one run's recording, this bounds all of them together.
pub fn check_concurrent_memory(
    study: &Study,
    threads: usize,
    lanes: usize,
) -> Result<(), UsageError> {
    if study.system.name() != "full" {
        return Ok(());
    }
    let g = &study.base_config.gait;
    let runs = (threads * lanes) as u64;
    crate::core::memory::fits(
        &format!(
            "{runs} full-system runs at once (--threads {threads} x --lanes {lanes}), each \
             recording its gait series (gait.duration = {} s at gait.dt = {} s),",
            g.duration, g.dt
        ),
        crate::gait::recorded_bytes(g).saturating_mul(runs),
    )
    .map_err(|m| UsageError(format!("{m}, or use fewer --threads or --lanes")))
}

/// `--progress-every SECONDS`: finite and ≥ 0.
pub fn check_progress_every(s: f64) -> Result<(), UsageError> {
    if s.is_finite() && s >= 0.0 {
        Ok(())
    } else {
        Err(UsageError(format!(
            "--progress-every {s}: allowed: a number of seconds >= 0"
        )))
    }
}

/// `--dry-run`: the number of evaluations the log at `log_path` holds (checked as `--resume`
/// checks it, by `accept`), 0 for a new study; a log without `--resume` is refused as a run
/// would refuse it.
pub fn dry_run_log(
    log_path: &Path,
    resume: bool,
    accept: impl Fn(&Header) -> Result<()>,
) -> Result<usize> {
    if resume {
        let resumed = |e: anyhow::Error| UsageError(format!("--resume: {e:#}"));
        let (old, records, _) = log::read(log_path).map_err(resumed)?;
        accept(&old).map_err(resumed)?;
        Ok(records.len())
    } else if log_path.exists() {
        Err(UsageError(format!(
            "{} exists (a study already ran here: use --resume or another --out)",
            log_path.display()
        ))
        .into())
    } else {
        Ok(0)
    }
}

/// The line `--dry-run` prints.
pub fn dry_run_line(
    file: &Path,
    planned: u64,
    shard: Option<(u32, u32)>,
    logged: usize,
    out: &Path,
) -> String {
    format!(
        "dry run: {} is valid; {planned} evaluations planned{}, {logged} logged in {}; nothing \
         run or created",
        file.display(),
        shard.map_or(String::new(), |(k, n)| format!(" for shard {k}/{n}")),
        out.display()
    )
}
