//! Studies, solvers and the evaluator: determinism at any thread count and lane width, resume,
//! shards, restarts, phase chains, races, sensitivity, exact capping and the `eval` hook for outside
//! optimisers. One test crate for all of them.

#[path = "../tune_common/mod.rs"]
mod tune_common;

mod capping;
mod capping_bounds;
mod eval_outside;
mod race;
mod speculation;
mod tune_check_eval;
mod tune_determinism;
mod tune_gait;
mod tune_phases;
mod tune_restarts;
mod tune_resume;
mod tune_sensitivity;
mod tune_shards;
mod tune_synthetic;
