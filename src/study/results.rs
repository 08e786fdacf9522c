//! The value a finished study is: the types that [`crate::study::batch`] (case files),
//! [`crate::study::analysis`] (what a finished study concludes) and [`crate::study::report`]
//! (its rendering) share. Plain serde data; `results.json` is [`StudyResults`] as written.

use serde::{Deserialize, Serialize};

use crate::design::pattern::PatternCase;

use crate::design::decay::BandDecay;
use crate::design::objective::DesignResult;
use crate::design::search::{RefinedDesign, Sweep};
use crate::design::verify_td::{TimeDomainCheck, TimeDomainSettings};
use crate::study::spec::{ResolvedLineType, ResolvedStudy};

/// One band of a count's EN 15461 decay spectrum (JSON-safe: no NaN).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecayRow {
    pub band_hz: f64,
    pub decay_db_per_m: f64,
    /// `None` where the limit curve sets no limit.
    pub limit_db_per_m: Option<f64>,
}

impl From<&BandDecay> for DecayRow {
    fn from(b: &BandDecay) -> Self {
        Self {
            band_hz: b.band_hz,
            decay_db_per_m: b.decay_db_per_m,
            limit_db_per_m: b.limit_db_per_m.is_finite().then_some(b.limit_db_per_m),
        }
    }
}

/// A finished case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// [`crate::study::batch::Kind::Count`] fingerprint of the model and line type it was computed for.
    pub fingerprint: String,
    pub line_type: String,
    pub sleepers: usize,
    pub design: DesignResult,
    pub decay: Vec<DecayRow>,
}

/// The decay-rate check of one count against its line type's requirement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DecayStatus {
    pub sleepers: usize,
    /// Mean EN 15461 decay rate over the bands inside the objective band, dB/m.
    pub mean_in_band_db_per_m: f64,
    /// Lowest band rate inside the objective band, dB/m, and its band.
    pub min_in_band_db_per_m: f64,
    pub min_band_hz: f64,
    /// `None` when the line type sets no requirement.
    pub pass: Option<bool>,
    pub note: String,
}

/// Decay-rate verification of the ranking: the best and the worst counts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Verification {
    pub best: usize,
    pub worst: usize,
    pub best_en15461_mean_db_per_m: f64,
    pub worst_en15461_mean_db_per_m: f64,
    /// Paper eq. 9 per speed `(km/h, dB/m)`, 40–80 km/h (paper Fig. 7).
    pub best_eq9: Vec<(f64, f64)>,
    pub worst_eq9: Vec<(f64, f64)>,
    pub best_eq9_rms_db_per_m: f64,
    pub worst_eq9_rms_db_per_m: f64,
    /// The best count decays faster than the worst (EN 15461 mean in band).
    pub en15461_agrees: bool,
    /// The best count decays faster than the worst (eq. 9 rms).
    pub eq9_agrees: bool,
}

/// The recommended count for a line type, with its reason.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Recommendation {
    pub sleepers: usize,
    pub spacing_m: f64,
    pub sleepers_per_km: f64,
    pub reason: String,
    /// The recommended count's EN 15461 decay rates against the EN ISO 3095 / TSI limit,
    /// band by band: stated beside the line type's own decay rule (which is the gate), so a
    /// report never says "passed" beside a figure that shows a band below the limit. `None`
    /// in files written before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub standard_decay: Option<StandardDecayVerdict>,
}

/// One count's EN 15461 decay rates against the EN ISO 3095 / TSI limit curve, in every
/// one-third-octave band where the curve sets a limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StandardDecayVerdict {
    pub sleepers: usize,
    /// Lowest and highest band centre where the limit applies, Hz (`[0, 0]`: none).
    pub bands_hz: [f64; 2],
    /// Number of bands checked.
    pub bands_checked: usize,
    /// The bands below the limit, in band order.
    pub below: Vec<BandBelowLimit>,
}

/// A band whose decay rate is below the limit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandBelowLimit {
    pub band_hz: f64,
    pub decay_db_per_m: f64,
    pub limit_db_per_m: f64,
}

impl StandardDecayVerdict {
    /// The verdict of one count's decay rows.
    pub fn of(sleepers: usize, rows: &[DecayRow]) -> Self {
        let limited: Vec<(&DecayRow, f64)> = rows
            .iter()
            .filter_map(|r| r.limit_db_per_m.map(|l| (r, l)))
            .collect();
        let bands_hz = match (limited.first(), limited.last()) {
            (Some(a), Some(b)) => [a.0.band_hz, b.0.band_hz],
            _ => [0.0, 0.0],
        };
        let below = limited
            .iter()
            .filter(|(r, l)| r.decay_db_per_m < *l)
            .map(|(r, l)| BandBelowLimit {
                band_hz: r.band_hz,
                decay_db_per_m: r.decay_db_per_m,
                limit_db_per_m: *l,
            })
            .collect();
        Self {
            sleepers,
            bands_hz,
            bands_checked: limited.len(),
            below,
        }
    }

    /// One sentence: "EN ISO 3095 / TSI decay-rate limit (EN 15461, 250–5000 Hz): below the
    /// limit at 1600 Hz (0.67 < 0.8 dB/m)" or "... at or above the limit in every band".
    pub fn sentence(&self) -> String {
        if self.bands_checked == 0 {
            return "EN ISO 3095 / TSI decay-rate limit: no band of the EN 15461 spectrum has a                     limit"
                .to_string();
        }
        let head = format!(
            "EN ISO 3095 / TSI decay-rate limit, band by band (EN 15461, {}–{} Hz, {} bands)",
            self.bands_hz[0], self.bands_hz[1], self.bands_checked
        );
        if self.below.is_empty() {
            return format!("{head}: at or above the limit in every band");
        }
        let bands: Vec<String> = self
            .below
            .iter()
            .map(|b| {
                format!(
                    "{} Hz ({:.2} < {} dB/m)",
                    b.band_hz, b.decay_db_per_m, b.limit_db_per_m
                )
            })
            .collect();
        format!(
            "{head}: below the limit in {} of {} bands, at {}",
            self.below.len(),
            self.bands_checked,
            bands.join(", ")
        )
    }
}

/// One line type, finished.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LineResult {
    pub line: ResolvedLineType,
    pub sweep: Sweep,
    pub decay: Vec<Vec<DecayRow>>,
    pub decay_status: Vec<DecayStatus>,
    pub refined: Vec<RefinedDesign>,
    pub verification: Verification,
    pub recommendation: Option<Recommendation>,
    /// The time-domain check of the ranking (`[verify] time_domain`); absent from the JSON
    /// when the study does not ask for it, and `None` in files written before it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_domain: Option<TimeDomainSummary>,
    /// The spacing-pattern searches (`[[search.pattern]]`), in entry then count order;
    /// absent from the JSON when the study has none, empty in files written before them.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub patterns: Vec<PatternCase>,
    /// The structural check of every count (`[structure]`, MODEL.md §11), in count order;
    /// absent from the JSON when the line type has none.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub structure: Vec<CountStructure>,
    /// Why no count is recommended, when none is; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub no_recommendation: Option<String>,
    /// With `[verify] time_domain` and `[[search.pattern]]`: the moving car on the regular
    /// layout and on each pattern winner, in [`Self::patterns`] order; absent from the JSON
    /// otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pattern_time_domain: Vec<PatternTimeDomain>,
    /// What the analysis concludes from each pattern case, in [`Self::patterns`] order
    /// ([`crate::study::analysis::pattern_verdict`]). Derived from the recorded numbers, so
    /// not part of the JSON.
    #[serde(skip)]
    pub pattern_verdicts: Vec<PatternVerdict>,
    /// With `[noise]`: the noise section (the sound power of the top counts and of the
    /// pattern winners, with what the analysis concludes); absent from the JSON otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<NoiseSection>,
}

/// The noise section of one line type (`[noise]`, MODEL.md §10).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseSection {
    /// The top counts of the ranking (`[search] top`), in rank order, each at the worst
    /// A-weighted case of the line type's envelope.
    pub cases: Vec<NoiseCase>,
    /// With `[[search.pattern]]`: the regular layout and each pattern winner, in
    /// [`LineResult::patterns`] order.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub patterns: Vec<PatternNoise>,
    /// Does ranking the top counts by dB(A) keep the objective's order
    /// ([`crate::study::analysis::noise_ranking_note`]).
    pub ranking_note: String,
    /// The pattern winners' dB(A) gains against their peak and band-rms gains, and whether
    /// they are worth laying for noise ([`crate::study::analysis::pattern_noise_note`]);
    /// empty without patterns.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub pattern_note: String,
}

/// The track's sound power of one design (MODEL.md §10) at the worst A-weighted case of a
/// line type's envelope: the case and its one-third-octave spectrum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseCase {
    pub sleepers: usize,
    /// Worst case ([`crate::design::objective::WorstNoise`]): speed, km/h; load case; the
    /// car's offset from the model's vehicle position, m (`None` with `position_stat =
    /// "mean"`: the spectrum is the mean over the positions); the fleet car ("" for the
    /// model's own car).
    pub speed_kmh: f64,
    pub load: String,
    pub position_offset_m: Option<f64>,
    pub vehicle: String,
    /// The bands and the A-weighted total, dB(A) re 1 pW.
    pub spectrum: crate::design::noise::NoiseSpectrum,
}

/// A finished noise case as cached on disk (`<out>/<study>/cases/<line type>/noise/<N>.json`
/// or `noise/pattern-<family>-<N>.json`), with the fingerprint of what it depends on
/// ([`crate::study::batch::Kind::Noise`], [`crate::study::batch::Kind::PatternNoise`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseCaseFile {
    pub fingerprint: String,
    pub line_type: String,
    pub case: NoiseCase,
}

/// The sound power of a pattern winner against the regular layout of the same count, each at
/// the worst A-weighted case of the envelope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatternNoise {
    /// The pattern family's label (`alternating`, `cell:4`, …).
    pub family: String,
    pub sleepers: usize,
    pub uniform: NoiseCase,
    pub pattern: NoiseCase,
    /// `uniform − pattern` A-weighted totals, dB (positive: the pattern quieter).
    pub gain_dba: f64,
}

/// The verdicts on one pattern case: does the independent check confirm the search's gain,
/// and does the band energy fall with the peak.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PatternVerdict {
    /// |search gain − independent check's gain|, dB.
    pub check_delta_db: f64,
    /// The gain holds: `check_delta_db` ≤ 1 dB.
    pub check_holds: bool,
    /// Gain in band rms and in the largest one-third-octave band mean square, dB (positive:
    /// the pattern lower).
    pub band_rms_gain_db: f64,
    pub third_octave_gain_db: f64,
    /// Against the peak objective's gain; `None` when the objective is itself an amplitude
    /// (`band_rms`), where the comparison says nothing new.
    pub band_energy: Option<BandEnergy>,
}

/// How the band energy of a pattern winner compares with its peak gain.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandEnergy {
    /// The band rms gain is below half the peak gain: the pattern spreads the pinned–pinned
    /// resonance rather than removing its energy.
    SpreadsResonance,
    /// The band energy falls with the peak.
    FallsWithPeak,
}

/// The time-domain check of a pattern winner (`[verify] time_domain` with
/// `[[search.pattern]]`): the regular layout and the winner of the same count, both at the
/// regular count's worst speed, load and car of the frequency-domain ranking, and the gains,
/// dB (positive: the pattern lower; `10·log10` for the squared statistics, `20·log10` for
/// the band rms).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatternTimeDomain {
    /// The pattern family's label (`alternating`, `cell:4`, …).
    pub family: String,
    pub sleepers: usize,
    pub uniform: TimeDomainCheck,
    pub pattern: TimeDomainCheck,
    /// The search's gain in the frequency model ([`crate::design::pattern::PatternCase::gain_db`]).
    pub fd_gain_db: f64,
    /// The gain of the frequency model on the Welch bins (`fd_value`, uniform over pattern).
    pub fd_bins_gain_db: f64,
    /// The gain of the moving car (`td_value`, uniform over pattern).
    pub td_gain_db: f64,
}

/// The structural check of one count: every load case of the line type (and every car of
/// its fleet), the design value at the line type's top speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CountStructure {
    pub sleepers: usize,
    /// One check per car and load case (a fleet car's name in brackets after the load).
    pub checks: Vec<crate::design::structure::StructureCheck>,
}

impl CountStructure {
    /// The exceeded limit with the largest utilisation: `(check, row)`, if any limit is
    /// exceeded.
    pub fn worst_exceeded(
        &self,
    ) -> Option<(
        &crate::design::structure::StructureCheck,
        &crate::design::structure::StructureRow,
    )> {
        self.checks
            .iter()
            .flat_map(|c| c.exceeded().map(move |r| (c, r)))
            .max_by(|a, b| {
                a.1.utilisation
                    .unwrap_or(0.0)
                    .total_cmp(&b.1.utilisation.unwrap_or(0.0))
            })
    }

    /// Whether a design value exceeds a limit under any load.
    pub fn excluded(&self) -> bool {
        self.worst_exceeded().is_some()
    }

    /// The largest utilisation of a quantity over the loads, if a limit is given.
    pub fn utilisation(&self, q: crate::design::structure::Quantity) -> Option<f64> {
        self.checks
            .iter()
            .filter_map(|c| c.row(q).and_then(|r| r.utilisation))
            .fold(None, |m, u| Some(m.map_or(u, |m: f64| m.max(u))))
    }
}

/// A finished pattern case as cached on disk
/// (`<out>/<study>/cases/<line type>/pattern/<family>-<N>.json`): the case and the
/// fingerprint of what it depends on ([`crate::study::batch::Kind::Pattern`] fingerprint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatternCaseFile {
    pub fingerprint: String,
    pub line_type: String,
    pub case: PatternCase,
}

/// A finished time-domain case as cached on disk
/// (`<out>/<study>/cases/<line type>/time_domain/<N>.json`): the check and the fingerprint of what
/// it depends on ([`crate::study::batch::Kind::TimeDomain`] fingerprint).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeDomainCaseFile {
    pub fingerprint: String,
    pub line_type: String,
    pub check: TimeDomainCheck,
}

/// One simulated count of a line type with its place in the frequency-domain ranking.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeDomainRow {
    /// Rank of the count in the frequency-domain ranking (1 = best).
    pub rank: usize,
    /// The study's frequency-domain objective of the count (worst case over the envelope,
    /// refined), for reference.
    pub fd_objective: f64,
    pub check: TimeDomainCheck,
}

/// The time-domain check of one line type: the simulated counts in frequency-domain rank
/// order, and whether the time-domain objective orders them the same way.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeDomainSummary {
    pub settings: TimeDomainSettings,
    /// In frequency-domain rank order.
    pub rows: Vec<TimeDomainRow>,
    /// The simulated counts ordered by the time-domain objective (lowest first; ties to the
    /// better frequency-domain rank).
    pub td_order: Vec<usize>,
    /// The simulated counts in frequency-domain rank order.
    pub fd_order: Vec<usize>,
    /// The simulated counts ordered by the frequency-domain value on the Welch bins
    /// ([`TimeDomainCheck::fd_value`], lowest first): separates what the bin averaging changes
    /// from what the moving car and the Hertz contact change.
    pub fd_bins_order: Vec<usize>,
    /// `td_order == fd_order`.
    pub ranking_holds: bool,
    /// The frequency-domain best of the simulated counts is also the time-domain best.
    pub best_holds: bool,
    /// One paragraph saying so, for the report.
    pub note: String,
    /// The moving-car finding stated as physics: per simulated count how far the frequency
    /// model on the Welch bins (a frozen wheel pattern) lies above the moving car's value,
    /// the pinned–pinned split `f_pp ± V/(2a)` behind it, and whether the difference between
    /// counts can reorder close counts
    /// ([`crate::study::analysis::moving_car_note`]). Empty in files written before it.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub moving_car: String,
}

/// A finished study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyResults {
    pub study: ResolvedStudy,
    pub lines: Vec<LineResult>,
    /// PSD curves of the figure counts (paper Fig. 2): `(count, [(f, G_u)])`.
    pub psd_curves: Vec<(usize, Vec<(f64, f64)>)>,
    /// With the paper note: the paper's Fig. 7 pair, `(count, eq. 9 rms over 40–80 km/h dB/m)`
    /// for 75 and 88 sleepers.
    pub paper_pair: Vec<(usize, f64)>,
    /// Track factorisations of the study's cases that fell back to the dense pivoting solver
    /// (sum of [`crate::design::objective::DesignResult::dense_fallbacks`]); `sleeper run`
    /// warns on stderr when it is not zero.
    #[serde(default)]
    pub dense_fallbacks: usize,
}

/// The names of the loads a line type evaluates (in evaluator order).
pub fn line_loads(s: &ResolvedStudy, l: &ResolvedLineType) -> Vec<String> {
    if l.envelope.loads.is_empty() {
        s.model.loads.0.iter().map(|c| c.name.clone()).collect()
    } else {
        l.envelope.loads.clone()
    }
}

/// The band and grid step of the Fig. 2 PSD curves: the widest of the line types' envelope
/// bands (lowest start, highest end) on the finest of their grids, and a phrase saying where
/// it comes from (for the figure title).
pub fn fig2_band(s: &ResolvedStudy) -> ([f64; 2], f64, String) {
    let lines = &s.line_types;
    let Some(first) = lines.first() else {
        return (
            [500.0, 2000.0],
            1.0,
            "no line type: 500–2000 Hz".to_string(),
        );
    };
    let mut lo = first;
    let mut hi = first;
    let mut df = first.envelope.df_hz;
    for l in lines {
        if l.envelope.band_hz[0] < lo.envelope.band_hz[0] {
            lo = l;
        }
        if l.envelope.band_hz[1] > hi.envelope.band_hz[1] {
            hi = l;
        }
        df = df.min(l.envelope.df_hz);
    }
    let band = [lo.envelope.band_hz[0], hi.envelope.band_hz[1]];
    let same = lines.iter().all(|l| {
        (l.envelope.band_hz[0] - band[0]).abs() <= 1e-9 * band[0]
            && (l.envelope.band_hz[1] - band[1]).abs() <= 1e-9 * band[1]
    });
    let source = if lines.len() == 1 {
        format!("band of line type '{}'", first.name)
    } else if same {
        "band of every line type".to_string()
    } else {
        format!(
            "widest band of the line types: from '{}', to '{}'",
            lo.name, hi.name
        )
    };
    (band, df, source)
}
