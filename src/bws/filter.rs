//! The critically damped 2nd-order reference filter of `docs/model.md` §3, used for Δs_d (§3.2,
//! ω = 1000 rad/s) and θ_d2 (§3.3, ω = 80 rad/s): it supplies the reference and its first two
//! derivatives to the sliding-mode laws.
//!
//! Stepped once per control tick from rest by semi-implicit Euler:
//! a = ω²(u − y) − 2ωv,  v ← v + T_c a,  y ← y + T_c v.

/// A critically damped 2nd-order filter: state (y, v), last output a.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReferenceFilter {
    /// Natural frequency ω, rad/s.
    pub omega: f64,
    /// Output y.
    pub y: f64,
    /// Output ẏ.
    pub v: f64,
    /// Output ÿ of the last step.
    pub a: f64,
}

impl ReferenceFilter {
    /// A filter at rest at zero.
    pub fn new(omega: f64) -> Self {
        ReferenceFilter {
            omega,
            ..Default::default()
        }
    }

    /// Back to rest at zero.
    pub fn reset(&mut self) {
        *self = Self::new(self.omega);
    }

    /// One step of length `dt` toward the input `u`; returns (y, ẏ, ÿ).
    #[inline]
    pub fn update(&mut self, dt: f64, u: f64) -> (f64, f64, f64) {
        let w = self.omega;
        self.a = w * w * (u - self.y) - 2.0 * w * self.v; // docs/model.md §3: a = ω²(u − y) − 2ωv
        self.v += dt * self.a; // v ← v + T_c a
        self.y += dt * self.v; // y ← y + T_c v
        (self.y, self.v, self.a)
    }
}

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
