//! Writing the time series while the run integrates, on a second thread.
//!
//! [`StreamRecorder`] is the run's [`SampleSink`]: it stores each sample straight into its
//! place in one vector allocated for the whole window (so the record is complete at the end,
//! for the analysis and the plots, without a copy), and each time a block of [`BLOCK`] samples
//! is full it hands that block — a shared borrow of the filled part, not a copy — through a
//! bounded channel to [`write_stream`], which formats the rows into the output file while the
//! integration goes on. The vector is split into disjoint blocks up front (`chunks_mut`), so the
//! integrating thread writes only blocks the writer has not been given, and the writer reads only
//! blocks that are finished: plain safe Rust, no locking.
//!
//! The file is an [`AtomicFile`]: it appears under its name only when the caller commits it,
//! after the run has succeeded.

use super::timeseries::{write_npy_header, Columns, CsvCells, NpyCells};
use super::AtomicFile;
use crate::dynamics::{MeshState, State};
use crate::mesh::Contact;
use crate::simulation::{ContactEvent, Sample, SampleSink};
use std::io::{self, Write};
use std::sync::mpsc::{Receiver, SyncSender};

/// Samples per block handed to the writer.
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

/// A placeholder sample for the slots not yet written.
const EMPTY: Sample = Sample {
    t: 0.0,
    state: [0.0; 12],
    mesh: MeshState {
        dte: 0.0,
        dte_rate: 0.0,
        stiffness: 0.0,
        damping: 0.0,
        force: 0.0,
    },
    contact: Contact::Drive,
};

/// A vector of `count` placeholder samples for [`StreamRecorder::new`] to fill.
pub fn sample_slots(count: usize) -> Vec<Sample> {
    vec![EMPTY; count]
}

/// The run's sink: records every sample in place and sends full blocks to the writer.
pub struct StreamRecorder<'a> {
    blocks: std::slice::ChunksMut<'a, Sample>,
    current: &'a mut [Sample],
    filled: usize,
    delivered: usize,
    tx: Option<SyncSender<&'a [Sample]>>,
    /// Located contact changes.
    pub events: Vec<ContactEvent>,
}

impl<'a> StreamRecorder<'a> {
    /// Fills `slots` (one per output sample) and sends each full block on `tx`.
    pub fn new(slots: &'a mut [Sample], tx: SyncSender<&'a [Sample]>) -> Self {
        let mut blocks = slots.chunks_mut(BLOCK);
        let current = blocks.next().unwrap_or_default();
        Self {
            blocks,
            current,
            filled: 0,
            delivered: 0,
            tx: Some(tx),
            events: Vec::new(),
        }
    }

    fn send_current(&mut self) {
        let block: &'a mut [Sample] = std::mem::take(&mut self.current);
        let (done, _) = block.split_at_mut(self.filled);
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
    fn sample(&mut self, _index: usize, t: f64, state: &State, mesh: &MeshState, contact: Contact) {
        let Some(slot) = self.current.get_mut(self.filled) else {
            return; // more samples than the grid has: cannot happen
        };
        *slot = Sample {
            t,
            state: *state,
            mesh: *mesh,
            contact,
        };
        self.filled += 1;
        self.delivered += 1;
        if self.filled == self.current.len() {
            self.send_current();
        }
    }

    fn contact_event(&mut self, t: f64, dte: f64, before: Contact, after: Contact) {
        self.events.push(ContactEvent {
            t,
            dte,
            before,
            after,
        });
    }
}

/// Writes the blocks received on `rx` into `file` as `format` with `columns` (`rows` rows in
/// all, for the NPY header), then returns the file, not yet committed.
///
/// # Errors
/// Writing failed, or the number of rows received differs from `rows` (NPY only; the run
/// failed and its file is dropped anyway).
pub fn write_stream<T, C: Columns<T>>(
    file: AtomicFile,
    format: Format,
    columns: &C,
    rows: usize,
    rx: Receiver<&[T]>,
) -> io::Result<AtomicFile> {
    let mut w = file.file();
    match format {
        Format::Csv => {
            let mut cells = CsvCells::with_capacity(WRITE_CHUNK + (1 << 16));
            cells
                .buf
                .extend_from_slice(columns.names().join(",").as_bytes());
            cells.buf.push(b'\n');
            for block in rx {
                for item in block {
                    columns.row(item, &mut cells);
                    cells.end_row();
                }
                flush_if_full(&mut w, &mut cells.buf)?;
            }
            w.write_all(&cells.buf)?;
        }
        Format::Npy => {
            let mut header = Vec::new();
            write_npy_header(&mut header, rows, columns.names().len())?;
            let mut cells = NpyCells { buf: header };
            let mut received = 0;
            for block in rx {
                received += block.len();
                for item in block {
                    columns.row(item, &mut cells);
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
    use crate::output::timeseries::{write_csv, PairColumns};
    use crate::simulation::{Recorder, Simulation};

    #[test]
    fn the_streamed_file_equals_the_recorded_one_and_so_does_the_record() {
        let mut case = Case::paper();
        case.simulation.duration = 0.004;
        let sim = Simulation::new(&case.pair, &case.simulation);
        let mut rec = Recorder::default();
        sim.run(&mut rec).unwrap();
        let columns = PairColumns {
            equations: &sim.equations,
        };
        let mut expected = Vec::new();
        write_csv(&mut expected, &columns, &rec.samples).unwrap();

        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("timeseries.csv");
        let count = sim.grid(0.0).count;
        let mut slots = sample_slots(count);
        let (tx, rx) = std::sync::mpsc::sync_channel(QUEUE);
        let mut sink = StreamRecorder::new(&mut slots, tx);
        let file = AtomicFile::create(&path).unwrap();
        let written = std::thread::scope(|s| {
            let writer = s.spawn(|| write_stream(file, Format::Csv, &columns, count, rx));
            sim.run(&mut sink).unwrap();
            assert_eq!(sink.close(), count);
            writer.join().unwrap()
        });
        written.unwrap().commit().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), expected);
        assert_eq!(sink.events, rec.events);
        drop(sink);
        assert_eq!(slots, rec.samples);
    }
}
