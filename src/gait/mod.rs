//! Gait-trajectory adaptation \[G\] (Luo, Hou, Wang, Peng, 2016): a Gaussian-kernel nonlinear
//! oscillator generates the hip and knee references of a lower-limb exoskeleton; once per gait
//! cycle the waveform is adapted from the tracking error and, per phase window, the period from
//! the area of the phase-deviation curve; a two-link human–robot leg closes the loop.
//! Equations: `docs/model.md` §1.

pub mod adaptation;
pub mod cap;
pub mod config;
pub mod constrained;
pub mod cycle_samples;
pub mod fitting;
pub mod leg;
pub mod metrics;
pub mod oscillator;
pub mod simulation;
pub mod trajectory;

pub use config::{Condition, GaitConfig};
pub use metrics::GaitMetrics;
pub use simulation::{
    simulate, simulate_batch, simulate_batch_capped, simulate_model, simulate_models_batch,
    GaitModel, GaitRun, TimeSeries,
};

use config::{DesiredConfig, DesiredSource};
use trajectory::{Fourier, Normative};

/// The desired trajectories [hip, knee] of the configuration (Fourier table or fitted CSV).
pub fn desired_trajectories(cfg: &DesiredConfig) -> anyhow::Result<[Fourier; 2]> {
    match cfg.source {
        DesiredSource::Fourier => Ok([
            Fourier::from_degrees(&cfg.fourier.hip),
            Fourier::from_degrees(&cfg.fourier.knee),
        ]),
        DesiredSource::Csv => {
            let path = std::path::Path::new(&cfg.csv);
            let data = Normative::read(path).map_err(|e| crate::config::ConfigError::Invalid {
                origin: crate::config::Origin::File(path.to_path_buf()),
                key: "gait.desired.csv".into(),
                message: e.to_string(),
            })?;
            let zero = |_: f64| 0.0;
            Ok([
                data.hip.fit(cfg.csv_order, &zero),
                data.knee.fit(cfg.csv_order, &zero),
            ])
        }
    }
}

/// Bytes of the time series a recorded run keeps ([`TimeSeries`]: 16 columns of f64, one row
/// per step, t = 0 included), for the memory bound of [`crate::core::memory`].
pub fn recorded_bytes(cfg: &GaitConfig) -> u64 {
    let rows = (cfg.duration / cfg.dt).round() + 1.0;
    (rows * 16.0 * 8.0) as u64
}
