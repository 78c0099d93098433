//! The claims of `docs/model.md` §4, each checked with its stated tolerance on the reproduced runs.

use std::collections::BTreeMap;

use serde::Serialize;

use super::Results;
use crate::bws::EventKind;
use crate::gait::GaitMetrics;

/// One claim: the paper's statement, the reproduced figures and whether they meet the tolerance.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// `G-1` … `B-6`.
    pub id: &'static str,
    /// What the paper says.
    pub statement: &'static str,
    /// rehabtune's tolerance.
    pub tolerance: &'static str,
    /// The reproduced figures, by name.
    pub values: BTreeMap<&'static str, f64>,
    /// The reproduced figure in words.
    pub figure: String,
    /// Within tolerance.
    pub pass: bool,
}

fn claim(
    id: &'static str,
    statement: &'static str,
    tolerance: &'static str,
    values: &[(&'static str, f64)],
    pass: bool,
) -> Claim {
    let figure = values
        .iter()
        .map(|(k, v)| format!("{k} = {}", fmt(*v)))
        .collect::<Vec<_>>()
        .join(", ");
    Claim {
        id,
        statement,
        tolerance,
        values: values.iter().copied().collect(),
        figure,
        pass,
    }
}

fn fmt(v: f64) -> String {
    if v.is_nan() {
        "n/a".into()
    } else if v != 0.0 && (v.abs() < 0.01 || v.abs() >= 1e4) {
        format!("{v:.3e}")
    } else {
        format!("{v:.4}")
    }
}

fn max_of(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(f64::NEG_INFINITY, f64::max)
}

/// (end time, period) of every completed reference cycle.
fn cycles(m: &GaitMetrics) -> Vec<(f64, f64)> {
    m.ref_cycle_start[1..]
        .iter()
        .copied()
        .zip(m.period.iter().copied())
        .collect()
}

/// Evaluate every claim of `docs/model.md` §4 on the results of [`super::experiments`].
pub fn evaluate(r: &Results) -> Vec<Claim> {
    let mut out = Vec::new();
    let c1 = r.gait("gait-c1");
    let (h1, h5, h6) = (c1.rrmse_hip[0], c1.rrmse_hip[4], c1.rrmse_hip[5]);
    out.push(claim(
        "G-1",
        "cond. 1 (T_d = T_r = 2 s, different waveform): hip RRMSE 0.22 → 0.06, stable by cycle 5",
        "cycle-1 hip 0.22 ± 0.02; hip ≤ 0.065 at cycles 5–6",
        &[("hip_cycle1", h1), ("hip_cycle5", h5), ("hip_cycle6", h6)],
        c1.ok() && (h1 - 0.22).abs() <= 0.02 && h5 <= 0.065 && h6 <= 0.065,
    ));
    let k1 = c1.rrmse_knee[0];
    let k9 = max_of(c1.rrmse_knee[8..].iter().copied());
    out.push(claim(
        "G-2",
        "cond. 1: knee RRMSE 0.17 → 0.02, stable by cycle 6",
        "cycle-1 knee 0.17 ± 0.02; knee ≤ 0.025 by cycle 9",
        &[("knee_cycle1", k1), ("knee_max_from_cycle9", k9)],
        c1.ok() && (k1 - 0.17).abs() <= 0.02 && k9 <= 0.025,
    ));
    let c2 = r.gait("gait-c2");
    let cy = cycles(c2);
    let from5 = max_of(cy.iter().skip(4).map(|(_, p)| (p - 2.0).abs()));
    let longest = max_of(c2.period.iter().copied());
    let after15 = max_of(
        cy.iter()
            .filter(|(e, _)| *e > 15.0)
            .map(|(_, p)| (p - 2.0).abs()),
    );
    out.push(claim(
        "G-3",
        "cond. 2 (same waveform, T_r0 = 1.5 s, T_d = 2 s): period reaches 2 s about cycle 5 with overshoot, stable after 15 s",
        "n_win = 2: every cycle from the 5th within ±0.05 s of 2 s, one above 2 s, every cycle ending after 15 s within ±0.01 s",
        &[
            ("max_dev_from_cycle5_s", from5),
            ("longest_period_s", longest),
            ("max_dev_after_15s_s", after15),
        ],
        c2.ok() && from5 <= 0.05 && longest > 2.0 && after15 <= 0.01,
    ));
    let c2p = r.gait("gait-c2-nwin32");
    let late: Vec<f64> = cycles(c2p)
        .into_iter()
        .filter(|(e, _)| (15.0..=30.0).contains(e))
        .map(|(_, p)| p)
        .collect();
    let ring = late
        .windows(2)
        .map(|w| (w[0] - w[1]).abs())
        .fold(f64::INFINITY, f64::min);
    out.push(claim(
        "G-3/32",
        "cond. 2 taken literally (ΔT_int = T/32): docs/model.md §1.4 — the lightly damped period loop rings ±0.1 s through 30 s",
        "n_win = 32: reported, and checked to ring: consecutive periods of cycles ending in 15–30 s differ by > 0.1 s",
        &[("min_consecutive_difference_s", ring)],
        c2p.ok() && late.len() >= 2 && ring > 0.1,
    ));
    let c3 = r.gait("gait-c3");
    let peak = max_of(c3.rrmse_hip[..5].iter().chain(&c3.rrmse_knee[..5]).copied());
    let hip11 = max_of(c3.rrmse_hip[10..].iter().copied());
    let knee12 = max_of(c3.rrmse_knee[11..].iter().copied());
    let p10 = max_of(c3.period.iter().skip(9).map(|p| (p - 2.0).abs()));
    out.push(claim(
        "G-4",
        "cond. 3 (both differ): RRMSE ≈ 0.45 at first → < 0.06, period tracked ≈ cycle 5, stable after cycle 10",
        "peak RRMSE over cycles 1–5 in 0.35–0.50; hip ≤ 0.075 over cycles 11–20, knee ≤ 0.03 from cycle 12; period within ±0.02 s from cycle 10",
        &[
            ("peak_rrmse_cycles1to5", peak),
            ("hip_max_cycles11to20", hip11),
            ("knee_max_from_cycle12", knee12),
            ("period_max_dev_from_cycle10_s", p10),
        ],
        c3.ok()
            && (0.35..=0.50).contains(&peak)
            && hip11 <= 0.075
            && knee12 <= 0.03
            && p10 <= 0.02,
    ));
    let (s_on, s_off) = (r.bws("bws-step"), r.bws("bws-step-nopc"));
    let v = |o: Option<f64>| o.unwrap_or(f64::NAN);
    let b1 = [s_on, s_off].iter().all(|m| {
        m.status == crate::bws::Status::Ok
            && v(m.settle_time) < 0.3
            && v(m.steady_state_error) < 1.0
    });
    out.push(claim(
        "B-1",
        "step: force reaches 600 N fast with very small steady-state error",
        "with and without position control: settle time < 0.3 s; steady-state error < 1 N",
        &[
            ("settle_s_pc", v(s_on.settle_time)),
            ("steady_error_N_pc", v(s_on.steady_state_error)),
            ("settle_s_nopc", v(s_off.settle_time)),
            ("steady_error_N_nopc", v(s_off.steady_state_error)),
        ],
        b1,
    ));
    let q_off = r.bws("bws-squat-nopc");
    let range_stop = q_off.estops.iter().any(|e| e.kind == EventKind::PlateRange);
    out.push(claim(
        "B-2",
        "squat without plate-position control: plate 2 moves ≈ −0.25 m (past its safe range)",
        "excursion min −0.25 ± 0.02 m; plate-range e-stop raised",
        &[
            ("plate2_min_m", q_off.plate2_min),
            ("plate_range_estop", if range_stop { 1.0 } else { 0.0 }),
        ],
        (q_off.plate2_min + 0.25).abs() <= 0.02 && range_stop,
    ));
    let q_on = r.bws("bws-squat");
    let exc = q_on.plate2_min.abs().max(q_on.plate2_max.abs());
    out.push(claim(
        "B-3",
        "squat with position control: plate 2 stays within 0.07 m",
        "max |excursion| ≤ 0.07 m",
        &[("max_abs_excursion_m", exc)],
        q_on.status == crate::bws::Status::Ok && exc <= 0.07,
    ));
    let (w_on, w_off) = (r.bws("bws-walk"), r.bws("bws-walk-nopc"));
    out.push(claim(
        "B-4",
        "walking: rope angle kept very small",
        "max θ ≤ 0.1°",
        &[("rope_angle_max_deg", w_on.rope_angle_max_deg)],
        w_on.status == crate::bws::Status::Ok && w_on.rope_angle_max_deg <= 0.1,
    ));
    let (e_on, e_off) = (v(w_on.force_error_max), v(w_off.force_error_max));
    out.push(claim(
        "B-5",
        "walking with position control: vertical force within ±2.5 N",
        "max error ≤ 2.5 N at the default plate-2 friction",
        &[("force_error_max_N", e_on)],
        e_on <= 2.5,
    ));
    out.push(claim(
        "B-6",
        "position control improves force accuracy slightly",
        "max error with ≤ without",
        &[("with_pc_N", e_on), ("without_pc_N", e_off)],
        e_on <= e_off,
    ));
    out
}
