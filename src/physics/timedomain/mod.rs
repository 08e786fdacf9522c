//! Time-domain moving-train model (MODEL.md §8): the frequency model's rail,
//! supports, 10-DOF half vehicle and load cases, integrated in time with Zhai's explicit
//! method, with nonlinear Hertz contact (loss of contact counted) or its linearisation, a
//! seeded irregularity realisation, and a car that stands (`fixed`, the frequency model's
//! setting) or runs along the rail (`moving`).
//!
//! - [`rail`]: modal rail (unit-mass sine modes) on discrete pad or pad–sleeper–layer
//!   supports.
//! - [`integrate`]: Zhai's two-step method and its stability limit.
//! - [`irregularity`]: random-phase realisation of a [`crate::physics::spectra::Spectrum`].
//! - [`welch`]: Welch PSD, one-third-octave band means, harmonic fits.
//!
//! Entry points: [`Config`] (plain settings with documented defaults) → [`Plan::new`]
//! (validated, step chosen, everything that does not change precomputed) →
//! [`Plan::simulate`] (one realisation: time histories) or [`Plan::run`] (all realisations
//! in parallel, collected in order, then averaged: Welch PSDs and sleeper-passing lines).
//! [`moving_forces`] drives the same integrator with constant point forces (closed-form
//! checks). No I/O here.

mod config;
pub mod integrate;
pub mod irregularity;
mod plan;
pub mod rail;
mod seat;
mod stability;
mod system;
pub mod welch;

pub use config::{
    Config, ContactLaw, Observation, Setting, Start, DIVERGED_M, MAX_DURATION_S, MAX_MODES,
    MAX_REALISATIONS, MAX_STEPS,
};
pub use plan::{moving_forces, Analysis, Line, Plan, RunResult};
pub use stability::{contact_gram_bound, stability_limit, WheelPath};
pub use system::{ContactModel, Histories};
