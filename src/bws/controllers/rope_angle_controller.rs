//! Rope-angle sliding-mode controller of the gantry, \[B\] (A1–A8), `docs/model.md` §3.1: the gantry
//! follows the patient so that the rope stays vertical.
//!
//! e_x = x_p − x, r3 = ė_x + λ3 e_x,
//! τ_m3 = ε ẍ_p + λ3 ε ė_x + (c_m3/R) ẋ + ρ3 sw(r3) + k_r3 r3,
//! ρ3 = |φ (F_r + ΔF_rmax) sin θ_x| + |φ f_hmax|, φ = R.

use super::switching;
use crate::bws::config::{ControlConfig, RopeAngleConfig, Switching};
use crate::bws::plant::Plant;
use crate::core::Real;

/// The tuned gains of the rope-angle loop (the configuration section `bws.rope_angle`), per lane.
#[derive(Debug, Clone, Copy)]
pub struct RopeAngleGains<F: Real = f64> {
    /// λ3, 1/s.
    pub lambda: F,
    /// k_r3.
    pub k_r: F,
    /// f_hmax, N.
    pub f_hmax: F,
    /// Φ3.
    pub phi: F,
    /// The ε ẍ_p feed-forward on.
    pub feedforward: F::Mask,
}

/// Gains and model constants of the rope-angle loop; per lane for a batch (the switching
/// function is shared).
#[derive(Debug, Clone, Copy)]
pub struct RopeAngleController<F: Real = f64> {
    /// λ3, k_r3, Φ3, f_hmax and the ε ẍ_p feed-forward switch.
    pub gains: RopeAngleGains<F>,
    /// ΔF_rmax, N.
    pub delta_f_rmax: F,
    /// ε = J_m3/R + M R, kg·m.
    pub epsilon: F,
    /// R (= φ), m.
    pub radius: F,
    /// c_m3, N·m·s/rad.
    pub c_m3: F,
    /// Switching function.
    pub switching: Switching,
}

impl RopeAngleController {
    /// The loop of `gains` with the shared settings of `control` (ΔF_rmax, switching function)
    /// for the gantry of `plant` (ε, R, c_m3).
    pub fn new(gains: &RopeAngleConfig, control: &ControlConfig, plant: &Plant) -> Self {
        RopeAngleController {
            gains: RopeAngleGains {
                lambda: gains.lambda,
                k_r: gains.k_r,
                f_hmax: gains.f_hmax,
                phi: gains.phi,
                feedforward: gains.feedforward,
            },
            delta_f_rmax: control.delta_f_rmax,
            epsilon: plant.epsilon,
            radius: plant.radius,
            c_m3: plant.c_m3,
            switching: control.switching,
        }
    }
}

impl Default for RopeAngleController {
    /// The loop of the default configuration on the default plant.
    fn default() -> Self {
        let c = crate::bws::BwsConfig::default();
        RopeAngleController::new(&c.rope_angle, &c.control, &Plant::default())
    }
}

/// What the rope-angle loop measures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RopeAngleMeasurement<F: Real = f64> {
    /// Patient position, velocity, acceleration along x.
    pub x_p: F,
    /// ẋ_p, m/s.
    pub xd_p: F,
    /// ẍ_p, m/s².
    pub xdd_p: F,
    /// Gantry position x, m.
    pub x: F,
    /// Gantry velocity ẋ, m/s.
    pub xd: F,
    /// Rope force F_r, N.
    pub f_r: F,
    /// sin θ_x.
    pub sin_theta: F,
}

impl<F: Real> RopeAngleController<F> {
    /// The loop has no internal state.
    pub fn reset(&mut self) {}

    /// The commanded gantry torque τ_m3, N·m (before saturation).
    #[inline(always)]
    pub fn update(&mut self, _dt: f64, m: &RopeAngleMeasurement<F>) -> F {
        let e = m.x_p - m.x; // (A1) e_x
        let ed = m.xd_p - m.xd;
        let r3 = ed + self.gains.lambda * e; // (A2) r3 = ė_x + λ3 e_x
        let rho = (self.radius * (m.f_r + self.delta_f_rmax) * m.sin_theta).abs()
            + (self.radius * self.gains.f_hmax).abs(); // (A8) ρ3
        let ff = F::select(
            self.gains.feedforward,
            self.epsilon * m.xdd_p,
            F::splat(0.0),
        );
        // (A7) τ_m3 = ε ẍ_p + λ3 ε ė_x + (c_m3/R) ẋ + ρ3 sw(r3) + k_r3 r3
        ff + self.gains.lambda * self.epsilon * ed
            + (self.c_m3 / self.radius) * m.xd
            + rho * switching(self.switching, r3, self.gains.phi)
            + self.gains.k_r * r3
    }
}

crate::lane_fields!(RopeAngleGains {
    lanes: [lambda, k_r, f_hmax, phi, feedforward],
});
crate::lane_fields!(RopeAngleController {
    lanes: [gains, delta_f_rmax, epsilon, radius, c_m3],
    shared: [switching],
});

#[cfg(test)]
mod tests {
    use super::*;

    /// With the gantry on the patient and moving with it, only the feed-forward ε ẍ_p and the
    /// damping compensation (c_m3/R) ẋ remain (to 1e-12 N·m).
    #[test]
    fn tracking_leaves_only_feed_forward() {
        let mut c = RopeAngleController::default();
        let m = RopeAngleMeasurement {
            x_p: 1.0,
            xd_p: 0.7,
            xdd_p: 2.0,
            x: 1.0,
            xd: 0.7,
            f_r: 600.0,
            sin_theta: 0.0,
        };
        let tau = c.update(2e-4, &m);
        assert!(
            (tau - (c.epsilon * 2.0 + 0.05 * 0.7)).abs() < 1e-12,
            "τ {tau}"
        );
        c.gains.feedforward = false;
        let tau = c.update(2e-4, &m);
        assert!((tau - 0.05 * 0.7).abs() < 1e-12);
    }

    /// The patient ahead of the gantry (e_x > 0) drives the gantry forward.
    #[test]
    fn patient_ahead_pulls_the_gantry_forward() {
        let mut c = RopeAngleController::default();
        let tau = c.update(
            2e-4,
            &RopeAngleMeasurement {
                x_p: 0.01,
                f_r: 600.0,
                sin_theta: 0.01,
                ..Default::default()
            },
        );
        assert!(tau > 0.0);
    }
}
