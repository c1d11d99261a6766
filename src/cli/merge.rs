//! `geardyn merge DIR... --out DIR`: joins the folders of a sharded sweep.

use super::{finish_out, prepare_out, report, CliError};
use std::path::PathBuf;

/// Arguments of `geardyn merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Shard folders, each a finished `geardyn sweep --shard I/N` of the same sweep.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// Output folder for the merged sweep.
    #[cfg_attr(
        feature = "parquet",
        doc = "Gets points.parquet and poincare.parquet too (feature parquet)."
    )]
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Skip the plots.
    #[arg(long)]
    no_plots: bool,
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    // Checked first; a refused merge removes the folder again if it created it (OutputDir's drop).
    let out = prepare_out(&args.out, "merge")?;
    let failed = crate::sweep::merge(
        &args.dirs,
        out.path(),
        (!args.no_plots).then_some(crate::sweep::plots as crate::sweep::PlotHook),
    )
    .map_err(|e| match e {
        crate::sweep::SweepError::Mismatch(m) => CliError::Flag {
            flag: "DIR",
            value: args
                .dirs
                .iter()
                .map(|d| d.display().to_string())
                .collect::<Vec<_>>()
                .join(" "),
            reason: m,
        },
        e => CliError::Failed(e.to_string()),
    })?;
    finish_out(out)?;
    report(format_args!(
        "geardyn merge: {} folders → {}",
        args.dirs.len(),
        args.out.display()
    ));
    if failed > 0 {
        return Err(CliError::Failed(format!(
            "{failed} points failed; see the error column of points.csv"
        )));
    }
    Ok(())
}
