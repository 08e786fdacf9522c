//! Structural checks: the static solve (`physics::statics`) against closed forms and an
//! independent method, and the design values built on it.
//!
//! - Zimmermann's beam on an elastic foundation: a long rail on close soft supports
//!   (`k = K_p/a`) tends to `w = P/(8EIβ³)` under one load and `M = P/(4β)`, superposed for
//!   the four wheels.
//! - A cubic-element (Hermite) beam on springs, assembled here from scratch: the exact static
//!   solution of an Euler beam between nodes, so the two must agree to rounding (1e-6),
//!   with the load over a sleeper and at mid-span.
//! - Equilibrium (the support forces and end reactions sum to the loads), reciprocity, and
//!   the static limit of the dynamic solver.

use nalgebra::{DMatrix, DVector};
use sleeper_spacing::physics::model::{Layout, Model};
use sleeper_spacing::physics::statics::{deflection_at, solve, solve_model, static_model};
use sleeper_spacing::physics::track::Track;

/// The paper's rail and pads, full `E·I` (the static model).
fn paper_static() -> Model {
    static_model(&Model::default())
}

/// A cubic-element beam on springs from scratch: nodes at the ends, every sleeper and every
/// load; simply supported ends (`w = 0`); DOFs `(w, θ)` per node; returns the nodes, `w`, `θ`,
/// the spring forces (upward) and `M = EI·w''` at each node (from the element left of it, or
/// right of it at the first node).
struct Fe {
    x: Vec<f64>,
    w: Vec<f64>,
    moment: Vec<f64>,
    seats: Vec<f64>,
}

fn cubic_fe(ei: f64, length: f64, sleepers: &[f64], k: f64, loads: &[(f64, f64)]) -> Fe {
    let mut x: Vec<f64> = vec![0.0, length];
    x.extend_from_slice(sleepers);
    x.extend(loads.iter().map(|l| l.0));
    x.sort_by(f64::total_cmp);
    x.dedup_by(|a, b| (*a - *b).abs() < 1e-12);
    let n = x.len();
    let mut kk = DMatrix::<f64>::zeros(2 * n, 2 * n);
    let mut f = DVector::<f64>::zeros(2 * n);
    for e in 0..n - 1 {
        let l = x[e + 1] - x[e];
        let c = ei / (l * l * l);
        let ke = [
            [12.0, 6.0 * l, -12.0, 6.0 * l],
            [6.0 * l, 4.0 * l * l, -6.0 * l, 2.0 * l * l],
            [-12.0, -6.0 * l, 12.0, -6.0 * l],
            [6.0 * l, 2.0 * l * l, -6.0 * l, 4.0 * l * l],
        ];
        for i in 0..4 {
            for j in 0..4 {
                kk[(2 * e + i, 2 * e + j)] += c * ke[i][j];
            }
        }
    }
    let node = |p: f64| x.iter().position(|&q| (q - p).abs() < 1e-12).unwrap();
    for &s in sleepers {
        let i = node(s);
        kk[(2 * i, 2 * i)] += k;
    }
    for &(p, load) in loads {
        f[2 * node(p)] -= load;
    }
    // w = 0 at both ends: replace the rows by the identity
    for i in [0, n - 1] {
        for j in 0..2 * n {
            kk[(2 * i, j)] = 0.0;
            kk[(j, 2 * i)] = 0.0;
        }
        kk[(2 * i, 2 * i)] = 1.0;
        f[2 * i] = 0.0;
    }
    let u = kk.lu().solve(&f).expect("FE solve");
    let w: Vec<f64> = (0..n).map(|i| u[2 * i]).collect();
    let theta: Vec<f64> = (0..n).map(|i| u[2 * i + 1]).collect();
    // M = EI w'' at the right end of each element (node e+1), and at node 0 from element 0
    let curv_at = |e: usize, at_right: bool| -> f64 {
        let l = x[e + 1] - x[e];
        let (w1, t1, w2, t2) = (w[e], theta[e], w[e + 1], theta[e + 1]);
        let xi = if at_right { 1.0 } else { 0.0 };
        // second derivatives of the Hermite shape functions over [0, l]
        let n1 = (-6.0 + 12.0 * xi) / (l * l);
        let n2 = (-4.0 + 6.0 * xi) / l;
        let n3 = (6.0 - 12.0 * xi) / (l * l);
        let n4 = (-2.0 + 6.0 * xi) / l;
        ei * (n1 * w1 + n2 * t1 + n3 * w2 + n4 * t2)
    };
    let mut moment = vec![curv_at(0, false)];
    for e in 0..n - 1 {
        moment.push(curv_at(e, true));
    }
    let seats = sleepers.iter().map(|&s| -k * w[node(s)]).collect();
    Fe {
        x,
        w,
        moment,
        seats,
    }
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

#[test]
fn static_solve_equals_a_cubic_element_beam_on_springs() {
    let m = paper_static();
    let track = Track::from_model(&m);
    let ei = m.rail.bending_stiffness();
    let k = m.support.pad_stiffness_n_per_m;
    let a = m.layout.spacing();
    let s0 = track.sleepers[41];
    // one load exactly over a sleeper, one at mid-span, and a car's four wheels
    let cases: Vec<Vec<(f64, f64)>> = vec![
        vec![(s0, 1.0e5)],
        vec![(s0 + 0.5 * a, 1.0e5)],
        m.vehicle
            .wheelset_offsets()
            .iter()
            .map(|o| (25.0 + o, 7.0e4))
            .collect(),
    ];
    for loads in cases {
        let sol = solve(&track, &loads, &[]).unwrap();
        let fe = cubic_fe(ei, m.layout.length_m, &track.sleepers, k, &loads);
        // deflection under each load (the FE is exact for an Euler beam between nodes:
        // the two agree to the rounding of two different solvers, 1e-6 relative)
        for &(x, _) in &loads {
            let w = deflection_at(&sol, x).unwrap();
            let i = fe.x.iter().position(|&q| (q - x).abs() < 1e-12).unwrap();
            assert!(rel(w, fe.w[i]) < 1e-6, "w at {x}: {w} vs FE {}", fe.w[i]);
        }
        // every rail seat load above 1e-6 of the largest
        let rmax = fe.seats.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for (i, (&r, &rf)) in sol.rail_seat_load_n.iter().zip(&fe.seats).enumerate() {
            assert!((r - rf).abs() <= 1e-6 * rmax, "seat {i}: {r} vs FE {rf}");
        }
        // the moment from statics against EI w'' of the FE, at the loads
        let mom = sol.moments(m.layout.length_m);
        let mmax = fe.moment.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        for &(x, _) in &loads {
            let ms = mom.iter().find(|(q, _)| (q - x).abs() < 1e-12).unwrap().1;
            let i = fe.x.iter().position(|&q| (q - x).abs() < 1e-12).unwrap();
            assert!(
                (ms - fe.moment[i]).abs() <= 1e-6 * mmax,
                "M at {x}: {ms} vs FE {}",
                fe.moment[i]
            );
        }
        // equilibrium: supports and ends carry the loads
        let total: f64 = loads.iter().map(|l| l.1).sum();
        let carried: f64 =
            sol.rail_seat_load_n.iter().sum::<f64>() + sol.end_reactions_n.iter().sum::<f64>();
        assert!(rel(carried, total) < 1e-12, "{carried} vs {total}");
        // on a 50 m rail the ends carry nearly nothing: the pads take the loads
        let pads: f64 = sol.rail_seat_load_n.iter().sum();
        assert!(rel(pads, total) < 1e-6, "{pads} vs {total}");
    }
}

/// Zimmermann: close soft supports (`d` = 0.05 m, `k = K_p/a` per metre, `βd` = 0.067) tend
/// to the beam on an elastic foundation. Measured: deflection within 2e-7, moment within 5e-5
/// (the moment is piecewise linear between supports, the continuous one smooth); the bounds
/// are five times and twice that.
#[test]
fn close_supports_tend_to_zimmermann() {
    let base = paper_static();
    let d: f64 = 0.05;
    let length: f64 = 100.0;
    let n = (length / d).round() as usize;
    let k_found = base.support.pad_stiffness_n_per_m / 0.6; // N/m per m
    let mut m = base.clone();
    m.layout = Layout {
        sleepers: n,
        length_m: length,
        ..Layout::default()
    };
    m.support.pad_stiffness_n_per_m = k_found * d;
    let track = Track::from_model(&m);
    let ei = m.rail.bending_stiffness();
    let beta = (k_found / (4.0 * ei)).powf(0.25);
    let p = 6.0e4;
    let loads: Vec<(f64, f64)> = m
        .vehicle
        .wheelset_offsets()
        .iter()
        .map(|o| (50.0 + o + 0.013, p))
        .collect();
    let sol = solve(&track, &loads, &[]).unwrap();
    let mom = sol.moments(length);
    for &(x, _) in &loads {
        let w_z: f64 = -loads
            .iter()
            .map(|&(xj, pj)| {
                let r = beta * (x - xj).abs();
                pj / (8.0 * ei * beta.powi(3)) * (-r).exp() * (r.cos() + r.sin())
            })
            .sum::<f64>();
        let m_z: f64 = loads
            .iter()
            .map(|&(xj, pj)| {
                let r = beta * (x - xj).abs();
                pj / (4.0 * beta) * (-r).exp() * (r.cos() - r.sin())
            })
            .sum();
        let w = deflection_at(&sol, x).unwrap();
        let ms = mom.iter().find(|(q, _)| (q - x).abs() < 1e-12).unwrap().1;
        assert!(rel(w, w_z) < 1e-6, "w at {x}: {w} vs Zimmermann {w_z}");
        assert!(rel(ms, m_z) < 1e-4, "M at {x}: {ms} vs Zimmermann {m_z}");
    }
}

#[test]
fn reciprocity_and_the_static_limit_of_the_dynamic_solver() {
    let m = paper_static();
    let track = Track::from_model(&m);
    let (xa, xb) = (23.37, 26.02);
    let a = solve(&track, &[(xa, 1.0)], &[xb]).unwrap();
    let b = solve(&track, &[(xb, 1.0)], &[xa]).unwrap();
    let (wab, wba) = (
        deflection_at(&a, xb).unwrap(),
        deflection_at(&b, xa).unwrap(),
    );
    assert!(rel(wab, wba) < 1e-9, "{wab} vs {wba}");
    // the dynamic solver on the same track at 0.01 Hz: the inertia terms are (ω/ω_0)² ≈ 1e-10
    // of the stiffness, so the receptance equals the static one to 1e-8
    let plan = track.plan(&[xa, xb]).unwrap();
    let mut f = plan.factor(2.0 * std::f64::consts::PI * 0.01).unwrap();
    let dyn_ab = f.receptance(1, 0).unwrap();
    assert!(rel(-dyn_ab.re, wab) < 1e-8, "{} vs {wab}", -dyn_ab.re);
    // the pad dashpot at 0.01 Hz: ωC/K = 9.4e-5
    assert!(dyn_ab.im.abs() < 2e-4 * dyn_ab.re.abs());
}

#[test]
fn a_car_on_the_model_and_linearity_in_the_load() {
    let m = Model::default();
    let s0 = solve_model(&m, 25.0, "AW0").unwrap();
    let s3 = solve_model(&m, 25.0, "AW3").unwrap();
    let f = s3.loads[0].1 / s0.loads[0].1;
    let scaled = s0.scaled(f);
    for (a, b) in scaled.rail_seat_load_n.iter().zip(&s3.rail_seat_load_n) {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0));
    }
    // the full E·I whatever the model's dynamic inertia factor (the paper's 0.75)
    let mut full = m.clone();
    full.rail.inertia_factor = 1.0;
    let sf = solve_model(&full, 25.0, "AW0").unwrap();
    assert!(m.rail.inertia_factor < 1.0);
    assert_eq!(sf.rail_seat_load_n.len(), s0.rail_seat_load_n.len());
    for (a, b) in sf.rail_seat_load_n.iter().zip(&s0.rail_seat_load_n) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1.0));
    }
    assert!(s0.max_rail_seat_load().value > 0.0);
    assert!(solve_model(&m, 0.5, "AW0").is_err(), "wheels off the rail");
    let mut periodic = m.clone();
    periodic.rail.ends = sleeper_spacing::physics::model::Ends::Periodic;
    let e = solve_model(&periodic, 25.0, "AW0").unwrap_err().to_string();
    assert!(e.contains("rail.ends"), "{e}");
}

use crate::common;

use sleeper_spacing::design::structure::{eisenmann_eta, eisenmann_factor};

/// Eisenmann's factor `1 + t·δ·η(V)` against the formula worked by hand: η = 1 up to
/// 60 km/h, 1 + (V − 60)/140 above.
#[test]
fn eisenmann_factor_at_40_60_100_120_kmh() {
    // (V, η): 40 → 1, 60 → 1, 100 → 1 + 40/140 = 1.285714…, 120 → 1 + 60/140 = 1.428571…
    for (v, eta) in [
        (40.0, 1.0),
        (60.0, 1.0),
        (100.0, 1.0 + 40.0 / 140.0),
        (120.0, 1.0 + 60.0 / 140.0),
    ] {
        assert!((eisenmann_eta(v) - eta).abs() < 1e-15, "η({v})");
        // δ = 0.2 (good track), t = 3 (99.7 %)
        let phi = eisenmann_factor(v, 0.2, 3.0);
        assert!((phi - (1.0 + 0.6 * eta)).abs() < 1e-15, "φ({v}) = {phi}");
    }
    assert!((eisenmann_factor(120.0, 0.3, 2.0) - (1.0 + 0.6 * (1.0 + 60.0 / 140.0))).abs() < 1e-15);
}

fn rows(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn structure_cli_contract() {
    let (code, out, err) = common::sleeper(&["structure", "--sleepers", "83", "--load", "AW3"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("quantity,unit,static,design,limit,utilisation,at_m\n"));
    let r = rows(&out);
    let names: Vec<&str> = r.iter().map(|c| c[0].as_str()).collect();
    assert_eq!(
        names,
        [
            "rail_seat_load",
            "ballast_pressure",
            "rail_bending_stress",
            "rail_deflection"
        ]
    );
    let units: Vec<&str> = r.iter().map(|c| c[1].as_str()).collect();
    assert_eq!(units, ["N", "Pa", "Pa", "m"]);
    for c in &r {
        let (st, de): (f64, f64) = (c[2].parse().unwrap(), c[3].parse().unwrap());
        assert!(st > 0.0 && st.is_finite(), "{c:?}");
        // 60 km/h: η = 1, design = (1 + 3·0.2) static
        assert!((de / st - 1.6).abs() < 1e-12, "{c:?}");
        assert!(
            c[4].is_empty() && c[5].is_empty(),
            "no limits without a study: {c:?}"
        );
        let at: f64 = c[6].parse().unwrap();
        assert!(at > 0.0 && at < 50.0);
    }
    // the static rail seat load against the library's static solve at the model's position
    let m = Model::default();
    let sol = solve_model(&m, m.vehicle_x(), "AW3").unwrap();
    let seat = sol.max_rail_seat_load();
    let cli: f64 = r[0][2].parse().unwrap();
    assert!(
        (cli - seat.value).abs() <= 1e-12 * seat.value,
        "{cli} vs {}",
        seat.value
    );
    assert!((r[0][6].parse::<f64>().unwrap() - seat.at_m).abs() < 1e-9);
    let mmax = sol.max_moment(m.layout.length_m).value;
    let stress: f64 = r[2][2].parse().unwrap();
    assert!((stress - mmax / 3.96e-4).abs() <= 1e-9 * stress);
    // with a study: limits give utilisation = design / limit, and the speed acts
    let d = common::scratch("structure", "cli");
    let study = d.join("s.toml");
    std::fs::write(
        &study,
        "[structure]\nsleeper_bearing_area_m2 = 0.6\n[structure.limits]\nrail_seat_load_n = 40000.0\nrail_deflection_m = 2.0e-3\n",
    )
    .unwrap();
    let s = study.to_string_lossy().into_owned();
    let (code, out2, err) = common::sleeper(&[
        "structure",
        "--sleepers",
        "83",
        "--load",
        "AW3",
        "--speed",
        "120",
        "--study",
        &s,
    ]);
    assert_eq!(code, 0, "{err}");
    let r2 = rows(&out2);
    let seat: Vec<f64> = r2[0][2..6].iter().map(|v| v.parse().unwrap()).collect();
    let phi = eisenmann_factor(120.0, 0.2, 3.0);
    assert!((seat[1] / seat[0] - phi).abs() < 1e-12);
    assert!((seat[2] - 40000.0).abs() < 1e-9);
    assert!((seat[3] - seat[1] / 40000.0).abs() < 1e-12);
    assert!(
        r2[1][4].is_empty() && r2[2][4].is_empty(),
        "no pressure or stress limit given"
    );
    // the bearing area acts: p = 2 R / A_b
    let p: f64 = r2[1][2].parse().unwrap();
    assert!((p - 2.0 * seat[0] / 0.6).abs() < 1e-6 * p);
    // bad input names the flag or field
    for (args, name) in [
        (
            vec!["structure", "--sleepers", "83", "--load", "AW9"],
            "--load",
        ),
        (
            vec![
                "structure",
                "--sleepers",
                "83",
                "--load",
                "AW0",
                "--speed",
                "-1",
            ],
            "--speed",
        ),
        (
            vec![
                "structure",
                "--sleepers",
                "83",
                "--load",
                "AW0",
                "--speed",
                "250",
            ],
            "--speed",
        ),
        (
            vec!["structure", "--sleepers", "1", "--load", "AW0"],
            "--sleepers",
        ),
    ] {
        let (code, out, err) = common::sleeper(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty());
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(name), "{args:?}: {err}");
    }
    for (toml, field) in [
        (
            "[structure]\nsleeper_bearing_area_m2 = -1\n",
            "structure.sleeper_bearing_area_m2",
        ),
        (
            "[structure]\ntrack_condition = 0\n",
            "structure.track_condition",
        ),
        (
            "[structure]\nprobability_factor = 4\n",
            "structure.probability_factor",
        ),
        (
            "[structure.limits]\nrail_seat_load_n = nan\n",
            "structure.limits.rail_seat_load_n",
        ),
        ("[structure]\nbearing = 1\n", "bearing"),
    ] {
        std::fs::write(&study, toml).unwrap();
        let (code, out, err) = common::sleeper(&[
            "structure",
            "--sleepers",
            "83",
            "--load",
            "AW0",
            "--study",
            &s,
        ]);
        assert_eq!(code, 2, "{toml}: {err}");
        assert!(out.is_empty());
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(field), "{toml}: {err}");
    }
}

/// `(sleepers, load, design rail seat load)` rows of a structure table.
fn seat_rows(csv: &str) -> Vec<(usize, String, f64, Option<f64>)> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').collect::<Vec<_>>())
        .filter(|c| c[4] == "rail_seat_load")
        .map(|c| {
            (
                c[0].parse().unwrap(),
                c[1].to_string(),
                c[7].parse().unwrap(),
                (!c[9].is_empty()).then(|| c[9].parse().unwrap()),
            )
        })
        .collect()
}

/// A rail seat load limit that excludes the counts with fewest sleepers: the recommendation
/// moves to a count within the limit and says which counts the limit excluded and why; a
/// limit no count meets leaves no recommendation, and the report says which limit and by
/// how much.
#[test]
fn a_structural_limit_binds_the_recommendation() {
    let d = common::scratch("structure", "study");
    let study = |limit: Option<f64>| {
        let lim = limit.map_or(String::new(), |v| {
            format!("[structure.limits]\nrail_seat_load_n = {v:?}\n")
        });
        format!(
            "name = \"st\"\n[envelope]\nspeeds_kmh = [40, 80]\nloads = [\"AW0\", \"AW3\"]\npositions = 4\n\
[search]\nsleepers = [74, 86]\n[[line_types]]\nname = \"urban\"\nsleepers = [74, 86]\nmargin = 100.0\n\
[structure]\ntrack_condition = 0.2\n{lim}"
        )
    };
    let run = |name: &str, text: String| -> (String, String) {
        let f = d.join(format!("{name}.toml"));
        std::fs::write(&f, text).unwrap();
        let out = d.join(name);
        common::run_study(&f, &out, &[]);
        (
            std::fs::read_to_string(out.join("st/report.md")).unwrap(),
            std::fs::read_to_string(out.join("st/tables/urban_structure.csv")).unwrap(),
        )
    };
    // without limits: a margin of 100x recommends the fewest sleepers
    let (md0, csv0) = run("free", study(None));
    assert!(md0.contains("**Recommendation: 74 sleepers"), "{md0}");
    let rows = seat_rows(&csv0);
    assert!(
        rows.iter().all(|r| r.3.is_none()),
        "no limit, no utilisation"
    );
    // the worst design seat load of each count over the loads
    let worst = |n: usize| {
        rows.iter()
            .filter(|r| r.0 == n)
            .map(|r| r.2)
            .fold(0.0f64, f64::max)
    };
    let limit = (worst(80) * 1.0001).round();
    let (md, csv) = run("bound", study(Some(limit)));
    let rec: usize = md
        .lines()
        .find(|l| l.starts_with("**Recommendation: "))
        .unwrap()["**Recommendation: ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    // the fewest sleepers whose design seat load is within the limit under every load
    let within: Vec<usize> = (74..=86).filter(|&n| worst(n) <= limit).collect();
    assert_eq!(rec, within[0], "{md}");
    assert!(rec > 74);
    let line = md
        .lines()
        .find(|l| l.starts_with("**Recommendation: "))
        .unwrap();
    assert!(
        line.contains("excluded: design rail seat load above the")
            && line.contains(&format!("{:.1} kN limit under AW3", limit / 1e3)),
        "{line}"
    );
    // every excluded count below the pick is named (74 is the first of them)
    assert!(line.contains("74"), "{line}");
    // the table marks the excluded counts and gives utilisation = design / limit
    for r in seat_rows(&csv) {
        let u = r.3.unwrap();
        assert!((u - r.2 / limit).abs() < 1e-12);
    }
    assert!(
        md.contains("**structure ✗**"),
        "ranking marks excluded counts"
    );
    assert!(md.contains("figures/urban_structure.svg"));
    // a limit no count meets: no recommendation, the closest count and by how much
    let (md1, _) = run("none", study(Some(1000.0)));
    assert!(!md1.contains("**Recommendation: "), "{md1}");
    let none = md1
        .lines()
        .find(|l| l.starts_with("**No recommendation: "))
        .unwrap();
    assert!(
        none.contains("exceeds a structural limit")
            && none.contains("rail seat load")
            && none.contains("1.0 kN limit")
            && none.contains('%'),
        "{none}"
    );
}

/// Checks of one design that share their static solves (`check_shared`, as the line types of
/// one study do) give the checks each makes alone, bit for bit: two envelopes at the same
/// positions with the same first load (other loads, speeds and settings), one with another
/// first load and one at other positions, each through one cache, in an order that makes the
/// later ones find the earlier ones' solves; another design through the same cache.
#[test]
fn checks_sharing_their_static_solves_equal_each_alone() {
    use sleeper_spacing::design::objective::Envelope;
    use sleeper_spacing::design::structure::{
        check, check_shared, StaticSolves, StructureSettings,
    };
    let mut m = Model::default();
    m.layout.sleepers = 88;
    let four = Envelope {
        positions: 4,
        ..Envelope::default()
    };
    let poor = StructureSettings {
        track_condition: 0.3,
        ..StructureSettings::default()
    };
    let cases: Vec<(Envelope, StructureSettings, Vec<String>, f64)> = vec![
        (
            four.clone(),
            StructureSettings::default(),
            vec!["AW0".into(), "AW3".into()],
            80.0,
        ),
        (
            four.clone(),
            poor.clone(),
            vec!["AW0".into(), "AW1".into()],
            25.0,
        ),
        (four.clone(), poor, vec!["AW2".into(), "AW0".into()], 120.0),
        (
            Envelope::default(),
            StructureSettings::default(),
            vec!["AW0".into()],
            80.0,
        ),
    ];
    let shared = StaticSolves::default();
    // the check through the cache equals the check alone, field for field and bit for bit
    let same = |m: &Model, env: &Envelope, st: &StructureSettings, loads: &[String], v: f64| {
        let alone = check(m, env, st, loads, v).unwrap();
        let with = check_shared(m, env, st, loads, v, Some(&shared)).unwrap();
        assert_eq!(
            serde_json::to_string(&alone).unwrap(),
            serde_json::to_string(&with).unwrap()
        );
        with
    };
    for (env, st, loads, v) in &cases {
        assert_eq!(same(&m, env, st, loads, *v).len(), loads.len());
    }
    // another design through the same cache finds none of the first design's solves
    let mut other = m.clone();
    other.layout.sleepers = 90;
    let with = same(
        &other,
        &four,
        &StructureSettings::default(),
        &["AW0".into()],
        80.0,
    );
    assert_eq!(with[0].sleepers, 90);
    // an error of the check itself comes first, as alone
    let e = check_shared(
        &m,
        &four,
        &StructureSettings::default(),
        &["AW0".into()],
        400.0,
        Some(&shared),
    );
    assert!(e.unwrap_err().to_string().contains("speed"));
}
