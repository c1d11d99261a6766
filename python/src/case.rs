//! `geardyn.Case`: a case file with its overrides, dict-like over dotted keys, and
//! `geardyn.load_case`.

use crate::convert::{dict_to_table, flatten, from_py, table_to_py, to_py};
use crate::CaseError;
use geardyn_core::case::{CaseFile, CaseFormat, Resolved};
use pyo3::exceptions::PyKeyError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::path::Path;

/// A case: the TOML of a case file (pair or drivetrain format) with the overrides set on it.
///
/// Dict-like over dotted keys: `case["pinion.teeth"]` is the value the file (or an override)
/// sets, else the value the case resolves to (its default); `case["load.input_speed_rpm"] = 3000`
/// sets and validates a key (raising `CaseError` with the key, the value and what is allowed);
/// `keys()`, `items()`, `len()`, `in` see the keys the file sets. `resolved()` gives every key
/// with its value, defaults included.
#[pyclass(module = "geardyn", name = "Case", from_py_object)]
#[derive(Clone)]
pub struct Case {
    pub file: CaseFile,
}

/// A core case error as `geardyn.CaseError` with the CLI's message.
pub fn case_err(e: impl std::fmt::Display) -> PyErr {
    CaseError::new_err(e.to_string())
}

impl Case {
    /// The file with `overrides` (dotted keys, `__` also accepted for a dot) set on a copy.
    pub fn with_overrides(&self, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<CaseFile> {
        let mut file = self.file.clone();
        if let Some(d) = overrides {
            for (k, v) in d.iter() {
                let key = k.extract::<String>()?.replace("__", ".");
                file.set_value(&key, from_py(&v)?).map_err(case_err)?;
            }
        }
        Ok(file)
    }
}

/// Resolves `file`, issuing its warnings as Python `UserWarning`s.
pub fn resolve(py: Python<'_>, file: &CaseFile) -> PyResult<Resolved> {
    let resolved = file.resolve_all().map_err(case_err)?;
    if !resolved.warnings.is_empty() {
        let warnings = py.import("warnings")?;
        for w in &resolved.warnings {
            warnings.call_method1("warn", (w.to_string(),))?;
        }
    }
    Ok(resolved)
}

fn lookup<'t>(t: &'t toml::Table, key: &str) -> Option<&'t toml::Value> {
    let mut parts = key.split('.');
    let mut v = t.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

fn set_keys(file: &CaseFile) -> Vec<(String, toml::Value)> {
    let mut out = Vec::new();
    flatten("", file.table(), &mut out);
    out
}

#[pymethods]
impl Case {
    /// Builds a case from a dict: nested (`{"pinion": {"teeth": 23}}`) or with dotted keys
    /// (`{"pinion.teeth": 23}`), in either format; missing keys take their defaults.
    #[staticmethod]
    fn from_dict(d: &Bound<'_, PyDict>) -> PyResult<Case> {
        let text = toml::to_string(&dict_to_table(d)?).map_err(case_err)?;
        let file = CaseFile::parse(&text, "<dict>").map_err(case_err)?;
        file.resolve().map_err(case_err)?;
        Ok(Case { file })
    }

    /// Where the case came from (a path, `<string>` or `<dict>`).
    #[getter]
    fn source(&self) -> String {
        self.file.source().to_string()
    }

    /// `"pair"` (the pair format) or `"drivetrain"` (elements).
    #[getter]
    fn format(&self) -> &'static str {
        match self.file.format() {
            CaseFormat::Pair => "pair",
            CaseFormat::Drivetrain => "drivetrain",
        }
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        if let Some(v) = lookup(self.file.table(), key) {
            return to_py(py, v);
        }
        let resolved = self.file.resolved_table().map_err(case_err)?;
        match lookup(&resolved, key) {
            Some(v) => to_py(py, v),
            None => Err(PyKeyError::new_err(format!(
                "{key}: not a key of this case (case.resolved() lists every key)"
            ))),
        }
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let mut file = self.file.clone();
        file.set_value(key, from_py(value)?).map_err(case_err)?;
        file.resolve().map_err(case_err)?;
        self.file = file;
        Ok(())
    }

    fn __contains__(&self, key: &str) -> bool {
        lookup(self.file.table(), key).is_some()
    }

    fn __len__(&self) -> usize {
        set_keys(&self.file).len()
    }

    fn __iter__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        PyList::new(py, self.keys())?
            .into_any()
            .try_iter()
            .map(Bound::into_any)
    }

    /// The dotted keys the file and its overrides set, in file order.
    fn keys(&self) -> Vec<String> {
        set_keys(&self.file).into_iter().map(|(k, _)| k).collect()
    }

    /// `(key, value)` pairs of the keys the file and its overrides set.
    fn items<'py>(&self, py: Python<'py>) -> PyResult<Vec<(String, Bound<'py, PyAny>)>> {
        set_keys(&self.file)
            .into_iter()
            .map(|(k, v)| Ok((k, to_py(py, &v)?)))
            .collect()
    }

    /// Every key of the resolved case with its value (defaults included), as a flat dict of
    /// dotted keys; SI units as in the case-file reference.
    fn resolved<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let table = self.file.resolved_table().map_err(case_err)?;
        let mut all = Vec::new();
        flatten("", &table, &mut all);
        let d = PyDict::new(py);
        for (k, v) in all {
            d.set_item(k, to_py(py, &v)?)?;
        }
        Ok(d)
    }

    /// The case as a nested dict (what the file and overrides set).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        table_to_py(py, self.file.table())
    }

    /// The case as TOML text (a case file `geardyn run` reads).
    fn to_toml(&self) -> PyResult<String> {
        toml::to_string(self.file.table()).map_err(case_err)
    }

    /// A copy with `overrides` set (dotted keys; `__` also stands for a dot).
    #[pyo3(signature = (**overrides))]
    fn with_values(&self, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Case> {
        let file = self.with_overrides(overrides)?;
        file.resolve().map_err(case_err)?;
        Ok(Case { file })
    }

    fn __copy__(&self) -> Case {
        self.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Case({:?}, format={:?}, {} keys set)",
            self.file.source(),
            self.format(),
            self.__len__()
        )
    }
}

/// Reads a case from a path or from TOML text, with optional overrides.
#[pyfunction]
#[pyo3(signature = (source, set = None))]
pub fn load_case(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<Case> {
    let file = if let Ok(text) = source.extract::<String>() {
        let looks_like_toml = text.contains('\n') || text.contains('=') || text.contains('[');
        if looks_like_toml && !Path::new(&text).exists() {
            CaseFile::parse(&text, "<string>")
        } else {
            CaseFile::read(Path::new(&text))
        }
    } else {
        let path: std::path::PathBuf = source.extract()?;
        CaseFile::read(&path)
    }
    .map_err(case_err)?;
    let case = Case { file };
    let file = case.with_overrides(set)?;
    resolve(py, &file)?;
    Ok(Case { file })
}
