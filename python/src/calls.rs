//! The library's calls from Python: each takes the command's flags as keyword arguments
//! (units in the names: `speed_kmh`, `at` in m), builds the facade's request exactly as the
//! command line does (`crate::cli`), and returns numpy arrays or dicts of columns named as
//! the command's CSV header.
//!
//! Invariant: the numbers are bit for bit the ones the `sleeper` command prints; a refusal
//! is the command line's error ([`crate::errors`]).

use numpy::{AllowTypeChange, Complex64, IntoPyArray, PyArray1, PyArrayLike1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use sleeper_spacing::api::{self, frequency::Grid, ReceptanceMethod};
use sleeper_spacing::physics::timedomain::{ContactLaw, Observation, Setting};
use sleeper_spacing::study::report::commands::csv as report_csv;

use crate::convert::{
    choice, columns, count, sleepers as sleeper_count, study_or_default, PyModel,
};
use crate::errors::lib;
use crate::progress::{detached, Progress};

fn model_of(model: Option<PyRef<'_, PyModel>>) -> sleeper_spacing::physics::model::Model {
    model.map(|m| m.inner.clone()).unwrap_or_default()
}

fn grid(threads: Option<i64>) -> PyResult<Grid> {
    Ok(Grid {
        threads: count("--threads", threads)?,
        ..Grid::default()
    })
}

/// The frequencies of the command line's grid ``fmin, fmin + df, …, <= fmax`` in Hz, each
/// computed from its index as ``sleeper receptance``/``psd`` compute them (defaults 500,
/// 2000, 1 Hz); ``allow_zero`` admits ``fmin = 0`` (a receptance).
#[pyfunction]
#[pyo3(signature = (fmin=500.0, fmax=2000.0, df=1.0, *, allow_zero=false))]
pub fn frequency_grid<'py>(
    py: Python<'py>,
    fmin: f64,
    fmax: f64,
    df: f64,
    allow_zero: bool,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let f = lib(api::checks::frequency_grid(fmin, fmax, df, allow_zero))?;
    Ok(f.into_pyarray(py))
}

/// Track receptance α(at, from) in m/N (complex128) at the frequencies ``f_hz`` (Hz, each
/// finite and >= 0; any array-like of numbers, int64 and lists included).
///
/// sleepers: N on the rail (>= 2), spacing L/N; at: response point, m, in (0, L);
/// from_: force point, m (default: ``at``, the point receptance); model: a ``Model``
/// (default the paper's); method: ``"exact"`` (dynamic stiffness, default) or ``"modal"``
/// (the paper's sine modes, ``modes`` of them, default 2N); threads: workers (default all
/// cores; the numbers do not depend on it). ``sleeper receptance``'s values, bit for bit.
#[pyfunction]
#[pyo3(signature = (f_hz, *, sleepers, at, from_=None, model=None, method="exact", modes=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn receptance<'py>(
    py: Python<'py>,
    f_hz: PyArrayLike1<'py, f64, AllowTypeChange>,
    sleepers: i64,
    at: f64,
    from_: Option<f64>,
    model: Option<PyRef<'py, PyModel>>,
    method: &str,
    modes: Option<i64>,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyArray1<Complex64>>> {
    let method = choice(
        "--method",
        method,
        &[
            ("exact", ReceptanceMethod::Exact),
            ("modal", ReceptanceMethod::Modal),
        ],
    )?;
    let req = api::ReceptanceRequest {
        model: model_of(model),
        sleepers: sleeper_count(sleepers)?,
        at_m: at,
        from_m: from_,
        grid: grid(threads)?,
        method,
        modes: count("--modes", modes)?,
    };
    let f = f_hz.as_array().to_vec();
    let r = lib(py.detach(|| api::receptance_at(&req, "f_hz", &f)))?;
    Ok(r.values.into_pyarray(py))
}

/// Rail displacement PSD in m²/Hz (float64) at the observation point, at the frequencies
/// ``f_hz`` (Hz, each finite and > 0).
///
/// sleepers: N (>= 2); speed_kmh: vehicle speed, km/h (> 0); load: load case (``"AW0"``
/// empty … ``"AW3"`` crush, or one the model defines); at: observation point, m (default
/// L/2); vehicle_at: carbody centre, m (default L/2); model: a ``Model`` (default the
/// paper's); threads: workers. ``sleeper psd``'s values, bit for bit.
#[pyfunction]
#[pyo3(signature = (f_hz, *, sleepers, speed_kmh, load="AW0", at=None, vehicle_at=None, model=None, threads=None))]
#[allow(clippy::too_many_arguments)]
pub fn psd<'py>(
    py: Python<'py>,
    f_hz: PyArrayLike1<'py, f64, AllowTypeChange>,
    sleepers: i64,
    speed_kmh: f64,
    load: &str,
    at: Option<f64>,
    vehicle_at: Option<f64>,
    model: Option<PyRef<'py, PyModel>>,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let req = api::PsdRequest {
        model: model_of(model),
        sleepers: sleeper_count(sleepers)?,
        speed_kmh,
        load: load.to_string(),
        at_m: at,
        vehicle_at_m: vehicle_at,
        grid: grid(threads)?,
    };
    let f = f_hz.as_array().to_vec();
    let r = lib(py.detach(|| api::psd_at(&req, "f_hz", &f)))?;
    Ok(r.psd_m2_per_hz.into_pyarray(py))
}

/// EN 15461 track decay rates per one-third-octave band (100–5000 Hz): a dict of float64
/// arrays ``band_hz`` (Hz), ``decay_db_per_m`` and ``limit_db_per_m`` (dB/m; the EN ISO 3095
/// / TSI minimum, NaN where the curve sets none), ready for ``pandas.DataFrame``.
///
/// sleepers: N (>= 2); model: a ``Model``; positions: response positions at multiples of
/// the spacing (default 29, EN 15461's); rail_length: run on a rail of this length, m (same
/// spacing and support); threads: workers. ``sleeper decay``'s numbers at full precision
/// (its CSV rounds them to 6 decimals).
#[pyfunction]
#[pyo3(signature = (*, sleepers, model=None, positions=29, rail_length=None, threads=None))]
pub fn decay<'py>(
    py: Python<'py>,
    sleepers: i64,
    model: Option<PyRef<'py, PyModel>>,
    positions: i64,
    rail_length: Option<f64>,
    threads: Option<i64>,
) -> PyResult<Bound<'py, PyDict>> {
    let req = api::DecayRequest {
        model: model_of(model),
        sleepers: sleeper_count(sleepers)?,
        positions: count("--positions", Some(positions))?,
        rail_length_m: rail_length,
        threads: count("--threads", threads)?,
    };
    let bands = lib(py.detach(|| api::decay(&req)))?;
    let out = PyDict::new(py);
    let col = |f: fn(&sleeper_spacing::design::decay::BandDecay) -> f64| -> Vec<f64> {
        bands.iter().map(f).collect()
    };
    out.set_item("band_hz", col(|b| b.band_hz).into_pyarray(py))?;
    out.set_item("decay_db_per_m", col(|b| b.decay_db_per_m).into_pyarray(py))?;
    out.set_item("limit_db_per_m", col(|b| b.limit_db_per_m).into_pyarray(py))?;
    Ok(out)
}

/// The structural check of one design (MODEL.md §11): a dict of columns as ``sleeper
/// structure``'s CSV, ``quantity, unit, static, design, limit, utilisation, at_m`` (rail seat
/// load N, ballast pressure Pa, rail bending stress Pa, rail deflection m; ``limit`` and
/// ``utilisation`` NaN where the study gives no limit).
///
/// sleepers: N (>= 2); load: load case; speed_kmh: speed of the design value, km/h
/// (Eisenmann's factor; default 60); study: a ``Study``, dict, TOML text or path (its model,
/// envelope positions and ``[structure]``; default the paper's).
#[pyfunction]
#[pyo3(signature = (*, sleepers, load="AW0", speed_kmh=api::structure::DEFAULT_SPEED_KMH, study=None))]
pub fn structure<'py>(
    py: Python<'py>,
    sleepers: i64,
    load: &str,
    speed_kmh: f64,
    study: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let req = api::StructureRequest {
        study: study_or_default(study)?.spec,
        sleepers: sleeper_count(sleepers)?,
        load: load.to_string(),
        speed_kmh: Some(speed_kmh),
    };
    let c = lib(py.detach(|| api::structure(&req)))?;
    columns(py, &report_csv::check_csv(&c), &[])
}

/// Rolling noise (MODEL.md §10): a dict of columns named as ``sleeper noise`` prints them,
/// one row per one-third-octave band of ``[noise] band_hz`` (default the envelope's band):
/// ``band_hz`` (Hz), ``rail_velocity_integral_m3_per_s2`` (``I_v``, m³/s²),
/// ``rail_velocity_m2_per_s2`` (``Σ⟨v_j²⟩`` under the wheels, m²/s²), ``decay_db_per_m``
/// (EN 15461, dB/m), ``sigma_rail``, ``rail_lw_db``, ``rail_lw_decay_db``, ``sleeper_lw_db``
/// (NaN without a sleeper mass), ``total_lw_db`` (dB re 1 pW), ``total_lwa_db`` (the
/// A-weighted total, dB(A) re 1 pW, on every row), then the worst case over the study's car
/// positions and fleet: ``worst_speed_kmh``, ``worst_load``, ``worst_position_offset_m``
/// (NaN for ``position_stat = "mean"``) and ``worst_vehicle`` (empty fields, so NaN, for the
/// model's own car).
///
/// sleepers: N (>= 2); speed_kmh: km/h (> 0); load: load case (default AW0); study: a
/// ``Study``, dict, TOML text or path (its model, envelope and ``[noise]``; default the
/// paper's); threads: worker threads (default all cores).
#[pyfunction]
#[pyo3(signature = (*, sleepers, speed_kmh, load="AW0", study=None, threads=None))]
pub fn noise<'py>(
    py: Python<'py>,
    sleepers: i64,
    speed_kmh: f64,
    load: &str,
    study: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let req = api::noise::NoiseRequest {
        study: study_or_default(study)?.spec,
        sleepers: sleeper_count(sleepers)?,
        speed_kmh,
        load: load.to_string(),
        threads,
    };
    let s = lib(py.detach(|| api::noise(&req)))?;
    columns(py, &report_csv::worst_noise_csv(&s), &[])
}

/// Time-domain moving train (Zhai's explicit method, Hertz contact): a dict of the tables
/// ``sleeper simulate`` prints and writes, each a dict of columns named as its CSV: ``psd``
/// (stdout: ``frequency_hz, psd_m2_per_hz, fd_psd_m2_per_hz``), ``time`` (time.csv),
/// ``contact_psd``, ``lines``, and ``summary`` (summary.csv as a dict key → value).
///
/// sleepers: N (>= 2); speed_kmh: km/h (> 0); load: load case; vehicle: ``"moving"``
/// (default) or ``"fixed"``; contact: ``"hertz"`` (default) or ``"linear"``; observe:
/// ``"car"`` (default) or ``"rail"``; duration: simulated time, s, with the 0.1 s lead-in
/// (default 1, at most 30); dt: time step, s (default 0.8 × the stability limit); modes:
/// rail modes (default 3N); seed: irregularity seed (default 1); realisations: averaged
/// (default 1); rail_length: m (default the model's); model: a ``Model``; progress:
/// ``progress(done, total)`` per realisation, ``False`` stops (the call returns ``None``).
#[pyfunction]
#[pyo3(signature = (*, sleepers, speed_kmh, load="AW0", vehicle="moving", contact="hertz", observe="car", duration=1.0, dt=None, modes=None, seed=1, realisations=1, rail_length=None, model=None, progress=None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    sleepers: i64,
    speed_kmh: f64,
    load: &str,
    vehicle: &str,
    contact: &str,
    observe: &str,
    duration: f64,
    dt: Option<f64>,
    modes: Option<i64>,
    seed: u64,
    realisations: i64,
    rail_length: Option<f64>,
    model: Option<PyRef<'py, PyModel>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let req = api::SimulateRequest {
        model: model_of(model),
        sleepers: sleeper_count(sleepers)?,
        speed_kmh,
        load: load.to_string(),
        setting: choice(
            "--vehicle",
            vehicle,
            &[("fixed", Setting::Fixed), ("moving", Setting::Moving)],
        )?,
        observation: choice(
            "--observe",
            observe,
            &[("car", Observation::WithCar), ("rail", Observation::OnRail)],
        )?,
        contact: choice(
            "--contact",
            contact,
            &[("hertz", ContactLaw::Hertz), ("linear", ContactLaw::Linear)],
        )?,
        duration_s: duration,
        dt_s: dt,
        modes: count("--modes", modes)?,
        seed,
        realisations: count("--realisations", Some(realisations))?.unwrap_or(0),
        rail_length_m: rail_length,
    };
    let p = Progress::new(progress)?;
    let run = detached(py, &p, || api::simulate(&req, &p));
    if let Some(e) = p.take_error() {
        return Err(e);
    }
    let run = lib(run)?;
    p.emit_warnings(py)?;
    let res = &run.result;
    let out = PyDict::new(py);
    out.set_item(
        "psd",
        columns(py, &report_csv::simulate_csv(res, &run.fd), &[])?,
    )?;
    out.set_item("time", columns(py, &report_csv::time_csv(res), &[])?)?;
    out.set_item(
        "contact_psd",
        columns(py, &report_csv::contact_psd_csv(res), &[])?,
    )?;
    out.set_item("lines", columns(py, &report_csv::lines_csv(res), &[])?)?;
    let summary = report_csv::summary_csv(&run.plan, res, &run.fd);
    out.set_item("summary", crate::convert::key_values(py, &summary)?)?;
    Ok(out)
}
