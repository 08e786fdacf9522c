//! What one evaluation returns: the worst case ([`Worst`]), the refinements that decided it
//! ([`Refinement`]), the design's result ([`DesignResult`]) with its robust statistics
//! ([`RobustStats`]), and the spread over tolerance samples ([`SampleSpread`]). Plain data,
//! serialised into `results.json`.

use serde::{Deserialize, Serialize};

use super::*;

/// What the robust objective adds to a design's result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobustStats {
    /// The nominal (regular-track) objective of each car, in the envelope's order.
    pub vehicles: Vec<(String, f64)>,
    /// The car with the largest nominal objective (empty without a fleet).
    pub worst_vehicle: String,
    /// The nominal objective: the worst car on the regular track, with samples evaluated
    /// with the car at the same positions along the track as the samples
    /// ([`crate::design::robust::Robust::layout`]).
    pub nominal: f64,
    /// How the samples become the objective.
    pub sample_stat: SampleStat,
    /// Seed of the samples.
    pub seed: u64,
    /// The value of each tolerance sample (worst over cars), in sample order; empty
    /// without samples.
    pub samples: Vec<f64>,
    /// Mean and percentiles of `samples` (statistic's unit; for a level in dB the mean is the
    /// energy mean, `crate::design::robust::sample_statistic_of`); `None` without samples.
    pub mean: Option<f64>,
    pub p10: Option<f64>,
    pub p50: Option<f64>,
    pub p90: Option<f64>,
    /// Fraction of the samples in which this design is the best of its sweep (filled in by
    /// [`crate::design::robust::prob_best`] once every design of the sweep is known).
    pub prob_best: Option<f64>,
}

/// Where the worst case of one position (or of the design) occurs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// Value of the statistic (unit: [`Statistic::unit`]).
    pub value: f64,
    /// Frequency of the peak, Hz (for band statistics: the frequency of the largest PSD).
    pub frequency_hz: f64,
    pub speed_kmh: f64,
    pub load: String,
    /// Offset of vehicle and observation point from the base setup, m.
    pub position_offset_m: f64,
    /// The certified upper bound of `value` over the continuous speed range
    /// ([`Envelope::certify`]; statistic's unit); `None` where no bound is derived.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub upper_bound: Option<f64>,
}

/// How one argmin refinement ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refinement {
    /// What was refined ("frequency", "speed", "pad_stiffness_n_per_m", …).
    pub variable: String,
    /// Bracket searched.
    pub bracket: [f64; 2],
    /// Best argument found.
    pub best: f64,
    pub iterations: u64,
    /// How the polish ended (argmin's reason, or no bracket at the band edge).
    pub termination: crate::design::optim::Termination,
}

/// The objective for one design.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignResult {
    pub sleepers: usize,
    pub spacing_m: f64,
    /// The objective: worst (or mean) over positions of the worst case over speed and load.
    pub value: f64,
    /// The worst case overall (for `mean`: the worst position's).
    pub worst: Worst,
    /// Worst case per position.
    pub per_position: Vec<Worst>,
    /// Grid statistic (unrefined) per position, load and speed: `grid[p][l][s]`.
    pub grid: Vec<Vec<Vec<f64>>>,
    /// The refinements that decided the worst case (the worst position's).
    pub refinements: Vec<Refinement>,
    /// Track factorisations of this design that fell back to the dense pivoting solver (a
    /// negligible block pivot): not silent, reported by the CLI and in
    /// `results.json`. Case files written before this field read as 0.
    #[serde(default)]
    pub dense_fallbacks: usize,
    /// The robust objective's statistics (fleet and tolerance samples,
    /// [`crate::design::robust`]); `None` for the plain objective, and then `value` is the
    /// plain objective.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustStats>,
    /// The certified upper bound of `value` over the continuous speed range (the worst, or
    /// the mean, of the positions' bounds; [`Envelope::certify`]), statistic's unit; `None`
    /// where no bound is derived.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub worst_upper_bound: Option<f64>,
}

/// The objective over seeded construction-tolerance samples of a design (the model's
/// `layout.perturbation`: sleeper positions and support stiffness).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SampleSpread {
    pub sleepers: usize,
    pub seed: u64,
    /// Objective of each sample, in sample order.
    pub values: Vec<f64>,
    pub mean: f64,
    /// Sample standard deviation (n − 1), 0 for one sample.
    pub std_dev: f64,
    pub min: f64,
    pub max: f64,
    /// The regular (unperturbed) track's objective, for comparison.
    pub nominal: f64,
}
