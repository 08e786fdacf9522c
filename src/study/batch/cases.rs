//! Computing the count cases of a study: the grid check before anything is written, one
//! evaluator per line type with work, each missing case computed and written as it
//! finishes (stopping between cases when the run is cancelled), and `[search] extend`'s
//! widening of a range whose best count lies at an edge.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::design::decay::{en15461, En15461Options};
use crate::design::robust::{evaluate_shared, Objective, Robust};
use crate::error::{Error, Result};
use crate::study::results::{CaseResult, DecayRow};
use crate::study::spec::ResolvedStudy;

use super::store::{find_case, FoundCase, Kind, Store};
use super::{name_case, CaseKey, Progress};

/// Compute one case (no I/O).
pub fn compute_case(s: &ResolvedStudy, ev: &Robust, line: usize, n: usize) -> Result<CaseResult> {
    let design = ev.evaluate_count(n)?;
    Ok(case_result(s, line, n, design, count_decay(s, n)?))
}

/// The EN 15461 decay rates of count `n` of the study's model (the same for every line type).
fn count_decay(s: &ResolvedStudy, n: usize) -> Result<Vec<DecayRow>> {
    let mut m = s.model.clone();
    m.layout.sleepers = n;
    Ok(en15461(&m, &En15461Options::default())?
        .iter()
        .map(DecayRow::from)
        .collect())
}

fn case_result(
    s: &ResolvedStudy,
    line: usize,
    n: usize,
    design: crate::design::objective::DesignResult,
    decay: Vec<DecayRow>,
) -> CaseResult {
    CaseResult {
        fingerprint: Kind::Count { n }.fingerprint(s, line),
        line_type: s.line_types[line].name.clone(),
        sleepers: n,
        design,
        decay,
    }
}

/// The cases of count `n` of the line types `lines` of one study (`evs[i]` the objective of
/// `lines[i]`), computed together: line types whose tolerance samples are the same tracks
/// share their grid stages, plain line types the design's own ([`evaluate_shared`]), and the
/// count's decay rates are computed once; each case is [`compute_case`]'s, bit for bit. An
/// error names its line type (its index in `lines`).
pub fn compute_cases(
    s: &ResolvedStudy,
    evs: &[&Robust],
    lines: &[usize],
    n: usize,
) -> std::result::Result<Vec<CaseResult>, (usize, Error)> {
    let mut m = s.model.clone();
    m.layout.sleepers = n;
    let designs = evaluate_shared(evs, &m)?;
    let decay = count_decay(s, n).map_err(|e| (0, e))?;
    Ok(lines
        .iter()
        .zip(designs)
        .map(|(&line, d)| case_result(s, line, n, d, decay.clone()))
        .collect())
}

/// Every line type's grid must resolve its track's sharpest in-band resonance
/// ([`crate::design::objective::check_grid`]), checked before anything is written.
pub(super) fn check_grids(studies: &[ResolvedStudy]) -> Result<()> {
    let checks: Vec<(&ResolvedStudy, usize)> = studies
        .iter()
        .flat_map(|s| (0..s.line_types.len()).map(move |i| (s, i)))
        .collect();
    checks.par_iter().try_for_each(|&(s, i)| {
        let l = &s.line_types[i];
        let field = format!(
            "envelope.df_hz (line type '{}' of study '{}')",
            l.name, s.name
        );
        let counts = s.reachable_counts(i);
        let field = if s.extend_max.is_some() {
            format!("{field}, at the counts search.extend_max may reach")
        } else {
            field
        };
        crate::design::objective::check_grid(&s.model, &l.envelope, &counts, &field)
    })
}

/// Build the evaluator of every line type that has work (`needed`), in parallel.
pub(super) fn evaluators(
    studies: &[ResolvedStudy],
    needed: &[CaseKey],
) -> Result<BTreeMap<(usize, usize), Robust>> {
    let mut keys: Vec<(usize, usize)> = needed.iter().map(|k| (k.study, k.line)).collect();
    keys.sort_unstable();
    keys.dedup();
    let evs: Vec<((usize, usize), Robust)> = keys
        .par_iter()
        .map(|&(si, li)| {
            Robust::new(&studies[si].model, &studies[si].line_types[li].envelope)
                .map(|e| ((si, li), e))
        })
        .collect::<Result<_>>()?;
    Ok(evs.into_iter().collect())
}

/// Counts `[search] extend` adds to a side of a line type's range in one round (computed in
/// parallel): small, so that few counts beyond the best are computed, and more than one, so
/// that a round keeps both cores busy.
pub const EXTEND_STEP: usize = 3;

/// The cases `[search] extend` added to a study: how many in all, how many found on disk.
#[derive(Debug, Clone, Copy, Default)]
pub struct Widened {
    pub total: usize,
    pub reused: usize,
}

/// `[search] extend`: while the recommendation of a line type rests on an edge of its range
/// ([`crate::study::analysis::range_edges`], from the cases alone) and that side has not
/// grown by `extend_max` counts (nor reached 2 or the layout limit), add up to
/// [`EXTEND_STEP`] counts on that side and compute them (each read from the first folder of
/// `dirs` that has it, else computed and written atomically under `out`). Deterministic
/// (each round depends only on the cases), so a resumed run or a merge takes the same rounds
/// and reuses every case file. Returns the study with the widened counts (and each widened
/// line type's `widened_from`) and its cases; the case fingerprints stay those of the study
/// as resolved. Without `extend`, the study and cases unchanged.
pub fn widen(
    s: &ResolvedStudy,
    mut cases: Vec<Vec<FoundCase>>,
    dirs: &[PathBuf],
    out: &Path,
    progress: &dyn Progress,
    study_index: usize,
) -> Result<(ResolvedStudy, Vec<Vec<FoundCase>>, Widened)> {
    let mut added = Widened::default();
    if s.extend_max.is_none() {
        return Ok((s.clone(), cases, added));
    }
    let mut ev: BTreeMap<usize, Robust> = BTreeMap::new();
    loop {
        let mut todo: Vec<(usize, usize)> = Vec::new();
        for (li, lc) in cases.iter().enumerate() {
            let reach = s.reachable_counts(li);
            let (Some(&r0), Some(&r1)) = (reach.first(), reach.last()) else {
                continue;
            };
            let (Some(c0), Some(c1)) = (
                lc.first().map(|c| c.result.sleepers),
                lc.last().map(|c| c.result.sleepers),
            ) else {
                continue;
            };
            let results: Vec<CaseResult> = lc.iter().map(|c| c.result.clone()).collect();
            let [lo, hi] = crate::study::analysis::range_edges(s, li, &results);
            if lo && c0 > r0 {
                todo.extend((c0.saturating_sub(EXTEND_STEP).max(r0)..c0).map(|n| (li, n)));
            }
            if hi && c1 < r1 {
                todo.extend((c1 + 1..=(c1 + EXTEND_STEP).min(r1)).map(|n| (li, n)));
            }
        }
        if todo.is_empty() {
            break;
        }
        progress.extend_start(study_index, todo.len());
        let mut found: Vec<Option<FoundCase>> = todo
            .iter()
            .map(|&(li, n)| find_case(s, li, n, dirs))
            .collect();
        added.total += todo.len();
        added.reused += found.iter().filter(|f| f.is_some()).count();
        for (&(li, _), f) in todo.iter().zip(&found) {
            if f.is_none() && !ev.contains_key(&li) {
                ev.insert(li, Robust::new(&s.model, &s.line_types[li].envelope)?);
            }
            if f.is_some() {
                progress.case_done(study_index);
            }
        }
        let computed: Vec<Option<FoundCase>> = todo
            .par_iter()
            .zip(&found)
            .map(|(&(li, n), f)| -> Result<Option<FoundCase>> {
                if f.is_some() {
                    return Ok(None);
                }
                stop_if_cancelled(progress)?;
                let e = ev.get(&li).ok_or_else(|| Error::Numerical {
                    what: "batch",
                    frequency_hz: f64::NAN,
                    detail: "missing evaluator".into(),
                })?;
                let key = CaseKey {
                    study: study_index,
                    line: li,
                    sleepers: n,
                };
                let c = compute_case(s, e, li, n).map_err(|e| name_case(e, s, &key))?;
                let bytes = Store::new(out, s).save(li, Kind::Count { n }, &c)?;
                progress.case_done(study_index);
                Ok(Some(FoundCase { result: c, bytes }))
            })
            .collect::<Result<_>>()?;
        for ((&(li, _), f), c) in todo.iter().zip(found.iter_mut()).zip(computed) {
            if let Some(case) = f.take().or(c) {
                cases[li].push(case);
            }
        }
        for lc in &mut cases {
            lc.sort_by_key(|c| c.result.sleepers);
        }
    }
    let mut wide = s.clone();
    for (li, l) in wide.line_types.iter_mut().enumerate() {
        let counts: Vec<usize> = cases[li].iter().map(|c| c.result.sleepers).collect();
        if counts != l.counts {
            l.widened_from = match (l.counts.first(), l.counts.last()) {
                (Some(&a), Some(&b)) => Some([a, b]),
                _ => None,
            };
            l.counts = counts;
        }
    }
    Ok((wide, cases, added))
}

/// Compute the cases `todo` (in parallel; each written as it finishes) and report each to
/// `progress`. A cancelled run stops before its next case with [`Error::Cancelled`]: every
/// case finished so far stays on disk, and a rerun resumes from them.
pub(super) fn compute_missing(
    studies: &[ResolvedStudy],
    todo: &[CaseKey],
    out: &Path,
    progress: &dyn Progress,
) -> Result<()> {
    let evs = evaluators(studies, todo)?;
    // the sampled cases of one count of one study together (their line types may share the
    // samples' grid stages), and so the plain ones (one car, no samples: they may share the
    // design's grid stage, and the count's decay rates are computed once); every other case
    // alone, saved as soon as it is computed
    let together = |r: &Robust| match (r.has_sampled_tracks(), r.is_plain()) {
        (true, _) => Some(0),
        (false, true) => Some(1),
        (false, false) => None,
    };
    let mut groups: BTreeMap<(usize, usize, usize), Vec<&CaseKey>> = BTreeMap::new();
    for (i, k) in todo.iter().enumerate() {
        let alone = match evs.get(&(k.study, k.line)).and_then(together) {
            Some(g) => g,
            None => i + 2,
        };
        groups
            .entry((k.study, k.sleepers, alone))
            .or_default()
            .push(k);
    }
    let groups: Vec<Vec<&CaseKey>> = groups.into_values().collect();
    groups.par_iter().try_for_each(|keys| -> Result<()> {
        stop_if_cancelled(progress)?;
        let (si, n) = (keys[0].study, keys[0].sleepers);
        let s = &studies[si];
        let group_evs: Vec<&Robust> = keys
            .iter()
            .map(|k| {
                evs.get(&(k.study, k.line)).ok_or_else(|| Error::Numerical {
                    what: "batch",
                    frequency_hz: f64::NAN,
                    detail: "missing evaluator".into(),
                })
            })
            .collect::<Result<_>>()?;
        let lines: Vec<usize> = keys.iter().map(|k| k.line).collect();
        let cases =
            compute_cases(s, &group_evs, &lines, n).map_err(|(i, e)| name_case(e, s, keys[i]))?;
        for (k, c) in keys.iter().zip(cases) {
            Store::new(out, s).save(k.line, Kind::Count { n: k.sleepers }, &c)?;
            progress.case_done(k.study);
        }
        Ok(())
    })
}

/// [`Error::Cancelled`] once `progress` says the run is cancelled.
pub(super) fn stop_if_cancelled(progress: &dyn Progress) -> Result<()> {
    if progress.cancelled() {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}
