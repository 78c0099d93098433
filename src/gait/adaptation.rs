//! The two adaptation laws of \[G\] (`docs/model.md` §1.3–1.4).
//!
//! - Waveform (G9–G11), once per reference cycle, at every stored sample indexed by phase:
//!   Y_{r,n+1} = Y_{r,n} + k_s (Y_n − Y_{r,n}), and likewise Y′ with k_v and Y″ with k_a.
//! - Period (G12–G15), once per phase window of 2π/n_win: the area S of the phase-deviation curve
//!   Δs over the window, divided by its duration, drives Ω_{m+1} = Ω_m − K_p(S_{m+1} − S_m) − K_i S_{m+1}.

use super::config::{AccelerationSource, OscillatorConfig, WaveformConfig, WaveformGains};
use super::cycle_samples::{actual, reference, CycleSamples, SampleRow, OMEGA};
use crate::core::Real;

/// The phase deviation Δs of \[G\] eq. (12): the reference-minus-actual error, signed so that a
/// leading reference is positive, where reference and actual move in the same direction.
#[inline]
pub fn phase_deviation(y_r: f64, yd_r: f64, q: f64, qd: f64) -> f64 {
    phase_deviation_lanes(y_r, yd_r, q, qd)
}

/// [`phase_deviation`] per lane.
#[inline(always)]
pub fn phase_deviation_lanes<F: Real>(y_r: F, yd_r: F, q: F, qd: F) -> F {
    let zero = F::splat(0.0);
    let leading = yd_r.gt(zero) & qd.gt(zero);
    let lagging = yd_r.lt(zero) & qd.lt(zero);
    let e = y_r - q;
    F::select(leading, e, F::select(lagging, -e, zero))
}

/// Waveform adaptation of both joints, \[G\] eqs. (9)–(11).
#[derive(Debug, Clone)]
pub struct WaveformAdaptation {
    gains: [WaveformGains; 2],
    threshold: f64,
    acceleration: AccelerationSource,
}

impl WaveformAdaptation {
    /// From the configuration.
    pub fn new(cfg: &WaveformConfig, _osc: &OscillatorConfig) -> Self {
        WaveformAdaptation {
            gains: [cfg.gains.hip, cfg.gains.knee],
            threshold: cfg.error_threshold,
            acceleration: cfg.acceleration,
        }
    }

    /// The adapted (Y, Y′, Y″) of joint `j` at every sample of the finished cycle.
    pub fn adapt(&self, j: usize, s: &CycleSamples, dt: f64) -> [Vec<f64>; 3] {
        let g = self.gains[j];
        let (r, a) = (reference(j), actual(j));
        let rows = &s.rows;
        let m = rows.len();
        let mut out = [
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
        ];
        for (t, row) in rows.iter().enumerate() {
            let (yr, yrp, yrpp) = (row[r], row[r + 1], row[r + 2]);
            let qdd = match self.acceleration {
                AccelerationSource::Model => row[a + 2],
                AccelerationSource::Differentiated => derivative(rows, a + 1, t, dt),
            };
            let om = row[OMEGA];
            // Actual trajectory in the phase domain: Y′ = q̇/Ω, Y″ = q̈/Ω².
            let (y, yp, ypp) = (row[a], row[a + 1] / om, qdd / (om * om));
            if (y - yr).abs() <= self.threshold {
                out[0].push(yr);
                out[1].push(yrp);
                out[2].push(yrpp);
                continue;
            }
            out[0].push(yr + g.k_s * (y - yr)); // [G] eq. (9)
            out[1].push(yrp + g.k_v * (yp - yrp)); // [G] eq. (10)
            out[2].push(yrpp + g.k_a * (ypp - yrpp)); // [G] eq. (11)
        }
        out
    }
}

/// Time derivative at sample `t` of column `c` of equally spaced samples: central differences,
/// one-sided at both ends (0 with fewer than two samples).
fn derivative(rows: &[SampleRow], c: usize, t: usize, dt: f64) -> f64 {
    let m = rows.len();
    let v = |i: usize| rows[i][c];
    if m < 2 {
        0.0
    } else if t == 0 {
        (v(1) - v(0)) / dt
    } else if t == m - 1 {
        (v(m - 1) - v(m - 2)) / dt
    } else {
        (v(t + 1) - v(t - 1)) / (2.0 * dt)
    }
}

/// The running area ∫Δs dt and duration of every lane's open period window (one lane: the
/// scalar run), accumulated in lane arithmetic at every step. \[G\] eq. (13)
#[derive(Debug, Clone, Copy)]
pub struct PeriodWindows<F: Real> {
    area: F,
    elapsed: F,
}

impl<F: Real> PeriodWindows<F> {
    /// Every lane's window empty.
    pub fn new() -> Self {
        PeriodWindows {
            area: F::splat(0.0),
            elapsed: F::splat(0.0),
        }
    }

    /// Add Δs·dt to the windows of the lanes in `active`.
    #[inline(always)]
    pub fn accumulate(&mut self, delta_s: F, dt: f64, active: F::Mask) {
        self.area = F::select(active, self.area + delta_s * dt, self.area);
        self.elapsed = F::select(active, self.elapsed + dt, self.elapsed);
    }

    /// Lane `l`'s (area, duration), its window emptied.
    pub fn take(&mut self, l: usize) -> (f64, f64) {
        let w = (self.area.lane(l), self.elapsed.lane(l));
        self.area.set_lane(l, 0.0);
        self.elapsed.set_lane(l, 0.0);
        w
    }
}

impl<F: Real> Default for PeriodWindows<F> {
    fn default() -> Self {
        Self::new()
    }
}

/// Period adaptation, \[G\] eqs. (13)–(15). Holds S_m; the window's area is a [`PeriodWindows`].
#[derive(Debug, Clone, Default)]
pub struct PeriodAdaptation {
    k_p: f64,
    k_i: f64,
    /// S of the last completed window (S_0 = 0).
    pub s_last: f64,
    /// S of every completed window.
    pub history: Vec<f64>,
}

impl PeriodAdaptation {
    /// With gains K_p, K_i (s⁻¹).
    pub fn new(k_p: f64, k_i: f64) -> Self {
        PeriodAdaptation {
            k_p,
            k_i,
            ..Default::default()
        }
    }

    /// Close the window of (`area`, `elapsed`): S_{m+1} = area/elapsed (\[G\] eq. (13)); return
    /// Ω_{m+1} (eq. (14)).
    pub fn update(&mut self, (area, elapsed): (f64, f64), omega: f64) -> f64 {
        let s = if elapsed > 0.0 { area / elapsed } else { 0.0 };
        let next = omega - self.k_p * (s - self.s_last) - self.k_i * s;
        self.s_last = s;
        self.history.push(s);
        next
    }
}

crate::lane_splice!(PeriodWindows { area, elapsed });

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn phase_deviation_signs() {
        assert_eq!(phase_deviation(1.0, 1.0, 0.5, 1.0), 0.5);
        assert_eq!(phase_deviation(1.0, -1.0, 0.5, -1.0), -0.5);
        assert_eq!(phase_deviation(1.0, 1.0, 0.5, -1.0), 0.0);
    }

    #[test]
    fn a_leading_reference_slows_the_oscillator() {
        let mut p = PeriodAdaptation::new(2.5, 1.1);
        let mut w = PeriodWindows::<f64>::new();
        for _ in 0..100 {
            w.accumulate(0.1, 0.01, true);
        }
        let o = p.update(w.take(0), 3.0);
        assert_eq!(w.take(0), (0.0, 0.0));
        assert!((p.s_last - 0.1).abs() < 1e-12);
        assert!((o - (3.0 - 2.5 * 0.1 - 1.1 * 0.1)).abs() < 1e-12);
    }
}
