//! Plots of a run whose speed changes (a run-up, a ramp, a drive that settles): the speed of
//! every body and the torque of every motor and load against time (`speed_torque`), and for
//! each mesh the order map of its DTE against the speed of its driving gear with the mesh
//! orders and the natural frequencies marked (`order_map.<mesh>`); see
//! [`geardyn_core::analysis::order_map`] for how the map is made.
//!
//! A run counts as speed-changing when the driving gear of the grid mesh changes speed by more
//! than [`SPEED_CHANGE`] of its largest speed over the recorded window: the few per mille of
//! a steady run's vibration do not count, a run-up does.

use crate::figure::{Figure, Heatmap, Legend, Panels, PlotError, Series};
use geardyn_core::analysis::order_map::{OrderMap, Segmenting};
use geardyn_core::drivetrain::{Assembly, BodyRef};
use geardyn_core::output::timeseries::{value, Columns, Quantity};
use geardyn_core::simulation::{Recorder, Simulation};
use std::f64::consts::TAU;
use std::path::Path;

/// Relative speed change that makes a run speed-changing [-].
pub const SPEED_CHANGE: f64 = 0.05;

/// Highest mesh order shown on an order map.
const ORDERS: u32 = 3;

/// rad/s → rpm.
const RPM: f64 = 60.0 / TAU;

/// Speed [rpm] of body `body` (index in [`geardyn_core::drivetrain::Drivetrain::bodies`]) at every sample.
fn speed_rpm(a: &Assembly, rec: &Recorder, body: usize) -> Vec<f64> {
    rec.samples()
        .map(|s| value(a, &s, Quantity::Speed(body)) * RPM)
        .collect()
}

/// Body index of the driving gear of mesh `k`.
fn driver_body(a: &Assembly, k: usize) -> usize {
    let g = a.drivetrain.meshes[k].driver;
    a.drivetrain
        .bodies()
        .position(|b| b == BodyRef::Gear(g))
        .expect("a mesh's driver is a gear of the drivetrain")
}

/// True when the recorded speed of the grid mesh's driver changes by more than [`SPEED_CHANGE`].
pub fn speed_changes(a: &Assembly, rec: &Recorder) -> bool {
    let n = speed_rpm(a, rec, driver_body(a, a.drivetrain.grid_mesh));
    let (lo, hi) = n
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    n.len() > 1 && hi - lo > SPEED_CHANGE * hi.abs().max(lo.abs())
}

/// Writes `speed_torque` and one `order_map.<mesh>` per mesh (.svg and .png) into `dir`.
pub fn write_speed_plots(dir: &Path, sim: &Simulation, rec: &Recorder) -> Result<(), PlotError> {
    let a = &sim.assembly;
    let t: Vec<f64> = rec.times().to_vec();
    let columns = Columns::drivetrain(a);
    let series = |pick: fn(Quantity) -> bool, scale: f64| -> Vec<Series> {
        columns
            .0
            .iter()
            .filter(|c| pick(c.quantity))
            .enumerate()
            .map(|(i, c)| {
                let v = rec.samples().map(|s| value(a, &s, c.quantity) * scale);
                let label = c.name.split_once('.').map_or(&*c.name, |(_, n)| n);
                Series::line(label, t.clone(), v.collect::<Vec<f64>>()).color(i)
            })
            .collect()
    };
    let mut speed =
        Figure::new("speed of each body", "time [s]", "speed [rpm]").with_legend(Legend::Right);
    for s in series(|q| matches!(q, Quantity::Speed(_)), RPM) {
        speed = speed.with_series(s);
    }
    let mut torque = Figure::new("motor and load torques", "time [s]", "torque [N·m]")
        .with_legend(Legend::Right);
    let torques = series(
        |q| matches!(q, Quantity::MotorTorque(_) | Quantity::LoadTorque(_)),
        1.0,
    );
    let has_torques = !torques.is_empty();
    for s in torques {
        torque = torque.with_series(s);
    }
    let figures = if has_torques {
        vec![speed, torque]
    } else {
        vec![speed]
    };
    Panels::stacked(figures).save(&dir.join("speed_torque"))?;
    let naturals: Vec<f64> = a
        .natural_modes()
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| m.frequency)
        .collect();
    for k in 0..a.drivetrain.meshes.len() {
        if let Some(map) = order_map(sim, rec, k, &naturals)? {
            let name = &a.drivetrain.meshes[k].name;
            map.save(&dir.join(format!("order_map.{name}")))?;
        }
    }
    Ok(())
}

/// The order map of mesh `k`'s DTE, or `None` when the record is shorter than one segment.
fn order_map(
    sim: &Simulation,
    rec: &Recorder,
    k: usize,
    naturals: &[f64],
) -> Result<Option<Heatmap>, PlotError> {
    let a = &sim.assembly;
    let mesh = &a.drivetrain.meshes[k];
    let z = a.drivetrain.gears[mesh.driver].teeth as f64;
    let speed = speed_rpm(a, rec, driver_body(a, k));
    let dte: Vec<f64> = rec.samples().map(|s| s.meshes[k].dte).collect();
    let interval = sim.grid(0.0).interval;
    let top_rpm = speed.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    // Segments of ~16 mesh periods at the top speed (a power of two), an eighth of one apart.
    let per_mesh = 60.0 / (z * top_rpm.max(1e-9) * interval);
    let segment = ((16.0 * per_mesh).max(16.0) as usize).next_power_of_two();
    let cut = Segmenting {
        segment,
        hop: (segment / 8).max(1),
        columns: 160,
        max_hz: (ORDERS as f64 + 0.5) * z * top_rpm / 60.0,
    };
    let Ok(map) = OrderMap::of(&dte, &speed, interval, cut) else {
        return Ok(None);
    };
    if map.speed_rpm.len() < 2 || map.frequency_hz.len() < 2 {
        return Ok(None);
    }
    // Amplitude in dB re 1 nm, the top 60 dB shown.
    let db: Vec<f64> = map
        .amplitude
        .iter()
        .map(|v| 20.0 * (v.max(1e-30) / 1e-9).log10())
        .collect();
    let top = db.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let (n0, n1) = (map.speed_rpm[0], map.speed_rpm[map.speed_rpm.len() - 1]);
    let fmax = map.frequency_hz[map.frequency_hz.len() - 1];
    let mut h = Heatmap::new(
        format!("DTE order map of mesh {} ({} teeth driving)", mesh.name, z),
        format!("speed of {} [rpm]", a.drivetrain.gears[mesh.driver].name),
        "frequency [Hz]",
        map.speed_rpm.clone(),
        map.frequency_hz.clone(),
        db,
    )
    .with_colorbar_label("DTE amplitude [dB re 1 nm]")
    .with_value_range(top - 60.0, top);
    for j in 1..=ORDERS {
        let line = |n: f64| (n, j as f64 * z * n / 60.0);
        h = h.with_overlay(format!("{j}×f_m"), vec![line(n0), line(n1)]);
    }
    for &f in naturals.iter().filter(|&&f| f < fmax) {
        h = h.with_overlay(format!("{f:.0} Hz"), vec![(n0, f), (n1, f)]);
    }
    Ok(Some(h))
}
