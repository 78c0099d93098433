//! Rope-force controller, \[B\] §3.2 (A14–A21), `docs/model.md` §3.2: an outer PID on the rope force
//! gives the desired spring force F_sd; an inner sliding mode on the spring deformation Δs drives
//! the electric cylinder (plate 1).
//!
//! F_r,d = F_d / cos θ_x (B14), e_F = F_r,d − F_r,
//! F_sd = F_r,d + K_pF e_F + K_iF ∫e_F + K_dF ė_F  (integral term clamped, ė_F low-passed),
//! Δs_d = F_sd / K_s1 → 2nd-order filter → (Δs_d, Δṡ_d, Δs̈_d),
//! e_s = Δs_d − Δs, r1 = ė_s + λ1 e_s,
//! τ_m1 = σΔs̈_d + λ1σΔṡ_d + λ1σ(ẋ_r − ẋ_l) − 2σF_r/m_r + c_m1βẋ_l + [(2σ/m_r + 2α) F_s]
//!        + ρ1 sw(r1) + k_r1 r1.
//! "Compensated" bounds include the bracket with F_s = K_s1 Δs (measured) and
//! ρ1 = (2σ/m_r + 2α)·u·|K_s1 Δs| + σ f_rmax/m_r + α f_lmax; "literal" (A21) omits the bracket and
//! uses ρ1 = (2σ/m_r + 2α) F_smax + σ f_rmax/m_r + α f_lmax.

use super::switching;
use crate::bws::config::{Bounds, ControlConfig, RopeForceConfig, Switching};
use crate::bws::filter::ReferenceFilter;
use crate::bws::plant::Plant;
use crate::core::{Mask, Real};

/// The tuned gains of the force loop (the configuration section `bws.rope_force`, but for the
/// filter's cut-off, which is the filter's), per lane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeForceGains<F: Real = f64> {
    /// K_pF.
    pub k_p: F,
    /// K_iF, 1/s.
    pub k_i: F,
    /// K_dF, s.
    pub k_d: F,
    /// Bound of K_iF ∫e_F, N.
    pub integral_limit: F,
    /// Cut-off of the low-passed ė_F, rad/s.
    pub derivative_cutoff: F,
    /// λ1, 1/s.
    pub lambda: F,
    /// k_r1.
    pub k_r: F,
    /// Φ1.
    pub phi: F,
    /// F_smax, N (literal ρ1).
    pub f_smax: F,
    /// f_rmax, N.
    pub f_rmax: F,
    /// f_lmax, N.
    pub f_lmax: F,
    /// u, the relative spring uncertainty of the compensated ρ1.
    pub spring_uncertainty: F,
}

/// Gains, model constants and the state of the force loop; per lane for a batch (bounds and
/// switching function shared).
#[derive(Debug, Clone, Copy)]
pub struct RopeForceController<F: Real = f64> {
    /// K_pF, K_iF, K_dF, λ1, k_r1, Φ1, the bounds of ρ1 and the derivative cut-off.
    pub gains: RopeForceGains<F>,
    /// K_s1, N/m.
    pub k_s1: F,
    /// σ, kg·m.
    pub sigma: F,
    /// α, m/rad.
    pub alpha: F,
    /// β, rad/m.
    pub beta: F,
    /// m_r, kg.
    pub m_r: F,
    /// c_m1, N·m·s/rad.
    pub c_m1: F,
    /// Compensated or literal ρ1.
    pub bounds: Bounds,
    /// Switching function.
    pub switching: Switching,
    /// Reference filter of Δs_d.
    pub filter: ReferenceFilter<F>,
    /// ∫e_F, N·s.
    pub integral: F,
    /// Low-passed ė_F, N/s.
    pub derivative: F,
    /// e_F of the previous tick (meaningful where `started`).
    pub last_error: F,
    /// A tick has run (there is a previous e_F).
    pub started: F::Mask,
}

impl RopeForceController {
    /// The loop of `gains` with the shared settings of `control` (bounds, switching function)
    /// for the series-elastic unit of `plant` (K_s1, σ, α, β, m_r, c_m1), at rest.
    pub fn new(gains: &RopeForceConfig, control: &ControlConfig, plant: &Plant) -> Self {
        RopeForceController {
            gains: RopeForceGains {
                k_p: gains.k_p,
                k_i: gains.k_i,
                k_d: gains.k_d,
                integral_limit: gains.integral_limit,
                derivative_cutoff: gains.derivative_cutoff,
                lambda: gains.lambda,
                k_r: gains.k_r,
                phi: gains.phi,
                f_smax: gains.f_smax,
                f_rmax: gains.f_rmax,
                f_lmax: gains.f_lmax,
                spring_uncertainty: gains.spring_uncertainty,
            },
            k_s1: plant.k_s1,
            sigma: plant.sigma,
            alpha: plant.alpha,
            beta: plant.beta,
            m_r: plant.m_r,
            c_m1: plant.c_m1,
            bounds: control.bounds,
            switching: control.switching,
            filter: ReferenceFilter::new(gains.filter_omega),
            integral: 0.0,
            derivative: 0.0,
            last_error: 0.0,
            started: false,
        }
    }

    /// Back to rest: integrator, derivative and reference filter cleared.
    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.derivative = 0.0;
        self.last_error = 0.0;
        self.started = false;
        self.filter.reset();
    }
}

impl Default for RopeForceController {
    /// The loop of the default configuration on the default plant, at rest.
    fn default() -> Self {
        let c = crate::bws::BwsConfig::default();
        RopeForceController::new(&c.rope_force, &c.control, &Plant::default())
    }
}

/// What the force loop measures.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RopeForceMeasurement<F: Real = f64> {
    /// Desired vertical force F_d (after the safety clamp), N.
    pub f_d: F,
    /// cos θ_x.
    pub cos_theta: F,
    /// Rope force F_r, N.
    pub f_r: F,
    /// Spring compression Δs, m.
    pub ds: F,
    /// Plate-1 velocity ẋ_l, m/s.
    pub xd_l: F,
    /// Plate-2 velocity ẋ_r, m/s.
    pub xd_r: F,
}

impl<F: Real> RopeForceController<F> {
    /// The coefficient (2σ/m_r + 2α) of F_s in (A17).
    #[inline(always)]
    fn spring_coefficient(&self) -> F {
        self.sigma * 2.0 / self.m_r + self.alpha * 2.0
    }

    /// ρ1 for the measured spring compression `ds`, N·m.
    #[inline(always)]
    pub fn rho(&self, ds: F) -> F {
        let friction = self.sigma * self.gains.f_rmax / self.m_r + self.alpha * self.gains.f_lmax;
        match self.bounds {
            Bounds::Compensated => {
                self.spring_coefficient() * self.gains.spring_uncertainty * (self.k_s1 * ds).abs()
                    + friction
            }
            Bounds::Literal => self.spring_coefficient() * self.gains.f_smax + friction, // (A21)
        }
    }

    /// One control tick of length `dt`: the commanded cylinder torque τ_m1, N·m.
    #[inline(always)]
    pub fn update(&mut self, dt: f64, m: &RopeForceMeasurement<F>) -> F {
        let zero = F::splat(0.0);
        // Outer PID on the rope force, §3.2.
        let f_rd = m.f_d / m.cos_theta; // (B14) F_r,d = F_d / cos θ_x
        let e = f_rd - m.f_r; // e_F
        let integrating = self.gains.k_i.gt(zero);
        let lim = F::select(
            integrating,
            self.gains.integral_limit / self.gains.k_i,
            zero,
        );
        // K_iF ∫e_F within ±limit
        let integral = (self.integral + e * dt).clamp(-lim, lim);
        self.integral = F::select(integrating, integral, self.integral);
        // Low-passed backward difference, from the second tick.
        let a = (self.gains.derivative_cutoff * dt).min_num(F::splat(1.0));
        let derivative = self.derivative + a * ((e - self.last_error) / dt - self.derivative);
        self.derivative = F::select(self.started, derivative, self.derivative);
        self.last_error = e;
        self.started = F::Mask::splat(true);
        let f_sd = f_rd
            + self.gains.k_p * e
            + self.gains.k_i * self.integral
            + self.gains.k_d * self.derivative;

        // Reference Δs_d = F_sd / K_s1 through the 2nd-order filter.
        let (ds_d, dsd_d, dsdd_d) = self.filter.update(dt, f_sd / self.k_s1);

        // Inner sliding mode on the spring deformation (A14–A21).
        let dsd = m.xd_l - m.xd_r; // Δṡ = ẋ_l − ẋ_r
        let e_s = ds_d - m.ds;
        let r1 = (dsd_d - dsd) + self.gains.lambda * e_s; // r1 = ė_s + λ1 e_s
        let s = self.sigma;
        let mut tau =
            s * dsdd_d + self.gains.lambda * s * dsd_d + self.gains.lambda * s * (m.xd_r - m.xd_l)
                - s * 2.0 * m.f_r / self.m_r
                + self.c_m1 * self.beta * m.xd_l; // (A17)
        if self.bounds == Bounds::Compensated {
            tau += self.spring_coefficient() * self.k_s1 * m.ds; // [(2σ/m_r + 2α) F_s], F_s = K_s1 Δs
        }
        tau + self.rho(m.ds) * switching(self.switching, r1, self.gains.phi) + self.gains.k_r * r1
    }
}

crate::lane_fields!(RopeForceGains {
    lanes: [
        k_p,
        k_i,
        k_d,
        integral_limit,
        derivative_cutoff,
        lambda,
        k_r,
        phi,
        f_smax,
        f_rmax,
        f_lmax,
        spring_uncertainty
    ],
});
crate::lane_fields!(RopeForceController {
    lanes: [gains, k_s1, sigma, alpha, beta, m_r, c_m1],
    state: [filter, integral, derivative, last_error, started],
    shared: [bounds, switching],
});

#[cfg(test)]
mod tests {
    use super::*;

    /// At equilibrium (Δs = Δs_d settled, bodies at rest, F_s = F_r = F_d) the compensated law
    /// reduces to the static cylinder torque of (8): τ_m1 = 2αF_s (to 1e-9 N·m).
    #[test]
    fn equilibrium_torque_is_the_static_balance() {
        let mut c = RopeForceController::default();
        c.gains.k_i = 0.0; // no integrator drift for this check
        let m = RopeForceMeasurement {
            f_d: 600.0,
            cos_theta: 1.0,
            f_r: 600.0,
            ds: 0.06,
            xd_l: 0.0,
            xd_r: 0.0,
        };
        let mut tau = 0.0;
        for _ in 0..20_000 {
            tau = c.update(2e-4, &m);
        }
        assert!((c.filter.y - 0.06).abs() < 1e-12);
        assert!((tau - 2.0 * c.alpha * 600.0).abs() < 1e-9, "τ {tau}");
        c.reset();
        assert_eq!((c.integral, c.filter.y, c.started), (0.0, 0.0, false));
    }

    /// The integral term K_iF ∫e_F is clamped to ±100 N: a persistent 50 N error cannot wind the
    /// spring reference beyond F_r,d + K_pF e + 100 N.
    #[test]
    fn integral_term_is_clamped() {
        let mut c = RopeForceController::default();
        let m = RopeForceMeasurement {
            f_d: 600.0,
            cos_theta: 1.0,
            f_r: 550.0,
            ds: 0.06,
            ..Default::default()
        };
        for _ in 0..50_000 {
            c.update(2e-4, &m);
        }
        assert!((c.gains.k_i * c.integral - 100.0).abs() < 1e-9);
        let expected = (600.0 + 0.3 * 50.0 + 100.0) / 10_000.0; // derivative term → 0
        assert!((c.filter.y - expected).abs() < 1e-9, "Δs_d {}", c.filter.y);
    }

    /// Literal ρ1 (A21) ≈ 46 N·m, compensated ρ1 at Δs = 0.06 m ≈ 2 N·m (docs/model.md §3.2), ±0.1.
    #[test]
    fn robustness_bounds() {
        let mut c = RopeForceController::default();
        assert!((c.rho(0.06) - 2.03).abs() < 0.1, "{}", c.rho(0.06));
        c.bounds = Bounds::Literal;
        assert!((c.rho(0.06) - 46.2).abs() < 0.1, "{}", c.rho(0.06));
    }
}
