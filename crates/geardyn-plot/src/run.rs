//! The figures of one recorded run (`geardyn run --plots`): DTE time history, spectrum, phase
//! portrait and Poincaré map, from the core's [`RunAnalysis`].

use crate::figure::{Figure, Legend, Panels, PlotError, Series, Style};
use geardyn_core::simulation::Recorder;
use geardyn_core::sweep::single::RunAnalysis;
use std::path::Path;

/// Writes `time_history`, `spectrum`, `phase_portrait` and `poincare_map` (.svg and .png).
pub fn write_run_plots(dir: &Path, rec: &Recorder, a: &RunAnalysis) -> Result<(), PlotError> {
    let um = 1e6;
    let t: Vec<f64> = rec.samples().map(|s| s.t).collect();
    let d: Vec<f64> = rec.samples().map(|s| s.mesh.dte * um).collect();
    let v: Vec<f64> = rec.samples().map(|s| s.mesh.dte_rate).collect();
    let fm = a.summary.mesh_frequency_hz;
    if t.len() < 2 {
        return Ok(());
    }
    // Last five mesh periods for the zoom.
    let zoom_len = ((5.0 / fm) / (t[1] - t[0])).round() as usize;
    let z0 = t.len().saturating_sub(zoom_len.max(2));
    let full = Figure::new("DTE over the kept window", "time [s]", "DTE δ [µm]")
        .with_series(Series::line("", t.clone(), d.clone()));
    let zoom = Figure::new("last five mesh periods", "time [s]", "DTE δ [µm]")
        .with_series(Series::line("", t[z0..].to_vec(), d[z0..].to_vec()));
    Panels::stacked(vec![full, zoom]).save(&dir.join("time_history"))?;

    let orders: Vec<f64> = a.spectrum.frequency.iter().map(|f| f / fm).collect();
    let amps: Vec<f64> = a.spectrum.amplitude.iter().map(|x| x.abs() * um).collect();
    // Orders up to 6, with headroom past the sixth harmonic.
    let hi = orders.iter().position(|&o| o > 6.5).unwrap_or(orders.len());
    Figure::new(
        format!("DTE spectrum (f_m = {fm:.1} Hz)"),
        "frequency / mesh frequency [-]",
        "amplitude [µm]",
    )
    .with_log_y(true)
    .with_x_range(0.0, 6.5)
    .with_series(Series::line(
        "",
        orders[1..hi].to_vec(),
        amps[1..hi].to_vec(),
    ))
    .save(&dir.join("spectrum"))?;

    let (poincare_dte, poincare_rate): (Vec<f64>, Vec<f64>) = a
        .summary
        .stats
        .poincare
        .iter()
        .map(|p| (p[0] * um, p[1]))
        .unzip();
    Figure::new("phase portrait", "DTE δ [µm]", "DTE rate δ̇ [m/s]")
        .with_series(Series::line("trajectory", d.clone(), v.clone()).color(0))
        .with_series(
            Series::markers(
                format!("Poincaré ({})", a.summary.stats.period_test.section.name()),
                poincare_dte.clone(),
                poincare_rate.clone(),
            )
            .color(3),
        )
        .with_legend(Legend::Auto)
        .save(&dir.join("phase_portrait"))?;

    Figure::new(
        format!(
            "Poincaré map, once per {} period: {}",
            a.summary.stats.period_test.section.name(),
            a.summary.stats.period.period_label
        ),
        "DTE δ [µm]",
        "DTE rate δ̇ [m/s]",
    )
    .with_series(Series::new("", poincare_dte, poincare_rate, Style::Markers))
    .save(&dir.join("poincare_map"))?;
    Ok(())
}
