//! Finishing a study whose count cases are all present, as one straight pipeline
//! ([`finish_and_write`]): the ranking ([`analysis::finish`]), then the checks it asks for
//! (each case read from the [`Store`] when its fingerprint matches, else computed in
//! parallel and written as it finishes, so an interrupted run resumes), attached once
//! ([`analysis::attach_checks`]), then the report rendered and written.
//!
//! A cancelled run stops between check cases with [`Error::Cancelled`] before any report
//! file is written.

use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::design::pattern::{pattern_case, PatternCase};
use crate::design::verify_td::{batch_for, check_case_batched, TimeDomainCase, TimeDomainCheck};
use crate::error::{Error, Result};
use crate::physics::model::Model;
use crate::study::analysis::{self, Checks};
use crate::study::results::{CaseResult, PatternCaseFile, StudyResults, TimeDomainCaseFile};
use crate::study::spec::ResolvedStudy;

use super::cases::stop_if_cancelled;
use super::files::write_atomic;
use super::store::{study_dir, FoundCase, Kind, Store};
use super::{io_err, name_case, CaseKey, Progress, Renderer};

/// Finish a study from its cases and write its report (and its case files, when merging
/// from elsewhere) under `out`: finish → checks → attach → render → write.
pub fn finish_and_write(
    s: &ResolvedStudy,
    cases: Vec<Vec<FoundCase>>,
    out: &Path,
    render: &Renderer,
    progress: &dyn Progress,
    study_index: usize,
) -> Result<()> {
    let store = Store::new(out, s);
    // cases gathered from elsewhere are copied byte for byte
    for (li, lc) in cases.iter().enumerate() {
        for c in lc {
            store.write(
                li,
                Kind::Count {
                    n: c.result.sleepers,
                },
                &c.bytes,
            )?;
        }
    }
    let cases: Vec<Vec<CaseResult>> = cases
        .into_iter()
        .map(|lc| lc.into_iter().map(|c| c.result).collect())
        .collect();
    let mut results = analysis::finish(s, cases)?;
    let checks = run_checks(&store, &results, progress, study_index)?;
    analysis::attach_checks(&mut results, checks);
    let files = render(&results)?;
    stop_if_cancelled(progress)?;
    let dir = study_dir(out, s);
    for (rel, bytes) in files {
        let p = dir.join(rel);
        write_atomic(&p, &bytes).map_err(|e| io_err("writing", &p, e))?;
    }
    Ok(())
}

/// Every check the ranking asks for: the time-domain check of the ranking, the pattern
/// searches, the moving car on the pattern winners (which reuses the ranking's own
/// time-domain check of a count when it has one) and the noise cases.
fn run_checks(
    store: &Store,
    results: &StudyResults,
    progress: &dyn Progress,
    study_index: usize,
) -> Result<Checks> {
    let time_domain = time_domain_checks(store, results, progress, study_index)?;
    let patterns = pattern_checks(store, results, progress, study_index)?;
    let pattern_time_domain = pattern_time_domain_checks(
        store,
        results,
        &patterns,
        &time_domain,
        progress,
        study_index,
    )?;
    let (noise, pattern_noise) =
        super::noise::noise_checks(store, results, &patterns, progress, study_index)?;
    Ok(Checks {
        time_domain,
        patterns,
        pattern_time_domain,
        noise,
        pattern_noise,
    })
}

/// A check's error names its case.
fn at_case(e: Error, s: &ResolvedStudy, study: usize, line: usize, sleepers: usize) -> Error {
    let key = CaseKey {
        study,
        line,
        sleepers,
    };
    name_case(e, s, &key)
}

/// The time-domain checks of the ranking (`[verify] time_domain`): each case of
/// [`analysis::time_domain_cases`] from the store, else simulated and saved.
fn time_domain_checks(
    store: &Store,
    results: &StudyResults,
    progress: &dyn Progress,
    study_index: usize,
) -> Result<Vec<(usize, TimeDomainCheck)>> {
    let s = store.study;
    if s.verify_time_domain.is_none() {
        return Ok(Vec::new());
    }
    let jobs: Vec<Job> = analysis::time_domain_cases(results)
        .into_iter()
        .map(|(line, case)| Job::regular(store, line, case, None))
        .collect();
    let done = simulate(store, &jobs, progress, study_index)?;
    Ok(jobs.iter().zip(done).map(|(j, c)| (j.line, c)).collect())
}

/// The pattern searches (`[[search.pattern]]`): each case of [`analysis::pattern_cases`]
/// from the store, else searched and saved.
fn pattern_checks(
    store: &Store,
    results: &StudyResults,
    progress: &dyn Progress,
    study_index: usize,
) -> Result<Vec<(usize, PatternCase)>> {
    let s = store.study;
    let cases = analysis::pattern_cases(results)?;
    cases
        .par_iter()
        .map(|(li, _, spec, n)| -> Result<(usize, PatternCase)> {
            let kind = Kind::Pattern { spec, n: *n };
            if let Some(f) = store.load::<PatternCaseFile>(*li, kind) {
                return Ok((*li, f.case));
            }
            stop_if_cancelled(progress)?;
            let line = &s.line_types[*li];
            let case = pattern_case(&s.model, &line.envelope, spec, *n)
                .map_err(|e| at_case(e, s, study_index, *li, *n))?;
            let file = PatternCaseFile {
                fingerprint: kind.fingerprint(s, *li),
                line_type: line.name.clone(),
                case,
            };
            store.save(*li, kind, &file)?;
            Ok((*li, file.case))
        })
        .collect()
}

/// One time-domain simulation: its line type, the model it runs on (the study's, or a
/// pattern winner's positions), the case, its file and fingerprint, and the check when it
/// is already known (from the store, or from the ranking's own check).
struct Job {
    line: usize,
    model: Model,
    case: TimeDomainCase,
    path: PathBuf,
    fingerprint: String,
    found: Option<TimeDomainCheck>,
}

impl Job {
    /// The regular layout at `case`: `known` (the ranking's own check), else its file.
    fn regular(
        store: &Store,
        line: usize,
        case: TimeDomainCase,
        known: Option<TimeDomainCheck>,
    ) -> Self {
        let kind = Kind::TimeDomain { case: &case };
        let found = known.or_else(|| {
            store
                .load::<TimeDomainCaseFile>(line, kind)
                .map(|f| f.check)
        });
        Job {
            line,
            model: store.study.model.clone(),
            path: store.path(line, kind),
            fingerprint: kind.fingerprint(store.study, line),
            found,
            case,
        }
    }

    /// A pattern winner `c` at `case`: the study's model on the winner's positions.
    fn pattern(store: &Store, line: usize, c: &PatternCase, case: TimeDomainCase) -> Self {
        let positions = &c.result.positions_m;
        let kind = Kind::PatternTimeDomain {
            spec: &c.spec,
            case: &case,
            positions_m: positions,
        };
        let mut model = store.study.model.clone();
        model.layout.sleepers = case.sleepers;
        model.layout.positions_m = Some(positions.clone());
        let found = store
            .load::<TimeDomainCaseFile>(line, kind)
            .map(|f| f.check);
        Job {
            line,
            model,
            path: store.path(line, kind),
            fingerprint: kind.fingerprint(store.study, line),
            found,
            case,
        }
    }
}

/// The checks of `jobs`, in order: each found one as it is, each missing one simulated (in
/// parallel, once per file when two jobs share one) and saved. Reports the realisations to
/// simulate, then each one, to `progress`; a cancelled run stops before its next case.
fn simulate(
    store: &Store,
    jobs: &[Job],
    progress: &dyn Progress,
    study_index: usize,
) -> Result<Vec<TimeDomainCheck>> {
    let s = store.study;
    let Some(settings) = &s.verify_time_domain else {
        return Ok(Vec::new());
    };
    let first = |i: usize| !jobs[..i].iter().any(|o| o.path == jobs[i].path);
    let unique: Vec<usize> = (0..jobs.len()).filter(|&i| first(i)).collect();
    let missing = unique.iter().filter(|&&i| jobs[i].found.is_none()).count();
    progress.time_domain_start(study_index, missing * settings.realisations);
    let batch = batch_for(settings.realisations, missing, rayon::current_num_threads());
    let step = || {
        progress.time_domain_step(study_index);
        if progress.cancelled() {
            std::ops::ControlFlow::Break(())
        } else {
            std::ops::ControlFlow::Continue(())
        }
    };
    let done: Vec<(PathBuf, TimeDomainCheck)> = unique
        .par_iter()
        .map(|&i| -> Result<(PathBuf, TimeDomainCheck)> {
            let j = &jobs[i];
            if let Some(c) = &j.found {
                return Ok((j.path.clone(), c.clone()));
            }
            stop_if_cancelled(progress)?;
            let line = &s.line_types[j.line];
            let check =
                check_case_batched(&j.model, &line.envelope, &j.case, settings, &step, batch)
                    .map_err(|e| at_case(e, s, study_index, j.line, j.case.sleepers))?;
            let file = TimeDomainCaseFile {
                fingerprint: j.fingerprint.clone(),
                line_type: line.name.clone(),
                check,
            };
            let bytes = super::store::case_json(&file);
            write_atomic(&j.path, &bytes).map_err(|e| io_err("writing", &j.path, e))?;
            Ok((j.path.clone(), file.check))
        })
        .collect::<Result<_>>()?;
    let get = |p: &Path| done.iter().find(|(q, _)| q == p).map(|(_, c)| c.clone());
    Ok(jobs.iter().filter_map(|j| get(&j.path)).collect())
}

/// The moving car on the pattern winners (`[verify] time_domain` with
/// `[[search.pattern]]`, [`analysis::pattern_time_domain_cases`]): per pattern case the
/// regular layout (the ranking's own check of the count when it has one, else its file, else
/// simulated: the same case and fingerprint) and the winner's positions.
fn pattern_time_domain_checks(
    store: &Store,
    results: &StudyResults,
    patterns: &[(usize, PatternCase)],
    ranked: &[(usize, TimeDomainCheck)],
    progress: &dyn Progress,
    study_index: usize,
) -> Result<Vec<(usize, usize, TimeDomainCheck, TimeDomainCheck)>> {
    if store.study.verify_time_domain.is_none() {
        return Ok(Vec::new());
    }
    let cases = analysis::pattern_time_domain_cases(results, patterns);
    if cases.is_empty() {
        return Ok(Vec::new());
    }
    let mut jobs: Vec<Job> = Vec::new();
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for (li, pi, case) in &cases {
        let Some((_, pc)) = patterns.iter().filter(|(i, _)| i == li).nth(*pi) else {
            continue;
        };
        let known = ranked
            .iter()
            .find(|(i, c)| i == li && c.sleepers == case.sleepers)
            .map(|(_, c)| c.clone());
        jobs.push(Job::regular(store, *li, case.clone(), known));
        jobs.push(Job::pattern(store, *li, pc, case.clone()));
        pairs.push((*li, *pi));
    }
    let done = simulate(store, &jobs, progress, study_index)?;
    Ok(pairs
        .into_iter()
        .zip(done.chunks(2))
        .filter_map(|((li, pi), pair)| match pair {
            [u, p] => Some((li, pi, u.clone(), p.clone())),
            _ => None,
        })
        .collect())
}
