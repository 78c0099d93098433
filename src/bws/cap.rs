//! Capping of body-weight-support lanes ([`crate::core::cap`]): every
//! [`crate::core::cap::CHECK_INTERVAL`] of control ticks of its own run, a lane
//! whose run has a cap rule is shown its metrics so far ([`super::metrics::Accumulator::finish`]
//! of a copy, as if the run ended at that tick) and is stopped if the rule says so. A capped
//! lane is a stopped lane ([`crate::core::stream`]: it takes the next run at once) with the time
//! it reached recorded.
//!
//! The cap state is per run: `LaneCaps::start` resets a lane's check schedule and capped-at
//! record when the lane takes a run (its rule comes with the run), `LaneCaps::take` reads the
//! record out when it finishes, so a refilled lane inherits nothing of the run before.

use serde_json::Value;

use crate::core::cap::{CapCheck, CappedAt, CHECK_INTERVAL};
use crate::core::{Mask, Real};

/// The per-run cap state of a lockstep's lanes.
pub(super) struct LaneCaps {
    /// Control ticks between two checks of a run.
    every: usize,
    /// Per lane: control ticks until its run's next check; 0: its run has no rule.
    until: Vec<usize>,
    /// Per lane: where its run was capped.
    at: Vec<Option<CappedAt>>,
}

impl LaneCaps {
    /// `lanes` lanes with no run, checked every [`CHECK_INTERVAL`] at control period `tc`.
    pub fn new(lanes: usize, tc: f64) -> Self {
        LaneCaps {
            every: ((CHECK_INTERVAL / tc).floor() as usize).max(1),
            until: vec![0; lanes],
            at: vec![None; lanes],
        }
    }

    /// Lane `l` takes a run (with a rule or not) at its t = 0, a control-tick boundary.
    pub fn start(&mut self, l: usize, has_rule: bool) {
        self.until[l] = if has_rule { self.every } else { 0 };
        self.at[l] = None;
    }

    /// Where lane `l`'s run was capped, taken out (its run ended).
    pub fn take(&mut self, l: usize) -> Option<CappedAt> {
        self.until[l] = 0;
        self.at[l].take()
    }

    /// Count a control tick of every lane with a rule; the lanes whose check is due now.
    #[inline(always)]
    pub fn due<F: Real>(&mut self) -> F::Mask {
        let mut due = [false; 8];
        for (l, u) in self.until.iter_mut().enumerate() {
            if *u == 0 {
                continue;
            }
            *u -= 1;
            if *u == 0 {
                *u = self.every;
                due[l] = true;
            }
        }
        F::Mask::from_fn(|l| due[l])
    }

    /// Check the lanes in `due` at their times `t`: `partial(l)` is lane `l`'s metrics so
    /// far, `rule(l)` its run's rule and full duration (s). Returns the lanes that stop here.
    pub fn check<'r, F: Real>(
        &mut self,
        t: F,
        due: F::Mask,
        rule: impl Fn(usize) -> (Option<&'r CapCheck<'r>>, f64),
        partial: impl Fn(usize) -> Value,
    ) -> F::Mask {
        let mut stop = F::Mask::splat(false);
        for l in 0..F::LANES {
            if !due.lane(l) || self.at[l].is_some() {
                continue;
            }
            let (Some(rule), of) = rule(l) else {
                continue;
            };
            if rule(&partial(l)) {
                self.at[l] = Some(CappedAt { at: t.lane(l), of });
                stop.set_lane(l, true);
            }
        }
        stop
    }
}
