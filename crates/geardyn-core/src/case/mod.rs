//! Case files: reading, overriding (`--set`), validating and resolving.
//!
//! A case is in one of two formats: docs/model.md's (`[pinion]`, `[gear]`, `[geometry]`, `[mesh]`,
//! `[bearings]`, `[load]`: one pair, unchanged) or the drivetrain format of the README's case-file table
//! (`[system]`, `[gears.NAME]`, `[rotors.NAME]`, `[shafts.NAME]`, `[meshes.NAME]`,
//! `[motors.NAME]`, `[loads.NAME]`); `[case]` and `[simulation]` belong to both, and mixing the
//! formats is an error. Both resolve to a [`Drivetrain`] (the pair through
//! [`Drivetrain::from_pair`]), so every command can run either.
//!
//! Two stages, as in ripgrep's argument handling:
//!
//! 1. [`CaseFile`] holds the raw TOML table of a case file and its source name. Only its
//!    structure is checked on the way in — every section and key must be in the key table
//!    ([`schema::KEYS`]), element names valid and unique — so `--set` assignments and parameter
//!    sweeps can change it freely.
//! 2. [`CaseFile::resolve`] checks every value (type, finiteness, range, references, consistency
//!    between keys), fills in the defaults and builds the resolved [`Case`]. Nothing downstream
//!    sees an unvalidated value. [`CaseFile::resolve_with_warnings`] also returns the values
//!    outside their usual range ("geometry.module = 2.5 m is outside the usual range …").
//!
//! Units are SI; keys ending in `_deg` are in degrees and `_rpm` in revolutions per minute. The
//! resolved structs are in radians and rad/s. Integers are accepted wherever a real number is
//! expected; integer keys (`teeth`, `samples_per_mesh_period`, …) must be written as integers.
//! Keys are addressed as `section.key` (`mesh.damping_ratio`) or, for elements,
//! `table.NAME.key` (`gears.pinion.eccentricity`).
//!
//! [`CaseFile::resolved_table`] writes every key with the value the run uses, defaults included;
//! derived defaults (inertia ½·m·r², output torque T1·R2/R1, contact ratio, constant stiffness k̄)
//! are written as numbers, so the table re-runs the same case exactly.
//!
//! `cases/paper.toml` is the paper's Table 1 with the docs/model.md §6 defaults written out.

mod drivetrain;
mod error;
mod fault;
mod pair;
mod pairs;
mod planetary;
mod resolve;
pub mod schema;
mod signal;
mod stiffness;

#[cfg(test)]
mod tests;

pub use error::CaseError;
pub use resolve::MAX_OUTPUT_SAMPLES;
pub use schema::key_table_markdown;
pub use stiffness::ENERGY_TABLE_POINTS;

use crate::drivetrain::{Assembly, Drivetrain, Reference, StartKind};
use crate::dynamics::{GearPair, SimulationSettings};
use crate::mesh::EnergyInput;
use crate::simulation::Simulation;
use schema::Format;
use serde::Serialize;
use std::path::Path;
use toml::{Table, Value};

/// The text of `cases/paper.toml`, compiled in.
pub const PAPER_TOML: &str = include_str!("../../../../cases/paper.toml");

/// A case file as written (plus `--set` overrides): a raw TOML table whose sections and keys are
/// known, but whose values are not yet checked.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseFile {
    table: Table,
    source: String,
    default_name: String,
}

/// The format of a case.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CaseFormat {
    /// the README's case-file table: one pair.
    Pair,
    /// the README's case-file table: elements.
    Drivetrain,
}

/// A fully validated case: the drivetrain (and, for the pair format, the pair), its nominal
/// rotation and the run settings, in SI units and radians.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Case {
    /// Name of the case (`[case] name`, default the file stem).
    pub name: String,
    /// The format it was written in.
    pub format: CaseFormat,
    /// Physical parameters of the gear pair (pair-format cases only).
    pub pair: Option<GearPair>,
    /// The drivetrain (the pair as a drivetrain for the pair format).
    pub drivetrain: Drivetrain,
    /// Nominal rotation of the driving body (the first motor's): its constant speed, set-speed
    /// ramp, the operating point of a speed-dependent motor, or its initial speed.
    pub reference: Reference,
    /// Speed of the driving body that time-phased meshes follow [rad/s].
    pub time_speed: f64,
    /// How the run starts (the pair's `"rest"` is [`StartKind::Nominal`]).
    pub start: StartKind,
    /// Settings of the run.
    pub simulation: SimulationSettings,
    /// The tooth geometry and materials, when the stiffness (of the grid mesh) comes from the
    /// potential-energy model (`model = "energy"`, or `"fourier"` fitted to it); `geardyn
    /// stiffness` rebuilds the [`crate::mesh::EnergyModel`] from it for the per-component curves.
    pub energy: Option<EnergyInput>,
}

/// A value outside the usual range of its key: the case resolves, the commands say so.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Warning {
    /// Full key (`geometry.module`).
    pub key: String,
    /// The value given, as TOML.
    pub value: String,
    /// The whole message ("geometry.module = 2.5 m is outside the usual range …").
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Everything resolving a case file gives.
#[derive(Debug, Clone)]
pub struct Resolved {
    /// The case.
    pub case: Case,
    /// Every key with the value the run uses.
    pub table: Table,
    /// Values outside their usual range.
    pub warnings: Vec<Warning>,
}

impl Case {
    /// The paper's case (`cases/paper.toml`), resolved.
    pub fn paper() -> Case {
        CaseFile::paper()
            .resolve()
            .expect("cases/paper.toml is a valid case")
    }

    /// The assembled drivetrain (for the pair, [`Assembly::of_pair`]).
    pub fn assembly(&self) -> Result<Assembly, CaseError> {
        Assembly::new(&self.drivetrain, self.reference, self.time_speed).map_err(|e| {
            CaseError::Drivetrain {
                key: "meshes".into(),
                message: e.to_string(),
            }
        })
    }

    /// The prepared run (for the pair, exactly [`Simulation::new`]).
    pub fn simulation(&self) -> Result<Simulation, CaseError> {
        if self.drivetrain.motors.is_empty() {
            return Err(CaseError::Missing {
                key: "[motors.NAME]".into(),
                expected: "a motor: a time response needs a driving speed; a planetary set without one has natural modes only (geardyn modes)".into(),
            });
        }
        let assembly = self.assembly()?;
        if self.simulation.method == crate::dynamics::Method::Exact {
            if let Err(why) = assembly.linearity() {
                return Err(CaseError::NotAllowed {
                    key: "simulation.method".into(),
                    value: "\"exact\"".into(),
                    rule: format!("\"exact\" needs a case that is linear between switches, and {why}; use \"dopri5\", or \"auto\" (exact where it applies)"),
                });
            }
        }
        Ok(Simulation::of(assembly, &self.simulation, self.start))
    }

    /// Nominal mesh period of the output grid's mesh T_m [s] (the pair's 2π/(z1·ω1)).
    pub fn mesh_period(&self) -> f64 {
        match &self.pair {
            Some(p) => p.mesh_period(),
            None => self.assembly().map_or(f64::NAN, |a| a.grid_mesh_period()),
        }
    }

    /// The pair, for a command that needs a pair-format case.
    pub fn pair_for(&self, command: &str) -> Result<&GearPair, CaseError> {
        self.pair.as_ref().ok_or_else(|| CaseError::NeedsPair {
            command: command.to_string(),
            case: self.name.clone(),
        })
    }

    /// Number of output samples in the kept window, `round(duration·N/T_m)` (docs/model.md §6).
    pub fn output_samples(&self) -> u64 {
        if let Some(fs) = self.simulation.signal.sample_rate {
            return (self.simulation.duration * fs).round() as u64;
        }
        let n = self.simulation.samples_per_mesh_period as f64;
        (self.simulation.duration * n / self.mesh_period()).round() as u64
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
    /// as a string (`mesh.model=constant`), the README's case-file table. The value is checked by [`Self::resolve`].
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

    /// Sets `section.key` or `table.NAME.key` to `value` (used by `--set` and by parameter
    /// sweeps). The key must be in the key table and of the case's format, and an element must
    /// exist; the value is checked by [`Self::resolve`].
    pub fn set_value(&mut self, key: &str, value: Value) -> Result<(), CaseError> {
        let (path, name) = split_key(key)?;
        let section_name = schema::section_name(path);
        let section = schema::section(section_name).ok_or_else(|| CaseError::UnknownSection {
            section: section_name.to_string(),
            allowed: schema::section_list(None),
        })?;
        let def = schema::key_def(path, name).ok_or_else(|| CaseError::UnknownKey {
            key: key.to_string(),
            section: header_name(section),
            allowed: schema::key_list(section_name),
        })?;
        if let Some(format) = format_of(&self.table) {
            for f in [section.format, def.format] {
                if f != Format::Both && f != format {
                    return Err(CaseError::WrongFormat {
                        key: key.to_string(),
                        key_format: format_name(f),
                        case_format: case_format_name(format),
                    });
                }
            }
        }
        let member = path
            .strip_prefix("planetary.")
            .and_then(|p| p.split_once('.'));
        let (top, element_path) = match member {
            Some((set, _)) => ("planetary", Some(set)),
            None => (
                section_name,
                section.elements.then(|| &path[section_name.len() + 1..]),
            ),
        };
        let mut target = self
            .table
            .entry(top.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        if let Some(element) = element_path {
            let existing = match target.as_table() {
                Some(t) => t.keys().cloned().collect::<Vec<_>>(),
                None => return Err(not_a_table(section_name, target)),
            };
            if !existing.iter().any(|e| e == element) {
                return Err(CaseError::UnknownElement {
                    key: key.to_string(),
                    kind: top.to_string(),
                    name: element.to_string(),
                    existing: if existing.is_empty() {
                        "none".into()
                    } else {
                        existing.join(", ")
                    },
                });
            }
            target = &mut target.as_table_mut().expect("a table")[element];
        }
        if let Some((_, member)) = member {
            target = match target {
                Value::Table(t) => t
                    .entry(member.to_string())
                    .or_insert_with(|| Value::Table(Table::new())),
                other => return Err(not_a_table(path, other)),
            };
        }
        match target {
            Value::Table(t) => {
                for other in schema::replaced_by(section_name, name) {
                    t.remove(*other);
                }
                t.insert(name.to_string(), value);
                Ok(())
            }
            other => Err(not_a_table(path, other)),
        }
    }

    /// Whether the key table says `key` (`section.key`, `table.NAME.key`) takes an integer.
    pub fn is_integer_key(key: &str) -> bool {
        split_key(key).is_ok_and(|(path, name)| {
            matches!(
                schema::key_def(path, name).map(|d| d.kind),
                Some(schema::Kind::Integer(..))
            )
        })
    }

    /// Sets a numeric key: as an integer when the key table says it is an integer key and the
    /// value is whole (sweeps over `teeth` get exact integers), else as a float.
    pub fn set_number(&mut self, key: &str, value: f64) -> Result<(), CaseError> {
        if Self::is_integer_key(key) && value.fract() == 0.0 && value.abs() < 9.0e15 {
            self.set_value(key, Value::Integer(value as i64))
        } else {
            self.set_value(key, Value::Float(value))
        }
    }

    /// The current numeric value of `section.key` / `table.NAME.key` (integers as f64): the
    /// value in the file or set since, else the resolved default. `None` for an unknown key, a
    /// non-numeric value, or a default that cannot be resolved because the case is invalid.
    pub fn get_f64(&self, key: &str) -> Option<f64> {
        let (path, name) = split_key(key).ok()?;
        schema::key_def(path, name)?;
        let numeric = |v: &Value| match v {
            Value::Float(f) => Some(*f),
            Value::Integer(i) => Some(*i as f64),
            _ => None,
        };
        match value_at(&self.table, path, name) {
            Some(v) => numeric(v),
            None => numeric(value_at(&self.resolved_table().ok()?, path, name)?),
        }
    }

    /// The format of the case (docs/model.md's when it has no section of either).
    pub fn format(&self) -> CaseFormat {
        match format_of(&self.table) {
            Some(Format::Drivetrain) => CaseFormat::Drivetrain,
            _ => CaseFormat::Pair,
        }
    }

    /// Validates every value and builds the resolved [`Case`].
    pub fn resolve(&self) -> Result<Case, CaseError> {
        self.resolve_all().map(|r| r.case)
    }

    /// The resolved case and the values outside their usual range.
    pub fn resolve_with_warnings(&self) -> Result<(Case, Vec<Warning>), CaseError> {
        self.resolve_all().map(|r| (r.case, r.warnings))
    }

    /// Every key with the value the run uses, defaults included (written to `summary.json`;
    /// parsing it back resolves to the same [`Case`]).
    pub fn resolved_table(&self) -> Result<Table, CaseError> {
        self.resolve_all().map(|r| r.table)
    }

    /// The resolved case and table together.
    pub fn resolve_both(&self) -> Result<(Case, Table), CaseError> {
        self.resolve_all().map(|r| (r.case, r.table))
    }

    /// The resolved case, table and warnings.
    pub fn resolve_all(&self) -> Result<Resolved, CaseError> {
        let format = check_structure(&self.table)?;
        let base = Path::new(&self.source)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut r = resolve::Resolver::new(&self.table, base);
        let case = resolve::resolve(&mut r, &self.default_name, format)?;
        let (table, warnings) = r.into_parts();
        Ok(Resolved {
            case,
            table,
            warnings,
        })
    }
}

/// Splits `section.key` or `table.NAME.key` into the section path (`mesh`, `gears.pinion`) and
/// the key.
fn split_key(key: &str) -> Result<(&str, &str), CaseError> {
    let bad = |reason: String| CaseError::BadKey {
        key: key.to_string(),
        reason,
    };
    let (section, rest) = key
        .split_once('.')
        .ok_or_else(|| bad("it has no section".into()))?;
    if section.is_empty() || rest.is_empty() {
        return Err(bad("the section or the key is empty".into()));
    }
    if schema::section(section).is_some_and(|s| s.elements) {
        let Some((element, name)) = rest
            .split_once('.')
            .filter(|(e, n)| !e.is_empty() && !n.is_empty())
        else {
            return Err(bad(format!(
                "[{section}.NAME] holds elements: address a key as {section}.NAME.{rest}, e.g. gears.pinion.eccentricity"
            )));
        };
        let path_len = section.len() + 1 + element.len();
        // A planetary set's member table: planetary.NAME.sun.mass.
        if let (Some((member, inner)), "planetary") = (name.split_once('.'), section) {
            return Ok((&key[..path_len + 1 + member.len()], inner));
        }
        return Ok((&key[..path_len], name));
    }
    Ok((section, rest))
}

/// The value at section path `path`, key `name`.
fn value_at<'t>(table: &'t Table, path: &str, name: &str) -> Option<&'t Value> {
    let mut t = table;
    for part in path.split('.') {
        t = t.get(part)?.as_table()?;
    }
    t.get(name)
}

fn not_a_table(section: &str, value: &Value) -> CaseError {
    CaseError::WrongType {
        key: section.to_string(),
        value: resolve::show(value),
        expected: format!("a table [{section}]"),
        found: value.type_str(),
    }
}

/// `pinion`, `gears.NAME` (for "allowed keys in [...]").
fn header_name(section: &schema::Section) -> String {
    let header = section.header();
    if section.name.starts_with("planetary.") {
        return header.trim_matches(|c| c == '[' || c == ']').to_string();
    }
    if section.elements {
        format!("{}.NAME", section.name)
    } else {
        section.name.to_string()
    }
}

fn format_name(f: Format) -> &'static str {
    match f {
        Format::Pair => "pair-format",
        _ => "drivetrain-format",
    }
}

fn case_format_name(f: Format) -> &'static str {
    match f {
        Format::Pair => "pair format ([pinion], [gear], [geometry], [mesh], …)",
        _ => "drivetrain format ([gears.NAME], [meshes.NAME], [motors.NAME], …)",
    }
}

/// The format the sections of `table` belong to; `None` when it has only shared sections.
fn format_of(table: &Table) -> Option<Format> {
    let formats = table
        .keys()
        .filter_map(|k| schema::section(k))
        .map(|s| s.format);
    let mut found = None;
    for f in formats.filter(|f| *f != Format::Both) {
        found = Some(f);
    }
    found
}

/// Whether `name` is a valid element name, `[A-Za-z0-9_-]+`.
fn valid_name(name: &str) -> bool {
    !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// Checks the keys of one section table (`mesh`, `gears.pinion`) against the key table.
fn check_keys(path: &str, section: &schema::Section, keys: &Table) -> Result<(), CaseError> {
    for (key, value) in keys {
        if let (Some(registry), "planetary") = (schema::member_registry(key), section.name) {
            let member = schema::section(registry).expect("member sections are listed");
            let Value::Table(inner) = value else {
                return Err(not_a_table(&format!("{path}.{key}"), value));
            };
            check_keys(&format!("{path}.{key}"), member, inner)?;
            continue;
        }
        match schema::key_def(section.name, key) {
            None => {
                return Err(CaseError::UnknownKey {
                    key: format!("{path}.{key}"),
                    section: header_name(section),
                    allowed: schema::key_list(section.name),
                })
            }
            Some(d) => {
                if let schema::Kind::Tables(keys) = d.kind {
                    check_tables(&format!("{path}.{key}"), keys, value)?;
                }
            }
        }
    }
    Ok(())
}

/// Checks an array of tables (`[[gear.faults]]` at `path`): an array of tables, each with keys
/// among `keys` only; a bad one is named `gear.faults[1].crak_depth`.
fn check_tables(path: &str, keys: &[&str], value: &Value) -> Result<(), CaseError> {
    let wrong = |v: &Value| CaseError::WrongType {
        key: path.to_string(),
        value: resolve::show(v),
        expected: format!("an array of tables [[{path}]]"),
        found: v.type_str(),
    };
    let Value::Array(items) = value else {
        return Err(wrong(value));
    };
    for (i, item) in items.iter().enumerate() {
        let Value::Table(t) = item else {
            return Err(wrong(value));
        };
        if let Some(k) = t.keys().find(|k| !keys.contains(&k.as_str())) {
            return Err(CaseError::UnknownKey {
                key: format!("{path}[{i}].{k}"),
                section: format!("[{path}]"),
                allowed: keys.join(", "),
            });
        }
    }
    Ok(())
}

/// Checks the elements of one element table: valid, unique names, known keys.
fn check_elements(
    section: &schema::Section,
    elements: &Table,
    seen: &mut Vec<(String, String)>,
) -> Result<(), CaseError> {
    for (name, value) in elements {
        let path = format!("{}.{name}", section.name);
        if !valid_name(name) {
            return Err(CaseError::Drivetrain {
                key: path.clone(),
                message: format!(
                    "[{}.{name:?}]: element names are made of A–Z, a–z, 0–9, _ and - only",
                    section.name
                ),
            });
        }
        if let Some((_, other)) = seen.iter().find(|(n, _)| n == name) {
            return Err(CaseError::Drivetrain {
                key: path.clone(),
                message: format!(
                    "[{path}] has the name of [{other}]; element names must be unique across all elements"
                ),
            });
        }
        seen.push((name.clone(), path.clone()));
        let Value::Table(keys) = value else {
            return Err(not_a_table(&path, value));
        };
        check_keys(&path, section, keys)?;
    }
    Ok(())
}

/// Every top-level entry is a known section written as a table, every key in it is known,
/// element names are valid and unique, and the sections are of one format (returned).
fn check_structure(table: &Table) -> Result<Format, CaseError> {
    let (mut pair, mut drivetrain) = (Vec::new(), Vec::new());
    let mut seen = Vec::new();
    for (name, value) in table {
        let section = schema::section(name).ok_or_else(|| CaseError::UnknownSection {
            section: name.clone(),
            allowed: schema::section_list(None),
        })?;
        let Value::Table(keys) = value else {
            return Err(not_a_table(name, value));
        };
        if section.elements {
            check_elements(section, keys, &mut seen)?;
        } else {
            check_keys(name, section, keys)?;
        }
        match section.format {
            Format::Pair => pair.push(format!("[{name}]")),
            Format::Drivetrain if section.elements => {
                drivetrain.extend(keys.keys().map(|k| format!("[{name}.{k}]")))
            }
            Format::Drivetrain => drivetrain.push(format!("[{name}]")),
            Format::Both => {}
        }
    }
    if !pair.is_empty() && !drivetrain.is_empty() {
        return Err(CaseError::MixedFormats {
            pair: pair.join(", "),
            drivetrain: drivetrain.join(", "),
        });
    }
    let format = if drivetrain.is_empty() {
        Format::Pair
    } else {
        Format::Drivetrain
    };
    // Keys of one format inside the shared sections (`simulation.grid_mesh`).
    for (name, value) in table {
        let Some(keys) = value.as_table() else {
            continue;
        };
        for key in keys.keys() {
            if let Some(d) = schema::key_def(name, key) {
                if d.format != Format::Both && d.format != format {
                    return Err(CaseError::WrongFormat {
                        key: format!("{name}.{key}"),
                        key_format: format_name(d.format),
                        case_format: case_format_name(format),
                    });
                }
            }
        }
    }
    Ok(format)
}
