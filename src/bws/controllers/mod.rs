//! The three sliding-mode controllers of [B] (`docs/model.md` §3), each a small `Copy` value type with
//! `Default`, `reset()` and `update(dt, measurements) -> torque`. They run at their own sample rate
//! (zero-order hold); the drive limits are the plant's and are applied by the simulation.

pub mod plate_position_controller;
pub mod rope_angle_controller;
pub mod rope_force_controller;

pub use plate_position_controller::{PlatePositionController, PlatePositionMeasurement};
pub use rope_angle_controller::{RopeAngleController, RopeAngleMeasurement};
pub use rope_force_controller::{RopeForceController, RopeForceMeasurement};

use super::config::Switching;

/// The switching function sw(r): sgn(r) or the boundary layer sat(r/Φ) (`docs/model.md` §3).
#[inline]
pub fn switching(mode: Switching, r: f64, phi: f64) -> f64 {
    match mode {
        Switching::Sign => {
            if r > 0.0 {
                1.0
            } else if r < 0.0 {
                -1.0
            } else {
                0.0
            }
        }
        Switching::BoundaryLayer => (r / phi).clamp(-1.0, 1.0),
    }
}
