//! A patient motion computed elsewhere on a uniform grid with its derivatives ([`Sampled`]:
//! the coupled gait of [`crate::full`]), cubic Hermite between samples, for one run or the
//! lanes of a batch.

use super::sample::{PatientLanes, PatientSample};
use crate::core::{hermite_lanes, Real};

/// Motion sampled on a uniform grid τ_k = k·dt (τ from the end of pretension) with its
/// derivatives: x_p and z_p by cubic Hermite from (value, first derivative) at the two
/// neighbouring samples, ẍ_p linearly interpolated. Before the first sample the patient rests at
/// it; after the last it rests at the last (derivatives zero outside).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sampled {
    /// Sample spacing, s.
    pub dt: f64,
    /// x_p, m.
    pub x: Vec<f64>,
    /// ẋ_p, m/s.
    pub xd: Vec<f64>,
    /// ẍ_p, m/s².
    pub xdd: Vec<f64>,
    /// z_p, m.
    pub z: Vec<f64>,
    /// ż_p, m/s.
    pub zd: Vec<f64>,
}

impl Sampled {
    /// Duration from the first to the last sample, s.
    pub fn end(&self) -> f64 {
        self.dt * self.x.len().saturating_sub(1) as f64
    }

    /// Segment index and local coordinate u ∈ [0, 1]; None outside the samples.
    #[inline(always)]
    fn locate(&self, tau: f64) -> Option<(usize, f64)> {
        let n = self.x.len();
        if n < 2 || tau <= 0.0 {
            return None;
        }
        let s = tau / self.dt;
        let i = s.floor() as usize;
        if i >= n - 1 {
            return if s <= (n - 1) as f64 + 1e-9 {
                Some((n - 2, 1.0))
            } else {
                None
            };
        }
        Some((i, s - i as f64))
    }

    /// Cubic Hermite of (v, v̇) on segment i at u: value and time derivative.
    #[inline(always)]
    fn hermite(&self, v: &[f64], d: &[f64], i: usize, u: f64) -> (f64, f64) {
        crate::core::hermite(v, d, i, u, self.dt)
    }

    #[inline(always)]
    pub(super) fn position(&self, tau: f64) -> (f64, f64) {
        match self.locate(tau) {
            Some((i, u)) => (
                self.hermite(&self.x, &self.xd, i, u).0,
                self.hermite(&self.z, &self.zd, i, u).0,
            ),
            None => self.rest(tau),
        }
    }

    /// Do `self` and `other` have one grid (spacing and sample count), so that a time falls
    /// on the same segment of both?
    pub fn same_grid(&self, other: &Sampled) -> bool {
        self.dt.to_bits() == other.dt.to_bits() && self.x.len() == other.x.len()
    }

    /// `Sampled::position` per lane, as [`Sampled::sample_lanes`].
    #[inline(always)]
    pub fn position_lanes<F: Real>(motions: &[&Sampled], tau: f64) -> (F, F) {
        // The position's arithmetic is the sample's; inlined, the unused velocity and
        // acceleration are dropped by the compiler.
        let p = Self::sample_lanes::<F>(motions, tau);
        (p.x, p.z)
    }

    /// `Sampled::sample` of lane l's motion `motions[l]` at τ, the motions on one grid
    /// ([`Sampled::same_grid`]): the segment located once, the Hermite in lanes (each lane's
    /// bits those of its own motion's sample).
    #[inline(always)]
    pub fn sample_lanes<F: Real>(motions: &[&Sampled], tau: f64) -> PatientLanes<F> {
        macro_rules! at {
            ($v:ident, $k:expr) => {
                F::from_fn(|l| motions[l].$v[$k])
            };
        }
        let m0 = motions[0];
        match m0.locate(tau) {
            Some((i, u)) => {
                let (x, xd) = hermite_lanes(
                    at!(x, i),
                    at!(x, i + 1),
                    at!(xd, i),
                    at!(xd, i + 1),
                    u,
                    m0.dt,
                );
                let (z, _) = hermite_lanes(
                    at!(z, i),
                    at!(z, i + 1),
                    at!(zd, i),
                    at!(zd, i + 1),
                    u,
                    m0.dt,
                );
                let (a0, a1) = (at!(xdd, i), at!(xdd, i + 1));
                PatientLanes {
                    x,
                    xd,
                    // as in `sample`: ẍ_p linearly interpolated
                    xdd: a0 + (a1 - a0) * u,
                    z,
                }
            }
            None => {
                let k = if tau <= 0.0 { 0 } else { m0.x.len() - 1 };
                PatientLanes {
                    x: at!(x, k),
                    xd: F::splat(0.0),
                    xdd: F::splat(0.0),
                    z: at!(z, k),
                }
            }
        }
    }

    fn rest(&self, tau: f64) -> (f64, f64) {
        let k = if tau <= 0.0 { 0 } else { self.x.len() - 1 };
        (self.x[k], self.z[k])
    }

    pub(super) fn sample(&self, tau: f64) -> PatientSample {
        match self.locate(tau) {
            Some((i, u)) => {
                let (x, xd) = self.hermite(&self.x, &self.xd, i, u);
                let (z, zd) = self.hermite(&self.z, &self.zd, i, u);
                PatientSample {
                    x,
                    xd,
                    xdd: self.xdd[i] + u * (self.xdd[i + 1] - self.xdd[i]),
                    z,
                    zd,
                }
            }
            None => {
                let (x, z) = self.rest(tau);
                PatientSample {
                    x,
                    z,
                    ..Default::default()
                }
            }
        }
    }
}
