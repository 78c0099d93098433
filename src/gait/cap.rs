//! Capping of gait lanes ([`crate::core::cap`]): at the end of each reference cycle, each lane
//! that has a cap rule is shown its metrics so far (the windows and cycles completed, as
//! [`super::metrics::GaitMetrics::new`] collects them) and is stopped if the rule says so. A
//! capped lane is a stopped lane ([`crate::core::run_lanes`]) with the time it reached recorded.

use serde_json::Value;

use crate::core::cap::{CapCheck, CappedAt};
use crate::core::{Mask, Real};

/// The cap rules of a batch's lanes (each with its run's duration, s) and where each capped
/// lane stopped.
pub(super) struct LaneCaps<'a> {
    rules: Vec<(Option<&'a CapCheck<'a>>, f64)>,
    /// Per lane: where it was capped.
    pub at: Vec<Option<CappedAt>>,
}

impl<'a> LaneCaps<'a> {
    /// The lanes' rules and durations.
    pub fn new(rules: Vec<(Option<&'a CapCheck<'a>>, f64)>) -> Self {
        let n = rules.len();
        LaneCaps {
            rules,
            at: vec![None; n],
        }
    }

    /// Has any lane a rule?
    #[inline(always)]
    pub fn any(&self) -> bool {
        self.rules.iter().any(|r| r.0.is_some())
    }

    /// Check the lanes in `due` at time `t`: `partial(i)` is lane `i`'s metrics so far.
    /// Returns the lanes that stop here.
    pub fn check<F: Real>(
        &mut self,
        t: f64,
        due: F::Mask,
        partial: impl Fn(usize) -> Value,
    ) -> F::Mask {
        let mut stop = [false; 8];
        for (i, &(rule, of)) in self.rules.iter().enumerate() {
            let Some(rule) = rule.filter(|_| due.lane(i) && self.at[i].is_none()) else {
                continue;
            };
            if rule(&partial(i)) {
                self.at[i] = Some(CappedAt { at: t, of });
                stop[i] = true;
            }
        }
        F::Mask::from_fn(|i| stop.get(i).copied().unwrap_or(false))
    }
}
