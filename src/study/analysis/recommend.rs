//! The ranking's verdicts per line type: the decay-rate status of every count against its
//! requirement, the recommendation (fewest sleepers within the margin of the best, passing
//! the requirement), whether it rests on an edge of the count range, the confidence
//! sentence, and the verification of the ranking with EN 15461 and the paper's eq. 9.

use std::fmt::Write as _;

use crate::design::decay::eq9_decay;
use crate::design::objective::DesignResult;
use crate::design::search::{assemble, Sweep};
use crate::error::Result;
use crate::study::results::{
    CaseResult, CountStructure, DecayRow, DecayStatus, Recommendation, StandardDecayVerdict,
    Verification,
};
use crate::study::spec::{DecayRequirement, ResolvedLineType, ResolvedStudy};

use super::structure::{no_count_within_limits, structure_sentence};

pub(super) fn decay_status(line: &ResolvedLineType, n: usize, rows: &[DecayRow]) -> DecayStatus {
    let [lo, hi] = line.envelope.band_hz;
    let inside: Vec<&DecayRow> = rows
        .iter()
        .filter(|r| r.band_hz >= lo * 0.999 && r.band_hz <= hi * 1.001)
        .collect();
    let mean = if inside.is_empty() {
        0.0
    } else {
        inside.iter().map(|r| r.decay_db_per_m).sum::<f64>() / inside.len() as f64
    };
    let (min, min_band) = inside
        .iter()
        .map(|r| (r.decay_db_per_m, r.band_hz))
        .fold((f64::INFINITY, 0.0), |a, b| if b.0 < a.0 { b } else { a });
    let (pass, note) = match &line.decay {
        None => (None, String::new()),
        // no band to check is not a pass (resolve refuses such a line type; a case file
        // from elsewhere could still hold no band)
        Some(_) if inside.is_empty() => (
            Some(false),
            format!("no one-third-octave band centre in {lo}–{hi} Hz: nothing to check"),
        ),
        Some(DecayRequirement::Tsi {}) if inside.iter().all(|r| r.limit_db_per_m.is_none()) => (
            Some(false),
            format!("the TSI curve sets no limit in {lo}–{hi} Hz: nothing to check"),
        ),
        Some(DecayRequirement::MinMean { min_db_per_m }) => (
            Some(mean >= *min_db_per_m),
            format!("mean {mean:.2} dB/m vs ≥ {min_db_per_m} dB/m"),
        ),
        Some(DecayRequirement::Tsi {}) => {
            let fails: Vec<String> = inside
                .iter()
                .filter(|r| r.limit_db_per_m.is_some_and(|l| r.decay_db_per_m < l))
                .map(|r| format!("{} Hz", r.band_hz))
                .collect();
            if fails.is_empty() {
                (Some(true), "every band at or above the TSI curve".into())
            } else {
                (
                    Some(false),
                    format!("below the TSI curve at {}", fails.join(", ")),
                )
            }
        }
    };
    DecayStatus {
        sleepers: n,
        mean_in_band_db_per_m: mean,
        min_in_band_db_per_m: if min.is_finite() { min } else { 0.0 },
        min_band_hz: min_band,
        pass,
        note,
    }
}

/// The recommendation: among counts passing the decay requirement, the fewest sleepers whose
/// objective is within `margin` of the best passing count (or below `acceptable`).
pub(super) fn recommend(
    line: &ResolvedLineType,
    sweep: &Sweep,
    status: &[DecayStatus],
    decay: &[Vec<DecayRow>],
    structure: &[CountStructure],
    extend: Option<usize>,
) -> std::result::Result<Recommendation, String> {
    let (best, pick) = best_and_pick(line, sweep, status, structure)?;
    let row = |n: usize| sweep.rows.iter().find(|r| r.sleepers == n);
    let none = || "no count passes".to_string();
    let best = row(best).ok_or_else(none)?;
    let pick = row(pick).ok_or_else(none)?;
    let l = sweep.rows[0].spacing_m * sweep.rows[0].sleepers as f64;
    let spk = 1000.0 * pick.sleepers as f64 / l;
    let stat = line.envelope.statistic;
    let unit = stat.unit_label();
    let mut reason = if pick.sleepers == best.sleepers && stat.is_db() {
        format!(
            "{} sleepers (a = {:.3} m) have the lowest worst-case objective, {:.2} {unit}",
            pick.sleepers, pick.spacing_m, pick.result.value
        )
    } else if stat.is_db() {
        format!(
            "{} sleepers (a = {:.3} m) are the fewest within the margin: worst case {:.2} {unit}, \
             {:+.2} dB against the best count {} ({:.2}), saving {:.0} sleepers per km",
            pick.sleepers,
            pick.spacing_m,
            pick.result.value,
            pick.result.value - best.result.value,
            best.sleepers,
            best.result.value,
            1000.0 * (best.sleepers as f64 - pick.sleepers as f64) / l
        )
    } else if pick.sleepers == best.sleepers {
        format!(
            "{} sleepers (a = {:.3} m) have the lowest worst-case objective, {:.3e} {unit}",
            pick.sleepers, pick.spacing_m, pick.result.value
        )
    } else {
        format!(
            "{} sleepers (a = {:.3} m) are the fewest within the margin: worst case {:.3e} {unit}, \
             {:+.1} % against the best count {} ({:.3e}), saving {:.0} sleepers per km",
            pick.sleepers,
            pick.spacing_m,
            pick.result.value,
            100.0 * (pick.result.value / best.result.value - 1.0),
            best.sleepers,
            best.result.value,
            1000.0 * (best.sleepers as f64 - pick.sleepers as f64) / l
        )
    };
    if stat.is_db() {
        let _ = write!(
            reason,
            "; margin rule: within {} dB of the best",
            line.margin
        );
        if let Some(a) = line.acceptable {
            let _ = write!(reason, " or below {a} {unit}");
        }
    } else {
        let _ = write!(
            reason,
            "; margin rule: within {:.0} % of the best",
            100.0 * line.margin
        );
        if let Some(a) = line.acceptable {
            let _ = write!(reason, " or below {a:.3e} {unit}");
        }
    }
    if line.decay.is_some() {
        let s = &status[sweep
            .rows
            .iter()
            .position(|r| r.sleepers == pick.sleepers)
            .unwrap_or(0)];
        let _ = write!(reason, "; the line type's decay rule passed ({})", s.note);
    }
    let standard_decay = sweep
        .rows
        .iter()
        .position(|r| r.sleepers == pick.sleepers)
        .and_then(|i| decay.get(i))
        .map(|rows| StandardDecayVerdict::of(pick.sleepers, rows));
    if let Some(v) = &standard_decay {
        let gate = if line.decay.is_some() {
            "the line type's own decay rule is the gate"
        } else {
            "the line type sets no decay rule: not a gate"
        };
        let _ = write!(reason, "; {} ({gate})", v.sentence());
    }
    let _ = write!(
        reason,
        "; worst case at {:.0} km/h, {}, {:.1} Hz",
        pick.result.worst.speed_kmh, pick.result.worst.load, pick.result.worst.frequency_hz
    );
    if let Some(c) = confidence(sweep, best.sleepers, pick.sleepers, line.margin, stat) {
        let _ = write!(reason, "; confidence over the tolerance samples: {c}");
    }
    if let Some(t) = structure_sentence(structure, pick.sleepers) {
        let _ = write!(reason, "; {t}");
    }
    if let Some(t) = edge_sentence(line, sweep, best.sleepers, pick.sleepers, extend) {
        let _ = write!(reason, "; {t}");
    }
    Ok(Recommendation {
        sleepers: pick.sleepers,
        spacing_m: pick.spacing_m,
        sleepers_per_km: spk,
        reason,
        standard_decay,
    })
}

/// Which edges of the searched range (`[lower, upper]`) the recommendation rests on: the
/// best passing count at either edge (a better count may lie beyond it), or the recommended
/// count at the lower edge (fewer sleepers beyond it may lie within the margin too).
pub(super) fn edges(sweep: &Sweep, best: usize, pick: usize) -> [bool; 2] {
    let (Some(lo), Some(hi)) = (sweep.rows.first(), sweep.rows.last()) else {
        return [false, false];
    };
    if sweep.rows.len() < 2 {
        return [false, false]; // one count: not a search, nothing to widen
    }
    let (lo, hi) = (lo.sleepers, hi.sleepers);
    [best == lo || pick == lo, best == hi]
}

/// The sentence on the edges of the searched range: at an edge, "… at the edge of the
/// searched range 89–93: widen it" (with `[search] extend`, that the widening reached its
/// bound); interior after a widening, from which range to which.
pub(super) fn edge_sentence(
    line: &ResolvedLineType,
    sweep: &Sweep,
    best: usize,
    pick: usize,
    extend: Option<usize>,
) -> Option<String> {
    let lo = sweep.rows.first()?.sleepers;
    let hi = sweep.rows.last()?.sleepers;
    let [at_lo, at_hi] = edges(sweep, best, pick);
    let widened = line.widened_from.filter(|w| *w != [lo, hi]);
    if !(at_lo || at_hi) {
        return widened.map(|[a, b]| {
            format!(
                "search.extend widened the searched range from {a}–{b} to {lo}–{hi}, so that \
                 the best count ({best}) is interior"
            )
        });
    }
    let which = if at_hi || best == lo {
        format!("the best count {best}")
    } else {
        format!("the recommended count {pick}")
    };
    let mut t = format!("{which} lies at the edge of the searched range {lo}–{hi}: widen it");
    if let Some(k) = extend {
        let from = widened.map_or(format!("{lo}–{hi}"), |[a, b]| format!("{a}–{b}"));
        let _ = write!(
            t,
            " (searched with search.extend from {from}, search.extend_max = {k} counts a side; \
             the range ends at the widening's bound or at the layout's limit)"
        );
    }
    Some(t)
}

/// The edges of a line type's range (`[lower, upper]`) at which its recommendation rests
/// (`edges`: the best count passing the line type's decay rule at either edge, or the
/// margin's pick at the lower edge), from its case results alone (structural limits left
/// out: they need solves beyond the cases). `[false, false]` when no count passes. What
/// `[search] extend` widens by. Pure.
pub fn range_edges(s: &ResolvedStudy, line: usize, cases: &[CaseResult]) -> [bool; 2] {
    let Some(l) = s.line_types.get(line) else {
        return [false, false];
    };
    let decay: Vec<Vec<DecayRow>> = cases.iter().map(|c| c.decay.clone()).collect();
    let sweep = assemble(&s.model, cases.iter().map(|c| c.design.clone()).collect());
    let status: Vec<DecayStatus> = sweep
        .rows
        .iter()
        .zip(&decay)
        .map(|(r, d)| decay_status(l, r.sleepers, d))
        .collect();
    match best_and_pick(l, &sweep, &status, &[]) {
        Ok((best, pick)) => edges(&sweep, best, pick),
        Err(_) => [false, false],
    }
}

/// The best passing count (lowest objective among counts passing the decay rule and the
/// structural limits) and the recommended one (the fewest sleepers within the margin).
pub(super) fn best_and_pick(
    line: &ResolvedLineType,
    sweep: &Sweep,
    status: &[DecayStatus],
    structure: &[CountStructure],
) -> std::result::Result<(usize, usize), String> {
    let excluded = |n: usize| structure.iter().any(|c| c.sleepers == n && c.excluded());
    let decay_ok: Vec<usize> = sweep
        .rows
        .iter()
        .zip(status)
        .filter(|(_, s)| s.pass != Some(false))
        .map(|(r, _)| r.sleepers)
        .collect();
    let passing: Vec<usize> = decay_ok.iter().copied().filter(|&n| !excluded(n)).collect();
    if passing.is_empty() {
        return Err(if decay_ok.is_empty() {
            "no count passes the decay requirement".to_string()
        } else {
            no_count_within_limits(structure)
        });
    }
    let row = |n: usize| sweep.rows.iter().find(|r| r.sleepers == n);
    let none = || "no count passes".to_string();
    let best = sweep
        .ranked()
        .into_iter()
        .find(|r| passing.contains(&r.sleepers))
        .ok_or_else(none)?;
    let stat = line.envelope.statistic;
    let limit = stat.within(best.result.value, line.margin);
    let limit = match line.acceptable {
        Some(a) => limit.max(a),
        None if stat.is_db() => limit,
        None => limit.max(0.0),
    };
    let pick = passing
        .iter()
        .copied()
        .filter_map(row)
        .filter(|r| r.result.value <= limit)
        .min_by_key(|r| r.sleepers)
        .ok_or_else(none)?;
    Ok((best.sleepers, pick.sleepers))
}

/// How sure the ranking is over the tolerance samples (common random numbers): the share of
/// samples in which the best count wins, and in which the recommended count is within the
/// margin of that sample's best. `None` without samples.
/// For a dB statistic the margin is in dB ([`prob_within_db`]).
pub(super) fn confidence(
    sweep: &Sweep,
    best: usize,
    pick: usize,
    margin: f64,
    stat: crate::design::objective::Statistic,
) -> Option<String> {
    let results: Vec<&DesignResult> = sweep.rows.iter().map(|r| &r.result).collect();
    let at = |n: usize| sweep.rows.iter().position(|r| r.sleepers == n);
    let (bi, pi) = (at(best)?, at(pick)?);
    let p_best = results[bi].robust.as_ref()?.prob_best?;
    let s = results[bi].robust.as_ref()?.samples.len();
    let mut text = format!(
        "{best} is the best count in {:.0} % of {s} sampled tracks",
        100.0 * p_best
    );
    if stat.is_db() {
        let within = prob_within_db(&results, pi, margin)?;
        let _ = write!(
            text,
            ", {pick} within {margin} dB of the sample's best in {:.0} %",
            100.0 * within
        );
        return Some(text);
    }
    let within = crate::design::robust::prob_within(&results, pi, margin)?;
    let _ = write!(
        text,
        ", {pick} within {:.0} % of the sample's best in {:.0} %",
        100.0 * margin,
        100.0 * within
    );
    Some(text)
}

/// Fraction of the samples in which design `i` is within `margin_db` dB of that sample's
/// best design, for a dB statistic: `s_k(i) ≤ min_j s_k(j) + margin_db` (the dB form of
/// [`crate::design::robust::prob_within`]). `None` without common samples.
pub fn prob_within_db(results: &[&DesignResult], i: usize, margin_db: f64) -> Option<f64> {
    crate::design::robust::prob_within_limit(results, i, |best| best + margin_db)
}

pub(super) fn verify(
    s: &ResolvedStudy,
    sweep: &Sweep,
    decay: &[DecayStatus],
) -> Result<Verification> {
    let ranked = sweep.ranked();
    let (best, worst) = (ranked[0].sleepers, ranked[ranked.len() - 1].sleepers);
    let mean = |n: usize| {
        decay
            .iter()
            .find(|d| d.sleepers == n)
            .map_or(0.0, |d| d.mean_in_band_db_per_m)
    };
    let eq9 = |n: usize| eq9_decay(&s.model, n);
    let (b, w) = (eq9(best)?, eq9(worst)?);
    Ok(Verification {
        best,
        worst,
        best_en15461_mean_db_per_m: mean(best),
        worst_en15461_mean_db_per_m: mean(worst),
        en15461_agrees: mean(best) > mean(worst),
        eq9_agrees: b.rms_db_per_m > w.rms_db_per_m,
        best_eq9_rms_db_per_m: b.rms_db_per_m,
        worst_eq9_rms_db_per_m: w.rms_db_per_m,
        best_eq9: b.per_speed,
        worst_eq9: w.per_speed,
    })
}
