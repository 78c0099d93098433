//! The tuning engine: studies that search the gains of a system against objectives over its
//! metrics.
//!
//! The layers, each in its own module, follow argmin's split of concerns:
//!
//! - [`system`]: the one small trait through which the engine sees a model ([`System`]): a
//!   configuration in, named metrics (JSON) and a status out. Gait, BWS and a synthetic test system
//!   plug in here; nothing else knows the models. Their presets, shared with the command
//!   line, are in [`preset`].
//! - [`space`]: the parameters (dotted configuration keys, bounds, scale, kind, grid points) and
//!   the map between the solvers' unit cube and configuration values.
//! - [`objective`]: objectives and constraints over named metrics.
//! - [`point`]: a study point from `key=value` assignments (`eval --study`, Python).
//! - [`population`]: robust objectives over a seeded population of simulated patients.
//! - [`budget`]: the stopping rules shared by every solver.
//! - [`log`]: the durable append-only evaluation log behind `--resume` and `merge`.
//! - [`eval`]: the evaluator — runs points (in parallel), logs them, enforces the budget;
//!   [`progress`]: its progress bar on a terminal.
//! - [`spec`]: what a study asks its solvers for, as data: the `[solver]` table, every solver's
//!   settings with their defaults and checks, a chain's phases.
//! - [`solver`]: grid / random / Latin hypercube, and argmin's Nelder–Mead, particle swarm,
//!   simulated annealing and a CMA-ES written as an argmin [`argmin::core::Solver`].
//! - [`study`]: the study TOML file and its validation.
//! - [`report`]: the tables and files a study leaves (`evaluations.parquet`, `best.toml`, …).
//! - [`sensitivity`]: the local sensitivity analysis of a study's best point.
//! - [`race`]: a study run with several solvers and seeds at one budget, and the tables that
//!   compare them.

pub mod bound;
pub mod budget;
pub mod eval;
pub mod log;
pub mod objective;
pub mod point;
pub mod population;
pub mod preset;
pub mod progress;
pub mod race;
pub mod report;
pub mod schema;
pub mod score;
pub mod sensitivity;
pub mod solver;
pub mod space;
pub mod spec;
pub mod study;
pub mod system;
pub mod tolerance;

pub use study::{Study, StudyError};
pub use system::{system_by_name, Metrics, System};

/// FNV-1a 64-bit hash, used to fingerprint a study file (not cryptographic).
pub fn fnv1a(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}
