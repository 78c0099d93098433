//! `rehabtune merge DIR… --out DIR`: join the shards of a study into one result.
//!
//! Sampling shards (grid, random, lhs) join by evaluation id into exactly the unsharded study.
//! Restarts of a solver study (`study --shard K/N` on nelder-mead, pso, annealing, cmaes) are
//! kept side by side: every evaluation with its restart number, the best over all restarts in
//! `best.toml`, and the sensitivity analysis and figures of that merged best.
//!
//! A merge never hides a gap: a shard or restart missing from the list, one that did not finish
//! and one of a different N make it exit 1, naming each and how many evaluations are missing,
//! unless `--allow-incomplete` (then `summary.json` says `stop_reason = "incomplete"` and lists
//! the gaps). Folders of different study files, and a mix of sampling shards and restarts, are
//! refused (exit 2), as is an `--out` that already holds anything.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use serde_json::json;

use super::study::{
    check_out, create_out, draw_figures, pool, print_best, write_sensitivity, UsageError,
};
use crate::tune::budget::StopReason;
use crate::tune::log::{self, Header, Record, LOG_FILE};
use crate::tune::solver::sampling;
use crate::tune::{report, Study};

/// Arguments of `rehabtune merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// Output folders of the shards or restarts (or of merges of them) of one study.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged result (a new folder: an existing one is refused).
    #[arg(long)]
    pub out: PathBuf,
    /// Write the result although shards or restarts are missing or unfinished; `summary.json`
    /// then says `stop_reason = "incomplete"` and lists the gaps.
    #[arg(long)]
    pub allow_incomplete: bool,
    /// Worker threads of the sensitivity analysis (default: all cores). Results do not depend
    /// on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Do not draw the figures.
    #[arg(long)]
    pub no_plots: bool,
    /// Skip the sensitivity analysis of the merged best (`DIR/sensitivity.parquet`).
    #[arg(long)]
    pub no_sensitivity: bool,
}

/// One input folder, read.
struct Input {
    dir: PathBuf,
    header: Header,
    records: Vec<Record>,
    /// Its `summary.json` says the run (or merge) ended, with every logged record and how.
    finished: Option<StopReason>,
}

/// How a folder's run ended, from its `summary.json`, if that matches its log (`None`: it did
/// not finish — killed, or still running).
fn finished(dir: &Path, header: &Header, records: usize) -> Option<StopReason> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    let s: serde_json::Value = serde_json::from_str(&text).ok()?;
    let shard: Option<[u32; 2]> = serde_json::from_value(s["run"]["shard"].clone()).ok()?;
    let same = s["study_hash"].as_str() == Some(header.study_hash.as_str())
        && s["evaluations"].as_u64() == Some(records as u64)
        && shard == header.shard;
    if !same {
        return None;
    }
    serde_json::from_value(s["stop_reason"].clone()).ok()
}

fn read_input(dir: &Path) -> Result<Input> {
    let path = dir.join(LOG_FILE);
    let (header, records, _) = log::read(&path).map_err(|e| UsageError(format!("{e:#}")))?;
    let finished = finished(dir, &header, records.len());
    Ok(Input {
        dir: dir.to_path_buf(),
        header,
        records,
        finished,
    })
}

/// Add `r` to `by_key` unless the same evaluation is there; a different result under the same
/// key is refused.
fn insert<K: Ord + Copy + std::fmt::Debug>(
    by_key: &mut BTreeMap<K, Record>,
    key: K,
    r: Record,
    dir: &Path,
) -> Result<()> {
    if let Some(prev) = by_key.get(&key) {
        if !prev.same_result(&r) {
            return Err(UsageError(format!(
                "{}: evaluation {key:?} differs from the same evaluation in another folder",
                dir.display()
            ))
            .into());
        }
        return Ok(());
    }
    by_key.insert(key, r);
    Ok(())
}

/// Join sampling shards by id. Returns the records and the gaps: per shard of the first
/// sharded folder's N, the planned ids that no folder logged.
fn merge_sampling(study: &Study, inputs: Vec<Input>) -> Result<(Vec<Record>, Vec<String>)> {
    let n = inputs.iter().find_map(|i| i.header.shard).map(|s| s[1]);
    let mut gaps = Vec::new();
    // Slices that ended on the target: their remaining ids are not due.
    let mut done_early: BTreeSet<Option<[u32; 2]>> = BTreeSet::new();
    let mut by_id = BTreeMap::new();
    for input in inputs {
        if let (Some([k, m]), Some(n)) = (input.header.shard, n) {
            if m != n {
                gaps.push(format!(
                    "{} is shard {k} of {m}, not of {n}",
                    input.dir.display()
                ));
            }
        }
        if input.finished == Some(StopReason::Target) {
            done_early.insert(input.header.shard);
        }
        for r in input.records {
            insert(&mut by_id, r.id, r, &input.dir)?;
        }
    }
    let plan = sampling::plan(study)?;
    let slices: Vec<Option<(u32, u32)>> = match n {
        Some(n) => (1..=n).map(|k| Some((k, n))).collect(),
        None => vec![None],
    };
    for slice in slices {
        if done_early.contains(&slice.map(|(k, n)| [k, n])) || done_early.contains(&None) {
            continue;
        }
        let due = sampling::items(study, plan.clone(), slice);
        let missing = due.iter().filter(|(id, _)| !by_id.contains_key(id)).count();
        if missing > 0 {
            let what = match slice {
                Some((k, n)) => format!("shard {k}/{n}"),
                None => "the study".to_string(),
            };
            gaps.push(format!(
                "{what}: {missing} of {} evaluations missing",
                due.len()
            ));
        }
    }
    Ok((by_id.into_values().collect(), gaps))
}

/// Join restarts. Returns the records (each with its restart number, in (restart, id) order),
/// the number of restarts and the gaps.
fn merge_restarts(study: &Study, inputs: Vec<Input>) -> Result<(Vec<Record>, u32, Vec<String>)> {
    let n = inputs
        .iter()
        .find_map(|i| i.header.shard.map(|s| s[1]).or(i.header.restarts))
        .expect("restart inputs have a shard or restarts");
    let max = study.budget.max_evaluations.map(|m| m.max(0) as usize);
    let mut gaps = Vec::new();
    let mut by_key: BTreeMap<(u32, u64), Record> = BTreeMap::new();
    // Restarts some folder ran to their end.
    let mut ended: BTreeSet<u32> = BTreeSet::new();
    let mut present: BTreeSet<u32> = BTreeSet::new();
    for input in inputs {
        let ok = input.finished.is_some_and(|s| s != StopReason::Incomplete);
        match (input.header.shard, input.header.restarts) {
            (Some([k, m]), _) => {
                if m != n {
                    gaps.push(format!(
                        "{} is restart {k} of {m}, not of {n}",
                        input.dir.display()
                    ));
                }
                present.insert(k);
                if ok || max.is_some_and(|m| input.records.len() >= m) {
                    ended.insert(k);
                }
                for mut r in input.records {
                    r.restart = Some(k);
                    insert(&mut by_key, (k, r.id), r, &input.dir)?;
                }
            }
            (None, Some(m)) => {
                // A merge of restarts: complete unless its summary says otherwise.
                if m != n {
                    gaps.push(format!(
                        "{} holds {m} restarts, not {n}",
                        input.dir.display()
                    ));
                }
                if !ok {
                    gaps.push(format!(
                        "{} is an incomplete merge (see its summary.json)",
                        input.dir.display()
                    ));
                }
                for r in input.records {
                    let k = r.restart.ok_or_else(|| {
                        UsageError(format!(
                            "{}: a merge of restarts with a record without its restart",
                            input.dir.display()
                        ))
                    })?;
                    present.insert(k);
                    if ok {
                        ended.insert(k);
                    }
                    insert(&mut by_key, (k, r.id), r, &input.dir)?;
                }
            }
            (None, None) => unreachable!("classified as restarts"),
        }
    }
    let up_to = |logged: usize| match max {
        Some(m) => format!("up to {} evaluations missing", m.saturating_sub(logged)),
        None => "an unknown number of evaluations missing (no budget.max_evaluations)".into(),
    };
    for k in 1..=n {
        let logged = by_key.range((k, 0)..=(k, u64::MAX)).count();
        if !present.contains(&k) {
            gaps.push(format!("restart {k}/{n}: not in the list; {}", up_to(0)));
        } else if !ended.contains(&k) {
            gaps.push(format!(
                "restart {k}/{n}: did not finish ({logged} evaluations logged; {}); \
                 continue it with `study --resume`",
                up_to(logged)
            ));
        }
    }
    Ok((by_key.into_values().collect(), n, gaps))
}

/// Run `rehabtune merge`.
pub fn run(a: MergeArgs) -> Result<i32> {
    check_out(&a.out)?;
    super::out_kind::check_outside(&a.out, &a.dirs)?;
    let occupied =
        a.out.exists() && std::fs::read_dir(&a.out).map_or(true, |mut d| d.next().is_some());
    if occupied {
        return Err(UsageError(format!(
            "--out {}: the folder exists and is not empty (another study's results?); \
             refusing to overwrite it: choose a new folder",
            a.out.display()
        ))
        .into());
    }
    let inputs = a
        .dirs
        .iter()
        .map(|d| read_input(d))
        .collect::<Result<Vec<_>>>()?;
    if let Some(i) = inputs.iter().find(|i| i.header.polish.is_some()) {
        return Err(UsageError(format!(
            "{}: a polished study (`study --polish`), not a shard or restart; merge joins \
             those",
            i.dir.display()
        ))
        .into());
    }
    let first = &inputs[0];
    let study = Study::from_text(
        Path::new(&first.header.study_file),
        &first.header.study_text,
    )?;
    // Refuse a mix of sampling shards and restarts, then any other study.
    for input in &inputs[1..] {
        let other = Study::from_text(
            Path::new(&input.header.study_file),
            &input.header.study_text,
        )?;
        if other.is_sampling() != study.is_sampling() {
            let kind = |s: &Study| {
                if s.is_sampling() {
                    format!("shards of a sampling study ({})", s.solver.name())
                } else {
                    format!("restarts of a solver study ({})", s.solver.name())
                }
            };
            return Err(UsageError(format!(
                "{} holds {}, {} holds {}: refusing to mix them",
                first.dir.display(),
                kind(&study),
                input.dir.display(),
                kind(&other)
            ))
            .into());
        }
        if input.header.study_text != first.header.study_text
            || input.header.study_hash != first.header.study_hash
        {
            return Err(UsageError(format!(
                "{}: a different study (hash {}) from the first folder's ({})",
                input.dir.join(LOG_FILE).display(),
                input.header.study_hash,
                first.header.study_hash
            ))
            .into());
        }
    }
    if !study.is_sampling() {
        if let Some(i) = inputs
            .iter()
            .find(|i| i.header.shard.is_none() && i.header.restarts.is_none())
        {
            return Err(UsageError(format!(
                "{}: an unsharded run of a `{}` study; merge joins its restarts \
                 (`study --shard K/N`)",
                i.dir.display(),
                study.solver.name()
            ))
            .into());
        }
    }
    let header = Header {
        shard: None,
        restarts: None,
        ..first.header.clone()
    };
    let (records, header, gaps) = if study.is_sampling() {
        let (records, gaps) = merge_sampling(&study, inputs)?;
        (records, header, gaps)
    } else {
        let (records, n, gaps) = merge_restarts(&study, inputs)?;
        let header = Header {
            restarts: Some(n),
            ..header
        };
        (records, header, gaps)
    };
    let stop = if gaps.is_empty() {
        StopReason::Completed
    } else if a.allow_incomplete {
        for g in &gaps {
            eprintln!("warning: {g}");
        }
        StopReason::Incomplete
    } else {
        eprintln!("error: the merge would be incomplete:");
        for g in &gaps {
            eprintln!("  {g}");
        }
        eprintln!(
            "nothing written; finish or add the shards, or write the partial result with \
             --allow-incomplete"
        );
        return Ok(1);
    };
    let pool = pool(a.threads)?;
    create_out(&a.out)?;
    // The merged folder is a study folder like any other: its log holds every evaluation, in
    // (restart, id) order, under the study's header (no shard).
    log::write_all(&a.out.join(LOG_FILE), &header, &records)?;
    let mut run = json!({
        "merged_from": a.dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
    });
    if let Some(n) = header.restarts {
        run["restarts"] = json!(n);
    }
    if !gaps.is_empty() {
        run["missing"] = json!(gaps);
    }
    report::write(&study, &records, stop, &a.out, run)?;
    if !a.no_sensitivity {
        if let Some(b) = write_sensitivity(&study, &records, &a.out, &pool, None)? {
            crate::outln!(
                "{}",
                crate::tune::sensitivity::better_note(&study, &b, false)
            );
        }
    }
    if !a.no_plots {
        draw_figures(&a.out);
    }
    crate::report::write_after_run(&a.out)?;
    let how = match header.restarts {
        Some(n) => format!("{stop:?}, {n} restarts"),
        None => format!("{stop:?}"),
    };
    print_best(&study, &records, &how)?;
    crate::outln!("merged into {}", a.out.display());
    Ok(0)
}
