//! Rolling noise radiated by the track (MODEL.md §10): the settings of `[noise]`
//! ([`NoiseSettings`]), the radiation ratios of the rail and of the sleepers, and the sound
//! power levels of one rail ([`rail_power_db`], [`sleeper_power_db`]); the band velocities
//! they are formed from are [`field`]'s.
//!
//! Per one-third-octave band of centre `f_c`, for one rail, dB re 1 pW:
//! `L_W,rail = 10·lg(ρ0c0·b·σ_r(f_c)·I_v / 10⁻¹²)` with `I_v = ∫⟨v²(x)⟩dx` (m³/s²) and
//! `L_W,sl = 10·lg(ρ0c0·σ_s(f_c)·A_s·Σ_i⟨v_s,i²⟩ / 10⁻¹²)`.
//!
//! # Default radiation ratios (sources)
//!
//! - **Rail**, relative to the radiating width `b`: a rigid circular cylinder of diameter `b`
//!   vibrating transversely in free field, two-dimensional (the rail's bending wave is
//!   supersonic above about 100 Hz, so the radiation is that of its cross-section):
//!   `σ_r = 1/(ka·|H₁′(ka)|²)`, `a = b/2`, `k = 2πf/c0`. It follows from the exact pressure
//!   field of the oscillating cylinder, `p ∝ H₁⁽²⁾(kr)·cos θ` (P. M. Morse and K. U. Ingard,
//!   *Theoretical Acoustics*, 1968, §7.3): the power per unit length is
//!   `ρ0c0·U²/(k·|H₁′(ka)|²)` for a velocity amplitude `U`, and `b·⟨v²⟩ = a·U²`. It rises as
//!   `(π²/4)(ka)³` (a line dipole) and tends to `π/2` for `ka ≫ 1` (the plane-wave limit:
//!   the perimeter `2πa` radiating the surface mean square `U²/4`, over `b·⟨v²⟩ = a·U²`). No published
//!   table of a rail's radiation ratio (Thompson, *Railway Noise and Vibration*, 2009, ch. 6,
//!   which gives it from boundary elements) could be read here, so the default is this closed
//!   form, not a rail section's; a study replaces it with `[noise] rail_radiation_ratio`.
//! - **Sleeper**: a baffled circular piston of the radiating area `A_s`,
//!   `σ_s = 1 − J₁(2ka)/(ka)`, `a = √(A_s/π)` (L. E. Kinsler, A. R. Frey, A. B. Coppens and
//!   J. V. Sanders, *Fundamentals of Acoustics*, 4th ed., 2000, §7.5, the piston's radiation
//!   resistance), replaceable by `[noise] sleeper_radiation_ratio`.
//! - `A_s` default [`DEFAULT_SLEEPER_AREA_M2`]: half the plan area of a 2.6 m × 0.25 m
//!   monoblock sleeper, a nominal size (not read from a standard here): set it per study.
//!
//! No I/O; every refusal names the `noise.` key, the rule and the value.

pub mod field;

pub use field::{BandVelocities, NoiseBasis, NoiseField};

use serde::{Deserialize, Serialize};

use crate::error::InvalidInput;
use crate::numerics::acoustics::{bessel_01, to_db};

/// Characteristic impedance of air `ρ0c0`, Pa·s/m (MODEL.md §10).
pub const RHO_C: f64 = 415.0;
/// Speed of sound in air, m/s (415 / 1.21 kg/m³ ≈ 343).
pub const SOUND_SPEED_M_PER_S: f64 = 343.0;
/// Reference sound power, W.
pub const W_REF: f64 = 1e-12;
/// Default radiating width of the rail `b`, m: the foot width of a 60 kg/m rail (150 mm).
pub const DEFAULT_RAIL_WIDTH_M: f64 = 0.15;
/// Default radiating area of the sleeper per rail seat `A_s`, m² (see the module text).
pub const DEFAULT_SLEEPER_AREA_M2: f64 = 0.325;
/// Default grid points per bending wavelength along the rail ([`NoiseSettings`]).
pub const DEFAULT_POINTS_PER_WAVELENGTH: usize = 12;

/// `[noise]`: how the track's sound power is formed. Every key optional.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseSettings {
    /// The rail's vertical radiation ratio relative to `b`, as `[[Hz, σ], …]`: frequencies
    /// ascending and > 0, `σ` ≥ 0, at least one pair; log-log interpolation between pairs, the
    /// end values held beyond. Default none: the cylinder of diameter `b` (module text).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rail_radiation_ratio: Option<Vec<[f64; 2]>>,
    /// The rail's radiating width `b`, m, > 0. Default 0.15.
    pub rail_radiating_width_m: f64,
    /// Band `[lo, hi]`, Hz: the one-third-octave bands whose nominal centres lie inside.
    /// Default none: the envelope's band. Its upper edge at most 2.5 kHz on an Euler rail,
    /// the centres at most 5 kHz.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub band_hz: Option<[f64; 2]>,
    /// The sleeper's radiating area per rail seat `A_s`, m², > 0. Default 0.325.
    pub sleeper_radiating_area_m2: f64,
    /// The sleeper's radiation ratio, `[[Hz, σ], …]` as `rail_radiation_ratio`. Default none:
    /// the baffled piston of area `A_s` (module text).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sleeper_radiation_ratio: Option<Vec<[f64; 2]>>,
    /// Grid points along the rail per bending wavelength at the top band's upper edge, in
    /// 4..=200. Default 12 (the convergence study is in `tests/response/noise.rs`).
    pub points_per_wavelength: usize,
}

impl Default for NoiseSettings {
    fn default() -> Self {
        Self {
            rail_radiation_ratio: None,
            rail_radiating_width_m: DEFAULT_RAIL_WIDTH_M,
            band_hz: None,
            sleeper_radiating_area_m2: DEFAULT_SLEEPER_AREA_M2,
            sleeper_radiation_ratio: None,
            points_per_wavelength: DEFAULT_POINTS_PER_WAVELENGTH,
        }
    }
}

impl NoiseSettings {
    /// The settings of a `[noise]` TOML table (unknown keys refused).
    pub fn deserialize_from(t: &toml::Table) -> std::result::Result<Self, String> {
        Self::deserialize(t.clone()).map_err(|e| e.message().trim().to_string())
    }

    /// Check every rule; `prefix` names the table (`noise.`).
    pub fn validate(&self, prefix: &str) -> Result<(), InvalidInput> {
        crate::error::positive(
            &format!("{prefix}rail_radiating_width_m"),
            self.rail_radiating_width_m,
        )?;
        crate::error::positive(
            &format!("{prefix}sleeper_radiating_area_m2"),
            self.sleeper_radiating_area_m2,
        )?;
        for (key, t) in [
            ("rail_radiation_ratio", &self.rail_radiation_ratio),
            ("sleeper_radiation_ratio", &self.sleeper_radiation_ratio),
        ] {
            if let Some(t) = t {
                check_table(&format!("{prefix}{key}"), t)?;
            }
        }
        if !(4..=200).contains(&self.points_per_wavelength) {
            return Err(InvalidInput::new(
                format!("{prefix}points_per_wavelength"),
                "must be in 4..=200",
                self.points_per_wavelength,
            ));
        }
        if let Some([lo, hi]) = self.band_hz {
            if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi >= lo) {
                return Err(InvalidInput::new(
                    format!("{prefix}band_hz"),
                    "must be [lo, hi] Hz, finite, 0 < lo <= hi",
                    format!("[{lo}, {hi}]"),
                ));
            }
        }
        Ok(())
    }

    /// The rail's radiation ratio at `f_hz` (the table, or the cylinder of diameter `b`).
    pub fn rail_sigma(&self, f_hz: f64) -> f64 {
        match &self.rail_radiation_ratio {
            Some(t) => interpolate(t, f_hz),
            None => cylinder_radiation_ratio(f_hz, 0.5 * self.rail_radiating_width_m),
        }
    }

    /// The sleeper's radiation ratio at `f_hz` (the table, or the piston of area `A_s`).
    pub fn sleeper_sigma(&self, f_hz: f64) -> f64 {
        match &self.sleeper_radiation_ratio {
            Some(t) => interpolate(t, f_hz),
            None => piston_radiation_ratio(f_hz, self.sleeper_radiating_area_m2),
        }
    }
}

/// A `[[Hz, σ], …]` table: at least one pair, frequencies finite, > 0 and ascending, `σ`
/// finite and ≥ 0.
fn check_table(field: &str, t: &[[f64; 2]]) -> Result<(), InvalidInput> {
    if t.is_empty() {
        return Err(InvalidInput::new(
            field,
            "must hold at least one [Hz, sigma] pair",
            "[]",
        ));
    }
    for (i, &[f, s]) in t.iter().enumerate() {
        if !(f.is_finite() && f > 0.0) {
            return Err(InvalidInput::new(
                format!("{field}[{i}]"),
                "frequency must be finite and > 0 Hz",
                f,
            ));
        }
        if i > 0 && !(f > t[i - 1][0]) {
            return Err(InvalidInput::new(
                format!("{field}[{i}]"),
                format!("frequencies must ascend (after {} Hz)", t[i - 1][0]),
                f,
            ));
        }
        if !(s.is_finite() && s >= 0.0) {
            return Err(InvalidInput::new(
                format!("{field}[{i}]"),
                "sigma must be finite and >= 0",
                s,
            ));
        }
    }
    Ok(())
}

/// Log-log interpolation in a checked table (linear in `lg f` and `lg σ`; linear in `σ`
/// where either end is 0), the end values held beyond its range.
pub fn interpolate(t: &[[f64; 2]], f: f64) -> f64 {
    let i = t.partition_point(|p| p[0] < f);
    if i == 0 {
        return t[0][1];
    }
    if i >= t.len() {
        return t[t.len() - 1][1];
    }
    let ([f0, s0], [f1, s1]) = (t[i - 1], t[i]);
    let u = (f / f0).ln() / (f1 / f0).ln();
    if s0 > 0.0 && s1 > 0.0 {
        (s0.ln() + u * (s1 / s0).ln()).exp()
    } else {
        s0 + u * (s1 - s0)
    }
}

/// Radiation ratio, relative to the diameter `2a`, of a rigid circular cylinder of radius
/// `a` m vibrating transversely at `f_hz` (two-dimensional): `1/(ka·|H₁′(ka)|²)`,
/// `H₁′ = J₁′ − iY₁′`, `J₁′ = J₀ − J₁/x`, `Y₁′ = Y₀ − Y₁/x` (Morse & Ingard 1968, §7.3).
/// NaN where `ka` is outside the Bessel series' range (0, 12].
pub fn cylinder_radiation_ratio(f_hz: f64, a_m: f64) -> f64 {
    let x = 2.0 * std::f64::consts::PI * f_hz / SOUND_SPEED_M_PER_S * a_m;
    let (j0, j1, y0, y1) = bessel_01(x);
    let (dj, dy) = (j0 - j1 / x, y0 - y1 / x);
    1.0 / (x * (dj * dj + dy * dy))
}

/// Radiation ratio of a baffled circular piston of area `area_m2` at `f_hz`:
/// `1 − J₁(2ka)/(ka)`, `a = √(A/π)` (Kinsler et al. 2000, §7.5). Beyond the series' range
/// (`2ka > 12`) `J₁` is its large-argument form `√(2/(πx))·cos(x − 3π/4)` (relative error
/// about `3/(8x)` of a term already below 0.02).
pub fn piston_radiation_ratio(f_hz: f64, area_m2: f64) -> f64 {
    let a = (area_m2 / std::f64::consts::PI).sqrt();
    let ka = 2.0 * std::f64::consts::PI * f_hz / SOUND_SPEED_M_PER_S * a;
    let x = 2.0 * ka;
    let j1 = if x <= 12.0 {
        bessel_01(x).1
    } else {
        (2.0 / (std::f64::consts::PI * x)).sqrt() * (x - 0.75 * std::f64::consts::PI).cos()
    };
    1.0 - j1 / ka
}

/// `L_W,rail`, dB re 1 pW, of one rail: `10·lg(ρ0c0·b·σ·I_v/10⁻¹²)`, `I_v` in m³/s².
pub fn rail_power_db(width_m: f64, sigma: f64, integral_m3_per_s2: f64) -> f64 {
    to_db(RHO_C * width_m * sigma * integral_m3_per_s2 / W_REF)
}

/// `L_W,sl`, dB re 1 pW, of one rail's sleepers: `10·lg(ρ0c0·σ_s·A_s·Σ⟨v_s²⟩/10⁻¹²)`.
pub fn sleeper_power_db(area_m2: f64, sigma: f64, sum_m2_per_s2: f64) -> f64 {
    to_db(RHO_C * sigma * area_m2 * sum_m2_per_s2 / W_REF)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The cylinder's limits: `(π²/4)(ka)³` for small `ka` (to 1 % at ka = 0.01) and `π/2`
    /// for large (to 2 % at ka = 11.5, the next term being `O(1/(ka)²)`).
    #[test]
    fn cylinder_limits() {
        let f_of = |ka: f64, a: f64| ka * SOUND_SPEED_M_PER_S / (2.0 * std::f64::consts::PI * a);
        let a = 0.075;
        let low = cylinder_radiation_ratio(f_of(0.01, a), a);
        let want = std::f64::consts::PI.powi(2) / 4.0 * 1e-6;
        assert!((low / want - 1.0).abs() < 0.01, "{low} vs {want}");
        let high = cylinder_radiation_ratio(f_of(11.5, a), a);
        assert!(
            (high / std::f64::consts::FRAC_PI_2 - 1.0).abs() < 0.02,
            "{high}"
        );
    }

    /// The piston's limits: `(ka)²/2` for small `ka` (to 1 % at ka = 0.05) and 1 for large.
    #[test]
    fn piston_limits() {
        let area = 0.325;
        let a = (area / std::f64::consts::PI).sqrt();
        let f_of = |ka: f64| ka * SOUND_SPEED_M_PER_S / (2.0 * std::f64::consts::PI * a);
        let low = piston_radiation_ratio(f_of(0.05), area);
        assert!((low / (0.05f64.powi(2) / 2.0) - 1.0).abs() < 0.01, "{low}");
        assert!((piston_radiation_ratio(f_of(40.0), area) - 1.0).abs() < 0.01);
    }

    /// Table interpolation: exact at the pairs, log-log between, held beyond.
    #[test]
    fn table_interpolates() {
        let t = [[100.0, 0.01], [1000.0, 1.0]];
        assert!((interpolate(&t, 100.0) - 0.01).abs() < 1e-15);
        assert!((interpolate(&t, 316.227_766_016_837_9) - 0.1).abs() < 1e-12);
        assert!((interpolate(&t, 50.0) - 0.01).abs() < 1e-15);
        assert!((interpolate(&t, 5000.0) - 1.0).abs() < 1e-15);
    }

    /// Every key is checked, naming it.
    #[test]
    fn bad_keys_are_named() {
        let mut s = NoiseSettings {
            rail_radiating_width_m: 0.0,
            ..NoiseSettings::default()
        };
        assert!(s.validate("noise.").unwrap_err().field == "noise.rail_radiating_width_m");
        s.rail_radiating_width_m = 0.15;
        s.rail_radiation_ratio = Some(vec![[500.0, 1.0], [400.0, 1.0]]);
        assert!(s.validate("noise.").unwrap_err().field == "noise.rail_radiation_ratio[1]");
        s.rail_radiation_ratio = None;
        s.points_per_wavelength = 2;
        assert!(s.validate("noise.").unwrap_err().field == "noise.points_per_wavelength");
        s.points_per_wavelength = 12;
        s.band_hz = Some([2000.0, 500.0]);
        assert!(s.validate("noise.").unwrap_err().field == "noise.band_hz");
    }
}
