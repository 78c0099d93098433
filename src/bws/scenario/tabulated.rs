//! A tabulated patient motion ([`Tabulated`]): t, x_p, z_p read from a CSV file (or given),
//! linearly interpolated, velocity and acceleration by finite differences; and what can go
//! wrong reading it ([`CsvError`]).

use std::path::Path;

use super::sample::{PatientSample, MAX_STEPS};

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

    pub(super) fn position(&self, tau: f64) -> (f64, f64) {
        let (i, w) = self.locate(tau);
        (Self::lerp(&self.x, i, w), Self::lerp(&self.z, i, w))
    }

    pub(super) fn sample(&self, tau: f64) -> PatientSample {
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
