//! The rail of the time-domain model (MODEL.md §8): modal superposition of the simply
//! supported Euler rail, `w(x,t) = Σ_k q_k(t)·φ_k(x)`, `φ_k = √(2/(mL))·sin(kπx/L)` (unit
//! modal mass, so `q̈_k + ω_k² q_k = Σ_p F_p φ_k(x_p)` for upward point forces `F_p`), on
//! discrete supports at fixed sleeper positions: a pad spring and dashpot to rigid ground, or
//! pad – sleeper mass – layer (the frequency model's supports of MODEL.md §1, as dashpots).
//!
//! `EI` and `m` are the frequency model's ([`crate::physics::model::Rail::bending_stiffness`], so the
//! Euler beam with the paper's 0.75 inertia factor); the modes are those of
//! [`crate::physics::modal::ModalPlan`] scaled to unit modal mass.
//!
//! Plan once: the mode shapes at the sleepers are precomputed both sleeper-major and
//! mode-major, so the support forces cost two `N × M` axpy sweeps per step (O(N·M)) on an
//! explicit layout. On the regular layout `x_i = (i − ½)L/N` the modes fold onto `N` base rows
//! (`fold`), the discrete sines `sin((b+1)π(i − ½)/N)` of the rows are orthogonal over the
//! sleepers (the DST-II's orthogonality, e.g. S. A. Martucci, "Symmetric convolution and the
//! discrete sine and cosine transforms", IEEE Trans. Signal Processing 42, 1994), so
//! `Φ_sᵀΦ_s` is diagonal in the base rows (`diagonal`): the pad forces on the modes cost
//! `O(M)` per step, and only the rail seat loads at the sleepers (`rows_at_sleepers`, the
//! mirror symmetry `φ_b(x_{N+1−i}) = (−1)^b φ_b(x_i)` halving it) cost `O(N²/2)`.

use crate::error::{positive, InvalidInput, Result};
use crate::physics::model::{BeamTheory, Ends, Model};
use crate::G_ACCEL;

/// The second layer of a two-layer support, per sleeper (MODEL.md §1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layer {
    /// Sleeper (block) mass `M_s`, kg.
    pub mass_kg: f64,
    /// Layer stiffness `K_b`, N/m.
    pub stiffness_n_per_m: f64,
    /// Layer damping `C_b`, N·s/m.
    pub damping_n_s_per_m: f64,
}

/// The support at each sleeper: pad `K_p`, `C_p` and optionally a [`Layer`] below it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SupportDynamics {
    /// Pad stiffness `K_p`, N/m.
    pub pad_stiffness_n_per_m: f64,
    /// Pad damping `C_p`, N·s/m.
    pub pad_damping_n_s_per_m: f64,
    /// Sleeper mass on its layer; `None`: the pad stands on rigid ground.
    pub layer: Option<Layer>,
}

impl SupportDynamics {
    /// The model's support as springs, dashpots and masses. A loss factor (`k(1 + iη)`) has
    /// no time-domain form at every frequency, so it is refused, naming the field.
    pub fn from_model(model: &Model) -> std::result::Result<Self, InvalidInput> {
        let s = &model.support;
        let layer = match &s.layer {
            None => None,
            Some(l) => {
                for (field, eta) in [
                    ("support.layer.pad_loss_factor", l.pad_loss_factor),
                    ("support.layer.loss_factor", l.loss_factor),
                ] {
                    if let Some(eta) = eta {
                        return Err(InvalidInput::new(
                            field,
                            "must be absent for the time-domain model (a loss factor is a \
                             frequency-domain notion: give a dashpot instead)",
                            eta,
                        ));
                    }
                }
                Some(Layer {
                    mass_kg: l.sleeper_mass_kg,
                    stiffness_n_per_m: l.stiffness_n_per_m,
                    damping_n_s_per_m: l.damping_n_s_per_m,
                })
            }
        };
        Ok(Self {
            pad_stiffness_n_per_m: s.pad_stiffness_n_per_m,
            pad_damping_n_s_per_m: s.pad_damping_n_s_per_m,
            layer,
        })
    }

    /// Static stiffness of the support seen by the rail, N/m: `K_p`, or `K_p K_b/(K_p + K_b)`.
    pub fn static_stiffness(&self) -> f64 {
        match self.layer {
            None => self.pad_stiffness_n_per_m,
            Some(l) => {
                let (kp, kb) = (self.pad_stiffness_n_per_m, l.stiffness_n_per_m);
                kp * kb / (kp + kb)
            }
        }
    }
}

/// A planned modal rail on discrete supports.
#[derive(Debug, Clone)]
pub struct ModalRail {
    /// Rail length `L`, m (simply supported at 0 and `L`).
    pub length_m: f64,
    /// Bending stiffness `EI`, N·m² (the frequency model's, 0.75 factor included).
    pub bending_stiffness: f64,
    /// Mass per length `m`, kg/m.
    pub mass_per_length: f64,
    /// Number of sine modes `M`.
    pub modes: usize,
    /// Free-rail modal frequencies squared `ω_k² = EI(kπ/L)⁴/m`, rad²/s², `k = 1..M`.
    pub omega2: Vec<f64>,
    /// Sleeper positions, m.
    pub sleepers: Vec<f64>,
    /// Support at every sleeper; `None`: a rail without supports (Frýba's closed form).
    pub support: Option<SupportDynamics>,
    /// Distinct shape rows stored: `M`, or `min(M, N)` on a regular layout (see `fold`).
    nrows: usize,
    /// Mode `k` (0-based) at the sleepers is `sign·row[b]`: `(b, sign)`. On the regular layout
    /// `x_i = (i − ½)L/N` the sines repeat: `φ_{2N−k}(x_i) = φ_k(x_i)` and
    /// `φ_{k+2N}(x_i) = −φ_k(x_i)` (and `φ_{2N}(x_i) = 0`), so the `M` modes fold exactly onto
    /// the first `N` and the support forces cost `O(N² + M)` per step instead of `O(N·M)`.
    /// Otherwise `(k, 1)`.
    fold: Vec<(usize, f64)>,
    /// Base rows sleeper-major: `by_sleeper[i·nrows + b]`.
    by_sleeper: Vec<f64>,
    /// Base rows row-major: `by_row[b·N + i]`.
    by_row: Vec<f64>,
    /// The fold as runs of consecutive modes onto consecutive base rows (zero modes left
    /// out), in mode order.
    runs: Vec<Run>,
    /// On the regular layout, `D_b = Σ_i row_b(x_i)²`, 1/kg: `Φ_sᵀΦ_s` in the base rows,
    /// whose off-diagonal terms vanish; empty otherwise.
    diag: Vec<f64>,
    /// On the regular layout, the first `⌈N/2⌉` sleepers of each base row, row-major:
    /// `half_rows[b·⌈N/2⌉ + i]`; empty otherwise.
    half_rows: Vec<f64>,
}

/// Modes `k0 .. k0 + len` folding onto base rows `b0, b0 ± 1, …` (`down`: descending) with
/// the sign `sign`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Run {
    k0: usize,
    b0: usize,
    len: usize,
    down: bool,
    sign: f64,
}

/// The runs of a fold (see [`ModalRail`]'s `fold`).
fn runs_of(fold: &[(usize, f64)]) -> Vec<Run> {
    let mut runs: Vec<Run> = Vec::new();
    for (k, &(b, sign)) in fold.iter().enumerate() {
        if sign == 0.0 {
            continue;
        }
        if let Some(r) = runs.last_mut() {
            let next = r.k0 + r.len == k && r.sign.to_bits() == sign.to_bits();
            let up = !r.down && r.b0 + r.len == b;
            let down = (r.len == 1 || r.down) && b + r.len == r.b0;
            if next && (up || down) {
                r.down = down && !up;
                r.len += 1;
                continue;
            }
        }
        runs.push(Run {
            k0: k,
            b0: b,
            len: 1,
            down: false,
            sign,
        });
    }
    runs
}

/// Largest number of modes a plan accepts (memory and time bound).
pub const MAX_MODES: usize = 20_000;

impl ModalRail {
    /// The model's rail and supports with `modes` sine modes. Refuses what the sine modes
    /// cannot represent: Timoshenko theory, periodic ends, a rail loss factor, a support loss
    /// factor, perturbed support stiffness, construction tolerances (`layout.tolerance`: a
    /// sampled track is not the nominal one the plan would simulate).
    pub fn from_model(model: &Model, modes: usize) -> Result<Self> {
        let r = &model.rail;
        if r.theory != BeamTheory::Euler {
            return Err(InvalidInput::new(
                "rail.theory",
                "must be euler for the time-domain model (sine modes of an Euler beam)",
                format!("{:?}", r.theory).to_lowercase(),
            )
            .into());
        }
        if r.ends != Ends::SimplySupported {
            return Err(InvalidInput::new(
                "rail.ends",
                "must be simply_supported for the time-domain model (sine modes)",
                format!("{:?}", r.ends).to_lowercase(),
            )
            .into());
        }
        if r.loss_factor > 0.0 {
            return Err(InvalidInput::new(
                "rail.loss_factor",
                "must be 0 for the time-domain model (a loss factor is a frequency-domain notion)",
                r.loss_factor,
            )
            .into());
        }
        if let Some(p) = &model.layout.perturbation {
            if p.pad_stiffness_rel_std > 0.0 || p.position_std_m > 0.0 {
                return Err(InvalidInput::new(
                    "layout.perturbation",
                    "is not supported by the time-domain model (it uses the nominal track)",
                    "given",
                )
                .into());
            }
        }
        if model.layout.tolerance.is_some() {
            return Err(InvalidInput::new(
                "layout.tolerance",
                "is not supported by the time-domain model (it would simulate the nominal track, \
                 not a sampled one): remove [model.layout.tolerance]",
                "given",
            )
            .into());
        }
        let support = SupportDynamics::from_model(model)?;
        Self::new(
            model.layout.length_m,
            r.bending_stiffness(),
            r.mass_per_length_kg_per_m,
            modes,
            model.layout.sleeper_positions(),
            Some(support),
        )
    }

    /// A rail of length `length_m` m, `EI` N·m², `m` kg/m, `modes` sine modes, supports at
    /// `sleepers` (m) or none.
    pub fn new(
        length_m: f64,
        bending_stiffness: f64,
        mass_per_length: f64,
        modes: usize,
        sleepers: Vec<f64>,
        support: Option<SupportDynamics>,
    ) -> Result<Self> {
        if modes == 0 || modes > MAX_MODES {
            return Err(
                InvalidInput::new("--modes", format!("must be in 1..={MAX_MODES}"), modes).into(),
            );
        }
        positive("rail length", length_m)?;
        let l = length_m;
        let mut omega2 = Vec::with_capacity(modes);
        for k in 1..=modes {
            let kn = k as f64 * std::f64::consts::PI / l;
            omega2.push(bending_stiffness * kn.powi(4) / mass_per_length);
        }
        let n = if support.is_some() { sleepers.len() } else { 0 };
        let c = (2.0 / (mass_per_length * l)).sqrt();
        let regular = n > 0
            && sleepers
                .iter()
                .enumerate()
                .all(|(i, &x)| (x - (i as f64 + 0.5) * l / n as f64).abs() <= 1e-9 * l);
        let (nrows, fold): (usize, Vec<(usize, f64)>) = if regular {
            let fold = (1..=modes)
                .map(|k| {
                    let (r, j) = (k % (2 * n), k / (2 * n));
                    let sign = if j % 2 == 1 { -1.0 } else { 1.0 };
                    if r == 0 {
                        (0, 0.0)
                    } else if r <= n {
                        (r - 1, sign)
                    } else {
                        (2 * n - r - 1, sign)
                    }
                })
                .collect();
            (modes.min(n), fold)
        } else {
            (modes, (0..modes).map(|k| (k, 1.0)).collect())
        };
        let mut by_sleeper = vec![0.0; n * nrows];
        let mut by_row = vec![0.0; n * nrows];
        let mut row = vec![0.0; nrows];
        for i in 0..n {
            shapes_into(c, std::f64::consts::PI * sleepers[i] / l, &mut row);
            for b in 0..nrows {
                by_sleeper[i * nrows + b] = row[b];
                by_row[b * n + i] = row[b];
            }
        }
        let runs = runs_of(&fold[..]);
        let (diag, half_rows) = if regular {
            let h = n.div_ceil(2);
            let diag = (0..nrows)
                .map(|b| by_row[b * n..(b + 1) * n].iter().map(|v| v * v).sum())
                .collect();
            let half = (0..nrows)
                .flat_map(|b| by_row[b * n..b * n + h].iter().copied())
                .collect();
            (diag, half)
        } else {
            (Vec::new(), Vec::new())
        };
        Ok(Self {
            length_m,
            bending_stiffness,
            mass_per_length,
            modes,
            omega2,
            sleepers: if support.is_some() {
                sleepers
            } else {
                Vec::new()
            },
            support,
            nrows,
            fold,
            by_sleeper,
            by_row,
            runs,
            diag,
            half_rows,
        })
    }

    /// Number of supported sleepers.
    pub fn sleeper_count(&self) -> usize {
        self.sleepers.len()
    }

    /// Whether the supports carry a sleeper mass (one extra DOF per sleeper).
    pub fn has_layer(&self) -> bool {
        matches!(self.support, Some(SupportDynamics { layer: Some(_), .. }))
    }

    /// Mode-shape amplitude `√(2/(mL))`, 1/√kg.
    pub fn shape_scale(&self) -> f64 {
        (2.0 / (self.mass_per_length * self.length_m)).sqrt()
    }

    /// `φ_k(x)`, k = 1..M, into `out` (Chebyshev recurrence of the sines).
    pub fn shapes_at(&self, x: f64, out: &mut [f64]) {
        shapes_into(
            self.shape_scale(),
            std::f64::consts::PI * x / self.length_m,
            out,
        );
    }

    /// Modal force of the rail's self-weight `−m·g` spread along the rail:
    /// `−m g ∫φ_k dx = −m g √(2/(mL))·L(1 − (−1)^k)/(kπ)`, N/√kg.
    pub fn self_weight_modal_force(&self) -> Vec<f64> {
        let c = self.shape_scale();
        (1..=self.modes)
            .map(|k| {
                if k % 2 == 1 {
                    -self.mass_per_length * G_ACCEL * c * 2.0 * self.length_m
                        / (k as f64 * std::f64::consts::PI)
                } else {
                    0.0
                }
            })
            .collect()
    }

    /// `λ_max(ΦᵀΦ)`, 1/kg: the largest eigenvalue of the Gram matrix of the mode shapes at the
    /// sleepers, `(ΦᵀΦ)_ij = Σ_k φ_k(x_i)φ_k(x_j)` (the support springs' coupling of the modes,
    /// [`crate::physics::timedomain::stability_limit`]); 0 without supports. On the regular
    /// layout the stored rows are the discrete sines `sin((b+1)π(i − ½)/N)`, orthogonal over the
    /// sleepers, so `ΦΦᵀ` is block diagonal by row and its eigenvalues are `n_b·‖row_b‖²`
    /// (`n_b` modes fold onto row `b`); otherwise the `N × N` matrix is formed and solved.
    pub fn support_gram_max(&self) -> f64 {
        let n = self.sleepers.len();
        if n == 0 {
            return 0.0;
        }
        if self.folded() {
            let mut mult = vec![0usize; self.nrows];
            for &(b, s) in &self.fold {
                if s != 0.0 {
                    mult[b] += 1;
                }
            }
            return (0..self.nrows)
                .map(|b| {
                    let row = &self.by_row[b * n..(b + 1) * n];
                    mult[b] as f64 * row.iter().map(|v| v * v).sum::<f64>()
                })
                .fold(0.0, f64::max);
        }
        let m = self.nrows;
        let g = nalgebra::DMatrix::<f64>::from_fn(n, n, |i, j| {
            let (a, b) = (
                &self.by_sleeper[i * m..(i + 1) * m],
                &self.by_sleeper[j * m..(j + 1) * m],
            );
            a.iter().zip(b).map(|(x, y)| x * y).sum()
        });
        g.symmetric_eigenvalues()
            .iter()
            .copied()
            .fold(0.0, f64::max)
    }

    /// Whether the modes fold onto the first `N` (regular layout).
    pub fn folded(&self) -> bool {
        self.nrows < self.modes
    }

    /// `φ_k(x_i)` (0-based mode index `k`).
    pub fn shape_at_sleeper(&self, i: usize, k: usize) -> f64 {
        let (b, s) = self.fold[k];
        s * self.by_sleeper[i * self.nrows + b]
    }

    /// Rail displacement at the sleepers `w_i = Σ_k q_k φ_k(x_i)`, added to `out`
    /// (`scratch` is resized as needed).
    pub(crate) fn add_at_sleepers(&self, q: &[f64], out: &mut [f64], scratch: &mut Vec<f64>) {
        let n = self.sleepers.len();
        scratch.clear();
        scratch.resize(self.nrows, 0.0);
        for (&(b, s), &qk) in self.fold.iter().zip(q) {
            scratch[b] += s * qk;
        }
        for (b, &f) in scratch.iter().enumerate() {
            let row = &self.by_row[b * n..(b + 1) * n];
            for (o, &p) in out.iter_mut().zip(row) {
                *o += f * p;
            }
        }
    }

    /// Number of base rows the modes fold onto (`min(M, N)` on the regular layout, else `M`).
    pub fn base_rows(&self) -> usize {
        self.nrows
    }

    /// On the regular layout, `Φ_sᵀΦ_s` in the base rows (diagonal, 1/kg: `D_b`, see the
    /// module documentation); `None` on an explicit layout.
    pub fn diagonal(&self) -> Option<&[f64]> {
        (!self.diag.is_empty()).then_some(&self.diag[..])
    }

    /// The base-row coordinates of `a·x + b·v` (modal vectors): `y_b = Σ_{k→b} s_k·(a x_k +
    /// b v_k)` over the modes that fold onto row `b` with sign `s_k`, in mode order; `y` is
    /// overwritten (length [`Self::base_rows`]).
    #[inline(always)]
    pub(crate) fn fold_combination(&self, a: f64, x: &[f64], b: f64, v: &[f64], y: &mut [f64]) {
        y.fill(0.0);
        for r in &self.runs {
            let (x, v) = (&x[r.k0..r.k0 + r.len], &v[r.k0..r.k0 + r.len]);
            if r.down {
                let y = &mut y[r.b0 + 1 - r.len..=r.b0];
                for ((yb, &xk), &vk) in y.iter_mut().rev().zip(x).zip(v) {
                    *yb += r.sign * (a * xk + b * vk);
                }
            } else {
                let y = &mut y[r.b0..r.b0 + r.len];
                for ((yb, &xk), &vk) in y.iter_mut().zip(x).zip(v) {
                    *yb += r.sign * (a * xk + b * vk);
                }
            }
        }
    }

    /// The modal forces of base-row forces `f_b`, added to `out`: `out_k += s_k·f_{b(k)}`.
    #[inline(always)]
    pub(crate) fn unfold_add(&self, f: &[f64], out: &mut [f64]) {
        for r in &self.runs {
            let o = &mut out[r.k0..r.k0 + r.len];
            if r.down {
                let f = &f[r.b0 + 1 - r.len..=r.b0];
                for (ok, &fb) in o.iter_mut().zip(f.iter().rev()) {
                    *ok += r.sign * fb;
                }
            } else {
                let f = &f[r.b0..r.b0 + r.len];
                for (ok, &fb) in o.iter_mut().zip(f) {
                    *ok += r.sign * fb;
                }
            }
        }
    }

    /// On the regular layout, the values at the sleepers of base-row coordinates `y`:
    /// `out_i = Σ_b y_b·row_b(x_i)` (overwritten), by the mirror symmetry
    /// `row_b(x_{N−1−i}) = (−1)^b row_b(x_i)` (0-based `i`, `b`): the even and odd rows summed
    /// over the first `⌈N/2⌉` sleepers, `N²/2` products. `scratch` is resized as needed.
    /// Panics off the regular layout (no [`Self::diagonal`]).
    #[inline(always)]
    pub(crate) fn rows_at_sleepers(&self, y: &[f64], out: &mut [f64], scratch: &mut Vec<f64>) {
        let n = self.sleepers.len();
        let h = n.div_ceil(2);
        if h == 0 {
            return;
        }
        scratch.clear();
        scratch.resize(2 * h, 0.0);
        let (even, odd) = scratch.split_at_mut(h);
        // Sleepers in blocks held in registers over all rows (one load per product instead
        // of a load and a store of the sums as well); each sum still adds the rows in
        // order, from 0, so the bits are those of the row-by-row loop (unit test).
        let rows = self.nrows.min(y.len());
        #[inline(always)]
        fn store<const B: usize>(
            (e, o): ([f64; B], [f64; B]),
            i0: usize,
            even: &mut [f64],
            odd: &mut [f64],
        ) {
            even[i0..i0 + B].copy_from_slice(&e);
            odd[i0..i0 + B].copy_from_slice(&o);
        }
        let mut i0 = 0;
        while h - i0 >= 16 {
            store(
                seat_sums::<16>(&self.half_rows, h, rows, y, i0),
                i0,
                even,
                odd,
            );
            i0 += 16;
        }
        if h - i0 >= 8 {
            store(
                seat_sums::<8>(&self.half_rows, h, rows, y, i0),
                i0,
                even,
                odd,
            );
            i0 += 8;
        }
        if h - i0 >= 4 {
            store(
                seat_sums::<4>(&self.half_rows, h, rows, y, i0),
                i0,
                even,
                odd,
            );
            i0 += 4;
        }
        while i0 < h {
            store(
                seat_sums::<1>(&self.half_rows, h, rows, y, i0),
                i0,
                even,
                odd,
            );
            i0 += 1;
        }
        for i in 0..n / 2 {
            out[i] = even[i] + odd[i];
            out[n - 1 - i] = even[i] - odd[i];
        }
        if n % 2 == 1 {
            out[h - 1] = even[h - 1] + odd[h - 1];
        }
    }

    /// For each pair `p` of `ps` (`p < ⌈N/2⌉`), sleepers `p` and `N − 1 − p` of
    /// [`ModalRail::rows_at_sleepers`]: the same sums in the same order, so the same bits (the
    /// pairs' sums run side by side, not one latency chain after another). For the middle
    /// sleeper of an odd count both values are that sleeper's. Panics off the regular layout.
    #[inline(always)]
    pub(crate) fn seat_pairs<const B: usize>(&self, y: &[f64], ps: [usize; B]) -> [(f64, f64); B] {
        let n = self.sleepers.len();
        let h = n.div_ceil(2);
        let rows = self.nrows.min(y.len());
        // sleeper p's row over the base rows is `by_sleeper[p·nrows ..]` (= `half_rows[b·h + p]`)
        let cols: [&[f64]; B] =
            std::array::from_fn(|k| &self.by_sleeper[ps[k] * self.nrows..][..rows]);
        let y = &y[..rows];
        let mut e = [0.0f64; B];
        let mut o = [0.0f64; B];
        let pairs = rows / 2;
        for j in 0..pairs {
            let (ye, yo) = (y[2 * j], y[2 * j + 1]);
            for k in 0..B {
                e[k] += ye * cols[k][2 * j];
                o[k] += yo * cols[k][2 * j + 1];
            }
        }
        if rows % 2 == 1 {
            for k in 0..B {
                e[k] += y[rows - 1] * cols[k][rows - 1];
            }
        }
        std::array::from_fn(|k| {
            if n % 2 == 1 && ps[k] == h - 1 {
                (e[k] + o[k], e[k] + o[k])
            } else {
                (e[k] + o[k], e[k] - o[k])
            }
        })
    }

    /// The Euclidean norm of sleeper `p`'s (and its mirror `N − 1 − p`'s) row of
    /// [`ModalRail::rows_at_sleepers`] over the base rows, for every `p < ⌈N/2⌉`: by
    /// Cauchy–Schwarz, a change `Δy` of the coordinates moves those two values by at most the
    /// norm times `‖Δy‖₂`. Empty off the regular layout.
    pub(crate) fn seat_pair_norms(&self) -> Vec<f64> {
        if self.half_rows.is_empty() {
            return Vec::new();
        }
        let h = self.sleepers.len().div_ceil(2);
        (0..h)
            .map(|p| {
                (0..self.nrows)
                    .map(|b| self.half_rows[b * h + p].powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect()
    }

    /// Modal forces of sleeper forces `p_i` (upward on the rail), added to `out`:
    /// `out_k += Σ_i p_i φ_k(x_i)`.
    pub(crate) fn add_modal_forces(&self, p: &[f64], out: &mut [f64], scratch: &mut Vec<f64>) {
        let m = self.nrows;
        scratch.clear();
        scratch.resize(m, 0.0);
        for (i, &pi) in p.iter().enumerate() {
            let row = &self.by_sleeper[i * m..(i + 1) * m];
            for (o, &s) in scratch.iter_mut().zip(row) {
                *o += pi * s;
            }
        }
        for (&(b, s), o) in self.fold.iter().zip(out.iter_mut()) {
            *o += s * scratch[b];
        }
    }
}

/// Sleepers `i0..i0 + B` of [`ModalRail::rows_at_sleepers`]: the sums of the even rows
/// (`b` = 0, 2, …) and of the odd rows, each from 0 in row order, over the first `rows` rows
/// of `half_rows` (`⌈N/2⌉ = h` values a row) with the coordinates `y`.
#[inline(always)]
fn seat_sums<const B: usize>(
    half_rows: &[f64],
    h: usize,
    rows: usize,
    y: &[f64],
    i0: usize,
) -> ([f64; B], [f64; B]) {
    let mut e = [0.0f64; B];
    let mut o = [0.0f64; B];
    let mut it = half_rows.chunks_exact(h).zip(y).take(rows);
    while let Some((re, &ye)) = it.next() {
        let re = &re[i0..i0 + B];
        for k in 0..B {
            e[k] += ye * re[k];
        }
        let Some((ro, &yo)) = it.next() else {
            break;
        };
        let ro = &ro[i0..i0 + B];
        for k in 0..B {
            o[k] += yo * ro[k];
        }
    }
    (e, o)
}

/// `out[k] = c·sin((k+1)θ)`, k = 0..len, by the Chebyshev recurrence with stride 4
/// ([`shapes_many`] of one point: two libm calls per point).
pub fn shapes_into(c: f64, theta: f64, out: &mut [f64]) {
    let m = out.len();
    shapes_many(c, &[theta], out, m);
}

/// Most points [`shapes_many`] interleaves in one pass.
const MAX_POINTS: usize = 8;

/// The recurrence state of one point for [`shapes_many`]: `(2cos4θ, sin((l+1−4)θ),
/// sin((l+1)θ))` per lane `l = 0..4`.
#[inline(always)]
fn stride4_start(theta: f64) -> (f64, [f64; 4], [f64; 4]) {
    let (s1, c1) = theta.sin_cos();
    let tc = 2.0 * c1;
    let s2 = tc * s1;
    let s3 = tc * s2 - s1;
    let s4 = tc * s3 - s2;
    let c2 = tc * c1 - 1.0;
    let c4 = 2.0 * c2 * c2 - 1.0;
    (2.0 * c4, [-s3, -s2, -s1, 0.0], [s1, s2, s3, s4])
}

/// `out[p·m + k] = c·sin((k+1)θ_p)`, k = 0..m, for every point `p` of `thetas`. The Chebyshev
/// recurrence `sin((k+4)θ) = 2cos4θ·sin(kθ) − sin((k−4)θ)` runs in four lanes of stride 4
/// (`k mod 4`), seeded by `sin θ … sin 4θ` and `cos 4θ` from one `sin_cos` (double angles), and
/// the points (up to eight at once) are interleaved: the lanes are one vector, the points
/// independent chains, so the work is not bound by the latency of one serial recurrence.
/// Each point gets the same bits as alone. The rounding error grows like `(m/4)²·ε` at
/// worst (near `4θ ≡ 0 mod π`), below that of the unit-stride recurrence.
#[inline(always)]
pub fn shapes_many(c: f64, thetas: &[f64], out: &mut [f64], m: usize) {
    for (pts, chunk) in thetas
        .chunks(MAX_POINTS)
        .zip(out.chunks_mut(MAX_POINTS * m.max(1)))
    {
        let np = pts.len();
        let mut t = [0.0; MAX_POINTS];
        let mut prev = [[0.0; 4]; MAX_POINTS];
        let mut cur = [[0.0; 4]; MAX_POINTS];
        for p in 0..np {
            (t[p], prev[p], cur[p]) = stride4_start(pts[p]);
        }
        // each point's row split once into blocks of four and the rest; the loop over the
        // points keeps its run-time count (so the compiler vectorises each point's four
        // lanes, not the points of one lane)
        let mut rows: [(&mut [[f64; 4]], &mut [f64]); MAX_POINTS] =
            std::array::from_fn(|_| (&mut [][..], &mut [][..]));
        for (slot, row) in rows.iter_mut().zip(chunk.chunks_exact_mut(m.max(1))) {
            *slot = row.as_chunks_mut::<4>();
        }
        for blk in 0..m / 4 {
            for p in 0..np {
                let o = &mut rows[p].0[blk];
                let (cp, pp, tp) = (&mut cur[p], &mut prev[p], t[p]);
                for l in 0..4 {
                    o[l] = c * cp[l];
                    let next = tp * cp[l] - pp[l];
                    pp[l] = cp[l];
                    cp[l] = next;
                }
            }
        }
        for p in 0..np {
            for (l, o) in rows[p].1.iter_mut().enumerate() {
                *o = c * cur[p][l];
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The recurrence equals direct sines (accumulated error stays near 1e-13 for 2000 modes).
    #[test]
    fn recurrence_matches_direct_sines() {
        let mut out = vec![0.0; 2000];
        for theta in [1e-3, 0.3, 1.5, 3.1] {
            shapes_into(1.0, theta, &mut out);
            for (k, v) in out.iter().enumerate() {
                let d = ((k + 1) as f64 * theta).sin();
                assert!((v - d).abs() < 1e-10, "θ={theta} k={k}: {v} vs {d}");
            }
        }
    }

    /// The folded (regular layout) support operators equal the plain `N × M` ones.
    #[test]
    fn folding_is_exact() {
        let (l, n, m) = (12.0, 20, 130);
        let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * l / n as f64).collect();
        let sup = SupportDynamics {
            pad_stiffness_n_per_m: 5e7,
            pad_damping_n_s_per_m: 0.0,
            layer: None,
        };
        let r = ModalRail::new(l, 5e6, 60.0, m, xs.clone(), Some(sup)).unwrap();
        assert!(r.folded());
        let q: Vec<f64> = (0..m).map(|k| ((k * 7 % 13) as f64 - 6.0) * 1e-4).collect();
        let mut w = vec![0.0; n];
        let mut scratch = Vec::new();
        r.add_at_sleepers(&q, &mut w, &mut scratch);
        let mut phi = vec![0.0; m];
        for i in 0..n {
            r.shapes_at(xs[i], &mut phi);
            let d: f64 = phi.iter().zip(&q).map(|(a, b)| a * b).sum();
            assert!(
                (w[i] - d).abs() < 1e-12 * d.abs().max(1e-6),
                "{i}: {} {d}",
                w[i]
            );
        }
        let p: Vec<f64> = (0..n).map(|i| (i as f64).sin()).collect();
        let mut f = vec![0.0; m];
        r.add_modal_forces(&p, &mut f, &mut scratch);
        for k in 0..m {
            let d: f64 = (0..n)
                .map(|i| {
                    r.shapes_at(xs[i], &mut phi);
                    p[i] * phi[k]
                })
                .sum();
            assert!(
                (f[k] - d).abs() < 1e-10 * r.shape_scale(),
                "{k}: {} {d}",
                f[k]
            );
        }
    }

    /// The stride-4 recurrence near its critical angles (`4θ ≡ 0 mod π`: `x = L/4, L/2,
    /// 3L/4`, and near the ends) stays within 1e-10 of direct sines over 2000 modes, and the
    /// interleaved points get the bits of each point alone.
    #[test]
    fn stride_recurrence_near_its_critical_angles() {
        use std::f64::consts::PI;
        let m = 2000;
        let thetas = [
            1e-6,
            0.25 * PI,
            0.25 * PI + 1e-9,
            0.5 * PI,
            0.5 * PI - 3e-8,
            0.75 * PI,
            PI - 1e-6,
        ];
        let mut many = vec![0.0; thetas.len() * m];
        shapes_many(1.0, &thetas, &mut many, m);
        let mut one = vec![0.0; m];
        for (p, &theta) in thetas.iter().enumerate() {
            shapes_into(1.0, theta, &mut one);
            assert_eq!(one, many[p * m..(p + 1) * m], "θ={theta}");
            for (k, v) in one.iter().enumerate() {
                let d = ((k + 1) as f64 * theta).sin();
                assert!((v - d).abs() < 1e-10, "θ={theta} k={k}: {v} vs {d}");
            }
        }
        // any number of points (more than one pass takes, too) and mode counts with a
        // remainder: every row the bits of its point alone, and the sines
        for m in [273, 7, 2] {
            for np in 1..=17 {
                let thetas: Vec<f64> = (0..np).map(|p| 0.05 + 0.19 * p as f64).collect();
                let mut many = vec![0.0; np * m];
                shapes_many(1.5, &thetas, &mut many, m);
                for (p, &theta) in thetas.iter().enumerate() {
                    shapes_into(1.5, theta, &mut one[..m]);
                    assert_eq!(one[..m], many[p * m..(p + 1) * m], "m={m} np={np} p={p}");
                    for (k, v) in one[..m].iter().enumerate() {
                        let d = 1.5 * ((k + 1) as f64 * theta).sin();
                        assert!((v - d).abs() < 1e-10, "m={m} θ={theta} k={k}: {v} vs {d}");
                    }
                }
            }
        }
        // a length that is not a multiple of 4, and fewer than 4 modes
        for m in [1, 3, 7] {
            let mut out = vec![0.0; m];
            shapes_into(2.0, 0.3, &mut out);
            for (k, v) in out.iter().enumerate() {
                assert!((v - 2.0 * ((k + 1) as f64 * 0.3).sin()).abs() < 1e-14);
            }
        }
    }

    /// The base-row path of the regular layout (`Φ_sᵀΦ_s` diagonal, the seat loads by the
    /// mirror symmetry) equals the plain fold through the `N × N` products, for odd and even
    /// `N` and for fewer modes than sleepers.
    /// The row-by-row form of [`ModalRail::rows_at_sleepers`] (the sums loaded and stored
    /// per row), the reference of the blocked one.
    fn rows_at_sleepers_rowwise(r: &ModalRail, y: &[f64], out: &mut [f64]) {
        let n = r.sleepers.len();
        let h = n.div_ceil(2);
        let mut even = vec![0.0; h];
        let mut odd = vec![0.0; h];
        for (b, &yb) in y.iter().enumerate().take(r.nrows) {
            let row = &r.half_rows[b * h..(b + 1) * h];
            let acc = if b % 2 == 0 { &mut even } else { &mut odd };
            for (a, &p) in acc.iter_mut().zip(row) {
                *a += yb * p;
            }
        }
        for i in 0..n / 2 {
            out[i] = even[i] + odd[i];
            out[n - 1 - i] = even[i] - odd[i];
        }
        if n % 2 == 1 {
            out[h - 1] = even[h - 1] + odd[h - 1];
        }
    }

    /// The blocked seat loads give the bits of the row-by-row loop, for counts whose half
    /// `⌈N/2⌉` uses every block width (16, 8, 4, 1) and for even and odd row counts.
    #[test]
    fn blocked_seat_loads_are_the_rowwise_bits() {
        let l = 30.0;
        for (n, m) in [
            (1, 3),
            (2, 5),
            (7, 21),
            (20, 61),
            (57, 171),
            (91, 273),
            (92, 270),
        ] {
            let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * l / n as f64).collect();
            let sup = SupportDynamics {
                pad_stiffness_n_per_m: 5e7,
                pad_damping_n_s_per_m: 0.0,
                layer: None,
            };
            let r = ModalRail::new(l, 5e6, 60.0, m, xs, Some(sup)).unwrap();
            assert!(r.diagonal().is_some(), "regular layout");
            let y: Vec<f64> = (0..r.base_rows())
                .map(|b| ((b * 7919 % 101) as f64 - 50.0) * 1.37e-5 + 1e-9 * b as f64)
                .collect();
            let (mut a, mut b) = (vec![0.0; n], vec![0.0; n]);
            r.rows_at_sleepers(&y, &mut a, &mut Vec::new());
            rows_at_sleepers_rowwise(&r, &y, &mut b);
            assert!(b.iter().any(|v| *v != 0.0), "N={n}");
            for i in 0..n {
                assert_eq!(a[i].to_bits(), b[i].to_bits(), "N={n} M={m} i={i}");
            }
        }
    }

    #[test]
    fn base_row_path_is_the_plain_product() {
        let l = 12.0;
        for (n, m) in [(21, 70), (20, 61), (20, 7)] {
            let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * l / n as f64).collect();
            let sup = SupportDynamics {
                pad_stiffness_n_per_m: 5e7,
                pad_damping_n_s_per_m: 0.0,
                layer: None,
            };
            let r = ModalRail::new(l, 5e6, 60.0, m, xs, Some(sup)).unwrap();
            let d = r.diagonal().expect("regular layout");
            let q: Vec<f64> = (0..m).map(|k| ((k * 7 % 13) as f64 - 6.0) * 1e-4).collect();
            let v: Vec<f64> = (0..m).map(|k| ((k * 5 % 11) as f64 - 5.0) * 1e-3).collect();
            let (a, b) = (2.0, 0.3);
            let comb: Vec<f64> = q.iter().zip(&v).map(|(x, y)| a * x + b * y).collect();
            // plain: w = S·fold(comb), then F = Sᵀw unfolded
            let mut w = vec![0.0; n];
            let mut scratch = Vec::new();
            r.add_at_sleepers(&comb, &mut w, &mut scratch);
            let mut f_plain = vec![0.0; m];
            r.add_modal_forces(&w, &mut f_plain, &mut scratch);
            // base rows
            let mut y = vec![0.0; r.base_rows()];
            r.fold_combination(a, &q, b, &v, &mut y);
            let mut w2 = vec![0.0; n];
            r.rows_at_sleepers(&y, &mut w2, &mut scratch);
            let fb: Vec<f64> = y.iter().zip(d).map(|(y, d)| d * y).collect();
            let mut f_rows = vec![0.0; m];
            r.unfold_add(&fb, &mut f_rows);
            let wmax = w.iter().fold(0.0f64, |x, y| x.max(y.abs()));
            for i in 0..n {
                assert!((w[i] - w2[i]).abs() <= 1e-13 * wmax, "N={n} M={m} i={i}");
            }
            let fmax = f_plain.iter().fold(0.0f64, |x, y| x.max(y.abs()));
            assert!(fmax > 0.0);
            for k in 0..m {
                assert!(
                    (f_plain[k] - f_rows[k]).abs() <= 1e-12 * fmax,
                    "N={n} M={m} k={k}: {} {}",
                    f_plain[k],
                    f_rows[k]
                );
            }
        }
        // an explicit layout has no base-row path
        let xs = vec![1.0, 2.5, 6.0, 9.0];
        let r = ModalRail::new(l, 5e6, 60.0, 10, xs, None).unwrap();
        assert!(r.diagonal().is_none());
    }

    /// Modal frequencies are the simply supported beam's `(kπ/L)²√(EI/m)`.
    #[test]
    fn free_frequencies() {
        let r = ModalRail::new(10.0, 5e6, 60.0, 5, vec![], None).unwrap();
        let w1 = (std::f64::consts::PI / 10.0).powi(2) * (5e6f64 / 60.0).sqrt();
        assert!((r.omega2[0].sqrt() / w1 - 1.0).abs() < 1e-12);
        assert!((r.omega2[4].sqrt() / (25.0 * w1) - 1.0).abs() < 1e-12);
    }
}
