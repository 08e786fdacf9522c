//! A plan's realisations in one step loop (`Plan::simulate_batch`,
//! `Plan::run_rail_batched_until`): the moving car on a rail profile and on each wheel's own
//! roughness, every realisation with the bits it has alone, whatever the batch.

use std::ops::ControlFlow;

use sleeper_spacing::design::verify_td::batch_for;
use sleeper_spacing::physics::model::Model;
use sleeper_spacing::physics::spectra::{Spectrum, ThirdOctaveBand};
use sleeper_spacing::physics::timedomain::{Config, Plan};

/// 40 sleepers at 0.6 m, the rail's irregularity as the model's default and a wheel
/// roughness of one-third-octave levels (invented for the test), so that each realisation
/// reads the rail profile and four wheel profiles at every step.
fn rough_model() -> Model {
    let mut m = Model::default();
    m.layout.sleepers = 40;
    m.layout.length_m = 24.0;
    m.wheel_roughness = Some(Spectrum::ThirdOctave {
        bands: [0.02, 0.01, 0.005]
            .iter()
            .map(|&wavelength_m| ThirdOctaveBand {
                wavelength_m,
                level_db: -3.0,
            })
            .collect(),
    });
    m
}

/// Three realisations simulated together against each alone: the same histories (every
/// field, the running seat record included); and the rail-only run in batches of 1, 2 and
/// 3 against `run_rail_until`, the same result, its largest seat load the largest of the
/// records after the lead-in.
#[test]
fn batched_realisations_have_each_ones_own_bits() {
    let model = rough_model();
    let cfg = Config {
        speed_m_per_s: 20.0,
        duration_s: 0.12,
        lead_in_s: 0.02,
        segment_s: 0.03,
        realisations: 3,
        seed: 7,
        ..Config::default()
    };
    let plan = Plan::new(&model, &cfg).unwrap();
    let together = plan.simulate_batch(0..3).unwrap();
    let alone: Vec<_> = (0..3).map(|r| plan.simulate(r).unwrap()).collect();
    assert_eq!(together, alone);
    assert_ne!(alone[0].rail, alone[1].rail, "other realisations");
    let go = || ControlFlow::Continue(());
    let base = plan.run_rail_until(&go).unwrap();
    for batch in [1, 2, 3, 5] {
        assert_eq!(
            plan.run_rail_batched_until(&go, batch).unwrap(),
            base,
            "{batch}"
        );
    }
    let start = (cfg.lead_in_s / plan.dt).round() as usize;
    let largest = alone
        .iter()
        .flat_map(|h| h.seat[start..].iter().copied())
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(base.max_rail_seat_load_n, Some(largest));
    assert!(largest > 0.0);
}

/// A study's checks side by side: all of a case's realisations in one loop when there are
/// at least as many cases as threads, else as many loops per case as keep the threads busy
/// (never fewer than one realisation a loop).
#[test]
fn batches_keep_every_thread_busy() {
    assert_eq!(batch_for(4, 12, 2), 4);
    assert_eq!(batch_for(4, 2, 2), 4);
    assert_eq!(batch_for(4, 1, 2), 2);
    assert_eq!(batch_for(4, 1, 8), 1);
    assert_eq!(batch_for(3, 1, 2), 2);
    assert_eq!(batch_for(4, 3, 8), 2);
    assert_eq!(batch_for(1, 0, 0), 1);
}
