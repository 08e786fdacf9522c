//! The operating envelope ([`Envelope`]: speeds, loads, band, grid, positions, samples,
//! fleet, certification) with its defaults (the paper, §§4–5) and its validation against a
//! model. Every refusal names the `envelope.` field, the rule and the value given.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::design::rules;
use crate::error::InvalidInput;
use crate::physics::model::Model;
use crate::physics::spectra::Spectrum;

use super::*;

/// The operating envelope and the objective's settings. Defaults: the paper (§§4–5).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Envelope {
    /// Speeds, km/h, each > 0, ascending. Default 5, 10, …, 80 (paper: up to 80 km/h).
    pub speeds_kmh: Vec<f64>,
    /// Load-case names (from the model's load cases). Default: all of them (AW0–AW3).
    pub loads: Vec<String>,
    /// Optional weights, one per load (in `loads` order, or the model's when `loads` is
    /// empty), each ≥ 0 with a positive sum: the objective becomes the weighted mean over
    /// loads of each load's worst case. Default empty: the worst over loads.
    pub load_weights: Vec<f64>,
    /// Frequency band, Hz. Default 500–2000 (first pinned–pinned band, paper §3).
    pub band_hz: [f64; 2],
    /// Frequency grid step, Hz, > 0. Default 1.
    pub df_hz: f64,
    /// Positions across one bay (1 = the paper's fixed geometry). Default 1.
    pub positions: usize,
    /// Worst or mean over the positions. Default worst.
    pub position_stat: PositionStat,
    /// The statistic. Default the PSD peak.
    pub statistic: Statistic,
    /// Refine the peak frequency and the worst speed with Brent. Default true.
    pub refine: bool,
    /// Construction-tolerance samples per design ([`crate::design::robust`]), in
    /// 1..=[`MAX_SAMPLES`]; needs a tolerance (`layout.tolerance` or `layout.perturbation`).
    /// Default none: the nominal track only, or [`DEFAULT_SAMPLES`] when the model states a
    /// tolerance.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub samples: Option<usize>,
    /// Seed of the tolerance samples (common random numbers across designs). Default 1.
    pub seed: u64,
    /// The statistic over the samples that becomes the objective. Default the mean (the
    /// energy mean of the levels for a statistic in dB).
    pub sample_stat: SampleStat,
    /// Cars of the fleet envelope (`[[model.vehicles]]` names or presets,
    /// [`crate::physics::fleet`]): the objective is the worst over them. Default none: the
    /// model's own `vehicle` and `loads`.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub vehicles: Vec<String>,
    /// Car positions along the track for a track that is not periodic (explicit sleeper
    /// positions that are not the regular layout, [`PositionLayout::for_model`]): the car and
    /// the observation point move together to `track_positions` offsets spread evenly over
    /// `[−track_span_m/2, +track_span_m/2]` around the model's nominal car position, both ends
    /// included ([`PositionLayout::offsets`]; 1 = the nominal position only). In
    /// `1..=`[`MAX_TRACK_POSITIONS`]. Default 16.
    pub track_positions: usize,
    /// Length of the stretch of track the positions of `track_positions` cover, m, finite and
    /// ≥ 0; every wheelset and the observation point must stay on the rail at both extreme
    /// offsets (else `InvalidInput` naming `envelope.track_span_m`). Default (key left out):
    /// [`DEFAULT_TRACK_SPAN_M`] = 10 m (the middle 10 m with the paper's car centred on the
    /// rail), shortened on a rail too short for it to the longest centred stretch that keeps
    /// every wheelset and the observation point [`TRACK_END_CLEARANCE_M`] inside the rail
    /// ([`Envelope::track_span`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub track_span_m: Option<f64>,
    /// Tolerance of the certified worst case over speed: the relative gap, dimensionless,
    /// between the proven upper bound of the worst case over the continuous speed range
    /// `[min speeds_kmh, max speeds_kmh]` and the value found, at which the global search
    /// over speed stops ([`Evaluator`], ARCHITECTURE.md "The certified worst case"). `0`,
    /// or in [`MIN_CERTIFY`]`..=1` (1 % is [`SUGGESTED_CERTIFY`]). Refused (non-zero) where
    /// no bound is derived ([`Envelope::why_not_certified`]: a band statistic, no refinement,
    /// a spectrum whose `n·S_n(n)` is not known to be non-increasing). Default (key left
    /// out, [`Envelope::certify_tolerance`]): [`SUGGESTED_CERTIFY`] (1 %) where a bound is
    /// derived, `0` (no bound, nothing refused) where none is; `0` given is the grid search
    /// with its local polish only and no bound (the brute-force reference). The left-out key
    /// rather than `Some(0.01)` carries the default, so that an envelope of a band statistic
    /// stays valid without the key.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub certify: Option<f64>,
    /// The `[noise]` settings the noise statistic reads (MODEL.md §10,
    /// [`crate::physics::noise::NoiseSettings`]): set from the study's `[noise]` table (its
    /// defaults without one) where the statistic is `sound_power_a`, and none for the other
    /// statistics. Not a key of `[envelope]` (`[noise]` gives it; the study parse refuses
    /// `envelope.noise`); serialised only when set, so it enters a case's fingerprint
    /// exactly where it acts, and read back with the results that carry it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<crate::physics::noise::NoiseSettings>,
}

/// The tolerance the certified worst case is meant to run at ([`Envelope::certify`]): 1 %.
pub const SUGGESTED_CERTIFY: f64 = 0.01;
/// The smallest non-zero [`Envelope::certify`]: below it the search's bound (second order in
/// the half-widths of its boxes) would need more than [`CERT_MAX_SPLITS`] splits to close.
pub const MIN_CERTIFY: f64 = 1e-3;

/// The largest `samples` an envelope may ask for.
pub const MAX_SAMPLES: usize = 4096;
/// Samples when the model states a tolerance and the envelope gives no `samples`.
pub const DEFAULT_SAMPLES: usize = 32;

impl Default for Envelope {
    fn default() -> Self {
        Self {
            speeds_kmh: (1..=16).map(|i| 5.0 * i as f64).collect(),
            loads: Vec::new(),
            load_weights: Vec::new(),
            band_hz: [500.0, 2000.0],
            df_hz: 1.0,
            positions: 1,
            position_stat: PositionStat::Worst,
            statistic: Statistic::Peak,
            refine: true,
            samples: None,
            seed: 1,
            sample_stat: SampleStat::Mean,
            vehicles: Vec::new(),
            track_positions: 16,
            track_span_m: None,
            certify: None,
            noise: None,
        }
    }
}

impl Envelope {
    /// Check every rule against a model (load names must exist). `prefix` names the table.
    pub fn validate(&self, model: &Model, prefix: &str) -> std::result::Result<(), InvalidInput> {
        self.validate_speeds(prefix)?;
        let cars = self.cars(model, prefix)?;
        self.validate_loads(&cars, prefix)?;
        let tolerance = crate::physics::tolerance::model_tolerance(&model.layout);
        self.validate_samples(tolerance.is_some(), prefix)?;
        self.validate_load_weights(&cars, prefix)?;
        self.validate_grid(prefix)?;
        rules::count_in(format!("{prefix}positions"), self.positions, 64)?;
        self.validate_certify(model, prefix)?;
        self.validate_noise(model, prefix)?;
        let track = PositionLayout::Track {
            count: self.track_positions,
            span_m: self.track_span(model),
        };
        track.validate(prefix)?;
        // The stretch must fit on the rail wherever it is used (a model whose layout picks
        // the positions along the track, or tolerance samples: the nominal and the samples
        // along the track, `Robust::layout`).
        if tolerance.is_some()
            || matches!(
                PositionLayout::for_model(model, self),
                PositionLayout::Track { .. }
            )
        {
            track.check_geometry(model, prefix)?;
        }
        Ok(())
    }

    /// At least one speed, each finite and > 0 km/h, strictly ascending.
    fn validate_speeds(&self, prefix: &str) -> std::result::Result<(), InvalidInput> {
        if self.speeds_kmh.is_empty() {
            return Err(InvalidInput::new(
                format!("{prefix}speeds_kmh"),
                "must hold at least one speed",
                "[]",
            ));
        }
        for (i, v) in self.speeds_kmh.iter().enumerate() {
            rules::positive(format!("{prefix}speeds_kmh[{i}]"), *v, "km/h")?;
            if i > 0 && *v <= self.speeds_kmh[i - 1] {
                return Err(InvalidInput::new(
                    format!("{prefix}speeds_kmh[{i}]"),
                    "speeds must be strictly ascending",
                    v,
                ));
            }
        }
        Ok(())
    }

    /// The cars the envelope covers, each as `(name, model with its vehicle and loads)`: the
    /// fleet's (no car named twice), or the model itself under an empty name.
    pub(super) fn cars(
        &self,
        model: &Model,
        prefix: &str,
    ) -> std::result::Result<Vec<(String, Model)>, InvalidInput> {
        let mut cars: Vec<(String, Model)> = Vec::new();
        for (i, name) in self.vehicles.iter().enumerate() {
            let car = crate::physics::fleet::lookup(
                &format!("{prefix}vehicles[{i}]"),
                name,
                &model.vehicles,
            )?;
            if cars.iter().any(|(n, _)| n.eq_ignore_ascii_case(&car.name)) {
                return Err(InvalidInput::new(
                    format!("{prefix}vehicles[{i}]"),
                    "must not repeat a vehicle",
                    format!("'{name}'"),
                ));
            }
            let mut m = model.clone();
            m.vehicle = car.vehicle;
            m.loads = crate::physics::model::LoadCases(car.loads);
            cars.push((car.name, m));
        }
        if cars.is_empty() {
            cars.push((String::new(), model.clone()));
        }
        Ok(cars)
    }

    /// No load named twice, and every load a load case of every car.
    fn validate_loads(
        &self,
        cars: &[(String, Model)],
        prefix: &str,
    ) -> std::result::Result<(), InvalidInput> {
        for (i, name) in self.loads.iter().enumerate() {
            if self.loads[..i].iter().any(|o| o.eq_ignore_ascii_case(name)) {
                return Err(InvalidInput::new(
                    format!("{prefix}loads[{i}]"),
                    "must not repeat a load case",
                    format!("'{name}'"),
                ));
            }
        }
        for (car, m) in cars {
            for (i, name) in self.loads.iter().enumerate() {
                m.load(name).map_err(|e| {
                    let of = if car.is_empty() {
                        String::new()
                    } else {
                        format!(" (vehicle {car})")
                    };
                    InvalidInput::new(
                        format!("{prefix}loads[{i}]"),
                        format!("{}{of}", e.rule),
                        e.given,
                    )
                })?;
            }
        }
        Ok(())
    }

    /// `samples` in `1..=`[`MAX_SAMPLES`], and only with a construction tolerance.
    fn validate_samples(
        &self,
        has_tolerance: bool,
        prefix: &str,
    ) -> std::result::Result<(), InvalidInput> {
        if let Some(s) = self.samples {
            rules::count_in(format!("{prefix}samples"), s, MAX_SAMPLES)?;
            if !has_tolerance {
                return Err(InvalidInput::new(
                    format!("{prefix}samples"),
                    "needs a construction tolerance (layout.tolerance or layout.perturbation): \
                     without one every sample is the nominal track",
                    s,
                ));
            }
        }
        Ok(())
    }

    /// Load weights, when given: one per load case of every car, each finite and ≥ 0, with a
    /// positive sum.
    fn validate_load_weights(
        &self,
        cars: &[(String, Model)],
        prefix: &str,
    ) -> std::result::Result<(), InvalidInput> {
        if self.load_weights.is_empty() {
            return Ok(());
        }
        for (car, m) in cars {
            let n = if self.loads.is_empty() {
                m.loads.0.len()
            } else {
                self.loads.len()
            };
            if self.load_weights.len() != n {
                let of = if car.is_empty() {
                    String::new()
                } else {
                    format!(" of vehicle {car}")
                };
                return Err(InvalidInput::new(
                    format!("{prefix}load_weights"),
                    format!("must hold one weight per load case{of} ({n})"),
                    self.load_weights.len(),
                ));
            }
        }
        for (i, w) in self.load_weights.iter().enumerate() {
            rules::non_negative(format!("{prefix}load_weights[{i}]"), *w, "")?;
        }
        if !(self.load_weights.iter().sum::<f64>() > 0.0) {
            return Err(InvalidInput::new(
                format!("{prefix}load_weights"),
                "must have a positive sum",
                format!("{:?}", self.load_weights),
            ));
        }
        Ok(())
    }

    /// The band (finite, `0 < lo < hi` Hz) and its grid step (finite, > 0 Hz, between 3 and
    /// 1000001 grid frequencies in the band).
    fn validate_grid(&self, prefix: &str) -> std::result::Result<(), InvalidInput> {
        let [lo, hi] = self.band_hz;
        rules::positive(format!("{prefix}band_hz[0]"), lo, "Hz")?;
        rules::greater_than(
            format!("{prefix}band_hz[1]"),
            hi,
            lo,
            &format!("band_hz[0] ({lo})"),
        )?;
        rules::positive(format!("{prefix}df_hz"), self.df_hz, "Hz")?;
        let n = (hi - lo) / self.df_hz;
        if !(2.0..=1e6).contains(&n) {
            return Err(InvalidInput::new(
                format!("{prefix}df_hz"),
                "must give between 3 and 1000001 grid frequencies in the band",
                self.df_hz,
            ));
        }
        Ok(())
    }

    /// `certify`, when given: 0 or in [`MIN_CERTIFY`]`..=1`, and non-zero only where a bound
    /// is derived ([`Envelope::why_not_certified`]).
    fn validate_certify(
        &self,
        model: &Model,
        prefix: &str,
    ) -> std::result::Result<(), InvalidInput> {
        let Some(c) = self.certify else {
            return Ok(());
        };
        if !(c.is_finite() && (c == 0.0 || (MIN_CERTIFY..=1.0).contains(&c))) {
            return Err(InvalidInput::new(
                format!("{prefix}certify"),
                format!("must be 0 (no bound) or in {MIN_CERTIFY}..=1 (relative gap)"),
                c,
            ));
        }
        if c > 0.0 {
            if let Some(why) = self.why_not_certified(model) {
                return Err(InvalidInput::new(
                    format!("{prefix}certify"),
                    format!("does nothing here: {why}; give 0 or drop the key"),
                    c,
                ));
            }
        }
        Ok(())
    }

    /// The noise statistic's settings: its bands ([`Envelope::noise_bands`]) and no load
    /// weights (a weighted mean of levels is not derived).
    fn validate_noise(&self, model: &Model, prefix: &str) -> std::result::Result<(), InvalidInput> {
        if !self.statistic.is_noise() {
            return Ok(());
        }
        if !self.load_weights.is_empty() {
            return Err(InvalidInput::new(
                format!("{prefix}load_weights"),
                "is not taken by the noise statistic sound-power-a (the worst case over \
                 loads; a weighted mean of levels is not derived): drop the key",
                format!("{:?}", self.load_weights),
            ));
        }
        self.noise_bands(model, prefix).map(|_| ())
    }

    /// The one-third-octave bands of the noise statistic for `model`: `[noise] band_hz`, or
    /// by default the envelope's band ([`crate::design::noise::noise_bands`], whose refusal
    /// names the key the band came from).
    pub fn noise_bands(
        &self,
        model: &Model,
        prefix: &str,
    ) -> std::result::Result<Vec<crate::physics::noise::field::Band>, InvalidInput> {
        match self.noise.as_ref().and_then(|n| n.band_hz) {
            Some(b) => crate::design::noise::noise_bands(model, b, "noise.band_hz"),
            None => {
                crate::design::noise::noise_bands(model, self.band_hz, &format!("{prefix}band_hz"))
            }
        }
    }

    /// The stretch of track the positions along the track cover for `model`, m:
    /// `track_span_m`, or by default [`DEFAULT_TRACK_SPAN_M`] shortened to
    /// `2·(room − TRACK_END_CLEARANCE_M)` (at least 0) when the room — the smallest distance
    /// from the outermost wheelsets and the observation point at the nominal position to the
    /// rail ends — is shorter.
    pub fn track_span(&self, model: &Model) -> f64 {
        if let Some(s) = self.track_span_m {
            return s;
        }
        let offs = model.vehicle.wheelset_offsets();
        let (x_v, x_o, l) = (
            model.vehicle_x(),
            model.observation_x(),
            model.layout.length_m,
        );
        let room = (x_v + offs[3])
            .min(l - (x_v + offs[0]))
            .min(x_o)
            .min(l - x_o);
        let span = 2.0 * (room - TRACK_END_CLEARANCE_M);
        if span.is_nan() {
            return 0.0;
        }
        span.clamp(0.0, DEFAULT_TRACK_SPAN_M)
    }

    /// Why the worst case over speed of `model` under this envelope gets no certified bound
    /// (`None`: it does): a band statistic, no refinement, or a spectrum whose `n·S_n(n)` is
    /// not known to be non-increasing over the envelope's wavenumbers.
    pub fn why_not_certified(&self, model: &Model) -> Option<String> {
        if self.statistic.is_noise() {
            return Some(
                "no bound is derived for the noise statistic sound-power-a (an energy sum \
                 over bands at the envelope's grid speeds, not a peak over the continuous \
                 speed range)"
                    .into(),
            );
        }
        if !self.statistic.is_peak() {
            return Some(format!(
                "no bound is derived for the statistic {:?} (only the peak statistics)",
                self.statistic
            ));
        }
        if !self.refine {
            return Some("the refinement is off (refine = false, --no-refine)".into());
        }
        let v_max = self.speeds_kmh.iter().copied().fold(0.0, f64::max) / 3.6;
        // the smallest wavenumber the bound reads, cycle/m (the cells reach below the band by
        // less than a grid step)
        let n_min = (self.band_hz[0] - self.df_hz).max(0.0) / v_max;
        if !spectrum_non_increasing(&model.irregularity, n_min) {
            return Some(format!(
                "no bound is derived for the irregularity {} (needs n·S_n(n) non-increasing \
                 above {n_min:.4} cycle/m: Sato, FRA, German or sums of them)",
                model.irregularity.label()
            ));
        }
        if let Some(w) = &model.wheel_roughness {
            if w.line_majorant(n_min).is_none() {
                return Some(format!(
                    "no bound is derived for the wheel roughness {} (needs a non-increasing \
                     majorant of n·S_n(n) above {n_min:.4} cycle/m: tables, one-third-octave \
                     levels, Sato, FRA, German or sums of them)",
                    w.label()
                ));
            }
        }
        None
    }

    /// The tolerance of the certified worst case for `model`: [`Envelope::certify`], or
    /// [`SUGGESTED_CERTIFY`] when left out; `0` (none) where no bound is derived.
    pub fn certify_tolerance(&self, model: &Model) -> f64 {
        if self.why_not_certified(model).is_some() {
            return 0.0;
        }
        self.certify.unwrap_or(SUGGESTED_CERTIFY)
    }

    /// The frequency grid: `lo, lo + df, …, ≤ hi`, each point from its index.
    pub fn grid(&self) -> Vec<f64> {
        let [lo, hi] = self.band_hz;
        let n = ((hi - lo) / self.df_hz * (1.0 + 1e-12)).floor() as usize + 1;
        (0..n).map(|i| lo + i as f64 * self.df_hz).collect()
    }
}

/// Whether `n·S_n(n)` of `s` is non-increasing for every `n ≥ n_min` cycle/m: then the
/// temporal input `G_r(f, V) = S_n(f/V)/V = n·S_n(n)/f` (with `n = f/V`) is at most its
/// value at the smallest `f` and the largest `V` of any cell (ARCHITECTURE.md "The certified
/// worst case"). Sato `∝ n⁻³`: `n·S_n ∝ n⁻²`; FRA `∝ 1/(Ω²(Ω² + Ω_c²))`: `n·S_n ∝
/// 1/(Ω(Ω² + Ω_c²))`, both decreasing for every `Ω > 0`; German `∝ 1/((Ω² + Ω_r²)(Ω² +
/// Ω_c²))`: `d/dΩ[Ω/((Ω² + Ω_r²)(Ω² + Ω_c²))]` has the sign of `Ω_r²Ω_c² − (Ω_r² +
/// Ω_c²)Ω² − 3Ω⁴`, negative for `Ω ≥ Ω_r` (`Ω = 2πn`); a sum of such parts. Other spectra
/// (tables, one-third-octave bands, TB/T 3352): not derived, `false`.
pub(super) fn spectrum_non_increasing(s: &Spectrum, n_min: f64) -> bool {
    match s {
        Spectrum::Sato { .. } | Spectrum::Fra { .. } => true,
        // Ω_r = 0.0206 rad/m (the German form's constant)
        Spectrum::German { .. } => 2.0 * PI * n_min >= 0.0206,
        Spectrum::Sum { parts } => parts.iter().all(|p| spectrum_non_increasing(p, n_min)),
        _ => false,
    }
}

/// The default stretch of track covered by the positions along the track, m: the
/// middle 10 m of the rail.
pub const DEFAULT_TRACK_SPAN_M: f64 = 10.0;

/// Clearance to the rail ends of the outermost wheelset and the observation point kept by the
/// default stretch on a short rail, m ([`Envelope::track_span`]).
pub const TRACK_END_CLEARANCE_M: f64 = 1.0;

/// Largest number of car positions along the track (`envelope.track_positions`): each adds
/// five points to the one track plan and a 4×4 coupled solve per load and frequency.
pub const MAX_TRACK_POSITIONS: usize = 256;
