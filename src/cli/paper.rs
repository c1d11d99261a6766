//! `geardyn paper --out DIR`: the paper's whole study (Figs. 3–6, spectra, eccentric part,
//! scaling fit, verdicts on the three claims) as figures, CSV files and a report.

use super::{finish_out, prepare_out, quiet, report, CliError};
use crate::case::CaseFile;
use crate::study::paper::{run_study, StudyConfig, WindowPolicy};
use crate::study::report::{write_figures_and_data, write_report};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

const DEFAULT_CASE: &str = "cases/paper.toml";

/// Keys that every run of the study sets itself.
const STUDY_KEYS: [&str; 4] = [
    "pinion.eccentricity",
    "gear.eccentricity",
    "pinion.eccentricity_phase_deg",
    "gear.eccentricity_phase_deg",
];

/// Arguments of `geardyn paper`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder (created if missing; files in it are replaced atomically).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Base case file; the study sets the eccentricities, phases and window length itself.
    #[arg(long, value_name = "FILE", default_value = "cases/paper.toml")]
    case: PathBuf,
    /// Override a case key for every run: `--set section.key=value` (TOML value). Repeatable.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    set: Vec<String>,
    /// Window of each family: whole revolutions of the eccentric gear (the paper's claims need
    /// them) or `simulation.duration` exactly.
    #[arg(long, default_value = "whole-revolutions", value_parser = super::values::window())]
    window: WindowPolicy,
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let started = Instant::now();
    // The default case file is also built in, so the study runs from any folder.
    let mut base = if args.case.as_os_str() == DEFAULT_CASE && !args.case.exists() {
        CaseFile::paper()
    } else {
        CaseFile::read(&args.case)?
    };
    for assignment in &args.set {
        base.set(assignment)?;
        let key = assignment.split('=').next().unwrap_or("").trim();
        if STUDY_KEYS.contains(&key) {
            eprintln!(
                "warning: --set {key}: the study sets the eccentricities and their phases of every run itself; this override is replaced"
            );
        }
    }
    base.resolve()?.pair_for("geardyn paper")?;
    let mut config = StudyConfig::paper(base);
    config.window = args.window;
    let out = prepare_out(&args.out, "paper")?;

    let runs = 2 * (config.levels.len() + config.fit_levels.len() + config.phases_deg.len());
    let bar = if std::io::stderr().is_terminal() && !quiet() {
        ProgressBar::with_draw_target(Some(runs as u64 + 9), ProgressDrawTarget::stderr())
    } else {
        ProgressBar::hidden()
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} paper study [{bar:30}] {pos}/{len} {msg} ({elapsed})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_message("runs");
    let tick = || bar.inc(1);
    let result = run_study(&config, &tick).map_err(|e| CliError::Failed(e.to_string()))?;
    bar.set_length(result.runs as u64 + 9);
    bar.set_position(result.runs as u64);
    bar.set_message("figures");
    write_figures_and_data(&result, out.path(), &tick)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    let wall = started.elapsed().as_secs_f64();
    write_report(&result, out.path(), Some(wall)).map_err(|e| CliError::Failed(e.to_string()))?;
    finish_out(out)?;
    bar.finish_and_clear();
    let verdicts: Vec<String> = result
        .claims
        .iter()
        .enumerate()
        .map(|(i, j)| format!("claim {}: {}", i + 1, j.verdict.text()))
        .collect();
    report(format_args!(
        "geardyn paper: {} runs, {} → {} in {:.1} s",
        result.runs,
        verdicts.join(", "),
        args.out.join("report.html").display(),
        started.elapsed().as_secs_f64()
    ));
    Ok(())
}
