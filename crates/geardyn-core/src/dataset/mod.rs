//! Labelled datasets (`geardyn dataset SPEC --out DIR`, docs/dataset.md): many runs of one case
//! over a design of factors — fault type × severity × speed × load × noise, or any case keys —
//! each written as one record: its labels, its condition indicators and its signals (float32).
//!
//! # The spec
//! A TOML file ([`DatasetSpec`]): `base`, the case file (relative to the spec); `[set]`, case
//! keys fixed for every record; `channels`, the time-series columns kept as signals (default:
//! the indicator channel); `[design]`, a `grid` (every combination of the factors' levels, the
//! last factor varying fastest) or a seeded `random` design of `records` records; `[factors]`,
//! each a case key (or `severity`) with its levels: a list of values, or a range
//! `{ from, to }` (random: uniform; an integer key takes whole values) or `{ from, to, steps }`
//! (evenly spaced, both ends included); `[severity]`, which key a record's `severity` sets for
//! each fault type: `key = severity × scale`, the fault type read from the key named by
//! `fault` (e.g. `pinion.fault`) after the other factors are applied.
//!
//! # Records
//! Record `i` is the case with `[set]`, then its factor values, applied in the order of
//! `[factors]`; with measurement noise its `simulation.noise_seed` is `design.seed + i` unless
//! the spec sets the seed, so that every record has its own noise. A random design draws record
//! `i` from the ChaCha8 stream `i` of `design.seed`: a record does not depend on the number of
//! records, the shard or the thread that computes it. See [`run`] for the files.

mod run;

pub use run::{
    merge, read_f32_npy, run, write_f32_npy, DatasetError, Options, Outcome, Progress, Row,
    INDICATORS,
};

use crate::case::{CaseError, CaseFile};
use crate::sweep::table::Kind;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// The spec file of a dataset (see the [module docs](self)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DatasetSpec {
    /// The case file, relative to the spec file.
    pub base: String,
    /// Case keys set for every record (`"section.key" = value`).
    #[serde(default)]
    pub set: Table,
    /// Time-series columns kept as signals; empty: the indicator channel.
    #[serde(default)]
    pub channels: Vec<String>,
    /// Grid or random design.
    pub design: Design,
    /// The factors, in order: a case key (or `severity`) and its levels.
    pub factors: Table,
    /// What `severity` sets per fault type.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub severity: Option<Severity>,
}

/// `[design]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Design {
    /// `grid` or `random`.
    pub kind: DesignKind,
    /// Number of records of a random design (a grid has one per combination).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub records: Option<usize>,
    /// Seed of the random design and of the records' noise.
    #[serde(default)]
    pub seed: u64,
}

/// The kind of design.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum DesignKind {
    /// Every combination of the levels.
    Grid,
    /// `records` records drawn at random.
    Random,
}

/// `[severity]`: the key named `fault` selects, per record, which mapping applies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Severity {
    /// The fault-type key, e.g. `pinion.fault`.
    pub fault: String,
    /// Per fault type (`crack`, `spall`, `chipped_tip`): the key and its value at severity 1.
    #[serde(flatten)]
    pub types: std::collections::BTreeMap<String, SeverityKey>,
}

/// The key one fault type's severity sets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SeverityKey {
    /// Case key, e.g. `pinion.crack_depth`.
    pub key: String,
    /// Its value at severity 1 (`key = severity × scale`).
    pub scale: f64,
    /// Further case keys set for this fault type (e.g. a spall's extent along the profile).
    #[serde(default, skip_serializing_if = "Table::is_empty")]
    pub set: Table,
}

/// The levels of one factor.
#[derive(Debug, Clone, PartialEq)]
pub enum Levels {
    /// These values (a random design picks one).
    List(Vec<Value>),
    /// A range: evenly spaced with `steps`, else (random design only) uniform.
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Number of values, both ends included.
        steps: Option<usize>,
    },
}

/// One factor: its name (a case key or `severity`) and levels.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    /// Case key or `severity`.
    pub name: String,
    /// Its levels.
    pub levels: Levels,
    /// Whether the key takes integers (a uniform range then draws whole values).
    pub integer: bool,
}

/// A bad spec: the key, the value and what is allowed.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// The spec file cannot be read or parsed.
    #[error("dataset spec {path}: {message}")]
    File {
        /// The spec file.
        path: String,
        /// Why.
        message: String,
    },
    /// A spec key has a value that is not allowed.
    #[error("dataset spec {key} = {value}: {reason}")]
    Key {
        /// The key, e.g. `factors.load.input_speed_rpm`.
        key: String,
        /// The value given.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// A case key set by the spec is refused by the case.
    #[error("dataset spec {key}: {source}")]
    Case {
        /// The spec key (`set.…`, `factors.…`, `severity.…`).
        key: String,
        /// The case's error.
        source: Box<CaseError>,
    },
}

fn bad(key: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> SpecError {
    SpecError::Key {
        key: key.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl DatasetSpec {
    /// The type of each factor's label cells in `index.csv` (`index.parquet`'s column types),
    /// from the levels alone: whole numbers of an integer key (`pinion.fault_tooth`) are
    /// [`Kind::Int`]; other numbers, and every `severity`, [`Kind::Float`]; anything else (fault
    /// types, booleans, a mix) [`Kind::Text`].
    pub(crate) fn label_kinds(&self) -> Vec<Kind> {
        (self.factors.iter())
            .map(|(name, v)| {
                let integer = CaseFile::is_integer_key(name);
                match Levels::parse(name, v) {
                    Ok(levels) => levels.kind(integer && name != "severity"),
                    Err(_) => Kind::Text,
                }
            })
            .collect()
    }

    /// Reads and parses a spec file.
    ///
    /// # Errors
    /// [`SpecError::File`] naming the file and the parser's message (which names the key).
    pub fn read(path: &Path) -> Result<Self, SpecError> {
        let file = |message: String| SpecError::File {
            path: path.display().to_string(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| file(e.to_string()))?;
        toml::from_str(&text).map_err(|e| file(e.to_string().trim_end().replace('\n', " ")))
    }

    /// The base case path, relative to the spec file `spec_path`.
    pub fn base_path(&self, spec_path: &Path) -> PathBuf {
        let dir = spec_path.parent().unwrap_or(Path::new(""));
        dir.join(&self.base)
    }
}

/// A dataset ready to run: the spec, the base case with `[set]` applied, the factors.
#[derive(Debug, Clone)]
pub struct Dataset {
    /// The spec as read.
    pub spec: DatasetSpec,
    /// The base case with `[set]` applied.
    pub base: CaseFile,
    /// The factors, in order.
    pub factors: Vec<Factor>,
}

/// One record: its number and its factor values (the labels), in factor order.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// Record number (0-based): its row of `index.csv` and its folder.
    pub id: usize,
    /// The factor values, in the order of the factors.
    pub labels: Vec<Value>,
}

impl Dataset {
    /// Checks `spec` against the case `base`: every key exists and every level is allowed; the
    /// first and the last record of the design must resolve.
    ///
    /// # Errors
    /// A [`SpecError`] naming the spec key, the value and what is allowed.
    pub fn new(spec: DatasetSpec, mut base: CaseFile) -> Result<Self, SpecError> {
        for (key, value) in &spec.set {
            base.set_value(key, value.clone())
                .map_err(|source| SpecError::Case {
                    key: format!("set.{key}"),
                    source: Box::new(source),
                })?;
        }
        let factors = (spec.factors.iter())
            .map(|(name, v)| factor(&spec, &base, name, v))
            .collect::<Result<Vec<_>, _>>()?;
        check_design(&spec, &factors)?;
        check_severity(&spec, &base)?;
        let ds = Dataset {
            spec,
            base,
            factors,
        };
        let n = ds.len();
        for r in [ds.record(0), ds.record(n - 1)] {
            ds.case_file(&r)?
                .resolve()
                .map_err(|source| SpecError::Case {
                    key: format!("factors (record {})", r.id),
                    source: Box::new(source),
                })?;
        }
        run::channels(&ds)?;
        Ok(ds)
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        match self.spec.design.kind {
            DesignKind::Grid => self.factors.iter().map(|f| f.levels.count()).product(),
            DesignKind::Random => self.spec.design.records.unwrap_or(0),
        }
    }

    /// Whether the design has no records (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Record `id` of the design.
    pub fn record(&self, id: usize) -> Record {
        let labels = match self.spec.design.kind {
            DesignKind::Grid => {
                let mut rest = id;
                let mut v: Vec<Value> = (self.factors.iter().rev())
                    .map(|f| {
                        let n = f.levels.count();
                        let level = f.levels.level(rest % n, f.integer);
                        rest /= n;
                        level
                    })
                    .collect();
                v.reverse();
                v
            }
            DesignKind::Random => {
                let mut rng = ChaCha8Rng::seed_from_u64(self.spec.design.seed);
                rng.set_stream(id as u64);
                (self.factors.iter()).map(|f| f.draw(&mut rng)).collect()
            }
        };
        Record { id, labels }
    }

    /// The case file of record `r`: the base, its factor values, its noise seed.
    ///
    /// # Errors
    /// The case refuses a value (named by its spec key).
    pub fn case_file(&self, r: &Record) -> Result<CaseFile, SpecError> {
        let mut file = self.base.clone();
        let case_err = |key: &str| {
            let key = format!("factors.{key}");
            move |source| SpecError::Case {
                key,
                source: Box::new(source),
            }
        };
        for (f, v) in self.factors.iter().zip(&r.labels) {
            if f.name != "severity" {
                set(&mut file, &f.name, v).map_err(case_err(&f.name))?;
            }
        }
        if let Some(i) = self.factors.iter().position(|f| f.name == "severity") {
            self.apply_severity(&mut file, &r.labels[i])?;
        }
        if let Some(seed) = self.noise_seed(&file, r) {
            file.set_value("simulation.noise_seed", Value::Integer(seed))
                .map_err(case_err("simulation.noise_seed"))?;
        }
        Ok(file)
    }

    /// The noise seed record `r` gets: `design.seed + id` when the case has noise and the spec
    /// does not set the seed itself.
    pub fn noise_seed(&self, file: &CaseFile, r: &Record) -> Option<i64> {
        let key = "simulation.noise_seed";
        let fixed = self.spec.set.contains_key(key) || self.spec.factors.contains_key(key);
        let noisy = file
            .get_f64("simulation.noise_rms")
            .is_some_and(|x| x > 0.0);
        let seed = self.spec.design.seed.wrapping_add(r.id as u64) & i64::MAX as u64;
        (noisy && !fixed).then_some(seed as i64)
    }

    /// Sets the key the record's fault type maps its severity `s` to.
    fn apply_severity(&self, file: &mut CaseFile, s: &Value) -> Result<(), SpecError> {
        let sev = self
            .spec
            .severity
            .as_ref()
            .expect("checked: [severity] exists");
        let kind = fault_type(file, &sev.fault);
        if kind == "none" {
            return Ok(());
        }
        let Some(m) = sev.types.get(&kind) else {
            return Err(bad(
                format!("severity.{kind}"),
                "missing",
                format!(
                    "a record has {} = \"{kind}\"; [severity] must say which key its severity sets, \
                     e.g. {kind} = {{ key = \"...\", scale = ... }}",
                    sev.fault
                ),
            ));
        };
        for (key, v) in &m.set {
            file.set_value(key, v.clone())
                .map_err(|source| SpecError::Case {
                    key: format!("severity.{kind}.set.{key}"),
                    source: Box::new(source),
                })?;
        }
        let x = as_f64(s).unwrap_or(f64::NAN) * m.scale;
        file.set_number(&m.key, x)
            .map_err(|source| SpecError::Case {
                key: format!("severity.{kind}.key"),
                source: Box::new(source),
            })
    }
}

/// The fault type `key` holds in `file` (`none` when unset).
fn fault_type(file: &CaseFile, key: &str) -> String {
    let (section, name) = key.rsplit_once('.').unwrap_or(("", key));
    let mut t: Option<&Value> = None;
    for (i, part) in section.split('.').enumerate() {
        t = if i == 0 {
            file.table().get(part)
        } else {
            t.and_then(|v| v.get(part))
        };
    }
    (t.and_then(|v| v.get(name)).and_then(Value::as_str))
        .unwrap_or("none")
        .to_string()
}

/// Sets case key `key` to `v` (numbers through [`CaseFile::set_number`]).
fn set(file: &mut CaseFile, key: &str, v: &Value) -> Result<(), CaseError> {
    match v {
        Value::Float(x) => file.set_number(key, *x),
        v => file.set_value(key, v.clone()),
    }
}

fn as_f64(v: &Value) -> Option<f64> {
    v.as_float().or_else(|| v.as_integer().map(|i| i as f64))
}

/// Parses factor `name = v` and checks its key against the case.
fn factor(spec: &DatasetSpec, base: &CaseFile, name: &str, v: &Value) -> Result<Factor, SpecError> {
    let key = format!("factors.{name}");
    let levels = Levels::parse(&key, v)?;
    if name == "severity" {
        if spec.severity.is_none() {
            return Err(bad(&key, v, "a severity factor needs a [severity] table"));
        }
    } else {
        let mut probe = base.clone();
        let first = match &levels {
            Levels::List(l) => l[0].clone(),
            Levels::Range { from, .. } => Value::Float(*from),
        };
        set(&mut probe, name, &first).map_err(|source| SpecError::Case {
            key: key.clone(),
            source: Box::new(source),
        })?;
        if matches!(levels, Levels::Range { .. }) && !crate::sweep::is_numeric_key(base, name)? {
            return Err(bad(&key, v, "a range needs a numeric key; give a list"));
        }
    }
    let integer = CaseFile::is_integer_key(name);
    Ok(Factor {
        name: name.to_string(),
        levels,
        integer,
    })
}

impl From<CaseError> for SpecError {
    fn from(source: CaseError) -> Self {
        SpecError::Case {
            key: "factors".into(),
            source: Box::new(source),
        }
    }
}

fn check_design(spec: &DatasetSpec, factors: &[Factor]) -> Result<(), SpecError> {
    let d = &spec.design;
    if factors.is_empty() {
        return Err(bad("factors", "{}", "give at least one factor"));
    }
    match (d.kind, d.records) {
        (DesignKind::Grid, Some(n)) => Err(bad(
            "design.records",
            n,
            "a grid has one record per combination of levels; records is for kind = \"random\"",
        )),
        (DesignKind::Random, None | Some(0)) => Err(bad(
            "design.records",
            d.records.unwrap_or(0),
            "a random design needs records ≥ 1",
        )),
        (DesignKind::Grid, None) => match factors.iter().find(|f| f.levels.count() == 0) {
            Some(f) => Err(bad(
                format!("factors.{}", f.name),
                "{ from, to }",
                "a grid needs steps (or a list of values)",
            )),
            None => Ok(()),
        },
        (DesignKind::Random, Some(_)) => Ok(()),
    }
}

fn check_severity(spec: &DatasetSpec, base: &CaseFile) -> Result<(), SpecError> {
    let Some(sev) = &spec.severity else {
        return Ok(());
    };
    let mut probe = base.clone();
    probe
        .set_value(&sev.fault, Value::String("none".into()))
        .map_err(|source| SpecError::Case {
            key: "severity.fault".into(),
            source: Box::new(source),
        })?;
    for (kind, m) in &sev.types {
        if !m.scale.is_finite() {
            return Err(bad(
                format!("severity.{kind}.scale"),
                m.scale,
                "a finite number",
            ));
        }
        probe
            .set_number(&m.key, 0.0)
            .map_err(|source| SpecError::Case {
                key: format!("severity.{kind}.key"),
                source: Box::new(source),
            })?;
    }
    Ok(())
}

impl Levels {
    fn parse(key: &str, v: &Value) -> Result<Self, SpecError> {
        match v {
            Value::Array(a) if !a.is_empty() => Ok(Levels::List(a.clone())),
            Value::Table(t) => Self::range(key, v, t),
            _ => Err(bad(
                key,
                v,
                "give a list of values, [a, b, …], or a range { from, to } / { from, to, steps }",
            )),
        }
    }

    fn range(key: &str, v: &Value, t: &Table) -> Result<Self, SpecError> {
        if let Some(k) = t
            .keys()
            .find(|k| !["from", "to", "steps"].contains(&k.as_str()))
        {
            return Err(bad(
                format!("{key}.{k}"),
                &t[k],
                "a range has from, to and steps",
            ));
        }
        let num = |k: &str| t.get(k).and_then(as_f64).filter(|x| x.is_finite());
        let (Some(from), Some(to)) = (num("from"), num("to")) else {
            return Err(bad(key, v, "a range needs finite numbers from and to"));
        };
        let steps = match t.get("steps") {
            None => None,
            Some(Value::Integer(n)) if *n >= 1 => Some(*n as usize),
            Some(s) => return Err(bad(format!("{key}.steps"), s, "a whole number ≥ 1")),
        };
        Ok(Levels::Range { from, to, steps })
    }

    /// The type of the labels these levels give (see [`DatasetSpec::label_kinds`]).
    fn kind(&self, integer: bool) -> Kind {
        match self {
            Levels::List(l) if integer && l.iter().all(Value::is_integer) => Kind::Int,
            Levels::List(l) if l.iter().all(|v| v.is_integer() || v.is_float()) => Kind::Float,
            Levels::List(_) => Kind::Text,
            // A uniform range of an integer key draws whole values; spaced levels are whole
            // when the ends and the step are.
            Levels::Range { steps: None, .. } if integer => Kind::Int,
            Levels::Range { steps: Some(n), .. }
                if integer && (0..*n).all(|i| self.level(i, true).is_integer()) =>
            {
                Kind::Int
            }
            Levels::Range { .. } => Kind::Float,
        }
    }

    /// Number of levels (0: a continuous range).
    pub fn count(&self) -> usize {
        match self {
            Levels::List(l) => l.len(),
            Levels::Range { steps, .. } => steps.unwrap_or(0),
        }
    }

    /// Level `i` of a counted set of levels.
    fn level(&self, i: usize, integer: bool) -> Value {
        match self {
            Levels::List(l) => l[i].clone(),
            Levels::Range { from, to, steps } => {
                let n = steps.unwrap_or(1);
                let x = if n <= 1 || i == 0 {
                    *from
                } else if i + 1 == n {
                    *to
                } else {
                    from + (to - from) * i as f64 / (n - 1) as f64
                };
                number(x, integer)
            }
        }
    }
}

/// A number as the key takes it: an integer key's whole value as an integer.
fn number(x: f64, integer: bool) -> Value {
    if integer && x.fract() == 0.0 {
        Value::Integer(x as i64)
    } else {
        Value::Float(x)
    }
}

impl Factor {
    /// A random level: one of the counted levels, or uniform over a continuous range (whole
    /// values from..=to for an integer key).
    fn draw(&self, rng: &mut ChaCha8Rng) -> Value {
        let u = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64; // [0, 1)
        match self.levels {
            Levels::Range {
                from,
                to,
                steps: None,
            } => {
                if self.integer {
                    let (lo, hi) = (from.min(to).ceil(), from.max(to).floor());
                    number((lo + (u * (hi - lo + 1.0)).floor()).min(hi), true)
                } else {
                    Value::Float(from + (to - from) * u)
                }
            }
            _ => {
                let n = self.levels.count();
                self.levels
                    .level(((u * n as f64) as usize).min(n - 1), self.integer)
            }
        }
    }
}
