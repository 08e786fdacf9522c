//! The noise cases of a finished study (`[noise]`, MODEL.md §10): the sound power of the top
//! counts of every line type and of the pattern winners against their regular layout, each
//! at the worst A-weighted case of the line type's envelope
//! ([`crate::study::analysis::noise_cases`], [`crate::study::analysis::pattern_noise_cases`]).
//!
//! Each case is a file of the [`Store`] ([`Kind::Noise`], [`Kind::PatternNoise`]). Cases of
//! one fingerprint (the same count, model, settings and envelope: a count that two line types
//! of one envelope rank in their top, or a pattern case's regular layout that is also a top
//! count) are computed once and written to every line type that asks for them; each is
//! written as soon as it is computed, so an interrupted run loses no finished case.

use rayon::prelude::*;

use crate::design::noise::{noise_bands, BasisRequest, NoiseBases};
use crate::design::objective::{worst_noise_requests, worst_noise_shared, Envelope};
use crate::design::pattern::PatternCase;
use crate::error::{Error, Result};
use crate::physics::model::Model;
use crate::physics::noise::field::Band;
use crate::physics::noise::NoiseSettings;
use crate::study::analysis;
use crate::study::results::{NoiseCase, NoiseCaseFile, StudyResults};

use super::cases::stop_if_cancelled;
use super::store::{Kind, Store};
use super::Progress;

/// The noise cases: `(line type, case)` in [`analysis::noise_cases`] order, and per pattern
/// case `(line type, index in its patterns, regular layout, winner)`.
pub type NoiseChecks = (
    Vec<(usize, NoiseCase)>,
    Vec<(usize, usize, NoiseCase, NoiseCase)>,
);

/// One noise case to find or compute: its line type, the model and envelope it runs on (the
/// count set, or a pattern winner's positions; the car positions of a pattern comparison),
/// its file and fingerprint.
struct Job<'a> {
    line: usize,
    model: Model,
    env: Envelope,
    kind: Kind<'a>,
    fingerprint: String,
}

/// Every noise case the finished study asks for, from the store or computed (in parallel,
/// once per fingerprint) and saved. Empty without `[noise]`.
///
/// A pattern winner's car stands at `envelope.track_positions` positions along the track
/// (over whole cells of the pattern, as its search); the regular layout it is compared with
/// at as many positions across one bay, its period (so each layout's worst case is over
/// every car position of its own track).
pub(super) fn noise_checks(
    store: &Store,
    results: &StudyResults,
    patterns: &[(usize, PatternCase)],
    progress: &dyn Progress,
    study_index: usize,
) -> Result<NoiseChecks> {
    let s = store.study;
    let Some(settings) = &s.noise else {
        return Ok((Vec::new(), Vec::new()));
    };
    let count_model = |n: usize| {
        let mut model = s.model.clone();
        model.layout.sleepers = n;
        model.layout.positions_m = None;
        model
    };
    let mut jobs: Vec<Job> = analysis::noise_cases(results)
        .into_iter()
        .map(|(line, n)| {
            let kind = Kind::Noise { n };
            Job {
                line,
                model: count_model(n),
                env: s.line_types[line].envelope.clone(),
                fingerprint: kind.fingerprint(s, line),
                kind,
            }
        })
        .collect();
    let top = jobs.len();
    let pairs = analysis::pattern_noise_cases(results, patterns);
    for &(li, pi) in &pairs {
        let Some((_, c)) = patterns.iter().filter(|(i, _)| *i == li).nth(pi) else {
            continue;
        };
        let n = c.result.sleepers;
        let env = &s.line_types[li].envelope;
        let regular = Kind::PatternNoise {
            spec: &c.spec,
            n,
            positions_m: None,
        };
        let mut across_bay = env.clone();
        across_bay.positions = env.track_positions;
        jobs.push(Job {
            line: li,
            model: count_model(n),
            env: across_bay,
            fingerprint: regular.fingerprint(s, li),
            kind: regular,
        });
        let positions = &c.result.positions_m;
        let kind = Kind::PatternNoise {
            spec: &c.spec,
            n,
            positions_m: Some(positions),
        };
        let mut model = count_model(n);
        model.layout.positions_m = Some(positions.clone());
        jobs.push(Job {
            line: li,
            model,
            env: env.clone(),
            fingerprint: kind.fingerprint(s, li),
            kind,
        });
    }
    let done = run_jobs(store, settings, &jobs, progress, study_index)?;
    let cases = jobs[..top]
        .iter()
        .zip(&done)
        .map(|(j, c)| (j.line, c.clone()))
        .collect();
    let pattern_rows = pairs
        .iter()
        .zip(done[top..].chunks(2))
        .filter_map(|(&(li, pi), pair)| match pair {
            [u, p] => Some((li, pi, u.clone(), p.clone())),
            _ => None,
        })
        .collect();
    Ok((cases, pattern_rows))
}

/// The case of every job, in order: found in the store (under any job of the same
/// fingerprint), else computed once per fingerprint and saved to every job's file.
///
/// Two phases: the fields of the cases to compute are listed
/// ([`worst_noise_requests`]) and the bases two or more of them share computed once each
/// ([`NoiseBases::shared`], in parallel); then every case is composed (in parallel), each
/// field from its shared basis or from its own. No lock is held around a computation, so a
/// rayon worker never waits inside one. The store is dropped with the section;
/// `progress` hears how many fields were solved from how many bases
/// ([`Progress::noise_solved`]).
fn run_jobs(
    store: &Store,
    settings: &NoiseSettings,
    jobs: &[Job],
    progress: &dyn Progress,
    study_index: usize,
) -> Result<Vec<NoiseCase>> {
    let s = store.study;
    let first = |i: usize| {
        !jobs[..i]
            .iter()
            .any(|o| o.fingerprint == jobs[i].fingerprint)
    };
    let unique: Vec<usize> = (0..jobs.len()).filter(|&i| first(i)).collect();
    let same = |j: &Job| -> Vec<&Job> {
        jobs.iter()
            .filter(|o| o.fingerprint == j.fingerprint)
            .collect()
    };
    let found: Vec<Option<NoiseCase>> = unique
        .par_iter()
        .map(|&i| {
            same(&jobs[i])
                .iter()
                .find_map(|o| store.load::<NoiseCaseFile>(o.line, o.kind))
                .map(|f| f.case)
        })
        .collect();
    // a case whose fields cannot be listed shares none: it refuses below with
    // worst_noise's own error
    let requests: Vec<BasisRequest> = unique
        .iter()
        .zip(&found)
        .filter(|(_, f)| f.is_none())
        .flat_map(|(&i, _)| {
            let j = &jobs[i];
            case_inputs(&j.model, settings, &j.env)
                .and_then(|(bands, env)| worst_noise_requests(&j.model, settings, &env, &bands))
                .unwrap_or_default()
        })
        .collect();
    let bases = NoiseBases::shared(&requests, &|| stop_if_cancelled(progress))?;
    let done: Vec<(String, NoiseCase)> = unique
        .par_iter()
        .zip(found)
        .map(|(&i, found)| -> Result<(String, NoiseCase)> {
            let j = &jobs[i];
            let case = match found {
                Some(c) => c,
                None => {
                    stop_if_cancelled(progress)?;
                    worst_case(&j.model, settings, &j.env, &bases)?
                }
            };
            for o in same(j) {
                let file = NoiseCaseFile {
                    fingerprint: o.fingerprint.clone(),
                    line_type: s.line_types[o.line].name.clone(),
                    case: case.clone(),
                };
                store.save(o.line, o.kind, &file)?;
            }
            Ok((j.fingerprint.clone(), case))
        })
        .collect::<Result<_>>()?;
    progress.noise_solved(study_index, bases.fields(), bases.computed());
    jobs.iter()
        .map(|j| {
            done.iter()
                .find(|(f, _)| *f == j.fingerprint)
                .map(|(_, c)| c.clone())
                .ok_or_else(|| Error::Failure {
                    what: "noise",
                    detail: format!("no case computed for {} sleepers", j.model.layout.sleepers),
                })
        })
        .collect()
}

/// The bands of a case (`[noise] band_hz`, else the envelope's band) and its envelope
/// without load weights (they weight the objective's mean over loads; the section reports
/// the worst load).
fn case_inputs(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
) -> Result<(Vec<Band>, Envelope)> {
    let band = settings.band_hz.unwrap_or(env.band_hz);
    let bands = noise_bands(model, band, "noise.band_hz")?;
    let mut env = env.clone();
    env.load_weights.clear();
    Ok((bands, env))
}

/// The worst A-weighted case of `model` over the envelope (every speed × load × car position
/// × fleet car, [`worst_noise`], the bases of `bases` shared); the envelope's load weights
/// are left out ([`case_inputs`]).
fn worst_case(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
    bases: &NoiseBases,
) -> Result<NoiseCase> {
    let (bands, env) = case_inputs(model, settings, env)?;
    let w = worst_noise_shared(model, settings, &env, &bands, bases)?;
    Ok(NoiseCase {
        sleepers: model.layout.sleepers,
        speed_kmh: w.speed_kmh,
        load: w.load,
        position_offset_m: w.position_offset_m,
        vehicle: w.vehicle,
        spectrum: w.spectrum,
    })
}
