//! The certified worst case over the continuous speed range: a best-first branch and bound
//! over boxes of frequency × wavenumber of every load, each bounded above every value of
//! the model in it (ARCHITECTURE.md "The certified worst case").
//!
//! In the wavenumber `n = f·u` cycles/m (`u = 1/V` s/m) the weighted PSD of a load is
//! `g = |Σ_j t_j(f)·e^{i2π·dx_j·n}|²·n·S_n(n)/f·w(f)`: the transfer rows `t_j` depend on the
//! frequency only (smooth between grid points: the scan's Catmull–Rom cubics), the wheel
//! phases on `n` only. A box `[f_a, f_b] × [n_a, n_b]` is bounded by the smaller of a
//! second-order Taylor bound in both (the cubic re-expanded at the box's centre, the
//! trigonometric polynomial of the phases with its derivative) and a bound per bogie
//! (`|t_1 + t_2·e^{iθ}|` is maximised over its range of `θ` in closed form), times `G_r·w`
//! bounded over the box (`Scan::box_input`).

use std::collections::BinaryHeap;
use std::f64::consts::PI;

use crate::error::Result;
use crate::physics::contact_filter::InputFilter;
use crate::physics::model::Model;
use crate::C64;

use super::scan::interval_cubic;

use super::*;

/// Most box splits of one certified search (one position, one set of loads); past them the
/// bound found so far is reported, wider than the tolerance.
pub const CERT_MAX_SPLITS: usize = 100_000;

/// One box of the certified search: the bound of load `l` over grid interval `k`'s cubic
/// parameter `p ∈ [p_a, p_b] ⊂ [0, 1]` (frequency `f_k + p·(f_{k+1} − f_k)`) and the
/// wavenumbers `n ∈ [n_a, n_b]` cycles/m, ordered by its bound (then by the rest, for a
/// deterministic order).
#[derive(Clone, Copy, PartialEq)]
pub(super) struct CertBox {
    bound: f64,
    l: usize,
    k: usize,
    p: (f64, f64),
    n: (f64, f64),
    /// Split its wavenumbers (rather than its frequencies) when it is split.
    split_n: bool,
}

impl Eq for CertBox {}

impl PartialOrd for CertBox {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for CertBox {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        self.bound
            .total_cmp(&o.bound)
            .then(o.l.cmp(&self.l))
            .then(o.k.cmp(&self.k))
            .then(o.p.0.total_cmp(&self.p.0))
            .then(o.n.0.total_cmp(&self.n.0))
    }
}

/// The best point the certified search has seen: `(value, load, frequency Hz, slowness s/m)`.
pub(super) type Best = (f64, usize, f64, f64);

/// What bounding one box gives: its bound, whether splitting its wavenumbers (rather than
/// its frequencies) shrinks the bound more, and the model's value at its centre
/// `(value, f Hz, u s/m)` when the centre is a speed of the range.
struct Bounded {
    bound: f64,
    split_n: bool,
    centre: Option<(f64, f64, f64)>,
}

/// `|z|` as `√(re² + im²)` (the magnitudes here are far from overflow; `hypot` costs a
/// quarter of the certified search).
#[inline]
fn abs(z: C64) -> f64 {
    z.norm_sqr().sqrt()
}

/// A box's parameters `(p_a, p_b)` and wavenumbers `(n_a, n_b)` cycles/m.
type Region = ((f64, f64), (f64, f64));

/// The largest `|a + b·e^{iθ}|` over `θ ∈ [θ_c − w, θ_c + w]`, in closed form, from the
/// phasor `rot = e^{iθ_c}` and `(cos w, sin w)`: `|a + b·e^{iθ}|² = |a|² + |b|² +
/// 2|a||b|·cos(θ + arg b − arg a)`, largest where the cosine's argument is nearest a multiple
/// of `2π`. With `e^{iψ} = ā·b·rot/(|a||b|)` at the centre (`ψ` reduced to `d = |ψ| ≤ π`,
/// `cos d = Re`, `sin d = |Im|`), the range holds that multiple when `cos d ≥ cos w`; else
/// the largest cosine is `cos(d − w) = cos d·cos w + sin d·sin w`, raised by `eps` (rad) for
/// the rounding of the phases (`|Δcos| ≤ |Δθ|`). No inverse trigonometric function.
fn pair_max(a: C64, b: C64, rot: C64, w: f64, (cw, sw): (f64, f64), eps: f64) -> f64 {
    let (ma, mb) = (abs(a), abs(b));
    if w >= PI || ma == 0.0 || mb == 0.0 {
        return ma + mb;
    }
    let z = a.conj() * b * rot;
    let m = ma * mb;
    let (x, y) = (z.re / m, z.im / m);
    if x >= cw {
        return ma + mb;
    }
    let cos = (x * cw + y.abs() * sw + eps).min(1.0);
    (ma * ma + mb * mb + 2.0 * ma * mb * cos).max(0.0).sqrt()
}

/// The wheel offsets `dx_j` (m, from the leading wheel) moved to the middle of the wheel
/// span, `d_j = dx_j − ½(min dx + max dx)`: `|H|` does not change under a common phase
/// `e^{−i·d̄·s}`, and the Taylor bound's second-order term `½r²Σ|t0_j|d_j²` is smallest
/// about the middle (on the paper's car `Σd_j² = 165.0` m² against `Σdx_j² = 393.0` m²
/// from the leading wheel). A symmetric car's offsets come in pairs `±d`.
fn centred(dx: &[f64; 4]) -> [f64; 4] {
    let (lo, hi) = dx
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &x| {
            (l.min(x), h.max(x))
        });
    let mid = 0.5 * (lo + hi);
    std::array::from_fn(|j| dx[j] - mid)
}

/// The rounding of the phases `d_j·s_c` (rad) at the wavenumber centre `s_c` rad/m: a few
/// ulps of the largest argument (the product and the centre's sum), with a floor.
fn phase_eps(d: &[f64; 4], c: f64) -> f64 {
    let dmax = d.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    8.0 * f64::EPSILON * dmax * c.abs() + 1e-15
}

impl Scan<'_> {
    /// The certified worst case over the continuous speed range (ARCHITECTURE.md "The
    /// certified worst case"): a best-first branch and bound over boxes of frequency ×
    /// wavenumber of every load in `loads` (one box per grid interval to start, the
    /// wavenumbers of the whole speed range), each bounded by [`Scan::box_bound`], split in
    /// half (frequency or wavenumber, whichever shrinks its bound more) while its bound
    /// exceeds the best value seen times `1 + tol`. The best point is polished with exact
    /// solves (as on the speed grid) and replaces `worst` where it is larger;
    /// `worst.upper_bound` gets the largest bound left.
    pub(super) fn certify(&self, loads: &[usize], tol: f64, worst: &mut Worst) -> Result<()> {
        let speeds = &self.ev.env.speeds_kmh;
        let u_range = (3.6 / speeds[speeds.len() - 1], 3.6 / speeds[0]);
        let freqs = &self.ev.freqs;
        let l0 = self
            .ev
            .loads
            .iter()
            .position(|c| c.name == worst.load)
            .unwrap_or(0);
        let mut best: Best = (worst.value, l0, worst.frequency_hz, 3.6 / worst.speed_kmh);
        // `settled`: the largest bound of the boxes never split (at most the target when
        // bounded; the target only grows); `done`: of the boxes that could not be split
        let (mut settled, mut done) = (0.0_f64, f64::NEG_INFINITY);
        let mut heap = BinaryHeap::new();
        let consider =
            |b: CertBox, heap: &mut BinaryHeap<CertBox>, settled: &mut f64, target: f64| {
                if b.bound <= target {
                    *settled = settled.max(b.bound);
                } else {
                    heap.push(b);
                }
            };
        for &l in loads {
            for k in 0..freqs.len() - 1 {
                let n = (freqs[k] * u_range.0, freqs[k + 1] * u_range.1);
                // A box whose bound with every phase free is at most the best value and the
                // largest settled bound would be settled without raising either, and its
                // centre is below the best value: the same search without bounding it (the
                // margin covers the rounding of the two bounds' sums).
                let floor = best.0.min(settled);
                if floor > 0.0 {
                    let cu = self.cubic(l, k);
                    let free = free_phase_bound(
                        &cu,
                        self.ev.env.statistic,
                        &self.filters[l],
                        self.model,
                        (freqs[k], freqs[k + 1]),
                        n.0,
                    );
                    if free * (1.0 + 1e-12) <= floor {
                        continue;
                    }
                }
                let b = self.box_bound(l, k, (0.0, 1.0), n, u_range);
                if let Some((value, f, u)) = b.centre {
                    if value > best.0 {
                        best = (value, l, f, u);
                    }
                }
                let target = best.0 * (1.0 + tol);
                let cb = CertBox {
                    bound: b.bound,
                    l,
                    k,
                    p: (0.0, 1.0),
                    n,
                    split_n: b.split_n,
                };
                consider(cb, &mut heap, &mut settled, target);
            }
        }
        let mut splits = 0;
        while let Some(top) = heap.peek() {
            let target = best.0 * (1.0 + tol);
            if top.bound <= target {
                break;
            }
            let Some(parent) = heap.pop() else {
                break;
            };
            let halves = match self.split(&parent, u_range) {
                Some(halves) if splits < CERT_MAX_SPLITS => halves,
                _ => {
                    done = done.max(parent.bound);
                    continue;
                }
            };
            splits += 1;
            let bounded = self.halves_bounds(parent.l, parent.k, halves, u_range);
            for ((p, n), b) in bounded.into_iter().flatten() {
                if let Some((value, f, u)) = b.centre {
                    if value > best.0 {
                        best = (value, parent.l, f, u);
                    }
                }
                // a part never bounds more than its whole (both bound the same set)
                let cb = CertBox {
                    bound: b.bound.min(parent.bound),
                    p,
                    n,
                    split_n: b.split_n,
                    ..parent
                };
                consider(cb, &mut heap, &mut settled, best.0 * (1.0 + tol));
            }
        }
        let left = heap.peek().map_or(f64::NEG_INFINITY, |c| c.bound);
        self.polish_best(best, worst)?;
        worst.upper_bound = Some(left.max(done).max(settled));
        Ok(())
    }

    /// The halves of box `b`: its wavenumbers split at the middle (`b.split_n`) or its
    /// frequencies, each half's wavenumbers clipped to the speeds of the range there
    /// (`n ∈ [f_a·u_min, f_b·u_max]`; a half with none is left out). `None` where the box
    /// cannot be split in floating point.
    #[allow(clippy::type_complexity)]
    fn split(
        &self,
        b: &CertBox,
        u_range: (f64, f64),
    ) -> Option<[Option<((f64, f64), (f64, f64))>; 2]> {
        if b.split_n {
            let nm = 0.5 * (b.n.0 + b.n.1);
            if !(nm > b.n.0 && nm < b.n.1) {
                return None;
            }
            return Some([Some((b.p, (b.n.0, nm))), Some((b.p, (nm, b.n.1)))]);
        }
        let pm = 0.5 * (b.p.0 + b.p.1);
        if !(pm > b.p.0 && pm < b.p.1) {
            return None;
        }
        let (f0, f1) = (self.ev.freqs[b.k], self.ev.freqs[b.k + 1]);
        let half = |p: (f64, f64)| {
            let (fa, fb) = (f0 + p.0 * (f1 - f0), f0 + p.1 * (f1 - f0));
            let n = (b.n.0.max(fa * u_range.0), b.n.1.min(fb * u_range.1));
            (n.0 <= n.1).then_some((p, n))
        };
        Some([half((b.p.0, pm)), half((pm, b.p.1))])
    }

    /// Polish the certified search's best point with exact solves over frequency at its
    /// speed (inside the range; a single speed exactly), as the speed grid's are, and take
    /// it into `worst` where it is larger.
    fn polish_best(&self, best: Best, worst: &mut Worst) -> Result<()> {
        let speeds = &self.ev.env.speeds_kmh;
        let (_, l, _, u) = best;
        if best.0 <= worst.value {
            return Ok(());
        }
        let v_kmh = if speeds.len() == 1 {
            speeds[0]
        } else {
            (3.6 / u).clamp(speeds[0], speeds[speeds.len() - 1])
        };
        let v = v_kmh / 3.6;
        let mut input = Vec::with_capacity(self.ev.freqs.len());
        self.grid_input(v, &mut input);
        if let Some((value, f, _)) = self.refined(l, v, 0.25 * worst.value, POLISH, &input)? {
            if value > worst.value {
                worst.value = value;
                worst.frequency_hz = f;
                worst.speed_kmh = v_kmh;
                worst.load = self.ev.loads[l].name.clone();
            }
        }
        Ok(())
    }

    /// An upper bound of `G_r(f, V)·w(f)` over the box `[f_a, f_b] × [n_a, …]` (`n = f/V`
    /// cycles/m): `G_r = n·S_n(n)/f` with `n·S_n(n)` non-increasing in `n` (the spectra of
    /// `spectrum_non_increasing`, checked when the tolerance is validated) is at most its
    /// value at `(f_a, n_a)`, and the weight `w` (1, `ω²`, `ω⁴`) at most `w(f_b)`. The one
    /// place the certified bound reads the rail's input (a wheel roughness's own term is
    /// bounded beside it, [`Scan::wheel_box_input`]).
    /// With a contact filter, load `l`'s filter enters through its least non-increasing
    /// majorant ([`rail_box_input`]), so the bound keeps its monotone form.
    pub(super) fn box_input(&self, l: usize, fa: f64, fb: f64, na: f64) -> f64 {
        rail_box_input(
            self.ev.env.statistic,
            &self.filters[l],
            self.model,
            (fa, fb),
            na,
        )
    }

    /// An upper bound of a wheel roughness's weighted input `G_w(f, V)·w(f)` (MODEL.md §10)
    /// of load `l` over the box `[f_a, f_b] × [n_a, …]`, as [`Scan::box_input`] bounds the
    /// rail's: `G_w = n·S_w(n)/f·|H(2πn·a)|²` is at most the least non-increasing majorant
    /// of `n·S_w` ([`crate::physics::spectra::Spectrum::line_majorant`]) at `n_a` times the
    /// filter's majorant there, over `f_a`; the weight at most `w(f_b)`. Infinite where no
    /// majorant is derived (refused before: [`Envelope::why_not_certified`]).
    pub(super) fn wheel_box_input(&self, l: usize, fa: f64, fb: f64, na: f64) -> f64 {
        wheel_box_input(
            self.ev.env.statistic,
            &self.filters[l],
            self.model,
            (fa, fb),
            na,
        )
    }

    /// The bound of the weighted PSD of load `l` over grid interval `k`'s cubic parameters
    /// `p ∈ [p_a, p_b]` and wavenumbers `n ∈ [n_a, n_b]` (ARCHITECTURE.md "The certified
    /// worst case", with the proof): `(`[`h_bound`]`)²·`[`Scan::box_input`], the centre's
    /// value where the centre's speed `f_c/n_c` lies in the range `u_range = (u_min, u_max)`
    /// s/m, and the direction to split.
    fn box_bound(
        &self,
        l: usize,
        k: usize,
        p: (f64, f64),
        n: (f64, f64),
        u_range: (f64, f64),
    ) -> Bounded {
        let dx = self.dx();
        let hb = h_bound(&self.cubic(l, k), &dx, p, n);
        self.box_bound_of(l, k, p, n, u_range, &hb)
    }

    /// [`Scan::box_bound`] of the halves of a box (grid interval `k` of load `l`, each half
    /// its parameters and wavenumbers): the interval's cubic once, and the expansion or the
    /// phases once where the halves share their parameters or their wavenumbers; each
    /// half's bound has the bits of its own [`Scan::box_bound`].
    fn halves_bounds(
        &self,
        l: usize,
        k: usize,
        halves: [Option<Region>; 2],
        u_range: (f64, f64),
    ) -> [Option<(Region, Bounded)>; 2] {
        halves_h_bounds(&self.cubic(l, k), &self.dx(), halves)
            .map(|h| h.map(|((p, n), hb)| ((p, n), self.box_bound_of(l, k, p, n, u_range, &hb))))
    }

    /// [`Scan::box_bound`] from the box's [`h_bound`] `hb`.
    fn box_bound_of(
        &self,
        l: usize,
        k: usize,
        (pa, pb): (f64, f64),
        (na, nb): (f64, f64),
        u_range: (f64, f64),
        hb: &HBound,
    ) -> Bounded {
        let freqs = &self.ev.freqs;
        let (f0, f1) = (freqs[k], freqs[k + 1]);
        let at = |p: f64| if p >= 1.0 { f1 } else { f0 + p * (f1 - f0) };
        let (fa, fb) = (at(pa), at(pb));
        let fc = f0 + 0.5 * (pa + pb) * (f1 - f0);
        let gw = self.box_input(l, fa, fb, na);
        // a wheel roughness's incoherent term (MODEL.md §10): `Σ_j|t_j|²` bounded by the rows'
        // change over the box, `G_w·w` by its majorant
        let wheel = self.model.wheel_roughness.is_some();
        // split where the larger share of the bound's slack is: the phases and `G_r`'s fall
        // over the wavenumbers, or the rows and the weight over the frequencies
        let slack_n = hb.slack_phase + 0.5 * hb.sum_t0 * (gw / self.box_input(l, fa, fb, nb) - 1.0);
        let w_ratio = self.ev.env.statistic.weight(fb) / self.ev.env.statistic.weight(fa);
        let slack_f = hb.slack_rows + 0.5 * hb.sum_t0 * (w_ratio * fb / fa - 1.0);
        // the centre (a speed of the range up to rounding: a single speed's boxes are
        // centred on it)
        let nc = 0.5 * (na + nb);
        let uc = nc / fc;
        let inside = uc >= u_range.0 * (1.0 - 1e-12) && uc <= u_range.1 * (1.0 + 1e-12);
        let centre = inside.then(|| {
            let mut value = hb.centre.norm_sqr() * self.input(l, fc, fc / nc);
            if wheel {
                value += hb.centre_sq * self.wheel_at(l, fc, fc / nc);
            }
            (value, fc, uc.clamp(u_range.0, u_range.1))
        });
        let mut bound = hb.bound * hb.bound * gw;
        if wheel {
            bound += hb.sq_bound * self.wheel_box_input(l, fa, fb, na);
        }
        Bounded {
            bound,
            split_n: slack_n >= slack_f,
            centre,
        }
    }
}

/// [`Scan::box_input`]: an upper bound of the rail's `G_r(f, V)·w(f)` over the box
/// `[f_a, f_b] × [n_a, …]` for the contact filter `filter` and the statistic `stat`'s weight.
/// The unweighted input's bound is non-increasing in `n = f/V` where `n·S_n(n)` is: without
/// a contact filter `G_r` itself at `(f_a, V = f_a/n_a)`; with one, `G_r` times the filter's
/// least non-increasing majorant `sup_{y≥ka}|H(y)|²` (the filter itself ripples; MODEL.md
/// §10, [`InputFilter::temporal_psd_bound`]).
fn rail_box_input(
    stat: Statistic,
    filter: &InputFilter,
    model: &Model,
    (fa, fb): (f64, f64),
    na: f64,
) -> f64 {
    filter.temporal_psd_bound(&model.irregularity, fa, fa / na) * stat.weight(fb)
}

/// [`Scan::wheel_box_input`]: an upper bound of a wheel roughness's `G_w(f, V)·w(f)` over the
/// box `[f_a, f_b] × [n_a, …]` (0 without one, infinite without a majorant).
fn wheel_box_input(
    stat: Statistic,
    filter: &InputFilter,
    model: &Model,
    (fa, fb): (f64, f64),
    na: f64,
) -> f64 {
    let Some(w) = &model.wheel_roughness else {
        return 0.0;
    };
    let gain = filter.filter.gain_bound(2.0 * PI * na * filter.semi_axis_m);
    w.line_majorant(na).map_or(f64::INFINITY, |m| m * gain / fa) * stat.weight(fb)
}

/// The cubic of one transfer row re-expanded exactly at `p_c`: per wheel `j` the
/// coefficients `t0_j`, `t1_j` of `t_j(p_c + δp) = t0_j + t1_j·δp + t2_j·δp² + t3_j·δp³`,
/// `e1_j` the bound of `|t_j − t0_j|` and `e2_j` of `|t_j − t0_j − t1_j·δp|` over
/// `|δp| ≤ ρ`.
#[derive(Clone, Copy)]
struct Expansion {
    t0: [C64; 4],
    t1: [C64; 4],
    e1: [f64; 4],
    e2: [f64; 4],
}

fn expand(cu: &Cubic, pc: f64, rho: f64) -> Expansion {
    let coef = |q: usize| {
        let (a, b, c, d) = (cu.a[q], cu.b[q], cu.c[q], cu.d[q]);
        let t0 = ((d * pc + c) * pc + b) * pc + a;
        let t1 = (3.0 * d * pc + 2.0 * c) * pc + b;
        let t2 = 3.0 * d * pc + c;
        (t0, t1, t2, d)
    };
    let mut x = Expansion {
        t0: [C64::new(0.0, 0.0); 4],
        t1: [C64::new(0.0, 0.0); 4],
        e1: [0.0; 4],
        e2: [0.0; 4],
    };
    for j in 0..4 {
        let (r0, r1, r2, r3) = coef(2 * j);
        let (i0, i1, i2, i3) = coef(2 * j + 1);
        x.t0[j] = C64::new(r0, i0);
        x.t1[j] = C64::new(r1, i1);
        x.e2[j] =
            (r2 * r2 + i2 * i2).sqrt() * rho * rho + (r3 * r3 + i3 * i3).sqrt() * rho * rho * rho;
        x.e1[j] = abs(x.t1[j]) * rho + x.e2[j];
    }
    x
}

/// The bound of the model over one grid interval's whole cubic (`p ∈ [0, 1]`, the rows
/// `cu`) and the wavenumbers from `n_a` up, every wheel phase free: `(Σ_j (|t0_j| + e1_j))²`
/// times the rail input's bound ([`rail_box_input`]), plus a wheel roughness's incoherent
/// term `Σ_j (|t0_j| + e1_j)²` times its input's bound ([`free_phase_rows`]). It is at least
/// [`Scan::box_bound`] of the interval's whole box at any wavenumbers (the same expansion;
/// its per-bogie bound is at most `|t0_i| + |t0_j| + e1_i + e1_j`), and needs no phase.
fn free_phase_bound(
    cu: &Cubic,
    stat: Statistic,
    filter: &InputFilter,
    model: &Model,
    (fa, fb): (f64, f64),
    na: f64,
) -> f64 {
    let (s, sq) = free_phase_rows(cu);
    let mut b = s * s * rail_box_input(stat, filter, model, (fa, fb), na);
    if model.wheel_roughness.is_some() {
        b += sq * wheel_box_input(stat, filter, model, (fa, fb), na);
    }
    b
}

/// `(Σ_j m_j, Σ_j m_j²)`, `m_j = |t0_j| + e1_j` at least `|t_j(p)|` over the whole interval
/// (`p ∈ [0, 1]`, the cubic expanded at its centre, [`expand`]): `Σ_j m_j` bounds `|H|` for
/// every phase, `Σ_j m_j²` bounds `Σ_j |t_j|²`.
fn free_phase_rows(cu: &Cubic) -> (f64, f64) {
    let x = expand(cu, 0.5, 0.5);
    let m: [f64; 4] = std::array::from_fn(|j| abs(x.t0[j]) + x.e1[j]);
    (m.iter().sum(), m.iter().map(|v| v * v).sum())
}

impl Evaluator {
    /// An upper bound of one car position's objective over the envelope's whole speed range
    /// and every frequency of the band, from its transfer rows on the grid `t` (`t[k·nl +
    /// l]`) and the loads' contact filters `filters`, for the peak statistics where
    /// [`Envelope::why_not_certified`] derives a bound (`+∞` elsewhere): per load the largest
    /// over the grid intervals of the certified search's first boxes with every phase free,
    /// `(Σ_j (|t0_j| + e1_j))²` times the input's bound over the interval at the fastest
    /// speed ([`rail_box_input`]), plus a wheel roughness's incoherent term; the loads
    /// combined as the objective combines them (the largest, or the load weights' mean).
    /// It bounds the interpolated model (the Catmull–Rom rows) the refinements and the
    /// certificate read, as the certificate's own boxes do.
    pub(super) fn position_bound(
        &self,
        model: &Model,
        filters: &[InputFilter],
        t: &[[C64; 4]],
    ) -> f64 {
        let env = &self.env;
        if self.noise.is_some() || env.why_not_certified(model).is_some() {
            return f64::INFINITY;
        }
        let (nl, freqs) = (self.loads.len(), &self.freqs);
        let v_max = env.speeds_kmh.iter().copied().fold(0.0, f64::max);
        let u_min = 3.6 / v_max;
        let per_load: Vec<f64> = (0..nl)
            .map(|l| {
                (0..freqs.len().saturating_sub(1))
                    .map(|k| {
                        let cu = interval_cubic(t, nl, freqs.len(), l, k);
                        let (fa, fb) = (freqs[k], freqs[k + 1]);
                        free_phase_bound(
                            &cu,
                            env.statistic,
                            &filters[l],
                            model,
                            (fa, fb),
                            fa * u_min,
                        )
                    })
                    .fold(0.0, f64::max)
            })
            .collect();
        if env.load_weights.is_empty() {
            per_load.iter().copied().fold(0.0, f64::max)
        } else {
            let total: f64 = env.load_weights.iter().sum();
            env.load_weights
                .iter()
                .zip(&per_load)
                .map(|(w, b)| w * b / total)
                .sum()
        }
    }
}

/// The bound of `|H|` over a box and what the search reads beside it ([`h_bound`]).
struct HBound {
    /// At least `|H(p, n)|` everywhere in the box.
    bound: f64,
    /// `H` at the box's centre times the unit phase `e^{−i·d̄·s_c}` of the [`centred`] offsets
    /// (only its modulus is read).
    centre: C64,
    /// `Σ_j |t_j(p_c)|`.
    sum_t0: f64,
    /// `Σ_j |t_j(p_c)|²` (a wheel roughness's factor at the centre).
    centre_sq: f64,
    /// At least `Σ_j |t_j(p)|²` everywhere in the box: `Σ_j (|t_j(p_c)| + e1_j)²`.
    sq_bound: f64,
    /// How much the phases move `|H|` across the box's wavenumbers (first order).
    slack_phase: f64,
    /// How much the rows move across the box's frequencies (`Σ_j` of the bound of
    /// `|t_j(p) − t_j(p_c)|`).
    slack_rows: f64,
}

/// An upper bound of `|H(p, n)| = |Σ_j t_j(p)·e^{i·dx_j·s}|`, `s = 2πn`, over the cubic's
/// parameters `p ∈ [p_a, p_b]` and the wavenumbers `n ∈ [n_a, n_b]` cycles/m, `t_j` the
/// cubic `cu` and `dx` the wheel offsets, m (ARCHITECTURE.md "The certified worst case").
/// `|H|` is the same with the [`centred`] offsets `d_j`, which the bound uses: the smaller of
/// - second order in both: the cubic re-expanded exactly at the centre,
///   `t_j(p_c + δp) = t0_j + t1_j·δp + t2_j·δp² + t3_j·δp³`, and the phases about the
///   centre `c`: `|H| ≤ max_corners |H_c + δs·H_s + δp·H_p| + ½r²·Σ|t0_j|d_j²
///   + ρr·Σ|t1_j||d_j| + Σ_j(|t2_j|ρ² + |t3_j|ρ³)` (`ρ`, `r` the half-widths in `p` and
///   `s`; the affine part is convex, largest at a corner);
/// - per bogie: `|t_1 + t_2·e^{i(d_2 − d_1)s}| + |t_3 + t_4·e^{i(d_4 − d_3)s}|`, each
///   maximised over its range in closed form ([`pair_max`]) with the rows at the centre,
///   plus `Σ_j` of the bound of `|t_j(p) − t0_j|`;
///
/// each raised by the phases' rounding ([`phase_eps`] times `Σ_j|t0_j|`, or inside the
/// closed form).
fn h_bound(cu: &Cubic, dx: &[f64; 4], p: (f64, f64), n: (f64, f64)) -> HBound {
    let d = centred(dx);
    h_bound_of(&expansion(cu, p), &phases(&d, n), &d, p, n)
}

/// The cubic's expansion about the middle of `[p_a, p_b]` ([`expand`]): what [`h_bound`]
/// reads of the parameters alone.
fn expansion(cu: &Cubic, (pa, pb): (f64, f64)) -> Expansion {
    let (pc, rho) = (0.5 * (pa + pb), 0.5 * (pb - pa));
    expand(cu, pc, rho)
}

/// The wheels' phase factors `e^{i·d_j·s_c}` at the middle of `[n_a, n_b]`, `d` the
/// [`centred`] offsets, m: what [`h_bound`] reads of the wavenumbers alone. An offset that is
/// the negative of an earlier one (a symmetric car) takes that one's conjugate, and an offset
/// 0 the factor 1, exactly.
fn phases(d: &[f64; 4], (na, nb): (f64, f64)) -> [C64; 4] {
    let c = PI * (na + nb);
    let mut e = [C64::new(1.0, 0.0); 4];
    for j in 0..4 {
        if d[j] == 0.0 {
            continue;
        }
        e[j] = match (0..j).find(|&i| d[i].to_bits() == (-d[j]).to_bits()) {
            Some(i) => e[i].conj(),
            None => C64::from_polar(1.0, d[j] * c),
        };
    }
    e
}

/// [`h_bound`] of each half of a box, in order: the expansion or the phases computed once
/// where the halves share their parameters or their wavenumbers (the same bits as each
/// half's own [`h_bound`]).
fn halves_h_bounds(
    cu: &Cubic,
    dx: &[f64; 4],
    halves: [Option<Region>; 2],
) -> [Option<(Region, HBound)>; 2] {
    let same = |a: (f64, f64), b: (f64, f64)| {
        a.0.to_bits() == b.0.to_bits() && a.1.to_bits() == b.1.to_bits()
    };
    let d = centred(dx);
    // the last half's parameters and wavenumbers, with their expansion and phases
    let mut memo: Option<(Region, Expansion, [C64; 4])> = None;
    let mut out = [None, None];
    for (slot, (p, n)) in out.iter_mut().zip(halves.into_iter().flatten()) {
        let (x, e) = match &memo {
            Some(((mp, mn), x, e)) => (
                if same(*mp, p) { *x } else { expansion(cu, p) },
                if same(*mn, n) { *e } else { phases(&d, n) },
            ),
            None => (expansion(cu, p), phases(&d, n)),
        };
        *slot = Some(((p, n), h_bound_of(&x, &e, &d, p, n)));
        memo = Some(((p, n), x, e));
    }
    out
}

/// [`h_bound`] from its parameters' expansion `x` ([`expansion`] of `p`), its
/// wavenumbers' phases `e` ([`phases`] of `n`) and the [`centred`] offsets `d`, m: two boxes
/// that share either compute it once.
fn h_bound_of(
    x: &Expansion,
    e: &[C64; 4],
    d: &[f64; 4],
    (pa, pb): (f64, f64),
    (na, nb): (f64, f64),
) -> HBound {
    let rho = 0.5 * (pb - pa);
    // e2: the bound of |t − t0 − t1·δp| over |δp| ≤ ρ; e1: of |t − t0|
    let Expansion { t0, t1, e1, e2 } = *x;
    let (c, r) = (PI * (na + nb), PI * (nb - na));
    let eps = phase_eps(d, c);
    let zero = C64::new(0.0, 0.0);
    let (mut h0, mut h0s, mut h1) = (zero, zero, zero);
    let (mut sum_d2, mut sum_d1, mut sum_t1d, mut sum_t0) = (0.0, 0.0, 0.0, 0.0);
    for j in 0..4 {
        let z = t0[j] * e[j];
        h0 += z;
        h0s += z * C64::new(0.0, d[j]);
        h1 += t1[j] * e[j];
        let m0 = abs(t0[j]);
        sum_t0 += m0;
        sum_d2 += m0 * d[j] * d[j];
        sum_d1 += m0 * d[j].abs();
        sum_t1d += abs(t1[j]) * d[j].abs();
    }
    let corner = [1.0, -1.0]
        .iter()
        .map(|&b| {
            let z = h0s * r + h1 * (b * rho);
            abs(h0 + z).max(abs(h0 - z))
        })
        .fold(0.0, f64::max);
    // the phases' rounding moves |T0| by at most eps·Σ|t0_j|
    let taylor =
        corner + 0.5 * r * r * sum_d2 + rho * r * sum_t1d + e2.iter().sum::<f64>() + eps * sum_t0;
    // per bogie: the half-width of its phase range and that range's cosine and sine, once
    // for both bogies where their wheelbases are equal
    let (w01, w23) = ((d[1] - d[0]).abs() * r, (d[3] - d[2]).abs() * r);
    // (from π on, pair_max returns |a| + |b| without reading the cosine and sine)
    let sc = |w: f64| {
        if w < PI {
            let (s, c) = w.sin_cos();
            (c, s)
        } else {
            (-1.0, 0.0)
        }
    };
    let cs01 = sc(w01);
    let cs23 = if w23.to_bits() == w01.to_bits() {
        cs01
    } else {
        sc(w23)
    };
    let bogie = |i: usize, j: usize, w: f64, cs: (f64, f64)| {
        let rot = e[j] * e[i].conj();
        pair_max(t0[i], t0[j], rot, w, cs, 2.0 * eps) + e1[i] + e1[j]
    };
    HBound {
        bound: taylor.min(bogie(0, 1, w01, cs01) + bogie(2, 3, w23, cs23)),
        centre: h0,
        sum_t0,
        slack_phase: r * sum_d1,
        slack_rows: e1.iter().sum(),
        centre_sq: t0.iter().map(|z| z.norm_sqr()).sum(),
        sq_bound: (0..4).map(|j| (abs(t0[j]) + e1[j]).powi(2)).sum(),
    }
}
#[cfg(test)]
mod tests {
    use super::*;

    /// `max_θ |H|` sampled densely over a box: `steps + 1` points a side, corners included.
    fn sampled_max(cu: &Cubic, dx: &[f64; 4], p: (f64, f64), n: (f64, f64), steps: usize) -> f64 {
        let mut m = 0.0_f64;
        for i in 0..=steps {
            let pp = p.0 + (p.1 - p.0) * i as f64 / steps as f64;
            for q in 0..=steps {
                let nn = n.0 + (n.1 - n.0) * q as f64 / steps as f64;
                let ph: [C64; 4] =
                    std::array::from_fn(|j| C64::from_polar(1.0, dx[j] * 2.0 * PI * nn));
                m = m.max(cu.h2(pp, &ph).sqrt());
            }
        }
        m
    }

    /// The closed form of the largest `|a + b·e^{iθ}|` over a range of `θ` against 20 001
    /// samples of the range: never below them, and equal to their largest within the
    /// sampling's reach (`|a||b|·(Δθ)²`), for ranges with and without the aligned phase.
    #[test]
    fn pair_max_is_the_largest_over_the_range() {
        let (a, b) = (C64::new(0.3, -1.1), C64::new(-0.7, 0.2));
        for (tc, w) in [
            (0.0, 0.1),
            (1.0, 0.3),
            (-2.9, 0.05),
            (40.0, 1.2),
            (3.0, 3.5),
            (0.9, 0.0),
        ] {
            let s = (0..=20_000)
                .map(|i| {
                    let th = tc - w + 2.0 * w * i as f64 / 20_000.0;
                    (a + b * C64::from_polar(1.0, th)).norm()
                })
                .fold(0.0, f64::max);
            let (sw, cw) = w.sin_cos();
            let got = pair_max(a, b, C64::from_polar(1.0, tc), w, (cw, sw), 1e-15);
            assert!(
                got >= s * (1.0 - 1e-12),
                "θc {tc}, w {w}: {got} < sampled {s}"
            );
            assert!(got <= s + 1e-6, "θc {tc}, w {w}: {got} above sampled {s}");
        }
    }

    /// Rows with a sharp resonance (`1/(f_r − f + iγ)` on a 1 Hz grid, `γ` = 0.5 Hz) on the
    /// interval 1200–1201 Hz as its cubic, and the wheel offsets of the paper's car, m.
    fn resonant_interval() -> (Cubic, [f64; 4]) {
        let row = |f: f64| -> [C64; 4] {
            std::array::from_fn(|j| {
                let amp = C64::new(1.0 + 0.3 * j as f64, 0.2 * j as f64 - 0.1);
                amp / C64::new(1200.4 + 0.2 * j as f64 - f, 0.5)
            })
        };
        let cu = Cubic::new(&row(1199.0), &row(1200.0), &row(1201.0), &row(1202.0));
        (cu, [0.0, -2.5, -12.6, -15.1])
    }

    /// With every phase free, the rows' bound of a whole grid interval is at least the box
    /// bound of that interval at any wavenumbers (what lets the first pass skip a box) and at
    /// least a dense sampling of `|H|` over a comb-wide range.
    #[test]
    fn free_phase_bound_is_above_the_interval_box() {
        let (cu, dx) = resonant_interval();
        let (free, sq) = free_phase_rows(&cu);
        for n in [(54.0, 60.0), (59.0, 59.3), (59.1, 59.101), (10.0, 200.0)] {
            let hb = h_bound(&cu, &dx, (0.0, 1.0), n);
            assert!(
                free >= hb.bound * (1.0 - 1e-12),
                "{n:?}: {free} < {}",
                hb.bound
            );
            assert!(sq >= hb.sq_bound * (1.0 - 1e-12), "{n:?}");
        }
        let s = sampled_max(&cu, &dx, (0.0, 1.0), (54.0, 60.0), 300);
        assert!(free >= s, "{free} < sampled {s}");
    }

    /// The box bound of `|H|` is at least a dense sampling of `|H|` over the box for boxes
    /// from a whole grid interval and a comb-wide range of wavenumbers down to a small box at a
    /// tooth, on rows with a sharp resonance (`1/(f_r − f + iγ)` on a 1 Hz grid, `γ` = 0.5 Hz)
    /// and the wheel offsets of the paper's car; on the small box it is within 0.5 % of the
    /// sampled maximum (the bound closes as the box shrinks).
    #[test]
    fn box_bound_is_above_the_model_and_closes() {
        let (cu, dx) = resonant_interval();
        let boxes = [
            ((0.0, 1.0), (54.0, 60.0)),
            ((0.0, 1.0), (59.0, 59.3)),
            ((0.2, 0.6), (59.1, 59.12)),
            ((0.35, 0.45), (59.1, 59.101)),
            ((0.39, 0.41), (59.1002, 59.1004)),
        ];
        for (p, n) in boxes {
            let hb = h_bound(&cu, &dx, p, n);
            let s = sampled_max(&cu, &dx, p, n, 300);
            assert!(
                hb.bound >= s * (1.0 - 1e-12),
                "{p:?} {n:?}: {} < {s}",
                hb.bound
            );
        }
        let (p, n) = boxes[4];
        let (hb, s) = (
            h_bound(&cu, &dx, p, n).bound,
            sampled_max(&cu, &dx, p, n, 100),
        );
        assert!(hb <= s * 1.005, "{hb} against {s}");
    }

    /// The bound works with the offsets from the middle of the wheel span; `|H|` does not:
    /// on a car with unequal wheelbases (no pairs `±d`) and at wavenumbers up to 2000
    /// cycles/m (phase arguments near 10⁵ rad), the bound stays above a dense sampling of
    /// `|H|` with the leading wheel's phase 1, and on a small box within 0.5 % of it; the
    /// centre's `|H|` is the sampled model's at the centre.
    #[test]
    fn centred_offsets_bound_an_asymmetric_car() {
        let (cu, _) = resonant_interval();
        let dx = [0.0, -2.2, -12.0, -14.9];
        let d = centred(&dx);
        for (got, want) in d.iter().zip([7.45, 5.25, -4.55, -7.45]) {
            assert!((got - want).abs() <= 1e-14, "{d:?}");
        }
        let boxes = [
            ((0.0, 1.0), (54.0, 60.0)),
            ((0.2, 0.6), (59.1, 59.12)),
            ((0.39, 0.41), (59.1002, 59.1004)),
            ((0.3, 0.5), (1999.9, 2000.0)),
            ((0.39, 0.41), (1999.9502, 1999.9504)),
        ];
        for (i, (p, n)) in boxes.into_iter().enumerate() {
            let hb = h_bound(&cu, &dx, p, n);
            let s = sampled_max(&cu, &dx, p, n, 300);
            assert!(hb.bound >= s, "{p:?} {n:?}: {} < {s}", hb.bound);
            if i == 2 || i == 4 {
                assert!(
                    hb.bound <= s * 1.005,
                    "{p:?} {n:?}: {} against {s}",
                    hb.bound
                );
            }
            let pc = 0.5 * (p.0 + p.1);
            let nc = 0.5 * (n.0 + n.1);
            let ph: [C64; 4] = std::array::from_fn(|j| C64::from_polar(1.0, dx[j] * 2.0 * PI * nc));
            let want = cu.h2(pc, &ph).sqrt();
            assert!(
                (hb.centre.norm() - want).abs() <= 1e-9 * want,
                "{p:?} {n:?}"
            );
        }
    }

    /// A symmetric car's phase factors come in conjugate pairs, exactly.
    #[test]
    fn symmetric_offsets_share_their_phases() {
        let dx = [0.0, -2.5, -12.5, -15.0];
        let d = centred(&dx);
        assert_eq!(
            d.map(f64::to_bits),
            [7.5, 5.0, -5.0, -7.5].map(f64::to_bits)
        );
        let e = phases(&d, (59.1, 59.2));
        assert_eq!(e[3], e[0].conj());
        assert_eq!(e[2], e[1].conj());
        let c = PI * (59.1 + 59.2);
        assert!((e[1] - C64::from_polar(1.0, 5.0 * c)).norm() <= 1e-12);
    }

    /// The halves of a wavenumber split (shared parameters), of a frequency split (shared
    /// wavenumbers, and clipped to other wavenumbers), one half left out, and both empty:
    /// each half's bound has the bits of its own [`h_bound`], in order.
    #[test]
    fn halves_bounds_are_each_halfs_own() {
        let (cu, dx) = resonant_interval();
        let bits = |h: &HBound| {
            let c = [
                h.bound,
                h.centre.re,
                h.centre.im,
                h.sum_t0,
                h.centre_sq,
                h.sq_bound,
            ];
            let s = [h.slack_phase, h.slack_rows];
            c.iter().chain(&s).map(|v| v.to_bits()).collect::<Vec<_>>()
        };
        let cases: [[Option<Region>; 2]; 5] = [
            [
                Some(((0.2, 0.6), (59.1, 59.2))),
                Some(((0.2, 0.6), (59.2, 59.3))),
            ],
            [
                Some(((0.2, 0.4), (59.1, 59.3))),
                Some(((0.4, 0.6), (59.1, 59.3))),
            ],
            [
                Some(((0.2, 0.4), (59.1, 59.25))),
                Some(((0.4, 0.6), (59.12, 59.3))),
            ],
            [None, Some(((0.4, 0.6), (59.1, 59.3)))],
            [None, None],
        ];
        for halves in cases {
            let got = halves_h_bounds(&cu, &dx, halves);
            let want: Vec<_> = halves.iter().flatten().collect();
            let got: Vec<_> = got.iter().flatten().collect();
            assert_eq!(got.len(), want.len());
            for ((region, hb), &&(p, n)) in got.into_iter().zip(&want) {
                assert_eq!(*region, (p, n));
                assert_eq!(bits(hb), bits(&h_bound(&cu, &dx, p, n)), "{p:?} {n:?}");
            }
        }
    }
}
