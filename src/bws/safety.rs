//! Safety monitor of the body-weight support, \[B\] (B11–B14), `docs/model.md` §2.4: the
//! unloading ratio c = F_d/(m g) within [c_min, c_max] (F_d = min(scheduled F_d, c_max m g)),
//! the rope angle within θ_max = atan(F_latm/F_d) (B12–B13: F_lat = F_d tan θ ≤ F_latm), the
//! vertical force within a band of F_d, plate 2 within its range around s0. Checked from the end
//! of pretension. A violation is an event with its time and kind, recorded once when it begins
//! and again only after the limit has been met in between.

use serde::Serialize;

use crate::core::{Gather, Mask, Real};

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

/// The safety limits of one configuration (`F` = `f64`) or of each lane of a batch, and their
/// latches: an event is recorded at the onset of each violation (latched until the limit is
/// met again).
#[derive(Debug, Clone, PartialEq)]
pub struct SafetyMonitor<F: Real = f64> {
    /// The limits, per lane.
    limits: SafetyLimits<F>,
    /// Rope angle, force band, plate range, unloading ratio: violated at the last check.
    latches: [F::Mask; 4],
    /// Events so far, per lane.
    events: Vec<Vec<Event>>,
}

/// The limits of one configuration (`F` = `f64`, before the lanes of a batch are gathered) or
/// of each lane of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits<F: Real = f64> {
    /// tan θ_max = F_latm / F_d (θ_max = atan(F_latm/F_d)).
    tan_max: F,
    /// Force band, N.
    force_band: F,
    /// Plate-2 range, m.
    plate_range: F,
    /// Plate-2 centre s0 (x_r,d), m.
    plate_centre: F,
    /// Is the requested unloading ratio outside [c_min, c_max]? (B11)
    ratio_out_of_range: F::Mask,
    /// Checks begin at this time (end of pretension), s.
    start: F,
}

impl SafetyLimits {
    /// Limits for the clamped desired force `f_d`, checked from `start` (end of pretension).
    pub fn new(
        cfg: &super::config::BwsConfig,
        f_d: f64,
        ratio_out_of_range: bool,
        start: f64,
    ) -> Self {
        SafetyLimits {
            tan_max: cfg.safety.lateral_force_max / f_d, // (B12–B13) tan θ_max = F_latm/F_d
            force_band: cfg.safety.force_band,
            plate_range: cfg.safety.plate_range,
            plate_centre: cfg.elastic.plate1_initial + cfg.elastic.spring_free_length,
            ratio_out_of_range,
            start,
        }
    }
}

impl<F: Real> SafetyMonitor<F> {
    /// Lane `i` with the limits `lane(i)`.
    pub fn gather(lane: impl Fn(usize) -> SafetyLimits) -> Self {
        SafetyMonitor {
            limits: Gather::gather(lane),
            latches: [F::Mask::splat(false); 4],
            events: vec![Vec::new(); F::LANES],
        }
    }

    /// Check the limits of the lanes in `on` at time `t` (each lane's; `tan_theta` = tan θ_x; |θ| > θ_max ⇔
    /// |tan θ| > tan θ_max for |θ| < 90°); returns the lanes where an event began.
    #[inline(always)]
    pub fn check(&mut self, on: F::Mask, t: F, tan_theta: F, force_error: F, x_r: F) -> F::Mask {
        let on = on & t.ge(self.limits.start);
        if !on.any() {
            return on;
        }
        let violated = [
            tan_theta.abs().gt(self.limits.tan_max),
            force_error.abs().gt(self.limits.force_band),
            (x_r - self.limits.plate_centre)
                .abs()
                .gt(self.limits.plate_range),
            self.limits.ratio_out_of_range,
        ];
        let kinds = [
            EventKind::RopeAngle,
            EventKind::ForceBand,
            EventKind::PlateRange,
            EventKind::UnloadingRatio,
        ];
        let mut any = F::Mask::splat(false);
        for ((latch, v), kind) in self.latches.iter_mut().zip(violated).zip(kinds) {
            let v = on & v;
            let onset = v & !*latch;
            *latch = v | (!on & *latch);
            if onset.any() {
                for (i, events) in self.events.iter_mut().enumerate() {
                    if onset.lane(i) {
                        events.push(Event {
                            time: t.lane(i),
                            kind,
                        });
                    }
                }
                any = any | onset;
            }
        }
        any
    }

    /// Lane `i`'s events so far.
    pub fn events(&self, i: usize) -> &[Event] {
        &self.events[i]
    }

    /// Lane `i`'s events, taken out.
    pub fn take_events(&mut self, i: usize) -> Vec<Event> {
        std::mem::take(&mut self.events[i])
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

crate::lane_fields!(SafetyLimits {
    lanes: [
        tan_max,
        force_band,
        plate_range,
        plate_centre,
        ratio_out_of_range,
        start
    ],
});
crate::lane_splice!(SafetyMonitor {
    limits,
    latches,
    events
});
