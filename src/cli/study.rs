//! `rehabtune study FILE [--out DIR] [--threads N] [--lanes N] [--resume] [--shard K/N]
//! [--polish [N]]`: run a study, or one shard (sampling) or restart (solver) of it, and say when
//! its sensitivity analysis finds a better point than its best (`--polish` then runs a local
//! phase from there).

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;
use serde_json::json;

use crate::tune::budget::StopReason;
use crate::tune::eval::Evaluator;
use crate::tune::log::{self, Header, LogWriter, LOG_FILE};
use crate::tune::progress::Progress;
use crate::tune::solver::{PhaseRun, PhaseSpec, Restart};
use crate::tune::{report, sensitivity, solver, Study};

pub use super::study_checks::{
    check_concurrent_memory, check_progress_every, dry_run_line, dry_run_log,
};
pub use super::study_end::{analyse, draw_figures, print_best, write_sensitivity};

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
    /// Configurations simulated together in lockstep, 1, 2, 4 or 8 (1: one by one; default: what
    /// the CPU runs in SIMD registers, 8 with AVX-512, 4 with AVX2). Results do not depend on it.
    #[arg(long, value_name = "N")]
    pub lanes: Option<usize>,
    /// Continue the study in `--out` from its evaluation log.
    #[arg(long)]
    pub resume: bool,
    /// Run one of N independent pieces, e.g. `--shard 2/3`, for a cluster's job array; `merge`
    /// joins them. Grid, random, lhs: the K-th of N deterministic slices of the plan (the merge
    /// equals the unsharded study). Nelder-mead, pso, annealing, cmaes: restart K of N, a whole
    /// run of the solver with the study's full \[budget\] per restart, its own seed (derived from
    /// the study's seed and K) and start (restart 1: the study's `start` and seed, so it is the
    /// unsharded study; others: a seeded point of the space); CMA-ES doubles its population per
    /// restart (IPOP: lambda * 2^(K-1), at most max_evaluations/10); merge keeps the best.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// No progress on stderr (a bar on a terminal; off one, a plain line at most every
    /// `--progress-every` seconds).
    #[arg(long, short)]
    pub quiet: bool,
    /// Off a terminal (a Slurm log, `nohup`, a pipe), print a progress line (evaluations done of
    /// planned, rate, ETA, best so far) on stderr at most every SECONDS, and one at the end.
    #[arg(long, value_name = "SECONDS", default_value_t = crate::tune::progress::DEFAULT_LINES_EVERY)]
    pub progress_every: f64,
    /// Check everything a run would check (the study, --shard, --polish, --out and what it
    /// holds, a log to --resume) and print the plan; run and create nothing.
    #[arg(long)]
    pub dry_run: bool,
    /// Do not draw the figures (`DIR/figures/*.png`, `*.svg`).
    #[arg(long)]
    pub no_plots: bool,
    /// Skip the closing sensitivity analysis of the best point (`DIR/sensitivity.parquet`).
    #[arg(long)]
    pub no_sensitivity: bool,
    /// After the study's phases, run a local polish: Nelder–Mead (default settings) for N
    /// evaluations (default 200) from the sensitivity point that beats the best, if any, else
    /// from the best, logged as one more phase of the same folder. On a folder that already
    /// holds the study's log it continues that log (as `--resume`); `--resume` later goes on
    /// polishing. Not with `--shard`, nor for two objectives.
    #[arg(long, value_name = "N", num_args = 0..=1, default_missing_value = "200")]
    pub polish: Option<u64>,
    /// Run every evaluation to its end. By default a run is stopped once its answer is decided
    /// (exact capping: the same points, best and best.toml): a run infeasible for sure (e.g. at
    /// its first e-stop under `estops` count <= 0), and, for grid/random/lhs (against the 10th
    /// best of the batches before), pso (against the particle's best), nelder-mead (the value
    /// its next comparison reads) and annealing (the cost its acceptance draw rejects), a run
    /// whose objective's lower bound reaches that cap. Cmaes (whose ranking reads every value),
    /// two objectives (Pareto) and mean/cvar populations are capped only when infeasible for
    /// sure. Capped evaluations are logged with status `capped` and their bound.
    #[arg(long)]
    pub no_cap: bool,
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

/// `--lanes N`: one of [`crate::core::LANE_WIDTHS`]; default [`crate::core::lane_width`].
pub fn parse_lanes(lanes: Option<usize>) -> Result<usize, UsageError> {
    match lanes {
        None => Ok(crate::core::lane_width()),
        Some(n) if crate::core::LANE_WIDTHS.contains(&n) => Ok(n),
        Some(n) => Err(UsageError(format!("--lanes {n}: allowed: 1, 2, 4 or 8"))),
    }
}

/// Refuse `--shard K/N` of a sampling study whose plan holds fewer than N points: shards past
/// the plan would run nothing (a solver study's shards are restarts: any N).
fn check_shards(study: &Study, shard: Option<(u32, u32)>) -> Result<(), UsageError> {
    let Some((k, n)) = shard else { return Ok(()) };
    if !study.is_sampling() {
        return Ok(());
    }
    let points = crate::tune::solver::planned(study, None);
    if u64::from(n) > points {
        return Err(UsageError(format!(
            "--shard {k}/{n}: the study's plan holds {points} point(s), so N must be in              1..={points} (a shard past the plan would run nothing)"
        )));
    }
    Ok(())
}

/// Refuse `--polish N` where it cannot run: with `--shard`, for two objectives, or a budget
/// outside [parameters + 1, the study limit].
fn check_polish(study: &Study, n: u64, shard: Option<(u32, u32)>) -> Result<(), UsageError> {
    let need = study.space.dim() as u64 + 1;
    let max = crate::tune::budget::MAX_EVALUATIONS;
    if shard.is_some() {
        return Err(UsageError(
            "--polish with --shard: polish the study itself (a restart's best is not the \
             study's)"
                .into(),
        ));
    }
    if study.objectives.len() != 1 {
        return Err(UsageError(format!(
            "--polish: {} has two objectives (a Pareto front); Nelder–Mead minimises one",
            study.path.display()
        )));
    }
    if !(need..=max).contains(&n) {
        return Err(UsageError(format!(
            "--polish {n}: allowed: an integer in [{need}, {max}] (at least one simplex of \
             {need} points)"
        )));
    }
    Ok(())
}

/// What a library caller of [`run_with`] (the Python package) adds to a study run.
#[derive(Default)]
pub struct Hooks {
    /// Given the study's progress (drawn nowhere) as the study starts, to read as it runs,
    /// instead of the bar on stderr.
    pub progress: Option<Box<dyn FnOnce(Progress)>>,
    /// Stop starting new batches once set ([`crate::tune::budget::Budget::with_interrupt`]):
    /// the log and the tables are written with `stop_reason = "interrupted"` (resumable); the
    /// polish, the sensitivity analysis, the figures and the report page are skipped.
    pub interrupt: Option<&'static std::sync::atomic::AtomicBool>,
    /// Print nothing on stdout (the closing lines).
    pub silent: bool,
}

/// A finished (or interrupted) study run.
#[derive(Debug)]
pub struct Outcome {
    /// The output folder.
    pub out: PathBuf,
    /// Why it stopped.
    pub stop: StopReason,
    /// Every record, in id order.
    pub records: Vec<log::Record>,
}

/// Run `rehabtune study`.
pub fn run(a: StudyArgs) -> Result<i32> {
    let study = Study::load(&a.file)?;
    run_with(a, study, Hooks::default()).map(|_| 0)
}

/// Run `rehabtune study` on the loaded `study` (of `a.file`), with `hooks`.
pub fn run_with(a: StudyArgs, study: Study, hooks: Hooks) -> Result<Outcome> {
    let t0 = std::time::Instant::now();
    let shard = a.shard.as_deref().map(parse_shard).transpose()?;
    check_shards(&study, shard)?;
    if let Some(n) = a.polish {
        check_polish(&study, n, shard)?;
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
    check_out(&out)?;
    super::out_kind::check_kind(&out, super::out_kind::OutKind::Study)?;
    check_progress_every(a.progress_every)?;
    // Everything that can be refused is refused before the log is created.
    let pool = pool(a.threads)?;
    let lanes = parse_lanes(a.lanes)?;
    check_concurrent_memory(&study, pool.current_num_threads(), lanes)?;
    let log_path = out.join(LOG_FILE);
    let header = Header {
        format: log::FORMAT.into(),
        study_hash: study.hash.clone(),
        study_file: a.file.display().to_string(),
        study_text: study.text.clone(),
        shard: shard.map(|(k, n)| [k, n]),
        restarts: None,
        polish: a.polish,
    };
    // `--polish` on a folder with the study's log continues it.
    let resume = a.resume || (a.polish.is_some() && log_path.exists());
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
        if let (Some(m), Some(n)) = (h.polish, a.polish) {
            if m != n {
                return Err(UsageError(format!(
                    "{} is polished with --polish {m}, not {n}; resume it with --polish {m} \
                     (or none)",
                    log_path.display()
                ))
                .into());
            }
        }
        Ok(())
    };
    if a.dry_run {
        let planned = solver::planned(&study, shard) + a.polish.unwrap_or(0);
        let logged = dry_run_log(&log_path, resume, accept)?;
        crate::outln!("{}", dry_run_line(&a.file, planned, shard, logged, &out));
        // Nothing ran: no record, and the stop says the (empty) plan is done.
        return Ok(Outcome {
            out,
            stop: StopReason::Completed,
            records: Vec::new(),
        });
    }
    let (writer, cache, polish) = if resume {
        let resumed = |e: anyhow::Error| UsageError(format!("--resume: {e:#}"));
        let (old, records, _) = log::read(&log_path).map_err(resumed)?;
        accept(&old).map_err(resumed)?;
        // A polish asked of a log without one: the header says so from now on (rewritten
        // whole beside the log and renamed over it, so nothing logged is lost).
        if a.polish.is_some() && old.polish.is_none() {
            let new = Header {
                polish: a.polish,
                ..old.clone()
            };
            log::write_all(&log_path, &new, &records)?;
        }
        let (h, records, w) = log::open_resume(&log_path, accept).map_err(resumed)?;
        (w, records, h.polish)
    } else {
        let w = LogWriter::create(&log_path, &header).map_err(|e| UsageError(format!("{e:#}")))?;
        (w, Vec::new(), a.polish)
    };
    let resumed = cache.len();
    let mut budget = study.budget.start(crate::tune::budget::MAX_EVALUATIONS);
    budget.max_evaluations = budget.max_evaluations.saturating_add(polish.unwrap_or(0));
    let planned = solver::planned(&study, shard) + polish.unwrap_or(0);
    if let Some(flag) = hooks.interrupt {
        budget = budget.with_interrupt(flag);
    }
    let progress = match hooks.progress {
        Some(give) => {
            let p = Progress::with_target(indicatif::ProgressDrawTarget::hidden(), planned);
            give(p.clone());
            p
        }
        None => Progress::new(!a.quiet, planned).lines_every(a.progress_every),
    };
    let ev = Evaluator::new(&study, Some(writer), cache, budget, progress)
        .with_lanes(lanes)
        .with_capping(!a.no_cap);
    let mut stop = pool.install(|| solver::run(&ev, shard))?;
    let interrupted = stop == StopReason::Interrupted;
    let mut run_info = json!({"shard": shard.map(|(k, n)| [k, n]), "resumed_from": resumed,
               "threads": pool.current_num_threads()});
    // The sensitivity points of the best before the polish (reused when it keeps the best).
    let mut before: Option<(u64, Vec<sensitivity::Point>)> = None;
    if let Some(n) = polish.filter(|_| !interrupted) {
        let study_clock = stop == StopReason::WallClock && ev.budget().out_of_time();
        if stop == StopReason::Target || study_clock {
            eprintln!("note: no polish: the study stopped on its {stop:?} budget");
        } else {
            let records = ev.records();
            let best = report::best(&records).cloned();
            let pts = match (&best, a.no_sensitivity) {
                (Some(b), false) => Some(pool.install(|| analyse(&study, &b.params))),
                _ => None,
            };
            let better = pts.as_ref().zip(best.as_ref()).and_then(|(pts, b)| {
                sensitivity::better(pts, b.objectives[0]).map(|p| p.record.params.clone())
            });
            let (start, from) = match &better {
                Some(v) => (study.space.to_unit(v), "sensitivity"),
                None => (
                    ev.best_units(1).into_iter().next().unwrap_or_default(),
                    "best",
                ),
            };
            let index = study.phases().len() as u32;
            let phase = PhaseRun::new(&study, Restart::FIRST, index, Some(n), vec![start]);
            stop = pool.install(|| solver::run_phase(&ev, &PhaseSpec::polish(n), &phase, None))?;
            run_info["polish"] = json!({"phase": index, "max_evaluations": n, "from": from,
                "start": study.space.to_values(&phase.starts[0])});
            before = best.zip(pts).map(|(b, p)| (b.id, p));
        }
    }
    let records = ev.finish();
    run_info["wall_time"] = json!(t0.elapsed().as_secs_f64());
    report::write(&study, &records, stop, &out, run_info)?;
    if interrupted {
        return Ok(Outcome { out, stop, records });
    }
    // A shard's best is not the study's: `merge` analyses the merged best.
    let mut better = None;
    if shard.is_none() && !a.no_sensitivity {
        let reuse = before.filter(|(id, _)| report::best(&records).is_some_and(|b| b.id == *id));
        better = write_sensitivity(&study, &records, &out, &pool, reuse.map(|(_, p)| p))?;
    }
    if !a.no_plots {
        draw_figures(&out);
    }
    crate::report::write_after_run(&out)?;
    if !hooks.silent {
        print_best(&study, &records, &format!("{stop:?}"))?;
        if let Some(b) = &better {
            crate::outln!("{}", sensitivity::better_note(&study, b, polish.is_none()));
        }
        crate::outln!("results in {}", out.display());
    }
    Ok(Outcome { out, stop, records })
}
