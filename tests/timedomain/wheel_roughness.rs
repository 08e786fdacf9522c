//! Wheel roughness in the time domain (MODEL.md §10): each wheel rides its own realisation of
//! the wheel spectrum, moving with the wheel, from its own stream of the run's seed. With the
//! rail smooth, the rail PSD of the moving-irregularity run matches the frequency model's
//! incoherent term `Σ_j|t_j|²·G_w`, which it would not if the wheels shared one profile.

use sleeper_spacing::physics::coupled::Coupled;
use sleeper_spacing::physics::model::{LoadCase, Model};
use sleeper_spacing::physics::spectra::{Spectrum, ThirdOctaveBand};
use sleeper_spacing::physics::timedomain::welch::{band_mean, third_octave_centres};
use sleeper_spacing::physics::timedomain::{Config, ContactLaw, Plan, Setting};

/// 50 sleepers at 0.6 m on 30 m (the small case of the time-domain tests), the rail smooth
/// (Sato `A = 1e-40`) and a wheel roughness of one-third-octave levels (invented for the test,
/// not a published spectrum) over 1.6–25 cm wavelength, which 500–2000 Hz reads at 60 km/h.
fn wheel_only() -> Model {
    let mut m = Model::default();
    m.layout.sleepers = 50;
    m.layout.length_m = 30.0;
    m.irregularity = Spectrum::Sato { a: 1e-40 };
    let bands = [0.025, 0.02, 0.016, 0.0125, 0.01, 0.008, 0.0063, 0.005];
    m.wheel_roughness = Some(Spectrum::ThirdOctave {
        bands: bands
            .iter()
            .enumerate()
            .map(|(i, &wavelength_m)| ThirdOctaveBand {
                wavelength_m,
                level_db: -2.0 * i as f64,
            })
            .collect(),
    });
    m
}

/// `fixed` + `linear` with the wheel roughness alone: the Welch PSD of the rail displacement at
/// the observation point against `Coupled::psd_curve` (exact track, `Σ_j|t_j|²·G_w` here) in
/// the one-third-octave band means of 1000–1600 Hz (inside the wheel spectrum's wavenumbers), within ±1 dB (2 realisations × 0.6 s, 0.05 s
/// segments: about 44 segments, so a band of 19–30 bins scatters by about 1/√(44·19) ≈ 0.15 dB;
/// the rest is the modal truncation, 3N modes, as in `fixed_linear_matches_frequency_domain`).
/// Had the wheels one profile, the comb `|Σ_j t_j|²` of four in-phase wheels would differ by
/// several dB. The same seed gives the same bits; another seed other wheels.
#[test]
fn wheel_roughness_alone_matches_the_incoherent_term() {
    let model = wheel_only();
    let speed = 60.0 / 3.6;
    let cfg = Config {
        setting: Setting::Fixed,
        contact: ContactLaw::Linear,
        speed_m_per_s: speed,
        duration_s: 0.6,
        realisations: 2,
        ..Config::default()
    };
    let plan = Plan::new(&model, &cfg).unwrap();
    let res = plan.run(&|| {}).unwrap();
    let load = LoadCase::new("AW0", 0.0);
    let c = Coupled::new(&model, model.vehicle_x(), &[model.observation_x()], &[load]).unwrap();
    let mut bands = Vec::new();
    for centre in third_octave_centres(800.0, 1600.0) {
        let (lo, hi) = (centre * 10f64.powf(-0.05), centre * 10f64.powf(0.05));
        let n = ((hi - lo) / 0.5).floor() as usize;
        let grid: Vec<f64> = (0..n).map(|i| lo + (i as f64 + 0.5) * 0.5).collect();
        let g = c.psd_curve(&model, &grid, speed, 0, 0).unwrap();
        let fd = g.iter().sum::<f64>() / g.len() as f64;
        let (td, bins) = band_mean(&res.frequencies_hz, &res.rail_psd, centre).unwrap();
        bands.push((centre, 10.0 * (td / fd).log10(), bins));
    }
    println!("wheel roughness alone, fixed+linear: bands (Hz, dB, bins) {bands:.2?}");
    assert!(bands.len() >= 3);
    for (c, db, _) in &bands {
        assert!(db.abs() < 1.0, "{c} Hz: {db} dB");
    }
    // reproducible from the seed, and the wheels' own streams change with it
    let again = plan.wheel_profiles(1).unwrap();
    let twice = plan.wheel_profiles(1).unwrap();
    assert_eq!(again.len(), 4);
    for (a, b) in again.iter().zip(&twice) {
        assert!(a
            .values
            .iter()
            .zip(&b.values)
            .all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    let other = Plan::new(&model, &Config { seed: 2, ..cfg }).unwrap();
    let o = other.wheel_profiles(1).unwrap();
    assert!(again[0]
        .values
        .iter()
        .zip(&o[0].values)
        .any(|(x, y)| x.to_bits() != y.to_bits()));
}
