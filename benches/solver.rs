//! Solver benches (criterion). Numbers go in the README.
//!
//! - `receptance_5pts_n83`: one frequency, the exact 5×5 receptance matrix among 4 wheels and
//!   the observation point, N = 83 (factorise + 5 substitutions).
//! - `psd_curve_exact_1501`: a full PSD curve, 1501 frequencies (500–2000 Hz), one count, one
//!   load, one thread.
//! - `psd_curve_modal_1501`: the same curve with the paper's modal method, 2N modes.

use criterion::{criterion_group, criterion_main, Criterion};
use sleeper_spacing::physics::coupled::{Coupled, TrackMethod};
use sleeper_spacing::physics::model::Model;
use sleeper_spacing::physics::track::{Factored, Track};
use sleeper_spacing::C64;
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    // one thread: faer's dense kernels sequential, as inside the tool's rayon loops
    faer::set_global_parallelism(faer::Par::Seq);
    let model = Model::default();
    let track = Track::from_model(&model);
    let offs = model.vehicle.wheelset_offsets();
    let mut points: Vec<f64> = offs.iter().map(|d| 25.0 + d).collect();
    points.push(25.0);
    let plan = track.plan(&points).unwrap();
    let mut fact = Factored::empty(&plan);
    let srcs: Vec<usize> = (0..5).collect();
    let mut out = vec![vec![C64::new(0.0, 0.0); 5]; 5];
    let mut f = 500.0;
    c.bench_function("receptance_5pts_n83", |b| {
        b.iter(|| {
            f = if f > 2000.0 { 500.0 } else { f + 0.37 };
            fact.refactor(2.0 * std::f64::consts::PI * f).unwrap();
            fact.receptances(&srcs, &srcs, &mut out).unwrap();
            black_box(&out);
        })
    });

    let freqs: Vec<f64> = (0..1501).map(|i| 500.0 + i as f64).collect();
    let load = model.loads.0[0].clone();
    let exact = Coupled::new(&model, 25.0, &[25.0], std::slice::from_ref(&load)).unwrap();
    let mut g = c.benchmark_group("psd_curve");
    g.sample_size(10);
    g.bench_function("exact_1501", |b| {
        b.iter(|| black_box(exact.psd_curve(&model, &freqs, 80.0 / 3.6, 0, 0).unwrap()))
    });
    let modal = Coupled::new(&model, 25.0, &[25.0], &[load])
        .unwrap()
        .with_method(&track, TrackMethod::Modal { modes: 166 })
        .unwrap();
    g.bench_function("modal_2n_1501", |b| {
        b.iter(|| black_box(modal.psd_curve(&model, &freqs, 80.0 / 3.6, 0, 0).unwrap()))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
