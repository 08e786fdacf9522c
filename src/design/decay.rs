//! Track decay rates (MODEL.md §6, paper §6): how fast rail vibration dies away along the rail,
//! in dB/m.
//!
//! Two quantities, both from the exact track receptance of [`crate::physics::track`]:
//!
//! 1. **EN 15461 track decay rate** per one-third-octave band ([`en15461`],
//!    [`en15461_track`], [`en15461_track_at`], [`en15461_from_fn`]), Formula 1 of
//!    EN 15461:2008+A1:2010:
//!
//!    `DR = 4.343 / Σ_n |A(x_n)/A(x_0)|²·Δx_n`  dB/m,
//!
//!    with `A(x_n)` the band magnitude of the transfer function between the excitation at
//!    `x_0` and the response at `x_n`, and `Δx_n` the length of rail position `n` stands for
//!    ([`en15461_intervals`]). It is compared with the EN ISO 3095:2013 / TSI Noise minimum
//!    vertical decay-rate curve ([`tsi_vertical_limit_db_per_m`]).
//! 2. **The paper's eq. 9** from the coupled vehicle–track response ([`coupled_decay`],
//!    [`coupled_decay_bands`]): `r = 20·lg|u(X1)/u(X2)| / ΔX`, `X1` under the leading wheel,
//!    `X2 = X1 + ΔX` ahead of the vehicle, with band rms displacements as in the paper's Fig. 7.
//!
//! # What EN 15461 measures on a beam (read before comparing with `−8.686·Im k`)
//!
//! Formula 1 is exact for a purely exponential decay `A(x) = A(0)e^{−βx}` (it returns
//! `8.686·β`). On a beam the direct response `A(x_0)` also holds the **near-field** wave: on
//! an infinite beam on a Winkler foundation `α(x) ∝ i·e^{−ikx} + e^{−kx}`, so
//! `|A(0)|² = 2·|propagating wave at 0|²`. With `r = |Im k|/Re k`, the continuous form of
//! Formula 1 gives exactly
//!
//! `DR = −8.686·Im k / (½ + r/2 + r/(1 + r))`,
//!
//! which tends to **twice** the wave's decay `−8.686·Im k` for light damping (`r → 0`). This
//! module implements Formula 1 as the standard prints it; it does not correct for the near
//! field. `tests/decay.rs` checks both the discrete track against the Winkler closed form of
//! Formula 1 and the far-field wave decay against `−8.686·Im k`.
//!
//! # Sources
//!
//! - EN 15461:2008+A1:2010, clause 7 Formula 1 and Annex A (A.2 intervals), and Figure 2
//!   (measurement grid): read through the public transcription in the `jmrplens/phonometry`
//!   package (`environment/sources/track_decay.py`, "read from BS EN 15461:2008+A1:2010").
//!   The standard itself was not available here.
//! - EN ISO 3095:2013 Figure 3 (lower limits of the track decay rate): see
//!   [`TSI_VERTICAL_LIMIT_DB_PER_M`].
//! - Paper (Zou, Wen & Sun) §6, eq. 9 and Fig. 7; MODEL.md §6.
//!
//! No I/O; bad input is an [`InvalidInput`] naming the field; a non-finite result is an
//! [`Error::Numerical`] naming the frequency.

use std::f64::consts::PI;

use crate::error::{Error, InvalidInput, Result};
use crate::physics::coupled::{speed_transfer, Coupled};
use crate::physics::model::{Layout, Model};
use crate::physics::track::{par_frequencies, FactoredLanes, Track};
use crate::C64;

/// The constant of EN 15461 Formula 1, dB: `10·lg e = 4.3429…` rounded as the standard
/// prints it (half of `20·lg e = 8.686` because the sum is over squared magnitudes).
pub const EN15461_DB_CONSTANT: f64 = 4.343;

/// `20·lg e`, dB per neper of amplitude: a wave `e^{−βx}` decays at `8.686·β` dB/m.
pub const DB_PER_NEPER: f64 = 8.685_889_638_065_037;

/// Nominal one-third-octave centre frequencies, Hz, 100 Hz to 5 kHz (IEC 61260 / ISO 266
/// preferred numbers): the band range EN 15461 6.6 asks for at least.
pub const NOMINAL_THIRD_OCTAVE_HZ: [f64; 18] = [
    100.0, 125.0, 160.0, 200.0, 250.0, 315.0, 400.0, 500.0, 630.0, 800.0, 1000.0, 1250.0, 1600.0,
    2000.0, 2500.0, 3150.0, 4000.0, 5000.0,
];

/// EN 15461 Figure 2 (clause 6.7): the 29 excitation positions, in sleeper bays from the
/// response point at mid-span of bay 0 — quarter bays to 2.5, half bays to 4, whole bays to 8,
/// then 10, 12, 16, 20, 24, 30, 36, 42, 48, 54, 66. Transcribed from the `jmrplens/phonometry`
/// package (`TRACK_DECAY_EXCITATION_INDICES`); not checked against the standard's text.
/// 66 bays (≈ 40 m at 0.6 m) do not fit on the paper's 50 m rail from mid-span; use it with
/// [`en15461_track_at`] on a longer rail.
pub const EN15461_FIGURE2_BAYS: [f64; 29] = [
    0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0, 2.25, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0, 7.0, 8.0,
    10.0, 12.0, 16.0, 20.0, 24.0, 30.0, 36.0, 42.0, 48.0, 54.0, 66.0,
];

/// The minimum vertical track decay rate per one-third-octave band, dB/m, as
/// `(nominal band Hz, dB/m)`, 250 Hz to 5 kHz: EN ISO 3095:2013, 6.2 and Figure 3 (curve A,
/// vertical), the reference-track requirement for pass-by tests. The TSI Noise (Commission
/// Regulation (EU) No 1304/2014) sets its pass-by test-track conditions in Annex 6.2.2.3.1
/// with reference to EN ISO 3095:2013 (seen in its table of contents only; the TSI text
/// itself, and any table of its own, was not read here).
///
/// Source and verification status: the values are those of the table printed beside the
/// curves of ISO 3095:2013 Figure 3 as transcribed in the public `jmrplens/phonometry`
/// package (`REFERENCE_TRACK_DECAY_LIMITS_DB_PER_M["vertical"]` in
/// `environment/sources/rolling_stock_noise.py`, with a separate test oracle
/// `FIGURE_3_VERTICAL_DB_PER_M` read from the same page). **Unverified against the standard
/// or the Official Journal text**: only that one secondary transcription was found; no second
/// independent printing. The 800 Hz value 2.19 is the log-log interpolation between
/// 6 dB/m at 630 Hz and 0.8 dB/m at 1 kHz (`6·(0.8/6)^{1/2}`), consistent with a
/// piecewise-straight curve. Below 250 Hz Figure 3 sets no limit.
pub const TSI_VERTICAL_LIMIT_DB_PER_M: [(f64, f64); 14] = [
    (250.0, 2.00),
    (315.0, 2.00),
    (400.0, 6.00),
    (500.0, 6.00),
    (630.0, 6.00),
    (800.0, 2.19),
    (1000.0, 0.80),
    (1250.0, 0.80),
    (1600.0, 0.80),
    (2000.0, 0.80),
    (2500.0, 0.80),
    (3150.0, 0.80),
    (4000.0, 0.80),
    (5000.0, 0.80),
];

/// R10 preferred mantissas of the nominal one-third-octave centres (ISO 266).
const PREFERRED_MANTISSA: [f64; 10] = [1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0];

// ───────────────────────────── one-third-octave bands ─────────────────────────────

/// Band index `k` of a one-third-octave band given by its nominal (or exact) centre, Hz:
/// `k = round(10·lg(f/1000))`, so 1 kHz is 0, 100 Hz is −10, 5 kHz is 7. Non-positive or
/// non-finite input gives `None`.
pub fn band_index(centre_hz: f64) -> Option<i32> {
    if !(centre_hz.is_finite() && centre_hz > 0.0) {
        return None;
    }
    let k = (10.0 * (centre_hz / 1000.0).log10()).round();
    (k.abs() < 1000.0).then_some(k as i32)
}

/// Nominal centre frequency of band `k`, Hz (ISO 266 R10 series: …, 800, 1000, 1250, …).
pub fn nominal_centre_hz(k: i32) -> f64 {
    let decade = k.div_euclid(10);
    let m = PREFERRED_MANTISSA[k.rem_euclid(10) as usize];
    m * 10f64.powi(decade + 3)
}

/// Exact (base-ten) centre frequency of the band of a nominal centre, Hz:
/// `1000·10^{k/10}` (IEC 61260-1). `NaN` for a non-positive input.
pub fn exact_centre_hz(nominal_hz: f64) -> f64 {
    match band_index(nominal_hz) {
        Some(k) => 1000.0 * 10f64.powf(f64::from(k) / 10.0),
        None => f64::NAN,
    }
}

/// Band edges `(f_lo, f_hi)`, Hz: exact centre `·10^{∓1/20}`.
pub fn band_edges_hz(nominal_hz: f64) -> (f64, f64) {
    let c = exact_centre_hz(nominal_hz);
    let h = 10f64.powf(0.05);
    (c / h, c * h)
}

/// Nominal centres, Hz, of every one-third-octave band whose nominal centre lies in
/// `[min_hz, max_hz]` (relative slack 1e-9), ascending. Empty if none (or bad input).
pub fn third_octave_bands(min_hz: f64, max_hz: f64) -> Vec<f64> {
    let (Some(k0), Some(k1)) = (band_index(min_hz), band_index(max_hz)) else {
        return Vec::new();
    };
    (k0 - 1..=k1 + 1)
        .map(nominal_centre_hz)
        .filter(|&f| f >= min_hz * (1.0 - 1e-9) && f <= max_hz * (1.0 + 1e-9))
        .collect()
}

/// Frequency grid inside one band, as `(f Hz, weight)`, `n` points: log-spaced midpoints
/// `f_i = f_lo·(f_hi/f_lo)^{(i+½)/n}` and weights `w_i ∝ f_i` normalised to `Σw = 1`.
///
/// Why these weights: a measured band level is the sum of the narrow-band (uniform `Δf`)
/// spectrum lines in the band, i.e. `∫|A|² df` over the band. On a log-spaced grid
/// `df = f·d(ln f)`, so `Σ w_i|A(f_i)|²` is the midpoint rule for the band mean
/// `(1/(f_hi − f_lo))·∫|A|² df`. Any common factor cancels in EN 15461's ratios.
/// `n = 0` gives an empty grid.
pub fn band_grid(nominal_hz: f64, n: usize) -> Vec<(f64, f64)> {
    let (lo, hi) = band_edges_hz(nominal_hz);
    let ratio = hi / lo;
    let fs: Vec<f64> = (0..n)
        .map(|i| lo * ratio.powf((i as f64 + 0.5) / n as f64))
        .collect();
    let total: f64 = fs.iter().sum();
    fs.iter().map(|&f| (f, f / total)).collect()
}

// ───────────────────────────── EN 15461 formula ─────────────────────────────

/// The interval `Δx_n`, m, each response position stands for (EN 15461 Annex A.2): from
/// halfway to the previous position to halfway to the next; the direct position `x_0 = 0`
/// from 0 to halfway to `x_1` (`Δx_0 = x_1/2`); the last position symmetrical about itself
/// (`Δx_N = x_N − x_{N−1}`). On a uniform grid of step `h`: `h/2, h, h, …, h`.
///
/// `distances_m` are measured from the excitation point: finite, `distances_m[0] = 0`,
/// strictly increasing, at least two.
pub fn en15461_intervals(distances_m: &[f64]) -> Result<Vec<f64>> {
    check_distances(distances_m)?;
    let n = distances_m.len();
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        let lower = if i == 0 {
            0.0
        } else {
            0.5 * (distances_m[i] + distances_m[i - 1])
        };
        let upper = if i + 1 < n {
            0.5 * (distances_m[i] + distances_m[i + 1])
        } else {
            distances_m[i] + 0.5 * (distances_m[i] - distances_m[i - 1])
        };
        out.push(upper - lower);
    }
    Ok(out)
}

/// EN 15461 Formula 1, dB/m: `4.343 / Σ_n ratios_sq[n]·Δx_n`, with
/// `ratios_sq[n] = |A(x_n)/A(x_0)|²` (so `ratios_sq[0]` is normally 1) and `Δx_n` from
/// [`en15461_intervals`] of `distances_m` (m from the excitation).
pub fn en15461_formula(ratios_sq: &[f64], distances_m: &[f64]) -> Result<f64> {
    let dx = en15461_intervals(distances_m)?;
    if ratios_sq.len() != dx.len() {
        return Err(InvalidInput::new(
            "ratios_sq",
            format!("must hold one value per position ({})", dx.len()),
            ratios_sq.len(),
        )
        .into());
    }
    for (i, &r) in ratios_sq.iter().enumerate() {
        if !(r.is_finite() && r >= 0.0) {
            return Err(
                InvalidInput::new(format!("ratios_sq[{i}]"), "must be finite and >= 0", r).into(),
            );
        }
    }
    let sum: f64 = ratios_sq.iter().zip(&dx).map(|(r, d)| r * d).sum();
    if !(sum > 0.0) {
        return Err(InvalidInput::new("ratios_sq", "must not all be zero", sum).into());
    }
    Ok(EN15461_DB_CONSTANT / sum)
}

/// EN 15461 Formula 2, dB/m: the lowest rate a grid reaching `x_max` m can measure,
/// `4.343/x_max`. Clause 7 calls a band whose rate is below twice this unsuitable (its value
/// is then only an upper bound).
pub fn en15461_floor_db_per_m(x_max_m: f64) -> f64 {
    EN15461_DB_CONSTANT / x_max_m
}

fn check_distances(d: &[f64]) -> Result<()> {
    if d.len() < 2 {
        return Err(InvalidInput::new(
            "distances_m",
            "needs the direct position and at least one more",
            d.len(),
        )
        .into());
    }
    if !(d[0].abs() <= 0.0) {
        return Err(InvalidInput::new("distances_m[0]", "must be 0 (the excitation)", d[0]).into());
    }
    for i in 1..d.len() {
        if !(d[i].is_finite() && d[i] > d[i - 1]) {
            return Err(InvalidInput::new(
                format!("distances_m[{i}]"),
                format!("must be finite and greater than distances_m[{}]", i - 1),
                d[i],
            )
            .into());
        }
    }
    Ok(())
}

// ───────────────────────────── EN 15461 on a track ─────────────────────────────

/// Options of the EN 15461 track decay rate.
#[derive(Debug, Clone, PartialEq)]
pub struct En15461Options {
    /// Number of response positions including the direct one, ≥ 2. Default 29 (as many as
    /// EN 15461 Figure 2 has; here at uniform multiples of the spacing, see [`en15461`]).
    pub positions: usize,
    /// Frequencies per band for the band average of `|α|²` ([`band_grid`]), 1..=10000.
    /// Default 24.
    pub freqs_per_band: usize,
    /// Lowest nominal band centre, Hz, > 0. Default 100 (EN 15461 6.6).
    pub band_min_hz: f64,
    /// Highest nominal band centre, Hz, ≥ `band_min_hz`. Default 5000 (EN 15461 6.6).
    pub band_max_hz: f64,
    /// Run [`en15461`] on a longer (or shorter) rail of the same spacing and support:
    /// `N' = round(L'/a)` sleepers, rail length `N'·a`, m, > 0. Default `None`: the model's
    /// rail (50 m in the paper). Only [`en15461`] reads it; the track-level functions, which
    /// are given their track, reject `Some`.
    pub rail_length_m: Option<f64>,
}

impl Default for En15461Options {
    fn default() -> Self {
        Self {
            positions: 29,
            freqs_per_band: 24,
            band_min_hz: 100.0,
            band_max_hz: 5000.0,
            rail_length_m: None,
        }
    }
}

impl En15461Options {
    /// Check every rule; the error names the field and the value given.
    pub fn validate(&self) -> std::result::Result<(), InvalidInput> {
        if !(2..=100_000).contains(&self.positions) {
            return Err(InvalidInput::new(
                "positions",
                "must be in 2..=100000",
                self.positions,
            ));
        }
        if !(1..=10_000).contains(&self.freqs_per_band) {
            return Err(InvalidInput::new(
                "freqs_per_band",
                "must be in 1..=10000",
                self.freqs_per_band,
            ));
        }
        if !(self.band_min_hz.is_finite() && self.band_min_hz > 0.0) {
            return Err(InvalidInput::new(
                "band_min_hz",
                "must be finite and > 0",
                self.band_min_hz,
            ));
        }
        if !(self.band_max_hz.is_finite() && self.band_max_hz >= self.band_min_hz) {
            return Err(InvalidInput::new(
                "band_max_hz",
                format!("must be finite and >= band_min_hz ({})", self.band_min_hz),
                self.band_max_hz,
            ));
        }
        if self.band_max_hz > 1e6 {
            return Err(InvalidInput::new(
                "band_max_hz",
                "must be at most 1e6",
                self.band_max_hz,
            ));
        }
        if self.bands().is_empty() {
            return Err(InvalidInput::new(
                "band_max_hz",
                format!(
                    "must leave at least one nominal one-third-octave centre in [band_min_hz, band_max_hz] (band_min_hz = {})",
                    self.band_min_hz
                ),
                self.band_max_hz,
            ));
        }
        if let Some(l) = self.rail_length_m {
            if !(l.is_finite() && l > 0.0) {
                return Err(InvalidInput::new(
                    "rail_length_m",
                    "must be finite and > 0",
                    l,
                ));
            }
        }
        Ok(())
    }

    /// The nominal band centres, Hz, this run covers.
    pub fn bands(&self) -> Vec<f64> {
        third_octave_bands(self.band_min_hz, self.band_max_hz)
    }
}

/// One band of a decay-rate spectrum.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandDecay {
    /// Nominal one-third-octave centre, Hz.
    pub band_hz: f64,
    /// Decay rate, dB/m.
    pub decay_db_per_m: f64,
    /// EN ISO 3095 / TSI minimum vertical decay rate of the band, dB/m
    /// ([`tsi_vertical_limit_db_per_m`]); `NaN` where the curve sets no limit (below 250 Hz,
    /// above 5 kHz).
    pub limit_db_per_m: f64,
}

/// The EN ISO 3095:2013 / TSI Noise minimum vertical track decay rate of a band, dB/m
/// ([`TSI_VERTICAL_LIMIT_DB_PER_M`], source and verification status there). `band_hz` is the
/// nominal or exact centre; it is matched by band index. `NaN` for bands the curve does not
/// cover (below 250 Hz, above 5 kHz) and for non-positive input.
pub fn tsi_vertical_limit_db_per_m(band_hz: f64) -> f64 {
    let Some(k) = band_index(band_hz) else {
        return f64::NAN;
    };
    TSI_VERTICAL_LIMIT_DB_PER_M
        .iter()
        .find(|(f, _)| band_index(*f) == Some(k))
        .map_or(f64::NAN, |&(_, v)| v)
}

/// The excitation point [`en15461`] uses on a layout, m: the mid-span point `i0·a`
/// (`a = L/N`; mid-span of the bay between sleepers `i0` and `i0 + 1` with sleepers at
/// `(i − ½)a`) with `i0 = round(N/2 − (P − 1)/2)`, so that the `P` positions `x0 + n·a`,
/// `n = 0..P`, straddle the rail's middle `L/2` (centred within `a/2`). Every position is
/// mid-span, the farthest at `(i0 + P − 1)·a ≤ L − a`. Error naming `positions` if they do
/// not fit (`P ≤ N − 1` is needed).
pub fn en15461_x0(layout: &Layout, positions: usize) -> Result<f64> {
    let n = layout.sleepers;
    let a = layout.spacing();
    let p = positions;
    if p < 1 || p + 1 > n {
        return Err(InvalidInput::new(
            "positions",
            format!(
                "must fit on the rail: {p} positions at multiples of the spacing {a} m need at most N − 1 = {} mid-span points ({} m rail)",
                n.saturating_sub(1),
                layout.length_m
            ),
            p,
        )
        .into());
    }
    let i0 = ((n as f64) / 2.0 - (p as f64 - 1.0) / 2.0).round();
    let i0 = i0.clamp(1.0, (n - p) as f64);
    Ok(i0 * a)
}

/// EN 15461 track decay rate of the model's track, per one-third-octave band.
///
/// Set-up (documented choices):
/// - Excitation (unit vertical force) at the mid-span point `x_0` of [`en15461_x0`];
///   response positions `x_n = x_0 + n·a`, `n = 0..positions` (default 29), all mid-span, at
///   multiples of the spacing as MODEL.md §6 says. This is **not** EN 15461 Figure 2's
///   graded grid (quarter bays near `x_0`, out to 66 bays): that grid does not fit on the
///   paper's 50 m rail; use [`en15461_track_at`] with [`EN15461_FIGURE2_BAYS`] on a longer
///   rail for it.
/// - In a measurement the accelerometer sits at `x_0` and the hammer moves; by reciprocity
///   `α(x_0, x_n) = α(x_n, x_0)`, so one solve from `x_0` serves all positions.
/// - `Δx_n` per EN 15461 A.2 ([`en15461_intervals`]): `a/2` for `x_0`, `a` for every other
///   position including the last.
/// - `|A(x_n)|²` per band is the band mean of `|α(x_n, x_0; f)|²` over [`band_grid`]
///   (`freqs_per_band` points): EN 15461 works with one-third-octave band levels of the
///   transfer function (energy summed over the band), and a single frequency would put the
///   rate at the mercy of the finite rail's modal peaks.
/// - The model's rail is finite (50 m, simply supported): the positions straddle its middle
///   so that both ends are as far as possible. `opts.rail_length_m = Some(L')` rebuilds the
///   layout with `N' = round(L'/a)` sleepers at the same spacing (rail `N'·a` long) so that
///   end reflections matter less; all other parameters are the model's.
pub fn en15461(model: &Model, opts: &En15461Options) -> Result<Vec<BandDecay>> {
    model.validate()?;
    opts.validate()?;
    let a = model.layout.spacing();
    let mut m = model.clone();
    if let Some(l) = opts.rail_length_m {
        if let Some(xs) = &model.layout.positions_m {
            // a longer rail is a new regular layout: the explicit positions would be lost
            return Err(InvalidInput::new(
                "rail_length_m",
                format!(
                    "cannot be combined with layout.positions_m ({} explicit sleepers on the \
                     {} m rail): a rebuilt rail would drop them; give the positions over the \
                     length wanted instead",
                    xs.len(),
                    model.layout.length_m
                ),
                l,
            )
            .into());
        }
        let n = (l / a).round();
        if !(2.0..=100_000.0).contains(&n) {
            return Err(InvalidInput::new(
                "rail_length_m",
                format!("must give 2..=100000 sleepers at the spacing {a} m"),
                l,
            )
            .into());
        }
        let n = n as usize;
        m.layout = Layout::new(n as f64 * a, n);
    }
    let x0 = en15461_x0(&m.layout, opts.positions).map_err(|e| match (e, opts.rail_length_m) {
        (Error::Invalid(i), Some(l)) => Error::Invalid(InvalidInput::new(
            "rail_length_m",
            format!("is too short for the positions: {}", i.rule),
            l,
        )),
        (e, _) => e,
    })?;
    let track = Track::from_model(&m);
    let sub = En15461Options {
        rail_length_m: None,
        ..opts.clone()
    };
    en15461_track(&track, m.layout.spacing(), x0, &sub)
}

/// EN 15461 on any track: excitation at `x0_m`, response positions `x0_m + n·step_m`,
/// `n = 0..opts.positions` (`step_m` > 0 is "the spacing" EN 15461 counts positions in; for a
/// close-support test it can be any chosen `Δx`). All positions must lie inside the rail.
/// `opts.rail_length_m` must be `None` (the track is given).
pub fn en15461_track(
    track: &Track,
    step_m: f64,
    x0_m: f64,
    opts: &En15461Options,
) -> Result<Vec<BandDecay>> {
    opts.validate()?;
    if !(step_m.is_finite() && step_m > 0.0) {
        return Err(InvalidInput::new("spacing_m", "must be finite and > 0", step_m).into());
    }
    let d: Vec<f64> = (0..opts.positions).map(|n| n as f64 * step_m).collect();
    en15461_track_at(track, x0_m, &d, opts)
}

/// EN 15461 on any track with any grid: excitation at `x0_m`, responses at
/// `x0_m + distances_m[n]` (m; `distances_m[0] = 0`, strictly increasing). `opts.positions`
/// is not used (the grid is given); `opts.rail_length_m` must be `None`. For the standard's
/// own grid pass `EN15461_FIGURE2_BAYS` times the spacing.
pub fn en15461_track_at(
    track: &Track,
    x0_m: f64,
    distances_m: &[f64],
    opts: &En15461Options,
) -> Result<Vec<BandDecay>> {
    check_distances(distances_m)?;
    let l = track.length_m;
    if !(x0_m.is_finite() && x0_m > 0.0 && x0_m < l) {
        return Err(InvalidInput::new(
            "x0_m",
            format!("must lie inside the rail (0, {l}) m"),
            x0_m,
        )
        .into());
    }
    let points: Vec<f64> = distances_m.iter().map(|d| x0_m + d).collect();
    if let Some(&last) = points.last() {
        if !(last < l) {
            return Err(InvalidInput::new(
                "positions",
                format!(
                    "must fit on the rail: the last response point x0_m + {} m = {last} m must lie inside (0, {l}) m",
                    distances_m[distances_m.len() - 1]
                ),
                points.len(),
            )
            .into());
        }
    }
    let plan = track.plan(&points)?;
    let targets: Vec<usize> = (0..points.len()).collect();
    // every band frequency's |α|² first, in parallel and in order (independent solves: the
    // same numbers on any number of threads), then the engine in its own order
    let freqs: Vec<f64> = opts
        .bands()
        .into_iter()
        .flat_map(|b| band_grid(b, opts.freqs_per_band))
        .map(|(f, _)| f)
        .collect();
    let a2 = par_frequencies(&freqs, |chunk| {
        // in lane groups (the bits of one frequency at a time)
        let mut fact = FactoredLanes::empty(&plan);
        let mut out = Vec::with_capacity(chunk.len());
        fact.for_each_receptances(chunk, &[0], &targets, |rows| {
            out.push(rows[0].iter().map(|z| z.norm_sqr()).collect::<Vec<f64>>())
        })?;
        Ok(out)
    })?;
    let mut next = a2.into_iter();
    en15461_from_fn(distances_m, opts, |_, out| {
        if let Some(v) = next.next() {
            out.copy_from_slice(&v);
        }
        Ok(())
    })
}

/// EN 15461 on a patterned track (issue 14): the decay rate per band averaged over `cell_bays`
/// excitation points, one at the middle of each bay of one cell.
///
/// Set-up: the bay midpoints `m_j = (x_j + x_{j+1})/2` of the track's sleepers (sorted);
/// excitation `k = 0..K` at `m_{j₀+k}`, responses at the following midpoints
/// `m_{j₀+k+n}`, `n = 0..opts.positions` (so "multiples of the spacing" become whole bays of
/// the pattern, all mid-span), distances `m_{j₀+k+n} − m_{j₀+k}` and EN 15461 A.2 intervals
/// ([`en15461_track_at`]); `j₀ = round(N/2 − (P − 1)/2 − (K − 1)/2) − 1`, clamped so that every
/// point fits, centres the `K + P − 1` midpoints on the rail's middle. The `K` decay rates
/// (dB/m) of a band are averaged arithmetically: a cell pattern's decay depends on where in the
/// cell the hammer strikes, and one cell covers every place once. With `K = 1` on the regular
/// layout this is [`en15461`]'s set-up (the same `x₀` and grid). Errors name `positions` when
/// the points do not fit (`P + K ≤ N` is needed) and `cell_bays` when it is 0.
pub fn en15461_pattern(
    track: &Track,
    cell_bays: usize,
    opts: &En15461Options,
) -> Result<Vec<BandDecay>> {
    opts.validate()?;
    let mut xs = track.sleepers.clone();
    xs.sort_by(f64::total_cmp);
    let n = xs.len();
    let (p, k) = (opts.positions, cell_bays);
    if k == 0 {
        return Err(InvalidInput::new("cell_bays", "must be at least 1", k).into());
    }
    if p + k > n {
        return Err(InvalidInput::new(
            "positions",
            format!(
                "must fit on the rail: {p} response bays after each of {k} excitation bays need                  P + K <= N = {n} sleepers"
            ),
            p,
        )
        .into());
    }
    let mids: Vec<f64> = xs.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
    let i0 = ((n as f64) / 2.0 - (p as f64 - 1.0) / 2.0 - (k as f64 - 1.0) / 2.0).round();
    let j0 = (i0 - 1.0).clamp(0.0, (n - p - k) as f64) as usize;
    let mut sum: Vec<BandDecay> = Vec::new();
    for e in 0..k {
        let x0 = mids[j0 + e];
        let d: Vec<f64> = (0..p).map(|q| mids[j0 + e + q] - x0).collect();
        let bands = en15461_track_at(track, x0, &d, opts)?;
        if sum.is_empty() {
            sum = bands;
        } else {
            for (s, b) in sum.iter_mut().zip(&bands) {
                s.decay_db_per_m += b.decay_db_per_m;
            }
        }
    }
    for s in &mut sum {
        s.decay_db_per_m /= k as f64;
    }
    Ok(sum)
}

/// The EN 15461 engine for any response: `response_sq(ω, out)` writes `|A(x_n; ω)|²` (any
/// unit, only ratios matter) for every position of `distances_m` (m from the excitation) at
/// angular frequency `ω` rad/s. Per band of `opts` it averages over [`band_grid`] and applies
/// [`en15461_formula`]. `opts.positions` is not used; `opts.rail_length_m` must be `None`.
pub fn en15461_from_fn<F>(
    distances_m: &[f64],
    opts: &En15461Options,
    mut response_sq: F,
) -> Result<Vec<BandDecay>>
where
    F: FnMut(f64, &mut [f64]) -> Result<()>,
{
    opts.validate()?;
    if let Some(l) = opts.rail_length_m {
        return Err(InvalidInput::new(
            "rail_length_m",
            "must be None here: only en15461 builds its own rail; this function is given its track",
            l,
        )
        .into());
    }
    check_distances(distances_m)?;
    let np = distances_m.len();
    let mut a2 = vec![0.0; np];
    let mut mean = vec![0.0; np];
    let mut out = Vec::new();
    for band in opts.bands() {
        mean.iter_mut().for_each(|v| *v = 0.0);
        for (f, w) in band_grid(band, opts.freqs_per_band) {
            response_sq(2.0 * PI * f, &mut a2)?;
            for (i, (m, v)) in mean.iter_mut().zip(&a2).enumerate() {
                if !(v.is_finite() && *v >= 0.0) {
                    return Err(Error::Numerical {
                        what: "EN 15461 response",
                        frequency_hz: f,
                        detail: format!("|A(x_{i})|² is {v}"),
                    });
                }
                *m += w * v;
            }
        }
        if !(mean[0] > 0.0) {
            return Err(Error::Numerical {
                what: "EN 15461 decay rate",
                frequency_hz: band,
                detail: "the direct response A(x_0) vanishes in the band".into(),
            });
        }
        let ratios: Vec<f64> = mean.iter().map(|v| v / mean[0]).collect();
        let dr = en15461_formula(&ratios, distances_m)?;
        if !dr.is_finite() {
            return Err(Error::Numerical {
                what: "EN 15461 decay rate",
                frequency_hz: band,
                detail: format!("result is {dr}"),
            });
        }
        out.push(BandDecay {
            band_hz: band,
            decay_db_per_m: dr,
            limit_db_per_m: tsi_vertical_limit_db_per_m(band),
        });
    }
    Ok(out)
}

// ───────────────────────────── paper eq. 9, coupled ─────────────────────────────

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
fn coupled_setup(model: &Model, opts: &CoupledDecayOptions) -> Result<(Coupled, f64)> {
    model.validate()?;
    opts.validate()?;
    let load = model.load(&opts.load)?.clone();
    let (x_v, x1, x2, dx) = eq9_points(model, opts.dx_m)?;
    let _ = x2;
    let coupled = Coupled::new(model, x_v, &[x1, x2], std::slice::from_ref(&load))?;
    Ok((coupled, dx))
}

/// Uniform grid over `[lo, hi]` with step ≤ `df` and at least `min_steps` steps.
fn uniform_grid(lo: f64, hi: f64, df: f64, min_steps: usize) -> Vec<f64> {
    let n = (((hi - lo) / df) - 1e-9).ceil().max(min_steps as f64) as usize;
    let h = (hi - lo) / n as f64;
    (0..=n).map(|i| lo + h * i as f64).collect()
}

/// Transfer rows `(t(X1), t(X2))` at each frequency of `freqs`.
fn transfer_rows(coupled: &Coupled, freqs: &[f64]) -> Result<Vec<([C64; 4], [C64; 4])>> {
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
fn band_mean_squares(
    model: &Model,
    coupled: &Coupled,
    freqs: &[f64],
    rows: &[([C64; 4], [C64; 4])],
    speed_m_per_s: f64,
) -> Result<(f64, f64)> {
    let g: Vec<(f64, f64)> = freqs
        .iter()
        .zip(rows)
        .map(|(&f, (t1, t2))| {
            let omega = 2.0 * PI * f;
            let gr = model.irregularity.temporal_psd(f, speed_m_per_s);
            let h1 = speed_transfer(t1, omega, speed_m_per_s, &coupled.wheel_x);
            let h2 = speed_transfer(t2, omega, speed_m_per_s, &coupled.wheel_x);
            (h1.norm_sqr() * gr, h2.norm_sqr() * gr)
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
fn rate_from_ms(ms: (f64, f64), dx: f64, f_hz: f64) -> Result<f64> {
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

// ───────────────────────────── CSV ─────────────────────────────

/// The CSV header of [`decay_csv`] (a contract read by outside scripts).
pub const DECAY_CSV_HEADER: &str = "band_hz,decay_db_per_m,limit_db_per_m";

/// Render band decay rates as CSV: header [`DECAY_CSV_HEADER`], one row per band,
/// `band_hz` with `{}`, the rates with `{:.6}`; a non-finite value (a band the limit curve
/// does not cover) is an empty field. Every line ends in `\n`. Pure and deterministic.
pub fn decay_csv(bands: &[BandDecay]) -> String {
    let num = |x: f64| {
        if x.is_finite() {
            format!("{x:.6}")
        } else {
            String::new()
        }
    };
    let mut s = String::with_capacity(40 * (bands.len() + 1));
    s.push_str(DECAY_CSV_HEADER);
    s.push('\n');
    for b in bands {
        let band = if b.band_hz.is_finite() {
            format!("{}", b.band_hz)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "{band},{},{}\n",
            num(b.decay_db_per_m),
            num(b.limit_db_per_m)
        ));
    }
    s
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_helpers() {
        let got: Vec<f64> = third_octave_bands(100.0, 5000.0);
        assert_eq!(got.len(), NOMINAL_THIRD_OCTAVE_HZ.len());
        for (g, w) in got.iter().zip(NOMINAL_THIRD_OCTAVE_HZ) {
            assert!((g - w).abs() < 1e-9 * w, "{g} vs {w}");
        }
        // exact centre of 5 kHz: 1000·10^0.7 = 5011.87 Hz
        assert!((exact_centre_hz(5000.0) - 5011.872336272722).abs() < 1e-9);
        let (lo, hi) = band_edges_hz(1000.0);
        assert!((lo - 891.2509381337456).abs() < 1e-9 && (hi - 1122.018454301963).abs() < 1e-9);
        let g = band_grid(1000.0, 24);
        let wsum: f64 = g.iter().map(|p| p.1).sum();
        assert!((wsum - 1.0).abs() < 1e-12);
        assert!(g.iter().all(|p| p.0 > lo && p.0 < hi));
    }

    #[test]
    fn intervals_follow_annex_a2() {
        let d = en15461_intervals(&[0.0, 1.0, 2.0, 4.0]).unwrap();
        // 0→0.5, 0.5→1.5, 1.5→3, 3→5
        let want = [0.5, 1.0, 1.5, 2.0];
        for (g, w) in d.iter().zip(want) {
            assert!((g - w).abs() < 1e-15);
        }
    }

    #[test]
    fn limit_lookup() {
        assert!((tsi_vertical_limit_db_per_m(500.0) - 6.0).abs() < 1e-12);
        assert!((tsi_vertical_limit_db_per_m(exact_centre_hz(800.0)) - 2.19).abs() < 1e-12);
        assert!(tsi_vertical_limit_db_per_m(200.0).is_nan());
        assert!(tsi_vertical_limit_db_per_m(-1.0).is_nan());
    }
}
