//! Configuration of the nonlinear oscillator (G1–G4) and of how its kernel weights are fitted
//! to a trajectory (G5–G8, `docs/model.md` §1.2). Each section checks its own ranges beside its fields.

use serde::{Deserialize, Serialize};

use crate::config::{Checker, Range, Validate};

/// The nonlinear oscillator (G1–G4); hip and knee share φ and Ω.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OscillatorConfig {
    /// Number of Gaussian kernels N (≥ 2).
    pub kernels: usize,
    /// Kernel width h (dimensionless; \[G\]: h = 2.5 N).
    pub width: f64,
    /// α (dimensionless).
    pub alpha: f64,
    /// β (dimensionless).
    pub beta: f64,
    /// g, the oscillator's attractor, rad (not gravity).
    pub goal: f64,
    /// r, amplitude scale (dimensionless).
    pub amplitude: f64,
    /// Lower clamp of Ω, rad/s †.
    pub omega_min: f64,
    /// Evaluate the forcing by the exact N-kernel sum instead of the fast interpolated table
    /// (slow; for checking).
    pub exact_forcing: bool,
}

impl Default for OscillatorConfig {
    fn default() -> Self {
        OscillatorConfig {
            kernels: 100,
            width: 250.0,
            alpha: 4.0,
            beta: 1.0,
            goal: 0.0,
            amplitude: 1.0,
            omega_min: 0.5,
            exact_forcing: false,
        }
    }
}

impl Validate for OscillatorConfig {
    fn validate(&self, c: &mut Checker) {
        c.int("kernels", self.kernels as i64, 2, Some(10_000));
        c.range("width", self.width, Range::POSITIVE);
        c.range("alpha", self.alpha, Range::POSITIVE);
        c.range("beta", self.beta, Range::POSITIVE);
        c.range("goal", self.goal, Range::Closed(-10.0, 10.0));
        c.range("amplitude", self.amplitude, Range::POSITIVE);
        // Ω = 2π/T: a clamp at or below the fastest gait cycle's (T = 0.5 s).
        c.range(
            "omega_min",
            self.omega_min,
            Range::OpenClosed(0.0, 4.0 * std::f64::consts::PI),
        );
    }
}

/// How the kernel weights are fitted to a trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitMethod {
    /// \[G\] eq. (8): w_i = f_target(c_i)/r.
    Eq8,
    /// Least squares over all samples.
    LeastSquares,
    /// Least squares with smoothness and a clinician's limits, a QP solved by clarabel.
    Constrained,
}

/// Weight fitting (G5–G8, `docs/model.md` §1.2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FitConfig {
    /// `eq8` (paper) or `least_squares`.
    pub method: FitMethod,
    /// Points of the dense phase grid on which the initial reference is evaluated.
    pub initial_grid: usize,
}

impl Default for FitConfig {
    fn default() -> Self {
        FitConfig {
            method: FitMethod::Eq8,
            initial_grid: 2000,
        }
    }
}

impl Validate for FitConfig {
    fn validate(&self, c: &mut Checker) {
        c.int(
            "initial_grid",
            self.initial_grid as i64,
            16,
            Some(1_000_000),
        )
    }
}
