//! The paper's method: modal superposition of the simply supported rail's sine modes, with the
//! discrete supports coupling the modes (paper eqs. 1, 3, 6; MODEL.md §7).
//!
//! Modes `φ_n(x) = sin(nπx/L)`, `n = 1..M`, modal mass `mL/2` and stiffness `EI(nπ/L)⁴L/2`.
//! The supports add `Σ_i k_s(ω)·φ(x_i)φ(x_i)ᵀ`, so the modal dynamic stiffness
//! `D(ω) = diag(L/2·(EI(nπ/L)⁴ − mω²)) + S·diag(k_s)·Sᵀ` is dense (M×M); it is solved with
//! faer's partial-pivoting LU. The receptance is `α(x, x′) = φ(x)ᵀ D⁻¹ φ(x′)`.
//! All sleepers share `k_s(ω)` up to their support scales, so the plan forms the real coupling
//! `G = S·diag(scale)·Sᵀ` once and a frequency costs `D = Λ + k_s·G` (M²) and the LU (M³/3),
//! in buffers reused across frequencies ([`ModalWorkspace`]).
//! Truncation error falls roughly as `M⁻³` (the point-load tail `Σ_{n>M} 1/n⁴`).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::lu::partial_pivoting::{factor, solve};
use faer::{Mat, Par};

use crate::error::{Error, InvalidInput, Result};
use crate::physics::track::Track;
use crate::C64;

/// A planned modal model for a track and a set of points.
#[derive(Debug, Clone)]
pub struct ModalPlan {
    track: Track,
    modes: usize,
    /// The supports' coupling of the modes per unit support stiffness,
    /// `G = S·diag(scale)·Sᵀ` (M × M, real, symmetric; `S` the mode shapes at the sleepers,
    /// `scale` the sleepers' support scales): `D(ω) = Λ(ω) + k_s(ω)·G`. Frequency-independent,
    /// so it is formed once here instead of an M × N × M complex product per frequency.
    coupling: Mat<f64>,
    /// Mode shapes at the points, M × P, as complex numbers (the solve's right-hand sides).
    at_points: Mat<C64>,
}

/// Most sine modes a [`ModalPlan`] takes: it keeps the real `modes × modes` support coupling
/// (8·modes² bytes) and each workspace a complex one for the system (16·modes² bytes; 4000
/// modes: 384 MB for a plan and one workspace, and an LU of ~4e10 flops, tens of seconds per
/// frequency on this machine); checked before anything is allocated.
pub const MAX_MODES: usize = 4000;

impl ModalPlan {
    /// Plan with `modes` sine modes for the given points, m.
    pub fn new(track: &Track, modes: usize, points: &[f64]) -> Result<Self> {
        if modes == 0 {
            return Err(InvalidInput::new("--modes", "must be at least 1", modes).into());
        }
        if modes > MAX_MODES {
            return Err(InvalidInput::new(
                "--modes",
                format!(
                    "must be at most {MAX_MODES} (the modal system is a dense modes × modes \
                     complex matrix: {modes} modes would need {:.1} GB)",
                    24.0 * (modes as f64).powi(2) / 1e9
                ),
                modes,
            )
            .into());
        }
        // The paper's method is the Euler beam with simply supported ends.
        if track.rail.theory != crate::physics::model::BeamTheory::Euler {
            return Err(InvalidInput::new(
                "rail.theory",
                "must be euler for the modal method (sine modes of an Euler beam)",
                format!("{:?}", track.rail.theory).to_lowercase(),
            )
            .into());
        }
        if track.rail.ends != crate::physics::model::Ends::SimplySupported {
            return Err(InvalidInput::new(
                "rail.ends",
                "must be simply_supported for the modal method (sine modes)",
                format!("{:?}", track.rail.ends).to_lowercase(),
            )
            .into());
        }
        let l = track.length_m;
        crate::physics::track::check_points(points, l)?;
        let shape = |n: usize, x: f64| ((n + 1) as f64 * std::f64::consts::PI * x / l).sin();
        let nsl = track.sleepers.len();
        let at_sleepers = Mat::<f64>::from_fn(modes, nsl, |n, i| shape(n, track.sleepers[i]));
        let scaled = Mat::<f64>::from_fn(modes, nsl, |n, i| {
            let scale = track.support_scale.as_ref().map_or(1.0, |v| v[i]);
            at_sleepers[(n, i)] * scale
        });
        let coupling = &scaled * at_sleepers.transpose();
        let at_points = Mat::from_fn(modes, points.len(), |n, p| {
            C64::new(shape(n, points[p]), 0.0)
        });
        Ok(Self {
            track: track.clone(),
            modes,
            coupling,
            at_points,
        })
    }

    pub fn modes(&self) -> usize {
        self.modes
    }

    /// Buffers for [`ModalPlan::receptances_with`], sized for this plan: reusing them across
    /// frequencies keeps the per-frequency work to the assembly, the LU and the solve (the
    /// M × M matrices are too large for the allocator to keep between frequencies: allocated
    /// afresh, their pages were faulted in again at every frequency).
    pub fn workspace(&self) -> ModalWorkspace {
        let (m, p) = (self.modes, self.at_points.ncols());
        let par = faer::get_global_parallelism();
        let scratch = factor::lu_in_place_scratch::<usize, C64>(m, m, par, Default::default())
            .or(solve::solve_in_place_scratch::<usize, C64>(m, p, par));
        ModalWorkspace {
            d: Mat::zeros(m, m),
            x: Mat::zeros(m, p),
            fwd: vec![0; m],
            bwd: vec![0; m],
            mem: MemBuffer::new(scratch),
            par,
        }
    }

    /// Receptance matrix among the planned points at `omega` rad/s: `out[(a, b)] = α(x_a, x_b)`.
    pub fn receptances(&self, omega: f64) -> Result<Mat<C64>> {
        self.receptances_with(&mut self.workspace(), omega)
    }

    /// [`ModalPlan::receptances`] in the buffers of `ws` (from [`ModalPlan::workspace`] of
    /// this plan): one M × M assembly `Λ(ω) + k_s(ω)·G`, faer's partial-pivoting LU in
    /// place and its solve (the same routines, order and parallelism as
    /// `partial_piv_lu().solve()`, without its copies).
    pub fn receptances_with(&self, ws: &mut ModalWorkspace, omega: f64) -> Result<Mat<C64>> {
        if ws.d.nrows() != self.modes || ws.x.ncols() != self.at_points.ncols() {
            // another plan's buffers: this plan's instead of a size assertion in faer
            *ws = self.workspace();
        }
        let t = &self.track;
        let l = t.length_m;
        let ei = t.rail.complex_bending_stiffness();
        let m = t.rail.mass_per_length_kg_per_m;
        let ks = t.support.dynamic_stiffness(omega);
        // D = Λ + k_s·G
        let d = &mut ws.d;
        for c in 0..self.modes {
            for r in 0..self.modes {
                d[(r, c)] = ks * self.coupling[(r, c)];
            }
        }
        for n in 0..self.modes {
            let kn = (n + 1) as f64 * std::f64::consts::PI / l;
            d[(n, n)] += (ei * kn.powi(4) - C64::new(m * omega * omega, 0.0)) * (l / 2.0);
        }
        let stack = MemStack::new(&mut ws.mem);
        let (_, perm) = factor::lu_in_place(
            d.as_mut(),
            &mut ws.fwd,
            &mut ws.bwd,
            ws.par,
            stack,
            Default::default(),
        );
        let p = &self.at_points;
        let x = &mut ws.x;
        x.copy_from(p);
        // L (unit lower) and U share the factorised matrix: each solve reads its own triangle
        solve::solve_in_place(d.as_ref(), d.as_ref(), perm, x.as_mut(), ws.par, stack);
        let out = p.transpose() * &*x;
        if (0..out.nrows()).any(|i| (0..out.ncols()).any(|j| !out[(i, j)].is_finite())) {
            return Err(Error::Numerical {
                what: "modal track solve",
                frequency_hz: omega / (2.0 * std::f64::consts::PI),
                detail: "non-finite receptance (singular modal matrix)".into(),
            });
        }
        Ok(out)
    }
}

/// Buffers of a [`ModalPlan`]'s per-frequency solve ([`ModalPlan::workspace`]).
pub struct ModalWorkspace {
    /// `D(ω)`, factorised in place.
    d: Mat<C64>,
    /// The right-hand sides, then the solution.
    x: Mat<C64>,
    /// The row permutation and its inverse.
    fwd: Vec<usize>,
    bwd: Vec<usize>,
    /// Scratch of the LU and the solve.
    mem: MemBuffer,
    /// faer's parallelism, as `partial_piv_lu` takes it.
    par: Par,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::model::{Layout, Model};
    use faer::linalg::solvers::Solve;

    /// The per-frequency system as it was formed before the plan kept `G`: `S·diag(k_s·scale)`
    /// times `Sᵀ` as a complex product, plus `Λ`, solved by `partial_piv_lu().solve()`.
    fn reference(track: &Track, modes: usize, points: &[f64], omega: f64) -> Mat<C64> {
        let l = track.length_m;
        let shape = |n: usize, x: f64| ((n + 1) as f64 * std::f64::consts::PI * x / l).sin();
        let ks = track.support.dynamic_stiffness(omega);
        let nsl = track.sleepers.len();
        let sk = Mat::<C64>::from_fn(modes, nsl, |n, i| {
            let scale = track.support_scale.as_ref().map_or(1.0, |v| v[i]);
            ks * (shape(n, track.sleepers[i]) * scale)
        });
        let s_c = Mat::<C64>::from_fn(modes, nsl, |n, i| {
            C64::new(shape(n, track.sleepers[i]), 0.0)
        });
        let mut d = &sk * s_c.transpose();
        let ei = track.rail.complex_bending_stiffness();
        let m = track.rail.mass_per_length_kg_per_m;
        for n in 0..modes {
            let kn = (n + 1) as f64 * std::f64::consts::PI / l;
            d[(n, n)] += (ei * kn.powi(4) - C64::new(m * omega * omega, 0.0)) * (l / 2.0);
        }
        let p = Mat::<C64>::from_fn(modes, points.len(), |n, j| {
            C64::new(shape(n, points[j]), 0.0)
        });
        let x = d.partial_piv_lu().solve(&p);
        p.transpose() * &x
    }

    /// The plan's coupling `G` and the in-place LU in a reused workspace give the former
    /// per-frequency solve to round-off (uniform and scaled supports, frequencies through the
    /// pinned–pinned band, the workspace reused across all of them), and `receptances` (a
    /// fresh workspace) the same bits as `receptances_with`.
    #[test]
    fn reused_workspace_matches_the_dense_product_and_faer_lu() {
        let model = Model {
            layout: Layout::new(50.0, 40),
            ..Model::default()
        };
        let mut track = Track::from_model(&model);
        let points = [25.0, 24.1, 10.37];
        for scaled in [false, true] {
            if scaled {
                let n = track.sleepers.len();
                track.support_scale = Some(
                    (0..n)
                        .map(|i| 0.7 + 0.6 * ((i * 37 % 11) as f64) / 10.0)
                        .collect(),
                );
            }
            let modes = 80;
            let plan = ModalPlan::new(&track, modes, &points).unwrap();
            // another plan's buffers (fewer modes, one point) are replaced, not a panic
            let mut ws = ModalPlan::new(&track, 7, &points[..1]).unwrap().workspace();
            for f in [50.0, 333.3, 1000.0, 1487.0, 2000.0] {
                let omega = 2.0 * std::f64::consts::PI * f;
                let r = plan.receptances_with(&mut ws, omega).unwrap();
                let fresh = plan.receptances(omega).unwrap();
                let old = reference(&track, modes, &points, omega);
                let scale = (0..3).map(|i| old[(i, i)].norm()).fold(0.0, f64::max);
                for i in 0..3 {
                    for j in 0..3 {
                        assert_eq!(r[(i, j)].re.to_bits(), fresh[(i, j)].re.to_bits());
                        assert_eq!(r[(i, j)].im.to_bits(), fresh[(i, j)].im.to_bits());
                        let err = (r[(i, j)] - old[(i, j)]).norm() / scale;
                        assert!(
                            err < 1e-12,
                            "f {f} Hz, scaled {scaled}, ({i}, {j}): {err:e}"
                        );
                    }
                }
            }
        }
    }
}
