//! Metrics of a body-weight-support run, `docs/model.md` §3.5: vertical force error
//! e = F_r cos θ − F_d (max and RMS; from the end of pretension, for the step over its last
//! second), rise and settling time of the pretension step, max |θ|, plate-2 excursion
//! x_r(t) − x_r(t_pre), emergency-stop and rope-slack events, actuator saturation per drive.
//! Accumulated online (recording off costs nothing more).

use serde::Serialize;

use super::safety::{Event, EventKind, Latch};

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

/// Online accumulation of the metrics.
#[derive(Debug, Clone, PartialEq)]
pub struct Accumulator {
    /// End of pretension, s.
    pub pretension: f64,
    /// Start of the force-error window, s.
    pub force_start: f64,
    /// Start of the angle / plate window, s.
    pub window_start: f64,
    /// Desired vertical force, N.
    pub f_d: f64,
    /// Settling band, N.
    pub settle_band: f64,
    /// Start of the step's steady-state window, s.
    pub steady_start: f64,
    err_max: f64,
    err_sq: f64,
    err_n: u64,
    tan_max: f64,
    plate_ref: Option<f64>,
    plate_min: f64,
    plate_max: f64,
    t10: Option<f64>,
    t90: Option<f64>,
    settle: f64,
    steady_max: f64,
    steady_n: u64,
    slack: Latch,
    /// Rope-slack events.
    pub slack_events: Vec<Event>,
    slack_time: f64,
    f_r_min: f64,
    stretch_min: f64,
    sat: [u64; 3],
    ticks: u64,
}

impl Accumulator {
    /// For a run of `duration` s whose pretension ends at `pretension` s.
    pub fn new(pretension: f64, duration: f64, f_d: f64, settle_band: f64, steady: f64) -> Self {
        let has_motion = duration > pretension;
        Accumulator {
            pretension,
            force_start: if has_motion {
                pretension
            } else {
                (duration - steady).max(0.0)
            },
            window_start: if has_motion { pretension } else { 0.0 },
            f_d,
            settle_band,
            steady_start: (pretension.min(duration) - steady).max(0.0),
            err_max: 0.0,
            err_sq: 0.0,
            err_n: 0,
            tan_max: 0.0,
            plate_ref: None,
            plate_min: 0.0,
            plate_max: 0.0,
            t10: None,
            t90: None,
            settle: 0.0,
            steady_max: 0.0,
            steady_n: 0,
            slack: Latch::default(),
            slack_events: Vec::new(),
            slack_time: 0.0,
            f_r_min: f64::INFINITY,
            stretch_min: f64::INFINITY,
            sat: [0; 3],
            ticks: 0,
        }
    }

    /// Observe the plant after the step ending at `t` (step length `dt`); `tan` = tan θ_x.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn observe(&mut self, t: f64, dt: f64, f_r: f64, cos: f64, tan: f64, x_r: f64, ds2: f64) {
        let f_v = f_r * cos;
        let e = f_v - self.f_d; // e = F_r cos θ − F_d
        self.f_r_min = self.f_r_min.min(f_r);
        if t <= self.pretension + 1e-12 {
            // The pretension step, from t = 0.
            if self.t10.is_none() && f_v >= 0.1 * self.f_d {
                self.t10 = Some(t);
            }
            if self.t90.is_none() && f_v >= 0.9 * self.f_d {
                self.t90 = Some(t);
            }
            if e.abs() > self.settle_band {
                self.settle = t;
            }
            if t >= self.steady_start {
                self.steady_max = self.steady_max.max(e.abs());
                self.steady_n += 1;
            }
        } else {
            // After pretension: rope slack.
            self.stretch_min = self.stretch_min.min(ds2);
            let slack = ds2 <= 0.0;
            if slack {
                self.slack_time += dt;
            }
            if self.slack.check(slack) {
                self.slack_events.push(Event {
                    time: t,
                    kind: EventKind::RopeSlack,
                });
            }
        }
        if t >= self.force_start - 1e-12 {
            self.err_max = self.err_max.max(e.abs());
            self.err_sq += e * e;
            self.err_n += 1;
        }
        if t >= self.window_start - 1e-12 {
            self.tan_max = self.tan_max.max(tan.abs());
            let r = *self.plate_ref.get_or_insert(x_r);
            let d = x_r - r;
            self.plate_min = self.plate_min.min(d);
            self.plate_max = self.plate_max.max(d);
        }
    }

    /// Plate-2 reference at t = 0 for a run whose window starts at 0.
    pub fn set_plate_reference(&mut self, x_r: f64) {
        if self.window_start <= 0.0 {
            self.plate_ref = Some(x_r);
        }
    }

    /// Count one control tick with the drives at their limits.
    #[inline]
    pub fn tick(&mut self, saturated: [bool; 3]) {
        self.ticks += 1;
        for (n, s) in self.sat.iter_mut().zip(saturated) {
            *n += s as u64;
        }
    }

    /// The final metrics.
    #[allow(clippy::too_many_arguments)]
    pub fn finish(
        &self,
        status: Status,
        end_time: f64,
        diverged_at: Option<f64>,
        stopped_at: Option<f64>,
        scenario: &str,
        position_control: bool,
        estops: Vec<Event>,
    ) -> BwsMetrics {
        let frac = |n: u64| {
            if self.ticks == 0 {
                0.0
            } else {
                n as f64 / self.ticks as f64
            }
        };
        let has_err = self.err_n > 0;
        let reached_pretension = end_time >= self.pretension - 1e-9;
        BwsMetrics {
            status,
            diverged_at,
            stopped_at,
            scenario: scenario.to_string(),
            position_control,
            end_time,
            desired_force: self.f_d,
            force_error_max: has_err.then_some(self.err_max),
            force_error_rms: has_err.then(|| (self.err_sq / self.err_n as f64).sqrt()),
            force_window_start: self.force_start,
            rope_angle_max_deg: self.tan_max.atan().to_degrees(), // max |θ| = atan(max |tan θ|)
            plate2_min: self.plate_min,
            plate2_max: self.plate_max,
            rise_time: match (self.t10, self.t90) {
                (Some(a), Some(b)) => Some(b - a),
                _ => None,
            },
            settle_time: reached_pretension.then_some(self.settle),
            steady_state_error: (reached_pretension && self.steady_n > 0)
                .then_some(self.steady_max),
            estops,
            slack_events: self.slack_events.clone(),
            slack_time: self.slack_time,
            rope_force_min: if self.f_r_min.is_finite() {
                self.f_r_min
            } else {
                0.0
            },
            rope_stretch_min: self.stretch_min.is_finite().then_some(self.stretch_min),
            saturation: Saturation {
                cylinder: frac(self.sat[0]),
                winch: frac(self.sat[1]),
                gantry: frac(self.sat[2]),
            },
            control_ticks: self.ticks,
        }
    }
}
