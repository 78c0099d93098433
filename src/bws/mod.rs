//! Active body-weight support \[B\] (Yu, Yang, Sun, Zou, Wang, 2016): a single-rope gravity
//! offloading system with a gantry that follows the patient, a series-elastic unit (electric
//! cylinder, two springs, plate 2 on a 2:1 rope) that regulates the rope force, and a winch that
//! keeps plate 2 centred; three sliding-mode controllers, safety limits and the scenarios of
//! \[B\] §4. Equations: `docs/model.md` §2 (plant, reconstructed) and §3 (controllers).

pub mod cap;
pub mod config;
pub mod controllers;
pub mod filter;
pub mod friction;
pub mod metrics;
pub mod motion_table;
pub mod plant;
pub mod safety;
pub mod scenario;
pub mod simulation;

pub use config::{BwsConfig, ScenarioKind};
pub use metrics::{BwsMetrics, Saturation, Status};
pub use safety::{Event, EventKind};
pub use scenario::CsvError;
pub use simulation::{simulate, simulate_batch, simulate_batch_capped, BwsRun, BwsSeries};

/// Bytes of the time series a recorded run of `duration` seconds keeps ([`BwsSeries`]: 14
/// columns of f64, one row per control tick), for the memory bound of [`crate::core::memory`].
pub fn recorded_bytes(cfg: &BwsConfig, duration: f64) -> u64 {
    let tick = cfg.control.plant_step * cfg.control.steps_per_tick().unwrap_or(1) as f64;
    let rows = (duration / tick).floor() + 1.0;
    (rows * 14.0 * 8.0) as u64
}
