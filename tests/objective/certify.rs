//! The certified worst case over the continuous speed range (`[envelope] certify`): the
//! value against a brute-force sweep on a 0.05 km/h speed grid (`certify = 0`, the grid
//! search with its local polish), and the upper bound against both.

use sleeper_spacing::design::objective::{Envelope, Evaluator, Statistic};
use sleeper_spacing::physics::model::Model;

fn env(speeds_kmh: Vec<f64>, certify: f64) -> Envelope {
    Envelope {
        speeds_kmh,
        loads: vec!["AW0".into(), "AW3".into()],
        certify: Some(certify),
        ..Envelope::default()
    }
}

/// The certified worst case of count `n` of `model` on 70–80 km/h (grid 5 km/h, AW0 and
/// AW3, `certify = 0.01`) against the brute force on 101 speeds 0.1 km/h apart
/// (`certify = 0`): the bound at least the brute force and the value and at most 2 % above
/// the value, the value at most 1 % below the brute force. `name` labels the messages.
pub(crate) fn assert_certified_covers_brute_force(name: &str, model: &Model, n: usize) {
    let fine: Vec<f64> = (0..=100).map(|i| 70.0 + 0.1 * i as f64).collect();
    let brute = Evaluator::new(model, &env(fine, 0.0))
        .unwrap()
        .evaluate_count(n)
        .unwrap()
        .value;
    let r = Evaluator::new(model, &env(vec![70.0, 75.0, 80.0], 0.01))
        .unwrap()
        .evaluate_count(n)
        .unwrap();
    let bound = r.worst_upper_bound.expect("a bound for the peak statistic");
    eprintln!(
        "{name} N={n}: brute {brute:e}, certified {:e}, bound {bound:e}",
        r.value
    );
    assert!(
        bound >= brute,
        "{name}: bound {bound} below the brute force {brute}"
    );
    assert!(bound >= r.value, "{name}");
    assert!(
        bound <= r.value * 1.02,
        "{name}: bound {bound} vs value {}",
        r.value
    );
    assert!(
        r.value >= brute * 0.99,
        "{name}: value {} vs brute {brute}",
        r.value
    );
}

/// `(value, bound)` of count `n`.
fn run(n: usize, e: &Envelope) -> (f64, Option<f64>) {
    let model = Model::default();
    let ev = Evaluator::new(&model, e).unwrap();
    let r = ev.evaluate_count(n).unwrap();
    (r.value, r.worst_upper_bound)
}

/// On 70–80 km/h (grid 5 km/h) the certified value of N = 82 and 86 is within 1 % of the
/// 0.05 km/h brute force and never more than 1 % below it, and the bound is at least the
/// brute force and within 2 % of the value (the acceptance limits). The grid search
/// alone (`certify = 0`, today's search) is more than 1 % low on N = 82 (measured 1.4 %):
/// the test of the grid search fails what the certified search passes.
#[test]
fn certified_value_and_bound_against_brute_force() {
    let grid: Vec<f64> = vec![70.0, 75.0, 80.0];
    let fine: Vec<f64> = (0..=200).map(|i| 70.0 + 0.05 * i as f64).collect();
    let mut grid_low = false;
    for n in [82usize, 86] {
        let (brute, nb) = run(n, &env(fine.clone(), 0.0));
        assert!(nb.is_none(), "certify = 0 gives no bound");
        let (value, bound) = run(n, &env(grid.clone(), 0.01));
        let (local, lb) = run(n, &env(grid.clone(), 0.0));
        assert!(lb.is_none());
        let bound = bound.expect("a bound for the peak statistic");
        eprintln!("N={n}: brute {brute:e}, certified {value:e}, bound {bound:e}, grid {local:e}");
        // 1 % and 2 %: the acceptance limits; the bound's slack is the tolerance (1 %) plus the
        // cells' second-order term.
        assert!(
            value >= brute * (1.0 - 0.01),
            "N={n}: value more than 1 % below"
        );
        assert!(
            value <= brute * (1.0 + 0.01),
            "N={n}: value more than 1 % above"
        );
        assert!(bound >= brute, "N={n}: bound below the brute force");
        assert!(bound >= value);
        assert!(
            bound <= value * 1.02,
            "N={n}: bound more than 2 % above the value"
        );
        grid_low |= local < brute * (1.0 - 0.01);
    }
    assert!(
        grid_low,
        "the grid search alone should be > 1 % low on one count"
    );
}

/// A single speed is a point of the speed range: the bound covers it and is tight; the
/// velocity peak (weight ω²) is certified the same way; a band statistic gets no bound by
/// default and refuses an explicit tolerance.
#[test]
fn single_speed_weighted_peak_and_band_statistic() {
    let model = Model::default();
    let e = Envelope {
        statistic: Statistic::VelocityPeak,
        ..env(vec![80.0], 0.01)
    };
    let (value, bound) = run(83, &e);
    let bound = bound.unwrap();
    assert!(
        bound >= value && bound <= value * 1.02,
        "{value:e} {bound:e}"
    );
    let band = Envelope {
        statistic: Statistic::BandRms,
        certify: None,
        ..env(vec![80.0], 0.0)
    };
    assert!(run(83, &band).1.is_none());
    let refused = Envelope {
        certify: Some(0.01),
        ..band
    };
    let err = Evaluator::new(&model, &refused).err().unwrap().to_string();
    assert!(err.contains("certify"), "{err}");
}

/// The tolerance's rule: 0 or 0.001..=1, finite.
#[test]
fn certify_rule() {
    let model = Model::default();
    for bad in [-0.01, 1e-4, 1.5, f64::NAN, f64::INFINITY] {
        let e = env(vec![80.0], bad);
        let err = e.validate(&model, "envelope.").unwrap_err();
        assert_eq!(err.field, "envelope.certify", "{bad}");
    }
    for ok in [0.0, 0.001, 1.0] {
        env(vec![80.0], ok).validate(&model, "envelope.").unwrap();
    }
}

/// The sweep CSV appends `worst_upper_bound` after every existing column: filled with
/// `--certify 0.01` and by default, empty with `--certify 0`.
#[test]
fn sweep_csv_column() {
    let run = |extra: &[&str]| -> Vec<String> {
        let out = crate::common::sleeper_cmd()
            .args([
                "sweep",
                "--sleepers",
                "82",
                "--speeds",
                "75,80",
                "--loads",
                "AW0",
            ])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    };
    let lines = run(&["--certify", "0"]);
    assert!(
        lines[0].ends_with(",prob_best,worst_upper_bound"),
        "{}",
        lines[0]
    );
    assert!(lines[1].ends_with(','), "{}", lines[1]);
    // the default is the certified search at 1 %: the same row as `--certify 0.01`
    let default = run(&[]);
    let lines = run(&["--certify", "0.01"]);
    assert_eq!(default, lines);
    let cols: Vec<&str> = lines[1].split(',').collect();
    let value: f64 = cols[2].parse().unwrap();
    let bound: f64 = cols[cols.len() - 1].parse().unwrap();
    // the tolerance (1 %) plus the boxes' second-order terms: within 2 %
    assert!(bound >= value && bound <= 1.02 * value, "{value} {bound}");
}

/// A fleet's bound is the largest of its cars' bounds: at least the worst car's value and
/// every car's certified value, and each car's own bound (alone) is at most it.
#[test]
fn fleet_bound_covers_every_car() {
    use sleeper_spacing::design::robust::{Objective, Robust};
    let model = Model::default();
    let e = |cars: &[&str]| Envelope {
        vehicles: cars.iter().map(|c| c.to_string()).collect(),
        loads: vec!["AW0".into()],
        ..env(vec![75.0, 80.0], 0.01)
    };
    let fleet = Robust::new(&model, &e(&["metro-a", "metro-b"]))
        .unwrap()
        .evaluate_count(83)
        .unwrap();
    let bound = fleet.worst_upper_bound.expect("a fleet bound");
    assert!(bound >= fleet.value);
    for car in ["metro-a", "metro-b"] {
        let one = Robust::new(&model, &e(&[car]))
            .unwrap()
            .evaluate_count(83)
            .unwrap();
        let b = one.worst_upper_bound.unwrap();
        assert!(b >= one.value, "{car}");
        // the same car's search in both runs: its bound is one of the fleet's
        assert!(b <= bound, "{car}: {b:e} > {bound:e}");
    }
}

/// A study with `[envelope] certify` (or without the key: the default 1 %) states the
/// certified gap in its report instead of the local-search caveat, and fills
/// `worst_upper_bound` in the ranking CSV; with `certify = 0` the caveat stays.
#[test]
fn report_states_the_certified_gap() {
    let base = crate::common::scratch("certify", "report_states_the_certified_gap");
    for (tag, key) in [
        ("on", "certify = 0.01\n"),
        ("off", "certify = 0\n"),
        ("default", ""),
    ] {
        let study = base.join(format!("{tag}.toml"));
        std::fs::write(
            &study,
            format!(
                "name = \"cert\"\n[envelope]\nspeeds_kmh = [75, 80]\nloads = [\"AW0\"]\n{key}\
                 [search]\nsleepers = [82, 83]\n[figures]\nsleepers = [83]\n"
            ),
        )
        .unwrap();
        let out = base.join(tag);
        let o = crate::common::sleeper_cmd()
            .arg("run")
            .arg(&study)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let md = std::fs::read_to_string(out.join("cert/report.md")).unwrap();
        let csv = std::fs::read_to_string(out.join("cert/tables/all_ranking.csv")).unwrap();
        let certified = md.contains("75–80 km/h is certified: a branch and bound over speed");
        let caveat = md.contains("The worst speed is refined by Brent");
        let last: Vec<&str> = csv
            .lines()
            .skip(1)
            .map(|l| l.rsplit(',').next().unwrap())
            .collect();
        if tag != "off" {
            assert!(certified && !caveat, "{md}");
            assert!(last.iter().all(|b| b.parse::<f64>().is_ok()), "{csv}");
        } else {
            assert!(!certified && caveat, "{md}");
            assert!(last.iter().all(|b| b.is_empty()), "{csv}");
        }
    }
    let _ = std::fs::remove_dir_all(&base);
}

/// On a tiny case (N = 83, 1150–1300 Hz around its pinned–pinned resonance, 76–80 km/h,
/// AW0 and AW3) the certified bound of every statistic with a bound (the PSD, velocity and
/// acceleration peaks) and of a fleet car (metro-b alone) is at least the largest value of a
/// brute force on a 0.02 km/h speed grid with exact polished maxima (`certify = 0`), and
/// the certified value is within 1 % of it.
#[test]
fn bound_above_a_dense_brute_force_for_every_bounded_statistic() {
    use sleeper_spacing::design::robust::{Objective, Robust};
    let model = Model::default();
    let small = |speeds: Vec<f64>, certify: f64, stat: Statistic, cars: &[&str]| Envelope {
        band_hz: [1150.0, 1300.0],
        statistic: stat,
        vehicles: cars.iter().map(|c| c.to_string()).collect(),
        ..env(speeds, certify)
    };
    let fine: Vec<f64> = (0..=200).map(|i| 76.0 + 0.02 * i as f64).collect();
    let cases = [
        (Statistic::Peak, &[][..]),
        (Statistic::VelocityPeak, &[][..]),
        (Statistic::AccelerationPeak, &[][..]),
        (Statistic::Peak, &["metro-b"][..]),
    ];
    for (stat, cars) in cases {
        let eval = |e: &Envelope| {
            let r = Robust::new(&model, e).unwrap().evaluate_count(83).unwrap();
            (r.value, r.worst_upper_bound)
        };
        let (brute, _) = eval(&small(fine.clone(), 0.0, stat, cars));
        let (value, bound) = eval(&small(vec![76.0, 78.0, 80.0], 0.01, stat, cars));
        let bound = bound.expect("a bound");
        eprintln!("{stat:?} {cars:?}: brute {brute:e}, value {value:e}, bound {bound:e}");
        assert!(
            bound >= brute,
            "{stat:?} {cars:?}: bound {bound:e} < brute {brute:e}"
        );
        assert!(
            (value / brute - 1.0).abs() <= 0.01,
            "{stat:?} {cars:?}: value {value:e} against brute {brute:e}"
        );
        assert!(bound <= value * 1.02, "{stat:?} {cars:?}");
    }
}
