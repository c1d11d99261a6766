//! `geardyn check CASE [--json]`: validate and print the derived quantities.

use super::{CaseArgs, CliError};
use crate::dynamics::DerivedQuantities;
use serde::Serialize;

/// Arguments of `geardyn check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Print JSON instead of text: the case, its derived quantities (the `derived` block of
    /// summary.json) and the output window.
    #[arg(long)]
    json: bool,
}

/// `geardyn check --json`.
#[derive(Debug, Serialize)]
struct CheckJson<'a> {
    case: &'a str,
    source: &'a str,
    valid: bool,
    derived: DerivedQuantities,
    window: WindowJson,
}

/// The kept window the case asks for.
#[derive(Debug, Serialize)]
struct WindowJson {
    transient_s: f64,
    duration_s: f64,
    samples: u64,
    samples_per_mesh_period: u32,
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (file, case, _) = args.case.resolve()?;
    let s = &case.simulation;
    let samples = case.output_samples();
    if args.json {
        let json = CheckJson {
            case: &case.name,
            source: file.source(),
            valid: true,
            derived: DerivedQuantities::of(&case.pair),
            window: WindowJson {
                transient_s: s.transient,
                duration_s: s.duration,
                samples,
                samples_per_mesh_period: s.samples_per_mesh_period,
            },
        };
        let text =
            serde_json::to_string_pretty(&json).map_err(|e| CliError::Failed(e.to_string()))?;
        println!("{text}");
        return Ok(());
    }
    println!(
        "case {:?} ({}) is valid",
        case.name,
        args.case.case.display()
    );
    println!("{}", DerivedQuantities::of(&case.pair));
    println!(
        "window            {} s after a {} s transient: {samples} samples, {} per mesh period",
        s.duration, s.transient, s.samples_per_mesh_period
    );
    Ok(())
}
