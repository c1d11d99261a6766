//! Case files: reading, overriding (`--set`), validating and resolving.
//!
//! Two stages, as in ripgrep's argument handling:
//!
//! 1. [`CaseFile`] holds the raw TOML table of a case file (the keys of the README's "Case files" table) and its source name.
//!    Only its structure is checked on the way in — every section and key must be known
//!    ([`schema::SECTIONS`]) — so `--set` assignments and parameter sweeps can change it freely.
//! 2. [`CaseFile::resolve`] checks every value (type, finiteness, range, consistency between
//!    keys), fills in the defaults of docs/model.md §6 and builds the resolved parameter structs of
//!    [`crate::dynamics`] inside a [`Case`]. Nothing downstream sees an unvalidated value.
//!
//! Units are SI; keys ending in `_deg` are in degrees and `_rpm` in revolutions per minute. The
//! resolved structs are in radians and rad/s. Integers are accepted wherever a real number is
//! expected; integer keys (`teeth`, `samples_per_mesh_period`, …) must be written as integers.
//!
//! [`CaseFile::resolved_table`] writes every key with the value the run uses, defaults included;
//! derived defaults (inertia ½·m·r², output torque T1·R2/R1, contact ratio, constant stiffness k̄)
//! are written as numbers, so the table re-runs the same case exactly.
//!
//! `cases/paper.toml` is the paper's Table 1 with the docs/model.md §6 defaults written out.

mod error;
mod resolve;
pub mod schema;

#[cfg(test)]
mod tests;

pub use error::CaseError;
pub use resolve::MAX_OUTPUT_SAMPLES;

use crate::dynamics::{GearPair, SimulationSettings};
use crate::mesh::EnergyInput;
use serde::Serialize;
use std::path::Path;
use toml::{Table, Value};

/// The text of `cases/paper.toml`, compiled in.
pub const PAPER_TOML: &str = include_str!("../../cases/paper.toml");

/// A case file as written (plus `--set` overrides): a raw TOML table whose sections and keys are
/// known, but whose values are not yet checked.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseFile {
    table: Table,
    source: String,
    default_name: String,
}

/// A fully validated case: the gear pair and the run settings, in SI units and radians.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Name of the case (`[case] name`, default the file stem).
    pub name: String,
    /// Physical parameters of the gear pair.
    pub pair: GearPair,
    /// Settings of the run.
    pub simulation: SimulationSettings,
    /// The tooth geometry and materials, when the stiffness comes from the potential-energy
    /// model (`mesh.model = "energy"`, or `"fourier"` fitted to it); `geardyn stiffness`
    /// rebuilds the [`crate::mesh::EnergyModel`] from it for the per-component curves.
    pub energy: Option<EnergyInput>,
}

impl Case {
    /// The paper's case (`cases/paper.toml`), resolved.
    pub fn paper() -> Case {
        CaseFile::paper()
            .resolve()
            .expect("cases/paper.toml is a valid case")
    }

    /// Number of output samples in the kept window, `round(duration·N/T_m)` (docs/model.md §7).
    pub fn output_samples(&self) -> u64 {
        let n = self.simulation.samples_per_mesh_period as f64;
        (self.simulation.duration * n / self.pair.mesh_period()).round() as u64
    }
}

impl CaseFile {
    /// Reads and parses a case file. The default case name is the file stem.
    pub fn read(path: &Path) -> Result<CaseFile, CaseError> {
        let text = std::fs::read_to_string(path).map_err(|error| CaseError::Read {
            path: path.display().to_string(),
            error,
        })?;
        CaseFile::parse(&text, &path.display().to_string())
    }

    /// Parses case-file text; `source` names it in messages (a path or `"<--set>"`), and its
    /// file stem is the default case name.
    pub fn parse(text: &str, source: &str) -> Result<CaseFile, CaseError> {
        let table: Table = text
            .parse()
            .map_err(|e: toml::de::Error| CaseError::Syntax {
                source_name: source.to_string(),
                message: e.to_string().trim_end().to_string(),
            })?;
        check_structure(&table)?;
        let default_name = Path::new(source)
            .file_stem()
            .and_then(|s| s.to_str())
            .filter(|s| !s.is_empty())
            .unwrap_or("case")
            .to_string();
        Ok(CaseFile {
            table,
            source: source.to_string(),
            default_name,
        })
    }

    /// The paper's case, `cases/paper.toml` (compiled in).
    pub fn paper() -> CaseFile {
        let mut file =
            CaseFile::parse(PAPER_TOML, "cases/paper.toml").expect("cases/paper.toml parses");
        file.default_name = "paper".to_string();
        file
    }

    /// Name of the text this case came from, for messages.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The raw table as it stands (file plus overrides).
    pub fn table(&self) -> &Table {
        &self.table
    }

    /// Applies a `--set section.key=value` assignment. The value is read as a TOML value
    /// (`mesh.model="constant"`, `load.input_torque=80`); text that is not a TOML value is taken
    /// as a string (`mesh.model=constant`), as the README's "Case files" section says. The value is checked by [`Self::resolve`].
    pub fn set(&mut self, assignment: &str) -> Result<(), CaseError> {
        let bad = |reason: &str| CaseError::BadAssignment {
            assignment: assignment.to_string(),
            reason: reason.to_string(),
        };
        let (key, text) = assignment
            .split_once('=')
            .ok_or_else(|| bad("it has no '='"))?;
        let key = key.trim();
        if key.is_empty() {
            return Err(bad("the key before '=' is empty"));
        }
        if !key.contains('.') {
            return Err(bad(&format!("the key {key:?} has no section")));
        }
        let text = text.trim();
        let value = text
            .parse::<Value>()
            .unwrap_or_else(|_| Value::String(text.to_string()));
        self.set_value(key, value)
    }

    /// Sets `section.key` to `value` (used by `--set` and by parameter sweeps). The key must be
    /// known; the value is checked by [`Self::resolve`].
    pub fn set_value(&mut self, key: &str, value: Value) -> Result<(), CaseError> {
        let (section, name) = split_key(key)?;
        let spec = schema::section(section).ok_or_else(|| CaseError::UnknownSection {
            section: section.to_string(),
            allowed: schema::section_list(),
        })?;
        if schema::key(section, name).is_none() {
            return Err(CaseError::UnknownKey {
                key: key.to_string(),
                section: section.to_string(),
                allowed: schema::key_list(spec),
            });
        }
        let entry = self
            .table
            .entry(section.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        match entry {
            Value::Table(t) => {
                t.insert(name.to_string(), value);
                Ok(())
            }
            other => Err(not_a_table(section, other)),
        }
    }

    /// The current numeric value of `section.key` (integers as f64): the value in the file or set
    /// since, else the resolved default. `None` for an unknown key, a non-numeric value, or a
    /// default that cannot be resolved because the case is invalid.
    pub fn get_f64(&self, key: &str) -> Option<f64> {
        let (section, name) = split_key(key).ok()?;
        schema::key(section, name)?;
        let numeric = |v: &Value| match v {
            Value::Float(f) => Some(*f),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        match self.table.get(section).and_then(|s| s.get(name)) {
            Some(v) => numeric(v),
            None => numeric(self.resolved_table().ok()?.get(section)?.get(name)?),
        }
    }

    /// Validates every value and builds the resolved [`Case`], with docs/model.md §6 defaults.
    pub fn resolve(&self) -> Result<Case, CaseError> {
        self.resolve_both().map(|(case, _)| case)
    }

    /// Every key with the value the run uses, defaults included (written to `summary.json`;
    /// parsing it back resolves to the same [`Case`]).
    pub fn resolved_table(&self) -> Result<Table, CaseError> {
        self.resolve_both().map(|(_, table)| table)
    }

    /// The resolved case and table together.
    pub fn resolve_both(&self) -> Result<(Case, Table), CaseError> {
        check_structure(&self.table)?;
        let base = Path::new(&self.source)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut r = resolve::Resolver::new(&self.table, base);
        let case = resolve::resolve(&mut r, &self.default_name)?;
        Ok((case, r.into_table()))
    }
}

/// Splits `section.key`.
fn split_key(key: &str) -> Result<(&str, &str), CaseError> {
    let bad = |reason: &str| CaseError::BadKey {
        key: key.to_string(),
        reason: reason.to_string(),
    };
    let (section, name) = key
        .split_once('.')
        .ok_or_else(|| bad("it has no section"))?;
    if section.is_empty() || name.is_empty() {
        return Err(bad("the section or the key is empty"));
    }
    Ok((section, name))
}

fn not_a_table(section: &str, value: &Value) -> CaseError {
    CaseError::WrongType {
        key: section.to_string(),
        value: resolve::show(value),
        expected: format!("a table [{section}]"),
        found: value.type_str(),
    }
}

/// Every top-level entry is a known section written as a table, and every key in it is known.
fn check_structure(table: &Table) -> Result<(), CaseError> {
    for (section, value) in table {
        let spec = schema::section(section).ok_or_else(|| CaseError::UnknownSection {
            section: section.clone(),
            allowed: schema::section_list(),
        })?;
        let Value::Table(keys) = value else {
            return Err(not_a_table(section, value));
        };
        for key in keys.keys() {
            if schema::key(section, key).is_none() {
                return Err(CaseError::UnknownKey {
                    key: format!("{section}.{key}"),
                    section: section.clone(),
                    allowed: schema::key_list(spec),
                });
            }
        }
    }
    Ok(())
}
