//! The largest rail seat load over the sleepers at each step, on the regular layout with
//! pads on rigid ground, without the full `N²/2` product at every step.
//!
//! The seat loads are a linear map of the base-row coordinates `y`
//! ([`ModalRail::rows_at_sleepers`]). Only their largest value is recorded, and it sits
//! under a wheel: most sleepers are far below it. So the full product runs only every
//! [`REFRESH`] steps (or when the bound below has grown loose); in between, a sleeper pair is
//! evaluated only if it could hold the step's largest value. By Cauchy–Schwarz the value of
//! sleeper `i` is at most its value at the last full product plus `‖H_i‖₂·‖y − y_ref‖₂`
//! (`H_i` its row; the largest of these norms, [`ModalRail::seat_pair_norms`], serves every
//! sleeper), widened by [`MARGIN`] for the round-off of both sums. The pairs are visited in
//! the order of their values at the last full product, the pair that held the last step's
//! largest value first, and the visit stops at the first pair whose bound is below the
//! largest value evaluated: every later pair's bound is lower still. A pair is evaluated by
//! the same sums in the same order as the full product ([`ModalRail::seat_pairs`]), so the
//! value recorded is the full product's largest value, bit for bit (tested against it).
//!
//! A run that keeps only the largest value of its whole record (a plan's realisations)
//! passes the record's largest so far as a floor ([`SeatMax::largest_above`]): the visit
//! stops at the first pair whose bound is below the larger of the floor and the largest value
//! evaluated, and a step whose largest bound is below the floor evaluates no pair and keeps
//! its reference. The record's largest value keeps its bits.

use crate::physics::timedomain::rail::ModalRail;

/// Steps between two full products.
pub(super) const REFRESH: usize = 32;

/// Relative widening of the bound: covers the round-off of the sums (about `N·ε` of
/// `‖H_i‖·‖y‖`, below 1e-13 for any count the model accepts) many times over.
const MARGIN: f64 = 1e-9;

/// The larger of `v` and `floor`, `v` when it is NaN (as the record keeps it).
#[inline(always)]
pub(super) fn above(v: f64, floor: f64) -> f64 {
    if v >= floor || v.is_nan() {
        v
    } else {
        floor
    }
}

/// The state of the pruned evaluation of one run.
#[derive(Debug, Clone)]
pub(super) struct SeatMax {
    /// The largest `‖H_p‖₂` over the sleeper pairs.
    norm: f64,
    /// The seat loads (upward on the rail) at the last full product.
    g_ref: Vec<f64>,
    /// The larger of each pair's two values in `g_ref`.
    pair_ref: Vec<f64>,
    /// The pairs by `pair_ref`, largest first.
    order: Vec<usize>,
    /// The coordinates of the last full product and their norm.
    y_ref: Vec<f64>,
    y_ref_norm: f64,
    /// Steps since the last full product; `None` before the first.
    since: Option<usize>,
    /// The pair that held the last step's largest value.
    arg: usize,
    /// Pairs evaluated at the last step (every pair at a full product).
    evaluated: usize,
    /// Whether the last step evaluated more than a quarter of the pairs: the bound has grown
    /// loose, and the next step runs the full product.
    loose: bool,
    scratch: Vec<f64>,
    /// Steps that evaluated no pair, their bound below the floor.
    #[cfg(test)]
    pub(super) skipped: usize,
}

impl SeatMax {
    pub(super) fn new(rail: &ModalRail) -> Self {
        let n = rail.sleeper_count();
        let h = n.div_ceil(2);
        Self {
            norm: rail.seat_pair_norms().into_iter().fold(0.0, f64::max),
            g_ref: vec![0.0; n],
            pair_ref: vec![0.0; h],
            order: (0..h).collect(),
            y_ref: vec![0.0; rail.base_rows()],
            y_ref_norm: 0.0,
            since: None,
            arg: 0,
            evaluated: 0,
            loose: false,
            scratch: Vec::new(),
            #[cfg(test)]
            skipped: 0,
        }
    }

    /// Pairs evaluated at the last step (a full product counts every pair).
    #[cfg(test)]
    pub(super) fn evaluated(&self) -> usize {
        self.evaluated
    }

    /// The largest seat load (upward on the rail, N) over the sleepers for the base-row
    /// coordinates `y`: the bits of the largest value of the full product.
    #[cfg(test)]
    pub(super) fn largest(&mut self, rail: &ModalRail, y: &[f64]) -> f64 {
        self.largest_above(rail, y, f64::NEG_INFINITY)
    }

    /// The larger of `floor` and the largest seat load (upward on the rail, N) over the
    /// sleepers for the base-row coordinates `y`: the bits of the larger of `floor` and the
    /// full product's largest value. A run that keeps only the largest value of its record
    /// passes the record's largest so far: a pair whose bound is below it is never
    /// evaluated, and while no pair's bound reaches it the step evaluates none and keeps
    /// its reference (no full product).
    #[inline(always)]
    pub(super) fn largest_above(&mut self, rail: &ModalRail, y: &[f64], floor: f64) -> f64 {
        let h = self.pair_ref.len();
        if h == 0 {
            return floor;
        }
        let Some(since) = self.since else {
            return above(self.refresh(rail, y), floor);
        };
        let mut reach = None;
        if floor > f64::NEG_INFINITY {
            let r = self.reach(y);
            reach = Some(r);
            // the largest reference value is the first in order
            if self.pair_ref[self.order[0]] + r < floor {
                self.since = Some(since + 1);
                self.evaluated = 0;
                #[cfg(test)]
                {
                    self.skipped += 1;
                }
                return floor;
            }
        }
        if since + 1 < REFRESH && !self.loose {
            self.since = Some(since + 1);
        } else {
            return above(self.refresh(rail, y), floor);
        }
        let reach = reach.unwrap_or_else(|| self.reach(y));
        above(self.visit(rail, y, reach, floor), floor)
    }

    /// How far any seat load can have moved since the last full product: the largest row
    /// norm times `‖y − y_ref‖₂`, widened for round-off.
    #[inline(always)]
    fn reach(&self, y: &[f64]) -> f64 {
        // four partial sums of both squares (vectorised): a bound, not an output
        let (mut d2, mut y2) = ([0.0; 4], [0.0; 4]);
        let (a4, ar) = y.split_at(y.len() / 4 * 4);
        let (b4, br) = self.y_ref.split_at(a4.len());
        for (a, b) in a4.chunks_exact(4).zip(b4.chunks_exact(4)) {
            for l in 0..4 {
                let d = a[l] - b[l];
                d2[l] += d * d;
                y2[l] += a[l] * a[l];
            }
        }
        for (l, (&a, &b)) in ar.iter().zip(br).enumerate() {
            d2[l] += (a - b) * (a - b);
            y2[l] += a * a;
        }
        let sum = |v: [f64; 4]| (v[0] + v[1]) + (v[2] + v[3]);
        self.norm * (sum(d2).sqrt() * (1.0 + MARGIN) + MARGIN * (sum(y2).sqrt() + self.y_ref_norm))
    }

    /// The pruned visit of the pairs: the largest value of the pairs whose bound reaches
    /// the larger of `floor` and the largest value evaluated.
    #[inline(always)]
    fn visit(&mut self, rail: &ModalRail, y: &[f64], reach: f64, floor: f64) -> f64 {
        let h = self.pair_ref.len();
        // the seat loads are the negated sums (upward on the rail)
        let mut best = f64::NEG_INFINITY;
        let mut arg = self.arg;
        let mut take = |vals: &[(f64, f64)], ps: &[usize]| {
            for (&(a, b), &p) in vals.iter().zip(ps) {
                let v = (-a).max(-b);
                if v > best || best.is_nan() {
                    best = v;
                    arg = p;
                }
            }
            best
        };
        // the last step's largest and the first other pair, side by side
        let mut next = self.order.iter().copied().filter(|&p| p != self.arg);
        let mut evaluated = 1;
        let mut best_now = match next.next() {
            Some(p) => {
                evaluated += 1;
                take(&rail.seat_pairs(y, [self.arg, p]), &[self.arg, p])
            }
            None => take(&rail.seat_pairs(y, [self.arg]), &[self.arg]),
        };
        // then the others in order while their bound reaches the largest value
        let pair_ref = &self.pair_ref;
        let open = |p: usize, best: f64| pair_ref[p] + reach >= best.max(floor) || best.is_nan();
        while let Some(p) = next.next() {
            if !open(p, best_now) {
                break;
            }
            evaluated += 1;
            match next.next() {
                Some(q) if open(q, best_now) => {
                    evaluated += 1;
                    best_now = take(&rail.seat_pairs(y, [p, q]), &[p, q]);
                }
                _ => {
                    // the pair after p (if any) is below the bound: so is every later one
                    best_now = take(&rail.seat_pairs(y, [p]), &[p]);
                    break;
                }
            }
        }
        self.arg = arg;
        self.evaluated = evaluated;
        self.loose = 4 * evaluated > h;
        best_now
    }

    /// The full product: the new reference, and its largest value.
    fn refresh(&mut self, rail: &ModalRail, y: &[f64]) -> f64 {
        rail.rows_at_sleepers(y, &mut self.g_ref, &mut self.scratch);
        let n = self.g_ref.len();
        let mut best = f64::NEG_INFINITY;
        for g in self.g_ref.iter_mut() {
            *g = -*g;
            best = best.max(*g);
        }
        for (p, r) in self.pair_ref.iter_mut().enumerate() {
            *r = self.g_ref[p].max(self.g_ref[n - 1 - p]);
        }
        let pair_ref = &self.pair_ref;
        self.order
            .sort_unstable_by(|&a, &b| pair_ref[b].total_cmp(&pair_ref[a]));
        self.arg = self.order[0];
        self.y_ref.copy_from_slice(y);
        self.y_ref_norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        self.since = Some(0);
        self.evaluated = self.pair_ref.len();
        self.loose = false;
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::timedomain::rail::SupportDynamics;

    fn regular_rail(n: usize) -> ModalRail {
        let l = 0.6 * n as f64;
        let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * l / n as f64).collect();
        let sup = SupportDynamics {
            pad_stiffness_n_per_m: 6e7,
            pad_damping_n_s_per_m: 7.5e4,
            layer: None,
        };
        let r = ModalRail::new(l, 6.6e6, 60.64, 3 * n, xs, Some(sup)).unwrap();
        assert!(r.diagonal().is_some());
        r
    }

    /// The full product's largest value, as the record kept it before the pruning.
    fn full_largest(rail: &ModalRail, y: &[f64]) -> f64 {
        let mut g = vec![0.0; rail.sleeper_count()];
        rail.rows_at_sleepers(y, &mut g, &mut Vec::new());
        g.iter().map(|v| -v).fold(f64::NEG_INFINITY, f64::max)
    }

    /// Base-row coordinates of a load moving along the rail with a vibration on top: the
    /// static-like part follows the load (a bump of a few rows' wavelengths), the rest
    /// oscillates in every row.
    fn moving_y(rail: &ModalRail, step: usize, vib: f64) -> Vec<f64> {
        let rows = rail.base_rows();
        let x = 0.2 + 0.6 * step as f64 / 400.0;
        (0..rows)
            .map(|b| {
                let k = (b + 1) as f64;
                let stat = -1e4 * (k * x).sin() / (1.0 + 0.05 * k * k);
                let osc = vib * ((0.37 * k + 0.011 * step as f64 * k.sqrt()).sin());
                stat + osc
            })
            .collect()
    }

    /// Every step's value is the full product's largest value, bit for bit, over long
    /// smooth runs (few pairs evaluated between the full products), strongly vibrating ones,
    /// and coordinates that jump at random (the bound loose: full products), for even and
    /// odd counts.
    #[test]
    fn pruned_largest_is_the_full_products_bits() {
        for n in [2, 3, 7, 20, 57, 91, 92] {
            let rail = regular_rail(n);
            for vib in [0.0, 30.0, 3e3] {
                let mut s = SeatMax::new(&rail);
                let mut evaluated = 0;
                let steps = 600;
                for step in 0..steps {
                    let y = moving_y(&rail, step, vib);
                    let v = s.largest(&rail, &y);
                    assert_eq!(
                        v.to_bits(),
                        full_largest(&rail, &y).to_bits(),
                        "N = {n}, vibration {vib}, step {step}"
                    );
                    evaluated += s.evaluated();
                }
                let h = n.div_ceil(2);
                if n >= 57 && vib <= 30.0 {
                    // the pruning acts: well under half of the pairs on average
                    assert!(
                        2 * evaluated < steps * h,
                        "N = {n}, vibration {vib}: {evaluated} pairs in {steps} steps"
                    );
                }
            }
            // random jumps
            let mut s = SeatMax::new(&rail);
            let mut seed = 12345_u64;
            for step in 0..200 {
                let y: Vec<f64> = (0..rail.base_rows())
                    .map(|_| {
                        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1);
                        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 1e4
                    })
                    .collect();
                let v = s.largest(&rail, &y);
                assert_eq!(
                    v.to_bits(),
                    full_largest(&rail, &y).to_bits(),
                    "N = {n} step {step}"
                );
            }
        }
    }

    /// With a floor, each step's value is the larger of the floor and the full product's
    /// largest value, bit for bit: floors above, below and at the value, a floor that rises
    /// as a record's largest so far does (after the first peaks of a decaying vibration most
    /// steps evaluate no pair), and a floor
    /// that falls back to −∞ (the unfloored value again).
    #[test]
    fn floored_largest_is_the_larger_of_floor_and_the_full_product() {
        for n in [3, 20, 91] {
            let rail = regular_rail(n);
            let mut s = SeatMax::new(&rail);
            let mut record = f64::NEG_INFINITY;
            let steps = 600;
            for step in 0..steps {
                let y = moving_y(&rail, step, 30.0);
                let full = full_largest(&rail, &y);
                let floor = match step % 5 {
                    0 => f64::NEG_INFINITY,
                    1 => full * (1.0 + 1e-12),
                    2 => full,
                    3 => full - 1e3,
                    _ => record,
                };
                let v = s.largest_above(&rail, &y, floor);
                assert_eq!(
                    v.to_bits(),
                    above(full, floor).to_bits(),
                    "N = {n}, step {step}, floor {floor}"
                );
                record = above(full, record);
            }
            // a record's largest so far as the floor, every step, under a decaying vibration
            // of a standing load: the first peaks set the record
            let mut s = SeatMax::new(&rail);
            let mut record = f64::NEG_INFINITY;
            let shape = moving_y(&rail, 0, 0.0);
            for step in 0..steps {
                let t = step as f64;
                let a = 1.0 + 0.1 * (-t / 150.0).exp() * (0.05 * t).sin();
                let y: Vec<f64> = shape.iter().map(|v| a * v).collect();
                let v = s.largest_above(&rail, &y, record);
                record = above(full_largest(&rail, &y), record);
                assert_eq!(v.to_bits(), record.to_bits(), "N = {n}, step {step}");
            }
            if n >= 20 {
                assert!(2 * s.skipped > steps, "N = {n}: {} skipped", s.skipped);
            }
        }
    }
}
