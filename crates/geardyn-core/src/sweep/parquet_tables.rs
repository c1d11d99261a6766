//! `points.parquet` and `poincare.parquet` (cargo feature `parquet`): the sweep's CSV tables as
//! typed columns, for pandas, polars and DuckDB.
//!
//! Each file is made from exactly the rows of its CSV, parsed back, so the two always agree:
//! same columns in the same order, same rows in the same order (by `point`). Types:
//! - `point`, `impacts`, `period_mesh_periods`, `poincare_points`, `steps`: INT64;
//! - `direction`, `status`, `regime`, `period`, `error`: UTF8 strings;
//! - everything else (the swept keys, `mesh_frequency_hz`, the DTE and force statistics, the
//!   fractions, `dte`, `dte_rate`): DOUBLE, bit-identical to the f64 the CSV text round-trips to
//!   (NaN and ±inf included).
//!
//! The statistics columns of `points` (from `dte_min` to `error`) are OPTIONAL: a cell the CSV
//! leaves empty (every statistic of a failed point, the `error` of a good one) is null. The
//! leading columns are REQUIRED. One row group, Snappy compression; the file is built in memory
//! and written atomically, like the CSVs.

use super::table::{split_csv, STATS};
use crate::output::write_bytes_atomic;
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::io;
use std::path::Path;
use std::sync::Arc;

/// Parquet type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    /// INT64.
    Int,
    /// DOUBLE.
    Float,
    /// BYTE_ARRAY annotated as a UTF8 string.
    Text,
}

/// Type of the column `name` and whether it is nullable.
pub(super) fn kind(name: &str) -> (Kind, bool) {
    let nullable = STATS.contains(&name);
    let kind = match name {
        "point" | "impacts" | "period_mesh_periods" | "poincare_points" | "steps" => Kind::Int,
        "direction" | "status" | "regime" | "period" | "error" => Kind::Text,
        // The swept keys are `section.key`, so they cannot collide with the names above.
        _ => Kind::Float,
    };
    (kind, nullable)
}

enum Values {
    Int(Vec<i64>),
    Float(Vec<f64>),
    Text(Vec<ByteArray>),
}

/// One column: its non-null values and, if nullable, a definition level per row.
struct Column {
    values: Values,
    defs: Option<Vec<i16>>,
}

fn invalid(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg)
}

/// Parquet file of the CSV `rows` (without header) with columns `names`, in memory.
pub(super) fn encode<'a>(
    names: &[String],
    rows: impl Iterator<Item = &'a str>,
) -> io::Result<Vec<u8>> {
    let kinds: Vec<(Kind, bool)> = names.iter().map(|n| kind(n)).collect();
    let mut columns: Vec<Column> = kinds
        .iter()
        .map(|&(k, nullable)| Column {
            values: match k {
                Kind::Int => Values::Int(Vec::new()),
                Kind::Float => Values::Float(Vec::new()),
                Kind::Text => Values::Text(Vec::new()),
            },
            defs: nullable.then(Vec::new),
        })
        .collect();
    for (r, row) in rows.enumerate() {
        let cells = split_csv(row);
        if cells.len() != names.len() {
            return Err(invalid(format!(
                "row {r} has {} fields, the header {}",
                cells.len(),
                names.len()
            )));
        }
        for ((cell, col), name) in cells.iter().zip(&mut columns).zip(names) {
            if let Some(defs) = &mut col.defs {
                defs.push(i16::from(!cell.is_empty()));
                if cell.is_empty() {
                    continue;
                }
            }
            match &mut col.values {
                Values::Int(v) => v.push(cell.parse().map_err(|_| {
                    invalid(format!(
                        "row {r}, column {name}: {cell:?} is not an integer"
                    ))
                })?),
                Values::Float(v) => v.push(cell.parse().map_err(|_| {
                    invalid(format!("row {r}, column {name}: {cell:?} is not a number"))
                })?),
                Values::Text(v) => v.push(ByteArray::from(cell.as_str())),
            }
        }
    }

    let fields = names
        .iter()
        .zip(&kinds)
        .map(|(name, &(k, nullable))| {
            let physical = match k {
                Kind::Int => Physical::INT64,
                Kind::Float => Physical::DOUBLE,
                Kind::Text => Physical::BYTE_ARRAY,
            };
            let t = Type::primitive_type_builder(name, physical)
                .with_repetition(if nullable {
                    Repetition::OPTIONAL
                } else {
                    Repetition::REQUIRED
                })
                .with_logical_type((k == Kind::Text).then_some(LogicalType::String))
                .build()?;
            Ok(Arc::new(t))
        })
        .collect::<parquet::errors::Result<Vec<_>>>()
        .map_err(io::Error::other)?;
    let schema = Type::group_type_builder("schema")
        .with_fields(fields)
        .build()
        .map_err(io::Error::other)?;
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .build();

    let mut buf = Vec::new();
    let write = |buf: &mut Vec<u8>| -> parquet::errors::Result<()> {
        let mut w = SerializedFileWriter::new(buf, Arc::new(schema), Arc::new(props))?;
        let mut group = w.next_row_group()?;
        for col in &columns {
            let mut cw = group
                .next_column()?
                .expect("one column writer per schema field");
            let defs = col.defs.as_deref();
            match &col.values {
                Values::Int(v) => cw.typed::<Int64Type>().write_batch(v, defs, None)?,
                Values::Float(v) => cw.typed::<DoubleType>().write_batch(v, defs, None)?,
                Values::Text(v) => cw.typed::<ByteArrayType>().write_batch(v, defs, None)?,
            };
            cw.close()?;
        }
        group.close()?;
        w.close()?;
        Ok(())
    };
    write(&mut buf).map_err(io::Error::other)?;
    Ok(buf)
}

/// Writes the Parquet file of the CSV `rows` with columns `names` to `path`, atomically.
pub(super) fn write<'a>(
    path: &Path,
    names: &[String],
    rows: impl Iterator<Item = &'a str>,
) -> io::Result<()> {
    write_bytes_atomic(path, &encode(names, rows)?)
}

#[cfg(test)]
mod tests {
    use super::super::tests::{case, run_to};
    use super::super::*;
    use parquet::basic::{Repetition, Type as Physical};
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    /// A value read back from Parquet, comparable bit for bit.
    #[derive(Debug, Clone, PartialEq)]
    enum Cell {
        Null,
        Int(i64),
        Bits(u64),
        Text(String),
    }

    /// Per column: name, physical type, nullable.
    type Schema = Vec<(String, Physical, bool)>;

    /// Schema and rows of a Parquet file, read with the parquet crate's own reader.
    fn read_parquet(path: &Path) -> (Schema, Vec<Vec<Cell>>) {
        let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
        let schema = reader
            .metadata()
            .file_metadata()
            .schema_descr()
            .columns()
            .iter()
            .map(|c| {
                let t = c.self_type();
                let nullable = t.get_basic_info().repetition() == Repetition::OPTIONAL;
                (c.name().to_string(), c.physical_type(), nullable)
            })
            .collect();
        let rows = reader
            .get_row_iter(None)
            .unwrap()
            .map(|row| {
                row.unwrap()
                    .get_column_iter()
                    .map(|(_, f)| match f {
                        Field::Null => Cell::Null,
                        Field::Long(i) => Cell::Int(*i),
                        Field::Double(x) => Cell::Bits(x.to_bits()),
                        Field::Str(s) => Cell::Text(s.clone()),
                        other => panic!("unexpected Parquet value {other:?}"),
                    })
                    .collect()
            })
            .collect();
        (schema, rows)
    }

    /// Every Parquet value equals its CSV cell: integers and strings equal, f64 bit for bit,
    /// null exactly where the cell is empty; the types are those the CSV column promises.
    fn assert_matches_csv(dir: &Path, stem: &str) -> usize {
        let csv = read_table(&dir.join(format!("{stem}.csv"))).unwrap();
        let (schema, rows) = read_parquet(&dir.join(format!("{stem}.parquet")));
        let names: Vec<&str> = schema.iter().map(|s| s.0.as_str()).collect();
        assert_eq!(names, csv.header, "{stem}: columns");
        assert_eq!(rows.len(), csv.rows.len(), "{stem}: rows");
        let mut nulls = 0;
        for (r, (prow, crow)) in rows.iter().zip(&csv.rows).enumerate() {
            for (c, (p, text)) in prow.iter().zip(crow).enumerate() {
                let (name, physical, nullable) = &schema[c];
                let want = if text.is_empty() && *nullable {
                    nulls += 1;
                    Cell::Null
                } else {
                    match physical {
                        Physical::INT64 => Cell::Int(text.parse().unwrap()),
                        Physical::DOUBLE => Cell::Bits(text.parse::<f64>().unwrap().to_bits()),
                        Physical::BYTE_ARRAY => Cell::Text(text.clone()),
                        t => panic!("{stem}.{name}: unexpected type {t:?}"),
                    }
                };
                assert_eq!(*p, want, "{stem} row {r} column {name}: CSV {text:?}");
            }
        }
        nulls
    }

    /// Backlash −50, 0, +50 µm × two speeds, independent and up: the negative backlash is
    /// refused by the case, so those points fail with an error, NaN mesh frequency and empty
    /// statistics.
    fn spec() -> SweepSpec {
        SweepSpec {
            axis: Axis {
                key: "mesh.backlash".into(),
                from: -5e-5,
                to: 5e-5,
                steps: 3,
                log: false,
                list: None,
            },
            axis2: Some(Axis {
                key: "load.input_speed_rpm".into(),
                from: 20000.0,
                to: 26000.0,
                steps: 2,
                log: false,
                list: None,
            }),
            directions: vec![Direction::Independent, Direction::Up],
            mesh_periods: Some(20),
            transient_periods: Some(20),
            period_test: steady::PeriodTest::default(),
        }
    }

    #[test]
    fn parquet_tables_hold_the_csv_values_with_types_and_nulls() {
        let dir = tempfile::tempdir().unwrap();
        let out = run_to(&spec(), &case(&[]), dir.path(), RunOptions::default());
        assert_eq!((out.points, out.failed, out.complete), (12, 4, true));

        let nulls = assert_matches_csv(dir.path(), "points");
        // 4 failed points × 19 empty statistics, 8 good points × an empty error, and the three
        // period columns of each good point without a period.
        let table = crate::sweep::read_table(&dir.path().join("points.csv")).unwrap();
        let status = table.texts("status");
        let no_period = table
            .texts("period_mesh_periods")
            .iter()
            .zip(&status)
            .filter(|(p, s)| p.is_empty() && *s == "ok")
            .count();
        assert_eq!(super::STATS.len(), 20);
        assert_eq!(nulls, 4 * 19 + 8 + 3 * no_period);
        assert_eq!(assert_matches_csv(dir.path(), "poincare"), 0);

        let (schema, rows) = read_parquet(&dir.path().join("points.parquet"));
        let of = |n: &str| schema.iter().find(|s| s.0 == n).map(|s| (s.1, s.2));
        assert_eq!(of("point"), Some((Physical::INT64, false)));
        assert_eq!(of("direction"), Some((Physical::BYTE_ARRAY, false)));
        assert_eq!(of("mesh.backlash"), Some((Physical::DOUBLE, false)));
        assert_eq!(of("mesh_frequency_hz"), Some((Physical::DOUBLE, false)));
        assert_eq!(of("dte_p2p"), Some((Physical::DOUBLE, true)));
        assert_eq!(of("impacts"), Some((Physical::INT64, true)));
        assert_eq!(of("steps"), Some((Physical::INT64, true)));
        assert_eq!(of("regime"), Some((Physical::BYTE_ARRAY, true)));
        assert_eq!(of("error"), Some((Physical::BYTE_ARRAY, true)));
        // A failed point: NaN mesh frequency (the case did not resolve), the case's message.
        let c = |n: &str| schema.iter().position(|s| s.0 == n).unwrap();
        assert_eq!(rows[0][c("status")], Cell::Text("failed".into()));
        assert!(
            matches!(rows[0][c("mesh_frequency_hz")], Cell::Bits(b) if f64::from_bits(b).is_nan())
        );
        assert!(
            matches!(&rows[0][c("error")], Cell::Text(e) if e.contains("mesh.backlash")),
            "{:?}",
            rows[0][c("error")]
        );
    }

    #[test]
    fn sharded_and_merged_parquet_tables_equal_the_unsharded_ones() {
        let base = case(&[]);
        let spec = spec();
        let whole = tempfile::tempdir().unwrap();
        run_to(&spec, &base, whole.path(), RunOptions::default());
        let parts: Vec<tempfile::TempDir> = (0..2).map(|_| tempfile::tempdir().unwrap()).collect();
        for (i, p) in parts.iter().enumerate() {
            let options = RunOptions {
                shard: Some((i, 2)),
                threads: Some(1),
                ..Default::default()
            };
            assert!(run_to(&spec, &base, p.path(), options).complete);
            // A shard's own files hold only its points.
            let (_, rows) = read_parquet(&p.path().join("points.parquet"));
            assert!(!rows.is_empty() && rows.len() < 12);
        }
        let merged = tempfile::tempdir().unwrap();
        let dirs: Vec<PathBuf> = parts.iter().map(|p| p.path().to_path_buf()).collect();
        assert_eq!(merge(&dirs, merged.path(), None).unwrap(), 4);
        for f in ["points.parquet", "poincare.parquet"] {
            let (a, b) = (whole.path().join(f), merged.path().join(f));
            assert_eq!(read_parquet(&a), read_parquet(&b), "{f}: content differs");
            assert_eq!(
                std::fs::read(&a).unwrap(),
                std::fs::read(&b).unwrap(),
                "{f}: bytes"
            );
        }
        assert_matches_csv(merged.path(), "points");
    }
}
