//! Sampling solvers: full-factorial grid, seeded uniform random and Latin-hypercube sampling.
//!
//! The plan (every point, with its id = plan index) is a pure function of the study file and its
//! seed. It is cut to `max_evaluations`, then sliced for `--shard k/n` (ids ≡ k−1 mod n), then
//! evaluated in batches of `solver.batch` points in parallel; a resumed run skips the ids in the
//! log. So shards merge into exactly the unsharded study, and the thread count never matters.

use rand::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;

use super::restart::PhaseRun;
use crate::tune::budget::StopReason;
use crate::tune::eval::Evaluator;
use crate::tune::spec::{SamplingSettings, Shard, SolverSpec};
use crate::tune::Study;

/// The best points of a sampling study that capping leaves exact (the best, and the ten best
/// in the table, as uncapped): a batch's cap is the `KEPT`-th best `ok` objective of the
/// batches before it.
pub const KEPT: usize = 10;

/// Every point of the study's sampling plan (a single `[solver]`'s), in value space.
pub fn plan(study: &Study) -> anyhow::Result<Vec<Vec<f64>>> {
    let max = study.budget.max_evaluations.map(|m| m.max(0) as u64);
    plan_of(study, &study.solver, max, study.seed)
}

/// Every point of the plan of sampling solver `solver` with budget `max` (the default number of
/// samples) and seed `seed`, in value space.
pub fn plan_of(
    study: &Study,
    solver: &SolverSpec,
    max: Option<u64>,
    seed: u64,
) -> anyhow::Result<Vec<Vec<f64>>> {
    let space = &study.space;
    let d = space.dim();
    let samples = |s: &SamplingSettings| s.samples.or(max).unwrap_or(0) as usize;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    Ok(match solver {
        SolverSpec::Grid(_) => space.grid().map_err(|(_, m)| anyhow::anyhow!(m))?,
        SolverSpec::Random(s) => (0..samples(s))
            .map(|_| {
                let u: Vec<f64> = (0..d).map(|_| rng.random::<f64>()).collect();
                space.to_values(&u)
            })
            .collect(),
        SolverSpec::Lhs(s) => {
            let n = samples(s);
            // One random permutation of the n strata per dimension, jittered within strata.
            let mut cols: Vec<Vec<f64>> = Vec::with_capacity(d);
            for _ in 0..d {
                let mut perm: Vec<usize> = (0..n).collect();
                for i in (1..n).rev() {
                    let j = rng.random_range(0..=i);
                    perm.swap(i, j);
                }
                cols.push(
                    perm.iter()
                        .map(|&s| (s as f64 + rng.random::<f64>()) / n as f64)
                        .collect(),
                );
            }
            (0..n)
                .map(|i| {
                    let u: Vec<f64> = cols.iter().map(|c| c[i]).collect();
                    space.to_values(&u)
                })
                .collect()
        }
        other => anyhow::bail!("`{}` is not a sampling solver", other.name()),
    })
}

/// The (id, point) items of this run: the plan cut to the budget and sliced for the shard.
pub fn items(study: &Study, plan: Vec<Vec<f64>>, shard: Option<Shard>) -> Vec<(u64, Vec<f64>)> {
    items_of(
        plan,
        study.budget.max_evaluations.map(|m| m.max(0) as u64),
        shard,
    )
}

/// The (plan index, point) items of a plan cut to `max` and sliced for the shard.
pub fn items_of(
    plan: Vec<Vec<f64>>,
    max: Option<u64>,
    shard: Option<Shard>,
) -> Vec<(u64, Vec<f64>)> {
    let max = max.unwrap_or(u64::MAX);
    plan.into_iter()
        .enumerate()
        .map(|(i, p)| (i as u64, p))
        .take_while(|(i, _)| *i < max)
        .filter(|(i, _)| shard.is_none_or(|(k, n)| *i % n as u64 == (k - 1) as u64))
        .collect()
}

/// Run a sampling phase: its plan (seeded with the phase's seed) cut to the phase's budget,
/// sliced for `shard`, with ids from the phase's first id on.
pub fn run(
    ev: &Evaluator,
    solver: &SolverSpec,
    phase: &PhaseRun,
    shard: Option<Shard>,
) -> anyhow::Result<StopReason> {
    let study = ev.study();
    let plan = plan_of(study, solver, phase.max_evaluations, phase.seed)?;
    let full = plan.len();
    let first = ev.phase_first_id();
    let items: Vec<(u64, Vec<f64>)> = items_of(plan, phase.max_evaluations, shard)
        .into_iter()
        .map(|(i, p)| (first + i, p))
        .collect();
    let batch = match solver {
        SolverSpec::Grid(s) => s.batch,
        SolverSpec::Random(s) | SolverSpec::Lhs(s) => s.batch,
        other => anyhow::bail!("`{}` is not a sampling solver", other.name()),
    };
    let batch = batch.max(1) as usize;
    // The cap of a batch: the KEPT-th best of the batches before it (the best points a later
    // phase starts from, if more): a capped point could not have been among them.
    let kept = KEPT.max(ev.keep());
    for chunk in items.chunks(batch) {
        match ev.stop_reason() {
            Some(StopReason::MaxEvaluations) | None => {}
            Some(r) => return Ok(r),
        }
        let cap = ev.kth_best_ok(kept);
        ev.run_batch_capped(chunk, &vec![cap; chunk.len()])?;
    }
    if let Some(r @ (StopReason::Target | StopReason::WallClock | StopReason::Interrupted)) =
        ev.stop_reason()
    {
        return Ok(r);
    }
    let max = phase.max_evaluations.unwrap_or(u64::MAX);
    Ok(if (full as u64) > max {
        StopReason::MaxEvaluations
    } else {
        StopReason::Completed
    })
}
