//! Solvers. Sampling solvers ([`sampling`]: grid, random, Latin hypercube) plan every point up
//! front and evaluate them in parallel batches; the others run through argmin's
//! [`argmin::core::Executor`] ([`local`]: Nelder–Mead, particle swarm, and two solvers written as
//! argmin [`argmin::core::Solver`]s: [`annealing`], argmin's simulated annealing with its
//! acceptance draw made first so that its points can be capped, and [`cmaes`]). All of them see
//! the system only through the evaluator's cost function, in the unit cube of the parameter space.
//!
//! The `[solver]` table of a study is a [`SolverSpec`]: an enum tagged by `name`, with one
//! settings struct per solver beside the solver it configures (its defaults, its doc and its
//! checks in one place, as argmin gives each solver its own `with_*` settings). A setting of
//! another solver (`sigma` under `nelder-mead`) is refused, naming the solver's own settings.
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
pub mod sampling;

use serde::Deserialize;

use super::budget::StopReason;
use super::eval::Evaluator;
pub use annealing::AnnealingSettings;
pub use cmaes::CmaesSettings;
pub use local::{NelderMeadSettings, PsoSettings};
pub use sampling::{GridSettings, SamplingSettings};

/// A shard: the `k`-th (1-based) of `n` slices of a sampling study, or restart `k` of `n` of a
/// solver study.
pub type Shard = (u32, u32);

/// Solver names, as written in `[solver] name`.
pub const SOLVERS: &[&str] = &[
    "grid",
    "random",
    "lhs",
    "nelder-mead",
    "pso",
    "annealing",
    "cmaes",
];

/// The sampling solvers' names: planned up front ([`SolverSpec::is_sampling`]).
pub const SAMPLING_SOLVERS: &[&str] = &["grid", "random", "lhs"];

/// The `[solver]` table: the solver, by `name`, with its own settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "name", rename_all = "kebab-case")]
pub enum SolverSpec {
    /// Full-factorial grid over every parameter's `points` or `values`.
    Grid(GridSettings),
    /// Seeded uniform random sampling.
    Random(SamplingSettings),
    /// Latin-hypercube sampling.
    Lhs(SamplingSettings),
    /// argmin's Nelder–Mead simplex.
    NelderMead(NelderMeadSettings),
    /// argmin's particle swarm.
    Pso(PsoSettings),
    /// Simulated annealing ([`annealing::Annealing`], argmin's algorithm, capped).
    Annealing(AnnealingSettings),
    /// CMA-ES ([`cmaes::CmaEs`]).
    Cmaes(CmaesSettings),
}

/// A refused `[solver]` table: the key (inside `[solver]`) and what is wrong.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SettingsError {
    /// The key, e.g. `sigma`.
    pub key: String,
    /// What is wrong, with what is allowed.
    pub message: String,
}

impl SolverSpec {
    /// Read and check a `[solver]` table. An unknown name lists the solvers; a key that is not
    /// a setting of the named solver, or a value of the wrong type, is refused with that
    /// solver's settings; out-of-range values with their allowed range.
    pub fn from_table(table: &toml::Table) -> Result<SolverSpec, SettingsError> {
        let refuse = |key: &str, message: String| SettingsError {
            key: key.to_string(),
            message,
        };
        let name = match table.get("name") {
            None => {
                return Err(refuse(
                    "name",
                    format!("missing; expected one of: {}", SOLVERS.join(", ")),
                ))
            }
            Some(toml::Value::String(s)) => s.as_str(),
            Some(v) => {
                return Err(refuse(
                    "name",
                    format!(
                        "{v} is not a solver name; expected one of: {}",
                        SOLVERS.join(", ")
                    ),
                ))
            }
        };
        if !SOLVERS.contains(&name) {
            return Err(refuse(
                "name",
                format!(
                    "unknown solver `{name}`; expected one of: {}",
                    SOLVERS.join(", ")
                ),
            ));
        }
        let parse = |t: toml::Table| SolverSpec::deserialize(toml::Value::Table(t));
        let spec = parse(table.clone()).map_err(|e| {
            // The settings are buffered before they are read, so the error carries no key:
            // the first key that is refused on its own is the one.
            let key = table
                .keys()
                .filter(|k| *k != "name")
                .find(|k| {
                    let mut one = toml::Table::new();
                    one.insert("name".into(), name.into());
                    one.insert((*k).clone(), table[*k].clone());
                    parse(one).is_err()
                })
                .map_or("name", String::as_str);
            refuse(
                key,
                format!("{} (settings of solver `{name}`)", e.message().trim_end()),
            )
        })?;
        if let Some((key, message)) = spec.check().into_iter().next() {
            return Err(refuse(key, message));
        }
        Ok(spec)
    }

    /// The name, as written in the study file.
    pub fn name(&self) -> &'static str {
        match self {
            SolverSpec::Grid(_) => "grid",
            SolverSpec::Random(_) => "random",
            SolverSpec::Lhs(_) => "lhs",
            SolverSpec::NelderMead(_) => "nelder-mead",
            SolverSpec::Pso(_) => "pso",
            SolverSpec::Annealing(_) => "annealing",
            SolverSpec::Cmaes(_) => "cmaes",
        }
    }

    /// Is it a sampling solver (grid, random, lhs), planned up front?
    pub fn is_sampling(&self) -> bool {
        SAMPLING_SOLVERS.contains(&self.name())
    }

    /// Problems with the settings, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        match self {
            SolverSpec::Grid(s) => s.check(),
            SolverSpec::Random(s) | SolverSpec::Lhs(s) => s.check(),
            SolverSpec::NelderMead(s) => s.check(),
            SolverSpec::Pso(s) => s.check(),
            SolverSpec::Annealing(s) => s.check(),
            SolverSpec::Cmaes(s) => s.check(),
        }
    }
}

/// The default weight of the penalty on stepping outside the unit cube (argmin solvers).
pub const BOUNDS_WEIGHT: f64 = 1e3;

/// The check of a count setting: an integer ≥ 1.
pub(crate) fn count(key: &'static str, v: u64) -> Option<(&'static str, String)> {
    (v < 1).then(|| (key, format!("{key} = {v}; allowed: an integer >= 1")))
}

/// The check of a size allocated or evaluated per step (particles, λ, a batch): an integer in
/// [1, [`MAX_EVALUATIONS`](super::budget::MAX_EVALUATIONS)], like the plan.
pub(crate) fn size(key: &'static str, v: u64) -> Option<(&'static str, String)> {
    let max = super::budget::MAX_EVALUATIONS;
    (!(1..=max).contains(&v)).then(|| {
        (
            key,
            format!("{key} = {v}; allowed: an integer in [1, {max}]"),
        )
    })
}

/// The check of a positive real setting: finite and > 0.
pub(crate) fn positive(key: &'static str, v: f64) -> Option<(&'static str, String)> {
    (!(v > 0.0 && v.is_finite())).then(|| (key, format!("{key} = {v}; allowed: > 0")))
}

/// A step in the unit cube of the parameter space: more than its edge moves every point out.
pub(crate) fn unit_step(key: &'static str, v: f64) -> Option<(&'static str, String)> {
    (!(v > 0.0 && v <= 1.0)).then(|| {
        (
            key,
            format!("{key} = {v}; allowed: (0, 1] (a step in the unit cube of the parameters)"),
        )
    })
}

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

/// One phase of a study ([`super::Study::phases`]): a solver with its settings, its own budget,
/// and how many of the best points of the earlier phases it starts from (the `[[phase]]`
/// table's `best`; see `tune::study` for what each solver does with them).
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSpec {
    /// The solver and its settings.
    pub solver: SolverSpec,
    /// The phase's budget (`None`: a sampling phase's plan, or the study's limit).
    pub max_evaluations: Option<u64>,
    /// Start from this many of the best earlier points (1 unless a chain says otherwise).
    pub best: usize,
    /// The phase's own wall-clock limit, s (`None`: only the study's).
    pub wall_clock: Option<f64>,
}

impl PhaseSpec {
    /// The local polish of `study --polish N`: Nelder–Mead with its default settings and a
    /// budget of `n` evaluations.
    pub fn polish(n: u64) -> PhaseSpec {
        PhaseSpec {
            solver: SolverSpec::NelderMead(NelderMeadSettings::default()),
            max_evaluations: Some(n),
            best: 1,
            wall_clock: None,
        }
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
        study: &super::Study,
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
        let starts = if i == 0 {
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

    fn spec(text: &str) -> Result<SolverSpec, SettingsError> {
        SolverSpec::from_table(&text.parse::<toml::Table>().unwrap())
    }

    #[test]
    fn each_solver_has_its_own_settings_and_defaults() {
        assert_eq!(
            spec("name = \"nelder-mead\"").unwrap(),
            SolverSpec::NelderMead(NelderMeadSettings {
                initial_step: 0.1,
                sd_tolerance: 1e-10,
                max_iters: None,
                bounds_weight: 1e3,
            })
        );
        let SolverSpec::Annealing(a) = spec("name = \"annealing\"\ntemperature = 2").unwrap()
        else {
            panic!("not annealing");
        };
        assert_eq!((a.initial_step, a.temperature), (0.25, Some(2.0)));
        assert_eq!(
            spec("name = \"lhs\"\nsamples = 10").unwrap(),
            SolverSpec::Lhs(SamplingSettings {
                samples: Some(10),
                batch: 64
            })
        );
        for name in SOLVERS {
            let s = spec(&format!("name = \"{name}\"")).unwrap();
            assert_eq!(s.name(), *name);
            assert!(s.check().is_empty(), "{name}: defaults pass their checks");
        }
    }

    #[test]
    fn another_solvers_setting_is_refused_with_the_solvers_own() {
        let e = spec("name = \"nelder-mead\"\ninitial_step = 0.2\nsigma = 0.3").unwrap_err();
        assert_eq!(e.key, "sigma");
        for s in [
            "sigma",
            "initial_step",
            "sd_tolerance",
            "max_iters",
            "bounds_weight",
            "nelder-mead",
        ] {
            assert!(e.message.contains(s), "`{s}` missing from {}", e.message);
        }
        let e = spec("name = \"grid\"\nsamples = 3").unwrap_err();
        assert_eq!(e.key, "samples");
        assert!(e.message.contains("batch"), "{}", e.message);
    }

    #[test]
    fn wrong_types_and_ranges_name_their_key() {
        let e = spec("name = \"cmaes\"\nsigma = \"wide\"\nlambda = 8").unwrap_err();
        assert_eq!(e.key, "sigma");
        let e = spec("name = \"pso\"\nparticles = -4").unwrap_err();
        assert_eq!(e.key, "particles");
        let e = spec("name = \"random\"\nsamples = 0").unwrap_err();
        assert_eq!(
            (e.key.as_str(), e.message.as_str()),
            ("samples", "samples = 0; allowed: an integer >= 1")
        );
        let e = spec("name = \"annealing\"\ntemperature = -1.0").unwrap_err();
        assert_eq!(e.key, "temperature");
        let e = spec("name = \"simplex\"").unwrap_err();
        assert_eq!(e.key, "name");
        assert!(e.message.contains("unknown solver `simplex`") && e.message.contains("cmaes"));
        assert_eq!(spec("batch = 3").unwrap_err().key, "name");
    }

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
