//! Classical fourth-order Runge–Kutta step over a fixed-size state.

use nalgebra::SVector;

/// A fixed-size state vector.
pub type State<const N: usize> = SVector<f64, N>;

/// One classical RK4 step of ẋ = f(t, x) from (t, x) over `dt`.
#[inline]
pub fn rk4_step<const N: usize>(
    f: impl Fn(f64, &State<N>) -> State<N>,
    t: f64,
    x: &State<N>,
    dt: f64,
) -> State<N> {
    let h2 = 0.5 * dt;
    let k1 = f(t, x);
    let k2 = f(t + h2, &(x + k1 * h2));
    let k3 = f(t + h2, &(x + k2 * h2));
    let k4 = f(t + dt, &(x + k3 * dt));
    x + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator: the global error of RK4 falls by 2⁴ when dt halves.
    #[test]
    fn fourth_order_on_harmonic_oscillator() {
        let f = |_t: f64, x: &State<2>| State::<2>::new(x[1], -x[0]);
        let err = |dt: f64| {
            let n = (10.0 / dt).round() as usize;
            let mut x = State::<2>::new(1.0, 0.0);
            for i in 0..n {
                x = rk4_step(f, i as f64 * dt, &x, dt);
            }
            (x[0] - 10f64.cos()).abs()
        };
        let ratio = err(0.02) / err(0.01);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
