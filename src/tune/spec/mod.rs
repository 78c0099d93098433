//! What a study asks its solvers for, as data: the `[solver]` table ([`SolverSpec`]: an enum
//! tagged by `name`, one settings struct per solver in [`settings`], with its defaults, doc and
//! checks together), a chain's phases ([`PhaseSpec`]) and a shard ([`Shard`]). A setting of
//! another solver (`sigma` under `nelder-mead`) is refused, naming the solver's own settings.
//!
//! Nothing here runs anything: the study file reads these, `tune::solver` runs them. Keeping
//! them apart keeps `tune` free of import cycles (study → spec ← solver → eval → study).

pub mod settings;

use serde::Deserialize;

use super::budget::MAX_EVALUATIONS;
pub use settings::{
    AnnealingSettings, CmaesSettings, GridSettings, NelderMeadSettings, PsoSettings,
    SamplingSettings,
};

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
    /// Simulated annealing (`tune::solver::annealing::Annealing`, argmin's algorithm, capped).
    Annealing(AnnealingSettings),
    /// CMA-ES (`tune::solver::cmaes::CmaEs`).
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
/// [1, [`MAX_EVALUATIONS`]], like the plan.
pub(crate) fn size(key: &'static str, v: u64) -> Option<(&'static str, String)> {
    let max = MAX_EVALUATIONS;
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

/// One phase of a study (`Study::phases`): a solver with its settings, its own budget,
/// and how many of the best points of the earlier phases it starts from (the `[[phase]]`
/// table's `best`; see `tune::study` for what each solver does with them).
#[derive(Debug, Clone, PartialEq)]
pub struct PhaseSpec {
    /// The solver and its settings.
    pub solver: SolverSpec,
    /// The phase's budget (`None`: a sampling phase's plan, or the study's limit).
    pub max_evaluations: Option<u64>,
    /// Start from this many of the best earlier points (1 unless a chain says otherwise; 0: a
    /// fresh start from the restart's start point, as a first phase, e.g. a second swarm).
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
}
