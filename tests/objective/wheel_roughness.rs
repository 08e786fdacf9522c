//! Wheel roughness (`[model.wheel_roughness]`, MODEL.md §10) on the objective: the worst case
//! reads the incoherent term on the grid, the sub-grid and the exact polish, and the
//! certified bound covers a brute force with the wheel roughness (and the contact filter) on.

use sleeper_spacing::design::objective::{Envelope, Evaluator};
use sleeper_spacing::physics::contact_filter::ContactFilter;
use sleeper_spacing::physics::coupled::Coupled;
use sleeper_spacing::physics::model::Model;
use sleeper_spacing::physics::spectra::{Spectrum, ThirdOctaveBand};

/// One-third-octave wheel levels, dB re 1 µm, invented for the tests (not a published
/// spectrum): flat at 0 dB from 10 to 2 cm, falling 3 dB a band to 0.315 cm.
fn wheel_model() -> Model {
    let mut levels: Vec<(f64, f64)> = [0.1, 0.08, 0.063, 0.05, 0.04, 0.0315, 0.025, 0.02]
        .iter()
        .map(|&w| (w, 0.0))
        .collect();
    for (i, w) in [0.016, 0.0125, 0.01, 0.008, 0.0063, 0.005, 0.004, 0.00315]
        .iter()
        .enumerate()
    {
        levels.push((*w, -3.0 * (i + 1) as f64));
    }
    Model {
        wheel_roughness: Some(Spectrum::ThirdOctave {
            bands: levels
                .into_iter()
                .map(|(wavelength_m, level_db)| ThirdOctaveBand {
                    wavelength_m,
                    level_db,
                })
                .collect(),
        }),
        ..Model::default()
    }
}

/// One speed and one load: the objective's peak with the wheel roughness equals the largest
/// value of the `psd` curve with it (`Coupled::psd_curve`, exact solves) on a 0.005 Hz grid
/// around the peak it reports, within 0.1 % (as for the rail alone,
/// `objective_reads_the_filtered_input`), and exceeds the rail-only objective (the wheel term
/// adds, and here it is comparable with the rail's).
#[test]
fn objective_reads_the_wheel_term() {
    let model = wheel_model();
    let env = Envelope {
        speeds_kmh: vec![60.0],
        loads: vec!["AW3".into()],
        ..Envelope::default()
    };
    let n = 84;
    let r = Evaluator::new(&model, &env)
        .unwrap()
        .evaluate_count(n)
        .unwrap();
    let f0 = r.worst.frequency_hz;
    let mut m = model.clone();
    m.layout.sleepers = n;
    let load = m.load("AW3").unwrap().clone();
    let c = Coupled::new(&m, m.vehicle_x(), &[m.observation_x()], &[load]).unwrap();
    let freqs: Vec<f64> = (0..=1200).map(|i| f0 - 3.0 + 0.005 * i as f64).collect();
    let g = c.psd_curve(&m, &freqs, 60.0 / 3.6, 0, 0).unwrap();
    let top = g.iter().cloned().fold(0.0, f64::max);
    let plain = Evaluator::new(&Model::default(), &env)
        .unwrap()
        .evaluate_count(n)
        .unwrap();
    eprintln!(
        "wheel roughness: objective {:e} at {f0} Hz, fine psd {top:e}, rail alone {:e}",
        r.value, plain.value
    );
    assert!((r.value / top - 1.0).abs() < 1e-3, "{} vs {top}", r.value);
    assert!(
        r.value > plain.value * 1.05,
        "{} vs {}",
        r.value,
        plain.value
    );
}

/// The certified bound with the wheel roughness and the contact filter on (N = 82,
/// 70–80 km/h, grid 5 km/h, both end loads) is at least the brute force on a 0.1 km/h grid
/// and the certified value, and within 2 % of the value: the wheel term's bound
/// (`Σ_j(|t_j| + e_j)²` times the majorant of the filtered `n·S_w`) closes with the boxes.
/// And with the rail smooth (Sato `A = 1e-40`: the wheel term alone) the same.
#[test]
fn certified_bound_covers_the_wheel_term() {
    let mut filtered = wheel_model();
    filtered.contact.filter = ContactFilter::IsotropicDisc;
    let mut smooth = wheel_model();
    smooth.irregularity = Spectrum::Sato { a: 1e-40 };
    for (name, model) in [("filtered", filtered), ("wheel only", smooth)] {
        crate::certify::assert_certified_covers_brute_force(name, &model, 82);
    }
}
