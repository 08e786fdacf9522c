//! The band velocities the sound power is formed from (MODEL.md §10), from the model's own
//! coupled response to the four wheels' excitation (MODEL.md §4): per one-third-octave band,
//! `I_v = ∫⟨v²(x)⟩dx` along the rail, `Σ_j⟨v_j²⟩` under the wheels and, on a two-layer
//! support, `Σ_i⟨v_s,i²⟩` of the sleepers.
//!
//! One track plan holds the four wheels of each car position, a uniform grid along the whole
//! modelled rail `[0, L]` and, with a sleeper layer, the rail seats; per frequency one
//! factorisation serves every position, and four solves per position (one from each wheel,
//! [`FactoredLanes::receptances`]) give `α(x, x_j)` at every point, so the cost per point is
//! a few products, not a solve. A field of several positions ([`NoiseField::new_positions`])
//! is another plan than each position's own (the other wheels split the rail's segments): the
//! same model, equal to round-off (measured at most 1e-11 relative on the band velocities of
//! the default study's noise tables). The contact forces per unit
//! irregularity at wheel 1 are `F = (α_R + A_W + I/K_H)⁻¹·r`, `r_j = e^{iω(x_j − x_1)/V}`
//! ([`contact_forces`]), and `u(x) = −Σ_j α(x, x_j)·F_j`: the transfer `H` of
//! [`crate::physics::coupled`] at every point. Then `⟨v²⟩ = ∫_band ω²|H|²·G_r(f, V) df`
//! (trapezoid rule on a uniform grid of the band, both edges included), and `I_v` the
//! trapezoid rule along the rail grid. The sleeper moves `u_s = u_r·k_p/(k_p + k_b − ω²M_s)`
//! ([`crate::physics::model::Support::sleeper_transmissibility`]).
//!
//! The per-frequency work splits in two ([`NoiseField::band_velocities`] is the one then the
//! other, the same arithmetic in the same order). The **basis** ([`NoiseField::basis`],
//! [`NoiseBasis`]): the factorisation, the solves, per position the 4×4 receptance among its
//! wheels `α_R` and the three Gram matrices of the quadratic forms, the sleeper
//! transmissibility;
//! it depends on the track, the wheels' positions and the band grid only, never on the load
//! or the speed, so fields that differ only in those share it ([`NoiseField::basis_key`]).
//! The **cheap part** per load and speed ([`NoiseField::band_velocities_with`]): the
//! vehicle's receptance, the coupled 4×4 solve, the quadratic forms and the band integrals.
//!
//! The grid along the rail has `M = ⌈L/h⌉` intervals, `h` the bending wavelength of the
//! Euler rail (`EI` as the model takes it) at the top band's upper edge over
//! `points_per_wavelength`; its convergence is shown in `tests/response/noise.rs`.
//!
//! Invariant: results are those of a serial loop whatever the number of threads (the
//! frequencies are solved in ordered chunks, [`par_frequencies`]).

use std::f64::consts::PI;

use crate::error::{Error, InvalidInput, Result};
use crate::physics::contact::input_filter;
use crate::physics::contact_filter::InputFilter;
use crate::physics::coupled::{contact_forces, finite_or_err, LoadCoupling};
use crate::physics::model::{LoadCase, Model, Support};
use crate::physics::spectra::Spectrum;
use crate::physics::track::{par_frequencies, FactoredLanes, Track, TrackPlan};
use crate::C64;

/// The velocities of one band, for one load and speed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BandVelocities {
    /// Nominal band centre, Hz.
    pub band_hz: f64,
    /// `I_v = ∫⟨v²(x)⟩dx` along the rail, m³/s².
    pub rail_integral_m3_per_s2: f64,
    /// `Σ_j⟨v_j²⟩` of the rail under the four wheels, m²/s².
    pub wheel_sum_m2_per_s2: f64,
    /// `Σ_i⟨v_s,i²⟩` of every sleeper of the rail, m²/s²; `None` without a sleeper layer.
    pub sleeper_sum_m2_per_s2: Option<f64>,
}

/// A band: nominal centre and edges `(centre, lo, hi)`, Hz.
pub type Band = (f64, f64, f64);

/// The plan of the band velocities of one or several car positions on one track: the points
/// are the four wheels of each position (`4p..4p + 4`), the rail grid, then the rail seats.
#[derive(Debug, Clone)]
pub struct NoiseField {
    plan: TrackPlan,
    support: Support,
    /// The wheels' positions of each car position, m.
    wheel_x: Vec<[f64; 4]>,
    /// Trapezoid weights of the grid points along the rail, m (points `4P..4P + len`).
    grid_w: Vec<f64>,
    /// Rail seats planned (points after the grid), 0 without a sleeper layer.
    seats: usize,
    loads: Vec<LoadCoupling>,
    /// The contact filter of each load (MODEL.md §10; none by default).
    filters: Vec<InputFilter>,
    /// The wheels' roughness (MODEL.md §10), if the model gives one: its incoherent term
    /// `Σ_j|t_j(x)|²·G_w` joins every velocity.
    wheel: Option<Spectrum>,
    /// What the planned points and the factorisations depend on (the first part of
    /// [`NoiseField::basis_key`]).
    geometry: String,
}

impl NoiseField {
    /// Plan for `track` with the car centred at `vehicle_x` m, the loads `loads`, and a rail
    /// grid fine enough for `top_hz` at `points_per_wavelength` (≥ 2).
    pub fn new(
        model: &Model,
        track: &Track,
        vehicle_x: f64,
        loads: &[LoadCase],
        top_hz: f64,
        points_per_wavelength: usize,
    ) -> Result<Self> {
        Self::new_positions(
            model,
            track,
            &[vehicle_x],
            loads,
            top_hz,
            points_per_wavelength,
        )
    }

    /// [`NoiseField::new`] for the car centred at each of `vehicle_xs` m (at least one): one
    /// plan of every position's wheels, the rail grid and the seats, so one factorisation
    /// per frequency serves every position (as [`crate::physics::coupled::MultiCoupled`]
    /// does for the PSD objective). Another plan's nodes than a position's own field: the
    /// band velocities agree with [`NoiseField::new`]'s at round-off, not bit for bit (for
    /// one position it is that field).
    pub fn new_positions(
        model: &Model,
        track: &Track,
        vehicle_xs: &[f64],
        loads: &[LoadCase],
        top_hz: f64,
        points_per_wavelength: usize,
    ) -> Result<Self> {
        let l = track.length_m;
        if vehicle_xs.is_empty() {
            return Err(InvalidInput::new("vehicle_x", "must give a car position", "none").into());
        }
        let mut wheel_x = Vec::with_capacity(vehicle_xs.len());
        for &vehicle_x in vehicle_xs {
            let w = model.vehicle.wheelset_offsets().map(|d| vehicle_x + d);
            if !(w[3] > 0.0 && w[0] < l) {
                return Err(InvalidInput::new(
                    "vehicle_x",
                    format!("every wheelset must stand inside the rail (0, {l}) m"),
                    vehicle_x,
                )
                .into());
            }
            wheel_x.push(w);
        }
        if !(top_hz.is_finite() && top_hz > 0.0 && points_per_wavelength >= 2) {
            return Err(InvalidInput::new(
                "points_per_wavelength",
                "must be at least 2 with a band top > 0 Hz",
                points_per_wavelength,
            )
            .into());
        }
        let omega = 2.0 * PI * top_hz;
        let ei = track.rail.bending_stiffness();
        let k = (track.rail.mass_per_length_kg_per_m * omega * omega / ei).powf(0.25);
        let h_max = 2.0 * PI / k / points_per_wavelength as f64;
        let m = (l / h_max).ceil().max(2.0) as usize;
        let h = l / m as f64;
        let mut points: Vec<f64> = wheel_x.iter().flatten().copied().collect();
        let mut grid_w = Vec::with_capacity(m + 1);
        for i in 0..=m {
            points.push(if i == m { l } else { i as f64 * h });
            grid_w.push(if i == 0 || i == m { 0.5 * h } else { h });
        }
        let seats = if track.support.layer.is_some() {
            points.extend_from_slice(&track.sleepers);
            track.sleepers.len()
        } else {
            0
        };
        let geometry = format!(
            "{track:?} wheels {:?} top {} ppw {points_per_wavelength}",
            wheel_x
                .iter()
                .map(|w| w.map(f64::to_bits))
                .collect::<Vec<_>>(),
            top_hz.to_bits()
        );
        Ok(Self {
            plan: track.plan(&points)?,
            support: track.support.clone(),
            wheel_x,
            grid_w,
            seats,
            loads: loads.iter().map(|c| LoadCoupling::new(model, c)).collect(),
            filters: loads
                .iter()
                .map(|c| input_filter(model, c.payload_kg))
                .collect(),
            wheel: model.wheel_roughness.clone(),
            geometry,
        })
    }

    /// Grid points along the rail (both ends included).
    pub fn grid_len(&self) -> usize {
        self.grid_w.len()
    }

    /// Car positions planned.
    pub fn positions(&self) -> usize {
        self.wheel_x.len()
    }

    /// The band velocities of every car position (outer), load and speed (inner, m/s) for
    /// the bands `bands`, each integrated on a uniform grid of step at most `df_hz`:
    /// `out[(position·loads + load)·speeds.len() + s][band]` (for one position
    /// `out[load·speeds.len() + s][band]`). The rail's input `G_r` (and a wheel roughness's
    /// `G_w`, planned with the field) is filtered by the load's contact filter.
    ///
    /// It is [`NoiseField::basis`] (the factorisations) then
    /// [`NoiseField::band_velocities_with`] (per load and speed), the same arithmetic in the
    /// same order whether the basis is computed here or shared.
    pub fn band_velocities(
        &self,
        model: &Model,
        bands: &[Band],
        df_hz: f64,
        speeds: &[f64],
    ) -> Result<Vec<Vec<BandVelocities>>> {
        let basis = self.basis(bands, df_hz)?;
        self.band_velocities_with(model, &basis, bands, df_hz, speeds)
    }

    /// What [`NoiseField::basis`] depends on, as text: the track (its `Debug` text, every
    /// float in its shortest round-trip form), the bits of the wheels' positions, of the band
    /// top and of the points per wavelength the rail grid was planned for (the planned points
    /// follow from these), and the bits of the bands and of `df_hz` (the frequency grid). Two
    /// fields with one key have bases equal bit for bit.
    pub fn basis_key(&self, bands: &[Band], df_hz: f64) -> String {
        let bits: Vec<[u64; 3]> = bands
            .iter()
            .map(|b| [b.0.to_bits(), b.1.to_bits(), b.2.to_bits()])
            .collect();
        format!("{} bands {bits:?} df {}", self.geometry, df_hz.to_bits())
    }

    /// The part of the field that depends on neither the load nor the speed, on the band
    /// grids of `bands` (step at most `df_hz`): per frequency, from one factorisation of the
    /// track and four solves, the receptances among the wheels `α(x_i, x_j)` and the three
    /// Hermitian 4×4 Gram matrices `M_jk = Σ_t w_t·conj(α(x_t, x_j))·α(x_t, x_k)` of the rail
    /// grid (trapezoid weights), the wheels (weight 1) and the rail seats (weight
    /// `|u_s/u_r|²`, the sleeper transmissibility), about 1 KB per frequency and car
    /// position (one factorisation and four solves per position serve them all).
    /// Frequencies are solved in ordered chunks ([`par_frequencies`]), so the bits do not
    /// depend on the number of threads.
    pub fn basis(&self, bands: &[Band], df_hz: f64) -> Result<NoiseBasis> {
        check_df(df_hz)?;
        let freqs: Vec<f64> = bands.iter().flat_map(|&b| band_grid(b, df_hz)).collect();
        let at = par_frequencies(&freqs, |chunk| self.basis_chunk(chunk))?;
        Ok(NoiseBasis {
            key: self.basis_key(bands, df_hz),
            at,
        })
    }

    /// [`NoiseField::band_velocities`] from a basis of this field, bands and grid (the one
    /// [`NoiseField::basis`] gives, or one shared by a field of the same
    /// [`NoiseField::basis_key`]): per frequency and per load the 4×4 coupled solve of each
    /// speed and the quadratic forms of the Grams, then the band integrals. A basis of
    /// another key is refused.
    pub fn band_velocities_with(
        &self,
        model: &Model,
        basis: &NoiseBasis,
        bands: &[Band],
        df_hz: f64,
        speeds: &[f64],
    ) -> Result<Vec<Vec<BandVelocities>>> {
        check_df(df_hz)?;
        if basis.key != self.basis_key(bands, df_hz) {
            return Err(Error::Failure {
                what: "noise field",
                detail: "the basis given was computed for another track, car position or \
                         band grid"
                    .to_string(),
            });
        }
        let grids: Vec<Vec<f64>> = bands.iter().map(|&b| band_grid(b, df_hz)).collect();
        let freqs: Vec<f64> = grids.iter().flatten().copied().collect();
        let np = self.positions();
        // unit[k][p]: frequency k, car position p
        let unit: Vec<Vec<Vec<[f64; 3]>>> = {
            use rayon::prelude::*;
            freqs
                .par_iter()
                .zip(basis.at.par_chunks(np))
                .with_min_len(16)
                .map(|(&f, b)| {
                    (0..np)
                        .map(|p| self.at_frequency(f, p, &b[p], speeds))
                        .collect::<Result<Vec<_>>>()
                })
                .collect::<Result<_>>()?
        };
        let cases = self.loads.len() * speeds.len();
        let mut out = vec![Vec::with_capacity(bands.len()); np * cases];
        let mut k0 = 0;
        for (b, grid) in bands.iter().zip(&grids) {
            let n = grid.len();
            for (pc, case) in out.iter_mut().enumerate() {
                let (p, c) = (pc / cases, pc % cases);
                let v = speeds[c % speeds.len()];
                let load = c / speeds.len();
                let fl = &self.filters[load];
                let mut sums = [0.0; 3];
                for (i, &f) in grid.iter().enumerate() {
                    let w = if i == 0 || i + 1 == n { 0.5 } else { 1.0 };
                    let step = (grid[n - 1] - grid[0]) / (n - 1) as f64;
                    let g = (2.0 * PI * f).powi(2) * fl.temporal_psd(&model.irregularity, f, v);
                    for (s, u) in sums.iter_mut().zip(unit[k0 + i][p][c]) {
                        *s += w * step * g * u;
                    }
                    // the wheels' own roughness: per unit PSD of each, after the cases
                    if let Some(wr) = &self.wheel {
                        let g = (2.0 * PI * f).powi(2) * fl.temporal_psd(wr, f, v);
                        for (s, u) in sums.iter_mut().zip(unit[k0 + i][p][cases + load]) {
                            *s += w * step * g * u;
                        }
                    }
                }
                for s in sums {
                    finite_or_err(s, b.0, "band velocity")?;
                }
                case.push(BandVelocities {
                    band_hz: b.0,
                    rail_integral_m3_per_s2: sums[0],
                    wheel_sum_m2_per_s2: sums[1],
                    sleeper_sum_m2_per_s2: (self.seats > 0).then_some(sums[2]),
                });
            }
            k0 += n;
        }
        Ok(out)
    }

    /// [`NoiseField::basis`] at the frequencies `freqs`: one factorisation per frequency
    /// (in lanes) and the solves from every position's four wheels to every planned point;
    /// `out[k·positions + p]`.
    fn basis_chunk(&self, freqs: &[f64]) -> Result<Vec<BasisAt>> {
        let w0 = 4 * self.positions();
        let targets: Vec<usize> = (0..w0 + self.grid_w.len() + self.seats).collect();
        let sources: Vec<usize> = (0..w0).collect();
        let mut fact = FactoredLanes::empty(&self.plan);
        let mut out = Vec::with_capacity(freqs.len() * self.positions());
        let mut k = 0;
        fact.for_each_receptances(freqs, &sources, &targets, |rows| {
            let omega = 2.0 * PI * freqs[k];
            let seat_ratio = self.support.sleeper_transmissibility(omega);
            for p in 0..self.positions() {
                let rows = &rows[4 * p..4 * p + 4];
                let ar: [[C64; 4]; 4] =
                    std::array::from_fn(|i| std::array::from_fn(|j| rows[j][4 * p + i]));
                let grams = self.grams(rows, p, seat_ratio);
                out.push(BasisAt { ar, grams });
            }
            k += 1;
        })?;
        Ok(out)
    }

    /// Per (load, speed), at frequency `f` for car position `p` from its basis `b`: `[Σ_x w|u|², Σ_j|u_j|²,
    /// Σ_i|u_s,i|²]` per unit irregularity at wheel 1 (m³, m², m² per m² of irregularity);
    /// with a wheel roughness, then per load the same sums of `Σ_j|t_j(x)|²`, the response
    /// to a unit roughness at each wheel alone, summed in power over the wheels.
    fn at_frequency(&self, f: f64, p: usize, b: &BasisAt, speeds: &[f64]) -> Result<Vec<[f64; 3]>> {
        let omega = 2.0 * PI * f;
        let wheel_x = &self.wheel_x[p];
        let (ar, grams) = (&b.ar, &b.grams);
        let mut out = Vec::with_capacity(self.loads.len() * speeds.len());
        for load in &self.loads {
            let aw = load.wheelset_receptance(omega)?;
            for &v in speeds {
                let r: [C64; 4] = std::array::from_fn(|j| {
                    C64::from_polar(1.0, omega * (wheel_x[j] - wheel_x[0]) / v)
                });
                let fj = contact_forces(ar, &aw, load.k_h, &r).ok_or_else(|| Error::Numerical {
                    what: "wheel–rail coupled solve",
                    frequency_hz: f,
                    detail: format!("singular coupled matrix for load {}", load.name),
                })?;
                out.push(Self::sums(grams, &fj));
            }
        }
        if self.wheel.is_some() {
            for load in &self.loads {
                let aw = load.wheelset_receptance(omega)?;
                let mut acc = [0.0; 3];
                for j in 0..4 {
                    let mut r = [C64::new(0.0, 0.0); 4];
                    r[j] = C64::new(1.0, 0.0);
                    let fj =
                        contact_forces(ar, &aw, load.k_h, &r).ok_or_else(|| Error::Numerical {
                            what: "wheel–rail coupled solve",
                            frequency_hz: f,
                            detail: format!("singular coupled matrix for load {}", load.name),
                        })?;
                    for (a, s) in acc.iter_mut().zip(Self::sums(grams, &fj)) {
                        *a += s;
                    }
                }
                out.push(acc);
            }
        }
        Ok(out)
    }

    /// `[Σ_x w|u|², Σ_j|u_j|², Σ_i|u_s,i|²]` of the rail displacement `u(x) = −Σ_j α(x,
    /// x_j)·F_j` under the contact forces `fj`, as the quadratic forms `F^H·M·F` of
    /// [`NoiseField::grams`] (`M` of this frequency, the same for every load and speed).
    fn sums(grams: &[Gram; 3], fj: &[C64; 4]) -> [f64; 3] {
        grams.map(|m| {
            let mut acc = 0.0;
            for j in 0..4 {
                let mf: C64 = (0..4).map(|k| m[j][k] * fj[k]).sum();
                acc += (fj[j].conj() * mf).re;
            }
            acc
        })
    }

    /// The Hermitian 4×4 matrices `M_jk = Σ_t w_t·conj(α(x_t, x_j))·α(x_t, x_k)` of the rail
    /// grid (trapezoid weights), the wheel points of car position `p` (weight 1) and the rail
    /// seats (weight `|u_s/u_r|²` of `seat_ratio`; zero without a sleeper layer), from
    /// `rows[j][t] = α(x_t, x_j)`, `j` position `p`'s wheels: `|Σ_j α_j F_j|²` summed over the points is `F^H·M·F`, so the sums over the
    /// points are formed once per frequency, not once per load and speed.
    fn grams(&self, rows: &[Vec<C64>], p: usize, seat_ratio: Option<C64>) -> [Gram; 3] {
        let (w0, g0) = (
            4 * self.positions(),
            4 * self.positions() + self.grid_w.len(),
        );
        let gram = |points: &mut dyn Iterator<Item = (usize, f64)>| -> Gram {
            let mut m = [[C64::new(0.0, 0.0); 4]; 4];
            for (t, w) in points {
                let a: [C64; 4] = std::array::from_fn(|j| rows[j][t]);
                for j in 0..4 {
                    let wa = a[j].conj() * w;
                    for k in j..4 {
                        m[j][k] += wa * a[k];
                    }
                }
            }
            // the lower triangle from the upper one, the diagonal real
            std::array::from_fn(|j| {
                std::array::from_fn(|k| match k.cmp(&j) {
                    std::cmp::Ordering::Greater => m[j][k],
                    std::cmp::Ordering::Equal => C64::new(m[j][j].re, 0.0),
                    std::cmp::Ordering::Less => m[k][j].conj(),
                })
            })
        };
        let rail = gram(&mut self.grid_w.iter().enumerate().map(|(i, &w)| (w0 + i, w)));
        let wheels = gram(&mut (4 * p..4 * p + 4).map(|t| (t, 1.0)));
        let seats = match seat_ratio {
            Some(r) => {
                let w = r.norm_sqr();
                gram(&mut (0..self.seats).map(|i| (g0 + i, w)))
            }
            None => [[C64::new(0.0, 0.0); 4]; 4],
        };
        [rail, wheels, seats]
    }
}

/// A Hermitian 4×4 matrix of [`NoiseField::grams`].
type Gram = [[C64; 4]; 4];

/// The load- and speed-independent part of a [`NoiseField`] at one frequency.
#[derive(Debug, Clone)]
struct BasisAt {
    /// `α(x_i, x_j)` among the four wheels, m/N.
    ar: [[C64; 4]; 4],
    /// The Gram matrices of the rail grid, the wheels and the rail seats.
    grams: [Gram; 3],
}

/// The load- and speed-independent part of a [`NoiseField`] on a band grid
/// ([`NoiseField::basis`]): per frequency the receptances among the wheels and the Gram
/// matrices of each car position, about 1 KB per frequency and position. It serves every
/// field of the same
/// [`NoiseField::basis_key`] (the same track, wheels, rail grid and band grid), whatever its
/// loads and speeds.
#[derive(Debug, Clone)]
pub struct NoiseBasis {
    /// [`NoiseField::basis_key`] of the field and band grid it was computed for.
    key: String,
    /// Per frequency of the concatenated band grids.
    at: Vec<BasisAt>,
}

impl NoiseBasis {
    /// The [`NoiseField::basis_key`] it was computed for.
    pub fn key(&self) -> &str {
        &self.key
    }

    /// Frequencies it holds.
    pub fn len(&self) -> usize {
        self.at.len()
    }

    /// Whether it holds no frequency.
    pub fn is_empty(&self) -> bool {
        self.at.is_empty()
    }
}

/// A band integral's frequency step must be finite and > 0 Hz.
fn check_df(df_hz: f64) -> Result<()> {
    if !(df_hz.is_finite() && df_hz > 0.0) {
        return Err(InvalidInput::new("df_hz", "must be finite and > 0", df_hz).into());
    }
    Ok(())
}

/// The uniform grid of a band `(centre, lo, hi)` with step at most `df_hz`: `lo + i·d`,
/// `d = (hi − lo)/n`, `n = ⌈(hi − lo)/df⌉` (at least 2), `i = 0..=n`.
pub fn band_grid((_, lo, hi): Band, df_hz: f64) -> Vec<f64> {
    let n = (((hi - lo) / df_hz).ceil() as usize).max(2);
    let d = (hi - lo) / n as f64;
    (0..=n).map(|i| lo + i as f64 * d).collect()
}
