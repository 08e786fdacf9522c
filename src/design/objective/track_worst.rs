//! The worst case of one track over the car positions and the cars of a fleet, value and
//! certified bound only ([`worst_over_cars`]): what a tolerance sample of the robust objective
//! needs (`s_k = max_c J_c(track_k)`, [`crate::design::robust`]).
//!
//! Every (car, position) pair costs its grid stage (the transfer rows on the grid, one
//! factorisation per frequency for every position of a car), then its refinements and
//! certificate, which cost several times more. Only the largest value counts, so a pair whose
//! upper bound over the whole speed range and band ([`Evaluator::position_bound`]) cannot
//! reach the largest value refined so far is skipped: the pairs are refined highest bound
//! first and the search stops at the first pair whose bound, times `1 +` [`PRUNE_MARGIN`], is
//! at most that value. A skipped pair's value and certified bound are at most its bound, so
//! the largest value is the one every pair would give, bit for bit, and the largest
//! certified bound of the refined pairs bounds every pair (it is at least the largest value).

use std::cell::RefCell;

use crate::error::Result;
use crate::physics::model::Model;
use crate::physics::track::Track;

use super::*;

/// Relative margin of the pruning in [`worst_over_cars`]: a (car, position) pair is skipped
/// only when its bound is at least 5 % below the largest value refined. The bound is of the
/// interpolated model between grid points (the Catmull–Rom rows, as the certificate's boxes);
/// the refinements' exact solves differ from it by the interpolation error, far below 5 % on
/// the grids [`check_grid`] admits.
pub const PRUNE_MARGIN: f64 = 0.05;

/// The worst case of one track over cars and positions ([`worst_over_cars`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackWorst {
    /// The largest objective over the cars (each car's objective over its positions).
    pub value: f64,
    /// The largest certified bound (`None` where a car's objective has none).
    pub upper_bound: Option<f64>,
    /// (car, position) pairs refined.
    pub refined: usize,
    /// (car, position) pairs in all.
    pub pairs: usize,
}

/// The worst case of `track` over the cars `cars[c] = (evaluator, the design with that car,
/// its car positions)`: the largest of the cars' objectives ([`Evaluator::evaluate_track_with`]
/// each, their `value` and `worst_upper_bound`), with the pairs that cannot hold it skipped
/// (module documentation). Where a car's objective is not the worst over positions of a peak
/// statistic with a derived bound (`position_stat = "mean"`, a band statistic, the noise
/// statistic, a spectrum without the bound's form), every car is evaluated in full.
pub fn worst_over_cars(
    cars: &[(&Evaluator, &Model, &PositionLayout)],
    track: &Track,
) -> Result<TrackWorst> {
    let prunable = cars.iter().all(|(ev, m, _)| {
        ev.noise.is_none()
            && ev.env.position_stat == PositionStat::Worst
            && ev.env.why_not_certified(m).is_none()
    });
    if !prunable {
        let mut out = TrackWorst {
            value: f64::NEG_INFINITY,
            upper_bound: Some(f64::NEG_INFINITY),
            refined: 0,
            pairs: 0,
        };
        for (ev, m, layout) in cars {
            let r = ev.evaluate_track_with(m, track, layout)?;
            out.value = out.value.max(r.value);
            out.upper_bound = out
                .upper_bound
                .zip(r.worst_upper_bound)
                .map(|(a, b)| a.max(b));
            out.refined += r.per_position.len();
            out.pairs += r.per_position.len();
        }
        return Ok(out);
    }
    let mut stages = Vec::with_capacity(cars.len());
    let mut rows = Vec::with_capacity(cars.len());
    // (bound, car, position)
    let mut order: Vec<(f64, usize, usize)> = Vec::new();
    for (c, (ev, m, layout)) in cars.iter().enumerate() {
        layout.validate("envelope.")?;
        layout.check_geometry(m, "envelope.")?;
        let (stage, t) = ev.grid_stage(m, track, layout)?;
        let filters = load_filters(m, &ev.loads);
        for (p, tp) in t.iter().enumerate() {
            order.push((ev.position_bound(m, &filters, tp), c, p));
        }
        stages.push(stage);
        rows.push(t);
    }
    order.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let workspaces: Vec<_> = stages
        .iter()
        .map(|s| RefCell::new(s.mc.workspace()))
        .collect();
    let mut out = TrackWorst {
        value: f64::NEG_INFINITY,
        upper_bound: Some(f64::NEG_INFINITY),
        refined: 0,
        pairs: order.len(),
    };
    for (bound, c, p) in order {
        if bound * (1.0 + PRUNE_MARGIN) <= out.value {
            break;
        }
        let (ev, m, _) = cars[c];
        let tp = std::mem::take(&mut rows[c][p]);
        let ((w, _, _), _) = ev.refine_position(m, track, &stages[c], &workspaces[c], p, tp)?;
        out.value = out.value.max(w.value);
        out.upper_bound = out.upper_bound.zip(w.upper_bound).map(|(a, b)| a.max(b));
        out.refined += 1;
    }
    Ok(out)
}
