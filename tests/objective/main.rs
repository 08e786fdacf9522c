//! The design objective, one test binary: the objective over an envelope, its certified bound
//! and the robust (fleet and tolerance) objective. Each file below is one module; the helpers
//! they share live in tests/common/.

#[path = "../common/mod.rs"]
mod common;

mod certify;
mod contact_filter;
mod objective;
mod robust;
mod track_worst;
mod wheel_roughness;
