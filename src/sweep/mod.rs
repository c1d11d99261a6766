//! Parameter sweeps: the core's engine ([`geardyn_core::sweep`], re-exported here) and the
//! figures drawn from a run and from a sweep's tables ([`geardyn_plot`]).

pub use geardyn_core::sweep::*;
pub use geardyn_plot::run::write_run_plots;
pub use geardyn_plot::sweep::plots;
