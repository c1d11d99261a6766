//! The sweep's CSV tables (`points.csv`, `poincare.csv`), written and read back.
//!
//! Numbers are written in Rust's shortest round-trip form (`{}` for parameter values, `{:e}` for
//! results), so a row is a pure function of the point's result and re-reading gives the same f64.

use super::{PointResult, SweepSpec};
use std::path::Path;

/// The type the cells of a CSV column parse to (and its Parquet type, feature `parquet`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    /// Whole numbers (INT64).
    Int,
    /// Numbers in Rust's shortest round-trip form (DOUBLE).
    Float,
    /// Text (BYTE_ARRAY annotated as a UTF8 string).
    Text,
}

/// A column of a CSV table: its name, type and whether its cells may be empty (null in
/// Parquet).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct TableColumn {
    /// Header cell.
    pub name: String,
    /// What its cells hold.
    pub kind: Kind,
    /// Whether a cell may be empty.
    pub nullable: bool,
}

impl TableColumn {
    /// A column that is never empty.
    pub fn required(name: impl Into<String>, kind: Kind) -> Self {
        let name = name.into();
        Self {
            name,
            kind,
            nullable: false,
        }
    }

    /// A column whose cells may be empty.
    pub fn nullable(name: impl Into<String>, kind: Kind) -> Self {
        let name = name.into();
        Self {
            name,
            kind,
            nullable: true,
        }
    }
}

pub(super) const STATS: [&str; 20] = [
    "dte_min",
    "dte_max",
    "dte_mean",
    "dte_p2p",
    "dte_rms",
    "dte_std",
    "mesh_force_max",
    "dynamic_factor",
    "regime",
    "separated_fraction",
    "back_contact_fraction",
    "impacts",
    "impacts_per_mesh_period",
    "period",
    "period_mesh_periods",
    "period_pinion_revs",
    "period_gear_revs",
    "poincare_points",
    "steps",
    "error",
];

/// Column layout of a sweep.
pub(crate) struct Columns {
    keys: Vec<String>,
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
    } else {
        s.to_string()
    }
}

impl Columns {
    pub(crate) fn of(spec: &SweepSpec) -> Self {
        let mut keys = vec![spec.axis.key.clone()];
        if let Some(a) = &spec.axis2 {
            keys.push(a.key.clone());
        }
        Self { keys }
    }

    /// Column names of `points.csv`.
    pub(crate) fn names(&self) -> Vec<String> {
        let mut h = vec!["point".to_string(), "direction".into()];
        h.extend(self.keys.iter().cloned());
        h.push("mesh_frequency_hz".into());
        h.push("status".into());
        h.extend(STATS.iter().map(|s| s.to_string()));
        h
    }

    /// Column names of `poincare.csv`.
    pub(crate) fn poincare_names(&self) -> Vec<String> {
        let mut h = vec!["point".to_string(), "direction".into()];
        h.extend(self.keys.iter().cloned());
        h.push("dte".into());
        h.push("dte_rate".into());
        h
    }

    pub(crate) fn header(&self) -> String {
        self.names().join(",")
    }

    pub(crate) fn poincare_header(&self) -> String {
        self.poincare_names().join(",")
    }

    fn lead(&self, r: &PointResult) -> Vec<String> {
        let p = &r.point;
        let mut v = vec![
            p.index.to_string(),
            p.direction.name().to_string(),
            p.value.to_string(),
        ];
        if let Some(v2) = p.value2 {
            v.push(v2.to_string());
        }
        v
    }

    pub(crate) fn row(&self, r: &PointResult) -> String {
        let mut v = self.lead(r);
        v.push(format!("{:e}", r.mesh_frequency_hz));
        match &r.outcome {
            Ok((s, st)) => {
                v.push("ok".into());
                let d = &s.dte;
                for x in [
                    d.min,
                    d.max,
                    d.mean,
                    d.p2p,
                    d.rms,
                    d.std,
                    s.mesh_force_max,
                    s.dynamic_factor,
                ] {
                    v.push(format!("{x:e}"));
                }
                v.push(s.contact.regime.name().to_string());
                v.push(format!("{:e}", s.contact.separated_fraction));
                v.push(format!("{:e}", s.contact.back_contact_fraction));
                v.push(s.contact.impacts.to_string());
                v.push(format!("{:e}", s.contact.impacts_per_mesh_period));
                let per = &s.period;
                v.push(per.period_label.clone());
                v.push(
                    per.period_mesh_periods
                        .map_or(String::new(), |m| m.to_string()),
                );
                let revs = per.period_revolutions;
                v.push(revs.map_or(String::new(), |r| format!("{:e}", r.pinion)));
                v.push(revs.map_or(String::new(), |r| format!("{:e}", r.gear)));
                v.push(s.poincare_points.to_string());
                v.push(st.accepted_steps.to_string());
                v.push(String::new());
            }
            Err(e) => {
                v.push("failed".into());
                v.extend(std::iter::repeat_n(String::new(), STATS.len() - 1));
                v.push(csv_field(e));
            }
        }
        v.join(",")
    }

    pub(crate) fn poincare(&self, r: &PointResult) -> String {
        let lead = self.lead(r).join(",");
        let mut out = String::new();
        if let Ok((s, _)) = &r.outcome {
            for p in &s.poincare {
                out.push_str(&format!("{lead},{:e},{:e}\n", p[0], p[1]));
            }
        }
        out
    }
}

pub(crate) fn row_failed(row: &str) -> bool {
    row.contains(",failed,")
}

/// A CSV file read back: header and rows of fields (quotes removed).
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
    /// Column `name` as numbers (NaN where empty or not a number).
    pub fn numbers(&self, name: &str) -> Vec<f64> {
        match self.column(name) {
            Some(c) => self
                .rows
                .iter()
                .map(|r| r.get(c).and_then(|s| s.parse().ok()).unwrap_or(f64::NAN))
                .collect(),
            None => vec![f64::NAN; self.rows.len()],
        }
    }
    /// Column `name` as text.
    pub fn texts(&self, name: &str) -> Vec<String> {
        match self.column(name) {
            Some(c) => self
                .rows
                .iter()
                .map(|r| r.get(c).cloned().unwrap_or_default())
                .collect(),
            None => vec![String::new(); self.rows.len()],
        }
    }
}

pub(super) fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// Reads a CSV file written by geardyn.
pub fn read_table(path: &Path) -> std::io::Result<Table> {
    Ok(parse_table(&std::fs::read_to_string(path)?))
}

/// Parses the text of a CSV file written by geardyn.
pub fn parse_table(text: &str) -> Table {
    let mut lines = text.lines();
    let header = lines.next().map(split_csv).unwrap_or_default();
    let rows = lines.filter(|l| !l.is_empty()).map(split_csv).collect();
    Table { header, rows }
}
