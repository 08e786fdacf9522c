//! `noise` as a library call: the sound power of one rail per one-third-octave band
//! (MODEL.md §10, [`crate::design::noise`]), dB re 1 pW, with the velocities it is formed
//! from, the decay-rate estimate beside it and the A-weighted total.
//!
//! Invariant: the checks run in the command line's order (sleepers, speed, load, the study's
//! `[noise]`, the envelope with `--speed` and `--load`, the band) and before any solve; a study setting's refusal is named
//! `--study: …`.

use crate::api::checks::{apply_sleepers, invalid, load_case, with_threads};
use crate::design::noise::noise_bands;
use crate::design::objective::{worst_noise, WorstNoise};
use crate::error::{Error, Result};
use crate::study::spec::StudySpec;

/// What `noise` is asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseRequest {
    /// The study: the model, the envelope's band and grid step, and `[noise]`.
    pub study: StudySpec,
    /// Sleepers N (`--sleepers`, at least 2).
    pub sleepers: usize,
    /// Vehicle speed, km/h (`--speed`, > 0).
    pub speed_kmh: f64,
    /// Load case name (`--load`).
    pub load: String,
    /// Worker threads (`--threads`, at least 1).
    pub threads: Option<usize>,
}

/// The worst sound power spectrum at the given speed and load over the study's car positions
/// (`envelope.positions`, or along the track on a layout that is not periodic, with
/// `envelope.position_stat`) and fleet (`envelope.vehicles`, default the model's own car):
/// [`crate::design::objective::worst_noise`] with the envelope's speeds and loads replaced by
/// `--speed` and `--load`.
pub fn noise(req: &NoiseRequest) -> Result<WorstNoise> {
    let spec = &req.study;
    let mut model = spec.model.clone();
    apply_sleepers(&mut model, req.sleepers)?;
    if !(req.speed_kmh.is_finite() && req.speed_kmh > 0.0) {
        return Err(invalid(
            "--speed",
            "must be finite and > 0 km/h",
            req.speed_kmh.to_string(),
        ));
    }
    if spec.envelope.vehicles.is_empty() {
        load_case(&model, "--load", &req.load)?;
    }
    let settings = spec
        .noise_settings()
        .map_err(|e| under_study(&e.to_string()))?
        .unwrap_or_default();
    let mut env = spec.envelope.clone();
    env.speeds_kmh = vec![req.speed_kmh];
    env.loads = vec![req.load.clone()];
    // the envelope's load weights are for its own loads; one load is taken here
    env.load_weights.clear();
    env.validate(&model, "envelope.").map_err(|e| {
        if e.field == "envelope.loads[0]" {
            invalid("--load", &e.rule, e.given)
        } else {
            under_study(&e.to_string())
        }
    })?;
    let (band, field) = match settings.band_hz {
        Some(b) => (b, "noise.band_hz"),
        None => (spec.envelope.band_hz, "envelope.band_hz"),
    };
    let bands = noise_bands(&model, band, field).map_err(|e| under_study(&e.to_string()))?;
    with_threads(req.threads, || worst_noise(&model, &settings, &env, &bands))?
}

/// A study setting's refusal, `--study: FIELD: RULE, got GIVEN`.
fn under_study(text: &str) -> Error {
    crate::api::checks::text_error("--study", text)
}
