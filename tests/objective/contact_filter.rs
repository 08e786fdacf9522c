//! The contact filter (`[model.contact] filter`, MODEL.md §10) on the objective: the worst
//! case reads the filtered input of each load, and the certified bound covers the filtered
//! model although the filter itself is not monotone.

use sleeper_spacing::design::objective::{Envelope, Evaluator};
use sleeper_spacing::physics::contact_filter::ContactFilter;
use sleeper_spacing::physics::coupled::Coupled;
use sleeper_spacing::physics::model::Model;

fn filtered() -> Model {
    let mut m = Model::default();
    m.contact.filter = ContactFilter::IsotropicDisc;
    m
}

/// One speed and one load: the objective's peak equals the largest value of the filtered
/// `psd` curve (`Coupled::psd_curve`, exact solves at every frequency) on a 0.005 Hz grid
/// around the peak it reports, within 0.1 % (the sub-grid and Brent polish resolve the comb
/// to far better; the fine grid's own step costs < 0.01 %; measured: equal to the printed
/// digits). The filter matters here: the peak is near 1.29 kHz, where `k·a ≈ 3.2` at
/// 60 km/h (AW3, `a = 6.56 mm`), and the unfiltered objective is more than twice the filtered
/// one.
#[test]
fn objective_reads_the_filtered_input() {
    let model = filtered();
    let env = Envelope {
        speeds_kmh: vec![60.0],
        loads: vec!["AW3".into()],
        ..Envelope::default()
    };
    let n = 84;
    let ev = Evaluator::new(&model, &env).unwrap();
    let r = ev.evaluate_count(n).unwrap();
    let f0 = r.worst.frequency_hz;
    let mut m = model.clone();
    m.layout.sleepers = n;
    let load = m.load("AW3").unwrap().clone();
    let c = Coupled::new(&m, m.vehicle_x(), &[m.observation_x()], &[load]).unwrap();
    let freqs: Vec<f64> = (0..=1200).map(|i| f0 - 3.0 + 0.005 * i as f64).collect();
    let g = c.psd_curve(&m, &freqs, 60.0 / 3.6, 0, 0).unwrap();
    let top = g.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "objective {:e} at {f0} Hz, fine filtered psd {top:e}",
        r.value
    );
    assert!((r.value / top - 1.0).abs() < 1e-3, "{} vs {top}", r.value);
    // and the unfiltered objective is larger by the filter's factor at the peak (> 2×)
    let plain = Evaluator::new(&Model::default(), &env).unwrap();
    let p = plain.evaluate_count(n).unwrap();
    assert!(p.value > 2.0 * r.value, "{} vs {}", p.value, r.value);
}

/// The certified bound with the filter on (70–80 km/h, grid 5 km/h, both end loads) is at
/// least the brute force on a 0.1 km/h grid and at least the certified value, and within
/// 2 % of it: the bound reads the filter's non-increasing majorant, which is the filter
/// itself where the filter falls (its ripple lies at `k·a > 3.8`, where the input is
/// 40 dB down) and so costs nothing in tightness here.
#[test]
fn certified_bound_covers_the_filtered_model() {
    crate::certify::assert_certified_covers_brute_force("filtered", &filtered(), 82);
}
