//! `sweep`: the core's sweep engine into a temporary folder, its `points.csv` and
//! `poincare.csv` read back as columns — the very tables `geardyn sweep` writes — with the GIL
//! released and Ctrl-C checked every 20 ms.

use crate::case::{case_err, resolve, Case};
use crate::convert::csv_columns;
use crate::run::period_test;
use crate::SimulationError;
use geardyn_core::case::CaseFile;
use geardyn_core::sweep::{
    is_integer_key, is_numeric_key, run as run_sweep, Axis, Direction, RunOptions, SweepSpec,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

fn directions(name: &str) -> PyResult<Vec<Direction>> {
    Ok(match name {
        "independent" => vec![Direction::Independent],
        "up" => vec![Direction::Up],
        "down" => vec![Direction::Down],
        "both" => vec![Direction::Up, Direction::Down],
        _ => {
            return Err(case_err(format!(
                "direction={name:?}: must be \"independent\", \"up\", \"down\" or \"both\""
            )))
        }
    })
}

/// An axis over `values` of `key`, checked as `geardyn sweep` checks its grid: a numeric key of
/// the case, finite values, whole values for an integer key.
fn axis(
    file: &CaseFile,
    resolved: &toml::Table,
    arg: &str,
    key: &str,
    values: Vec<f64>,
) -> PyResult<Axis> {
    let (Some(&first), Some(&last)) = (values.first(), values.last()) else {
        return Err(case_err(format!("{arg}: at least one value is needed")));
    };
    if !is_numeric_key(file, key).map_err(case_err)? {
        return Err(case_err(format!(
            "{key}: is not a numeric key of this case"
        )));
    }
    if let Some(v) = values.iter().find(|v| !v.is_finite()) {
        return Err(case_err(format!("{arg}: {v} is not a finite number")));
    }
    let integer = is_integer_key(resolved, key);
    if let Some(v) = values.iter().find(|v| integer && v.fract() != 0.0) {
        return Err(case_err(format!(
            "{key}: is an integer key, but {arg} has the value {v}, which is not a whole number"
        )));
    }
    Ok(Axis {
        key: key.to_string(),
        from: first,
        to: last,
        steps: values.len(),
        log: false,
        list: Some(values),
    })
}

/// The folder's tables as `{"points": {...}, "poincare": {...}}`.
fn tables<'py>(py: Python<'py>, dir: &std::path::Path) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for name in ["points", "poincare"] {
        let path = dir.join(format!("{name}.csv"));
        let text = std::fs::read_to_string(&path)
            .map_err(|e| SimulationError::new_err(format!("{}: {e}", path.display())))?;
        out.set_item(name, csv_columns(py, &text)?)?;
    }
    Ok(out)
}

/// Sweeps `param` over `values` (and `param2` over `values2`): see `geardyn.sweep`.
#[pyfunction]
#[pyo3(signature = (case, param, values, direction = "independent", threads = None, param2 = None,
    values2 = None, mesh_periods = None, transient_periods = None, section = "mesh",
    period_tol = 1e-3, max_period = None, overrides = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    case: &Case,
    param: &str,
    values: Vec<f64>,
    direction: &str,
    threads: Option<usize>,
    param2: Option<&str>,
    values2: Option<Vec<f64>>,
    mesh_periods: Option<u32>,
    transient_periods: Option<u32>,
    section: &str,
    period_tol: f64,
    max_period: Option<usize>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let file = case.with_overrides(overrides)?;
    let resolved = resolve(py, &file)?.table;
    let axis2 = match (param2, values2) {
        (Some(k), Some(v)) => Some(axis(&file, &resolved, "values2", k, v)?),
        (None, None) => None,
        _ => return Err(case_err("param2 and values2: give both or neither")),
    };
    if threads == Some(0) {
        return Err(case_err("threads=0: at least 1 (or None for one per core)"));
    }
    if mesh_periods == Some(0) {
        return Err(case_err("mesh_periods=0: at least 1"));
    }
    let spec = SweepSpec {
        axis: axis(&file, &resolved, "values", param, values)?,
        axis2,
        directions: directions(direction)?,
        mesh_periods,
        transient_periods,
        period_test: period_test(section, period_tol, max_period)?,
    };
    let dir = tempfile::tempdir().map_err(|e| SimulationError::new_err(e.to_string()))?;
    let cancel = Arc::new(AtomicBool::new(false));
    let options = RunOptions {
        threads,
        cancel: Some(cancel.clone()),
        ..Default::default()
    };
    let outcome = std::thread::scope(|s| {
        let worker = s.spawn(|| run_sweep(&spec, &file, dir.path(), &options, &|_| {}));
        loop {
            py.detach(|| std::thread::sleep(Duration::from_millis(20)));
            if worker.is_finished() {
                break Ok(worker.join());
            }
            if let Err(interrupt) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                let _ = py.detach(|| worker.join());
                break Err(interrupt);
            }
        }
    })?;
    let outcome = outcome
        .unwrap_or_else(|p| std::panic::resume_unwind(p))
        .map_err(|e| SimulationError::new_err(e.to_string()))?;
    if !outcome.complete {
        return Err(SimulationError::new_err(
            "the sweep stopped before its last point",
        ));
    }
    tables(py, dir.path())
}
