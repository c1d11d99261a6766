//! `geardyn dataset SPEC --out DIR`: a labelled dataset — one record per run of a case over a
//! design of factors, with its labels, indicators and float32 signals (see
//! [`crate::dataset`] and docs/dataset.md).

use super::{finish_out, prepare_out, quiet, report, BatchArgs, CliError};
use crate::dataset::{self, Dataset, DatasetSpec, SpecError};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `geardyn dataset`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Dataset spec (TOML: base, [set], channels, [design], [factors], [severity]; see examples/dataset.toml).
    spec: PathBuf,
    /// Output folder: index.csv, dataset.json, records/NNNNN/<channel>.npy, records.journal, indicators.png (with the parquet feature also index.parquet, signals.parquet).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    batch: BatchArgs,
}

fn spec_error(e: SpecError) -> CliError {
    match e {
        SpecError::Case { key, source } => {
            CliError::Refused(format!("dataset spec {key}: {source}"))
        }
        e => CliError::Refused(e.to_string()),
    }
}

/// Reads the spec and its base case and checks them against each other.
fn dataset_of(args: &Args) -> Result<Dataset, CliError> {
    let spec = DatasetSpec::read(&args.spec).map_err(spec_error)?;
    let base = crate::case::CaseFile::read(&spec.base_path(&args.spec))?;
    Dataset::new(spec, base).map_err(spec_error)
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let ds = dataset_of(args)?;
    let shard = args.batch.checked_shard()?;
    let out = prepare_out(&args.out, "dataset")?;
    let bar = progress_bar();
    let started = Instant::now();
    let options = dataset::Options {
        shard,
        resume: args.batch.resume,
        threads: args.batch.threads,
    };
    let outcome = dataset::run(&ds, out.path(), &options, &|p| match p {
        dataset::Progress::Start { todo } => bar.set_length(todo as u64),
        dataset::Progress::Done(_) => bar.inc(1),
    })
    .map_err(|e| match e {
        crate::sweep::SweepError::Mismatch(m) => CliError::Flag {
            flag: "--resume",
            value: args.out.display().to_string(),
            reason: m,
        },
        e => CliError::Failed(e.to_string()),
    })?;
    bar.finish_and_clear();
    if !args.batch.no_plots {
        geardyn_plot::dataset::indicator_plot(out.path(), &outcome)
            .map_err(|e| CliError::Failed(format!("cannot draw indicators.png: {e}")))?;
    }
    finish_out(out)?;
    report(format_args!(
        "geardyn dataset: {} records ({} computed now, {} failed) in {:.2} s → {}",
        outcome.records,
        outcome.computed,
        outcome.failed,
        started.elapsed().as_secs_f64(),
        args.out.display()
    ));
    if outcome.failed > 0 {
        return Err(CliError::Failed(format!(
            "{} of {} records failed; their errors are in the error column of index.csv",
            outcome.failed, outcome.records
        )));
    }
    Ok(())
}

/// A progress bar over the records this run computes (hidden with `--quiet`).
fn progress_bar() -> ProgressBar {
    let bar = if quiet() {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(0)
    };
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} records, {per_sec}, {eta} left {msg}")
            .expect("template is valid"),
    );
    bar
}
