//! `sleeper noise`: the sound power of one rail and its sleepers per one-third-octave band
//! (MODEL.md §10, [`crate::api::noise()`]) → CSV on stdout, one row per band of the study's
//! `[noise] band_hz` (default the envelope's band), the header
//! [`crate::study::report::commands::csv::NOISE_HEADER`] then
//! [`crate::study::report::commands::csv::NOISE_CASE_HEADER`]: the worst case over the
//! study's car positions and fleet.
//!
//! Invariant: the CSV is [`crate::study::report::commands::csv::worst_noise_csv`]'s,
//! unchanged.

use crate::api::NoiseRequest;
use crate::cli::args::NoiseArgs;
use crate::cli::error::CliError;
use crate::cli::input::load_study;

/// Run `sleeper noise`.
pub fn noise(a: &NoiseArgs) -> Result<Vec<u8>, CliError> {
    let req = NoiseRequest {
        study: load_study(a.study.as_deref())?,
        sleepers: a.sleepers,
        speed_kmh: a.speed,
        load: a.load.clone(),
        threads: a.threads,
    };
    let s = crate::api::noise(&req)?;
    Ok(crate::study::report::commands::csv::worst_noise_csv(&s).into_bytes())
}
