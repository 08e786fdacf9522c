//! Rail and sleeper sound power (MODEL.md §10), recomputed from the model's own quantities:
//!
//! - a band's row from `psd` (the rail PSD under each wheel, and along the rail for `I_v` by
//!   an independent trapezoid grid), `decay` (EN 15461 `Δ`) and the closed-form radiation
//!   ratio, composed as MODEL.md §10 writes it;
//! - the sleepers of a two-layer support from `psd` at the rail seats and the support's own
//!   dynamic stiffnesses;
//! - the grid along the rail converged (12 and 24 points per bending wavelength);
//! - the decay-rate estimate's overstatement near pinned–pinned at N = 91, 80 km/h.

use std::f64::consts::PI;

use sleeper_spacing::api::{decay, noise, psd, DecayRequest, Grid, NoiseRequest, PsdRequest};
use sleeper_spacing::design::decay::band_edges_hz;
use sleeper_spacing::numerics::acoustics::{a_weighting_db, db_sum};
use sleeper_spacing::physics::model::Model;
use sleeper_spacing::physics::noise::cylinder_radiation_ratio;
use sleeper_spacing::physics::noise::field::band_grid;
use sleeper_spacing::study::spec::StudySpec;

/// A study of the paper's model with `[noise]` from `noise_toml` and the envelope's grid
/// step `df` Hz.
fn study(noise_toml: &str, df: f64, model: Model) -> StudySpec {
    let mut s = StudySpec {
        model,
        ..StudySpec::default()
    };
    s.envelope.df_hz = df;
    s.noise = Some(toml::from_str(noise_toml).expect("noise table"));
    s
}

fn req(study: StudySpec, n: usize, kmh: f64, load: &str) -> NoiseRequest {
    NoiseRequest {
        study,
        sleepers: n,
        speed_kmh: kmh,
        load: load.into(),
        threads: None,
    }
}

/// `∫_band ω²·G(f) df` by the trapezoid rule on the band's grid `fs` from a `psd` at `at`.
pub(crate) fn band_velocity(
    model: &Model,
    n: usize,
    kmh: f64,
    load: &str,
    at: f64,
    fs: &[f64],
) -> f64 {
    let d = fs[1] - fs[0];
    let c = psd(&PsdRequest {
        model: model.clone(),
        sleepers: n,
        speed_kmh: kmh,
        load: load.into(),
        at_m: Some(at),
        vehicle_at_m: None,
        grid: Grid {
            fmin_hz: Some(fs[0]),
            fmax_hz: Some(fs[fs.len() - 1]),
            df_hz: Some((fs[fs.len() - 1] - fs[0]) / (fs.len() - 1) as f64),
            threads: None,
        },
    })
    .expect("psd");
    assert_eq!(c.frequencies_hz.len(), fs.len());
    let m = fs.len();
    c.frequencies_hz
        .iter()
        .zip(&c.psd_m2_per_hz)
        .enumerate()
        .map(|(i, (&f, &g))| {
            let w = if i == 0 || i + 1 == m { 0.5 } else { 1.0 };
            w * d * (2.0 * PI * f).powi(2) * g
        })
        .sum()
}

/// One band (800 Hz, N = 91, 80 km/h, AW3) recomputed: `Σ_j⟨v_j²⟩` from `psd` under the four
/// wheels (to 1e-9: the same transfer, summed in another order), `Δ` from `decay` (the same
/// bits), `I_v` from `psd` at 199 points along the rail, trapezoid (to 0.2 %: two grids,
/// 423 and 200 intervals, of a smooth integrand; measured 4.6e-4), `σ_r` the cylinder of
/// diameter 0.15 m, and
/// the levels composed as MODEL.md §10 writes them (to 1e-9 dB).
#[test]
fn a_row_is_composed_from_psd_and_decay() {
    let (n, kmh, load) = (91, 80.0, "AW3");
    let df = 4.0;
    let s = noise(&req(
        study("band_hz = [800.0, 800.0]", df, Model::default()),
        n,
        kmh,
        load,
    ))
    .expect("noise")
    .spectrum;
    assert_eq!(s.bands.len(), 1);
    let row = s.bands[0];
    let mut model = Model::default();
    model.layout = sleeper_spacing::physics::model::Layout::new(50.0, n);
    let (lo, hi) = band_edges_hz(800.0);
    let fs = band_grid((800.0, lo, hi), df);
    let xv = model.vehicle_x();
    let wheels: f64 = model
        .vehicle
        .wheelset_offsets()
        .iter()
        .map(|d| band_velocity(&model, n, kmh, load, xv + d, &fs))
        .sum();
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(row.rail_velocity_m2_per_s2, wheels) < 1e-9,
        "{row:?} vs {wheels}"
    );
    let dec = decay(&DecayRequest {
        model: Model::default(),
        sleepers: n,
        positions: None,
        rail_length_m: None,
        threads: None,
    })
    .expect("decay");
    let delta = dec.iter().find(|b| b.band_hz == 800.0).expect("800 Hz");
    assert_eq!(row.decay_db_per_m.to_bits(), delta.decay_db_per_m.to_bits());
    // I_v by direct integration of psd along the rail, an independent grid (h = 0.25 m)
    let m = 200;
    let h = 50.0 / m as f64;
    let iv: f64 = (1..m)
        .map(|k| h * band_velocity(&model, n, kmh, load, k as f64 * h, &fs))
        .sum();
    println!(
        "I_v {:e} (rail grid of {} points) vs direct {iv:e} (199 psd points): {:+.2e}",
        row.rail_velocity_integral_m3_per_s2,
        s.grid_points,
        row.rail_velocity_integral_m3_per_s2 / iv - 1.0
    );
    assert!(
        rel(row.rail_velocity_integral_m3_per_s2, iv) < 2e-3,
        "{row:?} vs {iv}"
    );
    let sigma = cylinder_radiation_ratio(800.0, 0.075);
    assert!(rel(row.sigma_rail, sigma) < 1e-15);
    let lw = 10.0 * (415.0 * 0.15 * sigma * row.rail_velocity_integral_m3_per_s2 / 1e-12).log10();
    assert!((row.rail_lw_db - lw).abs() < 1e-9);
    let est = 8.685_889_638_065_037 / delta.decay_db_per_m * wheels;
    let lwd = 10.0 * (415.0 * 0.15 * sigma * est / 1e-12).log10();
    assert!((row.rail_lw_decay_db - lwd).abs() < 1e-8);
    assert!(row.sleeper_lw_db.is_none());
    assert!((row.total_lw_db - row.rail_lw_db).abs() < 1e-12);
    let lwa = row.total_lw_db + a_weighting_db(800.0).expect("A");
    assert!((s.total_lwa_db - lwa).abs() < 1e-12);
    assert!((a_weighting_db(800.0).expect("A") + 0.8).abs() < 1e-12);
}

/// The sleepers of a two-layer support: `Σ_i⟨v_s,i²⟩ = Σ_i ∫ω²|T|²G_r,i df` with
/// `T = k_s/(k_b − ω²M_s)` from the support's own dynamic stiffness (the pad in series with
/// the sleeper: the pad force `k_s·u_r` moves the sleeper on its layer), `G_r,i` from `psd`
/// at each rail seat (to 1e-9), and the total the energy sum of rail and sleepers.
#[test]
fn sleepers_radiate_on_two_layers() {
    let (n, kmh, load) = (40, 60.0, "AW0");
    let mut model = Model::default();
    let layer = sleeper_spacing::physics::model::SupportLayer {
        sleeper_mass_kg: 140.0,
        stiffness_n_per_m: 1.0e8,
        damping_n_s_per_m: 8.0e4,
        pad_loss_factor: None,
        loss_factor: None,
    };
    model.support.layer = Some(layer.clone());
    let df = 8.0;
    let s = noise(&req(
        study("band_hz = [1000.0, 1000.0]", df, model.clone()),
        n,
        kmh,
        load,
    ))
    .expect("noise")
    .spectrum;
    let row = s.bands[0];
    model.layout = sleeper_spacing::physics::model::Layout::new(50.0, n);
    let (lo, hi) = band_edges_hz(1000.0);
    let fs = band_grid((1000.0, lo, hi), df);
    let d = fs[1] - fs[0];
    let mut sum = 0.0;
    for x in model.layout.sleeper_positions() {
        let c = psd(&PsdRequest {
            model: model.clone(),
            sleepers: n,
            speed_kmh: kmh,
            load: load.into(),
            at_m: Some(x),
            vehicle_at_m: None,
            grid: Grid {
                fmin_hz: Some(fs[0]),
                fmax_hz: Some(fs[fs.len() - 1]),
                df_hz: Some(d),
                threads: None,
            },
        })
        .expect("psd");
        for (i, (&f, &g)) in c.frequencies_hz.iter().zip(&c.psd_m2_per_hz).enumerate() {
            let w = if i == 0 || i + 1 == fs.len() {
                0.5
            } else {
                1.0
            };
            let om = 2.0 * PI * f;
            let ks = model.support.dynamic_stiffness(om);
            let kb = sleeper_spacing::C64::new(
                layer.stiffness_n_per_m - om * om * layer.sleeper_mass_kg,
                om * layer.damping_n_s_per_m,
            );
            sum += w * d * om * om * (ks / kb).norm_sqr() * g;
        }
    }
    let sl = row.sleeper_lw_db.expect("a sleeper level");
    let area = 0.325;
    let a = (area / PI).sqrt();
    let ka = 2.0 * PI * 1000.0 / 343.0 * a;
    let (_, j1, _, _) = sleeper_spacing::numerics::acoustics::bessel_01(2.0 * ka);
    let sigma_s = 1.0 - j1 / ka;
    let want = 10.0 * (415.0 * sigma_s * area * sum / 1e-12).log10();
    assert!((sl - want).abs() < 1e-8, "{sl} vs {want}");
    assert!((row.total_lw_db - db_sum([row.rail_lw_db, sl])).abs() < 1e-12);
}

/// The grid along the rail converges: `I_v` with 12 points per bending wavelength (the
/// default) is within 1e-4 of 24 in every band of the default 500–2000 Hz at N = 91,
/// 80 km/h, and 6 within 1e-3 (measured: at most 1.2e-5 and 2.3e-4).
#[test]
fn rail_grid_converges() {
    let run = |ppw: usize| {
        let s = noise(&req(
            study(
                &format!("points_per_wavelength = {ppw}"),
                4.0,
                Model::default(),
            ),
            91,
            80.0,
            "AW0",
        ))
        .expect("noise")
        .spectrum;
        s.bands
            .iter()
            .map(|b| b.rail_velocity_integral_m3_per_s2)
            .collect::<Vec<_>>()
    };
    let (c6, c12, c24) = (run(6), run(12), run(24));
    for i in 0..c24.len() {
        let e12 = (c12[i] / c24[i] - 1.0).abs();
        let e6 = (c6[i] / c24[i] - 1.0).abs();
        println!("band {i}: |I12/I24 - 1| = {e12:.2e}, |I6/I24 - 1| = {e6:.2e}");
        assert!(e12 < 1e-4 && e6 < 1e-3, "band {i}: {e12} {e6}");
    }
}

/// The decay-rate estimate overstates `I_v` near pinned–pinned on the discretely supported
/// rail (N = 91, 80 km/h, AW0): by less than 1 dB at 800 Hz, more than 2 dB at 1250 Hz and
/// more than 5 dB at 1600 Hz (measured: README, "Rolling noise").
#[test]
fn decay_estimate_overstates_near_pinned_pinned() {
    let s = noise(&req(study("", 1.0, Model::default()), 91, 80.0, "AW0"))
        .expect("noise")
        .spectrum;
    let over = |f: f64| {
        let b = s.bands.iter().find(|b| b.band_hz == f).expect("band");
        println!(
            "{f} Hz: decay estimate - I_v = {:+.2} dB",
            b.rail_lw_decay_db - b.rail_lw_db
        );
        b.rail_lw_decay_db - b.rail_lw_db
    };
    let (a, b, c) = (over(800.0), over(1250.0), over(1600.0));
    assert!(a.abs() < 1.0 && b > 2.0 && c > 5.0, "{a} {b} {c}");
}

/// `sleeper noise --sleepers 91 --speed 80 --load AW3` with `extra` flags.
fn noise_91(extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "noise",
        "--sleepers",
        "91",
        "--speed",
        "80",
        "--load",
        "AW3",
    ];
    args.extend(extra);
    crate::common::sleeper(&args)
}

/// The command line: exactly the contract header, one row per band of the envelope's band,
/// `sleeper_lw_db` empty on the single-layer support, `total_lwa_db` the same on every row;
/// the study's keys act (a width doubles the rail's power: +3.01 dB) and bad input is one
/// line on stderr naming the flag or key, exit 2, nothing on stdout; the bytes do not depend
/// on `--threads`; the envelope's band is the default band (and named when it is too high);
/// `run` refuses a bad `[noise]` key as `noise` does.
#[test]
fn command_line_contract() {
    let (code, out, err) = noise_91(&[]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    // the header, then the worst case's columns at the end
    assert_eq!(
        lines[0],
        "band_hz,rail_velocity_integral_m3_per_s2,rail_velocity_m2_per_s2,decay_db_per_m,\
         sigma_rail,rail_lw_db,rail_lw_decay_db,sleeper_lw_db,total_lw_db,total_lwa_db,\
         worst_speed_kmh,worst_load,worst_position_offset_m,worst_vehicle"
    );
    let rows: Vec<Vec<&str>> = lines[1..].iter().map(|l| l.split(',').collect()).collect();
    let bands: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    assert_eq!(bands, ["500", "630", "800", "1000", "1250", "1600", "2000"]);
    assert!(rows
        .iter()
        .all(|r| r.len() == 14 && r[7].is_empty() && r[9] == rows[0][9]));
    assert!(rows.iter().all(|r| r[10..] == ["80", "AW3", "0", ""]));
    let d = crate::common::scratch("noise", "cli");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).expect("write study");
        p.to_string_lossy().into_owned()
    };
    let wide = write(
        "wide.toml",
        "[noise]\nrail_radiating_width_m = 0.3\nrail_radiation_ratio = [[100.0, 1.0]]\n",
    );
    let unit = write(
        "unit.toml",
        "[noise]\nrail_radiation_ratio = [[100.0, 1.0]]\n",
    );
    let lw = |study: &str| -> f64 {
        let (code, out, err) = noise_91(&["--study", study]);
        assert_eq!(code, 0, "{err}");
        out.lines()
            .nth(1)
            .expect("row")
            .split(',')
            .nth(5)
            .expect("lw")
            .parse()
            .expect("f64")
    };
    assert!((lw(&wide) - lw(&unit) - 10.0 * 2f64.log10()).abs() < 1e-9);
    let bad_band = write("band.toml", "[noise]\nband_hz = [500.0, 2500.0]\n");
    let bad_key = write("key.toml", "[noise]\nradiation = 1.0\n");
    let bad_sigma = write(
        "sigma.toml",
        "[noise]\nrail_radiation_ratio = [[100.0, -1.0]]\n",
    );
    let bad_area = write("area.toml", "[noise]\nsleeper_radiating_area_m2 = 0.0\n");
    for (args, name) in [
        (
            vec!["--sleepers", "91", "--speed", "-80", "--load", "AW3"],
            "--speed",
        ),
        (
            vec!["--sleepers", "1", "--speed", "80", "--load", "AW3"],
            "--sleepers",
        ),
        (
            vec!["--sleepers", "91", "--speed", "80", "--load", "AW9"],
            "--load",
        ),
        (
            vec![
                "--sleepers",
                "91",
                "--speed",
                "80",
                "--load",
                "AW3",
                "--study",
                &bad_band,
            ],
            "noise.band_hz",
        ),
        (
            vec![
                "--sleepers",
                "91",
                "--speed",
                "80",
                "--load",
                "AW3",
                "--study",
                &bad_key,
            ],
            "radiation",
        ),
        (
            vec![
                "--sleepers",
                "91",
                "--speed",
                "80",
                "--load",
                "AW3",
                "--study",
                &bad_sigma,
            ],
            "noise.rail_radiation_ratio[0]",
        ),
        (
            vec![
                "--sleepers",
                "91",
                "--speed",
                "80",
                "--load",
                "AW3",
                "--study",
                &bad_area,
            ],
            "noise.sleeper_radiating_area_m2",
        ),
    ] {
        let mut a = vec!["noise"];
        a.extend(args.iter().copied());
        let (code, out, err) = crate::common::sleeper(&a);
        assert_eq!(code, 2, "{a:?}: {err}");
        assert!(out.is_empty());
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(name), "{a:?}: {err}");
    }
    // the bytes do not depend on the threads; the envelope's band is the default band
    let (code, one, err) = noise_91(&["--threads", "1"]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(one, out);
    let env = write("env.toml", "[envelope]\nband_hz = [800.0, 1250.0]\n");
    let (code, o, err) = noise_91(&["--study", &env]);
    assert_eq!(code, 0, "{err}");
    let b: Vec<&str> = o
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap_or(""))
        .collect();
    assert_eq!(b, ["800", "1000", "1250"]);
    let env_high = write("envhigh.toml", "[envelope]\nband_hz = [500.0, 3000.0]\n");
    let (code, _, err) = noise_91(&["--study", &env_high]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("envelope.band_hz") && err.contains("Euler"),
        "{err}"
    );
    // the study's positions are taken (the worst of two across the bay), and a bad count
    // is refused naming the key
    let pos = write("pos.toml", "[envelope]\npositions = 2\n");
    let (code, o, err) = noise_91(&["--study", &pos]);
    assert_eq!(code, 0, "{err}");
    let offset = o.lines().nth(1).and_then(|l| l.split(',').nth(12));
    let half_bay = (50.0 / 91.0 / 2.0).to_string();
    assert!(
        offset == Some("0") || offset == Some(half_bay.as_str()),
        "{o}"
    );
    let pos = write("pos0.toml", "[envelope]\npositions = 0\n");
    let (code, _, err) = noise_91(&["--study", &pos]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("envelope.positions"), "{err}");
    // `run` reads `[noise]` now (its report section: tests/study/noise_report.rs), and
    // refuses a bad key of it as `noise` does
    let run_out = d.join("out");
    let (code, _, err) =
        crate::common::sleeper(&["run", &bad_area, "--out", &run_out.to_string_lossy()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("noise.sleeper_radiating_area_m2"), "{err}");
    assert!(!run_out.exists());
}
