//! `geardyn run CASE --out DIR`: one simulation, written as `timeseries.csv`, `summary.json`
//! (with its steady-state analysis), `spectrum.csv`, `poincare.csv` and, with `--plots`, the
//! time history, spectrum, phase portrait and Poincaré map as SVG and PNG.

use super::{finish_out, prepare_out, report, CaseArgs, CliError};
use crate::output::{summary::RunSummary, timeseries, write_atomic};
use crate::simulation::{Recorder, Simulation};
use crate::sweep::single::{analyse_run, write_poincare_csv, write_run_plots, write_spectrum_csv};
use crate::sweep::steady::{PeriodTest, Section};
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `geardyn run`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    case: CaseArgs,
    /// Output folder (created if missing; files in it are replaced atomically).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Poincaré section: once per mesh period, pinion or gear revolution.
    #[arg(long, value_enum, default_value = "mesh")]
    section: Section,
    /// Relative part of the period tolerance, × the spread of δ and δ̇ over the section (added to
    /// a noise floor of 10 × the integrator's tolerance).
    #[arg(long, default_value_t = 1e-3)]
    period_tol: f64,
    /// Largest period detected, in section periods [default: the longest the case can have —
    /// z_i mesh periods for an eccentric gear i, lcm(z1, z2) for two — and at least 16].
    #[arg(long)]
    max_period: Option<usize>,
    /// Also draw time_history, spectrum, phase_portrait and poincare_map (.svg, .png; ~1 s).
    #[arg(long)]
    plots: bool,
    /// Write the output even if it is larger than 1 GB.
    #[arg(long)]
    force: bool,
}

/// Outputs larger than this [bytes] need `--force`.
const LARGE_OUTPUT: u64 = 1_000_000_000;

/// Refuses a run whose `timeseries.csv` would be enormous, unless `--force`.
fn check_output_size(case: &crate::case::Case, force: bool) -> Result<(), CliError> {
    let rows = case.output_samples();
    let columns = timeseries::header().split(',').count();
    let bytes = timeseries::estimated_csv_bytes(rows, columns);
    if bytes <= LARGE_OUTPUT || force {
        return Ok(());
    }
    let memory = rows.saturating_mul(std::mem::size_of::<crate::simulation::Sample>() as u64);
    Err(CliError::Refused(format!(
        "the run would write about {} of timeseries.csv ({rows} samples × {columns} columns) and \
         hold about {} of samples in memory; pass --force to write it anyway, or shorten \
         simulation.duration ({} s) or lower simulation.samples_per_mesh_period ({})",
        human_bytes(bytes),
        human_bytes(memory),
        case.simulation.duration,
        case.simulation.samples_per_mesh_period
    )))
}

/// `4.0 MB`, `2.1 GB`.
fn human_bytes(b: u64) -> String {
    let b = b as f64;
    match b {
        _ if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        _ if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        _ => format!("{:.0} kB", b / 1e3),
    }
}

pub(super) fn execute(args: &Args) -> Result<(), CliError> {
    let (file, case, resolved) = args.case.resolve()?;
    if !(args.period_tol.is_finite() && args.period_tol >= 0.0) {
        return Err(CliError::Flag {
            flag: "--period-tol",
            value: args.period_tol.to_string(),
            reason: "a finite number ≥ 0".into(),
        });
    }
    if args.max_period == Some(0) {
        return Err(CliError::Flag {
            flag: "--max-period",
            value: "0".into(),
            reason: "at least 1".into(),
        });
    }
    check_output_size(&case, args.force)?;
    let out = prepare_out(&args.out, "run")?;
    let sim = Simulation::new(&case.pair, &case.simulation);
    let started = Instant::now();
    let mut rec = Recorder::default();
    let end = sim.run(&mut rec)?;
    let wall = started.elapsed().as_secs_f64();
    let test = PeriodTest {
        section: args.section,
        max_period: args.max_period,
        rel_tol: args.period_tol,
    };
    let analysis = analyse_run(&sim, &rec, test)
        .map_err(|e| CliError::Failed(format!("cannot analyse the run: {e}")))?;
    let summary = RunSummary::new(&case, file.source(), &resolved, &sim, &rec, &end, wall)
        .map_err(|e| CliError::Failed(format!("cannot analyse the run: {e}")))?
        .with_steady_state(analysis.summary.clone());

    let csv = out.join("timeseries.csv");
    write_atomic(&csv, |w| {
        timeseries::write_csv(w, &rec.samples, &sim.equations)
    })
    .map_err(|e| CliError::write(&csv, e))?;
    let path = out.join("spectrum.csv");
    write_atomic(&path, |w| write_spectrum_csv(w, &analysis))
        .map_err(|e| CliError::write(&path, e))?;
    let path = out.join("poincare.csv");
    write_atomic(&path, |w| write_poincare_csv(w, &analysis))
        .map_err(|e| CliError::write(&path, e))?;
    let json_path = out.join("summary.json");
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| CliError::Failed(e.to_string()))?;
    write_atomic(&json_path, |w| {
        w.write_all(json.as_bytes())
            .and_then(|_| w.write_all(b"\n"))
    })
    .map_err(|e| CliError::write(&json_path, e))?;
    if args.plots {
        write_run_plots(out.path(), &rec, &analysis)
            .map_err(|e| CliError::Failed(format!("cannot draw the plots: {e}")))?;
    }
    finish_out(out)?;
    let st = &analysis.summary.stats;
    report(format_args!(
        "geardyn run: {} samples, DTE {:.6e} … {:.6e} m, {} ({}, {:.3} impacts/T_m), {} steps in {:.1} ms → {}",
        rec.samples.len(),
        summary.dte.min,
        summary.dte.max,
        st.period.period_label,
        st.contact.regime.name(),
        st.contact.impacts_per_mesh_period,
        end.statistics.accepted_steps,
        wall * 1e3,
        args.out.display()
    ));
    Ok(())
}
