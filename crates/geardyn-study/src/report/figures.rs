//! The figures of the paper study (each saved as SVG and PNG by [`super::write_figures_and_data`]).

use super::{fam_name, rho_label, um, UM};
use crate::paper::{FamilyResult, RunResult, StudyResult};
use geardyn_plot::figure::{Figure, Legend, Panels, Series, Style};

/// Width of every report figure [px]: the HTML report's column holds it unscaled.
pub const WIDTH: u32 = 1080;
/// Height of one stacked panel [px].
const PANEL_H: u32 = 430;
/// Height of a figure's overall title [px].
const TITLE_H: u32 = 40;

fn stacked(figures: Vec<Figure>, panel_h: u32) -> Panels {
    let h = panel_h * figures.len() as u32 + TITLE_H;
    Panels::stacked(figures).with_size(WIDTH, h)
}

/// Fig. 3 / 4: DTE of every level, overlaid, and a zoom of 3 mesh periods around the largest
/// eccentric excursion of ρ_max.
pub(super) fn fig_levels(s: &StudyResult, fam: &FamilyResult, num: u32) -> Panels {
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
    .with_legend(Legend::Right);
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
    .with_legend(Legend::Right);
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
    stacked(vec![full, zoom], PANEL_H).with_title(format!(
        "Fig. {num}: {} eccentricity ρ{i}, case \"{}\"",
        fam_name(fam.family),
        s.case
    ))
}

pub(super) fn fmt_rev(n: f64) -> String {
    if (n - n.round()).abs() < 1e-9 {
        format!("{}", n.round())
    } else {
        format!("{n:.3}")
    }
}

/// Fig. 5 / 6: max and min DTE against β, with the ρ = 0 values for reference.
pub(super) fn fig_phases(s: &StudyResult, fam: &FamilyResult, num: u32) -> Panels {
    let i = fam.family.index();
    let beta: Vec<f64> = fam.phases.iter().map(|r| r.spec.phase_deg).collect();
    let rho = fam.phases[0].spec.eccentricity;
    let zero = &fam.levels[0];
    let panel = |what: &str, pick: fn(&RunResult) -> f64| {
        let y: Vec<f64> = fam.phases.iter().map(|r| pick(r) * UM).collect();
        // β is an angle: the reference spans the whole turn.
        let flat = vec![pick(zero) * UM; 2];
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
        .with_series(Series::line(format!("ρ{i} = 0 (reference)"), vec![0.0, 360.0], flat).color(1))
        // 0–360° with a little room, so that the markers at 0° are not cut by the axis.
        .with_x_range(-8.0, 368.0)
        .with_x_tick_step(60.0)
        .with_y_margin(0.15)
        .with_legend(Legend::Right)
    };
    stacked(
        vec![panel("max", |r| r.stats.max), panel("min", |r| r.stats.min)],
        PANEL_H,
    )
    .with_title(format!(
        "Fig. {num}: {}, {} revolutions, case \"{}\"",
        rho_label(fam.family, rho),
        fmt_rev(fam.revolutions),
        s.case
    ))
}

/// Figs. 5–6 as the paper draws them: bars of max and min DTE per β, both gears side by side.
pub(super) fn fig_bars(s: &StudyResult) -> Panels {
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
            .with_x_tick_step(60.0)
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
    let mut p = Panels::new(2)
        .with_title(format!(
            "Figs. 5–6 as bars (the paper's form), case \"{}\"",
            s.case
        ))
        .with_size(WIDTH, PANEL_H + TITLE_H);
    p.figures = figs;
    p
}

/// DTE spectra for ρ = 0 and ρ_max, overview and zoom around f_m, with the mesh harmonics and
/// the eccentric sidebands marked.
pub(super) fn fig_spectrum(s: &StudyResult) -> Panels {
    let fm = s.derived.mesh_frequency;
    let mut figs = Vec::new();
    for fam in &s.families {
        let i = fam.family.index();
        let fr = fam.rotation_frequency;
        // Half a mesh frequency of headroom past the last marked harmonic.
        let f_top = fm * (fam.lines.len() as f64 + 0.5);
        let name = fam_name(fam.family);
        figs.push(spectrum_panel(
            fam,
            format!("{name} eccentric: 0 – {} Hz", f_top.round()),
            (0.0, f_top),
        ));
        figs.push(spectrum_panel(
            fam,
            format!("{name} eccentric: zoom f_m ± 6 f_r{i} (f_r{i} = {fr:.2} Hz)"),
            (fm - 6.5 * fr, fm + 6.5 * fr),
        ));
    }
    stacked(figs, 380).with_title(format!(
        "DTE amplitude spectra (one-sided, rectangular window, whole revolutions), case \"{}\"",
        s.case
    ))
}

/// One spectrum panel of `fam` over `f_lo..f_hi` [Hz]: the DTE spectra of ρ = 0 and ρ_max on
/// a log axis six decades deep, the mesh harmonics and the sidebands k·f_m ± f_rot marked,
/// the legend outside the data.
fn spectrum_panel(fam: &FamilyResult, title: String, (f_lo, f_hi): (f64, f64)) -> Figure {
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
    let mut fig = Figure::new(title, "frequency f [Hz]", "DTE amplitude [µm]")
        .with_log_y(true)
        .with_x_range(f_lo, f_hi)
        .with_y_range(lo, peak * 5.0)
        .with_legend(Legend::Right);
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
}

/// The eccentric part δ_ρ − δ_0 for every non-zero level, per family.
pub(super) fn fig_eccentric(s: &StudyResult) -> Panels {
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
            .with_legend(Legend::Right);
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
    stacked(figs, PANEL_H).with_title(format!(
        "Eccentric part of the DTE, δ_ρ(t) − δ_0(t) on the same grid, case \"{}\"",
        s.case
    ))
}

/// Eccentric amplitude against ρ with the fits.
pub(super) fn fig_scaling(s: &StudyResult) -> Figure {
    let mut f = Figure::new(
        format!(
            "Eccentric part amplitude (max − min)/2 against ρ, case \"{}\"",
            s.case
        ),
        "eccentricity ρ [mm]",
        "amplitude of δ_ρ − δ_0 [µm]",
    )
    .with_size(WIDTH, 650)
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
