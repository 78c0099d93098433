//! Capping: a per-lane rule that stops a run once its answer is decided (adaptive capping of
//! ParamILS/SMAC, made exact for simulated objectives).
//!
//! The tuning engine hands a model one [`CapCheck`] per configuration it may stop; the model
//! calls it every so often ([`CHECK_INTERVAL`] of simulated time at most, at a control tick or a
//! cycle's end) with the run's metrics so far — the `metrics.json` object the run would return
//! if it ended there — and stops the lane when it says so. A stopped lane is masked like a
//! halted one, so the other lanes' runs are unchanged bit for bit. The rule itself (a lower
//! bound of the objective against the solver's cap) lives in the tuning engine; the models
//! only know that a lane can be capped.

use serde_json::Value;

/// A lane's stop rule: `true` when the run's objective is known to be at or above its cap (or
/// the run is known to be infeasible), given its metrics so far.
pub type CapCheck<'a> = dyn Fn(&Value) -> bool + Send + Sync + 'a;

/// The longest simulated time between two checks of a lane, s. Exactness does not depend on
/// it (a check only stops a run whose answer is decided); the work saved does.
pub const CHECK_INTERVAL: f64 = 0.1;

/// The key of a run's metrics that lists the sections a finished stage of the run has fixed
/// (the full system's `["gait", "coupling"]` while its BWS runs, and in its capped metrics): a
/// metric below one of them has its final value, whatever the rest of the run does.
pub const FINAL: &str = "final";

/// Where a capped run stopped: the simulated time it reached and the time its full run would
/// have taken, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CappedAt {
    /// Simulated time at the stop, s.
    pub at: f64,
    /// Simulated time of the whole run, s.
    pub of: f64,
}

/// Mark a capped run's metrics: `status = "capped"`, `capped_at` and `duration` (s).
pub fn mark_capped(metrics: &mut Value, capped: CappedAt) {
    if let Value::Object(o) = metrics {
        o.insert("status".into(), "capped".into());
        o.insert("capped_at".into(), capped.at.into());
        o.insert("duration".into(), capped.of.into());
    }
}
