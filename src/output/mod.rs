//! Writing results: atomic files, CSV and JSON tables, plots.

pub mod atomic;
pub mod dir;
pub mod float;
pub mod plot;
mod shortest;
pub mod speed_plots;
pub mod stream;
pub mod summary;
pub mod timeseries;

pub use atomic::{record_written, write_atomic, write_bytes_atomic, write_uncommitted, AtomicFile};
pub use dir::OutputDir;
