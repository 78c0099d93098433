//! The fixed-step driver: one configuration, or a batch of them in lanes in lockstep, with
//! per-lane discrete events.
//!
//! The lanes share the time grid t0 + i·dt (a batch is grouped so that they do) and each has
//! its own state, parameters, discrete state and number of steps. After every step the
//! system's hook sees which lanes are still running; a lane that diverges (a non-finite state),
//! that the hook stops or that has made its steps is masked: its state is frozen where it ended
//! and the other lanes go on. The one-lane instance (`F = f64`) is the scalar run.

use super::lanes::{Mask, Real};

/// A lane-generic state: component `i` of every lane.
pub type LaneState<F, const N: usize> = [F; N];

/// A system of ODEs per lane with discrete state that changes only between steps, driven by an
/// exogenous input that is a pure function of time (shared by the lanes or per lane).
pub trait LaneSystem<F: Real, const N: usize> {
    /// The exogenous input at one instant (`()` for an autonomous system).
    type Input: Copy;

    /// The input at time `t`, a pure function of time: the driver evaluates it ahead, for a
    /// block of steps at a time, once per distinct stage time (t, t + h/2, t + h).
    fn input(&self, t: f64) -> Self::Input;

    /// ẋ = f(t, x, u) per lane, with the discrete state held.
    fn derivative(&self, t: f64, x: &LaneState<F, N>, u: &Self::Input) -> LaneState<F, N>;

    /// Called after every step from (t0, x0) to (t1, x1) of the lanes in `active`, with the input
    /// `u1` at t1; may change the discrete state and `x1` of those lanes (never of the others).
    /// Returns the lanes that stop at t1 (a halting safety event, a finished run): a subset of
    /// `active`.
    fn after_step(
        &mut self,
        t0: f64,
        x0: &LaneState<F, N>,
        t1: f64,
        x1: &mut LaneState<F, N>,
        u1: &Self::Input,
        active: F::Mask,
    ) -> F::Mask;
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Reached the end time.
    Completed {
        /// Final time, s.
        t: f64,
    },
    /// The event hook stopped it.
    Stopped {
        /// Time of the stop, s.
        t: f64,
    },
    /// The state became non-finite during the step that ended at `t`.
    Diverged {
        /// Time of divergence, s.
        t: f64,
    },
}

impl Outcome {
    /// Did the state stay finite?
    pub fn is_finite(&self) -> bool {
        !matches!(self, Outcome::Diverged { .. })
    }
}

/// Steps whose inputs are evaluated together, ahead of the integration, so that the
/// integration loop itself makes no calls (a call spills every live floating-point register).
const INPUT_BLOCK: usize = 16;

/// How each lane of a batch ended, and its state there.
#[derive(Debug, Clone, PartialEq)]
pub struct LaneRun<F: Real, const N: usize> {
    /// Lane by lane: completed, stopped by the hook, or diverged (with the time).
    pub outcomes: Vec<Outcome>,
    /// Each lane's state at its end (a diverged lane: the last finite state).
    pub state: LaneState<F, N>,
}

/// Integrate the lanes in `active` from (t0, x0) with RK4 steps of `dt`, lane `l` with
/// `steps[l]` of them (a lane missing from `steps` has none), calling the event hook after
/// each. Times are computed as t0 + i·dt, so they do not drift. A lane that has made its steps
/// reports `Completed` there and is masked like a stopped one while the longer lanes go on,
/// so each lane ends where its own one-lane run ends. Lanes not in `active` (padding of a
/// short batch) report `Completed` at t0 and are never stepped by the hook.
#[inline(always)]
pub fn run_lanes<F: Real, const N: usize, S: LaneSystem<F, N>>(
    sys: &mut S,
    x0: LaneState<F, N>,
    t0: f64,
    dt: f64,
    steps: &[usize],
    active: F::Mask,
) -> LaneRun<F, N> {
    let mut outcomes = vec![Outcome::Completed { t: t0 }; F::LANES];
    let steps_of = |l: usize| steps.get(l).copied().unwrap_or(0);
    // Lanes without a step complete at t0.
    let mut active = active.and(F::Mask::from_fn(|l| steps_of(l) > 0));
    // The longest lane's steps, and the fewest of a lane that still runs (where the next lanes
    // complete).
    let n_steps = (0..F::LANES)
        .filter(|&l| active.lane(l))
        .map(steps_of)
        .max()
        .unwrap_or(0);
    let next_end = |active: F::Mask| {
        (0..F::LANES)
            .filter(|&l| active.lane(l))
            .map(steps_of)
            .min()
            .unwrap_or(usize::MAX)
    };
    let mut ends_at = next_end(active);
    // The step's start and end states, two buffers whose roles swap after each step (a state
    // of many lanes is copied through memory).
    let (mut xa, mut xb) = (x0, x0);
    let (mut x, mut x1) = (&mut xa, &mut xb);
    let mut t = t0;
    let mut u = sys.input(t0);
    let mut done = 0;
    'blocks: while done < n_steps && active.any() {
        // The inputs of the next block of steps, at the stage times of `rk4`: t, t + h/2
        // (twice), t + h; and at t1 = t0 + (i+1)·dt, which t + h equals but for the last bit
        // now and then (the next step starts at t1 exactly).
        let m = INPUT_BLOCK.min(n_steps - done);
        let (mut u_half, mut u_end, mut u_next) =
            ([u; INPUT_BLOCK], [u; INPUT_BLOCK], [u; INPUT_BLOCK]);
        let mut ta = t;
        for j in 0..m {
            let t1 = t0 + (done + j + 1) as f64 * dt;
            let h = t1 - ta;
            u_half[j] = sys.input(ta + 0.5 * h);
            let t_end = ta + h;
            u_end[j] = sys.input(t_end);
            u_next[j] = if t_end == t1 { u_end[j] } else { sys.input(t1) };
            ta = t1;
        }
        for j in 0..m {
            let t1 = t0 + (done + j + 1) as f64 * dt;
            rk4(sys, t, x, t1 - t, [&u, &u_half[j], &u_end[j]], x1);
            let mut finite = x1[0].is_finite();
            for v in &x1[1..] {
                finite = finite.and(v.is_finite());
            }
            let diverged = active.and(finite.not());
            if diverged.any() {
                for (l, o) in outcomes.iter_mut().enumerate() {
                    if diverged.lane(l) {
                        *o = Outcome::Diverged { t: t1 };
                    }
                }
                active = active.and(finite);
            }
            // Lanes that ended keep their state (the last finite one for a diverged lane).
            if !active.all() {
                for (v1, v) in x1.iter_mut().zip(x.iter()) {
                    *v1 = F::select(active, *v1, *v);
                }
            }
            let stop = if active.any() {
                sys.after_step(t, x, t1, x1, &u_next[j], active)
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
            t = t1;
            u = u_next[j];
            if stop.any() {
                for (l, o) in outcomes.iter_mut().enumerate() {
                    if stop.lane(l) && active.lane(l) {
                        *o = Outcome::Stopped { t };
                    }
                }
                active = active.and(stop.not());
            }
            // The lanes that made their steps complete here (after the hook, so that a lane
            // the hook stops at its last step reports the stop, as its one-lane run does).
            if done + j + 1 == ends_at {
                let ending = F::Mask::from_fn(|l| active.lane(l) && steps_of(l) == ends_at);
                for (l, o) in outcomes.iter_mut().enumerate() {
                    if ending.lane(l) {
                        *o = Outcome::Completed { t };
                    }
                }
                active = active.and(ending.not());
                ends_at = next_end(active);
            }
            if !active.any() {
                break 'blocks;
            }
        }
        done += m;
    }
    debug_assert!(!active.any(), "every lane ends by its last step");
    LaneRun {
        outcomes,
        state: *x,
    }
}

/// One classical RK4 step on a [`LaneSystem`] with the inputs at its stage times, into `y`,
/// written out so that the four right-hand sides are inlined into the driver's loop. The same
/// arithmetic, in the same order, as [`super::rk4_step`], per lane.
#[inline(always)]
fn rk4<F: Real, const N: usize, S: LaneSystem<F, N>>(
    sys: &S,
    t: f64,
    x: &LaneState<F, N>,
    dt: f64,
    [u1, u_half, u4]: [&S::Input; 3],
    y: &mut LaneState<F, N>,
) {
    let h2 = 0.5 * dt;
    // The stage points and sums in place, the stage points in `y` (arrays built by `from_fn`
    // or copied whole go through memcpy).
    let mut k1 = sys.derivative(t, x, u1);
    for i in 0..N {
        y[i] = x[i] + k1[i] * h2;
    }
    let k2 = sys.derivative(t + h2, y, u_half);
    for i in 0..N {
        y[i] = x[i] + k2[i] * h2;
    }
    let k3 = sys.derivative(t + h2, y, u_half);
    // k1 + 2(k2 + k3) (into k1) before the last stage, so that k1, k2, k3 are not all live
    // through it.
    for i in 0..N {
        k1[i] += (k2[i] + k3[i]) * 2.0;
        y[i] = x[i] + k3[i] * dt;
    }
    let k4 = sys.derivative(t + dt, y, u4);
    let sixth = dt / 6.0;
    for i in 0..N {
        y[i] = x[i] + (k1[i] + k4[i]) * sixth;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::lanes::{dispatch, LaneKernel, LANE_WIDTHS};
    use crate::core::{rk4_step, State};

    /// ẍ = −ω² x + sin 3t per lane, each lane its own ω; a lane stops when x crosses `stop`,
    /// and a lane with ω² < 0 of huge size diverges.
    struct Oscillators<F: Real> {
        omega2: F,
        stop: F,
    }

    impl<F: Real> LaneSystem<F, 2> for Oscillators<F> {
        type Input = f64;
        fn input(&self, t: f64) -> f64 {
            (3.0 * t).sin()
        }
        fn derivative(&self, _t: f64, x: &LaneState<F, 2>, u: &f64) -> LaneState<F, 2> {
            [x[1], -(self.omega2 * x[0]) + *u]
        }
        fn after_step(
            &mut self,
            _: f64,
            _: &LaneState<F, 2>,
            _: f64,
            x1: &mut LaneState<F, 2>,
            _: &f64,
            active: F::Mask,
        ) -> F::Mask {
            active.and(x1[0].gt(self.stop))
        }
    }

    /// (ω², stop, steps) per case.
    struct Batch(Vec<(f64, f64, usize)>);
    impl LaneKernel for Batch {
        type Output = Vec<(Outcome, [f64; 2])>;
        fn run<F: Real>(self) -> Self::Output {
            let mut out = Vec::new();
            for chunk in self.0.chunks(F::LANES) {
                let get = |i: usize| chunk.get(i).copied().unwrap_or(chunk[0]);
                let mut sys = Oscillators {
                    omega2: F::from_fn(|i| get(i).0),
                    stop: F::from_fn(|i| get(i).1),
                };
                let active = F::Mask::from_fn(|i| i < chunk.len());
                let steps: Vec<usize> = chunk.iter().map(|c| c.2).collect();
                let r = run_lanes(
                    &mut sys,
                    [F::splat(1.0), F::splat(0.0)],
                    0.0,
                    0.01,
                    &steps,
                    active,
                );
                for i in 0..chunk.len() {
                    out.push((r.outcomes[i], [r.state[0].lane(i), r.state[1].lane(i)]));
                }
            }
            out
        }
    }

    /// Completed, stopped and diverged lanes in one batch, of different lengths, equal their
    /// one-lane runs bit for bit, at every width; the one-lane run is `rk4_step` on the same
    /// right-hand side.
    #[test]
    fn lanes_end_on_their_own_and_equal_the_one_lane_run() {
        let cases: Vec<(f64, f64, usize)> = vec![
            (1.0, 10.0, 2000),   // completes
            (4.0, 10.0, 700),    // completes early, the others go on
            (0.25, 1.5, 2000),   // the drive pushes it above 1.5: stops
            (-1e200, 1e9, 2000), // diverges
            (2.0, 1.05, 1500),
            (9.0, 10.0, 0),       // no step: completes at t0
            (-50.0, 1e300, 2000), // grows fast but stays finite or diverges
            (1.0, 10.0, 1),
        ];
        let one = dispatch(1, Batch(cases.clone()));
        let kinds: Vec<_> = one.iter().map(|(o, _)| std::mem::discriminant(o)).collect();
        assert!(kinds
            .iter()
            .any(|k| *k == std::mem::discriminant(&Outcome::Stopped { t: 0.0 })));
        assert!(kinds
            .iter()
            .any(|k| *k == std::mem::discriminant(&Outcome::Diverged { t: 0.0 })));
        // Each completed lane ends at its own time.
        for ((_, _, n), (o, _)) in cases.iter().zip(&one) {
            if let Outcome::Completed { t } = o {
                assert_eq!(*t, *n as f64 * 0.01);
            }
        }
        assert!(
            matches!(one[1].0, Outcome::Completed { .. }),
            "{:?}",
            one[1].0
        );
        for w in LANE_WIDTHS {
            let got = dispatch(w, Batch(cases.clone()));
            for (a, b) in got.iter().zip(&one) {
                assert_eq!(a.0, b.0, "width {w}");
                assert_eq!(a.1.map(f64::to_bits), b.1.map(f64::to_bits), "width {w}");
            }
        }
        // The first case against rk4_step directly.
        let f = |t: f64, x: &State<2>| State::<2>::new(x[1], -(1.0 * x[0]) + (3.0 * t).sin());
        let mut x = State::<2>::new(1.0, 0.0);
        let mut t = 0.0;
        for i in 0..2000 {
            let t1 = (i + 1) as f64 * 0.01;
            x = rk4_step(f, t, &x, t1 - t);
            t = t1;
        }
        assert_eq!([x[0].to_bits(), x[1].to_bits()], one[0].1.map(f64::to_bits));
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
            let r = run_lanes(&mut sys, [1.0, 0.0], 0.0, dt, &[n], true);
            assert_eq!(r.outcomes, vec![Outcome::Completed { t: n as f64 * dt }]);
            (r.state[0] - exact(10.0)).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.5, "ratio {ratio}");
    }
}
