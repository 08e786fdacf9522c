//! The plan of a time-domain run ([`Plan`]: validated, step chosen, everything that does not
//! change precomputed), its realisations and their analysis (Welch PSDs, sleeper-passing
//! lines), and [`moving_forces`], the same integrator under constant point forces.

use std::ops::ControlFlow;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;

use rayon::prelude::*;

use crate::error::{Error, InvalidInput, Result};
use crate::physics::contact::{contact_stiffness, hertz_constant_conical, hertz_stiffness};
use crate::physics::contact_filter::InputFilter;
use crate::physics::model::Model;
use crate::physics::spectra::Spectrum;
use crate::physics::timedomain::config::{
    Config, ContactLaw, Observation, Setting, Start, MAX_STEPS,
};
use crate::physics::timedomain::irregularity;
use crate::physics::timedomain::irregularity::{Harmonics, Profile};
use crate::physics::timedomain::rail::ModalRail;
use crate::physics::timedomain::stability::{stability_limit, WheelPath};
use crate::physics::timedomain::system::{Bodies, ContactModel, Histories, Loading, System};
use crate::physics::timedomain::welch;
use crate::physics::timedomain::welch::Welch;
use crate::physics::vehicle::VehicleModel;

/// A sleeper-passing line of the contact force at `harmonic·V/a`.
#[derive(Debug, Clone, PartialEq)]
pub struct Line {
    /// Harmonic `k` (1, 2, 3).
    pub harmonic: usize,
    /// `k·V/a`, Hz.
    pub frequency_hz: f64,
    /// Amplitude of the least-squares harmonic fit over the analysed record, N, mean over
    /// wheels and realisations.
    pub amplitude_n: f64,
    /// Whether the run has enough modes for this harmonic: `M ≥ (2k + 1)N`.
    pub converged: bool,
}

/// What one realisation gives after analysis.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Welch estimate of the rail displacement at the observation point.
    pub rail: Welch,
    /// Welch estimates of each wheel's contact force.
    pub contact: Vec<Welch>,
    /// Line amplitudes per harmonic, mean over wheels, N.
    pub lines: [f64; 3],
    /// Steps without contact per wheel.
    pub loss_steps: Vec<usize>,
    /// The largest rail seat load over the sleepers and the analysed record, N (`None`
    /// without supports).
    pub max_rail_seat_load_n: Option<f64>,
}

/// The result of [`Plan::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Welch bin frequencies inside the band, Hz.
    pub frequencies_hz: Vec<f64>,
    /// Rail displacement PSD at the observation point on those bins, m²/Hz.
    pub rail_psd: Vec<f64>,
    /// Contact-force PSD per wheel on those bins, N²/Hz: `contact_psd[wheel][bin]` (empty
    /// from [`Plan::run_rail_until`]).
    pub contact_psd: Vec<Vec<f64>>,
    /// Sleeper-passing lines k = 1, 2, 3.
    pub lines: Vec<Line>,
    /// Steps without contact per wheel, summed over realisations.
    pub loss_steps: Vec<usize>,
    /// Welch segments averaged (all realisations).
    pub segments: usize,
    /// The largest rail seat load over the sleepers, the analysed records and the
    /// realisations, N (`None` without supports).
    pub max_rail_seat_load_n: Option<f64>,
    /// Histories of realisation 0 (empty from [`Plan::run_rail_until`]).
    pub first: Histories,
}

/// A validated, planned time-domain run.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The settings (with defaults filled: `modes`, `dt_s`).
    pub config: Config,
    /// The planned rail.
    pub rail: ModalRail,
    /// Time step, s.
    pub dt: f64,
    /// Stability limit of the step, s, and the element that sets it.
    pub dt_limit: (f64, String),
    /// Steps per realisation (the record has `steps + 1` samples).
    pub steps: usize,
    /// Steps discarded as lead-in.
    pub lead_in_steps: usize,
    /// Welch segment, samples.
    pub segment: usize,
    /// Wheelset positions at `t = 0`, m, leading first.
    pub wheel_x0: [f64; 4],
    /// Observation point at `t = 0`, m, and its speed, m/s.
    pub observation: (f64, f64),
    /// Sleeper spacing `a = L/N`, m.
    pub spacing_m: f64,
    /// Static wheel load `P`, N.
    pub wheel_load_n: f64,
    /// Whether the rail has the modes the PSD needs to converge in the band: `M ≥ 3N` (the
    /// supports couple mode `k` with `2N ± k`; 3N modes put the band's PSD within about 0.5 dB
    /// of 5N at N = 83, 2N leaves up to 2 dB at 2000 Hz). Fewer modes are accepted (their top
    /// mode lies above the band) and said to be unconverged.
    pub psd_converged: bool,
    vehicle: VehicleModel,
    contact: ContactModel,
    delta0: f64,
    spectrum: Spectrum,
    /// The load's contact filter on the profile's spectrum (MODEL.md §10).
    filter: InputFilter,
    /// The wheels' roughness (MODEL.md §10), if the model gives one.
    wheel_roughness: Option<Spectrum>,
    /// The rail profile's grid and amplitudes, the same for every realisation
    /// ([`Plan::profile`]; computed at the first).
    harmonics: OnceLock<Harmonics>,
}

impl Plan {
    /// Validate `config` against `model` and plan the run. Errors name the CLI flag.
    pub fn new(model: &Model, config: &Config) -> Result<Self> {
        model.validate()?;
        config.validate(model)?;
        let c = config;
        let v = c.speed_m_per_s;
        let n = model.layout.sleepers;
        let modes = c.modes.unwrap_or(3 * n);
        let l = model.layout.length_m;
        let rail = ModalRail::from_model(model, modes)?;
        let vehicle = VehicleModel::new(&model.vehicle, c.payload_kg);
        let (contact, kc, p, delta0) = contact_law(model, c);
        let offs = model.vehicle.wheelset_offsets();
        let (x_v, x_o) = (model.vehicle_x(), model.observation_x());
        // the wheels' path for the step limit: the travel of the longest step count the limit
        // allows (the step is not known yet), bounded by the rail
        let path_for = |travel: f64| {
            let x_v0 = match c.setting {
                Setting::Fixed => x_v,
                Setting::Moving => x_v - 0.5 * travel,
            };
            WheelPath {
                x0: offs.map(|d| x_v0 + d),
                travel_m: match c.setting {
                    Setting::Fixed => 0.0,
                    Setting::Moving => travel,
                },
            }
        };
        let travel_max = (v * c.duration_s * 1.001).min(l);
        let path = path_for(travel_max);
        let dt_limit = stability_limit(&rail, Some((&vehicle, kc, &path)));
        let dt = choose_step(c, &dt_limit)?;
        let (steps, lead_in_steps, segment) = record_lengths(c, dt)?;
        let (x_v0, observation) = start_geometry(c, &offs, (x_v, x_o), l, steps, dt)?;
        // the irregularity realisation's grid (Profile::realise): bounded here, before any work
        if c.irregularity {
            check_profile_grid(c, &offs, steps, dt)?;
        }
        let wheel_x0 = offs.map(|d| x_v0 + d);
        let mut config = c.clone();
        config.modes = Some(modes);
        config.dt_s = Some(dt);
        Ok(Self {
            config,
            rail,
            dt,
            dt_limit,
            steps,
            lead_in_steps,
            segment,
            wheel_x0,
            observation,
            spacing_m: model.layout.spacing(),
            wheel_load_n: p,
            psd_converged: modes >= 3 * n,
            vehicle,
            contact,
            delta0,
            spectrum: model.irregularity.clone(),
            filter: crate::physics::contact::input_filter(model, c.payload_kg),
            wheel_roughness: model.wheel_roughness.clone(),
            harmonics: OnceLock::new(),
        })
    }

    /// The wheels' own roughness profiles of realisation `r` (MODEL.md §10), one per wheel,
    /// leading first, over the distance each rolls in the run (`[0, V·(steps + 1)·Δt]`), the
    /// wavenumbers and the contact filter of the rail's profile: empty without a wheel
    /// roughness or without irregularity. Each wheel's phases are a stream of its own from
    /// the run's seed and realisation, independent of the rail's and of the other wheels'.
    pub fn wheel_profiles(&self, r: usize) -> Result<Vec<Profile>> {
        let Some(w) = self
            .wheel_roughness
            .as_ref()
            .filter(|_| self.config.irregularity)
        else {
            return Ok(Vec::new());
        };
        let v = self.config.speed_m_per_s;
        let [f_lo, f_hi] = self.config.band_hz;
        let rolled = v * (self.steps as f64 + 1.0) * self.dt;
        (0..4)
            .map(|j| {
                Profile::realise_wheel(
                    w,
                    &self.filter,
                    (0.5 * f_lo / v, 2.0 * f_hi / v),
                    rolled,
                    self.config.seed,
                    r as u64,
                    j,
                )
            })
            .collect()
    }

    /// The irregularity profile of realisation `r`.
    pub fn profile(&self, r: usize) -> Result<Profile> {
        let v = self.config.speed_m_per_s;
        let s_min = self.wheel_x0[3];
        let s_max = self.wheel_x0[0] + v * (self.steps as f64 + 1.0) * self.dt;
        if !self.config.irregularity {
            return Ok(Profile::flat(s_min, s_max));
        }
        let [f_lo, f_hi] = self.config.band_hz;
        // the realisation of `Profile::realise_filtered`, its amplitudes computed once
        let harmonics = match self.harmonics.get() {
            Some(h) => h,
            None => {
                let h = Harmonics::new(
                    &self.spectrum,
                    &self.filter,
                    (0.5 * f_lo / v, 2.0 * f_hi / v),
                    (s_min, s_max),
                )?;
                self.harmonics.get_or_init(|| h)
            }
        };
        Ok(harmonics.realise(irregularity::rail_stream(self.config.seed, r as u64)))
    }

    /// Simulate realisation `r`: time histories from `t = 0` (static state).
    pub fn simulate(&self, r: usize) -> Result<Histories> {
        let mut h = self.simulate_batch(r..r + 1)?;
        Ok(h.pop().unwrap_or_default())
    }

    /// Simulate the realisations `rs` in one step loop (they move alike: the points are
    /// placed once per step for all of them), in order; each has the bits of
    /// [`Plan::simulate`] alone.
    pub fn simulate_batch(&self, rs: std::ops::Range<usize>) -> Result<Vec<Histories>> {
        let mut systems = rs.map(|r| self.system(r)).collect::<Result<Vec<_>>>()?;
        System::run_batch(&mut systems, self.dt, self.steps, self.config.record_energy)
    }

    /// The system of realisation `r` at its start.
    fn system(&self, r: usize) -> Result<System<'_>> {
        let c = &self.config;
        let profile = self.profile(r)?;
        let point_speed = match c.setting {
            Setting::Fixed => 0.0,
            Setting::Moving => c.speed_m_per_s,
        };
        let loading = Loading::Vehicle {
            bodies: Box::new(Bodies::new(&self.vehicle)),
            contact: self.contact,
            p: self.wheel_load_n,
            delta0: self.delta0,
        };
        let mut sys = System::new(
            &self.rail,
            loading,
            self.wheel_x0.to_vec(),
            point_speed,
            c.speed_m_per_s,
            profile,
            self.observation,
            c.self_weight,
        )
        .with_wheel_profiles(self.wheel_profiles(r)?);
        if c.start == Start::Static {
            sys.set_static()?;
        }
        // the analysis reads the largest seat load after the lead-in only
        sys.record_seat_from(self.lead_in_steps);
        sys.record_seat_running_max();
        Ok(sys)
    }

    /// Analyse one realisation's histories (after the lead-in).
    pub fn analyse(&self, h: &Histories) -> Analysis {
        self.analyse_parts(h, true)
    }

    /// [`Plan::analyse`], with the contact forces' Welch estimates only when `contact`
    /// (else `Analysis::contact` is empty; the lines, the rail estimate and the rest are the
    /// same bits either way).
    fn analyse_parts(&self, h: &Histories, contact: bool) -> Analysis {
        let fs = 1.0 / self.dt;
        let start = self.lead_in_steps.min(h.rail.len());
        let mut rail = Welch::new(self.segment, fs);
        rail.add(&h.rail[start..]);
        let f0 = self.config.speed_m_per_s / self.spacing_m;
        let t0 = start as f64 * self.dt;
        let mut lines = [0.0; 3];
        let mut welch = Vec::with_capacity(h.contact.len());
        let records: Vec<&[f64]> = h.contact.iter().map(|fj| &fj[start..]).collect();
        if contact {
            for r in &records {
                let mut w = Welch::new(self.segment, fs);
                w.add(r);
                welch.push(w);
            }
        }
        // one fit for every wheel (the same sampling times): each wheel's own bits
        for a in welch::harmonic_amplitudes_of(&records, t0, self.dt, f0) {
            for (l, ai) in lines.iter_mut().zip(a) {
                *l += ai / h.contact.len() as f64;
            }
        }
        let max_rail_seat_load_n = h
            .seat
            .get(start..)
            .filter(|s| !s.is_empty())
            .map(|s| s.iter().copied().fold(f64::NEG_INFINITY, f64::max));
        Analysis {
            rail,
            contact: welch,
            lines,
            loss_steps: h.loss_steps.clone(),
            max_rail_seat_load_n,
        }
    }

    /// Every realisation (in parallel, collected in order), averaged; `progress` is called
    /// after each realisation.
    pub fn run(&self, progress: &(dyn Fn() + Sync)) -> Result<RunResult> {
        self.run_until(&|| {
            progress();
            ControlFlow::Continue(())
        })
    }

    /// [`Plan::run`] that stops when asked: `progress` is called after each realisation, and
    /// once it has returned `Break` no realisation starts any more and the run returns
    /// [`Error::Cancelled`] (a realisation already under way finishes first). A run never
    /// told to stop gives the bits of [`Plan::run`].
    pub fn run_until(&self, progress: &(dyn Fn() -> ControlFlow<()> + Sync)) -> Result<RunResult> {
        self.run_parts(progress, true)
    }

    /// [`Plan::run_until`] without the contact forces' PSD and the first realisation's
    /// histories (`contact_psd` and `first` empty): what a study's time-domain check reads.
    /// Every other field has the bits of [`Plan::run_until`].
    pub fn run_rail_until(
        &self,
        progress: &(dyn Fn() -> ControlFlow<()> + Sync),
    ) -> Result<RunResult> {
        self.run_parts(progress, false)
    }

    /// [`Plan::run_rail_until`] with the realisations simulated `batch` at a time, each
    /// batch in one step loop ([`Plan::simulate_batch`]): fewer operations per realisation,
    /// fewer tasks to run in parallel; for a caller that runs several plans side by side.
    /// The bits of [`Plan::run_rail_until`] for every `batch`. `progress` is called after
    /// each realisation (a batch's one after another); once it has returned `Break` no
    /// batch starts any more.
    pub fn run_rail_batched_until(
        &self,
        progress: &(dyn Fn() -> ControlFlow<()> + Sync),
        batch: usize,
    ) -> Result<RunResult> {
        self.run_batches(progress, false, batch)
    }

    fn run_parts(
        &self,
        progress: &(dyn Fn() -> ControlFlow<()> + Sync),
        full: bool,
    ) -> Result<RunResult> {
        self.run_batches(progress, full, 1)
    }

    fn run_batches(
        &self,
        progress: &(dyn Fn() -> ControlFlow<()> + Sync),
        full: bool,
        batch: usize,
    ) -> Result<RunResult> {
        let stopped = AtomicBool::new(false);
        let total = self.config.realisations;
        let batch = batch.clamp(1, total.max(1));
        let batches: Vec<Vec<(Analysis, Option<Histories>)>> = (0..total.div_ceil(batch))
            .into_par_iter()
            .map(|b| {
                if stopped.load(Ordering::Relaxed) {
                    return Err(Error::Cancelled);
                }
                let first = b * batch;
                let hs = self.simulate_batch(first..(first + batch).min(total))?;
                let mut out = Vec::with_capacity(hs.len());
                for (k, h) in hs.into_iter().enumerate() {
                    let a = self.analyse_parts(&h, full);
                    if progress().is_break() {
                        stopped.store(true, Ordering::Relaxed);
                    }
                    out.push((a, (full && first + k == 0).then_some(h)));
                }
                Ok(out)
            })
            .collect::<Result<Vec<_>>>()?;
        let results: Vec<(Analysis, Option<Histories>)> = batches.into_iter().flatten().collect();
        if stopped.load(Ordering::Relaxed) {
            return Err(Error::Cancelled);
        }
        let mut iter = results.into_iter();
        let (mut acc, first) = match iter.next() {
            Some((a, h)) => (a, h.unwrap_or_default()),
            None => return Err(InvalidInput::new("--realisations", "must be at least 1", 0).into()),
        };
        let mut lines = acc.lines;
        let mut count = 1.0;
        for (a, _) in iter {
            acc.rail.merge(&a.rail);
            for (x, y) in acc.contact.iter_mut().zip(&a.contact) {
                x.merge(y);
            }
            for (l, v) in lines.iter_mut().zip(a.lines) {
                *l += v;
            }
            for (x, y) in acc.loss_steps.iter_mut().zip(&a.loss_steps) {
                *x += y;
            }
            acc.max_rail_seat_load_n = match (acc.max_rail_seat_load_n, a.max_rail_seat_load_n) {
                (Some(x), Some(y)) => Some(x.max(y)),
                (x, y) => x.or(y),
            };
            count += 1.0;
        }
        let [f_lo, f_hi] = self.config.band_hz;
        let bins: Vec<usize> = (1..self.segment / 2)
            .filter(|&k| {
                let f = acc.rail.frequency(k);
                f >= f_lo && f <= f_hi
            })
            .collect();
        let rail_psd = acc.rail.psd();
        let n = self.rail.sleeper_count().max(1);
        let modes = self.rail.modes;
        let f0 = self.config.speed_m_per_s / self.spacing_m;
        Ok(RunResult {
            frequencies_hz: bins.iter().map(|&k| acc.rail.frequency(k)).collect(),
            rail_psd: bins.iter().map(|&k| rail_psd[k]).collect(),
            contact_psd: acc
                .contact
                .iter()
                .map(|w| {
                    let p = w.psd();
                    bins.iter().map(|&k| p[k]).collect()
                })
                .collect(),
            lines: (0..3)
                .map(|i| Line {
                    harmonic: i + 1,
                    frequency_hz: (i + 1) as f64 * f0,
                    amplitude_n: lines[i] / count,
                    converged: modes >= (2 * (i + 1) + 1) * n,
                })
                .collect(),
            loss_steps: acc.loss_steps,
            segments: acc.rail.count,
            max_rail_seat_load_n: acc.max_rail_seat_load_n,
            first,
        })
    }
}

/// The contact law of `c.contact` with its constants, the contact stiffness bound for the
/// step limit (N/m), the static wheel load `P` (N) and the static compression `δ₀` (m).
fn contact_law(model: &Model, c: &Config) -> (ContactModel, f64, f64, f64) {
    let p = model.vehicle.wheel_load_n(c.payload_kg);
    let g = model
        .contact
        .hertz_constant
        .unwrap_or_else(|| hertz_constant_conical(model.contact.wheel_radius_m));
    let delta0 = g * p.powf(2.0 / 3.0);
    let k_h = contact_stiffness(&model.contact, &model.vehicle, c.payload_kg);
    let (contact, kc) = match c.contact {
        // tangent at 3P bounds the dynamic contact stiffness for the step limit
        ContactLaw::Hertz => (ContactModel::Hertz { g }, hertz_stiffness(g, 3.0 * p)),
        ContactLaw::Linear => (ContactModel::Linear { p, k_h, delta0 }, k_h),
    };
    (contact, kc, p, delta0)
}

/// The time step: `safety ×` the stability limit, or `c.dt_s` if it is within the limit; it
/// must resolve the band (Nyquist frequency above its top).
fn choose_step(c: &Config, dt_limit: &(f64, String)) -> Result<f64> {
    let [_, f_hi] = c.band_hz;
    let dt = match c.dt_s {
        None => c.safety * dt_limit.0,
        Some(dt) => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(InvalidInput::new("--dt", "must be finite and > 0 s", dt).into());
            }
            if dt > dt_limit.0 {
                return Err(InvalidInput::new(
                    "--dt",
                    format!(
                        "must not exceed the stability limit {:.4e} s of Zhai's method (set \
                         by {})",
                        dt_limit.0, dt_limit.1
                    ),
                    dt,
                )
                .into());
            }
            dt
        }
    };
    if 0.5 / dt < f_hi {
        return Err(InvalidInput::new(
            "--dt",
            format!(
                "must resolve the band up to {f_hi} Hz: the Nyquist frequency 1/(2·dt) = {:.0} Hz \
                 is below it",
                0.5 / dt
            ),
            dt,
        )
        .into());
    }
    Ok(dt)
}

/// Steps of one realisation, steps of lead-in and the Welch segment (a power of two, ≥ 16),
/// for step `dt`: within [`MAX_STEPS`], the duration at least the lead-in plus one segment,
/// and at least two Welch bins in the band.
fn record_lengths(c: &Config, dt: f64) -> Result<(usize, usize, usize)> {
    let [f_lo, f_hi] = c.band_hz;
    let steps_f = (c.duration_s / dt).ceil();
    if !(steps_f <= MAX_STEPS as f64) {
        return Err(InvalidInput::new(
            "--duration",
            format!("needs {steps_f} steps of {dt:.4e} s, more than {MAX_STEPS}"),
            c.duration_s,
        )
        .into());
    }
    let steps = steps_f as usize;
    let lead_in_steps = (c.lead_in_s / dt).round() as usize;
    let segment_f = (c.segment_s / dt).ceil();
    if !(segment_f <= MAX_STEPS as f64) {
        return Err(InvalidInput::new(
            "segment_s",
            format!("needs {segment_f} steps of {dt:.4e} s, more than {MAX_STEPS}"),
            c.segment_s,
        )
        .into());
    }
    let segment = (segment_f as usize).next_power_of_two().max(16);
    if steps + 1 < lead_in_steps + segment {
        return Err(InvalidInput::new(
            "--duration",
            format!(
                "must be at least the lead-in ({} s) plus one Welch segment ({} s) = {} s",
                c.lead_in_s,
                segment as f64 * dt,
                c.lead_in_s + segment as f64 * dt
            ),
            c.duration_s,
        )
        .into());
    }
    // the Welch bins inside the band (the PSD output, the study's statistic)
    let bin = 1.0 / (segment as f64 * dt);
    let bins_in_band = (1..segment / 2)
        .filter(|&k| {
            let f = k as f64 * bin;
            f >= f_lo && f <= f_hi
        })
        .count();
    if bins_in_band < 2 {
        return Err(InvalidInput::new(
            "band_hz",
            format!("must hold at least two Welch bins of {bin:.2} Hz"),
            format!("{f_lo}..{f_hi}"),
        )
        .into());
    }
    Ok((steps, lead_in_steps, segment))
}

/// The car's position at `t = 0`, m, and the observation point at `t = 0` with its speed
/// `(m, m/s)`. In the `moving` setting the car runs centred on `x_v` and both it and the
/// observation point must stay on the rail for the whole run.
fn start_geometry(
    c: &Config,
    offs: &[f64; 4],
    (x_v, x_o): (f64, f64),
    l: f64,
    steps: usize,
    dt: f64,
) -> Result<(f64, (f64, f64))> {
    let v = c.speed_m_per_s;
    let travel = v * steps as f64 * dt;
    let (x_v0, observation) = match c.setting {
        Setting::Fixed => (x_v, (x_o, 0.0)),
        Setting::Moving => {
            let x_v0 = x_v - 0.5 * travel;
            let span = offs[0] - offs[3];
            if !(x_v0 + offs[3] > 0.0 && x_v0 + offs[0] + travel < l) {
                return Err(InvalidInput::new(
                    "--rail-length",
                    format!(
                        "must let the car run the whole duration: it needs more than the \
                         wheelset span {span} m plus V·T = {travel:.3} m = {:.3} m, centred \
                         on the car position {x_v} m",
                        span + travel
                    ),
                    l,
                )
                .into());
            }
            let obs = match c.observation {
                Observation::WithCar => (x_v0 + (x_o - x_v), v),
                Observation::OnRail => (x_o, 0.0),
            };
            if !(obs.0 > 0.0 && obs.0 + obs.1 * steps as f64 * dt < l) {
                return Err(InvalidInput::new(
                    "--rail-length",
                    "must keep the observation point on the rail for the whole duration",
                    l,
                )
                .into());
            }
            (x_v0, obs)
        }
    };
    Ok((x_v0, observation))
}

/// The irregularity realisation's grid (`Profile::realise`): `h = 1/(16 n_hi)` with
/// `n_hi = 2 f_hi / V` over the wheels' path, at most [`irregularity::MAX_PROFILE_POINTS`]
/// points.
fn check_profile_grid(c: &Config, offs: &[f64; 4], steps: usize, dt: f64) -> Result<()> {
    let v = c.speed_m_per_s;
    let [_, f_hi] = c.band_hz;
    let s_span = (offs[0] - offs[3]) + v * (steps as f64 + 1.0) * dt;
    let per_m = 32.0 * f_hi / v;
    let need = s_span * per_m + 8.0;
    let cap = irregularity::MAX_PROFILE_POINTS as f64;
    if !(need <= cap) {
        let t_run = (steps as f64 + 1.0) * dt;
        let room = cap - 8.0 - 32.0 * f_hi * t_run;
        let e = if room > 0.0 {
            let v_min = 32.0 * f_hi * (offs[0] - offs[3]) / room;
            InvalidInput::new(
                "--speed",
                format!(
                    "must be at least {:.4} km/h: the irregularity realisation for the \
                     band up to {f_hi} Hz resolves wavelengths down to V/(2·{f_hi} Hz), \
                     {need:.3e} grid points over the wheels' path (more than {})",
                    v_min * 3.6,
                    irregularity::MAX_PROFILE_POINTS
                ),
                v * 3.6,
            )
        } else {
            InvalidInput::new(
                "--duration",
                format!(
                    "is too long for the irregularity realisation ({need:.3e} grid points, \
                     more than {})",
                    irregularity::MAX_PROFILE_POINTS
                ),
                c.duration_s,
            )
        };
        return Err(e.into());
    }
    Ok(())
}

/// Constant upward point forces `forces` (N; a downward load is negative) at
/// `x_j(t) = x0_j + speed·t` on `rail`, integrated `steps` steps of `dt` from `start`
/// (rest: Frýba's initial condition; static: equilibrium under the forces at `t = 0`).
/// No self-weight. The histories hold the rail displacement at `observe` (fixed on the rail)
/// and under each force.
#[allow(clippy::too_many_arguments)]
pub fn moving_forces(
    rail: &ModalRail,
    forces: &[f64],
    x0: &[f64],
    speed: f64,
    dt: f64,
    steps: usize,
    observe: f64,
    start: Start,
) -> Result<Histories> {
    let (limit, what) = stability_limit(rail, None);
    if !(dt > 0.0 && dt <= limit) {
        return Err(InvalidInput::new(
            "--dt",
            format!("must be in (0, {limit:.4e}] s, the stability limit (set by {what})"),
            dt,
        )
        .into());
    }
    let s = Profile::flat(0.0, 1.0);
    let mut sys = System::new(
        rail,
        Loading::Forces(forces.to_vec()),
        x0.to_vec(),
        speed,
        0.0,
        s,
        (observe, 0.0),
        false,
    );
    if start == Start::Static {
        sys.set_static()?;
    }
    sys.run(dt, steps, true)
}
