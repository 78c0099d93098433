//! The fixed-step driver with events between steps.

use super::rk4::State;

/// What the event hook asks of the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepControl {
    /// Go on.
    Continue,
    /// Stop here (a halting safety event, a finished scenario).
    Stop,
}

/// A system of ODEs with discrete state that changes only between steps, driven by an
/// exogenous input (a prescribed motion) that is a pure function of time.
pub trait HybridSystem<const N: usize> {
    /// The exogenous input at one instant (`()` for an autonomous system).
    type Input: Copy;

    /// The input at time `t`, a pure function of time: the driver evaluates it ahead, for a
    /// block of steps at a time, once per distinct stage time (t, t + h/2, t + h), and hands it
    /// to [`HybridSystem::derivative`] and [`HybridSystem::after_step`].
    fn input(&self, t: f64) -> Self::Input;

    /// ẋ = f(t, x, u) with the discrete state held.
    fn derivative(&self, t: f64, x: &State<N>, u: &Self::Input) -> State<N>;

    /// Called after every step from (t0, x0) to (t1, x1), with the input `u1` at t1; may change
    /// the discrete state and `x1` (e.g. clamp a stuck body).
    fn after_step(
        &mut self,
        t0: f64,
        x0: &State<N>,
        t1: f64,
        x1: &mut State<N>,
        u1: &Self::Input,
    ) -> StepControl;
}

/// Steps whose inputs are evaluated together, ahead of the integration, so that the
/// integration loop itself makes no calls (a call spills every live floating-point register).
const INPUT_BLOCK: usize = 16;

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

/// Integrate from (t0, x0) with `n_steps` RK4 steps of `dt`, calling the event hook after each.
/// Times are computed as t0 + i·dt, so they do not drift.
pub fn run<const N: usize, S: HybridSystem<N>>(
    sys: &mut S,
    x0: State<N>,
    t0: f64,
    dt: f64,
    n_steps: usize,
) -> (Outcome, State<N>) {
    let mut x = x0;
    let mut t = t0;
    let mut u = sys.input(t0);
    let mut done = 0;
    while done < n_steps {
        // The inputs of the next block of steps, at the stage times of `rk4_step`: t, t + h/2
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
            let mut x1 = rk4_system(sys, t, &x, t1 - t, [&u, &u_half[j], &u_end[j]]);
            if !x1.iter().all(|v| v.is_finite()) {
                return (Outcome::Diverged { t: t1 }, x);
            }
            let control = sys.after_step(t, &x, t1, &mut x1, &u_next[j]);
            x = x1;
            t = t1;
            u = u_next[j];
            if control == StepControl::Stop {
                return (Outcome::Stopped { t }, x);
            }
        }
        done += m;
    }
    (Outcome::Completed { t }, x)
}

/// [`super::rk4_step`] on a [`HybridSystem`] with the inputs at its stage times, written out
/// so that the four right-hand sides are inlined into the driver's loop (through a closure they
/// stay calls, with the state passed in memory). The same arithmetic, in the same order, as
/// `rk4_step`.
#[inline(always)]
fn rk4_system<const N: usize, S: HybridSystem<N>>(
    sys: &S,
    t: f64,
    x: &State<N>,
    dt: f64,
    [u1, u_half, u4]: [&S::Input; 3],
) -> State<N> {
    let h2 = 0.5 * dt;
    let k1 = sys.derivative(t, x, u1);
    let k2 = sys.derivative(t + h2, &(x + k1 * h2), u_half);
    let k3 = sys.derivative(t + h2, &(x + k2 * h2), u_half);
    // k1 + 2(k2 + k3) before the last stage, so that k1, k2, k3 are not all live through it.
    let k123 = k1 + (k2 + k3) * 2.0;
    let k4 = sys.derivative(t + dt, &(x + k3 * dt), u4);
    x + (k123 + k4) * (dt / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::rk4_step;

    /// ẋ = [x₁, −x₀ + u(t)], u(t) = sin 3t: a driven oscillator; counts the input evaluations.
    struct Driven {
        inputs: std::cell::Cell<usize>,
        stop_at: Option<f64>,
    }

    impl HybridSystem<2> for Driven {
        type Input = f64;
        fn input(&self, t: f64) -> f64 {
            self.inputs.set(self.inputs.get() + 1);
            (3.0 * t).sin()
        }
        fn derivative(&self, _t: f64, x: &State<2>, u: &f64) -> State<2> {
            State::<2>::new(x[1], -x[0] + u)
        }
        fn after_step(
            &mut self,
            _: f64,
            _: &State<2>,
            t1: f64,
            _: &mut State<2>,
            u1: &f64,
        ) -> StepControl {
            // The input handed over is the one at t1.
            assert_eq!(*u1, (3.0 * t1).sin());
            match self.stop_at {
                Some(ts) if t1 >= ts => StepControl::Stop,
                _ => StepControl::Continue,
            }
        }
    }

    fn driven() -> Driven {
        Driven {
            inputs: std::cell::Cell::new(0),
            stop_at: None,
        }
    }

    /// The driver's step is `rk4_step` on the same right-hand side, bit for bit, with the input
    /// evaluated at the stage times; and it evaluates the input once per distinct stage time.
    #[test]
    fn driver_matches_rk4_step_with_the_input_at_stage_times() {
        let (dt, n) = (0.013, 1000);
        let mut sys = driven();
        let x0 = State::<2>::new(1.0, 0.0);
        let (outcome, x_run) = run(&mut sys, x0, 0.5, dt, n);
        assert_eq!(
            outcome,
            Outcome::Completed {
                t: 0.5 + n as f64 * dt
            }
        );
        let f = |t: f64, x: &State<2>| State::<2>::new(x[1], -x[0] + (3.0 * t).sin());
        let mut x = x0;
        let mut t = 0.5;
        for i in 0..n {
            let t1 = 0.5 + (i + 1) as f64 * dt;
            x = rk4_step(f, t, &x, t1 - t);
            t = t1;
        }
        assert_eq!(x_run, x);
        // t0, then t + h/2 and t + h per step (t1 again only when t + h ≠ t1 in the last bit).
        let evals = sys.inputs.get();
        assert!(
            (2 * n + 1..=3 * n + 1).contains(&evals),
            "{evals} input evaluations"
        );
    }

    /// With the input, the global error still falls by 2⁴ when the step halves (ratio 16 ± 1.5).
    #[test]
    fn driven_integration_is_fourth_order() {
        // Exact solution of ẍ + x = sin 3t, x(0) = 1, ẋ(0) = 0: cos t + (3 sin t − sin 3t)/8.
        let exact = |t: f64| t.cos() + (3.0 * t.sin() - (3.0 * t).sin()) / 8.0;
        let err = |dt: f64| {
            let n = (10.0 / dt).round() as usize;
            let (_, x) = run(&mut driven(), State::<2>::new(1.0, 0.0), 0.0, dt, n);
            (x[0] - exact(10.0)).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.5, "ratio {ratio}");
    }

    /// A stop requested by the hook ends the run at that step, also inside an input block.
    #[test]
    fn stop_ends_the_run_at_the_step() {
        let mut sys = driven();
        sys.stop_at = Some(0.37);
        let (outcome, _) = run(&mut sys, State::<2>::new(1.0, 0.0), 0.0, 0.01, 100);
        match outcome {
            Outcome::Stopped { t } => assert!((t - 0.37).abs() < 1e-12, "stopped at {t}"),
            other => panic!("{other:?}"),
        }
    }
}
