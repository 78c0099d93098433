//! The command line as a user meets it: bad input refused before any output (one table per
//! interface), hostile inputs and the failure classes, figures and reports. One test crate.

#[path = "../plot_support/mod.rs"]
mod plot_support;
#[path = "../tune_common/mod.rs"]
mod tune_common;

mod bad_input;
mod config_errors;
mod full_cli;
mod hostile;
mod plot_bws;
mod plot_gait;
mod plot_study;
mod report;
