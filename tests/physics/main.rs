//! The models' physics and the papers' claims: the gait oscillator, adaptation and leg, the BWS
//! plant, controllers and safety, the coupled full system, and every batch lane bit for bit its
//! one-lane run. One test crate (one binary) for all of them, so a clean build links once.

mod bws_behaviour;
mod bws_claims;
mod bws_config;
mod bws_physics;
mod full_coupling;
mod full_system;
mod gait_claims;
mod gait_constrained;
mod gait_model;
mod lanes_bws;
mod lanes_full;
mod lanes_gait;
