//! `rehabtune race STUDY --solvers LIST (--budget B | --wall-clock SECONDS) --seeds S [--out DIR]
//! [--threads N]`: run a study with each solver and seed at the same evaluation budget or the
//! same wall time and compare them ([`crate::tune::race`]).
//!
//! The runs go one after another, each a `rehabtune study` of its derived file in its own folder
//! with every worker thread for its batches (and patients); so the tables do not depend on the
//! thread count or on scheduling, only the wall times do. A re-run re-uses finished runs and
//! resumes unfinished ones from their logs.

use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::Args;

use super::study::{self, check_out, create_out, StudyArgs, UsageError};
use crate::tune::race::{self, RunState, RUN_STUDY};
use crate::tune::Study;

/// Arguments of `rehabtune race`.
#[derive(Debug, Args)]
pub struct RaceArgs {
    /// The study file (TOML).
    pub file: PathBuf,
    /// Comma-separated solvers: grid, random, lhs, nelder-mead, pso, annealing, cmaes. The
    /// study's own solver keeps its settings, the others take their defaults.
    #[arg(long, value_name = "LIST")]
    pub solvers: String,
    /// Evaluations per run (`budget.max_evaluations`; random and lhs take it as `samples`).
    #[arg(long, value_name = "B")]
    pub budget: Option<u64>,
    /// Wall-clock seconds per run (the run's `budget.wall_clock`; a chain's phases get shares
    /// of it): solvers compared at equal time, as a night is measured. Give `--threads 1` so
    /// runs compare; with `--budget` too, whichever ends first.
    #[arg(long, value_name = "SECONDS")]
    pub wall_clock: Option<f64>,
    /// `S` for the seeds 1..=S, or a list such as `1,2,5`.
    #[arg(long, value_name = "S|LIST")]
    pub seeds: String,
    /// Output folder (default `results/race/<file stem>`); run folders `<solver>/seed-<k>/`.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Worker threads (default: all cores). The tables do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bars (nor progress lines off a terminal).
    #[arg(long, short)]
    pub quiet: bool,
    /// Off a terminal, a progress line per run at most every SECONDS (as `study`'s).
    #[arg(long, value_name = "SECONDS", default_value_t = crate::tune::progress::DEFAULT_LINES_EVERY)]
    pub progress_every: f64,
    /// Do not draw `DIR/figures/race.png` and `.svg`.
    #[arg(long)]
    pub no_plots: bool,
}

/// Run `rehabtune race`.
pub fn run(a: RaceArgs) -> Result<i32> {
    let study = Study::load(&a.file)?;
    let solvers = race::parse_solvers(&a.solvers).map_err(UsageError)?;
    let budget = race::RunBudget::new(a.budget, a.wall_clock).map_err(UsageError)?;
    let seeds = race::parse_seeds(&a.seeds).map_err(UsageError)?;
    let out = a.out.clone().unwrap_or_else(|| {
        let stem = a
            .file
            .file_stem()
            .map_or("study".into(), |s| s.to_string_lossy().to_string());
        Path::new("results/race").join(stem)
    });
    check_out(&out)?;
    super::out_kind::check_kind(&out, super::out_kind::OutKind::Race)?;
    study::pool(a.threads)?;
    study::check_progress_every(a.progress_every)?;
    // Every run is validated, and every run folder that exists is checked, before any output.
    let runs = race::plan(&study, &solvers, &seeds, budget, &out).map_err(UsageError)?;
    let states = runs
        .iter()
        .map(race::RaceRun::state)
        .collect::<Result<Vec<_>, _>>()
        .map_err(UsageError)?;
    create_out(&out)?;
    for (r, state) in runs.iter().zip(states) {
        crate::outln!(
            "race: {} seed {} ({})",
            r.solver,
            r.seed,
            match state {
                RunState::New => "new",
                RunState::Partial => "resumed",
                RunState::Finished => "finished: re-used",
            }
        );
        if state == RunState::Finished {
            continue;
        }
        let file = r.dir.join(RUN_STUDY);
        crate::output::write_text(&file, &r.text)?;
        study::run(StudyArgs {
            file,
            out: Some(r.dir.clone()),
            threads: a.threads,
            lanes: None,
            resume: state == RunState::Partial,
            shard: None,
            quiet: a.quiet,
            progress_every: a.progress_every,
            dry_run: false,
            no_plots: true,
            no_sensitivity: true,
            polish: None,
            no_cap: false,
        })?;
    }
    let results = runs
        .iter()
        .map(race::read_run)
        .collect::<Result<Vec<_>>>()?;
    let result = race::summarise(&study, budget, results);
    race::write(&study, &result, &seeds, &out)?;
    if !a.no_plots {
        if let Err(e) = crate::plot::race::draw(&out, &crate::plot::figures_dir(&out)) {
            eprintln!("warning: race figure not drawn: {e:#} (retry with `rehabtune plot`)");
        }
    }
    crate::out!("{}", race::markdown(&study, &result));
    crate::outln!("race results in {}", out.display());
    Ok(0)
}
