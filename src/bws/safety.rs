//! Safety monitor of the body-weight support, [B] (B11–B14), `docs/model.md` §2.4: the
//! unloading ratio c = F_d/(m g) within [c_min, c_max] (F_d = min(scheduled F_d, c_max m g)),
//! the rope angle within θ_max = atan(F_latm/F_d) (B12–B13: F_lat = F_d tan θ ≤ F_latm), the
//! vertical force within a band of F_d, plate 2 within its range around s0. Checked from the end
//! of pretension. A violation is an event with its time and kind, recorded once when it begins
//! and again only after the limit has been met in between.

use serde::Serialize;

/// What was violated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// |θ_x| > θ_max (B12–B13).
    RopeAngle,
    /// |F_r cos θ − F_d| above the force band.
    ForceBand,
    /// |x_r − s0| above the plate-2 range.
    PlateRange,
    /// c = F_d/(m g) outside [c_min, c_max] (B11).
    UnloadingRatio,
    /// The rope went slack (Δs2 ≤ 0) — reported, not an emergency stop.
    RopeSlack,
}

/// One event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Event {
    /// Time of onset, s.
    pub time: f64,
    /// Kind.
    pub kind: EventKind,
}

/// Records an event at the onset of each violation (latched until the limit is met again).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Latch {
    active: bool,
}

impl Latch {
    /// Returns true at the onset of a violation.
    #[inline]
    pub fn check(&mut self, violated: bool) -> bool {
        let onset = violated && !self.active;
        self.active = violated;
        onset
    }
}

/// The safety limits and their latches.
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyMonitor {
    /// θ_max, rad.
    pub theta_max: f64,
    /// tan θ_max = F_latm / F_d.
    tan_max: f64,
    /// Force band, N.
    pub force_band: f64,
    /// Plate-2 range, m.
    pub plate_range: f64,
    /// Plate-2 centre s0 (x_r,d), m.
    pub plate_centre: f64,
    /// Is the requested unloading ratio outside [c_min, c_max]?
    pub ratio_out_of_range: bool,
    /// Checks begin at this time (end of pretension), s.
    pub start: f64,
    latches: [Latch; 4],
    /// Events so far.
    pub events: Vec<Event>,
}

impl SafetyMonitor {
    /// Limits for the clamped desired force `f_d`.
    pub fn new(
        cfg: &super::config::BwsConfig,
        f_d: f64,
        ratio_out_of_range: bool,
        start: f64,
    ) -> Self {
        SafetyMonitor {
            theta_max: (cfg.safety.lateral_force_max / f_d).atan(), // θ_max = atan(F_latm/F_d)
            tan_max: cfg.safety.lateral_force_max / f_d,
            force_band: cfg.safety.force_band,
            plate_range: cfg.safety.plate_range,
            plate_centre: cfg.elastic.plate1_initial + cfg.elastic.spring_free_length,
            ratio_out_of_range,
            start,
            latches: [Latch::default(); 4],
            events: Vec::new(),
        }
    }

    /// Check the limits at time `t` (`tan_theta` = tan θ_x; |θ| > θ_max ⇔ |tan θ| > tan θ_max
    /// for |θ| < 90°); returns true if an event began.
    #[inline]
    pub fn check(&mut self, t: f64, tan_theta: f64, force_error: f64, x_r: f64) -> bool {
        if t < self.start {
            return false;
        }
        let checks = [
            (EventKind::RopeAngle, tan_theta.abs() > self.tan_max),
            (EventKind::ForceBand, force_error.abs() > self.force_band),
            (
                EventKind::PlateRange,
                (x_r - self.plate_centre).abs() > self.plate_range,
            ),
            (EventKind::UnloadingRatio, self.ratio_out_of_range),
        ];
        let mut any = false;
        for (latch, (kind, violated)) in self.latches.iter_mut().zip(checks) {
            if latch.check(violated) {
                self.events.push(Event { time: t, kind });
                any = true;
            }
        }
        any
    }
}

/// The clamped desired force and whether the requested ratio c = F_d/(m g) was outside
/// [c_min, c_max] (B11): F_d = min(scheduled F_d, c_max m g).
pub fn clamp_desired_force(cfg: &super::config::BwsConfig) -> (f64, bool) {
    let weight = cfg.patient.mass * cfg.patient.gravity;
    let c = cfg.desired_force / weight;
    let out = c < cfg.safety.c_min || c > cfg.safety.c_max;
    (cfg.desired_force.min(cfg.safety.c_max * weight), out)
}
