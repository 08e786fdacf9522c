//! One pattern case of a study: the objective of a layout (plain or robust,
//! [`PatternObjective`]), the search and its checks on the uniform and pattern layouts
//! ([`pattern_case`], [`check_case`]), and the gain in dB.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::design::objective::Envelope;
use crate::design::objective::PositionLayout;
use crate::design::objective::{worst_over_cars, Evaluator};
use crate::design::robust::quantile;
use crate::design::robust::sample_count;
use crate::design::robust::sample_statistic_of;
use crate::design::robust::Objective as _;
use crate::design::robust::Robust;
use crate::error::{InvalidInput, Result};
use crate::physics::model::Model;
use crate::physics::tolerance::model_tolerance;
use crate::physics::tolerance::sample_track;
use crate::physics::track::Track;

use super::*;

/// Gain of a pattern over the regular layout, dB: `10·log10(uniform/pattern)` for a
/// mean-square statistic (PSD, m², …), `20·log10` for an amplitude (`band_rms`, m). A
/// pattern case takes [`crate::design::objective::Statistic::gain_db`], which is this for
/// those statistics and the difference `uniform − pattern` for a dB statistic.
pub fn gain_db(uniform: f64, pattern: f64, amplitude: bool) -> f64 {
    let f = if amplitude { 20.0 } else { 10.0 };
    f * (uniform / pattern).log10()
}

/// Mean decay rate over the one-third-octave bands inside `band` (Hz), dB/m; NaN when no
/// band centre lies inside.
pub fn band_mean_decay(bands: &[crate::design::decay::BandDecay], band: [f64; 2]) -> f64 {
    let inside: Vec<f64> = bands
        .iter()
        .filter(|b| b.band_hz >= band[0] * 0.999 && b.band_hz <= band[1] * 1.001)
        .map(|b| b.decay_db_per_m)
        .collect();
    if inside.is_empty() {
        f64::NAN
    } else {
        inside.iter().sum::<f64>() / inside.len() as f64
    }
}

/// The stretch of track the pattern objective places the car along, m: the envelope's
/// `track_span_m` when the study gives it, else [`Envelope::track_span`] (10 m, shortened on
/// a short rail) rounded down to whole cells of the family, `⌊span/(K·a)⌋·K·a` (at least one
/// cell when one fits; the unrounded span otherwise), so every relative position of car and
/// cell is weighted alike. With `a = 50/83 m`: alternating (`K = 2`, 1.205 m) covers 8 cells
/// = 9.639 m, `cell:4` (2.410 m) 4 cells = 9.639 m; at `N = 91` (`a` = 0.549 m) alternating
/// 9 cells = 9.890 m, `cell:4` 4 cells = 8.791 m.
pub fn pattern_span_m(env: &Envelope, model: &Model, family: PatternFamily, n: usize) -> f64 {
    let span = env.track_span(model);
    if env.track_span_m.is_some() {
        return span;
    }
    let cell = family.cell_len(n).max(1) as f64 * model.layout.length_m / n as f64;
    let cells = (span / cell * (1.0 + 1e-12)).floor();
    if cells >= 1.0 {
        cells * cell
    } else {
        span
    }
}

/// The car positions of the independent check of a [`pattern_case`]: twice the envelope's
/// `track_positions` (at most [`crate::design::objective::MAX_TRACK_POSITIONS`]) over the
/// envelope's own stretch of track ([`Envelope::track_span`], not rounded to whole cells),
/// the same for the regular and the patterned layout.
pub fn check_layout(env: &Envelope, model: &Model) -> PositionLayout {
    PositionLayout::Track {
        count: (2 * env.track_positions).min(crate::design::objective::MAX_TRACK_POSITIONS),
        span_m: env.track_span(model),
    }
}

/// The smallest sleeper gap, m, of any layout a search of `spec` at `n` sleepers on
/// `length_m` may evaluate ([`crate::physics::model::Layout::min_gap`]: the gaps between
/// sleepers and the distances to the rail ends): every bay is at least `spacing_min_m` and
/// the end bay is split in half between the rail ends, so `spacing_min_m/2` when the end bay
/// is a pattern bay (random, or a cell family whose cells fill the rail, `N mod K = 0`),
/// else `min(spacing_min_m, a/2)`; `a/2` for `cell:1` (the regular layout).
pub fn smallest_gap_m(spec: &PatternSpec, n: usize, length_m: f64) -> f64 {
    let a = length_m / n as f64;
    let lo = spec.spacing_min_m;
    let end_patterned = match spec.family {
        PatternFamily::Cell(k) if k < 2 => return 0.5 * a,
        PatternFamily::Random { .. } => true,
        f => n.is_multiple_of(f.cell_len(n)),
    };
    if end_patterned {
        0.5 * lo
    } else {
        lo.min(0.5 * a)
    }
}

/// Everything a [`pattern_case`] of `spec` at `n` sleepers on `base` with `env` needs,
/// checked before any work (no solve), so that a case is refused before its search rather
/// than after it: the rules of [`PatternSpec::validate`] (fields as there); enough sleepers
/// for the EN 15461 decay rates of both layouts (field `sleepers`: `P + 1 ≤ N` on the
/// regular layout, `P + K ≤ N` over one cell of `K ≤` [`MAX_CELL`] bays, `P` = 29 response
/// positions, [`crate::design::decay::en15461_pattern`]); the model's construction tolerance
/// against the smallest gap any searched layout may have ([`smallest_gap_m`]; the rules of
/// [`crate::physics::tolerance`] and of `layout.perturbation`, fields
/// `layout.tolerance.position_mm` / `layout.perturbation.position_std_m`); and the car
/// positions along the track of the search and of the independent check on the rail (fields
/// `envelope.track_positions` / `envelope.track_span_m`).
pub fn check_case(
    base: &Model,
    env: &Envelope,
    spec: &PatternSpec,
    n: usize,
) -> std::result::Result<(), InvalidInput> {
    let l = base.layout.length_m;
    spec.validate(n, l)?;
    let p = crate::design::decay::En15461Options::default().positions;
    let k = spec.family.cell_len(n).clamp(1, MAX_CELL);
    if n < p + k {
        return Err(InvalidInput::new(
            "sleepers",
            format!(
                "must be at least {} for the EN 15461 decay rates the pattern case reports \
                 ({p} response bays after each of the {k} excitation bay(s) of one cell of {})",
                p + k,
                spec.family.label()
            ),
            n,
        ));
    }
    let mut model = base.clone();
    model.layout.sleepers = n;
    model.layout.positions_m = None;
    let gap = smallest_gap_m(spec, n, l);
    let why = format!(
        "the smallest sleeper gap a layout of {} may have at N = {n} ({:.1} mm: bays down to \
         spacing_min_m = {} m, the end bay split between the rail ends)",
        spec.family.label(),
        gap * 1e3,
        spec.spacing_min_m
    );
    if let Some(t) = &model.layout.tolerance {
        if !(t.position_mm * 1e-3 < 0.5 * gap) {
            return Err(InvalidInput::new(
                "layout.tolerance.position_mm",
                format!(
                    "must be below half {why}, so that sleepers never cross and none leaves \
                     the rail; lower it or raise spacing_min_m"
                ),
                t.position_mm,
            ));
        }
    } else if let Some(t) = &model.layout.perturbation {
        if !(t.position_std_m < gap / 6.0) {
            return Err(InvalidInput::new(
                "layout.perturbation.position_std_m",
                format!(
                    "must be below 1/6 of {why}, so that ±3σ keeps the sleepers in order and \
                     on the rail; lower it or raise spacing_min_m"
                ),
                t.position_std_m,
            ));
        }
    }
    if spec.search_under == SearchUnder::Samples && sample_count(&model, env) == 0 {
        return Err(InvalidInput::new(
            "search_under",
            "samples needs construction-tolerance samples (a layout.tolerance or \
             layout.perturbation, and envelope.samples at least 1): the study has none",
            "samples",
        ));
    }
    let search_layout = PositionLayout::Track {
        count: env.track_positions,
        span_m: pattern_span_m(env, &model, spec.family, n),
    };
    for layout in [search_layout, check_layout(env, &model)] {
        layout.validate("envelope.")?;
        layout.check_geometry(&model, "envelope.")?;
    }
    Ok(())
}

/// What the pattern objective gives for one layout.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatternValue {
    /// The objective: `sample_stat` of the tolerance samples when sampled, else the nominal
    /// worst over the fleet.
    pub value: f64,
    /// The worst over the fleet on the nominal (unperturbed) layout.
    pub nominal: f64,
    /// Sample values (worst car on sample `k`), empty without samples.
    pub samples: Vec<f64>,
    pub p10: Option<f64>,
    pub p50: Option<f64>,
    pub p90: Option<f64>,
}

/// The pattern objective built from a [`Robust`] objective (its fleet, tolerance and
/// samples): for a layout (sleeper positions, m), every car of the fleet is placed at
/// `envelope.track_positions` positions along the track over [`pattern_span_m`] — the
/// same positions for the patterned and the regular layout, so their values compare — and
/// the value is the worst car; with tolerance samples, sample `k` is the layout (as
/// `layout.positions_m`) plus the offsets and pad factors of
/// [`crate::physics::tolerance::sample_track`]`(model, tolerance, envelope.seed, k)` (common
/// random numbers across layouts), and the objective is the envelope's `sample_stat` of the
/// samples. `sampled = false` leaves the samples out (the nominal search).
pub struct PatternObjective<'a> {
    robust: &'a Robust,
    layout: PositionLayout,
    sampled: bool,
}

impl<'a> PatternObjective<'a> {
    /// The objective for `family` at `n` sleepers on the robust objective's base model.
    pub fn new(robust: &'a Robust, family: PatternFamily, n: usize, sampled: bool) -> Self {
        let env = robust.envelope();
        let mut m = robust.base().clone();
        m.layout.sleepers = n;
        let layout = PositionLayout::Track {
            count: env.track_positions,
            span_m: pattern_span_m(env, &m, family, n),
        };
        Self {
            robust,
            layout,
            sampled,
        }
    }

    /// The car positions used.
    pub fn layout(&self) -> PositionLayout {
        self.layout
    }

    /// The base model with the sleepers at `positions` (`layout.positions_m`).
    pub fn model_at(&self, positions: &[f64]) -> Model {
        let mut m = self.robust.base().clone();
        m.layout.sleepers = positions.len();
        m.layout.positions_m = Some(positions.to_vec());
        m
    }

    /// The worst car's objective on `track` ([`worst_over_cars`]: the pairs of car and
    /// position that cannot hold it skipped, the same value).
    fn worst_car(&self, model: &Model, track: &Track) -> Result<f64> {
        let cars: Vec<(&Evaluator, Model)> = self
            .robust
            .fleet()
            .iter()
            .map(|(name, ev)| {
                let mut m = model.clone();
                if !name.is_empty() {
                    m.vehicle = ev.base().vehicle.clone();
                    m.loads = ev.base().loads.clone();
                }
                (ev, m)
            })
            .collect();
        let args: Vec<(&Evaluator, &Model, &PositionLayout)> =
            cars.iter().map(|(ev, m)| (*ev, m, &self.layout)).collect();
        Ok(worst_over_cars(&args, track)?.value)
    }

    /// The objective of one layout with its statistics.
    pub fn value(&self, positions: &[f64]) -> Result<PatternValue> {
        let model = self.model_at(positions);
        model.layout.validate()?;
        let nominal = self.worst_car(&model, &Track::from_model(&model))?;
        let ns = if self.sampled {
            self.robust.samples()
        } else {
            0
        };
        let tol = model_tolerance(&model.layout).unwrap_or_default();
        let seed = self.robust.envelope().seed;
        let samples: Vec<f64> = (0..ns as u64)
            .into_par_iter()
            .map(|k| self.worst_car(&model, &sample_track(&model, &tol, seed, k)))
            .collect::<Result<_>>()?;
        let stat = self.robust.envelope().sample_stat;
        Ok(PatternValue {
            value: sample_statistic_of(self.robust.envelope().statistic, stat, &samples)
                .unwrap_or(nominal),
            nominal,
            p10: quantile(&samples, 0.1),
            p50: quantile(&samples, 0.5),
            p90: quantile(&samples, 0.9),
            samples,
        })
    }

    /// As a closure for [`search`].
    pub fn closure(&self) -> impl Fn(&[f64]) -> Result<f64> + Sync + '_ {
        move |p: &[f64]| Ok(self.value(p)?.value)
    }
}

/// Everything a study reports of one pattern search (one count, one family): see
/// [`pattern_case`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PatternCase {
    pub spec: PatternSpec,
    /// The search's result on the pattern objective it ran on (fleet; under the tolerance
    /// samples when `sampled_search`): `value` the best rounded layout's, `uniform_value`
    /// the regular layout's.
    pub result: PatternResult,
    /// Car positions along the track of the pattern objective and the span they cover, m
    /// ([`pattern_span_m`]).
    pub track_positions: usize,
    pub span_m: f64,
    /// Gain of the search, dB ([`gain_db`] of `result.uniform_value` over `result.value`).
    pub gain_db: f64,
    /// The regular and the best layout under the study's tolerance samples (`None` without
    /// tolerance samples): value (`sample_stat`), nominal and p10/p50/p90.
    pub uniform_robust: Option<PatternValue>,
    pub pattern_robust: Option<PatternValue>,
    /// Gain of the robust values, dB (`None` without samples).
    pub robust_gain_db: Option<f64>,
    /// EN 15461 decay rate, mean over the one-third-octave bands in the objective's band,
    /// dB/m: regular ([`crate::design::decay::en15461`]) and best layout
    /// ([`crate::design::decay::en15461_pattern`], excitation averaged over one cell of at
    /// most [`MAX_CELL`] bays).
    pub decay_uniform_db_per_m: f64,
    pub decay_pattern_db_per_m: f64,
    /// The envelope's worst case of `band_rms` (m) and of `third_octave_max` (m²) on the
    /// same positions along the track, regular and best layout (nominal, fleet worst).
    pub band_rms_uniform_m: f64,
    pub band_rms_pattern_m: f64,
    pub third_octave_uniform_m2: f64,
    pub third_octave_pattern_m2: f64,
    /// Independent check: both layouts re-evaluated through `layout.positions_m` on a fresh
    /// [`Robust`] objective (nominal, the worst car), on the same car positions for both:
    /// [`check_layout`], `track_positions` doubled over the envelope's own span (not rounded
    /// to whole cells); the values and their gain, dB.
    pub check_track_positions: usize,
    pub check_uniform: f64,
    pub check_pattern: f64,
    pub check_gain_db: f64,
    /// Whether the search ran under the tolerance samples ([`SearchUnder::sampled`]):
    /// `result` is then the sampled search's, and `gain_db` its gain under the samples.
    #[serde(default)]
    pub sampled_search: bool,
    /// The best layout's gain on the nominal layouts (the fleet worst, no samples), dB: what
    /// the independent check re-evaluates. `None` when the search was nominal (it is
    /// `gain_db` then).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_gain_db: Option<f64>,
    /// With a sampled search, the nominal search beside it (the same family, bounds and
    /// starts on the nominal objective), to show whether the track as built picks another
    /// layout than the nominal track; `None` for a nominal search.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub nominal_search: Option<NominalSearch>,
}

impl PatternCase {
    /// The best layout's gain on the nominal layouts, dB: `gain_db` for a nominal search,
    /// [`PatternCase::nominal_gain_db`] for a sampled one. The independent check and the
    /// other statistics (nominal) compare with it.
    pub fn nominal_gain(&self) -> f64 {
        self.nominal_gain_db.unwrap_or(self.gain_db)
    }
}

/// The nominal search beside a sampled one ([`PatternCase::nominal_search`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NominalSearch {
    /// The nominal search's result: its best layout and values on the nominal objective.
    pub result: PatternResult,
    /// The nominal winner under the same tolerance samples as the sampled search.
    pub robust: PatternValue,
    /// Gain of the nominal winner under the samples over the regular layout's, dB.
    pub robust_gain_db: f64,
    /// The largest distance between a sleeper of the nominal winner and the same sleeper of
    /// the sampled winner, m (0 when the two searches pick the same layout).
    pub max_shift_m: f64,
}

/// One pattern case of a study: the search of `spec` at `n` sleepers on `base` (with the
/// line type's envelope `env`) on the [`PatternObjective`] of the fleet, under the tolerance
/// samples when `spec.search_under` says so ([`SearchUnder::sampled`]; a sample set per
/// evaluation costs `samples` times the nominal search), with a sampled search the nominal
/// search beside it ([`NominalSearch`]), then for the regular and the best layout: the robust values under the tolerance samples when
/// the study has them, the EN 15461 decay, the `band_rms` and `third_octave_max`
/// statistics, and the independent check with twice the car positions. [`check_case`] first:
/// bad input is refused before the search.
pub fn pattern_case(
    base: &Model,
    env: &Envelope,
    spec: &PatternSpec,
    n: usize,
) -> Result<PatternCase> {
    check_case(base, env, spec, n)?;
    let mut model = base.clone();
    model.layout.sleepers = n;
    model.layout.positions_m = None;
    let l = model.layout.length_m;
    let robust = Robust::new(&model, env)?;
    let sampled_search = spec.search_under.sampled(robust.samples());
    let objective = PatternObjective::new(&robust, spec.family, n, sampled_search);
    let closure = objective.closure();
    let result = search(spec, n, l, &closure)?;
    // the gain in dB: a ratio of powers or amplitudes, or a difference of levels
    let stat = env.statistic;
    let uniform_value = result.uniform_value.unwrap_or(f64::NAN);
    let regular = layout_from_steps(&vec![0; n], l, spec.resolution_m).positions_m;
    let sampled = PatternObjective::new(&robust, spec.family, n, true);
    let (uniform_robust, pattern_robust, robust_gain_db) = if robust.samples() > 0 {
        let u = sampled.value(&regular)?;
        let p = sampled.value(&result.positions_m)?;
        let g = stat.gain_db(u.value, p.value);
        (Some(u), Some(p), Some(g))
    } else {
        (None, None, None)
    };
    let (nominal_gain_db, nominal_search) = match (&uniform_robust, &pattern_robust) {
        (Some(u), Some(p)) if sampled_search => {
            let nominal = PatternObjective::new(&robust, spec.family, n, false);
            let r = search(spec, n, l, &nominal.closure())?;
            let v = sampled.value(&r.positions_m)?;
            let max_shift_m = r
                .positions_m
                .iter()
                .zip(&result.positions_m)
                .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
            let side = NominalSearch {
                robust_gain_db: stat.gain_db(u.value, v.value),
                robust: v,
                result: r,
                max_shift_m,
            };
            (Some(stat.gain_db(u.nominal, p.nominal)), Some(side))
        }
        _ => (None, None),
    };
    // the other statistics on the same positions, nominal
    let other = |stat: crate::design::objective::Statistic| -> Result<(f64, f64)> {
        let mut e = env.clone();
        e.statistic = stat;
        let r = Robust::new(&model, &e)?;
        let o = PatternObjective::new(&r, spec.family, n, false);
        let o = PatternObjective {
            layout: objective.layout(),
            ..o
        };
        Ok((
            o.value(&regular)?.nominal,
            o.value(&result.positions_m)?.nominal,
        ))
    };
    let (rms_u, rms_p) = other(crate::design::objective::Statistic::BandRms)?;
    let (to_u, to_p) = other(crate::design::objective::Statistic::ThirdOctaveMax)?;
    // decay rates
    let opts = crate::design::decay::En15461Options::default();
    let dec_u = crate::design::decay::en15461(&model, &opts)?;
    let best = objective.model_at(&result.positions_m);
    let k = spec.family.cell_len(n).clamp(1, MAX_CELL);
    let dec_p = crate::design::decay::en15461_pattern(&Track::from_model(&best), k, &opts)?;
    // independent check: a fresh robust objective (nominal), both layouts through
    // layout.positions_m with the same car positions: twice as many, over the envelope's own
    // span (check_layout)
    let layout2 = check_layout(env, &model);
    let mut e2 = env.clone();
    e2.track_positions = layout2.count();
    e2.samples = None;
    let mut m2 = model.clone();
    m2.layout.tolerance = None;
    m2.layout.perturbation = None;
    let r2 = Robust::new(&m2, &e2)?;
    let check = PatternObjective {
        robust: &r2,
        layout: layout2,
        sampled: false,
    };
    let check_uniform = check.value(&regular)?.nominal;
    let check_pattern = check.value(&result.positions_m)?.nominal;
    Ok(PatternCase {
        spec: spec.clone(),
        track_positions: env.track_positions,
        span_m: match objective.layout() {
            PositionLayout::Track { span_m, .. } => span_m,
            PositionLayout::Bay { .. } => f64::NAN,
        },
        gain_db: stat.gain_db(uniform_value, result.value),
        uniform_robust,
        pattern_robust,
        robust_gain_db,
        decay_uniform_db_per_m: band_mean_decay(&dec_u, env.band_hz),
        decay_pattern_db_per_m: band_mean_decay(&dec_p, env.band_hz),
        band_rms_uniform_m: rms_u,
        band_rms_pattern_m: rms_p,
        third_octave_uniform_m2: to_u,
        third_octave_pattern_m2: to_p,
        check_track_positions: e2.track_positions,
        check_uniform,
        check_pattern,
        check_gain_db: stat.gain_db(check_uniform, check_pattern),
        result,
        sampled_search,
        nominal_gain_db,
        nominal_search,
    })
}

/// The family in file names: the label without `:` (`alternating`, `cell4`, `random16`).
pub fn file_label(family: PatternFamily) -> String {
    family.label().replace(':', "")
}
