//! Time-domain model (MODEL.md §8) against closed forms and against the frequency
//! model where they must agree. Each test prints what it measured (`--nocapture`).

use crate::common::sleeper;

use sleeper_spacing::physics::coupled::Coupled;
use sleeper_spacing::physics::model::{LoadCase, Model};
use sleeper_spacing::physics::timedomain::irregularity::Profile;
use sleeper_spacing::physics::timedomain::rail::{ModalRail, SupportDynamics};
use sleeper_spacing::physics::timedomain::welch::{band_mean, third_octave_centres, Welch};
use sleeper_spacing::physics::timedomain::{
    moving_forces, stability_limit, Config, ContactLaw, Plan, RunResult, Setting, Start,
};
use sleeper_spacing::physics::track::{Factored, Track};
use std::f64::consts::PI;

/// Frýba (Vibration of Solids and Structures under Moving Loads, 1972/1999, §1.1): a constant
/// force `P` entering a simply supported undamped beam at rest at `t = 0` with speed `c`;
/// with `ω = πc/L`, `ω_j = j²ω₁`, `α = ω/ω₁ = c/(2f₁L)`:
/// `w(x,t) = −(2PL³/(π⁴EI)) Σ_j sin(jπx/L)/(j²(j² − α²))·[sin(jωt) − (α/j) sin(ω_j t)]`
/// (downward force, upward `w`). Summed here independently of the crate, 400 terms.
fn fryba(x: f64, t: f64, p: f64, l: f64, ei: f64, m: f64, c: f64) -> f64 {
    let w1 = (PI / l).powi(2) * (ei / m).sqrt();
    let om = PI * c / l;
    let alpha = om / w1;
    let v0 = 2.0 * p * l.powi(3) / (PI.powi(4) * ei);
    let mut s = 0.0;
    for j in 1..=400 {
        let jf = j as f64;
        let wj = jf * jf * w1;
        s += (jf * PI * x / l).sin() / (jf * jf * (jf * jf - alpha * alpha))
            * ((jf * om * t).sin() - alpha / jf * (wj * t).sin());
    }
    -v0 * s
}

/// A moving constant force on the bare simply supported rail: the mid-span deflection
/// history within 1e-3 (of its peak) of Frýba's closed form, and the dynamic amplification
/// (peak / static `PL³/48EI` while the force is on the beam) at α = 0.1 and 0.5, ≈ 1.10 and
/// ≈ 1.71 (Frýba's Fig. 1.3; the closed form here gives 1.0965 and 1.7054).
/// 40 modes: the truncated tail is `Σ_{j>40} 1/j⁴ ≈ 5e-6` of the static sum; Zhai's phase
/// error in mode 1 is `O((ω₁Δt)²) ≈ 1e-6`.
#[test]
fn fryba_moving_force() {
    let (l, ei, m, p) = (10.0, 4.967_852_25e6, 60.64, 1e5);
    let rail = ModalRail::new(l, ei, m, 40, vec![], None).unwrap();
    let f1 = PI / (2.0 * l * l) * (ei / m).sqrt();
    for (alpha, daf_ref) in [(0.1, 1.10), (0.5, 1.71)] {
        let c = alpha * 2.0 * f1 * l;
        let t_end = l / c;
        let (limit, _) = stability_limit(&rail, None);
        let steps = (t_end / (0.8 * limit)).ceil() as usize;
        let dt = t_end / steps as f64;
        let h = moving_forces(&rail, &[-p], &[0.0], c, dt, steps, l / 2.0, Start::Rest).unwrap();
        let mut err: f64 = 0.0;
        let mut peak_cf: f64 = 0.0;
        let mut peak_td: f64 = 0.0;
        for (n, &w) in h.rail.iter().enumerate() {
            let t = n as f64 * dt;
            let cf = fryba(l / 2.0, t, p, l, ei, m, c);
            err = err.max((w - cf).abs());
            peak_cf = peak_cf.max(-cf);
            peak_td = peak_td.max(-w);
        }
        let w_static = p * l.powi(3) / (48.0 * ei);
        let rel = err / peak_cf;
        let (daf_td, daf_cf) = (peak_td / w_static, peak_cf / w_static);
        println!(
            "Frýba α={alpha}: max error {rel:.2e} of peak; DAF time domain {daf_td:.4}, closed form {daf_cf:.4}"
        );
        assert!(rel < 1e-3, "α={alpha}: {rel}");
        assert!((daf_td / daf_cf - 1.0).abs() < 1e-3);
        assert!((daf_td - daf_ref).abs() < 0.01, "α={alpha}: DAF {daf_td}");
    }
}

/// A short supported track for the cheap checks: `n` sleepers at 0.6 m.
fn short_model(n: usize) -> Model {
    let mut m = Model::default();
    m.layout.sleepers = n;
    m.layout.length_m = 0.6 * n as f64;
    m
}

/// A constant force moving slowly (5 m/s, V/a = 8.3 Hz, far below the track resonance and
/// the critical speed) over the discretely supported rail: the deflection under it swings
/// between the static receptance over a sleeper and at mid-span, which the frequency model
/// gives independently (exact dynamic stiffness at ω = 0, `track.rs`). 6N modes (truncation
/// of the static point deflection `≈ PL³/(3π⁴EI M³)`, 1e-4 of it).
#[test]
fn slow_force_swings_between_static_receptances() {
    // the single pad, and pad – sleeper mass – layer (the mass is static-free here)
    for layer in [
        None,
        Some(sleeper_spacing::physics::model::SupportLayer {
            sleeper_mass_kg: 140.0,
            stiffness_n_per_m: 1e8,
            damping_n_s_per_m: 8e4,
            pad_loss_factor: None,
            loss_factor: None,
        }),
    ] {
        slow_force_case(layer);
    }
}

fn slow_force_case(layer: Option<sleeper_spacing::physics::model::SupportLayer>) {
    let mut model = short_model(20);
    let two_layer = layer.is_some();
    model.support.layer = layer;
    let l = model.layout.length_m;
    let rail = ModalRail::from_model(&model, 120).unwrap();
    let p = 1e5;
    let v = 5.0;
    let x_start = 5.1; // over sleeper 9 ((8.5)·0.6)
    let dur = 0.36; // to 6.9 m
    let (limit, _) = stability_limit(&rail, None);
    let steps = (dur / (0.8 * limit)).ceil() as usize;
    let dt = dur / steps as f64;
    let h = moving_forces(
        &rail,
        &[-p],
        &[x_start],
        v,
        dt,
        steps,
        l / 2.0,
        Start::Static,
    )
    .unwrap();
    let track = Track::from_model(&model);
    let exact = |x: f64| {
        let plan = track.plan(&[x]).unwrap();
        let mut f = Factored::empty(&plan);
        f.refactor(0.0).unwrap();
        f.receptance(0, 0).unwrap().re
    };
    let at = |x: f64| {
        let n = ((x - x_start) / (v * dt)).round() as usize;
        h.under[0][n]
    };
    let (x_s, x_m) = (6.3, 6.0);
    let (td_s, td_m) = (at(x_s), at(x_m));
    let (fd_s, fd_m) = (-p * exact(x_s), -p * exact(x_m));
    let swing_td = td_m - td_s;
    let swing_fd = fd_m - fd_s;
    println!(
        "slow force (two-layer {two_layer}): over sleeper {td_s:.5e} vs static {fd_s:.5e} ({:.2e}); mid-span {td_m:.5e} vs {fd_m:.5e} ({:.2e}); swing {swing_td:.4e} vs {swing_fd:.4e} ({:.2e})",
        td_s / fd_s - 1.0,
        td_m / fd_m - 1.0,
        swing_td / swing_fd - 1.0
    );
    assert!((td_s / fd_s - 1.0).abs() < 2e-3);
    assert!((td_m / fd_m - 1.0).abs() < 2e-3);
    assert!((swing_td / swing_fd - 1.0).abs() < 0.05);
    // the swing repeats at V/a: the next sleeper and mid-span give the same values
    assert!((at(6.9) / td_s - 1.0).abs() < 2e-3);
    assert!((at(6.6) / td_m - 1.0).abs() < 2e-3);
    // the largest rail seat load the run records, against the static solve of the same track
    // (physics::statics: the track solver at ω = 0 and statics). Over a sleeper the loaded
    // pad is at its extreme (ẇ = 0): the 2e-3 of the deflections it is the spring force of
    // (measured 2e-6). At mid-span the two loaded pads move, and their dashpots add
    // C_p·ẇ ≈ (C_p/K_p)·V·|w'|/|w| ≈ 0.4 % of the spring force (measured 4.1e-3): 1 %.
    let seat = |x: f64| {
        let n = ((x - x_start) / (v * dt)).round() as usize;
        h.seat[n]
    };
    for (x, tol) in [(x_s, 2e-3), (x_m, 1e-2)] {
        let st = sleeper_spacing::physics::statics::solve(&track, &[(x, p)], &[])
            .unwrap()
            .max_rail_seat_load()
            .value;
        let td = seat(x);
        println!("slow force (two-layer {two_layer}): largest seat load at {x} m {td:.5e} vs static {st:.5e}");
        assert!((td / st - 1.0).abs() < tol, "{x}: {td} vs {st}");
    }
}

/// Undamped, smooth rail, car standing, dropped from rest onto the rail (Hertz contact):
/// the total energy (kinetic + strain + Hertz + gravity) stays constant over 1 s.
/// Zhai's method with ψ = φ = ½ is not symplectic, but its undamped step map has spectral
/// radius exactly 1 below the limit (no numerical dissipation or growth), so the energy
/// error is a bounded oscillation of relative size `O((ωΔt)²)` in the excited modes, not a
/// drift. Bound: 1 % of the energy exchanged (the peak kinetic energy); measured below.
#[test]
fn energy_is_conserved_undamped() {
    let mut model = short_model(50);
    model.support.pad_damping_n_s_per_m = 0.0;
    model.vehicle.primary_damping_n_s_per_m = 0.0;
    model.vehicle.secondary_damping_n_s_per_m = 0.0;
    let cfg = Config {
        setting: Setting::Fixed,
        irregularity: false,
        start: Start::Rest,
        record_energy: true,
        duration_s: 1.0,
        segment_s: 0.05,
        modes: Some(100),
        ..Config::default()
    };
    let plan = Plan::new(&model, &cfg).unwrap();
    let h = plan.simulate(0).unwrap();
    let e0 = h.energy[0];
    let drift = h.energy.iter().fold(0.0_f64, |a, e| a.max((e - e0).abs()));
    let scale = h.kinetic.iter().fold(0.0_f64, |a, &k| a.max(k));
    let end = h.energy[h.energy.len() - 1] - e0;
    let loss: usize = h.loss_steps.iter().sum();
    println!(
        "energy: max |E − E0| = {drift:.3e} J, at 1 s {end:.3e} J, peak kinetic {scale:.3e} J → {:.2e}; loss-of-contact steps {loss}",
        drift / scale
    );
    assert!(drift / scale < 1e-2);
}

/// Band means of two curves (each on its own bins), dB differences per one-third-octave band.
fn band_db(
    (fa, a): (&[f64], &[f64]),
    (fb, b): (&[f64], &[f64]),
    lo: f64,
    hi: f64,
) -> Vec<(f64, f64, usize)> {
    third_octave_centres(lo, hi)
        .into_iter()
        .filter_map(|c| {
            let (ma, n) = band_mean(fa, a, c)?;
            let (mb, _) = band_mean(fb, b, c)?;
            Some((c, 10.0 * (ma / mb).log10(), n))
        })
        .collect()
}

/// Band mean of the Welch estimate against the frequency model's band mean on a 0.1 Hz grid
/// (finer than the wheel-phase comb `V/(x₁ − x₄)` ≈ 0.9 Hz, which the Welch bins average
/// over): (dB, Welch bins in the band).
fn fd_vs_td(coupled: &Coupled, model: &Model, speed: f64, res: &RunResult, c: f64) -> (f64, usize) {
    let (lo, hi) = (c * 10f64.powf(-0.05), c * 10f64.powf(0.05));
    let n = ((hi - lo) / 0.1).floor() as usize;
    let grid: Vec<f64> = (0..n).map(|i| lo + (i as f64 + 0.5) * 0.1).collect();
    let g = coupled.psd_curve(model, &grid, speed, 0, 0).unwrap();
    let fd = g.iter().sum::<f64>() / g.len() as f64;
    let (td, bins) = band_mean(&res.frequencies_hz, &res.rail_psd, c).unwrap();
    (10.0 * (td / fd).log10(), bins)
}

/// `fixed` + `linear`: exactly the frequency model's setting. The Welch PSD of the rail
/// displacement at the observation point equals `Coupled::psd_curve` (exact track) in the
/// one-third-octave band means 500–2000 Hz within ±1 dB. 4 realisations × 1 s (0.1 s lead-in),
/// segments of 4096 steps (≈ 0.09 s, 11 Hz bins), 19 segments each: 76 segments; a band of
/// `B` bins then has a statistical error ≈ 1/√(76·B) (≈ 3.5 % ≈ 0.15 dB at the 500 Hz band's
/// 11 bins, less above), the rest of the ±1 dB is for the modal truncation (3N modes) and the
/// Hann smoothing of the pinned–pinned peak.
#[test]
fn fixed_linear_matches_frequency_domain() {
    let model = Model::default();
    let speed = 60.0 / 3.6;
    let cfg = Config {
        setting: Setting::Fixed,
        contact: ContactLaw::Linear,
        speed_m_per_s: speed,
        realisations: 4,
        ..Config::default()
    };
    let plan = Plan::new(&model, &cfg).unwrap();
    let res = plan.run(&|| {}).unwrap();
    let load = LoadCase::new("AW0", 0.0);
    let coupled =
        Coupled::new(&model, model.vehicle_x(), &[model.observation_x()], &[load]).unwrap();
    let bands: Vec<(f64, f64, usize)> = third_octave_centres(500.0, 2000.0)
        .into_iter()
        .map(|c| (c, fd_vs_td(&coupled, &model, speed, &res, c)))
        .map(|(c, (db, n))| (c, db, n))
        .collect();
    println!(
        "fixed+linear: {} segments, bands (Hz, dB, bins): {bands:.2?}",
        res.segments
    );
    assert!(bands.len() >= 6);
    for (c, db, _) in &bands {
        assert!(db.abs() < 1.0, "{c} Hz: {db} dB");
    }
}

/// The irregularity realisation's sample PSD (Welch over the profile, in space) equals the
/// spectrum's `S_n` in one-third-octave bands inside the realised wavenumber range, within
/// ±0.5 dB (the random-phase method has deterministic amplitudes, so band means scatter less
/// than a Gaussian process: 1/√(segments·bins) ≈ 2 % here).
#[test]
fn irregularity_realisation_has_the_spectrum() {
    let s = sleeper_spacing::physics::spectra::Spectrum::default();
    let (n_lo, n_hi) = (2.0, 80.0);
    let prof = Profile::realise(&s, n_lo, n_hi, 0.0, 200.0, 7, 0).unwrap();
    let mut w = Welch::new(4096, 1.0 / prof.h);
    w.add(&prof.values);
    let psd = w.psd();
    let freqs: Vec<f64> = (0..psd.len()).map(|k| w.frequency(k)).collect();
    let target: Vec<f64> = freqs.iter().map(|&n| s.spatial_psd(n)).collect();
    let bands = band_db((&freqs, &psd), (&freqs, &target), 4.0, 40.0);
    println!(
        "irregularity: {} segments, bands (c/m, dB, bins): {bands:.2?}",
        w.count
    );
    assert!(bands.len() >= 9);
    for (c, db, _) in &bands {
        assert!(db.abs() < 0.5, "{c} cycle/m: {db} dB");
    }
    // interpolation between grid points agrees with the grid (cubic, h = 1/(16 n_hi))
    let mid = prof.at(prof.s0 + 100.5 * prof.h);
    let lin = 0.5 * (prof.values[100] + prof.values[101]);
    assert!((mid - lin).abs() < 0.2 * prof.values.iter().fold(0.0_f64, |a, v| a.max(v.abs())));
}

/// A small moving-car case for the convergence and reproducibility checks: 50 sleepers at
/// 0.6 m on 30 m, 60 km/h, Hertz contact, 0.3 s (0.05 s lead-in).
fn small_moving(modes: usize, dt: Option<f64>, realisations: usize) -> (Plan, RunResult) {
    let model = short_model(50);
    let cfg = Config {
        speed_m_per_s: 60.0 / 3.6,
        duration_s: 0.3,
        lead_in_s: 0.05,
        segment_s: 0.03,
        modes: Some(modes),
        dt_s: dt,
        realisations,
        ..Config::default()
    };
    let plan = Plan::new(&model, &cfg).unwrap();
    let res = plan.run(&|| {}).unwrap();
    (plan, res)
}

/// Step and mode convergence, moving car and Hertz contact: the rail PSD band means and the
/// V/a and 2V/a contact-force lines settle as the modes grow (3N, 5N, 7N, at one common step
/// so that only the modes change) and as the default step (3N) halves. The (2h+1)N rule
/// flags the 2V/a line at 3N modes as unconverged, and it is: 3N gives a fraction of it.
#[test]
fn step_and_mode_convergence() {
    let n = 50;
    let (p7, r7) = small_moving(7 * n, None, 1);
    let (_, r3) = small_moving(3 * n, Some(p7.dt), 1);
    let (_, r5) = small_moving(5 * n, Some(p7.dt), 1);
    let (p3d, r3d) = small_moving(3 * n, None, 1);
    let (_, r3h) = small_moving(3 * n, Some(p3d.dt / 2.0), 1);
    let line = |r: &RunResult, h: usize| r.lines[h - 1].amplitude_n;
    println!(
        "common dt {:.3e} s: V/a line 3N {:.3} 5N {:.3} 7N {:.3} N; 2V/a 3N {:.3} 5N {:.3} 7N {:.3} N",
        p7.dt,
        line(&r3, 1),
        line(&r5, 1),
        line(&r7, 1),
        line(&r3, 2),
        line(&r5, 2),
        line(&r7, 2),
    );
    println!(
        "3N default dt {:.3e} s vs dt/2: V/a {:.3} vs {:.3} N, 2V/a {:.3} vs {:.3} N",
        p3d.dt,
        line(&r3d, 1),
        line(&r3h, 1),
        line(&r3d, 2),
        line(&r3h, 2)
    );
    let psd = |r: &RunResult| (r.frequencies_hz.clone(), r.rail_psd.clone());
    let (f3, g3) = psd(&r3);
    let (f5, g5) = psd(&r5);
    let (f7, g7) = psd(&r7);
    let (fd, gd) = psd(&r3d);
    let (fh, gh) = psd(&r3h);
    let b37 = band_db((&f3, &g3), (&f7, &g7), 500.0, 2000.0);
    let b57 = band_db((&f5, &g5), (&f7, &g7), 500.0, 2000.0);
    let bdt = band_db((&fd, &gd), (&fh, &gh), 500.0, 2000.0);
    println!("rail PSD bands (Hz, dB, bins): 3N vs 7N {b37:.2?}; 5N vs 7N {b57:.2?}; 3N dt vs dt/2 {bdt:.2?}");
    assert!(r3.lines[0].converged && !r3.lines[1].converged);
    assert!(r5.lines[1].converged && !r5.lines[2].converged);
    for (c, db, _) in b57.iter().chain(&b37).chain(&bdt) {
        assert!(db.abs() < 0.5, "{c} Hz: {db} dB");
    }
    // V/a converged at 3N, 2V/a from 5N on; 3N misses most of 2V/a (flagged above)
    assert!((line(&r3, 1) / line(&r7, 1) - 1.0).abs() < 0.01);
    assert!((line(&r5, 1) / line(&r7, 1) - 1.0).abs() < 0.01);
    assert!((line(&r5, 2) / line(&r7, 2) - 1.0).abs() < 0.02);
    assert!(line(&r3, 2) < 0.5 * line(&r7, 2));
    assert!((line(&r3d, 1) / line(&r3h, 1) - 1.0).abs() < 0.01);
    assert!((line(&r3d, 2) / line(&r3h, 2) - 1.0).abs() < 0.05);
}

/// Reproducible by seed on 1 and 2 threads: identical bits.
#[test]
fn reproducible_on_one_and_two_threads() {
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let model = short_model(50);
                let cfg = Config {
                    duration_s: 0.12,
                    lead_in_s: 0.02,
                    segment_s: 0.03,
                    realisations: 3,
                    seed: 42,
                    ..Config::default()
                };
                Plan::new(&model, &cfg).unwrap().run(&|| {}).unwrap()
            })
    };
    let (a, b) = (run(1), run(2));
    let bits = |r: &RunResult| -> Vec<u64> {
        r.rail_psd
            .iter()
            .chain(r.lines.iter().map(|l| &l.amplitude_n))
            .chain(r.contact_psd.iter().flatten())
            .map(|v| v.to_bits())
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
}

/// A loss factor has no time-domain form: refused, naming the field.
#[test]
fn loss_factors_are_refused() {
    let mut m = Model::default();
    m.rail.loss_factor = 0.02;
    let e = Plan::new(&m, &Config::default()).unwrap_err().to_string();
    assert!(e.contains("rail.loss_factor"), "{e}");
    let mut m = Model::default();
    m.support.layer = Some(sleeper_spacing::physics::model::SupportLayer {
        sleeper_mass_kg: 140.0,
        stiffness_n_per_m: 1e8,
        damping_n_s_per_m: 8e4,
        pad_loss_factor: None,
        loss_factor: Some(1.0),
    });
    let e = SupportDynamics::from_model(&m).unwrap_err().to_string();
    assert!(e.contains("support.layer.loss_factor"), "{e}");
}

/// Bad input through the binary: exit 2, one line naming the flag, nothing on stdout,
/// nothing written in `--out`.
#[test]
fn simulate_bad_input() {
    let dir = crate::common::scratch("timedomain", "simulate_bad_input").join("out");
    let d = dir.to_string_lossy().into_owned();
    let base = [
        "simulate",
        "--sleepers",
        "50",
        "--rail-length",
        "30",
        "--speed",
        "60",
        "--load",
        "AW0",
    ];
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["--dt", "1e-3"], "--dt"),
        (vec!["--duration", "0.05"], "--duration"),
        (vec!["--realisations", "0"], "--realisations"),
        (vec!["--duration", "3"], "--rail-length"),
        (vec!["--modes", "0"], "--modes"),
        (vec!["--modes", "100000"], "--modes"),
        (vec!["--duration", "1e9"], "--duration"),
        (vec!["--load", "AW9"], "--load"),
        // refused before any work, naming what the user must change: the irregularity grid
        // of a tiny speed (1e-20 overflowed and panicked; 0.001 named --duration), too few
        // modes for the band (40 on 30 m: top mode 800 Hz), too few sleepers for the default
        // 3N modes (2 failed after simulating, naming vehicle_x)
        (vec!["--speed", "1e-20"], "--speed"),
        (vec!["--speed", "0.001"], "--speed"),
        (vec!["--modes", "40"], "--modes"),
        (vec!["--sleepers", "2"], "--sleepers"),
    ];
    for (extra, flag) in cases {
        let mut args: Vec<&str> = base.to_vec();
        args.extend(extra.iter());
        args.extend(["--out", d.as_str()]);
        let (code, out, err) = sleeper(&args);
        assert_eq!(code, 2, "{extra:?}: {err}");
        assert!(out.is_empty(), "{extra:?}: {out}");
        assert!(err.contains(flag), "{extra:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!dir.exists(), "{extra:?} wrote {d}");
    }
}

/// The CLI contract: stdout header and the `--out` files with their headers.
#[test]
fn simulate_csv_contract() {
    let dir = crate::common::scratch("timedomain", "simulate_csv_contract").join("out");
    let d = dir.to_string_lossy().into_owned();
    let (code, out, err) = sleeper(&[
        "simulate",
        "--sleepers",
        "50",
        "--rail-length",
        "30",
        "--speed",
        "60",
        "--load",
        "AW0",
        "--duration",
        "0.25",
        "--out",
        &d,
    ]);
    assert_eq!(code, 0, "{err}");
    let mut lines = out.lines();
    assert_eq!(
        lines.next(),
        Some("frequency_hz,psd_m2_per_hz,fd_psd_m2_per_hz")
    );
    assert!(lines.count() > 10);
    let time = std::fs::read_to_string(dir.join("time.csv")).unwrap();
    assert!(time.starts_with(
        "time_s,rail_m,contact_n_1,wheel_m_1,contact_n_2,wheel_m_2,contact_n_3,wheel_m_3,contact_n_4,wheel_m_4\n"
    ));
    let lines = std::fs::read_to_string(dir.join("lines.csv")).unwrap();
    assert!(lines.starts_with("harmonic,frequency_hz,amplitude_n,converged\n"));
    assert_eq!(lines.lines().count(), 4);
    assert!(std::fs::read_to_string(dir.join("contact_psd.csv"))
        .unwrap()
        .starts_with("frequency_hz,"));
    let _ = std::fs::remove_dir_all(&dir);
}

/// The binary's output is byte-identical on 1 and 2 rayon threads (realisations run in
/// parallel and are collected in order).
#[test]
fn simulate_output_independent_of_threads() {
    let run = |threads: &str| {
        let out = crate::common::sleeper_cmd()
            .args([
                "simulate",
                "--sleepers",
                "50",
                "--rail-length",
                "30",
                "--speed",
                "60",
                "--load",
                "AW1",
                "--duration",
                "0.2",
                "--realisations",
                "3",
                "--seed",
                "9",
            ])
            .env("RAYON_NUM_THREADS", threads)
            .output()
            .expect("run sleeper");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        out.stdout
    };
    assert_eq!(run("1"), run("2"));
}

/// The step limit of Zhai's method as it was: each rail mode alone on its supports and the
/// four contact springs, with its diagonal damping (the per-element estimate).
fn diagonal_limit(rail: &ModalRail, kc: f64) -> f64 {
    let sup = rail.support.unwrap();
    let c2 = rail.shape_scale().powi(2);
    (0..rail.modes)
        .map(|k| {
            let (mut ks, mut cs) = (0.0, 0.0);
            for i in 0..rail.sleeper_count() {
                let p = rail.shape_at_sleeper(i, k);
                ks += sup.pad_stiffness_n_per_m * p * p;
                cs += sup.pad_damping_n_s_per_m * p * p;
            }
            let w = (rail.omega2[k] + ks + 4.0 * kc * c2).sqrt();
            sleeper_spacing::physics::timedomain::integrate::critical_omega_dt(cs / (2.0 * w)) / w
        })
        .fold(f64::INFINITY, f64::min)
}

/// The step limit holds for the coupled step map (N = 83, linear contact, 0.3 s): the
/// supports couple each rail mode with its partners `2N ± k` (their dashpots act on the
/// sum), so the diagonal limit was too optimistic: at 0.995 × it the run grows without
/// bound (the never-skipped guard stops it naming the step; before, the PSD was 1e296 m²/Hz
/// or infinite with exit 0), and `--dt` at that value is refused naming the limit. At
/// 0.995 × the coupled limit the run stays bounded and its band means agree with the default
/// step (0.8 × the limit) within 1 dB (one 0.3 s realisation, 3 Welch segments, the same
/// irregularity: only the step differs, and with it the bin frequencies `1/(4096·Δt)`, so a
/// band edge takes other bins; the 500 Hz band holds 3, measured −0.54 dB).
#[test]
fn coupled_step_limit_holds() {
    let model = Model::default();
    let base = Config {
        contact: ContactLaw::Linear,
        duration_s: 0.3,
        ..Config::default()
    };
    let plan = Plan::new(&model, &base).unwrap();
    let kc =
        sleeper_spacing::physics::contact::contact_stiffness(&model.contact, &model.vehicle, 0.0);
    let old = diagonal_limit(&plan.rail, kc);
    let new = plan.dt_limit.0;
    println!(
        "step limit: diagonal {old:.5e} s, coupled {new:.5e} s ({})",
        plan.dt_limit.1
    );
    assert!(new < 0.995 * old, "{new} vs {old}");
    // --dt at 0.995 × the old limit is refused, naming the limit
    let e = Plan::new(
        &model,
        &Config {
            dt_s: Some(0.995 * old),
            ..base.clone()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("--dt") && e.contains("the stability limit"),
        "{e}"
    );
    // forced to that step, the integration diverges and fails naming the step
    let mut forced = plan.clone();
    forced.dt = 0.995 * old;
    forced.steps = (base.duration_s / forced.dt).ceil() as usize;
    let e = forced.simulate(0).unwrap_err().to_string();
    println!("forced 0.995 × diagonal limit: {e}");
    assert!(
        e.contains("grew without bound at step") && e.contains("--dt"),
        "{e}"
    );
    // 0.995 × the coupled limit: bounded, and the same PSD as the default step
    let near = Plan::new(
        &model,
        &Config {
            dt_s: Some(0.995 * new),
            ..base.clone()
        },
    )
    .unwrap();
    let r_near = near.run(&|| {}).unwrap();
    let r_def = plan.run(&|| {}).unwrap();
    let bands = band_db(
        (&r_near.frequencies_hz, &r_near.rail_psd),
        (&r_def.frequencies_hz, &r_def.rail_psd),
        500.0,
        2000.0,
    );
    println!("0.995 × coupled limit vs default step (Hz, dB, bins): {bands:.2?}");
    assert!(bands.len() >= 6);
    for (c, db, _) in &bands {
        assert!(db.abs() < 1.0, "{c} Hz: {db} dB");
    }
}

/// Spectral radius of Zhai's linear step map (ψ = φ = ½) for `ẍ + C̃ẋ + K̃x = 0`
/// (mass-normalised), in the scaled state `(x, v·Δt, a_{n−1}·Δt²)` where every entry is
/// O(1) (a similarity: the eigenvalues are those of the unscaled map).
fn step_map_radius(k: &nalgebra::DMatrix<f64>, c: &nalgebra::DMatrix<f64>, dt: f64) -> f64 {
    use nalgebra::DMatrix;
    let m = k.nrows();
    let (psi, phi) = (0.5, 0.5);
    let id = DMatrix::<f64>::identity(m, m);
    let (ak, ac) = (-k * (dt * dt), -c * dt);
    let mut t = DMatrix::<f64>::zeros(3 * m, 3 * m);
    t.view_mut((0, 0), (m, m))
        .copy_from(&(&id + &ak * (0.5 + psi)));
    t.view_mut((0, m), (m, m))
        .copy_from(&(&id + &ac * (0.5 + psi)));
    t.view_mut((0, 2 * m), (m, m)).copy_from(&(&id * -psi));
    t.view_mut((m, 0), (m, m)).copy_from(&(&ak * (1.0 + phi)));
    t.view_mut((m, m), (m, m))
        .copy_from(&(&id + &ac * (1.0 + phi)));
    t.view_mut((m, 2 * m), (m, m)).copy_from(&(&id * -phi));
    t.view_mut((2 * m, 0), (m, m)).copy_from(&ak);
    t.view_mut((2 * m, m), (m, m)).copy_from(&ac);
    t.complex_eigenvalues()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The mass-normalised stiffness and damping of the whole linear system the integrator
/// steps: rail modes (unit mass) on pads (to ground, or to sleeper masses on a layer), and,
/// with `car`, the 10-DOF half vehicle whose wheelsets sit on contact springs `k_c` at `xs`.
fn coupled_system(
    rail: &ModalRail,
    car: Option<(
        &sleeper_spacing::physics::vehicle::VehicleModel,
        f64,
        [f64; 4],
    )>,
) -> (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>) {
    use nalgebra::DMatrix;
    use sleeper_spacing::physics::vehicle::{NDOF, W0};
    let sup = rail.support.unwrap();
    let (m, n) = (rail.modes, rail.sleeper_count());
    let ns = if rail.has_layer() { n } else { 0 };
    let nv = if car.is_some() { NDOF } else { 0 };
    let dim = m + ns + nv;
    let mut k = DMatrix::<f64>::zeros(dim, dim);
    let mut c = DMatrix::<f64>::zeros(dim, dim);
    for a in 0..m {
        k[(a, a)] += rail.omega2[a];
    }
    // a spring (kk) and dashpot (cc) on the extension u·x (u: coefficients over the DOFs)
    fn add(k: &mut DMatrix<f64>, c: &mut DMatrix<f64>, u: &[(usize, f64)], kk: f64, cc: f64) {
        for &(i, ui) in u {
            for &(j, uj) in u {
                k[(i, j)] += kk * ui * uj;
                c[(i, j)] += cc * ui * uj;
            }
        }
    }
    for i in 0..n {
        let mut u: Vec<(usize, f64)> = (0..m).map(|a| (a, rail.shape_at_sleeper(i, a))).collect();
        if let Some(l) = sup.layer {
            let s = 1.0 / l.mass_kg.sqrt();
            u.push((m + i, -s));
            add(
                &mut k,
                &mut c,
                &[(m + i, s)],
                l.stiffness_n_per_m,
                l.damping_n_s_per_m,
            );
        }
        add(
            &mut k,
            &mut c,
            &u,
            sup.pad_stiffness_n_per_m,
            sup.pad_damping_n_s_per_m,
        );
    }
    if let Some((vm, kc, xs)) = car {
        let o = m + ns;
        let s: Vec<f64> = (0..NDOF).map(|i| 1.0 / vm.m[(i, i)].sqrt()).collect();
        for i in 0..NDOF {
            for j in 0..NDOF {
                k[(o + i, o + j)] += vm.k[(i, j)] * s[i] * s[j];
                c[(o + i, o + j)] += vm.c[(i, j)] * s[i] * s[j];
            }
        }
        let mut phi = vec![0.0; m];
        for (jw, &x) in xs.iter().enumerate() {
            rail.shapes_at(x, &mut phi);
            let mut u: Vec<(usize, f64)> = phi.iter().copied().enumerate().collect();
            u.push((o + W0 + jw, -s[W0 + jw]));
            add(&mut k, &mut c, &u, kc, 0.0);
        }
    }
    (k, c)
}

/// The coupled limit against the exact spectral radius of the linear step map of small
/// supported rails (N = 10 on 6 m, 3N modes, the paper's pad and dashpot): the pad to ground;
/// pad – 140 kg sleeper – layer; and the pad to ground with the standing half vehicle on
/// linear contact springs. Every DOF's coupling is assembled in full; the map's spectral
/// radius stays ≤ 1 (within 1e-9 of rounding) at 0.999 × the limit, and exceeds 1 at 0.999 ×
/// the per-element limit of before (pad to ground).
#[test]
fn coupled_limit_bounds_the_step_map() {
    use sleeper_spacing::physics::timedomain::WheelPath;
    let (l, n) = (6.0, 10);
    let m = 3 * n;
    let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * l / n as f64).collect();
    let pad = SupportDynamics {
        pad_stiffness_n_per_m: 5e7,
        pad_damping_n_s_per_m: 7.5e4,
        layer: None,
    };
    let layer = sleeper_spacing::physics::timedomain::rail::Layer {
        mass_kg: 140.0,
        stiffness_n_per_m: 1e8,
        damping_n_s_per_m: 8e4,
    };
    let model = Model::default();
    let vm = sleeper_spacing::physics::vehicle::VehicleModel::new(&model.vehicle, 0.0);
    let kc =
        sleeper_spacing::physics::contact::contact_stiffness(&model.contact, &model.vehicle, 0.0);
    // a wheelbase that fits the 6 m rail: the wheel positions only enter through the springs
    let wheels = [4.6, 3.6, 2.4, 1.4];
    for (name, support, car) in [
        ("pad", pad, false),
        (
            "pad-sleeper-layer",
            SupportDynamics {
                layer: Some(layer),
                ..pad
            },
            false,
        ),
        ("pad + car", pad, true),
    ] {
        let rail = ModalRail::new(l, 4.967_852_25e6, 60.64, m, xs.clone(), Some(support)).unwrap();
        let path = WheelPath {
            x0: wheels,
            travel_m: 0.0,
        };
        let (limit, what) = if car {
            stability_limit(&rail, Some((&vm, kc, &path)))
        } else {
            stability_limit(&rail, None)
        };
        let (k, c) = coupled_system(&rail, car.then_some((&vm, kc, wheels)));
        let radius = |dt: f64| step_map_radius(&k, &c, dt);
        let r_new = radius(0.999 * limit);
        // the exact limit of this map, by bisection (for the record: how tight the bound is)
        let (mut lo, mut hi) = (limit, 1.2 * limit);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if radius(mid) <= 1.0 + 1e-9 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        println!(
            "{name}: N = {n}, M = {m}: coupled limit {limit:.4e} s ({what}), radius at 0.999× \
             {r_new:.9}; exact limit {lo:.4e} s ({:.1} % above)",
            100.0 * (lo / limit - 1.0)
        );
        assert!(r_new <= 1.0 + 1e-9, "{name}: {r_new}");
        if name == "pad" {
            // the per-element (diagonal) limit of before is beyond the coupled map's
            let diag = diagonal_limit(&rail, 0.0);
            let r_diag = radius(0.999 * diag);
            println!("pad: diagonal limit {diag:.4e} s, radius at 0.999× {r_diag:.9}");
            assert!(r_diag > 1.0 + 1e-6, "{r_diag}");
        }
    }
}

/// `--observe rail`: the frequency model's reference of a fixed rail point while the car
/// passes is its PSD at that point averaged over the car positions the analysed record covers
/// (weighted as Welch weights the record), not the car-following one. N = 79, 60 km/h,
/// linear contact, 4 realisations of 1 s: the Welch band means agree with it within ±1.5 dB
/// (measured −1.0…+0.3 dB; the short record's ends, where a wheel passes the point, are the
/// least-averaged part), and the reference differs from the car-following one.
#[test]
fn rail_observation_reference_matches_welch() {
    let mut model = Model::default();
    model.layout.sleepers = 79;
    let load = LoadCase::new("AW0", 0.0);
    let cfg = |observation| Config {
        observation,
        contact: ContactLaw::Linear,
        realisations: 4,
        ..Config::default()
    };
    use sleeper_spacing::design::verify_td::fd_on_welch_bins;
    use sleeper_spacing::physics::timedomain::Observation;
    let plan = Plan::new(&model, &cfg(Observation::OnRail)).unwrap();
    let res = plan.run(&|| {}).unwrap();
    let fd = fd_on_welch_bins(&model, &plan, &load, &res.frequencies_hz).unwrap();
    let with_car = Plan::new(&model, &cfg(Observation::WithCar)).unwrap();
    let fd_car = fd_on_welch_bins(&model, &with_car, &load, &res.frequencies_hz).unwrap();
    let bands = band_db(
        (&res.frequencies_hz, &res.rail_psd),
        (&res.frequencies_hz, &fd.psd),
        500.0,
        2000.0,
    );
    let bands_car = band_db(
        (&res.frequencies_hz, &res.rail_psd),
        (&res.frequencies_hz, &fd_car.psd),
        500.0,
        2000.0,
    );
    println!(
        "observe rail ({} positions): TD vs fixed-point reference {bands:.2?}; vs car-following {bands_car:.2?}",
        fd.positions
    );
    assert!(bands.len() >= 6);
    for (c, db, _) in &bands {
        assert!(db.abs() < 1.5, "{c} Hz: {db} dB");
    }
    let differ = fd
        .psd
        .iter()
        .zip(&fd_car.psd)
        .any(|(a, b)| (a / b - 1.0).abs() > 1e-3);
    assert!(differ, "the fixed-point reference is the car-following one");
}

/// A plan's realisations share one grid and one set of harmonic amplitudes (computed at the
/// first, `Plan::profile`): each realisation has the bits of `Profile::realise_filtered`
/// computing its own, in any order, and realisations differ.
#[test]
fn plan_profiles_are_each_realisations_own() {
    use sleeper_spacing::physics::contact_filter::InputFilter;
    let mut model = Model::default();
    model.layout.sleepers = 40;
    let cfg = Config {
        duration_s: 0.3,
        seed: 9,
        ..Config::default()
    };
    let plan = Plan::new(&model, &cfg).unwrap();
    let v = cfg.speed_m_per_s;
    let s_min = plan.wheel_x0[3];
    let s_max = plan.wheel_x0[0] + v * (plan.steps as f64 + 1.0) * plan.dt;
    let [f_lo, f_hi] = cfg.band_hz;
    let own = |r: u64| {
        Profile::realise_filtered(
            &model.irregularity,
            &InputFilter::NONE,
            0.5 * f_lo / v,
            2.0 * f_hi / v,
            s_min,
            s_max,
            9,
            r,
        )
        .unwrap()
    };
    for r in [2usize, 0, 1, 2] {
        let a = plan.profile(r).unwrap();
        let b = own(r as u64);
        assert_eq!(
            (a.s0.to_bits(), a.h.to_bits()),
            (b.s0.to_bits(), b.h.to_bits())
        );
        assert!(
            a.values.len() == b.values.len()
                && a.values
                    .iter()
                    .zip(&b.values)
                    .all(|(x, y)| x.to_bits() == y.to_bits()),
            "realisation {r}"
        );
    }
    assert_ne!(
        plan.profile(0).unwrap().values,
        plan.profile(1).unwrap().values
    );
}
