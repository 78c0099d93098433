//! The three sliding-mode controllers of \[B\] (`docs/model.md` §3), each a small `Copy` value type with
//! `Default`, `reset()` and `update(dt, measurements) -> torque`. They run at their own sample rate
//! (zero-order hold); the drive limits are the plant's and are applied by the simulation.

pub mod plate_position_controller;
pub mod rope_angle_controller;
pub mod rope_force_controller;

pub use plate_position_controller::{PlatePositionController, PlatePositionMeasurement};
pub use rope_angle_controller::{RopeAngleController, RopeAngleMeasurement};
pub use rope_force_controller::{RopeForceController, RopeForceMeasurement};

use super::config::Switching;
use crate::core::Real;

/// The switching function sw(r): sgn(r) or the boundary layer sat(r/Φ) (`docs/model.md` §3), per
/// lane (the mode is shared by a batch).
#[inline(always)]
pub fn switching<F: Real>(mode: Switching, r: F, phi: F) -> F {
    match mode {
        Switching::Sign => {
            let zero = F::splat(0.0);
            F::select(
                r.gt(zero),
                F::splat(1.0),
                F::select(r.lt(zero), F::splat(-1.0), zero),
            )
        }
        Switching::BoundaryLayer => (r / phi).clamp(F::splat(-1.0), F::splat(1.0)),
    }
}
