//! Wheel roughness (`[model.wheel_roughness]`, MODEL.md §10) in the coupled response: the
//! incoherent sum `|Σ_j t_j e^{iφ_j}|²·G_rail + Σ_j |t_j|²·G_wheel` against the transfer rows
//! computed here from the receptances by an independent solve, the wheel term alone when the
//! rail is smooth, and the rail velocities of the noise field against `psd`.

use std::f64::consts::PI;

use nalgebra::{Matrix4, Vector4};
use sleeper_spacing::api::{noise, NoiseRequest};
use sleeper_spacing::design::decay::band_edges_hz;
use sleeper_spacing::physics::coupled::Coupled;
use sleeper_spacing::physics::model::{Layout, Model};
use sleeper_spacing::physics::noise::field::band_grid;
use sleeper_spacing::physics::spectra::{Spectrum, ThirdOctaveBand};
use sleeper_spacing::study::spec::StudySpec;
use sleeper_spacing::C64;

/// A measured-looking wheel: one-third-octave levels falling from +2 dB at 10 cm to −16 dB at
/// 0.315 cm wavelength (dB re 1 µm), invented for the tests (not a published spectrum).
pub fn wheel() -> Spectrum {
    let levels = [
        (0.1, 2.0),
        (0.063, 0.0),
        (0.04, -2.0),
        (0.025, -5.0),
        (0.016, -7.0),
        (0.01, -9.0),
        (0.0063, -12.0),
        (0.004, -14.0),
        (0.0025, -16.0),
    ];
    Spectrum::ThirdOctave {
        bands: levels
            .iter()
            .map(|&(wavelength_m, level_db)| ThirdOctaveBand {
                wavelength_m,
                level_db,
            })
            .collect(),
    }
}

fn with_wheel(mut m: Model) -> Model {
    m.wheel_roughness = Some(wheel());
    m
}

/// The transfer rows `t_j`, the rail displacement at `x_o` per unit irregularity at wheel `j`
/// alone, from the track's and the vehicle's receptances: `F = A⁻¹e_j`, `A = α_R + A_W +
/// I/K_H`, solved here by nalgebra's LU (not the crate's Gaussian elimination), and
/// `t_j = −Σ_k α(x_o, x_k)·F_k`.
fn rows_by_hand(c: &Coupled, omega: f64) -> [C64; 4] {
    let mut ws = c.workspace();
    let (ar, ao) = c.track_receptances(&mut ws, omega).unwrap();
    let load = &c.loads[0];
    let aw = load.wheelset_receptance(omega).unwrap();
    let a = Matrix4::from_fn(|i, j| {
        ar[i][j]
            + aw[i][j]
            + if i == j {
                C64::new(1.0 / load.k_h, 0.0)
            } else {
                C64::new(0.0, 0.0)
            }
    });
    let lu = a.lu();
    std::array::from_fn(|j| {
        let f = lu.solve(&Vector4::from_fn(|i, _| {
            C64::new(if i == j { 1.0 } else { 0.0 }, 0.0)
        }));
        let f = f.unwrap();
        -(0..4).map(|k| ao[0][k] * f[k]).sum::<C64>()
    })
}

/// `psd` of the coupled model with a wheel roughness equals, at 40 frequencies over
/// 500–2000 Hz (N = 91, 80 km/h, AW3), `|Σ_j t_j e^{iω(x_j − x_1)/V}|²·G_r + Σ_j|t_j|²·G_w`
/// composed from the rows solved here, to 1e-9 (two LU solves of the same 4×4 system);
/// the wheel term is not the comb (it differs from `|Σ_j t_j e^{iφ_j}|²·G_w` by more than a
/// factor 2 at some frequencies), and the PSD is larger than without the key.
#[test]
fn incoherent_sum_from_the_receptances() {
    let mut model = with_wheel(Model::default());
    model.layout = Layout::new(50.0, 91);
    let v = 80.0 / 3.6;
    let load = model.load("AW3").unwrap().clone();
    let c = Coupled::new(&model, model.vehicle_x(), &[model.observation_x()], &[load]).unwrap();
    let freqs: Vec<f64> = (0..40).map(|i| 500.0 + 37.5 * i as f64 + 0.3).collect();
    let got = c.psd_curve(&model, &freqs, v, 0, 0).unwrap();
    let mut plain = model.clone();
    plain.wheel_roughness = None;
    let without = c.psd_curve(&plain, &freqs, v, 0, 0).unwrap();
    let w = wheel();
    let mut comb_differs = false;
    for (i, &f) in freqs.iter().enumerate() {
        let omega = 2.0 * PI * f;
        let t = rows_by_hand(&c, omega);
        let h: C64 = (0..4)
            .map(|j| t[j] * C64::from_polar(1.0, omega * (c.wheel_x[j] - c.wheel_x[0]) / v))
            .sum();
        let gw = w.temporal_psd(f, v);
        let incoherent: f64 = t.iter().map(|z| z.norm_sqr()).sum::<f64>() * gw;
        let want = h.norm_sqr() * model.irregularity.temporal_psd(f, v) + incoherent;
        assert!(
            (got[i] / want - 1.0).abs() < 1e-9,
            "{f} Hz: {} vs {want}",
            got[i]
        );
        assert!(
            got[i] > without[i],
            "{f} Hz: {} not above {}",
            got[i],
            without[i]
        );
        let comb = h.norm_sqr() * gw;
        comb_differs |= comb > 2.0 * incoherent || comb < 0.5 * incoherent;
    }
    assert!(
        comb_differs,
        "the incoherent term looked like the comb everywhere"
    );
}

/// With the rail smooth (Sato `A = 1e-40`, 32 orders of magnitude below the default), `psd`
/// is the wheel term alone, `Σ_j|t_j|²·G_w` (to 1e-9; the rail's share is below 1e-30 of
/// it), and it scales with the wheel's spectrum: 10 dB more roughness in every band gives
/// 10× the PSD (to 1e-12).
#[test]
fn smooth_rail_leaves_the_wheel_term() {
    let mut model = with_wheel(Model::default());
    model.irregularity = Spectrum::Sato { a: 1e-40 };
    model.layout = Layout::new(50.0, 84);
    let v = 60.0 / 3.6;
    let load = model.load("AW0").unwrap().clone();
    let c = Coupled::new(&model, model.vehicle_x(), &[model.observation_x()], &[load]).unwrap();
    let freqs: Vec<f64> = (0..25).map(|i| 520.0 + 61.0 * i as f64).collect();
    let got = c.psd_curve(&model, &freqs, v, 0, 0).unwrap();
    let mut louder = model.clone();
    if let Some(Spectrum::ThirdOctave { bands }) = &mut louder.wheel_roughness {
        for b in bands.iter_mut() {
            b.level_db += 10.0;
        }
    }
    let loud = c.psd_curve(&louder, &freqs, v, 0, 0).unwrap();
    for (i, &f) in freqs.iter().enumerate() {
        let t = rows_by_hand(&c, 2.0 * PI * f);
        let want = t.iter().map(|z| z.norm_sqr()).sum::<f64>() * wheel().temporal_psd(f, v);
        assert!(
            (got[i] / want - 1.0).abs() < 1e-9,
            "{f} Hz: {} vs {want}",
            got[i]
        );
        assert!((loud[i] / got[i] / 10.0 - 1.0).abs() < 1e-12, "{f} Hz");
    }
}

/// The noise field (MODEL.md §10) takes the incoherent term too: with the wheel roughness on
/// (N = 91, 80 km/h, AW3, the 1000 Hz band), `Σ_j⟨v_j²⟩` under the wheels equals the sum of
/// `∫ω²·G df` of `psd` at the four wheels (to 1e-9), and `I_v` equals `psd` integrated along
/// the rail at 99 points (trapezoid, h = 0.5 m; to 0.5 %, the grid's error measured at 4.6e-4
/// for the rail alone with 199 points); and both exceed the rail's alone.
#[test]
fn noise_velocities_take_the_wheel_term() {
    let (n, kmh, load) = (91, 80.0, "AW3");
    let df = 4.0;
    let mut model = with_wheel(Model::default());
    let run = |m: &Model| {
        let mut s = StudySpec {
            model: m.clone(),
            ..StudySpec::default()
        };
        s.envelope.df_hz = df;
        s.noise = Some(toml::from_str("band_hz = [1000.0, 1000.0]").unwrap());
        noise(&NoiseRequest {
            study: s,
            sleepers: n,
            speed_kmh: kmh,
            load: load.into(),
            threads: None,
        })
        .unwrap()
        .spectrum
        .bands[0]
    };
    let row = run(&model);
    let mut plain = model.clone();
    plain.wheel_roughness = None;
    let rail_only = run(&plain);
    model.layout = Layout::new(50.0, n);
    let (lo, hi) = band_edges_hz(1000.0);
    let fs = band_grid((1000.0, lo, hi), df);
    let band_velocity = |at: f64| crate::noise::band_velocity(&model, n, kmh, load, at, &fs);
    let xv = model.vehicle_x();
    let wheels: f64 = model
        .vehicle
        .wheelset_offsets()
        .iter()
        .map(|d| band_velocity(xv + d))
        .sum();
    let rel = |a: f64, b: f64| (a / b - 1.0).abs();
    assert!(
        rel(row.rail_velocity_m2_per_s2, wheels) < 1e-9,
        "{row:?} vs {wheels}"
    );
    let m = 100;
    let h = 50.0 / m as f64;
    let iv: f64 = (1..m).map(|k| h * band_velocity(k as f64 * h)).sum();
    println!(
        "wheel roughness, 1000 Hz: I_v {:e} vs direct {iv:e}; rail alone {:e}",
        row.rail_velocity_integral_m3_per_s2, rail_only.rail_velocity_integral_m3_per_s2
    );
    assert!(
        rel(row.rail_velocity_integral_m3_per_s2, iv) < 5e-3,
        "{row:?} vs {iv}"
    );
    assert!(row.rail_velocity_integral_m3_per_s2 > rail_only.rail_velocity_integral_m3_per_s2);
    assert!(row.rail_velocity_m2_per_s2 > rail_only.rail_velocity_m2_per_s2);
}
