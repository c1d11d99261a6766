//! Stage two: raw TOML → validated, resolved parameters.
//!
//! Every key is read through a [`Resolver`] method that takes its type, range and default from
//! the key table ([`super::schema::KEYS`]), records the resolved value (given or default) in the
//! resolved table — so the table written to `summary.json` is by construction what the run used —
//! and notes a warning when a given value is outside the key's usual range. The formats are
//! resolved in [`super::pair`] and [`super::drivetrain`]; the stiffness models they share are in
//! [`super::stiffness`].

use super::error::CaseError;
use super::schema::{self, Context, Default, Format, KeyDef, Kind, Use};
use super::{Case, Warning};
use crate::dynamics::{InitialState, Method, SimulationSettings};
use std::cell::RefCell;
use std::path::PathBuf;
use toml::{Table, Value};

/// Largest number of output samples a run may ask for (`simulation.duration`).
pub const MAX_OUTPUT_SAMPLES: f64 = 50_000_000.0;

/// A number for a message: plain for moderate magnitudes, scientific otherwise (1e-14, 5e7).
pub(super) fn num(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A value as shown in messages: TOML syntax, with floats written like a person writes them
/// (`-1e-5`, `2e8`, `0.1`, `45.0`) rather than toml's positional form (`-0.00001`).
pub(super) fn show(value: &Value) -> String {
    match value {
        Value::Float(f) if f.is_finite() => {
            let s = num(*f);
            if s.contains(['.', 'e']) {
                s
            } else {
                format!("{s}.0")
            }
        }
        Value::Array(items) => format!(
            "[{}]",
            items.iter().map(show).collect::<Vec<_>>().join(", ")
        ),
        Value::Table(t) => {
            let keys: Vec<String> = t
                .iter()
                .map(|(k, v)| format!("{k} = {}", show(v)))
                .collect();
            format!("{{ {} }}", keys.join(", "))
        }
        other => other.to_string(),
    }
}

/// `v` to six significant digits, for derived numbers quoted in messages.
pub(super) fn sig(v: f64) -> String {
    num(format!("{v:.5e}").parse().unwrap_or(v))
}

/// `section.key` (`mesh.backlash`, `gears.pinion.teeth`).
///
/// A planet mesh's path `planetary.NAME#sun_mesh_` names its keys with their prefix:
/// `planetary.NAME.sun_mesh_backlash`.
pub(super) fn full(section: &str, key: &str) -> String {
    match section.split_once('#') {
        Some((base, prefix)) => format!("{base}.{prefix}{key}"),
        None => format!("{section}.{key}"),
    }
}

/// A part of a section path: a table name (`gear`), or a table of an array of tables
/// (`faults[1]`: name and index).
fn path_part(part: &str) -> (&str, Option<usize>) {
    part.strip_suffix(']')
        .and_then(|p| p.split_once('['))
        .and_then(|(name, i)| Some((name, Some(i.parse().ok()?))))
        .unwrap_or((part, None))
}

/// The table path and the key name under which `section.key` is stored (see [`full`]).
fn stored<'k>(section: &'k str, key: &'k str) -> (&'k str, std::borrow::Cow<'k, str>) {
    match section.split_once('#') {
        Some((base, prefix)) => (base, format!("{prefix}{key}").into()),
        None => (section, key.into()),
    }
}

/// rpm → rad/s, written as the pair always has (`rpm·2π/60`).
pub(super) fn rad_per_s(rpm: f64) -> f64 {
    rpm * std::f64::consts::TAU / 60.0
}

pub(super) fn not_allowed(section: &str, key: &str, value: String, rule: String) -> CaseError {
    CaseError::NotAllowed {
        key: full(section, key),
        value,
        rule,
    }
}

/// The definition of `section.key`; every key the resolver reads is in the table.
pub(super) fn def(section: &str, key: &str) -> &'static KeyDef {
    schema::key_def(section, key)
        .unwrap_or_else(|| panic!("{section}.{key} is read but not in the key table"))
}

pub(super) fn what(section: &str, key: &str) -> &'static str {
    def(section, key).what
}

/// Reads keys of one raw case table and records their resolved values.
pub(super) struct Resolver<'a> {
    input: &'a Table,
    out: Table,
    /// Folder that relative paths in the case (`mesh.table_file`) are relative to.
    pub(super) base_dir: PathBuf,
    warnings: RefCell<Vec<Warning>>,
}

impl<'a> Resolver<'a> {
    pub(super) fn new(input: &'a Table, base_dir: PathBuf) -> Self {
        Resolver {
            input,
            out: Table::new(),
            base_dir,
            warnings: RefCell::new(Vec::new()),
        }
    }

    /// The resolved table and the warnings.
    pub(super) fn into_parts(self) -> (Table, Vec<Warning>) {
        (self.out, self.warnings.into_inner())
    }

    /// The raw input table.
    pub(super) fn input(&self) -> &'a Table {
        self.input
    }

    /// The table of section path `path` (`mesh`, `gears.pinion`, `gear.faults[1]`: the second
    /// table of `[[gear.faults]]`), if given.
    pub(super) fn section(&self, path: &str) -> Option<&'a Table> {
        let mut t = self.input;
        let path = path.split_once('#').map_or(path, |(base, _)| base);
        for part in path.split('.') {
            t = match path_part(part) {
                (name, None) => t.get(name)?.as_table()?,
                (name, Some(i)) => t.get(name)?.as_array()?.get(i)?.as_table()?,
            };
        }
        Some(t)
    }

    pub(super) fn raw(&self, section: &str, key: &str) -> Option<&'a Value> {
        let (path, key) = stored(section, key);
        self.section(path)?.get(key.as_ref())
    }

    /// The value of `section.key` as given, or the resolved `v` when the key is absent.
    pub(super) fn shown(&self, section: &str, key: &str, v: f64) -> String {
        self.raw(section, key)
            .map_or_else(|| show(&Value::Float(v)), show)
    }

    pub(super) fn record(&mut self, section: &str, key: &str, value: Value) {
        let (section, key) = stored(section, key);
        let mut t = &mut self.out;
        for part in section.split('.') {
            let (name, index) = path_part(part);
            let fresh = || match index {
                None => Value::Table(Table::new()),
                Some(_) => Value::Array(Vec::new()),
            };
            let entry = match (index, t.entry(name.to_string()).or_insert_with(fresh)) {
                (Some(i), Value::Array(items)) => {
                    items.resize_with(items.len().max(i + 1), || Value::Table(Table::new()));
                    &mut items[i]
                }
                (_, entry) => entry,
            };
            let Value::Table(inner) = entry else {
                return;
            };
            t = inner;
        }
        t.insert(key.to_string(), value);
    }

    pub(super) fn record_array(&mut self, section: &str, key: &str, values: &[f64]) {
        let array = values.iter().map(|&v| Value::Float(v)).collect();
        self.record(section, key, Value::Array(array));
    }

    /// A required key is absent.
    pub(super) fn missing(section: &str, key: &str) -> CaseError {
        let d = def(section, key);
        let expected = match d.kind {
            Kind::Real(range) => format!("{}, a number that must {}", d.what, range.describe()),
            Kind::Integer(lo, hi) => format!("{}, an integer with {lo} ≤ value ≤ {hi}", d.what),
            Kind::Choice(c) => format!("{}, one of {}", d.what, listed(c)),
            Kind::Reference(kind) => format!("{}, the name of a {kind}", d.what),
            Kind::References(n, kind) => format!("{}, an array of {n} {kind} names", d.what),
            _ => d.what.to_string(),
        };
        CaseError::Missing {
            key: full(section, key),
            expected,
        }
    }

    /// Notes a warning about `key` (its full name) that is not a range check (an undercut).
    pub(super) fn warn(&self, key: String, value: String, message: String) {
        self.warnings.borrow_mut().push(Warning {
            key,
            value,
            message,
        });
    }

    /// Notes a warning when `v` is outside the usual range of `section.key`.
    fn check_usual(&self, section: &str, key: &str, v: f64, raw: &Value) {
        let d = def(section, key);
        let Some(u) = d.usual else { return };
        if (u.lo..=u.hi).contains(&v) {
            return;
        }
        let full_key = full(section, key);
        let mut warnings = self.warnings.borrow_mut();
        if warnings.iter().any(|w| w.key == full_key) {
            return;
        }
        let unit = match d.unit {
            "-" => String::new(),
            u => format!(" {u}"),
        };
        let mut message = format!(
            "{full_key} = {}{unit} is outside the usual range {} … {}{unit}",
            show(raw),
            schema::plain(u.lo),
            schema::plain(u.hi)
        );
        for part in [u.context, if v > u.hi { u.above } else { u.below }] {
            if !part.is_empty() {
                message.push(' ');
                message.push_str(part);
            }
        }
        warnings.push(Warning {
            key: full_key,
            value: show(raw),
            message,
        });
    }

    /// A real number (integers accepted), finite and inside the key's range; `None` when absent.
    pub(super) fn real(&self, section: &str, key: &str) -> Result<Option<f64>, CaseError> {
        let Some(raw) = self.raw(section, key) else {
            return Ok(None);
        };
        let d = def(section, key);
        let Kind::Real(range) = d.kind else {
            panic!("{section}.{key} is not a real key");
        };
        let v = match raw {
            Value::Float(f) => *f,
            Value::Integer(i) => *i as f64,
            other => {
                return Err(CaseError::WrongType {
                    key: full(section, key),
                    value: show(other),
                    expected: format!("a number ({})", d.what),
                    found: other.type_str(),
                })
            }
        };
        if !v.is_finite() {
            return Err(not_allowed(
                section,
                key,
                show(raw),
                format!("{} must be a finite number", d.what),
            ));
        }
        if !range.contains(v) {
            return Err(not_allowed(
                section,
                key,
                show(raw),
                format!("{} must {}", d.what, range.describe()),
            ));
        }
        self.check_usual(section, key, v, raw);
        Ok(Some(v))
    }

    /// A real number with default `default` (derived, or the table's); records it.
    pub(super) fn real_or(
        &mut self,
        section: &str,
        key: &str,
        default: f64,
    ) -> Result<f64, CaseError> {
        let v = self.real(section, key)?.unwrap_or(default);
        self.record(section, key, Value::Float(v));
        Ok(v)
    }

    /// A real number with the table's default; records it.
    pub(super) fn real_def(&mut self, section: &str, key: &str) -> Result<f64, CaseError> {
        let Default::Real(default) = def(section, key).default else {
            panic!("{section}.{key} has no numeric default");
        };
        self.real_or(section, key, default)
    }

    /// A required real number; records it.
    pub(super) fn real_req(&mut self, section: &str, key: &str) -> Result<f64, CaseError> {
        let v = self
            .real(section, key)?
            .ok_or_else(|| Self::missing(section, key))?;
        self.record(section, key, Value::Float(v));
        Ok(v)
    }

    /// An integer inside the key's range; `None` when absent.
    pub(super) fn integer(&self, section: &str, key: &str) -> Result<Option<i64>, CaseError> {
        let Some(raw) = self.raw(section, key) else {
            return Ok(None);
        };
        let d = def(section, key);
        let Kind::Integer(lo, hi) = d.kind else {
            panic!("{section}.{key} is not an integer key");
        };
        let Value::Integer(v) = raw else {
            return Err(CaseError::WrongType {
                key: full(section, key),
                value: show(raw),
                expected: format!("an integer ({})", d.what),
                found: raw.type_str(),
            });
        };
        if !(lo..=hi).contains(v) {
            return Err(not_allowed(
                section,
                key,
                show(raw),
                format!("{} must be an integer with {lo} ≤ value ≤ {hi}", d.what),
            ));
        }
        self.check_usual(section, key, *v as f64, raw);
        Ok(Some(*v))
    }

    /// An integer with the table's default; records it.
    pub(super) fn integer_def(&mut self, section: &str, key: &str) -> Result<i64, CaseError> {
        let Default::Integer(default) = def(section, key).default else {
            panic!("{section}.{key} has no integer default");
        };
        let v = self.integer(section, key)?.unwrap_or(default);
        self.record(section, key, Value::Integer(v));
        Ok(v)
    }

    /// A required integer; records it.
    pub(super) fn integer_req(&mut self, section: &str, key: &str) -> Result<i64, CaseError> {
        let v = self
            .integer(section, key)?
            .ok_or_else(|| Self::missing(section, key))?;
        self.record(section, key, Value::Integer(v));
        Ok(v)
    }

    /// A string; `None` when absent.
    pub(super) fn string(&self, section: &str, key: &str) -> Result<Option<&'a str>, CaseError> {
        let Some(raw) = self.raw(section, key) else {
            return Ok(None);
        };
        match raw {
            Value::String(s) => Ok(Some(s.as_str())),
            other => Err(CaseError::WrongType {
                key: full(section, key),
                value: show(other),
                expected: expected_string(def(section, key)),
                found: other.type_str(),
            }),
        }
    }

    /// One of the key's choices (the table's default, or required); records it.
    pub(super) fn choice(&mut self, section: &str, key: &str) -> Result<&'static str, CaseError> {
        let d = def(section, key);
        let Kind::Choice(choices) = d.kind else {
            panic!("{section}.{key} is not a choice");
        };
        let chosen = match self.string(section, key)? {
            None => match d.default {
                Default::Text(t) => t,
                _ => return Err(Self::missing(section, key)),
            },
            Some(s) => *choices.iter().find(|c| **c == s).ok_or_else(|| {
                let default = match d.default {
                    Default::Text(t) => format!(" (default \"{t}\")"),
                    _ => String::new(),
                };
                not_allowed(
                    section,
                    key,
                    show(&Value::String(s.to_string())),
                    format!("{} must be one of {}{default}", d.what, listed(choices)),
                )
            })?,
        };
        self.record(section, key, Value::String(chosen.to_string()));
        Ok(chosen)
    }

    /// A boolean with the table's default; records it.
    pub(super) fn boolean(&mut self, section: &str, key: &str) -> Result<bool, CaseError> {
        let d = def(section, key);
        let v = match self.raw(section, key) {
            None => match d.default {
                Default::Bool(b) => b,
                _ => return Err(Self::missing(section, key)),
            },
            Some(Value::Boolean(b)) => *b,
            Some(other) => {
                return Err(CaseError::WrongType {
                    key: full(section, key),
                    value: show(other),
                    expected: format!("true or false ({})", d.what),
                    found: other.type_str(),
                })
            }
        };
        self.record(section, key, Value::Boolean(v));
        Ok(v)
    }

    /// An array of finite real numbers; `None` when absent.
    pub(super) fn real_array(
        &self,
        section: &str,
        key: &str,
    ) -> Result<Option<Vec<f64>>, CaseError> {
        let Some(raw) = self.raw(section, key) else {
            return Ok(None);
        };
        let w = what(section, key);
        let wrong = || CaseError::WrongType {
            key: full(section, key),
            value: show(raw),
            expected: format!("an array of numbers ({w})"),
            found: raw.type_str(),
        };
        let Value::Array(items) = raw else {
            return Err(wrong());
        };
        let mut out = Vec::with_capacity(items.len());
        for (i, item) in items.iter().enumerate() {
            let v = match item {
                Value::Float(f) => *f,
                Value::Integer(n) => *n as f64,
                _ => return Err(wrong()),
            };
            if !v.is_finite() {
                return Err(not_allowed(
                    section,
                    key,
                    show(raw),
                    format!(
                        "element {} is {}; {w} must be finite numbers",
                        i + 1,
                        show(item)
                    ),
                ));
            }
            out.push(v);
        }
        Ok(Some(out))
    }

    /// An array of strings (element names); `None` when absent.
    pub(super) fn strings(
        &self,
        section: &str,
        key: &str,
    ) -> Result<Option<Vec<&'a str>>, CaseError> {
        let Some(raw) = self.raw(section, key) else {
            return Ok(None);
        };
        let wrong = || CaseError::WrongType {
            key: full(section, key),
            value: show(raw),
            expected: format!("an array of strings ({})", what(section, key)),
            found: raw.type_str(),
        };
        let Value::Array(items) = raw else {
            return Err(wrong());
        };
        items
            .iter()
            .map(|v| v.as_str().ok_or_else(wrong))
            .collect::<Result<Vec<_>, _>>()
            .map(Some)
    }

    /// Rejects a key of `section` that configuration `c` does not read (it would be silently
    /// ignored). `model_key` names the key that chose the model, for the message.
    pub(super) fn check_unused(
        &self,
        section: &str,
        c: &Context<'_>,
        model_key: &str,
    ) -> Result<(), CaseError> {
        for d in schema::keys_of(schema::section_name(section)) {
            let Some(raw) = self.raw(section, d.name) else {
                continue;
            };
            if d.used == Use::Always || d.used.reads(c) {
                continue;
            }
            let rule = match d.used {
                Use::Lateral => format!(
                    "{} applies only with {section}.lateral = true (a gear on bearings); this gear has lateral = false",
                    d.what
                ),
                Use::Energy if model_key.is_empty() => format!(
                    "{} applies only to a gear with a mesh of model = \"energy\" (or \"fourier\" fitted to it); no mesh of {section} uses the energy model",
                    d.what
                ),
                used => format!(
                    "{} applies only with {}; this case has {model_key} = \"{}\"{}",
                    d.what,
                    used.describe(model_key),
                    c.model,
                    if c.fit {
                        format!(" with {}", model_key.replace("model", "fourier_fit_harmonics"))
                    } else {
                        String::new()
                    }
                ),
            };
            return Err(not_allowed(section, d.name, show(raw), rule));
        }
        Ok(())
    }
}

/// `"a" | "b"`.
pub(super) fn listed(choices: &[&str]) -> String {
    choices
        .iter()
        .map(|c| format!("\"{c}\""))
        .collect::<Vec<_>>()
        .join(" | ")
}

fn expected_string(d: &KeyDef) -> String {
    match d.kind {
        Kind::Choice(c) => format!("a string, one of {}", listed(c)),
        Kind::Reference(kind) => format!("a string (the name of a {kind})"),
        _ => format!("a string ({})", d.what),
    }
}

/// Resolves a raw (structurally checked) case table of `format` into a [`Case`], recording every
/// resolved value in `r`.
pub(super) fn resolve(
    r: &mut Resolver<'_>,
    default_name: &str,
    format: Format,
) -> Result<Case, CaseError> {
    let name = r
        .string("case", "name")?
        .unwrap_or(default_name)
        .to_string();
    if name.trim().is_empty() {
        return Err(not_allowed(
            "case",
            "name",
            show(&Value::String(name)),
            "the name of the case must not be empty".into(),
        ));
    }
    r.record("case", "name", Value::String(name.clone()));
    match format {
        Format::Drivetrain => super::drivetrain::resolve(r, name),
        _ => super::pair::resolve(r, name),
    }
}

/// The `[simulation]` settings (but `initial_state`, which each format reads itself), for a
/// run whose output-grid mesh period is `mesh_period` [s].
pub(super) fn settings(
    r: &mut Resolver<'_>,
    dt: &crate::drivetrain::Drivetrain,
    mesh_period: f64,
    initial_state: InitialState,
) -> Result<SimulationSettings, CaseError> {
    let s = "simulation";
    let transient = r.real_def(s, "transient")?;
    let duration = r.real_def(s, "duration")?;
    let samples = r.integer_def(s, "samples_per_mesh_period")? as u32;
    let count = (duration * samples as f64 / mesh_period).round();
    let mesh_grid = r.raw(s, "signal_sample_rate").is_none();
    if mesh_grid && !(1.0..=MAX_OUTPUT_SAMPLES).contains(&count) {
        let why = if count < 1.0 {
            "no output sample"
        } else {
            "more than 50000000 output samples"
        };
        return Err(not_allowed(
            s,
            "duration",
            r.shown(s, "duration", duration),
            format!(
                "the kept window would hold {count} samples = round(duration·N/T_m) with N = {samples} samples per mesh period and T_m = {} s, which is {why}; change simulation.duration or simulation.samples_per_mesh_period",
                sig(mesh_period)
            ),
        ));
    }
    let rtol = r.real_def(s, "rtol")?;
    let atol = r.real_def(s, "atol")?;
    let method = r.choice(s, "method")?;
    let rk4_steps = r.integer_def(s, "rk4_steps_per_mesh_period")? as u32;
    let method = match method {
        "dopri5" => Method::Dopri5,
        "exact" => Method::Exact,
        "auto" => Method::Auto,
        _ => Method::Rk4 {
            steps_per_mesh_period: rk4_steps,
        },
    };
    let max_steps = r.integer_def(s, "max_steps")? as u64;
    let accelerations = r.boolean(s, "accelerations")?;
    let signal = super::signal::signal_settings(r, dt, mesh_period, duration, accelerations)?;
    if let Some(fs) = signal.sample_rate {
        check_acquisition_count(r, duration, fs)?;
    }
    Ok(SimulationSettings {
        transient,
        duration,
        samples_per_mesh_period: samples,
        initial_state,
        rtol,
        atol,
        method,
        max_steps,
        accelerations,
        signal,
    })
}

/// The kept window holds 1 … 5e7 samples of the acquisition grid, round(duration·f_s).
fn check_acquisition_count(r: &Resolver<'_>, duration: f64, fs: f64) -> Result<(), CaseError> {
    let count = (duration * fs).round();
    if (1.0..=MAX_OUTPUT_SAMPLES).contains(&count) {
        return Ok(());
    }
    let why = if count < 1.0 {
        "no output sample"
    } else {
        "more than 50000000 output samples"
    };
    Err(not_allowed(
        "simulation",
        "duration",
        r.shown("simulation", "duration", duration),
        format!(
            "the kept window would hold {count} samples = round(duration·f_s) with f_s = {} Hz (simulation.signal_sample_rate), which is {why}; change simulation.duration or simulation.signal_sample_rate",
            sig(fs)
        ),
    ))
}
