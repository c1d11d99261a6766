//! The steady-state analysis of each mesh of a drivetrain run (`summary.json` →
//! `meshes.<mesh>.steady_state`): its contact regime from its own contact record and located
//! impacts, its dynamic factor against its own static force, the DTE spectrum in orders of its
//! own mesh frequency and of its two gears' speeds, and the period of the response counted in
//! its own mesh periods.
//!
//! A drivetrain's steady response has one period for all its signals; the Poincaré search runs
//! on the grid mesh ([`super::steady`]). A period of `p` grid-mesh periods is `p·f_k/f_grid`
//! periods of mesh `k` (f the nominal mesh frequencies); it is reported so, rounded when it is
//! within 10⁻⁹ of a whole number (gear trains have rational ratios, so it often is).

use super::single::OrderAmplitude;
use crate::analysis::{
    amplitude_spectrum, AnalysisError, ContactCounts, ContactStatistics, Spectrum, Window,
};
use crate::mesh::Contact;
use crate::simulation::{Recorder, Simulation};
use serde::Serialize;

/// A spectral peak of a mesh's DTE.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MeshPeak {
    /// Frequency [Hz].
    pub frequency_hz: f64,
    /// In orders of this mesh's frequency [-].
    pub mesh_order: f64,
    /// In orders of the driving gear's speed [-].
    pub driver_order: f64,
    /// In orders of the driven gear's speed [-].
    pub driven_order: f64,
    /// Amplitude [m].
    pub amplitude_m: f64,
}

/// `meshes.<mesh>.steady_state`.
#[derive(Debug, Clone, Serialize)]
pub struct MeshSteadyState {
    /// Contact regime, separated and back-flank fractions, located impacts of this mesh.
    pub contact: ContactStatistics,
    /// Largest mesh force over this mesh's static force [-] (NaN without a static state).
    pub dynamic_factor: f64,
    /// The response's period in this mesh's periods (periodic responses only; set with the
    /// grid mesh's period search).
    pub period_mesh_periods: Option<f64>,
    /// Driving gear's rotation frequency [Hz].
    pub driver_frequency_hz: f64,
    /// Driven gear's rotation frequency [Hz].
    pub driven_frequency_hz: f64,
    /// DTE amplitudes at this mesh's orders ½, 1, 3/2, 2, 3, 4.
    pub mesh_orders: Vec<OrderAmplitude>,
    /// The ten largest local peaks of this mesh's DTE spectrum, largest first.
    pub peaks: Vec<MeshPeak>,
}

/// Orders of the mesh frequency reported in `mesh_orders`.
pub const REPORTED_ORDERS: [f64; 6] = [0.5, 1.0, 1.5, 2.0, 3.0, 4.0];

impl MeshSteadyState {
    /// The analysis of mesh `k` of `sim` over the recorded window `rec`, with nominal mesh
    /// frequency `fm` [Hz] and static mesh force `static_force` [N].
    pub fn of(
        sim: &Simulation,
        rec: &Recorder,
        k: usize,
        fm: f64,
        static_force: f64,
    ) -> Result<Self, AnalysisError> {
        let dt = &sim.assembly.drivetrain;
        let m = &dt.meshes[k];
        let interval = sim.grid(0.0).interval;
        let contact = contact_of(rec, k, interval, 1.0 / fm)?;
        let dte: Vec<f64> = rec.samples().map(|s| s.meshes[k].dte).collect();
        let force_max = rec
            .samples()
            .map(|s| s.meshes[k].force)
            .fold(f64::NEG_INFINITY, f64::max);
        let spectrum = amplitude_spectrum(&dte, interval, Window::Rectangular)?;
        let (f_a, f_b) = (
            fm / dt.gears[m.driver].teeth as f64,
            fm / dt.gears[m.driven].teeth as f64,
        );
        Ok(MeshSteadyState {
            contact,
            dynamic_factor: if static_force != 0.0 && static_force.is_finite() {
                force_max / static_force
            } else {
                f64::NAN
            },
            period_mesh_periods: None,
            driver_frequency_hz: f_a,
            driven_frequency_hz: f_b,
            mesh_orders: mesh_orders(&spectrum, fm),
            peaks: spectrum
                .local_peaks(0.0)
                .into_iter()
                .take(10)
                .map(|(f, a)| MeshPeak {
                    frequency_hz: f,
                    mesh_order: f / fm,
                    driver_order: f / f_a,
                    driven_order: f / f_b,
                    amplitude_m: a,
                })
                .collect(),
        })
    }

    /// Sets the period from the grid mesh's: `grid_periods` periods of the grid mesh (frequency
    /// `f_grid`) in this mesh's periods (frequency `fm`).
    pub fn set_period(&mut self, grid_periods: Option<u64>, f_grid: f64, fm: f64) {
        self.period_mesh_periods = grid_periods.map(|p| {
            let v = p as f64 * fm / f_grid;
            if (v - v.round()).abs() < 1e-9 * v.max(1.0) {
                v.round()
            } else {
                v
            }
        });
    }
}

/// Amplitudes at [`REPORTED_ORDERS`] of `fm` (nearest bin; orders above Nyquist left out).
pub fn mesh_orders(spectrum: &Spectrum, fm: f64) -> Vec<OrderAmplitude> {
    let df = spectrum.bin_width();
    REPORTED_ORDERS
        .iter()
        .filter_map(|&o| {
            let k = (o * fm / df).round() as usize;
            (k < spectrum.amplitude.len()).then(|| OrderAmplitude {
                mesh_order: o,
                frequency_hz: spectrum.frequency[k],
                amplitude_m: spectrum.amplitude[k],
            })
        })
        .collect()
}

/// Contact statistics of mesh `k`: flank fractions from its sampled record, impacts from its
/// located crossings inside the window (a separated mesh striking a flank).
fn contact_of(
    rec: &Recorder,
    k: usize,
    interval: f64,
    mesh_period: f64,
) -> Result<ContactStatistics, AnalysisError> {
    let mut counts = ContactCounts::default();
    for s in rec.samples() {
        match s.meshes[k].contact {
            Contact::Drive => counts.drive += 1,
            Contact::Separated => counts.separated += 1,
            Contact::Back => counts.back += 1,
        }
    }
    let start = rec.times().first().copied().unwrap_or(0.0);
    for e in rec
        .events
        .iter()
        .filter(|e| e.mesh == k && e.t >= start && e.before == Contact::Separated)
    {
        match e.after {
            Contact::Drive => counts.drive_impacts += 1,
            Contact::Back => counts.back_impacts += 1,
            Contact::Separated => {}
        }
    }
    let duration = rec.len() as f64 * interval;
    ContactStatistics::from_counts(counts, duration, mesh_period)
}
