//! # rehabtune
//!
//! Simulation and gain tuning of two rehabilitation-robot systems, both from Acta Automatica
//! Sinica 42(12), 2016:
//!
//! - [`gait`]: gait-trajectory adaptation with a Gaussian-kernel nonlinear oscillator driving a
//!   two-link human–robot leg (Luo, Hou, Wang, Peng) — "\[G\]";
//! - [`bws`]: an active body-weight support with a series-elastic unit and three sliding-mode
//!   controllers (Yu, Yang, Sun, Zou, Wang) — "\[B\]".
//!
//! - [`full`]: the two together, the adapted gait driving the body-weight support.
//!
//! Both are built on the fixed-step hybrid simulation core in [`core`] and configured by one tree,
//! [`Config`] (`gait.*`, `bws.*`, `full.*`), layered and checked by the machinery of [`config`].
//! Results leave through [`output`], are drawn by [`plot`] and gathered into one HTML page per
//! study or `reproduce` run by [`report`]; models never depend on any of them.

pub mod bws;
pub mod cli;
pub mod config;
pub mod core;
pub mod full;
pub mod gait;
pub mod output;
pub mod plot;
pub mod report;
pub mod reproduce;
pub mod tune;

pub use full::Config;
