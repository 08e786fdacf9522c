//! The cost chart: the sleeper cost per km against the objective, one labelled point per
//! count, the Pareto front (the counts that no other count beats on both: lower cost and
//! lower objective) drawn as a line, and the recommended count marked.
//!
//! The cost is `cost_per_sleeper` × sleepers per km (`1000 · N / length`), in the study's
//! cost unit per km ("cost units per km": the study names no currency).

use super::{chart, series, LineFig, SOURCE};
use crate::study::report::plot::{line_chart, Scale, SeriesStyle};

/// Sleeper cost per km against the worst case, every count labelled, the Pareto front and the
/// recommendation marked (line types with a cost per sleeper only).
pub(super) fn cost_figure(c: &LineFig) -> Option<String> {
    let l = c.l;
    let cost = l.line.cost_per_sleeper?;
    let length = c.r.study.model.layout.length_m;
    let pts: Vec<(usize, (f64, f64))> = l
        .sweep
        .rows
        .iter()
        .map(|row| {
            let per_km = cost * 1000.0 * row.sleepers as f64 / length;
            (row.sleepers, (per_km, row.result.value))
        })
        .collect();
    let xy: Vec<(f64, f64)> = pts.iter().map(|p| p.1).collect();
    let mut out = vec![
        series("counts".into(), xy.clone(), SeriesStyle::Markers),
        series(
            "Pareto front: no count beats it".into(),
            pareto_front(&xy),
            SeriesStyle::Line,
        ),
    ];
    let rec = l.recommendation.as_ref().map(|r| r.sleepers);
    let rec_point = rec.and_then(|n| pts.iter().find(|p| p.0 == n));
    if let Some((n, p)) = rec_point {
        out.push(series(
            format!("recommended: N = {n}"),
            vec![*p],
            SeriesStyle::Markers,
        ));
    }
    let title = format!("{}: sleeper cost against worst-case vibration", c.name);
    let desc = format!(
        "Sleeper cost (cost per sleeper times sleepers per km, in cost units per km) against \
         the worst-case {} ({}, {} scale), one point per sleeper count labelled with the \
         count, the Pareto front as a line and the recommended count marked. {SOURCE}",
        c.stat, c.unit, c.scale_word
    );
    let mut cc = chart(
        (&title, &desc),
        ("sleeper cost (cost units per km)", &c.worst_label()),
        (Scale::Linear, c.value_scale),
        out,
    );
    for (n, p) in &pts {
        if Some(*n) == rec {
            cc.annotations
                .push((p.0, p.1, format!("{n} (recommended)")));
        } else {
            cc.labels.push((p.0, p.1, n.to_string()));
        }
    }
    Some(line_chart(&cc))
}

/// The points no other point beats on both coordinates (lower x and lower y), by ascending x:
/// each has a lower y than every point with a lower x. Ties in x keep the lowest y.
pub(super) fn pareto_front(pts: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut sorted: Vec<(f64, f64)> = pts
        .iter()
        .copied()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    let mut front: Vec<(f64, f64)> = Vec::new();
    for p in sorted {
        if front.last().is_none_or(|q| p.1 < q.1) {
            front.push(p);
        }
    }
    front
}
