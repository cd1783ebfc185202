//! `runs.parquet`: the rows of `runs.csv` as a typed Parquet table (pandas, Polars, DuckDB and
//! Arrow read it without parsing text), written from `runs.csv` once the runs are done, in its
//! row order, a row group per [`ROW_GROUP_ROWS`] rows, so memory stays flat at any sweep size.
//!
//! Columns, named as in `runs.csv`: `index` (INT64), each axis (INT64 when all its values are
//! whole numbers, DOUBLE when all are numbers, else the CSV text as a UTF-8 string), `status`
//! (string), then every figure (DOUBLE, null where the CSV field is empty). Pages are
//! Snappy-compressed.

use std::fs::File;
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::sync::Arc;

use parquet::basic::{Compression, LogicalType, Repetition, Type as PhysicalType};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use serde_yaml::Value;

use super::spec::Axis;
use super::table;

/// Rows per row group: a few MB of column buffers for the widest tables.
pub const ROW_GROUP_ROWS: usize = 8192;

/// A column's Parquet type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Int64,
    Double,
    Text,
    /// A DOUBLE that may be null (a figure).
    Figure,
}

/// The kind of an axis's column: from its values.
pub fn axis_kind(axis: &Axis) -> Kind {
    if axis.values.iter().all(|v| v.as_i64().is_some()) {
        Kind::Int64
    } else if axis.values.iter().all(|v| matches!(v, Value::Number(_))) {
        Kind::Double
    } else {
        Kind::Text
    }
}

/// One column's values of the current row group.
enum Buffer {
    Int64(Vec<i64>),
    Double(Vec<f64>),
    Text(Vec<ByteArray>),
    Figure(Vec<f64>, Vec<i16>),
}

impl Buffer {
    fn new(kind: Kind) -> Buffer {
        match kind {
            Kind::Int64 => Buffer::Int64(Vec::new()),
            Kind::Double => Buffer::Double(Vec::new()),
            Kind::Text => Buffer::Text(Vec::new()),
            Kind::Figure => Buffer::Figure(Vec::new(), Vec::new()),
        }
    }

    fn push(&mut self, field: &str) -> Result<(), String> {
        let number = |what: &str| format!("`{field}` is not {what}");
        match self {
            Buffer::Int64(v) => v.push(field.parse().map_err(|_| number("a whole number"))?),
            Buffer::Double(v) => v.push(field.parse().map_err(|_| number("a number"))?),
            Buffer::Text(v) => v.push(ByteArray::from(field.as_bytes().to_vec())),
            Buffer::Figure(v, defined) => {
                if field.is_empty() {
                    defined.push(0);
                } else {
                    v.push(field.parse().map_err(|_| number("a number"))?);
                    defined.push(1);
                }
            }
        }
        Ok(())
    }

    fn clear(&mut self) {
        match self {
            Buffer::Int64(v) => v.clear(),
            Buffer::Double(v) => v.clear(),
            Buffer::Text(v) => v.clear(),
            Buffer::Figure(v, defined) => {
                v.clear();
                defined.clear();
            }
        }
    }
}

fn schema(header: &[String], kinds: &[Kind]) -> Result<Type, parquet::errors::ParquetError> {
    let fields = header
        .iter()
        .zip(kinds)
        .map(|(name, kind)| {
            let (physical, logical, repetition) = match kind {
                Kind::Int64 => (PhysicalType::INT64, None, Repetition::REQUIRED),
                Kind::Double => (PhysicalType::DOUBLE, None, Repetition::REQUIRED),
                Kind::Text => (
                    PhysicalType::BYTE_ARRAY,
                    Some(LogicalType::String),
                    Repetition::REQUIRED,
                ),
                Kind::Figure => (PhysicalType::DOUBLE, None, Repetition::OPTIONAL),
            };
            Type::primitive_type_builder(name, physical)
                .with_logical_type(logical)
                .with_repetition(repetition)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()?;
    Type::group_type_builder("runs").with_fields(fields).build()
}

/// Writes `out` from `runs_csv`, whose columns have `kinds` (the header's order). Returns the
/// number of rows.
pub fn write_runs_parquet(runs_csv: &Path, kinds: &[Kind], out: &Path) -> Result<usize, String> {
    let io = |e: std::io::Error| format!("{}: {e}", runs_csv.display());
    let pq = |e: parquet::errors::ParquetError| format!("{}: {e}", out.display());
    let mut lines = BufReader::new(File::open(runs_csv).map_err(io)?).lines();
    let header = table::split(&lines.next().ok_or("runs.csv is empty")?.map_err(io)?);
    if header.len() != kinds.len() {
        return Err(format!(
            "{}: {} columns, the sweep has {}",
            runs_csv.display(),
            header.len(),
            kinds.len()
        ));
    }
    let file = File::create(out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    let properties = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_created_by(format!("wagon sweep {}", env!("CARGO_PKG_VERSION")))
        .build();
    let mut writer = SerializedFileWriter::new(
        file,
        Arc::new(schema(&header, kinds).map_err(pq)?),
        Arc::new(properties),
    )
    .map_err(pq)?;
    let mut buffers: Vec<Buffer> = kinds.iter().map(|&k| Buffer::new(k)).collect();
    let mut rows = 0;
    let mut in_group = 0;
    let mut flush = |buffers: &mut [Buffer]| -> Result<(), String> {
        let mut group = writer.next_row_group().map_err(pq)?;
        for buffer in buffers.iter_mut() {
            let mut column = group.next_column().map_err(pq)?.ok_or("a column too few")?;
            match buffer {
                Buffer::Int64(v) => column.typed::<Int64Type>().write_batch(v, None, None),
                Buffer::Double(v) => column.typed::<DoubleType>().write_batch(v, None, None),
                Buffer::Text(v) => column.typed::<ByteArrayType>().write_batch(v, None, None),
                Buffer::Figure(v, defined) => {
                    column
                        .typed::<DoubleType>()
                        .write_batch(v, Some(defined), None)
                }
            }
            .map_err(pq)?;
            column.close().map_err(pq)?;
            buffer.clear();
        }
        group.close().map_err(pq)?;
        Ok(())
    };
    for (number, line) in lines.enumerate() {
        let line = line.map_err(io)?;
        let fields = table::split(&line);
        if fields.len() != kinds.len() {
            return Err(format!(
                "{} line {}: {} fields, the header has {}",
                runs_csv.display(),
                number + 2,
                fields.len(),
                kinds.len()
            ));
        }
        for ((buffer, field), name) in buffers.iter_mut().zip(&fields).zip(&header) {
            buffer.push(field).map_err(|e| {
                format!(
                    "{} line {}, column {name}: {e}",
                    runs_csv.display(),
                    number + 2
                )
            })?;
        }
        rows += 1;
        in_group += 1;
        if in_group == ROW_GROUP_ROWS {
            flush(&mut buffers)?;
            in_group = 0;
        }
    }
    if in_group > 0 || rows == 0 {
        flush(&mut buffers)?;
    }
    writer.close().map_err(pq)?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::{Field, RowAccessor};

    fn write(csv: &str, kinds: &[Kind]) -> (tempfile::TempDir, Result<usize, String>) {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("runs.csv"), csv).unwrap();
        let result = write_runs_parquet(
            &dir.path().join("runs.csv"),
            kinds,
            &dir.path().join("runs.parquet"),
        );
        (dir, result)
    }

    #[test]
    fn rows_keep_their_order_types_and_nulls() {
        let kinds = [Kind::Int64, Kind::Double, Kind::Text, Kind::Figure];
        let csv = "index,track.speed,status,pid.coach.wb_rms\n1,20.5,ok,0.1\n0,10.0,\"run `pid`: unstable, stopped\",\n";
        let (dir, rows) = write(csv, &kinds);
        assert_eq!(rows, Ok(2));
        let file = File::open(dir.path().join("runs.parquet")).unwrap();
        let reader = SerializedFileReader::new(file).unwrap();
        let read: Vec<_> = reader
            .get_row_iter(None)
            .unwrap()
            .map(Result::unwrap)
            .collect();
        assert_eq!(read[0].get_long(0).unwrap(), 1);
        assert_eq!(read[0].get_double(1).unwrap(), 20.5);
        assert_eq!(read[0].get_string(2).unwrap(), "ok");
        assert_eq!(read[0].get_double(3).unwrap(), 0.1);
        assert_eq!(
            read[1].get_string(2).unwrap(),
            "run `pid`: unstable, stopped"
        );
        let (_, last) = read[1].get_column_iter().last().unwrap();
        assert_eq!(last, &Field::Null);
    }

    #[test]
    fn a_field_of_the_wrong_type_is_named_by_line_and_column() {
        let kinds = [Kind::Int64, Kind::Text, Kind::Figure];
        let (_, result) = write("index,status,a.b.c\n0,ok,1.5\n1,ok,x\n", &kinds);
        let e = result.unwrap_err();
        assert!(
            e.contains("line 3, column a.b.c: `x` is not a number"),
            "{e}"
        );
    }
}
