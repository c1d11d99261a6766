//! Computing and writing a dataset: one record per rayon task, written as soon as it is done.
//!
//! # Files in DIR
//! * `dataset.json`: the spec, the base case with `[set]` applied (TOML text), the shard, the
//!   number of records, the channels with their units, the indicator channel.
//! * `records/NNNNN/<channel>.npy`: each kept channel of record NNNNN, a 1-D little-endian
//!   float32 array (NumPy `.npy` 1.0), written atomically.
//! * `records.journal`: one JSON line per finished record (labels, indicators, file sizes),
//!   appended after its files are in place and flushed.
//! * `index.csv`: one row per record, sorted by record number — `record`, the factor values,
//!   `noise_seed`, the indicators, `samples`, the signal files, `error` — written atomically
//!   from the journal once every record of the run (or shard) is in it.
//! * with the cargo feature `parquet`, then: `index.parquet`, the cells of `index.csv` as typed
//!   columns (`index_columns`), and `signals.parquet`, one row per record of `index.csv` —
//!   `record` and each channel as a list of float32, the values of its `.npy` file read back
//!   (null for a failed record) — both written atomically from the same rows.
//!
//! `resume` keeps the journaled records whose files are still there with their journaled
//! sizes (the folder checked to hold the same dataset) and computes the others. `shard = (I, N)`
//! computes the records whose number is I mod N; the shards' folders together hold the whole
//! dataset: the same rows and files as one run.

use super::{Dataset, Record};
use crate::analysis::indicators::ConditionIndicators;
use crate::output::run_indicators::{indicator_channel, indicators_of_columns};
use crate::output::signal::record_columns;
use crate::output::timeseries::{write_npy_header_of, Columns, Quantity};
use crate::simulation::Recorder;
use crate::sweep::table::{Kind, TableColumn};
use crate::sweep::{in_pool, io_err, open_journal_of, read_journal_of, SweepError};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fs::OpenOptions;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use toml::Value;

/// The indicator columns of `index.csv`, in order.
pub const INDICATORS: [&str; 8] = [
    "rms",
    "kurtosis",
    "crest_factor",
    "fm0",
    "fm4",
    "na4",
    "shaft_order_envelope",
    "revolutions",
];

/// What goes wrong running a dataset.
pub type DatasetError = SweepError;

/// How to run a dataset.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// Compute only the records whose number is I mod N.
    pub shard: Option<(usize, usize)>,
    /// Keep the journaled records of the folder.
    pub resume: bool,
    /// Worker threads (default: rayon's, one per core).
    pub threads: Option<usize>,
}

/// What [`run`] reports while it works.
#[derive(Debug, Clone, Copy)]
pub enum Progress<'a> {
    /// It is about to compute `todo` records (the others are kept from the journal).
    Start {
        /// Records to compute now.
        todo: usize,
    },
    /// It has computed and journaled a record.
    Done(&'a Row),
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// Records of this run (or shard).
    pub records: usize,
    /// Records computed now (the others were kept from the journal).
    pub computed: usize,
    /// Records that failed (their `error` cell says why).
    pub failed: usize,
    /// The rows of `index.csv`, in record order.
    pub rows: Vec<Row>,
    /// The factor names (the label columns).
    pub factors: Vec<String>,
    /// The column the indicators are computed on.
    pub indicator_channel: String,
}

/// A channel of the dataset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub(super) struct Channel {
    name: String,
    unit: String,
}

/// `dataset.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    geardyn_version: String,
    spec: super::DatasetSpec,
    case: String,
    shard: Option<(usize, usize)>,
    total_records: usize,
    factors: Vec<String>,
    channels: Vec<Channel>,
    indicator_channel: String,
    dtype: String,
}

/// One record as journaled, and a row of `index.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Record number.
    pub id: usize,
    /// The factor values, as CSV cells.
    pub labels: Vec<String>,
    /// Its noise seed, if the dataset set one.
    pub noise_seed: Option<i64>,
    /// The [`INDICATORS`], if the record succeeded.
    pub indicators: Option<Vec<f64>>,
    /// Samples per channel.
    pub samples: usize,
    /// The signal files, relative to DIR, and their sizes [bytes].
    pub files: Vec<(String, u64)>,
    /// Why the record failed.
    pub error: Option<String>,
}

impl Row {
    /// Indicator `name` (one of [`INDICATORS`]), NaN for a failed record.
    pub fn indicator(&self, name: &str) -> f64 {
        let i = INDICATORS.iter().position(|n| *n == name);
        (self.indicators.as_ref().zip(i)).map_or(f64::NAN, |(v, i)| v[i])
    }
}

/// A label as a CSV cell: a string as it is, a number in its shortest form.
fn cell(v: &Value) -> String {
    match v {
        Value::String(s) => s.clone(),
        Value::Float(x) => format!("{x}"),
        v => v.to_string(),
    }
}

fn unit(c: &crate::output::timeseries::Column) -> &'static str {
    match c.quantity {
        Quantity::Time => "s",
        Quantity::Dte(_) | Quantity::Te(_) => "m",
        Quantity::DteRate(_) => "m/s",
        Quantity::MeshForce(_) | Quantity::BearingX(_) | Quantity::BearingY(_) => "N",
        Quantity::MeshStiffness(_) => "N/m",
        Quantity::Contact(_) => "1",
        Quantity::AccelX(_) | Quantity::AccelY(_) | Quantity::Housing => "m/s²",
        Quantity::Speed(_) => "rad/s",
        Quantity::MotorTorque(_) | Quantity::LoadTorque(_) | Quantity::ShaftTorque(_) => "N·m",
        Quantity::State(_) if c.name.starts_with("theta") => "rad",
        Quantity::State(_) if c.name.starts_with("omega") => "rad/s",
        Quantity::State(_) if c.name.starts_with('v') => "m/s",
        Quantity::State(_) => "m",
    }
}

/// The signal channels of `ds` (the columns of its first record's case) and its indicator
/// channel; an unknown channel name is refused, naming the allowed ones.
pub(super) fn channels(ds: &Dataset) -> Result<(Vec<Channel>, String), super::SpecError> {
    let file = ds.case_file(&ds.record(0))?;
    let case = file.resolve()?;
    let sim = case.simulation()?;
    let columns = Columns::for_case(&case, &sim.assembly);
    let ind = columns.0[indicator_channel(&sim, &columns)].name.clone();
    let wanted = match ds.spec.channels.is_empty() {
        true => vec![ind.clone()],
        false => ds.spec.channels.clone(),
    };
    let found = wanted.iter().map(|w| {
        let i = columns.0.iter().position(|c| c.name == *w);
        let channel = |i: usize| Channel {
            name: w.clone(),
            unit: unit(&columns.0[i]).to_string(),
        };
        i.map(channel).ok_or_else(|| {
            let names: Vec<&str> = columns.0.iter().map(|c| c.name.as_str()).collect();
            super::bad(
                "channels",
                format!("{w:?}"),
                format!(
                    "not a column of this case; its columns: {}",
                    names.join(", ")
                ),
            )
        })
    });
    let found = found.collect::<Result<Vec<_>, _>>()?;
    Ok((found, ind))
}

/// Computes record `r`: runs its case, writes its channels, returns its row.
fn compute(ds: &Dataset, r: &Record, dir: &Path, channels: &[String]) -> Row {
    let file = ds.case_file(r);
    let noise_seed = file.as_ref().ok().and_then(|f| ds.noise_seed(f, r));
    let mut row = Row {
        id: r.id,
        labels: r.labels.iter().map(cell).collect(),
        noise_seed,
        indicators: None,
        samples: 0,
        files: Vec::new(),
        error: None,
    };
    let result = file
        .map_err(|e| e.to_string())
        .and_then(|f| simulate(&f, r, dir, channels, &mut row));
    if let Err(e) = result {
        row.error = Some(e);
        row.indicators = None;
        row.files.clear();
    }
    row
}

/// Runs the case `file` of record `r` and writes its channels into `dir/records/NNNNN/`.
fn simulate(
    file: &crate::case::CaseFile,
    r: &Record,
    dir: &Path,
    channels: &[String],
    row: &mut Row,
) -> Result<(), String> {
    let case = file.resolve().map_err(|e| e.to_string())?;
    let sim = case.simulation().map_err(|e| e.to_string())?;
    let columns = Columns::for_case(&case, &sim.assembly);
    let mut rec = Recorder::with_capacity(sim.grid(0.0).count);
    sim.run(&mut rec).map_err(|e| e.to_string())?;
    let values = record_columns(&sim, &rec, &columns);
    let ind = indicators_of_columns(&sim, &columns, &values).map_err(|e| e.to_string())?;
    row.indicators = Some(indicator_values(&ind.indicators));
    row.samples = rec.len();
    let folder = dir.join("records").join(format!("{:05}", r.id));
    std::fs::create_dir_all(&folder).map_err(|e| format!("{}: {e}", folder.display()))?;
    for name in channels {
        let i = columns.0.iter().position(|c| c.name == *name);
        let i = i.ok_or_else(|| format!("the record has no column {name}"))?;
        let path = folder.join(format!("{name}.npy"));
        let bytes =
            write_f32_npy(&path, &values[i]).map_err(|e| format!("{}: {e}", path.display()))?;
        row.files.push((relative(dir, &path), bytes));
    }
    Ok(())
}

fn indicator_values(c: &ConditionIndicators) -> Vec<f64> {
    vec![
        c.rms,
        c.kurtosis,
        c.crest_factor,
        c.fm0,
        c.fm4,
        c.na4,
        c.shaft_order_envelope,
        c.revolutions as f64,
    ]
}

fn relative(dir: &Path, p: &Path) -> String {
    p.strip_prefix(dir)
        .unwrap_or(p)
        .to_string_lossy()
        .into_owned()
}

/// Writes `x` as a 1-D float32 `.npy` file, atomically; returns its size [bytes].
pub fn write_f32_npy(path: &Path, x: &[f64]) -> io::Result<u64> {
    let mut buf = Vec::with_capacity(128 + 4 * x.len());
    write_npy_header_of(&mut buf, "<f4", &[x.len()])?;
    for v in x {
        buf.extend_from_slice(&(*v as f32).to_le_bytes());
    }
    crate::output::write_bytes_atomic(path, &buf)?;
    Ok(buf.len() as u64)
}

/// Reads a 1-D float32 `.npy` file as [`write_f32_npy`] writes it (NPY 1.0, `'<f4'`, C order).
///
/// # Errors
/// I/O errors; [`io::ErrorKind::InvalidData`] for another kind of file.
pub fn read_f32_npy(path: &Path) -> io::Result<Vec<f32>> {
    let b = std::fs::read(path)?;
    let invalid = |why: &str| {
        io::Error::new(
            io::ErrorKind::InvalidData,
            format!("not a 1-D float32 .npy file: {why}"),
        )
    };
    if b.len() < 10 || &b[..8] != b"\x93NUMPY\x01\x00" {
        return Err(invalid("no NPY 1.0 magic"));
    }
    let start = 10 + u16::from_le_bytes([b[8], b[9]]) as usize;
    let header = b.get(10..start).ok_or_else(|| invalid("short header"))?;
    let header = std::str::from_utf8(header).map_err(|_| invalid("header not UTF-8"))?;
    let n: Option<usize> = (header.split("'shape': (").nth(1))
        .and_then(|s| s.split(",)").next())
        .and_then(|s| s.parse().ok());
    let data = &b[start..];
    match n {
        _ if !header.contains("'descr': '<f4', 'fortran_order': False") => {
            Err(invalid(header.trim_end()))
        }
        Some(n) if data.len() == 4 * n => Ok(data
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()),
        _ => Err(invalid("shape and size differ")),
    }
}

/// Whether the journaled record's files are all there with their journaled sizes.
fn complete(dir: &Path, row: &Row) -> bool {
    row.files
        .iter()
        .all(|(f, n)| std::fs::metadata(dir.join(f)).is_ok_and(|m| m.len() == *n))
}

/// Runs the dataset `ds` into `dir` (see the module docs); `on_record` hears how many records
/// are to be computed, then of each as it is done (progress).
///
/// # Errors
/// [`SweepError::Mismatch`] when resuming into a folder of another dataset; I/O errors.
pub fn run(
    ds: &Dataset,
    dir: &Path,
    options: &Options,
    on_record: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<Outcome, DatasetError> {
    let (channels, ind) = channels(ds).map_err(|e| SweepError::Mismatch(e.to_string()))?;
    let names: Vec<String> = channels.iter().map(|c| c.name.clone()).collect();
    let ids: Vec<usize> = (0..ds.len())
        .filter(|i| options.shard.is_none_or(|(k, n)| i % n == k))
        .collect();
    let journal_path = dir.join("records.journal");
    let manifest = manifest(ds, options, channels, ind.clone());
    let text = serde_json::to_string_pretty(&manifest).expect("manifest serialises") + "\n";
    let done: Vec<Row> = open_journal_of::<Manifest, Row>(
        &dir.join("dataset.json"),
        &journal_path,
        &text,
        options.resume,
        "dataset (spec, case or shard differ)",
    )?;
    let mut kept = std::collections::BTreeMap::new();
    for row in done.into_iter().filter(|r| complete(dir, r)) {
        kept.insert(row.id, row);
    }
    crate::output::record_written(&journal_path);
    for (f, _) in kept.values().flat_map(|r| &r.files) {
        crate::output::record_written(&dir.join(f));
    }
    let todo: Vec<usize> = ids
        .iter()
        .copied()
        .filter(|i| !kept.contains_key(i))
        .collect();
    on_record(Progress::Start { todo: todo.len() });
    let computed = compute_all(ds, dir, &names, &todo, &journal_path, options, on_record)?;
    let factors: Vec<String> = ds.factors.iter().map(|f| f.name.clone()).collect();
    let rows = finish(&ds.spec, dir, &journal_path, &ids, &names)?;
    Ok(Outcome {
        records: ids.len(),
        computed,
        failed: rows.iter().filter(|r| r.error.is_some()).count(),
        rows,
        factors,
        indicator_channel: ind,
    })
}

fn manifest(ds: &Dataset, options: &Options, channels: Vec<Channel>, ind: String) -> Manifest {
    Manifest {
        geardyn_version: env!("CARGO_PKG_VERSION").into(),
        spec: ds.spec.clone(),
        case: toml::to_string(ds.base.table()).unwrap_or_default(),
        shard: options.shard,
        total_records: ds.len(),
        factors: ds.factors.iter().map(|f| f.name.clone()).collect(),
        channels,
        indicator_channel: ind,
        dtype: "float32".into(),
    }
}

/// Computes the records `todo` in parallel, appending each to the journal as it finishes;
/// returns how many were computed.
fn compute_all(
    ds: &Dataset,
    dir: &Path,
    channels: &[String],
    todo: &[usize],
    journal_path: &Path,
    options: &Options,
    on_record: &(dyn Fn(Progress<'_>) + Sync),
) -> Result<usize, DatasetError> {
    let journal = OpenOptions::new()
        .append(true)
        .open(journal_path)
        .map_err(io_err(journal_path))?;
    let journal = Mutex::new(journal);
    let first_error: Mutex<Option<io::Error>> = Mutex::new(None);
    let work = || {
        todo.par_iter().with_max_len(1).for_each(|&id| {
            if first_error.lock().unwrap().is_some() {
                return;
            }
            let row = compute(ds, &ds.record(id), dir, channels);
            let mut text = serde_json::to_string(&row).expect("journal line serialises");
            text.push('\n');
            let mut j = journal.lock().unwrap();
            match j.write_all(text.as_bytes()).and_then(|_| j.flush()) {
                Ok(()) => on_record(Progress::Done(&row)),
                Err(e) => {
                    first_error.lock().unwrap().get_or_insert(e);
                }
            }
        })
    };
    in_pool(options.threads, work)?;
    match first_error.into_inner().unwrap() {
        Some(source) => Err(SweepError::Io {
            path: journal_path.to_path_buf(),
            source,
        }),
        None => Ok(todo.len()),
    }
}

/// Reads the journal back and writes `index.csv` (and the Parquet files) from the rows of `ids`
/// (the last line of a record wins).
fn finish(
    spec: &super::DatasetSpec,
    dir: &Path,
    journal_path: &Path,
    ids: &[usize],
    channels: &[String],
) -> Result<Vec<Row>, DatasetError> {
    let (lines, _) = read_journal_of::<Row>(journal_path)?;
    let mut all = std::collections::BTreeMap::new();
    for l in lines {
        all.insert(l.id, l);
    }
    let rows: Vec<Row> = ids.iter().filter_map(|i| all.remove(i)).collect();
    if rows.len() < ids.len() {
        return Err(SweepError::Mismatch(format!(
            "{} of {} records are missing from {}",
            ids.len() - rows.len(),
            ids.len(),
            journal_path.display()
        )));
    }
    write_index(dir, spec, channels, &rows)?;
    Ok(rows)
}

/// The columns of `index.csv` and `index.parquet`, in order, with their types: `record`, the
/// factors (typed by their levels, [`super::DatasetSpec::label_kinds`]), `noise_seed`, the
/// [`INDICATORS`], `samples`, `file.<channel>` per channel, `error`. Empty cells (null in
/// Parquet): the noise seed of a dataset without noise, the indicators and files of a failed
/// record, the error of a good one.
fn index_columns(spec: &super::DatasetSpec, channels: &[String]) -> Vec<TableColumn> {
    let mut c = vec![TableColumn::required("record", Kind::Int)];
    let labels = spec.factors.keys().zip(spec.label_kinds());
    c.extend(labels.map(|(name, kind)| TableColumn::required(name, kind)));
    c.push(TableColumn::nullable("noise_seed", Kind::Int));
    c.extend(INDICATORS.map(|n| TableColumn::nullable(n, Kind::Float)));
    c.push(TableColumn::required("samples", Kind::Int));
    c.extend(
        channels
            .iter()
            .map(|ch| TableColumn::nullable(format!("file.{ch}"), Kind::Text)),
    );
    c.push(TableColumn::nullable("error", Kind::Text));
    c
}

/// The cells of row `r` under [`index_columns`], unquoted.
fn index_cells(r: &Row, channels: usize) -> Vec<String> {
    let mut cells: Vec<String> = vec![r.id.to_string()];
    cells.extend(r.labels.iter().cloned());
    cells.push(r.noise_seed.map(|s| s.to_string()).unwrap_or_default());
    match &r.indicators {
        Some(v) => cells.extend(v.iter().map(|x| format!("{x:e}"))),
        None => cells.extend(INDICATORS.iter().map(|_| String::new())),
    }
    cells.push(r.samples.to_string());
    let files = r.files.iter().map(|(f, _)| f.clone());
    cells.extend(files.chain(std::iter::repeat(String::new())).take(channels));
    cells.push(r.error.clone().unwrap_or_default());
    cells
}

/// Writes `index.csv` into `dir`, atomically, and with the `parquet` feature `index.parquet`
/// and `signals.parquet` from the same rows.
fn write_index(
    dir: &Path,
    spec: &super::DatasetSpec,
    channels: &[String],
    rows: &[Row],
) -> Result<(), DatasetError> {
    let columns = index_columns(spec, channels);
    let path: PathBuf = dir.join("index.csv");
    crate::output::write_atomic(&path, |w| index_text(w, &columns, channels, rows))
        .map_err(io_err(&path))?;
    #[cfg(feature = "parquet")]
    parquet_files(dir, &columns, channels, rows)?;
    Ok(())
}

/// `index.csv`: header and one line per row.
fn index_text(
    w: &mut dyn Write,
    columns: &[TableColumn],
    channels: &[String],
    rows: &[Row],
) -> io::Result<()> {
    let header: Vec<&str> = columns.iter().map(|c| c.name.as_str()).collect();
    writeln!(w, "{}", header.join(","))?;
    for r in rows {
        let cells: Vec<String> = (index_cells(r, channels.len()).iter())
            .map(|c| csv_escape(c))
            .collect();
        writeln!(w, "{}", cells.join(","))?;
    }
    Ok(())
}

/// Float32 values per row group of `signals.parquet` (16 MiB): a row group ends with the record
/// that reaches it.
#[cfg(feature = "parquet")]
const SIGNAL_GROUP_VALUES: usize = 1 << 22;

/// Writes `index.parquet` (the cells of `index.csv`, typed) and `signals.parquet` (per row,
/// `record` and each channel's `.npy` values as a list, null for a failed record).
#[cfg(feature = "parquet")]
fn parquet_files(
    dir: &Path,
    columns: &[TableColumn],
    channels: &[String],
    rows: &[Row],
) -> Result<(), DatasetError> {
    use crate::sweep::parquet_tables::{write_cells, write_lists, ListRow};
    let path = dir.join("index.parquet");
    let cells = rows.iter().map(|r| index_cells(r, channels.len()));
    write_cells(&path, columns, cells).map_err(io_err(&path))?;
    let signals = rows.iter().map(|r| -> io::Result<ListRow> {
        let lists = match r.files.is_empty() {
            true => vec![None; channels.len()],
            false => (r.files.iter())
                .map(|(f, _)| {
                    let p = dir.join(f);
                    read_f32_npy(&p)
                        .map(Some)
                        .map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", p.display())))
                })
                .collect::<io::Result<_>>()?,
        };
        Ok((r.id as i64, lists))
    });
    let path = dir.join("signals.parquet");
    write_lists(&path, "record", channels, signals, SIGNAL_GROUP_VALUES).map_err(io_err(&path))
}

/// A CSV cell: quoted when it holds a comma, a quote or a line break.
fn csv_escape(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Joins the folders of a sharded dataset (each a finished `--shard I/N` run of the same
/// dataset) into `out`: the records' files, `dataset.json` without the shard, the merged
/// journal and `index.csv`, the same as one unsharded run's.
///
/// # Errors
/// [`SweepError::Mismatch`] when the folders hold different datasets, a shard is given twice
/// or records are missing; I/O errors.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<Outcome, DatasetError> {
    let mut manifest: Option<Manifest> = None;
    let mut all = std::collections::BTreeMap::new();
    let mut shards = std::collections::BTreeSet::new();
    for d in dirs {
        let mp = d.join("dataset.json");
        let text = std::fs::read_to_string(&mp).map_err(io_err(&mp))?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| SweepError::Mismatch(format!("{}: {e}", mp.display())))?;
        if m.shard.is_some_and(|s| !shards.insert(s)) {
            return Err(SweepError::Mismatch(format!(
                "{}: a shard given twice",
                d.display()
            )));
        }
        let base = Manifest { shard: None, ..m };
        if manifest.as_ref().is_some_and(|first| *first != base) {
            return Err(SweepError::Mismatch(format!(
                "{} holds a different dataset from {}",
                d.display(),
                dirs[0].display()
            )));
        }
        manifest.get_or_insert(base);
        for row in read_journal_of::<Row>(&d.join("records.journal"))?.0 {
            all.insert(row.id, (d.clone(), row));
        }
    }
    let m = manifest.ok_or_else(|| SweepError::Mismatch("no folder given".into()))?;
    let missing = (0..m.total_records)
        .filter(|i| !all.contains_key(i))
        .count();
    if missing > 0 {
        return Err(SweepError::Mismatch(format!(
            "{missing} of {} records are missing; merge every shard, each run to the end",
            m.total_records
        )));
    }
    copy_records(out, all.values())?;
    let rows: Vec<Row> = all.into_values().map(|(_, r)| r).collect();
    write_merged(out, &m, &rows)
}

/// Copies each record's files from its shard folder into `out`.
fn copy_records<'a>(
    out: &Path,
    records: impl Iterator<Item = &'a (PathBuf, Row)>,
) -> Result<(), DatasetError> {
    for (dir, row) in records {
        for (f, _) in &row.files {
            let (src, dst) = (dir.join(f), out.join(f));
            let bytes = std::fs::read(&src).map_err(io_err(&src))?;
            if let Some(parent) = dst.parent() {
                std::fs::create_dir_all(parent).map_err(io_err(parent))?;
            }
            crate::output::write_bytes_atomic(&dst, &bytes).map_err(io_err(&dst))?;
        }
    }
    Ok(())
}

/// Writes the merged `dataset.json`, `records.journal` and `index.csv`.
fn write_merged(out: &Path, m: &Manifest, rows: &[Row]) -> Result<Outcome, DatasetError> {
    let mp = out.join("dataset.json");
    let text = serde_json::to_string_pretty(m).expect("manifest serialises") + "\n";
    crate::output::write_bytes_atomic(&mp, text.as_bytes()).map_err(io_err(&mp))?;
    let jp = out.join("records.journal");
    crate::output::write_atomic(&jp, |w| {
        for r in rows {
            writeln!(
                w,
                "{}",
                serde_json::to_string(r).expect("journal line serialises")
            )?;
        }
        Ok(())
    })
    .map_err(io_err(&jp))?;
    let channels: Vec<String> = m.channels.iter().map(|c| c.name.clone()).collect();
    write_index(out, &m.spec, &channels, rows)?;
    Ok(Outcome {
        records: rows.len(),
        computed: 0,
        failed: rows.iter().filter(|r| r.error.is_some()).count(),
        rows: rows.to_vec(),
        factors: m.factors.clone(),
        indicator_channel: m.indicator_channel.clone(),
    })
}
