//! Friction of the four moving bodies (gantry, plate 1, plate 2, rope), \[B\] (B15) with the
//! stiction clamp of `docs/model.md` §2.3.
//!
//! d(v) = z sgn(v) + k v,  d_a = d + (sat(T, F_st) − d) exp(−(v/l)²), where T is the net
//! non-friction force on the body. At v = 0 the friction equals sat(T, F_st): a resting body stays
//! at rest until |T| exceeds the stiction level, then breaks away (the clamp is rehabtune's
//! reconstruction; literally (B15) never lets a resting body break away).

use super::config::FrictionConfig;
use crate::core::{Mask, Real};

/// The friction law of one body, plain data; `F` = `f64` for one configuration, a lane type for
/// a batch (each lane its own parameters).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction<F: Real = f64> {
    /// Coulomb level z, N.
    pub coulomb: F,
    /// Viscous coefficient k, N·s/m.
    pub viscous: F,
    /// 1/l², (s/m)².
    inv_l2: F,
    /// Stiction level F_st, N.
    pub stiction: F,
}

impl Friction {
    /// From its configuration.
    pub fn new(c: &FrictionConfig) -> Self {
        Friction {
            coulomb: c.coulomb,
            viscous: c.viscous,
            inv_l2: 1.0 / (c.stribeck_velocity * c.stribeck_velocity),
            stiction: c.stiction,
        }
    }
}

impl<F: Real> Friction<F> {
    /// Friction force d_a(v) opposing the velocity `v`, given the net non-friction force `t`
    /// acting on the body. \[B\] (B15) with the stiction clamp.
    #[inline(always)]
    pub fn force(&self, v: F, t: F) -> F {
        let zero = F::splat(0.0);
        // z sgn(v) with sgn(0) = 0, as a select (the same value as z·sgn(v)).
        let z_sgn = F::select(
            v.gt(zero),
            self.coulomb,
            F::select(v.lt(zero), -self.coulomb, zero),
        );
        let d = z_sgn + self.viscous * v; // (B15) d(v) = z sgn(v) + k v
        let q = v * v * self.inv_l2;
        // exp(−60) ≈ 1e-26: beyond q = 60 the Stribeck term is gone and d_a = d. The early return
        // (every lane gone: a single sliding body) skips exp; otherwise it runs in every lane
        // (in SIMD, [`Real::exp_glibc`]), on 0 in the lanes that are gone.
        let gone = q.gt(F::splat(60.0));
        if gone.all() {
            return d;
        }
        let e = F::select(gone, zero, -q).exp_glibc();
        // sat(T, F_st), written as comparisons so that it compiles to a bare max/min (the NaN
        // handling of f64::max/min would sit on the critical path; NaN is caught as divergence).
        let s = self.stiction;
        let lo = F::select(t.gt(-s), t, -s);
        let clamp = F::select(lo.lt(s), lo, s);
        // (B15) d_a = d + (sat(T, F_st) − d) e, arranged so that only e·sat waits on T.
        F::select(gone, d, e * clamp + (d - e * d))
    }
}

crate::lane_fields!(Friction {
    lanes: [coulomb, viscous, inv_l2, stiction],
});

#[cfg(test)]
mod tests {
    use super::*;

    fn f() -> Friction {
        Friction::new(&FrictionConfig {
            coulomb: 2.5,
            viscous: 5.0,
            stribeck_velocity: 1e-3,
            stiction: 3.0,
        })
    }

    #[test]
    fn at_rest_friction_balances_the_net_force_up_to_stiction() {
        assert_eq!(f().force(0.0, 2.0), 2.0);
        assert_eq!(f().force(0.0, -2.9), -2.9);
        assert_eq!(f().force(0.0, 10.0), 3.0);
    }

    #[test]
    fn sliding_friction_is_coulomb_plus_viscous() {
        // v = 0.1 m/s ≫ l: d = 2.5 + 5·0.1, independent of T (tolerance 1e-12 N).
        assert!((f().force(0.1, 100.0) - 3.0).abs() < 1e-12);
        assert!((f().force(-0.1, 0.0) + 3.0).abs() < 1e-12);
    }

    #[test]
    fn continuous_through_zero_velocity() {
        // Within 1e-9 m/s of rest the force differs from the resting value by < 1e-6 N.
        let r = f().force(0.0, 1.0);
        assert!((f().force(1e-9, 1.0) - r).abs() < 1e-6);
        assert!((f().force(-1e-9, 1.0) - r).abs() < 1e-6);
    }
}
