//! TOML values ↔ Python objects, and CSV tables → NumPy columns.

use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use toml::Value;

/// A TOML value as the Python object a user expects (tables as dicts, arrays as lists).
pub fn to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        Value::Float(x) => PyFloat::new(py, *x).into_any(),
        Value::Boolean(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Datetime(d) => PyString::new(py, &d.to_string()).into_any(),
        Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        Value::Table(t) => table_to_py(py, t)?.into_any(),
    })
}

/// A TOML table as a nested dict.
pub fn table_to_py<'py>(py: Python<'py>, t: &toml::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in t {
        d.set_item(k, to_py(py, v)?)?;
    }
    Ok(d)
}

/// A Python object as a TOML value: bool, int, float (NumPy scalars too), str, list/tuple/array,
/// dict.
pub fn from_py(o: &Bound<'_, PyAny>) -> PyResult<Value> {
    if o.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(o.extract()?));
    }
    if o.is_instance_of::<PyInt>() {
        return Ok(Value::Integer(o.extract()?));
    }
    if o.is_instance_of::<PyString>() {
        return Ok(Value::String(o.extract()?));
    }
    if let Ok(d) = o.cast::<PyDict>() {
        return Ok(Value::Table(dict_to_table(d)?));
    }
    if o.is_instance_of::<PyList>() || o.is_instance_of::<PyTuple>() || o.hasattr("tolist")? {
        if let Ok(items) = o.try_iter() {
            let v = items.map(|x| from_py(&x?)).collect::<PyResult<Vec<_>>>()?;
            return Ok(Value::Array(v));
        }
    }
    if let Ok(x) = o.extract::<f64>() {
        return Ok(Value::Float(x));
    }
    Err(PyTypeError::new_err(format!(
        "cannot use {} ({}) as a case value: give a bool, int, float, str, list or dict",
        o.repr()?,
        o.get_type().name()?
    )))
}

/// A dict as a TOML table; keys with dots (`"pinion.teeth"`) make nested tables.
pub fn dict_to_table(d: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut t = toml::Table::new();
    for (k, v) in d.iter() {
        let key: String = k.extract()?;
        let value = from_py(&v)?;
        insert_dotted(&mut t, &key, value);
    }
    Ok(t)
}

fn insert_dotted(t: &mut toml::Table, key: &str, value: Value) {
    match key.split_once('.') {
        None => {
            t.insert(key.to_string(), value);
        }
        Some((head, rest)) => {
            let entry = t
                .entry(head.to_string())
                .or_insert_with(|| Value::Table(toml::Table::new()));
            if !entry.is_table() {
                *entry = Value::Table(toml::Table::new());
            }
            insert_dotted(entry.as_table_mut().expect("a table"), rest, value);
        }
    }
}

/// Every leaf of a nested table under its dotted key (`pinion.teeth`), in file order.
pub fn flatten(prefix: &str, t: &toml::Table, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(inner) => flatten(&key, inner, out),
            _ => out.push((key, v.clone())),
        }
    }
}

/// A CSV table written by geardyn as `{column: array}`: columns whose every non-empty cell is a
/// number become float64 arrays (NaN where empty; the shortest round-trip digits parse back to
/// the same bits), the others lists of str.
pub fn csv_columns<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyDict>> {
    let table = geardyn_core::sweep::parse_table(text);
    let d = PyDict::new(py);
    for (j, name) in table.header.iter().enumerate() {
        let cells: Vec<&str> = table
            .rows
            .iter()
            .map(|r| r.get(j).map_or("", String::as_str))
            .collect();
        let numbers: Option<Vec<f64>> = cells
            .iter()
            .map(|c| {
                if c.is_empty() {
                    Some(f64::NAN)
                } else {
                    c.parse().ok()
                }
            })
            .collect();
        match numbers {
            Some(v) => d.set_item(name, PyArray1::from_vec(py, v))?,
            None => d.set_item(name, PyList::new(py, cells)?)?,
        }
    }
    Ok(d)
}
