//! `geardyn._geardyn`: the engine ([`geardyn_core`]) for Python, wrapped by the pure-Python
//! package `geardyn` (`geardyn/__init__.py`), which adds the result classes, `to_pandas` and the
//! docstrings users read.
//!
//! Every call resolves its case with the core's own resolver, so a bad key raises
//! `geardyn.CaseError` with the command line's message; the work itself runs with the GIL
//! released (`Python::detach`), so Python threads go on and a sweep's threads run in parallel.
//! Arrays are handed over without copying: each column is a `Vec<f64>` that NumPy then owns.
// The Python functions take their keyword arguments one by one, as Python users call them.
#![allow(clippy::too_many_arguments)]

use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;

mod case;
mod convert;
mod run;
mod sweep;

create_exception!(
    geardyn,
    CaseError,
    PyValueError,
    "A case file, an override or an argument is invalid; the message names the key, the value and what is allowed (the CLI's message)."
);
create_exception!(
    geardyn,
    SimulationError,
    PyRuntimeError,
    "The integration or the analysis of a run failed (e.g. the step size fell below its minimum)."
);

/// The engine of geardyn (see the `geardyn` package for the documented API).
#[pymodule]
fn _geardyn(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("CaseError", py.get_type::<CaseError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<case::Case>()?;
    m.add_function(wrap_pyfunction!(case::load_case, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(run::modes, m)?)?;
    m.add_function(wrap_pyfunction!(run::stiffness, m)?)?;
    m.add_function(wrap_pyfunction!(run::ste, m)?)?;
    m.add_function(wrap_pyfunction!(run::paper, m)?)?;
    m.add_function(wrap_pyfunction!(run::condition_indicators, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    Ok(())
}
