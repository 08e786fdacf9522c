//! The report's SVG figures (paper Figs. 2–7, EN 15461 against the limit, cost against
//! vibration, structural utilisation), drawn with [`crate::study::report::plot`]. Pure
//! functions of a finished study ([`StudyResults`]).
//!
//! Invariants: every figure has a title that fits at 800 px (wrapped onto two lines where
//! needed), axis labels that name the quantity and its unit (the objective's statistic by its
//! own name and [`Statistic::unit_label`]), and an SVG `<desc>` saying what is plotted against
//! what, in which units, and where the data come from. Deterministic: the same results give
//! the same bytes.
//!
//! Files: this one (the per-line-type figures and their shared context), `psd` (paper
//! Fig. 2 with its one-third-octave band levels), `cost` (cost against the objective with
//! its Pareto front).

mod cost;
mod psd;

use crate::design::objective::Statistic;
use crate::design::search::SweepRow;
use crate::study::report::plot::{
    heatmap, line_chart, Heatmap, LineChart, Scale, Series, SeriesStyle,
};
use crate::study::results::{line_loads, LineResult, StudyResults};

const W: u32 = 800;
const H: u32 = 500;

/// Where every figure's data come from, for its `<desc>`.
const SOURCE: &str = "Data: computed by sleeper-spacing for this study.";

/// A line chart of the report's size.
fn chart(
    (title, desc): (&str, &str),
    (x, y): (&str, &str),
    (xs, ys): (Scale, Scale),
    series: Vec<Series>,
) -> LineChart {
    LineChart {
        title: title.to_string(),
        desc: desc.to_string(),
        x_label: x.to_string(),
        y_label: y.to_string(),
        x_scale: xs,
        y_scale: ys,
        series,
        width: W,
        height: H,
        ..LineChart::default()
    }
}

fn series(name: String, points: Vec<(f64, f64)>, style: SeriesStyle) -> Series {
    Series::new(name, points, style)
}

/// The statistic's name for people, as the axis labels give it (its unit is
/// [`Statistic::unit_label`]).
fn statistic_words(s: Statistic) -> &'static str {
    match s {
        Statistic::Peak => "PSD peak",
        Statistic::BandRms => "band rms displacement",
        Statistic::VelocityPeak => "velocity PSD peak",
        Statistic::AccelerationPeak => "acceleration PSD peak",
        Statistic::ThirdOctaveMax => "largest one-third-octave mean square",
        Statistic::SoundPowerA => "A-weighted sound power",
    }
}

/// The counts the per-count figures show: the study's figure counts that the line type
/// sweeps, else its best, median and worst ranked counts.
fn figure_counts(r: &StudyResults, l: &LineResult) -> Vec<usize> {
    let have: Vec<usize> = r
        .study
        .figures
        .sleepers
        .iter()
        .copied()
        .filter(|n| l.sweep.rows.iter().any(|row| row.sleepers == *n))
        .collect();
    if !have.is_empty() {
        return have;
    }
    let ranked = l.sweep.ranked();
    let mut v = vec![
        ranked[0].sleepers,
        ranked[ranked.len() / 2].sleepers,
        ranked[ranked.len() - 1].sleepers,
    ];
    v.dedup();
    v
}

fn spacing_label(r: &StudyResults, n: usize) -> String {
    format!(
        "N = {n} (a = {:.3} m)",
        r.study.model.layout.length_m / n as f64
    )
}

/// What every per-line-type figure needs: the line, its loads and speeds, the statistic's
/// unit, the index of the figure load and the counts the per-count figures show.
struct LineFig<'a> {
    r: &'a StudyResults,
    l: &'a LineResult,
    name: &'a str,
    loads: Vec<String>,
    speeds: &'a [f64],
    unit: &'static str,
    stat: &'static str,
    /// The value axis: logarithmic for the linear statistics (their values span decades),
    /// linear for a level in dB (already logarithmic).
    value_scale: Scale,
    /// "log" or "linear", for a figure's `<desc>`.
    scale_word: &'static str,
    li_fig: usize,
    counts: Vec<usize>,
}

impl<'a> LineFig<'a> {
    fn new(r: &'a StudyResults, l: &'a LineResult) -> Self {
        let fig_load = r.study.figures.load.clone().unwrap_or_default();
        let loads = line_loads(&r.study, &l.line);
        let li_fig = loads
            .iter()
            .position(|x| x.eq_ignore_ascii_case(&fig_load))
            .unwrap_or(0);
        Self {
            r,
            l,
            name: &l.line.name,
            speeds: &l.line.envelope.speeds_kmh,
            unit: l.line.envelope.statistic.unit_label(),
            stat: statistic_words(l.line.envelope.statistic),
            value_scale: if l.line.envelope.statistic.is_db() {
                Scale::Linear
            } else {
                Scale::Log10
            },
            scale_word: if l.line.envelope.statistic.is_db() {
                "linear"
            } else {
                "log"
            },
            li_fig,
            counts: figure_counts(r, l),
            loads,
        }
    }

    fn rows(&self) -> impl Iterator<Item = &'a SweepRow> + '_ {
        let rows = &self.l.sweep.rows;
        self.counts
            .iter()
            .filter_map(move |&n| rows.iter().find(|row| row.sleepers == n))
    }

    fn label(&self, n: usize) -> String {
        spacing_label(self.r, n)
    }

    /// The statistic and its unit, e.g. "PSD peak (m²/Hz)".
    fn y_label(&self) -> String {
        format!("{} ({})", self.stat, self.unit)
    }

    /// The objective (the worst case over the envelope) and its unit, e.g. "worst-case PSD
    /// peak (m²/Hz)".
    fn worst_label(&self) -> String {
        format!("worst-case {} ({})", self.stat, self.unit)
    }

    /// The counts shown, for a `<desc>`: "N = 77, 83, 89".
    fn counts_words(&self) -> String {
        let n: Vec<String> = self.counts.iter().map(|n| n.to_string()).collect();
        format!("N = {}", n.join(", "))
    }
}

/// Every figure of a finished study, `(file stem, SVG)`, in a fixed order.
pub fn figures(r: &StudyResults) -> Vec<(String, String)> {
    let mut out = vec![("fig2_psd".to_string(), psd::fig2_psd(r))];
    for l in &r.lines {
        let c = LineFig::new(r, l);
        let name = c.name;
        out.push((format!("{name}_fig3_peak_vs_speed"), fig3_against_speed(&c)));
        out.push((format!("{name}_fig4_peak_vs_load"), fig4_against_load(&c)));
        for (load, svg) in fig5_maps(&c) {
            out.push((format!("{name}_fig5_map_{load}"), svg));
        }
        out.push((
            format!("{name}_fig6_worst_vs_count"),
            fig6_against_count(&c),
        ));
        out.push((format!("{name}_fig7_decay_eq9"), fig7_decay_eq9(&c)));
        out.push((format!("{name}_en15461"), en15461_figure(&c)));
        if let Some(svg) = cost::cost_figure(&c) {
            out.push((format!("{name}_cost"), svg));
        }
        if let Some(svg) = structure_figure(&c) {
            out.push((format!("{name}_structure"), svg));
        }
    }
    out
}

/// Utilisation of each structural limit against the count (the largest over the loads and
/// cars), with the 100 % line: where the widest spacing the structure allows lies. Only for
/// line types with a structural limit.
fn structure_figure(c: &LineFig) -> Option<String> {
    use crate::design::structure::Quantity;
    let l = c.l;
    let mut out: Vec<Series> = Vec::new();
    for q in Quantity::ALL {
        let pts: Vec<(f64, f64)> = l
            .structure
            .iter()
            .filter_map(|cs| cs.utilisation(q).map(|u| (cs.sleepers as f64, 100.0 * u)))
            .collect();
        if !pts.is_empty() {
            out.push(series(
                format!("design {}", q.words()),
                pts,
                SeriesStyle::LineMarkers,
            ));
        }
    }
    if out.is_empty() {
        return None;
    }
    let (lo, hi) = (
        l.structure.first()?.sleepers as f64,
        l.structure.last()?.sleepers as f64,
    );
    out.push(series(
        "limit (100 %)".into(),
        vec![(lo, 100.0), (hi, 100.0)],
        SeriesStyle::Dashed,
    ));
    let title = format!(
        "{}: utilisation of the structural limits (design values) against the count",
        c.name
    );
    let desc = format!(
        "Utilisation of each structural limit (%, design values, the largest over the loads \
         and cars) against the number of sleepers on the rail, with the 100 % limit dashed. {SOURCE}"
    );
    Some(line_chart(&chart(
        (&title, &desc),
        ("sleepers on the rail", "utilisation of the limit (%)"),
        (Scale::Linear, Scale::Linear),
        out,
    )))
}

/// Paper Fig. 3: the grid worst against speed (first position, the figure load).
fn fig3_against_speed(c: &LineFig) -> String {
    let s3: Vec<Series> = c
        .rows()
        .map(|row| {
            let pts = c
                .speeds
                .iter()
                .zip(&row.result.grid[0][c.li_fig])
                .map(|(v, g)| (*v, *g))
                .collect();
            series(c.label(row.sleepers), pts, SeriesStyle::LineMarkers)
        })
        .collect();
    let load = &c.loads[c.li_fig];
    let title = format!(
        "{}: {} against speed, {load} (paper Fig. 3)",
        c.name, c.stat
    );
    let desc = format!(
        "{} ({}, {} scale) against speed (km/h) under {load}, at the first position of the \
         envelope's speed grid, for {}. {SOURCE}",
        c.stat,
        c.unit,
        c.scale_word,
        c.counts_words()
    );
    line_chart(&chart(
        (&title, &desc),
        ("speed (km/h)", &c.y_label()),
        (Scale::Linear, c.value_scale),
        s3,
    ))
}

/// Paper Fig. 4: against payload, at the envelope speed nearest the figure speed.
fn fig4_against_load(c: &LineFig) -> String {
    let v_fig = c.r.study.figures.speed_kmh;
    let speeds = c.speeds;
    let si = (0..speeds.len())
        .min_by(|&a, &b| {
            (speeds[a] - v_fig)
                .abs()
                .total_cmp(&(speeds[b] - v_fig).abs())
        })
        .unwrap_or(0);
    let payload_t: Vec<f64> = c
        .loads
        .iter()
        .map(|n| {
            c.r.study
                .model
                .load(n)
                .map_or(0.0, |lc| lc.payload_kg / 1000.0)
        })
        .collect();
    let s4: Vec<Series> = c
        .rows()
        .map(|row| {
            let pts = (0..c.loads.len())
                .map(|li| (payload_t[li], row.result.grid[0][li][si]))
                .collect();
            series(c.label(row.sleepers), pts, SeriesStyle::LineMarkers)
        })
        .collect();
    let title = format!(
        "{}: {} against payload at {} km/h (paper Fig. 4)",
        c.name, c.stat, speeds[si]
    );
    let desc = format!(
        "{} ({}, {} scale) against the payload (t) of each load case at {} km/h, first \
         position, for {}. {SOURCE}",
        c.stat,
        c.unit,
        c.scale_word,
        speeds[si],
        c.counts_words()
    );
    line_chart(&chart(
        (&title, &desc),
        ("payload (t)", &c.y_label()),
        (Scale::Linear, c.value_scale),
        s4,
    ))
}

/// Paper Fig. 5: speed × count maps, one per load, `(load, SVG)`.
fn fig5_maps(c: &LineFig) -> Vec<(String, String)> {
    let rows = &c.l.sweep.rows;
    let xs: Vec<f64> = rows.iter().map(|row| row.sleepers as f64).collect();
    c.loads
        .iter()
        .enumerate()
        .map(|(li, load)| {
            let z: Vec<Vec<f64>> = (0..c.speeds.len())
                .map(|si| rows.iter().map(|row| row.result.grid[0][li][si]).collect())
                .collect();
            let svg = heatmap(&Heatmap {
                title: format!(
                    "{}: {} by speed and sleeper count, {load} (paper Fig. 5)",
                    c.name, c.stat
                ),
                desc: format!(
                    "Colour map of the {} ({}, {} colour scale) over speed (km/h) and the \
                     number of sleepers on the rail, under {load}, first position. {SOURCE}",
                    c.stat, c.unit, c.scale_word
                ),
                x_label: "sleepers on the rail".into(),
                y_label: "speed (km/h)".into(),
                x: xs.clone(),
                y: c.speeds.to_vec(),
                z,
                log_z: c.value_scale == Scale::Log10,
                z_label: c.y_label(),
                width: W,
                height: H,
            });
            (load.clone(), svg)
        })
        .collect()
}

/// Paper Fig. 6: the worst case against count, per load (grid) and overall (refined), the
/// valleys annotated.
fn fig6_against_count(c: &LineFig) -> String {
    let rows = &c.l.sweep.rows;
    let mut s6: Vec<Series> = c
        .loads
        .iter()
        .enumerate()
        .map(|(li, load)| {
            let pts = rows
                .iter()
                .map(|row| {
                    let m = row
                        .result
                        .grid
                        .iter()
                        .flat_map(|pg| pg[li].iter().copied())
                        .fold(0.0, f64::max);
                    (row.sleepers as f64, m)
                })
                .collect();
            series(format!("{load} (grid)"), pts, SeriesStyle::Dashed)
        })
        .collect();
    // p10–p90 of the tolerance samples: along p90, back along p10
    let band: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.sleepers as f64, r.result.robust.as_ref()?.p90?)))
        .chain(
            rows.iter()
                .rev()
                .filter_map(|r| Some((r.sleepers as f64, r.result.robust.as_ref()?.p10?))),
        )
        .collect();
    if !band.is_empty() {
        s6.push(series(
            "p10–p90 of the tolerance samples".into(),
            band,
            SeriesStyle::Band,
        ));
    }
    // refined between the grid points only where the envelope asks and the statistic has a
    // refinement (the noise statistic takes the grid's worst case)
    let env = &c.l.line.envelope;
    let refined = if env.refine && !env.statistic.is_noise() {
        ", refined"
    } else {
        ""
    };
    let objective = match rows.first().and_then(|r| r.result.robust.as_ref()) {
        Some(x) if !x.samples.is_empty() => format!(
            "objective: {} of {} samples",
            x.sample_stat.name(),
            x.samples.len()
        ),
        Some(_) => format!("worst case over the fleet{refined}"),
        None => format!("worst case{refined}"),
    };
    s6.push(series(
        objective,
        rows.iter()
            .map(|row| (row.sleepers as f64, row.result.value))
            .collect(),
        SeriesStyle::LineMarkers,
    ));
    let title = format!(
        "{}: worst case against sleeper count (paper Fig. 6)",
        c.name
    );
    let desc = format!(
        "The worst-case {} ({}, {} scale) against the number of sleepers on the rail: per \
         load on the envelope grid (dashed) and the refined objective (solid), the valleys \
         labelled with their count. {SOURCE}",
        c.stat, c.unit, c.scale_word
    );
    let mut c6 = chart(
        (&title, &desc),
        ("sleepers on the rail", &c.worst_label()),
        (Scale::Linear, c.value_scale),
        s6,
    );
    for row in rows {
        if row.extremum == "valley" {
            c6.annotations.push((
                row.sleepers as f64,
                row.result.value,
                format!("{}", row.sleepers),
            ));
        }
    }
    line_chart(&c6)
}

/// Paper Fig. 7: the eq. 9 decay rate against speed, best and worst count.
fn fig7_decay_eq9(c: &LineFig) -> String {
    let v = &c.l.verification;
    let title = format!(
        "{}: decay rate (paper eq. 9) against speed (paper Fig. 7)",
        c.name
    );
    let desc = format!(
        "Track decay rate by the paper's eq. 9 (dB/m) against speed (km/h) for the best and \
         the worst sleeper count. {SOURCE}"
    );
    line_chart(&chart(
        (&title, &desc),
        ("speed (km/h)", "decay rate (dB/m)"),
        (Scale::Linear, Scale::Linear),
        vec![
            series(
                format!("best, {}", c.label(v.best)),
                v.best_eq9.clone(),
                SeriesStyle::LineMarkers,
            ),
            series(
                format!("worst, {}", c.label(v.worst)),
                v.worst_eq9.clone(),
                SeriesStyle::LineMarkers,
            ),
        ],
    ))
}

/// The EN ISO 3095 / TSI limit as the standard states it: one value per one-third-octave
/// band, held across the band (from `f_c·2^(−1/6)` to `f_c·2^(1/6)`), so the curve is a
/// staircase with its risers at the band edges, never a line sloped between band centres.
/// A band without a limit ends the staircase (no segment bridges it).
pub(crate) fn limit_steps(rows: &[crate::study::results::DecayRow]) -> Vec<(f64, f64)> {
    let edge = 2f64.powf(1.0 / 6.0);
    let mut pts = Vec::new();
    let mut last_hi: Option<f64> = None;
    for r in rows {
        let Some(x) = r.limit_db_per_m else {
            if last_hi.is_some() {
                break;
            }
            continue;
        };
        let (lo, hi) = (r.band_hz / edge, r.band_hz * edge);
        // consecutive bands share an edge: the riser is drawn at that edge
        pts.push((last_hi.unwrap_or(lo), x));
        pts.push((hi, x));
        last_hi = Some(hi);
    }
    pts
}

/// EN 15461 decay spectra of the best and worst counts against the EN ISO 3095 limit.
fn en15461_figure(c: &LineFig) -> String {
    let l = c.l;
    let v = &l.verification;
    let band_series = |n: usize, label: &str| -> Series {
        let i = l
            .sweep
            .rows
            .iter()
            .position(|row| row.sleepers == n)
            .unwrap_or(0);
        let pts = l.decay[i]
            .iter()
            .map(|d| (d.band_hz, d.decay_db_per_m))
            .collect();
        series(
            format!("{label}, {}", c.label(n)),
            pts,
            SeriesStyle::LineMarkers,
        )
    };
    let limit = limit_steps(&l.decay[0]);
    let title = format!(
        "{}: EN 15461 track decay rate against the EN ISO 3095 limit",
        c.name
    );
    let desc = format!(
        "Track decay rate (dB/m, log scale) per one-third-octave band (Hz, log scale) by \
         EN 15461 for the best and the worst sleeper count, with the EN ISO 3095 / TSI minimum \
         as a dashed staircase. {SOURCE}"
    );
    line_chart(&chart(
        (&title, &desc),
        ("one-third-octave band (Hz)", "decay rate (dB/m)"),
        (Scale::Log10, Scale::Log10),
        vec![
            band_series(v.best, "best"),
            band_series(v.worst, "worst"),
            series(
                "EN ISO 3095 / TSI minimum".into(),
                limit,
                SeriesStyle::Dashed,
            ),
        ],
    ))
}

#[cfg(test)]
mod tests;
