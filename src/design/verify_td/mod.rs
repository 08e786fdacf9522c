//! Study verification with the time-domain moving train: one count at the
//! worst speed and load of its frequency-domain objective, simulated with the car running
//! along the rail, nonlinear Hertz contact (loss of contact allowed) and the observation point
//! moving with the car (the paper's geometry, [`Observation::WithCar`]), compared with the
//! frequency model on the same footing.
//!
//! **Like for like.** The time-domain objective is the study's statistic
//! ([`Statistic`]: peak of the displacement, velocity or acceleration PSD, band rms or largest
//! one-third-octave band) applied by [`curve_statistic`] to the Welch PSD of the rail
//! displacement on the Welch bins inside the envelope band. The frequency-domain value beside
//! it is the same statistic applied to the frequency model's PSD *on the same bins* as the
//! Welch estimate sees it ([`fd_on_welch_bins`]: the expectation under the Hann window's
//! spectral kernel, averaged over car and observation point across one period of the track,
//! MODEL.md §5: the moving car samples every position; the position count is raised until
//! doubling it moves the band mean by less than 0.1 dB). A fleet envelope simulates each
//! count's worst car ([`TimeDomainCase::vehicle`]). [`curve_statistic`] is the
//! statistic of the objective's grid scan (`design::objective`, `grid_stat`: weighting, trapezoid,
//! one-third-octave bands of [`crate::design::objective::third_octave_bands`]), tested against it in
//! `tests/timedomain/verify_td.rs`.
//!
//! **Resolution.** A Welch bin is `1/(segment·dt)` wide (with the default 0.05 s target
//! segment about 11–14 Hz, [`Config::segment_s`]), against the objective grid's `df_hz`
//! (1 Hz by default) refined by a sub-grid and Brent: the study's objective resolves the
//! pinned–pinned peak, a Welch bin averages over it. So the time-domain value is compared
//! with the frequency-domain value on the Welch bins, not with the study's refined worst case
//! (which is reported beside it and is larger for a peak statistic). The Welch estimate of one
//! bin averaged over `K` segments has a relative standard deviation of about `1/√K`
//! ([`TimeDomainCheck::welch_segments`]).

use serde::{Deserialize, Serialize};

use crate::design::objective::{Envelope, Statistic};
use crate::error::{InvalidInput, Result};
use crate::physics::model::Model;
use crate::physics::timedomain::{
    Config, ContactLaw, Observation, Plan, Setting, MAX_DURATION_S, MAX_MODES, MAX_REALISATIONS,
};

mod reference;
pub use reference::{
    check_fd_reference, fd_on_welch_bins, fd_on_welch_bins_rows_at, hann_kernel, track_period,
    welch_expectation, FdOnBins, FD_POSITIONS_TOL_DB, FD_ROWS_STEP_HZ, FIRST_FD_POSITIONS,
    KERNEL_HALF_BINS, MAX_FD_POSITIONS,
};

/// The study key `[verify] time_domain = { … }`. Every key optional.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeDomainSettings {
    /// How many of the best-ranked counts of each line type are simulated (the worst-ranked
    /// count is simulated too), ≥ 1. Default 3.
    pub top: usize,
    /// Irregularity realisations averaged per count, 1..=10000. Default 4.
    pub realisations: usize,
    /// Simulated time per realisation, s, including the 0.1 s lead-in. Default none: 1 s, or
    /// [`DURATION_MARGIN`] × the longest run the rail holds at the count's worst speed
    /// ([`max_duration_s`]) when that is shorter.
    pub duration_s: Option<f64>,
    /// Seed of the irregularity realisations (the same for every count: common random
    /// numbers). Default 1.
    pub seed: u64,
    /// Rail modes `M`. Default none: `3N` (converges the first sleeper-passing line; the
    /// k-th needs `(2k + 1)N`).
    pub modes: Option<usize>,
}

impl Default for TimeDomainSettings {
    fn default() -> Self {
        Self {
            top: 3,
            realisations: 4,
            duration_s: None,
            seed: 1,
            modes: None,
        }
    }
}

/// Default simulated time when the rail holds it, s.
pub const DEFAULT_DURATION_S: f64 = 1.0;
/// Shortest simulated time accepted, s: the 0.1 s lead-in plus two 0.05 s Welch target
/// segments (a segment is 1–2 × its target) and a little.
pub const MIN_DURATION_S: f64 = 0.25;
/// Fraction of [`max_duration_s`] the default duration uses (the step count rounds the time
/// up by less than one step).
pub const DURATION_MARGIN: f64 = 0.98;

/// The longest time, s, the car can run at `speed_m_per_s` centred on the model's car
/// position with every wheelset and the observation point (moving with the car) on the rail:
/// the geometry [`Plan::new`] requires for [`Setting::Moving`].
pub fn max_duration_s(model: &Model, speed_m_per_s: f64) -> f64 {
    let l = model.layout.length_m;
    let offs = model.vehicle.wheelset_offsets();
    let (x_v, x_o) = (model.vehicle_x(), model.observation_x());
    // half the travel must fit behind the trailing and ahead of the leading wheelset, and
    // beside the observation point on both sides
    let half = (x_v + offs[3]).min(l - x_v - offs[0]).min(x_o).min(l - x_o);
    (2.0 * half / speed_m_per_s).max(0.0)
}

impl TimeDomainSettings {
    /// The simulated time at `speed_m_per_s` (the given one, or the default).
    pub fn duration_at(&self, model: &Model, speed_m_per_s: f64) -> f64 {
        self.duration_s.unwrap_or_else(|| {
            DEFAULT_DURATION_S.min(DURATION_MARGIN * max_duration_s(model, speed_m_per_s))
        })
    }

    /// Check the settings for a line type: its counts and the fastest speed of its envelope
    /// (any envelope speed can be a count's worst). `prefix` names the table
    /// (`verify.time_domain.`).
    pub fn validate(
        &self,
        model: &Model,
        counts: &[usize],
        envelope: &Envelope,
        prefix: &str,
    ) -> std::result::Result<(), InvalidInput> {
        if self.top == 0 {
            return Err(InvalidInput::new(
                format!("{prefix}top"),
                "must be at least 1",
                0,
            ));
        }
        if self.realisations == 0 || self.realisations > MAX_REALISATIONS {
            return Err(InvalidInput::new(
                format!("{prefix}realisations"),
                format!("must be in 1..={MAX_REALISATIONS}"),
                self.realisations,
            ));
        }
        let v_max = envelope.speeds_kmh.iter().copied().fold(0.0, f64::max) / 3.6;
        let fits = max_duration_s(model, v_max);
        match self.duration_s {
            Some(t) => {
                if !(t.is_finite() && (MIN_DURATION_S..=MAX_DURATION_S).contains(&t)) {
                    return Err(InvalidInput::new(
                        format!("{prefix}duration_s"),
                        format!("must be in [{MIN_DURATION_S}, {MAX_DURATION_S}] s"),
                        t,
                    ));
                }
                if t >= fits {
                    return Err(InvalidInput::new(
                        format!("{prefix}duration_s"),
                        format!(
                            "must be less than {fits:.4} s: the car must stay on the {} m rail \
                             for the whole run at {:.1} km/h, the fastest speed of the envelope",
                            model.layout.length_m,
                            v_max * 3.6
                        ),
                        t,
                    ));
                }
            }
            None => {
                let t = self.duration_at(model, v_max);
                if t < MIN_DURATION_S {
                    return Err(InvalidInput::new(
                        format!("{prefix}duration_s"),
                        format!(
                            "defaults to {t:.4} s at {:.1} km/h (the longest run the {} m rail \
                             holds), less than {MIN_DURATION_S} s: use a longer rail or slower \
                             speeds",
                            v_max * 3.6,
                            model.layout.length_m
                        ),
                        "none",
                    ));
                }
            }
        }
        if let Some(m) = self.modes {
            let n_min = counts.iter().copied().min().unwrap_or(2);
            let max = MAX_MODES.min(20 * n_min);
            if m == 0 || m > max {
                return Err(InvalidInput::new(
                    format!("{prefix}modes"),
                    format!(
                        "must be in 1..={max} (at most 20N for the smallest count N = {n_min}, \
                         and {MAX_MODES})"
                    ),
                    m,
                ));
            }
        }
        Ok(())
    }
}

/// The study key a time-domain plan's refusal names: the plan speaks in `simulate`'s flags,
/// a study sets the same quantity through these keys (`prefix`: `verify.time_domain.`); a
/// model field the time-domain model refuses (or a derived quantity such as the step) is
/// named by the check's own key, with the field in the rule.
fn study_key(field: &str, prefix: &str) -> String {
    match field {
        "--speed" => "envelope.speeds_kmh".into(),
        "--modes" => format!("{prefix}modes"),
        "--duration" => format!("{prefix}duration_s"),
        "--realisations" => format!("{prefix}realisations"),
        "--rail-length" => "layout.length_m".into(),
        "--sleepers" => "counts".into(),
        "band_hz" => "envelope.band_hz".into(),
        // a model field (or a derived quantity): the check is what refuses it
        _ => prefix.trim_end_matches('.').into(),
    }
}

/// The time-domain model must accept every case the check can simulate, before anything is
/// computed or written: a trial plan (no integration) and the frequency-model reference's
/// car positions ([`check_fd_reference`]) at the smallest and largest count, the slowest and
/// the fastest envelope speed (any envelope speed can be a count's worst: the slowest needs
/// the finest irregularity grid, the fastest the longest rail), every envelope load (the
/// contact stiffness sets the step) and every car of a fleet envelope (the wheelbase sets
/// the geometry). Its refusal names the study key the user must change (a plan's flag is
/// mapped to the key that sets it) and the time-domain rule.
pub fn check_plannable(
    model: &Model,
    counts: &[usize],
    envelope: &Envelope,
    settings: &TimeDomainSettings,
    prefix: &str,
) -> std::result::Result<(), InvalidInput> {
    let speeds = &envelope.speeds_kmh;
    let v_min = speeds.iter().copied().fold(f64::INFINITY, f64::min);
    let v_max = speeds.iter().copied().fold(0.0, f64::max);
    let cars: Vec<String> = if envelope.vehicles.is_empty() {
        vec![String::new()]
    } else {
        envelope.vehicles.clone()
    };
    let ends = [counts.iter().min(), counts.iter().max()];
    for car in &cars {
        for &n in ends.into_iter().flatten() {
            let base_case = TimeDomainCase {
                sleepers: n,
                speed_kmh: v_max,
                load: String::new(),
                vehicle: car.clone(),
            };
            let m = case_model(model, &base_case).map_err(|e| match e {
                crate::error::Error::Invalid(i) => i,
                other => InvalidInput::new(prefix.trim_end_matches('.'), other.to_string(), ""),
            })?;
            let loads: Vec<String> = if envelope.loads.is_empty() {
                m.loads.0.iter().map(|l| l.name.clone()).collect()
            } else {
                envelope.loads.clone()
            };
            for load in &loads {
                for v in [v_min, v_max] {
                    if !v.is_finite() {
                        continue;
                    }
                    let case = TimeDomainCase {
                        speed_kmh: v,
                        load: load.clone(),
                        ..base_case.clone()
                    };
                    let car_text = if car.is_empty() {
                        String::new()
                    } else {
                        format!(", car {car}")
                    };
                    let refuse = |field: &str, rule: &str, given: &str| {
                        let key = study_key(field, prefix);
                        // a model field is named in the rule, after the check's key
                        let what = if key == prefix.trim_end_matches('.') && !field.is_empty() {
                            format!("{field} {rule}")
                        } else {
                            rule.to_string()
                        };
                        InvalidInput::new(
                            key,
                            format!(
                                "the time-domain check ([verify] time_domain) cannot simulate N = \
                                 {n} at {v} km/h, load {load}{car_text}: {what}"
                            ),
                            given,
                        )
                    };
                    let cfg = case_config(&m, envelope, &case, settings)
                        .map_err(|e| refuse(&e.field, &e.rule, &e.given))?;
                    let checked = Plan::new(&m, &cfg).and_then(|plan| {
                        let lc = m.load(load)?.clone();
                        check_fd_reference(&m, &plan, &lc)
                    });
                    if let Err(e) = checked {
                        return Err(match e {
                            crate::error::Error::Invalid(i) => refuse(&i.field, &i.rule, &i.given),
                            other => refuse("", &other.to_string(), ""),
                        });
                    }
                }
            }
        }
    }
    Ok(())
}

/// One count to simulate: its worst case in the frequency domain.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeDomainCase {
    pub sleepers: usize,
    /// Worst speed of the count's frequency-domain objective, km/h.
    pub speed_kmh: f64,
    /// Worst load case of the count's frequency-domain objective.
    pub load: String,
    /// The car simulated: the count's worst car of a fleet envelope
    /// ([`crate::design::objective::RobustStats::worst_vehicle`]); empty for the model's own
    /// car (no fleet).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub vehicle: String,
}

/// A sleeper-passing line `k·V/a` of the contact force.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassingLine {
    pub harmonic: usize,
    pub frequency_hz: f64,
    /// Amplitude of the harmonic fit, N, mean over wheels and realisations.
    pub amplitude_n: f64,
    /// Enough rail modes for this harmonic: `M ≥ (2k + 1)N`.
    pub converged: bool,
}

/// What the time-domain model gives for one count, beside the frequency model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TimeDomainCheck {
    pub sleepers: usize,
    pub speed_kmh: f64,
    pub load: String,
    pub statistic: Statistic,
    pub band_hz: [f64; 2],
    /// The statistic of the Welch rail PSD (unit [`Statistic::unit`]).
    pub td_value: f64,
    /// The statistic of the frequency model's reference on the same Welch bins
    /// ([`fd_on_welch_bins`]: the Welch expectation, averaged over [`Self::fd_positions`] car
    /// positions).
    pub fd_value: f64,
    /// `td_value / fd_value` in dB: `10·log10` for the squared statistics (PSDs, band mean
    /// squares), `20·log10` for the band rms (m).
    pub td_fd_db: f64,
    /// Welch bin of the largest time-domain (weighted) PSD value, Hz.
    pub td_peak_hz: f64,
    /// Welch bin of the largest frequency-domain (weighted) PSD value, Hz.
    pub fd_peak_hz: f64,
    /// Sleeper-passing lines of the contact force, k = 1, 2, 3.
    pub lines: Vec<PassingLine>,
    /// Time steps without contact, per wheel, summed over realisations.
    pub loss_of_contact_steps: Vec<usize>,
    /// Time steps per realisation (after the start, lead-in included).
    pub steps_per_realisation: usize,
    pub realisations: usize,
    pub seed: u64,
    /// Simulated time per realisation, s (lead-in included).
    pub duration_s: f64,
    pub modes: usize,
    pub dt_s: f64,
    /// Welch bin width, Hz.
    pub welch_bin_hz: f64,
    /// Welch segments averaged (all realisations).
    pub welch_segments: usize,
    /// Car positions the frequency-model reference averages ([`fd_on_welch_bins`]): raised
    /// from 8 until doubling changes its band mean by less than [`FD_POSITIONS_TOL_DB`].
    /// 0 in files written before the count was reported (8 positions then).
    #[serde(default)]
    pub fd_positions: usize,
    /// Whether the doubling met [`FD_POSITIONS_TOL_DB`] before [`MAX_FD_POSITIONS`].
    #[serde(default)]
    pub fd_positions_converged: bool,
    /// The car simulated ([`TimeDomainCase::vehicle`]); empty for the model's own car.
    #[serde(default)]
    pub vehicle: String,
    /// Whether the rail modes converge the PSD in the band (`M ≥ 3N`,
    /// [`crate::physics::timedomain::Plan::psd_converged`]).
    #[serde(default = "yes")]
    pub psd_converged: bool,
    /// The largest rail seat load the moving car gave, N: the pads' upward force on the
    /// rail over every sleeper, the analysed records and the realisations (static load
    /// included), for the structural check's design value beside it. `None` in files
    /// written before it was recorded.
    #[serde(default)]
    pub max_rail_seat_load_n: Option<f64>,
}

fn yes() -> bool {
    true
}

impl TimeDomainCheck {
    /// Time steps without contact, all wheels.
    pub fn loss_of_contact_total(&self) -> usize {
        self.loss_of_contact_steps.iter().sum()
    }
}

/// The study's statistic of a displacement PSD curve `g` (m²/Hz) on ascending frequencies
/// `freqs` (Hz), and the index of the largest weighted value: the peak of `w(f)·g` (`w` = 1,
/// `(2πf)²` or `(2πf)⁴` for displacement, velocity, acceleration), `√∫g df` from the first
/// to the last frequency (band rms), or the largest one-third-octave band integral
/// ([`crate::design::objective::third_octave_bands`] of the first and last frequency; trapezoids of [`crate::design::objective::trapezoid`]).
/// The same rule as the objective's grid statistic.
pub fn curve_statistic(stat: Statistic, freqs: &[f64], g: &[f64]) -> (f64, usize) {
    if freqs.is_empty() || freqs.len() != g.len() {
        return (0.0, 0);
    }
    let weighted: Vec<f64> = freqs
        .iter()
        .zip(g)
        .map(|(&f, &g)| g * stat.weight(f))
        .collect();
    // the band statistics integrate the unweighted curve (their weight is 1)
    stat.of_curve(freqs, &weighted)
}

/// Ratio of two values of `stat` in dB (`20·log10` for the band rms, else `10·log10`).
pub fn ratio_db(stat: Statistic, a: f64, b: f64) -> f64 {
    let k = if stat == Statistic::BandRms {
        20.0
    } else {
        10.0
    };
    k * (a / b).log10()
}

/// The time-domain configuration of a case: moving car, Hertz contact, observation point
/// with the car, the case's speed and load, the envelope's band, the settings' realisations,
/// seed, modes and duration.
pub fn case_config(
    model: &Model,
    envelope: &Envelope,
    case: &TimeDomainCase,
    settings: &TimeDomainSettings,
) -> std::result::Result<Config, InvalidInput> {
    let load = model.load(&case.load)?;
    let v = case.speed_kmh / 3.6;
    Ok(Config {
        setting: Setting::Moving,
        observation: Observation::WithCar,
        contact: ContactLaw::Hertz,
        speed_m_per_s: v,
        payload_kg: load.payload_kg,
        duration_s: settings.duration_at(model, v),
        modes: settings.modes,
        seed: settings.seed,
        realisations: settings.realisations,
        band_hz: envelope.band_hz,
        ..Config::default()
    })
}

/// The model of a case: `base` at the case's count, with the case's car
/// ([`TimeDomainCase::vehicle`]: its vehicle and load cases) when it names one.
pub fn case_model(base: &Model, case: &TimeDomainCase) -> Result<Model> {
    let mut model = base.clone();
    model.layout.sleepers = case.sleepers;
    if !case.vehicle.is_empty() {
        let car =
            crate::physics::fleet::lookup("envelope.vehicles", &case.vehicle, &base.vehicles)?;
        model.vehicle = car.vehicle;
        model.loads = crate::physics::model::LoadCases(car.loads);
    }
    Ok(model)
}

/// The realisations of one step loop when `jobs` cases of `realisations` each are checked
/// side by side on `threads` threads: each case in as few loops as keep every thread busy
/// (all its realisations in one loop when there are at least as many cases as threads).
pub fn batch_for(realisations: usize, jobs: usize, threads: usize) -> usize {
    let loops = threads.max(1).div_ceil(jobs.max(1));
    realisations.div_ceil(loops).max(1)
}

/// Simulate one case on `base` (any count; the case's count and car are set here) and
/// compare it with the frequency model. Everything that can refuse the case (the plan, the
/// reference's car positions) is checked before the simulation. `progress` is called once
/// per finished realisation (from worker threads); once it returns `Break` no further
/// realisation starts and the case fails with [`crate::error::Error::Cancelled`].
pub fn check_case(
    base: &Model,
    envelope: &Envelope,
    case: &TimeDomainCase,
    settings: &TimeDomainSettings,
    progress: &(dyn Fn() -> std::ops::ControlFlow<()> + Sync),
) -> Result<TimeDomainCheck> {
    check_case_batched(base, envelope, case, settings, progress, 1)
}

/// [`check_case`] with its realisations simulated `batch` at a time, each batch in one step
/// loop ([`Plan::run_rail_batched_until`]): for a caller that checks `jobs` cases side by
/// side, [`batch_for`] keeps every thread busy with the fewest loops. The bits of
/// [`check_case`] for every `batch`.
pub fn check_case_batched(
    base: &Model,
    envelope: &Envelope,
    case: &TimeDomainCase,
    settings: &TimeDomainSettings,
    progress: &(dyn Fn() -> std::ops::ControlFlow<()> + Sync),
    batch: usize,
) -> Result<TimeDomainCheck> {
    let model = case_model(base, case)?;
    let cfg = case_config(&model, envelope, case, settings)?;
    let load = model.load(&case.load)?.clone();
    let plan = Plan::new(&model, &cfg)?;
    check_fd_reference(&model, &plan, &load)?;
    let res = plan.run_rail_batched_until(progress, batch)?;
    for (&f, &g) in res.frequencies_hz.iter().zip(&res.rail_psd) {
        crate::physics::coupled::finite_or_err(g, f, "time-domain rail PSD")?;
    }
    let fd_ref = fd_on_welch_bins(&model, &plan, &load, &res.frequencies_hz)?;
    let fd = &fd_ref.psd;
    let stat = envelope.statistic;
    let (td_value, k_td) = curve_statistic(stat, &res.frequencies_hz, &res.rail_psd);
    let (fd_value, k_fd) = curve_statistic(stat, &res.frequencies_hz, fd);
    let f_peak = res.frequencies_hz.get(k_fd).copied().unwrap_or(f64::NAN);
    crate::physics::coupled::finite_or_err(td_value, f_peak, "time-domain objective")?;
    crate::physics::coupled::finite_or_err(fd_value, f_peak, "frequency-domain objective")?;
    let td_fd_db = crate::physics::coupled::finite_or_err(
        ratio_db(stat, td_value, fd_value),
        f_peak,
        "time-domain / frequency-domain ratio",
    )?;
    let at = |k: usize| res.frequencies_hz.get(k).copied().unwrap_or(f64::NAN);
    Ok(TimeDomainCheck {
        sleepers: case.sleepers,
        speed_kmh: case.speed_kmh,
        load: load.name.clone(),
        statistic: stat,
        band_hz: envelope.band_hz,
        td_value,
        fd_value,
        td_fd_db,
        td_peak_hz: at(k_td),
        fd_peak_hz: at(k_fd),
        lines: res
            .lines
            .iter()
            .map(|l| PassingLine {
                harmonic: l.harmonic,
                frequency_hz: l.frequency_hz,
                amplitude_n: l.amplitude_n,
                converged: l.converged,
            })
            .collect(),
        loss_of_contact_steps: res.loss_steps.clone(),
        steps_per_realisation: plan.steps,
        realisations: cfg.realisations,
        seed: cfg.seed,
        duration_s: cfg.duration_s,
        modes: plan.rail.modes,
        dt_s: plan.dt,
        welch_bin_hz: 1.0 / (plan.segment as f64 * plan.dt),
        welch_segments: res.segments,
        fd_positions: fd_ref.positions,
        fd_positions_converged: fd_ref.converged,
        vehicle: case.vehicle.clone(),
        psd_converged: plan.psd_converged,
        max_rail_seat_load_n: res.max_rail_seat_load_n,
    })
}
