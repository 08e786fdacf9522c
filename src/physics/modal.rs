//! The paper's method: modal superposition of the simply supported rail's sine modes, with the
//! discrete supports coupling the modes (paper eqs. 1, 3, 6; MODEL.md §7).
//!
//! Modes `φ_n(x) = sin(nπx/L)`, `n = 1..M`, modal mass `mL/2` and stiffness `EI(nπ/L)⁴L/2`.
//! The supports add `Σ_i k_s(ω)·φ(x_i)φ(x_i)ᵀ`, so the modal dynamic stiffness
//! `D(ω) = diag(L/2·(EI(nπ/L)⁴ − mω²)) + S·diag(k_s)·Sᵀ` is dense (M×M); it is solved with
//! faer's partial-pivoting LU. The receptance is `α(x, x′) = φ(x)ᵀ D⁻¹ φ(x′)`.
//! Truncation error falls roughly as `M⁻³` (the point-load tail `Σ_{n>M} 1/n⁴`).

use faer::linalg::solvers::Solve;
use faer::Mat;

use crate::error::{Error, InvalidInput, Result};
use crate::physics::track::Track;
use crate::C64;

/// A planned modal model for a track and a set of points.
#[derive(Debug, Clone)]
pub struct ModalPlan {
    track: Track,
    modes: usize,
    /// Mode shapes at the sleepers, M × N.
    at_sleepers: Mat<f64>,
    /// Mode shapes at the points, M × P.
    at_points: Mat<f64>,
}

/// Most sine modes a [`ModalPlan`] takes: its system is a dense `modes × modes` complex
/// matrix per frequency, 16·modes² bytes (4000 modes: 256 MB, and an LU of ~4e10 flops, tens
/// of seconds per frequency on this machine); checked before anything is allocated.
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
                    16.0 * (modes as f64).powi(2) / 1e9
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
        let at_sleepers = Mat::from_fn(modes, track.sleepers.len(), |n, i| {
            shape(n, track.sleepers[i])
        });
        let at_points = Mat::from_fn(modes, points.len(), |n, p| shape(n, points[p]));
        Ok(Self {
            track: track.clone(),
            modes,
            at_sleepers,
            at_points,
        })
    }

    pub fn modes(&self) -> usize {
        self.modes
    }

    /// Receptance matrix among the planned points at `omega` rad/s: `out[(a, b)] = α(x_a, x_b)`.
    pub fn receptances(&self, omega: f64) -> Result<Mat<C64>> {
        let t = &self.track;
        let l = t.length_m;
        let ei = t.rail.complex_bending_stiffness();
        let m = t.rail.mass_per_length_kg_per_m;
        let ks = t.support.dynamic_stiffness(omega);
        let nsl = t.sleepers.len();
        // S·diag(k_s) (M × N), then D = Λ + (S k) Sᵀ.
        let sk = Mat::<C64>::from_fn(self.modes, nsl, |n, i| {
            let scale = t.support_scale.as_ref().map_or(1.0, |v| v[i]);
            ks * (self.at_sleepers[(n, i)] * scale)
        });
        let s_c = Mat::<C64>::from_fn(self.modes, nsl, |n, i| {
            C64::new(self.at_sleepers[(n, i)], 0.0)
        });
        let mut d = &sk * s_c.transpose();
        for n in 0..self.modes {
            let kn = (n + 1) as f64 * std::f64::consts::PI / l;
            d[(n, n)] += (ei * kn.powi(4) - C64::new(m * omega * omega, 0.0)) * (l / 2.0);
        }
        let p = Mat::<C64>::from_fn(self.modes, self.at_points.ncols(), |n, j| {
            C64::new(self.at_points[(n, j)], 0.0)
        });
        let x = d.partial_piv_lu().solve(&p);
        let out = p.transpose() * &x;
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
