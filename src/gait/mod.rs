//! Gait-trajectory adaptation [G] (Luo, Hou, Wang, Peng, 2016): a Gaussian-kernel nonlinear
//! oscillator generates the hip and knee references of a lower-limb exoskeleton; once per gait
//! cycle the waveform is adapted from the tracking error and, per phase window, the period from
//! the area of the phase-deviation curve; a two-link human–robot leg closes the loop.
//! Equations: `MODEL.md` §1.

pub mod config;

pub use config::{Condition, GaitConfig};
