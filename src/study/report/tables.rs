//! The report's CSV tables, one per line type, written through
//! [`crate::study::report::csv::Table`] (a field quoted only where it holds a comma, a quote or
//! a line break). Pure.

use crate::study::report::csv::{opt, opt_exp, Table};
use crate::study::results::{LineResult, StudyResults};

/// The ranked table of a line type as CSV.
pub fn ranking_csv(l: &LineResult) -> String {
    let mut t = Table::new(
        "rank,sleepers,spacing_m,sleepers_per_km,worst_value,statistic_unit,margin_to_best_pct,\
f_pp_hz,peak_frequency_hz,worst_speed_kmh,worst_load,worst_position_offset_m,extremum,\
decay_mean_in_band_db_per_m,decay_min_in_band_db_per_m,decay_pass,cost_per_km,\
worst_vehicle,sample_mean,sample_p10,sample_p50,sample_p90,prob_best,nominal_value,\
worst_upper_bound"
            .split(','),
    );
    let best = l.sweep.ranked().first().map_or(1.0, |r| r.result.value);
    let length = l.sweep.rows[0].spacing_m * l.sweep.rows[0].sleepers as f64;
    for r in l.sweep.ranked() {
        let d = l.decay_status.iter().find(|d| d.sleepers == r.sleepers);
        let spk = 1000.0 * r.sleepers as f64 / length;
        let w = &r.result.worst;
        let mut fields = vec![
            r.rank.to_string(),
            r.sleepers.to_string(),
            r.spacing_m.to_string(),
            spk.to_string(),
            format!("{:e}", r.result.value),
            l.line.envelope.statistic.unit().to_string(),
            margin_to_best_pct(l.line.envelope.statistic, r.result.value, best).to_string(),
            r.f_pp_hz.to_string(),
            w.frequency_hz.to_string(),
            w.speed_kmh.to_string(),
            w.load.clone(),
            w.position_offset_m.to_string(),
            r.extremum.to_string(),
            opt(d.map(|d| d.mean_in_band_db_per_m)),
            opt(d.map(|d| d.min_in_band_db_per_m)),
            d.and_then(|d| d.pass)
                .map_or(String::new(), |p| p.to_string()),
            opt(l.line.cost_per_sleeper.map(|c| c * spk)),
        ];
        fields.extend(crate::study::report::export::robust::csv_fields(&r.result));
        fields.push(opt_exp(r.result.robust.as_ref().map(|x| x.nominal)));
        fields.push(opt_exp(r.result.worst_upper_bound));
        t.row(&fields);
    }
    t.into_string()
}

/// How far `value` lies above `best`, per cent of the statistic's quantity: of the value for
/// a linear statistic, of the sound power `10^{L/10}` for a dB statistic (a level difference
/// `ΔL` dB is `100·(10^{ΔL/10} − 1)` % more power; a per cent of a level in dB would mean
/// nothing).
fn margin_to_best_pct(stat: crate::design::objective::Statistic, value: f64, best: f64) -> f64 {
    if stat.is_db() {
        100.0 * (10f64.powf((value - best) / 10.0) - 1.0)
    } else {
        100.0 * (value / best - 1.0)
    }
}

/// The EN 15461 spectra of every count as CSV (one row per count and band).
pub fn decay_csv(l: &LineResult) -> String {
    let mut t = Table::new(["sleepers", "band_hz", "decay_db_per_m", "limit_db_per_m"]);
    for (r, rows) in l.sweep.rows.iter().zip(&l.decay) {
        for d in rows {
            t.row([
                r.sleepers.to_string(),
                d.band_hz.to_string(),
                d.decay_db_per_m.to_string(),
                opt(d.limit_db_per_m),
            ]);
        }
    }
    t.into_string()
}

/// Worst-case grid per count, load and speed (the data of Figs. 3–6) as CSV.
pub fn grid_csv(l: &LineResult, loads: &[String]) -> String {
    let mut t = Table::new([
        "sleepers",
        "position_offset_m",
        "load",
        "speed_kmh",
        "grid_value",
    ]);
    for r in &l.sweep.rows {
        for (p, pg) in r.result.grid.iter().enumerate() {
            let off = r
                .result
                .per_position
                .get(p)
                .map_or(0.0, |w| w.position_offset_m);
            for (li, lg) in pg.iter().enumerate() {
                for (si, v) in lg.iter().enumerate() {
                    t.row([
                        r.sleepers.to_string(),
                        off.to_string(),
                        loads.get(li).cloned().unwrap_or_default(),
                        l.line.envelope.speeds_kmh[si].to_string(),
                        format!("{v:e}"),
                    ]);
                }
            }
        }
    }
    t.into_string()
}

/// The refinements of a line type as CSV.
pub fn refinement_csv(l: &LineResult) -> String {
    let mut t = Table::new(
        "sleepers,variables,baseline_value,refined_value,solver,iterations,termination".split(','),
    );
    for d in &l.refined {
        let vars: Vec<String> = d.params.iter().map(|(n, v)| format!("{n}={v}")).collect();
        let fields = [
            d.sleepers.to_string(),
            vars.join(";"),
            format!("{:e}", d.baseline_value),
            format!("{:e}", d.value),
            d.solver.to_string(),
            d.iterations.to_string(),
            d.termination.to_string(),
        ];
        let fields: Vec<&str> = fields.iter().map(String::as_str).collect();
        // The termination text is in quotes in every row (a contract), its own quotes doubled.
        t.row_quoting(&fields, 6);
    }
    t.into_string()
}

/// The time-domain check of every line type (`[verify] time_domain`) as CSV, one row per
/// simulated count in frequency-domain rank order; `None` when no line type has one. The last
/// columns: the car positions the frequency-model reference averaged (`fd_positions`), the
/// car simulated (`vehicle`, empty for the model's own car) and whether the rail modes
/// converge the PSD in the band (`psd_converged`).
pub fn time_domain_csv(r: &StudyResults) -> Option<String> {
    if r.lines.iter().all(|l| l.time_domain.is_none()) {
        return None;
    }
    let mut t = Table::new(
        "line_type,sleepers,rank,speed_kmh,load,statistic_unit,fd_objective,fd_welch_value,\
td_value,td_fd_db,td_peak_hz,fd_peak_hz,line1_hz,line1_amplitude_n,line1_converged,line2_hz,\
line2_amplitude_n,line2_converged,line3_hz,line3_amplitude_n,line3_converged,\
loss_of_contact_steps,steps_per_realisation,realisations,duration_s,modes,dt_s,welch_bin_hz,\
welch_segments,seed,fd_positions,vehicle,psd_converged,max_rail_seat_load_n"
            .split(','),
    );
    for l in &r.lines {
        let Some(td) = &l.time_domain else {
            continue;
        };
        for w in &td.rows {
            let c = &w.check;
            let mut fields = vec![
                l.line.name.clone(),
                c.sleepers.to_string(),
                w.rank.to_string(),
                c.speed_kmh.to_string(),
                c.load.clone(),
                c.statistic.unit().to_string(),
                format!("{:e}", w.fd_objective),
                format!("{:e}", c.fd_value),
                format!("{:e}", c.td_value),
                c.td_fd_db.to_string(),
                c.td_peak_hz.to_string(),
                c.fd_peak_hz.to_string(),
            ];
            for k in 0..3 {
                match c.lines.get(k) {
                    Some(p) => fields.extend([
                        p.frequency_hz.to_string(),
                        format!("{:e}", p.amplitude_n),
                        p.converged.to_string(),
                    ]),
                    None => fields.extend([String::new(), String::new(), String::new()]),
                }
            }
            fields.extend([
                c.loss_of_contact_total().to_string(),
                c.steps_per_realisation.to_string(),
                c.realisations.to_string(),
                c.duration_s.to_string(),
                c.modes.to_string(),
                format!("{:e}", c.dt_s),
                c.welch_bin_hz.to_string(),
                c.welch_segments.to_string(),
                c.seed.to_string(),
                c.fd_positions.to_string(),
                c.vehicle.to_string(),
                c.psd_converged.to_string(),
                opt(c.max_rail_seat_load_n),
            ]);
            t.row(&fields);
        }
    }
    Some(t.into_string())
}

/// The structural check of every count of a line type as CSV (`[structure]`): one row per
/// count, load case and quantity; `None` without a structural check.
pub fn structure_csv(l: &LineResult) -> Option<String> {
    if l.structure.is_empty() {
        return None;
    }
    let mut t = Table::new(
        "sleepers,load,speed_kmh,dynamic_factor,quantity,unit,static,design,limit,utilisation,at_m,excluded"
            .split(','),
    );
    for c in &l.structure {
        let excluded = c.excluded();
        for ch in &c.checks {
            for r in &ch.rows {
                t.row([
                    c.sleepers.to_string(),
                    ch.load.to_string(),
                    ch.speed_kmh.to_string(),
                    ch.dynamic_factor.to_string(),
                    r.quantity.name().to_string(),
                    r.quantity.unit().to_string(),
                    r.static_value.to_string(),
                    r.design_value.to_string(),
                    opt(r.limit),
                    opt(r.utilisation),
                    r.at_m.to_string(),
                    excluded.to_string(),
                ]);
            }
        }
    }
    Some(t.into_string())
}
