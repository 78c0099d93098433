//! The critically damped 2nd-order reference filter of `docs/model.md` §3, used for Δs_d (§3.2,
//! ω = 1000 rad/s) and θ_d2 (§3.3, ω = 80 rad/s): it supplies the reference and its first two
//! derivatives to the sliding-mode laws.
//!
//! Stepped once per control tick from rest by semi-implicit Euler:
//! a = ω²(u − y) − 2ωv,  v ← v + T_c a,  y ← y + T_c v.

use crate::core::Real;

/// A critically damped 2nd-order filter: state (y, v), last output a; per lane for a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceFilter<F: Real = f64> {
    /// Natural frequency ω, rad/s.
    pub omega: F,
    /// Output y.
    pub y: F,
    /// Output ẏ.
    pub v: F,
    /// Output ÿ of the last step.
    pub a: F,
}

impl Default for ReferenceFilter {
    fn default() -> Self {
        Self::new(0.0)
    }
}

impl ReferenceFilter {
    /// A filter at rest at zero.
    pub fn new(omega: f64) -> Self {
        ReferenceFilter {
            omega,
            y: 0.0,
            v: 0.0,
            a: 0.0,
        }
    }

    /// Back to rest at zero.
    pub fn reset(&mut self) {
        *self = Self::new(self.omega);
    }
}

impl<F: Real> ReferenceFilter<F> {
    /// One step of length `dt` toward the input `u`; returns (y, ẏ, ÿ).
    #[inline(always)]
    pub fn update(&mut self, dt: f64, u: F) -> (F, F, F) {
        let w = self.omega;
        self.a = w * w * (u - self.y) - w * 2.0 * self.v; // docs/model.md §3: a = ω²(u − y) − 2ωv
        self.v += self.a * dt; // v ← v + T_c a
        self.y += self.v * dt; // y ← y + T_c v
        (self.y, self.v, self.a)
    }
}

crate::lane_fields!(ReferenceFilter {
    lanes: [omega],
    state: [y, v, a],
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_response_converges_without_overshoot_beyond_discretisation() {
        // ω T_c = 0.2: the discrete filter reaches the step to 1e-9 within 0.05 s and overshoots
        // by less than 1 %.
        let mut f = ReferenceFilter::new(1000.0);
        let mut peak: f64 = 0.0;
        for _ in 0..250 {
            let (y, _, _) = f.update(2e-4, 1.0);
            peak = peak.max(y);
        }
        assert!((f.y - 1.0).abs() < 1e-9, "y {}", f.y);
        assert!(peak < 1.01, "peak {peak}");
    }
}
