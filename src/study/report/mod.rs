//! Rendering a finished study: `report.md`, `results.json`, `tables/*.csv`, `figures/*.svg`,
//! as a map from relative path to bytes. Pure and deterministic functions of a
//! [`StudyResults`] value ([`crate::study::analysis::finish`] computes it); they compute no
//! physics, and one place ([`crate::study::batch`]) writes the files.

pub mod commands;
pub mod csv;
pub mod export;
pub mod figures;
pub mod markdown;
pub mod noise;
pub mod patterns;
pub mod plot;
pub mod tables;

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::error::Result;
use crate::study::results::{line_loads, StudyResults};
use tables::{decay_csv, grid_csv, ranking_csv, refinement_csv, structure_csv, time_domain_csv};

/// Render every file of a finished study (relative path → bytes). Pure.
pub fn render(r: &StudyResults) -> Result<BTreeMap<PathBuf, Vec<u8>>> {
    let mut files = BTreeMap::new();
    let mut json = serde_json::to_vec_pretty(r).unwrap_or_default();
    json.push(b'\n');
    files.insert(PathBuf::from("results.json"), json);
    for l in &r.lines {
        let n = &l.line.name;
        let loads = line_loads(&r.study, &l.line);
        files.insert(
            PathBuf::from(format!("tables/{n}_ranking.csv")),
            ranking_csv(l).into_bytes(),
        );
        files.insert(
            PathBuf::from(format!("tables/{n}_decay_en15461.csv")),
            decay_csv(l).into_bytes(),
        );
        files.insert(
            PathBuf::from(format!("tables/{n}_grid.csv")),
            grid_csv(l, &loads).into_bytes(),
        );
        files.insert(
            PathBuf::from(format!("tables/{n}_refinement.csv")),
            refinement_csv(l).into_bytes(),
        );
        if let Some(csv) = structure_csv(l) {
            files.insert(
                PathBuf::from(format!("tables/{n}_structure.csv")),
                csv.into_bytes(),
            );
        }
        for (path, csv) in patterns::tables(l) {
            files.insert(PathBuf::from(path), csv.into_bytes());
        }
        if let Some(csv) = noise::noise_csv(l) {
            files.insert(
                PathBuf::from(format!("tables/{n}_noise.csv")),
                csv.into_bytes(),
            );
        }
        if let Some(csv) = noise::pattern_noise_csv(l) {
            files.insert(
                PathBuf::from(format!("tables/{n}_pattern_noise.csv")),
                csv.into_bytes(),
            );
        }
        if let Some(svg) = noise::noise_figure(l) {
            files.insert(
                PathBuf::from(format!("figures/{n}_noise.svg")),
                svg.into_bytes(),
            );
        }
    }
    if let Some(csv) = time_domain_csv(r) {
        files.insert(PathBuf::from("tables/time_domain.csv"), csv.into_bytes());
    }
    if let Some(csv) = patterns::time_domain_csv(r) {
        files.insert(
            PathBuf::from("tables/pattern_time_domain.csv"),
            csv.into_bytes(),
        );
    }
    for (name, svg) in figures::figures(r) {
        files.insert(
            PathBuf::from(format!("figures/{name}.svg")),
            svg.into_bytes(),
        );
    }
    files.insert(
        PathBuf::from("report.md"),
        markdown::markdown(r).into_bytes(),
    );
    Ok(files)
}
