//! Capping of gait runs ([`crate::core::cap`]): at the end of each reference cycle, a lane
//! whose run has a cap rule is shown its metrics so far (the windows and cycles completed, as
//! [`super::metrics::GaitMetrics::new`] collects them) and is stopped if the rule says so. A
//! capped lane is a stopped lane ([`crate::core::stream`]: it takes the next run at once) with
//! the time it reached recorded.
//!
//! The cap is per run: a `RunCap` is part of the lane's discrete state of one run, built when
//! the lane takes the run (with the run's rule) and read out when it finishes, so a refilled
//! lane inherits neither the rule nor the capped-at record of the run before.

use serde_json::Value;

use crate::core::cap::{CapCheck, CappedAt};

/// One run's cap: its rule, its full duration (s) and where it was capped.
#[derive(Clone, Copy)]
pub(crate) struct RunCap<'a> {
    rule: Option<&'a CapCheck<'a>>,
    of: f64,
    /// Where the run was capped.
    pub at: Option<CappedAt>,
}

impl std::fmt::Debug for RunCap<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunCap")
            .field("rule", &self.rule.is_some())
            .field("of", &self.of)
            .field("at", &self.at)
            .finish()
    }
}

impl<'a> RunCap<'a> {
    /// A run of `duration` s with `rule` (or none), not capped.
    pub fn new(rule: Option<&'a CapCheck<'a>>, duration: f64) -> Self {
        RunCap {
            rule,
            of: duration,
            at: None,
        }
    }

    /// Has the run a rule still to check?
    #[inline(always)]
    pub fn armed(&self) -> bool {
        self.rule.is_some() && self.at.is_none()
    }

    /// Check the run at time `t`, `partial()` its metrics so far: does it stop here?
    pub fn check(&mut self, t: f64, partial: impl FnOnce() -> Value) -> bool {
        let Some(rule) = self.rule.filter(|_| self.at.is_none()) else {
            return false;
        };
        let stop = rule(&partial());
        if stop {
            self.at = Some(CappedAt { at: t, of: self.of });
        }
        stop
    }
}
