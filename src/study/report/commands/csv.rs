//! The CSV the commands print: `receptance` and `psd` over a frequency grid (long tables,
//! written in parallel chunks), `sweep`'s ranking, `simulate`'s PSD and its `--out` files,
//! `structure`'s check and `noise`'s sound power, every one through [`crate::study::report::csv`]. Pure.
//!
//! Invariant: the columns are a contract and the bytes are what the commands have always
//! printed; a frequency table's bytes do not depend on how it is chunked (each row's text
//! depends on its row alone).

use std::fmt::Write as _;

use crate::design::objective::WorstNoise;
use crate::design::structure::StructureCheck;
use crate::design::verify_td::FdOnBins;
use crate::physics::timedomain::{Plan, RunResult};
use crate::study::report::csv::{opt, opt_exp, Rows, Table};
use crate::study::report::noise::band_fields;
use crate::C64;

/// The header of `receptance`'s CSV.
pub const RECEPTANCE_HEADER: &str = "frequency_hz,re_m_per_n,im_m_per_n,abs_m_per_n\n";
/// The header of `psd`'s CSV.
pub const PSD_HEADER: &str = "frequency_hz,psd_m2_per_hz\n";

/// `header` (its fields as [`Table`] writes them) and the rows of `values` (one per
/// frequency, `row` writing about `row_bytes` each), in ordered chunks written in parallel on
/// the current pool and returned as they were written, so a long table is never copied into
/// one more buffer.
pub fn csv_parts<T: Sync>(
    header: &str,
    freqs: &[f64],
    values: &[T],
    row_bytes: usize,
    row: impl Fn(&mut Rows, f64, &T) + Sync,
) -> Vec<Vec<u8>> {
    use rayon::prelude::*;
    let write = |fs: &[f64], vs: &[T]| -> Vec<u8> {
        let mut rows = Rows::with_capacity(fs.len() * row_bytes);
        for (&f, v) in fs.iter().zip(vs) {
            row(&mut rows, f, v);
        }
        rows.into_bytes()
    };
    let header = header.strip_suffix('\n').unwrap_or(header);
    let mut out = vec![Table::new(header.split(',')).into_bytes()];
    let workers = rayon::current_num_threads().max(1);
    if workers == 1 || freqs.len() < 64 {
        out.push(write(freqs, values));
        return out;
    }
    let chunk = freqs.len().div_ceil(4 * workers).max(16);
    let parts: Vec<Vec<u8>> = freqs
        .par_chunks(chunk)
        .zip(values.par_chunks(chunk))
        .map(|(fs, vs)| write(fs, vs))
        .collect();
    out.extend(parts);
    out
}

/// One row of `receptance`: `frequency_hz,re,im,abs` (m/N), the frequency `{}`, the rest
/// `{:e}` (shortest digits that read back to the same `f64`).
pub fn receptance_row(out: &mut Rows, f: f64, r: &C64) {
    out.field(|s| {
        let _ = write!(s, "{f}");
    });
    for x in [r.re, r.im, r.norm()] {
        out.field(|s| {
            let _ = write!(s, "{x:e}");
        });
    }
    out.end();
}

/// One row of `psd`: `frequency_hz,psd` (m²/Hz), `{}` and `{:e}`.
pub fn psd_row(out: &mut Rows, f: f64, g: &f64) {
    out.field(|s| {
        let _ = write!(s, "{f}");
    });
    out.field(|s| {
        let _ = write!(s, "{g:e}");
    });
    out.end();
}

/// `receptance`'s CSV, in parts ([`csv_parts`]).
pub fn receptance_csv(freqs: &[f64], values: &[C64]) -> Vec<Vec<u8>> {
    csv_parts(RECEPTANCE_HEADER, freqs, values, 64, receptance_row)
}

/// `psd`'s CSV, in parts ([`csv_parts`]).
pub fn psd_csv(freqs: &[f64], psd: &[f64]) -> Vec<Vec<u8>> {
    csv_parts(PSD_HEADER, freqs, psd, 32, psd_row)
}

/// `simulate`'s stdout: `frequency_hz,psd_m2_per_hz,fd_psd_m2_per_hz`, the Welch estimate of
/// the rail PSD and the frequency model's on the same bins (m²/Hz).
pub fn simulate_csv(res: &RunResult, fd: &FdOnBins) -> String {
    let mut t = Table::with_capacity(
        ["frequency_hz", "psd_m2_per_hz", "fd_psd_m2_per_hz"],
        res.frequencies_hz.len() * 48,
    );
    for ((f, g), gf) in res.frequencies_hz.iter().zip(&res.rail_psd).zip(&fd.psd) {
        t.row([f.to_string(), format!("{g:e}"), format!("{gf:e}")]);
    }
    t.into_string()
}

/// The sweep CSV: the contract columns first, then more.
pub fn sweep_csv(
    sweep: &crate::design::search::Sweep,
    stat: crate::design::objective::Statistic,
) -> String {
    let mut t = Table::new(
        "sleepers,spacing_m,worst_peak_m2_per_hz,peak_frequency_hz,worst_speed_kmh,worst_load,rank,\
f_pp_hz,worst_position_offset_m,extremum,statistic,statistic_unit,\
worst_vehicle,sample_mean,sample_p10,sample_p50,sample_p90,prob_best,worst_upper_bound"
            .split(','),
    );
    let stat_name = serde_json::to_value(stat)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    for r in &sweep.rows {
        let w = &r.result.worst;
        let mut fields = vec![
            r.sleepers.to_string(),
            r.spacing_m.to_string(),
            format!("{:e}", r.result.value),
            w.frequency_hz.to_string(),
            w.speed_kmh.to_string(),
            w.load.to_string(),
            r.rank.to_string(),
            r.f_pp_hz.to_string(),
            w.position_offset_m.to_string(),
            r.extremum.to_string(),
            stat_name.clone(),
            stat.unit().to_string(),
        ];
        fields.extend(crate::study::report::export::robust::csv_fields(&r.result));
        fields.push(opt_exp(r.result.worst_upper_bound));
        t.row(&fields);
    }
    t.into_string()
}

/// `time_s,rail_m,contact_n_1,wheel_m_1,…` for realisation 0, every step.
pub fn time_csv(res: &RunResult) -> String {
    let h = &res.first;
    let mut header = vec!["time_s".to_string(), "rail_m".to_string()];
    for j in 1..=h.contact.len() {
        header.extend([format!("contact_n_{j}"), format!("wheel_m_{j}")]);
    }
    let mut t = Table::with_capacity(&header, h.rail.len() * 200);
    let mut fields = Vec::with_capacity(header.len());
    for (n, r) in h.rail.iter().enumerate() {
        fields.clear();
        fields.extend([(n as f64 * h.dt).to_string(), format!("{r:e}")]);
        for j in 0..h.contact.len() {
            fields.extend([
                format!("{:e}", h.contact[j][n]),
                format!("{:e}", h.wheel[j][n]),
            ]);
        }
        t.row(&fields);
    }
    t.into_string()
}

/// `frequency_hz,contact_psd_n2_per_hz_1..4`: Welch PSD of each wheel's contact force.
pub fn contact_psd_csv(res: &RunResult) -> String {
    let mut header = vec!["frequency_hz".to_string()];
    header.extend((1..=res.contact_psd.len()).map(|j| format!("contact_psd_n2_per_hz_{j}")));
    let mut t = Table::new(&header);
    for (k, f) in res.frequencies_hz.iter().enumerate() {
        let mut fields = vec![f.to_string()];
        fields.extend(res.contact_psd.iter().map(|c| format!("{:e}", c[k])));
        t.row(&fields);
    }
    t.into_string()
}

/// `harmonic,frequency_hz,amplitude_n,converged`: sleeper-passing lines k·V/a.
pub fn lines_csv(res: &RunResult) -> String {
    let mut t = Table::new(["harmonic", "frequency_hz", "amplitude_n", "converged"]);
    for l in &res.lines {
        t.row([
            l.harmonic.to_string(),
            l.frequency_hz.to_string(),
            format!("{:e}", l.amplitude_n),
            l.converged.to_string(),
        ]);
    }
    t.into_string()
}

/// `key,value`: step, limit, modes, segments, loss of contact per wheel; then whether the
/// modes converge the PSD in the band and the car positions the frequency-model reference
/// averaged (and whether doubling them had converged).
pub fn summary_csv(plan: &Plan, res: &RunResult, fd: &FdOnBins) -> String {
    let mut t = Table::new(["key", "value"]);
    let mut kv = |k: &str, v: String| t.row([k, v.as_str()]);
    kv("dt_s", format!("{:e}", plan.dt));
    kv("dt_limit_s", format!("{:e}", plan.dt_limit.0));
    kv("dt_limit_set_by", plan.dt_limit.1.to_string());
    kv("modes", plan.rail.modes.to_string());
    kv("steps_per_realisation", plan.steps.to_string());
    kv("lead_in_steps", plan.lead_in_steps.to_string());
    kv("welch_segment_steps", plan.segment.to_string());
    kv("welch_segments", res.segments.to_string());
    kv("realisations", plan.config.realisations.to_string());
    for (j, n) in res.loss_steps.iter().enumerate() {
        kv(&format!("loss_of_contact_steps_{}", j + 1), n.to_string());
    }
    kv("psd_converged", plan.psd_converged.to_string());
    kv("fd_positions", fd.positions.to_string());
    kv("fd_positions_converged", fd.converged.to_string());
    t.into_string()
}

/// The CSV of `sleeper structure`: `quantity,unit,static,design,limit,utilisation,at_m`, one
/// row per quantity (`limit` and `utilisation` empty where no limit is given).
pub fn check_csv(c: &StructureCheck) -> String {
    let mut t = Table::new("quantity,unit,static,design,limit,utilisation,at_m".split(','));
    let opt = |v: Option<f64>| v.map(|x| x.to_string()).unwrap_or_default();
    for r in &c.rows {
        t.row([
            r.quantity.name().to_string(),
            r.quantity.unit().to_string(),
            r.static_value.to_string(),
            r.design_value.to_string(),
            opt(r.limit),
            opt(r.utilisation),
            r.at_m.to_string(),
        ]);
    }
    t.into_string()
}

/// The header of `noise`'s CSV (MODEL.md §10; the order is a contract).
pub const NOISE_HEADER: &str = "band_hz,rail_velocity_integral_m3_per_s2,rail_velocity_m2_per_s2,\
decay_db_per_m,sigma_rail,rail_lw_db,rail_lw_decay_db,sleeper_lw_db,total_lw_db,total_lwa_db";

/// The columns `sleeper noise` adds after [`NOISE_HEADER`]: the worst case over the study's
/// car positions and fleet.
pub const NOISE_CASE_HEADER: &str =
    "worst_speed_kmh,worst_load,worst_position_offset_m,worst_vehicle";

/// The CSV of `sleeper noise` over the study's positions and fleet: [`NOISE_HEADER`]'s columns
/// for the worst case's spectrum ([`band_fields`]), then [`NOISE_CASE_HEADER`] repeated on every row
/// (`worst_position_offset_m` empty for `position_stat = "mean"`, whose rows are the mean
/// over the positions; `worst_vehicle` empty for the model's own car).
pub fn worst_noise_csv(w: &WorstNoise) -> String {
    let s = &w.spectrum;
    let mut t = Table::new(NOISE_HEADER.split(',').chain(NOISE_CASE_HEADER.split(',')));
    for b in &s.bands {
        let case = [
            w.speed_kmh.to_string(),
            w.load.clone(),
            opt(w.position_offset_m),
            w.vehicle.clone(),
        ];
        t.row(band_fields(b, s.total_lwa_db).into_iter().chain(case));
    }
    t.into_string()
}

#[cfg(test)]
mod tests {
    use super::csv_parts;
    use std::fmt::Write as _;

    /// Rows written on the workers join to the serial text for every thread count, in more
    /// than one chunk when there is more than one thread.
    #[test]
    fn csv_parts_join_in_order() {
        let freqs: Vec<f64> = (0..1000).map(|i| i as f64 * 0.5).collect();
        let values: Vec<f64> = freqs.iter().map(|f| f * f).collect();
        let row = |out: &mut super::Rows, f: f64, v: &f64| {
            out.field(|s| {
                let _ = write!(s, "{f}");
            });
            out.field(|s| {
                let _ = write!(s, "{v:e}");
            });
            out.end();
        };
        let mut serial = String::from("h\n");
        for &f in &freqs {
            let _ = writeln!(serial, "{f},{:e}", f * f);
        }
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            let parts = pool.install(|| csv_parts("h\n", &freqs, &values, 16, row));
            assert!(
                threads == 1 || parts.len() > 2,
                "{threads} threads: one chunk"
            );
            assert_eq!(parts.concat(), serial.as_bytes(), "{threads} threads");
        }
    }
}
