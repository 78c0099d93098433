//! Restarts and phase runs: what makes restart `k` of a solver study independent of the others
//! ([`Restart`]: its seed, start and CMA-ES population) and what one phase of one restart runs
//! with ([`PhaseRun`]: its seed, budget and start points).

use crate::tune::Study;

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
pub(crate) fn splitmix64(mut z: u64) -> u64 {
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
    pub fn start(self, study: &Study) -> Vec<f64> {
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
        // The same doubling as IPOP's restarts within a phase, restart k being IPOP's k − 1.
        super::cmaes::ipop_lambda(base, self.k - 1, max_evaluations)
    }
}

/// What one phase of one restart runs with: its index (0-based), its seed, its budget and the
/// points it starts from in the unit cube, best first.
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseRun {
    /// The phase, 0-based.
    pub index: u32,
    /// The restart.
    pub restart: Restart,
    /// The seed of the phase's random state: the restart's seed for the first phase (so a
    /// one-phase study is the `[solver]` study), else a SplitMix64 mix of it and the index.
    pub seed: u64,
    /// The phase's budget.
    pub max_evaluations: Option<u64>,
    /// Start points (unit cube), best first; at least one.
    pub starts: Vec<Vec<f64>>,
}

impl PhaseRun {
    /// Phase `index` of `restart` of `study`, starting from `starts` (empty: the restart's
    /// start point).
    pub fn new(
        study: &Study,
        restart: Restart,
        index: u32,
        max_evaluations: Option<u64>,
        mut starts: Vec<Vec<f64>>,
    ) -> PhaseRun {
        let seed = restart.seed(study.seed);
        let seed = if index == 0 {
            seed
        } else {
            splitmix64(seed ^ splitmix64(0x7068_6173_6500_0000 | u64::from(index)))
        };
        if starts.is_empty() {
            starts.push(restart.start(study));
        }
        PhaseRun {
            index,
            restart,
            seed,
            max_evaluations,
            starts,
        }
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
