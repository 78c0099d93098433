//! Interpolation of sampled signals between steps.

/// Cubic Hermite of samples v with time derivatives d, between samples i and i + 1 (spacing h),
/// at u ∈ [0, 1]: the value and its time derivative. Exact for cubics.
#[inline(always)]
pub fn hermite(v: &[f64], d: &[f64], i: usize, u: f64, h: f64) -> (f64, f64) {
    let (p0, p1, m0, m1) = (v[i], v[i + 1], d[i] * h, d[i + 1] * h);
    let u2 = u * u;
    let u3 = u2 * u;
    let val = (2.0 * u3 - 3.0 * u2 + 1.0) * p0
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * p1
        + (u3 - u2) * m1;
    let der = ((6.0 * u2 - 6.0 * u) * p0
        + (3.0 * u2 - 4.0 * u + 1.0) * m0
        + (-6.0 * u2 + 6.0 * u) * p1
        + (3.0 * u2 - 2.0 * u) * m1)
        / h;
    (val, der)
}
