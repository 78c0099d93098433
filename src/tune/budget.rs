//! The budget: the same stopping rules for every solver.
//!
//! - `max_evaluations`: at most this many evaluations in the study (cached evaluations replayed on
//!   `--resume` count; a batch that would overrun is cut to the remainder); without it a study
//!   stops at [`MAX_EVALUATIONS`], so a solver that never converges (particle swarm, annealing)
//!   cannot run forever;
//! - `target`: stop once an evaluation's (first) objective is ≤ target — checked after each batch
//!   (one evaluation for Nelder–Mead and annealing, a swarm generation, a sampling batch), in
//!   evaluation-id order, so where a study stops does not depend on the thread count;
//! - `wall_clock`: stop starting new batches after this many seconds (by nature not
//!   reproducible; a resumed study continues where it stopped).
//!
//! A running study can also be interrupted from outside ([`Budget::with_interrupt`]: Ctrl-C in
//! Python): it then stops starting new batches, as at its wall-clock limit, with the reason
//! [`StopReason::Interrupted`].
//!
//! The evaluator ([`super::eval::Evaluator`]) enforces the budget; solvers only see that the
//! cost function refuses further evaluations ([`Stopped`]).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use serde::{Deserialize, Serialize};

/// The most evaluations one study may plan: a larger grid, sample or budget is refused before
/// anything is allocated (a study keeps every record in memory and in its log). Larger searches
/// are split into several studies.
pub const MAX_EVALUATIONS: u64 = 1_000_000;

/// The longest `wall_clock`, s (about 30 years: longer is no limit, and a mistake).
pub const MAX_WALL_CLOCK: f64 = 1e9;

/// The `[budget]` table.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct BudgetSpec {
    /// Maximum number of evaluations.
    pub max_evaluations: Option<i64>,
    /// Stop when the objective reaches this value.
    pub target: Option<f64>,
    /// Wall-clock limit, s.
    pub wall_clock: Option<f64>,
}

impl BudgetSpec {
    /// Problems, as (field, message).
    pub fn check(&self) -> Vec<(&'static str, String)> {
        let mut e = Vec::new();
        if let Some(m) = self.max_evaluations {
            if m < 1 || m as u64 > MAX_EVALUATIONS {
                e.push((
                    "max_evaluations",
                    format!("max_evaluations = {m}; allowed: an integer in [1, {MAX_EVALUATIONS}]"),
                ));
            }
        }
        if let Some(w) = self.wall_clock {
            if !(w > 0.0 && w <= MAX_WALL_CLOCK) {
                e.push((
                    "wall_clock",
                    format!("wall_clock = {w:e} s; allowed: (0, {MAX_WALL_CLOCK:e}] s"),
                ));
            }
        }
        if let Some(t) = self.target {
            if !t.is_finite() {
                e.push(("target", format!("target = {t}; allowed: a finite number")));
            }
        }
        e
    }

    /// The running budget, started now.
    pub fn start(&self, default_max: u64) -> Budget {
        Budget {
            max_evaluations: self
                .max_evaluations
                .map_or(default_max, |m| m.max(0) as u64),
            target: self.target,
            deadline: self
                .wall_clock
                .and_then(|s| Duration::try_from_secs_f64(s).ok())
                .and_then(|d| Instant::now().checked_add(d)),
            interrupt: None,
        }
    }
}

/// A running budget.
#[derive(Debug, Clone, Copy)]
pub struct Budget {
    /// Maximum number of evaluations.
    pub max_evaluations: u64,
    /// Target objective.
    pub target: Option<f64>,
    /// Wall-clock deadline.
    pub deadline: Option<Instant>,
    /// Set from outside to stop the study (by nature not reproducible, like the deadline).
    pub interrupt: Option<&'static AtomicBool>,
}

impl Budget {
    /// Has the wall-clock limit passed?
    pub fn out_of_time(&self) -> bool {
        self.deadline.is_some_and(|d| Instant::now() >= d)
    }

    /// Stop when `flag` is set (checked where the deadline is: before each batch).
    pub fn with_interrupt(mut self, flag: &'static AtomicBool) -> Self {
        self.interrupt = Some(flag);
        self
    }

    /// Has the interrupt flag been set?
    pub fn interrupted(&self) -> bool {
        self.interrupt.is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Does `best` reach the target?
    pub fn reached(&self, best: f64) -> bool {
        self.target.is_some_and(|t| best <= t)
    }
}

/// Why a study ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// Every planned point was evaluated (sampling) or the solver converged (argmin).
    Completed,
    /// `max_evaluations` reached.
    MaxEvaluations,
    /// `target` reached.
    Target,
    /// `wall_clock` passed.
    WallClock,
    /// Interrupted from outside (Ctrl-C in Python); resumable like a wall-clock stop.
    Interrupted,
    /// `merge --allow-incomplete` of shards or restarts with a gap: some are missing or did not
    /// finish.
    Incomplete,
}

/// The error a cost function returns when the budget refuses further evaluations; the solver
/// driver turns it into a normal end.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("budget exhausted: {0:?}")]
pub struct Stopped(pub StopReason);
