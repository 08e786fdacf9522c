//! Batch runs of studies: cases, resumable atomic results, shards and merge.
//!
//! A *case* is one (study, line type, sleeper count): its objective ([`crate::design::objective::DesignResult`]) and
//! its EN 15461 decay spectrum. Cases are enumerated in a fixed order; each finished case is
//! written atomically (temporary file, then rename) to
//! `<out>/<study>/cases/<line type>/<N>.json` with the study's fingerprint, so a run that is
//! killed and started again computes only what is missing, and `--shard K/N` runs the cases
//! with `index mod N == K`. When every case of a study is present, the study is *finished*:
//! the stage that needs all counts (ranking, refinement of the best counts, decay-rate
//! verification, figures' extra curves, and with `[verify] time_domain` the time-domain
//! checks, each cached as `cases/<line type>/time_domain/<N>.json`) runs and the report is
//! rendered. A merge is the same
//! finishing step over case files gathered from several shard folders, so it gives exactly
//! what one run gives. A run whose [`Progress::cancelled`] turns true stops between cases
//! with [`Error::Cancelled`]; a rerun resumes from the case files on disk.
//!
//! - this file: cases and shards, progress, [`run`] and [`merge`];
//! - `store.rs`: the one store of every cached case kind (fingerprint, path, load, save);
//! - `cases.rs`: computing the count cases, `[search] extend`'s widening;
//! - `checks.rs`: finishing a study (ranking → checks → attach → render → write);
//! - `noise.rs`: the noise cases of a finished study (`[noise]`);
//! - `files.rs`: output targets and atomic writes.

mod cases;
mod checks;
mod files;
mod noise;
mod store;

pub use cases::{compute_case, widen, Widened, EXTEND_STEP};
pub use checks::finish_and_write;
pub use files::{check_output_dir, output_target, write_atomic, OutputTarget};
pub use store::{
    case_json, find_case, gather, study_dir, Cached, Found, FoundCase, Kind, Store,
    NOISE_CASE_VERSION, PATTERN_CASE_VERSION, TIME_DOMAIN_METHOD,
};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::error::{Error, InvalidInput, Result};
use crate::study::results::{CaseResult, StudyResults};
use crate::study::spec::ResolvedStudy;

use cases::{check_grids, compute_missing};
use files::remove_stale_temporaries;

/// Where a case lives: study index, line-type index, count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct CaseKey {
    pub study: usize,
    pub line: usize,
    pub sleepers: usize,
}

/// A shard `K/N`: this run takes the cases with `index mod N == K` (`0 ≤ K < N`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parse `K/N` (0-based `K`, as Slurm's `$SLURM_ARRAY_TASK_ID` with `--array=0-(N-1)`).
    pub fn parse(s: &str) -> std::result::Result<Self, InvalidInput> {
        let bad = |why: &str| InvalidInput::new("--shard", why, format!("'{s}'"));
        let (k, n) = s.split_once('/').ok_or_else(|| bad("must be K/N"))?;
        let k: usize = k
            .trim()
            .parse()
            .map_err(|_| bad("K must be a whole number"))?;
        let n: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N must be a whole number"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k >= n {
            return Err(bad("K must be less than N (K counts from 0)"));
        }
        Ok(Self { index: k, count: n })
    }

    pub fn takes(&self, case_index: usize) -> bool {
        case_index % self.count == self.index
    }
}

/// Every case of the studies, in the fixed order (study, line type, count).
pub fn enumerate_cases(studies: &[ResolvedStudy]) -> Vec<CaseKey> {
    let mut out = Vec::new();
    for (si, s) in studies.iter().enumerate() {
        for (li, l) in s.line_types.iter().enumerate() {
            for &n in &l.counts {
                out.push(CaseKey {
                    study: si,
                    line: li,
                    sleepers: n,
                });
            }
        }
    }
    out
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct RunSummary {
    pub cases_total: usize,
    pub cases_in_shard: usize,
    pub cases_reused: usize,
    pub cases_computed: usize,
    /// Studies whose every case is present (their reports were written).
    pub finished: Vec<String>,
}

/// Renders a finished study into its files (relative path → bytes); see [`crate::study::report::render`].
pub type Renderer = dyn Fn(&StudyResults) -> Result<BTreeMap<PathBuf, Vec<u8>>> + Sync;

/// Progress callbacks of a run (called from worker threads).
pub trait Progress: Sync {
    /// A case of study `study` finished (or was found done).
    fn case_done(&self, study: usize);
    /// The finishing stage of a study started.
    fn finishing(&self, _study: usize) {}
    /// The time-domain check of study `study` starts: `realisations` realisations to
    /// simulate in all (cases found on disk left out).
    fn time_domain_start(&self, _study: usize, _realisations: usize) {}
    /// One realisation of the time-domain check finished (called from worker threads).
    fn time_domain_step(&self, _study: usize) {}
    /// `[search] extend` widens study `study` by `cases` more cases (each then reported by
    /// [`Progress::case_done`]).
    fn extend_start(&self, _study: usize, _cases: usize) {}
    /// The noise section of study `study` (`[noise]`) solved `fields` noise fields (one per
    /// car of each case not found on disk, its car positions in one plan) from `bases` bases
    /// (each the factorisations of the track over the band grid), each computed once: the
    /// fields of cases that differ only in their loads and speeds share one
    /// ([`crate::design::noise::NoiseBases`]).
    fn noise_solved(&self, _study: usize, _fields: usize, _bases: usize) {}
    /// Whether the run is cancelled: checked between cases and between time-domain cases,
    /// where a cancelled run stops with [`Error::Cancelled`] (every finished case file stays
    /// on disk, no report is half written). Default never.
    fn cancelled(&self) -> bool {
        false
    }
}

/// No progress display.
pub struct Quiet;
impl Progress for Quiet {
    fn case_done(&self, _study: usize) {}
}

pub(super) fn io_err(what: &'static str, path: &Path, e: std::io::Error) -> Error {
    Error::Io {
        what,
        path: path.display().to_string(),
        detail: e.to_string(),
    }
}

/// Run the studies into `out`: compute the missing cases of the shard, write each as it
/// finishes, then finish (rank, refine, verify, render) every study whose cases are all
/// present. `render` turns a finished study into its report files (relative path → bytes).
pub fn run(
    studies: &[ResolvedStudy],
    out: &Path,
    shard: Option<Shard>,
    progress: &dyn Progress,
    render: &Renderer,
) -> Result<RunSummary> {
    check_grids(studies)?;
    let all = enumerate_cases(studies);
    let mut summary = RunSummary {
        cases_total: all.len(),
        ..RunSummary::default()
    };
    // the resolved studies first, so a folder always says what its cases are; temporary
    // files a killed run left behind go
    for s in studies {
        remove_stale_temporaries(&study_dir(out, s));
        let mut json = serde_json::to_vec_pretty(s).unwrap_or_default();
        json.push(b'\n');
        let p = study_dir(out, s).join("study.resolved.json");
        write_atomic(&p, &json).map_err(|e| io_err("writing", &p, e))?;
    }
    let mine: Vec<CaseKey> = all
        .iter()
        .enumerate()
        .filter(|(i, _)| shard.is_none_or(|sh| sh.takes(*i)))
        .map(|(_, k)| *k)
        .collect();
    summary.cases_in_shard = mine.len();
    let mut todo = Vec::new();
    for k in &mine {
        let s = &studies[k.study];
        let found: Option<CaseResult> =
            Store::new(out, s).load(k.line, Kind::Count { n: k.sleepers });
        if found.is_some() {
            summary.cases_reused += 1;
            progress.case_done(k.study);
        } else {
            todo.push(*k);
        }
    }
    compute_missing(studies, &todo, out, progress)?;
    summary.cases_computed = todo.len();
    for (si, s) in studies.iter().enumerate() {
        if let Some(cases) = gather(s, &[out.to_path_buf()]) {
            let (wide, cases, added) = widen(s, cases, &[out.to_path_buf()], out, progress, si)?;
            summary.cases_total += added.total;
            summary.cases_in_shard += added.total;
            summary.cases_reused += added.reused;
            summary.cases_computed += added.total - added.reused;
            progress.finishing(si);
            finish_and_write(&wide, cases, out, render, progress, si)?;
            summary.finished.push(s.name.clone());
        } else if shard.is_none() {
            // every case was reused or computed here: one that cannot be read back is a
            // defect to say, not a study left silently unfinished with exit 0
            return Err(unreadable_case(s, out));
        }
    }
    Ok(summary)
}

/// The error of a study whose case files, all written or found in `out`, do not all read
/// back: it names the first such case.
fn unreadable_case(s: &ResolvedStudy, out: &Path) -> Error {
    let dirs = [out.to_path_buf()];
    let first = s
        .line_types
        .iter()
        .enumerate()
        .flat_map(|(li, l)| l.counts.iter().map(move |&n| (li, n)))
        .find(|&(li, n)| find_case(s, li, n, &dirs).is_none());
    let which = first.map_or_else(String::new, |(li, n)| {
        format!(": line type {}, {n} sleepers", s.line_types[li].name)
    });
    Error::Failure {
        what: "study",
        detail: format!(
            "study '{}': a case file in {} does not read back{which}",
            s.name,
            study_dir(out, s).display()
        ),
    }
}

/// A case error names its case.
pub(super) fn name_case(e: Error, s: &ResolvedStudy, k: &CaseKey) -> Error {
    match e {
        Error::Numerical {
            what,
            frequency_hz,
            detail,
        } => Error::Numerical {
            what,
            frequency_hz,
            detail: format!(
                "{detail} (study {}, line type {}, {} sleepers)",
                s.name, s.line_types[k.line].name, k.sleepers
            ),
        },
        other => other,
    }
}

/// Merge shard folders into `out`: every study must have all its cases across `from`.
pub fn merge(
    studies: &[ResolvedStudy],
    from: &[PathBuf],
    out: &Path,
    render: &Renderer,
) -> Result<RunSummary> {
    let mut summary = RunSummary {
        cases_total: enumerate_cases(studies).len(),
        ..RunSummary::default()
    };
    for s in studies {
        let mut dirs = vec![out.to_path_buf()];
        dirs.extend_from_slice(from);
        let cases = gather(s, &dirs).ok_or_else(|| {
            let missing = s
                .line_types
                .iter()
                .enumerate()
                .flat_map(|(li, l)| l.counts.iter().map(move |&n| (li, n)))
                .filter(|&(li, n)| find_case(s, li, n, &dirs).is_none())
                .count();
            Error::from(InvalidInput::new(
                "merge",
                format!(
                    "every case of study '{}' must be present in the shard folders",
                    s.name
                ),
                format!("{missing} missing"),
            ))
        })?;
        let mut json = serde_json::to_vec_pretty(s).unwrap_or_default();
        json.push(b'\n');
        let p = study_dir(out, s).join("study.resolved.json");
        write_atomic(&p, &json).map_err(|e| io_err("writing", &p, e))?;
        summary.cases_reused += cases.iter().map(Vec::len).sum::<usize>();
        let (wide, cases, added) = widen(s, cases, &dirs, out, &Quiet, 0)?;
        summary.cases_total += added.total;
        summary.cases_reused += added.reused;
        summary.cases_computed += added.total - added.reused;
        finish_and_write(&wide, cases, out, render, &Quiet, 0)?;
        summary.finished.push(s.name.clone());
    }
    Ok(summary)
}

#[cfg(test)]
mod tests;
