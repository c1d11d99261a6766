//! `geardyn modes CASE`: natural frequencies and mode shapes of the linearised pair.

use super::{CaseArgs, CliError};
use crate::drivetrain::Assembly;

/// Arguments of `geardyn modes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (_, case, _) = args.case.resolve()?;
    let pair = case.pair_for("geardyn modes")?;
    let modes = Assembly::of_pair(pair).natural_modes();
    if args.json {
        let text =
            serde_json::to_string_pretty(&modes).map_err(|e| CliError::Failed(e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    println!(
        "Modes of {:?} linearised in contact at the mean mesh stiffness {:.5e} N/m, ρ = 0",
        case.name,
        pair.stiffness.mean()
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
        print!("{:>4} {:>12} {:>10.4}", i, freq, m.mesh_energy_fraction[0]);
        for v in &m.shape {
            print!(" {v:>11.4e}");
        }
        println!(" {:>11.4e}", m.dte_participation[0]);
    }
    Ok(())
}
