//! `geardyn modes CASE [--json]`: natural frequencies and mode shapes of the linearised pair.
//!
//! `--json` prints `{case, mean_mesh_stiffness_n_per_m, units, modes: [...]}`; each mode has
//! `frequency_hz`, `rigid_body`, `mesh_energy_fraction`, `dte_participation_m_per_sqrt_kg` and
//! `shape`, an object keyed by degree of freedom (`x1`, `y1`, `theta1`, `x2`, `y2`, `theta2`),
//! mass-normalised; `units` states the unit of every key.

use super::{CaseArgs, CliError};
use crate::dynamics::{natural_modes, NaturalMode, STATE_NAMES};
use serde::ser::{Serialize, SerializeMap, Serializer};

/// Arguments of `geardyn modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Print JSON instead of a table (unit-bearing keys, shapes keyed by degree of freedom).
    #[arg(long)]
    json: bool,
}

/// Name → value pairs serialised as an object in their order.
struct Ordered<V>(Vec<(&'static str, V)>);

impl<V: Serialize> Serialize for Ordered<V> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// The unit of each DOF of a mass-normalised shape.
fn shape_unit(dof: &str) -> &'static str {
    if dof.starts_with("theta") {
        "rad/√kg"
    } else {
        "m/√kg"
    }
}

#[derive(serde::Serialize)]
struct ModeJson {
    mode: usize,
    frequency_hz: f64,
    rigid_body: bool,
    mesh_energy_fraction: f64,
    dte_participation_m_per_sqrt_kg: f64,
    shape: Ordered<f64>,
}

#[derive(serde::Serialize)]
struct Units {
    mean_mesh_stiffness_n_per_m: &'static str,
    frequency_hz: &'static str,
    mesh_energy_fraction: &'static str,
    dte_participation_m_per_sqrt_kg: &'static str,
    shape: Ordered<&'static str>,
}

#[derive(serde::Serialize)]
struct ModesJson<'a> {
    case: &'a str,
    mean_mesh_stiffness_n_per_m: f64,
    units: Units,
    modes: Vec<ModeJson>,
}

fn modes_json<'a>(case: &'a crate::case::Case, modes: &[NaturalMode]) -> ModesJson<'a> {
    let dofs = &STATE_NAMES[..6];
    let units = Units {
        mean_mesh_stiffness_n_per_m: "N/m",
        frequency_hz: "Hz",
        mesh_energy_fraction: "- (share of the strain energy in the mesh spring)",
        dte_participation_m_per_sqrt_kg: "m/√kg (DTE per unit modal coordinate)",
        shape: Ordered(dofs.iter().map(|&d| (d, shape_unit(d))).collect()),
    };
    ModesJson {
        case: &case.name,
        mean_mesh_stiffness_n_per_m: case.pair.stiffness.mean(),
        units,
        modes: modes
            .iter()
            .enumerate()
            .map(|(i, m)| ModeJson {
                mode: i,
                frequency_hz: m.frequency,
                rigid_body: m.rigid_body,
                mesh_energy_fraction: m.mesh_energy_fraction,
                dte_participation_m_per_sqrt_kg: m.dte_participation,
                shape: Ordered(dofs.iter().copied().zip(m.shape).collect()),
            })
            .collect(),
    }
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (_, case, _) = args.case.resolve()?;
    let modes = natural_modes(&case.pair);
    if args.json {
        let text = serde_json::to_string_pretty(&modes_json(&case, &modes))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    print_table(&case, &modes);
    Ok(())
}

fn print_table(case: &crate::case::Case, modes: &[NaturalMode]) {
    println!(
        "Modes of {:?} linearised in contact at the mean mesh stiffness {:.5e} N/m, ρ = 0",
        case.name,
        case.pair.stiffness.mean()
    );
    println!("Shapes are mass-normalised; x, y in m/√kg, θ in rad/√kg. Mesh share: strain energy in the mesh spring.");
    println!(
        "{:>4} {:>12} {:>10} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11} {:>11}",
        "mode", "freq [Hz]", "mesh share", "x1", "y1", "θ1", "x2", "y2", "θ2", "δ/q [m]"
    );
    for (i, m) in modes.iter().enumerate() {
        let freq = if m.rigid_body {
            "rigid body".to_string()
        } else {
            format!("{:.3}", m.frequency)
        };
        print!("{:>4} {:>12} {:>10.4}", i, freq, m.mesh_energy_fraction);
        for v in m.shape {
            print!(" {v:>11.4e}");
        }
        println!(" {:>11.4e}", m.dte_participation);
    }
}
