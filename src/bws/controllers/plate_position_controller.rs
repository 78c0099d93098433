//! Plate-2 position controller of the winch, [B] §3.3 (A22–A28), `docs/model.md` §3.3: a slow,
//! integral-dominant PID keeps plate 2 at x_r,d = s0 by reeling rope in or out; a sliding mode
//! on the winch angle tracks the filtered reference.
//!
//! e_r = x_r,d − x_r (with an optional deadband d),
//! θ_d2 = −(2/k_r)(K_pX e_r + K_iX ∫e_r − K_dX ẋ_r) → 2nd-order filter → (θ_d2, θ̇_d2, θ̈_d2),
//! e_θ = θ_d2 − θ2, r2 = ė_θ + λ2 e_θ,
//! τ_m2 = J_m2 θ̈_d2 + J_m2 λ2 ė_θ + c_m2 θ̇2 + [(r/(j2η2)) F_r] + ρ2 sw(r2) + k_r2 r2.
//! [B]'s A25/A26 print λ2 ė_θ without J_m2 — a typo (taken literally the winch saturates 97 % of
//! the time at 5 kHz); it is corrected here in both bound modes. "Compensated": bracket included,
//! ρ2 = (r/(j2η2))(ΔF_rmax + f_vmax); "literal" (A26/A28): no bracket,
//! ρ2 = (r/(j2η2))(F_rmax + f_vmax).

use super::switching;
use crate::bws::config::{Bounds, ControlConfig, PositionControlConfig, Switching};
use crate::bws::filter::ReferenceFilter;
use crate::bws::plant::Plant;

/// Gains, model constants and the state of the plate-2 position loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatePositionController {
    /// Plate-2 set point x_r,d = s0, m.
    pub setpoint: f64,
    /// K_pX, K_iX, K_dX, the deadband, λ2, k_r2, Φ2, the bounds of ρ2, the filter cut-off
    /// (the configuration section `bws.position_control`).
    pub gains: PositionControlConfig,
    /// ΔF_rmax, N.
    pub delta_f_rmax: f64,
    /// k_r = r/j2, m/rad.
    pub rope_ratio: f64,
    /// r/(j2 η2), m/rad.
    pub winch_gain: f64,
    /// J_m2, kg·m².
    pub j_m2: f64,
    /// c_m2, N·m·s/rad.
    pub c_m2: f64,
    /// Compensated or literal ρ2.
    pub bounds: Bounds,
    /// Switching function.
    pub switching: Switching,
    /// Reference filter of θ_d2.
    pub filter: ReferenceFilter,
    /// ∫e_r, m·s.
    pub integral: f64,
}

impl PlatePositionController {
    /// The loop of `gains` with the shared settings of `control` (ΔF_rmax, bounds, switching
    /// function) for the winch of `plant` (k_r, r/(j2η2), J_m2, c_m2), holding plate 2 at its
    /// just-taut position x_r0 = s0 + x_l0, at rest.
    pub fn new(gains: &PositionControlConfig, control: &ControlConfig, plant: &Plant) -> Self {
        PlatePositionController {
            setpoint: plant.x_r0,
            gains: *gains,
            delta_f_rmax: control.delta_f_rmax,
            rope_ratio: plant.k_r,
            winch_gain: plant.winch_gain,
            j_m2: plant.j_m2,
            c_m2: plant.c_m2,
            bounds: control.bounds,
            switching: control.switching,
            filter: ReferenceFilter::new(gains.filter_omega),
            integral: 0.0,
        }
    }
}

impl Default for PlatePositionController {
    /// The loop of the default configuration on the default plant, at rest.
    fn default() -> Self {
        let c = crate::bws::BwsConfig::default();
        PlatePositionController::new(&c.position_control, &c.control, &Plant::default())
    }
}

/// What the position loop measures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlatePositionMeasurement {
    /// Plate-2 position x_r, m.
    pub x_r: f64,
    /// Plate-2 velocity ẋ_r, m/s.
    pub xd_r: f64,
    /// Winch angle θ2, rad.
    pub theta2: f64,
    /// Winch speed θ̇2, rad/s.
    pub theta2_d: f64,
    /// Rope force F_r, N.
    pub f_r: f64,
}

impl PlatePositionController {
    /// Back to rest: integrator and reference filter cleared.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.filter.reset();
    }

    /// ρ2, N·m.
    #[inline]
    pub fn rho(&self) -> f64 {
        match self.bounds {
            Bounds::Compensated => self.winch_gain * (self.delta_f_rmax + self.gains.f_vmax),
            Bounds::Literal => self.winch_gain * (self.gains.f_rmax + self.gains.f_vmax), // (A28)
        }
    }

    /// One control tick of length `dt`: the commanded winch torque τ_m2, N·m.
    #[inline]
    pub fn update(&mut self, dt: f64, m: &PlatePositionMeasurement) -> f64 {
        let mut e_r = self.setpoint - m.x_r; // (A22) e_r = x_r,d − x_r
        if self.gains.deadband > 0.0 {
            e_r = if e_r.abs() < self.gains.deadband {
                0.0
            } else {
                e_r - self.gains.deadband * e_r.signum()
            };
        }
        self.integral += e_r * dt;
        // θ_d2 = −(2/k_r)(K_pX e_r + K_iX ∫e_r − K_dX ẋ_r): positive e_r pays rope out.
        let theta_d = -(2.0 / self.rope_ratio)
            * (self.gains.k_p * e_r + self.gains.k_i * self.integral - self.gains.k_d * m.xd_r);
        let (th_d, thd_d, thdd_d) = self.filter.update(dt, theta_d);
        let e = th_d - m.theta2; // e_θ
        let ed = thd_d - m.theta2_d;
        let r2 = ed + self.gains.lambda * e; // r2 = ė_θ + λ2 e_θ
                                             // (A25) with J_m2 restored on λ2 ė_θ (typo in [B]).
        let mut tau =
            self.j_m2 * thdd_d + self.j_m2 * self.gains.lambda * ed + self.c_m2 * m.theta2_d;
        if self.bounds == Bounds::Compensated {
            tau += self.winch_gain * m.f_r; // [(r/(j2η2)) F_r]
        }
        tau + self.rho() * switching(self.switching, r2, self.gains.phi) + self.gains.k_r * r2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plate 2 displaced toward +x (e_r < 0) → θ_d2 grows: the winch reels in; the deadband
    /// zeroes errors below d and removes d from larger ones.
    #[test]
    fn sign_convention_and_deadband() {
        let mut c = PlatePositionController::default();
        let m = PlatePositionMeasurement {
            x_r: 0.26,
            f_r: 600.0,
            ..Default::default()
        };
        for _ in 0..100 {
            c.update(2e-4, &m);
        }
        assert!(
            c.filter.y > 0.0,
            "θ_d2 {} must be > 0 (reel in)",
            c.filter.y
        );
        let mut d = PlatePositionController::default();
        d.gains.deadband = 0.002;
        d.update(
            1e-3,
            &PlatePositionMeasurement {
                x_r: 0.201,
                ..Default::default()
            },
        );
        assert_eq!(d.integral, 0.0);
        d.update(
            1e-3,
            &PlatePositionMeasurement {
                x_r: 0.205,
                ..Default::default()
            },
        );
        assert!(
            (d.integral - (-0.003 * 1e-3)).abs() < 1e-15,
            "{}",
            d.integral
        );
    }

    /// Holding θ2 on the filtered reference with F_r = 600 N, the compensated law gives the static
    /// winch torque of (10): τ_m2 = (r/(j2η2)) F_r = 2.0 N·m (to 1e-9).
    #[test]
    fn static_torque_with_feed_forward() {
        let mut c = PlatePositionController::default();
        c.gains.k_i = 0.0;
        let tau = c.update(
            2e-4,
            &PlatePositionMeasurement {
                x_r: 0.2,
                f_r: 600.0,
                ..Default::default()
            },
        );
        assert!((tau - 2.0).abs() < 1e-9, "τ {tau}");
        assert!((c.rho() - 0.1).abs() < 1e-12);
    }
}
