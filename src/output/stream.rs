//! Writing the time series while the run integrates, on a second thread.
//!
//! [`StreamRecorder`] is the run's [`SampleSink`]: it keeps the whole record for the analysis
//! and the plots (a [`Recorder`]), and it evaluates each sample's columns straight into its row of
//! one vector allocated for the whole window; each time a block of [`BLOCK`] rows is full it
//! hands that block — a shared borrow of the filled part, not a copy — through a bounded channel
//! to [`write_stream`], which formats the rows into the output file while the integration goes
//! on. The vector is split into disjoint blocks up front (`chunks_mut`), so the integrating
//! thread writes only blocks the writer has not been given, and the writer reads only blocks
//! that are finished: plain safe Rust, no locking.
//!
//! The file is an [`AtomicFile`]: it appears under its name only when the caller commits it,
//! after the run has succeeded.

use super::timeseries::{write_npy_header, Cells, Columns, CsvCells, NpyCells};
use super::AtomicFile;
use crate::drivetrain::Assembly;
use crate::mesh::Contact;
use crate::simulation::{Recorder, SampleRef, SampleSink};
use std::io::{self, Write};
use std::sync::mpsc::{Receiver, SyncSender};

/// Rows per block handed to the writer.
pub const BLOCK: usize = 256;

/// Blocks in flight between the integrator and the writer.
pub const QUEUE: usize = 64;

/// Bytes buffered by the writer before each write to the file.
const WRITE_CHUNK: usize = 1 << 20;

/// A file format of the time series.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// `timeseries.csv`: text, shortest round-trip numbers.
    Csv,
    /// `timeseries.npy` (float64 rows × columns) and `timeseries.columns.txt`.
    Npy,
}

impl Format {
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

/// A vector for `count` rows of `width` values, for [`StreamRecorder::new`] to fill.
pub fn row_slots(count: usize, width: usize) -> Vec<f64> {
    vec![0.0; count * width]
}

/// The run's sink: records every sample and sends full blocks of rows to the writer.
pub struct StreamRecorder<'a> {
    assembly: &'a Assembly,
    columns: &'a Columns,
    width: usize,
    blocks: std::slice::ChunksMut<'a, f64>,
    current: &'a mut [f64],
    filled: usize,
    delivered: usize,
    tx: Option<SyncSender<&'a [f64]>>,
    /// The record of the run (samples and located contact changes).
    pub record: Recorder,
}

impl<'a> StreamRecorder<'a> {
    /// Fills `slots` (rows of `columns.0.len()` values) and sends each full block on `tx`.
    pub fn new(
        assembly: &'a Assembly,
        columns: &'a Columns,
        slots: &'a mut [f64],
        tx: SyncSender<&'a [f64]>,
    ) -> Self {
        let width = columns.0.len().max(1);
        let mut blocks = slots.chunks_mut(BLOCK * width);
        let current = blocks.next().unwrap_or_default();
        Self {
            assembly,
            columns,
            width,
            blocks,
            current,
            filled: 0,
            delivered: 0,
            tx: Some(tx),
            record: Recorder::default(),
        }
    }

    fn send_current(&mut self) {
        let block: &'a mut [f64] = std::mem::take(&mut self.current);
        let (done, _) = block.split_at_mut(self.filled * self.width);
        self.filled = 0;
        if let Some(tx) = &self.tx {
            if !done.is_empty() && tx.send(done).is_err() {
                // The writer stopped (an I/O error it reports when joined): stop sending.
                self.tx = None;
            }
        }
        self.current = self.blocks.next().unwrap_or_default();
    }

    /// Sends the last, partial block and closes the channel. Returns the samples delivered.
    pub fn close(&mut self) -> usize {
        self.send_current();
        self.tx = None;
        self.delivered
    }
}

impl SampleSink for StreamRecorder<'_> {
    #[inline]
    fn sample(&mut self, index: usize, s: &SampleRef<'_>) {
        SampleSink::sample(&mut self.record, index, s);
        let w = self.width;
        let Some(row) = self.current.get_mut(self.filled * w..(self.filled + 1) * w) else {
            return; // more samples than the grid has: cannot happen
        };
        self.columns
            .row(self.assembly, s, &mut RowCells { row, at: 0 });
        self.filled += 1;
        self.delivered += 1;
        if self.filled * w == self.current.len() {
            self.send_current();
        }
    }

    fn contact_event(&mut self, mesh: usize, t: f64, dte: f64, before: Contact, after: Contact) {
        self.record.contact_event(mesh, t, dte, before, after);
    }
}

/// Writes the blocks received on `rx` into `file` as `format` with `columns` (`rows` rows in
/// all, for the NPY header), then returns the file, not yet committed.
///
/// # Errors
/// Writing failed, or the number of rows received differs from `rows` (NPY only; the run
/// failed and its file is dropped anyway).
pub fn write_stream(
    file: AtomicFile,
    format: Format,
    columns: &Columns,
    rows: usize,
    rx: Receiver<&[f64]>,
) -> io::Result<AtomicFile> {
    let mut w = file.file();
    let width = columns.0.len().max(1);
    match format {
        Format::Csv => {
            let ints = columns.integer_columns();
            let mut cells = CsvCells::with_capacity(WRITE_CHUNK + (1 << 16));
            cells.buf.extend_from_slice(columns.header().as_bytes());
            cells.buf.push(b'\n');
            for block in rx {
                for row in block.chunks(width) {
                    for (v, &int) in row.iter().zip(&ints) {
                        if int {
                            cells.int(*v as i64);
                        } else {
                            cells.num(*v);
                        }
                    }
                    cells.end_row();
                }
                flush_if_full(&mut w, &mut cells.buf)?;
            }
            w.write_all(&cells.buf)?;
        }
        Format::Npy => {
            let mut header = Vec::new();
            write_npy_header(&mut header, rows, columns.0.len())?;
            let mut cells = NpyCells { buf: header };
            let mut received = 0;
            for block in rx {
                received += block.len() / width;
                for v in block {
                    cells.num(*v);
                }
                flush_if_full(&mut w, &mut cells.buf)?;
            }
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
    use crate::output::timeseries::write_csv;
    use crate::simulation::Simulation;

    #[test]
    fn the_streamed_file_equals_the_recorded_one_and_so_does_the_record() {
        let mut case = Case::paper();
        case.simulation.duration = 0.004;
        let sim = Simulation::new(case.pair.as_ref().unwrap(), &case.simulation);
        let mut rec = Recorder::default();
        sim.run(&mut rec).unwrap();
        let columns = Columns::pair();
        let mut expected = Vec::new();
        write_csv(&mut expected, &rec, &sim.assembly, &columns).unwrap();

        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        let count = sim.grid(0.0).count;
        let mut slots = row_slots(count, columns.0.len());
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE);
        let mut sink = StreamRecorder::new(&sim.assembly, &columns, &mut slots, tx);
        let file = AtomicFile::create(&path).unwrap();
        let written = std::thread::scope(|s| {
            let writer = s.spawn(|| write_stream(file, Format::Csv, &columns, count, rx));
            sim.run(&mut sink).unwrap();
            assert_eq!(sink.close(), count);
            writer.join().unwrap()
        });
        written.unwrap().commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), expected);
        assert_eq!(sink.record.events, rec.events);
        assert_eq!(sink.record.dte(), rec.dte());
    }
}
