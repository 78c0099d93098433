//! Metrics of a body-weight-support run, `docs/model.md` §3.5: vertical force error
//! e = F_r cos θ − F_d (max and RMS; from the end of pretension, for the step over its last
//! second), rise and settling time of the pretension step, max |θ|, plate-2 excursion
//! x_r(t) − x_r(t_pre), emergency-stop and rope-slack events, actuator saturation per drive.
//! Accumulated online (recording off costs nothing more).

use serde::Serialize;

use super::safety::{Event, EventKind};
use crate::core::{Mask, Real};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Reached the end of the scenario.
    Ok,
    /// The state became non-finite or ran away.
    Diverged,
    /// Halted at a safety event (`bws.safety.halt`).
    Stopped,
}

/// Fraction of control ticks at the torque limit, per drive.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Saturation {
    /// Electric cylinder τ_m1.
    pub cylinder: f64,
    /// Winch τ_m2 (0 when braked).
    pub winch: f64,
    /// Gantry τ_m3.
    pub gantry: f64,
}

/// The metrics of one run: exactly the `metrics.json` object.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BwsMetrics {
    /// "ok", "diverged" or "stopped".
    pub status: Status,
    /// Time of divergence, s.
    pub diverged_at: Option<f64>,
    /// Time of a halting safety stop, s.
    pub stopped_at: Option<f64>,
    /// Scenario name.
    pub scenario: String,
    /// Position control on.
    pub position_control: bool,
    /// Simulated time reached, s.
    pub end_time: f64,
    /// Desired vertical force after the safety clamp, N.
    pub desired_force: f64,
    /// Max |F_r cos θ − F_d| over the analysis window, N.
    pub force_error_max: Option<f64>,
    /// RMS of F_r cos θ − F_d over the analysis window, N.
    pub force_error_rms: Option<f64>,
    /// Start of the force-error window, s (end of pretension; the step's last second).
    pub force_window_start: f64,
    /// Max |θ_x| over the analysis window, degrees.
    pub rope_angle_max_deg: f64,
    /// Min of x_r(t) − x_r(t_ref), m (t_ref = end of pretension, or 0 for the step).
    pub plate2_min: f64,
    /// Max of x_r(t) − x_r(t_ref), m.
    pub plate2_max: f64,
    /// Pretension step: from F_r cos θ first reaching 0.1 F_d to first reaching 0.9 F_d, s.
    pub rise_time: Option<f64>,
    /// Pretension step: the last time |e| exceeded the settling band, s.
    pub settle_time: Option<f64>,
    /// Pretension step: max |e| over its last second, N.
    pub steady_state_error: Option<f64>,
    /// Emergency-stop events.
    pub estops: Vec<Event>,
    /// Rope-slack events (Δs2 ≤ 0 after pretension).
    pub slack_events: Vec<Event>,
    /// Total time the rope was slack after pretension, s.
    pub slack_time: f64,
    /// Least rope force over the run, N (the rope never pushes: ≥ 0).
    pub rope_force_min: f64,
    /// Least rope stretch Δs2 after pretension, m (≤ 0: slack).
    pub rope_stretch_min: Option<f64>,
    /// Fraction of control ticks at the torque limit, per drive.
    pub saturation: Saturation,
    /// Control ticks run.
    pub control_ticks: u64,
}

impl BwsMetrics {
    /// The `metrics.json` object.
    pub fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("metrics serialise")
    }
}

/// Online accumulation of the metrics, for one configuration (`F` = `f64`) or for each lane of a
/// batch. Every update is masked by the lanes it applies to, so that a lane's figures are those
/// of its one-lane run bit for bit. Counts are kept as `F` (exact integers up to 2^53); an
/// unset time is NaN.
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulator<F: Real = f64> {
    /// End of pretension, s.
    pub pretension: F,
    /// Start of the force-error window, s.
    pub force_start: F,
    /// Start of the angle / plate window, s.
    pub window_start: F,
    /// Desired vertical force, N.
    pub f_d: F,
    /// Settling band, N.
    pub settle_band: F,
    /// Start of the step's steady-state window, s.
    pub steady_start: F,
    err_max: F,
    err_sq: F,
    err_n: F,
    tan_max: F,
    /// Plate-2 reference x_r(t_ref); NaN until set.
    plate_ref: F,
    plate_min: F,
    plate_max: F,
    /// First time F_r cos θ ≥ 0.1 F_d; NaN until then.
    t10: F,
    /// First time F_r cos θ ≥ 0.9 F_d; NaN until then.
    t90: F,
    settle: F,
    steady_max: F,
    steady_n: F,
    /// The rope-slack latch, per lane.
    slack: F::Mask,
    /// Rope-slack events, per lane.
    slack_events: Vec<Vec<Event>>,
    slack_time: F,
    f_r_min: F,
    stretch_min: F,
    sat: [F; 3],
    ticks: F,
}

/// The accumulator's constants of one configuration, before the lanes of a batch are gathered.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccumulatorSetup {
    /// End of pretension, s.
    pub pretension: f64,
    /// Run duration, s.
    pub duration: f64,
    /// Desired vertical force, N.
    pub f_d: f64,
    /// Settling band, N.
    pub settle_band: f64,
    /// Length of the step's steady-state window, s.
    pub steady: f64,
    /// Plate-2 position at t = 0, m (the reference of a run whose window starts at 0).
    pub plate0: f64,
}

impl<F: Real> Accumulator<F> {
    /// Lane `i` set up by `lane(i)`; a run whose window starts at 0 takes `plate0` as its
    /// plate-2 reference.
    pub fn gather(lane: impl Fn(usize) -> AccumulatorSetup) -> Self {
        let s: Vec<AccumulatorSetup> = (0..F::LANES).map(lane).collect();
        let g = |f: &dyn Fn(&AccumulatorSetup) -> f64| F::from_fn(|i| f(&s[i]));
        let has_motion = |s: &AccumulatorSetup| s.duration > s.pretension;
        let window_start = |s: &AccumulatorSetup| if has_motion(s) { s.pretension } else { 0.0 };
        Accumulator {
            pretension: g(&|s| s.pretension),
            force_start: g(&|s| {
                if has_motion(s) {
                    s.pretension
                } else {
                    (s.duration - s.steady).max(0.0)
                }
            }),
            window_start: g(&window_start),
            f_d: g(&|s| s.f_d),
            settle_band: g(&|s| s.settle_band),
            steady_start: g(&|s| (s.pretension.min(s.duration) - s.steady).max(0.0)),
            err_max: F::splat(0.0),
            err_sq: F::splat(0.0),
            err_n: F::splat(0.0),
            tan_max: F::splat(0.0),
            plate_ref: g(&|s| {
                if window_start(s) <= 0.0 {
                    s.plate0
                } else {
                    f64::NAN
                }
            }),
            plate_min: F::splat(0.0),
            plate_max: F::splat(0.0),
            t10: F::splat(f64::NAN),
            t90: F::splat(f64::NAN),
            settle: F::splat(0.0),
            steady_max: F::splat(0.0),
            steady_n: F::splat(0.0),
            slack: F::Mask::splat(false),
            slack_events: vec![Vec::new(); F::LANES],
            slack_time: F::splat(0.0),
            f_r_min: F::splat(f64::INFINITY),
            stretch_min: F::splat(f64::INFINITY),
            sat: [F::splat(0.0); 3],
            ticks: F::splat(0.0),
        }
    }

    /// Observe the plant of the lanes in `on` after the step ending at `t` (each lane's time; step
    /// length `dt`);
    /// `tan` = tan θ_x.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    pub fn observe(&mut self, on: F::Mask, t: F, dt: f64, f_r: F, cos: F, tan: F, x_r: F, ds2: F) {
        let tt = t;
        let f_v = f_r * cos;
        let e = f_v - self.f_d; // e = F_r cos θ − F_d
        let ea = e.abs();
        self.f_r_min = F::select(on, self.f_r_min.min_num(f_r), self.f_r_min);
        let pre = tt.le(self.pretension + 1e-12);
        let in_pre = on & pre;
        if in_pre.any() {
            // The pretension step, from t = 0.
            let m = in_pre & self.t10.is_nan() & f_v.ge(self.f_d * 0.1);
            self.t10 = F::select(m, tt, self.t10);
            let m = in_pre & self.t90.is_nan() & f_v.ge(self.f_d * 0.9);
            self.t90 = F::select(m, tt, self.t90);
            let m = in_pre & ea.gt(self.settle_band);
            self.settle = F::select(m, tt, self.settle);
            let m = in_pre & tt.ge(self.steady_start);
            self.steady_max = F::select(m, self.steady_max.max_num(ea), self.steady_max);
            self.steady_n = F::select(m, self.steady_n + 1.0, self.steady_n);
        }
        let post = on & !pre;
        if post.any() {
            // After pretension: rope slack.
            self.stretch_min = F::select(post, self.stretch_min.min_num(ds2), self.stretch_min);
            let slack = post & ds2.le(F::splat(0.0));
            self.slack_time = F::select(slack, self.slack_time + dt, self.slack_time);
            // An event at the onset: latched until the rope is taut again.
            let onset = slack & !self.slack;
            if onset.any() {
                for (i, events) in self.slack_events.iter_mut().enumerate() {
                    if onset.lane(i) {
                        events.push(Event {
                            time: t.lane(i),
                            kind: EventKind::RopeSlack,
                        });
                    }
                }
            }
            self.slack = slack | (!post & self.slack); // slack ⊂ post
        }
        let m = on & tt.ge(self.force_start - 1e-12);
        if m.any() {
            self.err_max = F::select(m, self.err_max.max_num(ea), self.err_max);
            self.err_sq = F::select(m, self.err_sq + e * e, self.err_sq);
            self.err_n = F::select(m, self.err_n + 1.0, self.err_n);
        }
        let m = on & tt.ge(self.window_start - 1e-12);
        if m.any() {
            self.tan_max = F::select(m, self.tan_max.max_num(tan.abs()), self.tan_max);
            self.plate_ref = F::select(m & self.plate_ref.is_nan(), x_r, self.plate_ref);
            let d = x_r - self.plate_ref;
            self.plate_min = F::select(m, self.plate_min.min_num(d), self.plate_min);
            self.plate_max = F::select(m, self.plate_max.max_num(d), self.plate_max);
        }
    }

    /// Count one control tick of the lanes in `on`, with the drives at their limits in
    /// `saturated`.
    #[inline(always)]
    pub fn tick(&mut self, on: F::Mask, saturated: [F::Mask; 3]) {
        self.ticks = F::select(on, self.ticks + 1.0, self.ticks);
        for (n, s) in self.sat.iter_mut().zip(saturated) {
            *n = F::select(on & s, *n + 1.0, *n);
        }
    }

    /// The final metrics of lane `i`.
    #[allow(clippy::too_many_arguments)]
    pub fn finish(
        &mut self,
        i: usize,
        status: Status,
        end_time: f64,
        diverged_at: Option<f64>,
        stopped_at: Option<f64>,
        scenario: &str,
        position_control: bool,
        estops: Vec<Event>,
    ) -> BwsMetrics {
        let ticks = self.ticks.lane(i);
        let frac = |n: F| {
            if ticks == 0.0 {
                0.0
            } else {
                n.lane(i) / ticks
            }
        };
        let err_n = self.err_n.lane(i);
        let has_err = err_n > 0.0;
        let pretension = self.pretension.lane(i);
        let reached_pretension = end_time >= pretension - 1e-9;
        let (t10, t90) = (self.t10.lane(i), self.t90.lane(i));
        let f_r_min = self.f_r_min.lane(i);
        let stretch_min = self.stretch_min.lane(i);
        BwsMetrics {
            status,
            diverged_at,
            stopped_at,
            scenario: scenario.to_string(),
            position_control,
            end_time,
            desired_force: self.f_d.lane(i),
            force_error_max: has_err.then_some(self.err_max.lane(i)),
            force_error_rms: has_err.then(|| (self.err_sq.lane(i) / err_n).sqrt()),
            force_window_start: self.force_start.lane(i),
            // max |θ| = atan(max |tan θ|)
            rope_angle_max_deg: self.tan_max.lane(i).atan().to_degrees(),
            plate2_min: self.plate_min.lane(i),
            plate2_max: self.plate_max.lane(i),
            rise_time: (!t10.is_nan() && !t90.is_nan()).then_some(t90 - t10),
            settle_time: reached_pretension.then_some(self.settle.lane(i)),
            steady_state_error: (reached_pretension && self.steady_n.lane(i) > 0.0)
                .then_some(self.steady_max.lane(i)),
            estops,
            slack_events: std::mem::take(&mut self.slack_events[i]),
            slack_time: self.slack_time.lane(i),
            rope_force_min: if f_r_min.is_finite() { f_r_min } else { 0.0 },
            rope_stretch_min: stretch_min.is_finite().then_some(stretch_min),
            saturation: Saturation {
                cylinder: frac(self.sat[0]),
                winch: frac(self.sat[1]),
                gantry: frac(self.sat[2]),
            },
            control_ticks: ticks as u64,
        }
    }
}

crate::lane_splice!(Accumulator {
    pretension,
    force_start,
    window_start,
    f_d,
    settle_band,
    steady_start,
    err_max,
    err_sq,
    err_n,
    tan_max,
    plate_ref,
    plate_min,
    plate_max,
    t10,
    t90,
    settle,
    steady_max,
    steady_n,
    slack,
    slack_events,
    slack_time,
    f_r_min,
    stretch_min,
    sat,
    ticks
});
