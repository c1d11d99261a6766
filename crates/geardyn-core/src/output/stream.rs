//! Writing the time series while the run integrates, on a second thread.
//!
//! [`StreamRecorder`] is the run's [`SampleSink`]: it keeps the whole record for the analysis
//! and the plots (a [`Recorder`]), and it copies each sample as it is — time, state and mesh
//! quantities ([`RawLayout`]) — into its row of a [`Block`] of [`BLOCK`] samples; each full
//! block is moved through a bounded channel to [`write_stream`], which evaluates the columns
//! of its samples (where they are not evaluated yet), completes them with the signal chain,
//! formats them into the output file while the integration goes on, and hands the emptied
//! block back for reuse.
//!
//! Who evaluates the columns balances the two threads. The writer does, while it keeps up: the
//! integrating thread is the run's critical path, and evaluating the paper case's 22 columns
//! there took ~1 ms of its run. But formatting them too, the writer is the slower of the two
//! over the kept window; so when [`LAG`] or more blocks are still with the writer, the
//! integrating thread evaluates the columns of the block it sends, and from [`TEXT_LAG`] on it
//! formats the block's CSV text too (when no signal chain completes the rows): an integration
//! much faster than the formatting (the exact method's) then shares the formatting with the
//! writer instead of waiting for it. The values and the text are the same functions of the
//! same samples either way, so the file is too, to the byte (the signal chain, which has a
//! state, always runs on the writer, in sample order).
//!
//! The few blocks in use stay in the cache and are faulted in once, instead of a vector for the
//! whole window that the integrating thread would fault in page by page; the integrator never
//! waits (it allocates a block when none has come back yet, and the queue holds [`QUEUE`]
//! blocks). Plain safe Rust, no locking.
//!
//! The writer sends its text to the file [`WRITE_CHUNK`] bytes at a time: a buffer that stays
//! in the second core's cache, and few pages to fault in.
//!
//! The file is an [`AtomicFile`]: it appears under its name only when the caller commits it,
//! after the run has succeeded.

use super::signal::SignalChain;
use super::timeseries::{write_npy_header, Cells, Columns, CsvCells, NpyCells};
use super::AtomicFile;
use crate::drivetrain::{Assembly, MeshState, MAX_MESHES};
use crate::mesh::Contact;
use crate::simulation::{RecordRoom, Recorder, SampleRef, SampleSink};
use std::io::{self, Write};
use std::sync::mpsc::{Receiver, Sender, SyncSender, TryRecvError};

/// Rows per block handed to the writer.
pub const BLOCK: usize = 256;

/// Blocks in flight between the integrator and the writer.
pub const QUEUE: usize = 64;

/// Blocks with the writer from which on the integrating thread evaluates the columns of the
/// blocks it sends (see the module docs).
pub const LAG: usize = 2;

/// Blocks with the writer from which on the integrating thread also formats the CSV text of
/// the blocks it sends, when no signal chain completes the rows (see the module docs).
pub const TEXT_LAG: usize = 3;

/// Bytes buffered by the writer before each write to the file.
const WRITE_CHUNK: usize = 1 << 17;

/// A file format of the time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// `timeseries.csv`: text, shortest round-trip numbers.
    Csv,
    /// `timeseries.npy` (float64 rows × columns) and `timeseries.columns.txt`.
    Npy,
}

impl Format {
    /// Every format, in the order of `--format`'s list.
    pub const ALL: [Format; 2] = [Format::Csv, Format::Npy];
    /// Name of the format (`csv`, `npy`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Npy => "npy",
        }
    }
    /// File name of the time series.
    pub fn file_name(self) -> &'static str {
        match self {
            Format::Csv => "timeseries.csv",
            Format::Npy => "timeseries.npy",
        }
    }
}

/// Cells that store one row's values as f64 (integer codes exactly).
struct RowCells<'b> {
    row: &'b mut [f64],
    at: usize,
}

impl Cells for RowCells<'_> {
    #[inline]
    fn num(&mut self, x: f64) {
        self.row[self.at] = x;
        self.at += 1;
    }
    #[inline]
    fn int(&mut self, i: i64) {
        self.num(i as f64);
    }
}

/// Samples on their way to the writer.
#[derive(Debug, Default)]
pub struct Block {
    /// The samples, one [`RawLayout`] row each.
    samples: Vec<f64>,
    /// Their rows of column values, if evaluated before sending (else empty).
    values: Vec<f64>,
    /// Their CSV text, if formatted before sending (else empty).
    text: Vec<u8>,
}

/// The integrator's ends of the two channels: full blocks to the writer, empty ones back.
pub struct ToWriter {
    tx: SyncSender<Block>,
    back: Receiver<Block>,
}

/// The writer's ends of the two channels.
pub struct FromIntegrator {
    rx: Receiver<Block>,
    back: Sender<Block>,
    keep: Keep,
    chain: SignalChain,
}

impl FromIntegrator {
    /// Completes each row with `chain` (the housing path and the noise) before writing it.
    pub fn with_signals(mut self, chain: SignalChain) -> Self {
        self.chain = chain;
        self
    }

    /// Also keeps the values of the columns `columns` (indices into a row) of all `rows` rows,
    /// one vector a column, and sends them on `to` once the last block is in (before the
    /// file's last write). Nothing is sent if writing fails.
    pub fn keeping(
        mut self,
        columns: Vec<usize>,
        rows: usize,
        to: SyncSender<Vec<Vec<f64>>>,
    ) -> Self {
        self.keep = Keep {
            kept: columns.iter().map(|_| Vec::with_capacity(rows)).collect(),
            columns,
            to: Some(to),
        };
        self
    }
}

/// Columns the writer keeps ([`FromIntegrator::keeping`]).
#[derive(Default)]
struct Keep {
    columns: Vec<usize>,
    kept: Vec<Vec<f64>>,
    to: Option<SyncSender<Vec<Vec<f64>>>>,
}

impl Keep {
    fn add(&mut self, block: &[f64], width: usize) {
        for (kept, &c) in self.kept.iter_mut().zip(&self.columns) {
            kept.extend(block.chunks(width).map(|row| row[c]));
        }
    }

    fn send(self) {
        if let Some(to) = self.to {
            let _ = to.send(self.kept); // the receiver may have gone: then unused
        }
    }
}

/// The channels between a [`StreamRecorder`] and [`write_stream`].
pub fn channels() -> (ToWriter, FromIntegrator) {
    let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE);
    let (back_tx, back_rx) = std::sync::mpsc::channel();
    (
        ToWriter { tx, back: back_rx },
        FromIntegrator {
            rx,
            back: back_tx,
            keep: Keep::default(),
            chain: SignalChain::default(),
        },
    )
}

/// The run's sink: records every sample and sends full blocks of them to the writer.
pub struct StreamRecorder<'a> {
    /// Values a sample ([`RawLayout`]).
    width: usize,
    current: Block,
    filled: usize,
    delivered: usize,
    channel: Option<ToWriter>,
    /// Blocks sent and not handed back yet.
    with_writer: usize,
    /// Emptied blocks handed back.
    spare: Vec<Block>,
    /// From how many blocks with the writer the columns are evaluated here ([`LAG`]).
    lag: usize,
    /// Which columns are integers, when the CSV text may be formatted here ([`TEXT_LAG`]).
    text_columns: Option<Vec<bool>>,
    evaluator: Evaluator<'a>,
    /// Where the record's arrays may come from, made ahead on the writer's thread.
    room: Option<Receiver<RecordRoom>>,
    /// The record of the run (samples and located contact changes).
    pub record: Recorder,
}

impl<'a> StreamRecorder<'a> {
    /// Records `samples` samples of a run of `assembly` (the capacity reserved) and sends them
    /// on `channel`, block by block, for the writer of the columns `columns`.
    pub fn new(
        assembly: &'a Assembly,
        columns: &'a Columns,
        samples: usize,
        channel: ToWriter,
    ) -> Self {
        let layout = RawLayout::of(assembly);
        let width = layout.width();
        Self {
            width,
            current: Block {
                samples: vec![0.0; BLOCK * width],
                ..Block::default()
            },
            filled: 0,
            delivered: 0,
            channel: Some(channel),
            with_writer: 0,
            spare: Vec::new(),
            lag: LAG,
            text_columns: None,
            evaluator: Evaluator {
                layout,
                assembly,
                columns,
            },
            room: None,
            record: Recorder::with_capacity(samples),
        }
    }

    /// Evaluates the columns of the blocks it sends from `lag` blocks with the writer on
    /// (0: always, `usize::MAX`: never) instead of [`LAG`].
    pub fn with_lag(mut self, lag: usize) -> Self {
        self.lag = lag;
        self
    }

    /// Also formats the CSV text of the blocks it sends from [`TEXT_LAG`] blocks with the
    /// writer on. Only for a CSV writer without a signal chain (whose rows are complete once
    /// evaluated).
    pub fn formatting_csv(mut self) -> Self {
        self.text_columns = Some(self.evaluator.columns.integer_columns());
        self
    }

    /// Takes the record's arrays from `room` ([`RecordRoom`]) at the end of the first block
    /// by which they have come ([`Recorder::adopt`]); until then the record uses its own.
    pub fn with_room(mut self, room: Receiver<RecordRoom>) -> Self {
        self.room = Some(room);
        self
    }

    fn send_current(&mut self) {
        if let Some(room) = &self.room {
            match room.try_recv() {
                Ok(room) => {
                    self.record.adopt(room);
                    self.room = None;
                }
                Err(TryRecvError::Empty) => {}
                Err(TryRecvError::Disconnected) => self.room = None,
            }
        }
        let Some(ch) = &self.channel else {
            self.filled = 0;
            return;
        };
        for block in ch.back.try_iter() {
            self.with_writer -= 1;
            self.spare.push(block);
        }
        let mut next = self.spare.pop().unwrap_or_default();
        next.samples.resize(BLOCK * self.width, 0.0);
        next.values.clear();
        next.text.clear();
        let mut done = std::mem::replace(&mut self.current, next);
        done.samples.truncate(self.filled * self.width);
        self.filled = 0;
        if done.samples.is_empty() {
            return;
        }
        if self.with_writer >= self.lag {
            self.evaluator
                .evaluate(&done.samples, &mut done.values, None);
            let text = self.text_columns.as_ref();
            if let Some(ints) = text.filter(|_| self.with_writer >= TEXT_LAG) {
                let mut cells = CsvCells::from_buffer(std::mem::take(&mut done.text));
                csv_rows(&mut cells, &done.values, ints);
                done.text = cells.buf;
            }
        }
        if ch.tx.send(done).is_err() {
            // The writer stopped (an I/O error it reports when joined): stop sending.
            self.channel = None;
        } else {
            self.with_writer += 1;
        }
    }

    /// Sends the last, partial block and closes the channel. Returns the samples delivered.
    pub fn close(&mut self) -> usize {
        self.send_current();
        self.channel = None;
        self.delivered
    }
}

impl SampleSink for StreamRecorder<'_> {
    #[inline]
    fn sample(&mut self, index: usize, s: &SampleRef<'_>) {
        SampleSink::sample(&mut self.record, index, s);
        let w = self.width;
        let rows = &mut self.current.samples;
        let Some(row) = rows.get_mut(self.filled * w..(self.filled + 1) * w) else {
            return; // cannot happen: a full block is sent before the next sample
        };
        RawLayout::put(s, row);
        self.filled += 1;
        self.delivered += 1;
        if self.filled == BLOCK {
            self.send_current();
        }
    }

    fn contact_event(&mut self, mesh: usize, t: f64, dte: f64, before: Contact, after: Contact) {
        self.record.contact_event(mesh, t, dte, before, after);
    }
}

/// Writes the blocks of samples received from the integrator into `file` as `format` with
/// `columns` of a run of `assembly` (`rows` rows in all, for the NPY header), handing each
/// block back once written; returns the file, not yet committed.
///
/// # Errors
/// Writing failed, or the number of rows received differs from `rows` (NPY only; the run
/// failed and its file is dropped anyway).
pub fn write_stream(
    file: AtomicFile,
    format: Format,
    columns: &Columns,
    assembly: &Assembly,
    rows: usize,
    channel: FromIntegrator,
) -> io::Result<AtomicFile> {
    let FromIntegrator {
        rx,
        back,
        mut keep,
        mut chain,
    } = channel;
    let mut w = file.file();
    let width = columns.0.len().max(1);
    let evaluator = Evaluator {
        layout: RawLayout::of(assembly),
        assembly,
        columns,
    };
    // The rows of column values of a block, evaluated here unless they were before sending,
    // completed by the signal chain.
    let mut values_of = |block: &mut Block| {
        if block.values.is_empty() {
            evaluator.evaluate(&block.samples, &mut block.values, Some(&mut chain));
        } else {
            evaluator.complete(&mut chain, &block.samples, &mut block.values);
        }
    };
    match format {
        Format::Csv => {
            let ints = columns.integer_columns();
            let mut cells = CsvCells::with_capacity(WRITE_CHUNK + (1 << 16));
            cells.buf.extend_from_slice(columns.header().as_bytes());
            cells.buf.push(b'\n');
            for mut block in rx {
                values_of(&mut block);
                keep.add(&block.values, width);
                if block.text.is_empty() {
                    csv_rows(&mut cells, &block.values, &ints);
                } else {
                    cells.buf.extend_from_slice(&block.text);
                }
                flush_if_full(&mut w, &mut cells.buf)?;
                let _ = back.send(block); // the integrator may have finished: then dropped
            }
            keep.send();
            w.write_all(&cells.buf)?;
        }
        Format::Npy => {
            let mut header = Vec::new();
            write_npy_header(&mut header, rows, columns.0.len())?;
            header.reserve(WRITE_CHUNK + 8 * BLOCK * width);
            let mut cells = NpyCells { buf: header };
            let mut received = 0;
            for mut block in rx {
                values_of(&mut block);
                keep.add(&block.values, width);
                received += block.values.len() / width;
                for v in &block.values {
                    cells.num(*v);
                }
                flush_if_full(&mut w, &mut cells.buf)?;
                let _ = back.send(block);
            }
            keep.send();
            w.write_all(&cells.buf)?;
            if received != rows {
                return Err(io::Error::other(format!(
                    "{received} rows written, {rows} expected"
                )));
            }
        }
    }
    Ok(file)
}

/// How a sample travels to the writer: one row of `2 + n_states + 6·n_meshes` values — time,
/// the grid mesh's index, the state, then each mesh's DTE, its rate, stiffness, damping, force
/// and contact code. Every value is copied as it is (the index and the code are small integers,
/// exact as f64), so the columns evaluated from it are those of the sample, to the bit.
#[derive(Debug, Clone, Copy)]
struct RawLayout {
    n_states: usize,
    n_meshes: usize,
}

/// Values a mesh takes in a raw row.
const MESH_VALUES: usize = 6;

impl RawLayout {
    fn of(assembly: &Assembly) -> Self {
        Self {
            n_states: assembly.n_states,
            n_meshes: assembly.n_meshes(),
        }
    }

    fn width(self) -> usize {
        2 + self.n_states + MESH_VALUES * self.n_meshes
    }

    /// Writes `s` into `row` (of [`Self::width`] values).
    #[inline]
    fn put(s: &SampleRef<'_>, row: &mut [f64]) {
        let ns = s.state.len();
        row[0] = s.t;
        row[1] = s.grid_mesh as f64;
        row[2..2 + ns].copy_from_slice(s.state);
        for (m, out) in s
            .meshes
            .iter()
            .zip(row[2 + ns..].chunks_exact_mut(MESH_VALUES))
        {
            out.copy_from_slice(&[
                m.dte,
                m.dte_rate,
                m.stiffness,
                m.damping,
                m.force,
                f64::from(m.contact.code()),
            ]);
        }
    }

    /// The sample of `row`, its mesh quantities unpacked into `meshes`.
    fn sample<'r>(self, row: &'r [f64], meshes: &'r mut [MeshState; MAX_MESHES]) -> SampleRef<'r> {
        let ns = self.n_states;
        let packed = row[2 + ns..].chunks_exact(MESH_VALUES);
        for (m, v) in meshes.iter_mut().zip(packed) {
            *m = MeshState {
                dte: v[0],
                dte_rate: v[1],
                stiffness: v[2],
                damping: v[3],
                force: v[4],
                contact: Contact::from_code(v[5] as i8),
            };
        }
        let grid_mesh = row[1] as usize;
        let meshes = &meshes[..self.n_meshes];
        let mesh = &meshes[grid_mesh];
        SampleRef {
            t: row[0],
            state: &row[2..2 + ns],
            meshes,
            mesh,
            contact: mesh.contact,
            grid_mesh,
        }
    }
}

/// The columns of a run, evaluated from its samples as they travel ([`RawLayout`]).
#[derive(Clone, Copy)]
struct Evaluator<'a> {
    layout: RawLayout,
    assembly: &'a Assembly,
    columns: &'a Columns,
}

impl Evaluator<'_> {
    /// Writes the rows of column values of `samples` into `values` (resized to them), each
    /// completed by `chain` if one is given.
    fn evaluate(&self, samples: &[f64], values: &mut Vec<f64>, chain: Option<&mut SignalChain>) {
        let w = self.columns.0.len().max(1);
        values.resize(samples.len() / self.layout.width() * w, 0.0);
        let mut chain = chain.filter(|c| !c.is_empty());
        // One pass: each sample is unpacked once for its columns and the chain.
        self.each_row(samples, values, |s, row| {
            self.columns
                .row(self.assembly, s, &mut RowCells { row, at: 0 });
            if let Some(chain) = chain.as_mut() {
                chain.apply(self.assembly, s, row);
            }
        });
    }

    /// Completes the rows `values` of `samples` with `chain`, in sample order.
    fn complete(&self, chain: &mut SignalChain, samples: &[f64], values: &mut [f64]) {
        if !chain.is_empty() {
            self.each_row(samples, values, |s, row| chain.apply(self.assembly, s, row));
        }
    }

    /// Calls `f` with each sample of `samples` and its row of `values`.
    fn each_row(
        &self,
        samples: &[f64],
        values: &mut [f64],
        mut f: impl FnMut(&SampleRef<'_>, &mut [f64]),
    ) {
        let w = self.columns.0.len().max(1);
        let mut meshes = [MeshState::default(); MAX_MESHES];
        let raw = samples.chunks_exact(self.layout.width());
        for (raw, row) in raw.zip(values.chunks_exact_mut(w)) {
            f(&self.layout.sample(raw, &mut meshes), row);
        }
    }
}

/// Appends the rows `values` (a row per `ints.len()` values; `ints` tells the integer columns)
/// as CSV text.
fn csv_rows(cells: &mut CsvCells, values: &[f64], ints: &[bool]) {
    for row in values.chunks(ints.len().max(1)) {
        for (v, &int) in row.iter().zip(ints) {
            if int {
                cells.int(*v as i64);
            } else {
                cells.num(*v);
            }
        }
        cells.end_row();
    }
}

fn flush_if_full(w: &mut impl Write, buf: &mut Vec<u8>) -> io::Result<()> {
    if buf.len() >= WRITE_CHUNK {
        w.write_all(buf)?;
        buf.clear();
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::case::Case;
    use crate::output::summary::Signals;
    use crate::output::timeseries::write_csv;
    use crate::simulation::Simulation;

    #[test]
    fn a_raw_row_gives_back_the_sample_to_the_bit() {
        let state = [1.5e-6, -2.0e-7, f64::MIN_POSITIVE, -0.0, 3.0e2];
        let mesh = |k: f64, contact| MeshState {
            dte: 1e-6 * k,
            dte_rate: -0.1 * k,
            stiffness: 2.5e8 + k,
            damping: 1e3 / k,
            force: -50.0 * k,
            contact,
        };
        let meshes = [
            mesh(1.0, Contact::Drive),
            mesh(3.0, Contact::Back),
            mesh(7.0, Contact::Separated),
        ];
        let s = SampleRef {
            t: 0.020_000_000_000_000_018,
            state: &state,
            meshes: &meshes,
            mesh: &meshes[1],
            contact: Contact::Back,
            grid_mesh: 1,
        };
        let layout = RawLayout {
            n_states: 5,
            n_meshes: 3,
        };
        let mut row = vec![f64::NAN; layout.width()];
        RawLayout::put(&s, &mut row);
        let mut unpacked = [MeshState::default(); MAX_MESHES];
        let back = layout.sample(&row, &mut unpacked);
        assert_eq!(back.t.to_bits(), s.t.to_bits());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(back.state), bits(&state));
        assert_eq!(back.meshes, &meshes);
        assert_eq!((back.grid_mesh, back.contact), (1, Contact::Back));
        assert_eq!(back.mesh, &meshes[1]);
    }

    /// Streams a run of `sim` with `columns` into `path`, the integrating thread evaluating the
    /// columns from `lag` blocks with the writer on; returns the record, the file's bytes and
    /// the kept columns (those of `keep`).
    fn stream(
        sim: &Simulation,
        columns: &Columns,
        chain: SignalChain,
        keep: Vec<usize>,
        lag: usize,
        path: &std::path::Path,
    ) -> (Recorder, Vec<u8>, Vec<Vec<f64>>) {
        let count = sim.grid(0.0).count;
        let (tx, rx) = channels();
        let (kept_tx, kept_rx) = std::sync::mpsc::sync_channel(1);
        let rx = rx.keeping(keep, count, kept_tx).with_signals(chain);
        let mut sink = StreamRecorder::new(&sim.assembly, columns, count, tx).with_lag(lag);
        let file = AtomicFile::create(path).unwrap();
        let written = std::thread::scope(|s| {
            let writer =
                s.spawn(|| write_stream(file, Format::Csv, columns, &sim.assembly, count, rx));
            sim.run(&mut sink).unwrap();
            assert_eq!(sink.close(), count);
            writer.join().unwrap()
        });
        written.unwrap().commit().unwrap();
        let kept = kept_rx.recv().unwrap();
        (sink.record, std::fs::read(path).unwrap(), kept)
    }

    #[test]
    fn the_streamed_file_equals_the_recorded_one_and_so_does_the_record() {
        // 0.02 s: 2300 samples, 9 blocks.
        let mut case = Case::paper();
        case.simulation.duration = 0.02;
        let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
        let mut rec = Recorder::default();
        sim.run(&mut rec).unwrap();
        let columns = Columns::pair();
        let mut expected = Vec::new();
        write_csv(&mut expected, &rec, &sim.assembly, &columns).unwrap();
        let keep: Vec<usize> = Signals::PAIR_COLUMNS
            .iter()
            .map(|n| columns.0.iter().position(|c| c.name == *n).unwrap())
            .collect();
        let dir = tempfile::tempdir().unwrap();
        // The columns evaluated by the writer, by the integrating thread, and shared.
        for lag in [usize::MAX, 0, 1, LAG] {
            let path = dir.path().join("timeseries.csv");
            let chain = SignalChain::default();
            let (record, text, kept) = stream(&sim, &columns, chain, keep.clone(), lag, &path);
            assert!(text == expected, "lag {lag}: the file differs");
            assert_eq!(record.events, rec.events);
            assert_eq!(record.dte(), rec.dte());
            // The kept columns are the summary's signals, to the bit.
            let kept = Signals::from_pair_columns(kept);
            assert_eq!(kept, Signals::of(&sim, &rec, true), "lag {lag}");
        }
    }

    #[test]
    fn the_signal_chain_completes_the_same_rows_whoever_evaluates_the_columns() {
        let mut file = crate::case::CaseFile::paper();
        for set in [
            "simulation.duration=0.02",
            "simulation.housing_frequencies=[3000]",
            "simulation.housing_damping_ratios=[0.05]",
            "simulation.housing_gains=[0.2]",
            "simulation.noise_rms=0.5",
            "simulation.noise_seed=11",
        ] {
            file.set(set).unwrap();
        }
        let case = file.resolve().unwrap();
        let sim = case.simulation().unwrap();
        let columns = Columns::for_case(&case, &sim.assembly);
        let housing = columns.0.len() - 1;
        assert_eq!(
            columns.0[housing].quantity,
            super::super::timeseries::Quantity::Housing
        );
        let dir = tempfile::tempdir().unwrap();
        let texts: Vec<Vec<u8>> = [usize::MAX, 0, 1, LAG]
            .into_iter()
            .map(|lag| {
                let path = dir.path().join(format!("lag{lag}.csv"));
                let chain = SignalChain::of(&sim, &columns);
                stream(&sim, &columns, chain, vec![housing], lag, &path).1
            })
            .collect();
        for t in &texts[1..] {
            assert!(*t == texts[0], "the files differ");
        }
        // The chain did complete them: the housing column is not empty, and the noise made
        // the accelerations differ from the same run without it.
        let text = String::from_utf8(texts[0].clone()).unwrap();
        let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
        assert_ne!(last[housing].parse::<f64>().unwrap(), 0.0);
        let quiet = dir.path().join("quiet.csv");
        let plain = stream(&sim, &columns, SignalChain::default(), vec![], LAG, &quiet).1;
        assert!(plain != texts[0]);
    }
}
