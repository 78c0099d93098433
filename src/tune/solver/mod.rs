//! Solvers. Sampling solvers ([`sampling`]: grid, random, Latin hypercube) plan every point up
//! front and evaluate them in parallel batches; the others run through argmin's
//! [`argmin::core::Executor`] ([`local`]: Nelder–Mead, particle swarm, and two solvers written as
//! argmin [`argmin::core::Solver`]s: [`annealing`], argmin's simulated annealing with its
//! acceptance draw made first so that its points can be capped, and [`cmaes`]). All of them see
//! the system only through the evaluator's cost function, in the unit cube of the parameter space.
//!
//! The `[solver]` table of a study is a [`SolverSpec`], data only, in `tune::spec` with every
//! solver's settings struct (re-exported here); this module runs them.
//!
//! A study runs one or more phases ([`PhaseSpec`], [`run`]): its `[solver]`, or its `[[phase]]`
//! chain, each phase a solver with its own budget, a later one starting from the best points of
//! the earlier ones; evaluation ids run on across phases and each record names its phase.
//!
//! `--shard K/N` slices a sampling study's plan ([`sampling::items`]); on a solver study or a
//! phase chain it runs restart K of N ([`Restart`]): an independent run of the solver (of every
//! phase) with its own seed and start and the study's whole budget, so N restarts spread over a
//! cluster and `merge` keeps the best.

pub mod annealing;
pub mod cmaes;
pub mod local;
pub mod mirror;
pub mod restart;
pub mod sampling;

use super::budget::StopReason;
use super::eval::Evaluator;
pub use crate::tune::spec::{
    AnnealingSettings, CmaesSettings, GridSettings, NelderMeadSettings, PhaseSpec, PsoSettings,
    SamplingSettings, SettingsError, Shard, SolverSpec, BOUNDS_WEIGHT, SAMPLING_SOLVERS, SOLVERS,
};
pub use restart::{PhaseRun, Restart};

/// Run one phase on `ev` until it finishes or its budget stops it; `shard` slices a sampling
/// plan (only a single sampling phase is sliced).
pub fn run_phase(
    ev: &Evaluator,
    spec: &PhaseSpec,
    phase: &PhaseRun,
    shard: Option<Shard>,
) -> anyhow::Result<StopReason> {
    ev.begin_phase(phase.index, phase.max_evaluations, spec.wall_clock);
    if spec.solver.is_sampling() {
        sampling::run(ev, &spec.solver, phase, shard)
    } else {
        local::run(ev, &spec.solver, phase)
    }
}

/// Run the study's phases on `ev` until the last finishes or the budget stops the study: slice
/// `shard` of a single sampling plan, or restart `shard.0` of a solver study or phase chain.
/// A later phase starts from the best `best` points of the earlier ones
/// ([`Evaluator::best_units`]); a reached target or the study's wall-clock limit ends the
/// chain (a phase's own `wall_clock` ends that phase only).
pub fn run(ev: &Evaluator, shard: Option<Shard>) -> anyhow::Result<StopReason> {
    let study = ev.study();
    let restart = match shard {
        Some((k, _)) if !study.is_sampling() => Restart { k },
        _ => Restart::FIRST,
    };
    let slice = shard.filter(|_| study.is_sampling());
    let mut stop = StopReason::Completed;
    let phases = study.phases();
    for (i, spec) in phases.iter().enumerate() {
        // The best points the later phases start from: what this phase's caps leave exact.
        ev.set_keep(phases[i + 1..].iter().map(|p| p.best).max().unwrap_or(0));
        // `best = 0`: a fresh start, from the restart's start point as a first phase.
        let starts = if i == 0 || spec.best == 0 {
            Vec::new()
        } else {
            ev.best_units(spec.best)
        };
        let phase = PhaseRun::new(study, restart, i as u32, spec.max_evaluations, starts);
        stop = run_phase(ev, spec, &phase, slice)?;
        let study_clock = stop == StopReason::WallClock && ev.budget().out_of_time();
        if study_clock || matches!(stop, StopReason::Target | StopReason::Interrupted) {
            break;
        }
    }
    Ok(stop)
}

/// Planned number of evaluations (for progress and ETA).
pub fn planned(study: &crate::tune::Study, shard: Option<Shard>) -> u64 {
    if study.is_sampling() {
        sampling::plan(study)
            .map(|p| sampling::items(study, p, shard).len() as u64)
            .unwrap_or(0)
    } else {
        study.budget.max_evaluations.unwrap_or(0).max(0) as u64
    }
}
