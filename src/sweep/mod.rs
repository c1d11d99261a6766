//! Parameter sweeps: the core's engine ([`geardyn_core::sweep`], re-exported here) and the
//! figures drawn from its tables.

pub use geardyn_core::sweep::*;

mod run_plots;
mod table_plots;

pub use run_plots::write_run_plots;
pub use table_plots::plots;
