//! What a BWS run is made of, shared by the batch entry, the step, the lanes and their inputs:
//! the recorded series ([`BwsSeries`]), the result ([`BwsRun`]) and a run queued for a lane
//! ([`BwsJob`]). It imports none of its sibling files, so the files that import it form no
//! circle.

use std::sync::Arc;

use serde::Serialize;

use super::super::config::BwsConfig;
use super::super::metrics::BwsMetrics;
use super::super::motion_table::MotionTable;
use super::super::plant::{PlantState, Torques};
use super::super::scenario::Scenario;
use crate::core::cap::{CapCheck, CappedAt};

/// The recorded time series, one row per control tick (the metrics are sampled there too).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct BwsSeries {
    /// t, s.
    pub t: Vec<f64>,
    /// x_p, m.
    pub x_p: Vec<f64>,
    /// z_p, m.
    pub z_p: Vec<f64>,
    /// Gantry x, m.
    pub x: Vec<f64>,
    /// Rope angle θ_x, rad.
    pub theta: Vec<f64>,
    /// Rope force F_r, N.
    pub f_r: Vec<f64>,
    /// Desired vertical force F_d, N.
    pub f_d: Vec<f64>,
    /// Spring force F_s (each spring), N.
    pub f_s: Vec<f64>,
    /// Plate 1 x_l, m.
    pub x_l: Vec<f64>,
    /// Plate 2 x_r, m.
    pub x_r: Vec<f64>,
    /// Winch θ2, rad.
    pub theta2: Vec<f64>,
    /// Cylinder torque τ_m1 (applied), N·m.
    pub tau1: Vec<f64>,
    /// Winch torque τ_m2 (applied), N·m.
    pub tau2: Vec<f64>,
    /// Gantry torque τ_m3 (applied), N·m.
    pub tau3: Vec<f64>,
}

impl BwsSeries {
    /// (column name, values) in output order.
    pub fn columns(&self) -> Vec<(&'static str, &Vec<f64>)> {
        vec![
            ("t", &self.t),
            ("x_p", &self.x_p),
            ("z_p", &self.z_p),
            ("x", &self.x),
            ("theta", &self.theta),
            ("F_r", &self.f_r),
            ("F_d", &self.f_d),
            ("F_s", &self.f_s),
            ("x_l", &self.x_l),
            ("x_r", &self.x_r),
            ("theta2", &self.theta2),
            ("tau1", &self.tau1),
            ("tau2", &self.tau2),
            ("tau3", &self.tau3),
        ]
    }
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct BwsRun {
    /// The metrics (the `metrics.json` object).
    pub metrics: BwsMetrics,
    /// The time series, when recorded.
    pub series: Option<BwsSeries>,
    /// The final plant state.
    pub final_state: PlantState,
    /// The final applied torques.
    pub final_torques: Torques,
    /// Where the run was capped ([`crate::core::cap`]), if it was.
    pub capped: Option<CappedAt>,
}

impl BwsRun {
    /// The `metrics.json` object.
    pub fn to_json(&self) -> serde_json::Value {
        let mut m = self.metrics.to_json();
        if let Some(c) = self.capped {
            crate::core::cap::mark_capped(&mut m, c);
        }
        m
    }
}

/// One run queued for a lane: its configuration, scenario (and the scenario's number in the
/// batch: equal numbers, equal scenarios), scenario name, plant steps, motion table and cap
/// rule.
#[derive(Clone)]
pub(in crate::bws) struct BwsJob<'a> {
    pub(in crate::bws) cfg: &'a BwsConfig,
    pub(in crate::bws) scenario: &'a Scenario,
    pub(in crate::bws) name: &'a str,
    pub(in crate::bws) id: usize,
    pub(in crate::bws) steps: usize,
    pub(in crate::bws) table: Option<Arc<MotionTable>>,
    pub(in crate::bws) cap: Option<&'a CapCheck<'a>>,
}
