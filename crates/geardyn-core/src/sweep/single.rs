//! Steady-state analysis of one recorded run (`geardyn run`): the streamed statistics of
//! [`SteadySink`] plus the DTE spectrum in Hz and in orders of the mesh and of each shaft, and
//! the files that show them (the plots are the `geardyn` crate's).

use super::steady::{PeriodTest, SteadySink, SteadyState};
use crate::analysis::{amplitude_spectrum, AnalysisError, Spectrum, Window};
use crate::output::float::push_exp;
use crate::simulation::{Recorder, SampleSink, Simulation};
use serde::Serialize;
use std::io::{self, Write};

/// Amplitude of the DTE at one order of the mesh frequency.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OrderAmplitude {
    /// Order of the mesh frequency [-] (0.5 is the first subharmonic).
    pub mesh_order: f64,
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// Amplitude of the nearest bin [m].
    pub amplitude_m: f64,
}

/// Largest spectral line.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Peak {
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// In orders of the mesh frequency [-].
    pub mesh_order: f64,
    /// In orders of the pinion speed [-].
    pub pinion_order: f64,
    /// In orders of the gear speed [-].
    pub gear_order: f64,
    /// Amplitude [m].
    pub amplitude_m: f64,
}

/// `summary.json` → `steady_state`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSteadyState {
    /// Streamed statistics (regime, period, dynamic factor, …).
    #[serde(flatten)]
    pub stats: SteadyState,
    /// Mesh frequency f_m [Hz].
    pub mesh_frequency_hz: f64,
    /// Pinion rotation frequency f_1 [Hz].
    pub pinion_frequency_hz: f64,
    /// Gear rotation frequency f_2 [Hz].
    pub gear_frequency_hz: f64,
    /// Spectrum bin width [Hz].
    pub spectrum_resolution_hz: f64,
    /// DTE amplitudes at mesh orders ½, 1, 3/2, 2, 3, 4.
    pub mesh_orders: Vec<OrderAmplitude>,
    /// The ten largest local peaks, largest first.
    pub peaks: Vec<Peak>,
}

/// The steady state of a recorded run and its DTE spectrum.
pub struct RunAnalysis {
    /// For `summary.json`.
    pub summary: RunSteadyState,
    /// Rectangular-window amplitude spectrum of δ over the kept window (whole mesh periods).
    pub spectrum: Spectrum,
}

/// Analyses a run of `sim` started at t = 0 and recorded in `rec`.
pub fn analyse_run(
    sim: &Simulation,
    rec: &Recorder,
    test: PeriodTest,
) -> Result<RunAnalysis, AnalysisError> {
    let mut sink = SteadySink::new(sim, 0.0, test);
    for (k, s) in rec.samples().enumerate() {
        sink.sample(k, &s);
    }
    for e in &rec.events {
        sink.contact_event(e.mesh, e.t, e.dte, e.before, e.after);
    }
    let stats = sink.finish().map_err(|_| AnalysisError::Empty {
        what: "kept window",
    })?;
    let grid = sim.grid(0.0);
    let spectrum = amplitude_spectrum(&rec.dte(), grid.interval, Window::Rectangular)?;
    let fm = sim.mesh_frequency();
    let (za, zb) = sim.grid_mesh_teeth();
    let (f1, f2) = (fm / za as f64, fm / zb as f64);
    let df = spectrum.bin_width();
    let mesh_orders = super::per_mesh::mesh_orders(&spectrum, fm);
    let peaks = spectrum
        .local_peaks(0.0)
        .into_iter()
        .take(10)
        .map(|(f, a)| Peak {
            frequency_hz: f,
            mesh_order: f / fm,
            pinion_order: f / f1,
            gear_order: f / f2,
            amplitude_m: a,
        })
        .collect();
    Ok(RunAnalysis {
        summary: RunSteadyState {
            stats,
            mesh_frequency_hz: fm,
            pinion_frequency_hz: f1,
            gear_frequency_hz: f2,
            spectrum_resolution_hz: df,
            mesh_orders,
            peaks,
        },
        spectrum,
    })
}

/// `spectrum.csv`: `frequency_hz,mesh_order,pinion_order,gear_order,amplitude_m`.
pub fn write_spectrum_csv(w: &mut dyn Write, a: &RunAnalysis) -> io::Result<()> {
    writeln!(w, "{}", SPECTRUM_COLUMNS.join(","))?;
    let mut line = Vec::with_capacity(128);
    for (f, amp) in a.spectrum.frequency.iter().zip(&a.spectrum.amplitude) {
        line.clear();
        for (i, x) in spectrum_row(a, *f, *amp).into_iter().enumerate() {
            if i > 0 {
                line.push(b',');
            }
            push_exp(&mut line, x);
        }
        line.push(b'\n');
        w.write_all(&line)?;
    }
    Ok(())
}

/// The columns of `spectrum.csv`.
pub const SPECTRUM_COLUMNS: [&str; 5] = [
    "frequency_hz",
    "mesh_order",
    "pinion_order",
    "gear_order",
    "amplitude_m",
];

/// One row of `spectrum.csv`: the bin at `f` [Hz] with amplitude `amp` [m], its frequency in
/// orders of the mesh, the pinion and the gear.
#[inline]
pub fn spectrum_row(a: &RunAnalysis, f: f64, amp: f64) -> [f64; 5] {
    let s = &a.summary;
    [
        f,
        f / s.mesh_frequency_hz,
        f / s.pinion_frequency_hz,
        f / s.gear_frequency_hz,
        amp,
    ]
}

/// `poincare.csv` of a run: `section,k,dte,dte_rate`.
pub fn write_poincare_csv(w: &mut dyn Write, a: &RunAnalysis) -> io::Result<()> {
    writeln!(w, "section,k,dte,dte_rate")?;
    let name = a.summary.stats.period_test.section.name();
    for (k, p) in a.summary.stats.poincare.iter().enumerate() {
        writeln!(w, "{name},{k},{:e},{:e}", p[0], p[1])?;
    }
    Ok(())
}
