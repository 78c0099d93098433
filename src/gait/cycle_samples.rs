//! The samples of one reference cycle that the waveform adaptation (G9–G11) reads: the
//! reference and the actual joint motion at every step, indexed by oscillator phase.

/// One step's sample: φ, Ω, then per joint [hip, knee] the reference y, y′, y″ and the actual
/// q, q̇, q̈ (per lane in a batch).
pub type SampleRow<F = f64> = [F; 14];

/// Column of φ (unwrapped, rad) in a [`SampleRow`].
pub const PHI: usize = 0;
/// Column of Ω (rad/s).
pub const OMEGA: usize = 1;

/// Column of joint `j`'s reference y (y′, y″ follow).
pub const fn reference(j: usize) -> usize {
    2 + 6 * j
}

/// Column of joint `j`'s actual q (q̇, q̈ follow).
pub const fn actual(j: usize) -> usize {
    5 + 6 * j
}

/// The samples of one reference cycle, indexed by oscillator phase: one row per step, so that
/// a step appends one row.
#[derive(Debug, Clone, Default)]
pub struct CycleSamples {
    /// Per step: φ, Ω, and per joint the reference y, y′ = z, y″ = ż/Ω (phase domain) and the
    /// actual q, q̇, q̈ (time domain); the columns `PHI`, `OMEGA`, `reference`, `actual`.
    pub rows: Vec<SampleRow>,
}

impl CycleSamples {
    /// Column `c` of every sample.
    pub fn column(&self, c: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[c]).collect()
    }
}
