//! The metrics of \[G\]: RRMSE per desired-period window (G20) and the period of every reference
//! cycle (`docs/model.md` §1.7).
//!
//! RRMSE = sqrt(mean((y_r − y_d)²)) / (max y_d − min y_d) over window k = [(k−1)T_d, kT_d).
//! The period of reference cycle k is the time between the crossings of φ = 2π(k−1) and 2πk.

use serde::Serialize;

use super::config::GaitConfig;
use crate::core::{Mask, Real};

/// The RRMSE sums of one window.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    sum_sq: [f64; 2],
    n: usize,
    min: [f64; 2],
    max: [f64; 2],
}

impl Default for Window {
    fn default() -> Self {
        Window {
            sum_sq: [0.0; 2],
            n: 0,
            min: [f64::INFINITY; 2],
            max: [f64::NEG_INFINITY; 2],
        }
    }
}

/// Running sums of the RRMSE per time window of length T_d.
#[derive(Debug, Clone)]
pub struct WindowAccumulator {
    dt: f64,
    period: f64,
    windows: Vec<Window>,
    last_step: usize,
}

impl WindowAccumulator {
    /// Windows of `period` for samples every `dt`.
    pub fn new(dt: f64, period: f64) -> Self {
        WindowAccumulator {
            dt,
            period,
            windows: Vec::new(),
            last_step: 0,
        }
    }

    /// Set window `k`'s sums (the windows before it that got no sample stay empty).
    pub fn close(&mut self, k: usize, w: Window) {
        if k >= self.windows.len() {
            self.windows.resize(k + 1, Window::default());
        }
        self.windows[k] = w;
    }

    /// RRMSE of every complete window, [hip, knee] per window.
    pub fn rrmse(&self) -> Vec<[f64; 2]> {
        let t_last = self.last_step as f64 * self.dt;
        let count = self.windows.len();
        self.windows
            .iter()
            .enumerate()
            .filter(|(k, _)| {
                *k + 1 < count || (*k + 1) as f64 * self.period <= t_last + 0.5 * self.dt
            })
            .map(|(_, w)| [0, 1].map(|j| (w.sum_sq[j] / w.n as f64).sqrt() / (w.max[j] - w.min[j])))
            .collect()
    }
}

/// The open window of every lane of a batch (one lane: the scalar run), its sums accumulated in
/// lane arithmetic at every step; a lane's window is closed into its [`WindowAccumulator`] when
/// the lane enters the next one (a per-lane event) and at the end of the run.
#[derive(Debug, Clone, Copy)]
pub struct OpenWindows<F: Real> {
    /// T_d per lane.
    period: F,
    /// Index of the open window per lane (−1 before the first sample).
    k: F,
    sum_sq: [F; 2],
    n: F,
    min: [F; 2],
    max: [F; 2],
    /// Step of the last sample per lane.
    last_step: F,
}

impl<F: Real> OpenWindows<F> {
    /// No window open yet, windows of `period` (T_d per lane).
    pub fn new(period: F) -> Self {
        let empty = Window::default();
        OpenWindows {
            period,
            k: F::splat(-1.0),
            sum_sq: empty.sum_sq.map(F::splat),
            n: F::splat(0.0),
            min: empty.min.map(F::splat),
            max: empty.max.map(F::splat),
            last_step: F::splat(0.0),
        }
    }

    /// Lane `l`'s open window.
    fn lane(&self, l: usize) -> Window {
        Window {
            sum_sq: self.sum_sq.map(|v| v.lane(l)),
            n: self.n.lane(l) as usize,
            min: self.min.map(|v| v.lane(l)),
            max: self.max.map(|v| v.lane(l)),
        }
    }

    /// Add the sample of step `step` (each lane's, t = step·dt) of the lanes in `active`. A lane
    /// that enters a new window first closes its open one through `close(lane, k, sums)`.
    #[inline(always)]
    pub fn add(
        &mut self,
        step: F,
        dt: f64,
        y_r: [F; 2],
        y_d: [F; 2],
        active: F::Mask,
        mut close: impl FnMut(usize, usize, Window),
    ) {
        let k = (step * dt / self.period + 1e-9).floor();
        let enters = active & !k.eq_lanes(self.k);
        if enters.any() {
            let empty = Window::default();
            for l in (0..F::LANES).filter(|&l| enters.lane(l)) {
                if self.k.lane(l) >= 0.0 {
                    close(l, self.k.lane(l) as usize, self.lane(l));
                }
                self.k.set_lane(l, k.lane(l));
                self.n.set_lane(l, 0.0);
                for j in 0..2 {
                    self.sum_sq[j].set_lane(l, empty.sum_sq[j]);
                    self.min[j].set_lane(l, empty.min[j]);
                    self.max[j].set_lane(l, empty.max[j]);
                }
            }
        }
        self.n = F::select(active, self.n + 1.0, self.n);
        for j in 0..2 {
            let e = y_r[j] - y_d[j];
            self.sum_sq[j] = F::select(active, self.sum_sq[j] + e * e, self.sum_sq[j]);
            self.min[j] = F::select(active, self.min[j].min_num(y_d[j]), self.min[j]);
            self.max[j] = F::select(active, self.max[j].max_num(y_d[j]), self.max[j]);
        }
        self.last_step = F::select(active, step, self.last_step);
    }

    /// Close lane `l`'s open window into `acc` at the end of the run.
    pub fn finish(&self, l: usize, acc: &mut WindowAccumulator) {
        if self.k.lane(l) >= 0.0 {
            acc.close(self.k.lane(l) as usize, self.lane(l));
        }
        acc.last_step = self.last_step.lane(l) as usize;
    }
}

/// The metrics of one run (the `metrics.json` object).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GaitMetrics {
    /// "ok" or "diverged".
    pub status: &'static str,
    /// Time of divergence, s.
    pub diverged_at: Option<f64>,
    /// RRMSE per desired-period window, hip.
    pub rrmse_hip: Vec<f64>,
    /// RRMSE per desired-period window, knee.
    pub rrmse_knee: Vec<f64>,
    /// Start of window k, s: (k−1)·T_d.
    pub window_start: Vec<f64>,
    /// Duration of every completed reference cycle, s.
    pub period: Vec<f64>,
    /// Start time of every reference cycle that began, s.
    pub ref_cycle_start: Vec<f64>,
    /// First window (1-based) from which hip RRMSE stays below its threshold.
    pub settle_cycle_hip: Option<usize>,
    /// First window (1-based) from which knee RRMSE stays below its threshold.
    pub settle_cycle_knee: Option<usize>,
    /// The thresholds used [hip, knee].
    pub settle_threshold: [f64; 2],
    /// Reference period 2π/Ω at the end of the run, s.
    pub final_period: f64,
    /// Desired period T_d, s.
    pub desired_period: f64,
    /// Cycles whose weight refit failed (the previous weights were kept), with the reason.
    pub fit_failures: Vec<(usize, String)>,
}

/// The first 1-based index from which every value stays below `thr`.
pub fn settle_index(values: &[f64], thr: f64) -> Option<usize> {
    let last_bad = values.iter().rposition(|v| v.is_nan() || *v >= thr);
    match last_bad {
        None if values.is_empty() => None,
        None => Some(1),
        Some(i) if i + 1 == values.len() => None,
        Some(i) => Some(i + 2),
    }
}

impl GaitMetrics {
    /// Collect the metrics of a finished run.
    pub fn new(
        cfg: &GaitConfig,
        windows: &WindowAccumulator,
        ref_cycle_start: &[f64],
        diverged_at: Option<f64>,
        fit_failures: Vec<(usize, String)>,
        final_omega: f64,
    ) -> Self {
        let r = windows.rrmse();
        let rrmse_hip: Vec<f64> = r.iter().map(|v| v[0]).collect();
        let rrmse_knee: Vec<f64> = r.iter().map(|v| v[1]).collect();
        let thr = [
            cfg.metrics.settle_threshold.hip,
            cfg.metrics.settle_threshold.knee,
        ];
        GaitMetrics {
            status: if diverged_at.is_some() {
                "diverged"
            } else {
                "ok"
            },
            diverged_at,
            settle_cycle_hip: settle_index(&rrmse_hip, thr[0]),
            settle_cycle_knee: settle_index(&rrmse_knee, thr[1]),
            window_start: (0..r.len())
                .map(|k| k as f64 * cfg.desired_period)
                .collect(),
            rrmse_hip,
            rrmse_knee,
            period: ref_cycle_start.windows(2).map(|w| w[1] - w[0]).collect(),
            ref_cycle_start: ref_cycle_start.to_vec(),
            settle_threshold: thr,
            final_period: std::f64::consts::TAU / final_omega,
            desired_period: cfg.desired_period,
            fit_failures,
        }
    }

    /// As a JSON object.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("metrics serialise")
    }

    /// Is the run finite and complete?
    pub fn ok(&self) -> bool {
        self.diverged_at.is_none()
    }
}

crate::lane_splice!(OpenWindows {
    period,
    k,
    sum_sq,
    n,
    min,
    max,
    last_step
});

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settle_index_cases() {
        assert_eq!(settle_index(&[0.3, 0.2, 0.05, 0.04], 0.1), Some(3));
        assert_eq!(settle_index(&[0.05, 0.04], 0.1), Some(1));
        assert_eq!(settle_index(&[0.05, 0.2], 0.1), None);
        assert_eq!(settle_index(&[], 0.1), None);
        assert_eq!(settle_index(&[0.05, f64::NAN, 0.01], 0.1), Some(3));
    }
}
