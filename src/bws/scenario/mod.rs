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

use std::path::Path;

use super::config::{BwsConfig, ScenarioKind, SquatConfig, WalkConfig};
use crate::core::{hermite_lanes, Real};

/// The patient's motion at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PatientSample {
    /// x_p, m.
    pub x: f64,
    /// ẋ_p, m/s.
    pub xd: f64,
    /// ẍ_p, m/s².
    pub xdd: f64,
    /// z_p, m.
    pub z: f64,
    /// ż_p, m/s.
    pub zd: f64,
}

/// The patient's motion at one instant in each lane of a batch: what the rope-angle law and
/// the recorded series read of a [`PatientSample`].
#[derive(Debug, Clone, Copy)]
pub struct PatientLanes<F: Real> {
    /// x_p, m.
    pub x: F,
    /// ẋ_p, m/s.
    pub xd: F,
    /// ẍ_p, m/s².
    pub xdd: F,
    /// z_p, m.
    pub z: F,
}

impl<F: Real> PatientLanes<F> {
    /// `p` in every lane.
    #[inline(always)]
    pub fn splat(p: &PatientSample) -> Self {
        PatientLanes {
            x: F::splat(p.x),
            xd: F::splat(p.xd),
            xdd: F::splat(p.xdd),
            z: F::splat(p.z),
        }
    }

    /// `p` in lane `i`.
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, p: &PatientSample) {
        self.x.set_lane(i, p.x);
        self.xd.set_lane(i, p.xd);
        self.xdd.set_lane(i, p.xdd);
        self.z.set_lane(i, p.z);
    }
}

/// The most plant steps one run may take (the configuration's limit for the other scenarios).
pub const MAX_STEPS: f64 = 1e8;

/// A CSV patient motion could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CsvError {
    /// The file could not be read.
    #[error("{path}: cannot read: {reason}")]
    Io {
        /// The file.
        path: String,
        /// Why.
        reason: std::io::Error,
    },
    /// A line is malformed.
    #[error("{path}:{line}: {message}")]
    Line {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The motion is too long for the plant step.
    #[error(
        "{path}: the motion ends at t = {end} s: {steps:.3e} plant steps of {plant_step} s; \
         the limit is {MAX_STEPS:.0e} steps (bws.control.plant_step)"
    )]
    TooLong {
        /// The file.
        path: String,
        /// Last time of the motion, s.
        end: f64,
        /// Steps the run would take.
        steps: f64,
        /// `bws.control.plant_step`, s.
        plant_step: f64,
    },
    /// Too few samples.
    #[error("{path}: needs at least 2 samples of t, x_p, z_p, found {found}")]
    TooShort {
        /// The file.
        path: String,
        /// Samples found.
        found: usize,
    },
}

/// Tabulated motion with per-sample velocity and acceleration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Tabulated {
    t: Vec<f64>,
    x: Vec<f64>,
    xd: Vec<f64>,
    xdd: Vec<f64>,
    z: Vec<f64>,
    zd: Vec<f64>,
}

impl Tabulated {
    /// From samples (t strictly increasing, at least 2).
    pub fn new(t: Vec<f64>, x: Vec<f64>, z: Vec<f64>) -> Self {
        let n = t.len();
        let diff = |v: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let (a, b) = if i == 0 {
                        (0, 1)
                    } else if i == n - 1 {
                        (n - 2, n - 1)
                    } else {
                        (i - 1, i + 1)
                    };
                    (v[b] - v[a]) / (t[b] - t[a])
                })
                .collect()
        };
        let xd = diff(&x);
        let xdd = diff(&xd);
        let zd = diff(&z);
        Tabulated {
            t,
            x,
            xd,
            xdd,
            z,
            zd,
        }
    }

    /// Read `t, x_p, z_p` rows (comma-separated; `#` comments; a non-numeric first row is a
    /// header). Every z_p must lie in `z_range` (open: the pelvis height between the floor and
    /// the gantry, the range of `bws.patient.z0`).
    pub fn read(path: &str, z_range: (f64, f64)) -> Result<Self, CsvError> {
        let text = std::fs::read_to_string(Path::new(path)).map_err(|reason| CsvError::Io {
            path: path.to_string(),
            reason,
        })?;
        let mut header_allowed = true;
        let (mut t, mut x, mut z) = (Vec::new(), Vec::new(), Vec::new());
        for (i, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            let nums: Result<Vec<f64>, _> = fields.iter().map(|f| f.parse::<f64>()).collect();
            let err = |message: String| CsvError::Line {
                path: path.to_string(),
                line: i + 1,
                message,
            };
            let nums = match nums {
                Ok(v) => v,
                Err(_) if header_allowed => {
                    header_allowed = false;
                    continue; // header
                }
                Err(_) => return Err(err(format!("not three numbers: {line:?}"))),
            };
            if nums.len() != 3 {
                return Err(err(format!(
                    "expected 3 columns t, x_p, z_p, found {}",
                    nums.len()
                )));
            }
            header_allowed = false;
            if !nums.iter().all(|v| v.is_finite()) {
                return Err(err("non-finite value".into()));
            }
            if !(nums[2] > z_range.0 && nums[2] < z_range.1) {
                return Err(err(format!(
                    "z_p = {} m; allowed: ({}, {}) (above the floor, below the gantry: \
                     bws.gantry.height)",
                    nums[2], z_range.0, z_range.1
                )));
            }
            if let Some(&last) = t.last() {
                if nums[0] <= last {
                    return Err(err(format!("t = {} does not increase", nums[0])));
                }
            }
            t.push(nums[0]);
            x.push(nums[1]);
            z.push(nums[2]);
        }
        if t.len() < 2 {
            return Err(CsvError::TooShort {
                path: path.to_string(),
                found: t.len(),
            });
        }
        Ok(Self::new(t, x, z))
    }

    fn locate(&self, tau: f64) -> (usize, f64) {
        let n = self.t.len();
        if tau <= self.t[0] {
            return (0, 0.0);
        }
        if tau >= self.t[n - 1] {
            return (n - 2, 1.0);
        }
        let i = self.t.partition_point(|&v| v <= tau) - 1;
        (i, (tau - self.t[i]) / (self.t[i + 1] - self.t[i]))
    }

    fn lerp(v: &[f64], i: usize, w: f64) -> f64 {
        v[i] + w * (v[i + 1] - v[i])
    }

    /// Duration from the first to the last sample, s.
    pub fn end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    fn position(&self, tau: f64) -> (f64, f64) {
        let (i, w) = self.locate(tau);
        (Self::lerp(&self.x, i, w), Self::lerp(&self.z, i, w))
    }

    fn sample(&self, tau: f64) -> PatientSample {
        let (i, w) = self.locate(tau);
        let inside = tau > self.t[0] && tau < self.end();
        PatientSample {
            x: Self::lerp(&self.x, i, w),
            xd: if inside {
                Self::lerp(&self.xd, i, w)
            } else {
                0.0
            },
            xdd: if inside {
                Self::lerp(&self.xdd, i, w)
            } else {
                0.0
            },
            z: Self::lerp(&self.z, i, w),
            zd: if inside {
                Self::lerp(&self.zd, i, w)
            } else {
                0.0
            },
        }
    }
}

/// Motion sampled on a uniform grid τ_k = k·dt (τ from the end of pretension) with its
/// derivatives: x_p and z_p by cubic Hermite from (value, first derivative) at the two
/// neighbouring samples, ẍ_p linearly interpolated. Before the first sample the patient rests at
/// it; after the last it rests at the last (derivatives zero outside).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Sampled {
    /// Sample spacing, s.
    pub dt: f64,
    /// x_p, m.
    pub x: Vec<f64>,
    /// ẋ_p, m/s.
    pub xd: Vec<f64>,
    /// ẍ_p, m/s².
    pub xdd: Vec<f64>,
    /// z_p, m.
    pub z: Vec<f64>,
    /// ż_p, m/s.
    pub zd: Vec<f64>,
}

impl Sampled {
    /// Duration from the first to the last sample, s.
    pub fn end(&self) -> f64 {
        self.dt * self.x.len().saturating_sub(1) as f64
    }

    /// Segment index and local coordinate u ∈ [0, 1]; None outside the samples.
    #[inline(always)]
    fn locate(&self, tau: f64) -> Option<(usize, f64)> {
        let n = self.x.len();
        if n < 2 || tau <= 0.0 {
            return None;
        }
        let s = tau / self.dt;
        let i = s.floor() as usize;
        if i >= n - 1 {
            return if s <= (n - 1) as f64 + 1e-9 {
                Some((n - 2, 1.0))
            } else {
                None
            };
        }
        Some((i, s - i as f64))
    }

    /// Cubic Hermite of (v, v̇) on segment i at u: value and time derivative.
    #[inline(always)]
    fn hermite(&self, v: &[f64], d: &[f64], i: usize, u: f64) -> (f64, f64) {
        crate::core::hermite(v, d, i, u, self.dt)
    }

    #[inline(always)]
    fn position(&self, tau: f64) -> (f64, f64) {
        match self.locate(tau) {
            Some((i, u)) => (
                self.hermite(&self.x, &self.xd, i, u).0,
                self.hermite(&self.z, &self.zd, i, u).0,
            ),
            None => self.rest(tau),
        }
    }

    /// Do `self` and `other` have one grid (spacing and sample count), so that a time falls
    /// on the same segment of both?
    pub fn same_grid(&self, other: &Sampled) -> bool {
        self.dt.to_bits() == other.dt.to_bits() && self.x.len() == other.x.len()
    }

    /// `Sampled::position` per lane, as [`Sampled::sample_lanes`].
    #[inline(always)]
    pub fn position_lanes<F: Real>(motions: &[&Sampled], tau: f64) -> (F, F) {
        // The position's arithmetic is the sample's; inlined, the unused velocity and
        // acceleration are dropped by the compiler.
        let p = Self::sample_lanes::<F>(motions, tau);
        (p.x, p.z)
    }

    /// `Sampled::sample` of lane l's motion `motions[l]` at τ, the motions on one grid
    /// ([`Sampled::same_grid`]): the segment located once, the Hermite in lanes (each lane's
    /// bits those of its own motion's sample).
    #[inline(always)]
    pub fn sample_lanes<F: Real>(motions: &[&Sampled], tau: f64) -> PatientLanes<F> {
        macro_rules! at {
            ($v:ident, $k:expr) => {
                F::from_fn(|l| motions[l].$v[$k])
            };
        }
        let m0 = motions[0];
        match m0.locate(tau) {
            Some((i, u)) => {
                let (x, xd) = hermite_lanes(
                    at!(x, i),
                    at!(x, i + 1),
                    at!(xd, i),
                    at!(xd, i + 1),
                    u,
                    m0.dt,
                );
                let (z, _) = hermite_lanes(
                    at!(z, i),
                    at!(z, i + 1),
                    at!(zd, i),
                    at!(zd, i + 1),
                    u,
                    m0.dt,
                );
                let (a0, a1) = (at!(xdd, i), at!(xdd, i + 1));
                PatientLanes {
                    x,
                    xd,
                    // as in `sample`: ẍ_p linearly interpolated
                    xdd: a0 + (a1 - a0) * u,
                    z,
                }
            }
            None => {
                let k = if tau <= 0.0 { 0 } else { m0.x.len() - 1 };
                PatientLanes {
                    x: at!(x, k),
                    xd: F::splat(0.0),
                    xdd: F::splat(0.0),
                    z: at!(z, k),
                }
            }
        }
    }

    fn rest(&self, tau: f64) -> (f64, f64) {
        let k = if tau <= 0.0 { 0 } else { self.x.len() - 1 };
        (self.x[k], self.z[k])
    }

    fn sample(&self, tau: f64) -> PatientSample {
        match self.locate(tau) {
            Some((i, u)) => {
                let (x, xd) = self.hermite(&self.x, &self.xd, i, u);
                let (z, zd) = self.hermite(&self.z, &self.zd, i, u);
                PatientSample {
                    x,
                    xd,
                    xdd: self.xdd[i] + u * (self.xdd[i + 1] - self.xdd[i]),
                    z,
                    zd,
                }
            }
            None => {
                let (x, z) = self.rest(tau);
                PatientSample {
                    x,
                    z,
                    ..Default::default()
                }
            }
        }
    }
}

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
