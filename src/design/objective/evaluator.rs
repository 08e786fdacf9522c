//! The [`Evaluator`]: the objective of one design. It precomputes what does not depend on
//! the track (grid, wheelset receptances, weighted inputs), factors the track once per grid
//! frequency for every car position, scans each position over speeds and takes the
//! worst (or mean) over positions; also the spread over tolerance samples.

use std::cell::RefCell;
use std::f64::consts::PI;

use crate::error::{Error, InvalidInput, Result};
use crate::physics::contact_filter::InputFilter;
use crate::physics::coupled::{incoherent_gain, Coupled};
use crate::physics::coupled::{MultiCoupled, MultiWorkspace};
use crate::physics::model::{LoadCase, Model};
use crate::physics::track::{lane_groups, Track};
use crate::physics::vehicle::{Mat4, VehicleModel};
use crate::C64;

use super::*;

/// One car position's result: worst case, grid statistic per load and speed, refinements.
pub(super) type PositionResult = (Worst, Vec<Vec<f64>>, Vec<Refinement>);

/// What the grid stage of one design leaves for its positions ([`Evaluator::grid_stage`]):
/// the one plan of every position, the positions' offsets, m, their car centres and
/// observation points, m along the rail, and the grid factorisations' dense fallbacks.
pub(super) struct GridStage {
    pub(super) mc: MultiCoupled,
    pub(super) offsets: Vec<f64>,
    pub(super) xv: Vec<f64>,
    pub(super) xo: Vec<f64>,
    pub(super) fallbacks: usize,
}

/// Evaluates the objective for designs that share a vehicle, loads and excitation. Holds
/// what does not depend on the track: the frequency grid and the wheelset receptances.
pub struct Evaluator {
    pub(super) base: Model,
    pub(super) env: Envelope,
    pub(super) freqs: Vec<f64>,
    pub(super) loads: Vec<LoadCase>,
    /// Wheelset receptance per grid frequency and load: `a_w[k][l]`.
    pub(super) a_w: Vec<Vec<Mat4>>,
    /// The weighted input `G_r·w` of the base model's spectrum on the grid per envelope
    /// speed: `inputs[speed index][k]` (the same for every design of that spectrum and
    /// contact filters); with a contact filter one run of the grid per load,
    /// `inputs[speed index][l·nf + k]` ([`Scan::grid_input`]).
    pub(super) inputs: Vec<Vec<f64>>,
    /// The base model's contact filter per load (MODEL.md §10; [`InputFilter::NONE`] by
    /// default).
    pub(super) filters: Vec<InputFilter>,
    /// The noise statistic's settings and bands (`None` for the other statistics,
    /// [`super::noise::evaluator_noise`]).
    pub(super) noise: Option<(
        crate::physics::noise::NoiseSettings,
        Vec<crate::physics::noise::field::Band>,
    )>,
}

impl Evaluator {
    /// Validate the envelope against the model and precompute the vehicle side.
    pub fn new(base: &Model, env: &Envelope) -> Result<Self> {
        base.validate()?;
        env.validate(base, "envelope.")?;
        base.require_damping()?;
        check_input_in_band(base, env)?;
        let loads: Vec<LoadCase> = if env.loads.is_empty() {
            base.loads.0.clone()
        } else {
            env.loads
                .iter()
                .map(|n| base.load(n).cloned())
                .collect::<std::result::Result<_, _>>()?
        };
        let freqs = env.grid();
        let vehicles: Vec<VehicleModel> = loads
            .iter()
            .map(|l| VehicleModel::new(&base.vehicle, l.payload_kg))
            .collect();
        let a_w = {
            use rayon::prelude::*;
            freqs
                .par_iter()
                .map(|&f| {
                    let omega = 2.0 * PI * f;
                    vehicles
                        .iter()
                        .zip(&loads)
                        .map(|(v, l)| {
                            v.wheelset_receptance(omega)
                                .ok_or_else(|| Error::Numerical {
                                    what: "vehicle receptance",
                                    frequency_hz: f,
                                    detail: format!("singular vehicle matrix for load {}", l.name),
                                })
                        })
                        .collect::<Result<Vec<_>>>()
                })
                .collect::<Result<Vec<_>>>()?
        };
        let filters = load_filters(base, &loads);
        let inputs = env
            .speeds_kmh
            .iter()
            .map(|&v_kmh| grid_inputs(base, &filters, env.statistic, &freqs, v_kmh / 3.6))
            .collect();
        let noise = super::noise::evaluator_noise(base, env)?;
        Ok(Self {
            base: base.clone(),
            env: env.clone(),
            freqs,
            loads,
            a_w,
            inputs,
            filters,
            noise,
        })
    }

    pub fn envelope(&self) -> &Envelope {
        &self.env
    }

    pub fn base(&self) -> &Model {
        &self.base
    }

    pub fn loads(&self) -> &[LoadCase] {
        &self.loads
    }

    pub fn frequencies(&self) -> &[f64] {
        &self.freqs
    }

    /// The objective for the base model with `n` sleepers.
    pub fn evaluate_count(&self, n: usize) -> Result<DesignResult> {
        let mut m = self.base.clone();
        m.layout.sleepers = n;
        self.evaluate(&m)
    }

    /// The objective for a design. The design may differ from the base model only in track
    /// parameters (rail, support, layout, setup): the vehicle side is precomputed. The
    /// position envelope is [`PositionLayout::for_model`]: along the track for explicit
    /// sleeper positions that are not the regular layout, across one bay otherwise.
    pub fn evaluate(&self, model: &Model) -> Result<DesignResult> {
        model.layout.validate()?;
        model.support.validate()?;
        let layout = PositionLayout::for_model(model, &self.env);
        self.evaluate_track_with(model, &Track::from_model(model), &layout)
    }

    /// The objective on an explicit track (an irregular or perturbed layout of `model`), the
    /// car positions across one bay (`envelope.positions`, [`PositionLayout::Bay`]).
    pub fn evaluate_track(&self, model: &Model, track: &Track) -> Result<DesignResult> {
        let layout = PositionLayout::Bay {
            count: self.env.positions,
        };
        self.evaluate_track_with(model, track, &layout)
    }

    /// The objective on an explicit track with the car positions of `layout` (for the noise
    /// statistic, [`super::noise`]'s path).
    ///
    /// One track plan holds every position's wheels and observation point
    /// ([`MultiCoupled`]), so one factorisation per grid frequency serves every position;
    /// each position then costs its receptance block, the 4×4 coupled solve per load and the
    /// speed scan. The exact solves of the refinements (Brent over frequency and speed, off
    /// the grid) use a plan of that position's points alone when there are several positions
    /// (fewer segment lengths to compute per frequency), the one plan otherwise.
    pub fn evaluate_track_with(
        &self,
        model: &Model,
        track: &Track,
        layout: &PositionLayout,
    ) -> Result<DesignResult> {
        self.evaluate_track_staged(model, track, layout, None)
    }

    /// Whether [`Evaluator::evaluate_track_staged`] can take a grid stage computed for
    /// another envelope on `model` with the car at `layout`: a peak or band statistic (not
    /// the noise path), refined, with several positions, so that every refined position
    /// takes a plan of its own and the stage's plan (which holds the other envelope's
    /// loads) serves only for the transfer rows and the wheel positions.
    pub(super) fn takes_stage(&self, model: &Model, layout: &PositionLayout) -> bool {
        self.noise.is_none() && self.env.refine && layout.offsets(model.layout.spacing()).len() > 1
    }

    /// [`Evaluator::evaluate_track_with`], from a grid stage given (`staged`: the stage
    /// and this envelope's transfer rows, `rows[p][k·nl + l]` in its load order, e.g.
    /// [`super::CarStage`]'s rows of another envelope on the same design, grid, car and
    /// positions) or computed here (`None`, or where [`Evaluator::takes_stage`] is false).
    /// The same result bit for bit: the rows of a load do not depend on the other loads.
    pub(super) fn evaluate_track_staged(
        &self,
        model: &Model,
        track: &Track,
        layout: &PositionLayout,
        staged: Option<(&GridStage, Vec<Vec<[C64; 4]>>)>,
    ) -> Result<DesignResult> {
        layout.validate("envelope.")?;
        layout.check_geometry(model, "envelope.")?;
        if let Some(noise) = &self.noise {
            // the noise statistic: the sound power path (MODEL.md §10)
            return self.noise_design(model, track, layout, noise);
        }
        let a = model.layout.spacing();
        let own;
        let (stage, t) = match staged.filter(|_| self.takes_stage(model, layout)) {
            Some((stage, t)) => (stage, t),
            None => {
                let (stage, t) = self.grid_stage(model, track, layout)?;
                own = stage;
                (&own, t)
            }
        };
        let np = stage.offsets.len();
        let ws = RefCell::new(stage.mc.workspace());
        let mut per_position: Vec<Worst> = Vec::with_capacity(np);
        let mut grid = Vec::with_capacity(np);
        let mut refinements = Vec::new();
        let mut worst_idx = 0;
        let mut dense_fallbacks = stage.fallbacks;
        for (p, tp) in t.into_iter().enumerate() {
            let ((w, g, r), fallbacks) = self.refine_position(model, track, stage, &ws, p, tp)?;
            dense_fallbacks += fallbacks;
            if p == 0 || w.value > per_position[worst_idx].value {
                worst_idx = p;
                refinements = r;
            }
            per_position.push(w);
            grid.push(g);
        }
        dense_fallbacks += ws.borrow().dense_fallbacks();
        let worst: Worst = per_position[worst_idx].clone();
        let value = match self.env.position_stat {
            PositionStat::Worst => worst.value,
            PositionStat::Mean => per_position.iter().map(|w| w.value).sum::<f64>() / np as f64,
        };
        // a bound of every position bounds their worst and their mean
        let bounds: Option<Vec<f64>> = per_position.iter().map(|w| w.upper_bound).collect();
        let worst_upper_bound = bounds.map(|b| match self.env.position_stat {
            PositionStat::Worst => b.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            PositionStat::Mean => b.iter().sum::<f64>() / np as f64,
        });
        Ok(DesignResult {
            sleepers: model.layout.sleepers,
            spacing_m: a,
            value,
            worst,
            per_position,
            grid,
            refinements,
            dense_fallbacks,
            robust: None,
            worst_upper_bound,
        })
    }

    /// The grid stage of a design on `track` with the car at the positions of `layout`: the
    /// one plan of every position ([`MultiCoupled`]) and each position's transfer rows on the
    /// grid, `t[p][k·nl + l]`, one factorisation per grid frequency for every position (in
    /// lane groups: the bits of one frequency at a time).
    pub(super) fn grid_stage(
        &self,
        model: &Model,
        track: &Track,
        layout: &PositionLayout,
    ) -> Result<(GridStage, Vec<Vec<[C64; 4]>>)> {
        let offsets = layout.offsets(model.layout.spacing());
        let np = offsets.len();
        let xv: Vec<f64> = offsets.iter().map(|o| model.vehicle_x() + o).collect();
        let xo: Vec<f64> = offsets.iter().map(|o| model.observation_x() + o).collect();
        let mc = MultiCoupled::with_track(track, model, &xv, &xo, &self.loads)?;
        let nl = self.loads.len();
        let mut ws = mc.workspace();
        let mut t: Vec<Vec<[C64; 4]>> = (0..np)
            .map(|_| Vec::with_capacity(self.freqs.len() * nl))
            .collect();
        lane_groups(&self.freqs, |k, omegas| {
            mc.factor_lanes(&mut ws, omegas)?;
            let a_w = &self.a_w[k..k + omegas.len()];
            for (p, tp) in t.iter_mut().enumerate() {
                mc.position_transfers_lanes(&mut ws, p, a_w, tp)?;
            }
            Ok(())
        })?;
        let fallbacks = ws.dense_fallbacks();
        drop(ws);
        Ok((
            GridStage {
                mc,
                offsets,
                xv,
                xo,
                fallbacks,
            },
            t,
        ))
    }

    /// Position `p` of a grid stage from its transfer rows `tp` ([`Evaluator::evaluate_position`]),
    /// and the dense fallbacks of its exact solves. Off the grid, with several positions
    /// and the refinement on, a plan of this position's points alone: its factorisation
    /// costs the segment lengths of one position instead of all (measured: about half of
    /// the one plan's for 16 positions, README "Track solver"); else the one plan through
    /// `ws` (a workspace of `stage.mc`).
    pub(super) fn refine_position<'s>(
        &self,
        model: &Model,
        track: &Track,
        stage: &'s GridStage,
        ws: &RefCell<MultiWorkspace<'s>>,
        p: usize,
        tp: Vec<[C64; 4]>,
    ) -> Result<(PositionResult, usize)> {
        let np = stage.offsets.len();
        let (wheel_x, offset) = (stage.mc.wheel_x[p], stage.offsets[p]);
        if self.env.refine && np > 1 {
            let single =
                Coupled::with_track(track, model, stage.xv[p], &[stage.xo[p]], &self.loads)?;
            let exact = SingleExact {
                ws: RefCell::new(single.workspace()),
                coupled: &single,
                cache: TrackCache::default(),
            };
            let out = self.evaluate_position(model, &exact, wheel_x, offset, tp)?;
            let fallbacks = exact.ws.borrow().dense_fallbacks();
            Ok((out, fallbacks))
        } else {
            let exact = MultiExact {
                mc: &stage.mc,
                pos: p,
                ws,
                cache: TrackCache::default(),
            };
            let out = self.evaluate_position(model, &exact, wheel_x, offset, tp)?;
            Ok((out, 0))
        }
    }

    /// One car position at `offset` m (wheels at `wheel_x`), from its transfer rows on the
    /// grid (`t[k·nl + l]`) and its exact solve off the grid: `(worst case, grid statistic
    /// per load and speed, refinements)`.
    pub(super) fn evaluate_position(
        &self,
        model: &Model,
        exact: &dyn ExactSolve,
        wheel_x: [f64; 4],
        offset: f64,
        t: Vec<[C64; 4]>,
    ) -> Result<PositionResult> {
        let nl = self.loads.len();
        let tabs2 = t
            .iter()
            .map(|r| r.iter().map(|z| z.norm()).sum::<f64>().powi(2))
            .collect();
        let speeds = &self.env.speeds_kmh;
        let t_parts = rows_by_part(&t, nl);
        // `Σ_j |t_j|²` per row, for a wheel roughness only (MODEL.md §10)
        let tsq = match model.wheel_roughness {
            Some(_) => t.iter().map(incoherent_gain).collect(),
            None => Vec::new(),
        };
        let filters = load_filters(model, &self.loads);
        // the input on the grid per speed: the evaluator's own for its model's spectrum
        let same_input = model.irregularity == self.base.irregularity
            && model.wheel_roughness == self.base.wheel_roughness
            && filters == self.filters;
        let mut scan = Scan {
            ev: self,
            model,
            filters,
            exact,
            wheel_x,
            t,
            tabs2,
            tsq,
            t_parts,
            inputs: Vec::with_capacity(speeds.len()),
            scratch: RefCell::new(ScanScratch::default()),
        };
        // Grid statistic for every load and speed (exact at the grid points).
        let mut grid = vec![vec![0.0; speeds.len()]; nl];
        let mut combos: Vec<Combo> = Vec::with_capacity(nl * speeds.len());
        let mut bufs = vec![Vec::with_capacity(self.freqs.len()); nl];
        for (si, &v_kmh) in speeds.iter().enumerate() {
            let input = if same_input {
                self.inputs[si].clone()
            } else {
                let mut input = Vec::with_capacity(self.freqs.len());
                scan.grid_input(v_kmh / 3.6, &mut input);
                input
            };
            scan.curves(v_kmh / 3.6, &input, &mut bufs)?;
            for (l, row) in grid.iter_mut().enumerate() {
                let (value, k) = scan.grid_stat(&bufs[l]);
                row[si] = value;
                combos.push((l, si, value, k, scan.envelope_max(l, &input)));
            }
            scan.inputs.push(input);
        }
        let scan = scan;
        let weights = &self.env.load_weights;
        let (worst, refs) = if weights.is_empty() {
            self.worst_of(&scan, combos, offset)?
        } else {
            // Weighted mean over loads of each load's worst case; the reported case is the
            // load with the largest weighted share.
            let total: f64 = weights.iter().sum();
            let mut mean = 0.0;
            let mut mean_bound = Some(0.0);
            let mut top: Option<(f64, Worst, Vec<Refinement>)> = None;
            for (l, &w) in weights.iter().enumerate() {
                let subset: Vec<_> = combos.iter().copied().filter(|c| c.0 == l).collect();
                let (wl, rl) = self.worst_of(&scan, subset, offset)?;
                mean += w * wl.value / total;
                mean_bound = mean_bound
                    .zip(wl.upper_bound)
                    .map(|(m, b)| m + w * b / total);
                if top.as_ref().is_none_or(|(s, _, _)| w * wl.value > *s) {
                    top = Some((w * wl.value, wl, rl));
                }
            }
            let (_, mut w, r) = top.ok_or_else(|| Error::Numerical {
                what: "objective",
                frequency_hz: f64::NAN,
                detail: "empty load envelope".into(),
            })?;
            w.value = mean;
            w.upper_bound = mean_bound;
            (w, r)
        };
        Ok((worst, grid, refs))
    }

    /// The refined worst case over a set of (load, speed) combinations
    /// `(load, speed index, grid value, grid argmax, envelope bound)`.
    pub(super) fn worst_of(
        &self,
        scan: &Scan<'_>,
        mut combos: Vec<Combo>,
        offset: f64,
    ) -> Result<(Worst, Vec<Refinement>)> {
        let speeds = &self.env.speeds_kmh;
        let mut refs = Vec::new();
        let &(l, si, value, k, _) = combos
            .iter()
            .max_by(|a, b| a.2.total_cmp(&b.2))
            .ok_or_else(|| Error::Numerical {
                what: "objective",
                frequency_hz: f64::NAN,
                detail: "empty envelope".into(),
            })?;
        let mut worst = Worst {
            value,
            frequency_hz: self.freqs[k],
            speed_kmh: speeds[si],
            load: self.loads[l].name.clone(),
            position_offset_m: offset,
            upper_bound: None,
        };
        if !self.env.refine {
            return Ok((worst, refs));
        }
        let loads: Vec<usize> = {
            let mut ls: Vec<usize> = combos.iter().map(|c| c.0).collect();
            ls.sort_unstable();
            ls.dedup();
            ls
        };
        // Branch and bound over (load, speed): the comb-free envelope bounds each
        // combination's peak from above, so combinations that cannot beat the best so far
        // are skipped. Highest bound first.
        combos.sort_by(|a, b| b.4.total_cmp(&a.4).then(a.0.cmp(&b.0)).then(a.1.cmp(&b.1)));
        let mut best_combo = None;
        for &(l, si, _, _, bound) in &combos {
            if bound < worst.value {
                break;
            }
            let v = speeds[si] / 3.6;
            if let Some((value, f, r)) =
                scan.refined(l, v, worst.value, POLISH, &scan.inputs[si])?
            {
                if value > worst.value {
                    worst.value = value;
                    worst.frequency_hz = f;
                    worst.speed_kmh = speeds[si];
                    worst.load = self.loads[l].name.clone();
                    best_combo = Some((l, si, r));
                }
            }
        }
        if let Some((l, si, r)) = best_combo {
            refs.extend(r);
            if speeds.len() > 1 {
                let lo = speeds[si.saturating_sub(1)];
                let hi = speeds[(si + 1).min(speeds.len() - 1)];
                if let Some((value, v_kmh, f, r)) = scan.refine_speed(l, lo, hi, worst.value)? {
                    if value > worst.value {
                        worst.value = value;
                        worst.speed_kmh = v_kmh;
                        worst.frequency_hz = f;
                    }
                    refs.push(r);
                }
            }
        }
        let tol = self.env.certify_tolerance(scan.model);
        if tol > 0.0 {
            scan.certify(&loads, tol, &mut worst)?;
        }
        Ok((worst, refs))
    }
}

impl Evaluator {
    /// Mean and spread of the objective over `samples` perturbed tracks of `model`
    /// ([`crate::physics::track::perturbed_track`], seeds reproducible on every platform and thread
    /// count), evaluated in parallel.
    pub fn sample_spread(&self, model: &Model, seed: u64, samples: usize) -> Result<SampleSpread> {
        use rayon::prelude::*;
        if samples == 0 || samples > 100_000 {
            return Err(InvalidInput::new("samples", "must be in 1..=100000", samples).into());
        }
        let nominal = self.evaluate(model)?.value;
        let values: Vec<f64> = (0..samples as u64)
            .into_par_iter()
            .map(|k| {
                let track = crate::physics::track::perturbed_track(model, seed, k);
                self.evaluate_track(model, &track).map(|r| r.value)
            })
            .collect::<Result<_>>()?;
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let var = if values.len() > 1 {
            values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)
        } else {
            0.0
        };
        Ok(SampleSpread {
            sleepers: model.layout.sleepers,
            seed,
            mean,
            std_dev: var.sqrt(),
            min: values.iter().copied().fold(f64::INFINITY, f64::min),
            max: values.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            values,
            nominal,
        })
    }
}

/// The contact filter of each load of `loads` for `model` (MODEL.md §10).
pub(super) fn load_filters(model: &Model, loads: &[LoadCase]) -> Vec<InputFilter> {
    loads
        .iter()
        .map(|l| crate::physics::contact::input_filter(model, l.payload_kg))
        .collect()
}

/// The weighted input `G_r·w` on the grid `freqs` at `v` m/s: `nf` values without a contact
/// filter (shared by the loads), else `nl·nf`, load by load ([`Scan::grid_input`]); with a
/// wheel roughness, its weighted input `G_w·w` follows, `nl·nf` values load by load
/// ([`Scan::wheel_input`]).
pub(super) fn grid_inputs(
    model: &Model,
    filters: &[InputFilter],
    stat: Statistic,
    freqs: &[f64],
    v: f64,
) -> Vec<f64> {
    let spec = &model.irregularity;
    let mut out: Vec<f64> = if filters.iter().all(|f| f.filter.is_none()) {
        freqs
            .iter()
            .map(|&f| weighted_input(spec, &InputFilter::NONE, stat, f, v))
            .collect()
    } else {
        filters
            .iter()
            .flat_map(|fl| {
                freqs
                    .iter()
                    .map(move |&f| weighted_input(spec, fl, stat, f, v))
            })
            .collect()
    };
    if let Some(w) = &model.wheel_roughness {
        for fl in filters {
            out.extend(freqs.iter().map(|&f| weighted_input(w, fl, stat, f, v)));
        }
    }
    out
}
