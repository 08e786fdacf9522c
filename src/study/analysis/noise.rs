//! The noise section of a finished ranking (`[noise]`, MODEL.md §10): which counts get a
//! sound power spectrum ([`noise_cases`]: the top counts of the ranking), which pattern
//! winners are compared with their regular layout ([`pattern_noise_cases`]), and what the
//! analysis concludes from them ([`noise_ranking_note`], [`pattern_noise_note`]), attached
//! once ([`attach_noise`]).

use std::fmt::Write as _;

use crate::design::pattern::PatternCase;
use crate::study::results::{LineResult, NoiseCase, NoiseSection, PatternNoise, StudyResults};

/// The level change below which a layout is not worth laying for noise, dB(A): 1 dB, taken
/// here as the smallest change worth a layout (a listener's just-noticeable difference of a
/// steady level is of this order: E. Zwicker and H. Fastl, *Psychoacoustics: Facts and
/// Models*, 3rd ed., 2007, ch. 7). A convention of this report, not a standard's limit.
pub const NOTICEABLE_DB: f64 = 1.0;

/// The noise cases of a finished study, as `(line type index, count)`: the `[search] top`
/// best-ranked counts of every line type (at least one), in line then rank order. Empty
/// without `[noise]`.
pub fn noise_cases(r: &StudyResults) -> Vec<(usize, usize)> {
    if r.study.noise.is_none() {
        return Vec::new();
    }
    let top = r.study.top.max(1);
    r.lines
        .iter()
        .enumerate()
        .flat_map(|(li, l)| {
            l.sweep
                .ranked()
                .iter()
                .take(top)
                .map(|row| (li, row.sleepers))
                .collect::<Vec<_>>()
        })
        .collect()
}

/// The pattern cases whose winner's sound power is compared with the regular layout's, as
/// `(line type index, index in its patterns)`, for the pattern cases `patterns` (`(line type
/// index, case)`, in [`super::pattern_cases`] order): every one. Empty without `[noise]`.
pub fn pattern_noise_cases(
    r: &StudyResults,
    patterns: &[(usize, PatternCase)],
) -> Vec<(usize, usize)> {
    if r.study.noise.is_none() {
        return Vec::new();
    }
    let mut out = Vec::new();
    for li in 0..r.lines.len() {
        let n = patterns.iter().filter(|(i, _)| *i == li).count();
        out.extend((0..n).map(|pi| (li, pi)));
    }
    out
}

/// Put the noise cases into the results: `cases` as `(line type index, case)` in
/// [`noise_cases`] order, `patterns` as `(line type index, index in its patterns, regular
/// layout, winner)`; with the notes. Call after the pattern cases are attached. Pure; without
/// `[noise]` nothing changes.
pub fn attach_noise(
    r: &mut StudyResults,
    cases: Vec<(usize, NoiseCase)>,
    patterns: Vec<(usize, usize, NoiseCase, NoiseCase)>,
) {
    if r.study.noise.is_none() {
        return;
    }
    for l in &mut r.lines {
        l.noise = Some(NoiseSection {
            cases: Vec::new(),
            patterns: Vec::new(),
            ranking_note: String::new(),
            pattern_note: String::new(),
        });
    }
    for (li, c) in cases {
        if let Some(sec) = r.lines.get_mut(li).and_then(|l| l.noise.as_mut()) {
            sec.cases.push(c);
        }
    }
    for (li, pi, uniform, pattern) in patterns {
        let Some(l) = r.lines.get_mut(li) else {
            continue;
        };
        let Some(c) = l.patterns.get(pi) else {
            continue;
        };
        let row = PatternNoise {
            family: c.result.family.label(),
            sleepers: c.result.sleepers,
            gain_dba: uniform.spectrum.total_lwa_db - pattern.spectrum.total_lwa_db,
            uniform,
            pattern,
        };
        if let Some(sec) = l.noise.as_mut() {
            sec.patterns.push(row);
        }
    }
    for l in &mut r.lines {
        let ranking = noise_ranking_note(l);
        let pattern = pattern_noise_note(l);
        if let Some(sec) = l.noise.as_mut() {
            sec.ranking_note = ranking;
            sec.pattern_note = pattern;
        }
    }
}

/// Does ranking the top counts by their worst A-weighted sound power keep the objective's
/// order? One sentence with the counts in both orders and the spread of their dB(A) totals.
/// (Only the top counts have a spectrum here; a ranking of every count by dB(A) is the
/// `sound-power-a` statistic's.)
pub fn noise_ranking_note(l: &LineResult) -> String {
    let Some(sec) = &l.noise else {
        return String::new();
    };
    let cases = &sec.cases;
    if cases.is_empty() {
        return String::new();
    }
    let fd: Vec<usize> = cases.iter().map(|c| c.sleepers).collect();
    let mut by_dba: Vec<&NoiseCase> = cases.iter().collect();
    // stable: ties keep the objective's order
    by_dba.sort_by(|a, b| a.spectrum.total_lwa_db.total_cmp(&b.spectrum.total_lwa_db));
    let quiet: Vec<usize> = by_dba.iter().map(|c| c.sleepers).collect();
    let lo = by_dba.first().map_or(0.0, |c| c.spectrum.total_lwa_db);
    let hi = by_dba.last().map_or(0.0, |c| c.spectrum.total_lwa_db);
    let list = |v: &[usize]| {
        v.iter()
            .map(usize::to_string)
            .collect::<Vec<_>>()
            .join(", ")
    };
    if cases.len() == 1 {
        return format!(
            "One count has a spectrum ([search] top = 1): {} sleepers, {:.1} dB(A).",
            fd[0], lo
        );
    }
    let mut s = format!(
        "Ranked by their worst A-weighted sound power, the top {} counts of the objective \
         ({}) order as {} ({:.1}–{:.1} dB(A), a spread of {:.1} dB): ",
        cases.len(),
        list(&fd),
        list(&quiet),
        lo,
        hi,
        hi - lo
    );
    if quiet == fd {
        s.push_str(
            "the same order, so among these counts dB(A) picks the objective's best (the \
             other counts are not in this section: a ranking of every count by dB(A) is the \
             statistic sound_power_a's).",
        );
    } else if quiet.first() == fd.first() {
        s.push_str(
            "the same quietest count as the objective's best, in another order (among these \
             counts only).",
        );
    } else {
        let _ = write!(
            s,
            "the quietest is {}, not the objective's best {}",
            quiet[0], fd[0]
        );
        let gap = cases[0].spectrum.total_lwa_db - lo;
        let _ = write!(s, ", by {gap:.1} dB(A)");
        if gap < NOTICEABLE_DB {
            let _ = write!(s, ", less than the {NOTICEABLE_DB} dB a listener notices");
        }
        s.push('.');
    }
    s
}

/// The pattern winners' A-weighted gains beside the peak (the search's objective) and
/// band-rms gains, and whether a winner is worth laying for noise: its gain at least
/// [`NOTICEABLE_DB`]. Empty without pattern noise rows.
pub fn pattern_noise_note(l: &LineResult) -> String {
    let Some(sec) = &l.noise else {
        return String::new();
    };
    let mut parts = Vec::new();
    for (pi, p) in sec.patterns.iter().enumerate() {
        let (Some(c), Some(v)) = (l.patterns.get(pi), l.pattern_verdicts.get(pi)) else {
            continue;
        };
        let worth = if p.gain_dba >= NOTICEABLE_DB {
            format!("worth laying for noise: at least the {NOTICEABLE_DB} dB a listener notices")
        } else if p.gain_dba > 0.0 {
            format!(
                "not worth laying for noise alone: less than the {NOTICEABLE_DB} dB a listener \
                 notices"
            )
        } else {
            "not worth laying for noise: it is not quieter".to_string()
        };
        parts.push(format!(
            "{} at {} sleepers: {:.1} dB(A) against {:.1} dB(A) regular, a gain of {:.1} dB(A) \
             beside {:.1} dB on the objective and {:.1} dB in band rms; {}.",
            p.family,
            p.sleepers,
            p.pattern.spectrum.total_lwa_db,
            p.uniform.spectrum.total_lwa_db,
            p.gain_dba,
            c.gain_db,
            v.band_rms_gain_db,
            worth
        ));
    }
    parts.join(" ")
}
