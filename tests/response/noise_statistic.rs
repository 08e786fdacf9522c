//! The worst A-weighted sound power over the envelope (`worst_noise`, MODEL.md §10) against
//! `noise_spectra` called by hand for every car, position, load and speed: each case's total
//! the hand spectrum's, the worst the largest of them with its spectrum band for band, and
//! the mean over positions the energy mean of the hand totals; and the bases of the fields
//! (the load- and speed-independent part of their solves) shared between fields and
//! envelopes without changing a bit.

use sleeper_spacing::design::noise::NoiseSpectrum;
use sleeper_spacing::design::noise::{noise_bands, noise_spectra, noise_spectra_positions};
use sleeper_spacing::design::objective::{worst_noise, Envelope, PositionStat};
use sleeper_spacing::physics::fleet::preset;
use sleeper_spacing::physics::model::Model;
use sleeper_spacing::physics::noise::field::band_grid;
use sleeper_spacing::physics::noise::NoiseSettings;

/// Two cars, two positions across the bay, two loads and two speeds, three bands at 4 Hz:
/// the smallest envelope with every kind of case.
fn envelope() -> Envelope {
    Envelope {
        speeds_kmh: vec![40.0, 80.0],
        loads: vec!["AW0".into(), "AW3".into()],
        band_hz: [800.0, 1250.0],
        df_hz: 4.0,
        positions: 2,
        vehicles: vec!["metro-a".into(), "metro-b".into()],
        ..Envelope::default()
    }
}

/// The hand computation: per car, position, load and speed, the spectra of one load on the
/// model with that car at the positions' car centres, in `worst_noise`'s case order. The
/// positions are solved together (`noise_spectra_positions`: one plan of every position's
/// wheels, the plan `worst_noise` solves, so its bits); that they are each position's own
/// `noise_spectra` to round-off is `one_plan_of_every_position_agrees_with_each`.
fn by_hand(model: &Model, env: &Envelope) -> Vec<(String, f64, String, f64, Vec<f64>, f64)> {
    let settings = NoiseSettings::default();
    let bands = noise_bands(model, env.band_hz, "envelope.band_hz").expect("bands");
    let a = model.layout.spacing();
    let offsets: Vec<f64> = (0..env.positions)
        .map(|p| a * p as f64 / env.positions as f64)
        .collect();
    let mut out = Vec::new();
    for car in &env.vehicles {
        let c = preset(car).expect("preset");
        let mut m = model.clone();
        m.vehicle = c.vehicle.clone();
        let xs: Vec<f64> = offsets.iter().map(|off| m.vehicle_x() + off).collect();
        let speeds: Vec<f64> = env.speeds_kmh.iter().map(|v| v / 3.6).collect();
        let per_load: Vec<Vec<Vec<NoiseSpectrum>>> = env
            .loads
            .iter()
            .map(|load| {
                let l = c.loads.iter().find(|l| &l.name == load).expect("load");
                noise_spectra_positions(&m, &settings, &xs, l, &speeds, &bands, env.df_hz)
                    .expect("noise_spectra_positions")
            })
            .collect();
        for (p, off) in offsets.iter().enumerate() {
            for (load, s) in env.loads.iter().zip(&per_load) {
                for (v, sp) in env.speeds_kmh.iter().zip(&s[p]) {
                    let rows = sp.bands.iter().map(|b| b.total_lw_db).collect();
                    out.push((car.clone(), *off, load.clone(), *v, rows, sp.total_lwa_db));
                }
            }
        }
    }
    out
}

/// One field of every car position's wheels (`noise_spectra_positions`, what `worst_noise`
/// solves: one factorisation per frequency for all positions) against each position's own
/// field (`noise_spectra`): the same model on another plan's nodes (the other positions'
/// wheels split the rail's segments), so equal to round-off: every band's velocities to
/// 1e-9 relative (measured at most 1e-11 on the default study's noise tables) and the
/// levels to 1e-8 dB, on a two-layer support with a wheel roughness and 3 positions.
#[test]
fn one_plan_of_every_position_agrees_with_each() {
    let model = layered_rough_model(60);
    let settings = NoiseSettings::default();
    let bands = noise_bands(&model, [800.0, 1000.0], "band").expect("bands");
    let a = model.layout.spacing();
    let xs: Vec<f64> = (0..3)
        .map(|p| model.vehicle_x() + a * p as f64 / 3.0)
        .collect();
    let load = model.load("AW3").expect("load").clone();
    let speeds = [10.0, 22.0];
    let df = 8.0;
    let all = noise_spectra_positions(&model, &settings, &xs, &load, &speeds, &bands, df)
        .expect("positions");
    assert_eq!(all.len(), 3);
    let rel = |x: f64, y: f64| ((x - y) / y).abs();
    for (p, &x) in xs.iter().enumerate() {
        let own = noise_spectra(&model, &settings, x, &load, &speeds, &bands, df).expect("own");
        assert_eq!(all[p].len(), own.len());
        for (s, o) in all[p].iter().zip(&own) {
            assert!((s.total_lwa_db - o.total_lwa_db).abs() < 1e-8);
            for (b, c) in s.bands.iter().zip(&o.bands) {
                let v = rel(
                    b.rail_velocity_integral_m3_per_s2,
                    c.rail_velocity_integral_m3_per_s2,
                );
                let w = rel(b.rail_velocity_m2_per_s2, c.rail_velocity_m2_per_s2);
                assert!(
                    v < 1e-9 && w < 1e-9,
                    "position {p}, {} Hz: {v:e} {w:e}",
                    b.band_hz
                );
                let (sl, so) = (
                    b.sleeper_lw_db.expect("sleeper"),
                    c.sleeper_lw_db.expect("x"),
                );
                assert!((sl - so).abs() < 1e-8, "{sl} {so}");
            }
        }
    }
    // the positions differ (the test is not one position three times)
    assert!((all[0][0].total_lwa_db - all[1][0].total_lwa_db).abs() > 1e-6);
}

/// Every case's total is the hand spectrum's (the same solves, bit for bit: one field per
/// position serves the loads and speeds the hand calls take one load at a time, and the
/// per-frequency work of one (load, speed) does not depend on the others), the worst is
/// the largest of them, with its spectrum's bands.
#[test]
fn worst_is_the_largest_hand_case() {
    let mut model = Model::default();
    model.layout.sleepers = 91;
    let env = envelope();
    let bands = noise_bands(&model, env.band_hz, "envelope.band_hz").expect("bands");
    let w = worst_noise(&model, &NoiseSettings::default(), &env, &bands).expect("worst");
    let hand = by_hand(&model, &env);
    assert_eq!(w.cases.len(), 16);
    assert_eq!(w.cases.len(), hand.len());
    for (c, h) in w.cases.iter().zip(&hand) {
        assert_eq!(c.vehicle, h.0);
        assert_eq!(c.position_offset_m.to_bits(), h.1.to_bits());
        assert_eq!(c.load, h.2);
        assert_eq!(c.speed_kmh.to_bits(), h.3.to_bits());
        assert_eq!(c.total_lwa_db.to_bits(), h.5.to_bits(), "{c:?}");
    }
    let top = hand
        .iter()
        .max_by(|a, b| a.5.total_cmp(&b.5))
        .expect("cases");
    assert_eq!(w.total_lwa_db.to_bits(), top.5.to_bits());
    assert_eq!(w.total_lwa_db.to_bits(), w.spectrum.total_lwa_db.to_bits());
    assert_eq!(
        (w.vehicle.as_str(), w.load.as_str(), w.speed_kmh),
        (top.0.as_str(), top.2.as_str(), top.3)
    );
    assert_eq!(w.position_offset_m, Some(top.1));
    let rows: Vec<f64> = w.spectrum.bands.iter().map(|b| b.total_lw_db).collect();
    assert_eq!(rows, top.4);
    // the cars differ, so the fleet is not one car twice
    let cars: Vec<f64> = ["metro-a", "metro-b"]
        .iter()
        .map(|n| {
            hand.iter()
                .filter(|h| h.0 == *n)
                .map(|h| h.5)
                .fold(f64::NEG_INFINITY, f64::max)
        })
        .collect();
    assert!((cars[0] - cars[1]).abs() > 1e-3, "{cars:?}");
}

/// `position_stat = "mean"`: per car, load and speed the energy mean over the positions of
/// the hand totals, in dB, and the worst of those (to 1e-9 dB: the mean of the velocities
/// composed once against the mean of the composed powers, a few roundings apart); no
/// position is reported.
#[test]
fn mean_over_positions_is_an_energy_mean() {
    let mut model = Model::default();
    model.layout.sleepers = 91;
    let env = Envelope {
        position_stat: PositionStat::Mean,
        vehicles: vec!["metro-a".into()],
        loads: vec!["AW3".into()],
        ..envelope()
    };
    let bands = noise_bands(&model, env.band_hz, "envelope.band_hz").expect("bands");
    let w = worst_noise(&model, &NoiseSettings::default(), &env, &bands).expect("worst");
    let hand = by_hand(&model, &env);
    let mut best = f64::NEG_INFINITY;
    for v in &env.speeds_kmh {
        let powers: Vec<f64> = hand
            .iter()
            .filter(|h| h.3 == *v)
            .map(|h| 10f64.powf(h.5 / 10.0))
            .collect();
        assert_eq!(powers.len(), 2);
        best = best.max(10.0 * (powers.iter().sum::<f64>() / 2.0).log10());
    }
    assert!(
        (w.total_lwa_db - best).abs() < 1e-9,
        "{} {best}",
        w.total_lwa_db
    );
    assert_eq!(w.position_offset_m, None);
    // the mean is below the worst position of its case and above the best
    let worst_single = hand.iter().map(|h| h.5).fold(f64::NEG_INFINITY, f64::max);
    assert!(w.total_lwa_db <= worst_single + 1e-12);
}

/// The statistic `sound-power-a` through the evaluator: one case is `sleeper noise`'s
/// `total_lwa_db` bit for bit, and over speeds and loads the value is the largest of the
/// per-case levels (`grid[p][l][s]`), each the worst_noise case's; no bound.
#[test]
fn statistic_is_the_noise_total() {
    use sleeper_spacing::api::{noise, NoiseRequest};
    use sleeper_spacing::design::objective::{Evaluator, Statistic};
    use sleeper_spacing::study::spec::StudySpec;
    let model = Model::default();
    let one = Envelope {
        statistic: Statistic::SoundPowerA,
        speeds_kmh: vec![80.0],
        loads: vec!["AW3".into()],
        noise: Some(NoiseSettings::default()),
        ..Envelope::default()
    };
    let r = Evaluator::new(&model, &one)
        .expect("evaluator")
        .evaluate_count(91)
        .expect("evaluate");
    let cli = noise(&NoiseRequest {
        study: StudySpec::default(),
        sleepers: 91,
        speed_kmh: 80.0,
        load: "AW3".into(),
        threads: None,
    })
    .expect("noise");
    assert_eq!(r.value.to_bits(), cli.total_lwa_db.to_bits());
    assert_eq!(r.worst_upper_bound, None);
    let env = Envelope {
        speeds_kmh: vec![40.0, 80.0],
        loads: vec!["AW0".into(), "AW3".into()],
        band_hz: [800.0, 1250.0],
        df_hz: 4.0,
        ..one
    };
    let r = Evaluator::new(&model, &env)
        .expect("evaluator")
        .evaluate_count(91)
        .expect("evaluate");
    let mut m91 = model.clone();
    m91.layout.sleepers = 91;
    let bands = noise_bands(&m91, env.band_hz, "envelope.band_hz").expect("bands");
    let w = worst_noise(&m91, &NoiseSettings::default(), &env, &bands).expect("worst");
    let flat: Vec<f64> = r.grid[0].iter().flatten().copied().collect();
    let cases: Vec<f64> = w.cases.iter().map(|c| c.total_lwa_db).collect();
    assert_eq!(flat, cases);
    let max = flat.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(r.value.to_bits(), max.to_bits());
    assert_eq!(
        (r.worst.load.as_str(), r.worst.speed_kmh),
        (w.load.as_str(), w.speed_kmh)
    );
}

/// dB arithmetic of a dB statistic: the margin is added in dB (a level just inside and
/// just outside 0.5 dB of the best), a pattern's gain is the difference of the levels; the
/// linear statistics keep the ratio forms.
#[test]
fn margins_and_gains_are_in_db() {
    use sleeper_spacing::design::objective::Statistic;
    let s = Statistic::SoundPowerA;
    let limit = s.within(100.0, 0.5);
    // just inside and just outside 0.5 dB of the best
    assert!(100.49 <= limit);
    assert!(100.51 > limit);
    assert!((s.gain_db(101.0, 99.5) - 1.5).abs() < 1e-12);
    assert!((Statistic::Peak.within(2.0, 0.1) - 2.2).abs() < 1e-12);
    assert!((Statistic::Peak.gain_db(10.0, 1.0) - 10.0).abs() < 1e-12);
    assert!((Statistic::BandRms.gain_db(10.0, 1.0) - 20.0).abs() < 1e-12);
    assert_eq!(s.unit(), "db_a_re_1pw");
    assert_eq!(s.unit_label(), "dB(A) re 1 pW");
}

/// Bad inputs with the noise statistic are refused naming the key or flag, exit 2, nothing
/// on stdout: `--certify` (no bound is derived), a relative `margin` (the rule is
/// `margin_db`), `margin_db` with a linear statistic, load weights, and the time-domain
/// check.
#[test]
fn bad_inputs_are_refused() {
    let d = crate::common::scratch("noise_statistic", "bad");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).expect("write study");
        p.to_string_lossy().into_owned()
    };
    let env = "[envelope]\nstatistic = \"sound_power_a\"\nspeeds_kmh = [80.0]\n";
    let margin = write(
        "margin.toml",
        &format!("{env}[[line_types]]\nname = \"a\"\nmargin = 0.2\n"),
    );
    let margin_db = write(
        "margin_db.toml",
        "[[line_types]]\nname = \"a\"\nmargin_db = 0.5\n",
    );
    let weights = write(
        "weights.toml",
        &format!("{env}loads = [\"AW0\", \"AW3\"]\nload_weights = [1.0, 1.0]\n"),
    );
    let td = write(
        "td.toml",
        &format!("{env}[verify]\ntime_domain = {{ realisations = 1 }}\n"),
    );
    for (args, name) in [
        (
            vec![
                "sweep",
                "--sleepers",
                "90..91",
                "--statistic",
                "sound-power-a",
                "--certify",
                "0.01",
            ],
            "--certify",
        ),
        (
            vec!["sweep", "--sleepers", "90..91", "--study", &margin],
            "line_types[0].margin",
        ),
        (
            vec!["sweep", "--sleepers", "90..91", "--study", &margin_db],
            "line_types[0].margin_db",
        ),
        (
            vec!["sweep", "--sleepers", "90..91", "--study", &weights],
            "load_weights",
        ),
        (
            vec!["sweep", "--sleepers", "90..91", "--study", &td],
            "verify.time_domain",
        ),
    ] {
        let (code, out, err) = crate::common::sleeper(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty(), "{args:?}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(name), "{args:?}: {err}");
    }
}

/// A basis (`NoiseField::basis`) serves every field of its key whatever the field's loads
/// and speeds: a field of two other loads solved from the basis of a one-load field gives
/// its own band velocities bit for bit (the `Debug` text of every float is its shortest
/// round-trip form, so equal text is equal bits), on a two-layer support with a wheel
/// roughness (the sleepers' Gram and the wheel branch read the basis too); a field at
/// another car position, or the same field on another band grid, has another key, and a
/// basis of another key is refused.
#[test]
fn a_basis_serves_other_loads_bit_for_bit() {
    use sleeper_spacing::physics::model::LoadCase;
    use sleeper_spacing::physics::noise::NoiseField;
    use sleeper_spacing::physics::track::Track;
    let model = layered_rough_model(40);
    let track = Track::from_model(&model);
    let bands = noise_bands(&model, [1000.0, 1000.0], "band").expect("bands");
    let (top, df, ppw) = (bands[0].2, 8.0, 4);
    let x = model.vehicle_x();
    let loads = |names: &[&str]| -> Vec<LoadCase> {
        names
            .iter()
            .map(|n| model.load(n).expect("load").clone())
            .collect()
    };
    let field = |x: f64, names: &[&str]| {
        NoiseField::new(&model, &track, x, &loads(names), top, ppw).expect("field")
    };
    let (a, b) = (field(x, &["AW0"]), field(x, &["AW3", "AW1"]));
    let speeds = [20.0, 22.5];
    let basis = a.basis(&bands, df).expect("basis");
    assert_eq!(basis.key(), b.basis_key(&bands, df));
    assert_eq!(basis.len(), band_grid(bands[0], df).len());
    let shared = b
        .band_velocities_with(&model, &basis, &bands, df, &speeds)
        .expect("shared");
    let own = b.band_velocities(&model, &bands, df, &speeds).expect("own");
    assert_eq!(own.len(), 4, "two loads × two speeds");
    assert_eq!(format!("{shared:?}"), format!("{own:?}"));
    assert!(own[0][0].sleeper_sum_m2_per_s2.is_some());
    let c = field(x + 0.1, &["AW0"]);
    assert_ne!(c.basis_key(&bands, df), basis.key());
    assert_ne!(a.basis_key(&bands, 4.0), basis.key());
    let e = c
        .band_velocities_with(&model, &basis, &bands, df, &speeds)
        .unwrap_err();
    assert!(e.to_string().contains("another track"), "{e}");
}

/// Bases shared between two envelopes that differ only in their loads and speeds (as the
/// line types of one study do): `worst_noise_shared` gives each envelope's `worst_noise` bit
/// for bit (serde_json writes every float in its round-trip form) from the one basis of the
/// car's two positions, computed once (1 held, 2 fields solved from it); a third envelope
/// at three positions has another field (another plan), solved on its own.
#[test]
fn shared_bases_give_worst_noise_bit_for_bit() {
    use sleeper_spacing::design::noise::NoiseBases;
    use sleeper_spacing::design::objective::{worst_noise_requests, worst_noise_shared};
    let mut model = Model::default();
    model.layout.sleepers = 91;
    let e1 = Envelope {
        speeds_kmh: vec![40.0],
        loads: vec!["AW0".into()],
        band_hz: [900.0, 1100.0],
        df_hz: 4.0,
        positions: 2,
        ..Envelope::default()
    };
    let e2 = Envelope {
        speeds_kmh: vec![60.0, 80.0],
        loads: vec!["AW3".into(), "AW1".into()],
        ..e1.clone()
    };
    let settings = NoiseSettings::default();
    let bands = noise_bands(&model, e1.band_hz, "envelope.band_hz").expect("bands");
    let mut requests = worst_noise_requests(&model, &settings, &e1, &bands).expect("requests");
    requests.extend(worst_noise_requests(&model, &settings, &e2, &bands).expect("requests"));
    assert_eq!(requests.len(), 2, "one field per envelope and car");
    let bases = NoiseBases::shared(&requests, &|| Ok(())).expect("bases");
    assert_eq!(bases.len(), 1);
    for env in [&e1, &e2] {
        let own = worst_noise(&model, &settings, env, &bands).expect("own");
        let shared = worst_noise_shared(&model, &settings, env, &bands, &bases).expect("shared");
        let json = |w| serde_json::to_string(w).expect("json");
        assert_eq!(json(&shared), json(&own));
    }
    assert_eq!((bases.fields(), bases.computed()), (2, 1));
    let e3 = Envelope {
        positions: 3,
        ..e1.clone()
    };
    let own = worst_noise(&model, &settings, &e3, &bands).expect("own");
    let shared = worst_noise_shared(&model, &settings, &e3, &bands, &bases).expect("shared");
    assert_eq!(
        serde_json::to_string(&shared).expect("json"),
        serde_json::to_string(&own).expect("json")
    );
    assert_eq!((bases.fields(), bases.computed()), (3, 2));
}

/// The default model with `sleepers` sleepers on a two-layer support (140 kg sleepers on a
/// 1e8 N/m, 8e4 N·s/m layer) and the wheels' roughness of `crate::wheel_roughness`: every
/// branch of a noise field (the sleepers' Gram, the wheel term) in play.
fn layered_rough_model(sleepers: usize) -> Model {
    use sleeper_spacing::physics::model::SupportLayer;
    let mut model = Model::default();
    model.layout.sleepers = sleepers;
    model.support.layer = Some(SupportLayer {
        sleeper_mass_kg: 140.0,
        stiffness_n_per_m: 1.0e8,
        damping_n_s_per_m: 8.0e4,
        pad_loss_factor: None,
        loss_factor: None,
    });
    model.wheel_roughness = Some(crate::wheel_roughness::wheel());
    model
}

/// Tolerance samples under the noise statistic: the default `sample_stat = "mean"` is the
/// energy mean of the samples' levels (the mean sound power), not the mean of the dB values,
/// for the objective and for the reported mean; `p90` stays the level quantile; and the
/// peak statistic keeps the arithmetic mean of its values.
#[test]
fn sample_mean_of_levels_is_an_energy_mean() {
    use sleeper_spacing::design::objective::{SampleStat, Statistic};
    use sleeper_spacing::design::robust::{quantile, Objective, Robust};
    use sleeper_spacing::physics::model::Tolerance;
    let mut model = Model::default();
    model.layout.tolerance = Some(Tolerance {
        position_mm: 30.0,
        pad_stiffness_pct: 30.0,
        ..Tolerance::default()
    });
    let base = Envelope {
        vehicles: Vec::new(),
        speeds_kmh: vec![80.0],
        loads: vec!["AW3".into()],
        samples: Some(3),
        seed: 2,
        ..envelope()
    };
    let noise = Envelope {
        statistic: Statistic::SoundPowerA,
        refine: false,
        certify: Some(0.0),
        ..base.clone()
    };
    let r = Robust::new(&model, &noise)
        .unwrap()
        .evaluate_count(91)
        .unwrap();
    let x = r.robust.expect("robust statistics");
    assert_eq!(x.samples.len(), 3);
    let energy = 10.0 * (x.samples.iter().map(|l| 10f64.powf(l / 10.0)).sum::<f64>() / 3.0).log10();
    let arithmetic = x.samples.iter().sum::<f64>() / 3.0;
    println!(
        "levels {:?}: energy mean {energy}, mean of dB {arithmetic}",
        x.samples
    );
    assert!((r.value - energy).abs() < 1e-12, "{} vs {energy}", r.value);
    assert!((x.mean.unwrap() - energy).abs() < 1e-12);
    assert!(energy > arithmetic, "the samples differ: {:?}", x.samples);
    assert_eq!(x.p90, quantile(&x.samples, 0.9));
    let p90 = Envelope {
        sample_stat: SampleStat::P90,
        ..noise
    };
    let r90 = Robust::new(&model, &p90)
        .unwrap()
        .evaluate_count(91)
        .unwrap();
    assert_eq!(r90.value, quantile(&x.samples, 0.9).unwrap());
    // the peak statistic: the arithmetic mean of its values
    let peak = Robust::new(&model, &base)
        .unwrap()
        .evaluate_count(91)
        .unwrap();
    let xp = peak.robust.unwrap();
    let mean = xp.samples.iter().sum::<f64>() / 3.0;
    assert!((peak.value - mean).abs() <= 1e-15 * mean);
}
