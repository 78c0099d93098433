//! What a gait run is made of, shared by the batch entry, the lanes and the step: the state's
//! dimension [`N`], a step's [`Signals`], the recorded [`TimeSeries`], the result [`GaitRun`],
//! a queued run ([`GaitJob`]), its steps and its initial weights. Of its sibling files it
//! imports only `model`, so the files that import it form no circle.

use crate::core::cap::{CapCheck, CappedAt};
use crate::core::Real;

use super::super::config::{GaitConfig, JOINTS};
use super::super::metrics::GaitMetrics;
use super::model::GaitModel;

/// The state's dimension.
pub(super) const N: usize = 9;

/// Everything of one step that is not state: the signals the adaptation and the output need
/// (per lane in a batch).
#[derive(Debug, Clone, Copy)]
pub struct Signals<F: Real = f64> {
    /// Desired y_d, rad, per joint.
    pub y_d: [F; 2],
    /// Desired ẏ_d, rad/s.
    pub yd_d: [F; 2],
    /// Reference velocity ẏ_r = Ω z, rad/s.
    pub yd_r: [F; 2],
    /// Reference acceleration ÿ_r = Ω ż, rad/s².
    pub ydd_r: [F; 2],
    /// Joint acceleration q̈, rad/s².
    pub qdd: [F; 2],
    /// Robot torque τ_r, N·m.
    pub tau_r: [F; 2],
    /// Human torque τ_h, N·m.
    pub tau_h: [F; 2],
}

impl<F: Real> Default for Signals<F> {
    #[inline(always)]
    fn default() -> Self {
        let z = [F::splat(0.0); 2];
        Signals {
            y_d: z,
            yd_d: z,
            yd_r: z,
            ydd_r: z,
            qdd: z,
            tau_r: z,
            tau_h: z,
        }
    }
}

/// A recorded time series, one row per step (t = 0 included).
#[derive(Debug, Clone, Default)]
pub struct TimeSeries {
    /// s.
    pub t: Vec<f64>,
    /// Oscillator phase φ, rad (unwrapped).
    pub phi: Vec<f64>,
    /// Ω, rad/s.
    pub omega: Vec<f64>,
    /// Phase deviation Δs of the period adaptation's source, rad.
    pub delta_s: Vec<f64>,
    /// Per joint [hip, knee]: desired, reference, angle, velocity, robot and human torque.
    pub joints: [JointSeries; 2],
}

impl TimeSeries {
    /// Empty columns with room for `rows` rows (a run's steps + 1: no reallocation while
    /// recording).
    pub fn with_capacity(rows: usize) -> Self {
        let v = || Vec::with_capacity(rows);
        let joint = || JointSeries {
            y_d: v(),
            y_r: v(),
            q: v(),
            qd: v(),
            tau_r: v(),
            tau_h: v(),
        };
        TimeSeries {
            t: v(),
            phi: v(),
            omega: v(),
            delta_s: v(),
            joints: [joint(), joint()],
        }
    }
}

/// One joint's columns.
#[derive(Debug, Clone, Default)]
pub struct JointSeries {
    /// y_d, rad.
    pub y_d: Vec<f64>,
    /// y_r, rad.
    pub y_r: Vec<f64>,
    /// q, rad.
    pub q: Vec<f64>,
    /// q̇, rad/s.
    pub qd: Vec<f64>,
    /// τ_r, N·m.
    pub tau_r: Vec<f64>,
    /// τ_h, N·m.
    pub tau_h: Vec<f64>,
}

/// The result of one gait run.
#[derive(Debug, Clone)]
pub struct GaitRun {
    /// Per-window and per-cycle metrics.
    pub metrics: GaitMetrics,
    /// Time series, when recorded.
    pub timeseries: Option<TimeSeries>,
    /// Final weights [hip, knee].
    pub weights: [Vec<f64>; 2],
    /// The weights after every waveform adaptation, in cycle order.
    pub weight_history: Vec<[Vec<f64>; 2]>,
    /// Where the run was capped ([`crate::core::cap`]), if it was.
    pub capped: Option<CappedAt>,
}

impl GaitRun {
    /// The metrics as the `metrics.json` object.
    pub fn metrics_json(&self) -> serde_json::Value {
        let mut m = self.metrics.to_json();
        if let Some(c) = self.capped {
            crate::core::cap::mark_capped(&mut m, c);
        }
        m
    }
}

/// The weights of the initial references. An infeasible constrained fit here is a configuration
/// error: no reference meets the limits.
pub fn initial_weights(model: &GaitModel, omega: f64) -> anyhow::Result<[Vec<f64>; 2]> {
    let mut out = [Vec::new(), Vec::new()];
    for (j, slot) in out.iter_mut().enumerate() {
        *slot = model
            .fit_fourier(j, &model.initial[j], omega)
            .map_err(|e| crate::config::ConfigError::Invalid {
                origin: crate::config::Origin::Default,
                key: format!("gait.constraints.limits.{}", JOINTS[j]),
                message: format!("the initial reference cannot be fitted: {e}"),
            })?;
    }
    Ok(out)
}

/// The steps of a run: round(duration / dt).
pub(in crate::gait) fn steps(cfg: &GaitConfig) -> usize {
    (cfg.duration / cfg.dt).round() as usize
}

/// A gait run queued for a lane: its model and cap rule.
pub(in crate::gait) type GaitJob<'m> = (&'m GaitModel, Option<&'m CapCheck<'m>>);
