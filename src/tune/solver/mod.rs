//! Solvers. Sampling solvers ([`sampling`]: grid, random, Latin hypercube) plan every point up
//! front and evaluate them in parallel batches; the others run through argmin's
//! [`argmin::core::Executor`] ([`local`]: Nelder–Mead, particle swarm, simulated annealing, and
//! [`cmaes`], a CMA-ES written as an argmin [`argmin::core::Solver`]). All of them see the system
//! only through the evaluator's cost function, in the unit cube of the parameter space.

pub mod cmaes;
pub mod local;
pub mod sampling;

use super::budget::StopReason;
use super::eval::Evaluator;

/// A shard: the `k`-th (1-based) of `n` slices of a sampling study.
pub type Shard = (u32, u32);

/// Run the study's solver on `ev` until it finishes or the budget stops it.
pub fn run(ev: &Evaluator, shard: Option<Shard>) -> anyhow::Result<StopReason> {
    let study = ev.study();
    if study.is_sampling() {
        sampling::run(ev, shard)
    } else {
        anyhow::ensure!(
            shard.is_none(),
            "--shard needs a sampling solver (grid, random, lhs)"
        );
        local::run(ev)
    }
}

/// Planned number of evaluations (for progress and ETA).
pub fn planned(study: &super::Study, shard: Option<Shard>) -> u64 {
    if study.is_sampling() {
        sampling::plan(study)
            .map(|p| sampling::items(study, p, shard).len() as u64)
            .unwrap_or(0)
    } else {
        study.budget.max_evaluations.unwrap_or(0).max(0) as u64
    }
}
