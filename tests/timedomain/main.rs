//! The time-domain model, one test binary: the moving-load simulation against closed forms and
//! the frequency model, the verification runs of a study and the pattern winners' time-domain
//! checks. Each file below is one module; the helpers they share live in tests/common/.

#[path = "../common/mod.rs"]
mod common;

mod batch;
mod cancel;
mod fd_reference;
mod pattern_td;
mod timedomain;
mod verify_td;
mod wheel_roughness;
