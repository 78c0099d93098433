//! Streaming lanes: the one batch runner of every model.
//!
//! A batch is a queue of configurations per lockstep key (what the lanes of a lockstep must
//! share, the time step first). [`stream_lanes`] keeps up to `F::LANES` of them running in
//! lockstep, each lane at its own time t_lane0 + i·dt (i the lane's own step, never an
//! accumulated sum, so each lane's times are its one-lane run's bits); the moment a lane's run
//! completes, stops (the model's `after_step`) or diverges, the model reports its result
//! ([`LaneModel::finish`]) and the lane takes the next configuration of the queue
//! ([`LaneModel::start`]) while the other lanes go on. [`run_batch`](super::run_batch)
//! ([`super::batch`]) groups a batch by key,
//! orders each group (its runs of one kind and length together, the longest first:
//! [`super::lockstep_order`]), picks the width ([`super::width_for`]), dispatches the kernel
//! ([`super::dispatch()`]) and returns the results in input order. A model supplies only what a
//! lane needs: its key, how a configuration starts (state, step count, discrete bookkeeping),
//! the right-hand side and `after_step` ([`LaneSystem`]) and the result of a finished lane.
//!
//! Each lane's arithmetic is its one-lane run's, so every result is bit for bit the scalar run
//! whatever lanes it shared and whenever it started.

use std::cell::Cell;

use super::real::{Mask, Real};
use super::run::{rk4, LaneSystem, Outcome};

/// How a configuration starts in a lane.
#[derive(Debug, Clone, Copy)]
pub struct Start<const N: usize> {
    /// Its time origin t_lane0, s.
    pub t0: f64,
    /// Its initial state.
    pub x0: [f64; N],
    /// Its steps of dt.
    pub steps: usize,
}

/// A [`LaneSystem`] whose lanes are refilled from a queue of configurations (jobs).
pub trait LaneModel<F: Real, const N: usize>: LaneSystem<F, N> {
    /// A queued configuration.
    type Job;
    /// The result of a finished run.
    type Result;
    /// Put `job` into lane `l` (free: its run ended or it never ran), leaving the other lanes
    /// untouched: its parameters and discrete state at its t0, and how it starts; or its
    /// result at once if it ends before its first step (a failed setup, a stop at t0).
    fn start(&mut self, l: usize, job: Self::Job) -> Result<Start<N>, Self::Result>;
    /// The result of lane `l`'s run, which ended with `outcome` in state `x`.
    fn finish(&mut self, l: usize, outcome: Outcome, x: &[f64; N]) -> Self::Result;
    /// Steps until a lane may start (0: now). The BWS starts a lane only on a control-tick
    /// boundary, so that the ticks of every lane fall on one step.
    #[inline(always)]
    fn steps_to_start(&self) -> usize {
        0
    }
    /// No lane runs: the shared step-phase may be reset so that a lane can start now.
    #[inline(always)]
    fn idle(&mut self) {}
}

/// Steps whose inputs are evaluated together, ahead of the integration, so that the
/// integration loop itself makes no calls (a call spills every live floating-point register).
const INPUT_BLOCK: usize = 16;

thread_local! {
    /// Lane-steps run and lane-steps doing work (a lane that runs a configuration), summed
    /// over every [`stream_lanes`] of the thread ([`utilisation`]).
    static STEPS: Cell<(u64, u64)> = const { Cell::new((0, 0)) };
}

/// (lane-steps run, lane-steps doing work) of the thread's batches so far; `bench` reads the
/// difference around a batch.
pub fn utilisation() -> (u64, u64) {
    STEPS.with(Cell::get)
}

/// Run the queue `jobs` (index, job) through the lanes of `sys` with RK4 steps of `dt` and
/// the event hook after each; result `i` into `out[i]`. `sys` comes with every lane set up
/// (a copy of the first job, say): a lane that no job reaches is padding, never stepped by the
/// hook. Times are each lane's t0 + i·dt, so they do not drift and equal the one-lane run's.
#[inline(always)]
pub fn stream_lanes<F: Real, const N: usize, S: LaneModel<F, N>>(
    sys: &mut S,
    jobs: impl IntoIterator<Item = (usize, S::Job)>,
    dt: f64,
    out: &mut [Option<S::Result>],
) {
    let lanes = F::LANES;
    let mut queue = jobs.into_iter().peekable();
    // Per lane: the job's index, the global step at which it completes.
    let mut job = vec![usize::MAX; lanes];
    let mut end_at = vec![0usize; lanes];
    let mut active = F::Mask::splat(false);
    let (mut t0, mut i) = (F::splat(0.0), F::splat(0.0));
    // The step's start and end states, two buffers whose roles swap after each step (a state
    // of many lanes is copied through memory).
    let (mut xa, mut xb) = ([F::splat(0.0); N], [F::splat(0.0); N]);
    let (mut x, mut x1) = (&mut xa, &mut xb);
    // The input at the lanes' current times, carried from block to block until a lane starts.
    let mut u_now: Option<S::Input> = None;
    let mut filled_once = false;
    let mut g = 0usize;
    let (mut lane_steps, mut busy_steps) = (0u64, 0u64);
    let mut n_active = 0u64;
    let lane_state = |x: &[F; N], l: usize| -> [f64; N] { std::array::from_fn(|k| x[k].lane(l)) };
    loop {
        // Refill the free lanes.
        let mut refilled = false;
        if queue.peek().is_some() && n_active == 0 {
            sys.idle();
        }
        if queue.peek().is_some() && sys.steps_to_start() == 0 {
            for l in 0..lanes {
                if active.lane(l) {
                    continue;
                }
                for (idx, j) in queue.by_ref() {
                    match sys.start(l, j) {
                        Err(r) => out[idx] = Some(r),
                        Ok(s) if s.steps == 0 => {
                            let done = Outcome::Completed { t: s.t0 };
                            out[idx] = Some(sys.finish(l, done, &s.x0));
                        }
                        Ok(s) => {
                            for (v, &v0) in x.iter_mut().zip(&s.x0) {
                                v.set_lane(l, v0);
                            }
                            t0.set_lane(l, s.t0);
                            i.set_lane(l, 0.0);
                            job[l] = idx;
                            end_at[l] = g + s.steps;
                            active.set_lane(l, true);
                            n_active += 1;
                            refilled = true;
                            break;
                        }
                    }
                }
            }
            if refilled && !filled_once {
                // Padding lanes take the first running lane's state (a tame point).
                filled_once = true;
                if let Some(first) = (0..lanes).find(|&l| active.lane(l)) {
                    for l in (0..lanes).filter(|&l| job[l] == usize::MAX) {
                        for v in x.iter_mut() {
                            let v0 = v.lane(first);
                            v.set_lane(l, v0);
                        }
                        t0.set_lane(l, t0.lane(first));
                    }
                }
            }
        }
        if n_active == 0 {
            if queue.peek().is_none() {
                break;
            }
            continue;
        }
        if refilled {
            u_now = None;
        }
        // The block: no lane completes inside it, and none waits for a start past its end.
        let next_end = (0..lanes)
            .filter(|&l| active.lane(l))
            .map(|l| end_at[l])
            .min()
            .unwrap_or(g);
        let mut m = INPUT_BLOCK.min(next_end - g);
        let waiting = queue.peek().is_some() && n_active < lanes as u64;
        if waiting {
            let s = sys.steps_to_start();
            if s > 0 {
                m = m.min(s);
            }
        }
        // The inputs of the block's steps at the stage times of `rk4`: t, t + h/2 (twice),
        // t + h; and at t1 = t0 + (i+1)·dt, which t + h equals but for the last bit now and
        // then (the next step starts at t1 exactly).
        let t = t0 + i * dt;
        let u = match u_now {
            Some(u) => u,
            None => sys.input(t),
        };
        let (mut u_half, mut u_end, mut u_next) =
            ([u; INPUT_BLOCK], [u; INPUT_BLOCK], [u; INPUT_BLOCK]);
        let mut tb = [t; INPUT_BLOCK + 1];
        for j in 0..m {
            let t1 = t0 + (i + (j + 1) as f64) * dt;
            tb[j + 1] = t1;
            let ta = tb[j];
            let h = t1 - ta;
            u_half[j] = sys.input(ta + h * 0.5);
            let t_end = ta + h;
            u_end[j] = sys.input(t_end);
            u_next[j] = if t_end.eq_lanes(t1).all() {
                u_end[j]
            } else {
                sys.input(t1)
            };
        }
        let mut u = u;
        let mut taken = 0;
        for j in 0..m {
            let (ta, t1) = (tb[j], tb[j + 1]);
            rk4(sys, ta, x, t1 - ta, [&u, &u_half[j], &u_end[j]], x1);
            lane_steps += lanes as u64;
            busy_steps += n_active;
            g += 1;
            taken = j + 1;
            let mut finite = x1[0].is_finite();
            for v in &x1[1..] {
                finite = finite & v.is_finite();
            }
            let diverged = active & !finite;
            let mut ended = F::Mask::splat(false);
            if diverged.any() {
                active = active & finite;
                ended = diverged;
            }
            // Lanes that ended keep their state (the last finite one for a diverged lane).
            if !active.all() {
                for (v1, v) in x1.iter_mut().zip(x.iter()) {
                    *v1 = F::select(active, *v1, *v);
                }
            }
            let stop = if active.any() {
                sys.after_step(ta, x, t1, x1, &u_next[j], active)
            } else {
                F::Mask::splat(false)
            };
            if F::LANES == 1 {
                // One lane: a copy of a few registers, and with the two buffers fixed the
                // compiler keeps the state in registers (swapped references would keep it in
                // memory: 11 % of a scalar BWS run).
                *x = *x1;
            } else {
                std::mem::swap(&mut x, &mut x1);
            }
            u = u_next[j];
            let stop = stop & active;
            active = active & !stop;
            // The lanes that made their steps complete here (after the hook, so that a lane
            // the hook stops at its last step reports the stop, as its one-lane run does).
            let completing = g == next_end;
            if ended.any() || stop.any() || completing {
                for l in 0..lanes {
                    let outcome = if diverged.lane(l) {
                        Outcome::Diverged { t: t1.lane(l) }
                    } else if stop.lane(l) {
                        Outcome::Stopped { t: t1.lane(l) }
                    } else if active.lane(l) && end_at[l] == g {
                        active.set_lane(l, false);
                        Outcome::Completed { t: t1.lane(l) }
                    } else {
                        continue;
                    };
                    n_active -= 1;
                    let r = sys.finish(l, outcome, &lane_state(x, l));
                    out[job[l]] = Some(r);
                }
                if queue.peek().is_some() && sys.steps_to_start() == 0 {
                    break;
                }
                if n_active == 0 {
                    break;
                }
            }
        }
        i = i + taken as f64;
        u_now = Some(u);
    }
    STEPS.with(|c| {
        let (a, b) = c.get();
        c.set((a + lane_steps, b + busy_steps));
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::{rk4_step, LaneState, State};
    use crate::core::{run_batch, BatchModel, LANE_WIDTHS};

    /// ẍ = −ω² x + sin 3t per lane, each lane its own ω; a lane stops when x crosses `stop`,
    /// and a lane with ω² < 0 of huge size diverges.
    struct Oscillators<F: Real> {
        omega2: F,
        stop: F,
    }

    /// (ω², stop, steps, t0) of a run.
    type Job = (f64, f64, usize, f64);

    impl<F: Real> LaneSystem<F, 2> for Oscillators<F> {
        type Input = F;
        fn input(&self, t: F) -> F {
            (t * 3.0).sin()
        }
        fn derivative(&self, _t: F, x: &LaneState<F, 2>, u: &F) -> LaneState<F, 2> {
            [x[1], -(self.omega2 * x[0]) + *u]
        }
        fn after_step(
            &mut self,
            _: F,
            _: &LaneState<F, 2>,
            _: F,
            x1: &mut LaneState<F, 2>,
            _: &F,
            active: F::Mask,
        ) -> F::Mask {
            active & x1[0].gt(self.stop)
        }
    }

    impl<F: Real> LaneModel<F, 2> for Oscillators<F> {
        type Job = Job;
        type Result = (Outcome, [u64; 2]);
        fn start(&mut self, l: usize, (w, stop, steps, t0): Job) -> Result<Start<2>, Self::Result> {
            self.omega2.set_lane(l, w);
            self.stop.set_lane(l, stop);
            Ok(Start {
                t0,
                x0: [1.0, 0.0],
                steps,
            })
        }
        fn finish(&mut self, _: usize, outcome: Outcome, x: &[f64; 2]) -> Self::Result {
            (outcome, x.map(f64::to_bits))
        }
    }

    struct Batch;
    impl BatchModel<2> for Batch {
        type Job = Job;
        type Result = (Outcome, [u64; 2]);
        type Lanes<F: Real> = Oscillators<F>;
        fn lanes<F: Real>(&self, first: &Job) -> Oscillators<F> {
            Oscillators {
                omega2: F::splat(first.0),
                stop: F::splat(first.1),
            }
        }
        fn dt(&self, _: &Job) -> f64 {
            0.01
        }
    }

    /// The scalar run of a job written out with `rk4_step` on the same right-hand side: the
    /// lane's times t0 + i·dt, its stop after the step that crosses.
    fn by_hand((w, stop, steps, t0): Job) -> (Outcome, [u64; 2]) {
        let f = |t: f64, x: &State<2>| State::<2>::new(x[1], -(w * x[0]) + (3.0 * t).sin());
        let mut x = State::<2>::new(1.0, 0.0);
        let mut t = t0;
        for i in 0..steps {
            let t1 = t0 + (i + 1) as f64 * 0.01;
            let y = rk4_step(f, t, &x, t1 - t);
            if !(y[0].is_finite() && y[1].is_finite()) {
                return (
                    Outcome::Diverged { t: t1 },
                    [x[0].to_bits(), x[1].to_bits()],
                );
            }
            x = y;
            t = t1;
            if x[0] > stop {
                return (Outcome::Stopped { t }, [x[0].to_bits(), x[1].to_bits()]);
            }
        }
        (Outcome::Completed { t }, [x[0].to_bits(), x[1].to_bits()])
    }

    /// 64 seeded jobs of mixed lengths, time origins and early ends (stops, divergences, no
    /// step at all) through lockstep of every width, each lane refilled many times: each result
    /// equals its one-lane run bit for bit, and the one-lane run is `rk4_step` by hand.
    #[test]
    fn refilled_lanes_equal_the_one_lane_runs() {
        let mut seed = 7u64;
        let mut u = || crate::core::test_uniform(&mut seed);
        let jobs: Vec<Job> = (0..64)
            .map(|k| {
                let steps = if k % 13 == 5 {
                    0
                } else {
                    1 + (u() * 1500.0) as usize
                };
                let w = match k % 7 {
                    0 => -1e200,      // diverges at once
                    1 => -30.0 - u(), // grows: may diverge late or stop
                    _ => 0.2 + 9.0 * u(),
                };
                let stop = if k % 3 == 0 { 1.0 + u() } else { 1e300 };
                let t0 = if k % 2 == 0 { 0.0 } else { 10.0 * u() };
                (w, stop, steps, t0)
            })
            .collect();
        let want: Vec<_> = jobs.iter().map(|&j| by_hand(j)).collect();
        let kinds: Vec<_> = want
            .iter()
            .map(|(o, _)| std::mem::discriminant(o))
            .collect();
        for o in [
            Outcome::Stopped { t: 0.0 },
            Outcome::Diverged { t: 0.0 },
            Outcome::Completed { t: 0.0 },
        ] {
            assert!(kinds.contains(&std::mem::discriminant(&o)), "{o:?}");
        }
        for w in LANE_WIDTHS {
            let queued: Vec<((), (), usize, Job)> =
                jobs.iter().map(|&j| ((), (), j.2, j)).collect();
            let before = utilisation();
            let got = run_batch(&Batch, queued, w);
            let after = utilisation();
            assert_eq!(got, want, "width {w}");
            // Every lane-step a lane ran a job, but for the tail of the last ones.
            let (run, busy) = (after.0 - before.0, after.1 - before.1);
            assert!(
                busy <= run && busy * 10 >= run * 8,
                "width {w}: {busy}/{run}"
            );
        }
    }

    /// ẍ + x = sin 3t, x(0) = 1, ẋ(0) = 0, through the driver with the input at the stage
    /// times: the global error falls by 2⁴ when the step halves (ratio 16 ± 1.5).
    #[test]
    fn driven_integration_is_fourth_order() {
        let exact = |t: f64| t.cos() + (3.0 * t.sin() - (3.0 * t).sin()) / 8.0;
        let err = |dt: f64| {
            let n = (10.0 / dt).round() as usize;
            let mut sys = Oscillators::<f64> {
                omega2: 1.0,
                stop: f64::INFINITY,
            };
            let mut out = vec![None];
            stream_lanes(&mut sys, [(0, (1.0, f64::INFINITY, n, 0.0))], dt, &mut out);
            let (o, x) = out[0].unwrap();
            assert_eq!(o, Outcome::Completed { t: n as f64 * dt });
            (f64::from_bits(x[0]) - exact(10.0)).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.5, "ratio {ratio}");
    }
}
