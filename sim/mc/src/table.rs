//! The results table of a study: one row a run, written as CSV (appended as runs finish)
//! and as Parquet (rewritten whole, sorted by run, after each finished run).
//!
//! Numbers are written in Rust's shortest round-trip form (`{:?}` of f64), so a table read
//! back holds bit-identical values; a missing value is an empty CSV field and a Parquet
//! null. Strings are quoted when they hold a comma or a quote (quotes doubled); newlines in
//! error messages become spaces, so one line is one row.

use parquet::basic::{LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// f64 (Parquet DOUBLE).
    Float,
    /// i64 (Parquet INT64).
    Int,
    /// UTF-8 text (Parquet BYTE_ARRAY, STRING).
    Text,
}

/// One value.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A number, or missing.
    Float(Option<f64>),
    /// An integer, or missing.
    Int(Option<i64>),
    /// Text (empty when missing).
    Text(String),
}

impl Cell {
    /// The value as f64 (integers converted), if present and finite.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Cell::Float(v) => v.filter(|x| x.is_finite()),
            Cell::Int(v) => v.map(|x| x as f64),
            Cell::Text(_) => None,
        }
    }

    fn csv(&self) -> String {
        match self {
            Cell::Float(Some(v)) if v.is_finite() => format!("{v:?}"),
            Cell::Int(Some(v)) => v.to_string(),
            Cell::Float(_) | Cell::Int(None) => String::new(),
            Cell::Text(s) => {
                let s = s.replace(['\n', '\r'], " ");
                if s.contains([',', '"']) {
                    format!("\"{}\"", s.replace('"', "\"\""))
                } else {
                    s
                }
            }
        }
    }

    fn parse(kind: Kind, field: &str) -> Option<Cell> {
        Some(match kind {
            Kind::Float if field.is_empty() => Cell::Float(None),
            Kind::Float => Cell::Float(Some(field.parse().ok()?)),
            Kind::Int if field.is_empty() => Cell::Int(None),
            Kind::Int => Cell::Int(Some(field.parse().ok()?)),
            Kind::Text => Cell::Text(field.to_string()),
        })
    }
}

/// Why a table could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum TableError {
    /// A file operation failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A CSV file does not hold this study's table.
    #[error("{path}:{line}: {reason}")]
    Csv {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// What is wrong.
        reason: String,
    },
    /// Parquet encoding failed.
    #[error("{path}: parquet: {reason}")]
    Parquet {
        /// The file.
        path: PathBuf,
        /// The cause.
        reason: String,
    },
}

/// The columns of a table: names and kinds, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Schema {
    /// (name, kind) per column.
    pub columns: Vec<(String, Kind)>,
}

impl Schema {
    /// The CSV header line (no newline).
    pub fn header(&self) -> String {
        self.columns
            .iter()
            .map(|(n, _)| Cell::Text(n.clone()).csv())
            .collect::<Vec<_>>()
            .join(",")
    }

    /// Index of a column.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|(n, _)| n == name)
    }

    /// One row as a CSV line (no newline).
    pub fn line(&self, row: &[Cell]) -> String {
        row.iter().map(Cell::csv).collect::<Vec<_>>().join(",")
    }
}

/// Split one CSV line into fields (RFC 4180 quoting, no embedded newlines).
fn split_csv(line: &str) -> Result<Vec<String>, String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut chars = line.chars().peekable();
    let mut quoted = false;
    let mut at_start = true;
    while let Some(c) = chars.next() {
        match (quoted, c) {
            (false, '"') if at_start => {
                quoted = true;
                at_start = false;
            }
            (true, '"') => {
                if chars.peek() == Some(&'"') {
                    cur.push('"');
                    chars.next();
                } else {
                    quoted = false;
                }
            }
            (false, ',') => {
                out.push(std::mem::take(&mut cur));
                at_start = true;
            }
            (_, c) => {
                cur.push(c);
                at_start = false;
            }
        }
    }
    if quoted {
        return Err("unterminated quote".into());
    }
    out.push(cur);
    Ok(out)
}

/// The rows of a CSV table and the byte length of its complete lines.
pub type CsvTable = (Vec<Vec<Cell>>, u64);

/// Read a table written with `schema`. Returns the complete rows and the byte length of
/// the file up to the end of the last complete line: a study killed while writing leaves a
/// partial last line, which the caller cuts off. `Ok(None)` if the file does not exist.
pub fn read_csv(path: &Path, schema: &Schema) -> Result<Option<CsvTable>, TableError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(source) => {
            return Err(TableError::Io {
                path: path.to_path_buf(),
                source,
            });
        }
    };
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    let bad = |line: usize, reason: String| TableError::Csv {
        path: path.to_path_buf(),
        line,
        reason,
    };
    let mut lines = text[..complete].lines();
    match lines.next() {
        None => return Ok(Some((Vec::new(), 0))),
        Some(h) if h == schema.header() => {}
        Some(h) => {
            return Err(bad(
                1,
                format!(
                    "the header does not match this study's columns (found {h:?}, expected {:?})",
                    schema.header()
                ),
            ));
        }
    }
    let mut rows = Vec::new();
    for (i, line) in lines.enumerate() {
        let fields = split_csv(line).map_err(|r| bad(i + 2, r))?;
        if fields.len() != schema.columns.len() {
            return Err(bad(
                i + 2,
                format!(
                    "{} fields, the header has {}",
                    fields.len(),
                    schema.columns.len()
                ),
            ));
        }
        let row: Option<Vec<Cell>> = fields
            .iter()
            .zip(&schema.columns)
            .map(|(f, (_, k))| Cell::parse(*k, f))
            .collect();
        rows.push(row.ok_or_else(|| bad(i + 2, format!("a value does not parse: {line:?}")))?);
    }
    Ok(Some((rows, complete as u64)))
}

/// Write the whole table as CSV to `path` (through a temporary file, then renamed).
pub fn write_csv(path: &Path, schema: &Schema, rows: &[Vec<Cell>]) -> Result<(), TableError> {
    let mut s = schema.header();
    s.push('\n');
    for r in rows {
        s.push_str(&schema.line(r));
        s.push('\n');
    }
    write_atomic(path, s.as_bytes())
}

fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), TableError> {
    let tmp = path.with_extension(format!("tmp-{}", std::process::id()));
    let io = |source| TableError::Io {
        path: path.to_path_buf(),
        source,
    };
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Write the whole table as Parquet (one row group, uncompressed, nullable columns) to
/// `path` (through a temporary file, then renamed).
pub fn write_parquet(path: &Path, schema: &Schema, rows: &[Vec<Cell>]) -> Result<(), TableError> {
    let pq = |e: parquet::errors::ParquetError| TableError::Parquet {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let fields: Vec<Arc<Type>> = schema
        .columns
        .iter()
        .map(|(name, kind)| {
            let (phys, logical) = match kind {
                Kind::Float => (PhysicalType::DOUBLE, None),
                Kind::Int => (PhysicalType::INT64, None),
                Kind::Text => (PhysicalType::BYTE_ARRAY, Some(LogicalType::String)),
            };
            Type::primitive_type_builder(name, phys)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(logical)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<_, _>>()
        .map_err(pq)?;
    let root = Arc::new(
        Type::group_type_builder("mc_results")
            .with_fields(fields)
            .build()
            .map_err(pq)?,
    );
    let mut buf: Vec<u8> = Vec::new();
    {
        let mut w = SerializedFileWriter::new(&mut buf, root, Default::default()).map_err(pq)?;
        let mut rg = w.next_row_group().map_err(pq)?;
        let mut c = 0usize;
        while let Some(mut col) = rg.next_column().map_err(pq)? {
            let kind = schema.columns.get(c).map_or(Kind::Text, |x| x.1);
            let cells = rows.iter().filter_map(|r| r.get(c));
            let def: Vec<i16> = cells
                .clone()
                .map(|v| match v {
                    Cell::Float(Some(x)) if x.is_finite() => 1,
                    Cell::Int(Some(_)) | Cell::Text(_) => 1,
                    _ => 0,
                })
                .collect();
            match kind {
                Kind::Float => {
                    let v: Vec<f64> = cells
                        .filter_map(|x| x.as_f64().filter(|_| matches!(x, Cell::Float(_))))
                        .collect();
                    col.typed::<DoubleType>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(pq)?;
                }
                Kind::Int => {
                    let v: Vec<i64> = cells
                        .filter_map(|x| match x {
                            Cell::Int(Some(i)) => Some(*i),
                            _ => None,
                        })
                        .collect();
                    col.typed::<Int64Type>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(pq)?;
                }
                Kind::Text => {
                    let v: Vec<ByteArray> = cells
                        .filter_map(|x| match x {
                            Cell::Text(s) => Some(ByteArray::from(s.as_str())),
                            _ => None,
                        })
                        .collect();
                    col.typed::<ByteArrayType>()
                        .write_batch(&v, Some(&def), None)
                        .map_err(pq)?;
                }
            }
            col.close().map_err(pq)?;
            c += 1;
        }
        rg.close().map_err(pq)?;
        w.close().map_err(pq)?;
    }
    write_atomic(path, &buf)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn schema() -> Schema {
        Schema {
            columns: vec![
                ("run".into(), Kind::Int),
                ("x.y_m".into(), Kind::Float),
                ("error".into(), Kind::Text),
            ],
        }
    }

    #[test]
    fn csv_round_trips_bit_for_bit_and_cuts_a_partial_line() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        let s = schema();
        let rows = vec![
            vec![
                Cell::Int(Some(0)),
                Cell::Float(Some(0.1 + 0.2)),
                Cell::Text(String::new()),
            ],
            vec![
                Cell::Int(Some(1)),
                Cell::Float(None),
                Cell::Text("bad, \"very\"\nbad".into()),
            ],
            vec![
                Cell::Int(Some(2)),
                Cell::Float(Some(-3.5e-300)),
                Cell::Text("x".into()),
            ],
        ];
        write_csv(&p, &s, &rows).unwrap();
        let (back, len) = read_csv(&p, &s).unwrap().unwrap();
        assert_eq!(back[0], rows[0]);
        assert_eq!(back[1][2], Cell::Text("bad, \"very\" bad".into()));
        assert_eq!(back[2], rows[2]);
        let full = std::fs::metadata(&p).unwrap().len();
        assert_eq!(len, full);
        // A half-written last line is not a row.
        let mut text = std::fs::read_to_string(&p).unwrap();
        text.push_str("3,1.5");
        std::fs::write(&p, &text).unwrap();
        let (back, len2) = read_csv(&p, &s).unwrap().unwrap();
        assert_eq!(back.len(), 3);
        assert_eq!(len2, full);
    }

    #[test]
    fn a_foreign_header_is_refused() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.csv");
        std::fs::write(&p, "a,b\n1,2\n").unwrap();
        let e = read_csv(&p, &schema()).unwrap_err().to_string();
        assert!(e.contains("header"), "{e}");
    }

    #[test]
    fn parquet_file_has_the_magic_and_footer() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.parquet");
        let rows = vec![vec![
            Cell::Int(Some(0)),
            Cell::Float(None),
            Cell::Text("ok".into()),
        ]];
        write_parquet(&p, &schema(), &rows).unwrap();
        let b = std::fs::read(&p).unwrap();
        assert_eq!(&b[..4], b"PAR1");
        assert_eq!(&b[b.len() - 4..], b"PAR1");
    }
}
