//! `run`, `modes`, `stiffness` and `paper`: one call of the engine each, with the GIL released
//! while it works.

use crate::case::{case_err, resolve, Case};
use crate::convert::csv_columns;
use crate::SimulationError;
use geardyn_core::analysis::modes::modes_json;
use geardyn_core::analysis::ste::{mesh_names, CaseSte};
use geardyn_core::case::{CaseFile, CaseFormat};
use geardyn_core::mesh::cycle::{energy_tvms, model_csv, stiffness_csv};
use geardyn_core::output::run_indicators::indicators_json;
use geardyn_core::output::signal::record_columns;
use geardyn_core::output::summary::{RunSummary, Signals, Solver};
use geardyn_core::output::timeseries::Columns;
use geardyn_core::simulation::{Recorder, Simulation};
use geardyn_core::sweep::single::{
    analyse_run, spectrum_row, write_poincare_csv, SPECTRUM_COLUMNS,
};
use geardyn_core::sweep::steady::{PeriodTest, Section};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

/// Parses `section=` (mesh, pinion or gear).
pub fn section(name: &str) -> PyResult<Section> {
    Section::ALL
        .into_iter()
        .find(|s| s.name() == name)
        .ok_or_else(|| {
            case_err(format!(
                "section={name:?}: the Poincaré section must be \"mesh\", \"pinion\" or \"gear\""
            ))
        })
}

/// The period test of `section`, `period_tol` and `max_period`, checked as the CLI checks them.
pub fn period_test(
    section_name: &str,
    period_tol: f64,
    max_period: Option<usize>,
) -> PyResult<PeriodTest> {
    if !(period_tol.is_finite() && period_tol >= 0.0) {
        return Err(case_err(format!(
            "period_tol={period_tol}: a finite number ≥ 0"
        )));
    }
    if max_period == Some(0) {
        return Err(case_err("max_period=0: at least 1"));
    }
    Ok(PeriodTest {
        section: section(section_name)?,
        max_period,
        rel_tol: period_tol,
    })
}

/// What one run hands to Python: the columns of `timeseries.csv` and the texts of
/// `summary.json`, `spectrum.csv` and `poincare.csv`, exactly as `geardyn run` writes them.
struct Recorded {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    summary: String,
    /// `spectrum.csv`'s columns.
    spectrum: Vec<Vec<f64>>,
    poincare: String,
    /// `indicators.json`'s text, when the case asks for it.
    indicators: Option<String>,
}

fn simulate(
    file: &CaseFile,
    resolved: geardyn_core::case::Resolved,
    sim: Simulation,
    test: PeriodTest,
) -> Result<Recorded, String> {
    let case = resolved.case;
    let columns = Columns::for_case(&case, &sim.assembly);
    let mut rec = Recorder::with_capacity(sim.grid(0.0).count);
    let started = Instant::now();
    let end = sim.run(&mut rec).map_err(|e| e.to_string())?;
    let wall = started.elapsed().as_secs_f64();
    let analysis =
        analyse_run(&sim, &rec, test).map_err(|e| format!("cannot analyse the run: {e}"))?;
    let signals = Signals::of(&sim, &rec, case.pair.is_some());
    let solver = Solver::of(&sim, &end, wall);
    let summary = RunSummary::new(
        &case,
        file.source(),
        &resolved.table,
        &sim,
        &rec,
        &signals,
        solver,
    )
    .map_err(|e| format!("cannot analyse the run: {e}"))?
    .with_steady_state(analysis.summary.clone());
    let rows: Vec<[f64; 5]> = (analysis.spectrum.frequency.iter())
        .zip(&analysis.spectrum.amplitude)
        .map(|(f, amp)| spectrum_row(analysis.order_frequencies(), *f, *amp))
        .collect();
    let spectrum = (0..SPECTRUM_COLUMNS.len())
        .map(|j| rows.iter().map(|r| r[j]).collect())
        .collect();
    let mut poincare = Vec::new();
    write_poincare_csv(&mut poincare, &analysis).map_err(|e| e.to_string())?;
    let data = record_columns(&sim, &rec, &columns);
    let indicators = indicators_json(&sim, &rec, &columns)?;
    Ok(Recorded {
        names: columns.0.iter().map(|c| c.name.clone()).collect(),
        columns: data,
        summary: serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?,
        spectrum,
        poincare: String::from_utf8(poincare).expect("ASCII"),
        indicators,
    })
}

/// Runs a case: returns `{columns, summary_json, spectrum, poincare, engine_seconds}`, the
/// columns as float64 arrays handed over without a copy; `engine_seconds` is the time spent in
/// the engine (integration, analysis, summary, columns) with the GIL released.
#[pyfunction]
#[pyo3(signature = (case, section = "mesh", period_tol = 1e-3, max_period = None, overrides = None))]
pub fn run<'py>(
    py: Python<'py>,
    case: &Case,
    section: &str,
    period_tol: f64,
    max_period: Option<usize>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let test = period_test(section, period_tol, max_period)?;
    let file = case.with_overrides(overrides)?;
    let resolved = resolve(py, &file)?;
    let started = Instant::now();
    // A case that cannot run (a planetary set without a motor) is bad input, as on the CLI.
    let sim = resolved.case.simulation().map_err(case_err)?;
    let rec = py
        .detach(|| simulate(&file, resolved, sim, test))
        .map_err(SimulationError::new_err)?;
    let engine = started.elapsed().as_secs_f64();
    let out = PyDict::new(py);
    let columns = PyDict::new(py);
    for (name, v) in rec.names.iter().zip(rec.columns) {
        columns.set_item(name, PyArray1::from_vec(py, v))?;
    }
    out.set_item("columns", columns)?;
    out.set_item("summary_json", rec.summary)?;
    let spectrum = PyDict::new(py);
    for (name, v) in SPECTRUM_COLUMNS.iter().zip(rec.spectrum) {
        spectrum.set_item(name, PyArray1::from_vec(py, v))?;
    }
    out.set_item("spectrum", spectrum)?;
    out.set_item("poincare", csv_columns(py, &rec.poincare)?)?;
    out.set_item("indicators_json", rec.indicators)?;
    out.set_item("engine_seconds", engine)?;
    Ok(out)
}

/// `geardyn modes --json` of a case, as JSON text.
#[pyfunction]
pub fn modes(py: Python<'_>, case: &Case) -> PyResult<String> {
    let resolved = resolve(py, &case.file)?;
    let c = resolved.case;
    py.detach(|| {
        let a = c.assembly().map_err(|e| e.to_string())?;
        let modes = a.natural_modes();
        serde_json::to_string(&modes_json(&c, &a, &modes)).map_err(|e| e.to_string())
    })
    .map_err(case_err)
}

/// `geardyn stiffness`'s `stiffness.csv` of a pair-format case over `samples` intervals of the
/// mesh cycle, as `{column: array}`.
#[pyfunction]
#[pyo3(signature = (case, samples = 720, mesh = None))]
pub fn stiffness<'py>(
    py: Python<'py>,
    case: &Case,
    samples: usize,
    mesh: Option<String>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(2..=1_000_000).contains(&samples) {
        return Err(case_err(format!(
            "samples={samples}: the number of intervals of the mesh cycle must be 2 … 1000000"
        )));
    }
    let c = resolve(py, &case.file)?.case;
    let csv = match (&c.pair, mesh) {
        (Some(_), None) => py
            .detach(|| energy_tvms(&c, samples).map(|t| stiffness_csv(&c, t.as_ref(), samples)))
            .map_err(SimulationError::new_err)?,
        (Some(_), Some(m)) => {
            return Err(case_err(format!(
                "mesh={m:?}: case {:?} is a pair ([mesh]); mesh= names a mesh of a drivetrain-format case",
                c.name
            )))
        }
        (None, None) => {
            return Err(case_err(format!(
                "case {:?} is in the drivetrain format: name the mesh to draw with mesh=, one of: {}",
                c.name,
                c.drivetrain.mesh_list()
            )))
        }
        (None, Some(m)) => {
            let k = c
                .drivetrain
                .mesh_named(&m)
                .map_err(|why| case_err(format!("mesh={m:?}: case {:?}: {why}", c.name)))?;
            model_csv(&k.stiffness, None, samples)
        }
    };
    csv_columns(py, &csv)
}

/// One mesh's STE as `{mesh_position, pinion_angle_deg, ste, pairs_in_contact, mesh_order,
/// pinion_order, amplitude}` arrays (the columns of `ste.csv` and `ste_spectrum.csv`) and
/// `summary_json` (`ste.json`).
fn ste_dict(py: Python<'_>, c: CaseSte) -> PyResult<Bound<'_, PyDict>> {
    let spectrum = c.ste.spectrum();
    let z1 = c.teeth[0] as f64;
    let out = PyDict::new(py);
    out.set_item(
        "pinion_angle_deg",
        PyArray1::from_vec(py, c.pinion_angle_deg()),
    )?;
    out.set_item("summary_json", c.summary_json())?;
    let pairs: Vec<u8> = c.ste.pairs_in_contact;
    out.set_item("pairs_in_contact", PyArray1::from_vec(py, pairs))?;
    out.set_item("mesh_position", PyArray1::from_vec(py, c.ste.mesh_position))?;
    out.set_item("ste", PyArray1::from_vec(py, c.ste.ste))?;
    let orders: Vec<f64> = spectrum.frequency.iter().map(|f| f * z1).collect();
    out.set_item("mesh_order", PyArray1::from_vec(py, spectrum.frequency))?;
    out.set_item("pinion_order", PyArray1::from_vec(py, orders))?;
    out.set_item("amplitude", PyArray1::from_vec(py, spectrum.amplitude))?;
    Ok(out)
}

/// Checks `mesh=` as `geardyn ste --mesh` does: a mesh name of a drivetrain-format case.
fn check_mesh(file: &CaseFile, name: &str) -> PyResult<()> {
    if file.format() == CaseFormat::Pair {
        return Err(case_err(format!(
            "mesh={name:?}: only for a drivetrain-format case ([meshes.NAME]); a pair-format \
             case has one mesh: mesh=None"
        )));
    }
    let names = mesh_names(file).map_err(case_err)?;
    if !names.iter().any(|n| n == name) {
        return Err(case_err(format!(
            "mesh={name:?}: not a mesh of the case; its meshes: {}",
            names.join(", ")
        )));
    }
    Ok(())
}

/// `geardyn ste` of an energy case with `set` overrides, `samples` points per mesh cycle: for
/// a pair-format case one [`ste_dict`]; for a drivetrain-format case `{NAME: ste_dict}` for
/// each external mesh with `model = "energy"`, or for `mesh` alone. A bad key, a mesh without
/// tooth pairs or without a static drive-flank load raise `CaseError` (the CLI's exit 2).
#[pyfunction]
#[pyo3(signature = (case, samples = 64, set = None, mesh = None))]
pub fn ste<'py>(
    py: Python<'py>,
    case: &Case,
    samples: usize,
    set: Option<&Bound<'py, PyDict>>,
    mesh: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    if !(8..=100_000).contains(&samples) {
        return Err(case_err(format!(
            "samples={samples}: the samples per mesh cycle must be 8 … 100000"
        )));
    }
    let file = case.with_overrides(set)?;
    resolve(py, &file)?;
    if let Some(name) = mesh {
        check_mesh(&file, name)?;
    }
    let all = py
        .detach(|| CaseSte::per_mesh(&file, samples, "geardyn.ste", mesh))
        .map_err(case_err)?;
    if file.format() == CaseFormat::Pair {
        let one = all
            .into_iter()
            .next()
            .expect("a pair-format case has one mesh");
        return ste_dict(py, one);
    }
    let out = PyDict::new(py);
    for c in all {
        out.set_item(c.mesh.clone(), ste_dict(py, c)?)?;
    }
    Ok(out)
}

/// The paper study of a base case (`None`: the built-in paper case) with overrides; writes its
/// figures, CSV files and report into `out` when given. Returns the study's numbers as JSON.
#[pyfunction]
#[pyo3(signature = (out = None, case = None))]
pub fn paper(
    py: Python<'_>,
    out: Option<std::path::PathBuf>,
    case: Option<&Case>,
) -> PyResult<String> {
    let base = case.map_or_else(CaseFile::paper, |c| c.file.clone());
    base.resolve()
        .map_err(case_err)?
        .pair_for("geardyn.paper")
        .map_err(case_err)?;
    if let Some(dir) = &out {
        if dir.exists() && !dir.is_dir() {
            return Err(case_err(format!(
                "out={}: exists and is not a folder",
                dir.display()
            )));
        }
    }
    py.detach(|| {
        let config = geardyn_study::paper::StudyConfig::paper(base);
        let result = geardyn_study::paper::run_study(&config, &|| {}).map_err(|e| e.to_string())?;
        if let Some(dir) = &out {
            std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
            geardyn_study::report::write_figures_and_data(&result, dir, &|| {})
                .map_err(|e| e.to_string())?;
            geardyn_study::report::write_report(&result, dir, None).map_err(|e| e.to_string())?;
        }
        serde_json::to_string(&result).map_err(|e| e.to_string())
    })
    .map_err(SimulationError::new_err)
}

/// The condition indicators of one record (`geardyn_core::analysis::indicators`) as JSON.
#[pyfunction]
#[pyo3(signature = (signal, sample_rate, shaft_speed, teeth, band, sidebands = 1))]
pub fn condition_indicators(
    py: Python<'_>,
    signal: Vec<f64>,
    sample_rate: f64,
    shaft_speed: f64,
    teeth: usize,
    band: (f64, f64),
    sidebands: usize,
) -> PyResult<String> {
    use geardyn_core::analysis::indicators::{ConditionIndicators, IndicatorSetup};
    let setup = IndicatorSetup {
        sample_rate,
        shaft_speed,
        teeth,
        sidebands,
        band,
    };
    let ci = py
        .detach(|| ConditionIndicators::compute(&signal, &setup))
        .map_err(case_err)?;
    serde_json::to_string(&ci).map_err(case_err)
}
