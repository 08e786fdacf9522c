//! The worst of one track over the cars and car positions with the pairs that cannot hold it
//! skipped (`worst_over_cars`): the value and the certified bound of every pair evaluated in
//! full, bit for bit, on sampled tracks of two cars, with and without load weights, and the
//! full evaluation where the pruning does not apply; line types that share grid stages (their
//! tolerance samples', or the plain objectives' own) give their own results bit for bit.

use sleeper_spacing::design::objective::{
    worst_over_cars, Envelope, Evaluator, PositionLayout, PositionStat,
};
use sleeper_spacing::physics::fleet::{metro_a, metro_b};
use sleeper_spacing::physics::model::{LoadCases, Model, Tolerance};
use sleeper_spacing::physics::tolerance::sample_track;

/// The cars of the fleet as models of N = 83 with a built tolerance.
fn cars() -> Vec<Model> {
    [metro_a(), metro_b()]
        .into_iter()
        .map(|car| {
            let mut m = Model {
                vehicle: car.vehicle,
                loads: LoadCases(car.loads),
                ..Model::default()
            };
            m.layout.sleepers = 83;
            m.layout.tolerance = Some(Tolerance {
                position_mm: 20.0,
                position_6_mm: Some(30.0),
                pad_stiffness_pct: 20.0,
                ..Tolerance::default()
            });
            m
        })
        .collect()
}

/// `(value, bound)` of every car at every position, evaluated in full: the largest of each.
fn full(
    evs: &[Evaluator],
    cars: &[Model],
    track: &sleeper_spacing::physics::track::Track,
    at: &PositionLayout,
) -> (f64, Option<f64>) {
    let mut value = f64::NEG_INFINITY;
    let mut bound = Some(f64::NEG_INFINITY);
    for (ev, m) in evs.iter().zip(cars) {
        let r = ev.evaluate_track_with(m, track, at).unwrap();
        value = value.max(r.value);
        bound = bound.zip(r.worst_upper_bound).map(|(a, b)| a.max(b));
    }
    (value, bound)
}

fn check(env: &Envelope, expect_pruned: bool) {
    let cars = cars();
    let evs: Vec<Evaluator> = cars
        .iter()
        .map(|m| Evaluator::new(m, env).unwrap())
        .collect();
    let at = PositionLayout::Track {
        count: 6,
        span_m: 4.0,
    };
    let tol = cars[0].layout.tolerance.clone().unwrap();
    let mut skipped = 0;
    for k in 0..3 {
        let track = sample_track(&cars[0], &tol, 7, k);
        let args: Vec<_> = evs.iter().zip(&cars).map(|(e, m)| (e, m, &at)).collect();
        let w = worst_over_cars(&args, &track).unwrap();
        let (value, bound) = full(&evs, &cars, &track, &at);
        assert_eq!(w.value.to_bits(), value.to_bits(), "sample {k}: value");
        assert_eq!(
            w.upper_bound.map(f64::to_bits),
            bound.map(f64::to_bits),
            "sample {k}: bound"
        );
        assert_eq!(w.pairs, 12);
        assert!(w.refined >= 1 && w.refined <= w.pairs);
        skipped += w.pairs - w.refined;
    }
    if expect_pruned {
        assert!(skipped > 0, "no pair was skipped: the test proves nothing");
    } else {
        assert_eq!(
            skipped, 0,
            "a pair was skipped where the pruning does not apply"
        );
    }
}

fn env() -> Envelope {
    Envelope {
        speeds_kmh: vec![40.0, 80.0],
        loads: vec!["AW0".into(), "AW2".into()],
        ..Envelope::default()
    }
}

/// The worst over positions of the PSD peak, certified: pairs are skipped, the result is the
/// full evaluation's.
#[test]
fn pruned_worst_is_the_full_worst_bit_for_bit() {
    check(&env(), true);
}

/// With load weights the objective of a position is the weighted mean of its loads' worst
/// cases, and so is its bound.
#[test]
fn pruned_worst_with_load_weights() {
    let e = Envelope {
        load_weights: vec![0.6, 0.4],
        ..env()
    };
    check(&e, true);
}

/// The mean over positions and an uncertified statistic take every pair.
#[test]
fn no_pruning_where_it_does_not_apply() {
    let mean = Envelope {
        position_stat: PositionStat::Mean,
        ..env()
    };
    check(&mean, false);
    let no_refine = Envelope {
        refine: false,
        ..env()
    };
    check(&no_refine, false);
}

/// Line types of one study evaluated together: the two whose samples are the same tracks
/// share their grid stages (the one with the loads AW0, AW2 takes them from the one with AW0,
/// AW2, AW3, at other speeds and load weights), a third of another seed has its own; every
/// result is the objective's own evaluation, field for field and bit for bit.
#[test]
fn line_types_sharing_grid_stages_give_their_own_results() {
    use sleeper_spacing::design::robust::{evaluate_shared, Objective, Robust};
    let mut m = cars().swap_remove(0);
    m.vehicle = Model::default().vehicle;
    m.loads = Model::default().loads;
    let base = Envelope {
        samples: Some(3),
        seed: 3,
        track_positions: 4,
        track_span_m: Some(3.0),
        vehicles: vec!["metro-a".into(), "metro-b".into()],
        ..Envelope::default()
    };
    let urban = Envelope {
        speeds_kmh: vec![40.0, 80.0],
        loads: vec!["AW0".into(), "AW2".into(), "AW3".into()],
        ..base.clone()
    };
    let suburban = Envelope {
        speeds_kmh: vec![60.0, 120.0],
        loads: vec!["AW0".into(), "AW2".into()],
        load_weights: vec![0.6, 0.4],
        ..base.clone()
    };
    let other = Envelope {
        seed: 4,
        ..suburban.clone()
    };
    let objs: Vec<Robust> = [&suburban, &urban, &other]
        .iter()
        .map(|e| Robust::new(&m, e).unwrap())
        .collect();
    let refs: Vec<&Robust> = objs.iter().collect();
    let shared = evaluate_shared(&refs, &m).map_err(|(_, e)| e).unwrap();
    for (o, r) in objs.iter().zip(&shared) {
        let own = o.evaluate(&m).unwrap();
        assert_eq!(
            serde_json::to_string(&own).unwrap(),
            serde_json::to_string(r).unwrap()
        );
        assert_eq!(r.robust.as_ref().unwrap().samples.len(), 3);
    }
    // the samples differ between the seeds (the third is not a copy of the first)
    assert_ne!(
        shared[0].robust.as_ref().unwrap().samples,
        shared[2].robust.as_ref().unwrap().samples
    );
}

/// Plain line types of one study (one car, no samples) evaluated together share the design's
/// own grid stage: the two whose loads the one with AW0–AW3 holds (at other speeds, one with
/// load weights, one with the mean over positions) take their transfer rows from it; one with
/// a single position, one on another grid and one without refinement compute their own.
/// Every result is the objective's own evaluation, field for field and bit for bit.
#[test]
fn plain_line_types_sharing_the_grid_stage_give_their_own_results() {
    use sleeper_spacing::design::robust::{evaluate_shared, Objective, Robust};
    let mut m = Model::default();
    m.layout.sleepers = 84;
    let base = Envelope {
        positions: 3,
        ..Envelope::default()
    };
    let envs = [
        Envelope {
            speeds_kmh: vec![5.0, 25.0],
            loads: vec!["AW0".into(), "AW1".into()],
            ..base.clone()
        },
        Envelope {
            speeds_kmh: vec![40.0, 80.0],
            loads: vec!["AW0".into(), "AW1".into(), "AW2".into(), "AW3".into()],
            ..base.clone()
        },
        Envelope {
            speeds_kmh: vec![60.0, 120.0],
            loads: vec!["AW0".into(), "AW2".into()],
            load_weights: vec![0.6, 0.4],
            position_stat: PositionStat::Mean,
            ..base.clone()
        },
        Envelope {
            positions: 1,
            ..base.clone()
        },
        Envelope {
            df_hz: 2.0,
            ..base.clone()
        },
        Envelope {
            refine: false,
            ..base.clone()
        },
    ];
    let objs: Vec<Robust> = envs.iter().map(|e| Robust::new(&m, e).unwrap()).collect();
    assert!(objs.iter().all(Robust::is_plain));
    let refs: Vec<&Robust> = objs.iter().collect();
    let shared = evaluate_shared(&refs, &m).map_err(|(_, e)| e).unwrap();
    assert_eq!(shared.len(), envs.len());
    for (o, r) in objs.iter().zip(&shared) {
        let own = o.evaluate(&m).unwrap();
        assert_eq!(
            serde_json::to_string(&own).unwrap(),
            serde_json::to_string(r).unwrap()
        );
        assert_eq!(r.per_position.len(), o.envelope().positions);
    }
    // an error names the line type it came from, as each evaluated alone would
    let mut bad = m.clone();
    bad.layout.sleepers = 1;
    let (i, _) = evaluate_shared(&refs, &bad).unwrap_err();
    assert_eq!(i, 0);
}
