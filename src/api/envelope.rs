//! The envelope of `sweep` and `optimise`: where it starts from (the study's `[envelope]`
//! or one `[[line_types]]` entry), the overrides a caller gives on top, the counts, and the
//! checks before any solve (idle position and sample settings refused, tolerances and the
//! frequency grid checked at every count).
//!
//! Invariant: a refusal names the flag that set the value (`--speeds`) or, for a value the
//! study set, the study key (`envelope.df_hz`), with the command line's text.

use std::path::PathBuf;

use crate::api::checks::renamed;
use crate::api::checks::{apply_sleepers, invalid, parse_band, parse_counts, parse_values};
use crate::design::objective::{Envelope, PositionStat, SampleStat, Statistic};
use crate::error::Result;
use crate::physics::model::Model;
use crate::study::spec::StudySpec;

/// Overrides of the envelope, each `None` (or `false`) to keep the study's value. The range
/// texts use the command line's syntax.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct EnvelopeRequest {
    /// The study (its model, `[envelope]`, `[search]`, line types).
    pub study: StudySpec,
    /// The study's file, named in the envelope's source line and used (its stem) as the
    /// study's name when a line type is chosen.
    pub study_file: Option<PathBuf>,
    /// Speeds, km/h: `FROM..TO:STEP` or a comma list (`--speeds`).
    pub speeds: Option<String>,
    /// Load cases, comma separated (`--loads`).
    pub loads: Option<String>,
    /// Positions across one bay (`--positions`).
    pub positions: Option<usize>,
    /// How positions combine (`--position-stat`).
    pub position_stat: Option<PositionStat>,
    /// Car positions along the track (`--track-positions`).
    pub track_positions: Option<usize>,
    /// Stretch of track those positions cover, m (`--track-span`).
    pub track_span_m: Option<f64>,
    /// Frequency band, Hz: `LO..HI` (`--band`).
    pub band: Option<String>,
    /// Frequency grid step, Hz (`--df`).
    pub df_hz: Option<f64>,
    /// Objective statistic (`--statistic`).
    pub statistic: Option<Statistic>,
    /// Grid values only, no Brent refinement (`--no-refine`).
    pub no_refine: bool,
    /// Relative gap of the certified search over speed (`--certify`).
    pub certify: Option<f64>,
    /// The `[[line_types]]` entry to start from (`--line-type`).
    pub line_type: Option<String>,
    /// Worker threads (`--threads`, at least 1).
    pub threads: Option<usize>,
    /// Construction-tolerance samples per count (`--samples`).
    pub samples: Option<usize>,
    /// Seed of the tolerance samples (`--seed`).
    pub seed: Option<u64>,
    /// Statistic over the tolerance samples (`--sample-stat`).
    pub sample_stat: Option<SampleStat>,
    /// Fleet envelope, comma separated vehicle names (`--vehicles`).
    pub vehicles: Option<String>,
}

/// The envelope and counts `sweep` and `optimise` start from (before the overrides), and a
/// line saying where they came from.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvelopeBase {
    pub envelope: Envelope,
    pub counts: Vec<usize>,
    /// Which envelope: "envelope of line type 'urban' (studies/line-types.toml)" or
    /// "the study's `[envelope]`".
    pub source: String,
    /// A note for the user when the study has line types and none was chosen.
    pub note: Option<String>,
}

/// The base of `sweep` / `optimise`: the chosen line type of the resolved study, or the
/// study's `[envelope]` and `[search] sleepers`.
pub fn envelope_base(a: &EnvelopeRequest) -> Result<EnvelopeBase> {
    let spec = &a.study;
    let file = a
        .study_file
        .as_deref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| "the paper defaults".to_string());
    let Some(name) = &a.line_type else {
        let note = if spec.line_types.len() > 1 {
            let names: Vec<&str> = spec.line_types.iter().map(|l| l.name.as_str()).collect();
            Some(format!(
                "the study defines {} line types ({}); using the study's [envelope] and \
[search] sleepers (choose one with --line-type NAME)",
                names.len(),
                names.join(", ")
            ))
        } else {
            None
        };
        return Ok(EnvelopeBase {
            envelope: spec.envelope.clone(),
            counts: spec.search.counts(),
            source: "the study's [envelope]".to_string(),
            note,
        });
    };
    let stem = a
        .study_file
        .as_deref()
        .and_then(|p| p.file_stem())
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "study".into());
    let resolved = spec.resolve(&stem).map_err(|e| {
        let at = a
            .study_file
            .as_deref()
            .map(|p| format!("--study {}", p.display()))
            .unwrap_or_else(|| "study".into());
        crate::api::study::study_error(&at, &e)
    })?;
    let Some(lt) = resolved.line_types.iter().find(|l| &l.name == name) else {
        let names: Vec<String> = resolved
            .line_types
            .iter()
            .map(|l| format!("'{}'", l.name))
            .collect();
        return Err(invalid(
            "--line-type",
            format!(
                "must be one of the line types of the study ({})",
                names.join(", ")
            ),
            format!("'{name}'"),
        ));
    };
    Ok(EnvelopeBase {
        envelope: lt.envelope.clone(),
        counts: lt.counts.clone(),
        source: format!("envelope of line type '{}' ({file})", lt.name),
        note: None,
    })
}

/// The sample settings act only on tolerance samples: refused (the first given, in flag
/// order) on a model without a construction tolerance.
fn refuse_idle_sample_flags(a: &EnvelopeRequest, model: &Model) -> Result<()> {
    if crate::design::robust::has_samples(model) {
        return Ok(());
    }
    let given = [
        ("--samples", a.samples.map(|s| s.to_string())),
        ("--seed", a.seed.map(|s| s.to_string())),
        (
            "--sample-stat",
            a.sample_stat.map(|s| format!("{s:?}").to_ascii_lowercase()),
        ),
    ];
    if let Some((flag, Some(v))) = given.into_iter().find(|(_, v)| v.is_some()) {
        return Err(invalid(
            flag,
            "does nothing without a construction tolerance (the study's \
                 layout.tolerance or layout.perturbation): there are no tolerance samples; give \
                 a tolerance in the study or drop the flag",
            v,
        ));
    }
    Ok(())
}

/// The study key behind an [`Envelope::validate`] field, as the refusal names it.
fn envelope_flag(field: &str, certify_given: bool) -> &'static str {
    match field.split('[').next().unwrap_or("") {
        "speeds_kmh" => "--speeds",
        "loads" => "--loads",
        "band_hz" => "--band",
        "df_hz" => "--df",
        "positions" => "--positions",
        "samples" => "--samples",
        "vehicles" => "--vehicles",
        "load_weights" => "envelope.load_weights",
        "noise.band_hz" => "noise.band_hz",
        "track_positions" => "--track-positions",
        "track_span_m" => "--track-span",
        "certify" if certify_given => "--certify",
        "certify" => "envelope.certify",
        _ => "envelope",
    }
}

/// The overrides that set plain values (no parsing, no checks of their own).
fn apply_plain(a: &EnvelopeRequest, env: &mut Envelope) {
    if let Some(df) = a.df_hz {
        env.df_hz = df;
    }
    if let Some(p) = a.positions {
        env.positions = p;
    }
    if let Some(p) = a.track_positions {
        env.track_positions = p;
    }
    if let Some(s) = a.track_span_m {
        env.track_span_m = Some(s);
    }
    if let Some(p) = a.position_stat {
        env.position_stat = p;
    }
    if let Some(st) = a.statistic {
        env.statistic = st;
    }
    if a.no_refine {
        env.refine = false;
    }
    if let Some(c) = a.certify {
        env.certify = Some(c);
    }
}

/// `base` with the overrides applied, validated; errors name the flag.
pub fn envelope_with(a: &EnvelopeRequest, base: &Envelope, model: &Model) -> Result<Envelope> {
    refuse_idle_sample_flags(a, model)?;
    let mut env = base.clone();
    if let Some(s) = &a.vehicles {
        env.vehicles = s.split(',').map(|t| t.trim().to_string()).collect();
    }
    if let Some(s) = a.samples {
        env.samples = Some(s);
    }
    if let Some(k) = a.seed {
        env.seed = k;
    }
    if let Some(st) = a.sample_stat {
        env.sample_stat = st;
    }
    if let Some(s) = &a.loads {
        env.loads = s.split(',').map(|t| t.trim().to_string()).collect();
        // with a fleet the loads are checked per car below
        for name in env.loads.iter().filter(|_| env.vehicles.is_empty()) {
            model.load(name).map_err(|e| renamed("--loads", &e))?;
        }
    }
    if let Some(s) = &a.speeds {
        env.speeds_kmh = parse_values("--speeds", s)?;
    }
    if let Some(s) = &a.band {
        env.band_hz = parse_band("--band", s)?;
    }
    apply_plain(a, &mut env);
    // the noise statistic reads the study's `[noise]` (its defaults without the table)
    env.noise = if env.statistic.is_noise() {
        let settings = a
            .study
            .noise_settings()
            .map_err(|e| crate::api::checks::text_error("--study", &e.to_string()))?;
        Some(settings.unwrap_or_default())
    } else {
        None
    };
    env.validate(model, "")
        .map_err(|e| renamed(envelope_flag(&e.field, a.certify.is_some()), &e))?;
    Ok(env)
}

/// The position overrides act only where the objective places the car as they say:
/// `--track-positions` and `--track-span` where it is placed along the track
/// ([`crate::design::robust::uses_track_positions`]: tolerance samples, or explicit positions
/// that are not the regular layout), `--positions` where it is placed across one bay;
/// `--position-stat` needs more than one position of the layout used. For `sweep` and
/// `optimise` without a pattern (a pattern always places the car along the track).
pub fn refuse_idle_position_flags(
    a: &EnvelopeRequest,
    model: &Model,
    env: &Envelope,
) -> Result<()> {
    let along = crate::design::robust::uses_track_positions(model, env);
    if along {
        if let Some(p) = a.positions {
            return Err(invalid(
                "--positions",
                "does nothing here: every count places the car along the track \
                 (tolerance samples, the nominal with them, or explicit layout.positions_m off \
                 the regular layout); use --track-positions",
                p.to_string(),
            ));
        }
    } else {
        let given = [
            (
                "--track-positions",
                a.track_positions.map(|p| p.to_string()),
            ),
            ("--track-span", a.track_span_m.map(|s| s.to_string())),
        ];
        if let Some((flag, Some(v))) = given.into_iter().find(|(_, v)| v.is_some()) {
            return Err(invalid(
                flag,
                "does nothing here: the car is placed along the track only with \
                 tolerance samples (the study's layout.tolerance) or explicit layout.positions_m \
                 that are not the regular layout; use --positions for positions across one \
                 bay",
                v,
            ));
        }
    }
    if let (true, 1, Some(m)) = (along, env.track_positions, a.track_span_m) {
        return Err(invalid(
            "--track-span",
            "does nothing with one position along the track (it is the nominal \
             place whatever the span); give --track-positions 2 or more",
            m.to_string(),
        ));
    }
    let count = if along {
        env.track_positions
    } else {
        env.positions
    };
    if let (Some(st), 1) = (a.position_stat, count) {
        return Err(invalid(
            "--position-stat",
            format!(
                "does nothing with a single car position: it combines several \
             ({}); give more or drop the flag",
                if along {
                    "--track-positions"
                } else {
                    "--positions"
                }
            ),
            format!("{st:?}").to_ascii_lowercase(),
        ));
    }
    Ok(())
}

/// The model's position tolerance on every layout `sweep` or `optimise` will sample
/// ([`crate::design::robust::check_tolerance_counts`]: the counts and, with `refine`, the
/// spacing refinement's smallest spacing), checked before any solve; the error names the
/// tolerance key of the study.
pub fn check_tolerance_counts(
    spec: &StudySpec,
    counts: &[usize],
    refine: bool,
    what: &str,
) -> Result<()> {
    let spacing_min = spec
        .search
        .refine
        .iter()
        .filter(|_| refine)
        .find_map(|v| match v {
            crate::design::search::DesignVariable::Spacing { min, .. } => Some(*min),
            _ => None,
        });
    crate::design::robust::check_tolerance_counts(&spec.model, counts, spacing_min, what)
        .map_err(Into::into)
}

/// The objective's grid must resolve the track's sharpest in-band resonance at the swept
/// counts ([`crate::design::objective::check_grid`]); the error names `--df` when the
/// caller set it, else the study key.
pub fn check_grid(model: &Model, env: &Envelope, counts: &[usize], df_given: bool) -> Result<()> {
    let field = if df_given { "--df" } else { "envelope.df_hz" };
    crate::design::objective::check_grid(model, env, counts, field)
}

/// Counts from `sleepers` (`--sleepers`: `FROM..TO` or a comma list), else `default` (the
/// line type's or the study's `[search] sleepers`), each checked.
pub fn counts_from(
    sleepers: Option<&String>,
    spec: &StudySpec,
    default: Vec<usize>,
) -> Result<Vec<usize>> {
    let counts = match sleepers {
        Some(s) => parse_counts("--sleepers", s)?,
        None => default,
    };
    let what = if sleepers.is_some() {
        "--sleepers"
    } else {
        "the study's counts"
    };
    check_tolerance_counts(spec, &counts, false, what)?;
    for &n in &counts {
        let mut m = spec.model.clone();
        apply_sleepers(&mut m, n)?;
    }
    Ok(counts)
}

/// The start every count search shares, after its checks: the base (its source and note),
/// the counts and the envelope with the overrides applied.
#[derive(Debug, Clone, PartialEq)]
pub struct Prepared {
    pub counts: Vec<usize>,
    pub envelope: Envelope,
    /// Which envelope the overrides were applied over ([`EnvelopeBase::source`]).
    pub source: String,
    /// [`EnvelopeBase::note`].
    pub note: Option<String>,
}

/// The checks of `sweep` and `optimise` over counts, in the command line's order: the base
/// ([`envelope_base`]), the counts ([`counts_from`]), the overrides ([`envelope_with`]) and
/// the idle position flags ([`refuse_idle_position_flags`]).
pub fn prepare(a: &EnvelopeRequest, sleepers: Option<&String>) -> Result<Prepared> {
    let spec = &a.study;
    let base = envelope_base(a)?;
    let counts = counts_from(sleepers, spec, base.counts)?;
    let envelope = envelope_with(a, &base.envelope, &spec.model)?;
    refuse_idle_position_flags(a, &spec.model, &envelope)?;
    Ok(Prepared {
        counts,
        envelope,
        source: base.source,
        note: base.note,
    })
}
