//! The statistics the objective takes the worst case of ([`Statistic`], with its units and
//! frequency weighting), and how positions ([`PositionStat`]) and tolerance samples
//! ([`SampleStat`]) are combined. Pure values: no solve here.

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use crate::physics::contact_filter::InputFilter;
use crate::physics::spectra::Spectrum;

use super::*;

/// Which rail-response quantity the objective takes the worst case of.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Statistic {
    /// Peak of the displacement PSD in the band, m²/Hz (the paper's index; default).
    #[default]
    Peak,
    /// rms displacement over the band, m: `√∫G_u df`.
    BandRms,
    /// Peak of the velocity PSD `ω²G_u`, (m/s)²/Hz.
    VelocityPeak,
    /// Peak of the acceleration PSD `ω⁴G_u`, (m/s²)²/Hz.
    AccelerationPeak,
    /// Largest one-third-octave band mean square of the displacement within the band, m².
    ThirdOctaveMax,
    /// The A-weighted sound power of one rail and its sleepers (MODEL.md §10), dB(A) re
    /// 1 pW: the worst over the envelope's grid speeds, loads, car positions and fleet
    /// ([`crate::design::objective::noise`]). A level in dB: margins, `acceptable` and
    /// gains are differences in dB, not ratios ([`Statistic::is_db`]).
    SoundPowerA,
}

impl Statistic {
    /// Unit of the statistic's value.
    pub fn unit(self) -> &'static str {
        match self {
            Statistic::Peak => "m2_per_hz",
            Statistic::BandRms => "m",
            Statistic::VelocityPeak => "m2_per_s2_per_hz",
            Statistic::AccelerationPeak => "m2_per_s4_per_hz",
            Statistic::ThirdOctaveMax => "m2",
            Statistic::SoundPowerA => "db_a_re_1pw",
        }
    }

    /// Unit for people (figures, Markdown).
    pub fn unit_label(self) -> &'static str {
        match self {
            Statistic::Peak => "m²/Hz",
            Statistic::BandRms => "m",
            Statistic::VelocityPeak => "(m/s)²/Hz",
            Statistic::AccelerationPeak => "(m/s²)²/Hz",
            Statistic::ThirdOctaveMax => "m²",
            Statistic::SoundPowerA => "dB(A) re 1 pW",
        }
    }

    /// The statistic's name as the command line and the Python binding spell it
    /// (`--statistic`), the study key's value with `-` for `_`.
    pub fn cli_name(self) -> &'static str {
        match self {
            Statistic::Peak => "peak",
            Statistic::BandRms => "band-rms",
            Statistic::VelocityPeak => "velocity-peak",
            Statistic::AccelerationPeak => "acceleration-peak",
            Statistic::ThirdOctaveMax => "third-octave-max",
            Statistic::SoundPowerA => "sound-power-a",
        }
    }

    /// Whether the value is a level in dB (MODEL.md §10): then two values compare by their
    /// difference in dB (margins, `acceptable`, gains), never by their ratio, and the
    /// sound power path of the evaluator computes it ([`Statistic::is_noise`]).
    pub fn is_db(self) -> bool {
        matches!(self, Statistic::SoundPowerA)
    }

    /// Whether the statistic is a sound power (the evaluator's noise path, the `[noise]`
    /// settings of the envelope).
    pub fn is_noise(self) -> bool {
        matches!(self, Statistic::SoundPowerA)
    }

    /// How much lower `better` is than `worse`, dB: their difference for a dB statistic,
    /// `20·lg(worse/better)` for an amplitude (`band_rms`, m), `10·lg(worse/better)` for a
    /// mean-square statistic (a PSD, m²).
    pub fn gain_db(self, worse: f64, better: f64) -> f64 {
        match self {
            Statistic::SoundPowerA => worse - better,
            Statistic::BandRms => 20.0 * (worse / better).log10(),
            _ => 10.0 * (worse / better).log10(),
        }
    }

    /// The largest value within `margin` of `best`: `best + margin` dB for a dB statistic
    /// (`margin` in dB), `(1 + margin)·best` otherwise (`margin` a fraction, 0.1 = 10 %).
    pub fn within(self, best: f64, margin: f64) -> f64 {
        if self.is_db() {
            best + margin
        } else {
            (1.0 + margin) * best
        }
    }

    pub(super) fn is_peak(self) -> bool {
        matches!(
            self,
            Statistic::Peak | Statistic::VelocityPeak | Statistic::AccelerationPeak
        )
    }

    /// The statistic of a curve `g` (already weighted by [`Statistic::weight`]) on the
    /// frequencies `freqs` (ascending, the band's ends first and last): `(value, index of the
    /// curve's maximum)`. Peaks take the maximum; the band rms and the one-third-octave
    /// maximum integrate by the trapezoid rule over the band.
    pub fn of_curve(self, freqs: &[f64], g: &[f64]) -> (f64, usize) {
        let kmax = (0..g.len())
            .max_by(|&a, &b| g[a].total_cmp(&g[b]))
            .unwrap_or(0);
        if freqs.is_empty() || g.is_empty() {
            return (0.0, 0);
        }
        let (lo, hi) = (freqs[0], freqs[freqs.len() - 1]);
        let value = match self {
            Statistic::Peak | Statistic::VelocityPeak | Statistic::AccelerationPeak => g[kmax],
            Statistic::BandRms => trapezoid(freqs, g, lo, hi).sqrt(),
            Statistic::ThirdOctaveMax => third_octave_bands(lo, hi)
                .into_iter()
                .map(|(a, b)| trapezoid(freqs, g, a, b))
                .fold(0.0, f64::max),
            // not a statistic of one PSD curve (the evaluator's noise path computes it)
            Statistic::SoundPowerA => f64::NAN,
        };
        (value, kmax)
    }

    /// Frequency weighting of the displacement PSD: `ω²` for the velocity peak, `ω⁴` for the
    /// acceleration peak, else 1.
    pub fn weight(self, f_hz: f64) -> f64 {
        let w2 = (2.0 * PI * f_hz).powi(2);
        match self {
            Statistic::VelocityPeak => w2,
            Statistic::AccelerationPeak => w2 * w2,
            _ => 1.0,
        }
    }
}

/// How the positions of the position envelope are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PositionStat {
    /// The worst position (default).
    #[default]
    Worst,
    /// The mean over positions.
    Mean,
}

/// How the tolerance samples of a design are combined into its objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SampleStat {
    /// The mean over the samples (default).
    #[default]
    Mean,
    /// The 90th percentile (linear interpolation between order statistics).
    P90,
    /// The worst sample.
    Worst,
}

impl SampleStat {
    pub fn name(self) -> &'static str {
        match self {
            SampleStat::Mean => "mean",
            SampleStat::P90 => "p90",
            SampleStat::Worst => "worst",
        }
    }
}

/// The weighted PSD scale `G_r(f, V)·w(f)` of spectrum `s`, filtered by the load's contact
/// filter `filter` (MODEL.md §10; without one exactly `G_r`), for statistic `stat`, at `f` Hz
/// and `v` m/s.
#[inline]
pub(super) fn weighted_input(
    s: &Spectrum,
    filter: &InputFilter,
    stat: Statistic,
    f: f64,
    v: f64,
) -> f64 {
    filter.temporal_psd(s, f, v) * stat.weight(f)
}
