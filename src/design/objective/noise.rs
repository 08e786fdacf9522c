//! The worst A-weighted sound power of one design over the envelope (MODEL.md §10): every
//! speed × load × car position × fleet car, the rail's and sleepers' sound power of each
//! case ([`crate::design::noise`]) and the case whose A-weighted total is the largest
//! ([`worst_noise`], [`WorstNoise`]).
//!
//! - **Cases.** The speeds are the envelope's `speeds_kmh` (the grid only: no refinement
//!   between them), the loads its `loads` (default every load case of the car), the car
//!   positions its [`PositionLayout`] ([`PositionLayout::for_model`]: across one bay, or
//!   along the track on a layout that is not periodic), and the cars its `vehicles`
//!   (default the model's own car). The car's position moves the four wheels; the integral
//!   `I_v` is along the whole rail, so there is no observation point.
//! - **Positions.** `position_stat = "worst"`: the worst case over every position. `"mean"`:
//!   per car, load and speed the mean over positions of the sound power (the energy a car
//!   passing at that speed radiates over one bay), then in dB: the band velocities are
//!   averaged over the positions and the spectrum is composed from the means, so the
//!   reported spectrum's A-weighted total is that mean in dB exactly (every level is linear
//!   in the velocities it is formed from); its position is `None`.
//! - **Load weights** are refused (`envelope.load_weights`): a weighted mean of the loads'
//!   worst levels is not derived for the noise objective.
//! - **Reuse.** One track per design serves every car and position; per car one
//!   [`crate::physics::noise::NoiseField`] of every car position's wheels
//!   ([`crate::physics::noise::NoiseField::new_positions`]) serves every position, load and
//!   speed: its basis ([`crate::physics::noise::NoiseField::basis`]: per frequency of the
//!   band grids one factorisation of the track for all positions, four solves per position,
//!   each position's 4×4 wheel receptance and Gram matrices) depends on neither load nor
//!   speed, and per load and speed only a 4×4 coupled solve and three 4×4 quadratic forms
//!   follow. That plan is not a single position's own (the other wheels split the rail's
//!   segments), so a position's levels agree with [`crate::design::noise::noise_spectra`]'s
//!   at round-off (at most 1e-11 relative measured on the band velocities), not bit for bit.
//!   The EN 15461 decay rates of the decay-rate estimate ([`design_decay`]) are computed once
//!   per design. Across cases, [`worst_noise_shared`] takes the bases from a [`NoiseBases`]
//!   store built from the [`worst_noise_requests`] of several cases: the report's noise
//!   section shares them between the line types whose envelopes differ only in their loads
//!   and speeds (the default study: 9 fields, 3 line types × 3 counts, from 3 bases, each of
//!   4 positions), with the same bits. The cost per design is measured in [`worst_noise`]'s
//!   documentation.

use serde::{Deserialize, Serialize};

use crate::design::noise::NoiseSpectrum;
use crate::design::noise::{compose_spectrum, design_decay, noise_velocities_positions, NoiseAt};
use crate::design::noise::{BasisRequest, NoiseBases};
use crate::error::{Error, InvalidInput, Result};
use crate::physics::model::{LoadCase, Model};
use crate::physics::noise::field::Band;
use crate::physics::noise::{BandVelocities, NoiseSettings};
use crate::physics::track::Track;

use super::*;

/// One case of the envelope and its A-weighted total.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseCase {
    /// The fleet car's name ("" for the model's own car).
    pub vehicle: String,
    /// Offset of the car from the model's nominal position, m.
    pub position_offset_m: f64,
    pub load: String,
    pub speed_kmh: f64,
    /// The case's A-weighted total, dB(A) re 1 pW.
    pub total_lwa_db: f64,
    /// Centre of the case's loudest A-weighted band, Hz (the result's `frequency_hz`).
    pub loudest_band_hz: f64,
}

/// Centre of the loudest A-weighted band of `s`, Hz (`NaN` without bands).
fn loudest_band_hz(s: &NoiseSpectrum) -> f64 {
    s.bands
        .iter()
        .reduce(|a, b| {
            if b.total_lw_db + b.a_weighting_db > a.total_lw_db + a.a_weighting_db {
                b
            } else {
                a
            }
        })
        .map_or(f64::NAN, |b| b.band_hz)
}

/// The worst A-weighted sound power of one design over the envelope, with its case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WorstNoise {
    /// The objective, dB(A) re 1 pW: `spectrum.total_lwa_db`.
    pub total_lwa_db: f64,
    /// The worst case's car ("" for the model's own car).
    pub vehicle: String,
    pub load: String,
    pub speed_kmh: f64,
    /// The worst case's car offset, m; `None` for `position_stat = "mean"` (the spectrum is
    /// the mean over the positions).
    pub position_offset_m: Option<f64>,
    /// The worst case's spectrum, band by band.
    pub spectrum: NoiseSpectrum,
    /// Every case, car by car, position by position, load by load, speed by speed.
    pub cases: Vec<NoiseCase>,
}

/// The worst A-weighted sound power of `model` (its own track and layout) over `env`, the
/// levels formed by `settings` over `bands` (e.g. from
/// [`crate::design::noise::noise_bands`]), band integrals on a grid of step at most
/// `env.df_hz`. The envelope is validated against the model first.
///
/// Cost per design (release, `sleeper noise --sleepers 91 --speed 80 --load AW3`, wall
/// time of the whole command on a 2-core host shared with other jobs, load average 6): the
/// paper's track, bands 500–2000 Hz at 1 Hz (about 1 800 band-grid frequencies), 12 points per
/// wavelength: one position and car 0.24 s; 4 positions 0.75–0.92 s;
/// 4 positions × 2 cars 1.53–1.71 s, so ≈ 0.2 s per (car, position), the EN 15461 decay
/// (≈ 5 ms) once. A further load or speed adds, per frequency, a 4×4 coupled solve and three
/// 4×4 quadratic forms ([`crate::physics::noise::field`]) to the same factorisations. The
/// basis is most of a field's cost: in a one-thread profile of the 4-position command
/// (`--study studies/line-types.toml`) with a field per position, the factorisation 58 % of
/// the samples (its segments half of that), the four solves 19 %, the Gram matrices 8 %. One
/// field of every position's wheels factorises once per frequency for the four positions:
/// that command's one-thread CPU (`perf stat` task-clock, alternated with the build of one
/// field per position, 3 rounds, load average about 2) 276–287 ms against 424–475 ms; one
/// position 109 ms. A case whose bases are shared ([`worst_noise_shared`]) skips them, so
/// the default study's noise section factorises the track 3 times per frequency instead of
/// 36 (12 with one field per position).
pub fn worst_noise(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
    bands: &[Band],
) -> Result<WorstNoise> {
    worst_on(model, settings, env, bands, None)
}

/// [`worst_noise`] with the bases of its fields taken from `bases` where it holds them
/// (built by [`NoiseBases::shared`] from the [`worst_noise_requests`] of several cases): the
/// same result, bit for bit, without solving the track again for a field another case
/// shares.
pub fn worst_noise_shared(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
    bands: &[Band],
    bases: &NoiseBases,
) -> Result<WorstNoise> {
    worst_on(model, settings, env, bands, Some(bases))
}

/// The fields (without their loads) that [`worst_noise`] of the same arguments solves, one
/// per car (its car positions in one plan), as requests for [`NoiseBases::shared`]; the
/// checks of the model, the envelope and the positions run first, as in [`worst_noise`].
pub fn worst_noise_requests(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
    bands: &[Band],
) -> Result<Vec<BasisRequest>> {
    model.validate()?;
    env.validate(model, "envelope.")?;
    let track = Track::from_model(model);
    let layout = PositionLayout::for_model(model, env);
    let mut out = Vec::new();
    for (_, car) in env.cars(model, "envelope.")? {
        let (_, xs) = car_positions(&car, &layout)?;
        if xs.is_empty() {
            continue;
        }
        let at = NoiseAt {
            track: &track,
            vehicle_x: car.vehicle_x(),
            loads: &[],
            speeds_m_per_s: &[],
            bands,
            df_hz: env.df_hz,
            decay: &[],
        };
        out.push(BasisRequest::new(&car, settings, &at, &xs)?);
    }
    Ok(out)
}

/// [`worst_noise`], its fields' bases from `bases` where given.
fn worst_on(
    model: &Model,
    settings: &NoiseSettings,
    env: &Envelope,
    bands: &[Band],
    bases: Option<&NoiseBases>,
) -> Result<WorstNoise> {
    model.validate()?;
    env.validate(model, "envelope.")?;
    let track = Track::from_model(model);
    let layout = PositionLayout::for_model(model, env);
    let decay = design_decay(model)?;
    let mut best: Option<WorstNoise> = None;
    let mut cases = Vec::new();
    for (name, car) in env.cars(model, "envelope.")? {
        let loads = env_loads(&car, env)?;
        let w = car_noise(&NoiseDesign {
            model: &car,
            track: &track,
            layout: &layout,
            loads: &loads,
            settings,
            env,
            bands,
            decay: &decay,
            vehicle: &name,
            bases,
        })?;
        cases.extend(w.cases.iter().cloned());
        if best
            .as_ref()
            .is_none_or(|b| w.total_lwa_db > b.total_lwa_db)
        {
            best = Some(w);
        }
    }
    let mut best = best.ok_or_else(|| empty("no car"))?;
    best.cases = cases;
    Ok(best)
}

/// The load cases of the envelope for a car: `env.loads` by name, or every load of the car.
pub(super) fn env_loads(car: &Model, env: &Envelope) -> Result<Vec<LoadCase>> {
    if env.loads.is_empty() {
        return Ok(car.loads.0.clone());
    }
    Ok(env
        .loads
        .iter()
        .map(|n| car.load(n).cloned())
        .collect::<std::result::Result<_, _>>()?)
}

/// What one car's noise cases on one track need.
pub(super) struct NoiseDesign<'a> {
    /// The design with the car's vehicle and loads.
    pub model: &'a Model,
    /// The design's track (its own, or a tolerance sample of it).
    pub track: &'a Track,
    pub layout: &'a PositionLayout,
    pub loads: &'a [LoadCase],
    pub settings: &'a NoiseSettings,
    pub env: &'a Envelope,
    pub bands: &'a [Band],
    /// The design's EN 15461 decay rates ([`design_decay`]).
    pub decay: &'a [crate::design::decay::BandDecay],
    /// The car's name in the cases ("" for the model's own car).
    pub vehicle: &'a str,
    /// Bases shared with other cases ([`NoiseBases`]), if any.
    pub bases: Option<&'a NoiseBases>,
}

/// The car offsets of `layout` for `car` (m from its nominal position) and the car centres
/// they give (m along the rail), the layout checked against the car first.
fn car_positions(car: &Model, layout: &PositionLayout) -> Result<(Vec<f64>, Vec<f64>)> {
    layout.validate("envelope.")?;
    layout.check_geometry(car, "envelope.")?;
    let offsets = layout.offsets(car.layout.spacing());
    let xs = offsets.iter().map(|off| car.vehicle_x() + off).collect();
    Ok((offsets, xs))
}

/// The worst case of one car over the positions, loads and speeds of the envelope.
pub(super) fn car_noise(d: &NoiseDesign<'_>) -> Result<WorstNoise> {
    let env = d.env;
    if !env.load_weights.is_empty() {
        return Err(InvalidInput::new(
            "envelope.load_weights",
            "is not taken by the noise objective (sound-power-a is the worst case over \
             loads; a weighted mean of levels is not derived): drop the key",
            format!("{:?}", env.load_weights),
        )
        .into());
    }
    let (offsets, xs) = car_positions(d.model, d.layout)?;
    let speeds: Vec<f64> = env.speeds_kmh.iter().map(|v| v / 3.6).collect();
    let ns = speeds.len();
    // one field of every position's wheels: one factorisation per frequency for them all
    let (per_position, grid_points) = if xs.is_empty() {
        (Vec::new(), 0)
    } else {
        let at = NoiseAt {
            track: d.track,
            vehicle_x: xs[0],
            loads: d.loads,
            speeds_m_per_s: &speeds,
            bands: d.bands,
            df_hz: env.df_hz,
            decay: d.decay,
        };
        noise_velocities_positions(d.model, d.settings, &at, &xs, d.bases)?
    };
    let compose = |v: &[BandVelocities]| compose_spectrum(d.settings, v, d.decay, grid_points);
    let case_name = |c: usize| (d.loads[c / ns].name.clone(), env.speeds_kmh[c % ns]);
    let mut cases = Vec::with_capacity(offsets.len() * d.loads.len() * ns);
    // (total, position, case) of the worst single case
    let mut top: Option<(f64, usize, usize)> = None;
    for (p, vel) in per_position.iter().enumerate() {
        for (c, v) in vel.iter().enumerate() {
            let spectrum = compose(v)?;
            let total = spectrum.total_lwa_db;
            let (load, speed_kmh) = case_name(c);
            cases.push(NoiseCase {
                vehicle: d.vehicle.to_string(),
                position_offset_m: offsets[p],
                load,
                speed_kmh,
                total_lwa_db: total,
                loudest_band_hz: loudest_band_hz(&spectrum),
            });
            if top.is_none_or(|(t, _, _)| total > t) {
                top = Some((total, p, c));
            }
        }
    }
    let (_, p, c, spectrum) = match env.position_stat {
        PositionStat::Worst => {
            let (t, p, c) = top.ok_or_else(|| empty("no case"))?;
            (t, Some(offsets[p]), c, compose(&per_position[p][c])?)
        }
        PositionStat::Mean => {
            let mut best: Option<(f64, usize, NoiseSpectrum)> = None;
            for c in 0..per_position.first().map_or(0, Vec::len) {
                let s = compose(&mean_velocities(&per_position, c))?;
                if best.as_ref().is_none_or(|b| s.total_lwa_db > b.0) {
                    best = Some((s.total_lwa_db, c, s));
                }
            }
            let (t, c, s) = best.ok_or_else(|| empty("no case"))?;
            (t, None, c, s)
        }
    };
    let (load, speed_kmh) = case_name(c);
    Ok(WorstNoise {
        total_lwa_db: spectrum.total_lwa_db,
        vehicle: d.vehicle.to_string(),
        load,
        speed_kmh,
        position_offset_m: p,
        spectrum,
        cases,
    })
}

/// The band velocities of case `c` averaged over the positions (each a mean square or its
/// integral: the mean over positions of the power each level is formed from).
fn mean_velocities(per_position: &[Vec<Vec<BandVelocities>>], c: usize) -> Vec<BandVelocities> {
    let n = per_position.len() as f64;
    let first = &per_position[0][c];
    (0..first.len())
        .map(|b| {
            let mean = |f: &dyn Fn(&BandVelocities) -> f64| {
                per_position.iter().map(|v| f(&v[c][b])).sum::<f64>() / n
            };
            BandVelocities {
                band_hz: first[b].band_hz,
                rail_integral_m3_per_s2: mean(&|v| v.rail_integral_m3_per_s2),
                wheel_sum_m2_per_s2: mean(&|v| v.wheel_sum_m2_per_s2),
                sleeper_sum_m2_per_s2: first[b]
                    .sleeper_sum_m2_per_s2
                    .map(|_| mean(&|v| v.sleeper_sum_m2_per_s2.unwrap_or(0.0))),
            }
        })
        .collect()
}

fn empty(detail: &str) -> Error {
    Error::Failure {
        what: "noise objective",
        detail: format!("empty envelope: {detail}"),
    }
}

/// The noise statistic's settings and bands of an evaluator (`None` for the other
/// statistics): the envelope's `[noise]` settings (their defaults where none are set) and
/// [`Envelope::noise_bands`].
pub(super) fn evaluator_noise(
    base: &Model,
    env: &Envelope,
) -> Result<Option<(NoiseSettings, Vec<Band>)>> {
    if !env.statistic.is_noise() {
        return Ok(None);
    }
    let settings = env.noise.clone().unwrap_or_default();
    let bands = env.noise_bands(base, "envelope.")?;
    Ok(Some((settings, bands)))
}

impl Evaluator {
    /// The noise statistic of a design on `track` with the car at the positions of `layout`
    /// ([`car_noise`] for the evaluator's car and loads), as a [`DesignResult`]: the value
    /// the worst A-weighted total, dB(A) re 1 pW; the worst case's frequency the centre of
    /// its loudest A-weighted band; `grid[p][l][s]` every case's total; no refinements and
    /// no bound.
    pub(super) fn noise_design(
        &self,
        model: &Model,
        track: &Track,
        layout: &PositionLayout,
        noise: &(NoiseSettings, Vec<Band>),
    ) -> Result<DesignResult> {
        let decay = design_decay(model)?;
        let w = car_noise(&NoiseDesign {
            model,
            track,
            layout,
            loads: &self.loads,
            settings: &noise.0,
            env: &self.env,
            bands: &noise.1,
            decay: &decay,
            vehicle: "",
            bases: None,
        })?;
        let (nl, ns) = (self.loads.len(), self.env.speeds_kmh.len());
        let worst_of = |cases: &[NoiseCase]| -> Result<Worst> {
            let c = cases
                .iter()
                .reduce(|a, b| {
                    if b.total_lwa_db > a.total_lwa_db {
                        b
                    } else {
                        a
                    }
                })
                .ok_or_else(|| empty("no case"))?;
            Ok(Worst {
                value: c.total_lwa_db,
                frequency_hz: c.loudest_band_hz,
                speed_kmh: c.speed_kmh,
                load: c.load.clone(),
                position_offset_m: c.position_offset_m,
                upper_bound: None,
            })
        };
        let per_position: Vec<Worst> = w
            .cases
            .chunks(nl * ns)
            .map(worst_of)
            .collect::<Result<_>>()?;
        let grid = w
            .cases
            .chunks(nl * ns)
            .map(|p| {
                p.chunks(ns)
                    .map(|l| l.iter().map(|c| c.total_lwa_db).collect())
                    .collect()
            })
            .collect();
        // the position: the worst case's, or for the mean over positions the loudest
        // position of the worst (load, speed)
        let at =
            |c: &&NoiseCase| c.load == w.load && c.speed_kmh.to_bits() == w.speed_kmh.to_bits();
        let loudest: Vec<NoiseCase> = w.cases.iter().filter(at).cloned().collect();
        let position_offset_m = match w.position_offset_m {
            Some(p) => p,
            None => worst_of(&loudest)?.position_offset_m,
        };
        let frequency_hz = loudest_band_hz(&w.spectrum);
        Ok(DesignResult {
            sleepers: model.layout.sleepers,
            spacing_m: model.layout.spacing(),
            value: w.total_lwa_db,
            worst: Worst {
                value: w.total_lwa_db,
                frequency_hz,
                speed_kmh: w.speed_kmh,
                load: w.load.clone(),
                position_offset_m,
                upper_bound: None,
            },
            per_position,
            grid,
            refinements: Vec::new(),
            dense_fallbacks: 0,
            robust: None,
            worst_upper_bound: None,
        })
    }
}
