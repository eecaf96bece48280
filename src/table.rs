//! Column tables for the study files: CSV (written and read here) and Parquet twins (written and
//! read through polars, `parquet` feature only).
//!
//! A [`Table`] is a list of named columns of one type each (f64, i64, bool, text). NaN is written
//! as an empty CSV cell and as a Parquet null, and read back as NaN. Files are written
//! atomically: a temporary file in the same folder, then a rename.

use std::io::Write;
use std::path::{Path, PathBuf};

use polars::prelude::{
    DataFrame, DataType, NamedFrom, ParquetReader, ParquetWriter, SerReader, Series,
};

/// One column.
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Floating point (NaN = missing).
    F64(Vec<f64>),
    /// Integers.
    I64(Vec<i64>),
    /// Booleans.
    Bool(Vec<bool>),
    /// Text.
    Str(Vec<String>),
}

impl Column {
    /// Number of rows.
    pub fn len(&self) -> usize {
        match self {
            Self::F64(v) => v.len(),
            Self::I64(v) => v.len(),
            Self::Bool(v) => v.len(),
            Self::Str(v) => v.len(),
        }
    }
    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn cell(&self, i: usize) -> String {
        match self {
            Self::F64(v) if v[i].is_finite() => format!("{}", v[i]),
            Self::F64(_) => String::new(),
            Self::I64(v) => v[i].to_string(),
            Self::Bool(v) => v[i].to_string(),
            Self::Str(v) => {
                let s = &v[i];
                if s.contains([',', '"', '\n']) {
                    format!("\"{}\"", s.replace('"', "\"\"").replace('\n', " "))
                } else {
                    s.clone()
                }
            }
        }
    }
}

/// Errors of table I/O.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// File system.
    #[error("{path}: {source}")]
    Io {
        /// File.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Parquet encoding or decoding.
    #[error("{path}: Parquet: {message}")]
    Parquet {
        /// File.
        path: PathBuf,
        /// Cause.
        message: String,
    },
    /// Malformed content.
    #[error("{path}: {message}")]
    Format {
        /// File.
        path: PathBuf,
        /// What is wrong (row and column named).
        message: String,
    },
    /// A requested column is absent or of the wrong type.
    #[error("{path}: {message}")]
    Column {
        /// File.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Result alias.
pub type Result<T> = std::result::Result<T, TableError>;

/// A table of named columns of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub names: Vec<String>,
    /// Columns.
    pub columns: Vec<Column>,
}

impl Table {
    /// Add a column (its length must match the others').
    pub fn push(&mut self, name: impl Into<String>, column: Column) {
        assert!(
            self.columns.is_empty() || column.len() == self.n_rows(),
            "column length mismatch"
        );
        self.names.push(name.into());
        self.columns.push(column);
    }

    /// Number of rows.
    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, Column::len)
    }

    /// A column by name.
    pub fn column(&self, name: &str) -> Option<&Column> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| &self.columns[i])
    }

    /// A numeric column as f64 (integers converted), or an error naming `path` and the column.
    pub fn f64_column(&self, name: &str, path: &Path) -> Result<Vec<f64>> {
        match self.column(name) {
            Some(Column::F64(v)) => Ok(v.clone()),
            Some(Column::I64(v)) => Ok(v.iter().map(|&x| x as f64).collect()),
            Some(_) => Err(TableError::Column {
                path: path.into(),
                message: format!("column `{name}` is not numeric"),
            }),
            None => Err(TableError::Column {
                path: path.into(),
                message: format!("no column `{name}` (columns: {})", self.names.join(", ")),
            }),
        }
    }

    /// CSV text with a header row.
    pub fn to_csv(&self) -> String {
        let mut s = self.names.join(",");
        s.push('\n');
        for i in 0..self.n_rows() {
            let row: Vec<String> = self.columns.iter().map(|c| c.cell(i)).collect();
            s.push_str(&row.join(","));
            s.push('\n');
        }
        s
    }

    /// Write CSV atomically.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.to_csv().as_bytes()).map_err(|source| TableError::Io {
            path: path.into(),
            source,
        })
    }

    fn to_frame(&self, path: &Path) -> Result<DataFrame> {
        let cols: Vec<polars::prelude::Column> = self
            .names
            .iter()
            .zip(&self.columns)
            .map(|(n, c)| {
                let s = match c {
                    Column::F64(v) => {
                        let o: Vec<Option<f64>> =
                            v.iter().map(|x| x.is_finite().then_some(*x)).collect();
                        Series::new(n.as_str().into(), o)
                    }
                    Column::I64(v) => Series::new(n.as_str().into(), v.as_slice()),
                    Column::Bool(v) => Series::new(n.as_str().into(), v.as_slice()),
                    Column::Str(v) => Series::new(n.as_str().into(), v.as_slice()),
                };
                s.into()
            })
            .collect();
        DataFrame::new(cols).map_err(|e| TableError::Parquet {
            path: path.into(),
            message: e.to_string(),
        })
    }

    /// Write Parquet atomically.
    pub fn write_parquet(&self, path: &Path) -> Result<()> {
        let mut df = self.to_frame(path)?;
        let mut bytes = Vec::new();
        ParquetWriter::new(&mut bytes)
            .finish(&mut df)
            .map_err(|e| TableError::Parquet {
                path: path.into(),
                message: e.to_string(),
            })?;
        write_atomic(path, &bytes).map_err(|source| TableError::Io {
            path: path.into(),
            source,
        })
    }

    /// Read a Parquet file (f64/f32 → F64 with nulls as NaN, integers → I64, booleans, text).
    pub fn read_parquet(path: &Path) -> Result<Self> {
        let perr = |e: polars::prelude::PolarsError| TableError::Parquet {
            path: path.into(),
            message: e.to_string(),
        };
        let f = std::fs::File::open(path).map_err(|source| TableError::Io {
            path: path.into(),
            source,
        })?;
        let df = ParquetReader::new(f).finish().map_err(perr)?;
        let mut t = Table::default();
        for c in df.get_columns() {
            let s = c.as_materialized_series();
            let name = s.name().to_string();
            let col = match s.dtype() {
                DataType::Float64 | DataType::Float32 => {
                    let s = s.cast(&DataType::Float64).map_err(perr)?;
                    Column::F64(
                        s.f64()
                            .map_err(perr)?
                            .into_iter()
                            .map(|x| x.unwrap_or(f64::NAN))
                            .collect(),
                    )
                }
                DataType::Boolean => Column::Bool(
                    s.bool()
                        .map_err(perr)?
                        .into_iter()
                        .map(|x| x.unwrap_or(false))
                        .collect(),
                ),
                DataType::String => Column::Str(
                    s.str()
                        .map_err(perr)?
                        .into_iter()
                        .map(|x| x.unwrap_or("").to_string())
                        .collect(),
                ),
                d if d.is_integer() => {
                    let s = s.cast(&DataType::Int64).map_err(perr)?;
                    Column::I64(
                        s.i64()
                            .map_err(perr)?
                            .into_iter()
                            .map(|x| x.unwrap_or(0))
                            .collect(),
                    )
                }
                other => {
                    return Err(TableError::Format {
                        path: path.into(),
                        message: format!("column `{name}` has unsupported type {other}"),
                    })
                }
            };
            t.push(name, col);
        }
        Ok(t)
    }

    /// Read a CSV file: a header row, then rows of cells; a column whose every non-empty cell
    /// parses as a number is numeric (empty = NaN), `true`/`false` columns are booleans, the
    /// rest text. A row of the wrong width is an error naming the row.
    pub fn read_csv(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|source| TableError::Io {
            path: path.into(),
            source,
        })?;
        Self::parse_csv(&text, path)
    }

    /// Parse CSV text (as [`Table::read_csv`]; errors name `<text>`).
    pub fn from_csv_text(text: &str) -> Result<Self> {
        Self::parse_csv(text, Path::new("<text>"))
    }

    /// Concatenate tables with the same column names and kinds, row-wise.
    pub fn concat(tables: &[Table]) -> Option<Table> {
        let first = tables.first()?;
        let mut out = first.clone();
        for t in &tables[1..] {
            if t.names != out.names {
                return None;
            }
            for (a, b) in out.columns.iter_mut().zip(&t.columns) {
                match (a, b) {
                    (Column::F64(a), Column::F64(b)) => a.extend_from_slice(b),
                    (Column::I64(a), Column::I64(b)) => a.extend_from_slice(b),
                    (Column::Bool(a), Column::Bool(b)) => a.extend_from_slice(b),
                    (Column::Str(a), Column::Str(b)) => a.extend_from_slice(b),
                    _ => return None,
                }
            }
        }
        Some(out)
    }

    fn parse_csv(text: &str, path: &Path) -> Result<Self> {
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header = lines.next().ok_or_else(|| TableError::Format {
            path: path.into(),
            message: "empty file (no header row)".into(),
        })?;
        let names: Vec<String> = split_csv(header)
            .into_iter()
            .map(|s| s.trim().to_string())
            .collect();
        let mut cells: Vec<Vec<String>> = vec![Vec::new(); names.len()];
        for (k, line) in lines.enumerate() {
            let row = split_csv(line);
            if row.len() != names.len() {
                return Err(TableError::Format {
                    path: path.into(),
                    message: format!(
                        "row {} has {} cells, the header has {}",
                        k + 2,
                        row.len(),
                        names.len()
                    ),
                });
            }
            for (c, v) in cells.iter_mut().zip(row) {
                c.push(v.trim().to_string());
            }
        }
        let mut t = Table::default();
        for (name, col) in names.into_iter().zip(cells) {
            let numeric: Option<Vec<f64>> = col
                .iter()
                .map(|s| {
                    if s.is_empty() {
                        Some(f64::NAN)
                    } else {
                        s.parse().ok()
                    }
                })
                .collect();
            let column = if let Some(v) = numeric.filter(|_| !col.is_empty()) {
                Column::F64(v)
            } else if col.iter().all(|s| s == "true" || s == "false") && !col.is_empty() {
                Column::Bool(col.iter().map(|s| s == "true").collect())
            } else {
                Column::Str(col)
            };
            t.push(name, column);
        }
        Ok(t)
    }

    /// Read CSV or Parquet by extension.
    pub fn read(path: &Path) -> Result<Self> {
        match path.extension().and_then(|e| e.to_str()) {
            Some("parquet") | Some("pq") => Self::read_parquet(path),
            _ => Self::read_csv(path),
        }
    }
}

/// Split one CSV line with RFC 4180 quoting.
pub fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Write a file atomically: a temporary file in the same folder, fsync, then rename. On a
/// failure (a full disk, a file-size limit, an unwritable folder) the temporary file is
/// removed and `path` keeps its previous content.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    let written = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    let done = written.and_then(|()| std::fs::rename(&tmp, path));
    if done.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut t = Table::default();
        t.push("id", Column::I64(vec![0, 1, 2]));
        t.push("x_m", Column::F64(vec![1.5, f64::NAN, -3.0]));
        t.push("ok", Column::Bool(vec![true, false, true]));
        t.push(
            "note",
            Column::Str(vec!["a".into(), "b, with comma".into(), "".into()]),
        );
        t
    }

    #[test]
    fn parquet_round_trip_keeps_values_and_nan() {
        let t = sample();
        let p = std::env::temp_dir().join(format!("mecomap-table-{}.parquet", std::process::id()));
        t.write_parquet(&p).unwrap();
        let back = Table::read_parquet(&p).unwrap();
        assert_eq!(back.names, t.names);
        assert_eq!(back.n_rows(), 3);
        let x = back.f64_column("x_m", &p).unwrap();
        assert_eq!(x[0], 1.5);
        assert!(x[1].is_nan());
        assert_eq!(back.column("note"), t.column("note"));
        assert_eq!(back.column("ok"), t.column("ok"));
    }

    #[test]
    fn csv_round_trip_and_errors() {
        let t = sample();
        let dir = std::env::temp_dir();
        let p = dir.join(format!("mecomap-table-{}.csv", std::process::id()));
        t.write_csv(&p).unwrap();
        let back = Table::read_csv(&p).unwrap();
        assert_eq!(back.column("note"), t.column("note"));
        let x = back.f64_column("x_m", &p).unwrap();
        assert!(x[1].is_nan() && x[2] == -3.0);
        let e = back.f64_column("nope", &p).unwrap_err().to_string();
        assert!(e.contains("no column `nope`"), "{e}");
        std::fs::write(&p, "a,b\n1,2\n3\n").unwrap();
        let e = Table::read_csv(&p).unwrap_err().to_string();
        assert!(e.contains("row 3"), "{e}");
    }
}
