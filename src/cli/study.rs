//! `rehabtune study FILE [--out DIR] [--threads N] [--resume] [--shard K/N]`: run a study, or
//! one shard (sampling) or restart (solver) of it.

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
    /// Run one of N independent pieces, e.g. `--shard 2/3`, for a cluster's job array; `merge`
    /// joins them. Grid, random, lhs: the K-th of N deterministic slices of the plan (the merge
    /// equals the unsharded study). Nelder-mead, pso, annealing, cmaes: restart K of N, a whole
    /// run of the solver with the study's full [budget] per restart, its own seed (derived from
    /// the study's seed and K) and start (restart 1: the study's `start` and seed, so it is the
    /// unsharded study; others: a seeded point of the space); CMA-ES doubles its population per
    /// restart (IPOP: lambda * 2^(K-1), at most max_evaluations/10); merge keeps the best.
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

/// Refuse an output folder that exists as something other than a folder.
pub fn check_out(out: &Path) -> Result<(), UsageError> {
    if out.exists() && !out.is_dir() {
        return Err(UsageError(format!(
            "--out {}: exists and is not a folder",
            out.display()
        )));
    }
    if let Some(file) = out.ancestors().skip(1).find(|p| p.is_file()) {
        return Err(UsageError(format!(
            "--out {}: {} is a file, not a folder",
            out.display(),
            file.display()
        )));
    }
    Ok(())
}

/// Create the output folder once everything else is accepted, before anything runs: a folder
/// that cannot be created (read-only or virtual file system, no permission) is bad input, named
/// with the reason, rather than a lost run.
pub fn create_out(out: &Path) -> Result<(), UsageError> {
    check_out(out)?;
    std::fs::create_dir_all(out).map_err(|e| {
        UsageError(format!(
            "--out {}: cannot create the folder: {e}",
            out.display()
        ))
    })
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

/// The most worker threads `--threads` may ask for.
pub const MAX_THREADS: usize = 256;

/// A rayon pool of `threads` workers (default: all cores), 1 to [`MAX_THREADS`].
pub fn pool(threads: Option<usize>) -> Result<rayon::ThreadPool> {
    if let Some(n) = threads.filter(|n| *n == 0 || *n > MAX_THREADS) {
        return Err(UsageError(format!(
            "--threads {n}: allowed: an integer in [1, {MAX_THREADS}]"
        ))
        .into());
    }
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        b = b.num_threads(n);
    }
    Ok(b.build()?)
}

/// Run `rehabtune study`.
pub fn run(a: StudyArgs) -> Result<i32> {
    let t0 = std::time::Instant::now();
    let study = Study::load(&a.file)?;
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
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
    check_out(&out)?;
    // Everything that can be refused is refused before the log is created.
    let pool = pool(a.threads)?;
    let log_path = out.join(LOG_FILE);
    let header = Header {
        format: log::FORMAT.into(),
        study_hash: study.hash.clone(),
        study_file: a.file.display().to_string(),
        study_text: study.text.clone(),
        shard: shard.map(|(k, n)| [k, n]),
        restarts: None,
    };
    let (writer, cache) = if a.resume {
        let accept = |h: &Header| -> Result<()> {
            if h.study_hash != study.hash || h.study_text != study.text {
                return Err(UsageError(format!(
                    "{} was written by a different version of the study file \
                     (hash {} there, {} now); refusing to mix them",
                    log_path.display(),
                    h.study_hash,
                    study.hash
                ))
                .into());
            }
            if h.shard != header.shard {
                let name = |s: Option<[u32; 2]>| {
                    s.map_or("the unsharded study".to_string(), |[k, n]| {
                        format!("shard {k}/{n}")
                    })
                };
                return Err(UsageError(format!(
                    "{} is the log of {}, not of {}",
                    log_path.display(),
                    name(h.shard),
                    name(header.shard)
                ))
                .into());
            }
            Ok(())
        };
        let (_, records, w) = log::open_resume(&log_path, accept)
            .map_err(|e| UsageError(format!("--resume: {e:#}")))?;
        (w, records)
    } else {
        let w = LogWriter::create(&log_path, &header).map_err(|e| UsageError(format!("{e:#}")))?;
        (w, Vec::new())
    };
    let resumed = cache.len();
    let budget = study.budget.start(crate::tune::budget::MAX_EVALUATIONS);
    let progress = Progress::new(!a.quiet, solver::planned(&study, shard));
    let ev = Evaluator::new(&study, Some(writer), cache, budget, progress);
    let stop = pool.install(|| solver::run(&ev, shard))?;
    let records = ev.finish();
    report::write(
        &study,
        &records,
        stop,
        &out,
        json!({"shard": shard.map(|(k, n)| [k, n]), "resumed_from": resumed,
               "threads": pool.current_num_threads(), "wall_time": t0.elapsed().as_secs_f64()}),
    )?;
    // A shard's best is not the study's: `merge` analyses the merged best.
    if shard.is_none() && !a.no_sensitivity {
        write_sensitivity(&study, &records, &out, &pool)?;
    }
    if !a.no_plots {
        draw_figures(&out);
    }
    crate::report::write_after_run(&out);
    print_best(&study, &records, &format!("{stop:?}"));
    println!("results in {}", out.display());
    Ok(0)
}

/// Write `out/sensitivity.parquet`: the local sensitivity analysis of the best of `records`
/// (nothing without a feasible evaluation).
pub fn write_sensitivity(
    study: &Study,
    records: &[log::Record],
    out: &Path,
    pool: &rayon::ThreadPool,
) -> Result<()> {
    if let Some(b) = report::best(records) {
        // Its own evaluator: the sensitivity points are not study evaluations (not logged,
        // outside the budget), and depend only on the best point and the study's seed.
        let sev = Evaluator::unlogged(study);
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
    Ok(())
}

/// Draw the figures of the study folder `out`. The tables are written; a figure that cannot be
/// drawn is a warning, not a failed run.
pub fn draw_figures(out: &Path) {
    if let Err(e) = crate::plot::draw_folder(out) {
        eprintln!("warning: figures not drawn: {e:#} (retry with `rehabtune plot`)");
    }
}

/// Print the closing line: the number of evaluations, how the study ended and its best; then
/// one line per parameter of the best at a bound of its range.
pub fn print_best(study: &Study, records: &[log::Record], how: &str) {
    match report::best(records) {
        Some(b) => {
            let params: Vec<String> = study
                .space
                .params
                .iter()
                .zip(&b.params)
                .map(|(p, v)| format!("{}={v}", p.key))
                .collect();
            let restart = b.restart.map_or(String::new(), |k| format!("restart {k} "));
            println!(
                "{} evaluations ({how}); best {restart}#{}: {} = {} at {}",
                records.len(),
                b.id,
                study.objectives[0].name,
                b.objectives[0],
                params.join(" ")
            );
            for note in report::bound_notes(study, &b.params) {
                println!("  {note}");
            }
        }
        None => println!(
            "{} evaluations ({how}); no feasible evaluation",
            records.len()
        ),
    }
}
