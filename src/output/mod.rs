//! Writing results: the core's atomic files, CSV and JSON tables, and here the figures.

pub use geardyn_core::output::*;

pub mod plot;
pub mod speed_plots;
