//! `points.parquet` and `poincare.parquet` (cargo feature `parquet`): the sweep's CSV tables as
//! typed columns, for pandas, polars and DuckDB — and the writer the dataset's `index.parquet`
//! and `signals.parquet` share ([`write_cells`], [`write_lists`], docs/dataset.md).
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

pub(crate) use super::table::Kind;
use super::table::{split_csv, TableColumn, STATS};
use crate::output::{write_bytes_atomic, AtomicFile};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, FloatType, Int64Type};
use parquet::file::properties::{WriterProperties, WriterPropertiesPtr};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::{Type, TypePtr};
use std::io::{self, Write};
use std::path::Path;
use std::sync::Arc;

/// Type of the sweep column `name` and whether it is nullable.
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

/// The schema field of a flat column.
fn primitive(c: &TableColumn) -> parquet::errors::Result<TypePtr> {
    let physical = match c.kind {
        Kind::Int => Physical::INT64,
        Kind::Float => Physical::DOUBLE,
        Kind::Text => Physical::BYTE_ARRAY,
    };
    let t = Type::primitive_type_builder(&c.name, physical)
        .with_repetition(if c.nullable {
            Repetition::OPTIONAL
        } else {
            Repetition::REQUIRED
        })
        .with_logical_type((c.kind == Kind::Text).then_some(LogicalType::String))
        .build()?;
    Ok(Arc::new(t))
}

/// The schema of `fields`.
fn schema(fields: Vec<TypePtr>) -> io::Result<TypePtr> {
    let t = Type::group_type_builder("schema")
        .with_fields(fields)
        .build()
        .map_err(io::Error::other)?;
    Ok(Arc::new(t))
}

/// Snappy, as every geardyn Parquet file.
fn properties() -> parquet::file::properties::WriterPropertiesBuilder {
    WriterProperties::builder().set_compression(Compression::SNAPPY)
}

/// Parquet file of the CSV `rows` (without header) with columns `names`, in memory.
pub(super) fn encode<'a>(
    names: &[String],
    rows: impl Iterator<Item = &'a str>,
) -> io::Result<Vec<u8>> {
    let columns: Vec<TableColumn> = names
        .iter()
        .map(|n| {
            let (kind, nullable) = kind(n);
            TableColumn {
                name: n.clone(),
                kind,
                nullable,
            }
        })
        .collect();
    encode_cells(&columns, rows.map(split_csv))
}

/// Parquet file of a table with `columns` and the rows of cells `rows` (unquoted CSV cells: an
/// empty cell of a nullable column is null), in memory.
pub(crate) fn encode_cells(
    names: &[TableColumn],
    rows: impl Iterator<Item = Vec<String>>,
) -> io::Result<Vec<u8>> {
    let mut columns: Vec<Column> = names
        .iter()
        .map(|c| Column {
            values: match c.kind {
                Kind::Int => Values::Int(Vec::new()),
                Kind::Float => Values::Float(Vec::new()),
                Kind::Text => Values::Text(Vec::new()),
            },
            defs: c.nullable.then(Vec::new),
        })
        .collect();
    for (r, cells) in rows.enumerate() {
        if cells.len() != names.len() {
            return Err(invalid(format!(
                "row {r} has {} fields, the header {}",
                cells.len(),
                names.len()
            )));
        }
        for ((cell, col), c) in cells.iter().zip(&mut columns).zip(names) {
            let name = &c.name;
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
        .map(primitive)
        .collect::<parquet::errors::Result<Vec<_>>>()
        .map_err(io::Error::other)?;
    let schema = schema(fields)?;
    let props = Arc::new(properties().build());

    let mut buf = Vec::new();
    let write = |buf: &mut Vec<u8>| -> parquet::errors::Result<()> {
        let mut w = SerializedFileWriter::new(buf, schema, props)?;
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

/// Writes the Parquet file of the table `columns`, `rows` (see [`encode_cells`]) to `path`,
/// atomically.
pub(crate) fn write_cells(
    path: &Path,
    columns: &[TableColumn],
    rows: impl Iterator<Item = Vec<String>>,
) -> io::Result<()> {
    write_bytes_atomic(path, &encode_cells(columns, rows)?)
}

/// A row of a table of lists: its key and, per list column, its values (`None`: null).
pub(crate) type ListRow = (i64, Vec<Option<Vec<f32>>>);

/// The rows of a row group of lists being gathered: the keys and, per list column, the values
/// with their definition and repetition levels.
struct ListGroup {
    keys: Vec<i64>,
    values: Vec<Vec<f32>>,
    defs: Vec<Vec<i16>>,
    reps: Vec<Vec<i16>>,
    count: usize,
}

impl ListGroup {
    fn new(lists: usize) -> Self {
        ListGroup {
            keys: Vec::new(),
            values: vec![Vec::new(); lists],
            defs: vec![Vec::new(); lists],
            reps: vec![Vec::new(); lists],
            count: 0,
        }
    }

    /// Adds a row: a null list is definition level 0, an empty one 1, each value 2; the first
    /// value of a row has repetition level 0, the others 1.
    fn push(&mut self, (key, lists): ListRow) -> io::Result<()> {
        if lists.len() != self.values.len() {
            return Err(invalid(format!(
                "row {key} has {} lists, the schema {}",
                lists.len(),
                self.values.len()
            )));
        }
        self.keys.push(key);
        for (c, list) in lists.into_iter().enumerate() {
            match list {
                None => {
                    self.defs[c].push(0);
                    self.reps[c].push(0);
                }
                Some(v) if v.is_empty() => {
                    self.defs[c].push(1);
                    self.reps[c].push(0);
                }
                Some(v) => {
                    self.defs[c].extend(std::iter::repeat_n(2, v.len()));
                    self.reps[c].push(0);
                    self.reps[c].extend(std::iter::repeat_n(1, v.len() - 1));
                    self.count += v.len();
                    self.values[c].extend(v);
                }
            }
        }
        Ok(())
    }

    /// Writes the gathered rows as one row group and starts the next.
    fn flush<W: Write + Send>(
        &mut self,
        w: &mut SerializedFileWriter<W>,
    ) -> parquet::errors::Result<()> {
        let mut group = w.next_row_group()?;
        let mut cw = group.next_column()?.expect("the key column");
        cw.typed::<Int64Type>()
            .write_batch(&self.keys, None, None)?;
        cw.close()?;
        for c in 0..self.values.len() {
            let mut cw = group.next_column()?.expect("one column per list");
            (cw.typed::<FloatType>()).write_batch(
                &self.values[c],
                Some(&self.defs[c]),
                Some(&self.reps[c]),
            )?;
            cw.close()?;
        }
        group.close()?;
        *self = ListGroup::new(self.values.len());
        Ok(())
    }
}

/// The schema field of a nullable list of FLOAT named `name`: the three-level LIST of the
/// Parquet format (`optional group name (LIST) { repeated group list { required float
/// element; } }`), which pyarrow, polars and DuckDB read as a list of float32.
fn float_list(name: &str) -> parquet::errors::Result<TypePtr> {
    let element = Type::primitive_type_builder("element", Physical::FLOAT)
        .with_repetition(Repetition::REQUIRED)
        .build()?;
    let list = Type::group_type_builder("list")
        .with_repetition(Repetition::REPEATED)
        .with_fields(vec![Arc::new(element)])
        .build()?;
    let t = Type::group_type_builder(name)
        .with_repetition(Repetition::OPTIONAL)
        .with_logical_type(Some(LogicalType::List))
        .with_fields(vec![Arc::new(list)])
        .build()?;
    Ok(Arc::new(t))
}

/// Writes to `path`, atomically, a Parquet file of an INT64 column `key` and one nullable
/// list-of-FLOAT column per name of `lists`, one row per item of `rows`, in order. The rows are
/// streamed: a row group holds the rows up to the first at which it reaches `group_values`
/// values, so memory holds one row group; the groups depend only on the rows. Dictionary
/// encoding is off (float32 samples seldom repeat).
pub(crate) fn write_lists(
    path: &Path,
    key: &str,
    lists: &[String],
    rows: impl Iterator<Item = io::Result<ListRow>>,
    group_values: usize,
) -> io::Result<()> {
    let mut fields = vec![primitive(&TableColumn::required(key, Kind::Int))];
    fields.extend(lists.iter().map(|n| float_list(n)));
    let fields = (fields.into_iter())
        .collect::<parquet::errors::Result<Vec<_>>>()
        .map_err(io::Error::other)?;
    let props: WriterPropertiesPtr = Arc::new(properties().set_dictionary_enabled(false).build());
    let file = AtomicFile::create(path)?;
    {
        let buf = io::BufWriter::with_capacity(1 << 16, file.file());
        let mut w =
            SerializedFileWriter::new(buf, schema(fields)?, props).map_err(io::Error::other)?;
        let mut group = ListGroup::new(lists.len());
        for row in rows {
            group.push(row?)?;
            if group.count >= group_values {
                group.flush(&mut w).map_err(io::Error::other)?;
            }
        }
        if !group.keys.is_empty() {
            group.flush(&mut w).map_err(io::Error::other)?;
        }
        let mut buf = w.into_inner().map_err(io::Error::other)?;
        buf.flush()?;
    }
    file.commit()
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

    /// `write_lists`: null, empty and full lists read back as written, the row groups closing
    /// at the row that reaches `group_values`, the bytes the same every time.
    #[test]
    fn list_tables_hold_null_empty_and_full_lists_in_row_groups_of_the_given_size() {
        use parquet::record::List;
        let rows: Vec<super::ListRow> = vec![
            (0, vec![Some(vec![1.0, -0.0]), None]),
            (1, vec![None, Some(vec![])]),
            (
                2,
                vec![
                    Some(vec![f32::NAN, f32::MIN_POSITIVE, 3.5]),
                    Some(vec![7.0]),
                ],
            ),
            (5, vec![Some(vec![]), Some(vec![f32::INFINITY])]),
            (9, vec![Some(vec![2.0]), None]),
        ];
        let dir = tempfile::tempdir().unwrap();
        let lists = ["a".to_string(), "b.c".to_string()];
        let path = dir.path().join("lists.parquet");
        let write = || {
            let it = rows.iter().cloned().map(Ok);
            super::write_lists(&path, "record", &lists, it, 4).unwrap();
            std::fs::read(&path).unwrap()
        };
        let bytes = write();
        assert_eq!(write(), bytes);
        let reader = SerializedFileReader::new(std::fs::File::open(&path).unwrap()).unwrap();
        // 2 values, then 2 + 1 + 3 ≥ 4 (rows 0–2); then 1 (row 5) and 1 (row 9) at the end.
        let groups: Vec<i64> = (reader.metadata().row_groups().iter())
            .map(|g| g.num_rows())
            .collect();
        assert_eq!(groups, [3, 2]);
        let bits = |l: &List| -> Vec<u32> {
            (l.elements().iter())
                .map(|f| match f {
                    Field::Float(x) => x.to_bits(),
                    f => panic!("{f:?}"),
                })
                .collect()
        };
        let read: Vec<super::ListRow> = (reader.get_row_iter(None).unwrap())
            .map(|r| {
                let fields: Vec<Field> = r
                    .unwrap()
                    .get_column_iter()
                    .map(|(_, f)| f.clone())
                    .collect();
                let Field::Long(k) = fields[0] else {
                    panic!("{:?}", fields[0])
                };
                let lists = (fields[1..].iter())
                    .map(|f| match f {
                        Field::Null => None,
                        Field::ListInternal(l) => {
                            Some(bits(l).into_iter().map(f32::from_bits).collect())
                        }
                        f => panic!("{f:?}"),
                    })
                    .collect();
                (k, lists)
            })
            .collect();
        let as_bits = |rows: &[super::ListRow]| -> Vec<(i64, Vec<Option<Vec<u32>>>)> {
            (rows.iter())
                .map(|(k, l)| {
                    let l = l
                        .iter()
                        .map(|v| v.as_ref().map(|v| v.iter().map(|x| x.to_bits()).collect()));
                    (*k, l.collect())
                })
                .collect()
        };
        assert_eq!(as_bits(&read), as_bits(&rows));
    }
}
