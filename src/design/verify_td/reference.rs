//! The frequency model's reference for the time-domain check: the expectation of the Welch
//! estimate on its bins ([`fd_on_welch_bins`]), the Hann window's spectral kernel, the car
//! positions it averages over and the check of their geometry up front.

use crate::error::{InvalidInput, Result};
use crate::numerics::lanes::W;
use crate::physics::contact_filter::InputFilter;
use crate::physics::coupled::{
    finite_or_err, incoherent_gain, speed_transfer, Coupled, MultiCoupled,
};
use crate::physics::model::{LoadCase, Model};
use crate::physics::spectra::Spectrum;
use crate::physics::timedomain::{Observation, Plan, Setting};
use crate::physics::track::{lane_groups, Track};
use crate::physics::vehicle::Mat4;
use crate::C64;

/// The doubling of [`fd_on_welch_bins`] stops when the band mean moves by less than this, dB.
pub const FD_POSITIONS_TOL_DB: f64 = 0.1;
/// Most car positions [`fd_on_welch_bins`] averages.
pub const MAX_FD_POSITIONS: usize = 256;
/// First count of car positions of [`fd_on_welch_bins`].
pub const FIRST_FD_POSITIONS: usize = 8;
/// Half-width of the Hann kernel of [`fd_on_welch_bins`], Welch bins: beyond 4 bins the
/// periodic Hann window's spectral kernel `|W|²` is below −40 dB of its peak (side lobes fall
/// 18 dB per octave from −31.5 dB).
pub const KERNEL_HALF_BINS: usize = 4;

/// The frequency model's reference on the Welch bins: the expectation of the Welch estimate.
#[derive(Debug, Clone, PartialEq)]
pub struct FdOnBins {
    /// PSD per Welch bin, m²/Hz.
    pub psd: Vec<f64>,
    /// Car positions averaged.
    pub positions: usize,
    /// Whether doubling the positions last changed the band mean by less than
    /// [`FD_POSITIONS_TOL_DB`] (always true for the standing car: one position).
    pub converged: bool,
}

/// The spectral kernel `|W(u)|²` of the periodic Hann window of `segment` samples
/// (`w_i = ½ − ½cos(2πi/segment)`, [`crate::physics::timedomain::welch::Welch`]'s window) at
/// `u = m/sub` Welch bins, `m = 0..=half_bins·sub` (it is even in `u`); unnormalised.
pub fn hann_kernel(segment: usize, sub: usize, half_bins: usize) -> Vec<f64> {
    let window: Vec<f64> = (0..segment)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / segment as f64).cos())
        .collect();
    // four offsets side by side (independent recurrences, each with its own bits)
    const SIDE: usize = 4;
    let count = half_bins * sub + 1;
    let mut out = Vec::with_capacity(count);
    for m0 in (0..count).step_by(SIDE) {
        let lanes = SIDE.min(count - m0);
        let (mut si, mut co) = ([0.0; SIDE], [0.0; SIDE]);
        for l in 0..lanes {
            let u = (m0 + l) as f64 / sub.max(1) as f64;
            (si[l], co[l]) = (-2.0 * std::f64::consts::PI * u / segment as f64).sin_cos();
        }
        let (mut zr, mut zi) = ([1.0; SIDE], [0.0; SIDE]);
        let (mut sr, mut sim) = ([0.0; SIDE], [0.0; SIDE]);
        for &w in &window {
            for l in 0..SIDE {
                sr[l] += w * zr[l];
                sim[l] += w * zi[l];
                let nr = zr[l] * co[l] - zi[l] * si[l];
                zi[l] = zr[l] * si[l] + zi[l] * co[l];
                zr[l] = nr;
            }
        }
        out.extend((0..lanes).map(|l| sr[l] * sr[l] + sim[l] * sim[l]));
    }
    out
}

/// The expectation of the Welch estimate at the bins centred on the points `centres` of a
/// uniform fine grid (`sub` points a bin, [`hann_kernel`] of `half = kernel.len() − 1`
/// points), from the PSD `fine` on that grid: `Σ_m κ_m G_{c+m} / Σ_m κ_m` over
/// `|m| ≤ half`, renormalised over the points at or after `first_valid` (a grid point at or
/// below 0 Hz has no PSD). Each centre needs `half` points on either side.
pub fn welch_expectation(
    kernel: &[f64],
    fine: &[f64],
    first_valid: usize,
    centres: &[usize],
) -> Vec<f64> {
    let half = kernel.len().saturating_sub(1);
    centres
        .iter()
        .map(|&c| {
            let (mut acc, mut norm) = (0.0, 0.0);
            for m in 0..=2 * half {
                let Some(j) = (c + m).checked_sub(half) else {
                    continue;
                };
                if j < first_valid || j >= fine.len() {
                    continue;
                }
                let k = kernel[m.abs_diff(half)];
                acc += k * fine[j];
                norm += k;
            }
            if norm > 0.0 {
                acc / norm
            } else {
                0.0
            }
        })
        .collect()
}

/// Which car positions the analysed record covers, for the frequency model's reference.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Sweep {
    /// The standing car (`fixed`): the case itself.
    One,
    /// The car and the observation point together across one period of the track (a bay of
    /// a regular layout, or the cell of a patterned one): offsets `(p/n − ½)·period`.
    Period(f64),
    /// The car along the analysed record, weighted as the Welch estimate weights the record's
    /// samples (`Σ_s w(i − s·hop)²` over its segments `s`, Hann window `w`): offsets
    /// `from + i·step_m` at sample `i` of the record; the observation point with the car, or
    /// fixed on the rail (`obs_fixed`).
    Travel {
        from: f64,
        step_m: f64,
        segment: usize,
        segments: usize,
        obs_fixed: bool,
    },
}

/// The period of the track along which the car runs, m: the spacing of a regular layout,
/// the cell of a patterned one ([`crate::physics::periodic::super_cell_ends`]), `None` for an
/// aperiodic layout.
pub fn track_period(model: &Model) -> Option<f64> {
    let lay = &model.layout;
    let Some(xs) = &lay.positions_m else {
        return Some(lay.spacing());
    };
    let a = lay.length_m / xs.len().max(1) as f64;
    let regular = xs
        .iter()
        .enumerate()
        .all(|(i, &x)| (x - (i as f64 + 0.5) * a).abs() <= 1e-9 * lay.length_m);
    if regular {
        return Some(a);
    }
    match crate::physics::periodic::super_cell_ends(xs, lay.length_m) {
        Some(crate::physics::periodic::PeriodicEnds::Cell { right, .. }) => {
            Some(right.iter().sum())
        }
        _ => None,
    }
}

fn sweep_of(model: &Model, plan: &Plan) -> Sweep {
    let x_v = model.vehicle_x();
    let travel = |obs_fixed: bool| {
        let t0 = plan.lead_in_steps as f64 * plan.dt;
        let v = plan.config.speed_m_per_s;
        let car0 = plan.wheel_x0[0] - model.vehicle.wheelset_offsets()[0];
        // the segments Welch::add takes from the record after the lead-in
        let len = (plan.steps + 1).saturating_sub(plan.lead_in_steps);
        let segments = if len >= plan.segment {
            (len - plan.segment) / (plan.segment / 2) + 1
        } else {
            0
        };
        Sweep::Travel {
            from: car0 + v * t0 - x_v,
            step_m: v * plan.dt,
            segment: plan.segment,
            segments,
            obs_fixed,
        }
    };
    match (plan.config.setting, plan.config.observation) {
        (Setting::Fixed, _) => Sweep::One,
        (Setting::Moving, Observation::OnRail) => travel(true),
        (Setting::Moving, Observation::WithCar) => match track_period(model) {
            Some(p) => Sweep::Period(p),
            None => travel(false),
        },
    }
}

/// The steps a travelling sweep covers: `segments` segments of `segment` steps, each
/// starting half a segment after the one before.
fn travel_steps(segment: usize, segments: usize) -> usize {
    (segments.max(1) - 1) * (segment / 2) + segment
}

impl Sweep {
    /// The nodes of `n` positions not in the `n/2` set (all of them for the first set):
    /// `(car offset, observation offset or None for fixed, raw weight)`.
    fn nodes(&self, n: usize, first: bool) -> Vec<(f64, Option<f64>, f64)> {
        match *self {
            Sweep::One => vec![(0.0, Some(0.0), 1.0)],
            Sweep::Period(p) => (0..n)
                .filter(|q| first || q % 2 == 1)
                .map(|q| {
                    let off = (q as f64 / n as f64 - 0.5) * p;
                    (off, Some(off), 1.0)
                })
                .collect(),
            Sweep::Travel {
                from,
                step_m,
                segment,
                segments,
                obs_fixed,
            } => {
                let hop = segment / 2;
                let covered = travel_steps(segment, segments);
                let hann =
                    |x: f64| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * x / segment as f64).cos();
                (0..=n)
                    .filter(|q| first || q % 2 == 1)
                    .map(|q| {
                        let i = covered as f64 * q as f64 / n as f64;
                        let w: f64 = (0..segments)
                            .map(|s| i - (s * hop) as f64)
                            .filter(|&x| (0.0..segment as f64).contains(&x))
                            .map(|x| hann(x).powi(2))
                            .sum();
                        let off = from + i * step_m;
                        (off, (!obs_fixed).then_some(off), w)
                    })
                    .collect()
            }
        }
    }

    /// The car offsets at both ends of the sweep (the geometry to check up front).
    fn ends(&self) -> Vec<(f64, Option<f64>)> {
        match *self {
            Sweep::One => vec![(0.0, Some(0.0))],
            Sweep::Period(p) => vec![(-0.5 * p, Some(-0.5 * p)), (0.5 * p, Some(0.5 * p))],
            Sweep::Travel {
                from,
                step_m,
                segment,
                segments,
                obs_fixed,
            } => {
                let covered = travel_steps(segment, segments);
                [from, from + covered as f64 * step_m]
                    .into_iter()
                    .map(|o| (o, (!obs_fixed).then_some(o)))
                    .collect()
            }
        }
    }
}

/// Check up front (before any simulation) that the frequency model accepts every car
/// position [`fd_on_welch_bins`] will use for `plan`. A car moved off the rail by the
/// averaging across one period names `--sleepers` (the period is the spacing `L/N`).
pub fn check_fd_reference(model: &Model, plan: &Plan, load: &LoadCase) -> Result<()> {
    let sweep = sweep_of(model, plan);
    let (x_v, x_o) = (model.vehicle_x(), model.observation_x());
    for (off, obs) in sweep.ends() {
        let xo = x_o + obs.unwrap_or(0.0);
        if let Err(e) = Coupled::new(model, x_v + off, &[xo], std::slice::from_ref(load)) {
            return Err(match (e, sweep) {
                (crate::error::Error::Invalid(i), Sweep::Period(p)) => InvalidInput::new(
                    "--sleepers",
                    format!(
                        "must keep the car on the rail while the frequency-model reference \
                         moves it across one period of the track ({p:.3} m): {} {}",
                        i.field, i.rule
                    ),
                    model.layout.sleepers,
                )
                .into(),
                (e, _) => e,
            });
        }
    }
    Ok(())
}

/// The frequency model's reference for `plan`'s Welch PSD on its bins `freqs` (ascending
/// multiples of the bin `1/(segment·dt)`): the expectation of the Welch estimate, averaged
/// over the car positions the analysed record covers.
///
/// - **Kernel.** The Welch estimate of a process of PSD `G` has the expectation
///   `∫ G(ν)·κ(f − ν) dν` with `κ = |W|²/(f_s Σw²)` the spectral kernel of the periodic Hann
///   window `W(ν) = Σ_i w_i e^{−2πiνiΔt}` (MODEL.md §8; the one-sided factor 2 matches the
///   one-sided `G`). Here `κ` is taken over ±[`KERNEL_HALF_BINS`] bins, renormalised to unit
///   sum, on a sub-grid of step at most a quarter of the wheel-phase comb spacing
///   `V/(x₁ − x₄)` (≈ 1 Hz, which a point value would alias). A box over each bin would
///   bias sharp peaks by 0.4–0.5 dB.
/// - **Positions.** The standing car (`fixed`): the case itself. The car running with the
///   observation point (`moving`, `car`): the mean over car positions across one period of
///   the track (a bay, or the cell of a patterned layout; the car samples every position of
///   it), or along the analysed record (weighted as below) on an aperiodic layout. The observation point fixed on
///   the rail (`moving`, `rail`): the frequency model's PSD at that point with the car at the
///   positions the analysed record covers, each weighted as the Welch estimate weights its
///   time (`Σ_s w²` over the segments that hold it: the record's last samples that fill no
///   segment count for nothing, its ends little). The count
///   starts at [`FIRST_FD_POSITIONS`] and doubles until the band mean of the result moves by
///   less than [`FD_POSITIONS_TOL_DB`] (at most [`MAX_FD_POSITIONS`]); [`FdOnBins`] reports it.
///
/// - **Rows.** The wheel phases vary on the comb's scale, the transfer rows `t_j` (speed-free)
///   on the scale of the rail's resonances. Where the fine grid is finer than
///   [`FD_ROWS_STEP_HZ`] the rows are solved on a grid of that step at most and interpolated
///   to each fine point (Catmull–Rom per complex entry, as the objective's grid curves
///   interpolate them); the phases, `G_r` and the wheel roughness stay exact at each fine
///   point. Against the rows solved at every fine point: 1e-5 dB on the default study's
///   top counts, 3e-3 dB on its most resonant count (N = 79; tests/timedomain).
///
/// `model` is the planned model (its count and car), `load` the plan's load case.
pub fn fd_on_welch_bins(
    model: &Model,
    plan: &Plan,
    load: &LoadCase,
    freqs: &[f64],
) -> Result<FdOnBins> {
    fd_on_welch_bins_rows_at(model, plan, load, freqs, FD_ROWS_STEP_HZ)
}

/// [`fd_on_welch_bins`] with the transfer rows solved on a grid of step at most
/// `rows_step_hz` and interpolated between (`0`: solved at every point of the fine grid, the
/// exact reference of the interpolation; `tests/timedomain/fd_reference.rs` compares the two).
pub fn fd_on_welch_bins_rows_at(
    model: &Model,
    plan: &Plan,
    load: &LoadCase,
    freqs: &[f64],
    rows_step_hz: f64,
) -> Result<FdOnBins> {
    use rayon::prelude::*;
    let (x_v, x_o) = (model.vehicle_x(), model.observation_x());
    let speed = plan.config.speed_m_per_s;
    let Some(&f_first) = freqs.first() else {
        return Ok(FdOnBins {
            psd: Vec::new(),
            positions: 0,
            converged: true,
        });
    };
    let ns = plan.segment;
    let bin = 1.0 / (ns as f64 * plan.dt);
    let span = plan.wheel_x0[0] - plan.wheel_x0[3];
    let comb = speed / span;
    let sub = ((bin / (0.25 * comb)).ceil() as usize).clamp(1, 256);
    let half = KERNEL_HALF_BINS * sub;
    let h = bin / sub as f64;
    // the fine grid: bin centres on grid points, ±half points around the outer bins
    let centre: Vec<usize> = freqs
        .iter()
        .map(|&f| (((f - f_first) / bin).round() as usize) * sub + half)
        .collect();
    let len = centre.last().copied().unwrap_or(half) + half + 1;
    let grid: Vec<f64> = (0..len)
        .map(|j| f_first + (j as f64 - half as f64) * h)
        .collect();
    let first_pos = grid.iter().position(|&f| f > 0.0).unwrap_or(len);
    let positive = &grid[first_pos..];
    let kernel = hann_kernel(ns, sub, KERNEL_HALF_BINS);
    let convolve = |mean: &[f64]| welch_expectation(&kernel, mean, first_pos, &centre);
    let sweep = sweep_of(model, plan);
    let track = Track::from_model(model);
    // the load's contact filter (MODEL.md §10; none by default: the bits of `G_r`), as the
    // time-domain profiles are filtered
    let filter = crate::physics::contact::input_filter(model, load.payload_kg);
    let temporal: Vec<f64> = positive
        .iter()
        .map(|&f| filter.temporal_psd(&model.irregularity, f, speed))
        .collect();
    let wheel = model.wheel_roughness.as_ref().map(|w| (w, &filter));
    let coarse = CoarseGrid::new(&grid, first_pos, h, rows_step_hz);
    // every car position of a set on one track plan, factorised once per frequency
    // (`MultiCoupled`), the frequencies in chunks of whole lane groups over the threads
    let eval = |nodes: Vec<(f64, Option<f64>, f64)>| -> Result<(Vec<f64>, f64)> {
        let wsum: f64 = nodes.iter().map(|n| n.2).sum();
        let kept: Vec<(f64, Option<f64>, f64)> = nodes.into_iter().filter(|n| n.2 > 0.0).collect();
        let mut acc = vec![0.0; len];
        if kept.is_empty() {
            return Ok((acc, wsum));
        }
        let xv: Vec<f64> = kept.iter().map(|n| x_v + n.0).collect();
        let xo: Vec<f64> = kept.iter().map(|n| x_o + n.1.unwrap_or(0.0)).collect();
        let mc = MultiCoupled::with_track(&track, model, &xv, &xo, std::slice::from_ref(load))?;
        let parts: Vec<Vec<f64>> = match &coarse {
            None => positive
                .par_chunks(FD_CHUNK)
                .zip(temporal.par_chunks(FD_CHUNK))
                .map(|(fs, gr)| fd_chunk(&mc, &kept, speed, (fs, gr), wheel))
                .collect::<Result<_>>()?,
            Some(c) => {
                // the rows on the coarse grid, then every fine point from them
                let rows: Vec<Vec<[C64; 4]>> = c
                    .freqs
                    .par_chunks(FD_CHUNK)
                    .map(|fs| rows_chunk(&mc, kept.len(), fs))
                    .collect::<Result<_>>()?;
                let rows: Vec<[C64; 4]> = rows.into_iter().flatten().collect();
                positive
                    .par_chunks(FD_CHUNK)
                    .zip(temporal.par_chunks(FD_CHUNK))
                    .enumerate()
                    .map(|(ci, (fs, gr))| {
                        let j0 = first_pos + ci * FD_CHUNK;
                        fd_chunk_interpolated(&mc, &kept, speed, (fs, gr), wheel, c, &rows, j0)
                    })
                    .collect::<Result<_>>()?
            }
        };
        for (a, v) in acc[first_pos..].iter_mut().zip(parts.into_iter().flatten()) {
            *a = v;
        }
        Ok((acc, wsum))
    };
    let band_mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let mut n = if sweep == Sweep::One {
        1
    } else {
        FIRST_FD_POSITIONS
    };
    let (mut acc, mut wsum) = eval(sweep.nodes(n, true))?;
    let scaled = |acc: &[f64], w: f64| acc.iter().map(|a| a / w).collect::<Vec<_>>();
    let mut result = convolve(&scaled(&acc, wsum));
    let mut converged = sweep == Sweep::One;
    while !converged && 2 * n <= MAX_FD_POSITIONS {
        let (extra, w) = eval(sweep.nodes(2 * n, false))?;
        for (a, e) in acc.iter_mut().zip(extra) {
            *a += e;
        }
        wsum += w;
        n *= 2;
        let next = convolve(&scaled(&acc, wsum));
        let change_db = 10.0 * (band_mean(&next) / band_mean(&result)).log10();
        converged = change_db.abs() < FD_POSITIONS_TOL_DB;
        result = next;
    }
    Ok(FdOnBins {
        psd: result,
        positions: n,
        converged,
    })
}

/// Frequencies per parallel chunk of [`fd_on_welch_bins`] (whole lane groups).
const FD_CHUNK: usize = 8 * W;

/// Largest step, Hz, of the grid on which [`fd_on_welch_bins`] solves the transfer rows when
/// its fine grid is finer: the objective's default grid step (`df_hz`), on which the
/// objective's own grid curves interpolate the same rows (Catmull–Rom).
pub const FD_ROWS_STEP_HZ: f64 = 1.0;

/// The grid of [`fd_on_welch_bins`]'s transfer rows when the fine grid (step `h`, about a
/// quarter of the wheel-phase comb, fine for the phases) is finer than
/// [`FD_ROWS_STEP_HZ`]: every `r`-th fine point from `j0 = first_pos − r` on (extended below
/// the fine grid where it starts above 0 Hz), two more past its end, so that every fine point
/// `j ≥ first_pos` lies in a coarse interval with a coarse point on either side of it.
///
/// The rows `t_j` are smooth at this step (their phase moves about 0.04 rad/Hz along 18 m of
/// rail at 1 kHz; a pinned–pinned peak of the pads' damping is tens of Hz wide); the wheel
/// phases `e^{iω(x_j − x_1)/V}`, which are not, are taken exactly at every fine point.
struct CoarseGrid {
    /// Fine points per coarse interval.
    r: usize,
    /// The fine index of coarse point 0 (below the fine grid's first point when that is
    /// positive).
    j0: isize,
    /// The coarse frequencies, Hz (all positive).
    freqs: Vec<f64>,
}

impl CoarseGrid {
    /// Coarse points `r = ⌊step/h⌋` fine points apart; `None` where `r < 2` or where the
    /// coarse grid would reach 0 Hz (every row is then solved at every fine point).
    fn new(grid: &[f64], first_pos: usize, h: f64, step: f64) -> Option<Self> {
        let r = (step / h).floor() as usize;
        if r < 2 || first_pos >= grid.len() {
            return None;
        }
        let j0 = first_pos as isize - r as isize;
        let count = (grid.len() - 1 - first_pos) / r + 4;
        let f0 = grid[0];
        let freqs: Vec<f64> = (0..count)
            .map(|i| f0 + (j0 + (i * r) as isize) as f64 * h)
            .collect();
        (freqs[0] > 0.0).then_some(Self { r, j0, freqs })
    }
}

/// The transfer rows of every position of `mc` (`np` of them) at the frequencies `fs` Hz,
/// frequency-major (`np` rows a frequency), one factorisation per lane group.
fn rows_chunk(mc: &MultiCoupled, np: usize, fs: &[f64]) -> Result<Vec<[C64; 4]>> {
    let mut ws = mc.workspace();
    let mut out = vec![[C64::new(0.0, 0.0); 4]; fs.len() * np];
    let mut rows = Vec::with_capacity(W);
    let load = &mc.loads[0];
    lane_groups(fs, |k, omegas| {
        mc.factor_lanes(&mut ws, omegas)?;
        let a_w = omegas
            .iter()
            .map(|&w| Ok(vec![load.wheelset_receptance(w)?]))
            .collect::<Result<Vec<Vec<Mat4>>>>()?;
        for p in 0..np {
            rows.clear();
            mc.position_transfers_lanes(&mut ws, p, &a_w, &mut rows)?;
            for (i, t) in rows.iter().enumerate() {
                out[(k + i) * np + p] = *t;
            }
        }
        Ok(())
    })?;
    Ok(out)
}

/// [`fd_chunk`] with each position's rows interpolated (Catmull–Rom, per complex entry) from
/// the coarse grid `c` (`rows`: [`rows_chunk`]'s layout over `c.freqs`); `j0` is the fine
/// index of `fs[0]`.
#[allow(clippy::too_many_arguments)]
fn fd_chunk_interpolated(
    mc: &MultiCoupled,
    nodes: &[(f64, Option<f64>, f64)],
    speed: f64,
    fine: (&[f64], &[f64]),
    wheel: Option<(&Spectrum, &InputFilter)>,
    c: &CoarseGrid,
    rows: &[[C64; 4]],
    j0: usize,
) -> Result<Vec<f64>> {
    let np = nodes.len();
    compose(mc, nodes, speed, fine, wheel, |q, p| {
        let d = ((j0 + q) as isize - c.j0) as usize;
        let (i, s) = (d / c.r, (d % c.r) as f64 / c.r as f64);
        // Catmull–Rom weights of the points i − 1 … i + 2 at s in [0, 1)
        let (s2, s3) = (s * s, s * s * s);
        let wt = [
            0.5 * (-s + 2.0 * s2 - s3),
            0.5 * (2.0 - 5.0 * s2 + 3.0 * s3),
            0.5 * (s + 4.0 * s2 - 3.0 * s3),
            0.5 * (-s2 + s3),
        ];
        let mut t = [C64::new(0.0, 0.0); 4];
        for (m, &wm) in wt.iter().enumerate() {
            for (tj, rj) in t.iter_mut().zip(&rows[(i - 1 + m) * np + p]) {
                *tj += rj * wm;
            }
        }
        t
    })
}

/// The weighted sum over the car positions of `mc` (weights `nodes[p].2`, in position
/// order) of the rail PSD `|H|²·G_r` at the frequencies `fs` Hz (`gr`: `G_r` there), one
/// factorisation per lane group for every position; with a wheel roughness `(S_w, filter)`
/// (MODEL.md §10) plus `Σ_j|t_j|²·G_w`.
fn fd_chunk(
    mc: &MultiCoupled,
    nodes: &[(f64, Option<f64>, f64)],
    speed: f64,
    fine: (&[f64], &[f64]),
    wheel: Option<(&Spectrum, &InputFilter)>,
) -> Result<Vec<f64>> {
    let np = nodes.len();
    let rows = rows_chunk(mc, np, fine.0)?;
    compose(mc, nodes, speed, fine, wheel, |q, p| rows[q * np + p])
}

/// The weighted sum of [`fd_chunk`] from the rows `row(q, p)` of position `p` at the `q`-th
/// frequency: per frequency the positions in order, each `|H|²·G_r` (`H` the rows with the
/// wheel phases at that frequency) plus the wheel roughness's `Σ_j|t_j|²·G_w`.
fn compose(
    mc: &MultiCoupled,
    nodes: &[(f64, Option<f64>, f64)],
    speed: f64,
    (fs, gr): (&[f64], &[f64]),
    wheel: Option<(&Spectrum, &InputFilter)>,
    row: impl Fn(usize, usize) -> [C64; 4],
) -> Result<Vec<f64>> {
    let mut out = vec![0.0; fs.len()];
    for (q, (&f, &g_r)) in fs.iter().zip(gr).enumerate() {
        // as lane_groups forms the angular frequency
        let omega = 2.0 * std::f64::consts::PI * f;
        let g_w = wheel.map(|(w, fl)| fl.temporal_psd(w, f, speed));
        for (p, node) in nodes.iter().enumerate() {
            let t = row(q, p);
            let h = speed_transfer(&t, omega, speed, &mc.wheel_x[p]);
            let mut g = h.norm_sqr() * g_r;
            if let Some(gw) = g_w {
                g += incoherent_gain(&t) * gw;
            }
            out[q] += finite_or_err(g, f, "rail displacement PSD")? * node.2;
        }
    }
    Ok(out)
}
