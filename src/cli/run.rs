//! `geardyn run CASE --out DIR`: one simulation, written as `timeseries.csv`, `summary.json`
//! (with its steady-state analysis), `spectrum.csv`, `poincare.csv` and, with `--plots`, the
//! time history, spectrum, phase portrait and Poincaré map as SVG and PNG.

use super::{create_out_dir, CaseArgs, CliError};
use crate::output::{summary::RunSummary, timeseries, write_atomic};
use crate::simulation::Recorder;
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
    /// Relative tolerance of the period detection.
    #[arg(long, default_value_t = 1e-3)]
    period_tol: f64,
    /// Largest period detected, in section periods.
    #[arg(long, default_value_t = 16)]
    max_period: usize,
    /// Also draw time_history, spectrum, phase_portrait and poincare_map (.svg, .png; ~1 s).
    #[arg(long)]
    plots: bool,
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
    if args.max_period == 0 {
        return Err(CliError::Flag {
            flag: "--max-period",
            value: "0".into(),
            reason: "at least 1".into(),
        });
    }
    case.pair_for("geardyn run")?;
    let sim = case.simulation()?;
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

    create_out_dir(&args.out)?;
    let csv = args.out.join("timeseries.csv");
    write_atomic(&csv, |w| {
        timeseries::write_csv(w, &rec, &sim.assembly, &timeseries::Columns::pair())
    })
    .map_err(|e| CliError::write(&csv, e))?;
    let path = args.out.join("spectrum.csv");
    write_atomic(&path, |w| write_spectrum_csv(w, &analysis))
        .map_err(|e| CliError::write(&path, e))?;
    let path = args.out.join("poincare.csv");
    write_atomic(&path, |w| write_poincare_csv(w, &analysis))
        .map_err(|e| CliError::write(&path, e))?;
    let json_path = args.out.join("summary.json");
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| CliError::Failed(e.to_string()))?;
    write_atomic(&json_path, |w| {
        w.write_all(json.as_bytes())
            .and_then(|_| w.write_all(b"\n"))
    })
    .map_err(|e| CliError::write(&json_path, e))?;
    if args.plots {
        write_run_plots(&args.out, &rec, &analysis)
            .map_err(|e| CliError::Failed(format!("cannot draw the plots: {e}")))?;
    }
    let st = &analysis.summary.stats;
    eprintln!(
        "geardyn run: {} samples, DTE {:.6e} … {:.6e} m, {} ({}, {:.3} impacts/T_m), {} steps in {:.1} ms → {}",
        rec.len(),
        summary.dte.min,
        summary.dte.max,
        st.period_label,
        st.contact.regime.name(),
        st.contact.impacts_per_mesh_period,
        end.statistics.accepted_steps,
        wall * 1e3,
        args.out.display()
    );
    Ok(())
}
