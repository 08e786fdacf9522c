//! Study files: TOML text → validated [`Model`]. Pure: the caller reads the file.
//!
//! Every table and key is optional over the paper defaults; unknown keys are errors
//! (`deny_unknown_fields`), and so is any value that breaks a rule of [`Model::validate`].
//!
//! - this file: the study file's tables ([`StudySpec`], [`LineType`], [`FigureSpec`], …)
//!   and [`StudyError`];
//! - `search.rs`: `[search]` and `[[search.pattern]]`;
//! - `parse.rs`: [`parse_study`], the typed parse and the raw-table checks;
//! - `resolve.rs`: [`StudySpec::resolve`], defaults filled in, cross-table rules;
//! - `resolved.rs`: the [`ResolvedStudy`] the batch computes from.

mod parse;
mod resolve;
mod resolved;
mod search;

pub use parse::parse_study;
pub use resolved::{fnv1a_hex, reachable_counts, ResolvedLineType, ResolvedStudy};
pub use search::{PatternEntry, SearchSpec, EXTEND_MAX_DEFAULT, MAX_SLEEPERS};

use serde::{Deserialize, Serialize};

use crate::design::objective::Envelope;
use crate::design::verify_td::TimeDomainSettings;
use crate::error::InvalidInput;
use crate::physics::model::Model;

/// A study file: the model, the objective's envelope and the search settings.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StudySpec {
    /// Free-text name of the study (used for report folders).
    pub name: Option<String>,
    /// Model parameters overriding the paper defaults.
    pub model: Model,
    /// The objective's envelope (speeds, loads, band, positions, statistic).
    pub envelope: Envelope,
    /// The search: counts to sweep, variables to refine around the best counts.
    pub search: SearchSpec,
    /// Line types, each with its own envelope and count range. Default none: one line type
    /// `all` with the study's `[envelope]` and `[search] sleepers`.
    pub line_types: Vec<LineType>,
    /// Settings of the report's figures.
    pub figures: FigureSpec,
    /// Verification of the ranking beyond the decay rates (`[verify]`).
    pub verify: VerifySpec,
    /// Structural checks (`[structure]`, MODEL.md §11): the sleeper's bearing area, the rail's
    /// section modulus, Eisenmann's factors and the limits. Default none: no structural
    /// check, and nothing else changes.
    pub structure: Option<toml::Table>,
    /// Rolling noise (`[noise]`, MODEL.md §10): the rail's radiation ratio and radiating
    /// width, the band, the sleeper's radiating area and ratio
    /// ([`crate::physics::noise::NoiseSettings`]). Read by `sleeper noise`, and by `sleeper run`
    /// for the report's noise section. Default none.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub noise: Option<toml::Table>,
}

/// `[verify]`: further checks of a finished ranking.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VerifySpec {
    /// `time_domain = { top = 3, realisations = 4 }`: simulate the `top` best counts and the
    /// worst count of each line type with the time-domain moving train (moving car, Hertz
    /// contact) at each count's worst speed and load
    /// ([`crate::design::verify_td`]). Default none: no time-domain check. Keys and defaults:
    /// [`TimeDomainSettings`].
    pub time_domain: Option<TimeDomainSettings>,
}

/// The keys `[verify]` and `[verify] time_domain` accept (checked before the typed parse, so
/// that an unknown key is an [`InvalidInput`] naming `verify.time_domain.<key>`).
pub(super) const VERIFY_KEYS: [&str; 1] = ["time_domain"];
pub(super) const TIME_DOMAIN_KEYS: [&str; 5] =
    ["top", "realisations", "duration_s", "seed", "modes"];

/// A line type (depot, urban, suburban, …): its operating envelope, the counts to compare,
/// its decay-rate requirement and, optionally, a cost per sleeper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct LineType {
    /// Name, letters, digits, `-` and `_` (used in file names). Required.
    pub name: String,
    /// One line of description for the report.
    pub description: String,
    /// The envelope; keys left out keep the study's `[envelope]` values.
    pub envelope: Option<toml::Table>,
    /// Counts `[min, max]`; default the study's `[search] sleepers`.
    pub sleepers: Option<[usize; 2]>,
    /// Alternatively a spacing range `[min, max]` m: the counts whose `L/N` lies inside.
    pub spacing_m: Option<[f64; 2]>,
    /// Decay-rate requirement checked for every count. Default none.
    pub decay: Option<DecayRequirement>,
    /// Cost of one sleeper (any currency), > 0, for the cost–vibration trade-off.
    pub cost_per_sleeper: Option<f64>,
    /// Recommendation rule: the fewest sleepers whose objective is within this fraction of
    /// the best (and that pass the decay requirement), ≥ 0. Default 0.1 (10 %). A fraction of
    /// a linear statistic only: with a dB statistic (`sound_power_a`) it is refused, and
    /// `margin_db` is the rule.
    pub margin: Option<f64>,
    /// The recommendation rule of a dB statistic (`sound_power_a`, MODEL.md §10): the fewest
    /// sleepers whose level is within this many dB of the best, ≥ 0. Default
    /// [`DEFAULT_MARGIN_DB`]. Refused with a linear statistic (`margin` is its rule).
    pub margin_db: Option<f64>,
    /// Objective value below which any count is acceptable (absolute, in the statistic's
    /// unit: positive for a linear statistic, a finite level in dB(A) re 1 pW for
    /// `sound_power_a`): widens the margin rule for lines where vibration is small anyway
    /// (paper §5: low-speed lines may take wider spacing to save sleepers). Default none.
    pub acceptable: Option<f64>,
    /// Structural settings and limits of this line type, key by key over the study's
    /// `[structure]` (its `limits` table likewise). Default none: the study's.
    pub structure: Option<toml::Table>,
}

/// The default margin of a linear statistic (`margin`): 10 % of the best.
pub const DEFAULT_MARGIN: f64 = 0.1;
/// The default margin of a dB statistic (`margin_db`), dB: 0.5 dB, half the 1 dB a level
/// difference is commonly taken to need before it is heard, and about the 10 % of
/// [`DEFAULT_MARGIN`] in power (`10·lg 1.1` = 0.41 dB).
pub const DEFAULT_MARGIN_DB: f64 = 0.5;

/// A decay-rate requirement (EN 15461 decay rate of the count's track).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum DecayRequirement {
    /// Every one-third-octave band inside the objective band at or above the EN ISO 3095 /
    /// TSI minimum vertical decay-rate curve. (A struct variant, so that stray keys beside
    /// `kind = "tsi"` are rejected.)
    Tsi {},
    /// The mean EN 15461 decay rate over the bands inside the objective band at least this,
    /// dB/m.
    MinMean { min_db_per_m: f64 },
}

/// Settings of the report's figures.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FigureSpec {
    /// Counts whose PSD curves, peak–speed and peak–load curves are drawn (the paper's
    /// Figs. 2–4 use 0.56, 0.60 and 0.65 m on 50 m: 89, 83, 77).
    pub sleepers: Vec<usize>,
    /// Speed of the PSD curves (Fig. 2) and of the peak–load curves (Fig. 4), km/h. Default 80.
    pub speed_kmh: f64,
    /// Load of the PSD curves and of the peak–speed curves. Default: the model's first load
    /// case (AW0).
    pub load: Option<String>,
    /// Include the paper-reproduction note in the report. Default false.
    pub paper_note: bool,
}

impl Default for FigureSpec {
    fn default() -> Self {
        Self {
            sleepers: vec![89, 83, 77],
            speed_kmh: 80.0,
            load: None,
            paper_note: false,
        }
    }
}

/// A line type with everything filled in.
/// Why a study could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// TOML syntax, an unknown key or a wrong type; the message names the key and line.
    #[error("{0}")]
    Parse(String),
    #[error(transparent)]
    Invalid(#[from] crate::error::Error),
}

pub(super) fn inv(e: InvalidInput) -> StudyError {
    StudyError::Invalid(e.into())
}

#[cfg(test)]
mod tests;
