//! Writing results: the core's atomic files, CSV and JSON tables, and the figures of
//! [`geardyn_plot`] (`plot`: the figure library, `speed_plots`: runs whose speed changes).

pub use geardyn_core::output::*;
pub use geardyn_plot::figure as plot;
pub use geardyn_plot::speed as speed_plots;
