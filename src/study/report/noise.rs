//! The report's noise section per line type (`[noise]`, MODEL.md §10): the one-third-octave
//! sound power of the rail and the sleepers of the top counts at their worst A-weighted case,
//! the decay-rate estimate beside the rail (for comparison only), the A-weighted totals and
//! what the analysis concludes ([`crate::study::results::NoiseSection`]); its table
//! `tables/<line>_noise.csv`, the pattern winners' table `tables/<line>_pattern_noise.csv`
//! and the figure `figures/<line>_noise.svg`. Pure: formats recorded numbers.

use std::fmt::Write as _;

use crate::design::noise::NoiseBand;
use crate::numerics::acoustics::db_sum;
use crate::study::report::csv::{opt, Table};
use crate::study::report::plot::{line_chart, LineChart, Scale, Series, SeriesStyle};
use crate::study::results::{LineResult, NoiseCase, NoiseSection};

/// The first columns of `tables/<line>_noise.csv`; the rest are `sleeper noise`'s
/// ([`crate::study::report::commands::csv::NOISE_HEADER`], then
/// [`crate::study::report::commands::csv::NOISE_CASE_HEADER`]), in its order, then the
/// A-weighting of the band.
pub const NOISE_TABLE_HEAD: &str = "rank,sleepers";

/// `sleeper noise`'s columns, in its order (its `NOISE_HEADER` then `NOISE_CASE_HEADER`,
/// written out here because the commands' module renders through this folder's Markdown;
/// `tests/study/noise_report.rs` checks that they are the command's).
pub const SLEEPER_NOISE_COLUMNS: &str = "band_hz,rail_velocity_integral_m3_per_s2,\
rail_velocity_m2_per_s2,decay_db_per_m,sigma_rail,rail_lw_db,rail_lw_decay_db,sleeper_lw_db,\
total_lw_db,total_lwa_db,worst_speed_kmh,worst_load,worst_position_offset_m,worst_vehicle";

/// The header of `tables/<line>_pattern_noise.csv`.
pub const PATTERN_NOISE_HEADER: &str = "family,sleepers,uniform_lwa_db,pattern_lwa_db,gain_dba,\
uniform_speed_kmh,uniform_load,pattern_speed_kmh,pattern_load";

/// The A-weighted total of one part of a spectrum (`part` of each band, dB re 1 pW), dB(A);
/// `None` when no band has it.
fn part_lwa(
    c: &NoiseCase,
    part: impl Fn(&crate::design::noise::NoiseBand) -> Option<f64>,
) -> Option<f64> {
    let v: Vec<f64> = c
        .spectrum
        .bands
        .iter()
        .filter_map(|b| part(b).map(|x| x + b.a_weighting_db))
        .collect();
    (!v.is_empty()).then(|| db_sum(v))
}

fn db(x: Option<f64>) -> String {
    x.map_or_else(|| "–".to_string(), |v| format!("{v:.1}"))
}

/// The worst case in words: `80 km/h, AW3, car offset +0.27 m` (or `mean over positions`),
/// and the fleet car.
fn case_words(c: &NoiseCase) -> String {
    let car = if c.vehicle.is_empty() {
        String::new()
    } else {
        format!(", car `{}`", c.vehicle)
    };
    let at = c.position_offset_m.map_or_else(
        || "mean over positions".to_string(),
        |x| format!("car offset {x:+.3} m"),
    );
    format!("{} km/h, {}, {at}{car}", c.speed_kmh, c.load)
}

/// The section (nothing without `[noise]`): what is computed, the totals per count, the
/// spectrum table, the ranking note, the links.
pub fn section(s: &mut String, l: &LineResult) {
    let Some(sec) = &l.noise else {
        return;
    };
    let name = &l.line.name;
    let _ = writeln!(s, "### Rolling noise from the track\n");
    let (lo, hi) = band_range(sec);
    let _ = writeln!(
        s,
        "The sound power of one rail and its sleepers (MODEL.md §10), dB re 1 pW per \
one-third-octave band over {lo}–{hi} Hz, of the top {} counts of the ranking, each at its worst \
A-weighted case over the line type's envelope (every speed, load, car position and fleet car; \
the offset is the car's from the model's vehicle position): the rail from its velocity integrated \
along the rail `I_v` and its radiation ratio, the sleepers from their velocities (on a support \
with a sleeper mass only). The decay-rate estimate `(8.686/Δ)·Σ⟨v_j²⟩` (TWINS-style, with the \
track's EN 15461 decay `Δ`) is shown beside the rail for comparison only: on a discretely \
supported rail it overstates `I_v` near pinned–pinned, and it is never the level used. The \
track's radiation only: the wheels' is not in these levels.\n",
        sec.cases.len()
    );
    let _ = writeln!(
        s,
        "| rank | N | worst case | rail (dB(A)) | rail, decay estimate (dB(A), comparison) | sleepers (dB(A)) | total (dB(A)) |"
    );
    let _ = writeln!(s, "|---:|---:|---|---:|---:|---:|---:|");
    for (k, c) in sec.cases.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {:.1} |",
            k + 1,
            c.sleepers,
            case_words(c),
            db(part_lwa(c, |b| Some(b.rail_lw_db))),
            db(part_lwa(c, |b| Some(b.rail_lw_decay_db))),
            db(part_lwa(c, |b| b.sleeper_lw_db)),
            c.spectrum.total_lwa_db
        );
    }
    let _ = writeln!(s);
    spectrum_table(s, sec);
    if !sec.ranking_note.is_empty() {
        let _ = writeln!(s, "{}\n", sec.ranking_note);
    }
    let _ = writeln!(
        s,
        "![sound power per band](figures/{name}_noise.svg)\n\nEvery band: `tables/{name}_noise.csv`{}.\n",
        if sec.patterns.is_empty() {
            String::new()
        } else {
            format!("; the pattern winners: `tables/{name}_pattern_noise.csv`")
        }
    );
}

/// The lowest and highest band centre of the section, Hz.
fn band_range(sec: &NoiseSection) -> (f64, f64) {
    let bands = sec
        .cases
        .first()
        .map(|c| &c.spectrum.bands[..])
        .unwrap_or(&[]);
    (
        bands.first().map_or(0.0, |b| b.band_hz),
        bands.last().map_or(0.0, |b| b.band_hz),
    )
}

/// One row per band: the A-weighting, and per count the rail, its decay-rate estimate and
/// the sleepers, dB re 1 pW (unweighted).
fn spectrum_table(s: &mut String, sec: &NoiseSection) {
    let mut head = String::from("| band (Hz) | A (dB) |");
    let mut rule = String::from("|---:|---:|");
    for c in &sec.cases {
        let n = c.sleepers;
        let _ = write!(
            head,
            " {n}: rail (dB) | {n}: rail, decay est. (dB) | {n}: sleepers (dB) |"
        );
        rule.push_str("---:|---:|---:|");
    }
    let _ = writeln!(s, "{head}\n{rule}");
    let Some(first) = sec.cases.first() else {
        return;
    };
    for (i, b) in first.spectrum.bands.iter().enumerate() {
        let _ = write!(s, "| {} | {:.1} |", b.band_hz, b.a_weighting_db);
        for c in &sec.cases {
            match c.spectrum.bands.get(i) {
                Some(x) => {
                    let _ = write!(
                        s,
                        " {:.1} | {:.1} | {} |",
                        x.rail_lw_db,
                        x.rail_lw_decay_db,
                        db(x.sleeper_lw_db)
                    );
                }
                None => s.push_str(" – | – | – |"),
            }
        }
        s.push('\n');
    }
    let _ = writeln!(s);
}

/// The columns of `sleeper noise` for one band, in its header's order
/// ([`crate::study::report::commands::csv::NOISE_HEADER`]): `sleeper_lw_db` empty without a
/// sleeper mass, `total_lwa_db` the spectrum's A-weighted total. The command's CSV and the
/// report's noise table both write their bands through it.
pub fn band_fields(b: &NoiseBand, total_lwa_db: f64) -> [String; 10] {
    [
        b.band_hz.to_string(),
        b.rail_velocity_integral_m3_per_s2.to_string(),
        b.rail_velocity_m2_per_s2.to_string(),
        b.decay_db_per_m.to_string(),
        b.sigma_rail.to_string(),
        b.rail_lw_db.to_string(),
        b.rail_lw_decay_db.to_string(),
        opt(b.sleeper_lw_db),
        b.total_lw_db.to_string(),
        total_lwa_db.to_string(),
    ]
}

/// `tables/<line>_noise.csv`: one row per count (rank order) and band, [`NOISE_TABLE_HEAD`]
/// then `sleeper noise`'s columns at the worst case (its speed and load), then
/// `a_weighting_db`. `None` without
/// `[noise]`.
pub fn noise_csv(l: &LineResult) -> Option<String> {
    let sec = l.noise.as_ref()?;
    let header = NOISE_TABLE_HEAD
        .split(',')
        .chain(SLEEPER_NOISE_COLUMNS.split(','))
        .chain(std::iter::once("a_weighting_db"));
    let mut t = Table::new(header);
    for (k, c) in sec.cases.iter().enumerate() {
        for b in &c.spectrum.bands {
            let head = [(k + 1).to_string(), c.sleepers.to_string()];
            let case = [
                c.speed_kmh.to_string(),
                c.load.clone(),
                opt(c.position_offset_m),
                c.vehicle.clone(),
                b.a_weighting_db.to_string(),
            ];
            t.row(
                head.into_iter()
                    .chain(band_fields(b, c.spectrum.total_lwa_db))
                    .chain(case),
            );
        }
    }
    Some(t.into_string())
}

/// `tables/<line>_pattern_noise.csv` ([`PATTERN_NOISE_HEADER`]), one row per pattern case;
/// `None` without pattern noise rows.
pub fn pattern_noise_csv(l: &LineResult) -> Option<String> {
    let sec = l.noise.as_ref()?;
    if sec.patterns.is_empty() {
        return None;
    }
    let mut t = Table::new(PATTERN_NOISE_HEADER.split(','));
    for p in &sec.patterns {
        t.row([
            p.family.clone(),
            p.sleepers.to_string(),
            p.uniform.spectrum.total_lwa_db.to_string(),
            p.pattern.spectrum.total_lwa_db.to_string(),
            p.gain_dba.to_string(),
            p.uniform.speed_kmh.to_string(),
            p.uniform.load.clone(),
            p.pattern.speed_kmh.to_string(),
            p.pattern.load.clone(),
        ]);
    }
    Some(t.into_string())
}

/// `figures/<line>_noise.svg`: the sound power per band of the top counts, the rail solid
/// with markers, its decay-rate estimate dashed, the sleepers as markers, one colour per
/// count. `None` without `[noise]`.
pub fn noise_figure(l: &LineResult) -> Option<String> {
    let sec = l.noise.as_ref()?;
    let mut series = Vec::new();
    for (k, c) in sec.cases.iter().enumerate() {
        let pts = |f: &dyn Fn(&crate::design::noise::NoiseBand) -> Option<f64>| -> Vec<(f64, f64)> {
            c.spectrum
                .bands
                .iter()
                .filter_map(|b| f(b).map(|y| (b.band_hz, y)))
                .collect()
        };
        let n = c.sleepers;
        series.push(
            Series::new(
                format!("{n}: rail"),
                pts(&|b| Some(b.rail_lw_db)),
                SeriesStyle::LineMarkers,
            )
            .with_colour(k),
        );
        series.push(
            Series::new(
                format!("{n}: rail, decay estimate"),
                pts(&|b| Some(b.rail_lw_decay_db)),
                SeriesStyle::Dashed,
            )
            .with_colour(k),
        );
        let sl = pts(&|b| b.sleeper_lw_db);
        if !sl.is_empty() {
            series.push(
                Series::new(format!("{n}: sleepers"), sl, SeriesStyle::Markers).with_colour(k),
            );
        }
    }
    let (lo, hi) = band_range(sec);
    let title = format!(
        "Sound power of one rail per one-third-octave band, top counts at their worst dB(A) \
         case, {lo}–{hi} Hz ({})",
        l.line.name
    );
    let desc = format!(
        "Sound power level (dB re 1 pW) against the one-third-octave band centre (Hz, log \
         scale) of one rail and its sleepers (MODEL.md §10), for the top {} counts of line type \
         '{}', each at its worst A-weighted case over the envelope: the rail from the velocity \
         integrated along the rail (solid), the TWINS-style decay-rate estimate for comparison \
         (dashed), the sleepers (markers, on a support with a sleeper mass). Data: computed by \
         sleeper-spacing for this study.",
        sec.cases.len(),
        l.line.name
    );
    let c = LineChart {
        title,
        desc,
        x_label: "one-third-octave band centre (Hz)".into(),
        y_label: "sound power level (dB re 1 pW)".into(),
        x_scale: Scale::Log10,
        y_scale: Scale::Linear,
        series,
        ..LineChart::default()
    };
    Some(line_chart(&c))
}
