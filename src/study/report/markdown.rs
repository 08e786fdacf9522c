//! The report's Markdown (`report.md`). Pure: a function of a finished study.

use std::fmt::Write as _;

use crate::physics::model::{BeamTheory, Contact, Ends, Model, Rail, Support, Vehicle};
use crate::study::results::{line_loads, LineResult, StudyResults};

/// One paragraph describing the model actually resolved: rail theory and section, ends,
/// layout, support, input spectrum, vehicle and contact. Every phrase comes from `m`; with
/// the paper's defaults it reads "Rail 50 m, simply supported, sleepers at (i − ½)L/N; EI = …".
pub fn model_summary(m: &Model) -> String {
    let r = &m.rail;
    let mut s = format!("Rail {} m", m.layout.length_m);
    match r.ends {
        Ends::SimplySupported => s.push_str(", simply supported"),
        Ends::Periodic => s.push_str(
            ", periodic ends (exact semi-infinite periodic track beyond both ends, Floquet \
waves at the nominal spacing L/N)",
        ),
    }
    match &m.layout.positions_m {
        None => s.push_str(", sleepers at (i − ½)L/N"),
        Some(p) => {
            let gaps: Vec<f64> = p.windows(2).map(|w| w[1] - w[0]).collect();
            let lo = gaps.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = gaps.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            s.push_str(&format!(
                ", {} sleepers at explicit positions (layout.positions_m; gaps {lo:.4}–{hi:.4} m)",
                p.len()
            ));
        }
    }
    if let Some(pt) = &m.layout.perturbation {
        s.push_str(&format!(
            ", construction tolerances given (position σ = {:e} m, support stiffness σ_rel = {}; \
the cases here use the nominal track)",
            pt.position_std_m, pt.pad_stiffness_rel_std
        ));
    }
    let section = section_name(r);
    match r.theory {
        BeamTheory::Euler => {
            s.push_str(&format!("; EI = {:.4e} N·m²", r.bending_stiffness()));
            let default_factor = Rail::default().inertia_factor;
            if (r.inertia_factor - default_factor).abs() > 1e-12 * default_factor
                || !section.is_empty()
            {
                s.push_str(&format!(
                    " (Euler beam, {} × the table I_r{section})",
                    r.inertia_factor
                ));
            }
        }
        BeamTheory::Timoshenko => s.push_str(&format!(
            "; Timoshenko rail{section}: EI = {:.4e} N·m² (full I_r), κ = {}, G = {:.4e} Pa, \
A = {:.4e} m²",
            r.bending_stiffness(),
            r.shear_coefficient,
            r.shear_modulus(),
            r.area_m2
        )),
    }
    s.push_str(&format!(", m = {} kg/m", r.mass_per_length_kg_per_m));
    if r.loss_factor > 0.0 {
        s.push_str(&format!(", rail loss factor η_r = {}", r.loss_factor));
    }
    s.push_str("; ");
    s.push_str(&support_summary(&m.support));
    s.push_str(&format!("; input {}", m.irregularity.label()));
    s.push_str("; ");
    s.push_str(&vehicle_summary(&m.vehicle));
    s.push_str(", ");
    s.push_str(&contact_summary(&m.contact));
    if let Some(x) = m.setup.observation_x_m {
        s.push_str(&format!("; observation point at {x} m"));
    }
    if let Some(x) = m.setup.vehicle_x_m {
        s.push_str(&format!("; carbody centre at {x} m"));
    }
    s
}

/// ", section UIC60" when the section values are a preset other than the default (CHN60),
/// ", section CHN60" when they are CHN60 and the theory is not the default, else "".
fn section_name(r: &Rail) -> String {
    let same = |p: &Rail| {
        p.youngs_modulus_pa.to_bits() == r.youngs_modulus_pa.to_bits()
            && p.second_moment_m4.to_bits() == r.second_moment_m4.to_bits()
            && p.mass_per_length_kg_per_m.to_bits() == r.mass_per_length_kg_per_m.to_bits()
            && p.area_m2.to_bits() == r.area_m2.to_bits()
    };
    if same(&Rail::uic60()) {
        ", section UIC60 (60E1)".to_string()
    } else if same(&Rail::chn60()) {
        if r.theory == BeamTheory::Timoshenko {
            ", section CHN60".to_string()
        } else {
            String::new()
        }
    } else {
        ", section from the study's values".to_string()
    }
}

fn support_summary(sp: &Support) -> String {
    match &sp.layer {
        None => format!(
            "pads K_p = {:.3e} N/m, C_p = {:.3e} N·s/m",
            sp.pad_stiffness_n_per_m, sp.pad_damping_n_s_per_m
        ),
        Some(l) => {
            let pad = match l.pad_loss_factor {
                Some(eta) => format!("loss factor η_p = {eta}"),
                None => format!("C_p = {:.3e} N·s/m", sp.pad_damping_n_s_per_m),
            };
            let layer = match l.loss_factor {
                Some(eta) => format!("loss factor η_b = {eta}"),
                None => format!("C_b = {:.3e} N·s/m", l.damping_n_s_per_m),
            };
            format!(
                "two-layer support: pad K_p = {:.3e} N/m, {pad}, on a sleeper mass M_s = {} kg \
on a layer K_b = {:.3e} N/m, {layer}",
                sp.pad_stiffness_n_per_m, l.sleeper_mass_kg, l.stiffness_n_per_m
            )
        }
    }
}

fn vehicle_summary(v: &Vehicle) -> String {
    if v == &Vehicle::default() {
        "10-DOF half metro car".to_string()
    } else {
        format!(
            "10-DOF half car (carbody {} kg, bogie {} kg, wheelset {} kg; primary {:.3e} N/m, \
secondary {:.3e} N/m)",
            v.carbody_mass_kg,
            v.bogie_mass_kg,
            v.wheelset_mass_kg,
            v.primary_stiffness_n_per_m,
            v.secondary_stiffness_n_per_m
        )
    }
}

fn contact_summary(c: &Contact) -> String {
    let r_default = (c.wheel_radius_m - Contact::default().wheel_radius_m).abs() <= 1e-12;
    match (c.stiffness_n_per_m, c.hertz_constant) {
        (Some(k), _) => {
            format!("linearised Hertz contact of the given stiffness K_H = {k:.3e} N/m")
        }
        (None, Some(g)) => format!(
            "linearised Hertz contact (G = {g:e} m/N^(2/3), R = {} m)",
            c.wheel_radius_m
        ),
        (None, None) if !r_default => format!(
            "linearised Hertz contact (G = 4.57·R^−0.149·1e-8, R = {} m)",
            c.wheel_radius_m
        ),
        (None, None) => "linearised Hertz contact".to_string(),
    }
}

/// The paper note's "this study uses …" phrase: the input spectrum and the contact constant.
fn input_and_contact(m: &Model) -> String {
    let input = match &m.irregularity {
        crate::physics::spectra::Spectrum::Sato { a } => format!("the Sato roughness A = {a:e}"),
        other => format!("the input {}", other.label()),
    };
    let c = &m.contact;
    let contact = match (c.stiffness_n_per_m, c.hertz_constant) {
        (Some(k), _) => format!("a given contact stiffness K_H = {k:.3e} N/m"),
        (None, Some(g)) => format!("G = {g:e} m/N^(2/3)"),
        (None, None) => "G = 4.57·R^−0.149·1e-8 (MODEL.md)".to_string(),
    };
    format!("{input} and {contact}")
}

/// The report's Markdown.
pub fn markdown(r: &StudyResults) -> String {
    let mut s = String::new();
    let st = &r.study;
    let m = &st.model;
    let _ = writeln!(s, "# Sleeper spacing study: {}\n", st.name);
    let _ = writeln!(
        s,
        "{}. The resolved study (every default filled in) is `study.resolved.json`; all numbers \
are in `results.json` and `tables/`.\n",
        model_summary(m)
    );
    let _ = writeln!(s, "## Recommendations\n");
    let _ = writeln!(
        s,
        "| line type | sleepers | spacing (m) | sleepers per km | reason |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---|");
    for l in &r.lines {
        match &l.recommendation {
            Some(rec) => {
                let _ = writeln!(
                    s,
                    "| {} | {} | {:.3} | {:.0} | {} |",
                    l.line.name, rec.sleepers, rec.spacing_m, rec.sleepers_per_km, rec.reason
                );
            }
            None => {
                let _ = writeln!(
                    s,
                    "| {} | – | – | – | {} |",
                    l.line.name,
                    l.no_recommendation
                        .as_deref()
                        .unwrap_or("no count passes the decay requirement")
                );
            }
        }
    }
    let _ = writeln!(s, "\n![PSD curves](figures/fig2_psd.svg)\n");
    for l in &r.lines {
        line_section(&mut s, r, l);
    }
    if st.figures.paper_note {
        paper_note(&mut s, r);
    }
    s
}

/// The line type's heading and its envelope: speeds, loads, band, grid, where the car goes
/// (along the track or across one bay), the statistic and whether the worst speed is refined.
fn envelope_paragraph(s: &mut String, r: &StudyResults, l: &LineResult, loads: &[String]) {
    let e = &l.line.envelope;
    let name = &l.line.name;
    let unit = e.statistic.unit_label();
    // where the car goes: along the track (tolerance samples, the nominal with them, or
    // explicit positions off the regular layout) or across one bay
    let positions = if crate::design::robust::uses_track_positions(&r.study.model, e) {
        format!(
            "{} position(s) along the middle {:.1} m of the track",
            e.track_positions,
            e.track_span(&r.study.model)
        )
    } else {
        format!("{} position(s) across a bay", e.positions)
    };
    let _ = writeln!(s, "## Line type `{name}`: {}\n", l.line.description);
    let _ = writeln!(
        s,
        "Envelope: speeds {}–{} km/h ({} speeds), loads {}{}, band {}–{} Hz on a {} Hz grid, \
{positions} ({:?}), statistic `{:?}` ({unit}), refined: {}.\n",
        e.speeds_kmh.first().copied().unwrap_or(0.0),
        e.speeds_kmh.last().copied().unwrap_or(0.0),
        e.speeds_kmh.len(),
        loads.join(", "),
        if e.load_weights.is_empty() {
            String::new()
        } else {
            format!(" (weights {:?})", e.load_weights)
        },
        e.band_hz[0],
        e.band_hz[1],
        e.df_hz,
        e.position_stat,
        e.statistic,
        e.refine
    );
}

/// How far the worst case over the speed range is known: certified by the branch and bound
/// (every count's upper bound), or (`certify = 0`, or a statistic without a bound) a local
/// Brent refinement, said to be one.
fn worst_case_paragraph(s: &mut String, r: &StudyResults, l: &LineResult) {
    let e = &l.line.envelope;
    // the certified gap of every count, where each has a bound
    let gaps: Option<Vec<f64>> = l
        .sweep
        .rows
        .iter()
        .map(|row| {
            row.result
                .worst_upper_bound
                .map(|b| b / row.result.value - 1.0)
        })
        .collect();
    match gaps {
        Some(g) if !g.is_empty() => {
            let worst_gap = g.iter().copied().fold(0.0, f64::max);
            let _ = writeln!(
                s,
                "The worst case over the continuous speed range {}–{} km/h is certified: a branch \
and bound over speed (ARCHITECTURE.md, \"The certified worst case\") proves an upper bound of \
every count's worst case (`worst_upper_bound` in the ranking CSV), at most {:.2} % above the value \
(tolerance {} %). Over frequency the bound rests on the grid rule (df against the half-power \
bandwidth) and on the interpolation of the transfer rows between grid frequencies.\n",
                e.speeds_kmh.first().copied().unwrap_or(0.0),
                e.speeds_kmh.last().copied().unwrap_or(0.0),
                100.0 * worst_gap,
                100.0 * e.certify_tolerance(&r.study.model),
            );
        }
        _ if e.refine && e.speeds_kmh.len() > 1 => {
            let _ = writeln!(
                s,
                "The worst speed is refined by Brent between the two grid speeds beside the worst \
grid speed only: the worst case over speed is not certified here (`certify = 0`, or a statistic \
without a bound; ARCHITECTURE.md, \"The certified worst case\"). That search is local: the worst \
case over the continuous speed range can lie in another bracket and be higher (on the paper sweep \
up to 9.9 % against a 0.05 km/h brute force). Every value below is one the model reaches at a \
speed in the range, so the true worst case is at least as high.\n"
            );
        }
        _ => {}
    }
}

/// A line type's section: envelope, worst-case caveat, recommendation, ranking, structure,
/// tolerances, refinement, verification, time-domain check, patterns and figure links.
fn line_section(s: &mut String, r: &StudyResults, l: &LineResult) {
    let e = &l.line.envelope;
    let unit = e.statistic.unit_label();
    let loads = line_loads(&r.study, &l.line);
    envelope_paragraph(s, r, l, &loads);
    worst_case_paragraph(s, r, l);
    if let Some(rec) = &l.recommendation {
        let _ = writeln!(
            s,
            "**Recommendation: {} sleepers on {} m, spacing {:.3} m ({:.0} per km).** {}.\n",
            rec.sleepers,
            r.study.model.layout.length_m,
            rec.spacing_m,
            rec.sleepers_per_km,
            rec.reason
        );
    } else {
        let _ = writeln!(
            s,
            "**No recommendation: {}.**\n",
            l.no_recommendation
                .as_deref()
                .unwrap_or("no count passes the decay requirement")
        );
    }
    ranking_table(s, r, l, unit);
    structure_table(s, r, l);
    robust_table(s, &r.study.model, l, unit);
    let _ = writeln!(
        s,
        "\n▽ valley, △ peak of the objective against the count. Valleys: {:?}; peaks: {:?}.\n",
        l.sweep.valleys(),
        l.sweep.peaks()
    );
    if !l.refined.is_empty() {
        let _ = writeln!(s, "Refinement of the best counts (argmin):\n");
        s.push_str(&refinement_table(&l.refined));
        let _ = writeln!(s);
    }
    let v = &l.verification;
    let yes = |b: bool| if b { "agrees" } else { "does not agree" };
    let _ = writeln!(
        s,
        "Verification with decay rates: best count {} vs worst count {}: EN 15461 mean in band \
{:.2} vs {:.2} dB/m ({}); paper eq. 9 rms over 40–80 km/h {:.2} vs {:.2} dB/m ({}). A faster \
decay should go with a lower response.\n",
        v.best,
        v.worst,
        v.best_en15461_mean_db_per_m,
        v.worst_en15461_mean_db_per_m,
        yes(v.en15461_agrees),
        v.best_eq9_rms_db_per_m,
        v.worst_eq9_rms_db_per_m,
        yes(v.eq9_agrees)
    );
    if l.time_domain.is_some() {
        time_domain_section(s, l, unit);
    }
    crate::study::report::patterns::section(s, l, unit);
    crate::study::report::noise::section(s, l);
    figure_links(s, l, &loads);
}

/// `lo–hi` of some values to `digits` decimals, or one value when they print the same.
fn value_range(values: impl Iterator<Item = f64>, digits: usize) -> String {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let (a, b) = (format!("{lo:.digits$}"), format!("{hi:.digits$}"));
    if a == b {
        a
    } else {
        format!("{a}–{b}")
    }
}

/// "Time-domain check (moving car, Hertz contact)": the simulated counts, the time-domain
/// objective beside the frequency-domain one, the sleeper-passing lines, loss of contact,
/// and whether the ranking holds (`[verify] time_domain`).
fn time_domain_section(s: &mut String, l: &LineResult, unit: &str) {
    let Some(td) = &l.time_domain else {
        return;
    };
    let _ = writeln!(s, "### Time-domain check (moving car, Hertz contact)\n");
    let first = td.rows.first().map(|w| &w.check);
    if let Some(c) = first {
        let _ =
            writeln!(
            s,
            "Each count simulated at the worst speed and load of its frequency-domain objective: \
the car runs along the rail with nonlinear Hertz contact (loss of contact allowed), the \
observation point moves with the car; {} irregularity realisation(s) (seed {}) of {} s each \
(0.1 s lead-in discarded), {} rail modes, Welch bins of {} Hz (the step, and so the bin, follows N). *FD objective* is the \
study's worst case (refined on its {} Hz grid); *FD on bins* is the same statistic of the \
frequency model's PSD under the Welch estimate's expectation (the Hann window's spectral kernel \
over each bin), averaged over {} car positions across one period of the track (a bay, or a \
pattern's cell; doubled until the band mean moves by less than 0.1 dB), the like-for-like \
reference of the *TD objective* (the statistic of the Welch PSD); *TD/FD* compares those two; \
`†` = too few rail modes for the PSD to converge in the band (fewer than 3N). {}Lines: \
amplitude of the contact force at k·V/a, mean over wheels; `*` = not converged (fewer than \
(2k + 1)N modes).\n",
            c.realisations,
            c.seed,
            value_range(td.rows.iter().map(|w| w.check.duration_s), 3),
            if td.rows.iter().all(|w| w.check.modes == 3 * w.check.sleepers) {
                "3N".to_string()
            } else {
                td.rows
                    .iter()
                    .map(|w| w.check.modes.to_string())
                    .collect::<Vec<_>>()
                    .join("/")
            },
            value_range(td.rows.iter().map(|w| w.check.welch_bin_hz), 1),
            l.line.envelope.df_hz,
            value_range(td.rows.iter().map(|w| w.check.fd_positions as f64), 0),
            if td.rows.iter().any(|w| !w.check.vehicle.is_empty()) {
                "Each count is simulated with its worst car of the fleet (*car*). "
            } else {
                ""
            }
        );
    }
    let _ = writeln!(
        s,
        "| count | rank | speed, load | FD objective ({unit}) | FD on bins | TD objective | TD/FD (dB) | k·V/a lines k = 1, 2, 3 (N) | loss of contact |"
    );
    let _ = writeln!(s, "|---:|---:|---|---:|---:|---:|---:|---|---|");
    for w in &td.rows {
        let c = &w.check;
        let lines: Vec<String> = c
            .lines
            .iter()
            .map(|p| {
                format!(
                    "{:.1} Hz: {:.3e}{}",
                    p.frequency_hz,
                    p.amplitude_n,
                    if p.converged { "" } else { "*" }
                )
            })
            .collect();
        let loss = match c.loss_of_contact_total() {
            0 => "none".to_string(),
            n => format!(
                "{n} wheel-steps ({:.3} % of {})",
                100.0 * n as f64
                    / (c.steps_per_realisation * c.realisations * c.loss_of_contact_steps.len())
                        .max(1) as f64,
                c.steps_per_realisation * c.realisations * c.loss_of_contact_steps.len()
            ),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {:.1} km/h, {}{} | {:.3e} | {:.3e} | {:.3e}{} | {:+.2} | {} | {} |",
            c.sleepers,
            w.rank,
            c.speed_kmh,
            c.load,
            if c.vehicle.is_empty() {
                String::new()
            } else {
                format!(", car {}", c.vehicle)
            },
            w.fd_objective,
            c.fd_value,
            c.td_value,
            if c.psd_converged { "" } else { " †" },
            c.td_fd_db,
            lines.join("; "),
            loss
        );
    }
    let _ = writeln!(s, "\n{} Table: `tables/time_domain.csv`.\n", td.note);
    if !td.moving_car.is_empty() {
        let _ = writeln!(s, "{}\n", td.moving_car);
    }
}

/// The ranked table of a line type: rank, count, spacing, objective, margin to the best,
/// f_pp, where the worst case is, the decay check.
fn ranking_table(s: &mut String, r: &StudyResults, l: &LineResult, unit: &str) {
    let _ = writeln!(
        s,
        "| rank | sleepers | spacing (m) | per km | worst case ({unit}) | margin to best | f_pp (Hz) | worst at | decay check |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---|---|");
    let best = l.sweep.ranked().first().map_or(1.0, |row| row.result.value);
    let stat = l.line.envelope.statistic;
    let length = r.study.model.layout.length_m;
    for row in l.sweep.ranked() {
        let w = &row.result.worst;
        let d = l.decay_status.iter().find(|d| d.sleepers == row.sleepers);
        let check = match d {
            Some(d) => match d.pass {
                Some(true) => format!("pass (mean {:.2} dB/m)", d.mean_in_band_db_per_m),
                Some(false) => format!("**fail**: {}", d.note),
                None => format!(
                    "mean {:.2}, min {:.2} dB/m at {} Hz",
                    d.mean_in_band_db_per_m, d.min_in_band_db_per_m, d.min_band_hz
                ),
            },
            None => String::new(),
        };
        let check = match l.structure.iter().find(|c| c.sleepers == row.sleepers) {
            Some(c) => match c.worst_exceeded() {
                Some((ch, x)) => format!(
                    "{check}; **structure ✗**: design {} {:.1} % of the limit under {}",
                    x.quantity.words(),
                    100.0 * x.utilisation.unwrap_or(0.0),
                    ch.load
                ),
                None => check,
            },
            None => check,
        };
        let _ = writeln!(
            s,
            "| {} | {}{} | {:.4} | {:.0} | {} | {} | {:.0} | {:.0} km/h, {}, {:+.3} m, {:.1} Hz | {} |",
            row.rank,
            row.sleepers,
            match row.extremum.as_str() {
                "valley" => " ▽",
                "peak" => " △",
                _ => "",
            },
            row.spacing_m,
            1000.0 * row.sleepers as f64 / length,
            value_text(stat, row.result.value),
            margin_text(stat, row.result.value, best),
            row.f_pp_hz,
            w.speed_kmh,
            w.load,
            w.position_offset_m,
            w.frequency_hz,
            check
        );
    }
}

/// A value of the objective in the ranking: a level in dB to 0.01 dB, a linear value in
/// engineering notation.
fn value_text(stat: crate::design::objective::Statistic, v: f64) -> String {
    if stat.is_db() {
        format!("{v:.2}")
    } else {
        format!("{v:.3e}")
    }
}

/// The margin to the best count: a level difference in dB for a dB statistic, per cent of
/// the value for a linear one.
fn margin_text(stat: crate::design::objective::Statistic, v: f64, best: f64) -> String {
    if stat.is_db() {
        format!("{:+.2} dB", v - best)
    } else {
        format!("{:+.1} %", 100.0 * (v / best - 1.0))
    }
}

/// The robust objective per count (fleet envelope, tolerance samples): nominal value,
/// sample statistics and the probability of being the best count. Nothing without them.
fn robust_table(s: &mut String, model: &crate::physics::model::Model, l: &LineResult, unit: &str) {
    let rows: Vec<_> = l
        .sweep
        .ranked()
        .into_iter()
        .filter_map(|row| row.result.robust.as_ref().map(|x| (row, x)))
        .collect();
    let Some((_, first)) = rows.first() else {
        return;
    };
    let e = &l.line.envelope;
    let fleet = first.vehicles.len() > 1 || !first.worst_vehicle.is_empty();
    let sampled = !first.samples.is_empty();
    let _ = writeln!(s, "\nRobust objective:");
    if fleet {
        let names: Vec<&str> = first.vehicles.iter().map(|(n, _)| n.as_str()).collect();
        let _ = writeln!(s, "worst over the fleet {};", names.join(", "));
    }
    if sampled {
        let _ = writeln!(
            s,
            "the {} over {} construction-tolerance samples of each count (seed {}, the same \
             samples for every count: common random numbers); the nominal (regular) track and \
             each sample are evaluated on the same envelope, with the car at the same {} \
             positions over the middle {:.1} m of the track, so that the nominal and the \
             sample statistics compare like with like.",
            first.sample_stat.name(),
            first.samples.len(),
            first.seed,
            e.track_positions,
            e.track_span(model),
        );
    }
    let fmt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v:.3e}"));
    let _ = writeln!(
        s,
        "\n| rank | sleepers | objective ({unit}) | nominal | worst vehicle | sample mean | p10 | p50 | p90 | P(best) | nominal per vehicle |"
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---|");
    for (row, x) in &rows {
        let per: Vec<String> = x
            .vehicles
            .iter()
            .map(|(n, v)| format!("{}: {v:.3e}", if n.is_empty() { "model" } else { n }))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.3e} | {:.3e} | {} | {} | {} | {} | {} | {} | {} |",
            row.rank,
            row.sleepers,
            row.result.value,
            x.nominal,
            x.worst_vehicle,
            fmt(x.mean),
            fmt(x.p10),
            fmt(x.p50),
            fmt(x.p90),
            x.prob_best
                .map_or(String::new(), |p| format!("{:.0} %", 100.0 * p)),
            per.join(", ")
        );
    }
}

/// The structural check (`[structure]`) of the top counts and the recommended count: design
/// (and static) values per load, the limits and the largest utilisation. Nothing without it.
/// The structural table's rows: per shown count (the best ranked and the recommended) and
/// load, the design and static values and the largest utilisation.
fn structure_rows(s: &mut String, l: &LineResult, shown: Vec<usize>) {
    use crate::design::structure::Quantity;
    let _ = writeln!(
        s,
        "| sleepers | load | rail seat load (kN) | ballast pressure (kPa) | rail bending stress (MPa) | rail deflection (mm) | largest utilisation |"
    );
    let _ = writeln!(s, "|---:|---|---:|---:|---:|---:|---|");
    for n in shown {
        let Some(c) = l.structure.iter().find(|c| c.sleepers == n) else {
            continue;
        };
        let rec = l.recommendation.as_ref().is_some_and(|x| x.sleepers == n);
        for ch in &c.checks {
            let cell = |q: Quantity| -> String {
                ch.row(q).map_or(String::new(), |x| {
                    let d = q.pretty(x.design_value);
                    let st = q.pretty(x.static_value);
                    format!("{d} (static {st})")
                })
            };
            let util = ch
                .rows
                .iter()
                .filter_map(|x| x.utilisation.map(|u| (u, x.quantity)))
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map_or("no limit".to_string(), |(u, q)| {
                    format!(
                        "{}{:.1} % ({})",
                        if u > 1.0 { "**✗** " } else { "" },
                        100.0 * u,
                        q.words()
                    )
                });
            let _ = writeln!(
                s,
                "| {}{} | {} | {} | {} | {} | {} | {} |",
                n,
                if rec { " (recommended)" } else { "" },
                ch.load,
                cell(Quantity::RailSeatLoad),
                cell(Quantity::BallastPressure),
                cell(Quantity::RailBendingStress),
                cell(Quantity::RailDeflection),
                util
            );
        }
    }
}

/// The largest rail seat load the time-domain check's moving car gives, per simulated
/// count, against the structural design value of the same count and load.
fn moving_car_seat_loads(s: &mut String, l: &LineResult) {
    use crate::design::structure::Quantity;
    if let Some(td) = &l.time_domain {
        let mut parts: Vec<String> = Vec::new();
        for w in &td.rows {
            let c = &w.check;
            let Some(seat) = c.max_rail_seat_load_n else {
                continue;
            };
            let design = l
                .structure
                .iter()
                .find(|x| x.sleepers == c.sleepers)
                .and_then(|x| {
                    x.checks
                        .iter()
                        .filter(|ch| ch.load.split(' ').next() == Some(c.load.as_str()))
                        .filter_map(|ch| ch.row(Quantity::RailSeatLoad))
                        .map(|r| r.design_value)
                        .fold(None, |m: Option<f64>, v| Some(m.map_or(v, |m| m.max(v))))
                });
            parts.push(match design {
                Some(d) => format!(
                    "{} sleepers {} at {:.0} km/h: {} ({:.0} % of the design value {})",
                    c.sleepers,
                    c.load,
                    c.speed_kmh,
                    Quantity::RailSeatLoad.pretty(seat),
                    100.0 * seat / d,
                    Quantity::RailSeatLoad.pretty(d)
                ),
                None => format!(
                    "{} sleepers {} at {:.0} km/h: {}",
                    c.sleepers,
                    c.load,
                    c.speed_kmh,
                    Quantity::RailSeatLoad.pretty(seat)
                ),
            });
        }
        if !parts.is_empty() {
            let _ = writeln!(
                s,
                "\nThe moving car of the time-domain check (nonlinear Hertz contact, the \
irregularity realisations, static load included) gives as its largest rail seat load: {} \
(the design value: Eisenmann's factor at the line type's top speed, the simulation at the \
count's worst speed).",
                parts.join("; ")
            );
        }
    }
}

fn structure_table(s: &mut String, r: &StudyResults, l: &LineResult) {
    use crate::design::structure::Quantity;
    let (Some(st), Some(first)) = (&l.line.structure, l.structure.first()) else {
        return;
    };
    let ch0 = first.checks.first();
    let limits: Vec<String> = Quantity::ALL
        .iter()
        .filter_map(|&q| {
            q.limit(&st.limits)
                .map(|v| format!("{} {}", q.words(), q.pretty(v)))
        })
        .collect();
    let _ = writeln!(
        s,
        "Structural check (MODEL.md §11): the car's static wheel loads on the track at ω = 0 \
(full E·I), the car at the envelope's positions; design value = static × Eisenmann's factor \
{:.3} at {} km/h (δ = {}, t = {}); ballast pressure 2·R/A_b with A_b = {} m², bending stress \
M/W with W = {:e} m³. Limits: {}.\n",
        ch0.map_or(0.0, |c| c.dynamic_factor),
        ch0.map_or(0.0, |c| c.speed_kmh),
        st.track_condition,
        st.probability_factor,
        st.sleeper_bearing_area_m2,
        st.rail_section_modulus_m3,
        if limits.is_empty() {
            "none given".to_string()
        } else {
            limits.join(", ")
        }
    );
    let mut shown: Vec<usize> = l
        .sweep
        .ranked()
        .iter()
        .take(r.study.top.max(1))
        .map(|row| row.sleepers)
        .collect();
    if let Some(rec) = &l.recommendation {
        if !shown.contains(&rec.sleepers) {
            shown.push(rec.sleepers);
        }
    }
    structure_rows(s, l, shown);
    moving_car_seat_loads(s, l);
    let name = &l.line.name;
    let _ = writeln!(
        s,
        "\nEvery count and load: `tables/{name}_structure.csv`.{}\n",
        if limits.is_empty() {
            String::new()
        } else {
            format!(" ![structural utilisation](figures/{name}_structure.svg)")
        }
    );
}

/// The links to a line type's figures and tables.
fn figure_links(s: &mut String, l: &LineResult, loads: &[String]) {
    let name = &l.line.name;
    let _ = writeln!(s, "Figures:\n");
    let _ = writeln!(
        s,
        "![worst case against count](figures/{name}_fig6_worst_vs_count.svg)\n"
    );
    let _ = writeln!(
        s,
        "![against speed](figures/{name}_fig3_peak_vs_speed.svg)\n"
    );
    let _ = writeln!(s, "![against load](figures/{name}_fig4_peak_vs_load.svg)\n");
    for load in loads {
        let _ = writeln!(s, "![map {load}](figures/{name}_fig5_map_{load}.svg)\n");
    }
    let _ = writeln!(s, "![decay eq. 9](figures/{name}_fig7_decay_eq9.svg)\n");
    let _ = writeln!(s, "![EN 15461](figures/{name}_en15461.svg)\n");
    if l.line.cost_per_sleeper.is_some() {
        let _ = writeln!(s, "![cost](figures/{name}_cost.svg)\n");
    }
    let _ = writeln!(
        s,
        "Tables: `tables/{name}_ranking.csv`, `tables/{name}_grid.csv`, `tables/{name}_decay_en15461.csv`, `tables/{name}_refinement.csv`.\n"
    );
}

/// The refinements as a Markdown table (variables, objective before and after, solver,
/// iterations and argmin's termination reason).
pub fn refinement_table(refined: &[crate::design::search::RefinedDesign]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| sleepers | best variables | before | after | solver | iterations | termination |"
    );
    let _ = writeln!(s, "|---:|---|---:|---:|---|---:|---|");
    for d in refined {
        let vars: Vec<String> = d
            .params
            .iter()
            .map(|(n, v)| format!("{n} = {v:.4e}"))
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {:.3e} | {:.3e} | {} | {} | {} |",
            d.sleepers,
            vars.join(", "),
            d.baseline_value,
            d.value,
            d.solver,
            d.iterations,
            d.termination
        );
    }
    s
}

fn paper_note(s: &mut String, r: &StudyResults) {
    let paper = [75usize, 83, 87, 89, 91, 93];
    let _ = writeln!(s, "## Paper reproduction note\n");
    for l in &r.lines {
        let valleys = l.sweep.valleys();
        let common: Vec<usize> = paper
            .iter()
            .copied()
            .filter(|n| valleys.contains(n))
            .collect();
        let _ =
            writeln!(
            s,
            "- Line type `{}`: valleys of the worst-case curve {:?}; the paper's optimal counts \
{:?}; in common {:?}. The paper's 88 (a peak of its Fig. 6) is {} here.",
            l.line.name,
            valleys,
            paper,
            common,
            if l.sweep.peaks().contains(&88) { "a peak too" } else { "not a peak" }
        );
    }
    let peaks: Vec<String> = r
        .psd_curves
        .iter()
        .map(|(n, pts)| {
            let f = pts
                .iter()
                .copied()
                .fold((0.0, 0.0), |a: (f64, f64), b| if b.1 > a.1 { b } else { a })
                .0;
            format!(
                "{:.0} Hz at {:.3} m (f_pp {:.0} Hz)",
                f,
                r.study.model.layout.length_m / *n as f64,
                r.study
                    .model
                    .rail
                    .pinned_pinned_hz(r.study.model.layout.length_m / *n as f64)
            )
        })
        .collect();
    let all_valleys = r.lines.iter().all(|l| {
        let v = l.sweep.valleys();
        paper
            .iter()
            .all(|n| v.contains(n) || !l.sweep.rows.iter().any(|row| row.sleepers == *n))
    });
    let _ = writeln!(
        s,
        "- Where it matches: the PSD peaks of the figure counts lie at {}: the pinned–pinned \
resonance sets the peak frequency, falling as the spacing grows (paper Fig. 2). The paper's \
optimal counts {:?} {} valleys of the worst-case curve here.",
        peaks.join(", "),
        paper,
        if all_valleys {
            "are all"
        } else {
            "are not all"
        }
    );
    let _ = writeln!(
        s,
        "- Why odd counts win with the paper's geometry: sleepers sit at (i − ½)L/N, so for odd N a \
sleeper is under the rail midpoint, where the response is observed and the car is centred; the \
pinned–pinned mode has a node there. For even N the midpoint is mid-span, at the mode's \
antinode. The alternation is a property of where the response is read, not of the spacing: with \
the position envelope (vehicle and observation point moved together across a bay) it mostly \
disappears (see a study with `positions = 4`).\n\
- Where it differs and why: (1) the paper names neither its irregularity spectrum nor its \
contact constant; this study uses {}, so absolute PSD levels are not the paper's; (2) the paper's eq. 5 sums the whole \
vehicle's weight into the contact load; here P is the static load of one wheel (1/8 of it), \
which makes K_H smaller by 8^{{1/3}} = 2 and lowers the wheel–rail contact resonance (it scales \
with √K_H); (3) the four wheels' phases give the PSD a comb of period \
V/(x₁ − x₄) (1.2 Hz at 80 km/h), so the peak of one sleeper count depends on where the wheels \
stand in their bays; the objective resolves the comb (sub-grid search and Brent polish), which \
the paper's plots at coarse resolution cannot; (4) the paper's Fig. 7 finds a faster decay for \
75 than for 88 sleepers; here eq. 9 (rms over 40–80 km/h, first load case) gives {}. A decay \
rate measures propagation along the rail, the objective the response at one point, so the two \
need not order the counts the same way.\n",
        input_and_contact(&r.study.model),
        if r.paper_pair.len() == 2 {
            format!(
                "{:.2} dB/m for {} and {:.2} dB/m for {} sleepers ({})",
                r.paper_pair[0].1,
                r.paper_pair[0].0,
                r.paper_pair[1].1,
                r.paper_pair[1].0,
                if r.paper_pair[0].1 > r.paper_pair[1].1 {
                    "the paper's order"
                } else {
                    "the opposite order"
                }
            )
        } else {
            "no value (pair not computed)".to_string()
        }
    );
}
