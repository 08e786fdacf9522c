//! The integrated system of the time-domain model: the contact law, the vehicle's lumped
//! bodies, the rail modes and sleeper masses, the moving points and the irregularity, and
//! Zhai's explicit step over all of them; the time histories one realisation records.

use nalgebra::{DMatrix, DVector, SMatrix, SVector};

use crate::error::{Error, Result};
use crate::numerics::vector::{axpy_rows, dot, dots};
use crate::physics::timedomain::config::DIVERGED_M;
use crate::physics::timedomain::integrate;
use crate::physics::timedomain::irregularity::{Profile, Stencil};
use crate::physics::timedomain::rail::{shapes_many, ModalRail};
use crate::physics::timedomain::seat::{above, SeatMax};
use crate::physics::vehicle::{Mat10, VehicleModel, NDOF, W0};
use crate::G_ACCEL;

/// The contact law with its constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactModel {
    /// `F = (δ/G)^{3/2}`, `G` m/N^{2/3}.
    Hertz { g: f64 },
    /// `F = P + K_H(δ − δ₀)`.
    Linear { p: f64, k_h: f64, delta0: f64 },
}

impl ContactModel {
    /// Contact force, N (upward on the wheel), for compression `δ` m.
    #[inline(always)]
    pub fn force(&self, delta: f64) -> f64 {
        match *self {
            ContactModel::Hertz { g } => {
                if delta > 0.0 {
                    let u = delta / g;
                    u * u.sqrt()
                } else {
                    0.0
                }
            }
            ContactModel::Linear { p, k_h, delta0 } => p + k_h * (delta - delta0),
        }
    }

    /// Stored energy `∫F dδ`, J.
    pub fn energy(&self, delta: f64) -> f64 {
        match *self {
            ContactModel::Hertz { .. } => {
                if delta > 0.0 {
                    0.4 * delta * self.force(delta)
                } else {
                    0.0
                }
            }
            ContactModel::Linear { p, k_h, delta0 } => {
                let d = delta - delta0;
                p * d + 0.5 * k_h * d * d
            }
        }
    }
}

/// The largest of `v` (`−∞` when empty), as the record keeps it.
#[inline(always)]
fn largest(v: &[f64]) -> f64 {
    v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
}

/// The half vehicle's lumped bodies (diagonal mass).
#[derive(Debug, Clone)]
pub(super) struct Bodies {
    m: [f64; NDOF],
    c: Mat10,
    k: Mat10,
    gravity: [f64; NDOF],
}

impl Bodies {
    pub(super) fn new(vm: &VehicleModel) -> Self {
        let m: [f64; NDOF] = std::array::from_fn(|i| vm.m[(i, i)]);
        let gravity = std::array::from_fn(|i| {
            if i == 1 || i == 3 || i == 5 {
                0.0
            } else {
                -m[i] * G_ACCEL
            }
        });
        Self {
            m,
            c: vm.c,
            k: vm.k,
            gravity,
        }
    }
}

/// What rides on the rail.
#[derive(Debug, Clone)]
pub(super) enum Loading {
    Vehicle {
        bodies: Box<Bodies>,
        contact: ContactModel,
        /// Static wheel load `P`, N.
        p: f64,
        /// Compression at the static load, m.
        delta0: f64,
    },
    /// Constant upward point forces, N.
    Forces(Vec<f64>),
}

/// Time histories of one realisation, one value per step from `t = 0`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Histories {
    /// Time step, s.
    pub dt: f64,
    /// Rail displacement at the observation point, m (up positive).
    pub rail: Vec<f64>,
    /// Contact force per wheel, N (or the constant force of [`crate::physics::timedomain::moving_forces`]).
    pub contact: Vec<Vec<f64>>,
    /// Wheelset displacement per wheel, m (0 for [`crate::physics::timedomain::moving_forces`]).
    pub wheel: Vec<Vec<f64>>,
    /// Rail displacement under each wheel or force, m.
    pub under: Vec<Vec<f64>>,
    /// Steps with no contact (`F ≤ 0`) per wheel.
    pub loss_steps: Vec<usize>,
    /// Total mechanical energy, J, if recorded.
    pub energy: Vec<f64>,
    /// Kinetic energy, J, if recorded.
    pub kinetic: Vec<f64>,
    /// The largest rail seat load over the sleepers at each step, N (the upward force of the
    /// pads on the rail, static load included; empty without supports). `−∞` at the steps
    /// before the first one asked for (a plan's lead-in, which no analysis reads). A plan's
    /// realisations ([`crate::physics::timedomain::Plan::simulate`]) record the largest of
    /// the record so far instead: the same largest value, for less work.
    pub seat: Vec<f64>,
}

/// The integrated system: rail modes, sleepers, bodies, moving points.
pub(super) struct System<'a> {
    rail: &'a ModalRail,
    grav_q: Vec<f64>,
    sleeper_weight: f64,
    loading: Loading,
    x0: Vec<f64>,
    point_speed: f64,
    profile_speed: f64,
    profile: Profile,
    /// Each wheel's own roughness (MODEL.md §10), by distance rolled `V·t`; empty without.
    wheel_profiles: Vec<Profile>,
    obs0: f64,
    obs_speed: f64,
    q: Vec<f64>,
    qd: Vec<f64>,
    qa: Vec<f64>,
    qa_prev: Vec<f64>,
    zs: Vec<f64>,
    zsd: Vec<f64>,
    zsa: Vec<f64>,
    zsa_prev: Vec<f64>,
    z: [f64; NDOF],
    zd: [f64; NDOF],
    za: [f64; NDOF],
    za_prev: [f64; NDOF],
    tmp: Vec<f64>,
    scratch: Vec<f64>,
    g: Vec<f64>,
    /// The first step whose rail seat loads are recorded ([`System::record_seat_from`]).
    seat_from: usize,
    /// Whether this step's seat loads are needed: on the regular layout with pads on rigid
    /// ground they are computed only for the record.
    seat_now: bool,
    /// The largest seat load of this step (when `seat_now`), N; with `seat_running`, the
    /// largest of the record so far.
    seat_value: f64,
    /// Record the running largest seat load instead of each step's
    /// ([`System::record_seat_running_max`]).
    seat_running: bool,
    /// The pruned evaluation of the largest seat load on the regular layout with pads on
    /// rigid ground ([`SeatMax`]).
    seat_max: SeatMax,
    /// Evaluate every seat load at every step instead (the reference of the pruned one).
    #[cfg(test)]
    seat_full: bool,
    /// Base-row coordinates of the pad extensions and their forces (regular layout).
    y: Vec<f64>,
    fb: Vec<f64>,
    /// Rail displacement at the points, then at the observation point (`Φ · q`, `Φ` the
    /// mode shapes of [`Placed`]).
    dotv: Vec<f64>,
    force: Vec<f64>,
    /// The contact forces as coefficients of the points' mode shapes in `qa`: `−f`, the
    /// sign of their action on the rail (downward).
    on_modes: Vec<f64>,
    w_at: Vec<f64>,
    delta: Vec<f64>,
}

impl<'a> System<'a> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        rail: &'a ModalRail,
        loading: Loading,
        x0: Vec<f64>,
        point_speed: f64,
        profile_speed: f64,
        profile: Profile,
        obs: (f64, f64),
        self_weight: bool,
    ) -> Self {
        let m = rail.modes;
        let ns = if rail.has_layer() {
            rail.sleeper_count()
        } else {
            0
        };
        let np = x0.len();
        let sleeper_weight = match rail.support.and_then(|s| s.layer) {
            Some(l) if self_weight => l.mass_kg * G_ACCEL,
            _ => 0.0,
        };
        let grav_q = if self_weight {
            rail.self_weight_modal_force()
        } else {
            vec![0.0; m]
        };
        Self {
            rail,
            grav_q,
            sleeper_weight,
            loading,
            x0,
            point_speed,
            profile_speed,
            profile,
            wheel_profiles: Vec::new(),
            obs0: obs.0,
            obs_speed: obs.1,
            q: vec![0.0; m],
            qd: vec![0.0; m],
            qa: vec![0.0; m],
            qa_prev: vec![0.0; m],
            zs: vec![0.0; ns],
            zsd: vec![0.0; ns],
            zsa: vec![0.0; ns],
            zsa_prev: vec![0.0; ns],
            z: [0.0; NDOF],
            zd: [0.0; NDOF],
            za: [0.0; NDOF],
            za_prev: [0.0; NDOF],
            tmp: vec![0.0; m],
            scratch: Vec::with_capacity(m),
            g: vec![0.0; rail.sleeper_count()],
            seat_from: 0,
            seat_now: true,
            seat_value: f64::NEG_INFINITY,
            seat_running: false,
            seat_max: SeatMax::new(rail),
            #[cfg(test)]
            seat_full: false,
            y: vec![0.0; rail.base_rows()],
            fb: vec![0.0; rail.base_rows()],
            dotv: vec![0.0; np + 1],
            force: vec![0.0; np],
            on_modes: vec![0.0; np],
            w_at: vec![0.0; np],
            delta: vec![0.0; np],
        }
    }

    /// With wheel `j`'s own roughness `wheel_profiles[j]` (MODEL.md §10): it moves with the
    /// wheel, read at the distance rolled `V·t` and added to the rail's irregularity under it.
    pub(super) fn with_wheel_profiles(mut self, wheel_profiles: Vec<Profile>) -> Self {
        self.wheel_profiles = wheel_profiles;
        self
    }

    /// Record the rail seat loads from step `n` on (`−∞` before it); the default is 0.
    pub(super) fn record_seat_from(&mut self, n: usize) {
        self.seat_from = n;
    }

    /// Record at each step the largest rail seat load of the record so far (from
    /// [`System::record_seat_from`]'s step) instead of each step's own: the record's
    /// largest value is the same bits, and on the regular layout with pads on rigid ground
    /// a step whose loads cannot exceed it evaluates none ([`SeatMax::largest_above`]).
    pub(super) fn record_seat_running_max(&mut self) {
        self.seat_running = true;
    }

    /// What a step's largest seat load must exceed to be recorded: the record's largest so
    /// far with [`System::record_seat_running_max`], else nothing.
    #[inline(always)]
    fn seat_floor(&self) -> f64 {
        if self.seat_running {
            self.seat_value
        } else {
            f64::NEG_INFINITY
        }
    }

    pub(super) fn point_x(&self, j: usize, t: f64) -> f64 {
        self.x0[j] + self.point_speed * t
    }

    /// Static equilibrium at `t = 0` under gravity and the static wheel loads (or the
    /// constant forces): rail `(Λ + k_eff S Sᵀ) q = f`, sleepers, then the wheelsets at the
    /// static compression and the bodies from `K_bb z_b = f_b − K_bw z_w`.
    pub(super) fn set_static(&mut self) -> Result<()> {
        let rail = self.rail;
        let m = rail.modes;
        let mut a = DMatrix::<f64>::zeros(m, m);
        for k in 0..m {
            a[(k, k)] = rail.omega2[k];
        }
        let mut rhs = DVector::from_vec(self.grav_q.clone());
        if let Some(sup) = rail.support {
            let k_eff = sup.static_stiffness();
            let carried = match sup.layer {
                Some(l) => {
                    sup.pad_stiffness_n_per_m * self.sleeper_weight
                        / (sup.pad_stiffness_n_per_m + l.stiffness_n_per_m)
                }
                None => 0.0,
            };
            let mut row = vec![0.0; m];
            for i in 0..rail.sleeper_count() {
                for (k, r) in row.iter_mut().enumerate() {
                    *r = rail.shape_at_sleeper(i, k);
                }
                for l in 0..m {
                    let fl = k_eff * row[l];
                    for k in l..m {
                        a[(k, l)] += fl * row[k];
                    }
                    rhs[l] -= carried * row[l];
                }
            }
        }
        let loads: Vec<f64> = match &self.loading {
            Loading::Vehicle { p, .. } => vec![-p; self.x0.len()],
            Loading::Forces(f) => f.clone(),
        };
        let mut phi = vec![0.0; m];
        for (j, f) in loads.iter().enumerate() {
            rail.shapes_at(self.point_x(j, 0.0), &mut phi);
            for k in 0..m {
                rhs[k] += f * phi[k];
            }
        }
        let chol = a.cholesky().ok_or_else(|| Error::Numerical {
            what: "time-domain static solve",
            frequency_hz: 0.0,
            detail: "rail stiffness matrix not positive definite".into(),
        })?;
        let q = chol.solve(&rhs);
        self.q.copy_from_slice(q.as_slice());
        if let Some(sup) = rail.support {
            if let Some(l) = sup.layer {
                let mut w = vec![0.0; rail.sleeper_count()];
                rail.add_at_sleepers(&self.q, &mut w, &mut Vec::new());
                let kp = sup.pad_stiffness_n_per_m;
                for (zs, wi) in self.zs.iter_mut().zip(&w) {
                    *zs = (kp * wi - self.sleeper_weight) / (kp + l.stiffness_n_per_m);
                }
            }
        }
        if let Loading::Vehicle { bodies, delta0, .. } = &self.loading {
            for j in 0..self.x0.len() {
                rail.shapes_at(self.point_x(j, 0.0), &mut phi);
                let w: f64 = phi.iter().zip(&self.q).map(|(a, b)| a * b).sum();
                let mut r = self.profile.at(self.x0[j]);
                if let Some(w) = self.wheel_profiles.get(j) {
                    r += w.at(0.0);
                }
                self.z[W0 + j] = w + r - delta0;
            }
            let kbb: SMatrix<f64, 6, 6> = bodies.k.fixed_view::<6, 6>(0, 0).into_owned();
            let kbw: SMatrix<f64, 6, 4> = bodies.k.fixed_view::<6, 4>(0, W0).into_owned();
            let zw = SVector::<f64, 4>::from_fn(|j, _| self.z[W0 + j]);
            let fb = SVector::<f64, 6>::from_fn(|i, _| bodies.gravity[i]) - kbw * zw;
            let zb = kbb.lu().solve(&fb).ok_or_else(|| Error::Numerical {
                what: "time-domain static solve",
                frequency_hz: 0.0,
                detail: "singular vehicle body stiffness".into(),
            })?;
            for i in 0..6 {
                self.z[i] = zb[i];
            }
        }
        Ok(())
    }

    /// Accelerations from the current displacements and velocities at the time the moving
    /// points were placed in `at` ([`Placed::place`] of a system that moves alike,
    /// [`System::moves_alike`]).
    #[inline(always)]
    pub(super) fn accelerate(&mut self, at: &Placed) {
        let rail = self.rail;
        let m = rail.modes;
        for ((a, &g), (&w2, &q)) in self
            .qa
            .iter_mut()
            .zip(&self.grav_q)
            .zip(rail.omega2.iter().zip(&self.q))
        {
            *a = g - w2 * q;
        }
        self.support_forces();
        let np = self.x0.len();
        let phi = &at.phi;
        // the points and the observation point in one pass
        dots(phi, m, &self.q, &mut self.dotv);
        self.w_at.copy_from_slice(&self.dotv[..np]);
        match &self.loading {
            Loading::Forces(f) => {
                self.force[..f.len()].copy_from_slice(f);
                axpy_rows(f, &phi[..f.len() * m], m, &mut self.qa);
            }
            Loading::Vehicle {
                bodies, contact, ..
            } => {
                let mut fv = bodies.gravity;
                for j in 0..np {
                    let mut r = self.profile.at_stencil(&at.rail[j]);
                    if let Some(w) = self.wheel_profiles.get(j) {
                        r += w.at_stencil(&at.wheel[j]);
                    }
                    let d = r + self.w_at[j] - self.z[W0 + j];
                    let f = contact.force(d);
                    self.delta[j] = d;
                    self.force[j] = f;
                    fv[W0 + j] += f;
                    self.on_modes[j] = -f;
                }
                // the modes after the contact forces, as one axpy per point in turn would
                axpy_rows(&self.on_modes, &phi[..np * m], m, &mut self.qa);
                // `f_i − Σ_l (c_il·ż_l + k_il·z_l)`, l in turn, for every body DOF at once: a
                // pass per column of the (column-major) matrices, vectorised over the rows,
                // each row's terms in the order of a row-by-row sum (the same bits)
                let (c, k) = (bodies.c.as_slice(), bodies.k.as_slice());
                for l in 0..NDOF {
                    let (cl, kl) = (&c[l * NDOF..][..NDOF], &k[l * NDOF..][..NDOF]);
                    let (zdl, zl) = (self.zd[l], self.z[l]);
                    for ((f, &cil), &kil) in fv.iter_mut().zip(cl).zip(kl) {
                        *f -= cil * zdl + kil * zl;
                    }
                }
                for ((a, &f), &mi) in self.za.iter_mut().zip(&fv).zip(&bodies.m) {
                    *a = f / mi;
                }
            }
        }
    }

    /// Whether `other` moves as this system does: the same rail, the same points at the
    /// same speeds, the same observation point, the same kind of loading and profiles on the
    /// same grids, so that one [`Placed`] serves both.
    fn moves_alike(&self, other: &System<'_>) -> bool {
        let bits = |a: &[f64], b: &[f64]| {
            a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
        };
        let vehicle = |s: &System<'_>| matches!(s.loading, Loading::Vehicle { .. });
        std::ptr::eq(self.rail, other.rail)
            && bits(&self.x0, &other.x0)
            && bits(
                &[
                    self.point_speed,
                    self.profile_speed,
                    self.obs0,
                    self.obs_speed,
                ],
                &[
                    other.point_speed,
                    other.profile_speed,
                    other.obs0,
                    other.obs_speed,
                ],
            )
            && vehicle(self) == vehicle(other)
            && self.profile.same_grid(&other.profile)
            && self.wheel_profiles.len() == other.wheel_profiles.len()
            && self
                .wheel_profiles
                .iter()
                .zip(&other.wheel_profiles)
                .all(|(a, b)| a.same_grid(b))
    }

    /// The support forces on the modes (and the sleeper accelerations), added to `qa`;
    /// `seat_value` holds the step's largest seat load after it when `seat_now` (the
    /// record's largest so far with [`System::record_seat_running_max`]). On the
    /// regular layout with pads on rigid ground, in the base rows, where `Φ_sᵀΦ_s` is diagonal
    /// ([`ModalRail::diagonal`]): `O(M)` for the modes, and the largest seat load by
    /// [`SeatMax`] (the full `N²/2` product every few steps, a few sleeper pairs between);
    /// elsewhere `g` holds every pad's upward force on the rail after it.
    #[inline(always)]
    fn support_forces(&mut self) {
        let rail = self.rail;
        let Some(sup) = rail.support else {
            return;
        };
        let (kp, cp) = (sup.pad_stiffness_n_per_m, sup.pad_damping_n_s_per_m);
        if let (None, Some(d)) = (sup.layer, rail.diagonal()) {
            rail.fold_combination(kp, &self.q, cp, &self.qd, &mut self.y);
            if self.seat_now {
                #[cfg(test)]
                if self.seat_full {
                    rail.rows_at_sleepers(&self.y, &mut self.g, &mut self.scratch);
                    for g in self.g.iter_mut() {
                        *g = -*g;
                    }
                    self.seat_value = above(largest(&self.g), self.seat_floor());
                    return self.unfold_support(d);
                }
                let floor = self.seat_floor();
                self.seat_value = self.seat_max.largest_above(rail, &self.y, floor);
            }
            self.unfold_support(d);
            return;
        }
        for ((t, &q), &qd) in self.tmp.iter_mut().zip(&self.q).zip(&self.qd) {
            *t = kp * q + cp * qd;
        }
        self.g.fill(0.0);
        rail.add_at_sleepers(&self.tmp, &mut self.g, &mut self.scratch);
        if let Some(l) = sup.layer {
            for i in 0..self.g.len() {
                let p = self.g[i] - kp * self.zs[i] - cp * self.zsd[i];
                self.zsa[i] = (p
                    - l.stiffness_n_per_m * self.zs[i]
                    - l.damping_n_s_per_m * self.zsd[i]
                    - self.sleeper_weight)
                    / l.mass_kg;
                self.g[i] = -p;
            }
        } else {
            for g in self.g.iter_mut() {
                *g = -*g;
            }
        }
        if self.seat_now {
            self.seat_value = above(largest(&self.g), self.seat_floor());
        }
        rail.add_modal_forces(&self.g, &mut self.qa, &mut self.scratch);
    }

    /// The pads' forces on the modes from the base-row coordinates `y` (regular layout, pads
    /// on rigid ground, `d` = [`ModalRail::diagonal`]), added to `qa`.
    #[inline(always)]
    fn unfold_support(&mut self, d: &[f64]) {
        for ((f, &y), &db) in self.fb.iter_mut().zip(&self.y).zip(d) {
            *f = -(db * y);
        }
        self.rail.unfold_add(&self.fb, &mut self.qa);
    }

    /// The rail displacement at the observation point, m, at the time of the last
    /// [`System::accelerate`].
    #[inline(always)]
    pub(super) fn observe(&self) -> f64 {
        self.dotv[self.x0.len()]
    }

    #[inline(always)]
    pub(super) fn step(&mut self, dt: f64, first: bool) {
        integrate::predict(
            &mut self.q,
            &mut self.qd,
            &self.qa,
            &self.qa_prev,
            dt,
            first,
        );
        integrate::predict(
            &mut self.zs,
            &mut self.zsd,
            &self.zsa,
            &self.zsa_prev,
            dt,
            first,
        );
        integrate::predict(
            &mut self.z,
            &mut self.zd,
            &self.za,
            &self.za_prev,
            dt,
            first,
        );
        std::mem::swap(&mut self.qa, &mut self.qa_prev);
        std::mem::swap(&mut self.zsa, &mut self.zsa_prev);
        std::mem::swap(&mut self.za, &mut self.za_prev);
    }

    /// Total mechanical energy and kinetic energy, J (after [`System::accelerate`] at the
    /// same state).
    pub(super) fn energy(&self) -> (f64, f64) {
        let rail = self.rail;
        let mut e = 0.0;
        let mut kin = 0.0;
        for k in 0..rail.modes {
            kin += 0.5 * self.qd[k] * self.qd[k];
            e += 0.5 * rail.omega2[k] * self.q[k] * self.q[k] - self.grav_q[k] * self.q[k];
        }
        if let Some(sup) = rail.support {
            let mut w = vec![0.0; rail.sleeper_count()];
            rail.add_at_sleepers(&self.q, &mut w, &mut Vec::new());
            let kp = sup.pad_stiffness_n_per_m;
            for (i, wi) in w.iter().enumerate() {
                let zs = self.zs.get(i).copied().unwrap_or(0.0);
                e += 0.5 * kp * (wi - zs) * (wi - zs);
            }
            if let Some(l) = sup.layer {
                for i in 0..self.zs.len() {
                    kin += 0.5 * l.mass_kg * self.zsd[i] * self.zsd[i];
                    e += 0.5 * l.stiffness_n_per_m * self.zs[i] * self.zs[i]
                        + self.sleeper_weight * self.zs[i];
                }
            }
        }
        match &self.loading {
            Loading::Forces(f) => {
                for (j, fj) in f.iter().enumerate() {
                    e -= fj * self.w_at[j];
                }
            }
            Loading::Vehicle {
                bodies, contact, ..
            } => {
                for i in 0..NDOF {
                    kin += 0.5 * bodies.m[i] * self.zd[i] * self.zd[i];
                    e -= bodies.gravity[i] * self.z[i];
                    for l in 0..NDOF {
                        e += 0.5 * self.z[i] * bodies.k[(i, l)] * self.z[l];
                    }
                }
                for d in &self.delta {
                    e += contact.energy(*d);
                }
            }
        }
        (e + kin, kin)
    }

    /// The guard that is never skipped: every state must be finite and bounded. A rail
    /// modal amplitude of norm `‖q‖·√(2/(mL))` above [`DIVERGED_M`], a sleeper or vehicle
    /// displacement (or pitch, rad) above it, or any non-finite value is a numerical failure
    /// naming the step: the integration has left the stability region (the step map grows), and
    /// no PSD of it is printed.
    #[inline(always)]
    pub(super) fn check_bounded(&self, u: f64, n: usize, dt: f64) -> Result<()> {
        let sq = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
        // four partial sums (vectorised): a bound, not an output
        let rail = dot(&self.q, &self.q).sqrt() * self.rail.shape_scale();
        let others = sq(&self.zs).max(sq(&self.z)).sqrt();
        let forces = sq(&self.force);
        let worst = rail.max(others).max(u.abs());
        if worst.is_finite() && forces.is_finite() && worst <= DIVERGED_M {
            return Ok(());
        }
        Err(Error::Numerical {
            what: "time-domain integration",
            frequency_hz: 0.0,
            detail: format!(
                "the state grew without bound at step {n} (t = {:.6} s) with the time step \
                 --dt {dt:.4e} s (a displacement of {worst:.3e} m, more than {DIVERGED_M} m): \
                 the step map is unstable for this system; use a smaller --dt",
                n as f64 * dt
            ),
        })
    }

    /// Integrate `steps` steps of `dt` from the current state, recording every step
    /// ([`run_steps`], in the widest vector instructions the CPU has).
    pub(super) fn run(&mut self, dt: f64, steps: usize, record_energy: bool) -> Result<Histories> {
        let mut h = run_steps(std::slice::from_mut(self), dt, steps, record_energy)?;
        Ok(h.pop().unwrap_or_default())
    }

    /// [`System::run`] of every system, in order: systems that all move alike
    /// ([`System::moves_alike`], a plan's realisations) run in one step loop that places
    /// the points once per step for all of them; each system's histories have the bits of
    /// its own [`System::run`].
    pub(super) fn run_batch(
        systems: &mut [System<'_>],
        dt: f64,
        steps: usize,
        record_energy: bool,
    ) -> Result<Vec<Histories>> {
        let alike = match systems.split_first() {
            Some((lead, rest)) => rest.iter().all(|s| lead.moves_alike(s)),
            None => true,
        };
        if alike {
            return run_steps(systems, dt, steps, record_energy);
        }
        systems
            .iter_mut()
            .map(|s| s.run(dt, steps, record_energy))
            .collect()
    }
}

/// The moving points placed on the rail and on the profiles' grid at one time: what the
/// systems of one step loop share ([`System::run_batch`]).
pub(super) struct Placed {
    thetas: Vec<f64>,
    /// Mode shapes at the moving points, `M` a row: the points, then the observation point.
    phi: Vec<f64>,
    /// The rail profile's stencil under each point.
    rail: Vec<Stencil>,
    /// Each wheel's own roughness profile's stencil at the distance rolled.
    wheel: Vec<Stencil>,
}

impl Placed {
    /// Room for `lead`'s points, the observation point's shapes when it stands still.
    fn new(lead: &System<'_>) -> Self {
        let (np, m) = (lead.x0.len(), lead.rail.modes);
        let mut phi = vec![0.0; (np + 1) * m];
        lead.rail.shapes_at(lead.obs0, &mut phi[np * m..]);
        Self {
            thetas: Vec::with_capacity(np + 1),
            phi,
            rail: Vec::with_capacity(np),
            wheel: Vec::with_capacity(np),
        }
    }

    /// `lead`'s points (and moving observation point) at time `t`: their mode shapes and,
    /// under a vehicle, their stencils on the rail profile and on each wheel's profile.
    #[inline(always)]
    fn place(&mut self, lead: &System<'_>, t: f64) {
        let rail = lead.rail;
        let m = rail.modes;
        let np = lead.x0.len();
        self.thetas.clear();
        for j in 0..np {
            let x = lead.point_x(j, t);
            self.thetas.push(std::f64::consts::PI * x / rail.length_m);
        }
        if lead.obs_speed != 0.0 {
            let x = lead.obs0 + lead.obs_speed * t;
            self.thetas.push(std::f64::consts::PI * x / rail.length_m);
        }
        let rows = self.thetas.len();
        shapes_many(
            rail.shape_scale(),
            &self.thetas,
            &mut self.phi[..rows * m],
            m,
        );
        if matches!(lead.loading, Loading::Vehicle { .. }) {
            self.rail.clear();
            for j in 0..np {
                let s = lead.x0[j] + lead.profile_speed * t;
                self.rail.push(lead.profile.stencil(s));
            }
            self.wheel.clear();
            for w in &lead.wheel_profiles {
                self.wheel.push(w.stencil(lead.profile_speed * t));
            }
        }
    }
}

crate::numerics::lanes::widest! {
    /// [`System::run_batch`] of systems that move alike: the step loop with every kernel
    /// of the step inlined, compiled for AVX2 when the CPU has it (the same IEEE operations
    /// in the same order as the baseline copy, so the same bits). The points are placed
    /// once per step ([`Placed`]) for every system.
    fn run_steps(
        systems: &mut [System<'_>],
        dt: f64,
        steps: usize,
        record_energy: bool,
    ) -> Result<Vec<Histories>> {
        let Some(lead) = systems.first() else {
            return Ok(Vec::new());
        };
        let mut at = Placed::new(lead);
        let mut hs: Vec<Histories> = systems
            .iter()
            .map(|sys| {
                let np = sys.x0.len();
                Histories {
                    dt,
                    rail: Vec::with_capacity(steps + 1),
                    contact: vec![Vec::with_capacity(steps + 1); np],
                    wheel: vec![Vec::with_capacity(steps + 1); np],
                    under: vec![Vec::with_capacity(steps + 1); np],
                    loss_steps: vec![0; np],
                    energy: Vec::new(),
                    kinetic: Vec::new(),
                    seat: Vec::with_capacity(if sys.rail.support.is_some() {
                        steps + 1
                    } else {
                        0
                    }),
                }
            })
            .collect();
        at.place(&systems[0], 0.0);
        for sys in systems.iter_mut() {
            sys.seat_now = sys.seat_from == 0;
            sys.accelerate(&at);
        }
        for n in 0..=steps {
            let t = n as f64 * dt;
            if n > 0 {
                at.place(&systems[0], t);
                for sys in systems.iter_mut() {
                    sys.seat_now = n >= sys.seat_from;
                    sys.step(dt, n == 1);
                    sys.accelerate(&at);
                }
            }
            for (sys, h) in systems.iter().zip(hs.iter_mut()) {
                record(sys, h, n, dt, record_energy)?;
            }
        }
        Ok(hs)
    }
}

/// Step `n`'s values of `sys` into its histories `h` (after the bounded-state guard).
#[inline(always)]
fn record(
    sys: &System<'_>,
    h: &mut Histories,
    n: usize,
    dt: f64,
    record_energy: bool,
) -> Result<()> {
    let vehicle = matches!(sys.loading, Loading::Vehicle { .. });
    let u = sys.observe();
    sys.check_bounded(u, n, dt)?;
    h.rail.push(u);
    for j in 0..sys.x0.len() {
        h.contact[j].push(sys.force[j]);
        h.under[j].push(sys.w_at[j]);
        h.wheel[j].push(if vehicle { sys.z[W0 + j] } else { 0.0 });
        if sys.force[j] <= 0.0 && vehicle {
            h.loss_steps[j] += 1;
        }
    }
    if sys.rail.support.is_some() {
        // after accelerate, seat_value holds the largest of the pads' upward forces
        h.seat.push(if sys.seat_now {
            sys.seat_value
        } else {
            f64::NEG_INFINITY
        });
    }
    if record_energy {
        let (e, k) = sys.energy();
        h.energy.push(e);
        h.kinetic.push(k);
    }
    Ok(())
}

#[cfg(test)]
mod tests;
