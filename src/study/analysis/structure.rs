//! The structural checks of a line type's counts (`[structure]`, MODEL.md §11): per count
//! the rail seat load, the ballast pressure and the rail bending stress against the limits,
//! and the sentences the recommendation quotes from them.

use rayon::prelude::*;

use crate::design::structure::{check_shared, StaticSolves};
use crate::error::Result;
use crate::study::results::CountStructure;
use crate::study::spec::{ResolvedLineType, ResolvedStudy};

/// What the structural limits did to the recommendation `pick`: the counts with fewer
/// sleepers that a limit excluded, grouped by the limit (and load) that binds them
/// ("74–77 excluded: design rail seat load above the 25.5 kN limit under AW1, up to
/// 112 %"), and the pick's own largest utilisation. `None` without limits.
pub(super) fn structure_sentence(structure: &[CountStructure], pick: usize) -> Option<String> {
    let pick_c = structure.iter().find(|c| c.sleepers == pick)?;
    let mut groups: Vec<(String, Vec<usize>, f64)> = Vec::new();
    for c in structure.iter().filter(|c| c.sleepers < pick) {
        let Some((check, row)) = c.worst_exceeded() else {
            continue;
        };
        let key = format!(
            "design {} above the {} limit under {}",
            row.quantity.words(),
            row.quantity.pretty(row.limit.unwrap_or(0.0)),
            check.load
        );
        let u = row.utilisation.unwrap_or(0.0);
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => {
                g.1.push(c.sleepers);
                g.2 = g.2.max(u);
            }
            None => groups.push((key, vec![c.sleepers], u)),
        }
    }
    let own = pick_c.checks.iter().flat_map(|c| {
        c.rows
            .iter()
            .filter_map(move |r| r.utilisation.map(|u| (u, r.quantity, c.load.clone())))
    });
    let own = own.max_by(|a, b| a.0.total_cmp(&b.0));
    let mut parts: Vec<String> = groups
        .iter()
        .map(|(key, counts, u)| {
            format!(
                "{} excluded: {key} (up to {:.0} % of it)",
                ranges(counts),
                100.0 * u
            )
        })
        .collect();
    match own {
        Some((u, q, load)) => parts.push(format!(
            "structural limits: {pick} uses at most {:.0} % of one (design {} under {load})",
            100.0 * u,
            q.words()
        )),
        None if parts.is_empty() => return None,
        None => {}
    }
    Some(parts.join("; "))
}

/// Why no count is recommended when every count that passes the decay rule exceeds a
/// structural limit: the count closest to the limits, which limit it exceeds and by how much.
pub(super) fn no_count_within_limits(structure: &[CountStructure]) -> String {
    let closest = structure
        .iter()
        .filter_map(|c| c.worst_exceeded().map(|(ch, r)| (c.sleepers, ch, r)))
        .min_by(|a, b| {
            a.2.utilisation
                .unwrap_or(0.0)
                .total_cmp(&b.2.utilisation.unwrap_or(0.0))
        });
    match closest {
        Some((n, ch, r)) => format!(
            "every count that passes the decay requirement exceeds a structural limit; the \
             closest, {n}, has a design {} of {} against the {} limit under {} ({:+.1} %)",
            r.quantity.words(),
            r.quantity.pretty(r.design_value),
            r.quantity.pretty(r.limit.unwrap_or(0.0)),
            ch.load,
            100.0 * (r.utilisation.unwrap_or(1.0) - 1.0)
        ),
        None => "no count passes".to_string(),
    }
}

/// The structural check of every count of a line type (empty without `[structure]`): the
/// model's car, or every car of the envelope's fleet, under every load case of the envelope,
/// the design value at the envelope's top speed. The static solves come from `statics`, one
/// cache for the study's line types, where another line type made them (the same design,
/// positions and first load).
pub(super) fn structure_checks(
    s: &ResolvedStudy,
    line: &ResolvedLineType,
    counts: &[usize],
    statics: &StaticSolves,
) -> Result<Vec<CountStructure>> {
    let Some(st) = &line.structure else {
        return Ok(Vec::new());
    };
    let env = &line.envelope;
    let top = env.speeds_kmh.iter().copied().fold(0.0, f64::max);
    let cars = crate::design::robust::fleet_models(&s.model, env)?;
    counts
        .par_iter()
        .map(|&n| -> Result<CountStructure> {
            let mut checks = Vec::new();
            for (car, base) in &cars {
                let mut m = base.clone();
                m.layout.sleepers = n;
                let loads: Vec<String> = if env.loads.is_empty() {
                    m.loads.0.iter().map(|l| l.name.clone()).collect()
                } else {
                    env.loads.clone()
                };
                let mut c = check_shared(&m, env, st, &loads, top, Some(statics))?;
                if !car.is_empty() {
                    for ch in &mut c {
                        ch.load = format!("{} ({car})", ch.load);
                    }
                }
                checks.extend(c);
            }
            Ok(CountStructure {
                sleepers: n,
                checks,
            })
        })
        .collect()
}

/// Counts as ranges: `[74, 75, 76, 77, 80]` → "74–77, 80".
pub(super) fn ranges(counts: &[usize]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut i = 0;
    while i < counts.len() {
        let mut j = i;
        while j + 1 < counts.len() && counts[j + 1] == counts[j] + 1 {
            j += 1;
        }
        parts.push(if j > i {
            format!("{}–{}", counts[i], counts[j])
        } else {
            counts[i].to_string()
        });
        i = j + 1;
    }
    parts.join(", ")
}
