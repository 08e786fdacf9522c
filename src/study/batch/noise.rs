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

use crate::design::noise::{noise_bands, noise_spectra};
use crate::design::objective::Envelope;
use crate::design::pattern::PatternCase;
use crate::error::{Error, Result};
use crate::physics::model::Model;
use crate::physics::noise::NoiseSettings;
use crate::study::analysis;
use crate::study::results::{line_loads, NoiseCase, NoiseCaseFile, StudyResults};

use super::cases::stop_if_cancelled;
use super::store::{Kind, Store};
use super::Progress;

/// The noise cases: `(line type, case)` in [`analysis::noise_cases`] order, and per pattern
/// case `(line type, index in its patterns, regular layout, winner)`.
pub type NoiseChecks = (
    Vec<(usize, NoiseCase)>,
    Vec<(usize, usize, NoiseCase, NoiseCase)>,
);

/// One noise case to find or compute: its line type, the model it runs on (the count set, or
/// a pattern winner's positions), its file and fingerprint.
struct Job<'a> {
    line: usize,
    model: Model,
    kind: Kind<'a>,
    fingerprint: String,
}

/// Every noise case the finished study asks for, from the store or computed (in parallel,
/// once per fingerprint) and saved. Empty without `[noise]`.
pub(super) fn noise_checks(
    store: &Store,
    results: &StudyResults,
    patterns: &[(usize, PatternCase)],
    progress: &dyn Progress,
) -> Result<NoiseChecks> {
    let s = store.study;
    let Some(settings) = &s.noise else {
        return Ok((Vec::new(), Vec::new()));
    };
    let regular = |line: usize, n: usize| {
        let kind = Kind::Noise { n };
        let mut model = s.model.clone();
        model.layout.sleepers = n;
        model.layout.positions_m = None;
        Job {
            line,
            model,
            fingerprint: kind.fingerprint(s, line),
            kind,
        }
    };
    let mut jobs: Vec<Job> = analysis::noise_cases(results)
        .into_iter()
        .map(|(li, n)| regular(li, n))
        .collect();
    let top = jobs.len();
    let pairs = analysis::pattern_noise_cases(results, patterns);
    for &(li, pi) in &pairs {
        let Some((_, c)) = patterns.iter().filter(|(i, _)| *i == li).nth(pi) else {
            continue;
        };
        let n = c.result.sleepers;
        jobs.push(regular(li, n));
        let positions = &c.result.positions_m;
        let kind = Kind::PatternNoise {
            spec: &c.spec,
            n,
            positions_m: positions,
        };
        let mut model = s.model.clone();
        model.layout.sleepers = n;
        model.layout.positions_m = Some(positions.clone());
        jobs.push(Job {
            line: li,
            model,
            fingerprint: kind.fingerprint(s, li),
            kind,
        });
    }
    let done = run_jobs(store, settings, results, &jobs, progress)?;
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
fn run_jobs(
    store: &Store,
    settings: &NoiseSettings,
    results: &StudyResults,
    jobs: &[Job],
    progress: &dyn Progress,
) -> Result<Vec<NoiseCase>> {
    let s = store.study;
    let first = |i: usize| {
        !jobs[..i]
            .iter()
            .any(|o| o.fingerprint == jobs[i].fingerprint)
    };
    let unique: Vec<usize> = (0..jobs.len()).filter(|&i| first(i)).collect();
    let done: Vec<(String, NoiseCase)> = unique
        .par_iter()
        .map(|&i| -> Result<(String, NoiseCase)> {
            let j = &jobs[i];
            let same: Vec<&Job> = jobs
                .iter()
                .filter(|o| o.fingerprint == j.fingerprint)
                .collect();
            let found = same
                .iter()
                .find_map(|o| store.load::<NoiseCaseFile>(o.line, o.kind));
            let case = match found {
                Some(f) => f.case,
                None => {
                    stop_if_cancelled(progress)?;
                    let line = &results.lines[j.line].line;
                    let loads = line_loads(s, line);
                    worst_case(&j.model, settings, &line.envelope, &loads)?
                }
            };
            for o in same {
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

/// The worst A-weighted case of `model` over the envelope's speeds and loads (`loads` by
/// name), with the car at the model's vehicle position.
fn worst_case(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
    loads: &[String],
) -> Result<NoiseCase> {
    let band = settings.band_hz.unwrap_or(env.band_hz);
    let bands = noise_bands(model, band, "noise.band_hz")?;
    let speeds: Vec<f64> = env.speeds_kmh.iter().map(|v| v / 3.6).collect();
    let x_v = model.vehicle_x();
    let mut best: Option<NoiseCase> = None;
    for name in loads {
        let load = model.load(name)?.clone();
        let spectra = noise_spectra(model, settings, x_v, &load, &speeds, &bands, env.df_hz)?;
        for (v, sp) in env.speeds_kmh.iter().zip(spectra) {
            let louder = best
                .as_ref()
                .is_none_or(|b| sp.total_lwa_db > b.spectrum.total_lwa_db);
            if louder {
                best = Some(NoiseCase {
                    sleepers: model.layout.sleepers,
                    speed_kmh: *v,
                    load: load.name.clone(),
                    position_m: x_v,
                    vehicle: None,
                    spectrum: sp,
                });
            }
        }
    }
    best.ok_or_else(|| Error::Failure {
        what: "noise",
        detail: "the envelope has no speed or load".into(),
    })
}
