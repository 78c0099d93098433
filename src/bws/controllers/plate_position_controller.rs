//! Plate-2 position controller of the winch, \[B\] §3.3 (A22–A28), `docs/model.md` §3.3: a slow,
//! integral-dominant PID keeps plate 2 at x_r,d = s0 by reeling rope in or out; a sliding mode
//! on the winch angle tracks the filtered reference.
//!
//! e_r = x_r,d − x_r (with an optional deadband d),
//! θ_d2 = −(2/k_r)(K_pX e_r + K_iX ∫e_r − K_dX ẋ_r) → 2nd-order filter → (θ_d2, θ̇_d2, θ̈_d2),
//! e_θ = θ_d2 − θ2, r2 = ė_θ + λ2 e_θ,
//! τ_m2 = J_m2 θ̈_d2 + J_m2 λ2 ė_θ + c_m2 θ̇2 + [(r/(j2η2)) F_r] + ρ2 sw(r2) + k_r2 r2.
//! \[B\]'s A25/A26 print λ2 ė_θ without J_m2 — a typo (taken literally the winch saturates 97 % of
//! the time at 5 kHz); it is corrected here in both bound modes. "Compensated": bracket included,
//! ρ2 = (r/(j2η2))(ΔF_rmax + f_vmax); "literal" (A26/A28): no bracket,
//! ρ2 = (r/(j2η2))(F_rmax + f_vmax).

use super::switching;
use crate::bws::config::{Bounds, ControlConfig, PositionControlConfig, Switching};
use crate::bws::filter::ReferenceFilter;
use crate::bws::plant::Plant;
use crate::core::Real;

/// The tuned gains of the plate-2 position loop (the configuration section
/// `bws.position_control`, but for its switch, shared by a batch, and the filter's cut-off, which
/// is the filter's), per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionGains<F: Real = f64> {
    /// K_pX, 1/m·rad… (the PID on e_r).
    pub k_p: F,
    /// K_iX.
    pub k_i: F,
    /// K_dX.
    pub k_d: F,
    /// Deadband d on e_r, m (0: none).
    pub deadband: F,
    /// λ2, 1/s.
    pub lambda: F,
    /// k_r2.
    pub k_r: F,
    /// Φ2.
    pub phi: F,
    /// F_rmax, N (literal ρ2).
    pub f_rmax: F,
    /// f_vmax, N.
    pub f_vmax: F,
}

/// Gains, model constants and the state of the plate-2 position loop; per lane for a batch
/// (bounds and switching function shared).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlatePositionController<F: Real = f64> {
    /// Plate-2 set point x_r,d = s0, m.
    pub setpoint: F,
    /// K_pX, K_iX, K_dX, the deadband, λ2, k_r2, Φ2, the bounds of ρ2.
    pub gains: PositionGains<F>,
    /// ΔF_rmax, N.
    pub delta_f_rmax: F,
    /// k_r = r/j2, m/rad.
    pub rope_ratio: F,
    /// r/(j2 η2), m/rad.
    pub winch_gain: F,
    /// J_m2, kg·m².
    pub j_m2: F,
    /// c_m2, N·m·s/rad.
    pub c_m2: F,
    /// Compensated or literal ρ2.
    pub bounds: Bounds,
    /// Switching function.
    pub switching: Switching,
    /// Reference filter of θ_d2.
    pub filter: ReferenceFilter<F>,
    /// ∫e_r, m·s.
    pub integral: F,
}

impl PlatePositionController {
    /// The loop of `gains` with the shared settings of `control` (ΔF_rmax, bounds, switching
    /// function) for the winch of `plant` (k_r, r/(j2η2), J_m2, c_m2), holding plate 2 at its
    /// just-taut position x_r0 = s0 + x_l0, at rest.
    pub fn new(gains: &PositionControlConfig, control: &ControlConfig, plant: &Plant) -> Self {
        PlatePositionController {
            setpoint: plant.x_r0,
            gains: PositionGains {
                k_p: gains.k_p,
                k_i: gains.k_i,
                k_d: gains.k_d,
                deadband: gains.deadband,
                lambda: gains.lambda,
                k_r: gains.k_r,
                phi: gains.phi,
                f_rmax: gains.f_rmax,
                f_vmax: gains.f_vmax,
            },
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

    /// Back to rest: integrator and reference filter cleared.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.filter.reset();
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
pub struct PlatePositionMeasurement<F: Real = f64> {
    /// Plate-2 position x_r, m.
    pub x_r: F,
    /// Plate-2 velocity ẋ_r, m/s.
    pub xd_r: F,
    /// Winch angle θ2, rad.
    pub theta2: F,
    /// Winch speed θ̇2, rad/s.
    pub theta2_d: F,
    /// Rope force F_r, N.
    pub f_r: F,
}

impl<F: Real> PlatePositionController<F> {
    /// ρ2, N·m.
    #[inline(always)]
    pub fn rho(&self) -> F {
        match self.bounds {
            Bounds::Compensated => self.winch_gain * (self.delta_f_rmax + self.gains.f_vmax),
            Bounds::Literal => self.winch_gain * (self.gains.f_rmax + self.gains.f_vmax), // (A28)
        }
    }

    /// One control tick of length `dt`: the commanded winch torque τ_m2, N·m.
    #[inline(always)]
    pub fn update(&mut self, dt: f64, m: &PlatePositionMeasurement<F>) -> F {
        let zero = F::splat(0.0);
        let e_r = self.setpoint - m.x_r; // (A22) e_r = x_r,d − x_r
        let d = self.gains.deadband;
        let banded = F::select(e_r.abs().lt(d), zero, e_r - d * e_r.signum());
        let e_r = F::select(d.gt(zero), banded, e_r);
        self.integral += e_r * dt;
        // θ_d2 = −(2/k_r)(K_pX e_r + K_iX ∫e_r − K_dX ẋ_r): positive e_r pays rope out.
        let theta_d = -(F::splat(2.0) / self.rope_ratio)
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

crate::lane_fields!(PositionGains {
    lanes: [k_p, k_i, k_d, deadband, lambda, k_r, phi, f_rmax, f_vmax],
});
crate::lane_fields!(PlatePositionController {
    lanes: [
        setpoint,
        gains,
        delta_f_rmax,
        rope_ratio,
        winch_gain,
        j_m2,
        c_m2
    ],
    state: [filter, integral],
    shared: [bounds, switching],
});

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
