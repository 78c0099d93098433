//! The scenarios of \[B\] §4.1 (`docs/model.md` §3.4): the patient's prescribed motion
//! (x_p, z_p and their derivatives) after a pretension of F_d from a just-taut rope.
//!
//! - step: the pretension alone, patient at rest;
//! - squat: linear ramps down Δz, hold, up, hold;
//! - walk: τ = t − t_pre, s(u) = 3u² − 2u³ (u = τ/onset, clamped to [0, 1]; raw onset: s = 1),
//!   x_p = s·(v τ + A sin 2πfτ), z_p = z_p0 + s·B sin 2πfτ, derivatives by the product rule;
//! - csv: t (from the end of pretension), x_p, z_p, linearly interpolated; velocity and
//!   acceleration by finite differences, held at the ends;
//! - sampled: a motion computed elsewhere (the coupled gait of [`crate::full`]) on a uniform
//!   grid with its derivatives, cubic Hermite between samples (no configuration kind: built in
//!   code and passed to [`crate::bws::simulation::simulate_scenario`]).

mod sample;
mod sampled;
mod tabulated;

use super::config::{BwsConfig, ScenarioKind, SquatConfig, WalkConfig};

pub use sample::{PatientLanes, PatientSample, MAX_STEPS};
pub use sampled::Sampled;
pub use tabulated::{CsvError, Tabulated};

/// A patient motion: plain data, evaluated as a pure function of time.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// At rest.
    Rest,
    /// Squat ramps.
    Squat(SquatConfig),
    /// Walking.
    Walk(WalkConfig),
    /// From a CSV.
    Tabulated(Tabulated),
    /// Sampled with derivatives (the coupled gait), cubic Hermite.
    Sampled(Sampled),
}

/// The scenario: pretension, then a motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Pretension duration t_pre, s.
    pub pretension: f64,
    /// Initial patient height z_p0, m.
    pub z0: f64,
    /// The motion after pretension.
    pub motion: Motion,
    /// Total simulated duration, s.
    pub duration: f64,
}

impl Scenario {
    /// Build the scenario of `cfg` (reads the CSV if any).
    pub fn new(cfg: &BwsConfig) -> Result<Self, CsvError> {
        let s = &cfg.scenario;
        let motion = match s.kind {
            ScenarioKind::Step => Motion::Rest,
            ScenarioKind::Squat => Motion::Squat(s.squat),
            ScenarioKind::Walk => Motion::Walk(s.walk),
            ScenarioKind::Csv => {
                Motion::Tabulated(Tabulated::read(&s.csv.path, (0.0, cfg.gantry.height))?)
            }
        };
        let duration = match &motion {
            Motion::Tabulated(tab) => s.pretension + tab.end().max(0.0),
            _ => cfg.duration(),
        };
        // The same step limit as the configuration's for the other scenarios, known here only
        // once the CSV is read.
        let steps = duration / cfg.control.plant_step;
        if let (Motion::Tabulated(tab), false) = (&motion, steps <= MAX_STEPS) {
            return Err(CsvError::TooLong {
                path: s.csv.path.clone(),
                end: tab.end(),
                steps,
                plant_step: cfg.control.plant_step,
            });
        }
        Ok(Scenario {
            pretension: s.pretension,
            z0: cfg.patient.z0,
            motion,
            duration,
        })
    }

    /// Patient position (x_p, z_p) at time `t` (the plant needs no more).
    #[inline]
    pub fn position(&self, t: f64) -> (f64, f64) {
        let tau = t - self.pretension;
        match &self.motion {
            Motion::Tabulated(tab) => tab.position(tau),
            Motion::Sampled(m) => m.position(tau),
            _ if tau <= 0.0 => (0.0, self.z0),
            Motion::Rest => (0.0, self.z0),
            Motion::Squat(q) => (0.0, self.z0 + squat(q, tau).0),
            Motion::Walk(w) => walk_position(w, tau, self.z0),
        }
    }

    /// Patient position, velocity and acceleration at time `t`.
    pub fn sample(&self, t: f64) -> PatientSample {
        let tau = t - self.pretension;
        match &self.motion {
            Motion::Tabulated(tab) => tab.sample(tau),
            Motion::Sampled(m) => m.sample(tau),
            _ if tau <= 0.0 => PatientSample {
                z: self.z0,
                ..Default::default()
            },
            Motion::Rest => PatientSample {
                z: self.z0,
                ..Default::default()
            },
            Motion::Squat(q) => {
                let (dz, zd) = squat(q, tau);
                PatientSample {
                    z: self.z0 + dz,
                    zd,
                    ..Default::default()
                }
            }
            Motion::Walk(w) => {
                let mut s = walk(w, tau);
                s.z += self.z0;
                s
            }
        }
    }
}

/// Squat height change and its rate at τ after pretension: linear ramps.
fn squat(q: &SquatConfig, tau: f64) -> (f64, f64) {
    let v_down = q.depth / q.down;
    let v_up = q.depth / q.up;
    let t1 = q.down;
    let t2 = t1 + q.hold;
    let t3 = t2 + q.up;
    if tau < t1 {
        (-v_down * tau, -v_down)
    } else if tau < t2 {
        (-q.depth, 0.0)
    } else if tau < t3 {
        (-q.depth + v_up * (tau - t2), v_up)
    } else {
        (0.0, 0.0)
    }
}

/// Walking position (x_p, z_p) at τ ≥ 0 after pretension (no derivatives: the plant's input).
#[inline]
fn walk_position(w: &WalkConfig, tau: f64, z0: f64) -> (f64, f64) {
    let s = if w.smooth_onset && tau < w.onset {
        let u = tau / w.onset;
        u * u * (3.0 - 2.0 * u) // s(u) = 3u² − 2u³
    } else {
        1.0
    };
    let sn = (std::f64::consts::TAU * w.frequency * tau).sin();
    (
        s * (w.speed * tau + w.sway_amplitude * sn),
        z0 + s * w.bob_amplitude * sn,
    )
}

/// Walking offsets (z relative to z_p0) at τ ≥ 0 after pretension.
#[inline]
fn walk(w: &WalkConfig, tau: f64) -> PatientSample {
    // Smooth onset s(u) = 3u² − 2u³ with its τ-derivatives; raw onset s = 1.
    let (s, sd, sdd) = if w.smooth_onset && tau < w.onset {
        let u = tau / w.onset;
        (
            u * u * (3.0 - 2.0 * u),
            6.0 * u * (1.0 - u) / w.onset,
            (6.0 - 12.0 * u) / (w.onset * w.onset),
        )
    } else {
        (1.0, 0.0, 0.0)
    };
    let om = std::f64::consts::TAU * w.frequency;
    let (sn, cs) = (om * tau).sin_cos();
    let g = w.speed * tau + w.sway_amplitude * sn; // v τ + A sin ωτ
    let gd = w.speed + w.sway_amplitude * om * cs;
    let gdd = -w.sway_amplitude * om * om * sn;
    let b = w.bob_amplitude * sn;
    let bd = w.bob_amplitude * om * cs;
    PatientSample {
        x: s * g,
        xd: sd * g + s * gd,
        xdd: sdd * g + 2.0 * sd * gd + s * gdd,
        z: s * b,
        zd: sd * b + s * bd,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn walk_derivatives_match_finite_differences() {
        // Central differences with h = 1e-5 s agree with the product rule to 1e-5 (m/s, m/s²).
        let cfg = {
            let mut c = BwsConfig::default();
            c.scenario.kind = ScenarioKind::Walk;
            c
        };
        let sc = Scenario::new(&cfg).unwrap();
        let h = 1e-5;
        for &t in &[5.1, 5.3, 5.45, 6.0, 9.7] {
            let s = sc.sample(t);
            let (xp, _) = sc.position(t + h);
            let (xm, _) = sc.position(t - h);
            assert!(((xp - xm) / (2.0 * h) - s.xd).abs() < 1e-5);
            let vp = sc.sample(t + h).xd;
            let vm = sc.sample(t - h).xd;
            assert!(((vp - vm) / (2.0 * h) - s.xdd).abs() < 1e-4);
        }
    }
}
