//! Regression against what is committed: every golden study re-checked, every paper claim
//! reproduced, and the layering of the source tree. One test crate.

mod golden;
mod layering;
mod reproduce;
