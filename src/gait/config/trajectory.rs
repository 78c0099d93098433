//! Configuration of the trajectories: the desired one y_d (`docs/model.md` §1.6, a Fourier table or a
//! normative CSV), the initial reference, and the spasm that bends the human's desired knee
//! trajectory. Each section checks its own ranges beside its fields.

use serde::{Deserialize, Serialize};

use super::JointPair;
use crate::config::{Checker, Range, Validate};

/// A Fourier series in degrees: y = a0 + Σ (a_k cos kφ + b_k sin kφ).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FourierDeg {
    /// Mean, degrees.
    pub a0: f64,
    /// Cosine coefficients a_1…a_n, degrees.
    pub a: Vec<f64>,
    /// Sine coefficients b_1…b_n, degrees.
    pub b: Vec<f64>,
}

impl Validate for FourierDeg {
    fn validate(&self, c: &mut Checker) {
        // Decided by both lists: the error blames the one set last.
        c.joint(
            &[("b", self.b.len() as f64), ("a", self.a.len() as f64)],
            self.a.len() == self.b.len(),
            "as many sine coefficients b as cosine coefficients a (the values are their counts)",
        );
        for (i, v) in self
            .a
            .iter()
            .chain(self.b.iter())
            .chain([&self.a0])
            .enumerate()
        {
            c.require(
                "a",
                v.is_finite(),
                v,
                &format!("finite coefficients (entry {i})"),
            );
        }
    }
}

/// Where the desired trajectory comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DesiredSource {
    /// The Fourier coefficients below (`docs/model.md` §1.6).
    Fourier,
    /// A CSV of the form of `data/gait_normative.csv`, fitted to a Fourier series.
    Csv,
}

/// The desired trajectory y_d (`docs/model.md` §1.6). φ = 2π t/T_d, 0 = heel strike.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DesiredConfig {
    /// `fourier` or `csv`.
    pub source: DesiredSource,
    /// Coefficients per joint, degrees.
    pub fourier: JointPair<FourierDeg>,
    /// CSV file (columns gait_cycle_pct, hip_flexion_mean_deg, …, knee_flexion_mean_deg, …).
    pub csv: String,
    /// Order of the Fourier series fitted to the CSV.
    pub csv_order: usize,
}

impl Default for DesiredConfig {
    fn default() -> Self {
        DesiredConfig {
            source: DesiredSource::Fourier,
            fourier: JointPair {
                hip: FourierDeg {
                    a0: 15.206,
                    a: vec![19.393, -3.789, -0.625, 0.004],
                    b: vec![-1.239, -4.156, 1.874, -0.150],
                },
                knee: FourierDeg {
                    a0: 21.267,
                    a: vec![0.530, -15.076, -0.963, -0.313],
                    b: vec![-19.042, 5.145, 4.702, 0.002],
                },
            },
            csv: "data/gait_normative.csv".into(),
            csv_order: 4,
        }
    }
}

impl Validate for DesiredConfig {
    fn validate(&self, c: &mut Checker) {
        c.scope("fourier", |c| {
            let used = self.source == DesiredSource::Fourier;
            for (joint, f) in [("hip", &self.fourier.hip), ("knee", &self.fourier.knee)] {
                c.scope(joint, |c| {
                    // A constant y_d has no range: its RRMSE (G20) divides by max y_d − min y_d = 0.
                    c.require(
                        "a",
                        !used || f.a.iter().chain(f.b.iter()).any(|v| *v != 0.0),
                        format!("{:?}", f.a),
                        "a trajectory that varies: some a_k or b_k not 0 (the RRMSE divides by its range)",
                    );
                    f.validate(c);
                });
            }
        });
        c.int("csv_order", self.csv_order as i64, 1, Some(40));
    }
}

/// The initial reference waveform.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialWaveform {
    /// The desired waveform itself.
    Desired,
    /// "A different waveform" (`docs/model.md` §1.6): low harmonics of y_d, scaled and offset.
    Different,
}

/// The initial reference (`docs/model.md` §1.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct InitialConfig {
    /// `desired` or `different`.
    pub waveform: InitialWaveform,
    /// Harmonics of y_d kept (1…harmonics) †.
    pub harmonics: usize,
    /// Scale of the kept harmonics †.
    pub scale: f64,
    /// Offset added to a0 per joint, degrees † (−7.5 hip, +5.0 knee).
    pub offset_deg: JointPair<f64>,
}

impl Default for InitialConfig {
    fn default() -> Self {
        InitialConfig {
            waveform: InitialWaveform::Different,
            harmonics: 2,
            scale: 0.6,
            offset_deg: JointPair {
                hip: -7.5,
                knee: 5.0,
            },
        }
    }
}

impl Validate for InitialConfig {
    fn validate(&self, c: &mut Checker) {
        c.int("harmonics", self.harmonics as i64, 0, Some(100));
        c.range("scale", self.scale, Range::AtLeast(0.0));
    }
}

/// A spasm (`simulate gait --spasm`): during the chosen desired-period windows the human's
/// desired knee trajectory bulges to a larger flexion around its swing peak and the human knee
/// stiffens.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpasmConfig {
    /// Apply the spasm at all.
    pub enabled: bool,
    /// The windows (1-based, of length T_d) during which it acts.
    pub cycles: Vec<usize>,
    /// Extra knee flexion at the swing peak, degrees.
    pub knee_flexion_deg: f64,
    /// Width of the raised-cosine bulge, as a fraction of the cycle.
    pub width: f64,
    /// Factor on the human knee stiffness during the spasm.
    pub stiffness_scale: f64,
}

impl Default for SpasmConfig {
    fn default() -> Self {
        SpasmConfig {
            enabled: false,
            cycles: vec![6, 7],
            knee_flexion_deg: 30.0,
            width: 0.3,
            stiffness_scale: 3.0,
        }
    }
}

impl Validate for SpasmConfig {
    fn validate(&self, c: &mut Checker) {
        c.require(
            "cycles",
            self.cycles.iter().all(|&k| k >= 1),
            format!("{:?}", self.cycles),
            "window numbers >= 1",
        );
        c.range(
            "knee_flexion_deg",
            self.knee_flexion_deg,
            Range::Closed(-90.0, 90.0),
        );
        c.range("width", self.width, Range::OpenClosed(0.0, 1.0));
        c.range("stiffness_scale", self.stiffness_scale, Range::POSITIVE);
    }
}
