//! Output of the paper study: figures (SVG + PNG), the CSV data behind each, `study.json`,
//! `report.md` and `report.html`.
//!
//! The report text is built once as a list of [`Block`]s ([`text`]), written as Markdown and
//! rendered from that Markdown to HTML ([`render`]), so the two always say the same. Every
//! verdict in it is the [`Judgement`](super::paper::Judgement) computed in [`super::paper`];
//! nothing here decides anything. Figures are drawn by [`figures`], their data by [`data`].
//!
//! DTE is stored in metres in the CSV files and shown in µm in figures and tables.

use super::paper::{Eccentric, StudyResult};
use data::{csv_eccentric, csv_levels, csv_phases, csv_scaling, csv_spectrum};
use figures::{fig_bars, fig_eccentric, fig_levels, fig_phases, fig_scaling, fig_spectrum};
use geardyn_core::output::write_atomic;
use geardyn_plot::figure::{Figure, Panels, PlotError};
use rayon::prelude::*;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

pub use render::{md_cell, to_html, to_markdown, COLUMN_PX};
pub use text::{report_blocks, Block};

/// Why writing the report failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A figure could not be drawn or saved.
    #[error("figure {name}: {source}")]
    Plot {
        /// Figure stem.
        name: String,
        /// Why.
        source: PlotError,
    },
    /// A file could not be written.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        source: io::Error,
    },
}

/// The figure stems written (each as `.svg` and `.png`).
pub const FIGURES: [&str; 8] = [
    "fig3",
    "fig4",
    "fig5",
    "fig6",
    "spectrum",
    "eccentric_part",
    "scaling",
    "fig5_6_bars",
];

/// The CSV files written.
pub const CSVS: [&str; 7] = [
    "fig3.csv",
    "fig4.csv",
    "fig5.csv",
    "fig6.csv",
    "spectrum.csv",
    "eccentric_part.csv",
    "scaling.csv",
];

const UM: f64 = 1e6;

fn um(v: &[f64]) -> Vec<f64> {
    v.iter().map(|x| x * UM).collect()
}

fn fam_name(f: Eccentric) -> &'static str {
    match f {
        Eccentric::Pinion => "pinion",
        Eccentric::Gear => "gear",
    }
}

fn rho_label(f: Eccentric, rho: f64) -> String {
    format!("ρ{} = {} mm", f.index(), super::paper::fmt_g(rho * 1e3))
}

pub mod data;
pub mod figures;
pub mod render;
pub mod text;

enum Drawing {
    Panels(Panels),
    Figure(Figure),
}

/// Draws every figure and writes every CSV into `dir` (which must exist), in parallel.
/// `progress` is called once per file group written. Returns the paths written.
pub fn write_figures_and_data(
    s: &StudyResult,
    dir: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<PathBuf>, ReportError> {
    let (p, g) = (&s.families[0], &s.families[1]);
    let drawings: Vec<(&str, Drawing)> = vec![
        ("fig3", Drawing::Panels(fig_levels(s, p, 3))),
        ("fig4", Drawing::Panels(fig_levels(s, g, 4))),
        ("fig5", Drawing::Panels(fig_phases(s, p, 5))),
        ("fig6", Drawing::Panels(fig_phases(s, g, 6))),
        ("spectrum", Drawing::Panels(fig_spectrum(s))),
        ("eccentric_part", Drawing::Panels(fig_eccentric(s))),
        ("scaling", Drawing::Figure(fig_scaling(s))),
        ("fig5_6_bars", Drawing::Panels(fig_bars(s))),
    ];
    let mut written: Vec<PathBuf> = drawings
        .par_iter()
        .map(|(name, d)| {
            let stem = dir.join(name);
            let r = match d {
                Drawing::Panels(p) => p.save(&stem),
                Drawing::Figure(f) => f.save(&stem),
            };
            progress();
            r.map(|paths| paths.to_vec())
                .map_err(|source| ReportError::Plot {
                    name: name.to_string(),
                    source,
                })
        })
        .collect::<Result<Vec<_>, _>>()?
        .into_iter()
        .flatten()
        .collect();
    type CsvFn = fn(&mut dyn Write, &StudyResult) -> io::Result<()>;
    let csvs: Vec<(&str, CsvFn)> = vec![
        ("fig3.csv", |w, s| csv_levels(w, &s.families[0])),
        ("fig4.csv", |w, s| csv_levels(w, &s.families[1])),
        ("fig5.csv", |w, s| csv_phases(w, &s.families[0])),
        ("fig6.csv", |w, s| csv_phases(w, &s.families[1])),
        ("spectrum.csv", csv_spectrum),
        ("eccentric_part.csv", csv_eccentric),
        ("scaling.csv", csv_scaling),
    ];
    let more = csvs
        .par_iter()
        .map(|(name, f)| {
            let path = dir.join(name);
            write_atomic(&path, |w| f(w, s)).map_err(|source| ReportError::Io {
                path: path.clone(),
                source,
            })?;
            Ok(path)
        })
        .collect::<Result<Vec<_>, ReportError>>()?;
    progress();
    written.extend(more);
    let json = dir.join("study.json");
    let text = serde_json::to_string_pretty(s).map_err(|e| ReportError::Io {
        path: json.clone(),
        source: io::Error::other(e),
    })?;
    write_atomic(&json, |w| w.write_all(text.as_bytes())).map_err(|source| ReportError::Io {
        path: json.clone(),
        source,
    })?;
    written.push(json);
    Ok(written)
}

/// Writes `report.md` and `report.html` into `dir`; `wall_seconds` is the whole study's wall
/// time, if known. Returns the two paths.
pub fn write_report(
    s: &StudyResult,
    dir: &Path,
    wall_seconds: Option<f64>,
) -> Result<[PathBuf; 2], ReportError> {
    let blocks = report_blocks(s, wall_seconds);
    let md = dir.join("report.md");
    let html = dir.join("report.html");
    let title = format!("geardyn paper study — case \"{}\"", s.case);
    let markdown = to_markdown(&blocks);
    let rendered = to_html(&markdown, &title, dir);
    for (path, text) in [(&md, markdown), (&html, rendered)] {
        write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(|source| ReportError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok([md, html])
}
