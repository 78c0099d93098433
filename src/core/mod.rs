//! The shared simulation core: fixed-step RK4 over a fixed-size state, with discrete events
//! (phase crossings, cycle ends, controller ticks) handled between steps, for one configuration
//! or a batch of them in SIMD lanes.
//!
//! Both systems are written once as a [`LaneSystem`] over a lane type [`Real`] (`f64`: one
//! configuration, the scalar run; [`Lanes<N>`]: N configurations in lockstep, [`lanes`],
//! [`real`]; run at a width by [`dispatch()`]): a
//! continuous right-hand side that reads piecewise-constant discrete state (weights, Ω, held
//! controller torques), and an [`LaneSystem::after_step`] hook that updates that discrete state
//! between steps, lane by lane where an event is per lane. The driver [`stream_lanes`] detects a
//! non-finite state per lane and reports that lane's divergence instead of propagating NaN;
//! the other lanes go on.

pub mod batch;
pub mod cap;
pub mod dispatch;
pub mod exp;
mod fields;
mod interp;
pub mod lanes;
pub mod memory;
pub mod real;
mod rk4;
mod run;
pub mod sincos;
mod sincos_table;
mod splice;
pub mod stream;

pub use dispatch::{dispatch, lane_width, lockstep_order, width_for, LaneKernel, LANE_WIDTHS};
pub use interp::{hermite, hermite_lanes};
pub use lanes::{LaneMask, Lanes};
pub use real::{max_f64, min_f64, Mask, Real};

pub use batch::{run_batch, BatchModel};
pub use rk4::{rk4_step, State};
pub use run::{LaneState, LaneSystem, Outcome};
pub use splice::{Gather, Keep, LaneSplice};
pub use stream::{stream_lanes, LaneModel, Start};

/// A uniform value in [0, 1) from a small deterministic generator (SplitMix64): the inputs of
/// the elementary functions' tests.
#[cfg(test)]
pub(crate) fn test_uniform(s: &mut u64) -> f64 {
    *s = s.wrapping_add(0x9e3779b97f4a7c15);
    let mut z = *s;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d049bb133111eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

/// The time at which a linear interpolant between (t0, v0) and (t1, v1) reaches `level`.
#[inline]
pub fn crossing_time(t0: f64, t1: f64, v0: f64, v1: f64, level: f64) -> f64 {
    if v1 == v0 {
        t1
    } else {
        t0 + (t1 - t0) * (level - v0) / (v1 - v0)
    }
}

/// If a monotonically increasing `x` crossed a multiple of `spacing` in (x0, x1], the index of the
/// last multiple crossed.
#[inline]
pub fn multiple_crossed(x0: f64, x1: f64, spacing: f64) -> Option<i64> {
    let k1 = (x1 / spacing).floor();
    let k0 = (x0 / spacing).floor();
    (k1 > k0).then_some(k1 as i64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossings() {
        assert_eq!(crossing_time(0.0, 1.0, 0.0, 2.0, 1.0), 0.5);
        assert_eq!(multiple_crossed(0.9, 1.1, 1.0), Some(1));
        assert_eq!(multiple_crossed(0.1, 0.9, 1.0), None);
        assert_eq!(multiple_crossed(0.9, 2.1, 1.0), Some(2));
    }
}
