//! Wheel roughness (MODEL.md §10, `[model.wheel_roughness]`): each wheel's own roughness,
//! beside the rail's irregularity.
//!
//! **The input.** Any [`Spectrum`] form serves (the rail's kinds and readers: a `table` of
//! `(n, S_n)`, `third_octave` levels in dB re 1 µm against wavelength, which is how wheel
//! roughness is measured and published (EN 15610), or a closed form), read as the
//! **one-sided spatial PSD** `S_w(n)` of the running-surface roughness of one wheel, in
//! m²/(cycle/m), `n` in cycle/m along the wheel's circumference. Every wheel has the same
//! spectrum, but its own realisation: the wheels' roughnesses are uncorrelated with each
//! other and with the rail's.
//!
//! **The response.** With the transfer row `t_j(ω)` of the coupled solve (MODEL.md §4: the
//! rail displacement at the observation point per unit irregularity at wheel `j`), the rail
//! irregularity reaches wheel `j` delayed by `(x_1 − x_j)/V`, so its contributions add
//! coherently, while each wheel's roughness reaches only its own contact:
//!
//! `G_u(f) = |Σ_j t_j e^{iω(x_j − x_1)/V}|²·G_r(f) + Σ_j |t_j|²·G_w(f)`,
//!
//! not the rail's phase comb (the wheels are not delayed copies of one profile), and not a
//! [`Spectrum::Sum`] of the two inputs (which would put the wheel roughness through the
//! comb). The temporal PSD follows the rail's convention exactly: a wheel rolling at `V`
//! meets wavenumber `n` at `f = nV`, so `G_w(f) = S_w(f/V)/V` ([`Spectrum::temporal_psd`]).
//! The contact filter, a property of the patch (MODEL.md §10), multiplies `G_w` as it
//! multiplies `G_r` ([`crate::physics::contact_filter::InputFilter::temporal_psd`]).
//!
//! **No default.** No published wheel roughness spectrum of a disc-braked metro wheel could
//! be consulted here and cited value by value (the EN ISO 3095 limit is a rail spectrum), so
//! the key has no built-in table: a study gives its own (measured per EN 15610, or from the
//! literature it cites).
//!
//! **The certified bound** reads [`Spectrum::line_majorant`]: the least non-increasing
//! majorant of `n·S_w(n)`, so the wheel term is bounded on a box of wavenumbers as the rail
//! term is (`n·S_n(n)/f` at the box's smallest `n` and `f`).

use super::Spectrum;

/// Relative allowance on a tabulated majorant for the rounding of the log-log
/// interpolation between nodes (a few ulps of `powf`).
const ROUNDING: f64 = 1e-12;

impl Spectrum {
    /// The least non-increasing majorant of `m·S_n(m)` over `m ≥ n`, m² (a bound of the
    /// temporal input `G = n·S_n(n)/f` that does not grow with `n`), where it is known:
    ///
    /// - tabulated spectra (`third_octave`, `iso3095_limit`, `table`): `m·S_n(m)` is a power
    ///   law between consecutive nodes (the band centres and the outermost band edges, or the
    ///   table's points; the interpolation is log-log linear), so monotone on each piece and
    ///   largest at a piece's end: the supremum is the largest of the value at `n` and the
    ///   values at the nodes above `n` (raised by `1e-12` for the interpolation's rounding);
    /// - Sato and FRA, whose `n·S_n` decreases for every `n > 0`, and German for
    ///   `2πn ≥ Ω_r` (the proof at `crate::design::objective`'s `spectrum_non_increasing`):
    ///   `n·S_n(n)` itself;
    /// - a sum: the sum of its parts' majorants (non-increasing, and at least the sum).
    ///
    /// `None` where no majorant is derived (TB/T 3352, whose published coefficients jump up
    /// at a breakpoint; German below `Ω_r`). If it is `Some` at `n`, it is `Some` above.
    pub fn line_majorant(&self, n: f64) -> Option<f64> {
        if n.is_nan() {
            return None;
        }
        let at = |m: f64| m * self.spatial_psd(m);
        match self {
            Spectrum::Sato { .. } | Spectrum::Fra { .. } => Some(at(n.max(f64::MIN_POSITIVE))),
            Spectrum::German { .. } => {
                (2.0 * std::f64::consts::PI * n >= super::GERMAN_OMEGA_R_RAD_PER_M).then(|| at(n))
            }
            Spectrum::TbT3352 => None,
            Spectrum::ThirdOctave { .. } | Spectrum::Iso3095Limit | Spectrum::Table { .. } => {
                let top = self
                    .nodes()
                    .into_iter()
                    .filter(|&m| m > n)
                    .map(at)
                    .fold(at(n.max(0.0)), f64::max);
                Some(top * (1.0 + ROUNDING))
            }
            Spectrum::Sum { parts } => parts.iter().map(|p| p.line_majorant(n)).sum(),
        }
    }

    /// The nodes of a tabulated spectrum, cycle/m: the band centres and the two outermost
    /// band edges (one-third-octave levels), or the table's points; empty for the others.
    fn nodes(&self) -> Vec<f64> {
        let bands = match self {
            Spectrum::ThirdOctave { bands } => bands.as_slice(),
            Spectrum::Iso3095Limit => &super::ISO_3095_LIMIT[..],
            Spectrum::Table { points } => {
                return points.iter().map(|p| p.n_cycles_per_m).collect();
            }
            _ => return Vec::new(),
        };
        let mut out: Vec<f64> = bands.iter().map(|b| b.centre_n()).collect();
        let lo = bands
            .iter()
            .map(|b| b.centre_n())
            .fold(f64::INFINITY, f64::min);
        let hi = bands.iter().map(|b| b.centre_n()).fold(0.0, f64::max);
        if lo.is_finite() {
            use crate::numerics::bands::{third_octave_edges, Edges};
            let edges = |c: f64| third_octave_edges(c, Edges::BaseTwo);
            out.push(edges(lo).0);
            out.push(edges(hi).1);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::super::{TablePoint, ThirdOctaveBand};
    use super::*;

    /// The majorant against a dense sampling of `m·S_n(m)` over `m ≥ n` (3000 points a
    /// decade from `n` to past the spectrum's end, at 101 values of `n`): never below the
    /// sampled supremum, non-increasing in `n`, and within 1 % above the supremum (the
    /// sampling misses a node by up to 0.08 % in `m`, on pieces as steep as `m⁷`) but for the
    /// sum, whose majorant is its parts'; for levels with rises, a table, the EN ISO 3095
    /// limit and a sum.
    #[test]
    fn majorant_is_the_least_non_increasing_bound() {
        let rising = Spectrum::ThirdOctave {
            bands: [
                (0.1, -5.0),
                (0.05, 2.0),
                (0.025, -3.0),
                (0.0125, 1.0),
                (0.00625, -8.0),
            ]
            .iter()
            .map(|&(wavelength_m, level_db)| ThirdOctaveBand {
                wavelength_m,
                level_db,
            })
            .collect(),
        };
        let table = Spectrum::Table {
            points: [(5.0, 1e-10), (20.0, 4e-11), (60.0, 3e-11), (150.0, 1e-13)]
                .iter()
                .map(|&(n_cycles_per_m, psd)| TablePoint {
                    n_cycles_per_m,
                    psd,
                })
                .collect(),
        };
        let sum = Spectrum::Sum {
            parts: vec![rising.clone(), Spectrum::default()],
        };
        for s in [&rising, &table, &Spectrum::Iso3095Limit, &sum] {
            let mut last = f64::INFINITY;
            for i in 0..=100 {
                let n = 10f64.powf(-0.5 + 3.5 * i as f64 / 100.0);
                let sampled = (0..=12_000)
                    .map(|q| {
                        let m = n * 10f64.powf(4.0 * q as f64 / 12_000.0);
                        m * s.spatial_psd(m)
                    })
                    .fold(0.0, f64::max);
                let got = s.line_majorant(n).unwrap();
                assert!(got >= sampled, "{}: n {n}: {got} < {sampled}", s.label());
                assert!(
                    got <= last,
                    "{}: n {n}: rises to {got} from {last}",
                    s.label()
                );
                // a sum's majorant is the sum of its parts' (a bound, not the least one)
                let sum = matches!(s, Spectrum::Sum { .. });
                assert!(
                    sum || got <= sampled * (1.0 + 1e-2) || sampled == 0.0 && got == 0.0,
                    "{}: n {n}: {got} well above {sampled}",
                    s.label()
                );
                last = got;
            }
        }
        // beyond the table: nothing
        assert_eq!(table.line_majorant(200.0), Some(0.0));
        assert!(Spectrum::TbT3352.line_majorant(1.0).is_none());
        let sato = Spectrum::default();
        assert!((sato.line_majorant(30.0).unwrap() - 30.0 * sato.spatial_psd(30.0)).abs() < 1e-30);
    }
}
