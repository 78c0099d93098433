//! Capping of body-weight-support lanes ([`crate::core::cap`]): every
//! [`CHECK_INTERVAL`](crate::core::cap::CHECK_INTERVAL) of control ticks, each lane that has a
//! cap rule is shown its metrics so far ([`super::metrics::Accumulator::finish`] of a copy, as
//! if the run ended at that tick) and is stopped if the rule says so. A capped lane is a stopped
//! lane ([`crate::core::run_lanes`]) with the time it reached recorded.

use serde_json::Value;

use crate::core::cap::{CapCheck, CappedAt, CHECK_INTERVAL};
use crate::core::{Mask, Real};

/// One lane's cap: its rule, scenario name, position control on, full duration (s).
pub type LaneCap<'a> = (Option<&'a CapCheck<'a>>, &'a str, bool, f64);

/// The cap rules of a batch's lanes and where each capped lane stopped.
pub(super) struct LaneCaps<'a> {
    lanes: Vec<LaneCap<'a>>,
    /// Control ticks between checks; 0: no lane has a rule.
    every: usize,
    until: usize,
    /// Per lane: where it was capped.
    pub at: Vec<Option<CappedAt>>,
}

impl<'a> LaneCaps<'a> {
    /// The lanes' caps, checked every [`CHECK_INTERVAL`] at control period `tc`.
    pub fn new(lanes: Vec<LaneCap<'a>>, tc: f64) -> Self {
        let any = lanes.iter().any(|l| l.0.is_some());
        let every = if any {
            ((CHECK_INTERVAL / tc).floor() as usize).max(1)
        } else {
            0
        };
        let n = lanes.len();
        LaneCaps {
            lanes,
            every,
            until: every,
            at: vec![None; n],
        }
    }

    /// Is this control tick a check? (Counts the ticks; never true without a rule.)
    #[inline(always)]
    pub fn due(&mut self) -> bool {
        if self.every == 0 {
            return false;
        }
        self.until -= 1;
        if self.until == 0 {
            self.until = self.every;
            true
        } else {
            false
        }
    }

    /// Check the lanes in `live` at time `t`: `partial(i, scenario, position_control)` is lane
    /// `i`'s metrics so far. Returns the lanes that stop here.
    pub fn check<F: Real>(
        &mut self,
        t: f64,
        live: F::Mask,
        partial: impl Fn(usize, &str, bool) -> Value,
    ) -> F::Mask {
        let mut stop = [false; 8];
        for (i, &(rule, name, pc, of)) in self.lanes.iter().enumerate() {
            let Some(rule) = rule.filter(|_| live.lane(i) && self.at[i].is_none()) else {
                continue;
            };
            if rule(&partial(i, name, pc)) {
                self.at[i] = Some(CappedAt { at: t, of });
                stop[i] = true;
            }
        }
        F::Mask::from_fn(|i| stop.get(i).copied().unwrap_or(false))
    }
}
