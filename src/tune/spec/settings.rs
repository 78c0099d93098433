//! Every solver's settings: one struct per solver, its doc, its defaults (`Default`) and its
//! checks (`check`, as (key, message) with the allowed range) in one place, as clarabel keeps
//! its settings. Data only: the solvers that read them are in `tune::solver`.

use serde::Deserialize;

use super::{count, positive, size, unit_step, BOUNDS_WEIGHT};

/// `[solver] name = "grid"`: the full factorial of every parameter's `points` or `values`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GridSettings {
    /// Points evaluated in parallel per batch (default 64). Part of the result's definition
    /// when a target is set (the study stops after the batch that reaches it); never the
    /// thread count.
    pub batch: u64,
}

impl Default for GridSettings {
    fn default() -> Self {
        GridSettings { batch: 64 }
    }
}

impl GridSettings {
    /// Problems, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        size("batch", self.batch).into_iter().collect()
    }
}

/// `[solver] name = "random"` or `"lhs"`: `samples` seeded points, uniform or Latin hypercube.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SamplingSettings {
    /// Number of samples (default: `budget.max_evaluations`; one of the two is needed).
    pub samples: Option<u64>,
    /// Points evaluated in parallel per batch, as for the grid (default 64).
    pub batch: u64,
}

impl Default for SamplingSettings {
    fn default() -> Self {
        SamplingSettings {
            samples: None,
            batch: GridSettings::default().batch,
        }
    }
}

impl SamplingSettings {
    /// Problems, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        [
            self.samples.and_then(|n| count("samples", n)),
            size("batch", self.batch),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// `[solver] name = "nelder-mead"`: argmin's Nelder–Mead from the study's start point.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NelderMeadSettings {
    /// Edge of the initial simplex in the unit cube (default 0.1; allowed: (0, 1]).
    pub initial_step: f64,
    /// Stop when the standard deviation of the simplex's costs falls below (default 1e-10).
    pub sd_tolerance: f64,
    /// Maximum solver iterations (default: unlimited; the budget decides).
    pub max_iters: Option<u64>,
    /// Weight of the penalty on stepping outside the unit cube (default 1e3).
    pub bounds_weight: f64,
}

impl Default for NelderMeadSettings {
    fn default() -> Self {
        NelderMeadSettings {
            initial_step: 0.1,
            sd_tolerance: 1e-10,
            max_iters: None,
            bounds_weight: BOUNDS_WEIGHT,
        }
    }
}

impl NelderMeadSettings {
    /// Problems, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        [
            unit_step("initial_step", self.initial_step),
            positive("sd_tolerance", self.sd_tolerance),
            self.max_iters.and_then(|n| count("max_iters", n)),
            positive("bounds_weight", self.bounds_weight),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// `[solver] name = "pso"`: argmin's particle swarm over the unit cube.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PsoSettings {
    /// Particles (default 10 + 2·d for d parameters).
    pub particles: Option<u64>,
    /// Maximum solver iterations (default: unlimited; the budget decides).
    pub max_iters: Option<u64>,
    /// Weight of the penalty on stepping outside the unit cube (default 1e3).
    pub bounds_weight: f64,
}

impl Default for PsoSettings {
    fn default() -> Self {
        PsoSettings {
            particles: None,
            max_iters: None,
            bounds_weight: BOUNDS_WEIGHT,
        }
    }
}

impl PsoSettings {
    /// Problems, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        [
            self.particles.and_then(|n| size("particles", n)),
            self.max_iters.and_then(|n| count("max_iters", n)),
            positive("bounds_weight", self.bounds_weight),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// `[solver] name = "annealing"`: simulated annealing (`tune::solver::annealing::Annealing`), cooling as T0/(k + 1).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnnealingSettings {
    /// The largest move per coordinate at the initial temperature, in the unit cube, shrinking
    /// as √(T/T0) (default 0.25; allowed: (0, 1]).
    pub initial_step: f64,
    /// Initial temperature T0, in the objective's units (default: the objective at the start
    /// point, so that acceptance does not depend on the objective's units).
    pub temperature: Option<f64>,
    /// Maximum solver iterations (default: unlimited; the budget decides).
    pub max_iters: Option<u64>,
    /// Weight of the penalty on stepping outside the unit cube (default 1e3).
    pub bounds_weight: f64,
}

impl Default for AnnealingSettings {
    fn default() -> Self {
        AnnealingSettings {
            initial_step: 0.25,
            temperature: None,
            max_iters: None,
            bounds_weight: BOUNDS_WEIGHT,
        }
    }
}

impl AnnealingSettings {
    /// Problems, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        [
            unit_step("initial_step", self.initial_step),
            self.temperature.and_then(|t| positive("temperature", t)),
            self.max_iters.and_then(|n| count("max_iters", n)),
            positive("bounds_weight", self.bounds_weight),
        ]
        .into_iter()
        .flatten()
        .collect()
    }
}

/// `[solver] name = "cmaes"`: the CMA-ES of `tune::solver::cmaes`, from the study's start point.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CmaesSettings {
    /// Initial step size σ in the unit cube (default 0.2; allowed: (0, 1]).
    pub sigma: f64,
    /// Offspring per generation λ (default 4 + ⌊3 ln d⌋ for d parameters; at least 2).
    pub lambda: Option<u64>,
    /// Maximum generations (default: unlimited; the budget decides); with `ipop`, of each run.
    pub max_iters: Option<u64>,
    /// Weight of the penalty on stepping outside the unit cube (default 1e3).
    pub bounds_weight: f64,
    /// IPOP restarts: a converged run starts again from a uniform point with twice the
    /// offspring, until the budget ends the phase (default false: the phase ends).
    pub ipop: bool,
    /// Converged when σ·√max(diag C) < `tol_x` (default 1e-12, with `ipop` 1e-8; allowed:
    /// (0, 1)).
    pub tol_x: Option<f64>,
    /// Converged when the generations' best costs over the last 10 + ⌈30 d/λ⌉ generations span
    /// less than `tol_fun`·|best| (default 0: off, with `ipop` 1e-6; allowed: [0, 1)).
    pub tol_fun: Option<f64>,
}

impl Default for CmaesSettings {
    fn default() -> Self {
        CmaesSettings {
            sigma: 0.2,
            lambda: None,
            max_iters: None,
            bounds_weight: BOUNDS_WEIGHT,
            ipop: false,
            tol_x: None,
            tol_fun: None,
        }
    }
}

impl CmaesSettings {
    /// Problems, as (key, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        [
            unit_step("sigma", self.sigma),
            self.lambda.and_then(|n| size("lambda", n)),
            self.max_iters.and_then(|n| count("max_iters", n)),
            positive("bounds_weight", self.bounds_weight),
            self.tol_x.filter(|t| !(*t > 0.0 && *t < 1.0)).map(|t| {
                (
                    "tol_x",
                    format!("tol_x = {t}; allowed: (0, 1) (a step in the unit cube)"),
                )
            }),
            self.tol_fun.filter(|t| !(*t >= 0.0 && *t < 1.0)).map(|t| {
                (
                    "tol_fun",
                    format!("tol_fun = {t}; allowed: [0, 1) (relative to the best)"),
                )
            }),
        ]
        .into_iter()
        .flatten()
        .collect()
    }

    /// The step below which a run has converged.
    pub fn tol_x(&self) -> f64 {
        self.tol_x.unwrap_or(if self.ipop { 1e-8 } else { 1e-12 })
    }

    /// The relative span of the best costs below which a run has converged (0: never).
    pub fn tol_fun(&self) -> f64 {
        self.tol_fun.unwrap_or(if self.ipop { 1e-6 } else { 0.0 })
    }
}
