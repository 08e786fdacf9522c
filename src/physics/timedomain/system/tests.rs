//! The step loop's own checks: the pruned seat loads, the bounded-state guard, batches.

use super::*;
use crate::physics::timedomain::rail;
use crate::physics::timedomain::stability::stability_limit;

/// A rail of length `l` m on `n` regular pads of stiffness `kp` N/m (damping 7.5e4 N·s/m)
/// on rigid ground, bending stiffness `ei` N·m², 60.64 kg/m, 3N modes.
fn pad_rail_ei(l: f64, n: usize, kp: f64, ei: f64) -> ModalRail {
    let xs: Vec<f64> = (0..n).map(|i| (i as f64 + 0.5) * l / n as f64).collect();
    let sup = rail::SupportDynamics {
        pad_stiffness_n_per_m: kp,
        pad_damping_n_s_per_m: 7.5e4,
        layer: None,
    };
    ModalRail::new(l, ei, 60.64, 3 * n, xs, Some(sup)).unwrap()
}

/// The recorded largest seat load of every step, pruned ([`SeatMax`]) against the full
/// product at every step: the same bits, over a run of two forces dropped onto a regular
/// rail from rest (a strong transient) and moving along it at 40 m/s, the record starting
/// after a lead-in.
#[test]
fn pruned_seat_loads_are_the_full_products_bits() {
    let r = pad_rail_ei(30.0, 50, 6e7, 6.6e6);
    assert!(r.diagonal().is_some());
    let (limit, _) = stability_limit(&r, None);
    let run = |full: bool| {
        let mut sys = System::new(
            &r,
            Loading::Forces(vec![-1e5, -8e4]),
            vec![5.0, 7.5],
            40.0,
            0.0,
            Profile::flat(0.0, 1.0),
            (15.0, 0.0),
            false,
        );
        sys.seat_full = full;
        sys.record_seat_from(100);
        sys.run(0.8 * limit, 20_000, false).unwrap()
    };
    let (pruned, full) = (run(false), run(true));
    assert_eq!(pruned.seat.len(), full.seat.len());
    for (k, (a, b)) in pruned.seat.iter().zip(&full.seat).enumerate() {
        assert_eq!(a.to_bits(), b.to_bits(), "step {k}: {a} vs {b}");
    }
    assert!(full.seat[100..].iter().all(|v| v.is_finite() && *v > 0.0));
    assert_eq!(pruned.rail, full.rail);
}

/// The guard that is never skipped: a step beyond the stability limit (here 1.2 × the
/// bound of a short supported rail under a constant force) grows without bound, and the
/// run fails naming the step instead of returning histories.
#[test]
pub(super) fn unstable_step_fails_naming_the_step() {
    let r = pad_rail_ei(6.0, 10, 5e7, 4.97e6);
    let (limit, _) = stability_limit(&r, None);
    let system = || {
        System::new(
            &r,
            Loading::Forces(vec![-1e5]),
            vec![2.9],
            0.0,
            0.0,
            Profile::flat(0.0, 1.0),
            (3.0, 0.0),
            false,
        )
    };
    let e = system()
        .run(1.2 * limit, 200_000, false)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("grew without bound at step") && e.contains("--dt"),
        "{e}"
    );
    // and below the limit the same run is bounded
    let h = system().run(0.999 * limit, 20_000, false).unwrap();
    assert!(h.rail.iter().all(|u| u.abs() < 1e-2), "bounded");
}

/// Two forces (`f` and `0.8·f` N, 2.5 m apart, the first at `x` m) dropped from rest onto a
/// regular pad rail of 50 sleepers on 30 m and moving along it at 40 m/s.
fn two_forces(r: &ModalRail, f: f64, x: f64) -> System<'_> {
    System::new(
        r,
        Loading::Forces(vec![f, 0.8 * f]),
        vec![x, x + 2.5],
        40.0,
        0.0,
        Profile::flat(0.0, 1.0),
        (15.0, 0.0),
        false,
    )
}

/// The record of the running largest seat load (what a plan keeps) against the full
/// product at every step: at each step the largest of the full record so far, bit for bit
/// (`−∞` in the lead-in), the rest of the histories unchanged; and the floor acts: once the
/// drop's transient has set the record, most steps evaluate no sleeper pair.
#[test]
fn running_seat_record_is_the_full_records_running_largest() {
    let r = pad_rail_ei(30.0, 50, 6e7, 6.6e6);
    let (limit, _) = stability_limit(&r, None);
    let steps = 20_000;
    let run = |full: bool| {
        let mut sys = two_forces(&r, -1e5, 5.0);
        sys.seat_full = full;
        if !full {
            sys.record_seat_running_max();
        }
        sys.record_seat_from(100);
        let h = sys.run(0.8 * limit, steps, false).unwrap();
        (h, sys.seat_max.skipped)
    };
    let ((full, _), (running, skipped)) = (run(true), run(false));
    assert_eq!(running.seat.len(), full.seat.len());
    let mut so_far = f64::NEG_INFINITY;
    for (k, (a, &b)) in running.seat.iter().zip(&full.seat).enumerate() {
        if k >= 100 {
            so_far = above(b, so_far);
        }
        assert_eq!(a.to_bits(), so_far.to_bits(), "step {k}: {a} vs {so_far}");
    }
    assert!(so_far.is_finite() && so_far > 0.0);
    assert_eq!(running.rail, full.rail);
    assert_eq!(running.contact, full.contact);
    assert!(2 * skipped > steps, "{skipped} of {steps} steps skipped");
}

/// Systems that move alike run in one step loop with the bits each has alone (forces of
/// other sizes on the same points, the energy recorded, the running seat record); systems
/// that do not (other starting points) are run each alone.
#[test]
fn a_batch_gives_each_systems_own_bits() {
    let r = pad_rail_ei(30.0, 50, 6e7, 6.6e6);
    let (limit, _) = stability_limit(&r, None);
    let (dt, steps) = (0.8 * limit, 3000);
    let make = |f: f64, x: f64| {
        let mut s = two_forces(&r, f, x);
        s.record_seat_from(50);
        s.record_seat_running_max();
        s
    };
    let forces = [-1e5, -6e4, -1.3e5];
    let alone: Vec<Histories> = forces
        .iter()
        .map(|&f| make(f, 5.0).run(dt, steps, true).unwrap())
        .collect();
    let mut batch: Vec<System<'_>> = forces.iter().map(|&f| make(f, 5.0)).collect();
    assert!(batch[0].moves_alike(&batch[1]) && batch[0].moves_alike(&batch[2]));
    let together = System::run_batch(&mut batch, dt, steps, true).unwrap();
    assert_eq!(together, alone);
    assert_ne!(together[0].rail, together[1].rail);
    let mut mixed = vec![make(-1e5, 5.0), make(-1e5, 6.1)];
    assert!(!mixed[0].moves_alike(&mixed[1]));
    let got = System::run_batch(&mut mixed, dt, steps, true).unwrap();
    assert_eq!(got[0], alone[0]);
    assert_eq!(got[1], make(-1e5, 6.1).run(dt, steps, true).unwrap());
}
