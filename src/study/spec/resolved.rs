//! The resolved study: every default filled in and validated ([`ResolvedStudy`],
//! [`ResolvedLineType`]), the checks a command runs on it before its first case (decay
//! geometry, structure), the counts `[search] extend` may reach, and the study's stable
//! identity ([`fnv1a_hex`] of its JSON).

use serde::{Deserialize, Serialize};

use crate::design::objective::Envelope;
use crate::design::search::DesignVariable;
use crate::design::structure::StructureSettings;
use crate::design::verify_td::TimeDomainSettings;
use crate::error::InvalidInput;
use crate::physics::model::Model;

use super::{inv, DecayRequirement, FigureSpec, PatternEntry, StudyError, MAX_SLEEPERS};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResolvedLineType {
    pub name: String,
    pub description: String,
    pub envelope: Envelope,
    pub counts: Vec<usize>,
    pub decay: Option<DecayRequirement>,
    pub cost_per_sleeper: Option<f64>,
    /// The margin rule in the statistic's terms: a fraction of the best for a linear
    /// statistic (`margin`), dB for a dB statistic (`margin_db`, MODEL.md §10).
    pub margin: f64,
    pub acceptable: Option<f64>,
    /// The structural check (`[structure]` merged with the line type's), when the study or
    /// the line type gives one; absent from the JSON otherwise, so studies without it keep
    /// their files byte for byte.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub structure: Option<StructureSettings>,
    /// `[search] extend`: the range `[min, max]` the line type's counts were widened from,
    /// set only on the finished study's copy whose `counts` are the widened range (absent
    /// from the JSON otherwise).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub widened_from: Option<[usize; 2]>,
}

/// A study with every default filled in (`figures.load` is always `Some`), validated, in SI
/// units (speeds in km/h as named).
/// This is what the batch runner computes from and what `study.resolved.json` records.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResolvedStudy {
    pub name: String,
    pub model: Model,
    pub line_types: Vec<ResolvedLineType>,
    pub refine: Vec<DesignVariable>,
    pub top: usize,
    pub max_iters: u64,
    pub figures: FigureSpec,
    /// `[verify] time_domain`, when given (absent from the JSON otherwise, so studies without
    /// it keep their files byte for byte).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub verify_time_domain: Option<TimeDomainSettings>,
    /// `[[search.pattern]]` entries, validated (absent from the JSON when none, so studies
    /// without them keep their files byte for byte).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub patterns: Vec<PatternEntry>,
    /// `[search] extend`: the most counts added on each side of a line type's range when its
    /// best count lies at an edge; absent (no widening) without `extend = true`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub extend_max: Option<usize>,
    /// `[noise]` (MODEL.md §10), checked: the report's noise section per line type; absent
    /// from the JSON without the table, so studies without it keep their files byte for byte.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub noise: Option<crate::physics::noise::NoiseSettings>,
}

/// The counts `[search] extend` may reach from `counts` (contiguous, in order): `extend`
/// more on each side, never below 2 nor above the layout limit. Without `extend`, `counts`.
pub fn reachable_counts(counts: &[usize], extend: Option<usize>) -> Vec<usize> {
    match (extend, counts.first(), counts.last()) {
        (Some(k), Some(&lo), Some(&hi)) => {
            (lo.saturating_sub(k).max(2)..=hi.saturating_add(k).min(MAX_SLEEPERS)).collect()
        }
        _ => counts.to_vec(),
    }
}

impl ResolvedStudy {
    /// Every count line type `line` may compute: its counts, widened by `[search] extend`.
    pub fn reachable_counts(&self, line: usize) -> Vec<usize> {
        self.line_types
            .get(line)
            .map(|l| reachable_counts(&l.counts, self.extend_max))
            .unwrap_or_default()
    }

    /// The geometry of the decay checks a finished study computes (`sleeper run`: the
    /// verification of every line type by EN 15461 and the paper's eq. 9, and the paper
    /// note's eq. 9 pair), checked before any case runs
    /// ([`crate::design::decay::check_study_geometry`], at each line type's smallest count:
    /// the longest spacing puts the eq. 9 point `X2` and the EN 15461 positions farthest).
    /// Not part of [`super::StudySpec::resolve`]: the commands that compute no decay rate (`psd`,
    /// `receptance`, `sweep`, `simulate`, …) take any rail their own quantities fit on.
    pub fn check_decay_geometry(&self) -> Result<(), StudyError> {
        for (i, l) in self.line_types.iter().enumerate() {
            if let Some(&n) = l.counts.first() {
                let what = format!("verification of line_types[{i}]");
                crate::design::decay::check_study_geometry(&self.model, n, &what).map_err(inv)?;
            }
            if let (Some(k), Some(&n)) = (self.extend_max, self.reachable_counts(i).first()) {
                let what = format!("verification of line_types[{i}]");
                crate::design::decay::check_study_geometry(&self.model, n, &what)
                    .map_err(|e| inv(widened(e, k, &format!("line_types[{i}]"), n)))?;
            }
        }
        if self.figures.paper_note && self.model.layout.positions_m.is_none() {
            // the paper note computes eq. 9 for the paper's Fig. 7 pair
            for n in [75, 88] {
                crate::design::decay::check_study_geometry(&self.model, n, "paper note")
                    .map_err(inv)?;
            }
        }
        Ok(())
    }

    /// What the structural check of a line type (`[structure]`, computed by `run`) needs of
    /// the rest of the study: the design value is taken at the envelope's top speed, which must
    /// lie within Eisenmann's range, and the bending moment needs simply supported rail ends.
    /// Checked by the commands that compute it, not by every parse.
    pub fn check_structure(&self) -> Result<(), StudyError> {
        for (i, l) in self.line_types.iter().enumerate() {
            if l.structure.is_none() {
                continue;
            }
            let top = l.envelope.speeds_kmh.iter().copied().fold(0.0, f64::max);
            if top > crate::design::structure::EISENMANN_MAX_SPEED_KMH {
                return Err(inv(InvalidInput::new(
                    format!("line_types[{i}].envelope.speeds_kmh"),
                    format!(
                        "the structural check takes the design value at the top speed, and \
                         Eisenmann's speed factor is stated up to {} km/h",
                        crate::design::structure::EISENMANN_MAX_SPEED_KMH
                    ),
                    top,
                )));
            }
            if self.model.rail.ends != crate::physics::model::Ends::SimplySupported {
                return Err(inv(InvalidInput::new(
                    "structure",
                    "the structural checks need simply supported rail ends (rail.ends): the \
                     bending moment comes from the statics of the rail between its end supports",
                    "rail.ends = \"periodic\"",
                )));
            }
        }
        Ok(())
    }

    /// The noise section's bands of every line type (`[noise] band_hz`, else the line type's
    /// envelope band), checked against the model's rail before any case runs
    /// ([`crate::design::noise::noise_bands`]): the refusal names the key the band came from.
    pub fn check_noise(&self) -> Result<(), StudyError> {
        let Some(n) = &self.noise else {
            return Ok(());
        };
        for (i, l) in self.line_types.iter().enumerate() {
            let (band, field) = match n.band_hz {
                Some(b) => (b, "noise.band_hz".to_string()),
                None => (
                    l.envelope.band_hz,
                    format!("line_types[{i}].envelope.band_hz"),
                ),
            };
            crate::design::noise::noise_bands(&self.model, band, &field).map_err(inv)?;
        }
        Ok(())
    }

    /// Stable identity of the whole resolved study: [`fnv1a_hex`] of its JSON. (Case files
    /// carry the narrower fingerprint of model and line type, `batch::Kind::Count`.)
    pub fn fingerprint(&self) -> String {
        fnv1a_hex(&serde_json::to_string(self).unwrap_or_default())
    }
}

/// A rule broken at a count only `[search] extend` reaches (`n`, on line type `p`): the
/// error names `search.extend_max`, the key to lower, and says which rule the count breaks
/// (`n = 0`: the count is named in the rule).
pub(super) fn widened(e: InvalidInput, k: usize, p: &str, n: usize) -> InvalidInput {
    let at = if n == 0 {
        format!("widens {p} to counts")
    } else {
        format!("widens {p} to N = {n}")
    };
    InvalidInput::new(
        "search.extend_max",
        format!(
            "{at} where {} {} (given {}): lower extend_max or change that",
            e.field, e.rule, e.given
        ),
        k,
    )
}

/// FNV-1a (64 bit) of a text, as 16 hex digits: a stable, platform-independent identity.
pub fn fnv1a_hex(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// A name (of the study or a line type: it names folders and files) is 1–64 letters,
/// digits, `-` or `_`; otherwise the refusal names `field` with `rule`.
pub(super) fn check_name(field: String, rule: &str, name: &str) -> Result<(), StudyError> {
    let valid = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if valid {
        Ok(())
    } else {
        Err(inv(InvalidInput::new(field, rule, format!("'{name}'"))))
    }
}
