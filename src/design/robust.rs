//! The robust objective: the worst over a fleet of cars, and a statistic over
//! seeded construction-tolerance samples of the track (MODEL.md §9), with common random
//! numbers across designs.
//!
//! For a design (a sleeper count, or any track parameters):
//!
//! 1. **Nominal**: for every car `c` of the envelope's fleet (`[envelope] vehicles`, or the
//!    model's own car), the objective `J_c` of [`Evaluator`] on the regular track. The worst
//!    car is `argmax_c J_c` ([`RobustStats::worst_vehicle`]); its result carries the worst
//!    case (speed, load, position, frequency) the report shows.
//! 2. **Samples** (when the envelope gives `samples`, or the model states a tolerance):
//!    sample `k` of the track ([`crate::physics::tolerance::sample_track`], seed
//!    `envelope.seed`, the same stream `k` for every design) and its value
//!    `s_k = max_c J_c(track_k)`.
//! 3. **Objective**: the envelope's `sample_stat` (mean, p90 or worst) of the `s_k`, or the
//!    nominal worst `max_c J_c` without samples. That value ranks the designs.
//!
//! Without a fleet and without samples this is exactly [`Evaluator`] (the result carries no
//! [`RobustStats`]), so the plain studies' results are unchanged.
//!
//! Positions: a sample's track is not periodic, so shifting the car across one nominal bay
//! does not cover it; with samples, every sample **and the nominal** are evaluated with the
//! car at the same positions along the track (the envelope's `track_positions` over
//! `track_span_m`, [`Robust::layout`]), so that the nominal and the sample statistics
//! compare like with like and the objective is continuous as the tolerance tends to 0: a
//! zero tolerance gives samples equal to the nominal on that envelope (copied, not
//! recomputed: a zero-tolerance sample is the regular track, bit for bit). Without samples
//! (a fleet alone) the nominal keeps the model's own layout ([`PositionLayout::for_model`]).
//!
//! Samples need a tolerance: `samples` without `layout.tolerance` or `layout.perturbation`
//! is refused ([`Envelope::validate`]), and so are the sample settings that would do nothing
//! (checked where they are given: the study keys and the CLI flags).

use rayon::prelude::*;

use crate::design::objective::DesignResult;
use crate::design::objective::Envelope;
use crate::design::objective::Evaluator;
use crate::design::objective::PositionLayout;
use crate::design::objective::RobustStats;
use crate::design::objective::SampleStat;
use crate::design::objective::Statistic;
use crate::design::objective::DEFAULT_SAMPLES;
use crate::design::objective::{
    evaluate_sharing_stage, stage_cars, worst_over_cars, worst_over_staged,
};
use crate::error::Result;
use crate::numerics::acoustics::{db_sum, to_db};
use crate::physics::model::LoadCases;
use crate::physics::model::Model;
use crate::physics::model::Tolerance;
use crate::physics::tolerance::check_position_tolerance;
use crate::physics::tolerance::model_tolerance;
use crate::physics::tolerance::sample_track;
use crate::physics::track::Track;

/// The `q`-quantile (`0 ≤ q ≤ 1`) of `values` by linear interpolation between order
/// statistics (Hyndman & Fan type 7, the default of R and NumPy). `None` for no values.
pub fn quantile(values: &[f64], q: f64) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let h = q.clamp(0.0, 1.0) * (v.len() - 1) as f64;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(v.len() - 1);
    Some(v[lo] + (h - lo as f64) * (v[hi] - v[lo]))
}

/// The statistic of a sample set.
pub fn sample_statistic(stat: SampleStat, values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    Some(match stat {
        SampleStat::Mean => values.iter().sum::<f64>() / values.len() as f64,
        SampleStat::P90 => quantile(values, 0.9)?,
        SampleStat::Worst => values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
    })
}

/// [`sample_statistic`] of the values of `statistic`: for a level in dB
/// ([`Statistic::is_db`]) the mean is the energy mean `10·lg(Σ 10^{L/10}/n)`, the mean sound
/// power (a mean of dB values would understate a spread of levels); the quantiles and the
/// worst are those of the levels (a monotone map keeps the order). The energy mean of bounds
/// bounds the energy mean of the values, as the mean does.
pub fn sample_statistic_of(statistic: Statistic, stat: SampleStat, values: &[f64]) -> Option<f64> {
    if statistic.is_db() && stat == SampleStat::Mean && !values.is_empty() {
        let n = values.len() as f64;
        return Some(db_sum(values.iter().copied()) - to_db(n));
    }
    sample_statistic(stat, values)
}

/// The objective of designs, worst over a fleet and over tolerance samples.
pub struct Robust {
    base: Model,
    env: Envelope,
    /// `(name, evaluator)` per car; one entry named "" for the model's own car.
    fleet: Vec<(String, Evaluator)>,
    tolerance: Option<Tolerance>,
    samples: usize,
}

/// What the search driver needs of an objective: [`Evaluator`] (one car, nominal track) or
/// [`Robust`].
pub trait Objective: Sync {
    /// The base model the designs vary.
    fn base(&self) -> &Model;
    /// The envelope.
    fn envelope(&self) -> &Envelope;
    /// The objective of a design that differs from the base only in track parameters.
    fn evaluate(&self, model: &Model) -> Result<DesignResult>;
    /// The objective of the base model with `n` sleepers.
    fn evaluate_count(&self, n: usize) -> Result<DesignResult> {
        let mut m = self.base().clone();
        m.layout.sleepers = n;
        self.evaluate(&m)
    }
}

impl Objective for Evaluator {
    fn base(&self) -> &Model {
        Evaluator::base(self)
    }
    fn envelope(&self) -> &Envelope {
        Evaluator::envelope(self)
    }
    fn evaluate(&self, model: &Model) -> Result<DesignResult> {
        Evaluator::evaluate(self, model)
    }
}

/// Tolerance samples per design of the robust objective of `base` with `env`: the
/// envelope's `samples`, or [`DEFAULT_SAMPLES`] when the model states a tolerance and the
/// envelope gives none, else 0.
pub fn sample_count(base: &Model, env: &Envelope) -> usize {
    env.samples
        .unwrap_or(if model_tolerance(&base.layout).is_some() {
            DEFAULT_SAMPLES
        } else {
            0
        })
}

impl Robust {
    /// Validate and precompute every car's vehicle side.
    pub fn new(base: &Model, env: &Envelope) -> Result<Self> {
        base.validate()?;
        validate_model(base)?;
        env.validate(base, "envelope.")?;
        let mut fleet = Vec::new();
        if env.vehicles.is_empty() {
            fleet.push((String::new(), Evaluator::new(base, env)?));
        } else {
            let cars: Vec<Model> = env
                .vehicles
                .iter()
                .enumerate()
                .map(|(i, name)| car_model(base, &format!("envelope.vehicles[{i}]"), name))
                .collect::<Result<_>>()?;
            let evs: Vec<Evaluator> = cars
                .par_iter()
                .map(|m| Evaluator::new(m, env))
                .collect::<Result<_>>()?;
            for (name, ev) in env.vehicles.iter().zip(evs) {
                fleet.push((canonical_name(base, name), ev));
            }
        }
        let tolerance = model_tolerance(&base.layout);
        let samples = sample_count(base, env);
        Ok(Self {
            base: base.clone(),
            env: env.clone(),
            fleet,
            tolerance,
            samples,
        })
    }

    /// Whether this is the plain objective (one car, no samples).
    pub fn is_plain(&self) -> bool {
        self.samples == 0 && self.env.vehicles.is_empty()
    }

    /// Tolerance samples per design (0: none).
    pub fn samples(&self) -> usize {
        self.samples
    }

    /// The cars' evaluators, `(name, evaluator)` ("" for the model's own car).
    pub fn fleet(&self) -> &[(String, Evaluator)] {
        &self.fleet
    }

    /// Where the car goes for design `m` (with its car): with samples, the positions along
    /// the track (`track_positions` over `track_span_m`) for the nominal and every sample
    /// alike; without, the model's own layout ([`PositionLayout::for_model`]).
    pub fn layout(&self, m: &Model) -> PositionLayout {
        if self.samples > 0 {
            PositionLayout::Track {
                count: self.env.track_positions,
                span_m: self.env.track_span(m),
            }
        } else {
            PositionLayout::for_model(m, &self.env)
        }
    }

    /// The value of tolerance sample `k` of a design: the worst car on that track, the car
    /// at the positions of [`Robust::layout`].
    pub fn sample_value(&self, model: &Model, k: u64) -> Result<f64> {
        Ok(self.sample_value_bound(model, k)?.0)
    }

    /// The value of tolerance sample `k` ([`Robust::sample_value`]) and its certified upper
    /// bound over the speed range: the largest of the cars' bounds (`None` where a car has
    /// none).
    pub fn sample_value_bound(&self, model: &Model, k: u64) -> Result<(f64, Option<f64>)> {
        let tol = self.tolerance.clone().unwrap_or_default();
        // the tolerance on this design's own layout (its count), before any solve
        check_position_tolerance(model, &format!(" at N = {}", model.layout.sleepers))?;
        let track = sample_track(model, &tol, self.env.seed, k);
        let (cars, layouts) = self.cars_on(model);
        let w = worst_over_cars(&car_args(&cars, &layouts), &track)?;
        Ok((w.value, w.upper_bound))
    }

    /// The design `model` with each fleet car (its evaluator), and each car's positions
    /// ([`Robust::layout`]).
    fn cars_on(&self, model: &Model) -> (Vec<(&Evaluator, Model)>, Vec<PositionLayout>) {
        let cars: Vec<(&Evaluator, Model)> = self
            .fleet
            .iter()
            .map(|(name, ev)| (ev, with_car(model, ev, name)))
            .collect();
        let layouts = cars.iter().map(|(_, m)| self.layout(m)).collect();
        (cars, layouts)
    }

    /// The nominal objective of each car on the regular track of a design, the car at the
    /// positions of [`Robust::layout`].
    fn nominal(&self, model: &Model) -> Result<Vec<DesignResult>> {
        self.fleet
            .iter()
            .map(|(name, ev)| {
                let m = with_car(model, ev, name);
                if self.samples == 0 {
                    return ev.evaluate(&m);
                }
                m.layout.validate()?;
                m.support.validate()?;
                ev.evaluate_track_with(&m, &Track::from_model(&m), &self.layout(&m))
            })
            .collect()
    }
}

/// Whether the robust objective of `model` has tolerance samples: the model states a
/// tolerance (`layout.tolerance` or `layout.perturbation`, zero included: its samples are
/// the nominal track). The sample settings (`samples`, `seed`, `sample_stat`) act only then.
pub fn has_samples(model: &Model) -> bool {
    model_tolerance(&model.layout).is_some()
}

/// Whether the objective of `model` places the car along the track (`track_positions`
/// over `track_span_m`): with tolerance samples ([`Robust::layout`]) or explicit positions
/// that are not the regular layout ([`PositionLayout::for_model`]). (Spacing patterns do
/// too, whatever the model: their callers add that.)
pub fn uses_track_positions(model: &Model, env: &Envelope) -> bool {
    has_samples(model)
        || matches!(
            PositionLayout::for_model(model, env),
            PositionLayout::Track { .. }
        )
}

/// Every layout a search samples keeps the model's position tolerance
/// ([`check_position_tolerance`]): each count of `counts` (the largest is the tightest on a
/// regular layout; explicit positions fix the count and are the model's own layout) and,
/// for a spacing refinement, its smallest spacing `spacing_min_m` (the regular layout of
/// spacing `a` has end gaps `a/2`). `what` names where the counts come from (`"--sleepers"`,
/// `"line_types[0]"`). Checked before any case runs; the error names the tolerance key.
pub fn check_tolerance_counts(
    model: &Model,
    counts: &[usize],
    spacing_min_m: Option<f64>,
    what: &str,
) -> std::result::Result<(), crate::error::InvalidInput> {
    if model.layout.tolerance.is_none() && model.layout.perturbation.is_none() {
        return Ok(());
    }
    if model.layout.positions_m.is_none() {
        if let Some(&n) = counts.iter().max() {
            let mut m = model.clone();
            m.layout.sleepers = n;
            check_position_tolerance(&m, &format!(" at N = {n} (a count of {what})"))?;
        }
    }
    if let (Some(a), Some(&n)) = (spacing_min_m, counts.first()) {
        let mut m = model.clone();
        m.layout.positions_m = None;
        m.layout.sleepers = n;
        m.layout.length_m = a * n as f64;
        check_position_tolerance(
            &m,
            &format!(" at the spacing refinement's smallest spacing {a} m"),
        )?;
    }
    Ok(())
}

/// The robust parts of a model: every `[[model.vehicles]]` entry resolves, and
/// `layout.tolerance` keeps its rules (and is not given beside `layout.perturbation`).
pub fn validate_model(m: &Model) -> std::result::Result<(), crate::error::InvalidInput> {
    if let Some(t) = &m.layout.tolerance {
        if m.layout.perturbation.is_some() {
            return Err(crate::error::InvalidInput::new(
                "layout.tolerance",
                "give either layout.tolerance or layout.perturbation, not both \
                 (perturbation is the older form of the same tolerances)",
                "both",
            ));
        }
        t.validate(m, "layout.tolerance")?;
    }
    crate::physics::fleet::resolve_all(&m.vehicles)?;
    Ok(())
}

/// The model with car `name`'s vehicle and load cases.
/// The cars an envelope covers, `(name, model)`: every `envelope.vehicles` entry (its
/// canonical name, the base model with that car and its load cases), or the base model's own
/// car (named "") without a fleet.
pub fn fleet_models(base: &Model, env: &Envelope) -> Result<Vec<(String, Model)>> {
    if env.vehicles.is_empty() {
        return Ok(vec![(String::new(), base.clone())]);
    }
    env.vehicles
        .iter()
        .enumerate()
        .map(|(i, name)| {
            let m = car_model(base, &format!("envelope.vehicles[{i}]"), name)?;
            Ok((canonical_name(base, name), m))
        })
        .collect()
}

fn car_model(base: &Model, field: &str, name: &str) -> Result<Model> {
    let car = crate::physics::fleet::lookup(field, name, &base.vehicles)?;
    let mut m = base.clone();
    m.vehicle = car.vehicle;
    m.loads = LoadCases(car.loads);
    Ok(m)
}

fn canonical_name(base: &Model, name: &str) -> String {
    crate::physics::fleet::lookup("envelope.vehicles", name, &base.vehicles)
        .map(|c| c.name)
        .unwrap_or_else(|_| name.to_string())
}

/// A design model carrying the car of `ev` (its base's vehicle and loads).
fn with_car(model: &Model, ev: &Evaluator, name: &str) -> Model {
    if name.is_empty() {
        return model.clone();
    }
    let mut m = model.clone();
    m.vehicle = ev.base().vehicle.clone();
    m.loads = ev.base().loads.clone();
    m
}

/// The arguments of [`worst_over_cars`] from [`Robust::cars_on`].
fn car_args<'a>(
    cars: &'a [(&'a Evaluator, Model)],
    layouts: &'a [PositionLayout],
) -> Vec<(&'a Evaluator, &'a Model, &'a PositionLayout)> {
    cars.iter()
        .zip(layouts)
        .map(|((ev, m), l)| (*ev, m, l))
        .collect()
}

impl Objective for Robust {
    fn base(&self) -> &Model {
        &self.base
    }
    fn envelope(&self) -> &Envelope {
        &self.env
    }
    fn evaluate(&self, model: &Model) -> Result<DesignResult> {
        if self.is_plain() {
            return self.fleet[0].1.evaluate(model);
        }
        let nominal = self.checked_nominal(model)?;
        let sampled = if self.samples_are_nominal() {
            None
        } else {
            Some(
                (0..self.samples as u64)
                    .into_par_iter()
                    .map(|k| self.sample_value_bound(model, k))
                    .collect::<Result<Vec<_>>>()?,
            )
        };
        self.compose(nominal, sampled)
    }
}

impl Robust {
    /// The nominal of every car ([`Robust::nominal`]), the position tolerance checked first.
    fn checked_nominal(&self, model: &Model) -> Result<Vec<DesignResult>> {
        if self.samples > 0 {
            // the tolerance on this design's layout, before any solve
            check_position_tolerance(model, &format!(" at N = {}", model.layout.sleepers))?;
        }
        self.nominal(model)
    }

    /// Whether this objective samples tracks of a non-zero tolerance (whose grid stages
    /// [`evaluate_shared`] may share between objectives).
    pub fn has_sampled_tracks(&self) -> bool {
        !self.is_plain() && !self.samples_are_nominal()
    }

    /// Whether every sample is the regular track on the nominal's positions (no samples, or
    /// a zero tolerance): the samples are then the nominal's value, not computed.
    fn samples_are_nominal(&self) -> bool {
        self.samples == 0 || self.tolerance.as_ref().is_none_or(Tolerance::is_zero)
    }

    /// The design's result from its cars' nominal results and its samples' `(value, bound)`
    /// (`None` where [`Robust::samples_are_nominal`]).
    fn compose(
        &self,
        nominal: Vec<DesignResult>,
        sampled: Option<Vec<(f64, Option<f64>)>>,
    ) -> Result<DesignResult> {
        let mut wi = 0;
        for (i, r) in nominal.iter().enumerate() {
            if r.value > nominal[wi].value {
                wi = i;
            }
        }
        let vehicles: Vec<(String, f64)> = self
            .fleet
            .iter()
            .zip(&nominal)
            .map(|((n, _), r)| (n.clone(), r.value))
            .collect();
        let nominal_value = nominal.get(wi).map_or(f64::NAN, |r| r.value);
        // a bound of every car bounds the worst car (the fleet's nominal)
        let nominal_bound = nominal
            .iter()
            .map(|r| r.worst_upper_bound)
            .try_fold(f64::NEG_INFINITY, |m, b| b.map(|b| m.max(b)));
        let fallbacks: usize = nominal.iter().map(|r| r.dense_fallbacks).sum();
        let (samples, bounds): (Vec<f64>, Vec<Option<f64>>) = match sampled {
            // every sample is the regular track on the nominal's positions: its value
            None => (
                vec![nominal_value; self.samples],
                vec![nominal_bound; self.samples],
            ),
            Some(v) => v.into_iter().unzip(),
        };
        // Per sample a bound of its value: the mean, the order statistics (p90 by linear
        // interpolation between two of them) and the worst of the bounds are at least those
        // of the values, so the sample statistic of the bounds bounds the objective.
        let bounds: Option<Vec<f64>> = bounds.into_iter().collect();
        let stat = self.env.sample_stat;
        let mut result =
            nominal
                .into_iter()
                .nth(wi)
                .ok_or_else(|| crate::error::Error::Numerical {
                    what: "robust objective",
                    frequency_hz: f64::NAN,
                    detail: "empty fleet".into(),
                })?;
        let statistic = self.env.statistic;
        result.value = sample_statistic_of(statistic, stat, &samples).unwrap_or(nominal_value);
        result.worst_upper_bound = match bounds {
            Some(b) if !b.is_empty() => sample_statistic_of(statistic, stat, &b),
            _ if self.samples == 0 => nominal_bound,
            _ => None,
        };
        result.dense_fallbacks = fallbacks;
        result.robust = Some(RobustStats {
            worst_vehicle: vehicles[wi].0.clone(),
            vehicles,
            nominal: nominal_value,
            sample_stat: stat,
            seed: self.env.seed,
            mean: sample_statistic_of(statistic, SampleStat::Mean, &samples),
            p10: quantile(&samples, 0.1),
            p50: quantile(&samples, 0.5),
            p90: quantile(&samples, 0.9),
            samples,
            prob_best: None,
        });
        Ok(result)
    }

    /// Whether the tolerance samples of `other` on a design are the tracks of this
    /// objective's samples and can take their grid stages from this objective's
    /// ([`evaluate_shared`]): both sampled (non-zero tolerance), the same base model (so the
    /// same tolerance, track and cars), samples, seed, fleet and car positions.
    fn samples_shared_with(&self, other: &Robust) -> bool {
        let (a, b) = (&self.env, &other.env);
        !self.samples_are_nominal()
            && !other.samples_are_nominal()
            && self.base == other.base
            && self.samples == other.samples
            && a.seed == b.seed
            && a.vehicles == b.vehicles
            && a.track_positions == b.track_positions
            && a.track_span_m == b.track_span_m
    }
}

/// The objectives `objs` (the line types of one study, say) of one design, their tolerance
/// samples sharing grid stages where they can: the objectives whose samples are the same
/// tracks (`Robust::samples_shared_with`: the same base model, samples, seed, fleet and car
/// positions) take every sample's grid stage (the transfer rows of every car position, one
/// factorisation per frequency) from the one of them with
/// the most loads, once per sample and car ([`stage_cars`], [`worst_over_staged`]: each
/// objective's rows of the loads it has; a car whose loads, grid or positions the stage does
/// not hold computes its own). Plain objectives (one car, no samples: every one of `objs`)
/// share the design's own grid stage the same way ([`evaluate_sharing_stage`]). Every result
/// is [`Objective::evaluate`]'s, bit for bit. An error names the objective it came from (its
/// index in `objs`).
pub fn evaluate_shared(
    objs: &[&Robust],
    model: &Model,
) -> std::result::Result<Vec<DesignResult>, (usize, crate::error::Error)> {
    if objs.iter().all(|o| o.is_plain()) {
        // one car each, no samples: one grid stage of the design for all of them
        let evs: Vec<&Evaluator> = objs.iter().map(|o| &o.fleet[0].1).collect();
        return evaluate_sharing_stage(&evs, model);
    }
    let mut out: Vec<Option<DesignResult>> = vec![None; objs.len()];
    let mut nominal: Vec<Option<Vec<DesignResult>>> = vec![None; objs.len()];
    // those of `objs` sampled, grouped by shared samples: the group's first member leads
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for (i, o) in objs.iter().enumerate() {
        if o.is_plain() || o.samples_are_nominal() {
            out[i] = Some(o.evaluate(model).map_err(|e| (i, e))?);
            continue;
        }
        nominal[i] = Some(o.checked_nominal(model).map_err(|e| (i, e))?);
        match groups
            .iter_mut()
            .find(|g| objs[g[0]].samples_shared_with(o))
        {
            Some(g) => g.push(i),
            None => groups.push(vec![i]),
        }
    }
    for g in &groups {
        // the donor of the grid stages: the member with the most loads (summed over cars)
        let loads =
            |i: usize| -> usize { objs[i].fleet.iter().map(|(_, e)| e.loads().len()).sum() };
        let donor = g
            .iter()
            .copied()
            .max_by_key(|&i| (loads(i), std::cmp::Reverse(i)))
            .unwrap_or(g[0]);
        let d = objs[donor];
        let tol = d.tolerance.clone().unwrap_or_default();
        let per_sample: Vec<Vec<(f64, Option<f64>)>> = (0..d.samples as u64)
            .into_par_iter()
            .map(|k| {
                let track = sample_track(model, &tol, d.env.seed, k);
                let (cars, layouts) = d.cars_on(model);
                let stages =
                    stage_cars(&car_args(&cars, &layouts), &track).map_err(|e| (donor, e))?;
                g.iter()
                    .map(|&i| {
                        let (cars, layouts) = objs[i].cars_on(model);
                        worst_over_staged(&car_args(&cars, &layouts), &track, &stages)
                            .map(|w| (w.value, w.upper_bound))
                            .map_err(|e| (i, e))
                    })
                    .collect()
            })
            .collect::<std::result::Result<_, _>>()?;
        for (j, &i) in g.iter().enumerate() {
            let sampled = per_sample.iter().map(|s| s[j]).collect();
            let nom = nominal[i].take().unwrap_or_default();
            out[i] = Some(objs[i].compose(nom, Some(sampled)).map_err(|e| (i, e))?);
        }
    }
    out.into_iter()
        .enumerate()
        .map(|(i, r)| {
            r.ok_or_else(|| {
                (
                    i,
                    crate::error::Error::Failure {
                        what: "robust objective",
                        detail: "a design was not evaluated".into(),
                    },
                )
            })
        })
        .collect()
}

/// Fill in [`RobustStats::prob_best`] across the designs of one sweep (ascending count):
/// in each sample `k`, the design with the lowest `s_k` wins (ties to the first, i.e. fewer
/// sleepers); a design's probability is its share of wins. Needs every design to carry the
/// same number of samples (common random numbers); otherwise nothing is filled in.
pub fn prob_best(results: &mut [DesignResult]) {
    let s = match results.first().and_then(|r| r.robust.as_ref()) {
        Some(r) if !r.samples.is_empty() => r.samples.len(),
        _ => return,
    };
    if !results
        .iter()
        .all(|r| r.robust.as_ref().is_some_and(|x| x.samples.len() == s))
    {
        return;
    }
    let mut wins = vec![0usize; results.len()];
    for k in 0..s {
        let mut best = 0;
        let mut best_v = f64::INFINITY;
        for (i, r) in results.iter().enumerate() {
            let v = r.robust.as_ref().map_or(f64::INFINITY, |x| x.samples[k]);
            if v < best_v {
                best_v = v;
                best = i;
            }
        }
        wins[best] += 1;
    }
    for (r, w) in results.iter_mut().zip(wins) {
        if let Some(x) = r.robust.as_mut() {
            x.prob_best = Some(w as f64 / s as f64);
        }
    }
}

/// Fraction of the samples in which design `i` is within `margin` (a fraction, 0.1 = 10 %)
/// of that sample's best design: `s_k(i) ≤ (1 + margin)·min_j s_k(j)`. `None` without
/// common samples.
pub fn prob_within(results: &[&DesignResult], i: usize, margin: f64) -> Option<f64> {
    prob_within_limit(results, i, |best| (1.0 + margin) * best)
}

/// Fraction of the samples in which design `i` is at most `limit(best)`, `best` that
/// sample's best design: `s_k(i) ≤ limit(min_j s_k(j))` (the relative margin of
/// [`prob_within`], or a margin in dB for a dB statistic). `None` without common samples.
pub fn prob_within_limit(
    results: &[&DesignResult],
    i: usize,
    limit: impl Fn(f64) -> f64,
) -> Option<f64> {
    let samples: Vec<&Vec<f64>> = results
        .iter()
        .map(|r| r.robust.as_ref().map(|x| &x.samples))
        .collect::<Option<_>>()?;
    let s = samples.first()?.len();
    if s == 0 || samples.iter().any(|v| v.len() != s) || i >= samples.len() {
        return None;
    }
    let hits = (0..s)
        .filter(|&k| {
            let best = samples.iter().map(|v| v[k]).fold(f64::INFINITY, f64::min);
            samples[i][k] <= limit(best)
        })
        .count();
    Some(hits as f64 / s as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_type_7() {
        let v = [4.0, 1.0, 3.0, 2.0, 5.0];
        assert_eq!(quantile(&v, 0.5), Some(3.0));
        assert!((quantile(&v, 0.9).unwrap() - 4.6).abs() < 1e-12);
        assert!((quantile(&v, 0.1).unwrap() - 1.4).abs() < 1e-12);
        assert_eq!(quantile(&[2.0], 0.9), Some(2.0));
        assert_eq!(quantile(&[], 0.9), None);
        assert_eq!(sample_statistic(SampleStat::Worst, &v), Some(5.0));
        assert_eq!(sample_statistic(SampleStat::Mean, &v), Some(3.0));
    }
}
