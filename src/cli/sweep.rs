//! `sleeper sweep` and `optimise` (with or without `--pattern`): flags → request →
//! [`crate::api`] → the sweep CSV, or the optimisation's Markdown or JSON, on stdout.
//!
//! Invariant: the notes and warnings go to stderr only when the command succeeds (an error
//! stays the one line on stderr); `--positions-out` is written before anything goes to
//! stdout.

use std::path::Path;

use crate::api::{EnvelopeRequest, OptimiseRequest, PatternFlags, SweepRequest};
use crate::cli::args::{EnvelopeArgs, OptimiseArgs, PositionStatArg, SampleStatArg};
use crate::cli::args::{StatisticArg, SweepArgs};
use crate::cli::error::CliError;
use crate::cli::input::load_study;
use crate::cli::progress::{warn_dense_fallbacks, Bar};
use crate::design::objective::{PositionStat, SampleStat, Statistic};
use crate::study::spec::StudySpec;

/// The envelope flags as a request over `study`.
fn envelope_request(a: &EnvelopeArgs, study: StudySpec) -> EnvelopeRequest {
    EnvelopeRequest {
        study,
        study_file: a.study.clone(),
        speeds: a.speeds.clone(),
        loads: a.loads.clone(),
        positions: a.positions,
        position_stat: a.position_stat.map(|p| match p {
            PositionStatArg::Worst => PositionStat::Worst,
            PositionStatArg::Mean => PositionStat::Mean,
        }),
        track_positions: a.track_positions,
        track_span_m: a.track_span,
        band: a.band.clone(),
        df_hz: a.df,
        statistic: a.statistic.map(|s| match s {
            StatisticArg::Peak => Statistic::Peak,
            StatisticArg::BandRms => Statistic::BandRms,
            StatisticArg::VelocityPeak => Statistic::VelocityPeak,
            StatisticArg::AccelerationPeak => Statistic::AccelerationPeak,
            StatisticArg::ThirdOctaveMax => Statistic::ThirdOctaveMax,
            StatisticArg::SoundPowerA => Statistic::SoundPowerA,
        }),
        no_refine: a.no_refine,
        certify: a.certify,
        line_type: a.line_type.clone(),
        threads: a.threads,
        samples: a.samples,
        seed: a.seed,
        sample_stat: a.sample_stat.map(|s| match s {
            SampleStatArg::Mean => SampleStat::Mean,
            SampleStatArg::P90 => SampleStat::P90,
            SampleStatArg::Worst => SampleStat::Worst,
        }),
        vehicles: a.vehicles.clone(),
    }
}

/// `sleeper sweep`: the ranking CSV.
pub fn sweep(a: &SweepArgs) -> Result<Vec<u8>, CliError> {
    let study = load_study(a.envelope.study.as_deref())?;
    let req = SweepRequest {
        sleepers: a.sleepers.clone(),
        envelope: envelope_request(&a.envelope, study),
    };
    let bar = Bar::new("sweep");
    let outcome = crate::api::sweep(&req, &bar)?;
    bar.finish();
    let out = outcome.ok_or_else(|| CliError::failure("sweep: stopped"))?;
    // Only on success: an error stays the one line on stderr.
    if let Some(note) = &out.note {
        eprintln!("sweep: {note}");
    }
    eprintln!("sweep: {}", out.source);
    warn_dense_fallbacks(crate::api::sweep::dense_fallbacks(&out.sweep), "sweep");
    Ok(
        crate::study::report::commands::csv::sweep_csv(&out.sweep, out.envelope.statistic)
            .into_bytes(),
    )
}

/// The optimise flags as a request over `study`.
fn optimise_request(a: &OptimiseArgs, study: StudySpec) -> OptimiseRequest {
    OptimiseRequest {
        sleepers: a.sleepers.clone(),
        top: a.top,
        pattern: PatternFlags {
            family: a.pattern.clone(),
            spacing_bounds: a.spacing_bounds.clone(),
            resolution_m: a.resolution,
            starts: a.starts,
            seed: a.pattern_seed,
            search_under: a.pattern_search.clone(),
            positions_out: a.positions_out.clone(),
        },
        envelope: envelope_request(&a.envelope, study),
    }
}

/// Pretty JSON and a line break.
fn json_text(value: &impl serde::Serialize) -> Result<String, CliError> {
    let mut s =
        serde_json::to_string_pretty(value).map_err(|e| CliError::failure(format!("JSON: {e}")))?;
    s.push('\n');
    Ok(s)
}

/// `sleeper optimise`: Markdown (or `--json`).
pub fn optimise(a: &OptimiseArgs) -> Result<Vec<u8>, CliError> {
    if a.pattern.is_some() {
        return pattern(a);
    }
    // the pattern flags are refused before the study is read
    crate::api::optimise::refuse_pattern_flags(&optimise_request(a, StudySpec::default()).pattern)?;
    let study = load_study(a.envelope.study.as_deref())?;
    let req = optimise_request(a, study);
    let bar = Bar::new("optimise");
    let outcome = crate::api::optimise(&req, &bar)?;
    bar.finish();
    let out = outcome.ok_or_else(|| CliError::failure("optimise: stopped"))?;
    if let Some(note) = &out.note {
        eprintln!("optimise: {note}");
    }
    if a.json {
        return Ok(json_text(&out.report)?.into_bytes());
    }
    Ok(crate::study::report::commands::optimise_markdown(&out.report).into_bytes())
}

/// `sleeper optimise --pattern FAMILY --sleepers N`: the best pattern against the uniform
/// layout, Markdown (or `--json`); `--positions-out` gets the layout CSV.
fn pattern(a: &OptimiseArgs) -> Result<Vec<u8>, CliError> {
    // the family, --top and --positions are checked before the study is read
    crate::api::pattern::check_pattern_flags(&optimise_request(a, StudySpec::default()))?;
    let study = load_study(a.envelope.study.as_deref())?;
    let req = optimise_request(a, study);
    let out = crate::api::optimise_pattern(&req)?;
    let text = if a.json {
        json_text(&out.report)?
    } else {
        crate::study::report::commands::pattern_markdown(&out.report)
    };
    if let Some(p) = &a.positions_out {
        let csv = crate::study::report::export::pattern::positions_csv(&out.report.result);
        write_file(p, csv.as_bytes())?;
    }
    if let Some(note) = &out.note {
        eprintln!("optimise: {note}");
    }
    warn_dense_fallbacks(out.dense_fallbacks, "optimise --pattern");
    Ok(text.into_bytes())
}

fn write_file(p: &Path, bytes: &[u8]) -> Result<(), CliError> {
    crate::study::batch::write_atomic(p, bytes).map_err(|e| {
        CliError::failure(format!(
            "--positions-out: cannot write '{}': {e}",
            p.display()
        ))
    })
}
