//! Finishing a study: the steps that need every count of a line type — ranking, refinement
//! of the best counts, the decay-rate check of every count and the verification of the
//! ranking with decay rates, the recommendation — and the extra curves of the figures.
//! [`finish`] computes a plain [`StudyResults`] value; rendering it is
//! [`crate::study::report`]'s job and computes no physics.
//!
//! - this file: [`finish`], the ranking of every line type with its verdicts;
//! - `recommend.rs`: decay status, recommendation, range edges, confidence, verification;
//! - `structure.rs`: the structural checks per count;
//! - `time_domain.rs`: the time-domain check's cases and summary;
//! - `patterns.rs`: the pattern searches' cases and results;
//! - `noise.rs`: the noise section's cases and verdicts (`[noise]`);
//! - `checks.rs`: the computed checks as one value, attached once.

mod checks;
mod noise;
mod patterns;
mod recommend;
mod structure;
mod time_domain;

pub use checks::{attach_checks, Checks};
pub use noise::{
    attach_noise, noise_cases, noise_ranking_note, pattern_noise_cases, pattern_noise_note,
    NOTICEABLE_DB,
};
pub use patterns::{pattern_cases, pattern_time_domain_cases, pattern_verdict};
pub use recommend::range_edges;
pub use time_domain::{moving_car_note, time_domain_cases};

use rayon::prelude::*;

use crate::design::decay::eq9_decay;
use crate::design::robust::Robust;
use crate::design::search::{assemble, refine_best};
use crate::design::structure::StaticSolves;
use crate::error::Result;
use crate::physics::coupled::Coupled;
use crate::study::results::{CaseResult, DecayRow, DecayStatus, LineResult, StudyResults};
use crate::study::spec::ResolvedStudy;

use recommend::{decay_status, recommend, verify};
use structure::structure_checks;

/// Finish a study from its cases (`cases[line][i]` in count order).
pub fn finish(s: &ResolvedStudy, cases: Vec<Vec<CaseResult>>) -> Result<StudyResults> {
    let statics = StaticSolves::default();
    let lines = s
        .line_types
        .par_iter()
        .zip(cases)
        .map(|(line, lc)| -> Result<LineResult> {
            let decay: Vec<Vec<DecayRow>> = lc.iter().map(|c| c.decay.clone()).collect();
            let sweep = assemble(&s.model, lc.into_iter().map(|c| c.design).collect());
            let decay_status: Vec<DecayStatus> = sweep
                .rows
                .iter()
                .zip(&decay)
                .map(|(r, d)| decay_status(line, r.sleepers, d))
                .collect();
            let refined = if s.refine.is_empty() {
                Vec::new()
            } else {
                let ev = Robust::new(&s.model, &line.envelope)?;
                refine_best(&ev, &sweep, &s.refine, s.top, s.max_iters)?
            };
            let verification = verify(s, &sweep, &decay_status)?;
            let counts: Vec<usize> = sweep.rows.iter().map(|r| r.sleepers).collect();
            let structure = structure_checks(s, line, &counts, &statics)?;
            let (recommendation, no_recommendation) = match recommend(
                line,
                &sweep,
                &decay_status,
                &decay,
                &structure,
                s.extend_max,
            ) {
                Ok(r) => (Some(r), None),
                Err(why) => (None, (!structure.is_empty()).then_some(why)),
            };
            Ok(LineResult {
                line: line.clone(),
                sweep,
                decay,
                decay_status,
                refined,
                verification,
                recommendation,
                time_domain: None,
                patterns: Vec::new(),
                structure,
                no_recommendation,
                pattern_time_domain: Vec::new(),
                pattern_verdicts: Vec::new(),
                noise: None,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let f = &s.figures;
    let load = s.model.load(f.load.as_deref().unwrap_or("AW0"))?.clone();
    let (band, df, _) = crate::study::results::fig2_band(s);
    let n_freqs = ((band[1] - band[0]) / df * (1.0 + 1e-12)).floor() as usize + 1;
    let psd_curves = f
        .sleepers
        .par_iter()
        .map(|&n| -> Result<(usize, Vec<(f64, f64)>)> {
            let mut m = s.model.clone();
            m.layout.sleepers = n;
            let freqs: Vec<f64> = (0..n_freqs).map(|i| band[0] + i as f64 * df).collect();
            let c = Coupled::new(
                &m,
                m.vehicle_x(),
                &[m.observation_x()],
                std::slice::from_ref(&load),
            )?;
            let g = c.psd_curve(&m, &freqs, f.speed_kmh / 3.6, 0, 0)?;
            Ok((n, freqs.into_iter().zip(g).collect()))
        })
        .collect::<Result<Vec<_>>>()?;
    let paper_pair = if f.paper_note {
        [75usize, 88]
            .par_iter()
            .map(|&n| -> Result<(usize, f64)> { Ok((n, eq9_decay(&s.model, n)?.rms_db_per_m)) })
            .collect::<Result<Vec<_>>>()?
    } else {
        Vec::new()
    };
    let dense_fallbacks = lines
        .iter()
        .flat_map(|l| &l.sweep.rows)
        .map(|r| r.result.dense_fallbacks)
        .sum();
    Ok(StudyResults {
        dense_fallbacks,
        study: s.clone(),
        lines,
        psd_curves,
        paper_pair,
    })
}

#[cfg(test)]
mod tests;
