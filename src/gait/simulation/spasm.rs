//! The spasm of `gait.spasm`: during chosen windows of the desired period the desired knee
//! flexion bulges by a raised cosine centred on its swing peak, and the human knee stiffens.

use std::f64::consts::TAU;

use crate::gait::config::SpasmConfig;
use crate::gait::trajectory::Fourier;

/// The spasm of [`SpasmConfig`]: a raised-cosine bulge of the desired knee flexion centred on
/// its swing peak, with a stiffer human knee, during chosen windows of the desired period.
#[derive(Debug, Clone)]
pub(super) struct Spasm {
    windows: Vec<usize>,
    period: f64,
    amplitude: f64,
    centre: f64,
    half_width: f64,
    pub(super) stiffness_scale: f64,
}

impl Spasm {
    pub(super) fn new(cfg: &SpasmConfig, knee: &Fourier, period: f64) -> Self {
        // the swing peak: the maximum of the desired knee flexion
        let centre = (0..3600)
            .map(|i| i as f64 * TAU / 3600.0)
            .max_by(|a, b| knee.eval(*a)[0].total_cmp(&knee.eval(*b)[0]))
            .unwrap_or(0.0);
        Spasm {
            windows: cfg.cycles.clone(),
            period,
            amplitude: cfg.knee_flexion_deg.to_radians(),
            centre,
            half_width: cfg.width * std::f64::consts::PI,
            stiffness_scale: cfg.stiffness_scale,
        }
    }

    /// (Δy_d, Δẏ_d) of the knee at t, if the spasm acts then.
    #[inline]
    pub(super) fn offset(&self, t: f64) -> Option<(f64, f64)> {
        let window = (t / self.period).floor() as usize + 1;
        if !self.windows.contains(&window) {
            return None;
        }
        let phi = TAU * t / self.period;
        let u = (phi - self.centre + std::f64::consts::PI).rem_euclid(TAU) - std::f64::consts::PI;
        if u.abs() >= self.half_width {
            return Some((0.0, 0.0));
        }
        let k = std::f64::consts::PI / self.half_width;
        let dy = 0.5 * self.amplitude * (1.0 + (k * u).cos());
        let dyd = -0.5 * self.amplitude * k * (k * u).sin() * TAU / self.period;
        Some((dy, dyd))
    }
}
