//! # sleeper-spacing
//!
//! Frequency-domain vertical vehicle–track coupled dynamics for choosing railway sleeper
//! spacing (after Zou, Wen & Sun, *Study on the urban rail transit sleeper spacing considering
//! vehicle system*; conventions fixed by `shared/MODEL.md`).
//!
//! Code map (see `ARCHITECTURE.md`):
//! - [`model`]: plain serde parameter data (paper Table 1 defaults), validation.
//! - [`beam`]: exact Euler–Bernoulli and Timoshenko segment dynamic stiffness, transfer
//!   matrices, and the static elements they tend to.
//! - [`track`]: exact receptance of a rail on discrete supports (block-tridiagonal solve).
//! - [`periodic`]: Floquet waves of a support bay, semi-infinite periodic track ends.
//! - [`modal`]: the paper's modal-superposition method, for cross-checks and benches.
//! - [`vehicle`]: 10-DOF half vehicle and its wheelset receptance.
//! - [`contact`]: linearised Hertz contact stiffness.
//! - [`coupled`]: the wheel–rail coupled solve, transfers and rail PSD.
//! - [`spectra`]: irregularity spectra.
//! - [`timedomain`]: time-domain moving train (Zhai's method, Hertz contact, modal rail).
//! - [`simulate_cli`]: the `sleeper simulate` command.
//! - [`study`]: TOML study files → validated model (the only I/O-free parser; file reading
//!   happens in the CLI).
#![deny(clippy::float_cmp)]
// `!(x > 0.0)` is the NaN-rejecting form of a range check, used on purpose in validation.
#![allow(clippy::neg_cmp_op_on_partial_ord)]
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used))]

pub mod batch;
pub mod beam;
pub mod cli;
pub mod contact;
pub mod coupled;
pub mod decay;
pub mod error;
pub mod figures;
pub mod modal;
pub mod model;
pub mod objective;
pub mod periodic;
pub mod plot;
pub mod report;
pub mod search;
pub mod simulate_cli;
pub mod spectra;
pub mod study;
pub mod timedomain;
pub mod track;
pub mod vehicle;

/// Complex double, `faer::c64` and `num_complex::Complex<f64>` are the same type.
pub type C64 = num_complex::Complex<f64>;

/// Gravitational acceleration used for static wheel loads, m/s² (MODEL.md §3, paper eq. 5).
pub const G_ACCEL: f64 = 9.8;
