//! The frequency model's reference on the Welch bins: the Hann kernel, the car positions it
//! averages, its interpolated transfer rows.

use crate::common::sleeper;
use sleeper_spacing::physics::model::{LoadCase, Model};
use sleeper_spacing::physics::timedomain::welch::Welch;
use sleeper_spacing::physics::timedomain::{Config, Plan};
use std::f64::consts::PI;

/// The Welch estimate's expectation is the PSD convolved with the Hann window's spectral
/// kernel, not its box average over the bin. A random-phase signal with a line spectrum of
/// known amplitudes (a sharp peak, half-width 0.1 bin, on a floor 30 dB below) estimated
/// over 8191 segments (scatter ≈ 1/√8191 ≈ 1.1 % ≈ 0.05 dB per bin): the kernel gives every
/// bin within ±4 bins of the peak within 0.2 dB; the box average is off by more than 1 dB at
/// the peak's bin.
#[test]
fn welch_expectation_is_the_hann_kernel() {
    use sleeper_spacing::design::verify_td::{hann_kernel, welch_expectation};
    use sleeper_spacing::numerics::fft::fft_in_place;
    use sleeper_spacing::numerics::rng::SplitMix64;
    use sleeper_spacing::C64;
    let (fs, seg, p) = (4096.0, 256usize, 1usize << 20);
    let bin = fs / seg as f64;
    let (f0, gamma) = (1000.0 + 0.3 * bin, 0.1 * bin);
    let g = |f: f64| 1e-3 + 1.0 / (1.0 + ((f - f0) / gamma).powi(2));
    let df = fs / p as f64;
    let mut rng = SplitMix64::stream(3, 0, 11);
    let mut c = vec![C64::new(0.0, 0.0); p];
    for (i, ci) in c.iter_mut().enumerate().take(p / 2).skip(1) {
        let th = 2.0 * PI * rng.uniform();
        let a = (2.0 * g(i as f64 * df) * df).sqrt();
        *ci = C64::new(a * th.cos(), a * th.sin());
    }
    fft_in_place(&mut c, true);
    let x: Vec<f64> = c.iter().map(|z| z.re).collect();
    let mut w = Welch::new(seg, fs);
    w.add(&x);
    let est = w.psd();
    let sub = 64;
    let kernel = hann_kernel(seg, sub, 4);
    let k0 = (f0 / bin).round() as usize;
    let bins: Vec<usize> = (k0 - 4..=k0 + 4).collect();
    let first = bins[0] as f64 * bin - 4.0 * bin;
    let fine: Vec<f64> = (0..(bins.len() + 8) * sub)
        .map(|j| g(first + j as f64 * bin / sub as f64))
        .collect();
    let centres: Vec<usize> = (0..bins.len()).map(|i| (i + 4) * sub).collect();
    let exp = welch_expectation(&kernel, &fine, 0, &centres);
    let mut worst: f64 = 0.0;
    for (i, &k) in bins.iter().enumerate() {
        let db = 10.0 * (est[k] / exp[i]).log10();
        worst = worst.max(db.abs());
    }
    let fk = k0 as f64 * bin;
    let box_mean = (0..sub)
        .map(|s| g(fk - 0.5 * bin + (s as f64 + 0.5) * bin / sub as f64))
        .sum::<f64>()
        / sub as f64;
    let box_db = 10.0 * (est[k0] / box_mean).log10();
    println!(
        "{} segments: kernel worst {worst:.3} dB over 9 bins; box at the peak bin {box_db:.2} dB",
        w.count
    );
    assert!(worst < 0.2, "{worst}");
    assert!(box_db.abs() > 1.0, "{box_db}");
}

/// The moving car's reference averages enough positions: raised from 8 until doubling moves
/// the band mean by less than 0.1 dB (N = 79 needs 32–64: 8 overstated its mean by 1.1 dB),
/// the count in `summary.csv`.
#[test]
fn reference_positions_are_raised_to_convergence() {
    let dir = crate::common::scratch("timedomain", "reference_positions").join("out");
    let d = dir.to_string_lossy().into_owned();
    let (code, out, err) = sleeper(&[
        "simulate",
        "--sleepers",
        "79",
        "--speed",
        "60",
        "--load",
        "AW0",
        "--duration",
        "0.3",
        "--out",
        d.as_str(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("frequency_hz,psd_m2_per_hz,fd_psd_m2_per_hz\n"));
    let summary = std::fs::read_to_string(dir.join("summary.csv")).unwrap();
    let value = |key: &str| {
        summary
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{key},")))
            .unwrap_or_else(|| panic!("{key} missing: {summary}"))
            .to_string()
    };
    let positions: usize = value("fd_positions").parse().unwrap();
    println!("N = 79: {positions} positions");
    assert!(positions >= 32, "{positions}");
    assert_eq!(value("fd_positions_converged"), "true");
    assert_eq!(value("psd_converged"), "true");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The Hann kernel, several offsets side by side, against one offset at a time by the same
/// rotation recurrence (bit for bit) and against the direct sum `|Σ_i w_i e^{−2πiui/n}|²`
/// with each phase from libm (to 1e-9 of the kernel's peak `(n/2)²`), for kernel lengths
/// that fill the last group of offsets and that do not.
#[test]
fn hann_kernel_side_by_side_is_one_at_a_time() {
    use sleeper_spacing::design::verify_td::hann_kernel;
    for (seg, sub, half) in [
        (256usize, 7usize, 4usize),
        (64, 4, 3),
        (4096, 3, 4),
        (16, 1, 1),
    ] {
        let k = hann_kernel(seg, sub, half);
        assert_eq!(k.len(), half * sub + 1);
        let window: Vec<f64> = (0..seg)
            .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / seg as f64).cos())
            .collect();
        for (m, &km) in k.iter().enumerate() {
            let u = m as f64 / sub as f64;
            let (si, co) = (-2.0 * PI * u / seg as f64).sin_cos();
            let (mut zr, mut zi, mut sr, mut sim) = (1.0, 0.0, 0.0, 0.0);
            for &w in &window {
                sr += w * zr;
                sim += w * zi;
                let nr = zr * co - zi * si;
                zi = zr * si + zi * co;
                zr = nr;
            }
            assert_eq!(
                km.to_bits(),
                (sr * sr + sim * sim).to_bits(),
                "seg {seg} m {m}"
            );
            // direct sum with exact phases
            let (mut dr, mut di) = (0.0, 0.0);
            for (i, &w) in window.iter().enumerate() {
                let a = -2.0 * PI * u * i as f64 / seg as f64;
                dr += w * a.cos();
                di += w * a.sin();
            }
            let direct = dr * dr + di * di;
            let scale = (seg as f64 / 2.0).powi(2);
            assert!(
                (km - direct).abs() <= 1e-9 * scale,
                "seg {seg} m {m}: {km} vs {direct}"
            );
        }
    }
}

/// The frequency reference on the Welch bins with its transfer rows solved on a 1 Hz grid
/// and interpolated (the default) against the rows solved at every point of its fine grid:
/// the car running with the observation point at the depot line's 25 km/h (fine grid about
/// 0.1 Hz, ten fine points a coarse interval), 80 km/h (three) and 120 km/h (two), on the default study's
/// best count (91) and its most resonant one (79): every bin within 0.01 dB (measured at most
/// 2e-3 dB, N = 79 at 80 km/h), the same positions; and the exact path where the fine grid
/// is already coarse enough (180 km/h: the same bits).
#[test]
fn fd_reference_rows_interpolated_match_rows_solved_everywhere() {
    use sleeper_spacing::design::verify_td::{fd_on_welch_bins, fd_on_welch_bins_rows_at};
    let load = LoadCase::new("AW0", 0.0);
    for (n, kmh) in [
        (91usize, 25.0),
        (79, 25.0),
        (79, 80.0),
        (91, 120.0),
        (91, 180.0),
    ] {
        let mut model = Model::default();
        model.layout.sleepers = n;
        let cfg = Config {
            speed_m_per_s: kmh / 3.6,
            duration_s: 0.5,
            ..Config::default()
        };
        let plan = Plan::new(&model, &cfg).unwrap();
        let bin = 1.0 / (plan.segment as f64 * plan.dt);
        let freqs: Vec<f64> = (1..)
            .map(|k| k as f64 * bin)
            .skip_while(|&f| f < 500.0)
            .take_while(|&f| f <= 2000.0)
            .collect();
        let fast = fd_on_welch_bins(&model, &plan, &load, &freqs).unwrap();
        let exact = fd_on_welch_bins_rows_at(&model, &plan, &load, &freqs, 0.0).unwrap();
        assert_eq!(fast.positions, exact.positions);
        let worst = fast
            .psd
            .iter()
            .zip(&exact.psd)
            .map(|(a, b)| (10.0 * (a / b).log10()).abs())
            .fold(0.0, f64::max);
        println!(
            "N = {n}, {kmh} km/h: {} bins, largest difference {worst:.2e} dB",
            freqs.len()
        );
        assert!(worst < 0.01, "N = {n}, {kmh} km/h: {worst} dB");
        if kmh > 150.0 {
            assert_eq!(fast.psd, exact.psd, "the exact path at a coarse fine grid");
        }
    }
}
