//! The worst case of one track over the car positions and the cars of a fleet, value and
//! certified bound only ([`worst_over_cars`]): what a tolerance sample of the robust objective
//! needs (`s_k = max_c J_c(track_k)`, [`crate::design::robust`]).
//!
//! Every (car, position) pair costs its grid stage (the transfer rows on the grid, one
//! factorisation per frequency for every position of a car), then its refinements and
//! certificate, which cost several times more. Only the largest value counts, so a pair whose
//! upper bound over the whole speed range and band (`Evaluator::position_bound`) cannot
//! reach the largest value refined so far is skipped: the pairs are refined highest bound
//! first and the search stops at the first pair whose bound, times `1 +` [`PRUNE_MARGIN`], is
//! at most that value. A skipped pair's value and certified bound are at most its bound, so
//! the largest value is the one every pair would give, bit for bit, and the largest
//! certified bound of the refined pairs bounds every pair (it is at least the largest value).
//!
//! A stage serves other envelopes too: the line types of a study take the rows of their loads
//! from one stage of a tolerance sample ([`worst_over_staged`]) or of the design itself
//! ([`evaluate_sharing_stage`], plain objectives).

use std::cell::RefCell;

use crate::error::Result;
use crate::physics::model::{LoadCase, Model};
use crate::physics::track::Track;
use crate::C64;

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
    if !prunable(cars) {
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
    let mut stages = stage_cars(cars, track)?;
    let rows = stages
        .iter_mut()
        .map(|s| std::mem::take(&mut s.rows))
        .collect();
    let refs: Vec<&GridStage> = stages.iter().map(|s| &s.stage).collect();
    refine_pruned(cars, track, &refs, rows)
}

/// One car's grid stage on one track ([`stage_cars`]): what [`worst_over_staged`] reads, for
/// this car's objective and for the objectives of other envelopes that share its grid (their
/// loads among this stage's loads, the same grid, car and positions).
pub struct CarStage {
    stage: GridStage,
    /// The transfer rows, `rows[p][k·nl + l]` for the loads `loads`.
    rows: Vec<Vec<[C64; 4]>>,
    loads: Vec<LoadCase>,
    freqs: Vec<f64>,
    /// The design with the car the stage was computed for.
    model: Model,
    layout: PositionLayout,
}

/// The grid stage of every car of `cars` on `track` (as [`worst_over_cars`] takes them),
/// the layouts checked first.
pub fn stage_cars(
    cars: &[(&Evaluator, &Model, &PositionLayout)],
    track: &Track,
) -> Result<Vec<CarStage>> {
    cars.iter()
        .map(|(ev, m, layout)| {
            layout.validate("envelope.")?;
            layout.check_geometry(m, "envelope.")?;
            let (stage, rows) = ev.grid_stage(m, track, layout)?;
            Ok(CarStage {
                stage,
                rows,
                loads: ev.loads.clone(),
                freqs: ev.freqs.clone(),
                model: (*m).clone(),
                layout: **layout,
            })
        })
        .collect()
}

/// [`worst_over_cars`] from grid stages computed before ([`stage_cars`], `stages[c]` for car
/// `c`), possibly for another envelope: a car whose stage has its grid, car, positions and
/// every one of its loads takes its rows from the stage (the transfer rows of a load do not
/// depend on the other loads: the same bits); any other car computes its own. The same
/// pruning, the same result bit for bit.
pub fn worst_over_staged(
    cars: &[(&Evaluator, &Model, &PositionLayout)],
    track: &Track,
    stages: &[CarStage],
) -> Result<TrackWorst> {
    if !prunable(cars) {
        return worst_over_cars(cars, track);
    }
    let mut own: Vec<Option<CarStage>> = Vec::with_capacity(cars.len());
    let mut rows: Vec<Vec<Vec<[C64; 4]>>> = Vec::with_capacity(cars.len());
    for (c, &(ev, m, layout)) in cars.iter().enumerate() {
        match stages.get(c).and_then(|s| s.rows_for(ev, m, layout)) {
            Some(r) => {
                own.push(None);
                rows.push(r);
            }
            None => {
                let mut s = stage_cars(&[(ev, m, layout)], track)?
                    .pop()
                    .ok_or_else(|| crate::error::Error::Failure {
                        what: "objective",
                        detail: "no grid stage".into(),
                    })?;
                rows.push(std::mem::take(&mut s.rows));
                own.push(Some(s));
            }
        }
    }
    let refs: Vec<&GridStage> = own
        .iter()
        .zip(stages)
        .map(|(o, s)| o.as_ref().map_or(&s.stage, |o| &o.stage))
        .collect();
    refine_pruned(cars, track, &refs, rows)
}

/// The objectives of the evaluators `evs` (the line types of one study, say) of the design
/// `model` on its regular track, each [`Evaluator::evaluate`]'s result bit for bit, with one
/// grid stage shared: the evaluator with the most loads among those that can take a stage
/// (a refined peak or band statistic with several car positions) computes it, and every
/// other one whose loads, grid and car positions it holds takes its transfer rows from it
/// ([`CarStage`]; the rows of a load do not depend on the other loads). Where nothing can be shared, or the model or the donor's
/// stage fails, each evaluates alone, in order, so an error is the one that evaluation
/// gives. An error names the evaluator it came from (its index in `evs`).
pub fn evaluate_sharing_stage(
    evs: &[&Evaluator],
    model: &Model,
) -> std::result::Result<Vec<DesignResult>, (usize, crate::error::Error)> {
    let alone = || -> std::result::Result<Vec<DesignResult>, (usize, crate::error::Error)> {
        evs.iter()
            .enumerate()
            .map(|(i, ev)| ev.evaluate(model).map_err(|e| (i, e)))
            .collect()
    };
    if evs.len() < 2 || model.layout.validate().is_err() || model.support.validate().is_err() {
        return alone();
    }
    let layouts: Vec<PositionLayout> = evs
        .iter()
        .map(|ev| PositionLayout::for_model(model, &ev.env))
        .collect();
    let takes: Vec<bool> = evs
        .iter()
        .zip(&layouts)
        .map(|(ev, l)| ev.takes_stage(model, l))
        .collect();
    let donor = (0..evs.len())
        .filter(|&i| takes[i])
        .max_by_key(|&i| (evs[i].loads.len(), std::cmp::Reverse(i)));
    let Some(d) = donor else {
        return alone();
    };
    let track = Track::from_model(model);
    let Some(mut stage) = stage_cars(&[(evs[d], model, &layouts[d])], &track)
        .ok()
        .and_then(|mut v| v.pop())
    else {
        return alone();
    };
    let mut rows: Vec<Option<Vec<Vec<[C64; 4]>>>> = (0..evs.len())
        .map(|i| {
            (takes[i] && i != d)
                .then(|| stage.rows_for(evs[i], model, &layouts[i]))
                .flatten()
        })
        .collect();
    rows[d] = Some(std::mem::take(&mut stage.rows));
    evs.iter()
        .enumerate()
        .map(|(i, ev)| {
            let staged = rows[i].take().map(|r| (&stage.stage, r));
            ev.evaluate_track_staged(model, &track, &layouts[i], staged)
                .map_err(|e| (i, e))
        })
        .collect()
}

/// The pruned search of [`worst_over_cars`] over the grid stages `stages[c]` and transfer
/// rows `rows[c][p]` of every car `c`: every pair bounded, refined highest bound first until a
/// bound, times `1 +` [`PRUNE_MARGIN`], is at most the largest value refined.
fn refine_pruned(
    cars: &[(&Evaluator, &Model, &PositionLayout)],
    track: &Track,
    stages: &[&GridStage],
    mut rows: Vec<Vec<Vec<[C64; 4]>>>,
) -> Result<TrackWorst> {
    // (bound, car, position)
    let mut order: Vec<(f64, usize, usize)> = Vec::new();
    for (c, &(ev, m, _)) in cars.iter().enumerate() {
        let filters = load_filters(m, &ev.loads);
        for (p, tp) in rows[c].iter().enumerate() {
            order.push((ev.position_bound(m, &filters, tp), c, p));
        }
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
        let ((w, _, _), _) = ev.refine_position(m, track, stages[c], &workspaces[c], p, tp)?;
        out.value = out.value.max(w.value);
        out.upper_bound = out.upper_bound.zip(w.upper_bound).map(|(a, b)| a.max(b));
        out.refined += 1;
    }
    Ok(out)
}

/// Whether every car's objective is the worst over positions of a peak statistic with a
/// derived bound, and refines with several positions (each refined position then takes a
/// plan of its own, never the stage's: a shared stage's plan holds another envelope's loads).
fn prunable(cars: &[(&Evaluator, &Model, &PositionLayout)]) -> bool {
    cars.iter().all(|(ev, m, layout)| {
        ev.takes_stage(m, layout)
            && ev.env.position_stat == PositionStat::Worst
            && ev.env.why_not_certified(m).is_none()
    })
}

impl CarStage {
    /// The rows of this stage for the objective of `ev` on the design `m` with the car at
    /// `layout`, `rows[p][k·nl + l]` in `ev`'s load order: `None` unless the stage has the
    /// same grid, design (car included), positions and every load of `ev`.
    fn rows_for(
        &self,
        ev: &Evaluator,
        m: &Model,
        layout: &PositionLayout,
    ) -> Option<Vec<Vec<[C64; 4]>>> {
        if self.freqs != ev.freqs || self.model != *m || self.layout != *layout {
            return None;
        }
        let map: Vec<usize> = ev
            .loads
            .iter()
            .map(|l| self.loads.iter().position(|s| s == l))
            .collect::<Option<_>>()?;
        let (nl, nls) = (map.len(), self.loads.len());
        let nf = self.freqs.len();
        Some(
            self.rows
                .iter()
                .map(|tp| {
                    let mut r = Vec::with_capacity(nf * nl);
                    for k in 0..nf {
                        r.extend(map.iter().map(|&j| tp[k * nls + j]));
                    }
                    r
                })
                .collect(),
        )
    }
}
