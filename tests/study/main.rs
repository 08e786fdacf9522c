//! Studies end to end, one test binary: batch runs (resume, shards, merge), the output folder
//! rules, the report's model section, the figures and extending a finished study. Each file
//! below is one module; the helpers they share live in tests/common/.

#[path = "../common/mod.rs"]
mod common;

mod batch;
mod csv_tables;
mod extend;
mod noise_report;
mod outputs;
mod plot;
mod report_model;
