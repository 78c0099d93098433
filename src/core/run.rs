//! The fixed-step driver with events between steps.

use super::rk4::{rk4_step, State};

/// What the event hook asks of the driver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepControl {
    /// Go on.
    Continue,
    /// Stop here (a halting safety event, a finished scenario).
    Stop,
}

/// A system of ODEs with discrete state that changes only between steps.
pub trait HybridSystem<const N: usize> {
    /// ẋ = f(t, x) with the discrete state held.
    fn derivative(&self, t: f64, x: &State<N>) -> State<N>;

    /// Called after every step from (t0, x0) to (t1, x1); may change the discrete state and `x1`
    /// (e.g. clamp a stuck body).
    fn after_step(&mut self, t0: f64, x0: &State<N>, t1: f64, x1: &mut State<N>) -> StepControl;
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
    for i in 0..n_steps {
        let t1 = t0 + (i + 1) as f64 * dt;
        let mut x1 = rk4_step(|t, x| sys.derivative(t, x), t, &x, t1 - t);
        if !x1.iter().all(|v| v.is_finite()) {
            return (Outcome::Diverged { t: t1 }, x);
        }
        let control = sys.after_step(t, &x, t1, &mut x1);
        x = x1;
        t = t1;
        if control == StepControl::Stop {
            return (Outcome::Stopped { t }, x);
        }
    }
    (Outcome::Completed { t }, x)
}
