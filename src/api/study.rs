//! Study files as library calls: parse one study's TOML text, resolve it into its line types,
//! and run or merge a batch of resolved studies ([`crate::study::batch`]).
//!
//! Invariant: a study's refusal is named by the caller's label for its source (`--study
//! studies/x.toml`, or the file's path for `run`), and prints as `LABEL: MESSAGE`, the
//! message being the study layer's own.

use std::path::{Path, PathBuf};

use crate::api::checks::{invalid, text_error, with_threads};
use crate::error::{Error, Result};
use crate::study::batch::{Progress, Renderer, RunSummary, Shard};
use crate::study::spec::{ResolvedStudy, StudyError, StudySpec};

/// `e` as a refusal that prints `LABEL: E` (`label` names the study's source). A check of a
/// field keeps its parts (`field` becomes `LABEL: FIELD`).
pub fn study_error(label: &str, e: &StudyError) -> Error {
    if let StudyError::Invalid(Error::Invalid(i)) = e {
        return invalid(
            format!("{label}: {}", i.field),
            i.rule.clone(),
            i.given.clone(),
        );
    }
    text_error(label, &e.to_string())
}

/// Parse and validate a study's TOML text; a refusal is named by `label`.
pub fn parse_study(text: &str, label: &str) -> Result<StudySpec> {
    crate::study::spec::parse_study(text).map_err(|e| study_error(label, &e))
}

/// Parse, resolve (`name` when the study names itself none) and check a study for a batch
/// run: its decay geometry, its structural settings and its noise bands; a refusal is named
/// by `label`.
pub fn resolve(text: &str, name: &str, label: &str) -> Result<ResolvedStudy> {
    crate::study::spec::parse_study(text)
        .and_then(|spec| spec.resolve(name))
        .and_then(|r| r.check_decay_geometry().map(|()| r))
        .and_then(|r| r.check_structure().map(|()| r))
        .and_then(|r| r.check_noise().map(|()| r))
        .map_err(|e| study_error(label, &e))
}

/// A study's name must be unique across the studies of a run: `next` (from the source
/// `label`) against those resolved before it.
pub fn check_unique(before: &[ResolvedStudy], next: &ResolvedStudy, label: &str) -> Result<()> {
    if before.iter().any(|o| o.name == next.name) {
        return Err(invalid(
            format!("{label}: name"),
            "must be unique across the studies of a run",
            format!("'{}' twice", next.name),
        ));
    }
    Ok(())
}

/// What `run` is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRequest {
    pub studies: Vec<ResolvedStudy>,
    /// Output folder (`--out`): each study's reports go to `<out>/<study>/`.
    pub out: PathBuf,
    /// One shard of the cases, `K/N` (`--shard`).
    pub shard: Option<String>,
    /// Worker threads (`--threads`, at least 1).
    pub threads: Option<usize>,
}

/// The checks of a run before any work: the shard, and an output folder that is not a file.
/// Returns the shard.
pub fn check_run(req: &RunRequest) -> Result<Option<Shard>> {
    let shard = req.shard.as_deref().map(Shard::parse).transpose()?;
    if req.out.is_file() {
        return Err(invalid(
            "--out",
            "must be a folder",
            format!("the file '{}'", req.out.display()),
        ));
    }
    Ok(shard)
}

/// Run the studies' cases (finished ones on disk are kept) and write their reports with
/// `render`; `progress` hears of each case.
pub fn run_study(
    req: &RunRequest,
    progress: &dyn Progress,
    render: &Renderer,
) -> Result<RunSummary> {
    let shard = check_run(req)?;
    with_threads(req.threads, || {
        crate::study::batch::run(&req.studies, &req.out, shard, progress, render)
    })?
}

/// What `merge` is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct MergeRequest {
    pub studies: Vec<ResolvedStudy>,
    /// Shard output folders to gather cases from (`--from`).
    pub from: Vec<PathBuf>,
    /// Output folder (`--out`).
    pub out: PathBuf,
    /// Worker threads (`--threads`, at least 1).
    pub threads: Option<usize>,
}

/// Combine shard folders into exactly what one run gives.
pub fn merge(req: &MergeRequest, render: &Renderer) -> Result<RunSummary> {
    for d in &req.from {
        check_folder(d)?;
    }
    with_threads(req.threads, || {
        crate::study::batch::merge(&req.studies, &req.from, &req.out, render)
    })?
}

fn check_folder(d: &Path) -> Result<()> {
    if d.is_dir() {
        Ok(())
    } else {
        Err(invalid(
            "--from",
            "must be a folder",
            format!("'{}'", d.display()),
        ))
    }
}
