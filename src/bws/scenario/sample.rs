//! The patient's motion at one instant, for one run ([`PatientSample`]) or each lane of a
//! batch ([`PatientLanes`]), and the step limit of a run ([`MAX_STEPS`]).

use crate::core::Real;

/// The patient's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatientSample {
    /// x_p, m.
    pub x: f64,
    /// ẋ_p, m/s.
    pub xd: f64,
    /// ẍ_p, m/s².
    pub xdd: f64,
    /// z_p, m.
    pub z: f64,
    /// ż_p, m/s.
    pub zd: f64,
}

/// The patient's motion at one instant in each lane of a batch: what the rope-angle law and
/// the recorded series read of a [`PatientSample`].
#[derive(Debug, Clone, Copy)]
pub struct PatientLanes<F: Real> {
    /// x_p, m.
    pub x: F,
    /// ẋ_p, m/s.
    pub xd: F,
    /// ẍ_p, m/s².
    pub xdd: F,
    /// z_p, m.
    pub z: F,
}

impl<F: Real> PatientLanes<F> {
    /// `p` in every lane.
    #[inline(always)]
    pub fn splat(p: &PatientSample) -> Self {
        PatientLanes {
            x: F::splat(p.x),
            xd: F::splat(p.xd),
            xdd: F::splat(p.xdd),
            z: F::splat(p.z),
        }
    }

    /// `p` in lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, p: &PatientSample) {
        self.x.set_lane(i, p.x);
        self.xd.set_lane(i, p.xd);
        self.xdd.set_lane(i, p.xdd);
        self.z.set_lane(i, p.z);
    }
}

/// The most plant steps one run may take (the configuration's limit for the other scenarios).
pub const MAX_STEPS: f64 = 1e8;
