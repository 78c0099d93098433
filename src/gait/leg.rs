//! The two-link human–robot leg of \[G\] eqs. (16)–(19) (`docs/model.md` §1.5): hip fixed, q1 = hip
//! flexion (thigh from vertical, + forward), q2 = knee flexion, absolute shank angle a2 = q1 − q2.
//! Derived in absolute angles a = J q, J = [[1, 0], [1, −1]]:
//!
//! ```text
//! M_a = [[A, B cos q2], [B cos q2, D]],  A = I1 + m1 lc1² + m2 L1²,  D = I2 + m2 lc2²,  B = m2 L1 lc2
//! h_a = [ B sin q2 ȧ2² + g (m1 lc1 + m2 L1) sin q1,  −B sin q2 ȧ1² + g m2 lc2 sin a2 ]
//! M(q) = Jᵀ M_a J,  h(q, q̇) = Jᵀ h_a,  M q̈ + h + b q̇ = τ_r + τ_h              \[G\] eq. (16)
//! ```

use super::config::{LegConfig, SegmentModel};
use crate::core::Real;

/// Winter's segment fractions of body mass M and height H (`docs/model.md` §1.5).
mod winter {
    pub const THIGH_MASS: f64 = 0.100;
    pub const THIGH_LENGTH: f64 = 0.245;
    pub const THIGH_COM: f64 = 0.433;
    pub const THIGH_GYRATION: f64 = 0.323;
    pub const SHANK_MASS: f64 = 0.0465;
    pub const SHANK_LENGTH: f64 = 0.246;
    pub const SHANK_COM: f64 = 0.433;
    pub const SHANK_GYRATION: f64 = 0.302;
    pub const FOOT_MASS: f64 = 0.0145;
}

/// Mass properties of one link: mass, length, proximal-to-COM distance, inertia about the COM.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// kg.
    pub m: f64,
    /// m.
    pub l: f64,
    /// m.
    pub lc: f64,
    /// kg·m².
    pub i: f64,
}

/// Combine point-like parts (m, com, I about own com) into one link of length `l`.
fn combine(l: f64, parts: &[(f64, f64, f64)]) -> Link {
    let m: f64 = parts.iter().map(|p| p.0).sum();
    let lc = parts.iter().map(|p| p.0 * p.1).sum::<f64>() / m;
    let i = parts
        .iter()
        .map(|&(pm, pc, pi)| pi + pm * (pc - lc).powi(2))
        .sum();
    Link { m, l, lc, i }
}

/// sin and cos of q1 and q2, computed once per evaluation (per lane for a batch).
#[derive(Debug, Clone, Copy)]
pub struct Trig<F: Real = f64> {
    /// sin q1.
    pub s1: F,
    /// cos q1.
    pub c1: F,
    /// sin q2.
    pub s2: F,
    /// cos q2.
    pub c2: F,
}

impl<F: Real> Trig<F> {
    /// Of the joint angles q: one [`Real::sin_cos_glibc`] per angle (in SIMD for a batch, the same
    /// code per value for the scalar run).
    #[inline(always)]
    pub fn new(q: [F; 2]) -> Self {
        let (s1, c1) = q[0].sin_cos_glibc();
        let (s2, c2) = q[1].sin_cos_glibc();
        Trig { s1, c1, s2, c2 }
    }
}

/// The leg's coefficients in the equations of motion, per lane: the inertia constants A, B, D,
/// the gravity constants and the friction of \[G\] eq. (16). [`Leg`]'s methods are the one-lane
/// case.
#[derive(Debug, Clone, Copy)]
pub struct LegDynamics<F: Real> {
    a: F,
    b: F,
    d: F,
    g1: F,
    g2: F,
    /// Viscous friction [hip, knee], N·m·s/rad.
    pub friction: [F; 2],
}

impl<F: Real> LegDynamics<F> {
    /// Lane `i` from `legs(i)`.
    pub fn from_lanes(leg: impl Fn(usize) -> Leg) -> Self {
        let c = |f: &dyn Fn(&Leg) -> f64| F::from_fn(|i| f(&leg(i)));
        LegDynamics {
            a: c(&|l| l.a),
            b: c(&|l| l.b),
            d: c(&|l| l.d),
            g1: c(&|l| l.g1),
            g2: c(&|l| l.g2),
            friction: [c(&|l| l.friction[0]), c(&|l| l.friction[1])],
        }
    }

    /// Joint-space inertia M(q) = Jᵀ M_a J as (M11, M12, M22).
    #[inline(always)]
    pub fn mass_matrix(&self, cos_q2: F) -> (F, F, F) {
        let bc = self.b * cos_q2;
        // Jᵀ [[A, Bc], [Bc, D]] J with J = [[1, 0], [1, −1]]
        (self.a + bc * 2.0 + self.d, -(bc + self.d), self.d)
    }

    /// Coriolis, centrifugal and gravity torques h(q, q̇) = Jᵀ h_a, with the angles' sines and
    /// cosines known.
    #[inline(always)]
    pub fn bias_trig(&self, tr: Trig<F>, qd: [F; 2]) -> [F; 2] {
        let ad1 = qd[0];
        let ad2 = qd[0] - qd[1];
        // sin a2 = sin(q1 − q2)
        let sin_a2 = tr.s1 * tr.c2 - tr.c1 * tr.s2;
        let h1 = self.b * tr.s2 * ad2 * ad2 + self.g1 * tr.s1;
        let h2 = -self.b * tr.s2 * ad1 * ad1 + self.g2 * sin_a2;
        // Jᵀ = [[1, 1], [0, −1]]
        [h1 + h2, -h2]
    }

    /// M(q)⁻¹ r.
    #[inline(always)]
    pub fn solve(&self, cos_q2: F, r: [F; 2]) -> [F; 2] {
        let (m11, m12, m22) = self.mass_matrix(cos_q2);
        let det = m11 * m22 - m12 * m12;
        [
            (m22 * r[0] - m12 * r[1]) / det,
            (m11 * r[1] - m12 * r[0]) / det,
        ]
    }

    /// M(q) v.
    #[inline(always)]
    pub fn mass_times(&self, cos_q2: F, v: [F; 2]) -> [F; 2] {
        let (m11, m12, m22) = self.mass_matrix(cos_q2);
        [m11 * v[0] + m12 * v[1], m12 * v[0] + m22 * v[1]]
    }
}

/// The leg's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leg {
    /// Thigh (human + exoskeleton).
    pub thigh: Link,
    /// Shank with the foot as a point mass at the ankle (human + exoskeleton).
    pub shank: Link,
    /// Viscous friction [hip, knee], N·m·s/rad.
    pub friction: [f64; 2],
    /// m/s².
    pub gravity: f64,
    a: f64,
    b: f64,
    d: f64,
    g1: f64,
    g2: f64,
}

impl Leg {
    /// From the configuration (Winter segments + exoskeleton rods, or uniform rods).
    pub fn new(cfg: &LegConfig) -> Self {
        use winter::*;
        let (mb, hb) = (cfg.body_mass, cfg.body_height);
        let l1 = THIGH_LENGTH * hb;
        let l2 = SHANK_LENGTH * hb;
        let rod = |m: f64, l: f64| (m, l / 2.0, m * l * l / 12.0);
        let human_thigh = (
            THIGH_MASS * mb,
            THIGH_COM * l1,
            THIGH_MASS * mb * (THIGH_GYRATION * l1).powi(2),
        );
        let human_shank = (
            SHANK_MASS * mb,
            SHANK_COM * l2,
            SHANK_MASS * mb * (SHANK_GYRATION * l2).powi(2),
        );
        let foot = (FOOT_MASS * mb, l2, 0.0);
        let thigh = combine(l1, &[human_thigh, rod(cfg.exo_thigh_mass, l1)]);
        let shank = combine(l2, &[human_shank, foot, rod(cfg.exo_shank_mass, l2)]);
        let (thigh, shank) = match cfg.segments {
            SegmentModel::Winter => (thigh, shank),
            SegmentModel::UniformRods => {
                let u = |k: Link| Link {
                    lc: k.l / 2.0,
                    i: k.m * k.l * k.l / 12.0,
                    ..k
                };
                (u(thigh), u(shank))
            }
        };
        Self::from_links(
            thigh,
            shank,
            [cfg.friction.hip, cfg.friction.knee],
            cfg.gravity,
        )
    }

    /// From explicit link properties.
    pub fn from_links(thigh: Link, shank: Link, friction: [f64; 2], gravity: f64) -> Self {
        Leg {
            thigh,
            shank,
            friction,
            gravity,
            a: thigh.i + thigh.m * thigh.lc * thigh.lc + shank.m * thigh.l * thigh.l,
            b: shank.m * thigh.l * shank.lc,
            d: shank.i + shank.m * shank.lc * shank.lc,
            g1: gravity * (thigh.m * thigh.lc + shank.m * thigh.l),
            g2: gravity * shank.m * shank.lc,
        }
    }

    /// The one-lane coefficients of the equations of motion.
    #[inline(always)]
    pub fn dynamics(&self) -> LegDynamics<f64> {
        LegDynamics {
            a: self.a,
            b: self.b,
            d: self.d,
            g1: self.g1,
            g2: self.g2,
            friction: self.friction,
        }
    }

    /// Joint-space inertia M(q) = Jᵀ M_a J as (M11, M12, M22).
    #[inline]
    pub fn mass_matrix(&self, cos_q2: f64) -> (f64, f64, f64) {
        self.dynamics().mass_matrix(cos_q2)
    }

    /// Coriolis, centrifugal and gravity torques h(q, q̇) = Jᵀ h_a.
    #[inline]
    pub fn bias(&self, q: [f64; 2], qd: [f64; 2]) -> [f64; 2] {
        self.bias_trig(Trig::new(q), qd)
    }

    /// [`Self::bias`] with the angles' sines and cosines already known.
    #[inline]
    pub fn bias_trig(&self, tr: Trig, qd: [f64; 2]) -> [f64; 2] {
        self.dynamics().bias_trig(tr, qd)
    }

    /// q̈ from M q̈ = τ − h − b q̇. \[G\] eq. (16).
    #[inline]
    pub fn acceleration(&self, q: [f64; 2], qd: [f64; 2], tau: [f64; 2]) -> [f64; 2] {
        let h = self.bias(q, qd);
        let r = [
            tau[0] - h[0] - self.friction[0] * qd[0],
            tau[1] - h[1] - self.friction[1] * qd[1],
        ];
        self.solve(q[1].cos(), r)
    }

    /// M(q)⁻¹ r.
    #[inline]
    pub fn solve(&self, cos_q2: f64, r: [f64; 2]) -> [f64; 2] {
        self.dynamics().solve(cos_q2, r)
    }

    /// M(q) v.
    #[inline]
    pub fn mass_times(&self, cos_q2: f64, v: [f64; 2]) -> [f64; 2] {
        self.dynamics().mass_times(cos_q2, v)
    }

    /// Total mechanical energy ½ q̇ᵀ M q̇ + V (V = 0 with both links hanging straight down).
    pub fn energy(&self, q: [f64; 2], qd: [f64; 2]) -> f64 {
        let mqd = self.mass_times(q[1].cos(), qd);
        let kinetic = 0.5 * (qd[0] * mqd[0] + qd[1] * mqd[1]);
        let potential = self.g1 * (1.0 - q[0].cos()) + self.g2 * (1.0 - (q[0] - q[1]).cos());
        kinetic + potential
    }
}

crate::lane_splice!(LegDynamics {
    a,
    b,
    d,
    g1,
    g2,
    friction
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_links_match_model_md() {
        let leg = Leg::new(&LegConfig::default());
        let close = |a: f64, b: f64, tol: f64| (a - b).abs() <= tol;
        assert!(close(leg.thigh.m, 11.0, 1e-9));
        assert!(close(leg.thigh.l, 0.429, 5e-4));
        assert!(close(leg.thigh.lc, 0.196, 5e-4));
        assert!(close(leg.thigh.i, 0.198, 5e-4));
        assert!(close(leg.shank.m, 7.27, 1e-9));
        assert!(close(leg.shank.l, 0.4305, 5e-4));
        assert!(close(leg.shank.lc, 0.232, 5e-4));
        assert!(close(leg.shank.i, 0.149, 5e-4));
    }

    #[test]
    fn mass_matrix_is_positive_definite_and_symmetric_use() {
        let leg = Leg::new(&LegConfig::default());
        for &q2 in &[0.0, 0.5, 1.2, 2.0] {
            let (m11, m12, m22) = leg.mass_matrix(f64::cos(q2));
            assert!(m11 > 0.0 && m22 > 0.0 && m11 * m22 - m12 * m12 > 0.0);
            let v = [0.3, -0.7];
            let back = leg.solve(f64::cos(q2), leg.mass_times(f64::cos(q2), v));
            assert!((back[0] - v[0]).abs() < 1e-12 && (back[1] - v[1]).abs() < 1e-12);
        }
    }

    #[test]
    fn bias_is_gravity_gradient_at_rest() {
        // With q̇ = 0, h = ∂V/∂q: compare with a finite difference of the energy.
        let leg = Leg::new(&LegConfig::default());
        let q = [0.4, 0.7];
        let e = 1e-6;
        let h = leg.bias(q, [0.0, 0.0]);
        for k in 0..2 {
            let mut qp = q;
            let mut qm = q;
            qp[k] += e;
            qm[k] -= e;
            let fd = (leg.energy(qp, [0.0; 2]) - leg.energy(qm, [0.0; 2])) / (2.0 * e);
            assert!((fd - h[k]).abs() < 1e-6, "joint {k}: {fd} vs {}", h[k]);
        }
    }
}
