//! The desired signal y_d(t), ẏ_d(t) of both joints, from the desired trajectories in
//! φ_d = 2π t/T_d, tabulated over one period when RK4's evaluation times repeat.

use std::f64::consts::TAU;

use crate::gait::trajectory::Fourier;

/// y_d(t) and ẏ_d(t) of both joints. RK4 evaluates them only at multiples of dt/2; when the
/// desired period is a whole number of half-steps, one period is tabulated at those points.
#[derive(Debug, Clone)]
pub(super) struct DesiredSignal {
    series: [Fourier; 2],
    omega_d: f64,
    /// Half-steps per desired period and the table, when they are commensurate.
    table: Option<(f64, Vec<[[f64; 2]; 2]>)>,
}

impl DesiredSignal {
    pub(super) fn new(series: &[Fourier; 2], period: f64, dt: f64) -> Self {
        let omega_d = TAU / period;
        let half = 0.5 * dt;
        let n = (period / half).round();
        let commensurate = (4.0..=1e7).contains(&n) && (n * half - period).abs() <= 1e-9 * period;
        let mut d = DesiredSignal {
            series: series.clone(),
            omega_d,
            table: None,
        };
        if commensurate {
            let rows = (0..n as usize)
                .map(|i| d.exact(i as f64 * half))
                .map(|(y, yd)| [y, yd]);
            d.table = Some((1.0 / half, rows.collect()));
        }
        d
    }

    #[inline]
    fn exact(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        let phi = self.omega_d * t;
        let [h, hd, _] = self.series[0].eval(phi);
        let [k, kd, _] = self.series[1].eval(phi);
        ([h, k], [hd * self.omega_d, kd * self.omega_d])
    }

    #[inline(always)]
    pub(super) fn eval(&self, t: f64) -> ([f64; 2], [f64; 2]) {
        if let Some((inv_half, rows)) = &self.table {
            let u = t * inv_half;
            let i = u.round();
            if (u - i).abs() < 1e-6 {
                let r = rows[(i as usize) % rows.len()];
                return (r[0], r[1]);
            }
        }
        self.exact(t)
    }
}
