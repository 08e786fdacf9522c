//! The search driver (paper §5): an exhaustive sweep of integer sleeper counts (parallel with
//! rayon, deterministic order), ranking (ties to fewer sleepers), the valleys and peaks of the
//! objective against the count (the paper's Fig. 6), and argmin refinement of continuous design
//! variables around the best counts.

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::design::objective::DesignResult;
use crate::design::optim;
use crate::design::optim::{Context, Cost};
use crate::design::robust::Objective;
use crate::error::{InvalidInput, Result};
use crate::physics::model::Model;

/// One row of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    pub sleepers: usize,
    pub spacing_m: f64,
    /// Euler pinned–pinned frequency of the spacing (paper eq. 8), Hz.
    pub f_pp_hz: f64,
    /// 1 = best (lowest objective); ties go to fewer sleepers.
    pub rank: usize,
    /// `valley`, `peak` or empty: local extremum of the objective against the count.
    pub extremum: String,
    pub result: DesignResult,
}

/// A ranked sweep over sleeper counts, rows in ascending count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sweep {
    pub rows: Vec<SweepRow>,
}

impl Sweep {
    /// Rows ordered by rank.
    pub fn ranked(&self) -> Vec<&SweepRow> {
        let mut v: Vec<&SweepRow> = self.rows.iter().collect();
        v.sort_by_key(|r| r.rank);
        v
    }

    /// Counts at the valleys (local minima) of the objective.
    pub fn valleys(&self) -> Vec<usize> {
        self.rows
            .iter()
            .filter(|r| r.extremum == "valley")
            .map(|r| r.sleepers)
            .collect()
    }

    /// Counts at the peaks (local maxima) of the objective.
    pub fn peaks(&self) -> Vec<usize> {
        self.rows
            .iter()
            .filter(|r| r.extremum == "peak")
            .map(|r| r.sleepers)
            .collect()
    }
}

/// Relative tolerance under which two objective values count as a tie.
pub const TIE_RTOL: f64 = 1e-9;

/// Ranks (1-based) of `values` indexed like `counts`: ascending value, ties (within
/// [`TIE_RTOL`]) to fewer sleepers.
pub fn rank(counts: &[usize], values: &[f64]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..counts.len()).collect();
    idx.sort_by(|&a, &b| {
        let (va, vb) = (values[a], values[b]);
        if (va - vb).abs() <= TIE_RTOL * va.abs().max(vb.abs()) {
            counts[a].cmp(&counts[b])
        } else {
            va.total_cmp(&vb)
        }
    });
    let mut ranks = vec![0; counts.len()];
    for (r, &i) in idx.iter().enumerate() {
        ranks[i] = r + 1;
    }
    ranks
}

/// Local extrema of a sequence: `valley` where lower than both neighbours, `peak` where
/// higher than both (interior points only).
pub fn extrema(values: &[f64]) -> Vec<&'static str> {
    (0..values.len())
        .map(|i| {
            if i == 0 || i + 1 == values.len() {
                ""
            } else if values[i] < values[i - 1] && values[i] < values[i + 1] {
                "valley"
            } else if values[i] > values[i - 1] && values[i] > values[i + 1] {
                "peak"
            } else {
                ""
            }
        })
        .collect()
}

/// Sweep the counts (any order in; rows come out ascending), in parallel. `progress` is
/// called once per finished count (from worker threads).
pub fn sweep<O: Objective + ?Sized>(
    ev: &O,
    counts: &[usize],
    progress: &(dyn Fn() + Sync),
) -> Result<Sweep> {
    let mut counts = counts.to_vec();
    counts.sort_unstable();
    counts.dedup();
    if counts.is_empty() {
        return Err(InvalidInput::new("sleepers", "must name at least one count", "[]").into());
    }
    let results: Vec<DesignResult> = counts
        .par_iter()
        .map(|&n| {
            let r = ev.evaluate_count(n);
            progress();
            r
        })
        .collect::<Result<_>>()?;
    Ok(assemble(ev.base(), results))
}

/// Rank and label finished results (ascending count).
pub fn assemble(base: &Model, mut results: Vec<DesignResult>) -> Sweep {
    results.sort_by_key(|r| r.sleepers);
    crate::design::robust::prob_best(&mut results);
    let counts: Vec<usize> = results.iter().map(|r| r.sleepers).collect();
    let values: Vec<f64> = results.iter().map(|r| r.value).collect();
    let ranks = rank(&counts, &values);
    let ext = extrema(&values);
    let rows = results
        .into_iter()
        .enumerate()
        .map(|(i, r)| SweepRow {
            sleepers: r.sleepers,
            spacing_m: r.spacing_m,
            f_pp_hz: base.rail.pinned_pinned_hz(r.spacing_m),
            rank: ranks[i],
            extremum: ext[i].to_string(),
            result: r,
        })
        .collect();
    Sweep { rows }
}

/// A continuous design variable refined around the best counts, with its bounds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "variable", rename_all = "snake_case", deny_unknown_fields)]
pub enum DesignVariable {
    /// Pad stiffness `K_p`, N/m, in `[min, max]`.
    PadStiffness { min: f64, max: f64 },
    /// Pad damping `C_p`, N·s/m, in `[min, max]`.
    PadDamping { min: f64, max: f64 },
    /// Sleeper spacing `a`, m, in `[min, max]`, for an open line whose modelled length
    /// follows `N·a`; the vehicle and observation positions scale with the length, so each
    /// keeps its place in its bay (the defaults, `L/2`, stay at the middle).
    Spacing { min: f64, max: f64 },
}

impl DesignVariable {
    pub fn name(&self) -> &'static str {
        match self {
            DesignVariable::PadStiffness { .. } => "pad_stiffness_n_per_m",
            DesignVariable::PadDamping { .. } => "pad_damping_n_s_per_m",
            DesignVariable::Spacing { .. } => "spacing_m",
        }
    }

    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            DesignVariable::PadStiffness { min, max }
            | DesignVariable::PadDamping { min, max }
            | DesignVariable::Spacing { min, max } => (min, max),
        }
    }

    /// The variable's value in a model.
    pub fn get(&self, m: &Model) -> f64 {
        match self {
            DesignVariable::PadStiffness { .. } => m.support.pad_stiffness_n_per_m,
            DesignVariable::PadDamping { .. } => m.support.pad_damping_n_s_per_m,
            DesignVariable::Spacing { .. } => m.layout.spacing(),
        }
    }

    /// Set the variable (clamped to its bounds) in a model.
    pub fn set(&self, m: &mut Model, x: f64) {
        let (lo, hi) = self.bounds();
        let x = x.clamp(lo, hi);
        match self {
            DesignVariable::PadStiffness { .. } => m.support.pad_stiffness_n_per_m = x,
            DesignVariable::PadDamping { .. } => m.support.pad_damping_n_s_per_m = x,
            DesignVariable::Spacing { .. } => {
                // The rail is N·a long: every position the user gave scales with L, so it
                // keeps its place in its bay (sleepers sit at (i − ½)L/N) and the setup is
                // the one the user gave. Defaults (None, L/2) scale by themselves.
                let length = x * m.layout.sleepers as f64;
                let scale = length / m.layout.length_m;
                m.layout.length_m = length;
                if let Some(xo) = &mut m.setup.observation_x_m {
                    *xo *= scale;
                }
                if let Some(xv) = &mut m.setup.vehicle_x_m {
                    *xv *= scale;
                }
            }
        }
    }

    pub fn validate(&self, field: &str) -> std::result::Result<(), InvalidInput> {
        let (lo, hi) = self.bounds();
        let non_neg = matches!(self, DesignVariable::PadDamping { .. });
        let ok_lo = if non_neg { lo >= 0.0 } else { lo > 0.0 };
        if !(lo.is_finite() && ok_lo) {
            return Err(InvalidInput::new(
                format!("{field}.min"),
                if non_neg {
                    "must be finite and >= 0"
                } else {
                    "must be finite and > 0"
                },
                lo,
            ));
        }
        if !(hi.is_finite() && hi > lo) {
            return Err(InvalidInput::new(
                format!("{field}.max"),
                format!("must be finite and greater than min ({lo})"),
                hi,
            ));
        }
        Ok(())
    }
}

/// The result of refining one count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinedDesign {
    pub sleepers: usize,
    /// The count's objective before refinement.
    pub baseline_value: f64,
    /// The best objective found.
    pub value: f64,
    /// Best values of the variables, by name.
    pub params: Vec<(String, f64)>,
    pub solver: String,
    pub iterations: u64,
    /// How the refinement ended (argmin's reason).
    pub termination: crate::design::optim::Termination,
    pub result: DesignResult,
}

struct DesignCost<'a> {
    ev: &'a dyn Objective,
    model: Model,
    vars: &'a [DesignVariable],
}

impl DesignCost<'_> {
    fn model_at(&self, x: &[f64]) -> Model {
        let mut m = self.model.clone();
        for (v, &xi) in self.vars.iter().zip(x) {
            v.set(&mut m, xi);
        }
        m
    }

    /// Objective at a point, with a smooth penalty outside the bounds (Nelder–Mead may step
    /// out; the model is evaluated at the clamped point): `value·(1 + p)`, or `value + 10·p`
    /// dB for a dB statistic, `p` the distance outside in bound widths.
    fn penalised(&self, x: &[f64]) -> Result<f64> {
        let r = self.ev.evaluate(&self.model_at(x))?;
        let mut penalty = 0.0;
        for (v, &xi) in self.vars.iter().zip(x) {
            let (lo, hi) = v.bounds();
            let out = (lo - xi).max(0.0) + (xi - hi).max(0.0);
            penalty += out / (hi - lo);
        }
        if self.ev.envelope().statistic.is_db() {
            // a level: the penalty adds dB (10 dB per bound width outside), since a ratio
            // of levels means nothing
            return Ok(r.value + 10.0 * penalty);
        }
        Ok(r.value * (1.0 + penalty))
    }
}

impl Cost for DesignCost<'_> {
    fn value(&self, x: &[f64]) -> Result<f64> {
        self.penalised(x)
    }
}

/// The context of the refinement's argmin errors.
const REFINE: Context<'static> = Context {
    what: "design refinement",
    variable: None,
};

/// Refine the continuous variables for one count: Brent for one variable, Nelder–Mead for
/// several (bounded by clamping plus a penalty). `max_iters` bounds the solver.
pub fn refine_count<O: Objective>(
    ev: &O,
    sleepers: usize,
    baseline_value: f64,
    vars: &[DesignVariable],
    max_iters: u64,
) -> Result<RefinedDesign> {
    if vars.is_empty() {
        return Err(
            InvalidInput::new("refine.variables", "must name at least one variable", "[]").into(),
        );
    }
    for (i, v) in vars.iter().enumerate() {
        v.validate(&format!("refine.variables[{i}]"))?;
    }
    let mut model = ev.base().clone();
    model.layout.sleepers = sleepers;
    let cost = DesignCost {
        ev: ev as &dyn Objective,
        model,
        vars,
    };
    let (x, iterations, termination, solver) = if vars.len() == 1 {
        let (lo, hi) = vars[0].bounds();
        let out = optim::brent(
            cost,
            (lo, hi),
            (1e-6, 1e-9 * (hi - lo).abs()),
            max_iters,
            REFINE,
        )?;
        (
            vec![out.best.unwrap_or(0.5 * (lo + hi))],
            out.iterations,
            out.termination,
            "Brent".to_string(),
        )
    } else {
        // Simplex: the centre of the box and one step of a quarter range along each axis.
        let centre: Vec<f64> = vars
            .iter()
            .map(|v| {
                let (lo, hi) = v.bounds();
                0.5 * (lo + hi)
            })
            .collect();
        let mut simplex = vec![centre.clone()];
        for (i, v) in vars.iter().enumerate() {
            let (lo, hi) = v.bounds();
            let mut p = centre.clone();
            p[i] += 0.25 * (hi - lo);
            simplex.push(p);
        }
        let out = optim::nelder_mead(cost, simplex, 1e-6, max_iters, REFINE)?;
        (
            out.best.unwrap_or(centre),
            out.iterations,
            out.termination,
            "Nelder-Mead".to_string(),
        )
    };
    let mut model = ev.base().clone();
    model.layout.sleepers = sleepers;
    for (v, &xi) in vars.iter().zip(&x) {
        v.set(&mut model, xi);
    }
    let result = ev.evaluate(&model)?;
    Ok(RefinedDesign {
        sleepers,
        baseline_value,
        value: result.value,
        params: vars
            .iter()
            .map(|v| (v.name().to_string(), v.get(&model)))
            .collect(),
        solver,
        iterations,
        termination,
        result,
    })
}

/// Refine the `top` best-ranked counts of a sweep in parallel.
pub fn refine_best<O: Objective>(
    ev: &O,
    sweep: &Sweep,
    vars: &[DesignVariable],
    top: usize,
    max_iters: u64,
) -> Result<Vec<RefinedDesign>> {
    let best: Vec<(usize, f64)> = sweep
        .ranked()
        .iter()
        .take(top)
        .map(|r| (r.sleepers, r.result.value))
        .collect();
    best.par_iter()
        .map(|&(n, v)| refine_count(ev, n, v, vars, max_iters))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranking_ties_go_to_fewer_sleepers() {
        let counts = [70, 71, 72, 73];
        let values = [3.0, 1.0, 1.0 * (1.0 + 1e-12), 0.5];
        assert_eq!(rank(&counts, &values), vec![4, 2, 3, 1]);
        let values = [1.0, 1.0, 1.0, 1.0];
        assert_eq!(rank(&counts, &values), vec![1, 2, 3, 4]);
    }

    #[test]
    fn extrema_label_interior_points() {
        let v = [3.0, 1.0, 2.0, 5.0, 4.0, 4.5];
        assert_eq!(extrema(&v), vec!["", "valley", "", "peak", "valley", ""]);
    }
}
