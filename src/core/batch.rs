//! A model's batch run through the streaming lanes: [`run_batch`] groups the configurations by
//! lockstep key, orders each group ([`lockstep_order`]: one kind and length together, the
//! longest first), picks the width ([`width_for`]), dispatches one [`stream_lanes`] kernel per
//! group ([`dispatch`]) and returns the results in input order. A model supplies a
//! [`BatchModel`]: how to build the lanes of one lockstep.

use super::dispatch::{dispatch, lockstep_order, width_for, LaneKernel};
use super::real::Real;
use super::stream::{stream_lanes, LaneModel};

/// A model's batch: what [`run_batch`] needs to build the lanes of one lockstep.
pub trait BatchModel<const N: usize>: Sync {
    /// A queued configuration.
    type Job: Clone;
    /// The result of one run.
    type Result;
    /// The lanes of one lockstep over `F`.
    type Lanes<F: Real>: LaneModel<F, N, Job = Self::Job, Result = Self::Result>;
    /// The lanes of a lockstep, each set up with `first` (every lane padding until started).
    fn lanes<F: Real>(&self, first: &Self::Job) -> Self::Lanes<F>;
    /// The time step of the lockstep of `first`.
    fn dt(&self, first: &Self::Job) -> f64;
}

/// One lockstep's queue as a [`LaneKernel`].
struct Stream<'a, M: BatchModel<N>, const N: usize> {
    model: &'a M,
    jobs: Vec<(usize, M::Job)>,
    n: usize,
}

impl<const N: usize, M: BatchModel<N>> LaneKernel for Stream<'_, M, N> {
    type Output = Vec<Option<M::Result>>;
    #[inline(always)]
    fn run<F: Real>(self) -> Self::Output {
        let s = self;
        let mut out: Vec<Option<M::Result>> = (0..s.n).map(|_| None).collect();
        let Some((_, first)) = s.jobs.first() else {
            return out;
        };
        let mut lanes = s.model.lanes::<F>(first);
        let dt = s.model.dt(first);
        stream_lanes(&mut lanes, s.jobs, dt, &mut out);
        out
    }
}

/// Run `jobs` (lockstep key, kind, steps, job) up to `width` lanes at a time: grouped by key,
/// each group ordered by [`lockstep_order`] (one kind and length together, the longest first)
/// and streamed through one lockstep at the narrowest width that holds it
/// ([`width_for`]); result `i` is job `i`'s, bit for bit its one-lane run.
pub fn run_batch<const N: usize, M: BatchModel<N>, K: PartialEq, S: PartialEq>(
    model: &M,
    jobs: Vec<(K, S, usize, M::Job)>,
    width: usize,
) -> Vec<M::Result> {
    let n = jobs.len();
    let mut out: Vec<Option<M::Result>> = (0..n).map(|_| None).collect();
    let mut slots: Vec<Option<M::Job>> = Vec::with_capacity(n);
    let mut keyed = Vec::with_capacity(n);
    for (i, (key, kind, steps, job)) in jobs.into_iter().enumerate() {
        keyed.push((i, key, kind, steps));
        slots.push(Some(job));
    }
    for (_, members) in lockstep_order(keyed) {
        let w = width_for(members.len(), width);
        let queue: Vec<(usize, M::Job)> = members
            .iter()
            .map(|&i| (i, slots[i].take().expect("a job runs once")))
            .collect();
        let kernel = Stream::<M, N> {
            model,
            jobs: queue,
            n,
        };
        for (slot, r) in out.iter_mut().zip(dispatch(w, kernel)) {
            if r.is_some() {
                *slot = r;
            }
        }
    }
    out.into_iter().map(|r| r.expect("every job ran")).collect()
}
