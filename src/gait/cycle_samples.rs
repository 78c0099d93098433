//! The samples of one reference cycle that the waveform adaptation (G9–G11) reads: the
//! reference and the actual joint motion at every step, indexed by oscillator phase.

/// The samples of one reference cycle, indexed by oscillator phase.
#[derive(Debug, Clone, Default)]
pub struct CycleSamples {
    /// Oscillator phase φ (unwrapped), rad.
    pub phi: Vec<f64>,
    /// Ω at the sample, rad/s.
    pub omega: Vec<f64>,
    /// Per joint: reference y, y′ = z, y″ = ż/Ω (phase domain).
    pub reference: [[Vec<f64>; 3]; 2],
    /// Per joint: actual q, q̇, q̈ (time domain).
    pub actual: [[Vec<f64>; 3]; 2],
}

impl CycleSamples {
    /// Empty for the next cycle.
    pub(crate) fn clear(&mut self) {
        self.phi.clear();
        self.omega.clear();
        for j in 0..2 {
            for k in 0..3 {
                self.reference[j][k].clear();
                self.actual[j][k].clear();
            }
        }
    }

    /// Append one sample: the phase φ, Ω, and per joint the reference (y, y′, y″) and the
    /// actual (q, q̇, q̈).
    pub(crate) fn push(
        &mut self,
        phi: f64,
        omega: f64,
        reference: [[f64; 3]; 2],
        actual: [[f64; 3]; 2],
    ) {
        self.phi.push(phi);
        self.omega.push(omega);
        for j in 0..2 {
            for k in 0..3 {
                self.reference[j][k].push(reference[j][k]);
                self.actual[j][k].push(actual[j][k]);
            }
        }
    }
}
