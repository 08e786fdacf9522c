//! The report's section "Spacing patterns at the same count" (`[[search.pattern]]`)
//! and the positions tables for construction. Pure: formats [`PatternCase`] values.

use std::fmt::Write as _;

use crate::design::pattern::file_label;
use crate::design::pattern::gain_db;
use crate::design::pattern::PatternCase;
use crate::design::pattern::PatternFamily;
use crate::study::analysis::pattern_verdict;
use crate::study::report::csv::Table;
use crate::study::results::{BandEnergy, LineResult, PatternVerdict};

/// `tables/<line>_pattern_<family>_<N>.csv`, relative to the study folder.
pub fn table_name(line: &str, c: &PatternCase) -> String {
    format!(
        "tables/{line}_pattern_{}_{}.csv",
        file_label(c.result.family),
        c.result.sleepers
    )
}

/// The positions tables of a line type: `(relative path, CSV sleeper,position_m,spacing_m)`.
pub fn tables(l: &LineResult) -> Vec<(String, String)> {
    l.patterns
        .iter()
        .map(|c| {
            (
                table_name(&l.line.name, c),
                crate::study::report::export::pattern::positions_csv(&c.result),
            )
        })
        .collect()
}

fn e(x: f64) -> String {
    format!("{x:.3e}")
}

fn opt_e(x: Option<f64>) -> String {
    x.map(e).unwrap_or_else(|| "–".into())
}

/// The section (nothing without pattern cases): the search table, the independent check,
/// the spread under tolerances, what the gain buys in other statistics, the moving car and
/// one line per case with its layout and verdict.
pub fn section(s: &mut String, l: &LineResult, unit: &str) {
    if l.patterns.is_empty() {
        return;
    }
    let verdicts = verdicts(l);
    search_table(s, l, unit);
    check_sentence(s, l, &verdicts);
    if l.patterns.iter().any(|c| c.uniform_robust.is_some()) {
        robust_table(s, l);
    }
    if l.patterns.iter().any(|c| c.nominal_search.is_some()) {
        nominal_search_table(s, l);
    }
    other_statistics_table(s, l);
    moving_car(s, l, unit);
    case_lines(s, l, &verdicts);
}

/// The analysis' verdicts of the line type's pattern cases, one per case (computed again by
/// [`pattern_verdict`] for results read back from JSON, which does not hold them).
fn verdicts(l: &LineResult) -> Vec<PatternVerdict> {
    if l.pattern_verdicts.len() == l.patterns.len() {
        return l.pattern_verdicts.clone();
    }
    let amplitude = matches!(
        l.line.envelope.statistic,
        crate::design::objective::Statistic::BandRms
    );
    l.patterns
        .iter()
        .map(|c| pattern_verdict(c, amplitude))
        .collect()
}

/// The heading, what is compared, and the table of the searches' gains.
fn search_table(s: &mut String, l: &LineResult, unit: &str) {
    let e_ = &l.line.envelope;
    let _ = writeln!(s, "### Spacing patterns at the same count\n");
    let _ = writeln!(
        s,
        "Non-uniform layouts at a fixed count (so at the same cost): the best layout of each \
family against the regular layout of the same N, both on the same objective — the worst over \
the fleet of `{:?}` ({unit}) over the line type's speeds and loads with the car at {} positions \
along the track over whole cells of the pattern (span below). {} Bays rounded to the \
construction resolution; the rounded layout is the one evaluated.\n",
        e_.statistic,
        e_.track_positions,
        search_words(l)
    );
    // a sampled search's gain is under the samples: the nominal gain the check compares
    // with goes in a last column
    let any_sampled = l.patterns.iter().any(|c| c.sampled_search);
    let (head, rule) = if any_sampled {
        (" gain, nominal (dB) |", "---:|")
    } else {
        ("", "")
    };
    let _ = writeln!(
        s,
        "| N | family | span (m) | uniform ({unit}) | best pattern ({unit}) | gain (dB) | check: gain with {} positions (dB) | |Δ| (dB) |{head}",
        l.patterns
            .first()
            .map(|c| c.check_track_positions)
            .unwrap_or(0)
    );
    let _ = writeln!(s, "|---:|---|---:|---:|---:|---:|---:|---:|{rule}");
    for c in &l.patterns {
        let last = if any_sampled {
            format!(" {:.2} |", c.nominal_gain())
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "| {} | `{}` | {:.3} | {} | {} | {:.2} | {:.2} | {:.2} |{last}",
            c.result.sleepers,
            c.result.family.label(),
            c.span_m,
            e(c.result.uniform_value.unwrap_or(f64::NAN)),
            e(c.result.value),
            c.gain_db,
            c.check_gain_db,
            (c.nominal_gain() - c.check_gain_db).abs()
        );
    }
}

/// What the searches evaluated, in words: nominal, under the samples, or each case as it ran.
fn search_words(l: &LineResult) -> String {
    let sampled = l.patterns.iter().filter(|c| c.sampled_search).count();
    if sampled == 0 {
        "The search is nominal (no tolerance samples); the regular and the best layout are then \
evaluated under the study's tolerance samples, when it has them, for the spread."
            .into()
    } else {
        let stat = l.line.envelope.sample_stat;
        let all = if sampled == l.patterns.len() {
            "The search runs".to_string()
        } else {
            format!("{sampled} of the {} searches run", l.patterns.len())
        };
        format!(
            "{all} under the study's construction-tolerance samples: every layout it tries is \
evaluated on the same samples (common random numbers), the objective `{stat:?}` of them, so the \
best layout is chosen for the track as built; the gains below are under the samples. A nominal \
search runs beside it for comparison (table below)."
        )
    }
}

/// The sampled search's winner against the nominal search's, both under the same samples.
fn nominal_search_table(s: &mut String, l: &LineResult) {
    let stat = l.line.envelope.sample_stat;
    let _ = writeln!(
        s,
        "The track as built against the nominal track: the winner of the search under the \
samples and the winner of the nominal search, both evaluated under the same samples \
(`{stat:?}`); the largest shift is the farthest any sleeper of one lies from the same sleeper \
of the other:\n"
    );
    let _ = writeln!(
        s,
        "| N | family | sampled winner `{stat:?}` | nominal winner `{stat:?}` | gain, sampled winner (dB) | gain, nominal winner (dB) | largest shift (mm) |"
    );
    let _ = writeln!(s, "|---:|---|---:|---:|---:|---:|---:|");
    for c in &l.patterns {
        let (Some(ns), Some(p)) = (&c.nominal_search, &c.pattern_robust) else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} | {:.2} | {:.2} | {:.1} |",
            c.result.sleepers,
            c.result.family.label(),
            e(p.value),
            e(ns.robust.value),
            c.robust_gain_db.unwrap_or(f64::NAN),
            ns.robust_gain_db,
            ns.max_shift_m * 1e3
        );
    }
    let _ = writeln!(s);
}

/// The independent check's sentence: per case whether the gain holds within 1 dB.
fn check_sentence(s: &mut String, l: &LineResult, verdicts: &[PatternVerdict]) {
    let _ = writeln!(
        s,
        "\nIndependent check: both layouts re-evaluated through `layout.positions_m` on the \
robust objective's own path with twice the car positions over the envelope's own span, the \
same positions for both layouts; the gain should hold within 1 dB: {}.\n",
        l.patterns
            .iter()
            .zip(verdicts)
            .map(|(c, v)| {
                format!(
                    "N = {} `{}` {} (|Δ| = {:.2} dB)",
                    c.result.sleepers,
                    c.result.family.label(),
                    if v.check_holds {
                        "holds"
                    } else {
                        "does NOT hold"
                    },
                    v.check_delta_db
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    );
}

/// Both layouts under the study's tolerance samples: the statistic and p10 / p50 / p90.
fn robust_table(s: &mut String, l: &LineResult) {
    let e_ = &l.line.envelope;
    let stat = e_.sample_stat;
    let _ = writeln!(
        s,
        "Under construction tolerances ({} samples, seed {}, objective = `{stat:?}` of the samples; p10 / p50 / p90 of the samples):\n",
        l.patterns
            .iter()
            .find_map(|c| c.uniform_robust.as_ref())
            .map(|u| u.samples.len())
            .unwrap_or(0),
        e_.seed
    );
    let _ = writeln!(
        s,
        "| N | family | uniform `{stat:?}` | uniform p10 / p50 / p90 | pattern `{stat:?}` | pattern p10 / p50 / p90 | robust gain (dB) |"
    );
    let _ = writeln!(s, "|---:|---|---:|---|---:|---|---:|");
    for c in &l.patterns {
        let (Some(u), Some(p)) = (&c.uniform_robust, &c.pattern_robust) else {
            continue;
        };
        let _ = writeln!(
            s,
            "| {} | `{}` | {} | {} / {} / {} | {} | {} / {} / {} | {:.2} |",
            c.result.sleepers,
            c.result.family.label(),
            e(u.value),
            opt_e(u.p10),
            opt_e(u.p50),
            opt_e(u.p90),
            e(p.value),
            opt_e(p.p10),
            opt_e(p.p50),
            opt_e(p.p90),
            c.robust_gain_db.unwrap_or(f64::NAN)
        );
    }
    let _ = writeln!(s);
}

/// What the gain buys: other statistics of the same response and the decay rate.
fn other_statistics_table(s: &mut String, l: &LineResult) {
    let e_ = &l.line.envelope;
    let noise = l.noise.as_ref();
    let _ = writeln!(
        s,
        "What the gain buys — the same layouts and positions, nominal, other statistics of the \
same response (`band_rms`: rms displacement over {}–{} Hz; `third_octave_max`: the largest \
one-third-octave band mean square), and the EN 15461 decay rate (mean over the bands in the \
objective's band; the pattern's excitation averaged over one cell):\n",
        e_.band_hz[0], e_.band_hz[1]
    );
    let _ = writeln!(
        s,
        "| N | family | peak-objective gain (dB) | band rms uniform / pattern (m) | band rms gain (dB) | ⅓-octave max uniform / pattern (m²) | ⅓-octave gain (dB) | EN 15461 uniform / pattern (dB/m) |{}",
        if noise.is_some() {
            " sound power uniform / pattern (dB(A)) | dB(A) gain |"
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "|---:|---|---:|---|---:|---|---:|---|{}",
        if noise.is_some() { "---|---:|" } else { "" }
    );
    for (pi, c) in l.patterns.iter().enumerate() {
        let last = match noise.map(|sec| sec.patterns.get(pi)) {
            Some(Some(p)) => format!(
                " {:.1} / {:.1} | {:.1} |",
                p.uniform.spectrum.total_lwa_db, p.pattern.spectrum.total_lwa_db, p.gain_dba
            ),
            Some(None) => " – | – |".to_string(),
            None => String::new(),
        };
        let _ = writeln!(
            s,
            "| {} | `{}` | {:.2} | {} / {} | {:.2} | {} / {} | {:.2} | {:.2} / {:.2} |{last}",
            c.result.sleepers,
            c.result.family.label(),
            c.gain_db,
            e(c.band_rms_uniform_m),
            e(c.band_rms_pattern_m),
            gain_db(c.band_rms_uniform_m, c.band_rms_pattern_m, true),
            e(c.third_octave_uniform_m2),
            e(c.third_octave_pattern_m2),
            gain_db(c.third_octave_uniform_m2, c.third_octave_pattern_m2, false),
            c.decay_uniform_db_per_m,
            c.decay_pattern_db_per_m
        );
    }
    let _ = writeln!(s);
    if let Some(sec) = noise.filter(|sec| !sec.pattern_note.is_empty()) {
        let _ = writeln!(
            s,
            "Sound power (one rail and its sleepers, each layout at its worst A-weighted case, nominal, `[noise]`): {}\n",
            sec.pattern_note
        );
    }
}

/// One line per case: the layout's variables, the bays at mid-rail, the search settings,
/// the band-energy verdict and the positions table.
fn case_lines(s: &mut String, l: &LineResult, verdicts: &[PatternVerdict]) {
    for (c, v) in l.patterns.iter().zip(verdicts) {
        let (g, rms, to) = (c.gain_db, v.band_rms_gain_db, v.third_octave_gain_db);
        let verdict = match v.band_energy {
            None => String::new(),
            Some(BandEnergy::SpreadsResonance) => format!(
                "the band energy falls much less than the peak ({rms:.2} dB in band rms, {to:.2} dB \
in the largest one-third-octave band against {g:.2} dB at the peak): the pattern spreads the \
pinned–pinned resonance rather than removing its energy"
            ),
            Some(BandEnergy::FallsWithPeak) => format!(
                "the band energy falls with the peak ({rms:.2} dB in band rms, {to:.2} dB in the \
largest one-third-octave band against {g:.2} dB at the peak)"
            ),
        };
        let what = match c.result.family {
            PatternFamily::Alternating => "r",
            PatternFamily::Cell(_) => "first K − 1 bays (m)",
            PatternFamily::Random { .. } => "draw",
        };
        let vars: Vec<String> = c
            .result
            .variables
            .iter()
            .map(|v| format!("{v:.4}"))
            .collect();
        let n = c.result.sleepers;
        if c.result.family == PatternFamily::Cell(1) {
            let _ = writeln!(
                s,
                "- N = {n}, `cell:1`: a cell of one bay is the regular layout itself; nothing is \
searched (gain 0). Positions for construction: `{}`.",
                table_name(&l.line.name, c)
            );
            continue;
        }
        let k = c.result.family.cell_len(n).clamp(1, 8).min(n);
        let mid = n / 2;
        let lo = mid.saturating_sub(k / 2).min(n - k);
        let bays: Vec<String> = c.result.spacings_m[lo..lo + k]
            .iter()
            .map(|b| format!("{b:.3}"))
            .collect();
        let _ = writeln!(
            s,
            "- N = {n}, `{}`: {what} = [{}]; bays at mid-rail (from sleeper {}) {} m; bounds [{:.4}, {:.4}] m, resolution {} m, {} start(s), seed {}, {} evaluations. {}{}. Positions for construction: `{}`.",
            c.result.family.label(),
            vars.join(", "),
            lo + 1,
            bays.join(", "),
            c.spec.spacing_min_m,
            c.spec.spacing_max_m,
            c.spec.resolution_m,
            c.spec.starts,
            c.spec.seed,
            c.result.evaluations,
            if verdict.is_empty() { "" } else { "Here " },
            verdict,
            table_name(&l.line.name, c)
        );
    }
    let _ = writeln!(s);
}

/// `lo–hi` of some values with 2 decimals (one value: itself).
fn db_range(v: impl Iterator<Item = f64>) -> String {
    let (lo, hi) = v.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if (hi - lo).abs() < 0.005 {
        format!("{lo:.2}")
    } else {
        format!("{lo:.2} to {hi:.2}")
    }
}

/// The moving car on the regular layout and the pattern winners (`[verify] time_domain`):
/// the table of gains and one sentence comparing them (nothing without the check).
fn moving_car(s: &mut String, l: &LineResult, unit: &str) {
    let rows = &l.pattern_time_domain;
    let Some(first) = rows.first() else {
        return;
    };
    let _ = writeln!(
        s,
        "The moving car (`[verify] time_domain`: the time-domain model, nonlinear Hertz contact, \
{} realisation(s) of {:.3} s, seed {}) on the regular layout and on each winner, both at the \
regular count's worst speed and load of the ranking (and its worst car of a fleet); the \
frequency model on the same Welch bins beside it; gains in dB, positive = the pattern lower:\n",
        first.uniform.realisations, first.uniform.duration_s, first.uniform.seed
    );
    let _ = writeln!(
        s,
        "| N | family | speed, load | gain in the search (dB) | FD on bins uniform / pattern ({unit}) | FD-on-bins gain (dB) | TD uniform / pattern ({unit}) | TD gain (dB) |"
    );
    let _ = writeln!(s, "|---:|---|---|---:|---|---:|---|---:|");
    for w in rows {
        let _ = writeln!(
            s,
            "| {} | `{}` | {:.1} km/h, {}{} | {:.2} | {} / {} | {:.2} | {} / {} | {:.2} |",
            w.sleepers,
            w.family,
            w.uniform.speed_kmh,
            w.uniform.load,
            if w.uniform.vehicle.is_empty() {
                String::new()
            } else {
                format!(", car {}", w.uniform.vehicle)
            },
            w.fd_gain_db,
            e(w.uniform.fd_value),
            e(w.pattern.fd_value),
            w.fd_bins_gain_db,
            e(w.uniform.td_value),
            e(w.pattern.td_value),
            w.td_gain_db
        );
    }
    let holds = rows.iter().all(|w| w.td_gain_db > 0.0);
    let _ = writeln!(
        s,
        "\nThe moving car's gain is {} dB against {} dB on the frequency model's Welch bins and \
{} dB in the search: {}.\n",
        db_range(rows.iter().map(|w| w.td_gain_db)),
        db_range(rows.iter().map(|w| w.fd_bins_gain_db)),
        db_range(rows.iter().map(|w| w.fd_gain_db)),
        if holds {
            "every winner is also lower for the moving car"
        } else {
            "not every winner is lower for the moving car"
        }
    );
}

/// The pattern winners' time-domain checks of every line type as CSV
/// (`tables/pattern_time_domain.csv`), one row per pattern case: the case, the gains (dB) and
/// both layouts' values (the statistic's unit); `None` when no line type has one.
pub fn time_domain_csv(r: &crate::study::results::StudyResults) -> Option<String> {
    if r.lines.iter().all(|l| l.pattern_time_domain.is_empty()) {
        return None;
    }
    let mut t = Table::new(
        "line_type,sleepers,family,speed_kmh,load,vehicle,statistic_unit,fd_gain_db,\
fd_bins_gain_db,td_gain_db,fd_bins_uniform,fd_bins_pattern,td_uniform,td_pattern"
            .split(','),
    );
    for l in &r.lines {
        for w in &l.pattern_time_domain {
            t.row([
                l.line.name.to_string(),
                w.sleepers.to_string(),
                w.family.to_string(),
                w.uniform.speed_kmh.to_string(),
                w.uniform.load.to_string(),
                w.uniform.vehicle.to_string(),
                w.uniform.statistic.unit_label().to_string(),
                w.fd_gain_db.to_string(),
                w.fd_bins_gain_db.to_string(),
                w.td_gain_db.to_string(),
                w.uniform.fd_value.to_string(),
                w.pattern.fd_value.to_string(),
                w.uniform.td_value.to_string(),
                w.pattern.td_value.to_string(),
            ]);
        }
    }
    Some(t.into_string())
}
