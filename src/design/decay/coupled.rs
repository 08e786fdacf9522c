//! Decay rates from the coupled vehicle–track response (the paper's eq. 9, Fig. 7): the
//! rms at two observation points over a speed range, per band ([`coupled_decay_bands`]).

use std::f64::consts::PI;

use crate::error::{Error, InvalidInput, Result};
use crate::physics::coupled::{incoherent_gain, speed_transfer, Coupled};
use crate::physics::model::Model;
use crate::C64;

use super::*;

/// Options of the paper's eq. 9 decay rate from the coupled response (paper §6, Fig. 7).
#[derive(Debug, Clone, PartialEq)]
pub struct CoupledDecayOptions {
    /// `ΔX = X2 − X1`, m, > 0, with `X2` on the rail. Default `None`: 10 sleeper spacings.
    pub dx_m: Option<f64>,
    /// Frequency band `(f_lo, f_hi)`, Hz, `0 < f_lo < f_hi`. Default (500, 2000): the
    /// objective band of MODEL.md §5.
    pub band_hz: (f64, f64),
    /// Largest frequency step of the trapezoid grid, Hz, > 0 (the step used is
    /// `(f_hi − f_lo)/ceil((f_hi − f_lo)/df_hz)`). Default 2.
    pub df_hz: f64,
    /// Speeds, km/h, each > 0. Default 40, 45, …, 80 (the paper's Fig. 7 range).
    pub speeds_kmh: Vec<f64>,
    /// Load case name (case-insensitive, one of the model's). Default "AW0".
    pub load: String,
}

impl Default for CoupledDecayOptions {
    fn default() -> Self {
        Self {
            dx_m: None,
            band_hz: (500.0, 2000.0),
            df_hz: 2.0,
            speeds_kmh: (0..=8).map(|i| 40.0 + 5.0 * i as f64).collect(),
            load: "AW0".to_string(),
        }
    }
}

impl CoupledDecayOptions {
    /// Check every rule that does not need the model; the error names the field and value.
    pub fn validate(&self) -> std::result::Result<(), InvalidInput> {
        if let Some(dx) = self.dx_m {
            if !(dx.is_finite() && dx > 0.0) {
                return Err(InvalidInput::new("dx_m", "must be finite and > 0", dx));
            }
        }
        let (lo, hi) = self.band_hz;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
            return Err(InvalidInput::new(
                "band_hz",
                "must be finite with 0 < low < high",
                format!("({lo}, {hi})"),
            ));
        }
        if !(self.df_hz.is_finite() && self.df_hz > 0.0) {
            return Err(InvalidInput::new(
                "df_hz",
                "must be finite and > 0",
                self.df_hz,
            ));
        }
        if (hi - lo) / self.df_hz > 1e6 {
            return Err(InvalidInput::new(
                "df_hz",
                format!("must give at most 1e6 steps over band_hz ({lo}, {hi})"),
                self.df_hz,
            ));
        }
        if self.speeds_kmh.is_empty() {
            return Err(InvalidInput::new(
                "speeds_kmh",
                "must hold at least one speed",
                "[]",
            ));
        }
        for (i, &v) in self.speeds_kmh.iter().enumerate() {
            if !(v.is_finite() && v > 0.0) {
                return Err(InvalidInput::new(
                    format!("speeds_kmh[{i}]"),
                    "must be finite and > 0",
                    v,
                ));
            }
        }
        Ok(())
    }
}

/// The paper's eq. 9 decay rates.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CoupledDecay {
    /// `(speed km/h, r dB/m)` per speed of the options, in their order.
    pub per_speed: Vec<(f64, f64)>,
    /// Root mean square of `r` over the speeds, dB/m (the paper's Fig. 7 quantity).
    pub rms_db_per_m: f64,
    /// `ΔX` used, m.
    pub dx_m: f64,
}

/// The paper's eq. 9 points: `(x_v, X1, X2, ΔX)` with `X1` under the leading wheel and
/// `X2 = X1 + ΔX` ahead of the car (`ΔX` default 10 bays); `X2` must lie on the rail.
pub fn eq9_points(model: &Model, dx_m: Option<f64>) -> Result<(f64, f64, f64, f64)> {
    let l = model.layout.length_m;
    let x_v = model.vehicle_x();
    let x1 = x_v + model.vehicle.wheelset_offsets()[0];
    let dx = dx_m.unwrap_or(10.0 * model.layout.spacing());
    let x2 = x1 + dx;
    if !(x2 < l) {
        return Err(InvalidInput::new(
            "dx_m",
            format!(
                "X2 = X1 + dx_m must lie on the rail: X1 = {x1} m (leading wheel, vehicle at {x_v} m), rail {l} m, so dx_m < {} m",
                l - x1
            ),
            dx,
        )
        .into());
    }
    Ok((x_v, x1, x2, dx))
}

/// The geometry every decay check of a study needs at `n` sleepers, checked before any case
/// runs, with the error naming the study key that sets it: the eq. 9 points (`X2`, ten bays
/// ahead of the leading wheel, on the rail: `setup.vehicle_x_m` or `layout.length_m`) and
/// the EN 15461 positions (29 positions from mid-span).
pub fn check_study_geometry(
    model: &Model,
    n: usize,
    what: &str,
) -> std::result::Result<(), InvalidInput> {
    let mut m = model.clone();
    m.layout.sleepers = n;
    if m.layout.positions_m.as_ref().is_some_and(|p| p.len() != n) {
        return Ok(()); // refused elsewhere, with its own message
    }
    if let Err(Error::Invalid(e)) = eq9_points(&m, None) {
        let key = if m.setup.vehicle_x_m.is_some() {
            "setup.vehicle_x_m"
        } else {
            "layout.length_m"
        };
        return Err(InvalidInput::new(
            key,
            format!(
                "the paper's eq. 9 decay check ({what}, N = {n}) needs {}",
                e.rule
            ),
            if key == "layout.length_m" {
                m.layout.length_m
            } else {
                m.vehicle_x()
            },
        ));
    }
    if let Err(Error::Invalid(e)) = en15461_x0(&m.layout, En15461Options::default().positions) {
        return Err(InvalidInput::new(
            "layout.length_m",
            format!(
                "the EN 15461 decay check ({what}, N = {n}) needs {}",
                e.rule
            ),
            m.layout.length_m,
        ));
    }
    Ok(())
}

/// The coupled system observing at `X1` (under the leading wheel) and `X2 = X1 + ΔX`.
pub(super) fn coupled_setup(model: &Model, opts: &CoupledDecayOptions) -> Result<(Coupled, f64)> {
    model.validate()?;
    opts.validate()?;
    let load = model.load(&opts.load)?.clone();
    let (x_v, x1, x2, dx) = eq9_points(model, opts.dx_m)?;
    let _ = x2;
    let coupled = Coupled::new(model, x_v, &[x1, x2], std::slice::from_ref(&load))?;
    Ok((coupled, dx))
}

/// Uniform grid over `[lo, hi]` with step ≤ `df` and at least `min_steps` steps.
pub(super) fn uniform_grid(lo: f64, hi: f64, df: f64, min_steps: usize) -> Vec<f64> {
    let n = (((hi - lo) / df) - 1e-9).ceil().max(min_steps as f64) as usize;
    let h = (hi - lo) / n as f64;
    (0..=n).map(|i| lo + h * i as f64).collect()
}

/// Transfer rows `(t(X1), t(X2))` at each frequency of `freqs`.
pub(super) fn transfer_rows(coupled: &Coupled, freqs: &[f64]) -> Result<Vec<([C64; 4], [C64; 4])>> {
    let mut ws = coupled.workspace();
    let mut out = Vec::with_capacity(freqs.len());
    coupled.for_each_transfers(&mut ws, freqs, |_, _, t| {
        out.push((t[0][0], t[0][1]));
        Ok(())
    })?;
    Ok(out)
}

/// Band mean squares of the rail displacement at X1 and X2, m², for one speed: trapezoid
/// of `G_u = |H|²·G_r` over `freqs`.
pub(super) fn band_mean_squares(
    model: &Model,
    coupled: &Coupled,
    freqs: &[f64],
    rows: &[([C64; 4], [C64; 4])],
    speed_m_per_s: f64,
) -> Result<(f64, f64)> {
    // the load's contact filter (MODEL.md §10; none by default)
    let input = crate::physics::contact::input_filter(model, coupled.loads[0].payload_kg);
    let g: Vec<(f64, f64)> = freqs
        .iter()
        .zip(rows)
        .map(|(&f, (t1, t2))| {
            let omega = 2.0 * PI * f;
            let gr = input.temporal_psd(&model.irregularity, f, speed_m_per_s);
            let h1 = speed_transfer(t1, omega, speed_m_per_s, &coupled.wheel_x);
            let h2 = speed_transfer(t2, omega, speed_m_per_s, &coupled.wheel_x);
            let (g1, g2) = (h1.norm_sqr() * gr, h2.norm_sqr() * gr);
            // a wheel roughness's incoherent term (MODEL.md §10)
            match &model.wheel_roughness {
                Some(w) => {
                    let gw = input.temporal_psd(w, f, speed_m_per_s);
                    (g1 + incoherent_gain(t1) * gw, g2 + incoherent_gain(t2) * gw)
                }
                None => (g1, g2),
            }
        })
        .collect();
    let mut ms = (0.0, 0.0);
    for i in 1..freqs.len() {
        let h = freqs[i] - freqs[i - 1];
        ms.0 += 0.5 * h * (g[i].0 + g[i - 1].0);
        ms.1 += 0.5 * h * (g[i].1 + g[i - 1].1);
    }
    Ok(ms)
}

/// `10·lg(ms1/ms2)/ΔX` = `20·lg(rms1/rms2)/ΔX`, dB/m, or an error naming the frequency.
pub(super) fn rate_from_ms(ms: (f64, f64), dx: f64, f_hz: f64) -> Result<f64> {
    if !(ms.0 > 0.0 && ms.1 > 0.0 && ms.0.is_finite() && ms.1.is_finite()) {
        return Err(Error::Numerical {
            what: "coupled decay rate",
            frequency_hz: f_hz,
            detail: format!("band mean squares at X1, X2 are {:e}, {:e} m²", ms.0, ms.1),
        });
    }
    let r = 10.0 * (ms.0 / ms.1).log10() / dx;
    if r.is_finite() {
        Ok(r)
    } else {
        Err(Error::Numerical {
            what: "coupled decay rate",
            frequency_hz: f_hz,
            detail: format!("result is {r}"),
        })
    }
}

/// The paper's eq. 9 decay rate from the coupled response, as its Fig. 7.
///
/// Vehicle centred at `model.vehicle_x()` (default `L/2`, the paper's setup); `X1` under the
/// leading wheelset (`coupled.wheel_x[0]`, largest `x`), `X2 = X1 + ΔX` ahead of the vehicle.
/// For each speed `V`: the band mean squares `∫G_u df` at `X1` and `X2` over `band_hz`
/// (trapezoid, step ≤ `df_hz`), `G_u = |H(ω; V)|²·G_r(f)` with the model's irregularity
/// (MODEL.md §4), then `r(V) = 20·lg(rms1/rms2)/ΔX` dB/m; `rms_db_per_m = √(mean r²)`.
/// One track–vehicle solve per frequency serves every speed (speed enters by phases and `G_r`).
pub fn coupled_decay(model: &Model, opts: &CoupledDecayOptions) -> Result<CoupledDecay> {
    let (coupled, dx) = coupled_setup(model, opts)?;
    let (lo, hi) = opts.band_hz;
    let freqs = uniform_grid(lo, hi, opts.df_hz, 1);
    let rows = transfer_rows(&coupled, &freqs)?;
    let mut per_speed = Vec::with_capacity(opts.speeds_kmh.len());
    for &v_kmh in &opts.speeds_kmh {
        let ms = band_mean_squares(model, &coupled, &freqs, &rows, v_kmh / 3.6)?;
        per_speed.push((v_kmh, rate_from_ms(ms, dx, 0.5 * (lo + hi))?));
    }
    let rms = (per_speed.iter().map(|(_, r)| r * r).sum::<f64>() / per_speed.len() as f64).sqrt();
    Ok(CoupledDecay {
        per_speed,
        rms_db_per_m: rms,
        dx_m: dx,
    })
}

/// The paper's eq. 9 per one-third-octave band at one speed `speed_kmh` (> 0): for each
/// nominal band centre in `opts.band_hz` ([`third_octave_bands`]), the band mean squares at
/// `X1`, `X2` over the band edges (trapezoid, step ≤ `opts.df_hz`, at least 8 steps) and
/// `r = 20·lg(rms1/rms2)/ΔX`. `opts.speeds_kmh` is not used. The limit column is the
/// EN ISO 3095 / TSI curve for context only: eq. 9 under a moving vehicle is not the
/// EN 15461 quantity.
pub fn coupled_decay_bands(
    model: &Model,
    opts: &CoupledDecayOptions,
    speed_kmh: f64,
) -> Result<Vec<BandDecay>> {
    if !(speed_kmh.is_finite() && speed_kmh > 0.0) {
        return Err(InvalidInput::new("speed_kmh", "must be finite and > 0", speed_kmh).into());
    }
    let (coupled, dx) = coupled_setup(model, opts)?;
    let bands = third_octave_bands(opts.band_hz.0, opts.band_hz.1);
    if bands.is_empty() {
        return Err(InvalidInput::new(
            "band_hz",
            "must contain at least one nominal one-third-octave centre",
            format!("({}, {})", opts.band_hz.0, opts.band_hz.1),
        )
        .into());
    }
    bands
        .into_iter()
        .map(|band| {
            let (lo, hi) = band_edges_hz(band);
            let freqs = uniform_grid(lo, hi, opts.df_hz, 8);
            let rows = transfer_rows(&coupled, &freqs)?;
            let ms = band_mean_squares(model, &coupled, &freqs, &rows, speed_kmh / 3.6)?;
            Ok(BandDecay {
                band_hz: band,
                decay_db_per_m: rate_from_ms(ms, dx, band)?,
                limit_db_per_m: tsi_vertical_limit_db_per_m(band),
            })
        })
        .collect()
}

/// The paper's eq. 9 decay rates of the model with `n` sleepers, as its Fig. 7: rms over
/// 40–80 km/h, the empty car (the model's first load case, AW0 by default).
pub fn eq9_decay(model: &Model, n: usize) -> Result<CoupledDecay> {
    let mut m = model.clone();
    m.layout.sleepers = n;
    let opts = CoupledDecayOptions {
        load: m
            .loads
            .0
            .first()
            .map(|l| l.name.clone())
            .unwrap_or_default(),
        ..CoupledDecayOptions::default()
    };
    coupled_decay(&m, &opts)
}
