//! Interpolation of sampled signals between steps.

use super::real::Real;

/// Cubic Hermite of samples v with time derivatives d, between samples i and i + 1 (spacing h),
/// at u ∈ [0, 1]: the value and its time derivative. Exact for cubics.
#[inline(always)]
pub fn hermite(v: &[f64], d: &[f64], i: usize, u: f64, h: f64) -> (f64, f64) {
    hermite_lanes(v[i], v[i + 1], d[i], d[i + 1], u, h)
}

/// [`hermite`] per lane at one u: the end values p0, p1 and derivatives d0, d1 of each lane's
/// segment (each lane the bits of [`hermite`] on its own samples).
#[inline(always)]
pub fn hermite_lanes<F: Real>(p0: F, p1: F, d0: F, d1: F, u: f64, h: f64) -> (F, F) {
    let (m0, m1) = (d0 * h, d1 * h);
    let u2 = u * u;
    let u3 = u2 * u;
    let val = p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
        + m0 * (u3 - 2.0 * u2 + u)
        + p1 * (-2.0 * u3 + 3.0 * u2)
        + m1 * (u3 - u2);
    let der = (p0 * (6.0 * u2 - 6.0 * u)
        + m0 * (3.0 * u2 - 4.0 * u + 1.0)
        + p1 * (-6.0 * u2 + 6.0 * u)
        + m1 * (3.0 * u2 - 2.0 * u))
        / h;
    (val, der)
}
