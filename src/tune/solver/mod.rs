//! Solvers. Sampling solvers ([`sampling`]: grid, random, Latin hypercube) plan every point up
//! front and evaluate them in parallel batches; the others run through argmin's
//! [`argmin::core::Executor`] ([`local`]: Nelder–Mead, particle swarm, simulated annealing, and
//! [`cmaes`], a CMA-ES written as an argmin [`argmin::core::Solver`]). All of them see the system
//! only through the evaluator's cost function, in the unit cube of the parameter space.
//!
//! `--shard K/N` slices a sampling study's plan ([`sampling::items`]); on a solver study it runs
//! restart K of N ([`Restart`]): an independent run of the solver with its own seed and start
//! and the study's whole budget, so N restarts spread over a cluster and `merge` keeps the best.

pub mod cmaes;
pub mod local;
pub mod sampling;

use super::budget::StopReason;
use super::eval::Evaluator;

/// A shard: the `k`-th (1-based) of `n` slices of a sampling study, or restart `k` of `n` of a
/// solver study.
pub type Shard = (u32, u32);

/// Restart `k` (1-based) of a solver study: what makes it independent of the others. It does
/// not depend on the number of restarts, so restart `k` is the same run in any `--shard k/N`.
///
/// - seed: the study's seed for restart 1, else a SplitMix64 mix of the seed and `k`
///   ([`Restart::seed`]); it seeds the solver's random state only — the population (if any)
///   is drawn from the study's seed, so every restart minimises the same objective;
/// - start: the study's `start` for restart 1, else a uniform point of the unit cube drawn from
///   the restart's seed ([`Restart::start`]); so restart 1 is exactly the unsharded study;
/// - CMA-ES population: IPOP (Auger & Hansen 2005), λ doubled per restart,
///   λ_k = λ·2^(k−1), but no larger than a tenth of `max_evaluations` (so a restart still gets
///   ten generations) and than 1024·λ ([`Restart::cmaes_lambda`]);
/// - budget: the study's whole `[budget]` per restart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Restart {
    /// The restart number, 1-based.
    pub k: u32,
}

/// SplitMix64's finaliser (Steele, Lea & Flood 2014): a bijective mix of 64 bits.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

impl Restart {
    /// The unsharded study: restart 1.
    pub const FIRST: Restart = Restart { k: 1 };

    /// The solver's seed of this restart, from the study's `seed`.
    pub fn seed(self, seed: u64) -> u64 {
        if self.k == 1 {
            seed
        } else {
            splitmix64(seed ^ splitmix64(u64::from(self.k)))
        }
    }

    /// The start point of this restart in the unit cube: the study's start for restart 1, else
    /// a seeded uniform point.
    pub fn start(self, study: &super::Study) -> Vec<f64> {
        if self.k == 1 {
            return study.space.start_unit();
        }
        use rand::{Rng, SeedableRng};
        let mut rng =
            rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(self.seed(study.seed) ^ 0x05ea_4751);
        (0..study.space.dim())
            .map(|_| rng.random::<f64>())
            .collect()
    }

    /// CMA-ES offspring per generation of this restart (IPOP): `base`·2^(k−1), at most
    /// `max_evaluations`/10 and 1024·`base`, never below `base`.
    pub fn cmaes_lambda(self, base: usize, max_evaluations: Option<u64>) -> usize {
        let grown = base.saturating_mul(1usize << (self.k - 1).min(10));
        let cap = max_evaluations.map_or(usize::MAX, |m| (m / 10) as usize);
        grown.min(cap).max(base)
    }
}

/// Run the study's solver on `ev` until it finishes or the budget stops it: slice `shard` of a
/// sampling plan, or restart `shard.0` of a solver study.
pub fn run(ev: &Evaluator, shard: Option<Shard>) -> anyhow::Result<StopReason> {
    let study = ev.study();
    if study.is_sampling() {
        sampling::run(ev, shard)
    } else {
        let restart = shard.map_or(Restart::FIRST, |(k, _)| Restart { k });
        local::run(ev, restart)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restart_seeds_are_distinct_and_the_first_is_the_study_seed() {
        assert_eq!(Restart::FIRST.seed(42), 42);
        let seeds: std::collections::BTreeSet<u64> =
            (1..=64).map(|k| Restart { k }.seed(42)).collect();
        assert_eq!(seeds.len(), 64);
        assert_ne!(Restart { k: 2 }.seed(42), Restart { k: 2 }.seed(43));
    }

    #[test]
    fn cmaes_population_doubles_per_restart_within_the_budget() {
        let l = |k| Restart { k }.cmaes_lambda(6, Some(1000));
        assert_eq!([l(1), l(2), l(3), l(4), l(5)], [6, 12, 24, 48, 96]);
        // At most a tenth of the budget, never below the base.
        assert_eq!(l(6), 100);
        assert_eq!(Restart { k: 3 }.cmaes_lambda(6, Some(30)), 6);
        assert_eq!(Restart { k: 40 }.cmaes_lambda(6, None), 6 * 1024);
    }
}
