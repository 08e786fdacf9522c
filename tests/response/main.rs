//! The coupled vehicle–track response, one test binary: the coupled solve, the track decay
//! rates, the structural (static) checks and the rolling noise. Each file below is one module; the helpers they
//! share live in tests/common/.

#[path = "../common/mod.rs"]
mod common;

mod contact_filter;
mod coupled;
mod decay;
mod noise;
mod noise_statistic;
mod structure;
mod wheel_roughness;
