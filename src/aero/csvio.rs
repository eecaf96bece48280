//! Minimal CSV reading and writing for the aerodynamic tables (comma-separated, one header
//! line with the column names carrying the units, no quoting needed).

use std::path::{Path, PathBuf};

use super::{AeroError, Result};

/// Formats a float with the shortest representation that reads back exactly.
pub(crate) fn num(v: f64) -> String {
    format!("{v}")
}

/// Writes a header and rows to `path`.
pub(crate) fn write(
    path: &Path,
    header: &[&str],
    rows: impl Iterator<Item = Vec<String>>,
) -> Result<()> {
    let io = |source| AeroError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut text = header.join(",");
    text.push('\n');
    for row in rows {
        text.push_str(&row.join(","));
        text.push('\n');
    }
    crate::table::write_atomic(path, text.as_bytes()).map_err(io)
}

/// A CSV file read into memory.
pub(crate) struct CsvTable {
    path: PathBuf,
    header: Vec<String>,
    rows: Vec<Vec<String>>,
}

impl CsvTable {
    /// Reads `path`; blank lines and lines starting with `#` are skipped.
    pub(crate) fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| AeroError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
        let (_, head) = lines.next().ok_or_else(|| AeroError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: "empty file".into(),
        })?;
        let header: Vec<String> = head.split(',').map(|s| s.trim().to_string()).collect();
        let mut rows = Vec::new();
        for (i, l) in lines {
            let cells: Vec<String> = l.split(',').map(|s| s.trim().to_string()).collect();
            if cells.len() != header.len() {
                return Err(AeroError::Csv {
                    path: path.to_path_buf(),
                    line: i + 1,
                    message: format!("{} fields, the header has {}", cells.len(), header.len()),
                });
            }
            rows.push(cells);
        }
        if rows.is_empty() {
            return Err(AeroError::Csv {
                path: path.to_path_buf(),
                line: 1,
                message: "no data rows".into(),
            });
        }
        Ok(Self {
            path: path.to_path_buf(),
            header,
            rows,
        })
    }

    fn column_index(&self, name: &str) -> Result<usize> {
        self.header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| AeroError::Csv {
                path: self.path.clone(),
                line: 1,
                message: format!(
                    "missing column `{name}` (header: {})",
                    self.header.join(",")
                ),
            })
    }

    /// Parses a column as finite floats.
    pub(crate) fn numeric_column(&self, name: &str) -> Result<Vec<f64>> {
        let k = self.column_index(name)?;
        self.rows
            .iter()
            .enumerate()
            .map(|(r, row)| {
                let v: f64 = row[k].parse().map_err(|_| AeroError::Csv {
                    path: self.path.clone(),
                    line: r + 2,
                    message: format!("column `{name}`: `{}` is not a number", row[k]),
                })?;
                if v.is_finite() {
                    Ok(v)
                } else {
                    Err(AeroError::Csv {
                        path: self.path.clone(),
                        line: r + 2,
                        message: format!("column `{name}`: non-finite value `{}`", row[k]),
                    })
                }
            })
            .collect()
    }

    /// Parses a column of `true` / `false`.
    pub(crate) fn bool_column(&self, name: &str) -> Result<Vec<bool>> {
        let k = self.column_index(name)?;
        self.rows
            .iter()
            .enumerate()
            .map(|(r, row)| match row[k].as_str() {
                "true" => Ok(true),
                "false" => Ok(false),
                other => Err(AeroError::Csv {
                    path: self.path.clone(),
                    line: r + 2,
                    message: format!("column `{name}`: `{other}` is not true or false"),
                }),
            })
            .collect()
    }

    /// The file.
    pub(crate) fn path(&self) -> &Path {
        &self.path
    }
}

/// The complete Mach × α grid of the columns `m` and `a` of `t`: the sorted axes and, per row,
/// its slot `i_mach · alpha.len() + i_alpha`. Rows that do not form the complete grid, or a node
/// listed twice, are an error naming the file and the line.
pub(crate) fn grid_slots(
    t: &CsvTable,
    m: &[f64],
    a: &[f64],
) -> Result<(Vec<f64>, Vec<f64>, Vec<usize>)> {
    let mach = unique_sorted(m);
    let alpha = unique_sorted(a);
    let csv_err = |line: usize, message: String| AeroError::Csv {
        path: t.path().to_path_buf(),
        line,
        message,
    };
    if m.len() != mach.len() * alpha.len() {
        return Err(csv_err(
            1,
            format!(
                "{} rows do not form the complete {}×{} Mach × α grid",
                m.len(),
                mach.len(),
                alpha.len()
            ),
        ));
    }
    let mut seen = vec![false; m.len()];
    let mut slots = Vec::with_capacity(m.len());
    for r in 0..m.len() {
        let k = position(&mach, m[r]) * alpha.len() + position(&alpha, a[r]);
        if std::mem::replace(&mut seen[k], true) {
            return Err(csv_err(r + 2, "duplicate grid node".into()));
        }
        slots.push(k);
    }
    Ok((mach, alpha, slots))
}

/// Sorted distinct values (exact comparison: tables list their nodes verbatim).
pub(crate) fn unique_sorted(values: &[f64]) -> Vec<f64> {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    v.dedup_by(|a, b| a == b);
    v
}

/// Index of `x` in a sorted axis built by [`unique_sorted`] from the same values.
pub(crate) fn position(axis: &[f64], x: f64) -> usize {
    axis.partition_point(|&a| a < x)
}
