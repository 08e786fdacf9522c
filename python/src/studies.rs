//! The envelope calls (`sweep`, `optimise`) and the studies (`parse_study`, `resolve`,
//! `run_study`) from Python, stoppable by Ctrl-C or their progress callback
//! ([`crate::progress`]).
//!
//! Invariant: the request is the one the command line builds from the same flags
//! (`crate::cli::sweep`, `crate::cli::batch`), so the numbers and the refusals are its own.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use sleeper_spacing::api::{self, EnvelopeRequest, OptimiseRequest, PatternFlags, SweepRequest};
use sleeper_spacing::design::objective::{PositionStat, SampleStat, Statistic};
use sleeper_spacing::study::spec::ResolvedStudy;

use crate::convert::{as_path, band_text, choice, columns, count, counts_text, names_text};
use crate::convert::{read_source, read_text, study_or_default, toml_text, type_name};
use crate::convert::{values_text, PyStudy};
use crate::errors::{invalid, lib};
use crate::progress::{dense_fallback_text, detached, Progress};

/// The keyword arguments of the envelope (the flags `sweep` and `optimise` share).
pub const ENVELOPE_KEYS: [&str; 17] = [
    "speeds",
    "loads",
    "positions",
    "position_stat",
    "track_positions",
    "track_span",
    "band",
    "df",
    "statistic",
    "no_refine",
    "certify",
    "line_type",
    "threads",
    "samples",
    "seed",
    "sample_stat",
    "vehicles",
];

const STATISTICS: [(&str, Statistic); 6] = [
    ("peak", Statistic::Peak),
    ("band-rms", Statistic::BandRms),
    ("velocity-peak", Statistic::VelocityPeak),
    ("acceleration-peak", Statistic::AccelerationPeak),
    ("third-octave-max", Statistic::ThirdOctaveMax),
    ("sound-power-a", Statistic::SoundPowerA),
];

/// The envelope overrides from `kw` (`None` values: the study's), over `study`.
fn envelope_request(
    study: Option<&Bound<'_, PyAny>>,
    kw: Option<&Bound<'_, PyDict>>,
) -> PyResult<EnvelopeRequest> {
    let src = study_or_default(study)?;
    let mut r = EnvelopeRequest {
        study: src.spec,
        study_file: src.file,
        ..EnvelopeRequest::default()
    };
    let Some(kw) = kw else { return Ok(r) };
    for (k, v) in kw.iter() {
        let key: String = k.extract()?;
        if v.is_none() {
            continue;
        }
        let flag = format!("--{}", key.replace('_', "-"));
        let f = flag.as_str();
        match key.as_str() {
            "speeds" => r.speeds = Some(values_text(&v, f)?),
            "loads" => r.loads = Some(names_text(&v, f)?),
            "vehicles" => r.vehicles = Some(names_text(&v, f)?),
            "band" => r.band = Some(band_text(&v)?),
            "line_type" => r.line_type = Some(v.extract()?),
            "positions" => r.positions = count(f, Some(v.extract()?))?,
            "track_positions" => r.track_positions = count(f, Some(v.extract()?))?,
            "threads" => r.threads = count(f, Some(v.extract()?))?,
            "samples" => r.samples = count(f, Some(v.extract()?))?,
            "seed" => r.seed = Some(v.extract()?),
            "track_span" => r.track_span_m = Some(v.extract()?),
            "df" => r.df_hz = Some(v.extract()?),
            "certify" => r.certify = Some(v.extract()?),
            "no_refine" => r.no_refine = v.is_truthy()?,
            "statistic" => r.statistic = Some(choice(f, &v.extract::<String>()?, &STATISTICS)?),
            "position_stat" => {
                let names = [("worst", PositionStat::Worst), ("mean", PositionStat::Mean)];
                r.position_stat = Some(choice(f, &v.extract::<String>()?, &names)?)
            }
            "sample_stat" => {
                let names = [
                    ("mean", SampleStat::Mean),
                    ("p90", SampleStat::P90),
                    ("worst", SampleStat::Worst),
                ];
                r.sample_stat = Some(choice(f, &v.extract::<String>()?, &names)?)
            }
            _ => {
                return Err(invalid(
                    key.as_str(),
                    format!(
                        "is not an envelope keyword (one of {})",
                        ENVELOPE_KEYS.join(", ")
                    ),
                    type_name(&v),
                ))
            }
        }
    }
    Ok(r)
}

fn counts_opt(sleepers: Option<&Bound<'_, PyAny>>) -> PyResult<Option<String>> {
    match sleepers {
        Some(s) if !s.is_none() => Ok(Some(counts_text(s, "--sleepers")?)),
        _ => Ok(None),
    }
}

/// The worst-case objective of each sleeper count over the envelope, ranked: a dict of
/// columns named and ordered as ``sleeper sweep``'s CSV (``sleepers``, ``spacing_m``,
/// ``worst_peak_m2_per_hz``, ``peak_frequency_hz``, ``worst_speed_kmh``, ``worst_load``,
/// ``rank``, …), each number the one the CSV prints; ``None`` when ``progress`` stopped it.
///
/// sleepers: counts, any iterable of ints (a ``range``) or the command line's ``"70..95"``
/// (default the study's ``[search] sleepers``, 70..95); study: a ``Study``, dict, TOML text
/// or path (default the paper's); progress: ``progress(done, total)`` per count, ``False``
/// stops. Envelope keywords (default the study's ``[envelope]``): speeds (km/h, iterable or
/// ``"5..80:5"``), loads, positions, position_stat, track_positions, track_span (m), band
/// (Hz, ``(lo, hi)`` or ``"500..2000"``), df (Hz), statistic, no_refine, certify, line_type,
/// threads, samples, seed, sample_stat, vehicles. Ctrl-C stops it (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (*, sleepers=None, study=None, progress=None, **envelope))]
pub fn sweep<'py>(
    py: Python<'py>,
    sleepers: Option<&Bound<'py, PyAny>>,
    study: Option<&Bound<'py, PyAny>>,
    progress: Option<&Bound<'py, PyAny>>,
    envelope: Option<&Bound<'py, PyDict>>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let req = SweepRequest {
        sleepers: counts_opt(sleepers)?,
        envelope: envelope_request(study, envelope)?,
    };
    let p = Progress::new(progress)?;
    let outcome = detached(py, &p, || api::sweep(&req, &p));
    if let Some(e) = p.take_error() {
        return Err(e);
    }
    let Some(out) = lib(outcome)? else {
        return Ok(None);
    };
    let n = api::sweep::dense_fallbacks(&out.sweep);
    if n > 0 {
        p.warnings
            .lock()
            .map(|mut w| w.push(dense_fallback_text(n, "sweep")))
            .ok();
    }
    p.emit_warnings(py)?;
    let text = sleeper_spacing::study::report::commands::csv::sweep_csv(
        &out.sweep,
        out.envelope.statistic,
    );
    Ok(Some(columns(py, &text, &["sleepers", "rank"])?))
}

/// Sweep, rank, refine the best counts and verify the ranking with decay rates: the report
/// as a dict, equal to ``json.loads`` of ``sleeper optimise --json``; ``None`` when
/// ``progress`` stopped it. With ``pattern`` (``"alternating"``, ``"cell:K"``, ``"random"``,
/// ``"random:M"``) and one count: the spacing-pattern search against the uniform layout
/// (``sleeper optimise --pattern``), with spacing_bounds (m, ``"LO..HI"``), resolution (m),
/// starts, pattern_seed and pattern_search (``"auto"``, ``"samples"``, ``"nominal"``: what
/// the search evaluates each layout on, ``--pattern-search``; default auto).
///
/// sleepers, study, progress and the envelope keywords as for ``sweep``; top: how many of
/// the best counts to refine (default the study's ``[search] top``, 3).
#[pyfunction]
#[pyo3(signature = (*, sleepers=None, study=None, top=None, pattern=None, spacing_bounds=None, resolution=None, starts=None, pattern_seed=None, pattern_search=None, progress=None, **envelope))]
#[allow(clippy::too_many_arguments)]
pub fn optimise<'py>(
    py: Python<'py>,
    sleepers: Option<&Bound<'py, PyAny>>,
    study: Option<&Bound<'py, PyAny>>,
    top: Option<i64>,
    pattern: Option<String>,
    spacing_bounds: Option<String>,
    resolution: Option<f64>,
    starts: Option<i64>,
    pattern_seed: Option<u64>,
    pattern_search: Option<String>,
    progress: Option<&Bound<'py, PyAny>>,
    envelope: Option<&Bound<'py, PyDict>>,
) -> PyResult<Option<Bound<'py, PyAny>>> {
    let mut req = OptimiseRequest {
        sleepers: counts_opt(sleepers)?,
        top: count("--top", top)?,
        pattern: PatternFlags {
            family: pattern,
            spacing_bounds,
            resolution_m: resolution,
            starts: count("--starts", starts)?,
            seed: pattern_seed,
            search_under: pattern_search,
            positions_out: None,
        },
        envelope: EnvelopeRequest::default(),
    };
    // the pattern flags are checked before the study is read, as on the command line
    if req.pattern.family.is_some() {
        lib(api::pattern::check_pattern_flags(&req))?;
    } else {
        lib(api::optimise::refuse_pattern_flags(&req.pattern))?;
    }
    req.envelope = envelope_request(study, envelope)?;
    let p = Progress::new(progress)?;
    if req.pattern.family.is_some() {
        let out = detached(py, &p, || api::optimise_pattern(&req));
        if let Some(e) = p.take_error() {
            return Err(e);
        }
        let out = lib(out)?;
        if out.dense_fallbacks > 0 {
            p.warnings
                .lock()
                .map(|mut w| {
                    w.push(dense_fallback_text(
                        out.dense_fallbacks,
                        "optimise --pattern",
                    ))
                })
                .ok();
        }
        p.emit_warnings(py)?;
        return Ok(Some(json_like(py, &out.report)?));
    }
    let out = detached(py, &p, || api::optimise(&req, &p));
    if let Some(e) = p.take_error() {
        return Err(e);
    }
    let Some(out) = lib(out)? else {
        return Ok(None);
    };
    p.emit_warnings(py)?;
    Ok(Some(json_like(py, &out.report)?))
}

/// `value` as `json.loads` reads the command line's `--json` of it: lists, not tuples, and
/// `None` where JSON has `null` (a NaN).
fn json_like<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(value).map_err(|e| {
        crate::errors::to_py(sleeper_spacing::error::Error::Failure {
            what: "JSON",
            detail: e.to_string(),
        })
    })?;
    Ok(pythonize::pythonize(py, &v)?)
}

/// Parse and check a study: TOML text, the path of a study file, or a dict with the study
/// TOML's keys (a dict and the TOML text with the same keys give the same study).
#[pyfunction]
pub fn parse_study(study: &Bound<'_, PyAny>) -> PyResult<PyStudy> {
    let s = read_source(study, "--study")?;
    Ok(PyStudy {
        inner: s.spec,
        file: s.file,
    })
}

/// One study resolved for a batch run: the source (path, text, dict or ``Study``), its
/// name when it names itself none (default the file's stem, or ``"study"``), refusals
/// labelled `label`.
fn resolved(obj: &Bound<'_, PyAny>, name: Option<&str>) -> PyResult<ResolvedStudy> {
    let (text, stem, label) = if let Some(p) = as_path(obj)? {
        let stem = p
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "study".into());
        (read_text(&p, "STUDY")?, stem, p.display().to_string())
    } else if let Ok(d) = obj.cast::<PyDict>() {
        (toml_text(d)?, "study".to_string(), "study".to_string())
    } else if let Ok(s) = obj.cast::<PyStudy>() {
        // a parsed study: resolved and checked as `api::resolve` resolves its text
        let s = s.get();
        let stem = s
            .file
            .as_deref()
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned());
        let label = s
            .file
            .as_deref()
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| "study".into());
        let name = name.or(stem.as_deref()).unwrap_or("study");
        return s
            .inner
            .resolve(name)
            .and_then(|r| r.check_decay_geometry().map(|()| r))
            .and_then(|r| r.check_structure().map(|()| r))
            .and_then(|r| r.check_noise().map(|()| r))
            .map_err(|e| crate::errors::to_py(api::study::study_error(&label, &e)));
    } else if let Ok(t) = obj.extract::<String>() {
        (t, "study".to_string(), "study".to_string())
    } else {
        return Err(invalid(
            "study",
            "must be a Study, a dict, TOML text or a path",
            type_name(obj),
        ));
    };
    lib(api::resolve(&text, name.unwrap_or(&stem), &label))
}

/// Resolve a study into its line types, as ``study.resolved.json`` records it (a dict, as
/// ``json.load`` reads that file):
/// each line type's envelope, counts and settings with the study's defaults filled in.
/// name: the study's name when it names itself none (default the file's stem or
/// ``"study"``).
#[pyfunction]
#[pyo3(signature = (study, name=None))]
pub fn resolve<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
    name: Option<&str>,
) -> PyResult<Bound<'py, PyAny>> {
    let r = resolved(study, name)?;
    json_like(py, &r)
}

/// Run studies in batch, as ``sleeper run``: the reports go to ``<out>/<study>/``
/// (report.md, figures/*.svg, tables/*.csv, results.json, study.resolved.json); finished
/// cases on disk are kept. Returns a dict ``cases_total``, ``cases_in_shard``,
/// ``cases_reused``, ``cases_computed``, ``finished`` (study names) and ``reports`` (paths
/// of their report.md); ``None`` when ``progress`` stopped it (finished cases stay on disk).
///
/// study: a path, TOML text, dict or ``Study``, or a list of them; out: output folder
/// (default ``"reports"``); shard: ``"K/N"``; threads: workers; progress:
/// ``progress(done, total)`` per case, ``False`` stops. Ctrl-C stops it between cases
/// (``KeyboardInterrupt``).
#[pyfunction]
#[pyo3(signature = (study, out=None, *, shard=None, threads=None, progress=None))]
pub fn run_study<'py>(
    py: Python<'py>,
    study: &Bound<'py, PyAny>,
    out: Option<PathBuf>,
    shard: Option<String>,
    threads: Option<i64>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Option<Bound<'py, PyDict>>> {
    let out = out.unwrap_or_else(|| PathBuf::from("reports"));
    if !out.is_file() {
        sleeper_spacing::study::batch::check_output_dir(&out).map_err(|e| {
            crate::errors::to_py(sleeper_spacing::error::Error::Invalid(
                sleeper_spacing::error::InvalidInput::verbatim("--out", e.to_string()),
            ))
        })?;
    }
    let items: Vec<Bound<'py, PyAny>> = if study.is_instance_of::<PyList>() {
        study.try_iter()?.collect::<PyResult<_>>()?
    } else {
        vec![study.clone()]
    };
    let mut studies: Vec<ResolvedStudy> = Vec::new();
    for (i, s) in items.iter().enumerate() {
        let r = resolved(s, None)?;
        let label = as_path(s)?
            .map(|p| p.display().to_string())
            .unwrap_or_else(|| format!("study[{i}]"));
        lib(api::study::check_unique(&studies, &r, &label))?;
        studies.push(r);
    }
    let req = api::RunRequest {
        studies,
        out: out.clone(),
        shard,
        threads: count("--threads", threads)?,
    };
    let shard = lib(api::study::check_run(&req))?;
    let all = sleeper_spacing::study::batch::enumerate_cases(&req.studies);
    let p = Progress::new(progress)?;
    p.set_total(
        (0..all.len())
            .filter(|i| shard.is_none_or(|s| s.takes(*i)))
            .count(),
    );
    let warnings = p.warnings.clone();
    let render = move |r: &sleeper_spacing::study::results::StudyResults| {
        if r.dense_fallbacks > 0 {
            let what = format!("study '{}'", r.study.name);
            warnings
                .lock()
                .map(|mut w| w.push(dense_fallback_text(r.dense_fallbacks, &what)))
                .ok();
        }
        sleeper_spacing::study::report::render(r)
    };
    let summary = detached(py, &p, || api::run_study(&req, &p, &render));
    if let Some(e) = p.take_error() {
        return Err(e);
    }
    if matches!(summary, Err(sleeper_spacing::error::Error::Cancelled)) && p.stopped() {
        return Ok(None);
    }
    let s = lib(summary)?;
    p.emit_warnings(py)?;
    let d = PyDict::new(py);
    d.set_item("cases_total", s.cases_total)?;
    d.set_item("cases_in_shard", s.cases_in_shard)?;
    d.set_item("cases_reused", s.cases_reused)?;
    d.set_item("cases_computed", s.cases_computed)?;
    let reports: Vec<String> = s
        .finished
        .iter()
        .map(|n| out.join(n).join("report.md").display().to_string())
        .collect();
    d.set_item("finished", s.finished)?;
    d.set_item("reports", reports)?;
    Ok(Some(d))
}
