//! `rehabtune merge DIR… --out DIR`: join the shards of a study into one result.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::study::UsageError;
use crate::tune::budget::StopReason;
use crate::tune::log::{self, Record, LOG_FILE};
use crate::tune::{report, Study};

/// Arguments of `rehabtune merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output folders of the shards (or of any runs of the same study).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result.
    #[arg(long)]
    pub out: PathBuf,
}

/// Run `rehabtune merge`.
pub fn run(a: MergeArgs) -> Result<i32> {
    let mut first: Option<log::Header> = None;
    let mut shards = Vec::new();
    let mut by_id: BTreeMap<u64, Record> = BTreeMap::new();
    for dir in &a.dirs {
        let path = dir.join(LOG_FILE);
        let (h, records, _) = log::read(&path).map_err(|e| UsageError(format!("{e:#}")))?;
        match &first {
            None => first = Some(h.clone()),
            Some(f) => {
                if f.study_text != h.study_text || f.study_hash != h.study_hash {
                    return Err(UsageError(format!(
                        "{}: a different study (hash {}) from the first folder's ({})",
                        path.display(),
                        h.study_hash,
                        f.study_hash
                    ))
                    .into());
                }
            }
        }
        shards.push(h.shard);
        for r in records {
            if let Some(prev) = by_id.get(&r.id) {
                if !prev.same_result(&r) {
                    return Err(UsageError(format!(
                        "{}: evaluation {} differs from the same id in another folder",
                        path.display(),
                        r.id
                    ))
                    .into());
                }
                continue;
            }
            by_id.insert(r.id, r);
        }
    }
    let header = log::Header {
        shard: None,
        ..first.expect("at least one folder")
    };
    if let Some(Some([_, n])) = shards.first() {
        let mut seen: Vec<u32> = shards.iter().flatten().map(|s| s[0]).collect();
        seen.sort();
        seen.dedup();
        if seen.len() != *n as usize || shards.iter().any(|s| s.is_none_or(|s| s[1] != *n)) {
            eprintln!("warning: merging shards {seen:?} of {n}: the result is incomplete");
        }
    }
    let study = Study::from_text(Path::new(&header.study_file), &header.study_text)?;
    let records: Vec<Record> = by_id.into_values().collect();
    // The merged folder is a study folder like any other: its log holds every evaluation, in
    // id order, under the study's header (no shard).
    log::write_all(&a.out.join(LOG_FILE), &header, &records)?;
    report::write(
        &study,
        &records,
        StopReason::Completed,
        &a.out,
        json!({"merged_from": a.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>()}),
    )?;
    crate::report::write_after_run(&a.out);
    println!(
        "{} evaluations merged into {}",
        records.len(),
        a.out.display()
    );
    Ok(0)
}
