//! The tables written from the journal: `solutions.csv` (one row per recorded id, sorted),
//! `timings.csv` (the same ids' wall-clock times, apart so that the solutions are
//! reproducible byte for byte) and `trajectories/<id>.csv`, each atomically (temporary file, fsync, rename) so a reader never
//! sees a half-written file.
//!
//! `solutions.parquet`, the Parquet twin (SPEC §6, polars), is written next to the CSV from
//! the same rows.

use std::collections::BTreeMap;
use std::path::Path;

use super::{io_err, BatchRecord, Result, SOLUTIONS_FILE, TIMINGS_FILE, TRAJECTORY_DIR};
use crate::table::write_atomic;

/// The text of `solutions.csv` for `records` (sorted by id by the map).
pub(crate) fn solutions_csv<R: BatchRecord>(records: &BTreeMap<usize, &R>) -> String {
    csv_text(R::csv_header(), records, R::csv_row)
}

/// A CSV text: `header`, then `row` of every record, one line each.
fn csv_text<R>(
    header: String,
    records: &BTreeMap<usize, &R>,
    row: impl Fn(&R) -> String,
) -> String {
    let mut s = header;
    s.push('\n');
    for r in records.values() {
        s.push_str(&row(r));
        s.push('\n');
    }
    s
}

/// Write `solutions.csv` and the trajectories of `records` into `dir`.
pub(crate) fn write_outputs<R: BatchRecord>(
    dir: &Path,
    records: &BTreeMap<usize, &R>,
) -> Result<()> {
    let path = dir.join(SOLUTIONS_FILE);
    write_atomic(&path, solutions_csv(records).as_bytes()).map_err(io_err(&path))?;
    // Parquet twin of solutions.csv (SPEC §6), from the CSV just written so both have the
    // same columns and values.
    let pq = path.with_extension("parquet");
    crate::table::Table::read_csv(&path)
        .and_then(|t| t.write_parquet(&pq))
        .map_err(|e| super::BatchError::Invalid(format!("{}: {e}", pq.display())))?;
    if let Some(header) = R::timings_header() {
        let p = dir.join(TIMINGS_FILE);
        let text = csv_text(header, records, R::timings_row);
        write_atomic(&p, text.as_bytes()).map_err(io_err(&p))?;
    }
    let tdir = dir.join(TRAJECTORY_DIR);
    let mut long = Vec::new();
    for (id, r) in records {
        if let Some(csv) = r.trajectory_csv() {
            if let Ok(mut t) = crate::table::Table::from_csv_text(&csv) {
                let n = t.n_rows();
                t.names.insert(0, "id".into());
                t.columns
                    .insert(0, crate::table::Column::I64(vec![*id as i64; n]));
                long.push(t);
            }
            std::fs::create_dir_all(&tdir).map_err(io_err(&tdir))?;
            let p = tdir.join(format!("{id:04}.csv"));
            // Unchanged files are left alone (a resumed run rewrites only new trajectories).
            if std::fs::read(&p).is_ok_and(|old| old == csv.as_bytes()) {
                continue;
            }
            write_atomic(&p, csv.as_bytes()).map_err(io_err(&p))?;
        }
    }
    // all trajectories in one long table with an `id` column (SPEC §5, issue: "one long
    // Parquet file"); tables whose columns differ from the first are left out of it
    if !long.is_empty() {
        let names = long[0].names.clone();
        let same: Vec<crate::table::Table> =
            long.into_iter().filter(|t| t.names == names).collect();
        if let Some(t) = crate::table::Table::concat(&same) {
            let p = dir.join(super::TRAJECTORIES_PARQUET);
            t.write_parquet(&p)
                .map_err(|e| super::BatchError::Invalid(format!("{}: {e}", p.display())))?;
        }
    }
    Ok(())
}
