//! The wheel–rail coupled solve against closed forms and an independent monolithic assembly.

use faer::linalg::solvers::Solve;
use sleeper_spacing::physics::coupled::{contact_forces, speed_transfer, transfer_row, Coupled};
use sleeper_spacing::physics::model::{LoadCase, Model};
use sleeper_spacing::physics::vehicle::{VehicleModel, W0};
use sleeper_spacing::C64;
use std::f64::consts::PI;

/// One wheel (mass m_w) on a rail idealised as a point mass m_r on a spring k_r with a
/// dashpot c_r, contact K_H. By hand (Cramer on the 2-DOF equations
/// `(K_H − ω²m_w)u_w − K_H u_r = K_H r`, `−K_H u_w + (k_r + iωc_r − ω²m_r + K_H)u_r = −K_H r`):
/// `u_r/r = ω²m_w K_H / Det`, `Det = (K_H − ω²m_w)(k_r + iωc_r − ω²m_r + K_H) − K_H²`.
#[test]
fn single_wheel_on_point_mass_closed_form() {
    let (mw, mr, kr, cr, kh) = (560.0, 120.0, 6e7, 4e4, 1.1e9);
    for f in [5.0, 80.0, 350.0, 900.0, 1800.0] {
        let w = 2.0 * PI * f;
        let kt = C64::new(kr - w * w * mr, w * cr);
        let alpha = [[C64::new(1.0, 0.0) / kt]];
        let aw = [[C64::new(-1.0 / (w * w * mw), 0.0)]];
        let t = transfer_row::<1>(&alpha, &alpha[0], &aw, kh).unwrap();
        let det = (C64::new(kh - w * w * mw, 0.0)) * (kt + kh) - kh * kh;
        let want = C64::new(w * w * mw * kh, 0.0) / det;
        assert!(
            (t[0] - want).norm() < 1e-10 * want.norm(),
            "f={f}: {} vs {want}",
            t[0]
        );
        // the same through the contact-force route: u_r = −α F
        let fz = contact_forces::<1>(&alpha, &aw, kh, &[C64::new(1.0, 0.0)]).unwrap();
        let ur = -alpha[0][0] * fz[0];
        assert!((ur - want).norm() < 1e-10 * want.norm());
    }
}

/// The whole chain — track receptances, vehicle condensation, 4×4 coupled solve, speed
/// phases — against one monolithic dense system (rail FE DOFs + 10 vehicle DOFs + contact
/// springs) solved by faer's LU with the phased irregularity on the right-hand side.
#[test]
fn coupled_matches_monolithic_assembly() {
    let mut model = Model::default();
    model.layout.sleepers = 84;
    let load = LoadCase::new("AW2", 18600.0);
    let x_o = 25.0;
    let x_v = 24.6;
    let coupled = Coupled::new(&model, x_v, &[x_o, 31.2], std::slice::from_ref(&load)).unwrap();
    let veh = VehicleModel::new(&model.vehicle, load.payload_kg);
    let kh = coupled.loads[0].k_h;
    let speed = 60.0 / 3.6;
    let mut ws = coupled.workspace();
    for f in [30.0, 640.0, 1111.1, 1900.0] {
        let w = 2.0 * PI * f;
        let t = coupled.transfers(&mut ws, w, None).unwrap();
        let plan = coupled.plan();
        let dt = plan.dense_matrix(w);
        let nt = dt.nrows();
        let dv = veh.dynamic_stiffness(w);
        let n = nt + 10;
        let mut a = faer::Mat::<C64>::zeros(n, n);
        for i in 0..nt {
            for j in 0..nt {
                a[(i, j)] = dt[(i, j)];
            }
        }
        for i in 0..10 {
            for j in 0..10 {
                a[(nt + i, nt + j)] = dv[(i, j)];
            }
        }
        let mut b = faer::Mat::<C64>::zeros(n, 1);
        for j in 0..4 {
            let (p, v) = (plan.point_dof(j), nt + W0 + j);
            a[(p, p)] += kh;
            a[(v, v)] += kh;
            a[(p, v)] -= kh;
            a[(v, p)] -= kh;
            let rj = C64::from_polar(1.0, w * (coupled.wheel_x[j] - coupled.wheel_x[0]) / speed);
            b[(p, 0)] -= rj * kh;
            b[(v, 0)] += rj * kh;
        }
        let x = a.partial_piv_lu().solve(&b);
        for obs in 0..2 {
            let want = x[(plan.point_dof(4 + obs), 0)];
            let got = speed_transfer(&t[0][obs], w, speed, &coupled.wheel_x);
            assert!(
                (got - want).norm() < 1e-7 * want.norm(),
                "f={f} obs {obs}: {got} vs {want}"
            );
        }
    }
}

/// With a near-rigid rail (EI and pads ×1e6) the rail response tends to zero in proportion,
/// and below the contact resonance the wheel follows the irregularity.
#[test]
fn near_rigid_rail() {
    let base = Model::default();
    let mut rigid = base.clone();
    rigid.rail.youngs_modulus_pa *= 1e6;
    rigid.support.pad_stiffness_n_per_m *= 1e6;
    let load = [LoadCase::new("AW0", 0.0)];
    let c0 = Coupled::new(&base, 25.0, &[25.0], &load).unwrap();
    let c1 = Coupled::new(&rigid, 25.0, &[25.0], &load).unwrap();
    let speed = 80.0 / 3.6;
    for f in [5.0, 200.0, 1200.0] {
        let w = 2.0 * PI * f;
        let h0 = {
            let mut ws = c0.workspace();
            speed_transfer(
                &c0.transfers(&mut ws, w, None).unwrap()[0][0],
                w,
                speed,
                &c0.wheel_x,
            )
        };
        let mut ws = c1.workspace();
        let h1 = speed_transfer(
            &c1.transfers(&mut ws, w, None).unwrap()[0][0],
            w,
            speed,
            &c1.wheel_x,
        );
        assert!(h1.norm() < 1e-4 * h0.norm(), "f={f}: rigid {h1} vs {h0}");
        if f < 10.0 {
            let (ar, _) = c1.track_receptances(&mut ws, w).unwrap();
            let aw = c1.loads[0].wheelset_receptance(w).unwrap();
            let r: [C64; 4] = std::array::from_fn(|j| {
                C64::from_polar(1.0, w * (c1.wheel_x[j] - c1.wheel_x[0]) / speed)
            });
            let fz = contact_forces(&ar, &aw, c1.loads[0].k_h, &r).unwrap();
            for j in 0..4 {
                let uw: C64 = (0..4).map(|k| aw[j][k] * fz[k]).sum();
                assert!(
                    (uw - r[j]).norm() < 1e-2,
                    "wheel {j}: u_w = {uw}, r = {}",
                    r[j]
                );
            }
        }
    }
}

/// One solve serves every speed: the PSD at speed V from `psd_curve` equals |H|²·G_r built
/// from the transfers of a single solve.
#[test]
fn psd_from_shared_solve() {
    let model = Model::default();
    let load = model.loads.0[1].clone();
    let c = Coupled::new(&model, 25.0, &[25.0], &[load]).unwrap();
    let freqs = [600.0, 1240.0];
    let mut ws = c.workspace();
    let ts: Vec<_> = freqs
        .iter()
        .map(|&f| c.transfers(&mut ws, 2.0 * PI * f, None).unwrap())
        .collect();
    for kmh in [20.0, 80.0] {
        let v = kmh / 3.6;
        let g = c.psd_curve(&model, &freqs, v, 0, 0).unwrap();
        for (i, &f) in freqs.iter().enumerate() {
            let h = speed_transfer(&ts[i][0][0], 2.0 * PI * f, v, &c.wheel_x);
            let want = h.norm_sqr() * model.irregularity.temporal_psd(f, v);
            assert!((g[i] - want).abs() <= 1e-12 * want);
        }
    }
}
