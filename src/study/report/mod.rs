//! Output of the paper study: figures (SVG + PNG), the CSV data behind each, `study.json`,
//! `report.md` and `report.html`.
//!
//! The report text is built once as a list of [`Block`]s and rendered twice (Markdown and
//! HTML), so the two always say the same. Every verdict in it is the [`Judgement`] computed in
//! [`super::paper`]; nothing here decides anything.
//!
//! DTE is stored in metres in the CSV files and shown in µm in figures and tables.

use super::paper::{Eccentric, FamilyResult, RunResult, StudyResult, Verdict, WindowPolicy};
use crate::case::CaseFile;
use crate::output::plot::{Figure, Legend, Panels, PlotError, Series, Style};
use crate::output::write_atomic;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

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

// ---------------------------------------------------------------------------------------------
// Figures
// ---------------------------------------------------------------------------------------------

/// Fig. 3 / 4: DTE of every level, overlaid, and a zoom of 3 mesh periods around the largest
/// eccentric excursion of ρ_max.
fn fig_levels(s: &StudyResult, fam: &FamilyResult, num: u32) -> Panels {
    let i = fam.family.index();
    let mut full = Figure::new(
        format!(
            "DTE over {} {} revolutions",
            fmt_rev(fam.revolutions),
            fam_name(fam.family)
        ),
        "time t [s]",
        "DTE δ [µm]",
    )
    .with_legend(Legend::UpperRight);
    for (j, r) in fam.levels.iter().enumerate() {
        full = full.with_series(
            Series::line(
                rho_label(fam.family, r.spec.eccentricity),
                r.t.clone(),
                um(&r.dte),
            )
            .color(j),
        );
    }
    // Zoom: 3 mesh periods centred on the largest |δ_ρmax − δ0|.
    let (zero, top) = (&fam.levels[0], fam.levels.last().unwrap());
    let k = (0..top.dte.len())
        .max_by(|&a, &b| (top.dte[a] - zero.dte[a]).total_cmp(&(top.dte[b] - zero.dte[b])))
        .unwrap_or(0);
    let tm = s.derived.mesh_period;
    let t0 = (top.t[k] - 1.5 * tm).max(top.t[0]);
    let t1 = (t0 + 3.0 * tm).min(*top.t.last().unwrap());
    let mut zoom = Figure::new(
        format!(
            "Zoom: 3 mesh periods around the largest eccentric excursion (t = {:.4} s)",
            top.t[k]
        ),
        "time t [s]",
        "DTE δ [µm]",
    )
    .with_x_range(t0, t1)
    .with_legend(Legend::UpperRight);
    for (j, r) in fam.levels.iter().enumerate() {
        let (t, d): (Vec<f64>, Vec<f64>) =
            r.t.iter()
                .zip(&r.dte)
                .filter(|(t, _)| **t >= t0 && **t <= t1)
                .map(|(t, d)| (*t, d * UM))
                .unzip();
        zoom = zoom
            .with_series(Series::line(rho_label(fam.family, r.spec.eccentricity), t, d).color(j));
    }
    Panels::stacked(vec![full, zoom]).with_title(format!(
        "Fig. {num}: {} eccentricity ρ{i}, case \"{}\"",
        fam_name(fam.family),
        s.case
    ))
}

fn fmt_rev(n: f64) -> String {
    if (n - n.round()).abs() < 1e-9 {
        format!("{}", n.round())
    } else {
        format!("{n:.3}")
    }
}

/// Fig. 5 / 6: max and min DTE against β, with the ρ = 0 values for reference.
fn fig_phases(s: &StudyResult, fam: &FamilyResult, num: u32) -> Panels {
    let i = fam.family.index();
    let beta: Vec<f64> = fam.phases.iter().map(|r| r.spec.phase_deg).collect();
    let rho = fam.phases[0].spec.eccentricity;
    let zero = &fam.levels[0];
    let panel = |what: &str, pick: fn(&RunResult) -> f64| {
        let y: Vec<f64> = fam.phases.iter().map(|r| pick(r) * UM).collect();
        let flat = vec![pick(zero) * UM; beta.len()];
        Figure::new(
            format!("{what} DTE against β{i}"),
            format!("initial eccentricity phase β{i} [°]"),
            format!("{what} DTE [µm]"),
        )
        .with_series(
            Series::new(
                rho_label(fam.family, rho),
                beta.clone(),
                y,
                Style::LineMarkers,
            )
            .color(0),
        )
        .with_series(Series::line(format!("ρ{i} = 0 (reference)"), beta.clone(), flat).color(1))
        .with_x_range(-15.0, 420.0) // room on the right for the legend
        .with_legend(Legend::Auto)
    };
    Panels::stacked(vec![
        panel("max", |r| r.stats.max),
        panel("min", |r| r.stats.min),
    ])
    .with_title(format!(
        "Fig. {num}: {}, {} revolutions, case \"{}\"",
        rho_label(fam.family, rho),
        fmt_rev(fam.revolutions),
        s.case
    ))
}

/// Figs. 5–6 as the paper draws them: bars of max and min DTE per β, both gears side by side.
fn fig_bars(s: &StudyResult) -> Panels {
    let figs = s
        .families
        .iter()
        .map(|fam| {
            let i = fam.family.index();
            let beta: Vec<f64> = fam.phases.iter().map(|r| r.spec.phase_deg).collect();
            Figure::new(
                format!(
                    "{} eccentric, {}",
                    fam_name(fam.family),
                    rho_label(fam.family, fam.phases[0].spec.eccentricity)
                ),
                format!("β{i} [°]"),
                "DTE [µm]",
            )
            .with_series(
                Series::bars(
                    "max DTE",
                    beta.clone(),
                    fam.phases
                        .iter()
                        .map(|r| r.stats.max * UM)
                        .collect::<Vec<_>>(),
                )
                .color(0),
            )
            .with_series(
                Series::bars(
                    "min DTE",
                    beta,
                    fam.phases
                        .iter()
                        .map(|r| r.stats.min * UM)
                        .collect::<Vec<_>>(),
                )
                .color(1),
            )
            .with_y_range(
                0.0,
                fam.phases
                    .iter()
                    .map(|r| r.stats.max * UM)
                    .fold(0.0, f64::max)
                    * 1.3,
            )
            .with_legend(Legend::UpperRight)
        })
        .collect();
    let mut p = Panels::new(2).with_title(format!(
        "Figs. 5–6 as bars (the paper's form), case \"{}\"",
        s.case
    ));
    p.figures = figs;
    p
}

/// DTE spectra for ρ = 0 and ρ_max, overview and zoom around f_m, with the mesh harmonics and
/// the eccentric sidebands marked.
fn fig_spectrum(s: &StudyResult) -> Panels {
    let fm = s.derived.mesh_frequency;
    let mut figs = Vec::new();
    for fam in &s.families {
        let i = fam.family.index();
        let fr = fam.rotation_frequency;
        let rho = fam.levels.last().unwrap().spec.eccentricity;
        let peak = fam
            .spectra
            .iter()
            .flat_map(|sp| sp.amplitude.iter().skip(1))
            .fold(0.0f64, |m, a| m.max(*a))
            * UM;
        let lo = peak * 1e-6;
        let make = |title: String, f_hi: f64, f_lo: f64| {
            let mut fig = Figure::new(title, "frequency f [Hz]", "DTE amplitude [µm]")
                .with_log_y(true)
                .with_x_range(f_lo, f_hi)
                .with_y_range(lo, peak * 2.0)
                .with_legend(Legend::Auto);
            // ρ_max first, so that the ρ = 0 line stays visible on top of it.
            for (j, (sp, r)) in fam.spectra.iter().zip([0.0, rho]).enumerate().rev() {
                let (f, a): (Vec<f64>, Vec<f64>) = sp
                    .frequency
                    .iter()
                    .zip(&sp.amplitude)
                    .skip(1)
                    .filter(|(f, _)| **f >= f_lo && **f <= f_hi)
                    .map(|(f, a)| (*f, (a * UM).max(lo)))
                    .unzip();
                fig = fig.with_series(Series::line(rho_label(fam.family, r), f, a).color(j));
            }
            let (hf, ha): (Vec<f64>, Vec<f64>) = fam
                .lines
                .iter()
                .map(|l| (l.frequency, l.harmonic[1] * UM))
                .filter(|p| p.0 <= f_hi)
                .unzip();
            fig = fig.with_series(Series::markers("mesh harmonics k·f_m", hf, ha).color(2));
            let (sf, sa): (Vec<f64>, Vec<f64>) = fam
                .lines
                .iter()
                .flat_map(|l| {
                    [
                        (l.frequency - fr, l.lower_sideband[1]),
                        (l.frequency + fr, l.upper_sideband[1]),
                    ]
                })
                .filter(|p| p.0 <= f_hi && p.0 >= f_lo && p.1 * UM > lo)
                .map(|(f, a)| (f, a * UM))
                .unzip();
            fig.with_series(Series::markers(format!("sidebands k·f_m ± f_r{i}"), sf, sa).color(3))
        };
        figs.push(make(
            format!(
                "{} eccentric: 0 – {} Hz",
                fam_name(fam.family),
                (fm * (fam.lines.len() as f64 + 1.0)).round()
            ),
            fm * (fam.lines.len() as f64 + 1.0),
            0.0,
        ));
        figs.push(make(
            format!(
                "{} eccentric: zoom f_m ± 6 f_r{i} (f_r{i} = {:.2} Hz)",
                fam_name(fam.family),
                fr
            ),
            fm + 6.5 * fr,
            fm - 6.5 * fr,
        ));
    }
    let mut p = Panels::new(2).with_title(format!(
        "DTE one-sided amplitude spectra (rectangular window, whole revolutions), case \"{}\"",
        s.case
    ));
    p.figures = figs;
    p.size = Some((1920, 900));
    p
}

/// The eccentric part δ_ρ − δ_0 for every non-zero level, per family.
fn fig_eccentric(s: &StudyResult) -> Panels {
    let figs = s
        .families
        .iter()
        .map(|fam| {
            let zero = &fam.levels[0];
            let mut f = Figure::new(
                format!(
                    "{} eccentric ({} whole revolutions)",
                    fam_name(fam.family),
                    fmt_rev(fam.revolutions)
                ),
                "time t [s]",
                "δ_ρ − δ_0 [µm]",
            )
            .with_legend(Legend::UpperRight);
            // Largest ρ first, so that the smaller ones stay visible on top.
            for (j, r) in fam.levels.iter().enumerate().skip(1).rev() {
                let e: Vec<f64> = r
                    .dte
                    .iter()
                    .zip(&zero.dte)
                    .map(|(a, b)| (a - b) * UM)
                    .collect();
                f = f.with_series(
                    Series::line(rho_label(fam.family, r.spec.eccentricity), r.t.clone(), e)
                        .color(j),
                );
            }
            f
        })
        .collect();
    Panels::stacked(figs).with_title(format!(
        "Eccentric part of the DTE, δ_ρ(t) − δ_0(t) on the same grid, case \"{}\"",
        s.case
    ))
}

/// Eccentric amplitude against ρ with the fits.
fn fig_scaling(s: &StudyResult) -> Figure {
    let mut f = Figure::new(
        format!(
            "Eccentric part amplitude (max − min)/2 against ρ, case \"{}\"",
            s.case
        ),
        "eccentricity ρ [mm]",
        "amplitude of δ_ρ − δ_0 [µm]",
    )
    .with_legend(Legend::UpperLeft);
    for (j, fam) in s.families.iter().enumerate() {
        let i = fam.family.index();
        let x: Vec<f64> = fam.fit_parts.iter().map(|p| p.eccentricity * 1e3).collect();
        let y: Vec<f64> = fam.fit_parts.iter().map(|p| p.amplitude * UM).collect();
        f = f.with_series(
            Series::markers(format!("{} (ρ{i})", fam_name(fam.family)), x.clone(), y).color(j),
        );
        if let Some(fit) = fam.fit {
            let xs: Vec<f64> = (0..=50)
                .map(|k| k as f64 / 50.0 * x.last().copied().unwrap_or(1.0))
                .collect();
            let c = {
                // A = c ρ^p through the geometric means of the points.
                let n = fam.fit_parts.len() as f64;
                let mx = fam
                    .fit_parts
                    .iter()
                    .map(|p| p.eccentricity.ln())
                    .sum::<f64>()
                    / n;
                let my = fam.fit_parts.iter().map(|p| p.amplitude.ln()).sum::<f64>() / n;
                (my - fit.exponent * mx).exp()
            };
            let ys: Vec<f64> = xs
                .iter()
                .map(|r| c * (r * 1e-3).powf(fit.exponent) * UM)
                .collect();
            f = f
                .with_series(Series::line(format!("fit ∝ ρ^{:.3}", fit.exponent), xs, ys).color(j));
        }
    }
    f
}

// ---------------------------------------------------------------------------------------------
// CSV
// ---------------------------------------------------------------------------------------------

fn csv_levels(w: &mut dyn Write, fam: &FamilyResult) -> io::Result<()> {
    write!(w, "t_s")?;
    for r in &fam.levels {
        write!(
            w,
            ",dte_rho{}_{}mm_m",
            fam.family.index(),
            super::paper::fmt_g(r.spec.eccentricity * 1e3)
        )?;
    }
    writeln!(w)?;
    for k in 0..fam.levels[0].t.len() {
        write!(w, "{:.9e}", fam.levels[0].t[k])?;
        for r in &fam.levels {
            write!(w, ",{:.12e}", r.dte[k])?;
        }
        writeln!(w)?;
    }
    Ok(())
}

fn csv_phases(w: &mut dyn Write, fam: &FamilyResult) -> io::Result<()> {
    writeln!(
        w,
        "beta_deg,rho_m,dte_max_m,dte_min_m,dte_mean_m,dte_p2p_m,dte_rms_m"
    )?;
    for r in &fam.phases {
        let s = r.stats;
        writeln!(
            w,
            "{},{},{:.12e},{:.12e},{:.12e},{:.12e},{:.12e}",
            r.spec.phase_deg, r.spec.eccentricity, s.max, s.min, s.mean, s.p2p, s.rms
        )?;
    }
    Ok(())
}

fn csv_spectrum(w: &mut dyn Write, s: &StudyResult) -> io::Result<()> {
    writeln!(w, "family,rho_m,frequency_hz,amplitude_m")?;
    for fam in &s.families {
        for (sp, r) in fam
            .spectra
            .iter()
            .zip([0.0, fam.levels.last().unwrap().spec.eccentricity])
        {
            for (f, a) in sp.frequency.iter().zip(&sp.amplitude) {
                writeln!(w, "{},{},{:.6},{:.6e}", fam_name(fam.family), r, f, a)?;
            }
        }
    }
    Ok(())
}

fn csv_eccentric(w: &mut dyn Write, s: &StudyResult) -> io::Result<()> {
    write!(w, "family,t_s")?;
    let levels = &s.families[0].levels;
    for r in &levels[1..] {
        write!(
            w,
            ",e_rho_{}mm_m",
            super::paper::fmt_g(r.spec.eccentricity * 1e3)
        )?;
    }
    writeln!(w)?;
    for fam in &s.families {
        let zero = &fam.levels[0];
        for k in 0..zero.t.len() {
            write!(w, "{},{:.9e}", fam_name(fam.family), zero.t[k])?;
            for r in &fam.levels[1..] {
                write!(w, ",{:.6e}", r.dte[k] - zero.dte[k])?;
            }
            writeln!(w)?;
        }
    }
    Ok(())
}

fn csv_scaling(w: &mut dyn Write, s: &StudyResult) -> io::Result<()> {
    writeln!(w, "family,rho_m,amplitude_m,p2p_m,rms_m,rotation_line_m")?;
    for fam in &s.families {
        for p in &fam.fit_parts {
            writeln!(
                w,
                "{},{},{:.6e},{:.6e},{:.6e},{:.6e}",
                fam_name(fam.family),
                p.eccentricity,
                p.amplitude,
                p.stats.p2p,
                p.stats.rms,
                p.rotation_line
            )?;
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// Report text
// ---------------------------------------------------------------------------------------------

/// One block of the report.
#[derive(Debug, Clone)]
pub enum Block {
    /// Heading of level 1–3.
    Heading(u8, String),
    /// Paragraph (may contain `code` spans in backticks).
    Para(String),
    /// Table: header and rows.
    Table(Vec<String>, Vec<Vec<String>>),
    /// Image: file name and caption.
    Image(String, String),
}

fn f4(x: f64) -> String {
    format!("{x:.4}")
}

fn stats_row(label: String, r: &RunResult, ecc: Option<f64>) -> Vec<String> {
    let s = r.stats;
    vec![
        label,
        f4(s.min * UM),
        f4(s.max * UM),
        f4(s.mean * UM),
        f4(s.p2p * UM),
        f4(s.rms * UM),
        ecc.map_or("—".into(), |a| f4(a * UM)),
    ]
}

fn stats_header(first: &str) -> Vec<String> {
    [
        first,
        "min [µm]",
        "max [µm]",
        "mean [µm]",
        "p2p [µm]",
        "RMS [µm]",
        "eccentric part amplitude [µm]",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

fn verdict_badge(v: Verdict) -> String {
    match v {
        Verdict::Holds => "**holds**".into(),
        Verdict::HoldsApproximately => "**holds approximately**".into(),
        Verdict::DoesNotHold => "**does not hold**".into(),
    }
}

/// Which keys MODEL.md §5 (or a derived default) fixes where the paper is silent.
fn provenance(key: &str) -> &'static str {
    match key {
        "pinion.inertia" | "gear.inertia" => "MODEL.md §5: ½·m·r² on the pitch radius",
        "load.input_speed_rpm" => "MODEL.md §5: 3000 rpm",
        "mesh.damping_ratio" => "MODEL.md §5: ξ_m = 0.10",
        "bearings.stiffness" | "bearings.damping" => {
            "Table 1; MODEL.md §5: on x and y of both gears"
        }
        k if k.starts_with("bearings.") => "MODEL.md §5: per-axis value from the common one",
        "load.gravity" => "MODEL.md §5: 9.81 m/s², torque included",
        "simulation.initial_state" => "MODEL.md §5: static equilibrium at k̄",
        "simulation.transient" => "MODEL.md §5: 0.02 s discarded",
        "simulation.duration" => "MODEL.md §5 (the study rounds it up to whole revolutions)",
        "simulation.samples_per_mesh_period" => "MODEL.md §5: output grid",
        "load.output_torque" => "MODEL.md §2: T1·R2/R1 (derived)",
        "geometry.contact_ratio" => "MODEL.md §3: involute geometry (derived)",
        "geometry.addendum_coefficient" => "MODEL.md §3: h_a = 1",
        "mesh.model" => "paper: rectangular wave",
        "mesh.phase" => "paper: driven by ω1·t",
        "pinion.teeth"
        | "gear.teeth"
        | "pinion.mass"
        | "gear.mass"
        | "geometry.module"
        | "geometry.pressure_angle_deg"
        | "load.input_torque" => "Table 1",
        "mesh.single_tooth_stiffness" | "mesh.double_tooth_stiffness" => "paper §2",
        "mesh.backlash" => "paper eq. (2)",
        k if k.contains("eccentricity") => "set per run by the study",
        k if k.starts_with("simulation.") => "geardyn default",
        _ => "",
    }
}

fn show_value(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        toml::Value::Float(f) => super::paper::fmt_g(*f),
        other => other.to_string(),
    }
}

/// The report as blocks.
pub fn report_blocks(s: &StudyResult, wall_seconds: Option<f64>) -> Vec<Block> {
    let mut b = Vec::new();
    let d = &s.derived;
    b.push(Block::Heading(
        1,
        format!("geardyn paper study — case \"{}\"", s.case),
    ));
    b.push(Block::Para(format!(
        "Reproduction of \"Analysis of dynamic characteristics of gear systems with mass eccentricity\" (Figs. 3–6) with geardyn {}, from `{}`. {} runs{}. DTE values are in µm; the CSV files hold SI units (m, s, Hz).",
        env!("CARGO_PKG_VERSION"),
        s.source,
        s.runs,
        wall_seconds.map_or(String::new(), |w| format!(", wall time {w:.1} s for the whole study (runs, figures, report)"))
    )));

    // Verdicts first.
    b.push(Block::Heading(2, "The paper's claims".into()));
    let names = [
        "1. The larger the eccentricity, the larger the vibration amplitude.",
        "2. With ρ = 0 the DTE is a stable periodic motion.",
        "3. The initial eccentricity phase does not affect the maximum and minimum DTE.",
    ];
    let mut rows = Vec::new();
    for (n, j) in names.iter().zip(&s.claims) {
        rows.push(vec![n.to_string(), verdict_badge(j.verdict)]);
    }
    b.push(Block::Table(
        vec!["claim".into(), "verdict (both gears)".into()],
        rows,
    ));
    let t = s.tolerances;
    b.push(Block::Para(format!(
        "How the verdicts are computed (tolerances stated here, applied by code): \
claim 1 — the DTE peak-to-peak (p2p) and the eccentric part's p2p at ρ = 0, 1, 3 mm; a step smaller than {:.0e} × the ρ = 0 p2p counts as no change; *holds* if both rise at every step, *approximately* if the eccentric part rises and the DTE p2p does not fall. \
claim 2 — residual r = max_k |δ(t_k + T_m) − δ(t_k)| / p2p of the ρ = 0 run; *holds* if r ≤ {:.0e}, *approximately* if r ≤ {:.0e}. \
claim 3 — the spread over β of max DTE and of min DTE (ρ = 3 mm), the larger divided by how far the eccentricity moves the extremes at all (largest |max_β − max_0| or |min_β − min_0|); *holds* if ≤ {}, *approximately* if ≤ {}. \
The verdict over both gears is the weaker of the two.",
        t.claim1_change, t.claim2_holds, t.claim2_approx, t.claim3_holds, t.claim3_approx
    )));
    let mut rows = Vec::new();
    for fam in &s.families {
        for (c, j) in [(1, &fam.claim1), (2, &fam.claim2), (3, &fam.claim3)] {
            rows.push(vec![
                format!("{c}"),
                fam_name(fam.family).into(),
                j.verdict.text().into(),
                j.reason.clone(),
            ]);
        }
    }
    b.push(Block::Table(
        vec![
            "claim".into(),
            "eccentric gear".into(),
            "verdict".into(),
            "numbers".into(),
        ],
        rows,
    ));

    // Window.
    b.push(Block::Heading(2, "Windows".into()));
    let policy = match s.window {
        WindowPolicy::WholeRevolutions => "the smallest whole number of revolutions of the eccentric gear that covers `simulation.duration`",
        WindowPolicy::AsGiven => "`simulation.duration` as given (**not** rounded to whole revolutions; the claims need whole revolutions)",
    };
    let mut txt = format!(
        "Each family's kept window is {policy}, after the {} s transient. One pinion revolution is {} mesh periods, one gear revolution {}; with {} samples per mesh period the grid holds whole revolutions exactly, so the spectra need no window function. ",
        super::paper::fmt_g(s.resolved.get("simulation").and_then(|t| t.get("transient")).and_then(|v| v.as_float()).unwrap_or(f64::NAN)),
        pinion_teeth(s),
        gear_teeth(s),
        s.families[0].levels[0].t.len() as f64 / (s.families[0].window / d.mesh_period)
    );
    for fam in &s.families {
        let _ = write!(
            txt,
            "{} eccentric: {:.6} s = {} {} revolutions ({:.3} mesh periods, {} samples). ",
            fam_name(fam.family),
            fam.window,
            fmt_rev(fam.revolutions),
            fam_name(fam.family),
            fam.window / d.mesh_period,
            fam.levels[0].t.len()
        );
    }
    txt.push_str("In each family only that gear is eccentric (the other gear's ρ is set to 0).");
    b.push(Block::Para(txt));

    // Figures 3, 4.
    for (fam, num) in s.families.iter().zip([3, 4]) {
        b.push(Block::Heading(
            2,
            format!("Fig. {num}: {} eccentricity", fam_name(fam.family)),
        ));
        b.push(Block::Image(
            format!("fig{num}.png"),
            format!(
                "Fig. {num}: DTE for ρ{} = 0, 1, 3 mm; data in fig{num}.csv",
                fam.family.index()
            ),
        ));
        let mut rows = Vec::new();
        for (j, r) in fam.levels.iter().enumerate() {
            let ecc = if j == 0 {
                None
            } else {
                Some(fam.eccentric_parts[j - 1].amplitude)
            };
            rows.push(stats_row(
                rho_label(fam.family, r.spec.eccentricity),
                r,
                ecc,
            ));
        }
        b.push(Block::Table(stats_header("run"), rows));
    }
    // Figures 5, 6.
    for (fam, num) in s.families.iter().zip([5, 6]) {
        b.push(Block::Heading(
            2,
            format!("Fig. {num}: {} eccentricity phase", fam_name(fam.family)),
        ));
        b.push(Block::Image(
            format!("fig{num}.png"),
            format!(
                "Fig. {num}: max and min DTE against β{}; data in fig{num}.csv",
                fam.family.index()
            ),
        ));
        let zero = &fam.levels[0];
        let f_rot = fam.rotation_frequency;
        let mut rows = Vec::new();
        for r in &fam.phases {
            let e = super::paper::eccentric_part(r, zero, f_rot)
                .ok()
                .map(|p| p.amplitude);
            rows.push(stats_row(
                format!("β{} = {}°", fam.family.index(), r.spec.phase_deg),
                r,
                e,
            ));
        }
        b.push(Block::Table(
            stats_header(&rho_label(fam.family, fam.phases[0].spec.eccentricity)),
            rows,
        ));
        b.push(Block::Para(format!(
            "Claim 3 ({}): {} — {}",
            fam_name(fam.family),
            fam.claim3.verdict.text(),
            fam.claim3.reason
        )));
    }
    b.push(Block::Image(
        "fig5_6_bars.png".into(),
        "Figs. 5–6 drawn as the paper does (bars from 0): at this scale the extremes look equal"
            .into(),
    ));

    // Spectrum.
    b.push(Block::Heading(
        2,
        "DTE spectrum: mesh harmonics and eccentric sidebands".into(),
    ));
    b.push(Block::Image(
        "spectrum.png".into(),
        "One-sided amplitude spectra of the DTE for ρ = 0 and 3 mm; data in spectrum.csv".into(),
    ));
    for fam in &s.families {
        let i = fam.family.index();
        let rows = fam
            .lines
            .iter()
            .map(|l| {
                vec![
                    format!("{}", l.k),
                    format!("{:.1}", l.frequency),
                    format!("{:.4e}", l.harmonic[0] * UM),
                    format!("{:.4e}", l.harmonic[1] * UM),
                    format!(
                        "{:.3e} / {:.3e}",
                        l.lower_sideband[0] * UM,
                        l.upper_sideband[0] * UM
                    ),
                    format!(
                        "{:.3e} / {:.3e}",
                        l.lower_sideband[1] * UM,
                        l.upper_sideband[1] * UM
                    ),
                ]
            })
            .collect();
        b.push(Block::Para(format!(
            "{} eccentric, f_r{i} = {:.3} Hz, bin width {:.3} Hz:",
            fam_name(fam.family),
            fam.rotation_frequency,
            fam.spectra[0].bin_width()
        )));
        b.push(Block::Table(
            vec![
                "k".into(),
                "k·f_m [Hz]".into(),
                "A(k·f_m), ρ = 0 [µm]".into(),
                "A(k·f_m), ρ = 3 mm [µm]".into(),
                format!("A(k·f_m ∓ f_r{i}), ρ = 0 [µm]"),
                format!("A(k·f_m ∓ f_r{i}), ρ = 3 mm [µm]"),
            ],
            rows,
        ));
    }

    // Eccentric part.
    b.push(Block::Heading(2, "Eccentric part δ_ρ(t) − δ_0(t)".into()));
    b.push(Block::Image(
        "eccentric_part.png".into(),
        "The eccentric part of the DTE on the common grid; data in eccentric_part.csv".into(),
    ));
    let mut rows = Vec::new();
    for fam in &s.families {
        for p in &fam.eccentric_parts {
            rows.push(vec![
                format!(
                    "{} {}",
                    fam_name(fam.family),
                    rho_label(fam.family, p.eccentricity)
                ),
                f4(p.stats.min * UM),
                f4(p.stats.max * UM),
                f4(p.stats.mean * UM),
                f4(p.stats.p2p * UM),
                f4(p.stats.rms * UM),
                f4(p.amplitude * UM),
                f4(p.rotation_line * UM),
            ]);
        }
    }
    b.push(Block::Table(
        [
            "run",
            "min [µm]",
            "max [µm]",
            "mean [µm]",
            "p2p [µm]",
            "RMS [µm]",
            "amplitude (p2p/2) [µm]",
            "line at f_rot [µm]",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    ));

    // Scaling.
    b.push(Block::Heading(
        2,
        "How the eccentric effect scales with ρ".into(),
    ));
    b.push(Block::Image(
        "scaling.png".into(),
        "Amplitude of the eccentric part against ρ with the power-law fit; data in scaling.csv"
            .into(),
    ));
    let mut rows = Vec::new();
    for fam in &s.families {
        if let Some(f) = fam.fit {
            rows.push(vec![
                fam_name(fam.family).into(),
                format!("{:.4}", f.exponent),
                format!("{:.6}", f.exponent_r2),
                format!("{:.4}", f.slope * 1e3),
                format!("{:.6}", f.slope_r2),
            ]);
        }
    }
    b.push(Block::Table(
        [
            "eccentric gear",
            "exponent p (A ∝ ρ^p)",
            "R² (log–log)",
            "slope A/ρ [µm/mm]",
            "R² (line through 0)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    ));
    b.push(Block::Para(format!(
        "Fit levels ρ = {} mm; amplitude A = (max − min)/2 of δ_ρ − δ_0.",
        s.families[0]
            .fit_parts
            .iter()
            .map(|p| super::paper::fmt_g(p.eccentricity * 1e3))
            .collect::<Vec<_>>()
            .join(", ")
    )));

    // Resonances.
    b.push(Block::Heading(
        2,
        "Natural frequencies near mesh harmonics".into(),
    ));
    b.push(Block::Para(format!(
        "Modes of the pair linearised in contact at k̄ = {:.4e} N/m (ρ = 0): {}. Mesh frequency f_m = {:.1} Hz. Harmonics k·f_m within ±{:.0} % of a mode:",
        d.mean_mesh_stiffness,
        s.modes.iter().map(|(f, m)| format!("{f:.1} Hz (mesh energy share {m:.3})")).collect::<Vec<_>>().join(", "),
        d.mesh_frequency,
        s.resonance_band * 100.0
    )));
    let rows: Vec<Vec<String>> = s
        .near_resonances
        .iter()
        .map(|n| {
            vec![
                format!("{}", n.mode),
                format!("{:.1}", n.natural_frequency),
                format!("{:.3}", n.mesh_energy_fraction),
                format!("{}", n.k),
                format!("{:.1}", n.harmonic_frequency),
                format!("{:+.1} %", n.offset * 100.0),
            ]
        })
        .collect();
    if rows.is_empty() {
        b.push(Block::Para("None.".into()));
    } else {
        b.push(Block::Table(
            [
                "mode",
                "f_n [Hz]",
                "mesh energy share",
                "k",
                "k·f_m [Hz]",
                "offset (k·f_m − f_n)/f_n",
            ]
            .iter()
            .map(|s| s.to_string())
            .collect(),
            rows,
        ));
        b.push(Block::Para("A mode with a mesh energy share near 0 (a bearing mode with no mesh deflection) is hardly excited by the mesh; the share says how strongly the DTE excites it.".into()));
    }

    // Separation.
    b.push(Block::Heading(2, "Do the teeth separate?".into()));
    b.push(Block::Para(if s.crossings_total == 0 {
        format!(
            "No. Over all {} runs (transient included) the integrator located no crossing of |δ| = b0 = {} µm; the smallest DTE in any kept window is b0 + {:.4} µm.",
            s.runs,
            s.backlash * UM,
            s.min_contact_margin * UM
        )
    } else {
        let runs: Vec<String> = s
            .families
            .iter()
            .flat_map(|f| f.levels.iter().chain(&f.phases))
            .filter(|r| r.crossings_total > 0)
            .map(|r| format!("{} ({} crossings, {} in the window)", r.spec.label(), r.crossings_total, r.crossings_window))
            .collect();
        format!(
            "Yes: {} located crossings of |δ| = b0 = {} µm over all runs; smallest DTE − b0 = {:.4} µm. Runs: {}.",
            s.crossings_total,
            s.backlash * UM,
            s.min_contact_margin * UM,
            runs.join("; ")
        )
    }));
    let mut rows = Vec::new();
    for fam in &s.families {
        for r in fam.levels.iter().take(1).chain(fam.levels.last()) {
            rows.push(vec![
                r.spec.label(),
                format!("{:.2e}", r.mesh_period_residual),
                if r.revolution_residual.is_nan() {
                    "—".into()
                } else {
                    format!("{:.2e}", r.revolution_residual)
                },
                r.poincare.clone(),
            ]);
        }
    }
    b.push(Block::Para("Periodicity of the response (residual of a shift by one mesh period and by one revolution of the eccentric gear, relative to the DTE p2p; Poincaré section once per mesh period):".into()));
    b.push(Block::Table(
        [
            "run",
            "mesh-period residual",
            "revolution residual",
            "Poincaré (per T_m)",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect(),
        rows,
    ));

    // Parameters.
    b.push(Block::Heading(2, "Parameters".into()));
    b.push(Block::Para("Every key of the resolved base case (SI units; `_deg` in degrees, `_rpm` in rpm), with where its value comes from. A value that differs from `cases/paper.toml` is marked “(override)”.".into()));
    let paper = CaseFile::paper().resolved_table().ok();
    let mut rows = Vec::new();
    for (section, table) in &s.resolved {
        if let toml::Value::Table(t) = table {
            for (k, v) in t {
                let key = format!("{section}.{k}");
                let differs = paper
                    .as_ref()
                    .and_then(|p| p.get(section).and_then(|x| x.get(k)))
                    .is_some_and(|pv| pv != v);
                rows.push(vec![
                    format!("`{key}`"),
                    format!(
                        "{}{}",
                        show_value(v),
                        if differs { " (override)" } else { "" }
                    ),
                    provenance(&key).into(),
                ]);
            }
        }
    }
    b.push(Block::Table(
        vec!["key".into(), "value".into(), "source".into()],
        rows,
    ));
    b.push(Block::Para(format!(
        "Derived: base radii {:.4} / {:.4} mm, contact ratio {:.5}, mean stiffness k̄ = {:.5e} N/m, mean mesh damping {:.3} N·s/m, mesh frequency {:.1} Hz, rotation frequencies {:.3} / {:.3} Hz, static mesh force {:.2} N, static deflection {:.4} µm.",
        d.base_radius[0] * 1e3,
        d.base_radius[1] * 1e3,
        d.contact_ratio,
        d.mean_mesh_stiffness,
        d.mean_mesh_damping,
        d.mesh_frequency,
        d.rotation_frequency[0],
        d.rotation_frequency[1],
        d.static_mesh_force,
        d.static_deflection * UM
    )));
    b.push(Block::Para("Files: fig3–fig6, fig5_6_bars, spectrum, eccentric_part, scaling (.svg and .png); fig3.csv … fig6.csv, spectrum.csv, eccentric_part.csv, scaling.csv; study.json (every number above).".into()));
    b
}

fn pinion_teeth(s: &StudyResult) -> usize {
    (s.derived.rotation_period[0] / s.derived.mesh_period).round() as usize
}
fn gear_teeth(s: &StudyResult) -> usize {
    (s.derived.rotation_period[1] / s.derived.mesh_period).round() as usize
}

/// Markdown rendering.
pub fn to_markdown(blocks: &[Block]) -> String {
    let mut out = String::new();
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(out, "{} {}\n", "#".repeat(*l as usize), t);
            }
            Block::Para(t) => {
                let _ = writeln!(out, "{t}\n");
            }
            Block::Table(h, rows) => {
                let _ = writeln!(out, "| {} |", h.join(" | "));
                let _ = writeln!(out, "|{}", "---|".repeat(h.len()));
                for r in rows {
                    let _ = writeln!(out, "| {} |", r.join(" | ").replace('\n', " "));
                }
                out.push('\n');
            }
            Block::Image(f, c) => {
                let _ = writeln!(out, "![{c}]({f})\n");
            }
        }
    }
    out
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Inline markup of the HTML rendering: `code` and **bold**, after escaping.
fn inline(s: &str) -> String {
    let e = esc(s);
    let mut out = String::new();
    let mut code = false;
    for (i, part) in e.split('`').enumerate() {
        if i > 0 {
            out.push_str(if code { "</code>" } else { "<code>" });
            code = !code;
        }
        if code {
            out.push_str(part);
        } else {
            let mut bold = false;
            for (j, p) in part.split("**").enumerate() {
                if j > 0 {
                    out.push_str(if bold { "</b>" } else { "<b>" });
                    bold = !bold;
                }
                out.push_str(p);
            }
        }
    }
    out
}

/// HTML rendering (figures linked relative to the report, so the folder is self-contained).
pub fn to_html(blocks: &[Block], title: &str) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title>\n<style>body{{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.45}}table{{border-collapse:collapse;margin:1em 0;font-size:90%}}td,th{{border:1px solid #bbb;padding:3px 7px;text-align:left;vertical-align:top}}th{{background:#eee}}img{{max-width:100%;border:1px solid #ddd}}figure{{margin:1em 0}}figcaption{{font-size:90%;color:#444}}code{{background:#f4f4f4}}</style></head><body>\n",
        esc(title)
    );
    for b in blocks {
        match b {
            Block::Heading(l, t) => {
                let _ = writeln!(out, "<h{l}>{}</h{l}>", inline(t));
            }
            Block::Para(t) => {
                let _ = writeln!(out, "<p>{}</p>", inline(t));
            }
            Block::Table(h, rows) => {
                out.push_str("<table><tr>");
                for c in h {
                    let _ = write!(out, "<th>{}</th>", inline(c));
                }
                out.push_str("</tr>\n");
                for r in rows {
                    out.push_str("<tr>");
                    for c in r {
                        let _ = write!(out, "<td>{}</td>", inline(c));
                    }
                    out.push_str("</tr>\n");
                }
                out.push_str("</table>\n");
            }
            Block::Image(f, c) => {
                let _ = writeln!(
                    out,
                    "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{2}</figcaption></figure>",
                    esc(f),
                    esc(c),
                    inline(c)
                );
            }
        }
    }
    out.push_str("</body></html>\n");
    out
}

// ---------------------------------------------------------------------------------------------
// Writing
// ---------------------------------------------------------------------------------------------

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
        (
            "scaling",
            Drawing::Figure(fig_scaling(s).with_size(1100, 650)),
        ),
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
    for (path, text) in [
        (&md, to_markdown(&blocks)),
        (&html, to_html(&blocks, &title)),
    ] {
        write_atomic(path, |w| w.write_all(text.as_bytes())).map_err(|source| ReportError::Io {
            path: path.clone(),
            source,
        })?;
    }
    Ok([md, html])
}
