//! The scan of one car position over speeds: the grid curves, the comb-free bound, and the
//! sub-grid search finer than the wheel-phase comb ([`Scan`]). The polish of its maxima is
//! in [`super::polish`], the certified search over speed in [`super::certify`].

use std::cell::RefCell;
use std::f64::consts::PI;

use crate::error::Result;
use crate::physics::contact_filter::InputFilter;
use crate::physics::coupled::{incoherent_gain, speed_transfer};
use crate::physics::model::Model;
use crate::C64;

use super::*;

/// `(load, speed index, grid value, grid argmax, envelope bound)`.
pub(super) type Combo = (usize, usize, f64, usize, f64);

/// One position's transfer rows on the grid, scanned over speeds.
///
/// The PSD `|Σ_j t_j e^{iω(x_j − x_1)/V}|²·G_r` is the product of a smooth part (the transfer
/// rows `t_j`, which vary on the scale of the track and vehicle resonances) and a comb (the
/// wheel phases, period `V/(x_1 − x_4)` in frequency: 1.2 Hz at 80 km/h, 0.08 Hz at 5 km/h).
/// Peaks are therefore searched on a sub-grid finer than the comb, with the smooth `t_j`
/// interpolated (Catmull–Rom) between grid points and the phases exact, and then polished
/// with exact solves by Brent. `(Σ_j |t_j|)²·G_r` bounds the PSD from above for every phase,
/// which prunes whole grid intervals and whole (load, speed) combinations.
///
/// Cost: the sub-grid is evaluated run by run (consecutive grid intervals that the
/// bound keeps), each sub-grid point once, from the interval's cubic coefficients (the
/// Catmull–Rom polynomial in `u`, Horner) and one phase recurrence along the run (reseeded
/// exactly every [`RESEED`] steps); `G_r·w` on the grid is computed once per grid speed and
/// reused by the bound and by the sub-grid points that are grid points; no allocation per
/// interval (the buffers live in [`ScanScratch`]).
pub(super) struct Scan<'a> {
    pub(super) ev: &'a Evaluator,
    pub(super) model: &'a Model,
    /// The model's contact filter per load (MODEL.md §10): the input `G_r` of load `l` is
    /// filtered by `filters[l]`.
    pub(super) filters: Vec<InputFilter>,
    /// The exact coupled solve of this position off the grid (refinements).
    pub(super) exact: &'a dyn ExactSolve,
    /// This position's wheels, m, leading first.
    pub(super) wheel_x: [f64; 4],
    /// `t[k·nl + l]`: transfer row at grid frequency k for load l.
    pub(super) t: Vec<[C64; 4]>,
    /// `(Σ_j |t_j|)²` per `t` entry (the comb-free bound without `G_r·w`).
    pub(super) tabs2: Vec<f64>,
    /// `Σ_j |t_j|²` per `t` entry, the factor of a wheel roughness's input `G_w·w` (MODEL.md
    /// §10); empty without one.
    pub(super) tsq: Vec<f64>,
    /// `t` by load and part for the grid curves ([`Scan::curves`]): `t_parts[(l·8 + c)·nf + k]`
    /// is part `c` (`re t_0, im t_0, re t_1, …, im t_3`) of `t[k·nl + l]`.
    pub(super) t_parts: Vec<f64>,
    /// `G_r·w` on the grid per grid speed: `inputs[speed index][k]`, or `[l·nf + k]` with a
    /// contact filter ([`Scan::grid_input`], [`Scan::load_input`]); with a wheel roughness
    /// `G_w·w` per load after it ([`Scan::wheel_input`]).
    pub(super) inputs: Vec<Vec<f64>>,
    /// Reused buffers (the scan is single-threaded per position).
    pub(super) scratch: RefCell<ScanScratch>,
}

/// Buffers of a [`Scan`], reused across (load, speed) scans.
#[derive(Default)]
pub(super) struct ScanScratch {
    /// `G_r·w` on the grid at a speed off the speed grid.
    pub(super) input: Vec<f64>,
    /// The sub-grid PSD of one run of grid intervals.
    pub(super) g: Vec<f64>,
    /// Per grid point: its envelope bound (with the margin) reaches the value to beat.
    pub(super) reach: Vec<bool>,
    /// The wheel phase factors of wheels 2–4 at every grid frequency ([`Scan::curves`]), by
    /// part: `phases[c·nf + k]`, `c` = re, im of wheel 2, then wheel 3, then wheel 4.
    pub(super) phases: Vec<f64>,
}

/// Sub-grid points per comb period.
pub(super) const COMB_SAMPLES: f64 = 8.0;
/// Margin on the interpolated envelope bound (the smooth part between grid points can exceed
/// its grid values near a sharp resonance).
pub(super) const BOUND_MARGIN: f64 = 1.5;
/// Sub-grid maxima polished by Brent per (load, speed) on the speed grid (the worst-speed
/// refinement between grid speeds polishes the best one only: its bracket is already the
/// winner's).
pub(super) const POLISH: usize = 3;

/// The Catmull–Rom cubic of load `l` on grid interval `k` (`k + 1 < nf`) of the transfer rows
/// `t[k·nl + l]` on a grid of `nf` frequencies, the end rows repeated at the band's ends.
pub(super) fn interval_cubic(t: &[[C64; 4]], nl: usize, nf: usize, l: usize, k: usize) -> Cubic {
    let last = nf - 1;
    let at = |i: usize| &t[i.min(last) * nl + l];
    Cubic::new(at(k.saturating_sub(1)), at(k), at(k + 1), at(k + 2))
}

impl Scan<'_> {
    pub(super) fn nl(&self) -> usize {
        self.ev.loads.len()
    }

    /// The (weighted) PSD scale `G_r(f, V)·w(f)` of load `l` (its contact filter applied).
    #[inline]
    pub(super) fn input(&self, l: usize, f: f64, v: f64) -> f64 {
        weighted_input(
            &self.model.irregularity,
            &self.filters[l],
            self.ev.env.statistic,
            f,
            v,
        )
    }

    /// `G_r·w` on the grid at speed `v` m/s, into `out`: one value per grid frequency
    /// without a contact filter (shared by the loads), else one run of the grid per load.
    pub(super) fn grid_input(&self, v: f64, out: &mut Vec<f64>) {
        out.clear();
        out.extend(grid_inputs(
            self.model,
            &self.filters,
            self.ev.env.statistic,
            &self.ev.freqs,
            v,
        ));
    }

    /// Whether the rail's grid input is one run shared by the loads (no contact filter).
    #[inline]
    fn rail_shared(&self) -> bool {
        self.filters.iter().all(|f| f.filter.is_none())
    }

    /// Load `l`'s run of the rail's grid input `G_r·w` from [`Scan::grid_input`].
    #[inline]
    pub(super) fn load_input<'b>(&self, input: &'b [f64], l: usize) -> &'b [f64] {
        let nf = self.ev.freqs.len();
        if self.rail_shared() {
            &input[..nf]
        } else {
            &input[l * nf..(l + 1) * nf]
        }
    }

    /// Load `l`'s run of the wheel roughness's grid input `G_w·w` from [`Scan::grid_input`]
    /// (after the rail's runs), `None` without a wheel roughness.
    #[inline]
    pub(super) fn wheel_input<'b>(&self, input: &'b [f64], l: usize) -> Option<&'b [f64]> {
        self.model.wheel_roughness.as_ref()?;
        let nf = self.ev.freqs.len();
        let rail = if self.rail_shared() {
            nf
        } else {
            self.nl() * nf
        };
        Some(&input[rail + l * nf..rail + (l + 1) * nf])
    }

    /// The weighted input `G_w(f, V)·w(f)` of the wheel roughness for load `l` (its contact
    /// filter applied), 0 without one.
    #[inline]
    pub(super) fn wheel_at(&self, l: usize, f: f64, v: f64) -> f64 {
        match &self.model.wheel_roughness {
            Some(w) => weighted_input(w, &self.filters[l], self.ev.env.statistic, f, v),
            None => 0.0,
        }
    }

    /// The weighted PSD of load `l` at `f` Hz and `v` m/s from the transfer row there:
    /// `|H|²·G_r·w`, plus `Σ_j|t_j|²·G_w·w` with a wheel roughness (MODEL.md §10).
    pub(super) fn psd_from_row(&self, row: &[C64; 4], l: usize, f: f64, v: f64) -> f64 {
        let omega = 2.0 * PI * f;
        let g = speed_transfer(row, omega, v, &self.wheel_x).norm_sqr() * self.input(l, f, v);
        match self.model.wheel_roughness {
            Some(_) => g + incoherent_gain(row) * self.wheel_at(l, f, v),
            None => g,
        }
    }

    /// Wheel offsets `x_j − x_1`, m.
    pub(super) fn dx(&self) -> [f64; 4] {
        let w = &self.wheel_x;
        [0.0, w[1] - w[0], w[2] - w[0], w[3] - w[0]]
    }

    /// The weighted PSD on the grid for every load at speed `v` m/s (`out[l]`) from the
    /// input `G_r·w` per grid frequency at `v` ([`Scan::grid_input`]). Phases come from one
    /// recurrence shared by the loads.
    pub(super) fn curves(&self, v: f64, input: &[f64], out: &mut [Vec<f64>]) -> Result<()> {
        let freqs = &self.ev.freqs;
        // the phases of every grid frequency (shared by the loads), then one tight loop per
        // load: the same operations in the same order as a loop over (frequency, load)
        let nf = freqs.len();
        let nl = self.nl();
        let mut scratch = self.scratch.borrow_mut();
        // every entry of `phases` and of `out` is written below: sized once, not zeroed
        let phases = &mut scratch.phases;
        phases.resize(6 * nf, 0.0);
        let mut ph = Phases::new(self.dx(), v, freqs[0], self.ev.env.df_hz);
        for k in 0..nf {
            put_phases(phases, nf, k, &ph.next_phases());
        }
        for (l, o) in out.iter_mut().enumerate() {
            o.resize(nf, 0.0);
            let t = &self.t_parts[l * 8 * nf..(l + 1) * 8 * nf];
            grid_psd(nf, t, phases, &self.load_input(input, l)[..nf], o);
            if let Some(wi) = self.wheel_input(input, l) {
                for (k, g) in o.iter_mut().enumerate() {
                    *g += self.tsq[k * nl + l] * wi[k];
                }
            }
        }
        // the first non-finite value in (frequency, load) order, as that loop would stop at
        let first = out
            .iter()
            .enumerate()
            .filter_map(|(l, o)| o.iter().position(|g| !g.is_finite()).map(|k| (k, l)))
            .min();
        if let Some((k, l)) = first {
            crate::physics::coupled::finite_or_err(out[l][k], freqs[k], "rail response PSD")?;
        }
        Ok(())
    }

    /// The statistic of a grid curve and the index of its largest value.
    pub(super) fn grid_stat(&self, g: &[f64]) -> (f64, usize) {
        self.ev.env.statistic.of_curve(&self.ev.freqs, g)
    }

    /// The comb-free bound of grid point `k` of load `l` (without the margin):
    /// `(Σ_j|t_j|)²·G_r·w`, plus `Σ_j|t_j|²·G_w·w` with a wheel roughness.
    #[inline]
    fn comb_free(&self, input: &[f64], l: usize, k: usize) -> f64 {
        let nl = self.nl();
        let g = self.tabs2[k * nl + l] * self.load_input(input, l)[k];
        match self.wheel_input(input, l) {
            Some(wi) => g + self.tsq[k * nl + l] * wi[k],
            None => g,
        }
    }

    /// Upper bound of the peak statistic of (load, speed) over the band (for band statistics,
    /// the statistic of the envelope curve, which bounds it as well).
    pub(super) fn envelope_max(&self, l: usize, input: &[f64]) -> f64 {
        if self.ev.env.statistic.is_peak() {
            (0..self.ev.freqs.len())
                .map(|k| self.comb_free(input, l, k))
                .fold(0.0, f64::max)
                * BOUND_MARGIN
        } else {
            // A band statistic is decided on the fine sub-grid in `refined`; never prune.
            f64::INFINITY
        }
    }

    /// The Catmull–Rom cubic of load `l` on grid interval `k` (`k + 1 < freqs.len()`), the
    /// end rows repeated at the band's ends.
    pub(super) fn cubic(&self, l: usize, k: usize) -> Cubic {
        interval_cubic(&self.t, self.nl(), self.ev.freqs.len(), l, k)
    }

    /// The sub-grid step for speed `v` m/s: at most the grid step, at least 8 per comb period.
    pub(super) fn sub_steps(&self, v: f64) -> usize {
        let span = (self.wheel_x[0] - self.wheel_x[3]).abs().max(1e-9);
        let period = v / span;
        ((self.ev.env.df_hz * COMB_SAMPLES / period).ceil() as usize).clamp(1, 100_000)
    }

    /// The weighted PSD of load `l` at speed `v` m/s on the sub-grid points of the run of grid
    /// intervals `ka..kb` (`m` sub-steps of `h` Hz per interval), into `g`: the point before
    /// the run (`freqs[ka] − h`), the points `freqs[k] + h·i` (`k ∈ ka..kb`, `i ∈ 0..m`), the
    /// grid point `freqs[kb]` and the point after it (`freqs[kb] + h`): `(kb − ka)·m + 3`
    /// values, `−∞` outside the band. Each point is interpolated on the grid interval it lies
    /// in (`t` exact at grid points) with exact phases (recurrence, reseeded); `input` is
    /// `G_r·w` on the grid at `v`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn run_psd(
        &self,
        l: usize,
        v: f64,
        (m, h): (usize, f64),
        (ka, kb): (usize, usize),
        input: &[f64],
        step: &[C64; 4],
        g: &mut Vec<f64>,
    ) {
        let freqs = &self.ev.freqs;
        let nl = self.nl();
        let wheel = self.wheel_input(input, l);
        let input = self.load_input(input, l);
        // with a wheel roughness (MODEL.md §10), its incoherent term: at a grid point from the
        // grid's `Σ|t_j|²` and `G_w·w`, between from the cubic's rows and `G_w·w` at `f`
        let at_grid = |g: f64, k: usize| match wheel {
            Some(wi) => g + self.tsq[k * nl + l] * wi[k],
            None => g,
        };
        let between = |g: f64, cubic: &Cubic, u: f64, f: f64| match wheel {
            Some(_) => g + cubic.sq(u) * self.wheel_at(l, f, v),
            None => g,
        };
        let last = freqs.len() - 1;
        let (lo_band, hi_band) = (freqs[0], freqs[last]);
        let inv_m = 1.0 / m as f64;
        let f_start = freqs[ka] - h;
        let mut ph = Phases::with_step(self.dx(), v, f_start, h, *step);
        let in_band = |f: f64| !(f < lo_band - 1e-12 || f > hi_band + 1e-12);
        g.clear();
        // the point before the run: on interval ka − 1 at u = (m − 1)/m
        let p = ph.next_phases();
        g.push(if ka > 0 && in_band(f_start) {
            let (cubic, u) = (self.cubic(l, ka - 1), (m - 1) as f64 * inv_m);
            between(
                cubic.h2(u, &p) * self.input(l, f_start, v),
                &cubic,
                u,
                f_start,
            )
        } else {
            f64::NEG_INFINITY
        });
        for k in ka..kb {
            // the grid point itself: the row and `G_r·w` of the grid
            let p = ph.next_phases();
            let row = &self.t[k * nl + l];
            let hh = row[0] + row[1] * p[1] + row[2] * p[2] + row[3] * p[3];
            g.push(at_grid(hh.norm_sqr() * input[k], k));
            let cubic = self.cubic(l, k);
            for i in 1..m {
                let p = ph.next_phases();
                let f = freqs[k] + h * i as f64;
                let u = i as f64 * inv_m;
                g.push(between(cubic.h2(u, &p) * self.input(l, f, v), &cubic, u, f));
            }
        }
        // the grid point kb and the point after it (on interval kb, or past the band)
        let p = ph.next_phases();
        let row = &self.t[kb * nl + l];
        let hh = row[0] + row[1] * p[1] + row[2] * p[2] + row[3] * p[3];
        g.push(at_grid(hh.norm_sqr() * input[kb], kb));
        let p = ph.next_phases();
        let f = freqs[kb] + h;
        g.push(if !in_band(f) {
            f64::NEG_INFINITY
        } else if kb < last {
            let cubic = self.cubic(l, kb);
            between(cubic.h2(inv_m, &p) * self.input(l, f, v), &cubic, inv_m, f)
        } else {
            // past the last grid point: the last row held (as the rail's term holds it)
            let hh = row[0] + row[1] * p[1] + row[2] * p[2] + row[3] * p[3];
            let g = hh.norm_sqr() * self.input(l, f, v);
            match wheel {
                Some(_) => g + self.tsq[kb * nl + l] * self.wheel_at(l, f, v),
                None => g,
            }
        });
    }

    /// The phase step `e^{i2πh(x_j − x_1)/V}` of the sub-grid step `h` at speed `v` m/s.
    pub(super) fn phase_step(&self, v: f64, h: f64) -> [C64; 4] {
        Phases::step_of(self.dx(), v, h)
    }

    /// The refined statistic of (load `l`, speed `v` m/s), skipping grid intervals whose
    /// bound cannot beat `beat`. `None` when nothing could. `input` is `G_r·w` on the grid
    /// at `v`.
    pub(super) fn refined(
        &self,
        l: usize,
        v: f64,
        beat: f64,
        polish: usize,
        input: &[f64],
    ) -> Result<Option<(f64, f64, Vec<Refinement>)>> {
        if !self.ev.env.statistic.is_peak() {
            return Ok(Some(self.band_statistic(l, v, input)));
        }
        let maxima = self.sub_grid_maxima(l, v, beat, input);
        self.polish_maxima(l, v, maxima, polish)
    }

    /// A band statistic (band rms, one-third-octave maximum) of (load `l`, speed `v`) on the
    /// comb-resolving sub-grid: `(value, frequency of the largest PSD, no refinements)`.
    pub(super) fn band_statistic(
        &self,
        l: usize,
        v: f64,
        input: &[f64],
    ) -> (f64, f64, Vec<Refinement>) {
        let stat = self.ev.env.statistic;
        let freqs = &self.ev.freqs;
        let nf = freqs.len();
        let m = self.sub_steps(v);
        let h = self.ev.env.df_hz / m as f64;
        // Band statistic on the comb-resolving sub-grid: the whole band as one run, without
        // the points before and after it.
        let step = self.phase_step(v, h);
        let mut run = std::mem::take(&mut self.scratch.borrow_mut().g);
        self.run_psd(l, v, (m, h), (0, nf - 1), input, &step, &mut run);
        let gs: Vec<f64> = run[1..run.len() - 1].to_vec();
        self.scratch.borrow_mut().g = run;
        let mut fs = Vec::with_capacity(gs.len());
        for &f0 in &freqs[..nf - 1] {
            fs.extend((0..m).map(|i| f0 + h * i as f64));
        }
        fs.push(freqs[nf - 1]);
        let kmax = (0..gs.len())
            .max_by(|&a, &b| gs[a].total_cmp(&gs[b]))
            .unwrap_or(0);
        let value = match stat {
            Statistic::BandRms => trapezoid(&fs, &gs, fs[0], fs[fs.len() - 1]).sqrt(),
            _ => third_octave_bands(fs[0], fs[fs.len() - 1])
                .into_iter()
                .map(|(a, b)| trapezoid(&fs, &gs, a, b))
                .fold(0.0, f64::max),
        };
        (value, fs[kmax], Vec::new())
    }

    /// The local maxima `(value, f)` of the PSD of (load `l`, speed `v`) on the sub-grid finer
    /// than the wheel-phase comb, over the grid intervals whose comb-free bound can beat
    /// `beat` (branch and bound). `input` is `G_r·w` on the grid at `v`.
    pub(super) fn sub_grid_maxima(
        &self,
        l: usize,
        v: f64,
        beat: f64,
        input: &[f64],
    ) -> Vec<(f64, f64)> {
        let freqs = &self.ev.freqs;
        let nf = freqs.len();
        let m = self.sub_steps(v);
        let df = self.ev.env.df_hz;
        let h = df / m as f64;
        // Envelope bound of grid interval k: its grid points and their neighbours, times
        // BOUND_MARGIN; the interval is skipped when the bound is below `beat`. The margin
        // is monotonic, so `max_j(x_j)·margin < beat` exactly when every `x_j·margin < beat`
        // (NaN bounds ignored, as `f64::max` does, and 0 the floor of the max).
        let floor_kept = beat.is_nan() || beat <= 0.0;
        let mut reach = std::mem::take(&mut self.scratch.borrow_mut().reach);
        reach.clear();
        reach.extend((0..nf).map(|j| self.comb_free(input, l, j) * BOUND_MARGIN >= beat));
        let kept = |k: usize| {
            floor_kept
                || reach[k.saturating_sub(1)..(k + 3).min(nf)]
                    .iter()
                    .any(|&r| r)
        };
        let step = self.phase_step(v, h);
        let mut g = std::mem::take(&mut self.scratch.borrow_mut().g);
        let mut maxima: Vec<(f64, f64)> = Vec::new(); // (value, f) of sub-grid local maxima
        let n_int = nf - 1;
        let mut k = 0;
        while k < n_int {
            if !kept(k) {
                k += 1;
                continue;
            }
            let ka = k;
            while k < n_int && kept(k) {
                k += 1;
            }
            self.run_psd(l, v, (m, h), (ka, k), input, &step, &mut g);
            // interval kk's sub-grid points i = −1..=m+1 are g[(kk − ka)·m + i + 1]; maxima
            // accepted at i ∈ [0, m) (and i = m in the last interval), so boundaries count once
            for (r, (kk, &f0)) in freqs.iter().enumerate().take(k).skip(ka).enumerate() {
                let base = r * m;
                let top = if kk + 2 == nf { m } else { m - 1 };
                for i in 0..=top {
                    let (a, b, c) = (g[base + i], g[base + i + 1], g[base + i + 2]);
                    if b >= a && b > c {
                        maxima.push((b, f0 + df * i as f64 / m as f64));
                    }
                }
            }
        }
        let mut scratch = self.scratch.borrow_mut();
        scratch.g = g;
        scratch.reach = reach;
        maxima
    }
}
