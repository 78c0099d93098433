//! What the fixed-step driver ([`super::stream`]) integrates: a [`LaneSystem`] of lanes in
//! lockstep, each lane at its own time t_lane0 + i·dt, and one RK4 step of it ([`rk4`]); how a
//! run ended ([`Outcome`]).

use super::real::Real;

/// A lane-generic state: component `i` of every lane.
pub type LaneState<F, const N: usize> = [F; N];

/// A system of ODEs per lane with discrete state that changes only between steps, driven by an
/// exogenous input that is a pure function of time (shared by the lanes or per lane).
pub trait LaneSystem<F: Real, const N: usize> {
    /// The exogenous input at one instant (`()` for an autonomous system).
    type Input: Copy;

    /// The input at each lane's time `t`, a pure function of time: the driver evaluates it
    /// ahead, for a block of steps at a time, once per distinct stage time (t, t + h/2, t + h).
    fn input(&self, t: F) -> Self::Input;

    /// ẋ = f(t, x, u) per lane at each lane's time `t`, with the discrete state held.
    fn derivative(&self, t: F, x: &LaneState<F, N>, u: &Self::Input) -> LaneState<F, N>;

    /// Called after every step from (t0, x0) to (t1, x1) of the lanes in `active` (each lane at
    /// its own times), with the input `u1` at t1; may change the discrete state and `x1` of
    /// those lanes (never of the others). Returns the lanes that stop at t1 (a halting safety
    /// event, a finished run): a subset of `active`.
    fn after_step(
        &mut self,
        t0: F,
        x0: &LaneState<F, N>,
        t1: F,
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

/// One classical RK4 step on a [`LaneSystem`] with the inputs at its stage times, into `y`,
/// written out so that the four right-hand sides are inlined into the driver's loop. The same
/// arithmetic, in the same order, as [`super::rk4_step`], per lane.
#[inline(always)]
pub(super) fn rk4<F: Real, const N: usize, S: LaneSystem<F, N>>(
    sys: &S,
    t: F,
    x: &LaneState<F, N>,
    dt: F,
    [u1, u_half, u4]: [&S::Input; 3],
    y: &mut LaneState<F, N>,
) {
    let h2 = dt * 0.5;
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
