//! The durable evaluation log: one JSON line per finished evaluation, appended and flushed as
//! it completes, after a header line that fingerprints the study.
//!
//! A `kill -9` loses at most the evaluations in flight (and perhaps a half-written last line,
//! which [`open_resume`] drops). It is also synced to disk when a record arrives
//! [`SYNC_INTERVAL`] or more after the last sync, and when the writer is dropped (the study's
//! end): a power loss costs the records since the last sync. `--resume` reads the log back: sampling studies skip the ids
//! already done; solver-driven studies replay their solver from the seed, taking logged
//! evaluations from the log (checked bit for bit) instead of running them again — so the
//! resumed study ends exactly as an uninterrupted one, random state included. `merge` joins the
//! logs of shards into one log of the whole study ([`write_all`]).

use std::collections::BTreeMap;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{bail, Context, Result};
use serde::{Deserialize, Serialize};

/// File name of the log inside a study's output folder.
pub const LOG_FILE: &str = "evaluations.jsonl";

/// The first line of a log.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// `rehabtune-study-log/1`.
    pub format: String,
    /// Hash of the study file (hex FNV-1a).
    pub study_hash: String,
    /// The study file's path as given.
    pub study_file: String,
    /// The study file's text (so `merge` and `check` need nothing else).
    pub study_text: String,
    /// `[k, n]` for shard k of n (1-based; restart k of n of a solver study), or null.
    pub shard: Option<[u32; 2]>,
    /// A merged solver study: the number of restarts its records come from (each record names
    /// its own); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restarts: Option<u32>,
    /// `study --polish N`: the budget of the polish phase appended after the study's phases;
    /// absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polish: Option<u64>,
}

/// Serde's test for an absent phase: phase 0.
fn is_zero(v: &u32) -> bool {
    *v == 0
}

/// A resumed log's record that the study would not have asked for: the log was edited or comes
/// from another version of the code (bad input, exit status 2).
#[derive(Debug, thiserror::Error)]
#[error("--resume: {0}")]
pub struct LogMismatch(pub String);

/// The format tag of the header.
pub const FORMAT: &str = "rehabtune-study-log/1";

/// The status of an evaluation, in increasing severity (but `capped`, which is no verdict on
/// the run, last). Written as its lowercase name (`"ok"`, `"infeasible"`, `"diverged"`,
/// `"failed"`, `"capped"`) in the log, the tables and JSON.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EvalStatus {
    /// The run completed and met every constraint; its objectives count.
    Ok,
    /// A constraint is violated: objectives are the study's penalty.
    Infeasible,
    /// The simulation diverged: objectives are the penalty.
    Diverged,
    /// The configuration was refused, the run failed or panicked, or an objective could not be
    /// computed: objectives are the penalty.
    Failed,
    /// Stopped once its answer was decided ([`super::bound`]): its first objective is at least
    /// the bound in [`Record::cap`] (every objective, when the run was infeasible for sure:
    /// then the penalty); no metrics.
    Capped,
}

impl EvalStatus {
    /// Every status, in increasing severity.
    pub const ALL: [EvalStatus; 5] = [
        EvalStatus::Ok,
        EvalStatus::Infeasible,
        EvalStatus::Diverged,
        EvalStatus::Failed,
        EvalStatus::Capped,
    ];

    /// The name written in the outputs.
    pub fn as_str(self) -> &'static str {
        match self {
            EvalStatus::Ok => "ok",
            EvalStatus::Infeasible => "infeasible",
            EvalStatus::Diverged => "diverged",
            EvalStatus::Failed => "failed",
            EvalStatus::Capped => "capped",
        }
    }
}

impl std::fmt::Display for EvalStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One finished evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Record {
    /// The restart (1-based) of a merged solver study's record; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub restart: Option<u32>,
    /// The phase (0-based) of a `[[phase]]` chain or a `--polish`; written only when it is not
    /// 0, so a log without it (every log of a single `[solver]`) is phase 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub phase: u32,
    /// Evaluation id (plan index for sampling solvers, call order within the restart for the
    /// others; a later phase's ids follow the earlier phases').
    pub id: u64,
    /// Parameter values, in study order.
    pub params: Vec<f64>,
    /// How it ended.
    pub status: EvalStatus,
    /// Why it is not `ok`.
    pub message: Option<String>,
    /// Objective values (the penalty unless `ok`).
    pub objectives: Vec<f64>,
    /// Metrics (numbers, nested `a.b`, arrays as `name.i`; mean over the population), null where
    /// missing.
    pub metrics: BTreeMap<String, Option<f64>>,
    /// Wall time of the evaluation, s (the one non-reproducible field).
    pub wall_time: f64,
    /// A capped evaluation: its bound and where it stopped; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cap: Option<CapInfo>,
    /// The patient (0-based) whose run decided the first objective of a `worst` population:
    /// its largest value, or the capped run whose bound is the largest; absent otherwise (one
    /// patient, another aggregate, or no run decided it). The evaluator runs the patients that
    /// decided most often first, so that capping stops an item at its first run (a function
    /// of the finished records only: the same at any threads and lanes, and on resume).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub decided_by: Option<u32>,
}

/// Where a capped evaluation stopped ([`EvalStatus::Capped`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CapInfo {
    /// The first objective is at least this.
    pub bound: f64,
    /// Simulated seconds run, over its patients.
    pub at: f64,
    /// Simulated seconds of its full runs, over its patients.
    pub of: f64,
}

impl CapInfo {
    /// The share of the full runs that was simulated.
    pub fn share(&self) -> f64 {
        if self.of > 0.0 {
            self.at / self.of
        } else {
            1.0
        }
    }

    /// "≥ 7.12, stopped at 9.3 s of 37 s".
    pub fn describe(&self) -> String {
        format!(
            "≥ {}, stopped at {:.1} s of {:.1} s",
            (self.bound * 1e3).round() / 1e3,
            self.at,
            self.of
        )
    }
}

impl Record {
    /// Equal in everything but wall time, bit for bit.
    pub fn same_result(&self, other: &Record) -> bool {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        self.id == other.id
            && self.restart == other.restart
            && self.phase == other.phase
            && bits(&self.params) == bits(&other.params)
            && self.status == other.status
            && self.message == other.message
            && self.decided_by == other.decided_by
            && bits(&self.objectives) == bits(&other.objectives)
            && self.metrics.len() == other.metrics.len()
            && self
                .metrics
                .iter()
                .zip(&other.metrics)
                .all(|((ka, a), (kb, b))| ka == kb && a.map(f64::to_bits) == b.map(f64::to_bits))
    }
}

/// The longest time between syncs of the log to disk while records are written.
pub const SYNC_INTERVAL: Duration = Duration::from_secs(5);

/// Appends records to a log.
#[derive(Debug)]
pub struct LogWriter {
    file: File,
    synced: Instant,
}

impl Drop for LogWriter {
    /// The study's end (or its error): the last records go to disk.
    fn drop(&mut self) {
        let _ = self.file.sync_data();
    }
}

impl LogWriter {
    /// Create a new log (refusing to overwrite one) and write its header.
    pub fn create(path: &Path, header: &Header) -> Result<Self> {
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .with_context(|| format!("--out {}: cannot create the folder", dir.display()))?;
        }
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .with_context(|| {
                format!(
                    "creating {} (a study already ran here: use --resume or another --out)",
                    path.display()
                )
            })?;
        let mut line = serde_json::to_string(header)?;
        line.push('\n');
        file.write_all(line.as_bytes())?;
        file.flush()?;
        file.sync_data()?;
        Ok(LogWriter {
            file,
            synced: Instant::now(),
        })
    }

    /// Append one record and flush it to the operating system; sync to disk when the last sync
    /// is [`SYNC_INTERVAL`] old.
    pub fn write(&mut self, record: &Record) -> Result<()> {
        let mut line = serde_json::to_string(record)?;
        line.push('\n');
        self.file.write_all(line.as_bytes())?;
        self.file.flush()?;
        if self.synced.elapsed() >= SYNC_INTERVAL {
            self.file.sync_data()?;
            self.synced = Instant::now();
        }
        Ok(())
    }
}

/// Write a whole log at once (the merged log of `merge`): header, then `records` in order. It
/// is written beside `path` and renamed over it, so an existing log is replaced only by a
/// complete one.
pub fn write_all(path: &Path, header: &Header, records: &[Record]) -> Result<()> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let tmp = path.with_extension("jsonl.partial");
    {
        let mut out = std::io::BufWriter::new(
            File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?,
        );
        serde_json::to_writer(&mut out, header)?;
        out.write_all(b"\n")?;
        for r in records {
            serde_json::to_writer(&mut out, r)?;
            out.write_all(b"\n")?;
        }
        let file = out.into_inner().map_err(|e| e.into_error())?;
        file.sync_data()?;
    }
    std::fs::rename(&tmp, path).with_context(|| format!("writing {}", path.display()))?;
    Ok(())
}

/// Read a log: its header and every complete record. A half-written last line is ignored.
pub fn read(path: &Path) -> Result<(Header, Vec<Record>, usize)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.split_inclusive('\n');
    let first = lines.next().unwrap_or("");
    let header: Header = serde_json::from_str(first.trim_end())
        .with_context(|| format!("{}: not a study log", path.display()))?;
    if header.format != FORMAT {
        bail!("{}: unknown log format {}", path.display(), header.format);
    }
    let mut good_len = first.len();
    let mut records = Vec::new();
    for (i, line) in lines.enumerate() {
        if !line.ends_with('\n') {
            break; // torn write at a kill: dropped
        }
        match serde_json::from_str::<Record>(line.trim_end()) {
            Ok(r) => records.push(r),
            // Line i + 2 of the file: the header is line 1.
            Err(e) => bail!("{}:{}: corrupt record: {e}", path.display(), i + 2),
        }
        good_len += line.len();
    }
    Ok((header, records, good_len))
}

/// Open an existing log for `--resume`: read it, let `accept` refuse its header (a log of
/// another study or shard is left untouched), then cut a torn last line and append from there.
pub fn open_resume(
    path: &Path,
    accept: impl FnOnce(&Header) -> Result<()>,
) -> Result<(Header, Vec<Record>, LogWriter)> {
    let (header, records, good_len) = read(path)?;
    accept(&header)?;
    let file = OpenOptions::new()
        .write(true)
        .open(path)
        .with_context(|| format!("opening {}", path.display()))?;
    file.set_len(good_len as u64)?;
    let mut file = OpenOptions::new().append(true).open(path)?;
    file.flush()?;
    let writer = LogWriter {
        file,
        synced: Instant::now(),
    };
    Ok((header, records, writer))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_record_without_a_phase_is_phase_0_and_phase_0_is_not_written() {
        let old = r#"{"id":3,"params":[0.5],"status":"ok","message":null,"objectives":[1.0],"metrics":{},"wall_time":0.1}"#;
        let r: Record = serde_json::from_str(old).unwrap();
        assert_eq!((r.phase, r.restart), (0, None));
        assert!(!serde_json::to_string(&r).unwrap().contains("phase"));
        let later = Record {
            phase: 2,
            ..r.clone()
        };
        let text = serde_json::to_string(&later).unwrap();
        assert!(text.contains("\"phase\":2"), "{text}");
        let back: Record = serde_json::from_str(&text).unwrap();
        assert!(back.same_result(&later) && !back.same_result(&r));
    }
}
