//! `rehabtune study FILE [--out DIR] [--threads N] [--resume] [--shard K/N]`: run a study.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use serde_json::json;

use crate::tune::eval::Evaluator;
use crate::tune::log::{self, Header, LogWriter, LOG_FILE};
use crate::tune::progress::Progress;
use crate::tune::{report, sensitivity, solver, Study};

/// Bad command-line input (exit status 2).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct UsageError(pub String);

/// Arguments of `rehabtune study`.
#[derive(Debug, Args)]
pub struct StudyArgs {
    /// The study file (TOML).
    pub file: PathBuf,
    /// Output folder (default `results/studies/<file stem>`, with `-shard-K-of-N` for a shard).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Continue the study in `--out` from its evaluation log.
    #[arg(long)]
    pub resume: bool,
    /// Run the K-th of N deterministic slices of a sampling study, e.g. `--shard 2/3`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress bar (it is drawn on stderr only when stderr is a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Do not draw the figures (`DIR/figures/*.png`, `*.svg`).
    #[arg(long)]
    pub no_plots: bool,
    /// Skip the closing sensitivity analysis of the best point (`DIR/sensitivity.parquet`).
    #[arg(long)]
    pub no_sensitivity: bool,
}

/// Parse `K/N` with 1 ≤ K ≤ N.
pub fn parse_shard(s: &str) -> Result<(u32, u32), UsageError> {
    let bad = || {
        UsageError(format!(
            "--shard {s}: expected K/N with 1 <= K <= N, e.g. 2/3"
        ))
    };
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let k: u32 = k.trim().parse().map_err(|_| bad())?;
    let n: u32 = n.trim().parse().map_err(|_| bad())?;
    if k < 1 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// A rayon pool of `threads` workers (default: all cores).
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if threads == Some(0) {
        return Err(UsageError("--threads must be at least 1".into()).into());
    }
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    Ok(b.build()?)
}

/// Run `rehabtune study`.
pub fn run(a: StudyArgs) -> Result<i32> {
    let study = Study::load(&a.file)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    if shard.is_some() && !study.solver.is_sampling() {
        return Err(UsageError(format!(
            "--shard needs a sampling solver (grid, random, lhs), not `{}`",
            study.solver.name()
        ))
        .into());
    }
    let out = a.out.clone().unwrap_or_else(|| {
        let stem = a
            .file
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy().to_string());
        let name = match shard {
            Some((k, n)) => format!("{stem}-shard-{k}-of-{n}"),
            None => stem,
        };
        Path::new("results/studies").join(name)
    });
    let log_path = out.join(LOG_FILE);
    let header = Header {
        format: log::FORMAT.into(),
        study_hash: study.hash.clone(),
        study_file: a.file.display().to_string(),
        study_text: study.text.clone(),
        shard: shard.map(|(k, n)| [k, n]),
    };
    let (writer, cache) = if a.resume {
        let (h, records, w) =
            log::open_resume(&log_path).map_err(|e| UsageError(format!("--resume: {e:#}")))?;
        if h.study_hash != study.hash || h.study_text != study.text {
            return Err(UsageError(format!(
                "--resume: {} was written by a different version of the study file \
                 (hash {} there, {} now); refusing to mix them",
                log_path.display(),
                h.study_hash,
                study.hash
            ))
            .into());
        }
        if h.shard != header.shard {
            return Err(UsageError(format!(
                "--resume: the log is of shard {:?}, not {:?}",
                h.shard, header.shard
            ))
            .into());
        }
        (w, records)
    } else {
        let w = LogWriter::create(&log_path, &header).map_err(|e| UsageError(format!("{e:#}")))?;
        (w, Vec::new())
    };
    let resumed = cache.len();
    let budget = study.budget.start(u64::MAX);
    let progress = Progress::new(!a.quiet, solver::planned(&study, shard));
    let pool = pool(a.threads)?;
    let ev = Evaluator::new(&study, Some(writer), cache, budget, progress);
    let stop = pool.install(|| solver::run(&ev, shard))?;
    let records = ev.finish();
    report::write(
        &study,
        &records,
        stop,
        &out,
        json!({"shard": shard.map(|(k, n)| [k, n]), "resumed_from": resumed}),
    )?;
    if shard.is_none() && !a.no_sensitivity {
        if let Some(b) = report::best(&records) {
            // Its own evaluator: the sensitivity points are not study evaluations (not logged,
            // outside the budget), and depend only on the best point and the seed.
            let sev = Evaluator::unlogged(&study);
            let pts = pool.install(|| {
                sensitivity::analyse(
                    &sev,
                    &b.params,
                    sensitivity::DELTA,
                    sensitivity::SAMPLES,
                    study.seed,
                )
            });
            sensitivity::table(&sev, &pts).write_parquet(&out.join("sensitivity.parquet"))?;
        }
    }
    if !a.no_plots {
        // The tables are written; a figure that cannot be drawn is a warning, not a failed run.
        if let Err(e) = crate::plot::draw_folder(&out) {
            eprintln!("warning: figures not drawn: {e:#} (retry with `rehabtune plot`)");
        }
    }
    match report::best(&records) {
        Some(b) => {
            let params: Vec<String> = study
                .space
                .params
                .iter()
                .zip(&b.params)
                .map(|(p, v)| format!("{}={v}", p.key))
                .collect();
            println!(
                "{} evaluations ({stop:?}); best #{}: {} = {} at {}",
                records.len(),
                b.id,
                study.objectives[0].name,
                b.objectives[0],
                params.join(" ")
            );
        }
        None => println!(
            "{} evaluations ({stop:?}); no feasible evaluation",
            records.len()
        ),
    }
    println!("results in {}", out.display());
    Ok(0)
}
