//! Writing results: atomic files, CSV and JSON tables, plots.

pub mod atomic;
pub mod dir;
pub mod float;
pub mod plot;
pub mod speed_plots;
mod shortest;
pub mod stream;
pub mod summary;
pub mod timeseries;

pub use atomic::{record_written, write_atomic, write_bytes_atomic, write_uncommitted, AtomicFile};
pub use dir::OutputDir;
