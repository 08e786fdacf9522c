//! Wheel–rail coupling (MODEL.md §4).
//!
//! Contact compression `δ_j = r_j + u_r(x_j) − u_wj`; the contact force `F_j = K_H δ_j` pushes
//! the wheel up and the rail down. With `α_R[j,k] = α(x_j, x_k)` and `A_W` the vehicle's
//! wheelset receptance, `(α_R + A_W + I/K_H)·F = r`, and the rail displacement at an
//! observation point is `u(x_o) = −Σ_j α(x_o, x_j)F_j`. Per unit irregularity at wheel 1 and
//! for speed `V`: `H(ω; V) = Σ_j t_j(ω)·e^{iω(x_j − x_1)/V}`, `t = −α(x_o, x_w)(α_R + A_W + I/K_H)⁻¹`.
//! Only the phase factors depend on speed, so one solve per frequency serves every speed.

use crate::error::{Error, InvalidInput, Result};
use crate::numerics::lanes::{widest, Cx, CL, W};
use crate::physics::contact::contact_stiffness;
use crate::physics::modal::{ModalPlan, ModalWorkspace};
use crate::physics::model::{LoadCase, Model};
use crate::physics::track::{lane_groups, Factored, FactoredLanes, Track, TrackPlan};
use crate::physics::vehicle::{Mat4, VehicleModel};
use crate::C64;

pub use crate::numerics::small::solve_small;
use crate::numerics::small::solve_small_lanes_in_place;

const Z: C64 = C64 { re: 0.0, im: 0.0 };

/// Track receptances at one frequency: `(α_R, α_o)`, the 4×4 among the wheels and, per
/// observation point, `α(x_o, x_j)`.
pub type TrackReceptances = ([[C64; 4]; 4], Vec<[C64; 4]>);

/// The coupled matrix `α_R + A_W + I/K_H` (m/N), at one frequency or a lane group.
#[inline(always)]
fn coupled_matrix<T: Cx, const N: usize>(
    alpha_r: &[[T; N]; N],
    a_w: &[[T; N]; N],
    k_h: f64,
) -> [[T; N]; N] {
    let mut a = [[T::ZERO; N]; N];
    for i in 0..N {
        for j in 0..N {
            a[i][j] = alpha_r[i][j] + a_w[i][j];
        }
        a[i][i] += T::from_lanes(|_| C64::new(1.0 / k_h, 0.0));
    }
    a
}

/// The system of a transfer row, `Aᵀ·tᵀ = −α_o` ([`transfer_row`]), into `at` and `b`: `Aᵀ`
/// ([`coupled_matrix`] written transposed where it is built: the same sums, no transposed
/// copy) and `−α_o`, at one frequency or a lane group. Written into the caller's arrays, which
/// the solve then works on in place (a lane group's `Aᵀ` is 2 KB: returned by value, it was
/// copied).
#[inline(always)]
fn transfer_system<T: Cx, const N: usize>(
    alpha_r: &[[T; N]; N],
    alpha_o: &[T; N],
    a_w: &[[T; N]; N],
    k_h: f64,
    at: &mut [[T; N]; N],
    b: &mut [T; N],
) {
    for i in 0..N {
        for j in 0..N {
            at[j][i] = alpha_r[i][j] + a_w[i][j];
        }
        at[i][i] += T::from_lanes(|_| C64::new(1.0 / k_h, 0.0));
        b[i] = -alpha_o[i];
    }
}

/// The transfer row `t = −α_o·G`, `G = (α_R + A_W + I/K_H)⁻¹`, for one observation point
/// (`α_o[j] = α(x_o, x_j)`): rail displacement there per unit irregularity at each wheel,
/// computed by solving `Aᵀtᵀ = −α_o` with `A = α_R + A_W + I/K_H`.
pub fn transfer_row<const N: usize>(
    alpha_r: &[[C64; N]; N],
    alpha_o: &[C64; N],
    a_w: &[[C64; N]; N],
    k_h: f64,
) -> Option<[C64; N]> {
    // t = −α_oᵀ A⁻¹  ⇔  Aᵀ tᵀ = −α_o; A is complex symmetric (reciprocity) but use Aᵀ anyway.
    let (mut at, mut b) = ([[Z; N]; N], [Z; N]);
    transfer_system(alpha_r, alpha_o, a_w, k_h, &mut at, &mut b);
    solve_small(at, b)
}

widest! {
    /// [`transfer_row`] of a lane group (lane `i` holds frequency `i`'s `α_R`, `α_o`, `A_W`):
    /// the bits of [`transfer_row`] lane by lane, `ok[i]` false where it gives `None`; in the
    /// widest vector instructions the CPU has.
    fn transfer_row_lanes(
        alpha_r: &[[CL; 4]; 4],
        alpha_o: &[CL; 4],
        a_w: &[[CL; 4]; 4],
        k_h: f64,
    ) -> ([CL; 4], [bool; W]) {
        let (mut at, mut b) = ([[CL::ZERO; 4]; 4], [CL::ZERO; 4]);
        transfer_system(alpha_r, alpha_o, a_w, k_h, &mut at, &mut b);
        solve_small_lanes_in_place(&mut at, &mut b)
    }
}

/// Lane `i` of a transfer row solved in lanes ([`transfer_row_lanes`]), or `alone()` (the
/// one-frequency solve, for its value or its error) where that lane's solve did not go
/// through.
#[inline(always)]
fn lane_or(
    (t, ok): &([CL; 4], [bool; W]),
    i: usize,
    alone: impl FnOnce() -> Result<[C64; 4]>,
) -> Result<[C64; 4]> {
    if ok[i] {
        Ok(std::array::from_fn(|j| t[j].lane(i)))
    } else {
        alone()
    }
}

/// Rows `r0..r0 + 4`, columns `0..4` of a receptance block in lanes
/// ([`FactoredLanes::receptance_block_in_lanes`]) as a 4×4 lane block.
#[inline(always)]
fn lane_rows4(cols: &[Vec<CL>], r0: usize) -> [[CL; 4]; 4] {
    std::array::from_fn(|r| std::array::from_fn(|c| cols[r0 + r][c]))
}

/// Row `r`, columns `0..4` of a receptance block in lanes.
#[inline(always)]
fn lane_row4(cols: &[Vec<CL>], r: usize) -> [CL; 4] {
    std::array::from_fn(|c| cols[r][c])
}

/// Lane `i` of `(α_R, α_o)` in lanes: one frequency's, for its solve alone.
#[inline(always)]
fn lane_of(ar: &[[CL; 4]; 4], ao: &[CL; 4], i: usize) -> ([[C64; 4]; 4], [C64; 4]) {
    (ar.map(|r| r.map(|z| z.lane(i))), ao.map(|z| z.lane(i)))
}

/// A 4×4 block per lane packed into lanes (lane `i` from `m(i)`).
#[inline(always)]
fn pack44<'a>(m: impl Fn(usize) -> &'a [[C64; 4]; 4]) -> [[CL; 4]; 4] {
    std::array::from_fn(|r| std::array::from_fn(|c| CL::from_fn(|i| m(i)[r][c])))
}

/// A 4-vector per lane packed into lanes (lane `i` from `v(i)`).
#[inline(always)]
fn pack4<'a>(v: impl Fn(usize) -> &'a [C64; 4]) -> [CL; 4] {
    std::array::from_fn(|c| CL::from_fn(|i| v(i)[c]))
}

/// Contact forces `F = (α_R + A_W + I/K_H)⁻¹ r`, N, for a given irregularity vector `r` (m).
pub fn contact_forces<const N: usize>(
    alpha_r: &[[C64; N]; N],
    a_w: &[[C64; N]; N],
    k_h: f64,
    r: &[C64; N],
) -> Option<[C64; N]> {
    solve_small(coupled_matrix(alpha_r, a_w, k_h), *r)
}

/// `H(ω; V) = Σ_j t_j e^{iω(x_j − x_1)/V}`: transfer per unit irregularity at wheel 1.
pub fn speed_transfer(t: &[C64; 4], omega: f64, speed_m_per_s: f64, wheel_x: &[f64; 4]) -> C64 {
    t.iter()
        .zip(wheel_x)
        .map(|(tj, &xj)| *tj * C64::from_polar(1.0, omega * (xj - wheel_x[0]) / speed_m_per_s))
        .sum()
}

/// `Σ_j |t_j|²`: the rail response per unit PSD of the wheels' own roughness (MODEL.md §10,
/// [`crate::physics::spectra::wheel`]): each wheel's roughness is its own, uncorrelated with
/// the others', so the four contributions add in power, without the wheel phases.
pub fn incoherent_gain(t: &[C64; 4]) -> f64 {
    t.iter().map(|z| z.norm_sqr()).sum()
}

/// The vehicle for one load case, with its contact stiffness.
#[derive(Debug, Clone)]
pub struct LoadCoupling {
    pub name: String,
    pub payload_kg: f64,
    pub vehicle: VehicleModel,
    /// Linearised Hertz stiffness `K_H`, N/m.
    pub k_h: f64,
}

impl LoadCoupling {
    pub fn new(model: &Model, load: &LoadCase) -> Self {
        Self {
            name: load.name.clone(),
            payload_kg: load.payload_kg,
            vehicle: VehicleModel::new(&model.vehicle, load.payload_kg),
            k_h: contact_stiffness(&model.contact, &model.vehicle, load.payload_kg),
        }
    }

    /// The transfer row ([`transfer_row`]) of this load for the track receptances `ar`,
    /// `ao` and the wheelset receptance `aw` at `omega`, or a numerical error naming the load.
    pub fn transfer(
        &self,
        ar: &[[C64; 4]; 4],
        ao: &[C64; 4],
        aw: &Mat4,
        omega: f64,
    ) -> Result<[C64; 4]> {
        transfer_row(ar, ao, aw, self.k_h).ok_or_else(|| Error::Numerical {
            what: "wheel–rail coupled solve",
            frequency_hz: omega / (2.0 * std::f64::consts::PI),
            detail: format!("singular coupled matrix for load {}", self.name),
        })
    }

    /// Wheelset receptance at `omega`, or a numerical error naming the case.
    pub fn wheelset_receptance(&self, omega: f64) -> Result<Mat4> {
        self.vehicle
            .wheelset_receptance(omega)
            .ok_or_else(|| Error::Numerical {
                what: "vehicle receptance",
                frequency_hz: omega / (2.0 * std::f64::consts::PI),
                detail: format!("singular vehicle dynamic stiffness for load {}", self.name),
            })
    }
}

/// How the track receptances are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TrackMethod {
    /// Exact dynamic stiffness, block-tridiagonal solve ([`crate::physics::track`]). The default.
    #[default]
    Exact,
    /// The paper's modal superposition with this many sine modes ([`crate::physics::modal`]).
    Modal { modes: usize },
}

/// The coupled vehicle–track system for one vehicle position and a set of observation points:
/// the track plan (wheels are points `0..4`, observation points follow), the wheel positions
/// and the load cases.
#[derive(Debug, Clone)]
pub struct Coupled {
    plan: TrackPlan,
    modal: Option<ModalPlan>,
    /// Wheel positions, m, leading first.
    pub wheel_x: [f64; 4],
    /// Observation points, m.
    pub obs_x: Vec<f64>,
    pub loads: Vec<LoadCoupling>,
}

/// Transfers at one frequency: `t[load][obs]` rows of 4 (one per wheelset).
pub type TransferSet = Vec<Vec<[C64; 4]>>;

impl Coupled {
    /// Build for the model's track with the vehicle centred at `vehicle_x` m, observing at
    /// `obs_x` m, for the given load cases.
    pub fn new(model: &Model, vehicle_x: f64, obs_x: &[f64], loads: &[LoadCase]) -> Result<Self> {
        Self::with_track(&Track::from_model(model), model, vehicle_x, obs_x, loads)
    }

    /// As [`Coupled::new`] with an explicit track (irregular layouts, other lengths).
    pub fn with_track(
        track: &Track,
        model: &Model,
        vehicle_x: f64,
        obs_x: &[f64],
        loads: &[LoadCase],
    ) -> Result<Self> {
        let offs = model.vehicle.wheelset_offsets();
        let wheel_x = offs.map(|d| vehicle_x + d);
        let l = track.length_m;
        if !(wheel_x[3] > 0.0 && wheel_x[0] < l) {
            return Err(InvalidInput::new(
                "vehicle_x",
                format!("every wheelset must stand inside the rail (0, {l}) m"),
                vehicle_x,
            )
            .into());
        }
        for &x in obs_x {
            if !(x > 0.0 && x < l) {
                return Err(InvalidInput::new(
                    "observation_x",
                    format!("must lie inside the rail (0, {l}) m"),
                    x,
                )
                .into());
            }
        }
        let mut points: Vec<f64> = wheel_x.to_vec();
        points.extend_from_slice(obs_x);
        let plan = track.plan(&points)?;
        Ok(Self {
            plan,
            modal: None,
            wheel_x,
            obs_x: obs_x.to_vec(),
            loads: loads.iter().map(|l| LoadCoupling::new(model, l)).collect(),
        })
    }

    /// Switch the track method (the default is [`TrackMethod::Exact`]).
    pub fn with_method(mut self, track: &Track, method: TrackMethod) -> Result<Self> {
        self.modal = match method {
            TrackMethod::Exact => None,
            TrackMethod::Modal { modes } => {
                let mut points: Vec<f64> = self.wheel_x.to_vec();
                points.extend_from_slice(&self.obs_x);
                Some(ModalPlan::new(track, modes, &points)?)
            }
        };
        Ok(self)
    }

    pub fn plan(&self) -> &TrackPlan {
        &self.plan
    }

    /// A reusable workspace (track factorisation buffers).
    pub fn workspace(&self) -> Workspace<'_> {
        let np = 4 + self.obs_x.len();
        Workspace {
            fact: Factored::empty(&self.plan),
            cols: vec![vec![Z; np]; np],
            points: (0..np).collect(),
            fallbacks: 0,
            lanes: FactoredLanes::empty(&self.plan),
            modal: self.modal.as_ref().map(ModalPlan::workspace),
        }
    }

    /// `(α_R, α_o)` from the receptance block among the wheels and observation points
    /// (`m[i][j] = α(x_i, x_j)`, wheels first).
    fn block_receptances(&self, m: &[Vec<C64>]) -> TrackReceptances {
        let ar = std::array::from_fn(|i| std::array::from_fn(|j| m[i][j]));
        let ao = (0..self.obs_x.len())
            .map(|o| std::array::from_fn(|j| m[4 + o][j]))
            .collect();
        (ar, ao)
    }

    /// Track receptances at `omega`: `(α_R, α_o)` with `α_o[o][j] = α(x_o, x_j)`.
    pub fn track_receptances(
        &self,
        ws: &mut Workspace<'_>,
        omega: f64,
    ) -> Result<TrackReceptances> {
        if let Some(mp) = &self.modal {
            let r = mp.receptances_with(ws.modal.get_or_insert_with(|| mp.workspace()), omega)?;
            let ar = std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)]));
            let ao = (0..self.obs_x.len())
                .map(|o| std::array::from_fn(|j| r[(4 + o, j)]))
                .collect();
            return Ok((ar, ao));
        }
        ws.fact.refactor(omega)?;
        if ws.fact.used_dense_fallback() {
            ws.fallbacks += 1;
        }
        // the symmetric block among wheels and observation points, each pair solved once
        ws.fact.receptance_block(&ws.points, &mut ws.cols)?;
        Ok(self.block_receptances(&ws.cols))
    }

    /// Transfer rows `t` for every load and observation point at `omega` rad/s. `a_w`, if
    /// given, holds precomputed wheelset receptances per load (they do not depend on the track).
    pub fn transfers(
        &self,
        ws: &mut Workspace<'_>,
        omega: f64,
        a_w: Option<&[Mat4]>,
    ) -> Result<TransferSet> {
        let rec = self.track_receptances(ws, omega)?;
        self.transfers_from(&rec, omega, a_w)
    }

    /// [`Coupled::transfers`] from the track receptances at `omega`.
    fn transfers_from(
        &self,
        (ar, ao): &TrackReceptances,
        omega: f64,
        a_w: Option<&[Mat4]>,
    ) -> Result<TransferSet> {
        let mut out = Vec::with_capacity(self.loads.len());
        for (li, load) in self.loads.iter().enumerate() {
            let aw = match a_w {
                Some(v) => v[li],
                None => load.wheelset_receptance(omega)?,
            };
            let mut rows = Vec::with_capacity(ao.len());
            for a in ao {
                rows.push(load.transfer(ar, a, &aw, omega)?);
            }
            out.push(rows);
        }
        Ok(out)
    }

    /// The transfer row of one load and observation point at `omega` (one track solve, one
    /// vehicle receptance: for refinements that need a single case off the grid).
    pub fn transfer_one(
        &self,
        ws: &mut Workspace<'_>,
        omega: f64,
        load: usize,
        obs: usize,
    ) -> Result<[C64; 4]> {
        let (ar, ao) = self.track_receptances(ws, omega)?;
        let l = &self.loads[load];
        let aw = l.wheelset_receptance(omega)?;
        l.transfer(&ar, &ao[obs], &aw, omega)
    }

    /// Rail displacement PSD `G_u(f) = |H|²·G_r(f)`, m²/Hz, at observation point `obs` for
    /// load `load` (`G_r` filtered by the model's contact filter at that load's patch), speed `speed_m_per_s`, on the frequency grid `freqs_hz`.
    /// With a wheel roughness `G_w` (MODEL.md §10) `+ Σ_j|t_j|²·G_w(f)`, filtered alike.
    pub fn psd_curve(
        &self,
        model: &Model,
        freqs_hz: &[f64],
        speed_m_per_s: f64,
        load: usize,
        obs: usize,
    ) -> Result<Vec<f64>> {
        let mut ws = self.workspace();
        let mut out = Vec::with_capacity(freqs_hz.len());
        // the load's contact filter (MODEL.md §10; none by default: the bits of `G_r`)
        let input = crate::physics::contact::input_filter(model, self.loads[load].payload_kg);
        self.for_each_transfers(&mut ws, freqs_hz, |f, omega, t| {
            let h = speed_transfer(&t[load][obs], omega, speed_m_per_s, &self.wheel_x);
            let mut g = h.norm_sqr() * input.temporal_psd(&model.irregularity, f, speed_m_per_s);
            if let Some(w) = &model.wheel_roughness {
                g += incoherent_gain(&t[load][obs]) * input.temporal_psd(w, f, speed_m_per_s);
            }
            out.push(finite_or_err(g, f, "rail displacement PSD")?);
            Ok(())
        })?;
        Ok(out)
    }

    /// [`Coupled::transfers`] (wheelset receptances computed) at each frequency of
    /// `freqs_hz` Hz in order, handed to `each(f, ω, transfers)`; the track is solved in lane
    /// groups of [`W`] frequencies ([`FactoredLanes`]: the same bits as one at a time).
    pub fn for_each_transfers(
        &self,
        ws: &mut Workspace<'_>,
        freqs_hz: &[f64],
        mut each: impl FnMut(f64, f64, &TransferSet) -> Result<()>,
    ) -> Result<()> {
        // The track block stays in lanes and every coupled solve is made in lanes (the
        // `psd` curve's one solve per frequency included: with the block in lanes there is
        // nothing to pack but the vehicle receptances).
        let nobs = self.obs_x.len();
        let nl = self.loads.len();
        // per frequency and load: the vehicle receptance, and whether it was found
        let mut aw: Vec<Mat4> = Vec::with_capacity(W * nl);
        let mut found: Vec<bool> = Vec::with_capacity(W * nl);
        // per load and observation point: the lane solve (no lane ok where not made)
        let mut rows: Vec<([CL; 4], [bool; W])> = Vec::new();
        let mut ao: Vec<[CL; 4]> = Vec::with_capacity(nobs);
        lane_groups(freqs_hz, |k, omegas| {
            let ar = self.track_block_lanes(ws, omegas, &mut ao)?;
            let n = omegas.len();
            // a failure is redone, for its error, at its turn below
            aw.clear();
            found.clear();
            for &omega in omegas {
                for l in &self.loads {
                    let a = l.wheelset_receptance(omega);
                    found.push(a.is_ok());
                    aw.push(a.unwrap_or([[Z; 4]; 4]));
                }
            }
            // the coupled solves in lanes per load and observation point, where every lane
            // has its vehicle receptance (a partial group repeats its last frequency)
            rows.clear();
            for (l, load) in self.loads.iter().enumerate() {
                let have = (0..n).all(|i| found[i * nl + l]);
                let a = pack44(|i| &aw[i.min(n - 1) * nl + l]);
                for obs in &ao {
                    rows.push(if have {
                        transfer_row_lanes(&ar, obs, &a, load.k_h)
                    } else {
                        ([CL::ZERO; 4], [false; W])
                    });
                }
            }
            // per frequency in order, as [`Coupled::transfers_from`] computes them
            for (i, (&f, &omega)) in freqs_hz[k..].iter().zip(omegas).enumerate() {
                let mut set: TransferSet = Vec::with_capacity(nl);
                for (l, load) in self.loads.iter().enumerate() {
                    let fallback;
                    let a = if found[i * nl + l] {
                        &aw[i * nl + l]
                    } else {
                        fallback = load.wheelset_receptance(omega)?;
                        &fallback
                    };
                    let mut out = Vec::with_capacity(nobs);
                    for (o, obs) in ao.iter().enumerate() {
                        out.push(lane_or(&rows[l * nobs + o], i, || {
                            let (ar_i, obs_i) = lane_of(&ar, obs, i);
                            load.transfer(&ar_i, &obs_i, a, omega)
                        })?);
                    }
                    set.push(out);
                }
                each(f, omega, &set)?;
            }
            Ok(())
        })
    }

    /// [`Coupled::track_receptances`] at the `1..=W` frequencies `omegas` rad/s in lanes
    /// (lane `i` frequency `i`, the padding lanes repeating the last): `α_R` returned, `α_o`
    /// per observation point into `ao` (replaced). The track is solved as one lane group;
    /// the modal method, one frequency at a time, is packed.
    fn track_block_lanes(
        &self,
        ws: &mut Workspace<'_>,
        omegas: &[f64],
        ao: &mut Vec<[CL; 4]>,
    ) -> Result<[[CL; 4]; 4]> {
        ao.clear();
        let nobs = self.obs_x.len();
        if self.modal.is_some() {
            let recs = omegas
                .iter()
                .map(|&w| self.track_receptances(ws, w))
                .collect::<Result<Vec<_>>>()?;
            let n = recs.len();
            ao.extend((0..nobs).map(|o| pack4(|i| &recs[i.min(n - 1)].1[o])));
            return Ok(pack44(|i| &recs[i.min(n - 1)].0));
        }
        ws.lanes.refactor(omegas)?;
        ws.fallbacks += ws.lanes.dense_fallbacks();
        let cols = ws.lanes.receptance_block_in_lanes(&ws.points)?;
        ao.extend((0..nobs).map(|o| lane_row4(cols, 4 + o)));
        Ok(lane_rows4(cols, 0))
    }
}

/// A NaN or infinity is an error naming what and where, never a written number.
pub fn finite_or_err(x: f64, f_hz: f64, what: &'static str) -> Result<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(Error::Numerical {
            what,
            frequency_hz: f_hz,
            detail: format!("result is {x}"),
        })
    }
}

/// Per-thread buffers for [`Coupled`].
pub struct Workspace<'p> {
    fact: Factored<'p>,
    cols: Vec<Vec<C64>>,
    /// The lane-group factorisation ([`Coupled::for_each_transfers`]) and its blocks.
    lanes: FactoredLanes<'p>,
    /// The planned points `0..4 + observation points` (wheels, then observation points).
    points: Vec<usize>,
    /// Factorisations that fell back to the dense pivoting solver (a negligible block pivot).
    fallbacks: usize,
    /// The modal method's buffers ([`TrackMethod::Modal`]), reused across frequencies.
    modal: Option<ModalWorkspace>,
}

impl Workspace<'_> {
    /// How many factorisations of this workspace fell back to the dense pivoting solver
    /// (one frequency at a time and in lane groups, each frequency counted once).
    pub fn dense_fallbacks(&self) -> usize {
        self.fallbacks
    }

    /// Whether the last one-frequency factorisation ([`Coupled::track_receptances`],
    /// [`Coupled::transfers`], [`Coupled::transfer_one`]) fell back to the dense pivoting
    /// solver; lane groups ([`Coupled::for_each_transfers`]) count in
    /// [`Workspace::dense_fallbacks`].
    pub fn used_dense_fallback(&self) -> bool {
        self.fact.used_dense_fallback()
    }
}

/// The coupled vehicle–track system for several car positions on one track, each with its own
/// observation point (the position envelope, MODEL.md §5): **one** track plan holds
/// every position's four wheels and observation point (position `p` owns points `5p..5p+5`:
/// wheels leading first, then the observation point), so one factorisation per frequency
/// serves every position. The receptances among a position's points come from that one
/// factorisation exactly ([`crate::physics::track`]: sleeper-node solution plus each span's
/// own dynamic stiffness), so they equal those of a plan holding that position alone up to
/// round-off (`tests/track/positions.rs`).
#[derive(Debug, Clone)]
pub struct MultiCoupled {
    plan: TrackPlan,
    /// Wheel positions per car position, m, leading first.
    pub wheel_x: Vec<[f64; 4]>,
    /// Observation point per car position, m.
    pub obs_x: Vec<f64>,
    pub loads: Vec<LoadCoupling>,
}

impl MultiCoupled {
    /// Build for `track` with the car centred at `vehicle_x[p]` m and observing at `obs_x[p]`
    /// m for each position `p` (equal lengths, at least one), for the given load cases.
    pub fn with_track(
        track: &Track,
        model: &Model,
        vehicle_x: &[f64],
        obs_x: &[f64],
        loads: &[LoadCase],
    ) -> Result<Self> {
        if vehicle_x.is_empty() || vehicle_x.len() != obs_x.len() {
            return Err(InvalidInput::new(
                "vehicle_x",
                format!(
                    "must give one car position per observation point ({}), at least one",
                    obs_x.len()
                ),
                vehicle_x.len(),
            )
            .into());
        }
        let offs = model.vehicle.wheelset_offsets();
        let l = track.length_m;
        let mut points = Vec::with_capacity(5 * obs_x.len());
        let mut wheels = Vec::with_capacity(obs_x.len());
        for (&xv, &xo) in vehicle_x.iter().zip(obs_x) {
            let wheel_x = offs.map(|d| xv + d);
            if !(wheel_x[3] > 0.0 && wheel_x[0] < l) {
                return Err(InvalidInput::new(
                    "vehicle_x",
                    format!("every wheelset must stand inside the rail (0, {l}) m"),
                    xv,
                )
                .into());
            }
            if !(xo > 0.0 && xo < l) {
                return Err(InvalidInput::new(
                    "observation_x",
                    format!("must lie inside the rail (0, {l}) m"),
                    xo,
                )
                .into());
            }
            points.extend_from_slice(&wheel_x);
            points.push(xo);
            wheels.push(wheel_x);
        }
        let plan = track.plan(&points)?;
        Ok(Self {
            plan,
            wheel_x: wheels,
            obs_x: obs_x.to_vec(),
            loads: loads.iter().map(|l| LoadCoupling::new(model, l)).collect(),
        })
    }

    pub fn plan(&self) -> &TrackPlan {
        &self.plan
    }

    /// Number of car positions.
    pub fn positions(&self) -> usize {
        self.obs_x.len()
    }

    /// A reusable workspace (one track factorisation's buffers for every position).
    pub fn workspace(&self) -> MultiWorkspace<'_> {
        MultiWorkspace {
            fact: Factored::empty(&self.plan),
            cols: vec![vec![Z; 5]; 5],
            fallbacks: 0,
            lanes: FactoredLanes::empty(&self.plan),
        }
    }

    /// Factorise the track at `omega` rad/s (once for every position).
    pub fn factor(&self, ws: &mut MultiWorkspace<'_>, omega: f64) -> Result<()> {
        ws.fact.refactor(omega)?;
        if ws.fact.used_dense_fallback() {
            ws.fallbacks += 1;
        }
        Ok(())
    }

    /// From the current factorisation ([`MultiCoupled::factor`]): the track receptances of
    /// position `p`, `(α_R, α_o)` with `α_R[i][j] = α(x_i, x_j)` among its wheels and
    /// `α_o[j] = α(x_o, x_j)`.
    pub fn position_receptances(
        &self,
        ws: &mut MultiWorkspace<'_>,
        p: usize,
    ) -> Result<([[C64; 4]; 4], [C64; 4])> {
        let b = 5 * p;
        ws.fact
            .receptance_block(&[b, b + 1, b + 2, b + 3, b + 4], &mut ws.cols)?;
        Ok(position_block(&ws.cols))
    }

    /// The transfer row of position `p` and every load from the current factorisation,
    /// appended to `out` (load order). `a_w[l]`: the wheelset receptance of load `l` at
    /// `omega` (it does not depend on the track).
    pub fn position_transfers(
        &self,
        ws: &mut MultiWorkspace<'_>,
        omega: f64,
        p: usize,
        a_w: &[Mat4],
        out: &mut Vec<[C64; 4]>,
    ) -> Result<()> {
        let (ar, ao) = self.position_receptances(ws, p)?;
        for (load, aw) in self.loads.iter().zip(a_w) {
            out.push(load.transfer(&ar, &ao, aw, omega)?);
        }
        Ok(())
    }

    /// Factorise the track at up to [`W`] frequencies `omegas` rad/s at once (once for every
    /// position): [`MultiCoupled::factor`] at each, in lanes ([`FactoredLanes`]), with the
    /// same bits.
    pub fn factor_lanes(&self, ws: &mut MultiWorkspace<'_>, omegas: &[f64]) -> Result<()> {
        ws.lanes.refactor(omegas)?;
        ws.fallbacks += ws.lanes.dense_fallbacks();
        Ok(())
    }

    /// [`MultiCoupled::position_transfers`] at every frequency of the current lane group
    /// ([`MultiCoupled::factor_lanes`]), in its order: `a_w[i][l]` is the wheelset receptance
    /// of load `l` at the group's `i`-th frequency.
    pub fn position_transfers_lanes(
        &self,
        ws: &mut MultiWorkspace<'_>,
        p: usize,
        a_w: &[Vec<Mat4>],
        out: &mut Vec<[C64; 4]>,
    ) -> Result<()> {
        let b = 5 * p;
        // the block stays in lanes (a partial group repeats its last frequency)
        let cols = ws
            .lanes
            .receptance_block_in_lanes(&[b, b + 1, b + 2, b + 3, b + 4])?;
        let (ar, ao) = (lane_rows4(cols, 0), lane_row4(cols, 4));
        // the coupled solves in lanes; a lane whose solve does not go through is solved
        // alone, for its value or its error
        let n = ws.lanes.len();
        let rows: Vec<([CL; 4], [bool; W])> = (0..self.loads.len())
            .map(|l| {
                let aw = pack44(|i| &a_w[i.min(n - 1)][l]);
                transfer_row_lanes(&ar, &ao, &aw, self.loads[l].k_h)
            })
            .collect();
        for (i, aw_i) in a_w[..n].iter().enumerate() {
            for ((load, aw), row) in self.loads.iter().zip(aw_i).zip(&rows) {
                out.push(lane_or(row, i, || {
                    let (ar_i, ao_i) = lane_of(&ar, &ao, i);
                    load.transfer(&ar_i, &ao_i, aw, ws.lanes.omega(i))
                })?);
            }
        }
        Ok(())
    }

    /// The transfer row of position `p` and load `load` at `omega` (a fresh factorisation
    /// there, one vehicle receptance: for refinements off the grid).
    pub fn transfer_one(
        &self,
        ws: &mut MultiWorkspace<'_>,
        omega: f64,
        p: usize,
        load: usize,
    ) -> Result<[C64; 4]> {
        self.factor(ws, omega)?;
        let (ar, ao) = self.position_receptances(ws, p)?;
        let l = &self.loads[load];
        let aw = l.wheelset_receptance(omega)?;
        l.transfer(&ar, &ao, &aw, omega)
    }
}

/// `(α_R, α_o)` of one car position from its 5×5 receptance block (wheels, then the
/// observation point).
fn position_block(m: &[Vec<C64>]) -> ([[C64; 4]; 4], [C64; 4]) {
    let ar = std::array::from_fn(|i| std::array::from_fn(|j| m[i][j]));
    let ao = std::array::from_fn(|j| m[4][j]);
    (ar, ao)
}

/// Per-thread buffers for [`MultiCoupled`].
pub struct MultiWorkspace<'p> {
    fact: Factored<'p>,
    cols: Vec<Vec<C64>>,
    fallbacks: usize,
    /// The lane-group factorisation ([`MultiCoupled::factor_lanes`]) and its blocks.
    lanes: FactoredLanes<'p>,
}

impl MultiWorkspace<'_> {
    /// How many factorisations of this workspace fell back to the dense pivoting solver.
    pub fn dense_fallbacks(&self) -> usize {
        self.fallbacks
    }
}

/// The dense-fallback count of a solver workspace, for a cache of its solves: a reused
/// factorisation that fell back is counted again (`design::objective::TrackCache`), so the
/// count reads as if it had been repeated.
pub(crate) trait Fallbacks {
    fn dense_fallbacks(&self) -> usize;
    fn count_dense_fallback(&mut self);
}

impl Fallbacks for Workspace<'_> {
    fn dense_fallbacks(&self) -> usize {
        self.fallbacks
    }
    fn count_dense_fallback(&mut self) {
        self.fallbacks += 1;
    }
}

impl Fallbacks for MultiWorkspace<'_> {
    fn dense_fallbacks(&self) -> usize {
        self.fallbacks
    }
    fn count_dense_fallback(&mut self) {
        self.fallbacks += 1;
    }
}
