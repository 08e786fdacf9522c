//! The objective layer (paper §§4–5, MODEL.md §5): for one track design, the worst case of a
//! rail-response statistic over a speed envelope, a load envelope and, optionally, a position
//! envelope (vehicle and observation point moved together across one sleeper bay).
//!
//! Per design and position: one track factorisation per grid frequency gives the transfer
//! rows `t_j(ω)` of every load (the vehicle receptances per load are computed once per grid and
//! shared by every design); each speed then costs only phases and `G_r`. The peak on the grid
//! is refined between grid neighbours with argmin's Brent method, and the worst speed is
//! refined between its grid neighbours the same way, so a sharp resonance or a worst speed
//! between grid points is not missed.//!
//! The files: [`statistic`] (what is measured), [`envelope`] (the envelope and its
//! validation), [`positions`] (the car positions), [`result`] (what an evaluation returns),
//! [`checks`] (the input and grid checks), [`evaluator`] (the objective of one design),
//! `exact` (the exact-solve cache), [`noise`] (the worst sound power over the envelope), `scan` (the grid and sub-grid scan), `cubic` and
//! `phases` (its kernels), `polish` (the Brent polish), [`certify`] (the certified bound),
//! [`track_worst`] (the worst of one track over cars and positions, pruned) and [`bands`]
//! (band integrals). Every public item is re-exported here, so its path is
//! `crate::design::objective::Item`.

pub mod bands;
pub mod certify;
pub mod checks;
mod cubic;
pub mod envelope;
pub mod evaluator;
mod exact;
pub mod noise;
mod phases;
mod polish;
pub mod positions;
pub mod result;
mod scan;
pub mod statistic;
#[cfg(test)]
mod tests;
pub mod track_worst;

pub use crate::numerics::quadrature::trapezoid;
pub use bands::third_octave_bands;
pub use certify::CERT_MAX_SPLITS;
pub use checks::{check_grid, check_input_in_band, track_resonance, MAX_DF_PER_BANDWIDTH};
pub use envelope::{
    Envelope, DEFAULT_SAMPLES, DEFAULT_TRACK_SPAN_M, MAX_SAMPLES, MAX_TRACK_POSITIONS, MIN_CERTIFY,
    SUGGESTED_CERTIFY, TRACK_END_CLEARANCE_M,
};
pub use evaluator::Evaluator;
pub use noise::{worst_noise, worst_noise_requests, worst_noise_shared, NoiseCase, WorstNoise};
pub use positions::PositionLayout;
pub use result::{DesignResult, Refinement, RobustStats, SampleSpread, Worst};
pub use statistic::{PositionStat, SampleStat, Statistic};
pub use track_worst::{
    evaluate_sharing_stage, stage_cars, worst_over_cars, worst_over_staged, CarStage, TrackWorst,
    PRUNE_MARGIN,
};

use cubic::Cubic;
use evaluator::{grid_inputs, load_filters, GridStage};
use exact::{ExactSolve, MultiExact, SingleExact, TrackCache};
use phases::{grid_psd, put_phases, rows_by_part, Phases};
use scan::{Combo, Scan, ScanScratch, POLISH};
use statistic::weighted_input;
