//! Track and wheel–rail irregularity spectra (MODEL.md §4).
//!
//! # Conventions (fixed by MODEL.md §4; every spectrum here follows them)
//!
//! - The canonical quantity is the **one-sided spatial PSD** `S_n(n)` in m²/(cycle/m) of the
//!   rail-top irregularity, a function of the spatial frequency `n` in cycle/m (`n = 1/λ`,
//!   `λ` the wavelength in m). Its integral over a band of `n` is the mean square (m²) of the
//!   irregularity in that band.
//! - A source that gives `S_Ω(Ω)` per rad/m (`Ω = 2πn`) converts as `S_n(n) = 2π·S_Ω(2πn)`,
//!   which keeps the mean square of corresponding bands: `∫S_Ω dΩ = ∫S_n dn`.
//! - A source that gives a two-sided PSD converts to one-sided by doubling. None of the
//!   built-in spectra is read as two-sided (see [`Spectrum::German`] for the one contested case).
//! - The temporal input PSD at speed `V` (m/s) is `G_r(f) = S_n(f/V)/V` in m²/Hz
//!   ([`Spectrum::temporal_psd`]).
//! - `S_n` is only defined for `n > 0`: [`Spectrum::spatial_psd`] returns 0 for `n ≤ 0` (and
//!   NaN for NaN).
//!
//! # Outside a source's stated validity range
//!
//! The closed-form spectra (Sato, FRA, German, TB/T 3352) are **extrapolated analytically**:
//! the source formula (for TB/T 3352 its first and last power-law segment) is evaluated as is.
//! This matters in this project: at metro speeds the 500–2000 Hz objective band maps to
//! `n = f/V` of tens to hundreds of cycle/m, far shorter than the wavelengths the FRA, German
//! and TB/T track-geometry spectra were fitted to. Tabulated spectra (one-third-octave levels,
//! user tables) are **zero outside their range**.
//!
//! # Sources and what was verified
//!
//! The per-spectrum doc comments give each source, the form it is given in, its range and
//! the conversion. The verification trail is summarised in `tests/data/spectra/SOURCES.md`.
//! In short: the FRA, German and TB/T 3352 coefficients and the EN ISO 3095 limit levels were
//! cross-checked against independent public transcriptions (not against the paid standard
//! texts themselves); the Sato value `A = 4.15e-8` is the project's convention (MODEL.md §4)
//! and could not be checked against Sato (1977).
#![warn(missing_docs)]

use std::f64::consts::PI;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::numerics::bands::{third_octave_edges, Edges};

mod table_csv;
pub use table_csv::parse_table_csv;
pub mod wheel;

const TWO_PI: f64 = 2.0 * PI;
const CM2_TO_M2: f64 = 1e-4;
const MM2_TO_M2: f64 = 1e-6;

/// Project default Sato coefficient `A`, m²·(rad/m)² (MODEL.md §4: short-wave wheel–rail
/// roughness, the default input of every study).
pub const SATO_DEFAULT_A: f64 = 4.15e-8;

/// FRA constant `k` of the vertical-profile formula (dimensionless), see [`Spectrum::Fra`].
pub const FRA_K: f64 = 0.25;
/// FRA cut-off `Ω_c`, rad/m, see [`Spectrum::Fra`].
pub const FRA_OMEGA_C_RAD_PER_M: f64 = 0.8245;
/// FRA roughness coefficient `A_v` of classes 1..=6 (index 0 is class 1), cm²·rad/m.
/// Class 1 is the roughest track, class 6 the smoothest.
pub const FRA_AV_CM2_RAD_PER_M: [f64; 6] = [1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339];
/// Wavelength range, m, over which the FRA spectra are stated valid (5 ft to 1000 ft).
pub const FRA_VALID_WAVELENGTH_M: (f64, f64) = (1.524, 304.8);

/// German spectrum cut-off `Ω_c`, rad/m, see [`Spectrum::German`].
pub const GERMAN_OMEGA_C_RAD_PER_M: f64 = 0.8246;
/// German spectrum cut-off `Ω_r`, rad/m, see [`Spectrum::German`].
pub const GERMAN_OMEGA_R_RAD_PER_M: f64 = 0.0206;
/// German low-disturbance vertical coefficient `A_v`, m²·rad/m.
pub const GERMAN_AV_LOW_M2_RAD_PER_M: f64 = 4.032e-7;
/// German high-disturbance vertical coefficient `A_v`, m²·rad/m.
pub const GERMAN_AV_HIGH_M2_RAD_PER_M: f64 = 1.080e-6;

/// TB/T 3352-2014 vertical-profile breakpoints between the four power-law segments, 1/m.
pub const TBT3352_BREAKPOINTS_PER_M: [f64; 3] = [0.0187, 0.0474, 0.1533];
/// TB/T 3352-2014 vertical-profile segments `(A, k)` of `S(f) = A/f^k`, `S` in mm²/(1/m),
/// `f` in 1/m, from the longest-wavelength segment to the shortest.
pub const TBT3352_VERTICAL: [(f64, f64); 4] = [
    (1.0544e-5, 3.3891),
    (3.5588e-3, 1.9271),
    (1.9784e-2, 1.3643),
    (3.9488e-4, 3.4516),
];
/// Spatial-frequency range, 1/m, of the TB/T 3352-2014 fit (wavelengths 2 m to 200 m).
pub const TBT3352_VALID_PER_M: (f64, f64) = (0.005, 0.5);

/// Reference roughness of the one-third-octave levels, m (1 µm; EN ISO 3095, EN 15610).
pub const ROUGHNESS_REFERENCE_M: f64 = 1e-6;

const fn band(wavelength_m: f64, level_db: f64) -> ThirdOctaveBand {
    ThirdOctaveBand {
        wavelength_m,
        level_db,
    }
}

/// The EN ISO 3095:2013 limit spectrum of acoustic rail roughness (the reference-track
/// requirement of ISO 3095:2013, 6.2.5 and Figure 2), one-third-octave band levels in dB re
/// 1 µm against nominal wavelength, from 40 cm down to 0.315 cm.
///
/// Source and verification: the 22 (wavelength, level) pairs are those printed beside the
/// points of ISO 3095:2013 Figure 2, and identically as the "2007 TSI limit" listing of
/// EN 15610:2009 Annex B.9.2, as transcribed from both standards (two independent printings
/// of one curve) in the test oracles of the public `jmrplens/phonometry` package. The standard
/// texts themselves were not available here. The Figure 2 axis labels the 3.15, 1.25, 0.63
/// and 0.315 cm bands as 3.2, 1.3, 0.6 and 0.3; the nominal values are used here.
pub const ISO_3095_LIMIT: [ThirdOctaveBand; 22] = [
    band(0.4, 17.1),
    band(0.315, 15.0),
    band(0.25, 13.0),
    band(0.2, 11.0),
    band(0.16, 9.0),
    band(0.125, 7.0),
    band(0.1, 4.9),
    band(0.08, 2.9),
    band(0.063, 0.9),
    band(0.05, -1.1),
    band(0.04, -3.2),
    band(0.0315, -5.0),
    band(0.025, -5.6),
    band(0.02, -6.2),
    band(0.016, -6.8),
    band(0.0125, -7.4),
    band(0.01, -8.0),
    band(0.008, -8.6),
    band(0.0063, -9.2),
    band(0.005, -9.8),
    band(0.004, -10.4),
    band(0.00315, -11.0),
];

fn default_sato_a() -> f64 {
    SATO_DEFAULT_A
}

/// An irregularity spectrum, as given in a study file (`[irregularity]` table, tagged by
/// `kind`). Evaluate it with [`Spectrum::spatial_psd`] (m²/(cycle/m)) or
/// [`Spectrum::temporal_psd`] (m²/Hz); check it with [`Spectrum::validate`].
///
/// Serialised form: internally tagged by `kind` in snake_case (`sato`, `fra`, `german`,
/// `tb_t3352`, `third_octave`, `iso3095_limit`, `table`, `sum`); unknown fields are rejected
/// for every variant, including the field-less ones. `tbt3352` and `iso_3095_limit` are
/// accepted as aliases when reading. Serialising then deserialising gives back an equal value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(
    tag = "kind",
    rename_all = "snake_case",
    deny_unknown_fields,
    from = "SpectrumRepr"
)]
pub enum Spectrum {
    /// Sato wheel–rail combined roughness, `S_Ω(Ω) = A/Ω³`.
    ///
    /// - Source: Y. Sato, "Study on high-frequency vibrations in track operated with
    ///   high-speed trains", Quarterly Report of RTRI 18(3), 1977, as used for the short-wave
    ///   wheel–rail excitation in W. Zhai's vehicle–track coupled dynamics. The value
    ///   `A = 4.15e-8` is the project default (MODEL.md §4). **Not verified**: neither the
    ///   original paper nor Zhai's text could be consulted here, and no public transcription
    ///   of the value was found.
    /// - Source form: per rad/m, `Ω` in rad/m, `S_Ω` in m²/(rad/m), `A` in m²·(rad/m)²; read
    ///   as one-sided.
    /// - Valid range: a short-wave (wheel–rail contact) roughness model; the range stated by
    ///   the source could not be verified. The power law is used at every `n > 0`.
    /// - Conversion: `S_n(n) = 2π·A/(2πn)³ = A/(4π²·n³)`.
    Sato {
        /// Roughness coefficient `A`, m²·(rad/m)², finite and > 0. Default when omitted in a
        /// study file: [`SATO_DEFAULT_A`] = 4.15e-8.
        a: f64,
    },
    /// US FRA vertical profile (track classes 1..=6),
    /// `S_v(Ω) = k·A_v·Ω_c² / (Ω²·(Ω² + Ω_c²))`, `k = 0.25`, `Ω_c = 0.8245` rad/m,
    /// `A_v` = 1.2107, 1.0181, 0.6816, 0.5376, 0.2095, 0.0339 cm²·rad/m for classes 1..6.
    ///
    /// - Source: the US FRA track-geometry spectra (FRA reports; commonly cited via
    ///   V. K. Garg & R. V. Dukkipati, *Dynamics of Railway Vehicle Systems*, 1984, and
    ///   A. R. B. Berawi's FEUP doctoral thesis, neither consulted here). Verified against
    ///   two independent public transcriptions: the "FRA version 2" profile of D. Cantero's
    ///   TTB-2D (`DanielCanteroNTNU/TTB-2D`, citing Berawi; same form, `k`, `Ω_c`, all six
    ///   `A_v` in cm²·rad/m, valid 1.524–304.8 m) and a Python/MATLAB irregularity generator
    ///   with the same six `A_v` (×1e-4, in m²·rad/m) and `Ω_c`.
    /// - Source form: per rad/m, one-sided, `S_v` in cm²/(rad/m).
    /// - Valid range: wavelengths 1.524 m to 304.8 m ([`FRA_VALID_WAVELENGTH_M`]);
    ///   extrapolated analytically outside.
    /// - Conversion: cm² → m² (×1e-4), then `S_n(n) = 2π·S_v(2πn)`.
    Fra {
        /// FRA track class, 1..=6 (1 roughest, 6 smoothest). A wide integer, so that an
        /// out-of-range value reaches `validate` (which names the field) rather than failing
        /// in the TOML parser.
        class: i64,
    },
    /// German (DB / ORE B176) low- or high-disturbance vertical profile,
    /// `S_v(Ω) = A_v·Ω_c² / ((Ω² + Ω_r²)·(Ω² + Ω_c²))`, `Ω_c = 0.8246` rad/m,
    /// `Ω_r = 0.0206` rad/m, `A_v = 4.032e-7` (low) or `1.080e-6` (high) m²·rad/m.
    ///
    /// - Source: the ORE B176 / German high-speed track spectra as reproduced in the
    ///   vehicle–track dynamics literature (e.g. Zhai; W. W. Guo, H. Xia, G. De Roeck, K. Liu,
    ///   Computers & Structures 112–113, 2012, 205–216). Verified against several independent
    ///   public implementations (same form, `Ω_c`, `Ω_r`; 4.032e-7 labelled low and 1.08e-6
    ///   high disturbance; one further implementation uses other values and labels and was
    ///   set aside). The ORE report itself was not consulted.
    /// - Source form: per rad/m, `S_v` in m²/(rad/m). **One- or two-sided:** the sources are
    ///   not explicit and usage differs. The reading here is **one-sided**: the
    ///   implementations checked synthesise profiles with amplitudes `√(2·S_v·ΔΩ)`, i.e. they
    ///   take `∫S_v dΩ` over Ω > 0 as the variance, exactly as they do for the FRA form, which
    ///   is one-sided. Whoever reads the source as two-sided instead needs twice this
    ///   one-sided PSD: a [`Spectrum::Sum`] of two equal German parts.
    /// - Valid range: the implementations consulted use 3–150 m or 0.5–80 m wavelengths; no
    ///   range could be verified from the source. Extrapolated analytically outside.
    /// - Conversion: `S_n(n) = 2π·S_v(2πn)`.
    German {
        /// Disturbance level.
        level: GermanLevel,
    },
    /// China TB/T 3352-2014 (ballastless track of 300–350 km/h high-speed lines), vertical
    /// profile (高低): piecewise power law `S(f) = A/f^k`, `f` spatial frequency in 1/m
    /// (cycle/m), `S` in mm²/(1/m); `(A, k)` = (1.0544e-5, 3.3891), (3.5588e-3, 1.9271),
    /// (1.9784e-2, 1.3643), (3.9488e-4, 3.4516) with breakpoints 0.0187, 0.0474, 0.1533 1/m
    /// ([`TBT3352_VERTICAL`], [`TBT3352_BREAKPOINTS_PER_M`]).
    ///
    /// - Source: TB/T 3352-2014 高速铁路无砟轨道不平顺谱. Coefficients and breakpoints
    ///   verified against three independent public implementations (`zzh158shallow-tech/
    ///   JBG_SDITT` `python/sditt/track/irregularity.py`, which documents the form as a
    ///   one-sided spatial PSD in mm²/(1/m) over 0.005–0.5 1/m, and a MATLAB and a Python
    ///   `PowerSpectrum_ChineseHighSpeed` function); scope (300–350 km/h ballastless track,
    ///   not for wavelengths below 2 m; above 120 m obtained by power-law extrapolation) from
    ///   a public excerpt of the standard's text. The standard itself was not consulted.
    /// - Source form: per cycle/m, one-sided, mm²/(1/m).
    /// - Valid range: 0.005–0.5 1/m, wavelengths 2–200 m ([`TBT3352_VALID_PER_M`]); below
    ///   and above, the first and the last segment are extrapolated analytically.
    /// - Continuity: the published (rounded) coefficients leave jumps of +0.40 %, −0.06 % and
    ///   +0.04 % at the three breakpoints; they are kept as published.
    /// - Conversion: mm² → m² (×1e-6); already per cycle/m.
    #[serde(rename = "tb_t3352")]
    TbT3352,
    /// One-third-octave roughness levels `L_i` in dB re 1 µm at nominal centre wavelengths
    /// `λ_i` (the form of EN ISO 3095 and EN 15610 roughness spectra).
    ///
    /// - Source form: band levels, `L = 10·lg(r²/r₀²)`, `r²` the band mean square, `r₀` =
    ///   1 µm. Per band: mean square `r_i² = (1e-6 m)²·10^(L_i/10)`, centre `n_i = 1/λ_i`,
    ///   edges `n_i·2^(∓1/6)`, width `Δn_i = n_i·(2^(1/6) − 2^(−1/6))`, band PSD
    ///   `P_i = r_i²/Δn_i` in m²/(cycle/m).
    /// - Conversion to a continuous `S_n`: `S_n(n_i) = P_i` at each band centre, **log-log
    ///   linear interpolation** between adjacent band centres, and beyond the outermost
    ///   centres the end segment's log-log line is continued to the outermost band edge; a
    ///   single band is constant over its band. Zero outside the outermost band edges.
    /// - Band integral: this reading does not return each band's mean square exactly. For a
    ///   flat level (`P ∝ 1/n`, which the interpolation reproduces exactly) the integral over
    ///   a band's edges is `r²·(ln 2/3)/(2^(1/6) − 2^(−1/6)) = 0.99778·r²`, i.e. 0.22 % low;
    ///   for the sloped EN ISO 3095 limit it is within ±1.9 % per band, except +3.5 %
    ///   (0.15 dB) at the 3.15 cm band where the curve breaks slope, and within 1 % summed
    ///   over all bands (tested). A lone band is exact.
    /// - Valid range: from the lowest band's lower edge to the highest band's upper edge;
    ///   zero outside.
    ThirdOctave {
        /// The bands, ordered by wavelength (all increasing or all decreasing), at least one.
        bands: Vec<ThirdOctaveBand>,
    },
    /// The EN ISO 3095:2013 limit roughness spectrum, as a preset [`Spectrum::ThirdOctave`]
    /// of [`ISO_3095_LIMIT`] (source, verification and values there).
    ///
    /// - Source form: one-third-octave levels in dB re 1 µm, 40 cm to 0.315 cm nominal
    ///   wavelength; converted as [`Spectrum::ThirdOctave`].
    /// - Valid range: `n` from (1/0.4)·2^(−1/6) = 2.23 to (1/0.00315)·2^(1/6) = 356 cycle/m;
    ///   zero outside.
    #[serde(rename = "iso3095_limit")]
    Iso3095Limit,
    /// A user table of `(n, S_n)`, `n` in cycle/m strictly increasing, `S_n` in m²/(cycle/m)
    /// (> 0), one-sided. Log-log linear interpolation between nodes (exact at the nodes),
    /// zero outside `[n_first, n_last]`. See [`parse_table_csv`] for the CSV form, which also
    /// accepts a per-rad/m table and converts it.
    Table {
        /// The nodes, at least two.
        points: Vec<TablePoint>,
    },
    /// Incoherent sum of several spectra: `S_n = Σ S_n,i` (independent irregularities, their
    /// mean squares add).
    Sum {
        /// The parts, at least one. Each part is validated with the path `parts[i]`.
        parts: Vec<Spectrum>,
    },
}

/// Disturbance level of the German spectrum ([`Spectrum::German`]); `low` or `high` in a
/// study file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GermanLevel {
    /// Low disturbance (good track), `A_v = 4.032e-7` m²·rad/m.
    Low,
    /// High disturbance (poorer track), `A_v = 1.080e-6` m²·rad/m.
    High,
}

impl GermanLevel {
    /// The vertical coefficient `A_v` of this level, m²·rad/m.
    pub fn av_m2_rad_per_m(self) -> f64 {
        match self {
            GermanLevel::Low => GERMAN_AV_LOW_M2_RAD_PER_M,
            GermanLevel::High => GERMAN_AV_HIGH_M2_RAD_PER_M,
        }
    }
}

/// One one-third-octave roughness band ([`Spectrum::ThirdOctave`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThirdOctaveBand {
    /// Nominal centre wavelength `λ`, m, finite and > 0.
    pub wavelength_m: f64,
    /// Band level `L`, dB re 1 µm, finite.
    pub level_db: f64,
}

impl ThirdOctaveBand {
    /// Band centre spatial frequency `n_c = 1/λ`, cycle/m.
    pub fn centre_n(&self) -> f64 {
        1.0 / self.wavelength_m
    }

    /// Band edges `(n_c·2^(−1/6), n_c·2^(1/6))`, cycle/m.
    pub fn edges_n(&self) -> (f64, f64) {
        third_octave_edges(self.centre_n(), Edges::BaseTwo)
    }

    /// Band mean square `r² = (1e-6 m)²·10^(L/10)`, m².
    pub fn mean_square_m2(&self) -> f64 {
        ROUGHNESS_REFERENCE_M * ROUGHNESS_REFERENCE_M * 10f64.powf(self.level_db / 10.0)
    }

    /// Band PSD `r²/Δn`, m²/(cycle/m): the mean square spread evenly over the band's width.
    pub fn band_psd(&self) -> f64 {
        let (lo, hi) = self.edges_n();
        self.mean_square_m2() / (hi - lo)
    }
}

/// One node of a user table ([`Spectrum::Table`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablePoint {
    /// Spatial frequency `n`, cycle/m, finite and > 0.
    pub n_cycles_per_m: f64,
    /// One-sided spatial PSD `S_n`, m²/(cycle/m), finite and > 0.
    pub psd: f64,
}

pub use crate::error::SpectrumError;

fn invalid(
    field: impl Into<String>,
    rule: impl Into<String>,
    given: impl fmt::Display,
) -> SpectrumError {
    SpectrumError::Invalid {
        field: field.into(),
        rule: rule.into(),
        given: given.to_string(),
    }
}

impl Default for Spectrum {
    /// The project default input: Sato with `A = 4.15e-8` (MODEL.md §4).
    fn default() -> Self {
        Spectrum::Sato { a: SATO_DEFAULT_A }
    }
}

impl Spectrum {
    /// One-sided spatial PSD `S_n(n)`, m²/(cycle/m), at `n` cycle/m.
    ///
    /// `n ≤ 0` gives 0 (the one-sided PSD lives on `n > 0`); NaN gives NaN. Outside a
    /// spectrum's stated validity range the closed-form spectra (Sato, FRA, German,
    /// TB/T 3352) are extrapolated analytically and the tabulated ones (third-octave levels,
    /// EN ISO 3095 limit, user table) are zero. An unvalidated spectrum never panics; its
    /// value is then unspecified (an FRA class outside 1..=6 gives NaN). Call
    /// [`Spectrum::validate`] first.
    pub fn spatial_psd(&self, n_cycles_per_m: f64) -> f64 {
        let n = n_cycles_per_m;
        if n.is_nan() {
            return f64::NAN;
        }
        if n <= 0.0 {
            return 0.0;
        }
        match self {
            Spectrum::Sato { a } => per_rad_to_per_cycle(n, |w| a / (w * w * w)),
            Spectrum::Fra { class } => per_rad_to_per_cycle(n, |w| fra_s_omega(*class, w)),
            Spectrum::German { level } => per_rad_to_per_cycle(n, |w| german_s_omega(*level, w)),
            Spectrum::TbT3352 => tbt3352_mm2(n) * MM2_TO_M2,
            Spectrum::ThirdOctave { bands } => third_octave_psd(bands, n),
            Spectrum::Iso3095Limit => third_octave_psd(&ISO_3095_LIMIT, n),
            Spectrum::Table { points } => table_psd(points, n),
            Spectrum::Sum { parts } => parts.iter().map(|p| p.spatial_psd(n)).sum(),
        }
    }

    /// Temporal input PSD `G_r(f) = S_n(f/V)/V`, m²/Hz, at frequency `f` (Hz) for a speed `V`
    /// (m/s). It keeps the mean square: `∫G_r df` over `[n₁V, n₂V]` equals `∫S_n dn` over
    /// `[n₁, n₂]`. `f ≤ 0` gives 0; a speed that is not finite and > 0 gives NaN.
    pub fn temporal_psd(&self, f_hz: f64, speed_m_per_s: f64) -> f64 {
        let v = speed_m_per_s;
        if !(v.is_finite() && v > 0.0) {
            return f64::NAN;
        }
        self.spatial_psd(f_hz / v) / v
    }

    /// Check every parameter. `path` is the prefix of the field paths in the error (callers
    /// pass `"irregularity"`), e.g. `irregularity.a`, `irregularity.class`,
    /// `irregularity.bands[3].wavelength_m`, `irregularity.parts[1].a`. The error names the
    /// field, the rule and the value given.
    pub fn validate(&self, path: &str) -> Result<(), SpectrumError> {
        match self {
            Spectrum::Sato { a } => {
                if !(a.is_finite() && *a > 0.0) {
                    return Err(invalid(format!("{path}.a"), "must be finite and > 0", a));
                }
            }
            Spectrum::Fra { class } => {
                if !(1..=6).contains(class) {
                    return Err(invalid(
                        format!("{path}.class"),
                        "must be an FRA track class in 1..=6 (1 roughest, 6 smoothest)",
                        class,
                    ));
                }
            }
            Spectrum::German { .. } | Spectrum::TbT3352 | Spectrum::Iso3095Limit => {}
            Spectrum::ThirdOctave { bands } => validate_bands(path, bands)?,
            Spectrum::Table { points } => validate_points(path, points)?,
            Spectrum::Sum { parts } => {
                if parts.is_empty() {
                    return Err(invalid(
                        format!("{path}.parts"),
                        "must hold at least one spectrum",
                        "[]",
                    ));
                }
                for (i, p) in parts.iter().enumerate() {
                    p.validate(&format!("{path}.parts[{i}]"))?;
                }
            }
        }
        Ok(())
    }

    /// Short human label, e.g. `Sato A=4.15e-8`, `FRA class 5`.
    pub fn label(&self) -> String {
        match self {
            Spectrum::Sato { a } => format!("Sato A={a:e}"),
            Spectrum::Fra { class } => format!("FRA class {class}"),
            Spectrum::German { level } => match level {
                GermanLevel::Low => "German low disturbance".to_string(),
                GermanLevel::High => "German high disturbance".to_string(),
            },
            Spectrum::TbT3352 => "TB/T 3352-2014 ballastless vertical".to_string(),
            Spectrum::ThirdOctave { bands } => {
                format!("1/3-octave roughness ({} bands)", bands.len())
            }
            Spectrum::Iso3095Limit => "EN ISO 3095 limit roughness".to_string(),
            Spectrum::Table { points } => format!("table ({} points)", points.len()),
            Spectrum::Sum { parts } => {
                let labels: Vec<String> = parts.iter().map(Spectrum::label).collect();
                format!("sum({})", labels.join(" + "))
            }
        }
    }
}

/// `S_n(n) = 2π·S_Ω(2πn)` for a source given per rad/m.
fn per_rad_to_per_cycle(n: f64, s_omega: impl Fn(f64) -> f64) -> f64 {
    TWO_PI * s_omega(TWO_PI * n)
}

/// FRA vertical profile in m²/(rad/m) (source value in cm²/(rad/m) × 1e-4).
fn fra_s_omega(class: i64, omega: f64) -> f64 {
    let av = usize::try_from(class.saturating_sub(1))
        .ok()
        .and_then(|i| FRA_AV_CM2_RAD_PER_M.get(i));
    let Some(av) = av else {
        return f64::NAN;
    };
    let wc2 = FRA_OMEGA_C_RAD_PER_M * FRA_OMEGA_C_RAD_PER_M;
    let w2 = omega * omega;
    FRA_K * av * wc2 / (w2 * (w2 + wc2)) * CM2_TO_M2
}

/// German vertical profile in m²/(rad/m).
fn german_s_omega(level: GermanLevel, omega: f64) -> f64 {
    let wc2 = GERMAN_OMEGA_C_RAD_PER_M * GERMAN_OMEGA_C_RAD_PER_M;
    let wr2 = GERMAN_OMEGA_R_RAD_PER_M * GERMAN_OMEGA_R_RAD_PER_M;
    let w2 = omega * omega;
    level.av_m2_rad_per_m() * wc2 / ((w2 + wr2) * (w2 + wc2))
}

/// TB/T 3352-2014 vertical profile in mm²/(1/m) at `f` 1/m (`f > 0`).
fn tbt3352_mm2(f: f64) -> f64 {
    let segment = TBT3352_BREAKPOINTS_PER_M
        .iter()
        .filter(|&&b| f >= b)
        .count();
    let (a, k) = TBT3352_VERTICAL
        .get(segment)
        .copied()
        .unwrap_or(TBT3352_VERTICAL[3]);
    a / f.powf(k)
}

#[derive(Debug, Clone, Copy)]
struct Node {
    n: f64,
    psd: f64,
}

/// Log-log linear interpolation between nodes `a` and `b` (`a.n < b.n`) at `n`; exactly
/// `a.psd` at `n = a.n`. Returns `a.psd` if the two nodes coincide.
fn loglog(a: Node, b: Node, n: f64) -> f64 {
    if b.n.partial_cmp(&a.n) != Some(std::cmp::Ordering::Greater) {
        return a.psd;
    }
    let t = (n / a.n).ln() / (b.n / a.n).ln();
    a.psd * (b.psd / a.psd).powf(t)
}

fn keep_two_lowest(first: &mut Option<Node>, second: &mut Option<Node>, x: Node) {
    if first.is_none_or(|f| x.n < f.n) {
        *second = *first;
        *first = Some(x);
    } else if second.is_none_or(|s| x.n < s.n) {
        *second = Some(x);
    }
}

fn keep_two_highest(first: &mut Option<Node>, second: &mut Option<Node>, x: Node) {
    if first.is_none_or(|f| x.n > f.n) {
        *second = *first;
        *first = Some(x);
    } else if second.is_none_or(|s| x.n > s.n) {
        *second = Some(x);
    }
}

/// Continuous PSD of one-third-octave bands (see [`Spectrum::ThirdOctave`]). One pass over
/// the bands, in any order, without allocating.
fn third_octave_psd(bands: &[ThirdOctaveBand], n: f64) -> f64 {
    let (mut lo1, mut lo2, mut hi1, mut hi2) = (None, None, None, None);
    let (mut below, mut above): (Option<Node>, Option<Node>) = (None, None);
    for b in bands {
        let x = Node {
            n: b.centre_n(),
            psd: b.band_psd(),
        };
        keep_two_lowest(&mut lo1, &mut lo2, x);
        keep_two_highest(&mut hi1, &mut hi2, x);
        if x.n <= n && below.is_none_or(|c| x.n > c.n) {
            below = Some(x);
        }
        if x.n >= n && above.is_none_or(|c| x.n < c.n) {
            above = Some(x);
        }
    }
    let (Some(lo1), Some(hi1)) = (lo1, hi1) else {
        return 0.0;
    };
    let (edge_lo, _) = third_octave_edges(lo1.n, Edges::BaseTwo);
    let (_, edge_hi) = third_octave_edges(hi1.n, Edges::BaseTwo);
    if !(n >= edge_lo && n <= edge_hi) {
        return 0.0;
    }
    let pair = if n < lo1.n {
        lo2.map(|b| (lo1, b))
    } else if n > hi1.n {
        hi2.map(|a| (a, hi1))
    } else {
        below.zip(above)
    };
    match pair {
        Some((a, b)) => loglog(a, b, n),
        // A lone band: constant over its width.
        None if n < lo1.n => lo1.psd,
        None => hi1.psd,
    }
}

/// Log-log interpolated user table, zero outside its range.
fn table_psd(points: &[TablePoint], n: f64) -> f64 {
    let i = points.partition_point(|p| p.n_cycles_per_m <= n);
    let Some(a) = i.checked_sub(1).and_then(|j| points.get(j)) else {
        return 0.0;
    };
    let a = Node {
        n: a.n_cycles_per_m,
        psd: a.psd,
    };
    match points.get(i) {
        Some(b) => loglog(
            a,
            Node {
                n: b.n_cycles_per_m,
                psd: b.psd,
            },
            n,
        ),
        // `n` at or beyond the last node.
        None if n > a.n => 0.0,
        None => a.psd,
    }
}

fn validate_bands(path: &str, bands: &[ThirdOctaveBand]) -> Result<(), SpectrumError> {
    if bands.is_empty() {
        return Err(invalid(
            format!("{path}.bands"),
            "must hold at least one band",
            "[]",
        ));
    }
    for (i, b) in bands.iter().enumerate() {
        if !(b.wavelength_m.is_finite() && b.wavelength_m > 0.0) {
            return Err(invalid(
                format!("{path}.bands[{i}].wavelength_m"),
                "must be finite and > 0",
                b.wavelength_m,
            ));
        }
        if !b.level_db.is_finite() {
            return Err(invalid(
                format!("{path}.bands[{i}].level_db"),
                "must be finite",
                b.level_db,
            ));
        }
    }
    if let [first, second, ..] = bands {
        let increasing = second.wavelength_m > first.wavelength_m;
        for (i, pair) in bands.windows(2).enumerate() {
            let (prev, cur) = (pair[0].wavelength_m, pair[1].wavelength_m);
            let ok = if increasing { cur > prev } else { cur < prev };
            if !ok {
                return Err(invalid(
                    format!("{path}.bands[{}].wavelength_m", i + 1),
                    format!(
                        "wavelengths must be strictly monotonic (all increasing or all \
                         decreasing), but bands[{i}].wavelength_m = {prev}"
                    ),
                    cur,
                ));
            }
        }
    }
    Ok(())
}

fn validate_points(path: &str, points: &[TablePoint]) -> Result<(), SpectrumError> {
    if points.len() < 2 {
        return Err(invalid(
            format!("{path}.points"),
            "must hold at least 2 points",
            format!("{} point(s)", points.len()),
        ));
    }
    for (i, p) in points.iter().enumerate() {
        if !(p.n_cycles_per_m.is_finite() && p.n_cycles_per_m > 0.0) {
            return Err(invalid(
                format!("{path}.points[{i}].n_cycles_per_m"),
                "must be finite and > 0",
                p.n_cycles_per_m,
            ));
        }
        if !(p.psd.is_finite() && p.psd > 0.0) {
            return Err(invalid(
                format!("{path}.points[{i}].psd"),
                "must be finite and > 0 (log-log interpolation)",
                p.psd,
            ));
        }
    }
    for (i, pair) in points.windows(2).enumerate() {
        let (prev, cur) = (pair[0].n_cycles_per_m, pair[1].n_cycles_per_m);
        // Both finite (checked above), so `<=` is the negation of `>`.
        if cur <= prev {
            return Err(invalid(
                format!("{path}.points[{}].n_cycles_per_m", i + 1),
                format!("must be strictly increasing, but points[{i}].n_cycles_per_m = {prev}"),
                cur,
            ));
        }
    }
    Ok(())
}

/// Deserialisation mirror of [`Spectrum`]: the field-less variants are empty struct variants
/// here so that `deny_unknown_fields` also rejects stray fields on them (serde ignores extra
/// fields of unit variants of an internally tagged enum).
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum SpectrumRepr {
    Sato {
        #[serde(default = "default_sato_a")]
        a: f64,
    },
    Fra {
        class: i64,
    },
    German {
        level: GermanLevel,
    },
    #[serde(rename = "tb_t3352", alias = "tbt3352")]
    TbT3352 {},
    ThirdOctave {
        bands: Vec<ThirdOctaveBand>,
    },
    #[serde(rename = "iso3095_limit", alias = "iso_3095_limit")]
    Iso3095Limit {},
    Table {
        points: Vec<TablePoint>,
    },
    Sum {
        parts: Vec<Spectrum>,
    },
}

impl From<SpectrumRepr> for Spectrum {
    fn from(r: SpectrumRepr) -> Self {
        match r {
            SpectrumRepr::Sato { a } => Spectrum::Sato { a },
            SpectrumRepr::Fra { class } => Spectrum::Fra { class },
            SpectrumRepr::German { level } => Spectrum::German { level },
            SpectrumRepr::TbT3352 {} => Spectrum::TbT3352,
            SpectrumRepr::ThirdOctave { bands } => Spectrum::ThirdOctave { bands },
            SpectrumRepr::Iso3095Limit {} => Spectrum::Iso3095Limit,
            SpectrumRepr::Table { points } => Spectrum::Table { points },
            SpectrumRepr::Sum { parts } => Spectrum::Sum { parts },
        }
    }
}

#[cfg(test)]
mod tests;
