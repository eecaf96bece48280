//! The solved trajectories of a study: each record carries its time history as CSV text
//! (columns with units, see [`crate::verify`]); the batch writes it to
//! `trajectories/<id>.csv` and all of them, with an `id` column, to `trajectories.parquet`.
//! This module reads them back as the traces the trajectory spectra draw.

use std::path::Path;

use crate::report::TrajectoryTrace;
use crate::table::{Column, Table};

use super::record::SolveRecord;

/// Columns a trace needs.
const NEEDED: [&str; 3] = ["velocity_m_s", "altitude_km", "downrange_km"];

/// The phase whose α(M) the trim-corridor figure draws (the phase names of
/// [`crate::recovery`]).
const COAST_PHASE: &str = "aerodynamic coast";

/// The trace of one CSV time history (None when a needed column is missing); its
/// aerodynamic-coast `(Mach, α)` points when the `phase`, `mach` and `aoa_deg` columns are there.
pub fn trace_of_csv(landing_mass_kg: f64, csv: &str) -> Option<TrajectoryTrace> {
    let t = Table::from_csv_text(csv).ok()?;
    let col = |n: &str| match t.column(n) {
        Some(Column::F64(v)) => Some(v.clone()),
        _ => None,
    };
    let (v, h, d) = (col(NEEDED[0])?, col(NEEDED[1])?, col(NEEDED[2])?);
    let pts = v
        .into_iter()
        .zip(h)
        .zip(d)
        .map(|((v, h), d)| (v, h, d))
        .collect();
    let coast = match (t.column("phase"), col("mach"), col("aoa_deg")) {
        (Some(Column::Str(phase)), Some(mach), Some(aoa)) => phase
            .iter()
            .zip(mach.into_iter().zip(aoa))
            .filter(|(p, _)| p.as_str() == COAST_PHASE)
            .map(|(_, ma)| ma)
            .collect(),
        _ => Vec::new(),
    };
    Some(TrajectoryTrace::new(landing_mass_kg, pts).with_coast_mach_aoa(coast))
}

/// The traces of the feasible records of a study folder, from `trajectories/<id>.csv`.
pub fn load_traces(dir: &Path, records: &[SolveRecord]) -> std::io::Result<Vec<TrajectoryTrace>> {
    let mut out = Vec::new();
    for r in records.iter().filter(|r| r.feasible) {
        let p = dir
            .join(crate::batch::TRAJECTORY_DIR)
            .join(format!("{:04}.csv", r.id));
        let Ok(text) = std::fs::read_to_string(&p) else {
            continue;
        };
        if let Some(tr) = trace_of_csv(r.landing_mass_kg, &text) {
            out.push(tr);
        }
    }
    Ok(out)
}

/// The traces of records carrying their time history in memory.
pub fn traces_of_records(records: &[SolveRecord]) -> Vec<TrajectoryTrace> {
    records
        .iter()
        .filter(|r| r.feasible && !r.trajectory_csv.is_empty())
        .filter_map(|r| trace_of_csv(r.landing_mass_kg, &r.trajectory_csv))
        .collect()
}
