//! The track's sound power of one design, per one-third-octave band (MODEL.md §10): the rail
//! from `I_v` ([`crate::physics::noise::field`]), the TWINS-style decay-rate estimate beside
//! it, the sleepers on a two-layer support, the totals and the A-weighted total.
//!
//! The decay-rate estimate is `I_v ≈ (8.686/Δ)·Σ_j⟨v_j²⟩`, `Δ` the track's EN 15461 decay
//! rate of the band ([`crate::design::decay::en15461`] with its default settings, the
//! numbers `sleeper decay` prints); `8.686/Δ = ∫e^{−2β|x|}dx` over both sides of a wheel.
//! It is reported for comparison and is never the objective: on a discretely supported rail
//! it overstates `I_v` near pinned–pinned.
//!
//! The A-weighted total is `10·lg Σ_k 10^{(L_W,k + A_k)/10}` over the bands, `A_k` the
//! IEC 61672-1 weighting at the nominal centre ([`crate::numerics::acoustics`]).

use std::collections::HashMap;
use std::sync::atomic::{AtomicUsize, Ordering};

use crate::design::decay::{band_edges_hz, en15461, third_octave_bands, DB_PER_NEPER};
use crate::design::decay::{band_index, BandDecay, En15461Options};
use crate::error::{Error, InvalidInput, Result};
use crate::numerics::acoustics::{a_weighting_db, db_sum};
use crate::physics::model::{BeamTheory, LoadCase, Model};
use crate::physics::noise::field::Band;
use crate::physics::noise::{rail_power_db, sleeper_power_db, NoiseField, NoiseSettings};
use crate::physics::noise::{BandVelocities, NoiseBasis};
use crate::physics::track::Track;

/// The highest band edge an Euler rail is taken to, Hz (MODEL.md §10: not above 2.5 kHz).
pub const EULER_MAX_HZ: f64 = 2500.0;
/// The highest band centre any rail is taken to, Hz.
pub const MAX_BAND_HZ: f64 = 5000.0;

/// One band of the sound power of one rail.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NoiseBand {
    /// Nominal centre, Hz.
    pub band_hz: f64,
    /// `I_v`, m³/s².
    pub rail_velocity_integral_m3_per_s2: f64,
    /// `Σ_j⟨v_j²⟩` under the wheels, m²/s².
    pub rail_velocity_m2_per_s2: f64,
    /// EN 15461 decay rate `Δ`, dB/m.
    pub decay_db_per_m: f64,
    /// The rail's radiation ratio relative to `b`.
    pub sigma_rail: f64,
    /// `L_W,rail` from `I_v`, dB re 1 pW.
    pub rail_lw_db: f64,
    /// `L_W,rail` from the decay-rate estimate of `I_v`, dB re 1 pW.
    pub rail_lw_decay_db: f64,
    /// `L_W,sl`, dB re 1 pW; `None` without a sleeper mass.
    pub sleeper_lw_db: Option<f64>,
    /// Rail plus sleeper, dB re 1 pW.
    pub total_lw_db: f64,
    /// A-weighting of the band, dB.
    pub a_weighting_db: f64,
}

/// The sound power spectrum of one rail for one car position, load and speed.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NoiseSpectrum {
    pub bands: Vec<NoiseBand>,
    /// The A-weighted total over the bands, dB(A) re 1 pW.
    pub total_lwa_db: f64,
    /// Grid points along the rail the integral took.
    pub grid_points: usize,
}

/// The one-third-octave bands `(centre, lo, hi)` of `band` (`[lo, hi]` Hz: the nominal
/// centres inside), checked for the model's rail: at least one band, centres at most
/// [`MAX_BAND_HZ`], and on an Euler rail the top band's upper edge at most
/// [`EULER_MAX_HZ`]. `field` names the key the band came from.
pub fn noise_bands(
    model: &Model,
    band: [f64; 2],
    field: &str,
) -> std::result::Result<Vec<Band>, InvalidInput> {
    let given = format!("[{}, {}]", band[0], band[1]);
    let bands = third_octave_bands(band[0], band[1]);
    let Some(&top) = bands.last() else {
        return Err(InvalidInput::new(
            field,
            "must hold at least one nominal one-third-octave centre",
            given,
        ));
    };
    if top > MAX_BAND_HZ * (1.0 + 1e-9) {
        return Err(InvalidInput::new(
            field,
            format!("must have its band centres at most {MAX_BAND_HZ} Hz"),
            given,
        ));
    }
    let edge = band_edges_hz(top).1;
    if model.rail.theory == BeamTheory::Euler && edge > EULER_MAX_HZ {
        return Err(InvalidInput::new(
            field,
            format!(
                "must end at a band whose upper edge is at most {EULER_MAX_HZ} Hz on an Euler \
                 rail (MODEL.md §10; the {top} Hz band reaches {edge:.0} Hz): lower the band \
                 or take rail.theory = \"timoshenko\""
            ),
            given,
        ));
    }
    Ok(bands
        .into_iter()
        .map(|c| {
            let (lo, hi) = band_edges_hz(c);
            (c, lo, hi)
        })
        .collect())
}

/// The sound power of one rail of `model` (its own track and layout) with the car centred at
/// `vehicle_x` m, for `load` at `speeds_m_per_s`, over `bands`, band integrals on a grid of
/// step at most `df_hz`: one spectrum per speed.
pub fn noise_spectra(
    model: &Model,
    settings: &NoiseSettings,
    vehicle_x: f64,
    load: &LoadCase,
    speeds_m_per_s: &[f64],
    bands: &[Band],
    df_hz: f64,
) -> Result<Vec<NoiseSpectrum>> {
    let track = Track::from_model(model);
    let decay = design_decay(model)?;
    let at = NoiseAt {
        track: &track,
        vehicle_x,
        loads: std::slice::from_ref(load),
        speeds_m_per_s,
        bands,
        df_hz,
        decay: &decay,
    };
    noise_spectra_on(model, settings, &at)
}

/// The EN 15461 decay rates of a design's track ([`en15461`] with its default settings, the
/// numbers `sleeper decay` prints), dB/m per band: what the decay-rate estimate of every
/// case of the design reads, computed once per design.
pub fn design_decay(model: &Model) -> Result<Vec<BandDecay>> {
    en15461(model, &En15461Options::default())
}

/// One car position of a [`noise_spectra_on`] call: the track (the design's own or a
/// tolerance sample of it), where the car stands, its loads and speeds, the bands and the
/// design's decay rates ([`design_decay`]).
#[derive(Debug, Clone, Copy)]
pub struct NoiseAt<'a> {
    pub track: &'a Track,
    /// Centre of the car, m along the rail.
    pub vehicle_x: f64,
    pub loads: &'a [LoadCase],
    pub speeds_m_per_s: &'a [f64],
    pub bands: &'a [Band],
    /// Largest step of the band integrals' frequency grid, Hz.
    pub df_hz: f64,
    pub decay: &'a [BandDecay],
}

/// The sound power spectra of one car position: one [`NoiseField`] (one factorisation of the
/// track per frequency) serves every load and speed; `out[load·speeds + speed]`.
pub fn noise_spectra_on(
    model: &Model,
    settings: &NoiseSettings,
    at: &NoiseAt<'_>,
) -> Result<Vec<NoiseSpectrum>> {
    let (vel, grid_points) = noise_velocities_on(model, settings, at)?;
    vel.iter()
        .map(|v| compose_spectrum(settings, v, at.decay, grid_points))
        .collect()
}

/// The band velocities of one car position ([`NoiseField::band_velocities`],
/// `out[load·speeds + speed][band]`) and the grid points along the rail.
pub fn noise_velocities_on(
    model: &Model,
    settings: &NoiseSettings,
    at: &NoiseAt<'_>,
) -> Result<(Vec<Vec<BandVelocities>>, usize)> {
    let field = noise_field(model, settings, at, &[at.vehicle_x])?;
    let vel = field.band_velocities(model, at.bands, at.df_hz, at.speeds_m_per_s)?;
    Ok((vel, field.grid_len()))
}

/// The band velocities of the car centred at each of `vehicle_xs` m on the track, loads,
/// speeds and bands of `at` (its own `vehicle_x` is not read): one field of every
/// position's wheels ([`NoiseField::new_positions`], one factorisation per frequency for
/// them all), `out[position][load·speeds + speed][band]`, and the grid points along the
/// rail. The field's basis is taken from `bases` where it holds the field's
/// [`NoiseField::basis_key`] (the same bits: [`NoiseField::band_velocities`] is its basis
/// then [`NoiseField::band_velocities_with`]), else computed here.
pub fn noise_velocities_positions(
    model: &Model,
    settings: &NoiseSettings,
    at: &NoiseAt<'_>,
    vehicle_xs: &[f64],
    bases: Option<&NoiseBases>,
) -> Result<(Vec<Vec<Vec<BandVelocities>>>, usize)> {
    let field = noise_field(model, settings, at, vehicle_xs)?;
    let vel = match bases {
        Some(b) => b.velocities(model, &field, at)?,
        None => field.band_velocities(model, at.bands, at.df_hz, at.speeds_m_per_s)?,
    };
    let cases = at.loads.len() * at.speeds_m_per_s.len();
    let mut per_position = Vec::with_capacity(vehicle_xs.len());
    let mut vel = vel.into_iter();
    for _ in vehicle_xs {
        per_position.push(vel.by_ref().take(cases).collect());
    }
    Ok((per_position, field.grid_len()))
}

/// [`noise_spectra`] with the car centred at each of `vehicle_xs` m, from one field of
/// every position's wheels ([`noise_velocities_positions`]): `out[position][speed]`.
pub fn noise_spectra_positions(
    model: &Model,
    settings: &NoiseSettings,
    vehicle_xs: &[f64],
    load: &LoadCase,
    speeds_m_per_s: &[f64],
    bands: &[Band],
    df_hz: f64,
) -> Result<Vec<Vec<NoiseSpectrum>>> {
    let track = Track::from_model(model);
    let decay = design_decay(model)?;
    let at = NoiseAt {
        track: &track,
        vehicle_x: vehicle_xs.first().copied().unwrap_or(f64::NAN),
        loads: std::slice::from_ref(load),
        speeds_m_per_s,
        bands,
        df_hz,
        decay: &decay,
    };
    let (vel, grid_points) = noise_velocities_positions(model, settings, &at, vehicle_xs, None)?;
    vel.iter()
        .map(|p| {
            p.iter()
                .map(|v| compose_spectrum(settings, v, &decay, grid_points))
                .collect()
        })
        .collect()
}

/// The field of the car positions `vehicle_xs` on `at`'s track: its rail grid fine enough
/// for the top band's upper edge at `settings.points_per_wavelength`, the loads `at.loads`.
fn noise_field(
    model: &Model,
    settings: &NoiseSettings,
    at: &NoiseAt<'_>,
    vehicle_xs: &[f64],
) -> Result<NoiseField> {
    let top = at.bands.last().map_or(0.0, |b| b.2);
    NoiseField::new_positions(
        model,
        at.track,
        vehicle_xs,
        at.loads,
        top,
        settings.points_per_wavelength,
    )
}

/// One field whose basis a run may share ([`NoiseBases::shared`]): the field of a car's
/// positions without its loads, and its band grid.
#[derive(Debug, Clone)]
pub struct BasisRequest {
    field: NoiseField,
    bands: Vec<Band>,
    df_hz: f64,
}

impl BasisRequest {
    /// The request of the field of [`noise_velocities_positions`] for `at` and
    /// `vehicle_xs` (the loads and speeds not read: a basis depends on neither).
    pub fn new(
        model: &Model,
        settings: &NoiseSettings,
        at: &NoiseAt<'_>,
        vehicle_xs: &[f64],
    ) -> Result<Self> {
        let at = NoiseAt { loads: &[], ..*at };
        Ok(Self {
            field: noise_field(model, settings, &at, vehicle_xs)?,
            bands: at.bands.to_vec(),
            df_hz: at.df_hz,
        })
    }

    /// Its [`NoiseField::basis_key`].
    pub fn key(&self) -> String {
        self.field.basis_key(&self.bands, self.df_hz)
    }
}

/// The bases ([`NoiseField::basis`]) that the fields of several noise cases share: the
/// factorisations of a car's field (every car position in one plan) depend on the track,
/// the wheels' positions and the band grid, not on the loads or speeds, so cases that differ
/// only in those (line types of one track with other envelopes) solve the track once per
/// frequency. Read-only once built (no lock); it lives as long as the run that built it
/// (about 1 KB per car position and frequency of each basis held).
#[derive(Debug, Default)]
pub struct NoiseBases {
    bases: HashMap<String, NoiseBasis>,
    /// Fields solved from a basis held.
    shared: AtomicUsize,
    /// Fields whose basis was not held, each computed on its own.
    own: AtomicUsize,
}

impl NoiseBases {
    /// The bases that two or more of `requests` share (by [`BasisRequest::key`]), each
    /// computed once, in parallel, in the order of its first request; `stop` is asked before
    /// each (a cancelled run stops there). A basis of one request is not held: its field
    /// computes it when it is solved, so the store holds only what is shared.
    pub fn shared(
        requests: &[BasisRequest],
        stop: &(dyn Fn() -> Result<()> + Sync),
    ) -> Result<Self> {
        use rayon::prelude::*;
        let keys: Vec<String> = requests.iter().map(BasisRequest::key).collect();
        let mut count: HashMap<&str, usize> = HashMap::new();
        for k in &keys {
            *count.entry(k).or_default() += 1;
        }
        let first = |i: usize| !keys[..i].contains(&keys[i]);
        let todo: Vec<usize> = (0..keys.len())
            .filter(|&i| count[keys[i].as_str()] >= 2 && first(i))
            .collect();
        let bases: Vec<(String, NoiseBasis)> = todo
            .par_iter()
            .map(|&i| {
                stop()?;
                let r = &requests[i];
                Ok((keys[i].clone(), r.field.basis(&r.bands, r.df_hz)?))
            })
            .collect::<Result<_>>()?;
        Ok(Self {
            bases: bases.into_iter().collect(),
            ..Self::default()
        })
    }

    /// Bases held.
    pub fn len(&self) -> usize {
        self.bases.len()
    }

    /// Whether it holds no basis.
    pub fn is_empty(&self) -> bool {
        self.bases.is_empty()
    }

    /// Fields solved through the store so far (from a basis held or computing their own).
    pub fn fields(&self) -> usize {
        self.shared.load(Ordering::Relaxed) + self.own.load(Ordering::Relaxed)
    }

    /// Bases computed in all so far: the ones held, each once, and the one of each field
    /// solved through the store without a basis held.
    pub fn computed(&self) -> usize {
        self.bases.len() + self.own.load(Ordering::Relaxed)
    }

    /// The band velocities of `field` at `at`: from the basis held under its key, else from
    /// its own.
    fn velocities(
        &self,
        model: &Model,
        field: &NoiseField,
        at: &NoiseAt<'_>,
    ) -> Result<Vec<Vec<BandVelocities>>> {
        let (bands, df, speeds) = (at.bands, at.df_hz, at.speeds_m_per_s);
        match self.bases.get(&field.basis_key(bands, df)) {
            Some(b) => {
                self.shared.fetch_add(1, Ordering::Relaxed);
                field.band_velocities_with(model, b, bands, df, speeds)
            }
            None => {
                self.own.fetch_add(1, Ordering::Relaxed);
                field.band_velocities(model, bands, df, speeds)
            }
        }
    }
}

/// The spectrum of one case from its band velocities ([`compose`] per band with the
/// band's decay rate of `decay`).
pub fn compose_spectrum(
    settings: &NoiseSettings,
    vel: &[BandVelocities],
    decay: &[BandDecay],
    grid_points: usize,
) -> Result<NoiseSpectrum> {
    let delta = |c: f64| -> Result<f64> {
        decay
            .iter()
            .find(|d| band_index(d.band_hz) == band_index(c))
            .map(|d| d.decay_db_per_m)
            .ok_or_else(|| Error::Failure {
                what: "noise",
                detail: format!("no EN 15461 decay rate for the {c} Hz band"),
            })
    };
    let mut rows = Vec::with_capacity(vel.len());
    for v in vel {
        rows.push(compose(settings, v, delta(v.band_hz)?)?);
    }
    Ok(spectrum(rows, grid_points))
}

/// The spectrum of composed bands: the A-weighted total is their energy sum.
pub fn spectrum(rows: Vec<NoiseBand>, grid_points: usize) -> NoiseSpectrum {
    let total_lwa_db = db_sum(rows.iter().map(|r| r.total_lw_db + r.a_weighting_db));
    NoiseSpectrum {
        bands: rows,
        total_lwa_db,
        grid_points,
    }
}

/// One band's levels from its velocities and decay rate `delta` dB/m (MODEL.md §10).
pub fn compose(settings: &NoiseSettings, v: &BandVelocities, delta: f64) -> Result<NoiseBand> {
    let c = v.band_hz;
    let b = settings.rail_radiating_width_m;
    let sigma = settings.rail_sigma(c);
    let a = a_weighting_db(c).ok_or_else(|| Error::Failure {
        what: "noise",
        detail: format!("no A-weighting for the {c} Hz band"),
    })?;
    let rail = rail_power_db(b, sigma, v.rail_integral_m3_per_s2);
    let decay_estimate = DB_PER_NEPER / delta * v.wheel_sum_m2_per_s2;
    let rail_decay = rail_power_db(b, sigma, decay_estimate);
    let sleeper = v.sleeper_sum_m2_per_s2.map(|s| {
        sleeper_power_db(
            settings.sleeper_radiating_area_m2,
            settings.sleeper_sigma(c),
            s,
        )
    });
    let total = db_sum(std::iter::once(rail).chain(sleeper));
    for x in [rail, rail_decay, total] {
        crate::physics::coupled::finite_or_err(x, c, "sound power level")?;
    }
    Ok(NoiseBand {
        band_hz: c,
        rail_velocity_integral_m3_per_s2: v.rail_integral_m3_per_s2,
        rail_velocity_m2_per_s2: v.wheel_sum_m2_per_s2,
        decay_db_per_m: delta,
        sigma_rail: sigma,
        rail_lw_db: rail,
        rail_lw_decay_db: rail_decay,
        sleeper_lw_db: sleeper,
        total_lw_db: total,
        a_weighting_db: a,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band rule: the envelope's default band gives the seven bands 500–2000 Hz; a band
    /// reaching 2.5 kHz is refused on the Euler rail (naming the key) and taken on a
    /// Timoshenko rail.
    #[test]
    fn bands_follow_the_rail() {
        let m = Model::default();
        let b = noise_bands(&m, [500.0, 2000.0], "noise.band_hz").unwrap();
        let c: Vec<f64> = b.iter().map(|x| x.0).collect();
        assert_eq!(c, vec![500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0, 2000.0]);
        let e = noise_bands(&m, [500.0, 2500.0], "noise.band_hz").unwrap_err();
        assert_eq!(e.field, "noise.band_hz");
        assert!(e.rule.contains("Euler"), "{e}");
        let mut t = Model::default();
        t.rail.theory = BeamTheory::Timoshenko;
        assert_eq!(noise_bands(&t, [500.0, 2500.0], "x").unwrap().len(), 8);
        assert!(noise_bands(&t, [500.0, 6300.0], "x").is_err());
        assert!(noise_bands(&m, [510.0, 520.0], "x").is_err());
    }
}
